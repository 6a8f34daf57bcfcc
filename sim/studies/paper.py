"""Reproduce Section V: run every scenario, measure, plot the paper's figures, judge the claims.

:func:`run_paper` runs all :data:`sim.studies.scenarios.SCENARIOS` (plus the supplementary variants of
:data:`sim.output.report.SUPPLEMENTARY_SCENARIOS`) with one parameter set and writes, under ``out``::

    metrics.json                 {"schema_version": 2, "scenarios": {id: {axis: {metric: value}}},
                                 "diverged": {...}}: only the metric families that apply;
                                 "inf" = not settled, "nan" = not measurable (sim.output.results;
                                 definitions in sim.output.evaluate; read back: sim.output.results.read_metrics)
    claims.json                  the judged claims of Sections V-VI (sim.output.report.CLAIMS)
    report.md                    header, claims table, metrics per scenario, figure links
    <scenario>/figNN_*.png       the paper's figures (Fig. 4-28) for that scenario
    <scenario>/trajectory.npz    trajectory, SI units (rad, rad/s, N m), versioned, compressed,
                                 at NPZ_RATE_HZ (``full_rate``: every plant step)
                                 (sim.output.trajectory_files; read back: read_trajectory)
    <scenario>/trajectory.csv    only with ``csv``: decimated to 100 Hz (degrees, N m)

:func:`run_one` does the same for one scenario (the ``hover-sim run`` command).  A scenario that
diverges (:class:`sim.engine.DivergenceError`) is recorded with its message and gets neither
metrics nor figures: nothing is ever plotted from a diverged run.

Outputs a user can keep: each scenario's files are written into a temporary folder next to
the target and moved into place only when all of them are written, replacing the files of an
earlier run (figures, trajectories, ``metrics.json``; other files are left alone); a diverged
scenario's earlier files are removed (an empty folder is removed too).  ``metrics.json``,
``claims.json`` and ``report.md`` are written atomically, and those of an earlier run are
removed when a paper run starts.  :func:`sim.output.staging.check_out_dir` checks an output
folder before any simulation starts (creating nothing), and the commands stage the whole folder
(:func:`sim.output.staging.staged_output`).
"""

from __future__ import annotations

import json
import math
import os
import shutil
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Mapping, Sequence

from design._cli import raise_if_interrupted
from sim.output.staging import check_out_dir  # noqa: F401  (re-exported: one rule)
from design.parameters import ConfigError
from design.registry import PLANT_KINDS
from design.suggest import unknown_name
from sim.output.evaluate import METRIC_NAMES
from sim.output.progress import progress_line
from sim.output.report import (SUPPLEMENTARY_SCENARIOS, Assessment, assess_all, render_report,
                               rig_section)
from sim.output.results import metrics_to_json
from sim.output.scenario_figures import scenario_figures
from sim.output.trajectory_files import NPZ_RATE_HZ, write_trajectories

__all__ = [
    "ScenarioOutcome",
    "PaperResult",
    "run_paper",
    "run_one",
    "write_trajectories",
    "NPZ_RATE_HZ",
    "metrics_to_json",
    "variant_parameters",
    "check_out_dir",
    "written_figures",
]


