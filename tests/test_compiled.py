"""Tests of sim.engine.compiled (the compiled engine) and the engine keyword of sim.engine.simulate.

Oracles: the SX engine (CasADi's virtual machine on the same period function; itself checked
against a NumPy re-implementation in test_sim_engine.py) to 1e-12 on every trajectory array of
three paper scenarios, the closed-form divergence time of an unstable double integrator, the
cache key's definition (a file named by the SHA-256 of source, compiler and flags), and the
environment rules for the compiler and the cache folder.  Short runs (1-5 s, one 32 s run of
the disturbance scenario); every library is compiled into a temporary cache folder, once per
module where possible.
"""

from __future__ import annotations

import math
import os
import subprocess
import sys
import threading
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

import sim.engine.compiled as compiled
from sim.engine.compiled import CompileError, CompilerNotice, cache_dir, compiled_chunk, find_compiler
from sim.engine import (AUTO_MIN_STEPS, Controller, DivergenceError, Plant, build_closed_loop,
                        simulate)
from sim.studies.scenarios import _cached_loop, run_scenario, scenario_setup

ROOT = Path(__file__).resolve().parents[1]
HAVE_CC = find_compiler() is not None
needs_cc = pytest.mark.skipif(not HAVE_CC, reason="no C compiler")
I_TEST = 0.05


@pytest.fixture(scope="module", autouse=True)
def _cache(tmp_path_factory):
    """Every build of this module goes to a fresh temporary cache folder."""
    folder = tmp_path_factory.mktemp("hover-cache")
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("HOVER_CACHE_DIR", str(folder))
        yield folder


def _plant():
    x, u, d = ca.SX.sym("x", 2), ca.SX.sym("u", 1), ca.SX.sym("d", 1)
    pp = ca.SX.sym("p", 1)
    rhs = ca.Function("f", [x, u, d, pp], [ca.vertcat(x[1], (u + d) / pp[0])])
    return Plant("double_integrator", rhs, ("phi", "phi_dot"), ("tau_x",), ("tau_wx",),
                 parameter_names=("inertia",), p0=[I_TEST])


def _pd(dt, kp, kd, *, name="pd"):
    z, m, r = ca.SX.sym("z", 0), ca.SX.sym("m", 2), ca.SX.sym("r", 1)
    g = ca.SX.sym("g", 2)
    u = g[0] * (r - m[0]) - g[1] * m[1]
    fn = ca.Function(name, [z, m, r, g], [z, u, ca.vertcat(r - m[0])])
    return Controller(name, fn, np.zeros(0), dt, (), ("pitch.e",),
                      parameter_names=("kp", "kd"), p0=[kp, kd])


def _arrays(result):
    out = {k: np.asarray(getattr(result, k)) for k in
           ("t", "x", "y", "y_m", "u_c", "u", "d", "e", "u_cmd", "sample_mask")}
    out.update({f"est.{k}": np.asarray(v) for k, v in result.estimates.items()})
    return out


# --------------------------------------------------------------------------------------------
# compiled == SX on the paper's loops
# --------------------------------------------------------------------------------------------

@needs_cc
@pytest.mark.parametrize("name, duration", [("mrac_fsf", 2.0), ("istr_nonlinear", 5.0),
                                            ("mrac_dr", 32.0)])
def test_compiled_equals_sx_on_paper_scenarios(name, duration):
    """Max abs difference of every trajectory array <= 1e-12 (istr_nonlinear: M = 500 plant
    steps per period, the MX period function; mrac_dr: across its 1 N m step at 30 s)."""
    sx = run_scenario(name, duration=duration, engine="sx")
    cc = run_scenario(name, duration=duration, engine="compiled")
    loop = _cached_loop(scenario_setup(name, duration=duration))
    assert any(isinstance(k, tuple) and k[0] == "compiled" for k in loop._chunks)
    if name == "istr_nonlinear":
        assert loop.steps_per_period == 500
        assert loop.period_function.class_name() == "MXFunction"
    if name == "mrac_dr":
        assert np.max(np.abs(sx.d)) == pytest.approx(1.0)  # the disturbance step is in
    a, b = _arrays(sx), _arrays(cc)
    assert a.keys() == b.keys()
    for key in a:
        assert a[key].shape == b[key].shape, key
        assert np.all(np.isfinite(a[key])), key
        assert np.max(np.abs(a[key].astype(float) - b[key].astype(float)), initial=0.0) \
            <= 1e-12, key


