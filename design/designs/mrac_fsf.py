"""Full-state MRAC (Section IV-C, Eq. 30-43; Table II): parameter section and numeric design.

Reference model ``xm' = Am xm + Bm u_c`` with ``Gm = bm0 / (s^2 + am1 s + am2)`` from PO and Ts
(Eq. 11, 32); ``P`` solves ``Am^T P + P Am = -Q`` (Eq. 41); ``u = theta1 u_c - theta2 x1 -
theta3 x2`` (Eq. 33); the adaptation law of Eq. 43 with ``Gamma = gamma I3``;
``theta(0) = I0 [bm0, am2, am1]`` (Eq. 36 at the initial inertia guess).  ``psi`` chooses how
the unknown ``1/I`` of Psi (Eq. 39) is replaced: ``'estimate'`` (``I_hat = theta1 / bm0``),
``'absorbed'`` (1, absorbed into Gamma) or ``'true'`` (the true inertia; oracle tests only).
"""

from __future__ import annotations

from dataclasses import dataclass

from design.designs._base import AxisDesign, Design, informational, number, structural
from design.schema import AXES, PO, SETTLING_S, TRIPLE_GAIN, TRIPLE_INERTIA, choice, spd2
from generated import mrac_fsf as _gfsf
from generated import specs as _gspecs

__all__ = ["SECTION", "Params", "MRACFullStateDesign", "PSI_MODES", "design", "axis_design", "control_period",
           "true_values"]

#: Psi choices of the parameter file (the builder also accepts 'true').
PSI_MODES = ("estimate", "absorbed")

#: Parameter section ``[mrac_fsf]``.
SECTION = {
    "initial_inertia": TRIPLE_INERTIA,
    "po_pct": PO,
    "ts_s": SETTLING_S,
    "q": spd2,
    "gamma": TRIPLE_GAIN,
    "psi": choice(*PSI_MODES),
}


@dataclass(frozen=True)
class Params:
    """``[mrac_fsf]`` (Table II)."""

    initial_inertia: tuple[float, float, float]
    po_pct: float
    ts_s: float
    q: tuple[tuple[float, float], tuple[float, float]]
    gamma: tuple[float, float, float]
    psi: str


@dataclass(frozen=True)
class MRACFullStateDesign(AxisDesign):
    """Full-state MRAC design of one axis.

    Attributes
    ----------
    po_pct, ts_s, zeta, wn : float
        Reference-model specs (informational).
    bm0, am1, am2 : float
        ``Gm = bm0 / (s^2 + am1 s + am2)`` (Eq. 32).
    Q : 2 x 2 tuple
        Lyapunov weight (informational: ``P`` is what the law uses).
    P : 2 x 2 tuple
        Solution of ``Am^T P + P Am = -Q`` (Eq. 41), symmetric.
    Gamma : tuple of 3 floats
        Diagonal of the adaptation gain (Table II: ``gamma I3``).
    psi : {'estimate', 'absorbed', 'true'}
        Inertia used in Psi (Eq. 39).
    inertia : float
        Inertia used when ``psi = 'true'`` (Table I).
    initial_inertia : float
        Initial guess ``I0`` (informational; it sets ``theta0``).
    theta0 : tuple of 3 floats
        ``theta(0)`` (Eq. 36 at ``I0``).
    dt : float
        Control period (s).
    """

    po_pct: float = informational()
    ts_s: float = informational()
    zeta: float = informational()
    wn: float = informational()
    bm0: float = number()
    am1: float = number()
    am2: float = number()
    Q: tuple = informational()
    P: tuple = number()
    Gamma: tuple = number()
    psi: str = structural()
    inertia: float = number()
    initial_inertia: float = informational()
    theta0: tuple = number()
    dt: float = structural()


def axis_design(params, i: int) -> MRACFullStateDesign:
    """The full-state MRAC design of axis ``i`` (also the base of :mod:`design.designs.mrac_dr`)."""
    m = params.mrac_fsf
    zeta, wn = (float(v) for v in _gspecs.second_order(m.po_pct, m.ts_s))
    bm0, am1, am2 = (float(v) for v in _gfsf.reference_model_coefficients(zeta, wn))
    (q11, q12), (_, q22) = m.q
    p11, p12, p22 = (float(v) for v in _gfsf.lyapunov(am1, am2, q11, q12, q22))
    theta0 = tuple(float(v) for v in _gfsf.ideal_parameters(m.initial_inertia[i], bm0, am1, am2))
    return MRACFullStateDesign(
        axis=AXES[i], po_pct=m.po_pct, ts_s=m.ts_s, zeta=zeta, wn=wn, bm0=bm0, am1=am1, am2=am2,
        Q=tuple(tuple(r) for r in m.q), P=((p11, p12), (p12, p22)), Gamma=(m.gamma[i],) * 3,
        psi=m.psi, inertia=params.plant.inertia[i], initial_inertia=m.initial_inertia[i],
        theta0=theta0, dt=1.0 / params.simulation.rate_hz)


def design(params) -> Design:
    """Table II's design on every axis."""
    return Design("mrac_fsf", tuple(axis_design(params, i) for i in range(3)), params.source)


def true_values(design: Design, inertia) -> dict:
    """Ideal ``theta`` (Eq. 36) at each true inertia, and the inertias themselves."""
    ideal = [tuple(float(v) for v in _gfsf.ideal_parameters(I, a.bm0, a.am1, a.am2))
             for a, I in zip(_base_axes(design), inertia, strict=True)]
    return {"theta1": tuple(t[0] for t in ideal), "theta2": tuple(t[1] for t in ideal),
            "theta3": tuple(t[2] for t in ideal), "inertia_hat": tuple(float(v) for v in inertia)}


def _base_axes(design: Design):
    return [getattr(a, "base", a) for a in design.axes]


def control_period(section, simulation) -> float:
    """Control period (s): ``1 / simulation.rate_hz`` (Tables II-IV: 2 kHz)."""
    return 1.0 / simulation.rate_hz
