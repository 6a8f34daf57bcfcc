"""Tests of sim.engine.batch.simulate_batch: many runs of one loop through a thread map.

Oracles: one :func:`sim.engine.simulate` call per run (same loop, same engine) to 1e-12 on
every array; the divergence a single run raises; the closed-form divergence time of a
double integrator under positive feedback.  Short runs (2-3 s); one temporary cache folder
per module (the compiled chunk is built once).
"""

from __future__ import annotations

import math
import os

import casadi as ca
import numpy as np
import pytest

from sim.engine.batch import BatchResult, RunStatus, simulate_batch
from sim.engine.compiled import find_compiler
from sim.controllers import initial_state
from sim.engine import Controller, DivergenceError, Plant, build_closed_loop, simulate
from sim.studies.scenarios import _cached_loop, scenario_inputs, scenario_setup

ENGINES = ["sx", pytest.param("compiled", marks=pytest.mark.skipif(
    find_compiler() is None, reason="no C compiler"))]
I_TEST = 0.05


@pytest.fixture(scope="module", autouse=True)
def _cache(tmp_path_factory):
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("HOVER_CACHE_DIR", str(tmp_path_factory.mktemp("hover-cache")))
        yield


@pytest.fixture(scope="module")
def fsf():
    """The paper's full-state MRAC loop (nonlinear plant) with its 3 s inputs."""
    run = scenario_setup("mrac_fsf", duration=3.0)
    loop = _cached_loop(run)
    n = round(3.0 / loop.plant_dt)
    t = np.arange(n + 1) * loop.plant_dt
    inp = scenario_inputs("mrac_fsf", run.params, t, n_noise=loop.n_noise)
    x0 = run.setup.x0([0.0] * 6)
    return dict(loop=loop, run=run, n=n, inputs=inp, x0=x0,
                z0=initial_state(run.design, [0.0] * 6))


def _single(loop, i, *, x0, z0, p, noise, reference, disturbance, limits, engine, every=1,
            duration=3.0):
    return simulate(loop, x0=x0[i] if np.ndim(x0) == 2 else x0, z0=z0, p=p[i],
                    noise=None if noise is None else noise[i], reference=reference,
                    disturbance=disturbance, limits=limits, duration=duration, engine=engine,
                    record_every=every)


@pytest.mark.parametrize("engine", ENGINES)
def test_batch_equals_individual_runs_and_reports_the_diverging_one(fsf, engine):
    loop, run, n, inp = fsf["loop"], fsf["run"], fsf["n"], fsf["inputs"]
    runs = 5
    rng = np.random.default_rng(3)
    P = np.tile(run.p, (runs, 1))
    P[:, :3] *= rng.uniform(0.8, 1.25, (runs, 3))        # plant inertias per run
    P[2, 0] = -0.05                                       # a negative pitch inertia diverges
    x0 = np.tile(fsf["x0"], (runs, 1))
    x0[:, 0] = rng.uniform(-0.02, 0.02, runs)
    noise = rng.normal(0.0, 1e-4, (runs, n + 1, loop.n_noise))
    common = dict(z0=fsf["z0"], reference=inp["reference"], disturbance=inp["disturbance"],
                  limits=inp["limits"])
    for every in (1, 9):
        br = simulate_batch(loop, duration=3.0, x0=x0, p=P, noise=noise, engine=engine,
                            record_every=every, **common)
        assert isinstance(br, BatchResult) and br.engine == engine and br.n_runs == runs
        assert br.threads == min(runs, os.cpu_count() or 1)
        assert list(br.completed) == [True, True, False, True, True]
        for i in range(runs):
            kw = dict(x0=x0, p=P, noise=noise, engine=engine, every=every, **common)
            if i == 2:
                with pytest.raises(DivergenceError) as info:
                    _single(loop, i, **kw)
                err, st = info.value, br.status[i]
                assert isinstance(st, RunStatus) and not st.completed
                assert (st.time, st.signal, st.axis, st.value, st.limit, st.group) == \
                    (err.time, err.signal, err.axis, err.value, err.limit, err.group)
                assert st.message == str(err) and str(st.error()) == str(err)
                assert st.axis == "pitch" and 0 < st.time < 3.0
                later = br.t > st.time
                assert later.any() and np.all(np.isnan(br.x[i][later]))
                assert np.all(np.isnan(br.final_state[i]))
                with pytest.raises(DivergenceError):
                    br.trajectory(i)
                continue
            tr = _single(loop, i, **kw)
            assert br.status[i] == RunStatus(True)
            np.testing.assert_array_equal(br.t, tr.t)
            for key in ("x", "u", "log", "u_cmd", "reference", "disturbance"):
                got, want = getattr(br, key)[i], getattr(tr, key)
                assert got.shape == want.shape, key
                assert np.max(np.abs(got - want)) <= 1e-12, (key, i)
            one = br.trajectory(i)
            np.testing.assert_array_equal(one.x, br.x[i])
            assert np.all(np.isfinite(br.final_state[i]))
        np.testing.assert_array_equal(br.parameters, P)
    assert set(br.diverged) == {2}


