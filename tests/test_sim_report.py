"""Tests of sim.output.evaluate (metric definitions) and sim.output.report (the claims table, report.md).

Metrics are checked on synthetic SimResult data with known answers: the exact response of a
second-order system to the paper's square wave (overshoot from the closed form
100 exp(-zeta pi / sqrt(1 - zeta^2)), settling time from ``control.step_info``), a known
tracking error, a sampled (STR-like) record with intersample ripple, an exponential recovery
after a disturbance step.  The claims table is checked for coverage of Sections V and VI and
for verdict rules that always return a verdict on synthetic metrics.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import control
import numpy as np
import pytest

from sim.output import evaluate as ev
from sim.output import report as rp
from sim.studies.scenarios import SCENARIOS, SimResult

DEG = math.pi / 180.0


# --------------------------------------------------------------------------------------------
# synthetic results
# --------------------------------------------------------------------------------------------

def _square(t, amp=5 * DEG, period=20.0):
    k = np.floor(t / (period / 2) + 1e-9)
    return np.where(np.mod(k, 2) == 0, amp, -amp)


def _result(t, y, *, y_m=None, u_c=None, u=None, d=None, estimates=None, true_values=None,
            mask=None, dt_plant=None, dt_control=None, scenario="synthetic"):
    n = t.size
    three = lambda a: np.repeat(np.asarray(a, float).reshape(n, 1), 3, axis=1) \
        if np.ndim(a) == 1 else np.asarray(a, float)
    y = three(y)
    u_c = three(_square(t) if u_c is None else u_c)
    y_m = u_c if y_m is None else three(y_m)
    dt = float(t[1] - t[0]) if dt_plant is None else dt_plant
    x = np.zeros((n, 6))
    x[:, 0::2] = y
    return SimResult(
        scenario=scenario, plant="linear", t=t, x=x, y=y, y_m=y_m, u_c=u_c,
        u=three(np.zeros(n) if u is None else u), d=three(np.zeros(n) if d is None else d),
        e=y - y_m, estimates={k: three(v) for k, v in (estimates or {}).items()},
        true_values=true_values or {},
        sample_mask=np.ones(n, bool) if mask is None else mask,
        dt_plant=dt, dt_control=dt if dt_control is None else dt_control,
        params_source="synthetic")


@pytest.fixture(scope="module")
def second_order():
    """Exact response of wn^2 / (s^2 + 2 zeta wn s + wn^2) to the +-5 deg square wave."""
    zeta, wn, dt = 0.5, 2.0, 1e-3
    sys = control.tf([wn ** 2], [1, 2 * zeta * wn, wn ** 2])
    t = np.arange(0, 60 + dt / 2, dt)
    uc = _square(t)
    y = control.forced_response(sys, T=t, U=uc).outputs
    return dict(zeta=zeta, wn=wn, sys=sys, t=t, uc=uc, y=y)


# --------------------------------------------------------------------------------------------
# evaluate: definitions with known answers
# --------------------------------------------------------------------------------------------

def test_every_axis_has_every_metric(second_order):
    m = ev.scenario_metrics(_result(second_order["t"], second_order["y"]))
    assert set(m) == {"pitch", "roll", "yaw"}
    for axis in m.values():
        assert tuple(axis) == ev.METRIC_NAMES
        assert all(isinstance(v, float) for v in axis.values())


def test_overshoot_and_settling_match_closed_form_and_step_info(second_order):
    s = second_order
    m = ev.scenario_metrics(_result(s["t"], s["y"]))["pitch"]
    zeta = s["zeta"]
    po_exact = 100 * math.exp(-zeta * math.pi / math.sqrt(1 - zeta ** 2))
    assert m["switch_time_s"] == pytest.approx(50.0)
    assert m["step_deg"] == pytest.approx(-10.0)
    assert m["reference_step_deg"] == pytest.approx(10.0)
    assert m["overshoot_pct"] == pytest.approx(po_exact, rel=1e-3)
    ts = np.arange(0, 10, 1e-3)
    info = control.step_info(s["sys"], T=ts, SettlingTimeThreshold=0.02)
    assert m["settling_time_s"] == pytest.approx(info["SettlingTime"], abs=2e-3)
    assert m["settled"] == 1.0
    # one overshoot, then a small undershoot (PO^2 = 2.7 % > 2 % band): two reversals
    assert m["output_reversals"] == 2.0
    # y_m = u_c: a perfect step, no overshoot, settled at once, no reversal
    assert m["model_overshoot_pct"] == 0.0
    assert m["model_settling_time_s"] == 0.0
    assert m["model_reversals"] == 0.0


def test_error_metrics_of_the_proportional_definition(second_order):
    """e = y - u_c jumps by the full step at every edge (the paper's '+-10 deg')."""
    s = second_order
    m = ev.scenario_metrics(_result(s["t"], s["y"]))["pitch"]
    assert m["max_error_deg"] == pytest.approx(10.0, abs=1e-3)
    assert m["min_error_deg"] == pytest.approx(-10.0, abs=1e-3)
    assert m["error_range_deg"] == pytest.approx(20.0, abs=2e-3)
    # the edges at 10, 20, ..., 50 s each start a full half period with a 10 deg peak
    assert m["error_peak_first_deg"] == pytest.approx(10.0, abs=1e-3)
    assert m["error_peak_ratio"] == pytest.approx(1.0, abs=1e-4)
    # in the last second (59-60 s, 9 s after the edge) |e| <= 10 exp(-zeta wn 9) / sqrt(1-zeta^2)
    z, wn = s["zeta"], s["wn"]
    bound = 10 * math.exp(-z * wn * 9) / math.sqrt(1 - z * z)
    assert 0.2 * bound < m["final_abs_error_deg"] <= bound


def test_rms_window_is_the_last_period():
    dt = 1e-3
    t = np.arange(0, 60 + dt / 2, dt)
    ym = 0.0 * t
    amp = 0.3 * DEG
    err = np.where(t >= 40, amp * np.sin(2 * np.pi * t), 5 * amp * np.sin(2 * np.pi * t))
    m = ev.scenario_metrics(_result(t, ym + err, y_m=ym))["roll"]
    assert m["rms_window_start_s"] == pytest.approx(40.0)
    assert m["rms_error_deg"] == pytest.approx(0.3 / math.sqrt(2), rel=1e-3)
    assert m["rms_error_first_period_deg"] == pytest.approx(1.5 / math.sqrt(2), rel=1e-3)
    assert m["max_abs_error_deg"] == pytest.approx(1.5, rel=1e-4)


def test_sampled_scenario_uses_samples_and_measures_ripple():
    """STR-like record: y equals the model at every sample, ripples in between."""
    dtp, h = 1e-3, 0.5
    t = np.arange(0, 60 + dtp / 2, dtp)
    ym = _square(t)
    ripple = 0.25 * DEG
    y = ym + ripple * np.sin(np.pi * t / h) ** 2          # zero at t = k h
    mask = np.zeros(t.size, bool)
    mask[::500] = True
    u = np.where(np.floor(t / h + 1e-9) % 2 == 0, 0.01, -0.01)   # alternating input
    m = ev.scenario_metrics(_result(t, y, y_m=ym, u=u, mask=mask, dt_plant=dtp,
                                    dt_control=h))["yaw"]
    assert m["rms_error_deg"] == pytest.approx(0.0, abs=1e-9)
    assert m["intersample_ripple_deg"] == pytest.approx(0.25, rel=1e-4)
    # alternating every sample: 121 samples (0, 0.5, ..., 60 s), 120 sign changes in 60 s
    assert m["input_sign_changes_per_s"] == pytest.approx(120 / 60)


def test_short_run_degrades_to_nan():
    dt = 1e-3
    t = np.arange(0, 12 + dt / 2, dt)
    m = ev.scenario_metrics(_result(t, _square(t)))["pitch"]
    for key in ("switch_time_s", "overshoot_pct", "settling_time_s", "output_reversals",
                "error_peak_first_deg", "disturbance_time_s", "recovery_time_s",
                "inertia_estimate_final"):
        assert math.isnan(m[key]), key
    assert m["rms_window_start_s"] == 0.0            # whole run when shorter than a period
    assert m["reference_step_deg"] == pytest.approx(10.0)


def test_not_settled_is_inf():
    dt = 1e-3
    t = np.arange(0, 60 + dt / 2, dt)
    uc = _square(t)
    y = uc + np.where(t > 50, 1.0 * DEG * np.cos(3 * t), 0.0)   # never within 0.2 deg
    m = ev.scenario_metrics(_result(t, y))["pitch"]
    assert m["settling_time_s"] == math.inf
    assert m["settled"] == 0.0


def test_disturbance_and_estimate_metrics():
    dt = 1e-3
    t = np.arange(0, 60 + dt / 2, dt)
    td, tau, peak = 30.0, 1.0, 12.0
    e = np.where(t >= td, peak * DEG * np.exp(-(t - td) / tau), 0.0)
    d = np.where(t >= td, 1.0, 0.0)
    dhat = np.where(t >= td, 1.0 - np.exp(-(t - td) / tau), 0.0)
    ih = 0.04 + (0.0552 - 0.04) * (1 - np.exp(-t / 5))
    r = _result(t, _square(t) + e, y_m=_square(t), d=d,
                estimates={"d_hat": dhat, "inertia_hat": ih},
                true_values={"inertia_hat": (0.0552, 0.0552, 0.0552)})
    m = ev.scenario_metrics(r)["pitch"]
    assert m["disturbance_time_s"] == pytest.approx(td)
    assert m["peak_error_after_disturbance_deg"] == pytest.approx(peak, rel=1e-9)
    assert m["recovery_time_s"] == pytest.approx(tau * math.log(peak / 0.2), abs=2e-3)
    assert m["peak_error_same_phase_before_deg"] == pytest.approx(0.0)
    assert m["disturbance_true_before"] == 0.0 and m["disturbance_true_final"] == 1.0
    assert m["disturbance_estimate_final"] == pytest.approx(1.0 - math.exp(-30), abs=1e-12)
    assert m["inertia_estimate_initial"] == pytest.approx(0.04)
    assert m["inertia_estimate_final"] == pytest.approx(ih[-1])
    assert m["inertia_rel_error_final"] == pytest.approx((ih[-1] - 0.0552) / 0.0552)
    assert m["inertia_estimate_change"] == pytest.approx((ih[-1] - 0.04) / 0.04)
    i40 = 0.04 + 0.0152 * (1 - math.exp(-8))
    assert m["inertia_estimate_drift_last_period"] == pytest.approx((ih[-1] - i40) / 0.0552,
                                                                    rel=1e-6)


def test_reversal_count():
    # monotone, one overshoot, a ringing decay
    assert ev._reversals_fast(np.linspace(0, 1, 50), 0.02) == 0
    tt = np.linspace(0, 20, 4001)
    ring = 1 - np.exp(-0.2 * tt) * np.cos(3 * tt)
    n = ev._reversals_fast(ring, 0.02)
    # extrema near t = k pi / 3, k = 1..19 (swings 2 exp(-0.2 t) > 0.02 throughout); the last
    # one (t = 19.9 s) is not confirmed by a later move of 0.02 before t = 20 s
    assert n == 18
    # swings: 1.81 -> 0.342 (1.47), -> 1.53 (1.19), -> 0.567 (0.97): hysteresis 1.2 keeps one,
    # 1.0 keeps two
    assert ev._reversals_fast(ring, 1.2) == 1
    assert ev._reversals_fast(ring, 1.0) == 2
    assert ev._reversals_fast(np.array([0, 1, 0.99, 1.0, 0]), 0.05) == 1


# --------------------------------------------------------------------------------------------
# report: the claims table
# --------------------------------------------------------------------------------------------

class _Recorder(Mapping):
    """Metrics stand-in that records every (scenario, axis, key) a claim reads."""

    def __init__(self, seen, path=()):
        self.seen, self.path = seen, path

    def __getitem__(self, k):
        p = self.path + (k,)
        if len(p) == 3:
            self.seen.add(p)
            return 1.0
        return _Recorder(self.seen, p)

    def __iter__(self):
        return iter(())

    def __len__(self):
        return 0

    def __contains__(self, k):
        return True


SCENARIO_IDS = set(SCENARIOS) | set(rp.SUPPLEMENTARY_SCENARIOS)


def test_claims_cover_sections_v_and_vi():
    ids = [c.id for c in rp.CLAIMS]
    assert len(ids) == len(set(ids))
    sections = {c.section for c in rp.CLAIMS}
    assert sections == {"V-A", "V-B", "V-C", "V-D", "V-E", "VI"}
    for c in rp.CLAIMS:
        assert c.paper and c.criterion and c.reason and c.figure
        assert set(c.scenario.split("+")) <= SCENARIO_IDS, c.id
    # every scenario of Section V is the subject of some claim
    used = {s for c in rp.CLAIMS for s in c.scenario.split("+")}
    section_v = set(SCENARIOS) - set(rp.SUPPLEMENTARY_SCENARIOS)
    assert section_v == {"proportional", "istr_linear", "istr_nonlinear", "mrac_fsf",
                         "mrac_of", "mrac_dr"}
    assert section_v <= used
    # the brief's key statements are in the table
    text = " ".join(c.paper for c in rp.CLAIMS)
    for phrase in ("overshoot for all responses", "between 10 and -10", "no ringing",
                   "almost perfectly", "not updated", "10^-13", "no command signal tracking",
                   "converges to its real value", "wrong final value", "no change in the "
                   "parameter estimates", "4s duration", "12 deg", "0.8N.m",
                   "Error convergence to zero was always met", "PE conditions",
                   "<= 4s", "without guarantying parameter"):
        assert phrase.replace("0.8N.m", "0.8 N.m") in text or phrase in text, phrase


def test_claims_read_only_defined_metrics():
    seen = set()
    for c in rp.CLAIMS:
        c.measure(_Recorder(seen))
    for o in rp.OBSERVATIONS:
        o.measure(_Recorder(seen))
    assert seen
    for scenario, axis, key in seen:
        assert scenario in SCENARIO_IDS
        assert axis in ev.AXES
        assert key in ev.METRIC_NAMES, key


def _synthetic_metrics(rng):
    out = {}
    for s in sorted(SCENARIO_IDS):
        out[s] = {}
        for a in ev.AXES:
            vals = {k: float(rng.choice([rng.uniform(0, 0.05), rng.uniform(0, 2),
                                         rng.uniform(0, 20), rng.uniform(-2, 2)]))
                    for k in ev.METRIC_NAMES}
            vals["reference_step_deg"] = 10.0
            vals["settled"] = float(rng.integers(0, 2))
            vals["error_peaks_decreasing"] = float(rng.integers(0, 2))
            if rng.uniform() < 0.1:
                vals["recovery_time_s"] = math.inf
            out[s][a] = vals
    return out


@pytest.mark.parametrize("seed", range(25))
def test_every_rule_returns_a_verdict_on_synthetic_metrics(seed):
    metrics = _synthetic_metrics(np.random.default_rng(seed))
    for a in rp.assess_all(metrics):
        assert a.verdict in rp.VERDICTS, a.claim.id
        assert (a.reason == "") == (a.verdict == rp.REPRODUCED)


def test_rules_are_not_constant_on_synthetic_metrics():
    """Most rules give different verdicts on different random metrics (none is a constant)."""
    seen = {c.id: set() for c in rp.CLAIMS}
    for seed in range(100):
        for a in rp.assess_all(_synthetic_metrics(np.random.default_rng(1000 + seed))):
            seen[a.claim.id].add(a.verdict)
    constant = [cid for cid, v in seen.items() if len(v) < 2]
    # a few rules need several independent values to agree at once (V-A.2: +-A within 10 % on
    # six values; V-E.12: two values within 5 %), rarely hit by chance; they are tested by
    # hand in test_specific_rules
    assert len(constant) <= 4, constant


def test_nan_means_not_measurable():
    metrics = _synthetic_metrics(np.random.default_rng(0))
    metrics["mrac_dr"]["pitch"]["recovery_time_s"] = math.nan
    by_id = {a.claim.id: a for a in rp.assess_all(metrics)}
    assert by_id["V-E.3"].verdict == rp.NOT_MEASURABLE
    assert by_id["VI.7"].verdict == rp.NOT_MEASURABLE
    del metrics["istr_nonlinear"]
    by_id = {a.claim.id: a for a in rp.assess_all(metrics)}
    assert by_id["V-B.5"].verdict == rp.NOT_MEASURABLE
    assert "istr_nonlinear" in by_id["V-B.5"].reason


def _claim(cid):
    return next(c for c in rp.CLAIMS if c.id == cid)


@pytest.mark.parametrize("value,verdict", [(4.0, rp.REPRODUCED), (4.9, rp.REPRODUCED),
                                           (6.5, rp.PARTLY), (2.5, rp.PARTLY),
                                           (9.0, rp.NOT_REPRODUCED),
                                           (math.inf, rp.NOT_REPRODUCED)])
def test_recovery_rule(value, verdict):
    assert _claim("V-E.3").rule({"pitch": value}) == verdict


def test_specific_rules():
    assert _claim("V-A.1").rule({"pitch": 9.5, "roll": 3.8, "yaw": 45}) == rp.REPRODUCED
    assert _claim("V-A.1").rule({"pitch": 0.1, "roll": 3.8, "yaw": 45}) == rp.PARTLY
    assert _claim("V-A.1").rule({"pitch": 0.0, "roll": 3.8, "yaw": 45}) == rp.NOT_REPRODUCED
    assert _claim("V-B.3").rule({"pitch": 0.0, "roll": 1e-5, "yaw": 0.0}) == rp.REPRODUCED
    assert _claim("V-B.3").rule({"pitch": 0.5, "roll": 0.5, "yaw": 0.5}) == rp.NOT_REPRODUCED
    assert _claim("V-B.4").rule({"pitch": 3e-13}) == rp.REPRODUCED
    assert _claim("V-B.4").rule({"pitch": 2e-3}) == rp.NOT_REPRODUCED
    assert _claim("VI.7").rule({"pitch": 3.9}) == rp.REPRODUCED
    assert _claim("V-E.10").rule({"pitch": -0.8}) == rp.REPRODUCED   # magnitude compared
    assert _claim("VI.6").rule({"a.err": 0.01, "a.pe": 1.0, "b.err": 6.0, "b.pe": 0.0}) \
        == rp.REPRODUCED
    assert _claim("VI.6").rule({"a.err": 0.01, "a.pe": 1.0, "b.err": 6.0, "b.pe": 1.0}) \
        == rp.PARTLY                                                  # PE does not tell which
    assert _claim("VI.6").rule({"a.err": 0.01, "a.pe": 0.0, "b.err": 0.02, "b.pe": 0.0}) \
        == rp.NOT_REPRODUCED
    pm = {f"{a}.{k}": (10.0 if k == "max" else -10.0) for a in ev.AXES for k in ("max", "min")}
    assert _claim("V-A.2").rule({**pm, "A": 10.0}) == rp.REPRODUCED
    assert _claim("V-A.2").rule({**pm, "pitch.max": 3.0, "A": 10.0}) == rp.PARTLY
    assert _claim("V-A.2").rule({**{k: 1.0 for k in pm}, "A": 10.0}) == rp.NOT_REPRODUCED
    assert _claim("V-E.12").rule({"yaw.dr": 0.80, "yaw.fsf": 0.79}) == rp.REPRODUCED
    assert _claim("V-E.12").rule({"yaw.dr": 0.80, "yaw.fsf": 0.11}) == rp.NOT_REPRODUCED
    assert _claim("V-E.5").rule({"pitch": 12.0}) == rp.REPRODUCED
    assert _claim("V-E.5").rule({"pitch": 40.0}) == rp.NOT_REPRODUCED
    conv = {"rel_err": 0.01, "final": 0.0558, "initial": 0.04, "true": 0.0552}
    assert _claim("V-C.5").rule(conv) == rp.REPRODUCED
    assert _claim("V-C.5").rule({**conv, "rel_err": 0.5}) == rp.NOT_REPRODUCED
    still = {f"{a}.{k}": v for a in ("pitch", "yaw") for k, v in (("change", 0.0),
                                                                  ("rel_err", 0.3))}
    assert _claim("V-D.6").rule(still) == rp.REPRODUCED
    assert _claim("V-D.6").rule({**still, "yaw.change": 0.2}) == rp.PARTLY


def test_render_report_contains_claims_metrics_and_links(tmp_path):
    metrics = _synthetic_metrics(np.random.default_rng(3))
    assessments = rp.assess_all(metrics)
    fig = tmp_path / "mrac_fsf" / "fig16_pitch_yaw_tracking.png"
    text = rp.render_report(metrics=metrics, assessments=assessments,
                            header={"Parameter set": "`paper.toml`"},
                            scenarios={"mrac_fsf": {"description": "MRAC", "plant": "nonlinear"}},
                            figures={"mrac_fsf": [fig]}, diverged={"istr_nonlinear": "boom"},
                            out_dir=tmp_path, metric_order=ev.METRIC_NAMES)
    assert "## Claims" in text and "Parameter set" in text
    for c in rp.CLAIMS:
        assert f"| {c.id} |" in text
    assert "(mrac_fsf/fig16_pitch_yaw_tracking.png)" in text
    assert "| overshoot_pct |" in text
    assert rp.format_value(math.nan) == "n/a" and rp.format_value(math.inf) == "not settled"
