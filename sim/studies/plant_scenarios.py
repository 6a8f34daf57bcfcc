"""Scenarios of the user-defined plants: a record in the plant's file, run by ``hover-sim run``.

A user-defined plant (:class:`design.registry.PlantEntry` with ``hover=False``; the field's
benchmark problems of :mod:`sim.studies.benchmarks`) is one module giving

* ``plant(**parameters)``: a continuous python-control ``StateSpace`` or ``NonlinearIOSystem``
  (run by the engine through :func:`sim.export.pycontrol.plant_from_control`);
* ``DEFAULTS``: its parameters (optional);
* ``SCENARIOS``: ``{id: record}``, the scenarios ``hover-sim run <id>`` runs and
  ``hover-sim list`` lists.

A record (a dict; every key but ``law``, ``reference`` and ``duration_s`` optional):

``law``            ``"module:function"``, the control law, explicit: ``function(*, outputs, x0,
                   **law_options)`` returns a :class:`sim.engine.Controller` (a pure step
                   function) measuring the plant's ``outputs``.  The benchmarks' laws are not
                   hover controllers of the controller registry, so the record names them.
``law_options``    keyword arguments of the law (its design numbers).
``plant_options``  overrides of the plant's ``DEFAULTS``.
``reference``      a function of ``t`` (array in, array out, one column per reference input):
                   the name of a function of the plant's module, or ``"module:function"``.
``x0``             initial plant state (default zeros).
``duration_s``     simulated time (s).
``limits``         divergence bounds of :func:`sim.engine.simulate` (default
                   ``{"x": 1e6, "u": 1e6, "log": 1e12}``).
``description``, ``purpose``   one line each (``hover-sim list``).

These scenarios are never part of ``hover-sim paper`` (they are not the hover's; they are
not in the parameter file and leave its baseline alone).  A scenario id of the parameter file
takes precedence over a plant's scenario of the same id.
"""

from __future__ import annotations

import json
import math
import numbers
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from design.registry import plant_defaults, plant_entry, plant_module, plant_scenarios, resolve

__all__ = ["PlantScenario", "PlantRun", "PlantScenarioError", "plant_scenario_names",
           "plant_scenario", "run_plant_scenario", "write_plant_run", "DEFAULT_LIMITS"]

#: Divergence bounds when a record gives none.
DEFAULT_LIMITS = {"x": 1e6, "u": 1e6, "log": 1e12}
_KEYS = ("law", "law_options", "plant_options", "reference", "x0", "duration_s", "limits",
         "description", "purpose")


class PlantScenarioError(ValueError):
    """A plant scenario record is invalid or unknown (the message names the key)."""


@dataclass(frozen=True)
class PlantScenario:
    """One validated scenario record of a user-defined plant (see the module docstring)."""

    name: str
    plant: str
    law: str
    reference: str
    duration_s: float
    law_options: tuple = ()
    plant_options: tuple = ()
    x0: tuple | None = None
    limits: tuple = ()
    description: str = ""
    purpose: str = ""

    @property
    def law_name(self) -> str:
        """Short name of the law (its function's module), e.g. ``'siso_mrac'``."""
        return self.law.partition(":")[0].rsplit(".", 1)[-1]


@dataclass(frozen=True)
class PlantRun:
    """A run of a plant scenario.

    Attributes
    ----------
    scenario : PlantScenario
    trajectory : sim.engine.Trajectory or None
        None when the run diverged.
    diverged : str or None
        The divergence text (time, signal, value).
    metrics : dict or None
        ``final`` (the law's logs at the end), ``final_state``, ``max_abs_state`` (whole run),
        ``late_max_abs_state`` (last 10 % of the run), ``max_abs_input``; None when diverged.
    """

    scenario: PlantScenario
    trajectory: object
    diverged: str | None
    metrics: dict | None


def plant_scenario_names() -> tuple[str, ...]:
    """Scenario ids of the registered user-defined plants, in registry order."""
    return tuple(plant_scenarios())


def _fail(msg: str):
    raise PlantScenarioError(msg)


