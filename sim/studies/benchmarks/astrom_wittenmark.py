"""Astrom & Wittenmark's first-order MRAC example (Adaptive Control, 2nd ed., Examples 5.2 and
5.7): the plant ``y' = -a y + b u`` with ``a = 1``, ``b = 0.5``, the model ``am = bm = 2``, a
square-wave command of amplitude 1 and period 20 s (``2 pi / 0.1`` in the book's figures is
close to it; the period is a stated input here).

A plant of the registry (:data:`design.registry.BUILTIN_PLANTS`, ``astrom_wittenmark``): its
``plant``, ``DEFAULTS`` and ``SCENARIOS`` (``hover-sim run astrom_wittenmark_mit``,
``hover-sim run astrom_wittenmark_lyapunov``; :mod:`sim.studies.plant_scenarios`)."""

from __future__ import annotations

import numpy as np

__all__ = ["A", "B", "AM", "BM", "DEFAULTS", "SCENARIOS", "plant", "command", "run"]

A, B = 1.0, 0.5
AM, BM = 2.0, 2.0

#: The plant's parameters (``y' = -a y + b u``).
DEFAULTS = {"a": A, "b": B}


def _scenario(rule: str) -> dict:
    return {"description": f"Astrom & Wittenmark's first-order MRAC, {rule} rule: 0.5/(s+1) "
                           "following 2/(s+2), square wave +-1 of period 20 s, 400 s",
            "law": "sim.studies.benchmarks.siso_mrac:scenario_law",
            "law_options": {"am": AM, "bm": BM, "gamma": 1.0, "theta0": [0.0, 0.0],
                            "rule": rule, "dt": 0.01},
            "reference": "command", "duration_s": 400.0,
            "purpose": "the gains converge to the ideal bm/b and (am - a)/b"}


#: The book's two adaptation rules, each a scenario (``hover-sim run <id>``).
SCENARIOS = {f"astrom_wittenmark_{rule}": _scenario(rule) for rule in ("mit", "lyapunov")}


def plant(a: float = A, b: float = B):
    """``b / (s + a)`` as a continuous python-control ``StateSpace`` (state and output ``y``,
    input ``u``)."""
    import control

    return control.ss([[-a]], [[b]], [[1.0]], [[0.0]], name="aw", states=["y"], inputs=["u"],
                      outputs=["y"])


def command(t, period: float = 20.0, amplitude: float = 1.0):
    """Square wave ``+-amplitude`` starting high."""
    t = np.asarray(t, dtype=float)
    return np.where(np.floor(t / (period / 2)) % 2 == 0, amplitude, -amplitude)


def run(design, *, duration: float, plant_sys=None, reference=None):
    """Simulate the loop of ``design`` (a :class:`sim.studies.benchmarks.siso_mrac.SisoMRAC`) on the
    plant; returns the engine :class:`~sim.engine.Trajectory`."""
    from sim.studies.benchmarks.siso_mrac import siso_mrac_controller
    from sim.engine import build_closed_loop, simulate
    from sim.export.pycontrol import plant_from_control

    pl, sensor = plant_from_control(plant() if plant_sys is None else plant_sys)
    ctrl = siso_mrac_controller(design, output=sensor.measurement_names[0])
    loop = build_closed_loop(pl, ctrl, plant_dt=design.dt, sensor=sensor)
    n = round(duration / design.dt)
    t = np.arange(n + 1) * design.dt
    ref = command(t) if reference is None else reference(t)
    return simulate(loop, x0=np.zeros(pl.rhs.numel_in(0)), duration=duration,
                    reference=ref[:, None], engine="sx",
                    limits={"x": 1e6, "u": 1e6, "log": 1e6})
