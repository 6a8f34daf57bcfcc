"""One definition of "stable" (sim.output.verdict): bounded and tracking, "lost at t".

Oracles: synthetic error records whose crossing of the bound is known in closed form, and a
synthetic run (square-wave reference, an output that leaves it at a known time) through the
scenario metrics.
"""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest

from sim.output.verdict import (TRACKING_BOUND_DEG, lost_at, scenario_verdict, tracks,
                                verdicts_json)

T = np.round(np.arange(0.0, 10.0 + 1e-9, 0.1), 10)


def _ramp(t0, level, sign=1.0):
    """0 up to t0, then a 10 deg/s ramp to ``level`` (deg), held."""
    return sign * np.clip((T - t0) * 10.0, 0.0, level)


def test_lost_at_is_the_interpolated_last_crossing():
    # |e| = 10 (t - 4): crosses 3.5 between the samples 4.3 (3.0) and 4.4 (4.0): t = 4.35
    assert lost_at(T, _ramp(4.0, 10.0), 3.5) == pytest.approx(4.35, abs=1e-12)
    assert lost_at(T, _ramp(4.0, 10.0, -1.0), 3.5) == pytest.approx(4.35, abs=1e-12)
    # on the bound is inside: crossing exactly at the sample 4.3 (|e| = 3)
    assert lost_at(T, _ramp(4.0, 10.0), 3.0) == pytest.approx(4.3, abs=1e-12)


def test_both_sides_of_the_bound():
    b = TRACKING_BOUND_DEG
    assert math.isnan(lost_at(T, np.full(T.size, 0.999 * b), b))     # never above: not lost
    assert lost_at(T, np.full(T.size, 1.001 * b), b) == T[0]         # always above: from 0
    back = _ramp(4.0, 10.0) * (T < 9.0)                              # comes back at the end
    assert math.isnan(lost_at(T, back, b))
    late = _ramp(9.5, 10.0)                                          # lost 0.2 s before the end
    assert lost_at(T, late, b) == pytest.approx(9.8, abs=1e-12)
    assert math.isnan(lost_at(T, late, b, min_duration=1.0))
    assert tracks(b) == 1.0 and tracks(b * (1 + 1e-12)) == 0.0 and math.isnan(tracks(math.nan))


def test_scenario_verdict_words():
    good = {a: {"rms_error_deg": 1.0, "lost_at_s": math.nan} for a in ("pitch", "roll", "yaw")}
    v = scenario_verdict("s", good)
    assert v.stable and v.text == "yes"
    bad = dict(good, pitch={"rms_error_deg": 114.0, "lost_at_s": 30.02},
               roll={"rms_error_deg": 3.2, "lost_at_s": math.nan})
    v = scenario_verdict("s", bad)
    assert not v.stable and v.bounded
    assert v.text == ("no: lost pitch at t = 30.02 s (RMS 114 > 3 deg); roll does not track "
                      "(RMS 3.2 > 3 deg)")
    d = scenario_verdict("d", None, diverged="diverged at t = 22.500 s: signal 'tau_z.cmd'")
    assert not d.stable and not d.bounded and d.text.startswith("no: diverged at t = 22.500 s")
    doc = verdicts_json([v, d])
    assert doc["tracking_bound_deg"] == TRACKING_BOUND_DEG
    assert doc["scenarios"]["s"]["axes"]["pitch"] == {"tracks": False, "rms_error_deg": 114.0,
                                                      "lost_at_s": 30.02}
    assert doc["scenarios"]["d"] == {"stable": False, "bounded": False, "text": d.text,
                                     "axes": {}}


def test_a_run_that_leaves_the_reference_is_lost_at_the_crossing():
    from sim.output.evaluate import scenario_metrics

    dt = 0.01
    t = np.round(np.arange(0.0, 40.0 + 1e-9, dt), 10)
    uc = np.radians(np.where((t % 20.0) < 10.0, 5.0, -5.0))
    ym = uc.copy()
    # pitch follows within 1 deg, then from t = 25 drifts off at 10 deg/s: |e| = 3 deg at
    # 25.2 s exactly (a sample), above it from then on; roll and yaw follow within 1 deg
    off = np.radians(np.where(t < 25.0, 1.0, 1.0 + 10.0 * (t - 25.0)))
    y = np.column_stack([uc + off, uc + np.radians(1.0), uc - np.radians(1.0)])
    Ym = np.column_stack([ym] * 3)
    r = SimpleNamespace(t=t, y=y, y_m=Ym, u_c=Ym, u=np.zeros((t.size, 3)),
                        d=np.zeros((t.size, 3)), e=y - Ym, estimates={}, true_values={},
                        sample_mask=np.ones(t.size, bool), dt_plant=dt, dt_control=dt,
                        voltages=None, x=np.zeros((t.size, 6)), log={})
    m = scenario_metrics(r)
    # 1 + 10 (t - 25) = 3 at t = 25.2
    assert m["pitch"]["lost_at_s"] == pytest.approx(25.2, abs=1e-9)
    assert m["pitch"]["tracks"] == 0.0
    assert m["roll"]["tracks"] == 1.0 and math.isnan(m["roll"]["lost_at_s"])
    assert m["roll"]["rms_error_deg"] == pytest.approx(1.0, rel=1e-9)
    v = scenario_verdict("synthetic", m)
    assert v.text.startswith("no: lost pitch at t = 25.20 s")


def test_the_report_tables_use_the_rule():
    from sim.output.report import render_report

    lost = {"pitch": {"rms_error_deg": 114.0, "lost_at_s": 30.02},
            "roll": {"rms_error_deg": 1.0, "lost_at_s": math.nan},
            "yaw": {"rms_error_deg": 1.0, "lost_at_s": math.nan}}
    text = render_report(metrics={"bad": lost}, assessments=(), header={},
                         scenarios={"bad": {"plant": "rig"}, "gone": {"plant": "rig"}},
                         diverged={"gone": "diverged at t = 1.000 s: signal 'phi'"})
    assert "| bad | rig | **no**: lost pitch at t = 30.02 s (RMS 114 > 3 deg) |" in text
    assert "| gone | rig | **no**: diverged at t = 1.000 s: signal 'phi' |" in text
    assert "**Stable**: **no**: lost pitch at t = 30.02 s" in text
