"""Numerical simulation of hover-adaptive, in rooms (CasADi + NumPy; never SymPy).

``engine``       plant/controller composition, RK4 + zero-order hold, chunked ``mapaccum``
                 runs, the compiled and batch engines, test signals (:mod:`sim.engine`)
``plants``       the rigid body and its linearization, the voltage-driven rig with its
                 actuator and sensor (:mod:`sim.plants`)
``controllers``  one module per controller: its discrete law as a pure CasADi step
``studies``      scenarios, the paper run, Monte Carlo, tuning, benchmarks
``output``       typed results, metrics, figures, the report, trajectory files
``export``       the controllers as C99 code
``commands``     the ``hover-sim`` and ``hover-design`` command lines

A room imports only the rooms below it: engine < plants, controllers < output < export <
studies < commands (the engine imports nothing from the other rooms; plants and controllers not
each other; ``tests/test_architecture.py`` checks every import).

The names below are re-exported and loaded on first attribute access: ``import sim`` itself
loads neither CasADi nor matplotlib.  The subpackages are reachable as ``sim.<name>``.
"""

from __future__ import annotations

import importlib

_EXPORTS = {
    "DivergenceError": "engine", "Plant": "engine", "Controller": "engine",
    "ClosedLoop": "engine", "Trajectory": "engine", "rk4_step": "engine",
    "rk4_function": "engine", "build_closed_loop": "engine", "simulate": "engine",
    "signal_axis": "engine",
    "square_wave": "engine.signals", "step": "engine.signals", "time_grid": "engine.signals",
    "step_count": "engine.signals",
    "StepMetrics": "output.metrics", "step_response_metrics": "output.metrics",
    "rms": "output.metrics", "peak_abs": "output.metrics", "recovery_time": "output.metrics",
    "final_value": "output.metrics",
    "plot_tracking": "output.figures", "plot_error": "output.figures",
    "plot_input": "output.figures", "plot_estimates": "output.figures",
}
_SUBPACKAGES = ("engine", "plants", "controllers", "studies", "output", "export", "commands")

__all__ = list(_SUBPACKAGES) + list(_EXPORTS)


def __getattr__(name: str):
    if name in _EXPORTS:
        value = getattr(importlib.import_module(f"{__name__}.{_EXPORTS[name]}"), name)
        globals()[name] = value
        return value
    if not name.startswith("_"):
        try:
            return importlib.import_module(f"{__name__}.{name}")
        except ModuleNotFoundError as exc:
            if exc.name != f"{__name__}.{name}":
                raise
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__():
    return sorted(set(globals()) | set(__all__))
