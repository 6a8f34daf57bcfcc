"""Batched runs: many parameter vectors, initial states and input sequences through one loop.

:func:`simulate_batch` runs ``n_runs`` simulations of one built :class:`sim.engine.ClosedLoop`
side by side: each chunk of control periods is evaluated for every run at once by CasADi's
``Function.map(n_runs, "thread", n_threads)`` of the loop's chunk function (the compiled one of
:mod:`sim.engine.compiled`, or the SX ``mapaccum``), so the runs share one build and spread over the
machine's cores.  Everything a run may vary is a run-time input: the parameters ``p``
(inertias and every design number), the initial states ``x0, z0, xa0, xs0`` and the sequences
``reference, disturbance, noise`` (e.g. one noise realisation per Monte Carlo run).

A run that diverges (non-finite value or a bound of ``limits`` exceeded, as in
:func:`sim.engine.simulate`) does not stop the batch: its :class:`RunStatus` records the time,
signal, axis, value and bound of the first offending sample, its record is NaN after that
sample, and the other runs complete.

Conventions are those of :func:`sim.engine.simulate` (SI units, radians; one row per plant
sample ``t_i = i plant_dt``, ``x[i]`` the state at ``t_i``, ``u[i]`` the input held on
``[t_i, t_{i+1})``); every per-run array has the run as its first axis.  Results equal those of
one :func:`~sim.engine.simulate` call per run with the same engine (the same function
evaluated on the same numbers).
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from typing import Mapping

import numpy as np

from sim._checks import integer as _integer
from sim.engine.loop import ClosedLoop
from sim.engine.run import (
    DivergenceError, Trajectory, _axis_of_row, _choose_engine, _chunk_periods,
    _compiled_or_sx, _first_offence, _initial_state, _limit_vector, _record_rows,
    _sequence, _step_count,
)

__all__ = ["RunStatus", "BatchResult", "simulate_batch"]


@dataclass(frozen=True)
class RunStatus:
    """Outcome of one run of a batch.

    Attributes
    ----------
    completed : bool
        True when the run reached the end of the horizon without divergence.
    time : float or None
        First sample time (s) of an offending value (None when completed).
    signal : str or None
        Its signal name (plant state, input, controller log entry or command).
    axis : str or None
        Its axis ('pitch', 'roll', 'yaw') when known.
    value : float or None
        The offending value (may be inf or nan).
    limit : float or None
        The bound that applied (inf: only finiteness was required).
    group : str or None
        ``'x'``, ``'u'`` or ``'log'``.
    message : str
        ``''`` or the :class:`sim.engine.DivergenceError` message.
    """

    completed: bool
    time: float | None = None
    signal: str | None = None
    axis: str | None = None
    value: float | None = None
    limit: float | None = None
    group: str | None = None
    message: str = ""

    @classmethod
    def from_error(cls, exc: DivergenceError) -> "RunStatus":
        """The status of a run stopped by ``exc``."""
        return cls(False, exc.time, exc.signal, exc.axis, exc.value, exc.limit, exc.group,
                   str(exc))

    def error(self) -> DivergenceError | None:
        """The :class:`~sim.engine.DivergenceError` of a diverged run (None when completed)."""
        if self.completed:
            return None
        return DivergenceError(time=self.time, signal=self.signal, axis=self.axis,
                               value=self.value, limit=self.limit, group=self.group)


@dataclass(frozen=True, eq=False)
class BatchResult:
    """Result of :func:`simulate_batch`: ``n_runs`` trajectories on one time grid.

    Attributes
    ----------
    t : ndarray (n_rec,)
        Recorded sample times (s): every ``record_every``-th plant sample and the last.
    x : ndarray (n_runs, n_rec, nx)
        Plant states.
    u : ndarray (n_runs, n_rec, nu)
        Applied inputs (held on ``[t_i, t_{i+1})``).
    log : ndarray (n_runs, n_rec, nl)
        Controller logs.
    u_cmd : ndarray (n_runs, n_rec, nc)
        Controller commands (before the actuator).
    reference, disturbance : ndarray (n_runs, n_rec, nr) and (n_runs, n_rec, nd)
        The input sequences at the recorded samples (read-only broadcast views when shared).
    final_state : ndarray (n_runs, n_state)
        Closed-loop state ``s = [z; xa; xs; x]`` at ``t = N plant_dt`` (NaN for a diverged
        run).
    parameters : ndarray (n_runs, n_p)
        Run-time parameters of each run.
    status : tuple of RunStatus
        One per run.
    state_names, input_names, log_names, command_names, reference_names, disturbance_names,
    parameter_names : tuple of str
    plant_dt, control_dt : float
        Plant step and control period (s).
    record_every : int
        Plant steps between recorded samples.
    engine : str
        ``'compiled'`` or ``'sx'``: the engine that ran.
    threads : int
        Threads of the map (1 = serial).

    Notes
    -----
    A diverged run's record is NaN after its first offending sample (that sample is kept).
    """

    t: np.ndarray
    x: np.ndarray
    u: np.ndarray
    log: np.ndarray
    u_cmd: np.ndarray
    reference: np.ndarray
    disturbance: np.ndarray
    final_state: np.ndarray
    parameters: np.ndarray
    status: tuple[RunStatus, ...]
    state_names: tuple[str, ...]
    input_names: tuple[str, ...]
    log_names: tuple[str, ...]
    command_names: tuple[str, ...]
    reference_names: tuple[str, ...]
    disturbance_names: tuple[str, ...]
    parameter_names: tuple[str, ...]
    plant_name: str
    controller_name: str
    plant_dt: float
    control_dt: float
    record_every: int
    engine: str
    threads: int

    @property
    def n_runs(self) -> int:
        """Number of runs."""
        return len(self.status)

    @property
    def completed(self) -> np.ndarray:
        """Boolean mask of the runs that completed."""
        return np.array([s.completed for s in self.status], dtype=bool)

    @property
    def diverged(self) -> dict[int, RunStatus]:
        """Run index -> status, for the runs that diverged."""
        return {i: s for i, s in enumerate(self.status) if not s.completed}

    def trajectory(self, i: int) -> Trajectory:
        """Run ``i`` as a :class:`sim.engine.Trajectory` (views, no copies).

        Raises
        ------
        IndexError
            ``i`` out of range.
        sim.engine.DivergenceError
            Run ``i`` diverged (the error :func:`sim.engine.simulate` would have raised).
        """
        if isinstance(i, bool) or not isinstance(i, (int, np.integer)):
            raise TypeError(f"i: expected a run index (int), got {type(i).__name__}")
        if not -self.n_runs <= i < self.n_runs:
            raise IndexError(f"i: run index out of range 0..{self.n_runs - 1}, got {i}")
        st = self.status[i]
        if not st.completed:
            raise st.error()
        return Trajectory(t=self.t, x=self.x[i], u=self.u[i], log=self.log[i],
                          reference=self.reference[i], disturbance=self.disturbance[i],
                          state_names=self.state_names, input_names=self.input_names,
                          log_names=self.log_names, reference_names=self.reference_names,
                          disturbance_names=self.disturbance_names, plant_name=self.plant_name,
                          controller_name=self.controller_name, plant_dt=self.plant_dt,
                          control_dt=self.control_dt, u_cmd=self.u_cmd[i],
                          command_names=self.command_names, parameters=self.parameters[i],
                          parameter_names=self.parameter_names)


# --------------------------------------------------------------------------------------------
# arguments
# --------------------------------------------------------------------------------------------

def _runs_of_vector(name: str, value) -> int | None:
    """Number of runs of a per-run vector argument (2-D), None when shared or absent."""
    if value is None or isinstance(value, Mapping):
        return None
    if isinstance(value, (list, tuple)) and value and all(isinstance(v, Mapping)
                                                          for v in value):
        return len(value)
    try:
        a = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise TypeError(f"{name}: expected numbers (one row per run for per-run values)") \
            from exc
    if a.ndim > 2:
        raise ValueError(f"{name}: expected a vector or one row per run, got shape {a.shape}")
    return a.shape[0] if a.ndim == 2 else None


def _runs_of_sequence(name: str, value) -> int | None:
    """Number of runs of a per-run sequence (3-D array), None when shared."""
    if value is None or callable(value) or isinstance(value, (str, bytes)):
        return None
    try:
        a = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        return None                      # let the engine's validation name the problem
    if a.ndim > 3:
        raise ValueError(f"{name}: expected (N+1, width), or (n_runs, N+1, width) per run, got "
                         f"shape {a.shape}")
    return a.shape[0] if a.ndim == 3 else None


def _pick(value, n_runs_of, i):
    """Run ``i``'s entry of a per-run argument (``n_runs_of`` not None) or the shared value."""
    if n_runs_of is None:
        return value
    if isinstance(value, (list, tuple)) and value and isinstance(value[0], Mapping):
        return value[i]
    return np.asarray(value, dtype=float)[i]


