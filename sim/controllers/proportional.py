"""Proportional state feedback per axis, ``u = N u_c - K x`` (Section IV-A, Eq. 14-19).

A continuous-time law without state, sampled at the control rate (2 kHz, input held).  Logs
``y_m = u_c`` (the specified closed loop tracks the command) and ``e = angle - u_c``.
"""

from __future__ import annotations

from generated import proportional as _gprop
from sim.controllers._base import AxisLaw

__all__ = ["OPTIONS", "MEASUREMENTS", "FIGURES", "axis_law", "initial_state"]

OPTIONS: dict = {}
MEASUREMENTS = ("angle", "rate")
FIGURES = (("tracking", ("pitch",)), ("tracking", ("roll",)), ("tracking", ("yaw",)),
           ("error", ("pitch",)), ("error", ("roll",)), ("error", ("yaw",)),
           ("input", ("pitch",)), ("input", ("roll",)), ("input", ("yaw",)))


def axis_law(d) -> AxisLaw:
    """``u = N u_c - k1 angle - k2 rate`` with the gains of ``d`` (a ProportionalDesign)."""
    def output(z, m, uc):
        return _gprop.control(m["angle"], m["rate"], uc, d.K[0], d.K[1], d.N)

    return AxisLaw(state_names=(), rhs=lambda z, m, uc, u: [], output=output,
                   logs=lambda z, m, uc: {"y_m": uc, "e": m["angle"] - uc})


def initial_state(d, angle: float, rate: float) -> tuple:
    """No controller state."""
    return ()
