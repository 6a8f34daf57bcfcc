"""Windowed measures on arrays prepared once: the fast paths of :mod:`sim.output.evaluate`.

:mod:`sim.output.metrics` validates its inputs and slices its window on every call; a scenario
measures many windows of the same few signals.  Here the checks (a finite, strictly increasing
grid; a finite signal), ``|v|`` and the trapezoid terms of ``v^2`` are computed once per signal
and every window is an index slice of them: the same floats, combined in the same order, as
the per-window functions (``tests/metrics_oracle.py`` keeps the per-window implementation and
``tests/test_metrics_fast.py`` compares them to the bit).  Windows follow
:mod:`sim.output.metrics`' rule: ``t0 <= t <= t1`` with a 1e-9 s tolerance, at least 2 samples.

The reversal count (:func:`reversals`) follows the running extremum since the last turn over
windows of doubling length instead of stepping a state machine per sample.
"""

from __future__ import annotations

import math

import numpy as np

from sim.output import metrics as _m

__all__ = ["Series", "step_metrics", "interp_near", "reversals", "first_hit", "grid_ok"]

_NAN = math.nan
_TOL = 1e-9


def first_hit(v, start: int, test) -> int:
    """First index ``i >= start`` with ``test(v[a:b], a)`` true at ``i - a``, scanning windows
    that double in length (2048, 4096, ...): work proportional to the distance scanned."""
    n, a, length = v.size, start, 2048
    while a < n:
        b = min(n, a + length)
        cond = test(v[a:b], a)
        i = int(np.argmax(cond))            # the first True (bool argmax stops there)
        if cond[i]:
            return a + i
        a, length = b, 2 * length
    return -1


def reversals(v, hysteresis: float) -> int:
    """Number of direction reversals of ``v`` larger than ``hysteresis`` (zigzag count).

    Only the first sample, the turns of the slope and the last can change the count (the
    extrema pre-filter); a short list of them is stepped through, a long one (noise) is
    scanned with running extrema.  The direction is unknown until ``v`` leaves ``v[0]`` by
    more than ``hysteresis`` (rising if above); rising, the running maximum since the last
    turn is followed and a sample more than ``hysteresis`` below it is a reversal (falling
    from there, with the running minimum); nan samples change nothing.  The scan finds each
    stretch between turns with running extrema over windows (``numpy.fmax.accumulate``: the
    same comparisons as a per-sample state
    machine, which ``tests/metrics_oracle.py`` keeps).
    """
    v = np.asarray(v, dtype=float)
    if v.size < 3 or not hysteresis > 0:
        return 0
    if not np.all(np.isfinite(v)):
        return _windowed_reversals(v, float(hysteresis))
    # only the first sample, the slope turns and the last can change the state: a smooth
    # signal has few (a per-turn loop), a noisy one many (the windowed scan over them)
    dv = np.diff(v)
    nz = np.flatnonzero(dv)
    if nz.size == 0:
        return 0
    sg = np.sign(dv[nz])
    turn = nz[1:][sg[1:] != sg[:-1]]      # 0 < turn <= v.size - 2: sorted and distinct
    w = v[np.concatenate(([0], turn, [v.size - 1]))]
    if w.size > 256:
        return _windowed_reversals(w, float(hysteresis))
    return _stepped_reversals(w.tolist(), float(hysteresis))


def _stepped_reversals(x: list, h: float) -> int:
    """The per-sample state machine of :func:`reversals` over a short list."""
    count, direction, ref = 0, 0, x[0]
    ext = ref
    for xi in x[1:]:
        if direction == 0:
            if xi - ref > h:
                direction, ext = 1, xi
            elif ref - xi > h:
                direction, ext = -1, xi
        elif direction == 1:
            if xi > ext:
                ext = xi
            elif ext - xi > h:
                count, direction, ext = count + 1, -1, xi
        else:
            if xi < ext:
                ext = xi
            elif xi - ext > h:
                count, direction, ext = count + 1, 1, xi
    return count


def _windowed_reversals(v: np.ndarray, h: float) -> int:
    """:func:`reversals` by running extrema over windows (any length, nan allowed)."""
    ref = float(v[0])
    k = first_hit(v, 1, lambda seg, a: (seg - ref > h) | (ref - seg > h))
    if k < 0:
        return 0
    direction, count = (1 if v[k] - ref > h else -1), 0
    while True:
        state = {"ext": float(v[k])}

        def test(seg, a, rising=direction == 1, state=state):
            acc = np.fmax.accumulate(seg) if rising else np.fmin.accumulate(seg)
            ext = np.fmax(acc, state["ext"]) if rising else np.fmin(acc, state["ext"])
            state["ext"] = float(ext[-1])
            return (ext - seg > h) if rising else (seg - ext > h)

        k = first_hit(v, k + 1, test)
        if k < 0:
            return count
        count, direction = count + 1, -direction


