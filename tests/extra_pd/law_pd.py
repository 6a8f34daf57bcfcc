"""The PD law per axis for the simulator (a continuous-time law without state, sampled)."""

from design import registry
from sim.controllers._base import AxisLaw

__all__ = ["OPTIONS", "MEASUREMENTS", "FIGURES", "axis_law", "initial_state"]

OPTIONS: dict = {}
MEASUREMENTS = ("angle", "rate")
FIGURES = (("tracking", ("pitch",)), ("error", ("pitch",)), ("input", ("pitch",)))


def axis_law(d) -> AxisLaw:
    """``u = kp (u_c - angle) - kd rate`` with the emitted arithmetic."""
    gen = registry.generated_module("pd")

    def output(z, m, uc):
        return gen.control(m["angle"], m["rate"], uc, d.kp, d.kd)

    return AxisLaw(state_names=(), rhs=lambda z, m, uc, u: [], output=output,
                   logs=lambda z, m, uc: {"y_m": uc, "e": m["angle"] - uc})


def initial_state(d, angle: float, rate: float) -> tuple:
    """No controller state."""
    return ()
