"""Tests of sim.output.metrics against python-control's step_info, closed-form responses and edge
cases; plus smoke tests of the sim.output.figures PNG helpers (output layer of the same data)."""

from __future__ import annotations

import math

import control
import numpy as np
import pytest
from scipy.optimize import brentq

from sim.output.metrics import (
    StepMetrics, final_value, peak_abs, recovery_time, rms, step_response_metrics,
)

DT = 1e-3


def second_order(t, zeta, wn):
    """Unit step response of wn^2 / (s^2 + 2 zeta wn s + wn^2), 0 < zeta < 1 (closed form)."""
    wd = wn * math.sqrt(1 - zeta**2)
    return 1 - np.exp(-zeta * wn * t) / math.sqrt(1 - zeta**2) * np.sin(wd * t + math.acos(zeta))


@pytest.mark.parametrize("zeta, wn", [(0.456, 4.0), (0.7, 1.0), (0.2, 8.0)])
def test_step_metrics_match_control_step_info(zeta, wn):
    t = np.arange(0, 12 / (zeta * wn), DT)
    sys = control.tf([wn**2], [1, 2 * zeta * wn, wn**2])
    _, y = control.step_response(sys, T=t)
    info = control.step_info(y, T=t, yfinal=1.0, SettlingTimeThreshold=0.02)
    po, ts = step_response_metrics(t, y, t_step=0.0, y_initial=0.0, y_final=1.0)
    assert po == pytest.approx(info["Overshoot"], abs=1e-9)
    assert abs(ts - info["SettlingTime"]) <= DT  # step_info: first sample after the band exit
    # closed-form oracles: PO = 100 exp(-zeta pi / sqrt(1 - zeta^2)) (Eq. 11, with its minus);
    # T_s = last time with |y - 1| = 0.02, found by root finding on the exact response
    assert po == pytest.approx(100 * math.exp(-zeta * math.pi / math.sqrt(1 - zeta**2)),
                               rel=1e-5)
    dev = second_order(t, zeta, wn) - 1
    i = np.nonzero(np.abs(dev) > 0.02)[0][-1]
    level = math.copysign(0.02, dev[i])
    exact = brentq(lambda s: second_order(s, zeta, wn) - 1 - level, t[i], t[i + 1], xtol=1e-14)
    assert ts == pytest.approx(exact, abs=1e-5)  # linear interpolation: O(dt^2) << dt


def test_step_metrics_shifted_downward_step_and_window():
    zeta, wn, t_step = 0.456, 4.0, 10.0
    t = np.arange(0, 20 + DT / 2, DT)
    resp = np.where(t >= t_step, second_order(np.clip(t - t_step, 0, None), zeta, wn), 0.0)
    y = 0.1 - 0.2 * resp                                   # +0.1 -> -0.1 at t = 10 s
    up = step_response_metrics(t - t_step, resp, t_step=0.0, y_initial=0.0, y_final=1.0)
    down = step_response_metrics(t, y, t_step=t_step, y_initial=0.1, y_final=-0.1)
    assert isinstance(down, StepMetrics)
    assert down.overshoot_pct == pytest.approx(up.overshoot_pct, rel=1e-9)
    assert down.settling_time_s == pytest.approx(up.settling_time_s, abs=1e-9)
    # window ending before the peak (t_p = pi / wd ~ 0.88 s): no overshoot seen, not settled
    po, ts = step_response_metrics(t, y, t_step=t_step, y_initial=0.1, y_final=-0.1,
                                   t_end=t_step + 0.5)
    assert po == 0.0 and math.isnan(ts)


