"""C export of the controllers (sim/export/ccode.py, `hover-design generate --c DIR`).

Every variant's `hover_<v>.c` is compiled with the system C compiler (`-std=c99 -Wall -Wextra
-Werror`, no fused multiply-add) into a shared library together with a tiny harness that reads
the header's default arrays, loaded with ctypes and checked against independent oracles:

* the engine's closed loop (SX virtual machine, sim.engine.simulate) of the variant's scenario
  over 10 s with measurement noise: the C step, fed the measurement and reference sequence the
  simulated controller saw (rebuilt by the loop's own sensor function), must give the recorded
  torque command and log of every control period (all 20 000 periods at 2 kHz, the 20 of the
  STR at h = 0.5 s);
* the Python/CasADi step (mapaccum) on the same sequence for every controller state;
* sim.controllers.initial_state for hover_<v>_init, sim.plants.rig.rig_actuator for hover_<v>_allocate;
* retuning: one entry of p changed through its header macro changes the C output exactly as
  the CasADi step with the same p does.
"""

from __future__ import annotations

import ctypes
import math
import re
import subprocess

import casadi as ca
import numpy as np
import pytest

from sim.commands.hover_design import main
from design.parameters import load_parameters
from design.registry import CONTROLLER_NAMES
from sim.engine.compiled import find_compiler

CC = find_compiler()
pytestmark = pytest.mark.skipif(
    CC is None, reason="no C compiler ($CC, cc, gcc or clang on PATH): the exported C code "
                       "cannot be compiled here")

#: Scenario of each variant (the first of the parameter file whose controller it is).
PARAMS = load_parameters(overrides=["simulation.noise_std_deg=0.01"])
SCENARIO = {v: next(n for n, s in PARAMS.scenarios if s.controller == v) for v in CONTROLLER_NAMES}
DURATION = 10.0
TOL = 1e-12

#: The entry of p retuned per variant (a gain): its name in the simulator and its header macro.
RETUNE = {"proportional": ("pitch.K[0]", "PITCH_K_0"), "istr": ("pitch.forgetting", "PITCH_FORGETTING"),
          "mrac_fsf": ("pitch.Gamma[0]", "PITCH_GAMMA_0"), "mrac_of": ("pitch.gamma2", "PITCH_GAMMA2"),
          "mrac_dr": ("pitch.gamma_d[0]", "PITCH_GAMMA_D_0"),
          "mrac_cl": ("pitch.kc", "PITCH_KC"), "lqr": ("roll.K[1]", "ROLL_K_1")}

_HARNESS = """#include "hover_{v}.h"
void harness_{v}_p_default(double *out) {{
  int i;
  for (i = 0; i < HOVER_{V}_NP; ++i) out[i] = hover_{v}_p_default[i];
}}
void harness_{v}_rig_default(double *out) {{
  int i;
  for (i = 0; i < HOVER_{V}_NRIG; ++i) out[i] = hover_{v}_rig_default[i];
}}
"""


class Lib:
    """One variant's compiled library and its header macros."""

    def __init__(self, variant, so, header):
        self.v = variant
        self.lib = ctypes.CDLL(str(so))
        self.macros = {m.group(1): m.group(2) for m in
                       re.finditer(r"^#define (HOVER_\w+) (\S+)", header, re.M)}
        self.up = f"HOVER_{variant.upper()}"
        self.sizes = {k: int(self.macros[f"{self.up}_{k}"])
                      for k in ("NZ", "NMEAS", "NREF", "NU", "NP", "NLOG", "NRIG")}

    def fn(self, name):
        return getattr(self.lib, f"hover_{self.v}_{name}")

    def index(self, group, key):
        return int(self.macros[f"{self.up}_{group}_{key}"])

    def defaults(self, what, n):
        out = np.zeros(n)
        getattr(self.lib, f"harness_{self.v}_{what}_default")(_ptr(out))
        return out


