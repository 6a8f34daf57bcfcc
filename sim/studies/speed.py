"""Studies at engine speed: the figures of ``python -m sim.studies.bench --only studies``.

Measured side by side in one process on the paper's ``mrac_fsf`` scenario (full-state MRAC
on all three axes, nonlinear rigid body; 60 s at 2 kHz = 120 000 plant steps):

``loop``
    the compiled loop alone: one call of the whole-run entry of the compiled library
    (:class:`sim.engine.compiled.CompiledRun`) on inputs prepared beforehand and a record
    buffer allocated once.
``plain_c``
    a plain C for-loop that calls the same CasADi-generated period function
    (``CodeGenerator`` of :attr:`sim.engine.ClosedLoop.period_function`) once per plant step
    on preallocated buffers (state ping-pong, one input row and one output row per step, no
    divergence check, no record layout), built here with the same compiler and flags as the
    engine (:data:`sim.engine.compiled.DEFAULT_FLAGS`) and timed through ctypes like the
    loop.  Its outputs are compared with the engine's (they must be the same floats).
``single_run``
    one run end to end: :func:`sim.engine.simulate` (validation, input sequences, the loop),
    :meth:`sim.studies.scenarios.ScenarioRun.result` and
    :meth:`sim.output.results.SimResult.metrics`; the warm single-run rate is its inverse.
``montecarlo``
    :func:`sim.studies.montecarlo.run_montecarlo` end to end with ``workers`` processes
    (pool start, draws and their checks, dispatch, summary), in runs per second.

Ratios (targets of issue 22, reported, never asserted; the machine's load is recorded):
Monte Carlo rate / (workers x single-run rate) >= 0.70; one run end to end / loop <= 1.25;
loop / plain C <= 1.5.  Timings are medians over ``repeats``, the variants interleaved so
that a burst of load from other jobs hits all of them; the same figures are also given in CPU
time (the thread's, and for Monte Carlo the workers' and the parent's together), which the
load of other jobs does not enter.
"""

from __future__ import annotations

import ctypes
import hashlib
import os
import statistics
import subprocess
import tempfile
import time
from pathlib import Path

import numpy as np

__all__ = ["STUDY_TARGETS", "plain_c_source", "PlainCLoop", "measure_studies",
           "render_studies"]

#: Targets of issue 22, item 5 (reported, never asserted).
STUDY_TARGETS = {"montecarlo_vs_workers_x_single": 0.70, "single_run_vs_loop": 1.25,
                 "loop_vs_plain_c": 1.5}

_PLAIN_DRIVER = r"""
/* ---- plain C loop (sim/studies/speed.py): the period function once per plant step ---- */
#include <stdlib.h>
#include <string.h>
int hover_plain_loop(const casadi_real* s0, const casadi_real* W, const casadi_real* p,
                     casadi_real* Y, long long n_steps) {
  casadi_int a = 0, r = 0, niw = 0, nw = 0;
  long long i;
  casadi_real *w, *sa, *sb, *tmp;
  const casadi_real **arg;
  casadi_real **res;
  casadi_int *iw;
  void *mem;
  @F@_work(&a, &r, &niw, &nw);
  if (a < 3) a = 3;
  if (r < 2) r = 2;
  mem = malloc((a + r) * sizeof(void*) + (niw + 1) * sizeof(casadi_int)
               + (nw + 2 * @NS@) * sizeof(casadi_real));
  if (!mem) return 2;
  w = (casadi_real*) mem; sa = w + nw; sb = sa + @NS@;
  arg = (const casadi_real**) (sb + @NS@); res = (casadi_real**) (arg + a);
  iw = (casadi_int*) (res + r);
  memcpy(sa, s0, @NS@ * sizeof(casadi_real));
  for (i = 0; i < n_steps; ++i) {
    arg[0] = sa; arg[1] = W + i * @NW@; arg[2] = p;
    res[0] = sb; res[1] = Y + i * @NOUT@;
    if (@F@(arg, res, iw, w, 0)) { free(mem); return 1; }
    tmp = sa; sa = sb; sb = tmp;
  }
  free(mem);
  return 0;
}
"""


