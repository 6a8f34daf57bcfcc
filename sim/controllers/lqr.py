"""Quanser's LQR baseline per axis, torque form ``tau = -k1 (angle - u_c) - k2 rate``.

The gains come from :mod:`design.designs.lqr` (LQR on the voltage-driven rig model); on the rig
the allocation turns the torque commands back into Quanser's voltages ``V = V_bias + dV``.  A
static law (no controller state) sampled at the control rate; logs ``y_m = u_c`` and
``e = angle - u_c``.
"""

from __future__ import annotations

from generated import lqr as _glqr
from sim.controllers._base import AxisLaw

__all__ = ["OPTIONS", "MEASUREMENTS", "FIGURES", "axis_law", "initial_state"]

OPTIONS: dict = {}
MEASUREMENTS = ("angle", "rate")
FIGURES = (("tracking", ("pitch", "roll", "yaw")), ("error", ("pitch", "roll", "yaw")),
           ("input", ("pitch", "roll", "yaw")))


def axis_law(d) -> AxisLaw:
    """The law of one axis with the torque gains of ``d`` (an LQRDesign)."""
    def output(z, m, uc):
        return _glqr.control(m["angle"], m["rate"], uc, d.K[0], d.K[1])

    return AxisLaw(state_names=(), rhs=lambda z, m, uc, u: [], output=output,
                   logs=lambda z, m, uc: {"y_m": uc, "e": m["angle"] - uc})


def initial_state(d, angle: float, rate: float) -> tuple:
    """No controller state."""
    return ()
