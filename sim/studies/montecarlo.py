"""Monte Carlo runs of one scenario: draws fixed before dispatch, batched runs, percentiles.

:func:`run_montecarlo` runs ``N`` simulations of one scenario whose uncertain quantities (true
inertias, disturbance, measurement noise, the adaptive laws' initial estimates) are drawn from
the distributions of the ``[montecarlo]`` section before dispatch (:mod:`sim.studies.draws`:
what is drawn and in which order); :mod:`sim.output.montecarlo_files` writes the summary and
``hover-sim montecarlo`` is :mod:`sim.commands.montecarlo`.

Dispatch
--------
The runs are split into tasks of ``runs_per_task`` contiguous run indices.  A task carries the
parameter set and its runs' draws (plain picklable data, never CasADi objects); the worker
builds the scenario's loop once per process (its per-process cache,
:func:`sim.studies.scenarios.scenario_loop`'s, with the compiled library loaded once) and
simulates the task's runs one after another, each in one call of the compiled whole-run
entry (:class:`sim.engine.compiled.CompiledRun`), computing each run's
:meth:`sim.output.results.SimResult.metrics` at once and dropping its record: a worker holds
one trajectory at a time.  It returns the task's metrics as one array (run x axis x metric)
with the diverged runs' statuses, not per-run objects (cheap to pickle).  Before a process
pool forks, the parent builds the loop and loads the library once, which the workers inherit.
Executors: ``'process'``
(:class:`concurrent.futures.ProcessPoolExecutor` with ``workers`` processes; one worker runs
inline), ``'dask'`` (a :class:`dask.distributed.Client` on ``scheduler``, or on a
``LocalCluster`` of ``workers`` processes), or any object with ``submit(fn, *args)``
returning futures with ``result()`` (a ``concurrent.futures.Executor``, a Dask ``Client``).
The engine (``'auto'``) is resolved once before dispatch, so every task uses the same.  A
run's numbers do not depend on which task or process ran it: the summary (less its
``throughput`` entry) is identical for a seed whatever the executor and worker count.

Summary (``summary.json``)
--------------------------
Percentiles :data:`PERCENTILES` of every metric per axis over the runs that completed
(linear interpolation, NumPy's default; ``nan`` = not measurable is left out and counted;
``inf`` = not settled sorts above every number), failures (divergence with its time, signal,
axis; requirements ``max_rms_error_deg`` and ``require_settled`` missed), the seed, ``N``,
the distributions, every run's draws and the throughput.  Angles in degrees, torques in N m,
times in s, as in :mod:`sim.output.evaluate`; non-finite values are the JSON strings of
:data:`sim.output.results.NON_FINITE`.

This module loads NumPy and the simulator; Dask and matplotlib only when asked for.
"""

from __future__ import annotations

import concurrent.futures as _cf
import math
import time
from dataclasses import dataclass
from typing import Callable, Mapping

import numpy as np

from design.parameters import ConfigError, ParameterSet, load_parameters
from sim._checks import ArgumentError, ArgumentTypeError
from sim._checks import integer as _integer
from sim.studies.draws import Draws, _check_seed, draw_runs, run_parameters

__all__ = [
    "PERCENTILES",
    "EXECUTORS",
    "CONNECT_TIMEOUT_S",
    "SUMMARY_SCHEMA",
    "MonteCarloResult",
    "run_montecarlo",
    "percentiles",
    "comparable_summary",
]

#: Percentiles of every metric in the summary.
PERCENTILES = (5, 25, 50, 75, 95)

#: Named executors of :func:`run_montecarlo`.
EXECUTORS = ("process", "dask")

#: Seconds to wait for a Dask scheduler given by address.
CONNECT_TIMEOUT_S = 10.0

#: ``summary.json`` layout version.
SUMMARY_SCHEMA = 1

#: Uniforms drawn per run (see the module docstring for their order).
_N_UNIFORM = 9
_TINY = 2.0 ** -53

#: Metrics judged by the requirements (``[montecarlo]``).
_RMS_KEY, _SETTLED_KEY = "rms_error_deg", "settled"


