"""Parameter section ``[pd]`` (with defaults: no parameter file needs it) and numeric design."""

from dataclasses import dataclass

from design import registry
from design.designs._base import AxisDesign, Design, informational, number, structural
from design.schema import AXES, TRIPLE_INERTIA, positive, real

__all__ = ["SECTION", "DEFAULTS", "SCENARIO", "Params", "PDDesign", "design", "true_values",
           "control_period"]

#: Schema of ``[pd]``.
SECTION = {"zeta": real(gt=0, lt=1), "wn": positive(1e-3, 1e3), "design_inertia": TRIPLE_INERTIA}

#: ``[pd]`` when a parameter file has none (Table I's inertias).
DEFAULTS = {"zeta": 0.7, "wn": 4.0, "design_inertia": [0.0552, 0.0552, 0.1104]}

#: ``[scenario.pd]`` when a parameter file runs no scenario of ``pd``.
SCENARIO = {"description": "PD on the nonlinear plant (run-time test controller)",
            "duration_s": 4.0, "plot": False, "supplementary": True}


@dataclass(frozen=True)
class Params:
    """``[pd]``: damping, natural frequency, design inertias."""

    zeta: float
    wn: float
    design_inertia: tuple[float, float, float]


@dataclass(frozen=True)
class PDDesign(AxisDesign):
    """One axis: ``u = kp (u_c - angle) - kd rate``."""

    zeta: float = informational()
    wn: float = informational()
    inertia: float = informational()
    kp: float = number()
    kd: float = number()
    dt: float = structural()


def design(params) -> Design:
    """Gains from the emitted ``gains(inertia, zeta, wn)`` on each axis's design inertia."""
    gen = registry.generated_module("pd")
    p = params.controller("pd")
    axes = []
    for i, axis in enumerate(AXES):
        kp, kd = (float(v) for v in gen.gains(p.design_inertia[i], p.zeta, p.wn))
        axes.append(PDDesign(axis=axis, zeta=p.zeta, wn=p.wn, inertia=p.design_inertia[i],
                             kp=kp, kd=kd, dt=1.0 / params.simulation.rate_hz))
    return Design("pd", tuple(axes), params.source)


def true_values(design: Design, inertia) -> dict:
    """The gains themselves (nothing adapts)."""
    return {"kp": tuple(a.kp for a in design.axes), "kd": tuple(a.kd for a in design.axes)}


def control_period(section, simulation) -> float:
    """``1 / simulation.rate_hz``."""
    return 1.0 / simulation.rate_hz