class Series:
    """One error (or any) signal on its time grid with what every window of it needs, computed
    once: ``|v|`` and the trapezoid terms of ``v^2`` (the windowed RMS is then a sum over a
    slice; the same floats, summed in the same order, as :func:`sim.output.metrics.rms` on
    the window)."""

    __slots__ = ("t", "v", "abs", "ok", "_trap", "_shared")

    def __init__(self, t, v, t_ok: bool, shared=None):
        self._shared = {} if shared is None else shared
        self.t = t
        self.v = v
        self.abs = np.abs(v)
        # what sim.output.metrics validates on every call: t strictly increasing and
        # finite, v finite (else its ValueError, i.e. nan here)
        self.ok = t_ok and bool(np.all(np.isfinite(v)))
        self._trap = None

    def window(self, t0, t1):
        """``(i0, i1)`` of the samples in ``[t0, t1]`` (inclusive, 1e-9 s), or None when it
        holds fewer than 2 (or ``t1 <= t0``): :func:`sim.output.metrics`' rule."""
        if not (self.ok and t1 > t0):
            return None
        i0 = int(np.searchsorted(self.t, t0 - _TOL, side="left"))
        i1 = int(np.searchsorted(self.t, t1 + _TOL, side="right"))
        return (i0, i1) if i1 - i0 >= 2 else None

    def rms(self, t0, t1) -> float:
        """:func:`sim.output.metrics.rms` on ``[t0, t1]`` (nan when not measurable)."""
        w = self.window(t0, t1)
        if w is None:
            return _NAN
        if self._trap is None:
            sq = self.v * self.v
            dt = self._shared.get(("diff", self.t.size))      # one grid per call
            if dt is None:
                dt = self._shared[("diff", self.t.size)] = np.diff(self.t)
            self._trap = 0.5 * (sq[1:] + sq[:-1]) * dt
        i0, i1 = w
        integral = float(np.sum(self._trap[i0:i1 - 1]))
        return math.sqrt(integral / float(self.t[i1 - 1] - self.t[i0]))

    def peak(self, t0, t1) -> float:
        """:func:`sim.output.metrics.peak_abs` on ``[t0, t1]`` (nan when not measurable)."""
        w = self.window(t0, t1)
        return _NAN if w is None else float(np.max(self.abs[w[0]:w[1]]))

    def recovery(self, t0, t1, threshold) -> float:
        """:func:`sim.output.metrics.recovery_time` on ``[t0, t1]`` (nan: not measurable or
        never recovered)."""
        w = self.window(t0, t1)
        if w is None:
            return _NAN
        i0, i1 = w
        entry = _m._entry_time(self.t[i0:i1], self.v[i0:i1], threshold)
        return max(0.0, entry - t0) if math.isfinite(entry) else math.nan


def step_metrics(t, y, ts, y0, y1, t1, t_ok, *, band: float):
    """:func:`sim.output.metrics.step_response_metrics` with the settling ``band``
    (``y1 != y0``; ``t_ok``: ``t`` already checked finite and strictly increasing)."""
    if not t_ok:
        raise ValueError("t: must be finite and strictly increasing")
    if not np.all(np.isfinite(y)):
        raise ValueError("y: must be finite")
    delta = y1 - y0
    i0 = int(np.searchsorted(t, ts - _TOL, side="left"))
    i1 = int(np.searchsorted(t, t1 + _TOL, side="right"))
    if not t1 > ts or i1 - i0 < 2:
        raise ValueError(f"t_step, t_end: window [{ts!r}, {t1!r}] holds {i1 - i0} sample(s), "
                         "need at least 2")
    tw, yw = t[i0:i1], y[i0:i1]
    excursion = np.max(math.copysign(1.0, delta) * (yw - y1))
    overshoot = 100.0 * max(0.0, float(excursion)) / abs(delta)
    entry = _m._entry_time(tw, yw - y1, band * abs(delta))
    settling = entry - ts if math.isfinite(entry) else math.nan
    return overshoot, max(0.0, settling) if math.isfinite(settling) else math.nan


def interp_near(t, v, t0, *, of=None) -> float:
    """``numpy.interp(t0, t, v)`` computed on the few samples around ``t0`` (the same
    bracketing pair, the same formula: the same float, without converting all of ``v``);
    ``of``: interpolate ``of(v)`` instead, applied to those samples only (an elementwise
    function, e.g. ``numpy.sqrt``)."""
    k = int(np.searchsorted(t, t0))
    lo, hi = max(0, k - 2), min(t.size, k + 2)
    w = v[lo:hi] if of is None else of(v[lo:hi])
    return float(np.interp(t0, t[lo:hi], w))


def grid_ok(t) -> bool:
    """``t`` finite and strictly increasing (:func:`sim.output.metrics`' check)."""
    return t.size >= 2 and bool(np.all(np.isfinite(t))) and bool(np.all(np.diff(t) > 0))