def _ptr(a):
    return a.ctypes.data_as(ctypes.POINTER(ctypes.c_double))


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    """`hover-design generate --c DIR`, then every variant compiled into a shared library."""
    out = tmp_path_factory.mktemp("ccode")
    assert main(["generate", "--c", str(out)]) == 0
    procs, libs = {}, {}
    for v in CONTROLLER_NAMES:
        (out / f"harness_{v}.c").write_text(_HARNESS.format(v=v, V=v.upper()))
        so = out / f"libhover_{v}.so"
        cmd = [*CC, "-std=c99", "-Wall", "-Wextra", "-Werror", "-O1", "-ffp-contract=off",
               "-fPIC", "-shared", "-o", str(so), str(out / f"hover_{v}.c"),
               str(out / f"harness_{v}.c"), "-lm"]
        procs[v] = (subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                                     text=True), so)
    for v, (proc, so) in procs.items():
        text, _ = proc.communicate()
        assert proc.returncode == 0, f"hover_{v}.c does not compile cleanly:\n{text}"
        libs[v] = Lib(v, so, (out / f"hover_{v}.h").read_text())
    return out, libs


# --------------------------------------------------------------------------------------------
# oracles: the engine's closed loop and the CasADi step
# --------------------------------------------------------------------------------------------

_RUNS: dict = {}


def closed_loop(variant):
    """The variant's scenario simulated 10 s by the SX engine, and what its controller saw."""
    if variant in _RUNS:
        return _RUNS[variant]
    from sim.engine import signals
    from sim.controllers import initial_state
    from sim.engine import simulate
    from sim.studies.scenarios import _cached_loop, scenario_inputs, scenario_setup

    name = SCENARIO[variant]
    run = scenario_setup(name, PARAMS, duration=DURATION)
    loop = _cached_loop(run)
    n = signals.step_count(run.duration, loop.plant_dt)
    t = np.arange(n + 1) * loop.plant_dt
    inp = scenario_inputs(name, run.params, t, n_noise=loop.n_noise)
    assert inp["noise"] is not None
    body = [math.radians(v) for v in run.params.simulation.initial_state_deg]
    x0 = run.setup.x0(body)
    xs0 = run.setup.xs0(x0)
    z0 = initial_state(run.design, body)
    p = np.asarray(run.p, float)
    traj = simulate(loop, x0=x0, duration=run.duration, reference=inp["reference"],
                    disturbance=inp["disturbance"], noise=inp["noise"], limits=inp["limits"],
                    z0=z0, xs0=xs0, p=p, engine="sx")
    M, ctrl = loop.steps_per_period, loop.controller
    K = n // M
    rows = np.arange(K) * M
    # the sensor of the loop, sampled at every period start, picks the controller's inputs
    sensor = loop.sensor
    pp = p[:loop.plant.np]
    xs = ca.MX.sym("xs", sensor.ns)
    xv, vv = ca.MX.sym("x", loop.plant.nx), ca.MX.sym("v", sensor.n_noise)
    ps = ca.MX.sym("p", len(pp))
    y, xs_next = sensor.measure(xv, vv, xs, ps)
    pick = [sensor.measurement_names.index(m) for m in ctrl.measurement_names]
    G = ca.Function("sense", [xs, xv, vv, ps], [xs_next, y[pick]])
    _, meas = G.mapaccum("sense_k", K)(np.zeros(sensor.ns) if xs0 is None else xs0, traj.x[rows].T, inp["noise"][rows].T,
                                       np.tile(pp[:, None], (1, K)))
    out = {"loop": loop, "run": run, "z0": z0, "p": p[loop.plant.np:],
           "meas": np.asarray(meas).T.reshape(K, ctrl.nm),
           "ref": np.asarray(traj.reference)[rows], "u": np.asarray(traj.u_cmd)[rows],
           "log": np.asarray(traj.log)[rows], "K": K}
    _RUNS[variant] = out
    return out


def casadi_replay(step, z0, meas, ref, p, *, chunk=2000):
    """The CasADi step over the sequence: Z (K+1, nz), U (K, nu), LOG (K, nl)."""
    K = meas.shape[0]
    zs, us, logs = [np.asarray(z0, float)], [], []
    z = np.asarray(z0, float)
    for k0 in range(0, K, chunk):
        n = min(chunk, K - k0)
        f = step.mapaccum(f"replay_{n}", n)
        Z, U, L = f(z, meas[k0:k0 + n].T, ref[k0:k0 + n].T, np.tile(p[:, None], (1, n)))
        Z = np.asarray(Z).reshape(step.numel_out(0), n)
        zs += list(Z.T)
        us.append(np.asarray(U).reshape(step.numel_out(1), n).T)
        logs.append(np.asarray(L).reshape(step.numel_out(2), n).T)
        if Z.size:
            z = Z[:, -1]
    return np.array(zs).reshape(K + 1, -1), np.vstack(us), np.vstack(logs)


