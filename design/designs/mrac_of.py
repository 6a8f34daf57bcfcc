"""Output-feedback MRAC with augmented error (Section IV-D, Eq. 44-57; Table III).

Filters ``1/P``, ``P = (s + a0) Am`` (Eq. 51) on ``u``, ``y`` and ``u_c``; ``theta = [r1', s0,
s1, t0, t1]`` (Eq. 54, ``r1' = r1 - a0``); ``b0_hat`` and ``theta`` adapted with gains
``gamma1``, ``gamma2`` (Eq. 56-57).  ``wiring = 'paper'`` uses the regressor of Eq. 53 (gain
1); ``'authors'`` the authors' Simulink wiring with an extra ``wn^2`` (then ``b0_hat``
estimates ``b0 / wn^2``).

The robust-adaptation keys (:data:`design.designs.mrac_fsf.ROBUST_SECTION`; beyond the paper)
modify Eq. 56-57 per parameter (``b0_hat`` and ``theta``, priors ``b0_initial`` and ``theta0``):
sigma- or e-modification (``|e| = |eps|``), a dead zone on ``|eps|`` (Eq. 55), and the projection
of ``b0_hat`` onto ``[1 / (inertia_max gain), 1 / (inertia_min gain)]``, so that
``inertia_hat = 1 / b0_hat`` stays in ``[inertia_min, inertia_max]``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from design.designs import mrac_fsf as _fsf

from design.designs._base import AxisDesign, Design, informational, number, structural
from design.schema import AXES, PO, SETTLING_S, TRIPLE_GAIN, TRIPLE_INERTIA, choice, positive, vector
from generated import mrac_fsf as _gfsf
from generated import mrac_of as _gof
from generated import specs as _gspecs

__all__ = ["SECTION", "Params", "MRACOutputDesign", "WIRINGS", "SATURATION_MODES", "design", "true_values",
           "cross_check", "control_period"]

#: Regressor wirings.
WIRINGS = ("paper", "authors")

#: Saturation protection: ``'none'`` (the paper's law) or ``'applied'`` (the filters of ``u``
#: driven by the input the actuator reports it applied, :mod:`derive.saturation`).
SATURATION_MODES = ("none", "applied")

#: Parameter section ``[mrac_of]``.
SECTION = {
    "initial_inertia": TRIPLE_INERTIA,
    "po_pct": PO,
    "ts_s": SETTLING_S,
    "a0": vector(3, positive(1e-3, 1e4)),   # observer A0 = s + a0 (rad/s)
    "gamma1": TRIPLE_GAIN,
    "gamma2": TRIPLE_GAIN,
    "wiring": choice(*WIRINGS),
    **_fsf.ROBUST_SECTION,
    "saturation": choice(*SATURATION_MODES),
}


@dataclass(frozen=True)
class Params(_fsf.RobustParams):
    """``[mrac_of]`` (Table III)."""

    initial_inertia: tuple[float, float, float]
    po_pct: float
    ts_s: float
    a0: tuple[float, float, float]
    gamma1: tuple[float, float, float]
    gamma2: tuple[float, float, float]
    wiring: str
    saturation: str


@dataclass(frozen=True)
class MRACOutputDesign(AxisDesign):
    """Output-feedback MRAC design of one axis.

    Attributes
    ----------
    wiring : {'paper', 'authors'}
    po_pct, ts_s : float
        Reference-model specs (informational).
    zeta, wn : float
        ``Gm = wn^2 / (s^2 + 2 zeta wn s + wn^2)`` (Eq. 46); the filters use them.
    a0 : float
        Observer ``A0 = s + a0`` (Eq. 48).
    gain : float
        Regressor gain: 1 (``'paper'``) or ``wn^2`` (``'authors'``).
    gamma1, gamma2 : float
        Adaptation gains of ``b0_hat`` and ``theta`` (Eq. 56-57).
    initial_inertia : float
        Initial guess ``I0`` (informational).
    b0_initial : float
        ``b0_hat(0) = 1 / I0``.
    theta0 : tuple of 5 floats
        ``theta(0)``: the ideal parameters (Eq. 50) at ``b0 = 1 / I0``.
    robust : str
        One of :data:`design.designs.mrac_fsf.ROBUST_LAWS`.
    sigma, nu : float
        Leakage rate (1/s) and e-modification gain.
    deadzone : float
        Dead-zone size of ``|eps|`` (rad).
    b0_bounds : tuple of 2 floats
        Projection bounds of ``b0_hat``: ``1 / (gain [inertia_max, inertia_min])``.
    inertia_bounds : tuple of 2 floats
        ``[inertia_min, inertia_max]`` (informational).
    saturation : {'none', 'applied'}
        ``'applied'``: the filter ``1/P`` of ``u`` (regressor, augmented error and the law's
        own ``R`` part) is driven by the applied input.
    dt : float
        Control period (s).
    """

    wiring: str = structural()
    po_pct: float = informational()
    ts_s: float = informational()
    zeta: float = number()
    wn: float = number()
    a0: float = number()
    gain: float = number()
    gamma1: float = number()
    gamma2: float = number()
    initial_inertia: float = informational()
    b0_initial: float = number()
    theta0: tuple = number()
    robust: str = structural()
    sigma: float = number()
    nu: float = number()
    deadzone: float = number()
    b0_bounds: tuple = number()
    inertia_bounds: tuple = informational()
    saturation: str = structural()
    dt: float = structural()


def design(params) -> Design:
    """Table III's design on every axis."""
    m = params.mrac_of
    zeta, wn = (float(v) for v in _gspecs.second_order(m.po_pct, m.ts_s))
    bm0 = float(_gfsf.reference_model_coefficients(zeta, wn)[0])
    gain = 1.0 if m.wiring == "paper" else bm0
    axes = []
    for i, axis in enumerate(AXES):
        b0 = 1.0 / m.initial_inertia[i]
        theta0 = tuple(float(v) for v in _gof.ideal_parameters(b0, m.a0[i], zeta, wn))
        axes.append(MRACOutputDesign(
            axis=axis, wiring=m.wiring, po_pct=m.po_pct, ts_s=m.ts_s, zeta=zeta, wn=wn,
            a0=m.a0[i], gain=gain, gamma1=m.gamma1[i], gamma2=m.gamma2[i],
            initial_inertia=m.initial_inertia[i], b0_initial=b0, theta0=theta0,
            robust=m.robust, sigma=m.sigma[i], nu=m.nu[i],
            deadzone=math.radians(m.deadzone_deg[i]),
            b0_bounds=(1.0 / (gain * m.inertia_max[i]), 1.0 / (gain * m.inertia_min[i])),
            inertia_bounds=(m.inertia_min[i], m.inertia_max[i]), saturation=m.saturation,
            dt=1.0 / params.simulation.rate_hz))
    return Design("mrac_of", tuple(axes), params.source)


def true_values(design: Design, inertia) -> dict:
    """Ideal ``theta`` (Eq. 50), ``b0 = 1/(I gain)`` and the inertias, per true inertia."""
    ideal = [tuple(float(v) for v in _gof.ideal_parameters(1.0 / I, a.a0, a.zeta, a.wn))
             for a, I in zip(design.axes, inertia, strict=True)]
    out = {"b0_hat": tuple(1.0 / (I * a.gain) for a, I in zip(design.axes, inertia, strict=True)),
           "inertia_hat": tuple(float(v) for v in inertia)}
    out.update({f"theta{k + 1}": tuple(t[k] for t in ideal) for k in range(5)})
    return out


def cross_check(section, params, where: str, problems: list) -> None:
    """Cross-checks of ``[mrac_of]``: the robust keys (:func:`mrac_fsf.check_robust`)."""
    _fsf.check_robust(section, where, problems)


def control_period(section, simulation) -> float:
    """Control period (s): ``1 / simulation.rate_hz`` (Tables II-IV: 2 kHz)."""
    return 1.0 / simulation.rate_hz