# --------------------------------------------------------------------------------------------
# results
# --------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class ScenarioOutcome:
    """One scenario of a paper run.

    Attributes
    ----------
    name : str
        Scenario id (a :data:`SCENARIOS` key or a supplementary variant).
    plant : str
        'nonlinear' or 'linear'.
    metrics : dict or None
        ``{axis: {metric: float}}``; None when the run diverged.
    diverged : str or None
        The :class:`DivergenceError` message (time, signal, axis) when it diverged.
    failed : str or None
        Why the scenario could not be run at all (a design or set-up failure on these
        parameter values, e.g. :class:`design.parameters.ConfigError` or an arithmetic error),
        naming the keys involved; None when it ran.
    figures, trajectories : tuple of Path
        The PNG figures and the trajectory files (``.npz``, ``.csv``) written.
    sim_seconds, metrics_seconds, figure_seconds, trajectory_seconds : float
        Wall-clock times of the simulation (including CasADi construction), the metrics, the
        figures and the trajectory files.

    Notes
    -----
    ``metrics`` is :meth:`sim.output.results.SimResult.metrics`: axes pitch, roll, yaw, angles in
    degrees, only the metric families that apply to the scenario.
    """

    name: str
    plant: str
    metrics: dict | None
    diverged: str | None
    failed: str | None = None
    figures: tuple[Path, ...] = ()
    trajectories: tuple[Path, ...] = ()
    sim_seconds: float = 0.0
    metrics_seconds: float = 0.0
    figure_seconds: float = 0.0
    trajectory_seconds: float = 0.0

    @property
    def verdict(self):
        """:class:`sim.output.verdict.ScenarioVerdict`: bounded and tracking (the one "stable")."""
        from sim.output.verdict import scenario_verdict

        return scenario_verdict(self.name, self.metrics, diverged=self.diverged,
                                failed=self.failed)


@dataclass(frozen=True)
class PaperResult:
    """Everything :func:`run_paper` produced.

    Attributes
    ----------
    out : Path
        Output directory.
    outcomes : tuple of ScenarioOutcome
        One per scenario run (including the supplementary variants), in run order.
    metrics : dict
        ``{scenario: {axis: {metric: float}}}`` of the scenarios that did not diverge.
    assessments : tuple of sim.output.report.Assessment
        The judged claims (:data:`sim.output.report.CLAIMS`).
    metrics_path, claims_path, report_path : Path
        ``metrics.json``, ``claims.json`` and ``report.md`` under ``out``.
    timings : dict
        ``simulation_s``, ``metrics_s``, ``figures_s``, ``trajectories_s``, ``total_s``.
    """

    out: Path
    outcomes: tuple[ScenarioOutcome, ...]
    metrics: dict
    assessments: tuple[Assessment, ...]
    metrics_path: Path
    claims_path: Path
    report_path: Path
    timings: dict = field(default_factory=dict)

    @property
    def diverged(self) -> dict[str, str]:
        """Scenario name -> divergence message, for the runs that diverged.

        Returns
        -------
        dict of str -> str
        """
        return {o.name: o.diverged for o in self.outcomes if o.diverged}

    @property
    def failed(self) -> dict[str, str]:
        """Scenario name -> why it could not be run (design or set-up failure).

        Returns
        -------
        dict of str -> str
        """
        return {o.name: o.failed for o in self.outcomes if o.failed}


# --------------------------------------------------------------------------------------------
# helpers
# --------------------------------------------------------------------------------------------

def variant_parameters(params, overrides: Mapping[str, Mapping[str, object]]):
    """``params`` with some keys replaced (validated again).

    Parameters
    ----------
    params : design.parameters.ParameterSet
        Base parameter set.
    overrides : dict
        ``{section: {key: value}}``, e.g. ``{'mrac_of': {'wiring': 'authors'}}``.

    Returns
    -------
    design.parameters.ParameterSet
        The new set; its ``source`` names the base source and the overrides.

    Raises
    ------
    KeyError
        When a section of ``overrides`` is not a section of ``params``.
    design.parameters.ConfigError
        When the modified set does not validate (unknown key, wrong type, out of range).
    """
    from design.parameters import parameters_from_dict

    data = params.to_dict()
    for section, values in overrides.items():
        data[section] = {**data[section], **values}
    label = ", ".join(f"{s}.{k} = {v!r}" for s, kv in overrides.items() for k, v in kv.items())
    return parameters_from_dict(data, source=f"{params.source} with {label}", overlay=False)


# --------------------------------------------------------------------------------------------
# one scenario, all scenarios
# --------------------------------------------------------------------------------------------

def _scenario_info(name: str) -> dict:
    from sim.studies.scenarios import SCENARIOS

    spec = SCENARIOS.get(name)
    if spec is None:
        return {}
    figs = getattr(spec, "figures", None) or getattr(spec, "paper_figures", None)
    if isinstance(figs, (tuple, list)):
        figs = ", ".join(str(f) for f in figs)
    return {"description": getattr(spec, "description", ""), "figures": figs or "",
            "plant": getattr(spec, "plant", None) or getattr(spec, "default_plant", "")}