def c_replay(lib, z0, meas, ref, p):
    """The C step over the sequence: Z (K+1, nz), U (K, nu), LOG (K, nl)."""
    s = lib.sizes
    K = meas.shape[0]
    Z = np.zeros((K + 1, s["NZ"]))
    Z[0] = z0
    U, L = np.zeros((K, s["NU"])), np.zeros((K, s["NLOG"]))
    meas, ref, p = (np.ascontiguousarray(a, dtype=float) for a in (meas, ref, p))
    step = lib.fn("step")
    step.argtypes = [ctypes.c_void_p] * 7
    step.restype = ctypes.c_int
    d = 8                                          # bytes per double, rows are C-contiguous
    az, am, ar, au, al = (a.ctypes.data for a in (Z, meas, ref, U, L))
    ap = p.ctypes.data
    nz, nm, nr, nu, nl = (s[k] * d for k in ("NZ", "NMEAS", "NREF", "NU", "NLOG"))
    for k in range(K):
        assert step(az + k * nz, am + k * nm, ar + k * nr, ap, az + (k + 1) * nz,
                    au + k * nu, al + k * nl) == 0
    return Z, U, L


def _close(got, want, what):
    got, want = np.asarray(got, float), np.asarray(want, float)
    assert got.shape == want.shape, f"{what}: shape {got.shape} != {want.shape}"
    err = np.abs(got - want) / np.maximum(1.0, np.abs(want))
    assert float(err.max(initial=0.0)) <= TOL, \
        f"{what}: largest relative/absolute difference {err.max():.3g} > {TOL}"


# --------------------------------------------------------------------------------------------
# tests
# --------------------------------------------------------------------------------------------

def test_cli_writes_the_sources_headers_and_usage_per_variant(built):
    out, libs = built
    for v in CONTROLLER_NAMES:
        for name in (f"hover_{v}.c", f"hover_{v}.h", f"README_{v}.txt"):
            assert (out / name).is_file(), name
        text = (out / f"README_{v}.txt").read_text()
        assert f"hover_{v}_step" in text and "V_bias" in text and "[0, 24] V" in text


@pytest.mark.parametrize("variant", CONTROLLER_NAMES)
def test_sizes_names_and_defaults_are_the_controllers(built, variant):
    from design.designs import design_for
    from sim.controllers import build_controller
    from sim.controllers._base import control_period

    lib = built[1][variant]
    design = design_for(variant, PARAMS)
    ctrl = build_controller(design)
    assert lib.sizes == {"NZ": ctrl.nz, "NMEAS": ctrl.nm, "NREF": 3, "NU": 3, "NP": ctrl.np,
                         "NLOG": ctrl.nl, "NRIG": 9}
    assert float(lib.macros[f"{lib.up}_DT"]) == control_period(design)
    # the numbers in the header read back exactly as the design's
    np.testing.assert_array_equal(lib.defaults("p", ctrl.np), design.vector())
    rig = PARAMS.rig
    np.testing.assert_array_equal(lib.defaults("rig", 9), [rig.v_bias, rig.kf_n_per_v,
                                                          rig.kt_nm_per_v, rig.arm_m,
                                                          rig.v_min, rig.v_max, 1.0, 1.0, 1.0])
    # named indices: one per entry, in the simulator's order
    for group, names in (("P", ctrl.parameter_names), ("MEAS", ctrl.measurement_names),
                         ("LOG", ctrl.log_names), ("Z", ctrl.state_names)):
        idx = sorted(int(val) for key, val in lib.macros.items()
                     if key.startswith(f"{lib.up}_{group}_"))
        assert idx == list(range(len(names))), group
    name, macro = RETUNE[variant]
    assert lib.index("P", macro) == ctrl.parameter_names.index(name)


#: Controllers whose replay (10 s stepped one period at a time from Python) takes over ~5 s.
_SLOW_REPLAY = {"mrac_cl"}


@pytest.mark.parametrize("variant", [pytest.param(v, marks=pytest.mark.slow) if v in _SLOW_REPLAY
                                     else v for v in CONTROLLER_NAMES])