def plain_c_source(loop) -> str:
    """C source of the plain loop over ``loop``'s period function (one plant step per call:
    ``loop.steps_per_period`` must be 1)."""
    import casadi as ca

    if loop.steps_per_period != 1:
        raise ValueError(f"loop: the plain C loop steps one plant step per period call, got "
                         f"steps_per_period = {loop.steps_per_period}")
    F = loop.period_function
    cg = ca.CodeGenerator("hover_plain", {"with_header": False, "verbose": False})
    cg.add(F)
    driver = _PLAIN_DRIVER
    for key, val in {"F": F.name(), "NS": F.numel_in(0), "NW": F.size1_in(1),
                     "NOUT": F.size1_out(1)}.items():
        driver = driver.replace(f"@{key}@", str(val))
    return "#define CASADI_SYMBOL_EXPORT static\n" + cg.dump() + driver


class PlainCLoop:
    """The plain C loop of ``loop``, compiled into ``directory`` (default: a temporary one)
    with ``compiler`` and ``flags`` (default the engine's); ``run(s0, W, p, Y, n_steps)``."""

    def __init__(self, loop, *, directory=None, compiler=None, flags=None):
        from sim.engine.compiled import DEFAULT_FLAGS, CompileError, find_compiler

        cc = tuple(compiler) if compiler else find_compiler()
        if not cc:
            raise CompileError("compiler: no C compiler found ($CC, cc, gcc, clang)")
        self.compiler, self.flags = cc, tuple(flags or DEFAULT_FLAGS)
        src = plain_c_source(loop)
        key = hashlib.sha256((src + " ".join(cc + self.flags)).encode()).hexdigest()[:16]
        self._tmp = None
        if directory is None:
            self._tmp = tempfile.TemporaryDirectory(prefix="hover-plain-")
            directory = self._tmp.name
        folder = Path(directory)
        folder.mkdir(parents=True, exist_ok=True)
        c_file, so = folder / f"plain_{key}.c", folder / f"plain_{key}.so"
        c_file.write_text(src, encoding="utf-8")
        proc = subprocess.run([*cc, *self.flags, "-o", str(so), str(c_file), "-lm"],
                              capture_output=True, text=True)
        if proc.returncode != 0:
            raise CompileError(f"compiler: the plain C loop failed: "
                               f"{(proc.stderr or proc.stdout).strip().splitlines()[:1]}")
        self._lib = ctypes.CDLL(str(so))
        fn = self._lib.hover_plain_loop
        fn.argtypes = [ctypes.c_void_p] * 4 + [ctypes.c_longlong]
        fn.restype = ctypes.c_int
        self._fn = fn

    def run(self, s0, W, p, Y, n_steps: int) -> None:
        """Advance ``n_steps`` plant steps from ``s0``: input row ``i`` of ``W`` (C-order
        ``(n, nw)``), output row ``i`` into ``Y`` (C-order ``(n, n_out)``)."""
        for a in (s0, W, p, Y):
            if not (a.dtype == np.float64 and a.flags.c_contiguous):
                raise ValueError("PlainCLoop.run: C-contiguous float64 arrays expected")
        if self._fn(s0.ctypes.data, W.ctypes.data, p.ctypes.data, Y.ctypes.data,
                    int(n_steps)) != 0:
            raise RuntimeError("hover_plain_loop failed")


def _load() -> list[float] | None:
    try:
        return [round(v, 2) for v in os.getloadavg()]
    except OSError:  # pragma: no cover
        return None


