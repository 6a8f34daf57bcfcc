"""Numerical simulation of hover-adaptive: closed loops, test signals, metrics and figures.

Generic layer (never imports SymPy, ``derive`` or ``design``; CasADi + NumPy only):

``engine``   plant/controller composition, RK4 + zero-order hold, chunked ``mapaccum`` runs
             (:class:`~sim.engine.Plant`, :class:`~sim.engine.Controller`,
             :func:`~sim.engine.build_closed_loop`, :func:`~sim.engine.simulate`,
             :class:`~sim.engine.Trajectory`, :class:`~sim.engine.DivergenceError`)
``signals``  square-wave reference, steps, drift-free time grid (Section V inputs)
``metrics``  overshoot and settling time (Eq. 11), RMS, peak, recovery time, final value
``figures``  PNG plot helpers for Fig. 4-28 (matplotlib loaded only when a plot is drawn)

Everything is loaded on first attribute access: ``import sim`` itself loads neither CasADi nor
matplotlib.  Other submodules of the package (controllers, scenarios, CLI) are reachable as
``sim.<name>`` in the same way.
"""

from __future__ import annotations

import importlib

_EXPORTS = {
    "DivergenceError": "engine", "Plant": "engine", "Controller": "engine",
    "ClosedLoop": "engine", "Trajectory": "engine", "rk4_step": "engine",
    "rk4_function": "engine", "build_closed_loop": "engine", "simulate": "engine",
    "signal_axis": "engine",
    "square_wave": "signals", "step": "signals", "time_grid": "signals",
    "step_count": "signals",
    "StepMetrics": "metrics", "step_response_metrics": "metrics", "rms": "metrics",
    "peak_abs": "metrics", "recovery_time": "metrics", "final_value": "metrics",
    "plot_tracking": "figures", "plot_error": "figures", "plot_input": "figures",
    "plot_estimates": "figures",
}
_SUBMODULES = ("engine", "signals", "metrics", "figures")

__all__ = list(_SUBMODULES) + list(_EXPORTS)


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
