"""Pins the formulas of sim.output.metrics on inputs where plausible wrong formulas disagree (issue 13,
item 4).

Every expected value is worked out by hand in the comments, on short non-uniform grids with
piecewise-linear signals, so that each of these gives a different number:

* RMS: trapezoid (the definition) vs a left or right Riemann sum, the sample RMS, dividing by
  the requested window instead of the span of the samples in it; unequal values at the window
  ends, a window start between samples, the 1e-9 s inclusion tolerance on both sides;
* overshoot: the excursion beyond ``y_final`` in the direction of the step, over ``|Delta|``,
  vs the same without the direction (both step directions), over ``y_final``, from
  ``y_initial``, or outside the window;
* settling and recovery times: the interpolated entry after the *last* sample outside the band
  (``|dev| <= band`` is inside), vs the first entry, the first sample inside, a band relative to
  ``y_final``, measured from the first sample instead of ``t_step`` / ``t0``, or without ``| |``;
* peak and final values: ``max |e|``, and the trapezoidal mean over the samples of the window.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from sim.output.metrics import final_value, peak_abs, recovery_time, rms, step_response_metrics

# --------------------------------------------------------------------------------------------
# rms
# --------------------------------------------------------------------------------------------


def test_rms_is_the_trapezoid_over_a_ramp_with_unequal_ends():
    # e = t on t = 0, 0.1, ..., 1: trapz(e^2) = 1/3 + h^2/12 (f'(1) - f'(0)) = 1/3 + 0.01/6
    # = 0.335; left sum 0.285, right sum 0.385, sample mean of e^2 0.35
    t = np.linspace(0.0, 1.0, 11)
    got = rms(t, t)
    assert got == pytest.approx(math.sqrt(0.335), rel=1e-12), \
        f"rms: {got!r} is not the trapezoid sqrt(0.335) (left sum sqrt(0.285), right sum " \
        f"sqrt(0.385), sample RMS sqrt(0.35))"
    # descending ramp: the same by symmetry (a one-sided sum would swap)
    assert rms(t, 1.0 - t) == pytest.approx(math.sqrt(0.335), rel=1e-12), "rms: not symmetric"


# non-uniform grid: segment integrals of e^2 by the trapezoid
T = np.array([0.0, 0.1, 0.5, 0.6, 2.0])
E = np.array([1.0, 2.0, 0.0, -1.0, 3.0])
# [0, 0.1]: 0.1 (1 + 4) / 2 = 0.25; [0.1, 0.5]: 0.4 (4 + 0) / 2 = 0.8;
# [0.5, 0.6]: 0.1 (0 + 1) / 2 = 0.05; [0.6, 2.0]: 1.4 (1 + 9) / 2 = 7.0
SEG = {(0.0, 0.1): 0.25, (0.1, 0.5): 0.8, (0.5, 0.6): 0.05, (0.6, 2.0): 7.0}


@pytest.mark.parametrize("t0, t1, lo, hi, why", [
    (None, None, 0.0, 2.0, "whole record (sample RMS: sqrt(3), left sum: sqrt(1.55))"),
    (0.1, 2.0, 0.1, 2.0, "window on samples"),
    (0.3, 2.0, 0.5, 2.0, "t0 between samples: divide by the samples' span 1.5, not 1.7"),
    (0.0, 0.55, 0.0, 0.5, "t1 between samples"),
    (0.1 + 0.5e-9, 2.0, 0.1, 2.0, "t0 within the 1e-9 s tolerance after a sample: included"),
    (0.1 + 2e-9, 2.0, 0.5, 2.0, "t0 beyond the tolerance: the sample is excluded"),
    (0.0, 0.6 - 0.5e-9, 0.0, 0.6, "t1 within the tolerance before a sample: included"),
    (0.0, 0.6 - 2e-9, 0.0, 0.5, "t1 beyond the tolerance: excluded"),
])
def test_rms_on_a_non_uniform_grid_and_its_window(t0, t1, lo, hi, why):
    integral = sum(v for (a, b), v in SEG.items() if a >= lo and b <= hi)
    want = math.sqrt(integral / (hi - lo))
    got = rms(T, E, t0=t0, t1=t1)
    assert got == pytest.approx(want, rel=1e-12), f"rms [{why}]: {got!r}, expected {want!r}"


def test_rms_scales_with_the_signal_not_its_square():
    t = np.array([0.0, 1.0, 3.0])
    assert rms(t, 3.0 * np.ones(3)) == pytest.approx(3.0, rel=1e-15)
    assert rms(t, -0.5 * np.ones(3)) == pytest.approx(0.5, rel=1e-15)


# --------------------------------------------------------------------------------------------
# overshoot and settling time
# --------------------------------------------------------------------------------------------

# Up step -2 -> 0 at t = 1 (Delta = 2, band 2 % |Delta| = 0.04, exact since y_final = 0):
#   a spike before the step (t = 0.5) and after t_end (t = 7) must be ignored;
#   dev = y: -0.5, 0.6 (peak: 100 * 0.6 / 2 = 30 %), -0.1, 0.04 (on the band edge: inside),
#   0.01, then 0.05 at t = 4.5 (out again), 0 at t = 6.
#   Last sample out of band: t = 4.5 (0.05) -> entry at 4.5 + 1.5 (0.05 - 0.04) / 0.05 = 4.8,
#   settling 3.8 s.  (First entry, between 2.5 and 3: 2.5 + 0.5 * 0.06 / 0.14 -> 1.714 s; first
#   sample inside after the last one out: 6 -> 5 s.)
TS = np.array([0.0, 0.5, 1.0, 1.5, 2.0, 2.5, 3.0, 4.0, 4.5, 6.0, 7.0])
YS = np.array([-2.0, 8.0, -2.0, -0.5, 0.6, -0.1, 0.04, 0.01, 0.05, 0.0, 5.0])
STEP = dict(t_step=1.0, t_end=6.0)


@pytest.mark.parametrize("direction", [+1.0, -1.0], ids=["up", "down"])
@pytest.mark.parametrize("offset", [0.0, 3.0], ids=["y_final=0", "y_final=3"])
def test_overshoot_and_settling_in_both_step_directions(direction, offset):
    # the down step is the mirror image (2 -> 0); an offset moves both levels (y_final != 0,
    # so dividing by y_final or measuring from y_initial would show)
    y = direction * YS + offset
    yi, yf = direction * -2.0 + offset, offset
    po, ts = step_response_metrics(TS, y, y_initial=yi, y_final=yf, **STEP)
    tag = f"{'up' if direction > 0 else 'down'} step {yi:g} -> {yf:g}"
    assert po == pytest.approx(30.0, rel=1e-12), \
        f"overshoot ({tag}): {po!r} %, expected 100 * 0.6 / |Delta| = 30 %"
    if offset == 0.0:   # the band edge sample is exactly on the band only when y_final = 0
        assert ts == pytest.approx(3.8, rel=1e-12), \
            f"settling time ({tag}): {ts!r} s, expected 3.8 s (entry after the last exit)"
    else:
        assert ts == pytest.approx(3.8, abs=1e-9), f"settling time ({tag}): {ts!r} s"


def test_settling_time_counts_from_t_step_between_samples():
    # t_step = 0.75: the window starts at the sample t = 1, the time counts from 0.75:
    # 4.8 - 0.75 = 4.05 s (from the first window sample: 3.8 s)
    _, ts = step_response_metrics(TS, YS, y_initial=-2.0, y_final=0.0, t_step=0.75, t_end=6.0)
    assert ts == pytest.approx(4.05, rel=1e-12), f"settling time: {ts!r} s, expected 4.05 s"


def test_settling_band_edge_counts_as_inside():
    # without the late exit at 4.5 s the last sample out is t = 2.5 (-0.1); t = 3 is exactly
    # on the band (0.04): inside, so the entry is interpolated on [2.5, 3] to the level -0.04:
    # 2.5 + 0.5 (-0.1 + 0.04) / (-0.1 - 0.04) = 2.5 + 0.5 * 3 / 7, settling 1.5 + 1.5 / 7 s.
    # (band edge outside: entry at 3 s exactly, settling 2 s.)
    y = YS.copy()
    y[8] = 0.0
    _, ts = step_response_metrics(TS, y, y_initial=-2.0, y_final=0.0, **STEP)
    assert ts == pytest.approx(1.5 + 1.5 / 7, rel=1e-12), f"settling time: {ts!r} s"
    # the band is 2 % of |Delta|, not an absolute 0.04: twice the signal with twice the step
    # settles at the same time (band 0.08; with 0.04 the sample 0.08 at t = 3 would be out and
    # the entry on [3, 4] at 3 + (0.08 - 0.04) / 0.06, settling 2.67 s)
    _, ts4 = step_response_metrics(TS, 2 * y, y_initial=-4.0, y_final=0.0, **STEP)
    assert ts4 == pytest.approx(1.5 + 1.5 / 7, rel=1e-12), f"settling time (Delta = 4): {ts4!r}"


def test_a_dip_against_the_step_is_not_overshoot():
    # up step 0 -> 1 whose response first dips to -0.5 and never passes 1: 0 %
    # (max |y - y_final| / |Delta| would say 150 %)
    t = np.array([0.0, 0.5, 1.0, 2.0, 3.0])
    y = np.array([0.0, -0.5, 0.5, 0.99, 1.0])
    po, ts = step_response_metrics(t, y, t_step=0.0, y_initial=0.0, y_final=1.0)
    assert po == 0.0, f"overshoot: {po!r} %, expected 0 (no excursion beyond y_final)"
    # last sample out of the 0.02 band: t = 1 (dev -0.5); the entry to the level -0.02 between
    # -0.5 (t = 1) and -0.01 (t = 2) is at 1 + 0.48 / 0.49
    assert ts == pytest.approx(1.0 + 0.48 / 0.49, rel=1e-12), f"settling time: {ts!r} s"
    # the mirror image (down step 0 -> -1): the same
    po_d, ts_d = step_response_metrics(t, -y, t_step=0.0, y_initial=0.0, y_final=-1.0)
    assert (po_d, ts_d) == pytest.approx((0.0, 1.0 + 0.48 / 0.49), rel=1e-12)


def test_settling_time_is_measured_from_t_step_and_never_negative():
    t = np.array([0.0, 1.0, 2.0, 3.0])
    y = np.array([1.0, 1.0, 1.0, 1.0])        # inside from the start of the window
    assert step_response_metrics(t, y, t_step=1.0, y_initial=0.0, y_final=1.0) == (0.0, 0.0)
    y = np.array([0.0, 0.0, 1.0, 1.5])        # last sample outside: never settles
    po, ts = step_response_metrics(t, y, t_step=0.0, y_initial=0.0, y_final=1.0)
    assert po == pytest.approx(50.0) and math.isnan(ts)


@pytest.mark.parametrize("band, ok", [(1e-9, True), (0.999999, True), (0.0, False),
                                      (1.0, False), (-1e-9, False), (1.000001, False)])
def test_settling_band_range_is_open_zero_one(band, ok):
    t = np.array([0.0, 1.0, 2.0])
    y = np.array([0.0, 1.0, 1.0])
    if ok:
        step_response_metrics(t, y, t_step=0.0, y_initial=0.0, y_final=1.0, band=band)
    else:
        with pytest.raises(ValueError, match="band"):
            step_response_metrics(t, y, t_step=0.0, y_initial=0.0, y_final=1.0, band=band)


# --------------------------------------------------------------------------------------------
# recovery time, peak, final value
# --------------------------------------------------------------------------------------------

TR = np.array([0.0, 1.0, 2.0, 2.5, 4.0, 5.0])
ER = np.array([5.0, -3.0, 0.5, -0.375, 0.25, 0.0])


def test_recovery_time_after_the_last_exit_from_t0():
    # t0 = 0.5 (between samples), threshold 0.25: the last sample above it in |e| is t = 2.5
    # (-0.375); t = 4 is exactly on it (inside).  Entry at the level -0.25:
    # 2.5 + 1.5 (-0.375 + 0.25) / (-0.375 - 0.25) = 2.8; recovery 2.8 - t0 = 2.3 s.
    # (from the first window sample: 1.8; first sample inside: 3.5; e instead of |e|:
    # last exit at t = 2 -> 2 + 0.5 * 0.25 / 0.875 - 0.5 = 1.64; the edge sample outside: 3.5)
    got = recovery_time(TR, ER, t0=0.5, threshold=0.25)
    assert got == pytest.approx(2.3, rel=1e-12), f"recovery time: {got!r} s, expected 2.3 s"
    # mirrored error: the same
    assert recovery_time(TR, -ER, t0=0.5, threshold=0.25) == pytest.approx(2.3, rel=1e-12)
    # a window ending before the recovery: never recovers -> nan; nothing above: 0
    assert math.isnan(recovery_time(TR, ER, t0=0.5, t1=2.5, threshold=0.25))
    assert recovery_time(TR, ER, t0=4.0, threshold=0.25) == 0.0


@pytest.mark.parametrize("threshold, ok", [(1e-9, True), (0.0, False), (-1e-9, False)])
def test_recovery_threshold_must_be_positive(threshold, ok):
    if ok:
        recovery_time(TR, ER, t0=0.0, threshold=threshold)
    else:
        with pytest.raises(ValueError, match="threshold"):
            recovery_time(TR, ER, t0=0.0, threshold=threshold)


def test_peak_abs_takes_the_magnitude_and_the_window():
    t = np.array([0.0, 1.0, 2.0, 3.0])
    e = np.array([1.0, -4.0, 3.0, 2.0])
    assert peak_abs(t, e) == 4.0, "peak_abs: max |e| is 4 (max e would be 3)"
    assert peak_abs(t, e, t0=1.5, t1=3.0) == 3.0
    assert peak_abs(t, e, t0=1.0 + 0.5e-9, t1=3.0) == 4.0   # inclusive, tolerance 1e-9 s
    assert peak_abs(t, e, t0=1.0 + 2e-9, t1=3.0) == 3.0


def test_final_value_is_the_trapezoidal_mean_over_the_window_samples():
    t = np.array([0.0, 1.0, 1.5, 4.0])
    v = np.array([0.0, 2.0, 4.0, 0.0])
    assert final_value(t, v) == 0.0, "final_value without a window: the last sample"
    # window 3 s: samples 1, 1.5, 4: (0.5 (2 + 4) / 2 + 2.5 (4 + 0) / 2) / 3 = 6.5 / 3
    # (sample mean 2, left sum 7 / 3)
    assert final_value(t, v, window=3.0) == pytest.approx(6.5 / 3, rel=1e-12)
    # window 2.8 s starts between samples: samples 1.5, 4: 5 / 2.5 = 2 (not 5 / 2.8)
    assert final_value(t, v, window=2.8) == pytest.approx(2.0, rel=1e-12)
    # the whole record is allowed (to within 1e-9 s), longer is not
    assert final_value(t, v, window=4.0 + 0.5e-9) == pytest.approx(
        (0.5 * 2 + 0.5 * 3 + 2.5 * 2) / 4.0, rel=1e-9)
    with pytest.raises(ValueError, match="window"):
        final_value(t, v, window=4.0 + 2e-9)
    for bad in (0.0, -1.0):
        with pytest.raises(ValueError, match="window"):
            final_value(t, v, window=bad)