def measure_studies(*, repeats: int = 5, mc_runs: int = 64, workers: int = 2,
                    progress=None) -> dict:
    """Measure the figures of the module docstring; a JSON-ready record."""
    from sim.engine.run import _initial_state, simulate
    from sim.studies.bench import _setup
    from sim.studies.montecarlo import run_montecarlo

    say = progress or (lambda _msg: None)
    rec: dict = {"scenario": "mrac_fsf", "repeats": repeats, "targets": STUDY_TARGETS,
                 "load_average_start": _load()}
    run, loop, t, kw = _setup(60.0)
    n = t.size
    s0 = _initial_state(loop, kw["x0"], kw["z0"], None, kw["xs0"])
    pvec = np.ascontiguousarray(loop.parameters(kw["p"]), dtype=float)
    traj = simulate(loop, engine="compiled", **kw)         # builds / loads the library
    from sim.engine.compiled import compiled_run
    from sim.engine.run import _chunk_periods, _limit_vector

    run_c = compiled_run(loop, _chunk_periods(loop, None))
    lim, _ = _limit_vector(kw["limits"], loop)
    lim_cmp = np.ascontiguousarray(np.where(np.isfinite(lim), lim, np.finfo(float).max))
    R = np.ascontiguousarray(kw["reference"], dtype=float)
    D = np.ascontiguousarray(kw["disturbance"], dtype=float)
    V = None if kw["noise"] is None else np.ascontiguousarray(kw["noise"], dtype=float)
    Yt = np.empty((loop.n_out, n))
    W = np.zeros((n, loop.n_w))
    W[:, :R.shape[1]] = R
    W[:, R.shape[1]:R.shape[1] + D.shape[1]] = D
    if V is not None:
        W[:, R.shape[1] + D.shape[1]:] = V
    Yp = np.empty((n, loop.n_out))
    t0 = time.perf_counter()
    plain = PlainCLoop(loop)
    rec["plain_c_build_s"] = time.perf_counter() - t0
    rec["compiler"] = " ".join(plain.compiler)
    rec["flags"] = " ".join(plain.flags)

    def loop_alone():
        run_c(s0, R, D, V, pvec, lim_cmp, n, 1, Yt)

    def plain_c():
        plain.run(s0, W, pvec, Yp, n)

    def single():
        tr = simulate(loop, engine="compiled", **kw)
        return run.result(tr, loop).metrics()

    for fn in (loop_alone, plain_c, single):                # warm-up (pages, caches)
        fn()
    rec["plain_c_equals_engine"] = bool(np.array_equal(Yp, Yt.T)) and \
        bool(np.array_equal(np.asarray(traj.x), Yp[:, :loop.plant.nx]))
    times = {"loop": [], "plain_c": [], "single_run": []}
    cpu = {k: [] for k in times}
    for _ in range(repeats):
        for key, fn in (("loop", loop_alone), ("plain_c", plain_c), ("single_run", single)):
            t0, c0 = time.perf_counter(), time.thread_time()
            fn()
            cpu[key].append(time.thread_time() - c0)
            times[key].append(time.perf_counter() - t0)
    for key, v in times.items():
        rec[key] = {"median_s": statistics.median(v), "times_s": v,
                    "cpu_median_s": statistics.median(cpu[key])}
    say(f"loop {rec['loop']['median_s'] * 1e3:.1f} ms, plain C "
        f"{rec['plain_c']['median_s'] * 1e3:.1f} ms, one run end to end "
        f"{rec['single_run']['median_s'] * 1e3:.1f} ms")
    # the parts of one run, for the record
    parts = {"simulate": [], "result": [], "metrics": []}
    for _ in range(repeats):             # CPU time of this thread: robust to other jobs
        t0 = time.thread_time()
        tr = simulate(loop, engine="compiled", **kw)
        t1 = time.thread_time()
        res = run.result(tr, loop)
        t2 = time.thread_time()
        res.metrics()
        t3 = time.thread_time()
        for key, v in zip(parts, (t1 - t0, t2 - t1, t3 - t2)):
            parts[key].append(v)
    rec["single_run_parts_s"] = {k: statistics.median(v) for k, v in parts.items()}
    del traj, tr, res, Yp, W

    single_rate = 1.0 / rec["single_run"]["median_s"]
    t0, c0 = time.perf_counter(), time.process_time()
    mc = run_montecarlo("mrac_fsf", n_runs=mc_runs, workers=workers, engine="compiled")
    wall = time.perf_counter() - t0
    parent_cpu = time.process_time() - c0
    worker_cpu = float(mc.summary["throughput"].get("worker_cpu_s", float("nan")))
    rec["montecarlo"] = {"runs": mc_runs, "workers": workers, "end_to_end_s": wall,
                         "runs_per_s": mc_runs / wall,
                         "dispatch_s": mc.summary["throughput"]["wall_time_s"],
                         "executor_start_s": mc.summary["throughput"]["executor_start_s"],
                         "tasks": mc.summary["throughput"]["tasks"],
                         "worker_cpu_s": worker_cpu, "parent_cpu_s": parent_cpu,
                         "cpu_per_run_s": (worker_cpu + parent_cpu) / mc_runs}
    say(f"montecarlo: {mc_runs / wall:.1f} runs/s end to end ({workers} workers)")
    rec["single_run_rate_per_s"] = single_rate
    rec["ratios"] = {
        "montecarlo_vs_workers_x_single": (mc_runs / wall) / (workers * single_rate),
        "single_run_vs_loop": rec["single_run"]["median_s"] / rec["loop"]["median_s"],
        "loop_vs_plain_c": rec["loop"]["median_s"] / rec["plain_c"]["median_s"]}
    # the same ratios in CPU time (other jobs' load does not enter; the Monte Carlo one is
    # the single run's CPU over a Monte Carlo run's, workers' and parent's together)
    rec["cpu_ratios"] = {
        "montecarlo_vs_workers_x_single": rec["single_run"]["cpu_median_s"]
        / rec["montecarlo"]["cpu_per_run_s"],
        "single_run_vs_loop": rec["single_run"]["cpu_median_s"] / rec["loop"]["cpu_median_s"],
        "loop_vs_plain_c": rec["loop"]["cpu_median_s"] / rec["plain_c"]["cpu_median_s"]}
    rec["load_average_end"] = _load()
    return rec