def test_step_metrics_first_order_and_edge_cases():
    tau = 0.5
    t = np.arange(0, 10, DT)
    y = 1 - np.exp(-t / tau)
    po, ts = step_response_metrics(t, y, t_step=0.0, y_initial=0.0, y_final=1.0)
    assert po == 0.0
    assert ts == pytest.approx(-tau * math.log(0.02), abs=1e-6)
    _, ts5 = step_response_metrics(t, y, t_step=0.0, y_initial=0.0, y_final=1.0, band=0.05)
    assert ts5 == pytest.approx(-tau * math.log(0.05), abs=1e-6)
    # undamped oscillation never settles -> nan; overshoot 100 %
    osc = 1 - np.cos(3 * t)
    po, ts = step_response_metrics(t, osc, t_step=0.0, y_initial=0.0, y_final=1.0)
    assert po == pytest.approx(100.0, abs=1e-3) and math.isnan(ts)
    # already inside the band over the whole window -> 0
    _, ts = step_response_metrics(t, np.full_like(t, 1.001), t_step=0.0, y_initial=0.0,
                                  y_final=1.0)
    assert ts == 0.0


@pytest.mark.parametrize("kwargs, exc, prefix", [
    (dict(y_final=0.0), ValueError, "y_final"),
    (dict(band=0.0), ValueError, "band"),
    (dict(band=1.5), ValueError, "band"),
    (dict(t_end=-1.0), ValueError, "t_end"),
    (dict(t_step=100.0, t_end=200.0), ValueError, "t_step"),
    (dict(y_initial="0"), TypeError, "y_initial"),
])
def test_step_metrics_bad_input(kwargs, exc, prefix):
    t = np.linspace(0, 1, 11)
    base = dict(t_step=0.0, y_initial=0.0, y_final=1.0)
    base.update(kwargs)
    with pytest.raises(exc, match=rf"^{prefix}"):
        step_response_metrics(t, t, **base)


def test_series_validation():
    t = np.linspace(0, 1, 11)
    with pytest.raises(ValueError, match=r"^y"):
        step_response_metrics(t, t[:-1], t_step=0.0, y_initial=0.0, y_final=1.0)
    with pytest.raises(ValueError, match=r"^t: must be strictly increasing"):
        rms(t[::-1], t)
    with pytest.raises(ValueError, match=r"^e: must be finite"):
        rms(t, np.full(11, np.nan))
    with pytest.raises(ValueError, match=r"^t"):
        peak_abs(np.ones((2, 2)), np.ones((2, 2)))


def test_rms_and_peak():
    t = np.arange(0, 4 + DT / 2, DT)
    e = 0.3 * np.sin(2 * np.pi * t) + 0.1 * (t >= 2)
    assert rms(t, e, t0=0.0, t1=1.5) == pytest.approx(0.3 / math.sqrt(2), rel=1e-6)
    # on [2, 4]: mean of (0.3 sin + 0.1)^2 = 0.045 + 0.01
    assert rms(t, e, t0=2.0, t1=4.0) == pytest.approx(math.sqrt(0.055), rel=1e-5)
    assert rms(t, np.full_like(t, -2.0)) == pytest.approx(2.0, rel=1e-15)
    assert peak_abs(t, e, t0=0.0, t1=1.9) == pytest.approx(0.3, rel=1e-6)
    assert peak_abs(t, e) == pytest.approx(0.4, rel=1e-6)
    # non-uniform grid: time-weighted
    tn = np.array([0.0, 0.1, 1.0])
    assert rms(tn, np.array([1.0, 1.0, 1.0])) == pytest.approx(1.0)
    with pytest.raises(ValueError, match=r"^t1"):
        rms(t, e, t0=2.0, t1=1.0)
    with pytest.raises(ValueError, match=r"^t0, t1"):
        rms(t, e, t0=10.0, t1=11.0)


