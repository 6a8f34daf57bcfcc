"""Indirect self-tuning regulator (Section IV-B, Eq. 20-29, 60-62): section and numeric design.

Per axis and sample (period ``h``): RLS with forgetting on ``theta = [a1, a2, b0, b1]`` of
``H(q) = (b0 q + b1) / (q^2 + a1 q + a2)`` (Eq. 20-21, 60-62; regressor with its minus signs
restored), then minimum-degree pole placement ``R u = T u_c - S y`` (Eq. 24-27) towards the
discrete model ``Am ym = Bm uc`` (Eq. 22-23).  ``design = 'cancel'`` is the paper's (B+ = q +
b1/b0 cancelled, a controller pole near the unit circle); ``'nocancel'`` keeps the process zero
with observer ``A0 = q - observer_pole`` and ``Bm = beta B``.

``robust`` guards the RLS covariance (beyond the paper; :mod:`derive.robust_adaptation`,
Goodwin & Sin 1984): ``'none'`` (Eq. 62 as is), ``'trace'`` (``P`` scaled back to ``trace_max``
whenever its trace exceeds it: the forgetting factor cannot wind ``P`` up without bound) or
``'reset'`` (``P = p0 I`` whenever ``tr P < trace_min``: covariance resetting keeps the estimator
alert).
"""

from __future__ import annotations

from dataclasses import dataclass

from design.designs._base import AxisDesign, Design, informational, number, structural
from design.schema import AXES, GAIN, TRIPLE_INERTIA, choice, fmt, positive, real, vector
from generated import istr as _gistr
from generated import specs as _gspecs

__all__ = ["SECTION", "Params", "ISTRDesign", "DESIGNS", "RLS_GUARDS", "SATURATION_MODES", "design", "true_values",
           "cross_check", "control_period"]

#: MDPP variants.
DESIGNS = ("cancel", "nocancel")

#: RLS covariance guards (:func:`derive.robust_adaptation.rls_guards`).
RLS_GUARDS = ("none", "trace", "reset")

#: Saturation protection: ``'none'`` (Eq. 24, 60-62 as printed) or ``'applied'`` (the applied
#: input in the regressor and in the RST's ``R`` part, forgetting gated by the information,
#: ``b0`` projected onto the inertia bounds; :mod:`derive.saturation`).
SATURATION_MODES = ("none", "applied")

#: Parameter section ``[istr]``.
SECTION = {
    "h_s": positive(1e-4, 100.0),          # sampling period (s)
    "omega": positive(1e-3, 1e4),          # natural frequency of the discrete model (rad/s)
    "zeta": real(open_interval=(0, 1)),
    "design": choice(*DESIGNS),
    "observer_pole": real(gt=-1, lt=1),
    "forgetting": real(gt=0, le=1),
    "p0": GAIN,
    "theta0": vector(3, vector(4, real(ge=-1e6, le=1e6))),
    "robust": choice(*RLS_GUARDS),
    "trace_max": GAIN,
    "trace_min": GAIN,
    "saturation": choice(*SATURATION_MODES),
    "info_threshold": real(ge=0, le=1e6),
    "inertia_min": TRIPLE_INERTIA,
    "inertia_max": TRIPLE_INERTIA,
}


@dataclass(frozen=True)
class Params:
    """``[istr]``: sampling, discrete model, MDPP variant and RLS settings."""

    h_s: float
    omega: float
    zeta: float
    design: str
    observer_pole: float
    forgetting: float
    p0: float
    theta0: tuple[tuple[float, float, float, float], ...]
    robust: str
    trace_max: float
    trace_min: float
    saturation: str
    info_threshold: float
    inertia_min: tuple[float, float, float]
    inertia_max: tuple[float, float, float]


