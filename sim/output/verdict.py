"""What "stable" means, once: bounded *and* tracking (every report table, the rig table,
``metrics.json``, the robustness map).

A scenario run is **stable** when

1. it is **bounded**: it ran to the end without a :class:`sim.engine.DivergenceError` (every
   angle within ``simulation.max_angle_deg``, every torque within ``max_torque_nm``, every
   value finite), and
2. every axis **tracks**: the RMS of the tracking error ``e = y - y_m`` over the last full
   reference period (``rms_error_deg`` of :mod:`sim.output.evaluate`; the STR at its sampling
   instants) is at most :data:`TRACKING_BOUND_DEG`.

An axis that does not track is **lost at** ``t`` (``lost_at_s``) when ``|e|`` stays above the
bound from ``t`` to the end of the run, for at least half a reference period (a whole phase of
the square wave without coming back; ``t`` linearly interpolated between the last sample
inside the bound and the first outside); an axis whose error dips back inside the bound now
and then does not track but is not lost (its RMS says by how much).

The bound, 3 deg, is 30 % of the paper's 10 deg reference step: a loop within it follows the
square wave (a lost axis sits tens of degrees off; issue 20's "every adaptive controller
tracks": last-period RMS <= 3 deg).  Units: degrees and seconds.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Mapping

import numpy as np

__all__ = [
    "TRACKING_BOUND_DEG",
    "AxisVerdict",
    "ScenarioVerdict",
    "lost_at",
    "tracks",
    "scenario_verdict",
    "verdicts_json",
]

#: Largest last-period RMS tracking error (deg) of an axis that tracks.
TRACKING_BOUND_DEG = 3.0

_AXES = ("pitch", "roll", "yaw")


def tracks(rms_error_deg: float, bound_deg: float = TRACKING_BOUND_DEG) -> float:
    """1.0 when ``rms_error_deg <= bound_deg``, 0.0 when above, nan when not measurable."""
    if rms_error_deg is None or math.isnan(rms_error_deg):
        return math.nan
    return 1.0 if rms_error_deg <= bound_deg else 0.0


def lost_at(t, e, bound: float, *, min_duration: float = 0.0) -> float:
    """Time from which ``|e| > bound`` holds up to the last sample (nan when the last sample is
    inside the bound, or when that stretch is shorter than ``min_duration``; ``t[0]`` when no
    sample is inside).

    Parameters
    ----------
    t, e : array_like (n,)
        Increasing times (s) and the error, in the unit of ``bound``.
    bound : float
        > 0.
    min_duration : float, keyword-only
        Shortest stretch (s) that counts as lost (e.g. half a reference period).

    Returns
    -------
    float
        The crossing, linearly interpolated between the last sample with ``|e| <= bound`` and
        the next one.
    """
    tt = np.asarray(t, float).ravel()
    ee = np.asarray(e, float).ravel()
    if tt.size == 0 or tt.shape != ee.shape:
        raise ValueError(f"t, e: expected two 1-D arrays of one length, got {tt.shape}, "
                         f"{ee.shape}")
    if not bound > 0:
        raise ValueError(f"bound: expected > 0, got {bound!r}")
    inside = np.nonzero(~(np.abs(ee) > bound))[0]      # nan counts as outside
    if inside.size and inside[-1] == tt.size - 1:
        return math.nan
    if inside.size == 0:
        start = float(tt[0])
    else:
        i = int(inside[-1])
        e0, e1 = ee[i], ee[i + 1]
        if not math.isfinite(e1) or e1 == e0:
            start = float(tt[i + 1])
        else:
            level = math.copysign(bound, e1)
            frac = min(1.0, max(0.0, (level - e0) / (e1 - e0)))
            start = float(tt[i] + frac * (tt[i + 1] - tt[i]))
    return start if tt[-1] - start >= min_duration else math.nan


@dataclass(frozen=True)
class AxisVerdict:
    """One axis: does it track, and since when is it lost (nan: not lost)."""

    axis: str
    rms_error_deg: float
    tracks: float
    lost_at_s: float

    @property
    def text(self) -> str:
        """``''`` when it tracks, else ``lost pitch at t = ... s (...)`` or ``pitch does not
        track (...)``."""
        if self.tracks != 0.0:
            return ""
        why = f"RMS {self.rms_error_deg:.3g} > {TRACKING_BOUND_DEG:g} deg"
        if math.isfinite(self.lost_at_s):
            return f"lost {self.axis} at t = {self.lost_at_s:.2f} s ({why})"
        return f"{self.axis} does not track ({why})"


@dataclass(frozen=True)
class ScenarioVerdict:
    """Bounded and tracking, per scenario (see the module docstring).

    Attributes
    ----------
    name : str
    bounded : bool
        Ran to the end without divergence (False also when it could not be run).
    axes : tuple of AxisVerdict
        Empty when the run diverged or failed.
    diverged, failed : str
        The divergence message (time, signal, axis) or why it could not be run; ``''``.
    """

    name: str
    bounded: bool
    axes: tuple = ()
    diverged: str = ""
    failed: str = ""

    @property
    def stable(self) -> bool:
        """Bounded and no axis that fails to track (a not-measurable axis is not judged)."""
        return self.bounded and all(a.tracks != 0.0 for a in self.axes)

    @property
    def text(self) -> str:
        """``yes``, or ``no: <why>`` (divergence, lost axes, axes that do not track)."""
        if self.failed:
            return f"not run: {self.failed}"
        if self.diverged:
            return f"no: {self.diverged}"
        bad = [a.text for a in self.axes if a.text]
        return "yes" if not bad else "no: " + "; ".join(bad)

    def to_dict(self) -> dict:
        """JSON-ready; not measurable (nan) is the string ``"nan"``, as everywhere in
        ``metrics.json``."""
        def num(v):
            return "nan" if v is None or not math.isfinite(v) else float(v)

        return {"stable": self.stable, "bounded": self.bounded, "text": self.text,
                "axes": {a.axis: {"tracks": "nan" if math.isnan(a.tracks) else bool(a.tracks),
                                  "rms_error_deg": num(a.rms_error_deg),
                                  "lost_at_s": num(a.lost_at_s)} for a in self.axes}}


def scenario_verdict(name: str, metrics: Mapping | None, *, diverged: str | None = None,
                     failed: str | None = None) -> ScenarioVerdict:
    """The verdict of one scenario from its metrics (``{axis: {metric: float}}``, with
    ``rms_error_deg`` and ``lost_at_s``) or its divergence / failure message."""
    if failed:
        return ScenarioVerdict(name, False, failed=str(failed))
    if diverged:
        return ScenarioVerdict(name, False, diverged=str(diverged))
    axes = []
    for axis in (a for a in _AXES if a in (metrics or {})):
        m = metrics[axis]
        rms = float(m.get("rms_error_deg", math.nan))
        axes.append(AxisVerdict(axis, rms, tracks(rms), float(m.get("lost_at_s", math.nan))))
    return ScenarioVerdict(name, True, tuple(axes))


def verdicts_json(verdicts) -> dict:
    """``{'tracking_bound_deg': 3.0, 'rule': ..., 'scenarios': {name: verdict dict}}``."""
    return {"tracking_bound_deg": TRACKING_BOUND_DEG,
            "rule": ("stable = bounded (no divergence) and every axis' last-period RMS "
                     f"tracking error <= {TRACKING_BOUND_DEG:g} deg; lost at = the time from "
                     "which |e| stays above the bound"),
            "scenarios": {v.name: v.to_dict() for v in verdicts}}
