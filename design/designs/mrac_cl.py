"""Concurrent-learning full-state MRAC (beyond the paper): parameter section and numeric design.

Built on Table II's full-state MRAC (:mod:`design.designs.mrac_fsf`: the same reference model,
``P``, ``Gamma``, ``theta(0)`` and Psi choice) with the concurrent-learning term of
:mod:`derive.mrac_cl`: ``theta' = -Gamma (Psi^T P e + kc sum_j phi_j eps_j)`` over a history
stack of ``stack_size`` recorded points (Chowdhary & Johnson 2011).

A point is recorded every ``record_period_s``: its angle, rate and acceleration are the
Savitzky-Golay fit (a quadratic, :func:`generated.mrac_cl.smoother_weights`) of the measured
angle over ``2 half_window + 1`` recorded samples at the window's centre, ``half_window *
record_period_s`` in the past; its torque is the same smoother applied to the applied torque's
integrals over each sample interval (so that ``I a = u`` holds across the reference's steps).  While the stack is filling, a point enters when it differs from
the last one entered by at least ``novelty`` relative to its size (``|phi - phi_last| >=
novelty |phi|``) and ``|phi| >= phi_floor``; once full, a point replaces the stored point whose
replacement most increases the minimum singular value of the stack (none when no replacement
does).  A window in which the commanded torque exceeded ``torque_limit`` is not recorded (an
actuator in saturation does not apply it; the rig's allocation clips beyond its bias).
``input_delay_s`` is a known actuator delay: the recorded torque is the one that acted over the
rates' window.
"""

from __future__ import annotations

from dataclasses import dataclass

from design.designs import mrac_fsf as _fsf
from design.designs._base import AxisDesign, Design, informational, number, structural
from design.schema import AXES, TRIPLE_GAIN, integer, positive, real
from generated import mrac_cl as _gcl

__all__ = ["SECTION", "DEFAULTS", "Params", "MRACConcurrentDesign", "design", "true_values",
           "cross_check", "control_period"]

#: Parameter section ``[mrac_cl]`` (the full-state part is ``[mrac_fsf]``).
SECTION = {
    "stack_size": integer(ge=3, le=64),
    "half_window": integer(ge=1, le=50),
    "record_period_s": positive(1e-3, 10.0),   # and >= the control period
    "kc": TRIPLE_GAIN,
    "novelty": real(ge=0, le=10),
    "phi_floor": real(ge=0, le=1e6),
    "torque_limit": TRIPLE_GAIN,
    "input_delay_s": real(ge=0, le=10.0),
}

#: The shipped values of ``[mrac_cl]`` (also in ``design/params/paper.toml``).
DEFAULTS = {"stack_size": 10, "half_window": 8, "record_period_s": 0.02,
            "kc": (200.0, 200.0, 200.0), "novelty": 0.2, "phi_floor": 1e-4,
            "torque_limit": (1e3, 1e3, 1e3), "input_delay_s": 0.0}


@dataclass(frozen=True)
class Params:
    """``[mrac_cl]``."""

    stack_size: int
    half_window: int
    record_period_s: float
    kc: tuple[float, float, float]
    novelty: float
    phi_floor: float
    torque_limit: tuple[float, float, float]
    input_delay_s: float


@dataclass(frozen=True)
class MRACConcurrentDesign(AxisDesign):
    """Concurrent-learning MRAC design of one axis.

    Attributes
    ----------
    base : MRACFullStateDesign
        Table II's full-state MRAC it is built on.
    stack_size : int
        Points in the history stack.
    half_window : int
        ``L``: the smoother spans ``2L + 1`` recorded samples.
    record_every : int
        Control periods between recorded samples.
    kc : float
        Concurrent-learning weight.
    novelty, phi_floor : float
        Admission thresholds while the stack fills.
    torque_limit : float
        A window in which the commanded ``|u|`` exceeded it (N m) is not recorded.
    input_delay : int
        Recorded samples between a torque command and its action (a known actuator delay).
    weights : tuple of (v_k, w_k, q_k)
        Smoother weights of the measured angles ``k = -L..L`` (oldest first): value, slope
        (1/s), curvature (1/s^2) at the centre (:func:`generated.mrac_cl.smoother_weights`).
    torque_weights : tuple of (A_s, B_s)
        Weights of the torque's integrals over the intervals ``s = -L+1..L``
        (:func:`generated.mrac_cl.smoother_torque_weights`).
    record_period_s : float
        ``record_every * dt`` (informational).
    dt : float
        Control period (s).
    """

    base: _fsf.MRACFullStateDesign = number()
    stack_size: int = structural()
    half_window: int = structural()
    record_every: int = structural()
    input_delay: int = structural()
    kc: float = number()
    novelty: float = number()
    phi_floor: float = number()
    torque_limit: float = number()
    weights: tuple = number()
    torque_weights: tuple = number()
    record_period_s: float = informational()
    dt: float = structural()


def design(params) -> Design:
    """The concurrent-learning design on every axis (on Table II's full-state design)."""
    c = params.mrac_cl
    dt = 1.0 / params.simulation.rate_hz
    every = max(1, round(c.record_period_s / dt))
    h = every * dt
    L = int(c.half_window)
    weights = tuple(tuple(float(v) for v in _gcl.smoother_weights(k, L, h))
                    for k in range(-L, L + 1))
    torque_weights = tuple(tuple(float(v) for v in _gcl.smoother_torque_weights(s, L, h))
                           for s in range(-L + 1, L + 1))
    axes = tuple(
        MRACConcurrentDesign(axis=axis, base=_fsf.axis_design(params, i),
                             stack_size=int(c.stack_size), half_window=L, record_every=every,
                             input_delay=round(c.input_delay_s / h),
                             kc=float(c.kc[i]), novelty=float(c.novelty),
                             phi_floor=float(c.phi_floor),
                             torque_limit=float(c.torque_limit[i]), weights=weights,
                             torque_weights=torque_weights, record_period_s=h,
                             dt=dt)
        for i, axis in enumerate(AXES))
    return Design("mrac_cl", axes, params.source)


def cross_check(section, params, where: str, problems: list) -> None:
    """Cross-checks of ``[mrac_cl]``: the recording period is at least the control period."""
    dt = 1.0 / params.simulation.rate_hz
    if section.record_period_s < dt * (1 - 1e-9):
        problems.append(f"{where}.record_period_s: must be >= the control period {dt:g} s, got "
                        f"{section.record_period_s:g}")


def true_values(design: Design, inertia) -> dict:
    """As the full-state MRAC: ideal ``theta`` (Eq. 36) and the inertias."""
    return _fsf.true_values(design, inertia)


def control_period(section, simulation) -> float:
    """Control period (s): ``1 / simulation.rate_hz`` (Table II: 2 kHz)."""
    return 1.0 / simulation.rate_hz