def _number(where, v):
    if isinstance(v, bool) or not isinstance(v, numbers.Real) or not math.isfinite(v):
        _fail(f"{where}: expected a finite number, got {v!r}")
    return float(v)


def plant_scenario(name: str) -> PlantScenario:
    """The validated record of plant scenario ``name``.

    Raises
    ------
    PlantScenarioError
        Unknown id, unknown key, missing or wrongly typed value.
    """
    table = plant_scenarios()
    if name not in table:
        _fail(f"scenario: {name!r} is no scenario of a registered plant (they are "
              f"{', '.join(table) or 'none'})")
    plant, rec = table[name]
    where = f"{plant}.SCENARIOS[{name!r}]"
    for key in rec:
        if key not in _KEYS:
            _fail(f"{where}.{key}: unknown key (expected one of {', '.join(_KEYS)})")
    for key in ("law", "reference", "duration_s"):
        if key not in rec:
            _fail(f"{where}.{key}: missing")
    for key in ("law", "reference", "description", "purpose"):
        if key in rec and not isinstance(rec[key], str):
            _fail(f"{where}.{key}: expected a string, got {rec[key]!r}")
    if ":" not in rec["law"]:
        _fail(f"{where}.law: expected 'module:function', got {rec['law']!r}")
    duration = _number(f"{where}.duration_s", rec["duration_s"])
    if duration <= 0:
        _fail(f"{where}.duration_s: must be > 0, got {duration!r}")
    tables = {}
    for key in ("law_options", "plant_options", "limits"):
        v = rec.get(key, {})
        if not isinstance(v, dict):
            _fail(f"{where}.{key}: expected a table, got {type(v).__name__}")
        tables[key] = tuple(sorted(v.items()))
    for k, v in tables["limits"]:
        _number(f"{where}.limits.{k}", v)
    x0 = rec.get("x0")
    if x0 is not None:
        if not isinstance(x0, (list, tuple)):
            _fail(f"{where}.x0: expected a list of numbers, got {x0!r}")
        x0 = tuple(_number(f"{where}.x0[{i}]", v) for i, v in enumerate(x0))
    return PlantScenario(name=name, plant=plant, law=rec["law"], reference=rec["reference"],
                         duration_s=duration, x0=x0, description=rec.get("description", ""),
                         purpose=rec.get("purpose", ""), **tables)


def _reference(sc: PlantScenario):
    ref = sc.reference if ":" in sc.reference else getattr(plant_module(sc.plant), sc.reference,
                                                            None)
    if ref is None:
        _fail(f"{sc.plant}.SCENARIOS[{sc.name!r}].reference: the plant's module has no "
              f"function {sc.reference!r}")
    try:
        return resolve(ref)
    except ValueError as exc:
        _fail(f"{sc.plant}.SCENARIOS[{sc.name!r}].reference: {exc}")