# --------------------------------------------------------------------------------------------
# one task: a block of runs in one batch
# --------------------------------------------------------------------------------------------

@dataclass(frozen=True, eq=False)
class _Task:
    """What travels to a worker: plain data (no CasADi objects)."""

    scenario: str
    params: ParameterSet
    draws: Draws
    plant: str | None
    duration: float | None
    engine: str
    options: tuple


@dataclass(frozen=True, eq=False)
class _BlockResult:
    """What a worker returns for a task: arrays, not per-run objects (cheap to pickle).

    ``metrics[j, a, k]`` is run ``first + j``'s metric ``keys[k]`` on axis ``AXES[a]`` (nan
    where the run has no such key, ``present[j, k]`` False, or diverged); ``status`` the
    diverged runs' :class:`sim.engine.batch.RunStatus` by run index (completed runs are
    absent); ``cpu_seconds`` the worker's CPU time on the task.
    """

    first: int
    keys: tuple
    metrics: np.ndarray
    present: np.ndarray
    completed: np.ndarray
    status: dict
    cpu_seconds: float

    def rows(self) -> list:
        """``[(run index, RunStatus, {axis: {metric: float}} or None)]`` (the per-run form)."""
        from sim.engine.batch import RunStatus
        from sim.output.results import AXES

        out = []
        for j in range(self.completed.size):
            i = self.first + j
            if not self.completed[j]:
                out.append((i, self.status[i], None))
                continue
            keys = [(k, name) for k, name in enumerate(self.keys) if self.present[j, k]]
            m = {a: {name: float(self.metrics[j, ia, k]) for k, name in keys}
                 for ia, a in enumerate(AXES)}
            out.append((i, RunStatus(True), m))
        return out


def _run_block(task: _Task) -> _BlockResult:
    """Simulate a task's runs and measure them: one set-up per task, one record at a time.

    The worker's loop is built once per process (:func:`sim.studies.scenarios._cached_loop`)
    and its compiled library loaded once; the time grid and the reference are made once per
    task; each run is one call of the compiled whole-run entry (:func:`sim.engine.simulate`),
    its metrics are computed at once and its record dropped, so a worker holds one run's
    trajectory, whatever ``runs_per_task`` is.  The same numbers as one
    :func:`sim.engine.simulate` per run (it is that).
    """
    from sim.engine import DivergenceError, signals, simulate
    from sim.engine.batch import RunStatus
    from sim.output.results import AXES
    from sim.studies.scenarios import _cached_loop, scenario_inputs, scenario_setup

    t_start = time.process_time()
    name, d = task.scenario, task.draws
    loop = t = reference = None
    keys: dict[str, int] = {}
    rows: list = []
    completed = np.zeros(d.n_runs, dtype=bool)
    status: dict = {}
    for j in range(d.n_runs):
        r = scenario_setup(name, run_parameters(task.params, name, d, j), plant=task.plant,
                           duration=task.duration, **dict(task.options))
        if loop is None:
            loop = _cached_loop(r)
            n = signals.step_count(r.duration, loop.plant_dt)
            t = np.arange(n + 1) * loop.plant_dt
        elif _cached_loop(r) is not loop:  # pragma: no cover - draws change numbers only
            raise RuntimeError("montecarlo: a draw changed the loop's structure")
        # the reference does not depend on the draws: made once per task
        inputs = scenario_inputs(name, r.params, t, n_noise=loop.n_noise, plant=r.plant,
                                 reference=reference is None)
        if reference is None:
            reference = inputs["reference"]
        try:
            traj = simulate(loop, duration=r.duration, reference=reference,
                            disturbance=inputs["disturbance"], noise=inputs["noise"],
                            limits=inputs["limits"], p=r.p, engine=task.engine,
                            **r.initial_states())
        except DivergenceError as exc:
            status[d.first + j] = RunStatus.from_error(exc)
            rows.append(None)
            continue
        m = r.result(traj, loop).metrics()
        del traj, inputs
        completed[j] = True
        for a in AXES:
            for k in m.get(a, {}):
                keys.setdefault(k, len(keys))
        rows.append(m)
    names = tuple(keys)
    M = np.full((d.n_runs, len(AXES), len(names)), np.nan)
    present = np.zeros((d.n_runs, len(names)), dtype=bool)
    for j, m in enumerate(rows):
        if m is None:
            continue
        for ia, a in enumerate(AXES):
            for k, v in m.get(a, {}).items():
                M[j, ia, keys[k]] = v
                present[j, keys[k]] = True
    return _BlockResult(d.first, names, M, present, completed, status,
                        time.process_time() - t_start)


