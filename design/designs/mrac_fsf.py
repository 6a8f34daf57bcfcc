"""Full-state MRAC (Section IV-C, Eq. 30-43; Table II): parameter section and numeric design.

Reference model ``xm' = Am xm + Bm u_c`` with ``Gm = bm0 / (s^2 + am1 s + am2)`` from PO and Ts
(Eq. 11, 32); ``P`` solves ``Am^T P + P Am = -Q`` (Eq. 41); ``u = theta1 u_c - theta2 x1 -
theta3 x2`` (Eq. 33); the adaptation law of Eq. 43 with ``Gamma = gamma I3``;
``theta(0) = I0 [bm0, am2, am1]`` (Eq. 36 at the initial inertia guess).  ``psi`` chooses how
the unknown ``1/I`` of Psi (Eq. 39) is replaced: ``'estimate'`` (``I_hat = theta1 / bm0``),
``'absorbed'`` (1, absorbed into Gamma) or ``'true'`` (the true inertia; oracle tests only).

``robust`` (beyond the paper; :mod:`derive.robust_adaptation`, Ioannou & Sun 1996, ch. 8)
modifies Eq. 43: ``'none'`` (the paper's law), ``'projection'`` (``theta1 = bm0 I_hat`` kept in
``bm0 [inertia_min, inertia_max]``, so the inertia estimate that Psi divides by never reaches
zero), ``'sigma'`` (leakage ``-sigma Gamma (theta - theta(0))``), ``'emod'`` (leakage ``-nu |e|
Gamma (theta - theta(0))``, Narendra & Annaswamy 1987) or ``'deadzone'`` (no adaptation while
``|e| = sqrt(e1^2 + e2^2) <= deadzone_deg``, in rad and rad/s); ``'<law>+projection'``
combines one of the last three with the projection (Ioannou & Sun Sec. 8.5.6: the leakage or
dead zone bounds the drift, the projection keeps ``I_hat`` away from zero meanwhile).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from design.designs._base import AxisDesign, Design, informational, number, structural
from design.schema import (AXES, PO, SETTLING_S, TRIPLE_GAIN, TRIPLE_INERTIA, boolean, choice, fmt,
                           real, spd2, vector)
from generated import mrac_fsf as _gfsf
from generated import specs as _gspecs

__all__ = ["SECTION", "Params", "MRACFullStateDesign", "PSI_MODES", "ROBUST_LAWS",
           "SATURATION_MODES", "saturation_fields",
           "ROBUST_SECTION", "RobustParams", "design", "axis_design", "robust_fields",
           "check_robust", "cross_check", "control_period", "true_values"]

#: Psi choices of the parameter file (the builder also accepts 'true').
PSI_MODES = ("estimate", "absorbed")

#: Robust modifications of the adaptation law (:mod:`derive.robust_adaptation`).
ROBUST_LAWS = ("none", "projection", "sigma", "emod", "deadzone", "sigma+projection",
               "emod+projection", "deadzone+projection")

#: The robust-adaptation keys, shared by ``[mrac_fsf]``, ``[mrac_dr]`` and ``[mrac_of]``.
ROBUST_SECTION = {
    "robust": choice(*ROBUST_LAWS),
    "sigma": vector(3, real(ge=0, le=1e6)),          # 1/s
    "nu": vector(3, real(ge=0, le=1e6)),
    "deadzone_deg": vector(3, real(ge=0, le=90)),    # deg (and deg/s)
    "inertia_min": TRIPLE_INERTIA,                   # kg m^2
    "inertia_max": TRIPLE_INERTIA,
}

#: Saturation protections of the full-state laws (:mod:`derive.saturation`): ``'none'`` (the
#: paper's law) or ``'hedge'`` (pseudo-control hedging of the reference model with the deficit
#: ``u_applied - u_cmd`` the actuator reports).
SATURATION_MODES = ("none", "hedge")

#: Parameter section ``[mrac_fsf]``.
SECTION = {
    "initial_inertia": TRIPLE_INERTIA,
    "po_pct": PO,
    "ts_s": SETTLING_S,
    "q": spd2,
    "gamma": TRIPLE_GAIN,
    "psi": choice(*PSI_MODES),
    **ROBUST_SECTION,
    "saturation": choice(*SATURATION_MODES),
    "project_gains": boolean,
}


@dataclass(frozen=True)
class RobustParams:
    """The robust-adaptation keys (:data:`ROBUST_SECTION`)."""

    robust: str
    sigma: tuple[float, float, float]
    nu: tuple[float, float, float]
    deadzone_deg: tuple[float, float, float]
    inertia_min: tuple[float, float, float]
    inertia_max: tuple[float, float, float]


@dataclass(frozen=True)
class Params(RobustParams):
    """``[mrac_fsf]`` (Table II)."""

    initial_inertia: tuple[float, float, float]
    po_pct: float
    ts_s: float
    q: tuple[tuple[float, float], tuple[float, float]]
    gamma: tuple[float, float, float]
    psi: str
    saturation: str
    project_gains: bool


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
        ``theta(0)`` (Eq. 36 at ``I0``); also the prior ``theta_bar`` the leakage pulls to.
    robust : {'none', 'projection', 'sigma', 'emod', 'deadzone'}
        Modification of Eq. 43 (see the module docstring).
    sigma : float
        sigma-modification leakage rate (1/s).
    nu : float
        e-modification gain.
    deadzone : float
        Dead-zone size ``e0`` of ``|e|`` (rad, rad/s).
    theta1_bounds : tuple of 2 floats
        Projection bounds ``bm0 [inertia_min, inertia_max]`` of ``theta1``.
    inertia_bounds : tuple of 2 floats
        ``[inertia_min, inertia_max]`` (informational).
    saturation : {'none', 'hedge'}
        ``'hedge'``: the reference model is hedged with the deficit ``u_applied - u_cmd``
        (:func:`generated.saturation.hedged_reference_model_rhs`, gain ``1 / I_hat``).
    project_gains : bool
        With a projection law: ``theta2, theta3`` are projected too, onto ``gain_bounds``.
    gain_bounds : tuple of 2 pairs
        ``[inertia_min, inertia_max] am2`` and ``[inertia_min, inertia_max] am1``: the ideal
        feedback gains of Eq. 36 over the inertia bounds.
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
    robust: str = structural()
    sigma: float = number()
    nu: float = number()
    deadzone: float = number()
    theta1_bounds: tuple = number()
    inertia_bounds: tuple = informational()
    saturation: str = structural()
    project_gains: bool = structural()
    gain_bounds: tuple = number()
    dt: float = structural()


def robust_fields(section, i: int, bm0: float) -> dict:
    """The robust-adaptation design fields of axis ``i`` from a section with the robust keys.

    Parameters
    ----------
    section : RobustParams-like
        ``[mrac_fsf]``, ``[mrac_dr]`` or ``[mrac_of]`` (keys of :data:`ROBUST_SECTION`).
    i : int
        Axis index.
    bm0 : float
        Factor from the inertia to the bounded parameter (``theta1 = bm0 I``, Eq. 36).

    Returns
    -------
    dict
        ``robust, sigma, nu, deadzone, theta1_bounds, inertia_bounds``.
    """
    lo, hi = float(section.inertia_min[i]), float(section.inertia_max[i])
    return dict(robust=section.robust, sigma=float(section.sigma[i]), nu=float(section.nu[i]),
                deadzone=math.radians(section.deadzone_deg[i]),
                theta1_bounds=(bm0 * lo, bm0 * hi), inertia_bounds=(lo, hi))


def saturation_fields(section, i: int, am1: float, am2: float) -> dict:
    """``saturation, project_gains, gain_bounds`` of axis ``i`` from ``[mrac_fsf]`` or
    ``[mrac_dr]`` (the gains' bounds: Eq. 36's ``I am2``, ``I am1`` over the inertia bounds)."""
    lo, hi = float(section.inertia_min[i]), float(section.inertia_max[i])
    return dict(saturation=section.saturation, project_gains=bool(section.project_gains),
                gain_bounds=((am2 * lo, am2 * hi), (am1 * lo, am1 * hi)))


def check_robust(section, where: str, problems: list) -> None:
    """Cross-check of the robust keys: ``inertia_min < inertia_max`` on every axis.

    (An initial guess outside the projection bounds is not an error: the discrete projection
    moves it onto the nearest bound at the first step.)

    Parameters
    ----------
    section : RobustParams-like
    where : str
        Key prefix of the messages (``'mrac_fsf'`` or ``'scenario.<id>.design'``).
    problems : list of str
        Appended to, one line per problem.
    """
    for i, axis in enumerate(AXES):
        lo, hi = section.inertia_min[i], section.inertia_max[i]
        if not lo < hi:
            problems.append(f"{where}.inertia_min[{i}]: must be < {where}.inertia_max[{i}] = "
                            f"{fmt(hi)} ({axis}), got {fmt(lo)}")


def cross_check(section, params, where: str, problems: list) -> None:
    """Cross-checks of ``[mrac_fsf]`` (or a scenario's overrides of it, ``where``)."""
    check_robust(section, where, problems)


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
        theta0=theta0, **robust_fields(m, i, bm0), **saturation_fields(m, i, am1, am2),
        dt=1.0 / params.simulation.rate_hz)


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