#: The files a scenario run writes into its folder (glob patterns); only these are ever
#: replaced or removed there.
RESULT_FILES = ("trajectory.npz", "trajectory.csv", "metrics.json", "fig[0-9][0-9]_*.png",
                "supp_*.png", "rig_voltages.png")
#: The files of a paper run at the top of its folder.
PAPER_FILES = ("metrics.json", "claims.json", "report.md")


def _result_files(folder: Path):
    if not folder.is_dir():
        return []
    return sorted({p for pat in RESULT_FILES for p in folder.glob(pat) if p.is_file()})


def written_figures(folder) -> tuple[Path, ...]:
    """The PNG figures that exist in a scenario folder after its files were written (sorted).

    The report lists these, not the catalogue: a figure that was not written is never linked.

    Parameters
    ----------
    folder : str or os.PathLike

    Returns
    -------
    tuple of Path
        ``folder/<name>.png`` files, by name; empty when the folder does not exist.
    """
    folder = Path(folder)
    if not folder.is_dir():
        return ()
    return tuple(sorted(p for p in folder.glob("*.png") if p.is_file()))


def _clear_results(folder: Path, keep=()) -> None:
    """Remove the files of an earlier run from ``folder`` (all but ``keep`` names); remove the
    folder when it is left empty."""
    folder = Path(folder)
    for p in _result_files(folder):
        if p.name not in keep:
            p.unlink()
    if not keep and folder.is_dir() and not any(folder.iterdir()):
        folder.rmdir()


