"""Monte Carlo runs of one scenario: draws fixed before dispatch, batched runs, percentiles.

:func:`run_montecarlo` runs ``N`` simulations of one scenario whose uncertain quantities are
drawn from the distributions of the ``[montecarlo]`` section (:class:`MonteCarloParams`):

* the **true inertias** of the simulated plant, a relative spread per axis around the
  scenario's (``plant_inertia``, else ``[plant].inertia``; kg m^2);
* the **disturbance** torque (a factor on the scenario's step, N m) and its time (s), when the
  scenario has a disturbance;
* the **measurement noise**: its standard deviation (deg, on every measured angle and rate, as
  ``noise_std_deg``) and the seed of its realisation (``simulation.seed`` of the run);
* the **initial estimates** of the adaptive controllers, a relative spread per axis around
  the design's (:data:`INITIAL_ESTIMATES`: the MRAC initial inertia guess ``I0`` that sets
  ``theta(0)`` by Eq. 36, the STR's ``b0, b1`` of ``theta(0)`` for Eq. 60-62; none for the
  proportional and LQR controllers).

Draw order (:func:`draw_runs`)
------------------------------
One ``numpy.random.default_rng(seed)``; for each run ``i = 0 .. N-1`` in turn it gives
``u = rng.random(9)`` then ``noise_seed = rng.integers(0, 2**63)``.  The nine uniforms are,
in order: the inertia factors (pitch, roll, yaw), the disturbance scale, the disturbance time,
the noise standard deviation, the initial-estimate factors (pitch, roll, yaw).  All nine are
drawn whether or not the quantity applies, so run ``i``'s draws depend on ``seed`` and ``i``
only (never on ``N``, the scenario or the worker count).  A relative spread ``s`` turns ``u``
into a factor ``f = 1 + s (2u - 1)`` (``distribution = "uniform"``: ``f`` uniform in
``[1 - s, 1 + s]``) or ``f = exp(s Phi^-1(u))`` (``"lognormal"``: ``ln f ~ N(0, s^2)``, ``u``
clipped to ``[2^-53, 1 - 2^-53]``); a range ``[lo, hi]`` gives ``lo + (hi - lo) u``.

Dispatch
--------
The runs are split into tasks of ``runs_per_task`` contiguous run indices.  A task carries the
parameter set and its runs' draws (plain picklable data, never CasADi objects); the worker
builds the scenario's loop once (or takes it from its per-process cache,
:func:`sim.studies.scenarios.scenario_loop`'s) and simulates the task's runs side by side with
:func:`sim.engine.batch.simulate_batch` (one thread per task), then computes each run's
:meth:`sim.output.results.SimResult.metrics`.  Executors: ``'process'``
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
import json
import math
import os
import sys
import time
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Callable, Mapping

import numpy as np

from design.suggest import unknown_name
from design.parameters import ConfigError, DisturbanceStep, ParameterSet, load_parameters
from sim._checks import ArgumentError, ArgumentTypeError
from sim._checks import integer as _integer

__all__ = [
    "PERCENTILES",
    "INITIAL_ESTIMATES",
    "EXECUTORS",
    "CONNECT_TIMEOUT_S",
    "SUMMARY_SCHEMA",
    "Draws",
    "MonteCarloResult",
    "draw_runs",
    "run_parameters",
    "run_montecarlo",
    "percentiles",
    "comparable_summary",
    "FIGURE_METRICS",
    "summary_json",
    "summary_text",
    "write_results",
    "command",
]

#: Percentiles of every metric in the summary.
PERCENTILES = (5, 25, 50, 75, 95)

#: Controller -> ``(section, key)`` of the initial estimate the draws perturb: the MRAC
#: initial inertia guess (``mrac_dr`` is built on ``[mrac_fsf]``), the STR's ``theta(0)``
#: (its ``b0, b1`` divided by the factor: they scale as ``h^2 / I``).  Other controllers have
#: no initial estimate.
INITIAL_ESTIMATES: Mapping[str, tuple[str, str]] = {
    "mrac_fsf": ("mrac_fsf", "initial_inertia"),
    "mrac_of": ("mrac_of", "initial_inertia"),
    "mrac_dr": ("mrac_fsf", "initial_inertia"),
    "istr": ("istr", "theta0"),
}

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
# draws
# --------------------------------------------------------------------------------------------

@dataclass(frozen=True, eq=False)
class Draws:
    """The drawn values of runs ``first .. first + n_runs - 1`` (see :func:`draw_runs`).

    Attributes
    ----------
    seed : int
        Seed of ``numpy.random.default_rng``.
    first : int
        Index of the first run held.
    inertia : ndarray (n, 3)
        True plant inertias (kg m^2), pitch, roll, yaw.
    disturbance_torque_nm, disturbance_time_s : ndarray (n,) or None
        The disturbance step of each run (None: the scenario has no disturbance).
    noise_std_deg : ndarray (n,)
        Measurement-noise standard deviation (deg; 0 = no noise).
    noise_seed : ndarray (n,) of int
        Seed of each run's noise realisation (its ``simulation.seed``).
    estimate_factor : ndarray (n, 3) or None
        Factor on the initial estimate per axis (None: the controller has none).
    estimate_key : str or None
        ``'section.key'`` of the perturbed initial estimate (:data:`INITIAL_ESTIMATES`).
    """

    seed: int
    first: int
    inertia: np.ndarray
    disturbance_torque_nm: np.ndarray | None
    disturbance_time_s: np.ndarray | None
    noise_std_deg: np.ndarray
    noise_seed: np.ndarray
    estimate_factor: np.ndarray | None
    estimate_key: str | None

    @property
    def n_runs(self) -> int:
        """Number of runs held."""
        return int(self.noise_std_deg.shape[0])

    def block(self, start: int, stop: int) -> "Draws":
        """Runs ``start .. stop - 1`` (indices relative to this object)."""
        def cut(a):
            return None if a is None else a[start:stop].copy()
        return Draws(self.seed, self.first + start, cut(self.inertia),
                     cut(self.disturbance_torque_nm), cut(self.disturbance_time_s),
                     cut(self.noise_std_deg), cut(self.noise_seed), cut(self.estimate_factor),
                     self.estimate_key)

    def to_dict(self) -> dict:
        """JSON-ready lists (one entry per run)."""
        def lst(a):
            return None if a is None else a.tolist()
        return {"inertia_kgm2": lst(self.inertia),
                "disturbance_torque_nm": lst(self.disturbance_torque_nm),
                "disturbance_time_s": lst(self.disturbance_time_s),
                "noise_std_deg": lst(self.noise_std_deg),
                "noise_seed": [int(s) for s in self.noise_seed],
                "initial_estimate_key": self.estimate_key,
                "initial_estimate_factor": lst(self.estimate_factor)}


def _factor(u: np.ndarray, spread, distribution: str) -> np.ndarray:
    s = np.asarray(spread, dtype=float)
    if distribution == "uniform":
        return 1.0 + s * (2.0 * u - 1.0)
    from statistics import NormalDist

    inv = NormalDist().inv_cdf
    z = np.vectorize(inv, otypes=[float])(np.clip(u, _TINY, 1.0 - _TINY))
    return np.exp(s * z)


def _check_seed(seed) -> int:
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)):
        raise ArgumentTypeError(f"seed: expected an integer, got {type(seed).__name__}")
    if not 0 <= seed <= 2 ** 63 - 1:
        raise ArgumentError(f"seed: must be in [0, 2**63 - 1], got {seed}")
    return int(seed)


def draw_runs(params: ParameterSet, scenario: str, n_runs: int, *, seed: int) -> Draws:
    """Draw the uncertain quantities of ``n_runs`` runs of ``scenario`` (order: module docstring).

    Parameters
    ----------
    params : design.parameters.ParameterSet
        Its ``[montecarlo]`` section gives the distributions; the scenario record the nominal
        inertias and disturbance; the controller the initial estimate.
    scenario : str
        A scenario id of ``params``.
    n_runs : int
        Number of runs (>= 1).
    seed : int
        Seed of ``numpy.random.default_rng`` (0 .. 2**63 - 1).

    Returns
    -------
    Draws

    Raises
    ------
    sim._checks.ArgumentError, ArgumentTypeError
        Bad ``n_runs`` or ``seed``.
    ValueError
        Unknown scenario.
    """
    n = _integer("n_runs", n_runs)
    seed = _check_seed(seed)
    mc = params.montecarlo
    rec = params.scenario(scenario)
    rng = np.random.default_rng(seed)
    U = np.empty((n, _N_UNIFORM))
    seeds = np.empty(n, dtype=np.int64)
    for i in range(n):
        U[i] = rng.random(_N_UNIFORM)
        seeds[i] = rng.integers(0, 2 ** 63)
    nominal = np.asarray(rec.plant_inertia or params.plant.inertia, dtype=float)
    inertia = nominal * _factor(U[:, 0:3], mc.inertia_rel_spread, mc.distribution)

    def span(u, lo_hi):
        lo, hi = lo_hi
        return lo + (hi - lo) * u

    if rec.disturbance is not None:
        torque = rec.disturbance.torque_nm * span(U[:, 3], mc.disturbance_scale)
        t_d = span(U[:, 4], mc.disturbance_time_s)
    else:
        torque = t_d = None
    noise = span(U[:, 5], mc.noise_std_deg)
    target = INITIAL_ESTIMATES.get(rec.controller)
    if target is not None:
        factor = _factor(U[:, 6:9], (mc.initial_estimate_rel_spread,) * 3, mc.distribution)
        key = ".".join(target)
    else:
        factor = key = None
    return Draws(seed, 0, inertia, torque, t_d, noise, seeds, factor, key)


def _estimate_value(base, factor: np.ndarray, key: str):
    """The perturbed initial estimate (``base`` the design's): inertias times the factor, or
    the STR's ``[a1, a2, b0, b1]`` rows with ``b0, b1`` divided by it."""
    if key == "theta0":
        return tuple((float(r[0]), float(r[1]), float(r[2] / f), float(r[3] / f))
                     for r, f in zip(base, factor))
    return tuple(float(b * f) for b, f in zip(base, factor))


def run_parameters(params: ParameterSet, scenario: str, draws: Draws, j: int) -> ParameterSet:
    """The parameter set of run ``j`` of ``draws`` (index relative to ``draws``).

    It holds the one scenario ``scenario`` (a changed shared section, e.g. ``[mrac_fsf]``'s
    initial inertia for ``mrac_dr``, must not be judged against the other scenarios); its
    record gets ``plant_inertia``, ``noise_std_deg`` and the disturbance step
    of the draw, ``simulation.seed`` the noise seed, and the controller section (or the
    record's own design overrides) the perturbed initial estimate.  Values are set, not
    re-validated here (:func:`run_montecarlo` checks every run's set with the loader before
    dispatch).
    """
    rec = params.scenario(scenario)
    changes = {"plant_inertia": tuple(float(v) for v in draws.inertia[j]),
               "noise_std_deg": float(draws.noise_std_deg[j])}
    if rec.disturbance is not None and draws.disturbance_torque_nm is not None:
        d, torque = rec.disturbance, float(draws.disturbance_torque_nm[j])
        scale = torque / d.torque_nm if d.torque_nm else 1.0   # the same factor on the rig's
        changes["disturbance"] = DisturbanceStep(d.axis, torque,
                                                 float(draws.disturbance_time_s[j]),
                                                 d.fraction_of_authority * scale)
    out = replace(params, simulation=replace(params.simulation, seed=int(draws.noise_seed[j])))
    if draws.estimate_key is not None:
        section, key = draws.estimate_key.split(".")
        own = section == rec.controller
        overrides = rec.design_overrides()
        base = overrides[key] if own and key in overrides else \
            getattr(params.controller(section), key)
        value = _estimate_value(base, draws.estimate_factor[j], key)
        if own:
            changes["design"] = tuple((k, v) for k, v in rec.design if k != key) + \
                ((key, value),)
        else:
            out = out.with_controller(section, **{key: value})
    return replace(out, scenarios=((scenario, replace(rec, **changes)),))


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


def _run_block(task: _Task) -> list:
    """Simulate a task's runs in one batch; ``[(run index, RunStatus, metrics or None)]``."""
    from sim.engine import signals
    from sim.engine.batch import simulate_batch
    from sim.studies.scenarios import _cached_loop, scenario_inputs, scenario_setup

    name, d = task.scenario, task.draws
    runs = [scenario_setup(name, run_parameters(task.params, name, d, j), plant=task.plant,
                           duration=task.duration, **dict(task.options))
            for j in range(d.n_runs)]
    loop = _cached_loop(runs[0])
    n = signals.step_count(runs[0].duration, loop.plant_dt)
    t = np.arange(n + 1) * loop.plant_dt
    x0, z0, xs0, p, dist, noise = [], [], [], [], [], []
    for r in runs:
        if _cached_loop(r) is not loop:  # pragma: no cover - draws change numbers only
            raise RuntimeError("montecarlo: a draw changed the loop's structure")
        inputs = scenario_inputs(name, r.params, t, n_noise=loop.n_noise, plant=r.plant)
        states = r.initial_states()
        x0.append(states["x0"])
        z0.append(states["z0"])
        xs0.append(states["xs0"])
        p.append(r.p)
        dist.append(inputs["disturbance"])
        noise.append(inputs["noise"] if inputs["noise"] is not None
                     else np.zeros((t.size, loop.n_noise)))
    shared_d = task.params.scenario(name).disturbance is None
    batch = simulate_batch(
        loop, duration=runs[0].duration, x0=np.array(x0), reference=inputs["reference"],
        disturbance=dist[0] if shared_d else np.array(dist), noise=np.array(noise),
        z0=np.array(z0), xs0=None if xs0[0] is None else np.array(xs0), p=np.array(p),
        limits=inputs["limits"], engine=task.engine, threads=1)
    del noise, dist
    out = []
    for j, r in enumerate(runs):
        st = batch.status[j]
        if not st.completed:
            out.append((d.first + j, st, None))
            continue
        out.append((d.first + j, st, r.result(batch.trajectory(j), loop).metrics()))
    return out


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
    dispatch = _Dispatch(executor, w, scheduler, connect_timeout_s)
    t_setup = time.perf_counter()
    with dispatch as ex:
        t0 = time.perf_counter()
        futures = [ex.submit(_run_block, task) for task in tasks]
        done = 0
        for fut in _completed(futures):
            for i, st, m in fut.result():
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
                       "runs_per_task": per},
    }
    return MonteCarloResult(scenario, draws, tuple(statuses), tuple(metrics), summary, wall)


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