@needs_cc
def test_compiled_equals_sx_with_noise_disturbance_and_chunking():
    loop = build_closed_loop(_plant(), _pd(4e-3, 0.8, 0.25), plant_dt=1e-3)  # M = 4
    rng = np.random.default_rng(7)
    n = 1237
    kwargs = dict(x0=[0.02, -0.1], duration=n * 1e-3, reference=0.1,
                  disturbance=0.05 * rng.standard_normal((n + 1, 1)),
                  noise=1e-3 * rng.standard_normal((n + 1, 2)), p={"inertia": 0.07})
    ref = simulate(loop, engine="sx", **kwargs)
    for k in (1, 7, 1000):
        tr = simulate(loop, engine="compiled", chunk_periods=k, **kwargs)
        for key in ("t", "x", "u", "log", "u_cmd", "reference", "disturbance"):
            assert np.max(np.abs(getattr(tr, key) - getattr(ref, key))) <= 1e-12, (k, key)


@needs_cc
def test_record_every_keeps_the_trajectory_file_rows_and_checks_every_row():
    loop = build_closed_loop(_plant(), _pd(1e-3, 0.8, 0.25), plant_dt=1e-3)
    kwargs = dict(x0=[0.05, 0.0], duration=2.0, reference=0.1)
    full = simulate(loop, engine="sx", **kwargs)
    rows = np.unique(np.r_[0:2001:7, 2000])      # every 7th row and the last
    for engine in ("sx", "compiled"):
        dec = simulate(loop, engine=engine, record_every=7, **kwargs)
        np.testing.assert_array_equal(dec.t, full.t[rows])
        for key in ("x", "u", "log", "reference"):
            assert np.max(np.abs(getattr(dec, key) - getattr(full, key)[rows])) <= 1e-12

    # positive feedback phi'' = (k / I) phi, k / I = 4: phi_dot = 2e-3 sinh(2 t) reaches 1 at
    # t = asinh(500) / 2 = 3.4539 s, between two recorded rows of record_every = 7
    unstable = build_closed_loop(_plant(), _pd(1e-3, -0.2, 0.0, name="unstable"),
                                 plant_dt=1e-3)
    times = {}
    for engine in ("sx", "compiled"):
        for every in (1, 7):
            with pytest.raises(DivergenceError) as info:
                simulate(unstable, x0=[1e-3, 0.0], duration=20.0, reference=0.0,
                         limits={"x": 1.0}, engine=engine, record_every=every)
            times[engine, every] = info.value
    first = times["sx", 1]
    assert first.time == pytest.approx(math.asinh(500.0) / 2, abs=0.01)
    assert round(first.time / 1e-3) % 7 != 0
    for err in times.values():
        assert (err.time, err.signal, err.axis, err.value) == \
            (first.time, first.signal, first.axis, first.value)


def test_record_every_is_validated():
    loop = build_closed_loop(_plant(), _pd(1e-3, 0.8, 0.25), plant_dt=1e-3)
    with pytest.raises(ValueError, match=r"^record_every"):
        simulate(loop, x0=[0, 0], duration=0.1, reference=0.0, record_every=0)
    with pytest.raises(ValueError, match=r"^engine: expected one of 'sx', 'compiled', 'auto'"):
        simulate(loop, x0=[0, 0], duration=0.1, reference=0.0, engine="gpu")


# --------------------------------------------------------------------------------------------
# cache
# --------------------------------------------------------------------------------------------

@needs_cc
def test_cache_hit_for_a_new_loop_of_the_same_structure_and_new_key_for_another(_cache,
                                                                               monkeypatch):
    def make(kd=0.25, plant_dt=1e-3):
        return build_closed_loop(_plant(), _pd(1e-3 if plant_dt == 1e-3 else 2 * plant_dt,
                                               0.8, kd), plant_dt=plant_dt)

    fn1, first = compiled_chunk(make(), 50)
    assert not first.cache_hit and first.compile_seconds > 0
    assert first.path == _cache / "chunks" / f"hover_chunk_{first.key[:16]}.so"
    assert first.path.is_file() and first.path.with_suffix(".c").is_file()
    assert len(first.key) == 64 and first.name == f"hover_chunk_{first.key[:16]}"
    # same process, a new loop object (gains are run-time parameters: another kd, same code)
    fn2, again = compiled_chunk(make(kd=3.0), 50)
    assert again.cache_hit and again.key == first.key and again.compile_seconds == 0
    # a new process would find the file: forget the loaded library, hit the disk
    monkeypatch.setattr(compiled, "_loaded", {})
    _, disk = compiled_chunk(make(), 50)
    assert disk.cache_hit and disk.key == first.key
    # other structures: another plant step (M = 2), another chunk length, other flags
    keys = {first.key}
    for loop, k, flags in ((make(plant_dt=5e-4), 50, compiled.DEFAULT_FLAGS),
                           (make(), 51, compiled.DEFAULT_FLAGS),
                           (make(), 50, compiled.DEFAULT_FLAGS + ("-g",))):
        _, info = compiled_chunk(loop, k, flags=flags)
        assert not info.cache_hit and info.key not in keys
        keys.add(info.key)
    # the loaded function computes: one period of the double integrator from rest, u = kp r
    buf, trig = fn2.buffer()
    # rows of w: reference, disturbance, noise (2); of y: phi, phi_dot, u, log e, u_cmd
    s0, W, p = np.zeros(2), np.zeros((50, 4)), np.array([I_TEST, 0.8, 0.25])
    W[:, 0] = 0.1
    lim = np.full(5, 1e300)
    s_end, Y, st = np.empty(2), np.empty((50, 5)), np.empty(2)
    for i, a in enumerate((s0, W, p, lim)):
        buf.set_arg(i, memoryview(a))
    for i, a in enumerate((s_end, Y, st)):
        buf.set_res(i, memoryview(a))
    trig()
    assert buf.ret() == 0 and list(st) == [-1.0, -1.0]
    assert Y[0, 2] == pytest.approx(0.8 * 0.1)       # u = kp (r - phi) at rest
    assert Y[1, 1] == pytest.approx(0.08 / I_TEST * 1e-3, rel=1e-12)  # phi_dot after 1 ms