def run_plant_scenario(name: str, *, duration: float | None = None,
                       engine: str = "auto") -> PlantRun:
    """Simulate plant scenario ``name``.

    Parameters
    ----------
    name : str
        A :func:`plant_scenario_names` id.
    duration : float, optional
        Simulated time (s); default the record's ``duration_s``.
    engine : {'auto', 'sx', 'compiled'}
        :func:`sim.engine.simulate`'s engine; ``'auto'`` is ``'sx'`` here (these loops are
        small; a C build would cost more than it saves).

    Returns
    -------
    PlantRun
        A divergence (:class:`sim.engine.DivergenceError`) is recorded, not raised.
    """
    from sim.engine import DivergenceError, build_closed_loop, simulate
    from sim.export.pycontrol import plant_from_control

    sc = plant_scenario(name)
    params = {**plant_defaults(sc.plant), **dict(sc.plant_options)}
    sys = plant_module(sc.plant).plant(**params)
    pl, sensor = plant_from_control(sys, name=sc.plant)
    nx = pl.rhs.numel_in(0)
    x0 = np.zeros(nx) if sc.x0 is None else np.asarray(sc.x0, float)
    if x0.size != nx:
        _fail(f"{sc.plant}.SCENARIOS[{name!r}].x0: expected {nx} values (the plant's states "
              f"{', '.join(pl.state_names)}), got {x0.size}")
    ctrl = resolve(sc.law)(outputs=tuple(sensor.measurement_names), x0=tuple(x0),
                           **dict(sc.law_options))
    loop = build_closed_loop(pl, ctrl, plant_dt=ctrl.dt, sensor=sensor)
    T = sc.duration_s if duration is None else float(duration)
    n = round(T / ctrl.dt)
    T = n * ctrl.dt
    t = np.arange(n + 1) * ctrl.dt
    ref = np.asarray(_reference(sc)(t), float)
    ref = ref.reshape(t.size, -1)
    limits = {**DEFAULT_LIMITS, **dict(sc.limits)}
    try:
        tr = simulate(loop, x0=x0, duration=T, reference=ref, limits=limits,
                      engine="sx" if engine == "auto" else engine)
    except DivergenceError as exc:
        from sim.studies.paper import _divergence_text

        return PlantRun(sc, None, _divergence_text(exc), None)
    x, u = np.asarray(tr.x), np.asarray(tr.u)
    late = tr.t >= tr.t[-1] - 0.1 * T
    metrics = {
        "plant": sc.plant, "law": sc.law, "duration_s": float(T),
        "final": {k: float(v) for k, v in zip(tr.log_names, tr.log[-1])},
        "final_state": {k: float(v) for k, v in zip(pl.state_names, x[-1])},
        "max_abs_state": {k: float(v) for k, v in zip(pl.state_names, np.abs(x).max(0))},
        "late_max_abs_state": {k: float(v) for k, v in
                               zip(pl.state_names, np.abs(x[late]).max(0))},
        "max_abs_input": float(np.abs(u).max()),
    }
    return PlantRun(sc, tr, None, metrics)


def write_plant_run(run: PlantRun, out, *, figures: bool = True) -> list[Path]:
    """Write ``metrics.json``, ``trajectory.npz`` (SI, every step) and, with ``figures``,
    ``supp_plant_run.png`` (outputs and reference; the law's logs) into ``out``."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    written = []
    (out / "metrics.json").write_text(metrics_json(run), encoding="utf-8")
    written.append(out / "metrics.json")
    if run.trajectory is None:
        return written
    tr = run.trajectory
    np.savez_compressed(out / "trajectory.npz", t=tr.t, x=tr.x, u=tr.u, log=tr.log,
                        reference=tr.reference, state_names=np.array(tr.state_names),
                        log_names=np.array(tr.log_names))
    written.append(out / "trajectory.npz")
    if figures:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, (a0, a1) = plt.subplots(2, 1, figsize=(6.4, 4.2), sharex=True)
        for i, nm in enumerate(tr.state_names):
            a0.plot(tr.t, tr.x[:, i], label=nm)
        a0.plot(tr.t, np.asarray(tr.reference).reshape(tr.t.size, -1)[:, 0], "k:", lw=0.8,
                label="reference")
        a0.legend(fontsize=7)
        a0.set_title(f"{run.scenario.name}: {plant_entry(run.scenario.plant).title}",
                     fontsize=9)
        for i, nm in enumerate(tr.log_names):
            a1.plot(tr.t, tr.log[:, i], label=nm)
        a1.legend(fontsize=6, ncol=4)
        a1.set_xlabel("t (s)")
        fig.tight_layout()
        fig.savefig(out / "supp_plant_run.png", dpi=80)
        plt.close(fig)
        written.append(out / "supp_plant_run.png")
    return written


def metrics_json(run: PlantRun) -> str:
    """``{"scenarios": {id: metrics}, "diverged": {id: text}}`` as JSON text."""
    body = {"scenarios": {} if run.metrics is None else {run.scenario.name: run.metrics},
            "diverged": {run.scenario.name: run.diverged} if run.diverged else {}}
    return json.dumps(body, indent=2, allow_nan=False) + "\n"