@dataclass(frozen=True)
class ISTRDesign(AxisDesign):
    """STR design of one axis.

    Attributes
    ----------
    design : {'cancel', 'nocancel'}
    h : float
        Sampling period (s); the control period.
    omega, zeta : float
        Continuous specs of the discrete model (informational).
    am1, am2, bm0 : float
        ``Am = q^2 + am1 q + am2`` and ``bm0 = Am(1)`` (Eq. 22-23).
    c0, c1 : float
        Model numerator ``Bm = c0 q + c1`` (``bm0 q`` cancelling, ``beta B`` otherwise).
    observer_pole : float
        ``A0 = q - observer_pole`` (nocancel only).
    forgetting : float
        RLS forgetting factor lambda (Eq. 62).
    p0 : float
        ``P(0) = p0 I4``.
    theta0 : tuple of 4 floats
        RLS start ``[a1, a2, b0, b1]``.
    b0_unit : float
        ``b0`` at unit inertia (``h^2 / 2``), so that ``inertia_hat = b0_unit / b0_hat``.
    robust : {'none', 'trace', 'reset'}
        RLS covariance guard.
    trace_max, trace_min : float
        Trace bound (``'trace'``) and the trace below which ``P`` is reset to ``p0 I``
        (``'reset'``).
    saturation : {'none', 'applied'}
        Saturation protection (:data:`SATURATION_MODES`).
    info_threshold : float
        Information ``phi^T P phi`` below which the RLS does not forget (``'applied'``).
    b0_bounds : tuple of 2 floats
        Projection bounds of ``b0_hat``: ``b0_unit / [inertia_max, inertia_min]``.
    """

    design: str = structural()
    h: float = structural()
    omega: float = informational()
    zeta: float = informational()
    am1: float = number()
    am2: float = number()
    bm0: float = number()
    c0: float = number()
    c1: float = number()
    observer_pole: float = number()
    forgetting: float = number()
    p0: float = number()
    theta0: tuple = number()
    b0_unit: float = number()
    robust: str = structural()
    trace_max: float = number()
    trace_min: float = number()
    saturation: str = structural()
    info_threshold: float = number()
    b0_bounds: tuple = number()


def design(params) -> Design:
    """Discrete model (Eq. 22-23), model numerator and RLS settings of ``params.istr``."""
    s = params.istr
    am1, am2, bm0 = (float(v) for v in _gspecs.discrete_model(s.omega, s.zeta, s.h_s))
    a1n, a2n, b0n, b1n = (float(v) for v in _gistr.ideal_parameters(1.0, s.h_s))
    if s.design == "cancel":
        c0, c1 = bm0, 0.0
    else:
        beta = float(_gistr.rst_nocancel(a1n, a2n, b0n, b1n, am1, am2, 0.0)[3])
        c0, c1 = beta * b0n, beta * b1n
    axes = tuple(
        ISTRDesign(axis=axis, design=s.design, h=s.h_s, omega=s.omega, zeta=s.zeta, am1=am1,
                   am2=am2, bm0=bm0, c0=c0, c1=c1, observer_pole=s.observer_pole,
                   forgetting=s.forgetting, p0=s.p0, theta0=tuple(s.theta0[i]), b0_unit=b0n,
                   robust=s.robust, trace_max=s.trace_max, trace_min=s.trace_min,
                   saturation=s.saturation, info_threshold=s.info_threshold,
                   b0_bounds=(b0n / s.inertia_max[i], b0n / s.inertia_min[i]))
        for i, axis in enumerate(AXES))
    return Design("istr", axes, params.source)


def true_values(design: Design, inertia) -> dict:
    """``a1, a2, b0, b1`` of the sampled plant of each true inertia (Eq. 20-21)."""
    h = design.axes[0].h
    ideal = [tuple(float(v) for v in _gistr.ideal_parameters(I, h)) for I in inertia]
    out = {k: tuple(t[j] for t in ideal) for j, k in enumerate(("a1", "a2", "b0", "b1"))}
    out["inertia_hat"] = tuple(float(v) for v in inertia)
    out["eps"] = (0.0, 0.0, 0.0)
    return out


def cross_check(section, params, where: str, problems: list) -> None:
    """``trace_min < trace_max`` (``where``: ``'istr'`` or ``'scenario.<id>.design'``)."""
    if not section.trace_min < section.trace_max:
        problems.append(f"{where}.trace_min: must be < {where}.trace_max = "
                        f"{fmt(section.trace_max)}, got {fmt(section.trace_min)}")
    for i, axis in enumerate(AXES):
        lo, hi = section.inertia_min[i], section.inertia_max[i]
        if not lo < hi:
            problems.append(f"{where}.inertia_min[{i}]: must be < {where}.inertia_max[{i}] = "
                            f"{fmt(hi)} ({axis}), got {fmt(lo)}")


def control_period(section, simulation) -> float:
    """Control period (s): the sampling period ``h`` of ``[istr]``."""
    return section.h_s