# --------------------------------------------------------------------------------------------
# statistics
# --------------------------------------------------------------------------------------------

def percentiles(values, q=PERCENTILES) -> dict:
    """Percentiles of one metric over runs: ``{'p5': .., ..., 'n', 'n_nan', 'n_inf'}``.

    ``nan`` (not measurable) is dropped and counted in ``n_nan``; the others (``n`` of them,
    ``n_inf`` of which are ``inf``) give ``numpy.percentile`` (linear).  Where NumPy's
    interpolation meets ``inf`` and returns nan, the value is the lower neighbour when the
    position falls on it, else ``inf``.  All percentiles are nan when no value remains.
    """
    v = np.asarray(values, dtype=float).reshape(-1)
    keep = np.sort(v[~np.isnan(v)])
    out = {}
    if keep.size:
        with np.errstate(invalid="ignore"):     # inf - inf inside the interpolation
            got = np.percentile(keep, q)
        for k, (qq, g) in enumerate(zip(q, got)):
            if math.isnan(g):
                h = (keep.size - 1) * qq / 100.0
                lo = int(math.floor(h))
                got[k] = keep[lo] if h == lo else math.inf
        out.update({f"p{qq:g}": float(g) for qq, g in zip(q, got)})
    else:
        out.update({f"p{qq:g}": math.nan for qq in q})
    out.update(n=int(keep.size), n_nan=int(v.size - keep.size),
               n_inf=int(np.isinf(keep).sum()))
    return out


def _statistics(metrics: list, axes=("pitch", "roll", "yaw")) -> dict:
    from sim.output.evaluate import METRIC_NAMES

    done = [m for m in metrics if m is not None]
    present = {k for m in done for a in axes for k in m.get(a, {})}
    keys = [k for k in METRIC_NAMES if k in present] + sorted(present - set(METRIC_NAMES))
    return {a: {k: percentiles([m.get(a, {}).get(k, math.nan) for m in done]) for k in keys}
            for a in axes}


def _failures(statuses, metrics, mc) -> dict:
    diverged, missed = [], []
    for i, (st, m) in enumerate(zip(statuses, metrics)):
        if not st.completed:
            diverged.append({"run": i, "time_s": st.time, "signal": st.signal, "axis": st.axis,
                             "value": st.value, "limit": st.limit, "group": st.group,
                             "message": st.message})
            continue
        for axis, vals in m.items():
            rms = vals.get(_RMS_KEY, math.nan)
            if mc.max_rms_error_deg > 0 and not math.isnan(rms) and rms > mc.max_rms_error_deg:
                missed.append({"run": i, "axis": axis, "metric": _RMS_KEY, "value": rms,
                               "bound": mc.max_rms_error_deg})
            settled = vals.get(_SETTLED_KEY, math.nan)
            if mc.require_settled and settled == 0.0:
                missed.append({"run": i, "axis": axis, "metric": _SETTLED_KEY, "value": settled,
                               "bound": 1.0})
    runs_missed = sorted({f["run"] for f in missed})
    return {"count": len(diverged) + len(runs_missed), "diverged_count": len(diverged),
            "requirement_missed_count": len(runs_missed),
            "requirements": {"max_rms_error_deg": mc.max_rms_error_deg,
                             "require_settled": mc.require_settled},
            "diverged": diverged, "requirement_missed": missed}


def comparable_summary(summary: Mapping) -> dict:
    """``summary`` without its ``throughput`` entry (timings, executor, workers): what is
    identical for a seed whatever ran it."""
    return {k: v for k, v in summary.items() if k != "throughput"}


# --------------------------------------------------------------------------------------------
# executors
# --------------------------------------------------------------------------------------------