def _write_text_atomic(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` through a temporary file in the same folder."""
    path = Path(path)
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}")   # normal permissions (umask)
    try:
        tmp.write_text(text, encoding="utf-8")
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def _render(name: str, result, out: Path, figures: bool, trajectories: bool,
            full_rate: bool = False, csv: bool = False, extra: Mapping[str, str] | None = None):
    """Figures and trajectory files of one result (runs in a worker process or inline).

    Everything is written into a temporary folder next to ``out`` and moved into ``out`` when
    complete; the result files of an earlier run that this one does not write are removed."""
    out = Path(out)
    real = out.absolute()
    real.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{real.name or 'out'}.tmp-", dir=real.parent))
    try:
        t0 = time.perf_counter()
        figs = scenario_figures(result, tmp, name=name) if figures else ()
        t1 = time.perf_counter()
        trajs = ()
        if trajectories:
            trajs = tuple(p for p in write_trajectories(
                result, tmp, npz_rate_hz=None if full_rate else NPZ_RATE_HZ, csv=csv)
                if p is not None)
        for fname, text in (extra or {}).items():
            (tmp / fname).write_text(text, encoding="utf-8")
        t2 = time.perf_counter()
        written = [p.name for p in tmp.iterdir()]
        real.mkdir(parents=True, exist_ok=True)
        _clear_results(real, keep=written)
        for fname in written:
            os.replace(tmp / fname, real / fname)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return (tuple(out / p.name for p in figs), tuple(out / p.name for p in trajs),
            t1 - t0, t2 - t1)


def _simulate(name: str, params, *, duration, plant, base, engine="auto"):
    """``(result or None, metrics or None, divergence text or None, sim_s, metrics_s)``."""
    from sim.engine import DivergenceError
    from sim.studies.scenarios import run_scenario

    t0 = time.perf_counter()
    try:
        result = run_scenario(base or name, params, duration=duration, plant=plant,
                              engine=engine)
    except DivergenceError as exc:
        return None, None, _divergence_text(exc), time.perf_counter() - t0, 0.0
    t1 = time.perf_counter()
    metrics = result.metrics()
    return result, metrics, None, t1 - t0, time.perf_counter() - t1


def run_one(name: str, params, *, out: Path | None, duration: float | None = None,
            plant: str | None = None, figures: bool = True, trajectories: bool = True,
            base: str | None = None, full_rate: bool = False, csv: bool = False,
            write_metrics: bool = False, engine: str = "auto"
            ) -> tuple[ScenarioOutcome, object | None]:
    """Run one scenario: simulate, measure, plot, save; returns ``(outcome, SimResult|None)``.

    ``base`` names the :data:`SCENARIOS` entry to run when ``name`` is a variant id.  A
    :class:`DivergenceError` is caught and recorded (``outcome.diverged``); nothing is plotted.

    Parameters
    ----------
    name : str
        Scenario id (or variant id, with ``base``).
    params : design.parameters.ParameterSet
        Parameter set.
    out : Path or None
        Output directory of the figures and trajectory files; None = write nothing.
    duration : float, optional
        Simulated time (s); default ``simulation.duration_s``.
    plant : {'nonlinear', 'linear'}, optional
        Override the scenario's default plant.
    figures, trajectories : bool
        Draw the figures / write the trajectory files (default True).
    base : str, optional
        The :data:`SCENARIOS` entry to run when ``name`` is a variant id.
    full_rate, csv : bool
        Keep every plant step in ``trajectory.npz`` (default: :data:`NPZ_RATE_HZ`) / also
        write ``trajectory.csv`` (default False).
    write_metrics : bool
        Also write ``metrics.json`` (``{"scenarios": {name: ...}, "diverged": {}}``) in ``out``.
    engine : {'auto', 'sx', 'compiled'}
        Simulation engine (:func:`sim.engine.simulate`).

    Returns
    -------
    tuple of (ScenarioOutcome, SimResult or None)
        The outcome, and the result (None when the run diverged).

    Raises
    ------
    TypeError, ValueError
        As :func:`sim.studies.scenarios.run_scenario` (unknown scenario or plant, bad parameter set or
        duration); a :class:`DivergenceError` is not raised but recorded.
    """
    result, metrics, div, ts, tm = _simulate(name, params, duration=duration, plant=plant,
                                             base=base, engine=engine)
    if result is None:
        if out is not None:
            _clear_results(Path(out))
        kind = plant or _scenario_info(base or name).get("plant", "")
        return ScenarioOutcome(name=name, plant=str(kind), metrics=None, diverged=div,
                               sim_seconds=ts), None
    from sim.output.verdict import scenario_verdict, verdicts_json

    extra = {"metrics.json": metrics_to_json(
        {name: metrics}, diverged={},
        verdicts=verdicts_json([scenario_verdict(name, metrics)]))} if write_metrics else None
    figs, trajs, tf, tt = ((), (), 0.0, 0.0) if out is None else \
        _render(name, result, Path(out), figures, trajectories, full_rate, csv, extra)
    return (ScenarioOutcome(name=name, plant=str(result.plant), metrics=metrics, diverged=None,
                            figures=figs, trajectories=trajs, sim_seconds=ts,
                            metrics_seconds=tm, figure_seconds=tf, trajectory_seconds=tt),
            result)


def _failure_text(exc) -> str:
    """One line: why a scenario could not be run (the problems of a ConfigError, joined)."""
    from design.parameters import ConfigError

    if isinstance(exc, ConfigError):
        return "; ".join(" ".join(str(p).split()) for p in exc.problems)
    return f"{type(exc).__name__}: {' '.join(str(exc).split())}"


def _divergence_text(exc) -> str:
    """One line: time, signal, axis, value (and the bound when one applied)."""
    axis = f" on axis {exc.axis}" if getattr(exc, "axis", None) else ""
    limit = getattr(exc, "limit", math.inf)
    bound = f" (limit {limit:.6g})" if math.isfinite(limit) else " (non-finite)"
    return (f"diverged at t = {exc.time:.3f} s: signal '{exc.signal}'{axis} = "
            f"{exc.value:.6g}{bound}")


def _beside_sections(besides: Mapping[str, str], kept: Mapping[str, object], out: Path,
                     figures: bool) -> tuple[str, ...]:
    """The report sections of the scenarios run ``beside`` another (both runs finished): for
    a concurrent-learning run (it logs the stack's ``sigma_min``) beside an inertia-estimating
    law, :func:`sim.studies.concurrent.report_section` with its figures
    (``<id>/supp_concurrent_<axis>.png``, drawn after the scenario's own files)."""
    from sim.studies.concurrent import comparison_from_results, plot_comparison, report_section

    sections = []
    for name, other in besides.items():
        a, b = kept.get(other), kept.get(name)
        if a is None or b is None or "sigma_min" not in b.estimates or \
                "inertia_hat" not in a.estimates:
            continue
        cmp = comparison_from_results(a, b, names=(other, name))
        paths = plot_comparison(cmp, out / name, prefix="supp_concurrent") if figures else []
        sections.append(report_section(cmp, names=(other, name), figures=paths, base=out))
    return tuple(sections)


def run_paper(params, *, out: Path, progress: Callable[[str], None] | None = print,
              figures: bool = True, trajectories: bool = True, supplementary: bool = True,
              scenarios: Sequence[str] | None = None, workers: int | None = None,
              full_rate: bool = False, csv: bool = False,
              plant: str | None = None, engine: str = "auto") -> PaperResult:
    """Run every scenario of Section V with ``params`` and write the reproduction under ``out``.

    The simulations run one after the other in this process; the figures and trajectory files
    of each finished scenario are drawn by ``workers`` worker processes meanwhile (matplotlib
    is the slow part).

    Parameters
    ----------
    params : design.parameters.ParameterSet
        Parameter set of every scenario (variants: with their overrides).
    out : Path
        Output directory (created).
    progress : callable, optional
        Receives one line per scenario (with its elapsed times); None = silent.
    figures, trajectories : bool
        Draw the figures / write the trajectory files (default True).
    supplementary : bool
        Also run :data:`sim.output.report.SUPPLEMENTARY_SCENARIOS` (e.g. the authors' OF wiring).
    scenarios : sequence of str, optional
        Subset of :data:`SCENARIOS` (default all, in registry order).
    workers : int, optional
        Worker processes for figures and files (default ``min(2, cpu_count)``; 0 = inline).
    full_rate, csv : bool
        Keep every plant step in the ``trajectory.npz`` files (default:
        :data:`NPZ_RATE_HZ`) / also write ``trajectory.csv`` (default False).
    plant : str, optional
        Run every scenario on this plant kind instead of its own (``'rig'``: the voltage-driven
        rig of :mod:`sim.plants.rig`; the supplementary scenarios whose own plant is this kind, e.g.
        Quanser's ``lqr``, run too, and the report adds a rig section).
    engine : {'auto', 'sx', 'compiled'}
        Simulation engine of every scenario (:func:`sim.engine.simulate`; 'auto': compiled C
        for long runs when a C compiler exists).

    Returns
    -------
    PaperResult

    Raises
    ------
    ValueError
        When ``scenarios`` names an unknown scenario.

    Notes
    -----
    Writes ``metrics.json``, ``claims.json``, ``report.md`` and per scenario its figures and
    trajectories (see the module docstring).  Metrics and the report are in degrees, N m and
    s; the trajectory ``.npz`` files in SI units (rad, rad/s, N m).
    """
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    for fname in PAPER_FILES:  # an earlier run's report must not outlive a failed run
        (out / fname).unlink(missing_ok=True)
    say = progress or (lambda _line: None)
    main = [n for n, rec in params.scenarios if not rec.supplementary]
    names = main if scenarios is None else list(scenarios)
    for n in names:
        if n not in params.scenario_names:
            raise ValueError(f"scenarios: {unknown_name('scenario', n, params.scenario_names)}")
    if plant is not None and plant not in PLANT_KINDS:
        raise ValueError(f"plant: must be one of {', '.join(map(repr, PLANT_KINDS))}, got "
                         f"{plant!r}")
    jobs = [(n, None, params, plant, figures and params.scenario(n).plot) for n in names]
    besides = {}     # supplementary id -> the scenario it runs beside (report comparison)
    if supplementary:
        chosen = {params.scenario(n).controller for n in names}
        for n, rec in params.scenarios:
            beside = plant is None and rec.beside in names
            if rec.supplementary and rec.paper_run and n not in names and (
                    rec.controller in chosen or beside
                    or (plant is not None and rec.plant == plant)):
                jobs.append((n, None, params, plant, figures and rec.plot))
                if beside:
                    besides[n] = rec.beside
    if workers is None:
        workers = min(2, os.cpu_count() or 1)
    render = figures or trajectories
    pool = None
    if render and workers > 0:
        import multiprocessing as mp
        from concurrent.futures import ProcessPoolExecutor

        # fork where available (no re-import of the caller's __main__), else spawn
        method = "fork" if "fork" in mp.get_all_start_methods() else "spawn"
        from design._cli import ignore_interrupts

        pool = ProcessPoolExecutor(max_workers=workers, mp_context=mp.get_context(method),
                                   initializer=ignore_interrupts)
    t_start = time.perf_counter()
    width = max(len(j[0]) for j in jobs) if jobs else 0
    pending, partial, kept = {}, {}, {}
    keep = set(besides) | set(besides.values())
    try:
        for k, (name, base, p, plant, figs_on) in enumerate(jobs, 1):
            raise_if_interrupted()
            try:
                result, metrics, div, ts, tm = _simulate(name, p, duration=None, plant=plant,
                                                         base=base, engine=engine)
                fail = None
            except (ConfigError, ArithmeticError) as exc:  # this scenario only; go on
                result = metrics = div = None
                ts = tm = 0.0
                fail = _failure_text(exc)
            kind = str(result.plant) if result is not None else str(
                plant or _scenario_info(base or name).get("plant", ""))
            partial[name] = dict(name=name, plant=kind, metrics=metrics, diverged=div,
                                 failed=fail, sim_seconds=ts, metrics_seconds=tm)
            if result is not None and name in keep:
                kept[name] = result
            if result is None:
                _clear_results(out / name)     # no stale files of an earlier run
            elif pool is not None:
                pending[name] = pool.submit(_render, name, result, out / name, figs_on,
                                            trajectories, full_rate, csv)
            else:
                pending[name] = _render(name, result, out / name, figs_on, trajectories,
                                        full_rate, csv)
            status = (f"failed: {fail}" if fail else div if div
                      else f"sim {ts:5.2f} s  metrics {tm:4.2f} s")
            say(progress_line(k, len(jobs), elapsed=time.perf_counter() - t_start,
                              label=name, label_width=width,
                              detail=f"{kind:<9}  {status}", unit="scenarios"))
        t_sims = time.perf_counter()
        outcomes = []
        for name, info in partial.items():
            job = pending.get(name)
            if job is not None:
                _figs, trajs, tf, tt = job.result() if pool is not None else job
                # the figures are the files that exist, not the ones the catalogue names
                info.update(figures=written_figures(out / name), trajectories=trajs,
                            figure_seconds=tf, trajectory_seconds=tt)
            outcomes.append(ScenarioOutcome(**info))
    except BaseException:     # an interrupt: stop the workers now, not after their queue
        if pool is not None:
            from design._cli import kill_pool

            kill_pool(pool)
            pool = None
        raise
    finally:
        if pool is not None:
            pool.shutdown(wait=True, cancel_futures=True)
    if render:
        n_fig = sum(len(o.figures) for o in outcomes)
        say(f"figures and files: {n_fig} PNGs, {sum(len(o.trajectories) for o in outcomes)} "
            f"trajectory files ({workers or 'no'} worker process(es), "
            f"{time.perf_counter() - t_sims:4.1f} s after the last simulation; elapsed "
            f"{time.perf_counter() - t_start:5.1f} s)")
    metrics = {o.name: o.metrics for o in outcomes if o.metrics is not None}
    diverged = {o.name: o.diverged for o in outcomes if o.diverged}
    failed = {o.name: o.failed for o in outcomes if o.failed}
    assessments = assess_all(metrics)
    timings = {"simulation_s": sum(o.sim_seconds for o in outcomes),
               "metrics_s": sum(o.metrics_seconds for o in outcomes),
               "figures_s": sum(o.figure_seconds for o in outcomes),
               "trajectories_s": sum(o.trajectory_seconds for o in outcomes),
               "workers": workers if render else 0}
    timings["total_s"] = time.perf_counter() - t_start

    metrics_path = out / "metrics.json"
    from sim.output.verdict import verdicts_json

    _write_text_atomic(metrics_path, metrics_to_json(
        metrics, diverged=diverged, extra={"failed": failed} if failed else None,
        verdicts=verdicts_json([o.verdict for o in outcomes])))
    claims_path = out / "claims.json"
    _write_text_atomic(claims_path, json.dumps({"claims": [a.to_dict() for a in assessments]},
                                               indent=2, allow_nan=False) + "\n")
    sim = params.simulation
    header = {
        "Parameter set": f"`{params.source}`",
        "Run": (f"duration {sim.duration_s:g} s, controller/plant rate {sim.rate_hz:g} Hz "
                f"(STR: h = {params.istr.h_s:g} s; finer plant steps: "
                + (", ".join(f"{n} {r.plant_dt_s:g} s" for n, r in params.scenarios
                             if r.plant_dt_s is not None) or "none") + "), "
                f"noise {sim.noise_std_deg:g} deg, reference +-{params.reference.amplitude_deg:g}"
                f" deg square wave, period {params.reference.period_s:g} s"),
        "Variants": (f"STR design '{params.istr.design}', MRAC Psi '{params.mrac_fsf.psi}', "
                     f"OF wiring '{params.mrac_of.wiring}', DR form '{params.mrac_dr.form}'"),
        "Supplementary runs": "; ".join(f"{v} = {sup.describe()} ({sup.purpose})" for v, sup
                                        in SUPPLEMENTARY_SCENARIOS.items()
                                        if v in {o.name for o in outcomes}) if supplementary
        else "none",
        "Timing": (f"simulations {timings['simulation_s']:.2f} s, figures "
                   f"{timings['figures_s']:.2f} s and files {timings['trajectories_s']:.2f} s "
                   f"(CPU time in {timings['workers']} worker process(es)), wall-clock total "
                   f"{timings['total_s']:.2f} s"),
        "Files": ("`metrics.json` (\"nan\" = not measurable, \"inf\" = not settled / never "
                  "recovered; only the metric families that apply), `claims.json`, "
                  + ("`<scenario>/trajectory.npz` (every plant step)" if full_rate else
                     f"`<scenario>/trajectory.npz` ({NPZ_RATE_HZ:g} Hz, compressed)")
                  + (" and `trajectory.csv`" if csv else "")),
    }
    infos = {}
    for o in outcomes:
        sup = SUPPLEMENTARY_SCENARIOS.get(o.name)
        info = dict(_scenario_info(o.name))
        if sup:
            info["description"] = (f"Supplementary: {sup.describe()} ({sup.purpose}). "
                                   + str(info.get("description", "")))
        info["plant"] = o.plant
        info["sim_seconds"] = o.sim_seconds
        infos[o.name] = info
    if plant is not None:
        header["Plant"] = (f"every scenario on the '{plant}' plant (the paper's claims below are "
                           f"judged on it, not on the paper's model)")
    extra_sections = ()
    if plant == "rig":
        extra_sections = (rig_section(params, outcomes),)
    extra_sections += _beside_sections(besides, kept, out, figures)
    report = render_report(metrics=metrics, assessments=assessments, header=header,
                           scenarios=infos, figures={o.name: o.figures for o in outcomes},
                           diverged=diverged, failed=failed, out_dir=out,
                           metric_order=METRIC_NAMES, sections=extra_sections)
    report_path = out / "report.md"
    _write_text_atomic(report_path, report)
    timings["total_s"] = time.perf_counter() - t_start
    return PaperResult(out=out, outcomes=tuple(outcomes), metrics=metrics,
                       assessments=assessments, metrics_path=metrics_path,
                       claims_path=claims_path, report_path=report_path, timings=timings)