@needs_cc
def test_racing_builds_produce_one_valid_library(tmp_path):
    loop = build_closed_loop(_plant(), _pd(1e-3, 0.8, 0.25), plant_dt=1e-3)
    cc = find_compiler()
    src = compiled.chunk_source(loop, 3, name="hover_chunk_race")
    so = tmp_path / "chunks" / "hover_chunk_race.so"
    errors = []

    def build():
        try:
            compiled._compile(cc, compiled.DEFAULT_FLAGS, src, so)
        except Exception as exc:  # pragma: no cover - reported below
            errors.append(exc)

    threads = [threading.Thread(target=build) for _ in range(3)]
    for th in threads:
        th.start()
    for th in threads:
        th.join()
    assert not errors
    assert sorted(p.name for p in so.parent.iterdir()) == ["hover_chunk_race.c",
                                                           "hover_chunk_race.so"]
    fn = ca.external("hover_chunk_race", str(so))
    assert fn.n_in() == 4 and fn.n_out() == 3 and fn.size_out(1) == (5, 3)


def test_cache_dir_environment(monkeypatch, tmp_path):
    monkeypatch.setenv("HOVER_CACHE_DIR", str(tmp_path / "own"))
    assert cache_dir() == tmp_path / "own"
    monkeypatch.delenv("HOVER_CACHE_DIR")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert cache_dir() == tmp_path / "xdg" / "hover-adaptive"
    monkeypatch.setenv("XDG_CACHE_HOME", "relative/ignored")  # XDG: only absolute paths
    monkeypatch.setenv("HOME", str(tmp_path / "home"))
    assert cache_dir() == tmp_path / "home" / ".cache" / "hover-adaptive"


def test_find_compiler_honours_cc(monkeypatch, tmp_path):
    monkeypatch.setenv("CC", str(tmp_path / "no-such-cc"))
    assert find_compiler() is None               # a $CC that names nothing is not replaced
    fake = tmp_path / "mycc"
    fake.write_text("#!/bin/sh\nexit 0\n")
    fake.chmod(0o755)
    monkeypatch.setenv("CC", f"{fake} -m64")
    assert find_compiler() == (str(fake), "-m64")
    monkeypatch.delenv("CC")
    monkeypatch.setattr(compiled.shutil, "which", lambda name: None)
    assert find_compiler() is None


# --------------------------------------------------------------------------------------------
# no compiler, failing compiler
# --------------------------------------------------------------------------------------------

def test_no_compiler_gives_one_notice_and_the_sx_results(monkeypatch):
    monkeypatch.setenv("CC", "/nonexistent/cc")
    monkeypatch.setattr(compiled, "_noticed", set())
    loop = build_closed_loop(_plant(), _pd(1e-3, 0.8, 0.25), plant_dt=1e-3)
    kwargs = dict(x0=[0.05, 0.0], duration=1.0, reference=0.1)
    ref = simulate(loop, engine="sx", **kwargs)
    with pytest.warns(CompilerNotice, match=r"no C compiler \(\$CC = '/nonexistent/cc' not "
                                            r"found\); simulating with the SX engine"):
        tr = simulate(loop, engine="compiled", **kwargs)
    np.testing.assert_array_equal(tr.x, ref.x)
    assert not any(isinstance(k, tuple) for k in loop._chunks)  # nothing was built
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error")             # once per process: no second notice
        simulate(loop, engine="auto", **{**kwargs, "duration": AUTO_MIN_STEPS * 1e-3})