def _dask():
    """``dask.distributed``, or a ConfigError naming the ``dist`` extra."""
    try:
        # dask is the optional extra 'dist' (pyproject), imported only when asked for
        import dask.distributed

        return dask.distributed
    except ImportError as exc:
        raise ConfigError([f"--executor dask: dask.distributed is not installed ({exc}); "
                           f"install it with pip install 'hover-adaptive[dist]'"]) from None


def _completed(futures: list):
    """The futures as they complete (Dask's or concurrent.futures'), else in order."""
    if futures and all(isinstance(f, _cf.Future) for f in futures):
        return _cf.as_completed(futures)
    module = type(futures[0]).__module__ if futures else ""
    if module.startswith("distributed"):
        return _dask().as_completed(futures)
    return iter(futures)


class _Inline:
    """An executor that runs each task when it is submitted (one worker)."""

    def submit(self, fn, *args):
        fut = _cf.Future()
        try:
            fut.set_result(fn(*args))
        except BaseException as exc:  # noqa: BLE001 - re-raised by result()
            fut.set_exception(exc)
        return fut


class _Dispatch:
    """Context manager giving an executor-like object for an executor name or object."""

    def __init__(self, executor, workers: int, scheduler: str | None, timeout: float):
        self.executor, self.workers, self.scheduler, self.timeout = \
            executor, workers, scheduler, timeout
        self._close = []
        self.where = ""

    def __enter__(self):
        ex = self.executor
        if not isinstance(ex, str):
            self.where = type(ex).__name__
            return ex
        if ex == "process":
            if self.workers == 1:
                self.where = "inline"
                return _Inline()
            # the platform's start method (Linux: fork, so a script without a
            # ``if __name__ == "__main__"`` guard still works)
            from design._cli import ignore_interrupts

            pool = _cf.ProcessPoolExecutor(max_workers=self.workers,
                                           initializer=ignore_interrupts)
            self._pool = pool
            self._close.append(lambda: pool.shutdown(wait=True, cancel_futures=True))
            self.where = f"{self.workers} processes"
            return pool
        distributed = _dask()
        if self.scheduler is not None:
            try:
                client = distributed.Client(self.scheduler, timeout=self.timeout)
            except Exception as exc:  # noqa: BLE001 - OSError, TimeoutError, ValueError...
                raise ConfigError([f"--scheduler {self.scheduler}: cannot reach the Dask "
                                   f"scheduler ({' '.join(str(exc).split()) or type(exc).__name__})"
                                   ]) from None
            self._close.append(client.close)
            self.where = str(self.scheduler)
            return client
        import logging

        cluster = distributed.LocalCluster(n_workers=self.workers, threads_per_worker=1,
                                           processes=True, dashboard_address=None,
                                           silence_logs=logging.ERROR)
        self._close.append(cluster.close)
        client = distributed.Client(cluster)
        self._close.append(client.close)
        self.where = f"LocalCluster of {self.workers} processes"
        return client

    def __exit__(self, *exc):
        if isinstance(exc[1], KeyboardInterrupt) and getattr(self, "_pool", None) is not None:
            from design._cli import kill_pool

            kill_pool(self._pool)      # do not wait for the running blocks
        while self._close:
            try:
                self._close.pop()()
            except Exception:  # noqa: BLE001 - closing must not hide the result or error
                pass
        return False


# --------------------------------------------------------------------------------------------
# the run
# --------------------------------------------------------------------------------------------

@dataclass(frozen=True, eq=False)
class MonteCarloResult:
    """Result of :func:`run_montecarlo`.

    Attributes
    ----------
    scenario : str
    draws : Draws
        Every run's draws.
    status : tuple of sim.engine.batch.RunStatus
        One per run (completed, or where and why it diverged).
    metrics : tuple of dict or None
        Each run's ``{axis: {metric: float}}`` (:meth:`sim.output.results.SimResult.metrics`); None
        for a diverged run.
    summary : dict
        The ``summary.json`` content (floats; non-finite kept as floats here).
    wall_time_s : float
        Time from the first dispatch to the last result (s; the executor's start-up, e.g. a
        LocalCluster's, is ``summary['throughput']['executor_start_s']``).
    """

    scenario: str
    draws: Draws
    status: tuple
    metrics: tuple
    summary: dict
    wall_time_s: float

    @property
    def n_runs(self) -> int:
        """Number of runs."""
        return len(self.status)


