"""Test signals on a time grid: square-wave reference, steps, and a drift-free time grid.

Section V of the paper drives every axis with a square wave of amplitude 5 deg and period 20 s
(starting high: interpretation I1 of ``hover-design errata``) and, in Section V-E, adds a 1 N m step on the
pitch torque at t = 30 s.  All functions are NumPy-vectorized and take times in seconds; the
values are in whatever unit the caller passes (radians for angles inside the simulation).

Edges are decided with a small tolerance so that grid times computed as ``i * dt`` that land a
few ulps before an edge (``10 - 1e-15``) count as being at the edge: a square wave switches, and
a step turns on, exactly at the grid sample nearest to the nominal edge time.
"""

from __future__ import annotations

import numpy as np

from sim._checks import ArgumentError, ArgumentTypeError
from sim._checks import real as _real

__all__ = ["square_wave", "step", "time_grid", "step_count", "row_stride", "decimated_rows"]

#: Edge tolerance, relative to the time scale of the edge (half period, or max(1, |t0|)).
_EDGE_TOL = 1e-9




def _times(t):
    try:
        arr = np.asarray(t, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ArgumentTypeError(f"t: expected a number or an array of numbers, got "
                        f"{type(t).__name__}") from exc
    if not np.all(np.isfinite(arr)):
        raise ArgumentError("t: must be finite")
    return arr


def square_wave(t, *, amplitude, period, start_high=True, offset=0.0):
    """Square wave ``offset + A`` on the first half period, then ``offset - A``, and so on.

    ``y(t) = offset + A sgn`` with ``sgn = +1`` for ``floor(2 t / period)`` even (``-1`` when
    odd); ``start_high=False`` flips the sign.  Half-open intervals ``[k T/2, (k+1) T/2)``
    (edge tolerance ``1e-9`` half periods), periodic extension for ``t < 0``.

    Parameters
    ----------
    t : float or array_like
        Time(s) (s).
    amplitude : float
        ``A`` (e.g. ``math.radians(5)``; may be negative or zero).
    period : float
        Full period (s), > 0 (paper: 20 s).
    start_high : bool
        Start at ``offset + A`` (default) or ``offset - A``.
    offset : float
        Constant level added to the wave (not a time shift).

    Returns
    -------
    float or ndarray
        Same shape as ``t`` (a float for scalar ``t``).

    Raises
    ------
    TypeError
        When ``t`` is not numeric, ``amplitude`` / ``period`` / ``offset`` is not a real
        number, or ``start_high`` is not a bool.
    ValueError
        When ``t`` or a scalar argument is not finite, or ``period <= 0``.

    Notes
    -----
    Section V drives every axis with this wave, amplitude 5 deg (passed in radians:
    ``math.radians(5)``) and period 20 s, starting high (interpretation I1).
    The value is in the unit of ``amplitude`` and ``offset``.
    """
    tt = _times(t)
    a = _real("amplitude", amplitude)
    half = _real("period", period, positive=True) / 2.0
    off = _real("offset", offset)
    if not isinstance(start_high, (bool, np.bool_)):
        raise ArgumentTypeError(f"start_high: expected bool, got {type(start_high).__name__}")
    k = np.floor(tt / half + _EDGE_TOL)
    sgn = np.where(np.mod(k, 2.0) == 0.0, 1.0, -1.0)
    if not start_high:
        sgn = -sgn
    y = off + a * sgn
    return float(y) if np.ndim(t) == 0 else y


def step(t, *, t0, value):
    """Step ``0`` for ``t < t0`` and ``value`` for ``t >= t0`` (tolerance 1e-9 max(1, |t0|)).

    Parameters
    ----------
    t : float or array_like (n,)
        Time(s) (s).
    t0 : float
        Step time (s) (paper Section V-E: 30 s).
    value : float or array_like (m,)
        Step value; a vector gives one column per entry (e.g. ``[1, 0, 0]`` N m on
        ``tau_wx, tau_wy, tau_wz``).

    Returns
    -------
    float or ndarray
        Shape of ``t`` for a scalar ``value``; ``t.shape + (m,)`` for a vector ``value``.

    Raises
    ------
    TypeError
        When ``t`` or ``value`` is not numeric, or ``t0`` is not a real number.
    ValueError
        When ``t``, ``t0`` or ``value`` is not finite, or ``value`` has more than one dimension.

    Notes
    -----
    Section V-E adds a 1 N m step on the pitch torque at t = 30 s; per-axis vectors are in
    the order pitch, roll, yaw.
    """
    tt = _times(t)
    t0 = _real("t0", t0)
    try:
        v = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ArgumentTypeError(f"value: expected a number or a vector, got "
                        f"{type(value).__name__}") from exc
    if v.ndim > 1:
        raise ArgumentError(f"value: expected a scalar or a 1-D vector, got shape {v.shape}")
    if not np.all(np.isfinite(v)):
        raise ArgumentError("value: must be finite")
    on = tt >= t0 - _EDGE_TOL * max(1.0, abs(t0))
    if v.ndim == 0:
        y = np.where(on, float(v), 0.0)
        return float(y) if np.ndim(t) == 0 else y
    return np.where(on[..., None], v, 0.0)


def step_count(duration, dt) -> int:
    """Number of steps ``N = duration / dt``; ``duration`` must be an integer multiple of ``dt``.

    Parameters
    ----------
    duration : float
        Length of the run (s), > 0.
    dt : float
        Step (s), > 0.

    Returns
    -------
    int
        ``N >= 1``.

    Raises
    ------
    sim._checks.ArgumentTypeError
        When ``duration`` or ``dt`` is not a real number (a :class:`TypeError`).
    sim._checks.ArgumentError
        When ``duration`` or ``dt`` is not finite or not > 0, and ``'duration: ...'`` when
        ``|duration / dt - N| > 1e-9 max(1, N)`` (or ``N < 1``) (a :class:`ValueError`).
    """
    duration = _real("duration", duration, positive=True)
    dt = _real("dt", dt, positive=True)
    ratio = duration / dt
    n = int(round(ratio))
    if n < 1 or abs(ratio - n) > 1e-9 * max(1.0, ratio):
        raise ArgumentError(f"duration: must be a positive integer multiple of dt = {dt!r}, got "
                         f"{duration!r} (ratio {ratio!r})")
    return n


def time_grid(duration, dt) -> np.ndarray:
    """Uniform grid ``t_i = i dt``, ``i = 0..N``, ``N = step_count(duration, dt)``.

    Each time is one multiplication (no accumulated drift); ``t[-1]`` equals ``duration`` to
    within one rounding.  This is the grid :func:`sim.engine.simulate` uses.

    Parameters
    ----------
    duration : float
        Length of the run (s), > 0, an integer multiple of ``dt``.
    dt : float
        Step (s), > 0.

    Returns
    -------
    ndarray (N + 1,)
        Times (s), ``t[0] = 0``.

    Raises
    ------
    TypeError, ValueError
        As :func:`step_count`.
    """
    n = step_count(duration, dt)
    return np.arange(n + 1) * float(dt)


def row_stride(dt: float, rate_hz: float | None) -> int:
    """Plant steps between kept rows for at most ``rate_hz`` rows per second (1 when ``None``)."""
    return 1 if rate_hz is None else max(1, int(round(1.0 / (rate_hz * dt))))


def decimated_rows(n: int, dt: float, rate_hz: float | None) -> np.ndarray:
    """Row indices keeping at most ``rate_hz`` rows per second (all rows when ``None``).

    Every ``row_stride``-th row and always the last: the rule of ``record_every`` and of the
    trajectory files (:mod:`sim.output.trajectory_files`).
    """
    if rate_hz is None:
        return np.arange(n)
    stride = row_stride(dt, rate_hz)
    return np.unique(np.concatenate([np.arange(0, n, stride), [n - 1]]))