def render_studies(rec: dict) -> list[str]:
    """Lines of the studies table (side by side, with targets and the load average)."""
    ms = lambda s: f"{s * 1e3:.1f} ms"  # noqa: E731
    r, tg, mc = rec["ratios"], rec["targets"], rec["montecarlo"]
    parts = rec["single_run_parts_s"]
    lines = [f"studies at engine speed ({rec['scenario']}, 60 s at 2 kHz; median of "
             f"{rec['repeats']}; load average {rec['load_average_start']} at the start, "
             f"{rec['load_average_end']} at the end):",
             f"  plain C loop (same generated step, {rec['compiler']} {rec['flags']}): "
             f"{ms(rec['plain_c']['median_s'])}"
             f"{'' if rec['plain_c_equals_engine'] else ' (OUTPUTS DIFFER)'}",
             f"  compiled loop alone:                {ms(rec['loop']['median_s'])}",
             f"  one run end to end:                 {ms(rec['single_run']['median_s'])} "
             f"(CPU: simulate {ms(parts['simulate'])}, result {ms(parts['result'])}, "
             f"metrics {ms(parts['metrics'])}); warm single-run rate "
             f"{rec['single_run_rate_per_s']:.1f} runs/s",
             f"  Monte Carlo end to end:             {mc['runs_per_s']:.1f} runs/s "
             f"({mc['runs']} runs, {mc['workers']} workers, {mc['end_to_end_s']:.2f} s; "
             f"pool start {mc['executor_start_s']:.2f} s)",
             f"  ratios: Monte Carlo / ({mc['workers']} x single run) "
             f"{r['montecarlo_vs_workers_x_single']:.2f} (target >= "
             f"{tg['montecarlo_vs_workers_x_single']:g}); one run / loop "
             f"{r['single_run_vs_loop']:.2f} (target <= {tg['single_run_vs_loop']:g}); "
             f"loop / plain C {r['loop_vs_plain_c']:.2f} (target <= "
             f"{tg['loop_vs_plain_c']:g})"]
    c = rec["cpu_ratios"]
    lines.append(f"  in CPU time (robust to load): loop {ms(rec['loop']['cpu_median_s'])}, plain "
                 f"C {ms(rec['plain_c']['cpu_median_s'])}, one run "
                 f"{ms(rec['single_run']['cpu_median_s'])}, a Monte Carlo run "
                 f"{ms(mc['cpu_per_run_s'])}; ratios {c['montecarlo_vs_workers_x_single']:.2f}, "
                 f"{c['single_run_vs_loop']:.2f}, {c['loop_vs_plain_c']:.2f}")
    return lines