def _resolve_engine(engine: str, steps: int) -> str:
    from sim.engine.compiled import resolve_engine
    from sim.engine import AUTO_MIN_STEPS

    if engine == "auto" and steps < AUTO_MIN_STEPS:
        return "sx"
    return resolve_engine(engine)


def run_montecarlo(scenario: str, params: ParameterSet | None = None, *, n_runs: int,
                   seed: int | None = None, workers: int = 1, executor="process",
                   scheduler: str | None = None, plant: str | None = None,
                   duration: float | None = None, engine: str = "auto",
                   progress: Callable[[int, int], None] | None = None,
                   connect_timeout_s: float = CONNECT_TIMEOUT_S, **options) -> MonteCarloResult:
    """Run ``n_runs`` draws of scenario ``scenario`` and summarise them (see module docstring).

    Parameters
    ----------
    scenario : str
        A scenario id of ``params``.
    params : ParameterSet, optional
        Default: the paper's; ``[montecarlo]`` gives the distributions and requirements.
    n_runs : int
        Number of runs (>= 1).
    seed : int, optional
        Seed of the draws (default ``simulation.seed``).
    workers : int
        Worker processes of the ``'process'`` executor (1 = inline) or of the Dask
        ``LocalCluster`` (default 1).
    executor : {'process', 'dask'} or executor-like
        How tasks are dispatched; an object with ``submit(fn, *args)`` (returning futures
        with ``result()``) is used as it is (e.g. a ``dask.distributed.Client``).
    scheduler : str, optional
        With ``executor='dask'``: address of an existing scheduler (``tcp://host:8786``);
        default a ``LocalCluster`` of ``workers`` processes.
    plant : str, optional
        Override the scenario's plant kind.
    duration : float, optional
        Simulated time of every run (s); default the scenario's.
    engine : {'auto', 'sx', 'compiled'}
        Simulation engine; ``'auto'`` is resolved once here from the total number of steps.
    progress : callable, optional
        ``progress(done_runs, n_runs)`` after each task.
    connect_timeout_s : float
        Seconds to wait for ``scheduler``.
    **options
        Law options of the controller (e.g. ``adapt=False``).

    Returns
    -------
    MonteCarloResult

    Raises
    ------
    sim._checks.ArgumentError, ArgumentTypeError
        Bad ``n_runs``, ``workers``, ``seed``, ``duration`` or ``executor``.
    design.parameters.ConfigError
        Dask asked for but not installed, scheduler unreachable, a design that fails, a draw
        whose parameter set the loader refuses (e.g. a disturbance beyond its range, an
        initial inertia outside a projection interval).
    ValueError
        Unknown scenario or plant.
    """
    from sim.engine.compiled import ENGINES
    from sim.studies.scenarios import scenario_setup

    params = load_parameters() if params is None else params
    if not isinstance(params, ParameterSet):
        raise ArgumentTypeError(f"params: expected a ParameterSet, got {type(params).__name__}")
    n = _integer("n_runs", n_runs)
    w = _integer("workers", workers)
    seed = params.simulation.seed if seed is None else _check_seed(seed)
    if isinstance(executor, str):
        if executor not in EXECUTORS:
            raise ArgumentError(f"executor: must be one of {', '.join(map(repr, EXECUTORS))} "
                                f"or an executor object, got {executor!r}")
    elif not callable(getattr(executor, "submit", None)):
        raise ArgumentTypeError(f"executor: expected 'process', 'dask' or an object with "
                                f"submit(), got {type(executor).__name__}")
    if scheduler is not None and executor != "dask":
        raise ArgumentError("scheduler: only with executor 'dask'")
    if engine not in ENGINES:
        raise ArgumentError(f"engine: expected one of {', '.join(map(repr, ENGINES))}, got "
                            f"{engine!r}")
    nominal = scenario_setup(scenario, params, plant=plant, duration=duration, **options)
    steps = int(round(nominal.duration / nominal.plant_dt))
    eng = _resolve_engine(engine, steps * n)
    draws = draw_runs(params, scenario, n, seed=seed)
    _check_draws(params, scenario, draws)
    per = params.montecarlo.runs_per_task
    tasks = [_Task(scenario, params, draws.block(a, min(a + per, n)), plant, duration, eng,
                   tuple(sorted(options.items()))) for a in range(0, n, per)]
    statuses: list = [None] * n
    metrics: list = [None] * n
    if executor == "process" and w > 1:
        _warm(nominal, eng)               # forked workers inherit the built loop and library
    dispatch = _Dispatch(executor, w, scheduler, connect_timeout_s)
    t_setup = time.perf_counter()
    with dispatch as ex:
        t0 = time.perf_counter()
        futures = [ex.submit(_run_block, task) for task in tasks]
        done, worker_cpu = 0, 0.0
        for fut in _completed(futures):
            block = fut.result()
            worker_cpu += block.cpu_seconds
            for i, st, m in block.rows():
                statuses[i], metrics[i] = st, m
                done += 1
            if progress is not None:
                progress(done, n)
        wall = time.perf_counter() - t0
    mc = params.montecarlo
    summary = {
        "schema_version": SUMMARY_SCHEMA,
        "scenario": scenario,
        "controller": params.scenario(scenario).controller,
        "plant": nominal.plant,
        "duration_s": nominal.duration,
        "engine": eng,
        "n_runs": n,
        "seed": seed,
        "params_source": params.source,
        "distributions": _section_dict(mc),
        "draw_order": ("numpy.random.default_rng(seed); per run i = 0..N-1: u = rng.random(9) "
                       "[inertia pitch, roll, yaw; disturbance scale; disturbance time; "
                       "noise std; initial estimate pitch, roll, yaw], then "
                       "noise_seed = rng.integers(0, 2**63)"),
        "percentiles": list(PERCENTILES),
        "completed": int(sum(s.completed for s in statuses)),
        "failures": _failures(statuses, metrics, mc),
        "metrics": _statistics(metrics),
        "draws": draws.to_dict(),
        "throughput": {"wall_time_s": wall, "runs_per_s": n / wall if wall > 0 else math.inf,
                       "executor_start_s": t0 - t_setup,
                       "executor": executor if isinstance(executor, str) else
                       type(executor).__name__,
                       "workers": w, "where": dispatch.where, "tasks": len(tasks),
                       "worker_cpu_s": worker_cpu,
                       "runs_per_task": per},
    }
    return MonteCarloResult(scenario, draws, tuple(statuses), tuple(metrics), summary, wall)


