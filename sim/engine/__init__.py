"""The engine room: sampled-data closed-loop simulation (CasADi + NumPy; no study, no output).

The engine composes a continuous-time plant ``x' = f(x, u, d)`` (paper Eq. 7-9: the rigid body
or one of its linearizations) with a pure sampled controller step
``(z[k+1], u[k], log[k]) = g(z[k], meas[k], r[k])`` (the discrete laws of Section IV, run at the
rates of Section V) into one CasADi function per control period, then iterates that function with
``Function.mapaccum`` over chunks of a few thousand plant steps.  No Python loop runs per time
step.

Modules (one idea each)
-----------------------
``blocks``     :class:`Plant`, :class:`Sensor`, :class:`Actuator`, :class:`Controller`: the blocks
               and their named ports
``integrate``  :func:`rk4_step`, :func:`rk4_function`: the fixed-step RK4 of the plant
``loop``       :class:`ClosedLoop`, :func:`build_closed_loop`: one CasADi function per period
``run``        :func:`simulate`, :class:`Trajectory`, :class:`DivergenceError` (timing convention)
``compiled``   the compiled (C) engine and its disk cache
``batch``      :func:`~sim.engine.batch.simulate_batch`: many runs of one loop at once
``signals``    square wave, steps, the drift-free time grid, row decimation (Section V inputs)

The public names of ``blocks``, ``integrate``, ``loop`` and ``run`` are re-exported here and
loaded on first access, so ``import sim.engine.signals`` (or ``compiled``, for ``--help``) loads
no CasADi.  The engine imports nothing from the studies, output or command rooms of ``sim``.
"""

from __future__ import annotations

import importlib

_EXPORTS = {
    "AXES": "blocks", "Plant": "blocks", "Sensor": "blocks", "Actuator": "blocks",
    "identity_sensor": "blocks", "Controller": "blocks", "signal_axis": "blocks",
    "rk4_step": "integrate", "rk4_function": "integrate",
    "ClosedLoop": "loop", "build_closed_loop": "loop", "APPLIED_SUFFIX": "loop",
    "DEFICIT_SUFFIX": "loop",
    "applied_input_actuator": "loop",
    "DEFAULT_CHUNK_STEPS": "run", "AUTO_MIN_STEPS": "run", "DEFAULT_LIMITS": "run",
    "DivergenceError": "run", "Trajectory": "run", "simulate": "run",
}

__all__ = list(_EXPORTS)


def __getattr__(name: str):
    if name in _EXPORTS:
        value = getattr(importlib.import_module(f"{__name__}.{_EXPORTS[name]}"), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__():
    return sorted(set(globals()) | set(__all__))
