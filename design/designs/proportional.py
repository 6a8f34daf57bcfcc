"""Proportional state feedback (Section IV-A, Eq. 11-19): parameter section and numeric design.

``u = N u_c - K x``, ``x = [angle, rate]`` (sign convention of Eq. 14).  ``(zeta, wn)`` follow
from PO and Ts (Eq. 11 with its minus sign restored, erratum E1; Ts = 4 / (zeta wn)), ``K``
places the poles of the design plant ``1/(I s^2)`` at ``-zeta wn +/- j wn sqrt(1 - zeta^2)``
(Eq. 12-19) and ``N = k1`` gives unity static gain.
"""

from __future__ import annotations

from dataclasses import dataclass

from design.designs._base import AxisDesign, Design, informational, number, structural
from design.schema import AXES, PO, SETTLING_S, TRIPLE_INERTIA
from generated import proportional as _gprop
from generated import specs as _gspecs

__all__ = ["SECTION", "Params", "ProportionalDesign", "design", "true_values", "control_period"]

#: Parameter section ``[proportional]``.
SECTION = {"po_pct": PO, "ts_s": SETTLING_S, "design_inertia": TRIPLE_INERTIA}


@dataclass(frozen=True)
class Params:
    """``[proportional]``: specs and the inertias the gains are designed on."""

    po_pct: float
    ts_s: float
    design_inertia: tuple[float, float, float]


@dataclass(frozen=True)
class ProportionalDesign(AxisDesign):
    """Proportional design of one axis: ``u = N u_c - K x``.

    Attributes
    ----------
    po_pct, ts_s, inertia, zeta, wn : float
        Specs, design inertia and the damping / natural frequency they give (informational).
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
    K: tuple = number()
    N: float = number()
    dt: float = structural()


def design(params) -> Design:
    """Gains of Eq. 14-19 for ``params.proportional`` on each axis's design inertia."""
    p = params.proportional
    zeta, wn = (float(v) for v in _gspecs.second_order(p.po_pct, p.ts_s))
    axes = []
    for i, axis in enumerate(AXES):
        k1, k2, n = (float(v) for v in _gprop.gains(p.design_inertia[i], zeta, wn))
        axes.append(ProportionalDesign(axis=axis, po_pct=p.po_pct, ts_s=p.ts_s,
                                       inertia=p.design_inertia[i], zeta=zeta, wn=wn,
                                       K=(k1, k2), N=n, dt=1.0 / params.simulation.rate_hz))
    return Design("proportional", tuple(axes), params.source)


def true_values(design: Design, inertia) -> dict:
    """The gains themselves (no adaptation: nothing to converge to)."""
    return {"k1": tuple(a.K[0] for a in design.axes), "k2": tuple(a.K[1] for a in design.axes),
            "n": tuple(a.N for a in design.axes)}


def control_period(section, simulation) -> float:
    """Control period (s): ``1 / simulation.rate_hz`` (Tables II-IV: 2 kHz)."""
    return 1.0 / simulation.rate_hz