def test_recovery_time():
    t = np.arange(0, 60 + DT / 2, DT)
    tau, t_d = 1.2, 30.0
    e = np.where(t >= t_d, 0.2 * np.exp(-np.clip(t - t_d, 0, None) / tau), 0.0)
    thr = 0.2 * 0.02
    assert recovery_time(t, e, t0=t_d, threshold=thr) == pytest.approx(
        tau * math.log(50), abs=1e-6)
    assert recovery_time(t, -e, t0=t_d, t1=40.0, threshold=thr) == pytest.approx(
        tau * math.log(50), abs=1e-6)  # sign does not matter
    assert math.isnan(recovery_time(t, e, t0=t_d, t1=31.0, threshold=thr))  # not by 31 s
    assert recovery_time(t, e, t0=0.0, t1=29.0, threshold=thr) == 0.0
    with pytest.raises(ValueError, match=r"^threshold"):
        recovery_time(t, e, t0=t_d, threshold=0.0)


def test_final_value():
    t = np.arange(0, 10 + DT / 2, DT)
    v = 2.0 + 0.1 * t
    assert final_value(t, v) == pytest.approx(3.0)
    assert final_value(t, v, window=2.0) == pytest.approx(2.9, rel=1e-12)  # ramp midpoint
    with pytest.raises(ValueError, match=r"^window"):
        final_value(t, v, window=20.0)
    with pytest.raises(ValueError, match=r"^window"):
        final_value(t, v, window=-1.0)


# --------------------------------------------------------------------------------------------
# sim.output.figures (smoke tests; PNG output)
# --------------------------------------------------------------------------------------------

def _is_png(path):
    with open(path, "rb") as fh:
        return fh.read(8) == b"\x89PNG\r\n\x1a\n"


def test_figures_write_pngs(tmp_path):
    from sim.output import figures

    t = np.linspace(0, 20, 2001)
    uc = np.radians(5) * np.sign(np.sin(np.pi * t / 10 + 1e-9))
    y = np.column_stack([uc * (1 - np.exp(-t)), 0.5 * uc])
    U = np.column_stack([uc, -uc])
    p1 = figures.plot_tracking(tmp_path / "a" / "fig16.png", t, u_c=np.column_stack([uc, uc]),
                               y=y, y_m=y * 0.9, title="Fig. 16 — MRAC full state: pitch and yaw",
                               axis_labels=("Pitch", "Yaw"))
    p2 = figures.plot_error(tmp_path / "fig17.png", t, e=y[:, 0] - uc, title="Fig. 17",
                            axis_labels=("Pitch",))
    p3 = figures.plot_input(tmp_path / "fig18.png", t, u=U, title="Fig. 18",
                            axis_labels=("Pitch", "Yaw"))
    p4 = figures.plot_estimates(tmp_path / "fig19.png", t,
                                estimates={"I_x": 0.04 + 0.0152 * (1 - np.exp(-t)),
                                           "I_z": 0.8 - 0.1 * (1 - np.exp(-t))},
                                true_values={"I_x": 0.0552, "I_z": 0.1104}, title="Fig. 19",
                                ylabels=("I_x (kg m^2)", "I_z (kg m^2)"))
    for p in (p1, p2, p3, p4):
        assert p.exists() and _is_png(p) and p.stat().st_size > 10_000


def test_figures_bad_input(tmp_path):
    from sim.output import figures

    t = np.linspace(0, 1, 11)
    with pytest.raises(ValueError, match=r"^axis_labels"):
        figures.plot_tracking(tmp_path / "x.png", t, u_c=t, y=t, title="T",
                              axis_labels=("Pitch", "Yaw"))
    with pytest.raises(ValueError, match=r"^u_c"):
        figures.plot_tracking(tmp_path / "x.png", t, u_c=t[:5], y=t, title="T",
                              axis_labels=("Pitch",))
    with pytest.raises(ValueError, match=r"^path"):
        figures.plot_input(tmp_path / "x.pdf", t, u=t, title="T", axis_labels=("Pitch",))
    with pytest.raises(ValueError, match=r"^true_values"):
        figures.plot_estimates(tmp_path / "x.png", t, estimates={"a": t},
                               true_values={"b": 1.0}, title="T")