def test_c_step_reproduces_the_closed_loop_run(built, variant):
    lib = built[1][variant]
    r = closed_loop(variant)
    Zc, Uc, Lc = c_replay(lib, r["z0"], r["meas"], r["ref"], r["p"])
    # the engine's closed loop: every torque command and log entry the controller produced
    _close(Uc, r["u"], f"{variant}: u against the engine's run")
    _close(Lc, r["log"], f"{variant}: log against the engine's run")
    # the CasADi step on the same inputs: every controller state
    Zp, Up, _ = casadi_replay(r["loop"].controller.step, r["z0"], r["meas"], r["ref"], r["p"])
    _close(Zc, Zp, f"{variant}: z against the CasADi step")
    _close(Up, r["u"], f"{variant}: CasADi step against the engine")  # the replay is faithful
    assert r["K"] == round(DURATION / r["loop"].controller.dt)
    assert np.ptp(r["u"], axis=0).min() > 0        # every axis was driven


@pytest.mark.parametrize("variant", CONTROLLER_NAMES)
def test_retuning_p_changes_the_c_output_as_the_casadi_step(built, variant):
    lib = built[1][variant]
    r = closed_loop(variant)
    name, macro = RETUNE[variant]
    p = np.array(r["p"])
    p[lib.index("P", macro)] *= 1.5
    K = min(r["K"], 4000)
    args = (r["z0"], r["meas"][:K], r["ref"][:K])
    Zc, Uc, Lc = c_replay(lib, *args, p)
    Zp, Up, Lp = casadi_replay(r["loop"].controller.step, *args, p)
    _close(Uc, Up, f"{variant}: u with {name} x 1.5")
    _close(Zc, Zp, f"{variant}: z with {name} x 1.5")
    _close(Lc, Lp, f"{variant}: log with {name} x 1.5")
    assert np.max(np.abs(Uc - r["u"][:K])) > 1e-9, f"{name} x 1.5 changed nothing"


@pytest.mark.parametrize("variant", CONTROLLER_NAMES)
def test_init_is_the_simulators_initial_state(built, variant):
    from design.designs import design_for
    from sim.controllers import initial_state

    lib = built[1][variant]
    design = design_for(variant, PARAMS)
    if lib.sizes["NZ"] == 0:
        assert not hasattr(lib.lib, f"hover_{variant}_init")
        return
    x0 = np.array([0.1, -0.2, 0.05, 0.3, -0.02, 0.01])
    p = np.array(design.vector())
    z = np.full(lib.sizes["NZ"], np.nan)
    assert lib.fn("init")(_ptr(x0), _ptr(p), _ptr(z)) == 0
    np.testing.assert_array_equal(z, initial_state(design, x0))


def test_allocate_is_the_simulators_rig_actuator(built):
    from sim.plants.rig import rig_actuator, rig_parameter_values

    rig = PARAMS.rig
    pp = rig_parameter_values(rig, PARAMS.plant.inertia)
    act = rig_actuator(delay=0)
    rng = np.random.default_rng(3)
    clipped = 0
    taus = np.vstack([rng.normal(0.0, 0.05, (20, 3)), rng.normal(0.0, 2.0, (20, 3))])
    for v, lib in built[1].items():
        rigv = lib.defaults("rig", 9)
        for tau in taus:
            volts = np.zeros(4)
            assert lib.fn("allocate")(_ptr(np.array(tau)), _ptr(rigv), _ptr(volts)) == 0
            want = np.asarray(act.step(tau, np.zeros(0), pp)[0]).ravel()
            _close(volts, want, f"{v}: allocate({tau})")
            clipped += int(np.sum((want == rig.v_min) | (want == rig.v_max)))
    assert clipped > 0, "no torque reached the amplifier limits"


def test_export_is_deterministic_and_what_the_cli_wrote(built):
    from sim.export.ccode import c_export

    out, _ = built
    a, b = c_export("mrac_of", load_parameters()), c_export("mrac_of", load_parameters())
    assert a.files == b.files
    for fname, text in a.files.items():
        assert (out / fname).read_text() == text
    assert not re.search(r"\b20\d\d-\d\d-\d\d\b|\d\d:\d\d:\d\d", a.source + a.header)


def test_c_flag_conflicts_exit_2(capsys, tmp_path):
    assert main(["generate", "--c", str(tmp_path / "x"), "--check"]) == 2
    assert main(["generate", "--c", str(tmp_path / "y"), "--out", str(tmp_path)]) == 2
    assert "--out" in capsys.readouterr().err
    assert main(["generate", "--set", "plant.inertia=[1, 1, 1]"]) == 2
    assert "--c" in capsys.readouterr().err
    blocker = tmp_path / "file"
    blocker.write_text("")
    assert main(["generate", "--c", str(blocker / "sub")]) == 2
    assert not (tmp_path / "x").exists()