# --------------------------------------------------------------------------------------------
# files
# --------------------------------------------------------------------------------------------

#: Metrics drawn in the box plots and printed in the text summary (those present).
FIGURE_METRICS = ("rms_error_deg", "max_abs_error_deg", "overshoot_pct", "settling_time_s",
                  "max_abs_input_nm", "inertia_rel_error_final",
                  "peak_error_after_disturbance_deg", "recovery_time_s")


def summary_json(summary: Mapping) -> str:
    """The ``summary.json`` text (non-finite floats as the strings of
    :data:`sim.output.results.NON_FINITE`)."""
    from sim.output.results import encode_metrics

    return json.dumps(encode_metrics(dict(summary)), indent=2, allow_nan=False) + "\n"


def write_results(result: MonteCarloResult, out, *, figures: bool = True) -> tuple[Path, ...]:
    """Write ``summary.json`` (and ``boxplots.png``) into ``out``; returns the paths."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    path = out / "summary.json"
    tmp = out / ".summary.json.tmp"
    tmp.write_text(summary_json(result.summary))
    os.replace(tmp, path)
    paths = [path]
    if figures:
        fig = _boxplots(result)
        if fig is not None:
            from sim.output.figures import save_figure

            paths.append(save_figure(fig, out / "boxplots.png"))
    return tuple(paths)


def _boxplots(result: MonteCarloResult):
    done = [m for m in result.metrics if m is not None]
    if not done:
        return None
    axes = ("pitch", "roll", "yaw")
    keys = [k for k in FIGURE_METRICS if any(k in m[a] for m in done for a in axes)]
    data = {k: [np.array([m[a].get(k, math.nan) for m in done]) for a in axes] for k in keys}
    keys = [k for k in keys if any(np.isfinite(v).any() for v in data[k])]
    if not keys:
        return None
    from matplotlib.figure import Figure  # lazy

    cols = 2
    rows = -(-len(keys) // cols)
    fig = Figure(figsize=(9.0, 1.0 + 2.6 * rows), layout="constrained")
    grid = fig.subplots(rows, cols, squeeze=False)
    for ax, k in zip(grid.ravel(), keys):
        vals = [v[np.isfinite(v)] for v in data[k]]
        ax.boxplot(vals, whis=(5, 95))
        ax.set_xticks([1, 2, 3], [f"{a}\n(n={v.size})" for a, v in zip(axes, vals)])
        ax.set_title(k, fontsize=10)
        ax.grid(True, alpha=0.3)
    for ax in grid.ravel()[len(keys):]:
        ax.set_visible(False)
    s = result.summary
    fig.suptitle(f"Monte Carlo: {s['scenario']}, {s['n_runs']} runs (seed {s['seed']}), "
                 f"{s['completed']} completed; whiskers 5-95 %, finite values only")
    return fig


# --------------------------------------------------------------------------------------------
# hover-sim montecarlo
# --------------------------------------------------------------------------------------------

class _Progress:
    """A plain-text progress bar on stderr (only on a terminal)."""

    def __init__(self, label: str, stream=None):
        self.label, self.stream, self.t0 = label, stream or sys.stderr, time.perf_counter()

    def __call__(self, done: int, total: int) -> None:
        width = 30
        fill = int(width * done / total)
        el = time.perf_counter() - self.t0
        rate = done / el if el > 0 else 0.0
        eta = f"ETA {(total - done) / rate:.0f} s" if rate > 0 and done < total else \
            f"{el:.1f} s"
        self.stream.write(f"\r{self.label}: [{'#' * fill}{'.' * (width - fill)}] "
                          f"{done}/{total} runs  {rate:.1f} runs/s  {eta}   ")
        if done >= total:
            self.stream.write("\n")
        self.stream.flush()


def _cli_int(flag: str, text, *, minimum: int, maximum: int | None = None) -> int:
    try:
        v = int(str(text).strip())
    except ValueError:
        raise ConfigError([f"{flag}: expected an integer >= {minimum}, got {text!r}"]) from None
    if v < minimum or (maximum is not None and v > maximum):
        top = f" and <= {maximum}" if maximum is not None else ""
        raise ConfigError([f"{flag}: must be >= {minimum}{top}, got {v}"])
    return v


def command(args) -> int:
    """``hover-sim montecarlo`` (arguments of :func:`sim.commands.hover_sim.build_parser`); exit code."""
    from sim.output.staging import check_out_dir, staged_output

    params = load_parameters(args.config, overrides=args.overrides)
    if args.scenario not in params.scenario_names:
        raise ConfigError([f"SCENARIO: {unknown_name('scenario', args.scenario, params.scenario_names)}"])
    n = _cli_int("--n", args.n, minimum=1, maximum=10_000_000)
    workers = _cli_int("--workers", args.workers, minimum=1, maximum=1024)
    seed = None if args.seed is None else _cli_int("--seed", args.seed, minimum=0,
                                                   maximum=2 ** 63 - 1)
    if args.executor not in EXECUTORS:
        raise ConfigError([f"--executor: must be one of {', '.join(EXECUTORS)}, got "
                           f"{args.executor!r}"])
    if args.scheduler is not None and args.executor != "dask":
        raise ConfigError(["--scheduler: needs --executor dask"])
    if args.executor == "dask":
        _dask()
    out = check_out_dir(Path(args.out) if args.out else
                        Path("out") / "montecarlo" / args.scenario)
    bar = _Progress(args.scenario) if not args.quiet and sys.stderr.isatty() else None
    with staged_output(out, what=f"montecarlo {args.scenario}",
                       stale=("summary.json", "boxplots.png")) as stage:
        result = run_montecarlo(args.scenario, params, n_runs=n, seed=seed, workers=workers,
                                executor=args.executor, scheduler=args.scheduler,
                                plant=args.plant, duration=args.duration, engine=args.engine,
                                progress=bar, connect_timeout_s=CONNECT_TIMEOUT_S)
        paths = [out / p.name for p in write_results(result, stage, figures=not args.no_figures)]
    if args.format == "json":
        sys.stdout.write(summary_json(result.summary))
    else:
        sys.stdout.write(summary_text(result.summary))
        print("wrote " + ", ".join(str(p) for p in paths))
    return 0


def _num(v) -> str:
    return "nan" if math.isnan(v) else ("inf" if math.isinf(v) else f"{v:.4g}")


def summary_text(summary: Mapping) -> str:
    """A few lines for the terminal: failures, the main metrics' percentiles, throughput."""
    s, f, th = summary, summary["failures"], summary["throughput"]
    lines = [f"{s['scenario']}: {s['n_runs']} runs (seed {s['seed']}, {s['plant']} plant, "
             f"{s['duration_s']:g} s, {s['engine']} engine): {s['completed']} completed, "
             f"{f['diverged_count']} diverged, {f['requirement_missed_count']} missed a "
             f"requirement (rms error <= {f['requirements']['max_rms_error_deg']:g} deg"
             f"{', settled' if f['requirements']['require_settled'] else ''})"]
    for d in f["diverged"][:5]:
        lines.append(f"  run {d['run']}: {d['message']}")
    if f["diverged_count"] > 5:
        lines.append(f"  ... {f['diverged_count'] - 5} more in summary.json")
    qs = [f"p{q:g}" for q in s["percentiles"]]
    lines.append(f"{'metric':<34}{'axis':<7}" + "".join(f"{q:>11}" for q in qs))
    for k in FIGURE_METRICS:
        for a in ("pitch", "roll", "yaw"):
            st = s["metrics"][a].get(k)
            if st is None or st["n"] == 0:
                continue
            lines.append(f"{k:<34}{a:<7}" + "".join(f"{_num(st[q]):>11}" for q in qs))
    lines.append(f"throughput: {s['n_runs']} runs in {th['wall_time_s']:.1f} s "
                 f"({th['runs_per_s']:.2f} runs/s), {th['where']}, {th['tasks']} tasks of "
                 f"<= {th['runs_per_task']} runs")
    return "\n".join(lines) + "\n"