@pytest.mark.parametrize("engine", ENGINES)
def test_serial_equals_threaded_and_shared_inputs_broadcast(fsf, engine):
    loop, inp = fsf["loop"], fsf["inputs"]
    # p as a sequence of {name: value} overrides: the pitch adaptation gain Gamma per run
    P = [{f"pitch.Gamma[{j}]": g for j in range(3)} for g in (2.0, 5.0, 10.0)]
    kw = dict(duration=2.0, x0=fsf["x0"], z0=fsf["z0"], p=P,
              reference=lambda t: np.full((t.size, 3), math.radians(5.0)),
              limits=inp["limits"], engine=engine, record_every=4)
    threaded = simulate_batch(loop, threads=2, **kw)
    serial = simulate_batch(loop, threads=1, **kw)
    assert serial.threads == 1 and threaded.threads == 2
    np.testing.assert_array_equal(threaded.x, serial.x)
    np.testing.assert_array_equal(threaded.log, serial.log)
    assert threaded.reference.shape == (3, threaded.t.size, 3)
    np.testing.assert_array_equal(threaded.reference, math.radians(5.0))
    assert all(s.completed for s in threaded.status)
    # a larger pitch gain adapts theta1 faster: the runs differ, in the gain's direction
    j = loop.controller.log_names.index("pitch.theta1")
    moved = np.abs(threaded.log[:, -1, j] - threaded.log[:, 0, j])
    assert moved[0] < moved[1] < moved[2]


def _plant():
    x, u, d = ca.SX.sym("x", 2), ca.SX.sym("u", 1), ca.SX.sym("d", 1)
    rhs = ca.Function("f", [x, u, d], [ca.vertcat(x[1], (u + d) / I_TEST)])
    return Plant("double_integrator", rhs, ("phi", "phi_dot"), ("tau_x",), ("tau_wx",))


def _feedback():
    z, m, r, g = ca.SX.sym("z", 0), ca.SX.sym("m", 2), ca.SX.sym("r", 1), ca.SX.sym("k", 1)
    u = g[0] * m[0]
    return Controller("gain", ca.Function("gain", [z, m, r, g], [z, u, ca.vertcat(u)]),
                      np.zeros(0), 1e-3, (), ("pitch.u",), parameter_names=("k",), p0=[0.0])


@pytest.mark.parametrize("engine", ENGINES)
def test_divergence_time_per_run_matches_the_exact_sampled_loop(engine):
    """u = k phi held over each 1 ms step of phi'' = u / I: RK4 is exact on this polynomial
    motion, so x[i+1] = A x[i] with A = [[1 + k h^2 / 2I, h], [k h / I, 1]] exactly; a run
    diverges at the first sample with |x| > 1 (continuous limit: phi_dot = 1e-3 w sinh(w t),
    w = sqrt(k / I)); k <= 0 never diverges."""
    loop = build_closed_loop(_plant(), _feedback(), plant_dt=1e-3)
    ks = np.array([[0.2], [-0.2], [0.8], [0.05]])
    br = simulate_batch(loop, duration=8.0, x0=[1e-3, 0.0], p=ks, reference=0.0,
                        limits={"x": 1.0}, engine=engine, record_every=10)
    h = 1e-3
    for k, st in zip(ks[:, 0], br.status):
        A = np.array([[1 + k * h * h / (2 * I_TEST), h], [k * h / I_TEST, 1.0]])
        x, i = np.array([1e-3, 0.0]), 0
        while np.all(np.abs(x) <= 1.0) and i < 8000:
            x, i = A @ x, i + 1
        if i == 8000:
            assert st.completed
            continue
        assert not st.completed and st.group == "x"
        assert st.signal == ("phi", "phi_dot")[int(np.argmax(np.abs(x) > 1.0))]
        assert st.time == pytest.approx(i * h, abs=1e-12)
        w = math.sqrt(k / I_TEST)
        assert st.time == pytest.approx(math.asinh(1000.0 / w) / w, abs=0.01)
    assert [s.completed for s in br.status] == [False, True, False, False]


def test_arguments_are_validated(fsf):
    loop = fsf["loop"]
    x0 = np.tile(fsf["x0"], (3, 1))
    with pytest.raises(ValueError, match=r"^n_runs: per-run arguments disagree.*x0 3, p 2"):
        simulate_batch(loop, duration=1.0, x0=x0, p=np.tile(loop.p0, (2, 1)), engine="sx")
    bad = x0.copy()
    bad[1, 2] = np.nan
    with pytest.raises(ValueError, match=r"^x0\[1\]: must be finite"):
        simulate_batch(loop, duration=1.0, x0=bad, engine="sx")
    with pytest.raises(ValueError, match=r"^noise\[0\]: .*must have shape"):
        simulate_batch(loop, duration=1.0, x0=x0, noise=np.zeros((3, 5, loop.n_noise)),
                       reference=0.0, engine="sx")
    with pytest.raises(ValueError, match=r"^p\[1\]: p: unknown parameter 'nope'"):
        simulate_batch(loop, duration=1.0, x0=fsf["x0"], p=[{}, {"nope": 1.0}], engine="sx")
    with pytest.raises(ValueError, match=r"^n_runs: must be >= 1"):
        simulate_batch(loop, duration=1.0, x0=fsf["x0"], n_runs=0, engine="sx")
    with pytest.raises(TypeError, match=r"^loop: expected a ClosedLoop"):
        simulate_batch("loop", duration=1.0, x0=fsf["x0"])
    one = simulate_batch(loop, duration=1.0, x0=fsf["x0"], z0=fsf["z0"], engine="sx",
                         reference=0.0, record_every=2000)
    assert one.n_runs == 1 and one.threads == 1 and list(one.t) == [0.0, 1.0]
