"""Proportional state feedback (Section IV-A, Eq. 11-19): parameter section and numeric design.

``u = N u_c - K x``, ``x = [angle, rate]`` (sign convention of Eq. 14).  ``(zeta, wn)`` follow
from PO and Ts (Eq. 11 with its minus sign restored, erratum E1; Ts = 4 / (zeta wn)), ``K``
places the poles of the design plant ``1/(I s^2)`` at ``-zeta wn +/- j wn sqrt(1 - zeta^2)``
(Eq. 12-19) and ``N = k1`` gives unity static gain.

With ``gains = "robust"`` the gains come instead from the LMI design of :mod:`design.robust`
(section ``[robust]``): one ``K`` per axis whose poles meet the specs for every inertia of an
interval; ``N = k1`` as before, so the law and the simulated loop are the same.
"""

from __future__ import annotations

from dataclasses import dataclass

from design.designs._base import AxisDesign, Design, informational, number, structural
from design.schema import AXES, PO, SETTLING_S, TRIPLE_INERTIA, choice
from generated import proportional as _gprop
from generated import specs as _gspecs

__all__ = ["SECTION", "Params", "ProportionalDesign", "design", "true_values", "control_period"]

#: Where the gains come from: Eq. 14-19 on the design inertia, or the LMIs of design.robust.
GAIN_SOURCES = ("formula", "robust")

#: Parameter section ``[proportional]``.
SECTION = {"po_pct": PO, "ts_s": SETTLING_S, "design_inertia": TRIPLE_INERTIA,
           "gains": choice(*GAIN_SOURCES)}


@dataclass(frozen=True)
class Params:
    """``[proportional]``: specs, the inertias the gains are designed on, the gains' source
    (``"formula"``: Eq. 14-19; ``"robust"``: :mod:`design.robust` on ``[robust]``)."""

    po_pct: float
    ts_s: float
    design_inertia: tuple[float, float, float]
    gains: str = "formula"


@dataclass(frozen=True)
class ProportionalDesign(AxisDesign):
    """Proportional design of one axis: ``u = N u_c - K x``.

    Attributes
    ----------
    po_pct, ts_s, inertia, zeta, wn : float
        Specs, design inertia and the damping / natural frequency they give (informational);
        with robust gains, the ``[robust]`` specs, and ``inertia`` the nominal design inertia
        (which the robust gains do not use).
    gains : str
        ``"formula"`` or ``"robust"`` (informational).
    inertia_interval : tuple of 2 floats
        Inertias the region is guaranteed on: ``(inertia, inertia)`` for the formula,
        ``[robust]``'s interval for the LMI design (informational).
    decay_rate, min_damping : float
        Worst case over ``inertia_interval`` of ``-Re s`` (1/s) and of ``-Re s / |s|`` of the
        closed-loop poles (informational).
    K : tuple of 2 floats
        ``(k1, k2)`` on ``(angle, rate)`` (run-time parameter).
    N : float
        Reference gain (run-time parameter).
    dt : float
        Control period (s).
    """

    po_pct: float = informational()
    ts_s: float = informational()
    inertia: float = informational()
    zeta: float = informational()
    wn: float = informational()
    gains: str = informational()
    inertia_interval: tuple = informational()
    decay_rate: float = informational()
    min_damping: float = informational()
    K: tuple = number()
    N: float = number()
    dt: float = structural()


def design(params) -> Design:
    """Gains of Eq. 14-19 for ``params.proportional`` on each axis's design inertia, or, with
    ``gains = "robust"``, the LMI gains of :func:`design.robust.robust_gains` (``N = k1``).

    Raises
    ------
    design.parameters.ConfigError
        Robust gains whose ``[robust]`` requirements cannot all be met (one line per axis,
        naming the requirement and the closest feasible value).
    """
    p = params.proportional
    if p.gains == "robust":
        return _robust_design(params)
    zeta, wn = (float(v) for v in _gspecs.second_order(p.po_pct, p.ts_s))
    axes = []
    for i, axis in enumerate(AXES):
        k1, k2, n = (float(v) for v in _gprop.gains(p.design_inertia[i], zeta, wn))
        axes.append(ProportionalDesign(axis=axis, po_pct=p.po_pct, ts_s=p.ts_s,
                                       inertia=p.design_inertia[i], zeta=zeta, wn=wn,
                                       gains="formula",
                                       inertia_interval=(p.design_inertia[i],) * 2,
                                       decay_rate=zeta * wn, min_damping=zeta,
                                       K=(k1, k2), N=n, dt=1.0 / params.simulation.rate_hz))
    return Design("proportional", tuple(axes), params.source)


def _robust_design(params) -> Design:
    from design.parameters import ConfigError
    from design.robust import RobustInfeasibleError, robust_gains

    try:
        solved = robust_gains(params)
    except RobustInfeasibleError as exc:
        raise ConfigError(exc.problems, source=params.source) from None
    r = params.robust
    zeta, wn = (float(v) for v in _gspecs.second_order(r.po_pct, r.ts_s))
    axes = []
    for i, axis in enumerate(AXES):
        g = solved[axis]
        axes.append(ProportionalDesign(axis=axis, po_pct=r.po_pct, ts_s=r.ts_s,
                                       inertia=params.proportional.design_inertia[i],
                                       zeta=zeta, wn=wn, gains="robust",
                                       inertia_interval=(r.inertia_min[i], r.inertia_max[i]),
                                       decay_rate=g.worst_case.decay_rate,
                                       min_damping=g.worst_case.min_damping,
                                       K=g.K, N=g.N, dt=1.0 / params.simulation.rate_hz))
    return Design("proportional", tuple(axes), f"{params.source} (robust LMI gains)")


def true_values(design: Design, inertia) -> dict:
    """The gains themselves (no adaptation: nothing to converge to)."""
    return {"k1": tuple(a.K[0] for a in design.axes), "k2": tuple(a.K[1] for a in design.axes),
            "n": tuple(a.N for a in design.axes)}


def control_period(section, simulation) -> float:
    """Control period (s): ``1 / simulation.rate_hz`` (Tables II-IV: 2 kHz)."""
    return 1.0 / simulation.rate_hz
