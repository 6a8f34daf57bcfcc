"""Benchmark of the simulation engines (compiled C, CasADi SX, a NumPy loop, python-control).

Run ``python -m sim.studies.bench [--json] [--repeats N] [--batch-runs N] [--only studies|startup]
[--mc-runs N] [--workers N]``.

One closed loop, four ways, side by side in one process: the paper parameter set's
``mrac_fsf`` scenario (full-state MRAC on all three axes, Eq. 32-43, Table II; nonlinear rigid
body, Eq. 6), 60 s at 2 kHz = 120 000 plant steps:

``compiled``
    :func:`sim.engine.simulate` with ``engine='compiled'`` (:mod:`sim.engine.compiled`).
``sx``
    the same with ``engine='sx'`` (CasADi's virtual machine on the ``mapaccum`` chunks).
``numpy``
    a plain per-step loop in Python on NumPy floats of the same sampled equations, written
    with the emitted :mod:`generated` functions (:func:`generated.mrac_fsf.control`,
    ``adaptation_rhs``, ``reference_model_rhs``, ``inertia_estimate``,
    :func:`generated.plant.nonlinear_rhs`): at each 0.5 ms sample ``u = theta1 u_c - theta2 y
    - theta3 y'`` is held, the law's state takes one RK4 step, the plant one RK4 step.
``python_control``
    python-control's ``input_output_response`` of the *continuous* closed loop as one
    ``NonlinearIOSystem`` (plant + continuous adaptation law + reference model, 21 states, the
    same generated functions), solved by SciPy's RK45 with ``rtol = 1e-8, atol = 1e-10`` and
    reported on the 2 kHz grid.

Agreement is asserted (the script exits 1 otherwise): compiled vs SX to ``1e-12`` and the
NumPy loop vs compiled to ``1e-9`` (max abs difference over every state, input and controller
state: the same equations, rounding only); python-control vs the sampled run to ``2e-4`` rad
on the angles (the sampled run holds ``u`` for 0.5 ms and integrates the law by RK4 at
2 kHz, an O(h) difference; the measured value is printed).  Timings are medians over
``--repeats`` runs (default 3) of the simulation alone (inputs prepared beforehand); each
engine's ``*_ratio_vs_python_control`` is python-control's time over the engine's (a
speed-up).  Also measured: the build of the compiled chunk (cache hit or not, and a cold
compile into a temporary folder), the simulations of a whole ``hover-sim paper`` run per
engine (:func:`sim.studies.paper.run_paper` without figures or files; the sum of its scenarios'
simulation times, loops already built by a first pass), and batched throughput
(:func:`sim.engine.batch.simulate_batch`, 60 s runs with per-run inertias, recorded at 100 Hz, all
cores).

Also the cold start of ``hover-design gains`` and ``hover-sim run proportional --duration 1``
as a ratio to a NumPy import in the same run (:mod:`sim.studies.startup`; target <= 3x for
``gains``); ``--startup-only`` (or ``--only startup``) measures that part alone.

And the studies at engine speed (:mod:`sim.studies.speed`), side by side in the same run: the
warm single-run rate (one run end to end: simulate, result, metrics), the Monte Carlo
end-to-end rate with ``--workers`` processes (default 2) over ``--mc-runs`` runs (default 64)
and its ratio to workers x the single-run rate (target >= 0.70), one run end to end / the
compiled loop alone (target <= 1.25) and the loop / a plain C for-loop over the same
generated step (built by the benchmark, target <= 1.5).  ``--only studies`` measures that part
alone (about 10-20 s).

Targets (reported, never asserted: timings depend on the machine and its load): compiled
<= 20 ms and >= 50x python-control, SX >= 10x, paper simulations < 1 s compiled, >= 40 batched
60 s runs per second.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import sys
import tempfile
import time

import numpy as np

__all__ = ["TARGETS", "TOLERANCES", "run_benchmark", "main"]

#: Targets of the issue (reported, never asserted).
TARGETS = {"compiled_s": 0.020, "compiled_ratio_vs_python_control": 50.0,
           "sx_ratio_vs_python_control": 10.0, "paper_compiled_s": 1.0,
           "batch_runs_per_s": 40.0}
#: Agreement asserted between the trajectories (max abs difference).
TOLERANCES = {"compiled_vs_sx": 1e-12, "numpy_vs_compiled": 1e-9,
              "python_control_vs_sampled_rad": 2e-4}
_SCENARIO = "mrac_fsf"
_PC_TOL = {"rtol": 1e-8, "atol": 1e-10}


def _cpu_model() -> str:
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as fh:
            for line in fh:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def _median(fn, repeats: int):
    times, out = [], None
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), times, out


# --------------------------------------------------------------------------------------------
# the loop and its inputs
# --------------------------------------------------------------------------------------------

def _setup(duration: float):
    from sim.studies.scenarios import _cached_loop, scenario_inputs, scenario_setup

    run = scenario_setup(_SCENARIO, duration=duration)
    loop = _cached_loop(run)
    n = round(run.duration / loop.plant_dt)
    t = np.arange(n + 1) * loop.plant_dt
    inputs = scenario_inputs(_SCENARIO, run.params, t, n_noise=loop.n_noise, plant=run.plant)
    states = run.initial_states()
    kwargs = dict(x0=np.asarray(states["x0"], dtype=float), duration=run.duration,
                  reference=inputs["reference"], disturbance=inputs["disturbance"],
                  noise=inputs["noise"], limits=inputs["limits"], z0=states["z0"],
                  xs0=states["xs0"], p=run.p)
    return run, loop, t, kwargs


def _axis_numbers(run):
    d = run.design.axes
    return {"bm0": np.array([a.bm0 for a in d]), "am1": np.array([a.am1 for a in d]),
            "am2": np.array([a.am2 for a in d]),
            "p": tuple(np.array(v) for v in zip(*[(a.P[0][0], a.P[0][1], a.P[1][1])
                                                  for a in d])),
            "gamma": tuple(np.array(v) for v in zip(*[a.Gamma for a in d])),
            "psi": d[0].psi, "inertia": tuple(float(v) for v in run.inertia)}


def _law_rhs(z, angle, rate, uc, k):
    """``z' `` of the three axes' laws (rows theta1..3, xm1, xm2; one column per axis)."""
    from generated import mrac_fsf as g

    theta, xm = (z[0], z[1], z[2]), (z[3], z[4])
    if k["psi"] == "estimate":
        used = g.inertia_estimate(z[0], k["bm0"])
    elif k["psi"] == "absorbed":
        used = 1.0
    else:  # pragma: no cover - oracle mode
        used = np.array(k["inertia"])
    th = g.adaptation_rhs(theta, (angle, rate), xm, uc, k["p"], k["gamma"], used)
    xmd = g.reference_model_rhs(xm, uc, k["bm0"], k["am1"], k["am2"])
    return np.array([th[0], th[1], th[2], xmd[0], xmd[1]])


def numpy_loop(run, t, kwargs) -> dict:
    """The sampled loop stepped in Python (NumPy floats; see the module docstring)."""
    from generated import mrac_fsf as g
    from generated.plant import nonlinear_rhs

    k = _axis_numbers(run)
    h = float(t[1] - t[0])
    R = np.asarray(kwargs["reference"], dtype=float)
    D = np.asarray(kwargs["disturbance"], dtype=float)
    V = kwargs["noise"]
    inertia = k["inertia"]
    x = np.array(kwargs["x0"], dtype=float)
    z = np.asarray(kwargs["z0"], dtype=float).reshape(3, 5).T.copy()   # (5 components, 3 axes)
    X = np.empty((t.size, 6))
    U = np.empty((t.size, 3))
    Z = np.empty((t.size, 15))

    def f_plant(xv, u, d):
        return np.array(nonlinear_rhs(xv, u, d, inertia))

    for i in range(t.size):
        X[i] = x
        Z[i] = z.T.reshape(-1)
        meas = x if V is None else x + V[i]
        angle, rate, uc = meas[0::2], meas[1::2], R[i]
        u = g.control((z[0], z[1], z[2]), (angle, rate), uc)
        U[i] = u
        k1 = _law_rhs(z, angle, rate, uc, k)
        k2 = _law_rhs(z + (h / 2) * k1, angle, rate, uc, k)
        k3 = _law_rhs(z + (h / 2) * k2, angle, rate, uc, k)
        k4 = _law_rhs(z + h * k3, angle, rate, uc, k)
        z = z + (h / 6) * (k1 + 2 * k2 + 2 * k3 + k4)
        d = D[i]
        q1 = f_plant(x, u, d)
        q2 = f_plant(x + (h / 2) * q1, u, d)
        q3 = f_plant(x + (h / 2) * q2, u, d)
        q4 = f_plant(x + h * q3, u, d)
        x = x + (h / 6) * (q1 + 2 * q2 + 2 * q3 + q4)
    return {"x": X, "u": U, "z": Z}


def python_control_system(run):
    """The continuous closed loop as a python-control ``NonlinearIOSystem``.

    States ``[x (6, Eq. 7); per axis theta1, theta2, theta3, xm1, xm2]``, inputs ``[u_c (3,
    rad); d (3, N m)]``, outputs the three angles (rad).
    """
    import control

    from generated import mrac_fsf as g
    from generated.plant import nonlinear_rhs

    k = _axis_numbers(run)

    def updfcn(t, X, U, params):
        x, z = X[:6], X[6:].reshape(3, 5).T
        angle, rate, uc = x[0::2], x[1::2], U[:3]
        u = g.control((z[0], z[1], z[2]), (angle, rate), uc)
        zd = _law_rhs(z, angle, rate, uc, k)
        xd = nonlinear_rhs(x, u, U[3:], k["inertia"])
        return np.concatenate([np.array(xd), zd.T.reshape(-1)])

    def outfcn(t, X, U, params):
        return X[[0, 2, 4]]

    return control.nlsys(updfcn, outfcn, inputs=6, outputs=3, states=21,
                         name="mrac_fsf_continuous")


def python_control_run(sys_, t, kwargs):
    import control

    U = np.hstack([kwargs["reference"], kwargs["disturbance"]]).T
    X0 = np.concatenate([kwargs["x0"], kwargs["z0"]])
    resp = control.input_output_response(sys_, t, U, X0, return_states=True,
                                         solve_ivp_method="RK45", solve_ivp_kwargs=_PC_TOL)
    return resp


# --------------------------------------------------------------------------------------------
# the measurements
# --------------------------------------------------------------------------------------------

def _paper_simulations(engine: str) -> dict:
    """Seconds of each simulation of a ``hover-sim paper`` run (:func:`sim.studies.paper.run_paper`
    without figures or files: its ``sim_seconds``, i.e. :func:`sim.studies.scenarios.run_scenario`)."""
    from design.parameters import load_parameters
    from sim.studies.paper import run_paper

    with tempfile.TemporaryDirectory() as tmp:
        res = run_paper(load_parameters(), out=tmp, progress=None, figures=False,
                        trajectories=False, workers=0, engine=engine)
    return {o.name: {"seconds": o.sim_seconds} for o in res.outcomes}


def run_benchmark(*, repeats: int = 3, batch_runs: int = 40, numpy_repeats: int | None = None,
                  mc_runs: int = 64, workers: int = 2, progress=None) -> dict:
    """Measure everything; returns the JSON-serialisable record (see :func:`main`)."""
    import casadi
    import control

    from sim.engine.batch import simulate_batch
    from sim.engine.compiled import cache_dir, compiled_chunk, find_compiler
    from sim.engine.run import _chunk_periods, simulate

    say = progress or (lambda _msg: None)
    rec: dict = {"machine": {"cpus": os.cpu_count(), "cpu": _cpu_model(),
                             "python": platform.python_version(),
                             "casadi": casadi.__version__, "control": control.__version__,
                             "numpy": np.__version__,
                             "compiler": " ".join(find_compiler() or ("none",))},
                 "repeats": repeats, "targets": TARGETS, "tolerances": TOLERANCES}
    rec["machine"]["load_average_start"] = _load()
    run, loop, t, kwargs = _setup(60.0)
    rec["loop"] = {"scenario": _SCENARIO, "plant": run.plant, "steps": int(t.size - 1),
                   "plant_dt_s": loop.plant_dt, "states": loop.n_state,
                   "outputs": loop.n_out, "parameters": loop.n_p}

    # build of the compiled chunk: the cache as it is, then a cold compile elsewhere
    K = _chunk_periods(loop, None)
    build = {"available": find_compiler() is not None, "cache_dir": str(cache_dir())}
    if build["available"]:
        _, info = compiled_chunk(loop, K)
        build.update(cache_hit=info.cache_hit, seconds=info.seconds,
                     compile_seconds=info.compile_seconds, key=info.key[:16],
                     path=str(info.path))
        with tempfile.TemporaryDirectory() as tmp:
            _, cold = compiled_chunk(loop, K, directory=tmp)
            build["cold_build_seconds"] = cold.seconds
            build["cold_compile_seconds"] = cold.compile_seconds
    rec["build"] = build
    say("build: " + ("cache hit" if build.get("cache_hit") else "compiled") if
        build["available"] else "build: no compiler")

    single, traj = {}, {}
    engines = ["compiled", "sx"] if build["available"] else ["sx"]
    times = {eng: [] for eng in engines}
    for eng in engines:
        traj[eng] = simulate(loop, engine=eng, **kwargs)         # warm-up (chunk built)
    for _ in range(repeats):      # engines interleaved: a burst of load hits all of them
        for eng in engines:
            t0 = time.perf_counter()
            simulate(loop, engine=eng, **kwargs)
            times[eng].append(time.perf_counter() - t0)
    for eng in engines:
        single[eng] = {"median_s": statistics.median(times[eng]), "times_s": times[eng]}
        say(f"{eng}: {single[eng]['median_s'] * 1e3:.1f} ms")
    sys_ = python_control_system(run)
    med, times, resp = _median(lambda: python_control_run(sys_, t, kwargs), repeats)
    single["python_control"] = {"median_s": med, "times_s": times,
                                "solver": f"RK45 rtol {_PC_TOL['rtol']:g} atol "
                                          f"{_PC_TOL['atol']:g}"}
    say(f"python-control: {med:.2f} s")
    nrep = numpy_repeats or repeats
    med, times, npl = _median(lambda: numpy_loop(run, t, kwargs), nrep)
    single["numpy"] = {"median_s": med, "times_s": times}
    say(f"numpy loop: {med:.2f} s")
    rec["single_run"] = single
    pc = single["python_control"]["median_s"]
    for eng in ("compiled", "sx", "numpy"):
        if eng in single:
            rec[f"{eng}_ratio_vs_python_control"] = pc / single[eng]["median_s"]

    # agreement
    ref = traj.get("compiled", traj["sx"])
    agree = {}
    if "compiled" in traj:
        agree["compiled_vs_sx"] = max(
            float(np.max(np.abs(getattr(traj["compiled"], k) - getattr(traj["sx"], k))))
            for k in ("x", "u", "log", "u_cmd"))
    z_engine = np.asarray(ref.log)           # law states are logged as theta1..3 and y_m
    names = ref.log_names
    cols = {f"{a}.{q}": names.index(f"{a}.{q}") for a in ("pitch", "roll", "yaw")
            for q in ("theta1", "theta2", "theta3", "y_m")}
    z_np = npl["z"]
    diff_z = max(float(np.max(np.abs(z_engine[:, cols[f"{a}.{q}"]] - z_np[:, 5 * i + j])))
                 for i, a in enumerate(("pitch", "roll", "yaw"))
                 for j, q in enumerate(("theta1", "theta2", "theta3", "y_m")))
    agree["numpy_vs_compiled"] = max(float(np.max(np.abs(np.asarray(ref.x) - npl["x"]))),
                                     float(np.max(np.abs(np.asarray(ref.u) - npl["u"]))),
                                     diff_z)
    agree["python_control_vs_sampled_rad"] = float(np.max(np.abs(
        np.asarray(resp.outputs).T - np.asarray(ref.x)[:, [0, 2, 4]])))
    agree["python_control_vs_sampled_theta1"] = float(np.max(np.abs(
        np.asarray(resp.states)[6::5].T - z_engine[:, [cols[f"{a}.theta1"]
                                                       for a in ("pitch", "roll", "yaw")]])))
    rec["agreement"] = agree
    rec["agreement_ok"] = all(agree[k] <= TOLERANCES[k] for k in TOLERANCES if k in agree)

    # the paper's simulations per engine (loops built by the first pass)
    paper = {}
    for eng in engines:
        first = _paper_simulations(eng)
        again = _paper_simulations(eng)
        paper[eng] = {"first_s": sum(v["seconds"] for v in first.values()),
                      "warm_s": sum(v["seconds"] for v in again.values()),
                      "scenarios": {k: round(v["seconds"], 4) for k, v in again.items()}}
        say(f"paper simulations ({eng}): {paper[eng]['warm_s']:.2f} s")
    rec["paper_simulations"] = paper

    # batched throughput: 60 s runs, per-run inertias within +-20 %, 100 Hz records
    rng = np.random.default_rng(0)
    batch = {}
    for eng, n in (("compiled", batch_runs), ("sx", max(2, batch_runs // 10))):
        if eng not in engines:
            continue
        P = np.tile(np.asarray(kwargs["p"], dtype=float), (n, 1))
        P[:, :3] *= rng.uniform(0.8, 1.2, (n, 3))
        bk = {k: v for k, v in kwargs.items() if k != "p"}
        t0 = time.perf_counter()
        br = simulate_batch(loop, p=P, engine=eng, record_every=20, **bk)
        sec = time.perf_counter() - t0
        batch[eng] = {"runs": n, "threads": br.threads, "seconds": sec,
                      "runs_per_s": n / sec, "completed": int(br.completed.sum()),
                      "record_every": 20}
        say(f"batch ({eng}): {n / sec:.1f} runs/s")
    rec["batch"] = batch
    from sim.studies.startup import cold_starts

    from sim.studies.speed import measure_studies

    if build["available"]:
        rec["studies"] = measure_studies(repeats=max(3, repeats), mc_runs=mc_runs,
                                         workers=workers, progress=say)
    rec["startup"] = cold_starts(repeats=max(3, repeats))
    say("cold start: " + ", ".join(f"{k} {v['ratio_vs_numpy']:.2f}x"
                                   for k, v in rec["startup"]["commands"].items()))
    rec["machine"]["load_average_end"] = _load()
    return rec


def render_startup(st: dict) -> list[str]:
    """Lines of the cold-start table (:func:`sim.studies.startup.cold_starts`)."""
    lines = [f"cold start (fresh interpreter, median of {st['repeats']}; ratio to a NumPy "
             "import in the same run):"]
    for label, v in st["commands"].items():
        target = st["targets"].get(label)
        tail = f" (target <= {target:g}x)" if target else ""
        lines.append(f"  {label:<42} {_fmt_s(v['median_s']):>9} {v['ratio_vs_numpy']:>6.2f}x"
                     f"{tail}")
    return lines


def _load() -> list[float] | None:
    """1, 5, 15 min load averages (other jobs on the machine slow every engine)."""
    try:
        return [round(v, 2) for v in os.getloadavg()]
    except OSError:  # pragma: no cover - not on every platform
        return None


def render_text(rec: dict) -> str:
    """The readable table of a :func:`run_benchmark` record."""
    m, s = rec["machine"], rec["single_run"]
    lines = [f"hover-adaptive engine benchmark: {rec['loop']['scenario']} "
             f"({rec['loop']['plant']} plant), {rec['loop']['steps']:,} plant steps "
             f"(60 s at {1 / rec['loop']['plant_dt_s']:g} Hz), median of {rec['repeats']}",
             f"machine: {m['cpus']} cores, {m['cpu']}; Python {m['python']}, CasADi "
             f"{m['casadi']}, python-control {m['control']}, NumPy {m['numpy']}; compiler: "
             f"{m['compiler']}; load average {m.get('load_average_start')} at the start, "
             f"{m.get('load_average_end')} at the end", "",
             f"{'engine':<16} {'median':>10} {'best':>10} {'speed-up vs python-control':>28}"]
    for eng, label in (("compiled", "compiled (C)"), ("sx", "SX (CasADi VM)"),
                       ("numpy", "NumPy loop"), ("python_control", "python-control")):
        if eng not in s:
            continue
        med = s[eng]["median_s"]
        ratio = rec.get(f"{eng}_ratio_vs_python_control", 1.0)
        lines.append(f"{label:<16} {_fmt_s(med):>10} {_fmt_s(min(s[eng]['times_s'])):>10} "
                     f"{ratio:>27.1f}x")
    a = rec["agreement"]
    lines += ["", "agreement (max abs difference; tolerance):"]
    for key, text in (("compiled_vs_sx", "compiled vs SX"),
                      ("numpy_vs_compiled", "NumPy loop vs compiled"),
                      ("python_control_vs_sampled_rad",
                       "python-control (continuous) vs 2 kHz sampled, angles (rad)")):
        if key in a:
            lines.append(f"  {text}: {a[key]:.3g} ({TOLERANCES[key]:g})")
    if "python_control_vs_sampled_theta1" in a:
        lines.append(f"  python-control vs sampled, theta1: "
                     f"{a['python_control_vs_sampled_theta1']:.3g} (reported)")
    lines.append(f"  {'all within tolerance' if rec['agreement_ok'] else 'DISAGREEMENT'}")
    b = rec["build"]
    lines += [""]
    if b["available"]:
        lines.append(f"build of the compiled chunk: {'cache hit' if b['cache_hit'] else 'built'}"
                     f" in {_fmt_s(b['seconds'])} ({b['cache_dir']}); cold compile "
                     f"{_fmt_s(b['cold_compile_seconds'])} (whole build "
                     f"{_fmt_s(b['cold_build_seconds'])})")
    else:
        lines.append("build of the compiled chunk: no C compiler")
    lines.append("paper simulations (every scenario, simulate only; loops built):")
    for eng, v in rec["paper_simulations"].items():
        lines.append(f"  {eng:<9} {_fmt_s(v['warm_s'])} (first pass {_fmt_s(v['first_s'])})")
    lines.append("batched 60 s runs (per-run inertias, 100 Hz records):")
    for eng, v in rec["batch"].items():
        lines.append(f"  {eng:<9} {v['runs_per_s']:.1f} runs/s ({v['runs']} runs, "
                     f"{v['threads']} threads, {_fmt_s(v['seconds'])})")
    t = rec["targets"]
    lines += ["", "targets: compiled <= {:g} ms and >= {:g}x python-control; SX >= {:g}x; "
              "paper < {:g} s compiled; >= {:g} batched runs/s".format(
                  t["compiled_s"] * 1e3, t["compiled_ratio_vs_python_control"],
                  t["sx_ratio_vs_python_control"], t["paper_compiled_s"],
                  t["batch_runs_per_s"])]
    if "studies" in rec:
        from sim.studies.speed import render_studies

        lines += [""] + render_studies(rec["studies"])
    if "startup" in rec:
        lines += [""] + render_startup(rec["startup"])
    return "\n".join(lines) + "\n"


def _fmt_s(sec: float) -> str:
    return f"{sec * 1e3:.1f} ms" if sec < 1 else f"{sec:.2f} s"


def main(argv=None) -> int:
    """``python -m sim.studies.bench [--json] [--repeats N] [--batch-runs N]``; exit 1 on
    disagreement."""
    ap = argparse.ArgumentParser(prog="python -m sim.studies.bench",
                                 description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true", help="print the record as JSON")
    ap.add_argument("--repeats", type=int, default=3, metavar="N",
                    help="timed runs per engine, median reported (default 3)")
    ap.add_argument("--batch-runs", type=int, default=40, metavar="N",
                    help="runs of the compiled batch (default 40; SX: a tenth)")
    ap.add_argument("--startup-only", action="store_true",
                    help="measure only the cold start of the commands (sim.studies.startup)")
    ap.add_argument("--only", choices=("studies", "startup"), default=None,
                    help="measure only the studies at engine speed (sim.studies.speed) or the "
                         "cold start")
    ap.add_argument("--mc-runs", type=int, default=64, metavar="N",
                    help="Monte Carlo runs of the studies figures (default 64: 8 tasks of 8, "
                         "an even share per worker)")
    ap.add_argument("--workers", type=int, default=2, metavar="N",
                    help="Monte Carlo worker processes of the studies figures (default 2)")
    args = ap.parse_args(argv)
    if args.repeats < 1 or args.batch_runs < 2 or args.mc_runs < 1 or args.workers < 1:
        ap.error("--repeats, --mc-runs and --workers must be >= 1 and --batch-runs >= 2")
    if args.only == "studies":
        from sim.engine.compiled import find_compiler
        from sim.studies.speed import measure_studies, render_studies

        if find_compiler() is None:
            print("sim.studies.bench: --only studies needs a C compiler ($CC, cc, gcc, clang)",
                  file=sys.stderr)
            return 2
        rec = measure_studies(repeats=max(3, args.repeats), mc_runs=args.mc_runs,
                              workers=args.workers,
                              progress=None if args.json else
                              (lambda msg: print(msg, file=sys.stderr, flush=True)))
        if args.json:
            print(json.dumps({"studies": rec}, indent=2, allow_nan=False))
        else:
            sys.stdout.write("\n".join(render_studies(rec)) + "\n")
        return 0 if rec["plain_c_equals_engine"] else 1
    if args.startup_only or args.only == "startup":
        from sim.studies.startup import cold_starts

        st = cold_starts(repeats=args.repeats)
        if args.json:
            print(json.dumps({"startup": st}, indent=2, allow_nan=False))
        else:
            sys.stdout.write("\n".join(render_startup(st)) + "\n")
        return 0
    rec = run_benchmark(repeats=args.repeats, batch_runs=args.batch_runs,
                        mc_runs=args.mc_runs, workers=args.workers,
                        progress=None if args.json else
                        (lambda msg: print(msg, file=sys.stderr, flush=True)))
    if args.json:
        print(json.dumps(rec, indent=2, allow_nan=False))
    else:
        sys.stdout.write(render_text(rec))
    if not rec["agreement_ok"]:
        print("sim.studies.bench: trajectories disagree beyond the stated tolerances", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