def _threads(threads, n_runs: int) -> int:
    if threads is None:
        return max(1, min(n_runs, os.cpu_count() or 1))
    return min(_integer("threads", threads), n_runs)


# --------------------------------------------------------------------------------------------
# the batch
# --------------------------------------------------------------------------------------------

def _mapped(loop: ClosedLoop, fn, key, n: int, threads: int):
    """``fn.map(n, 'thread', threads)`` (serial when 1 thread or threads are unavailable),
    cached on the loop."""
    cache_key = ("map",) + key + (n, threads)
    got = loop._chunks.get(cache_key)
    if got is not None:
        return got
    if n == 1:
        mapped, used = fn, 1
    elif threads > 1:
        try:
            mapped, used = fn.map(n, "thread", threads), threads
        except RuntimeError:  # pragma: no cover - CasADi built without threads
            mapped, used = fn.map(n, "serial"), 1
    else:
        mapped, used = fn.map(n, "serial"), 1
    loop._chunks[cache_key] = (mapped, used)
    return mapped, used


def simulate_batch(loop: ClosedLoop, *, duration, x0, reference=None, disturbance=None,
                   noise=None, z0=None, xa0=None, xs0=None, p=None, n_runs: int | None = None,
                   limits=None, record_every: int = 1, engine: str = "auto",
                   threads: int | None = None, chunk_periods: int | None = None) -> BatchResult:
    """Simulate ``n_runs`` runs of one :class:`~sim.engine.ClosedLoop` side by side.

    Every argument takes the form :func:`sim.engine.simulate` accepts (then it is shared by
    all runs) or a per-run form with the run as first axis:

    Parameters
    ----------
    loop : ClosedLoop
    duration : float
        Simulated time (s), a multiple of ``loop.plant_dt``; the same for every run.
    x0 : array_like (nx,) or (n_runs, nx)
        Initial plant states.
    reference, disturbance, noise : callable, array_like or None
        As for :func:`~sim.engine.simulate` (shared), or an array ``(n_runs, N+1, width)``:
        one sequence per run.
    z0, xa0, xs0 : array_like, optional
        Controller, actuator and sensor initial states: ``(nz,)`` shared or ``(n_runs, nz)``
        (likewise ``na``, ``ns``); default the loop's.
    p : array_like (n_p,) or (n_runs, n_p), dict or sequence of dicts, optional
        Run-time parameters (a vector or ``{name: value}`` overrides of ``loop.p0``), shared or
        one per run.
    n_runs : int, optional
        Number of runs; default from the per-run arguments (which must agree), else 1.
    limits : dict, optional
        Divergence bounds, as for :func:`~sim.engine.simulate`.
    record_every : int
        Keep every ``record_every``-th sample and the last (default 1: all); divergence is
        checked on every sample.  A 60 s run at 2 kHz records ``120001 x n_out`` floats per run
        at ``record_every=1`` (about 30 MB for the MRAC loops).
    engine : {'auto', 'sx', 'compiled'}
        As for :func:`~sim.engine.simulate` (``'auto'`` counts the steps of all runs).
    threads : int, optional
        Threads of the map (default ``min(n_runs, os.cpu_count())``; 1 = serial).
    chunk_periods : int, optional
        Control periods per chunk (default about DEFAULT_CHUNK_STEPS plant steps).

    Returns
    -------
    BatchResult

    Raises
    ------
    ValueError, TypeError
        Bad arguments (the message starts with the argument name, ``x0[3]`` for run 3) or
        per-run arguments that disagree on ``n_runs``.
    sim.engine.compiled.CompileError
        ``engine='compiled'`` and the compiler fails.

    Notes
    -----
    Divergence never raises here: see :attr:`BatchResult.status`.
    """
    if not isinstance(loop, ClosedLoop):
        raise TypeError(f"loop: expected a ClosedLoop (see build_closed_loop), got "
                        f"{type(loop).__name__}")
    c, pl = loop.controller, loop.plant
    M, dt = loop.steps_per_period, loop.plant_dt
    N = _step_count(loop, duration)
    t = np.arange(N + 1) * dt

    vec_args = {"x0": x0, "z0": z0, "xa0": xa0, "xs0": xs0, "p": p}
    seq_args = {"reference": reference, "disturbance": disturbance, "noise": noise}
    counts = {k: _runs_of_vector(k, v) for k, v in vec_args.items()}
    counts.update({k: _runs_of_sequence(k, v) for k, v in seq_args.items()})
    given = {k: v for k, v in counts.items() if v is not None}
    if n_runs is not None:
        n_runs = _integer("n_runs", n_runs)
        given = {"n_runs": n_runs, **given}
    sizes = set(given.values())
    if len(sizes) > 1:
        raise ValueError("n_runs: per-run arguments disagree on the number of runs: "
                         + ", ".join(f"{k} {v}" for k, v in given.items()))
    n = sizes.pop() if sizes else 1
    if n < 1:
        raise ValueError(f"n_runs: must be >= 1, got {n}")

    S0 = np.empty((n, loop.n_state))
    Pm = np.empty((n, loop.n_p))
    for i in range(n):
        where = f"[{i}]" if any(counts[k] is not None for k in ("x0", "z0", "xa0", "xs0")) \
            else ""
        S0[i] = _initial_state(loop, *(_pick(vec_args[k], counts[k], i)
                                       for k in ("x0", "z0", "xa0", "xs0")), where=where)
        try:
            Pm[i] = loop.parameters(_pick(p, counts["p"], i))
        except (TypeError, ValueError) as exc:
            if counts["p"] is None:
                raise
            raise type(exc)(f"p[{i}]: {exc}") from exc

    widths = {"reference": c.nr, "disturbance": pl.nd, "noise": loop.n_noise}
    seqs = {}
    for k, v in seq_args.items():
        if counts[k] is None:
            seqs[k] = _sequence(k, v, t, widths[k], default_zero=k != "reference" or c.nr == 0)
        else:
            arr = np.asarray(v, dtype=float)
            for i in range(n):
                _sequence(f"{k}[{i}]", arr[i], t, widths[k], default_zero=False)
            if arr.shape[1:] != (N + 1, widths[k]):
                raise ValueError(f"{k}: expected shape ({n}, {N + 1}, {widths[k]}), got "
                                 f"{arr.shape}")
            seqs[k] = arr

    K = _chunk_periods(loop, chunk_periods)
    lim, groups = _limit_vector(limits, loop)
    lim_cmp = np.where(np.isfinite(lim), lim, np.finfo(float).max)
    every = _integer("record_every", record_every)
    fn_c = _compiled_or_sx(loop, engine, _choose_engine(loop, engine, N * n, K), K)
    eng = "sx" if fn_c is None else "compiled"
    fn = fn_c if fn_c is not None else loop.chunk_function(K)
    n_threads = _threads(threads, n)
    mapped, used = _mapped(loop, fn, (eng, K), n, n_threads)

    P = -(-(N // M + 1) // K) * K       # periods, padded to whole chunks
    KM = K * M
    # chunk buffers, C-order (run, ...) == CasADi's column-major horizontal stacking
    S_in = np.ascontiguousarray(S0)
    S_out = np.empty((n, loop.n_state)) if eng == "compiled" else np.empty((n, K, loop.n_state))
    P_in = np.ascontiguousarray(Pm) if eng == "compiled" else \
        np.ascontiguousarray(np.repeat(Pm[:, None, :], K, axis=1))
    L_in = np.ascontiguousarray(np.broadcast_to(lim_cmp, (n, loop.n_out)))
    status = np.full((n, 2), -1.0)
    Wc = np.empty((n, KM, loop.n_w))
    Yc = np.empty((n, KM, loop.n_out))
    cols, off = [], 0
    for k in ("reference", "disturbance", "noise"):
        cols.append((slice(off, off + widths[k]), seqs[k], counts[k] is not None))
        off += widths[k]
    W_shared = None
    if not any(per_run for _, _, per_run in cols):   # one padded block, copied per chunk
        W_shared = np.empty((P * M, loop.n_w))
        for sl, arr, _ in cols:
            W_shared[:N + 1, sl] = arr
        W_shared[N + 1:] = W_shared[N]

    keep = _record_rows(N + 1, every)
    n_rec = N + 1 if keep is None else keep.size
    Y = np.empty((n, n_rec, loop.n_out))
    buf, trig = mapped.buffer()
    out_names = loop.output_names
    first_bad = {}                       # run -> (row, column)
    alive = np.ones(n, dtype=bool)
    period = 0
    while period < P and alive.any():
        r0, r1 = period * M, (period + K) * M
        r1c = min(r1, N + 1)
        h = r1c - r0
        if W_shared is not None:
            Wc[...] = W_shared[r0:r1]
        for sl, arr, per_run in cols if W_shared is None else ():  # padded with sample N
            if per_run:
                Wc[:, :h, sl] = arr[:, r0:r1c]
                if h < KM:
                    Wc[:, h:, sl] = arr[:, N][:, None, :]
            else:
                Wc[:, :h, sl] = arr[r0:r1c]
                if h < KM:
                    Wc[:, h:, sl] = arr[N]
        buf.set_arg(0, memoryview(S_in))
        buf.set_arg(1, memoryview(Wc))
        buf.set_arg(2, memoryview(P_in))
        buf.set_res(0, memoryview(S_out))
        buf.set_res(1, memoryview(Yc))
        if eng == "compiled":
            buf.set_arg(3, memoryview(L_in))
            buf.set_res(2, memoryview(status))
        trig()
        if buf.ret() != 0:  # pragma: no cover
            raise RuntimeError(f"casadi evaluation of {mapped.name()} failed")
        for r in np.flatnonzero(alive):
            if eng == "compiled":
                i = int(status[r, 0])
                bad = (i, int(status[r, 1])) if 0 <= i < h else None
            else:
                bad = _first_offence(Yc[r, :h], lim_cmp)
            if bad is not None:
                first_bad[int(r)] = (r0 + bad[0], bad[1], float(Yc[r, bad[0], bad[1]]))
                alive[r] = False
        if keep is None:
            Y[:, r0:r1c] = Yc[:, :h]
        else:
            a, b = np.searchsorted(keep, (r0, r1c))
            Y[:, a:b] = Yc[:, keep[a:b] - r0]
        S_in[...] = S_out if eng == "compiled" else S_out[:, -1]
        period += K

    final = S_in.copy()
    statuses = []
    rows_t = t if keep is None else t[keep]
    for r in range(n):
        if r not in first_bad:
            statuses.append(RunStatus(True))
            continue
        row, j, value = first_bad[r]
        err = DivergenceError(time=t[row], signal=out_names[j], axis=_axis_of_row(loop, j),
                              value=value, limit=lim[j], group=groups[j])
        statuses.append(RunStatus.from_error(err))
        after = (np.arange(N + 1) if keep is None else keep) > row
        Y[r, after] = math.nan
        final[r] = math.nan

    def record(k, width):
        arr = seqs[k]
        if counts[k] is None:
            arr = arr if keep is None else arr[keep]
            return np.broadcast_to(arr, (n, n_rec, width))
        out = arr if keep is None else arr[:, keep]
        out = np.array(out, dtype=float)
        out.setflags(write=False)
        return out

    Y.setflags(write=False)
    final.setflags(write=False)
    Pm.setflags(write=False)
    ts = np.ascontiguousarray(rows_t)
    ts.setflags(write=False)
    nx, nu, nl = pl.nx, pl.nu, c.nl
    return BatchResult(
        t=ts, x=Y[:, :, :nx], u=Y[:, :, nx:nx + nu], log=Y[:, :, nx + nu:nx + nu + nl],
        u_cmd=Y[:, :, nx + nu + nl:], reference=record("reference", c.nr),
        disturbance=record("disturbance", pl.nd), final_state=final, parameters=Pm,
        status=tuple(statuses), state_names=pl.state_names, input_names=pl.input_names,
        log_names=c.log_names, command_names=out_names[nx + nu + nl:],
        reference_names=c.reference_names, disturbance_names=pl.disturbance_names,
        parameter_names=loop.parameter_names, plant_name=pl.name, controller_name=c.name,
        plant_dt=dt, control_dt=c.dt, record_every=every, engine=eng, threads=used)
