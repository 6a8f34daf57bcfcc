"""Time-domain performance metrics of sampled signals (NumPy only).

Used to score the Section V responses against the specifications of Section IV (percent
overshoot and 2 % settling time, Eq. 11-12) and to quantify tracking and disturbance recovery
(Section V-E: "a 4 s duration to recover back from the disturbance").  Every function takes a
strictly increasing time vector ``t`` (s) and a 1-D signal of the same length; windows
``[t0, t1]`` select the samples with ``t0 <= t <= t1`` (inclusive, tolerance 1e-9 s).  Where a
crossing time is reported it is linearly interpolated between the two samples that bracket it.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from sim._checks import real as _real

__all__ = [
    "StepMetrics",
    "step_response_metrics",
    "rms",
    "peak_abs",
    "recovery_time",
    "final_value",
]

_TIME_TOL = 1e-9


class StepMetrics(NamedTuple):
    """Result of :func:`step_response_metrics`.

    An immutable named tuple: unpack as ``po, ts = ...``.

    Attributes
    ----------
    overshoot_pct : float
        Percent overshoot (%), see :func:`step_response_metrics`.
    settling_time_s : float
        Settling time (s) after the step; ``nan`` when the response never settles.
    """

    overshoot_pct: float
    settling_time_s: float




def _series(t, y, yname="y"):
    try:
        tt = np.asarray(t, dtype=float)
        yy = np.asarray(y, dtype=float)
    except (TypeError, ValueError) as exc:
        raise TypeError(f"t, {yname}: expected numeric arrays") from exc
    if tt.ndim != 1 or tt.size < 2:
        raise ValueError(f"t: expected a 1-D array of at least 2 times, got shape {tt.shape}")
    if yy.shape != tt.shape:
        raise ValueError(f"{yname}: expected shape {tt.shape} (same as t), got {yy.shape}")
    if not np.all(np.isfinite(tt)):
        raise ValueError("t: must be finite")
    if not np.all(np.diff(tt) > 0):
        raise ValueError("t: must be strictly increasing")
    if not np.all(np.isfinite(yy)):
        raise ValueError(f"{yname}: must be finite")
    return tt, yy


def _window(tt, t0, t1, *, t0_name="t0", t1_name="t1"):
    lo = tt[0] if t0 is None else _real(t0_name, t0)
    hi = tt[-1] if t1 is None else _real(t1_name, t1)
    if not hi > lo:
        raise ValueError(f"{t1_name}: must be > {t0_name} = {lo!r}, got {hi!r}")
    mask = (tt >= lo - _TIME_TOL) & (tt <= hi + _TIME_TOL)
    idx = np.nonzero(mask)[0]
    if idx.size < 2:
        raise ValueError(f"{t0_name}, {t1_name}: window [{lo!r}, {hi!r}] holds {idx.size} "
                         f"sample(s), need at least 2 (t spans [{tt[0]!r}, {tt[-1]!r}])")
    return idx[0], idx[-1] + 1, lo


def _entry_time(tt, dev, bound):
    """Time after which ``|dev| <= bound`` for all remaining samples (nan if the last is out).

    Returns the interpolated crossing into the band after the last out-of-band sample, or
    ``tt[0]`` when every sample is inside.
    """
    out = np.nonzero(np.abs(dev) > bound)[0]
    if out.size == 0:
        return float(tt[0])
    i = out[-1]
    if i == tt.size - 1:
        return math.nan
    d0, d1 = dev[i], dev[i + 1]
    level = math.copysign(bound, d0)
    frac = (d0 - level) / (d0 - d1)
    return float(tt[i] + frac * (tt[i + 1] - tt[i]))


def step_response_metrics(t, y, *, t_step, y_initial, y_final, t_end=None,
                          band=0.02) -> StepMetrics:
    """Percent overshoot and settling time of a step response.

    With the step size ``Delta = y_final - y_initial`` (nonzero) and the samples in
    ``[t_step, t_end]``:

    * overshoot (%) = ``100 max(0, max(sgn(Delta) (y - y_final))) / |Delta|`` -- the largest
      excursion beyond ``y_final`` in the direction of the step (0 for a response that never
      passes ``y_final``).  Same definition as the ``Overshoot`` of ``control.step_info``.
    * settling time (s) = ``t_s - t_step`` where ``t_s`` is the time after which
      ``|y - y_final| <= band |Delta|`` holds up to ``t_end`` (linearly interpolated entry into
      the band after the last out-of-band sample); ``nan`` when the last sample in the window is
      still outside the band (never settles); ``0`` when all samples are inside.  With
      ``band = 0.02`` it is the 2 % settling time of Eq. 11 (``T_s ~ 4 / (zeta wn)``).

    Parameters
    ----------
    t, y : array_like (n,)
        Strictly increasing times (s) and the response.
    t_step : float
        Time of the step (s).
    y_initial, y_final : float
        Level before the step and the commanded final level (not estimated from ``y``).
    t_end : float, optional
        End of the evaluation window (default ``t[-1]``), e.g. the next square-wave edge.
    band : float
        Settling band as a fraction of ``|Delta|``, in (0, 1).

    Returns
    -------
    StepMetrics
        ``(overshoot_pct, settling_time_s)``.

    Raises
    ------
    TypeError
        When ``t`` or ``y`` is not numeric, or a scalar argument is not a real number.
    ValueError
        When ``t`` is not a finite, strictly increasing 1-D array of at least 2 samples, ``y``
        has another shape or is not finite, ``y_final == y_initial`` (zero step), ``band`` is
        not in (0, 1), ``t_end <= t_step``, or the window holds fewer than 2 samples.

    Notes
    -----
    Scores the Section V responses against the specifications of Section IV (percent
    overshoot and 2 % settling time, Eq. 11; poles of Eq. 12).  ``y`` and the levels share one unit
    (radians for angles inside the simulation); the overshoot is unit-free, so the
    degrees-or-radians choice does not change it.  The window is inclusive with a 1e-9 s
    tolerance.
    """
    tt, yy = _series(t, y)
    yi = _real("y_initial", y_initial)
    yf = _real("y_final", y_final)
    delta = yf - yi
    if delta == 0.0:
        raise ValueError(f"y_final: must differ from y_initial = {yi!r} (zero step)")
    b = _real("band", band)
    if not 0.0 < b < 1.0:
        raise ValueError(f"band: must be in (0, 1), got {band!r}")
    i0, i1, ts0 = _window(tt, t_step, t_end, t0_name="t_step", t1_name="t_end")
    tw, yw = tt[i0:i1], yy[i0:i1]
    excursion = np.max(math.copysign(1.0, delta) * (yw - yf))
    overshoot = 100.0 * max(0.0, float(excursion)) / abs(delta)
    entry = _entry_time(tw, yw - yf, b * abs(delta))
    settling = entry - ts0 if math.isfinite(entry) else math.nan
    return StepMetrics(overshoot, max(0.0, settling) if math.isfinite(settling) else math.nan)


def rms(t, e, *, t0=None, t1=None) -> float:
    """Root mean square over ``[t0, t1]``: ``sqrt(trapz(e^2, t) / (t_b - t_a))``.

    Time-weighted (trapezoidal rule over the samples ``t_a..t_b`` inside the window, so a
    non-uniform grid is handled); on a uniform grid it differs from the sample RMS only by the
    end-point weights.  Defaults: the whole record.

    Parameters
    ----------
    t, e : array_like (n,)
        Strictly increasing times (s) and the signal (e.g. the tracking error ``e = y - y_m``).
    t0, t1 : float, optional
        Window bounds (s), inclusive (tolerance 1e-9 s); default ``t[0]`` and ``t[-1]``.

    Returns
    -------
    float
        The RMS, in the unit of ``e`` (radians for angles inside the simulation).

    Raises
    ------
    TypeError
        When ``t`` or ``e`` is not numeric, or ``t0`` / ``t1`` is not a real number.
    ValueError
        When ``t`` / ``e`` are not finite 1-D arrays of the same shape with ``t`` strictly
        increasing, ``t1 <= t0``, or the window holds fewer than 2 samples.
    """
    tt, ee = _series(t, e, "e")
    i0, i1, _ = _window(tt, t0, t1)
    tw, ew = tt[i0:i1], ee[i0:i1]
    sq = ew * ew
    integral = float(np.sum(0.5 * (sq[1:] + sq[:-1]) * np.diff(tw)))
    return math.sqrt(integral / float(tw[-1] - tw[0]))


def peak_abs(t, e, *, t0=None, t1=None) -> float:
    """Largest ``|e|`` over the samples in ``[t0, t1]`` (defaults: the whole record).

    Parameters
    ----------
    t, e : array_like (n,)
        Strictly increasing times (s) and the signal.
    t0, t1 : float, optional
        Window bounds (s), inclusive (tolerance 1e-9 s); default ``t[0]`` and ``t[-1]``.

    Returns
    -------
    float
        ``max |e|`` on the window, in the unit of ``e``.

    Raises
    ------
    TypeError
        When ``t`` or ``e`` is not numeric, or ``t0`` / ``t1`` is not a real number.
    ValueError
        When ``t`` / ``e`` are not finite 1-D arrays of the same shape with ``t`` strictly
        increasing, ``t1 <= t0``, or the window holds fewer than 2 samples.
    """
    tt, ee = _series(t, e, "e")
    i0, i1, _ = _window(tt, t0, t1)
    return float(np.max(np.abs(ee[i0:i1])))


def recovery_time(t, e, *, t0, t1=None, threshold) -> float:
    """Time from ``t0`` until ``|e|`` stays at or below ``threshold`` up to ``t1``.

    ``t_r - t0`` where ``t_r`` is the (interpolated) time after the last sample in
    ``[t0, t1]`` with ``|e| > threshold``; ``0`` if no such sample; ``nan`` when the last
    sample of the window is still above the threshold (never recovers).

    Parameters
    ----------
    t, e : array_like (n,)
        Strictly increasing times (s) and the signal (e.g. the tracking error ``e = y - y_m``).
    t0 : float
        Start of the window (s), e.g. the disturbance time.
    t1 : float, optional
        End of the window (s), inclusive; default ``t[-1]``.
    threshold : float
        Band on ``|e|``, > 0, in the unit of ``e``.

    Returns
    -------
    float
        Recovery time (s) after ``t0``; ``0`` or ``nan`` as above.

    Raises
    ------
    TypeError
        When ``t`` or ``e`` is not numeric, or a scalar argument is not a real number.
    ValueError
        When ``t`` / ``e`` are not finite 1-D arrays of the same shape with ``t`` strictly
        increasing, ``threshold <= 0``, ``t1 <= t0``, or the window holds fewer than 2 samples.

    Notes
    -----
    Example: Section V-E ("a 4 s duration to recover back from the disturbance"),
    disturbance at ``t0 = 30`` s, ``threshold`` = an error band in radians.
    """
    tt, ee = _series(t, e, "e")
    thr = _real("threshold", threshold, positive=True)
    i0, i1, lo = _window(tt, t0, t1)
    entry = _entry_time(tt[i0:i1], ee[i0:i1], thr)
    return max(0.0, entry - lo) if math.isfinite(entry) else math.nan


def final_value(t, v, *, window=None) -> float:
    """Final value of a signal.

    The last sample (``window=None``) or the mean of ``v`` over the samples in the last
    ``window`` seconds, ``t >= t[-1] - window`` (time-weighted, trapezoidal).

    Parameters
    ----------
    t, v : array_like (n,)
        Strictly increasing times (s) and the signal.
    window : float, optional
        Length (s) of the averaging window at the end of the record, > 0 and at most the
        record length; default: no averaging (the last sample).

    Returns
    -------
    float
        The final value, in the unit of ``v``.

    Raises
    ------
    TypeError
        When ``t`` or ``v`` is not numeric, or ``window`` is not a real number.
    ValueError
        When ``t`` / ``v`` are not finite 1-D arrays of the same shape with ``t`` strictly
        increasing, ``window <= 0``, ``window`` is longer than the record, or the window holds
        fewer than 2 samples.
    """
    tt, vv = _series(t, v, "v")
    if window is None:
        return float(vv[-1])
    w = _real("window", window, positive=True)
    if w > tt[-1] - tt[0] + _TIME_TOL:
        raise ValueError(f"window: longer than the record ({tt[-1] - tt[0]!r} s), got {window!r}")
    i0, i1, _ = _window(tt, tt[-1] - w, None, t0_name="window", t1_name="t[-1]")
    tw, vw = tt[i0:i1], vv[i0:i1]
    return float(np.sum(0.5 * (vw[1:] + vw[:-1]) * np.diff(tw)) / (tw[-1] - tw[0]))