def test_cli_without_compiler_prints_one_line_and_simulates(tmp_path):
    env = {**os.environ, "CC": "/nonexistent/cc", "HOVER_CACHE_DIR": str(tmp_path / "c"),
           "PYTHONPATH": str(ROOT)}
    proc = subprocess.run([sys.executable, "-m", "sim", "run", "mrac_fsf", "--duration", "1",
                           "--engine", "compiled", "--no-figures", "--out",
                           str(tmp_path / "out")], cwd=ROOT, env=env, capture_output=True,
                          text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    notice = [ln for ln in proc.stderr.splitlines()
              if "compiler" in ln and not ln.startswith("hover-sim: wrote")]
    assert len(notice) == 1 and "no C compiler" in notice[0] and "SX engine" in notice[0]
    assert '"mrac_fsf"' in proc.stdout
    assert not (tmp_path / "c").exists()


@needs_cc
def test_failing_compiler_raises_for_compiled_and_falls_back_for_auto(monkeypatch):
    loop = build_closed_loop(_plant(), _pd(1e-3, 0.8, 0.25), plant_dt=1e-3)
    with pytest.raises(CompileError, match=r"^compiler: .* failed on the generated chunk"):
        compiled_chunk(loop, 10, flags=("-fno-such-option-hover",))

    def broken(loop, n_periods, **kw):
        raise CompileError("compiler: cc failed on the generated chunk code: error: boom")

    monkeypatch.setattr(compiled, "compiled_chunk", broken)
    monkeypatch.setattr(compiled, "_noticed", set())
    kwargs = dict(x0=[0.05, 0.0], duration=AUTO_MIN_STEPS * 1e-3, reference=0.1)
    with pytest.raises(CompileError, match="boom"):
        simulate(loop, engine="compiled", **kwargs)
    with pytest.warns(CompilerNotice, match="compiled engine unavailable .*boom"):
        tr = simulate(loop, engine="auto", **kwargs)
    np.testing.assert_array_equal(tr.x, simulate(loop, engine="sx", **kwargs).x)


@needs_cc
def test_auto_compiles_long_runs_only():
    loop = build_closed_loop(_plant(), _pd(1e-3, 0.8, 0.25), plant_dt=1e-3)
    simulate(loop, x0=[0.0, 0.0], duration=1.0, reference=0.1)             # 1000 steps: SX
    assert not any(isinstance(k, tuple) for k in loop._chunks)
    simulate(loop, x0=[0.0, 0.0], duration=AUTO_MIN_STEPS * 1e-3, reference=0.1)
    assert ("compiled", 2000) in loop._chunks
    before = set(loop._chunks)
    simulate(loop, x0=[0.0, 0.0], duration=1.0, reference=0.1)  # built once: reused
    assert set(loop._chunks) == before


@needs_cc
def test_unwritable_cache_is_a_compile_error_and_auto_falls_back(monkeypatch, tmp_path):
    blocker = tmp_path / "a-file"
    blocker.write_text("not a folder")
    monkeypatch.setenv("HOVER_CACHE_DIR", str(blocker / "cache"))
    monkeypatch.setattr(compiled, "_noticed", set())
    loop = build_closed_loop(_plant(), _pd(1e-3, 0.7, 0.2), plant_dt=1e-3)
    with pytest.raises(CompileError, match=r"^cache: cannot write in .*HOVER_CACHE_DIR"):
        compiled_chunk(loop, 20)
    kwargs = dict(x0=[0.05, 0.0], duration=AUTO_MIN_STEPS * 1e-3, reference=0.1)
    with pytest.warns(CompilerNotice, match=r"compiled engine unavailable \(cache: cannot"):
        tr = simulate(loop, engine="auto", **kwargs)
    np.testing.assert_array_equal(tr.x, simulate(loop, engine="sx", **kwargs).x)


def test_explicit_compiled_engine_with_a_failing_compiler_is_one_line_exit_2(tmp_path, capsys,
                                                                              monkeypatch):
    from sim.commands import hover_sim as cli

    import sim.studies.scenarios

    monkeypatch.setenv("CC", "/bin/false")
    monkeypatch.setenv("HOVER_CACHE_DIR", str(tmp_path / "cache"))
    monkeypatch.setattr(sim.studies.scenarios, "_LOOPS", {})   # a fresh loop: nothing compiled yet
    code = cli.main(["run", "mrac_fsf", "--duration", "1", "--no-figures", "--engine",
                     "compiled", "--out", str(tmp_path / "out")])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2
    assert len(err) == 1 and err[0].startswith("hover-sim: --engine compiled: ")