def _warm(nominal, engine: str) -> None:
    """Build the scenario's loop (and load its compiled library) in this process before a
    process pool forks, so that no worker builds it again (the platform's start method: on
    Linux, fork).  A failure here is left to the workers to report."""
    from sim.studies.scenarios import _cached_loop

    try:
        loop = _cached_loop(nominal)
        if engine == "compiled":
            from sim.engine.compiled import compiled_run
            from sim.engine.run import _chunk_periods

            compiled_run(loop, _chunk_periods(loop, None))
    except Exception:  # noqa: BLE001 - the workers raise it with its context
        pass


def _check_draws(params: ParameterSet, scenario: str, draws: Draws) -> None:
    """Every run's parameter set through the loader (ranges and cross-checks, e.g. an initial
    inertia outside a projection interval); ConfigError naming the first bad run."""
    from design.parameters import parameters_from_dict

    for j in range(draws.n_runs):
        try:
            parameters_from_dict(run_parameters(params, scenario, draws, j).to_dict(),
                                 source=params.source, overlay=False)
        except ConfigError as exc:
            raise ConfigError([f"montecarlo: run {draws.first + j} of seed {draws.seed} draws "
                               f"values the parameter set refuses ({p}); narrow the "
                               f"[montecarlo] spreads" for p in exc.problems]) from None


def _section_dict(mc) -> dict:
    from dataclasses import fields

    return {f.name: (list(v) if isinstance(v := getattr(mc, f.name), tuple) else v)
            for f in fields(mc)}
