"""Tests of sim.engine (sampled closed loop, RK4 + ZOH, chunked mapaccum) and sim.engine.signals.

Oracles: a plain NumPy re-implementation of the same sampled loop, the exact zero-order-hold
discretization of a linear closed loop (scipy.linalg.expm), RK4's 4th-order convergence, and
hand-computed divergence times.  The plant and controllers are hand-written test fixtures (a
double integrator x1' = x2, x2' = (u + d - c x2) / I and discrete PD/PID laws), not project code.
"""

from __future__ import annotations

import math
import pickle
import re
import shutil
import subprocess
import sys

import casadi as ca
import numpy as np
import pytest
import scipy.linalg

from sim.engine import (
    ClosedLoop, Controller, DivergenceError, Plant, Trajectory, build_closed_loop, rk4_function,
    rk4_step, signal_axis, simulate,
)
from sim.engine.signals import square_wave, step, step_count, time_grid

I_TEST = 0.05


# --------------------------------------------------------------------------------------------
# fixtures
# --------------------------------------------------------------------------------------------

def make_plant(c=0.0, inertia=I_TEST):
    x = ca.SX.sym("x", 2)
    u = ca.SX.sym("u", 1)
    d = ca.SX.sym("d", 1)
    rhs = ca.Function("f", [x, u, d], [ca.vertcat(x[1], (u + d - c * x[1]) / inertia)])
    return Plant("double_integrator", rhs, ("phi", "phi_dot"), ("tau_x",), ("tau_wx",))


PID = dict(kp=0.8, kd=0.25, ki=0.3, umax=2.0)


def make_pid(dt, **gains):
    """Saturated PID: u = umax tanh((kp e - kd ydot + ki z1) / umax), z = [integral, y_prev]."""
    g = {**PID, **gains}
    z = ca.SX.sym("z", 2)
    m = ca.SX.sym("m", 2)
    r = ca.SX.sym("r", 1)
    e = r - m[0]
    v = g["kp"] * e - g["kd"] * m[1] + g["ki"] * z[0] + 0.1 * (m[0] - z[1])
    u = g["umax"] * ca.tanh(v / g["umax"])
    fn = ca.Function("pid", [z, m, r], [ca.vertcat(z[0] + dt * e, m[0]), u,
                                         ca.vertcat(e, z[0])])
    return Controller("pid", fn, np.array([0.01, 0.0]), dt, ("integral", "y_prev"),
                      ("pitch.e", "pitch.integral"), reference_names=("pitch.u_c",))


def pid_numpy(z, meas, r, dt, **gains):
    g = {**PID, **gains}
    e = r[0] - meas[0]
    v = g["kp"] * e - g["kd"] * meas[1] + g["ki"] * z[0] + 0.1 * (meas[0] - z[1])
    u = g["umax"] * np.tanh(v / g["umax"])
    return np.array([z[0] + dt * e, meas[0]]), np.array([u]), np.array([e, z[0]])


def rhs_numpy(x, u, d, c=0.0, inertia=I_TEST):
    return np.array([x[1], (u[0] + d[0] - c * x[1]) / inertia])


def rk4_numpy(x, u, d, dt, n_sub, c=0.0):
    h = dt / n_sub
    for _ in range(n_sub):
        k1 = rhs_numpy(x, u, d, c)
        k2 = rhs_numpy(x + (h / 2) * k1, u, d, c)
        k3 = rhs_numpy(x + (h / 2) * k2, u, d, c)
        k4 = rhs_numpy(x + h * k3, u, d, c)
        x = x + (h / 6) * (k1 + 2 * k2 + 2 * k3 + k4)
    return x


def loop_numpy(x0, z0, R, D, V, *, M, plant_dt, n_sub, ctrl_dt, c=0.0):
    """Reference implementation of the documented timing, one Python iteration per step."""
    x, z = np.array(x0, float), np.array(z0, float)
    X, U, L = [], [], []
    for i in range(R.shape[0]):
        if i % M == 0:
            z, u, lg = pid_numpy(z, x + V[i], R[i], ctrl_dt)
        X.append(x)
        U.append(u)
        L.append(lg)
        x = rk4_numpy(x, u, D[i], plant_dt, n_sub, c)
    return np.array(X), np.array(U), np.array(L)


# --------------------------------------------------------------------------------------------
# (1) equals a NumPy re-implementation of the same sampled loop
# --------------------------------------------------------------------------------------------

@pytest.mark.parametrize("M, n_sub, n_steps", [(1, 1, 400), (4, 2, 403), (40, 1, 1000)])
def test_matches_numpy_reimplementation(M, n_sub, n_steps):
    plant_dt = 1e-3
    ctrl_dt = M * plant_dt
    loop = build_closed_loop(make_plant(c=0.02), make_pid(ctrl_dt), plant_dt=plant_dt,
                             n_sub=n_sub)
    assert loop.steps_per_period == M
    # M = 40 > the unroll limit: exercises the MX period function with an inner mapaccum
    assert loop.period_function.class_name() == ("MXFunction" if M > 32 else "SXFunction")
    rng = np.random.default_rng(M)
    t = np.arange(n_steps + 1) * plant_dt
    R = square_wave(t, amplitude=0.1, period=0.2)[:, None]
    D = 0.05 * rng.standard_normal((n_steps + 1, 1))
    V = 1e-3 * rng.standard_normal((n_steps + 1, 2))
    x0 = np.array([0.02, -0.1])
    tr = simulate(loop, x0=x0, duration=n_steps * plant_dt, reference=R, disturbance=D,
                  noise=V, chunk_periods=17)
    X, U, L = loop_numpy(x0, loop.controller.z0, R, D, V, M=M, plant_dt=plant_dt,
                         n_sub=n_sub, ctrl_dt=ctrl_dt, c=0.02)
    assert isinstance(tr, Trajectory)
    assert tr.t.shape == (n_steps + 1,) and tr.x.shape == (n_steps + 1, 2)
    np.testing.assert_array_equal(tr.t, t)
    np.testing.assert_array_equal(tr.x[0], x0)
    np.testing.assert_allclose(tr.x, X, rtol=0, atol=1e-12)
    np.testing.assert_allclose(tr.u, U, rtol=0, atol=1e-12)
    np.testing.assert_allclose(tr.log, L, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(tr.reference, R)
    np.testing.assert_array_equal(tr.disturbance, D)
    assert np.ptp(tr.x[:, 0]) > 1e-3 and np.ptp(tr.u) > 1e-3  # the loop actually moved
    # zero-order hold: u and the log change only at period starts
    jumps = np.nonzero(np.any(np.diff(tr.u, axis=0) != 0, axis=1))[0] + 1
    assert np.all(jumps % M == 0)
    assert not tr.x.flags.writeable
    np.testing.assert_array_equal(tr.signal("pitch.integral"), tr.log[:, 1])
    np.testing.assert_array_equal(tr.signal("tau_x"), tr.u[:, 0])
    np.testing.assert_array_equal(tr.signal("pitch.u_c"), R[:, 0])


def test_custom_measure_and_noise_width():
    """meas = (x1 + v, 0): the controller sees only a noisy angle (nv = 1)."""
    x = ca.SX.sym("x", 2)
    v = ca.SX.sym("v", 1)
    measure = ca.Function("meas", [x, v], [ca.vertcat(x[0] + v, 0)])
    base = make_pid(1e-3)
    ctrl = Controller("pid_angle", base.step, base.z0, base.dt, base.state_names,
                      base.log_names, measure=measure)
    loop = build_closed_loop(make_plant(), ctrl, plant_dt=1e-3)
    assert loop.n_noise == 1
    n = 200
    V = np.linspace(0, 1e-2, n + 1)
    tr = simulate(loop, x0=[0, 0], duration=0.2, reference=0.05, noise=V)
    x_np, z = np.zeros(2), base.z0.copy()
    xs = []
    for i in range(n + 1):
        z, u, _ = pid_numpy(z, np.array([x_np[0] + V[i], 0.0]), [0.05], 1e-3)
        xs.append(x_np)
        x_np = rk4_numpy(x_np, u, [0.0], 1e-3, 1)
    np.testing.assert_allclose(tr.x, np.array(xs), rtol=0, atol=1e-12)


# --------------------------------------------------------------------------------------------
# (2) exact ZOH discretization (expm) and RK4 accuracy
# --------------------------------------------------------------------------------------------

def _pd_controller(dt, kp, kd, name="pd"):
    z = ca.SX.sym("z", 0)
    m = ca.SX.sym("m", 2)
    r = ca.SX.sym("r", 1)
    u = kp * (r - m[0]) - kd * m[1]
    fn = ca.Function(name, [z, m, r], [z, u, ca.SX(0, 1)])
    return Controller(name, fn, np.zeros(0), dt, (), ())


def _exact_zoh(c, inertia, h):
    A = np.array([[0.0, 1.0], [0.0, -c / inertia]])
    B = np.array([[0.0], [1.0 / inertia]])
    E = scipy.linalg.expm(np.block([[A, B], [np.zeros((1, 3))]]) * h)
    return E[:2, :2], E[:2, 2:]


def _exact_closed_loop(c, h, kp, kd, r, x0, n):
    Phi, Gam = _exact_zoh(c, I_TEST, h)
    K = np.array([[kp, kd]])
    x = np.array(x0, float)
    out = [x]
    for _ in range(n):
        x = (Phi - Gam @ K) @ x + (Gam * kp * r).ravel()
        out.append(x)
    return np.array(out)


def test_double_integrator_equals_exact_zoh():
    """RK4 is exact for x'' = u/I with u held (a quadratic in t): match expm to rounding."""
    h, kp, kd, n = 0.01, 0.9, 0.3, 500
    loop = build_closed_loop(make_plant(), _pd_controller(h, kp, kd), plant_dt=h)
    tr = simulate(loop, x0=[0.1, 0.0], duration=n * h, reference=0.2)
    X = _exact_closed_loop(0.0, h, kp, kd, 0.2, [0.1, 0.0], n)
    np.testing.assert_allclose(tr.x, X, rtol=0, atol=1e-12)
    np.testing.assert_allclose(tr.u[:, 0], kp * (0.2 - X[:, 0]) - kd * X[:, 1], atol=1e-12)
    assert tr.log.shape == (n + 1, 0)


def test_damped_plant_rk4_fourth_order():
    """With damping the ZOH solution is exponential: RK4 error O(h^4), n_sub = 2 -> ~1/16."""
    h, kp, kd, n, c = 0.02, 0.9, 0.3, 200, 0.5  # h c / I = 0.2
    X = _exact_closed_loop(c, h, kp, kd, 0.2, [0.1, 0.0], n)
    errs = []
    for n_sub in (1, 2, 4):
        loop = build_closed_loop(make_plant(c=c), _pd_controller(h, kp, kd), plant_dt=h,
                                 n_sub=n_sub)
        tr = simulate(loop, x0=[0.1, 0.0], duration=n * h, reference=0.2)
        errs.append(np.max(np.abs(tr.x - X)))
    assert errs[0] < 2e-6 and errs[2] < 1e-8
    assert 14 < errs[0] / errs[1] < 19 and 14 < errs[1] / errs[2] < 19


def test_rk4_step_numeric_and_function():
    x = ca.SX.sym("x", 1)
    u = ca.SX.sym("u", 1)
    d = ca.SX.sym("d", 0)
    f = ca.Function("f", [x, u, d], [-x + u])
    h = 0.1
    one = float(rk4_step(f, 1.0, 0.0, np.zeros(0), h))
    # RK4 on x' = -x is the degree-4 Taylor polynomial of exp(-h)
    assert one == pytest.approx(1 - h + h**2 / 2 - h**3 / 6 + h**4 / 24, rel=1e-15)
    G = rk4_function(f, 1.0, n_sub=50)
    assert float(G(1.0, 0.0, np.zeros(0))) == pytest.approx(math.exp(-1.0), rel=1e-8)
    with pytest.raises(ValueError, match=r"^n_sub"):
        rk4_step(f, 1.0, 0.0, np.zeros(0), h, n_sub=0)
    with pytest.raises(ValueError, match=r"^dt"):
        rk4_step(f, 1.0, 0.0, np.zeros(0), -h)


# --------------------------------------------------------------------------------------------
# (3) chunking does not change results
# --------------------------------------------------------------------------------------------

@pytest.mark.parametrize("M", [1, 5])
def test_chunk_size_invariance(M):
    plant_dt = 1e-3
    loop = build_closed_loop(make_plant(c=0.01), make_pid(M * plant_dt), plant_dt=plant_dt)
    kwargs = dict(x0=[0.0, 0.1], duration=1.237,
                  reference=lambda t: square_wave(t, amplitude=0.1, period=0.5),
                  disturbance=lambda t: step(t, t0=0.6, value=0.3))
    ref = simulate(loop, **kwargs)
    for k in (1, 7, 100, 10_000):
        tr = simulate(loop, chunk_periods=k, **kwargs)
        for a, b in ((tr.x, ref.x), (tr.u, ref.u), (tr.log, ref.log)):
            np.testing.assert_array_equal(a, b)  # bitwise: same period function, same order
    assert set(loop._chunks) >= {1, 7, 100}  # built chunk functions are cached


# --------------------------------------------------------------------------------------------
# (4) divergence
# --------------------------------------------------------------------------------------------

def _unstable_loop(k=0.2):
    """Positive feedback u = k y: phi'' = (k / I) phi grows like exp(2 t)."""
    return build_closed_loop(make_plant(), _pd_controller(1e-3, -k, 0.0, name="unstable"),
                             plant_dt=1e-3)


def test_divergence_state_limit_time_and_signal():
    loop = _unstable_loop()
    x0 = np.array([1e-3, 0.0])
    with pytest.raises(DivergenceError) as info:
        simulate(loop, x0=x0, duration=20.0, reference=0.0, limits={"x": 1.0})
    err = info.value
    # oracle: NumPy loop until the first sample with |x| > 1
    Phi, Gam = _exact_zoh(0.0, I_TEST, 1e-3)
    A = Phi - Gam @ np.array([[-0.2, 0.0]])
    x, i = x0.copy(), 0
    while np.all(np.abs(x) <= 1.0):
        x, i = A @ x, i + 1
    j = int(np.argmax(np.abs(x) > 1.0))
    assert err.time == pytest.approx(i * 1e-3, abs=1e-12)
    # phi = 1e-3 cosh(2 t), phi_dot = 2e-3 sinh(2 t): phi_dot reaches 1 first
    assert err.time == pytest.approx(math.asinh(500.0) / 2, abs=0.01)
    assert err.signal == ("phi", "phi_dot")[j] and err.axis == "pitch" and err.group == "x"
    assert err.limit == 1.0 and abs(err.value) > 1.0
    assert isinstance(err, RuntimeError)
    assert re.match(r"simulation diverged at t = \d+\.\d{3} s: signal 'phi(_dot)?' on axis "
                    r"'pitch' = [-0-9.e+]+ \(limit 1\)$", str(err))
    again = pickle.loads(pickle.dumps(err))
    assert again.time == err.time and str(again) == str(err)


def test_divergence_input_and_log_limits_and_nan():
    loop = _unstable_loop()
    with pytest.raises(DivergenceError) as info:
        simulate(loop, x0=[1e-3, 0], duration=20.0, reference=0.0,
                 limits={"u": 0.01, "x": math.inf})
    err = info.value
    assert (err.signal, err.axis, err.group) == ("tau_x", "pitch", "u")
    # |u| = 0.2 |phi| > 0.01 <=> phi > 0.05: phi = 1e-3 cosh(2 t)
    assert err.time == pytest.approx(math.acosh(50) / 2, abs=0.01)

    # a log entry, selected by its exact name (more specific than the 'pitch' prefix)
    pid = build_closed_loop(make_plant(), make_pid(1e-3), plant_dt=1e-3)
    with pytest.raises(DivergenceError) as info:
        simulate(pid, x0=[0, 0], duration=5.0, reference=0.1,
                 limits={"pitch": 100.0, "pitch.integral": 0.0105})
    assert (info.value.signal, info.value.axis, info.value.group) == (
        "pitch.integral", "pitch", "log")

    # NaN: u = sqrt(phi) once phi < 0
    z, m, r = ca.SX.sym("z", 0), ca.SX.sym("m", 2), ca.SX.sym("r", 1)
    fn = ca.Function("sqrt", [z, m, r], [z, -ca.sqrt(m[0]), ca.SX(0, 1)])
    loop = build_closed_loop(make_plant(), Controller("sqrt", fn, [], 1e-3, (), ()),
                             plant_dt=1e-3)
    with pytest.raises(DivergenceError, match=r"signal 'tau_x' on axis 'pitch' = nan "
                                              r"\(non-finite\)") as info:
        simulate(loop, x0=[1e-2, 0], duration=10.0, reference=0.0)
    assert math.isnan(info.value.value) and 0.0 < info.value.time < 10.0


def test_signal_axis_rules():
    assert signal_axis("pitch.theta1") == "pitch"
    assert signal_axis("yaw.d_hat") == "yaw"
    assert signal_axis("theta") == "roll" and signal_axis("psi_dot") == "yaw"
    assert signal_axis("tau_y") == "roll" and signal_axis("tau_wz") == "yaw"
    assert signal_axis("roll_rate") == "roll"
    assert signal_axis("x1") is None and signal_axis("rls.P00") is None


# --------------------------------------------------------------------------------------------
# (5) bad inputs, (6) non-integer period ratio
# --------------------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def pid_loop():
    return build_closed_loop(make_plant(), make_pid(2e-3), plant_dt=1e-3)


@pytest.mark.parametrize("change, exc, prefix", [
    (dict(duration=0.0), ValueError, "duration"),
    (dict(duration=-1.0), ValueError, "duration"),
    (dict(duration=0.1005), ValueError, "duration"),
    (dict(duration="1"), TypeError, "duration"),
    (dict(duration=math.nan), ValueError, "duration"),
    (dict(x0=[0.0]), ValueError, "x0"),
    (dict(x0=[0.0, math.inf]), ValueError, "x0"),
    (dict(reference=np.zeros(50)), ValueError, "reference"),
    (dict(reference=np.zeros((101, 2))), ValueError, "reference"),
    (dict(reference=lambda t: np.zeros((3, 3))), ValueError, "reference"),
    (dict(reference="square"), TypeError, "reference"),
    (dict(reference=np.full(101, np.nan)), ValueError, "reference"),
    (dict(disturbance=np.zeros((101, 3))), ValueError, "disturbance"),
    (dict(noise=np.zeros((101, 1))), ValueError, "noise"),
    (dict(z0=[1.0]), ValueError, "z0"),
    (dict(chunk_periods=0), ValueError, "chunk_periods"),
    (dict(chunk_periods=2.5), TypeError, "chunk_periods"),
    (dict(limits={"bogus": 1.0}), ValueError, "limits"),
    (dict(limits={"x": -1.0}), ValueError, "limits"),
    (dict(limits=[1.0]), TypeError, "limits"),
])
def test_simulate_bad_inputs(pid_loop, change, exc, prefix):
    kwargs = dict(x0=[0.0, 0.0], duration=0.1, reference=0.0)
    kwargs.update(change)
    with pytest.raises(exc, match=rf"^{re.escape(prefix)}"):
        simulate(pid_loop, **kwargs)


def test_simulate_loop_type():
    with pytest.raises(TypeError, match=r"^loop"):
        simulate(object(), x0=[0, 0], duration=1.0, reference=0.0)


def test_non_integer_period_ratio_raises():
    with pytest.raises(ValueError, match=r"^plant_dt"):
        build_closed_loop(make_plant(), make_pid(1.5e-3), plant_dt=1e-3)
    with pytest.raises(ValueError, match=r"^plant_dt"):
        build_closed_loop(make_plant(), make_pid(1e-3), plant_dt=2e-3)  # M = 0.5
    with pytest.raises(ValueError, match=r"^plant_dt"):
        build_closed_loop(make_plant(), make_pid(1e-3), plant_dt=0.0)
    # 0.5 s / 1 ms is 500 despite binary rounding
    assert build_closed_loop(make_plant(), make_pid(0.5), plant_dt=0.001).steps_per_period == 500


def test_plant_and_controller_validation():
    f = make_plant().rhs
    with pytest.raises(ValueError, match=r"^state_names"):
        Plant("p", f, ("phi",), ("tau_x",), ("tau_wx",))
    with pytest.raises(ValueError, match=r"^state_names"):
        Plant("p", f, ("a", "a"), ("tau_x",), ("tau_wx",))
    with pytest.raises(TypeError, match=r"^rhs"):
        Plant("p", lambda x, u, d: x, ("a", "b"), ("u",), ("d",))
    with pytest.raises(ValueError, match=r"^state_axes"):
        Plant("p", f, ("a", "b"), ("u",), ("d",), state_axes=("pitch",))
    pid = make_pid(1e-3)
    with pytest.raises(ValueError, match=r"^z0"):
        Controller("c", pid.step, [0.0], 1e-3, pid.state_names, pid.log_names)
    with pytest.raises(ValueError, match=r"^dt"):
        Controller("c", pid.step, pid.z0, 0.0, pid.state_names, pid.log_names)
    with pytest.raises(ValueError, match=r"^log_names"):
        Controller("c", pid.step, pid.z0, 1e-3, pid.state_names, ("one",))
    with pytest.raises(TypeError, match=r"^plant"):
        build_closed_loop("plant", pid, plant_dt=1e-3)
    # measuring 1 value without a measure function is refused
    z, m, r = ca.SX.sym("z", 0), ca.SX.sym("m", 1), ca.SX.sym("r", 1)
    one = Controller("c1", ca.Function("s", [z, m, r], [z, -m, ca.SX(0, 1)]), [], 1e-3, (), ())
    with pytest.raises(ValueError, match=r"^controller"):
        build_closed_loop(make_plant(), one, plant_dt=1e-3)
    # log names may not shadow plant signal names
    clash = Controller("c", pid.step, pid.z0, 1e-3, pid.state_names, ("phi", "pitch.int"))
    with pytest.raises(ValueError, match=r"^controller"):
        build_closed_loop(make_plant(), clash, plant_dt=1e-3)


def test_sample_period_zoh_with_large_M():
    """STR-like sampling (M = 500): u is piecewise constant and the output moves in between."""
    loop = build_closed_loop(make_plant(), _pd_controller(0.5, 0.05, 0.1), plant_dt=1e-3)
    tr = simulate(loop, x0=[0.0, 0.0], duration=3.0, reference=0.1)
    u = tr.u[:, 0].reshape(-1)
    for k in range(6):
        assert np.all(u[k * 500:(k + 1) * 500] == u[k * 500])
    assert u[0] == pytest.approx(0.05 * 0.1)
    assert np.ptp(tr.x[0:500, 0]) > 0  # intersample motion is resolved


@pytest.mark.skipif(shutil.which("gcc") is None, reason="CasADi JIT needs gcc")
def test_jit_matches_virtual_machine():
    kwargs = dict(x0=[0.02, 0.0], duration=0.3, reference=0.05)
    ref = simulate(build_closed_loop(make_plant(), make_pid(1e-3), plant_dt=1e-3), **kwargs)
    loop = build_closed_loop(make_plant(), make_pid(1e-3), plant_dt=1e-3, jit=True)
    assert loop.jit
    tr = simulate(loop, **kwargs)
    np.testing.assert_allclose(tr.x, ref.x, rtol=0, atol=1e-13)
    np.testing.assert_allclose(tr.log, ref.log, rtol=0, atol=1e-13)


# --------------------------------------------------------------------------------------------
# signals
# --------------------------------------------------------------------------------------------

def test_time_grid_and_square_wave_edges():
    t = time_grid(60.0, 0.5e-3)
    assert t.size == 120_001 and t[0] == 0.0 and t[-1] == pytest.approx(60.0, abs=1e-12)
    assert np.max(np.abs(np.diff(t) - 0.5e-3)) < 1e-14
    assert step_count(0.3, 0.1) == 3  # 0.3 / 0.1 = 2.9999999999999996
    y = square_wave(t, amplitude=5.0, period=20.0)
    # +5 on [0, 10), -5 on [10, 20), ... switching exactly at the grid samples 10 s, 20 s, ...
    for k in range(6):
        seg = y[k * 20_000:(k + 1) * 20_000]
        assert np.all(seg == (5.0 if k % 2 == 0 else -5.0))
    assert square_wave(10.0 - 1e-13, amplitude=1.0, period=20.0) == -1.0  # edge tolerance
    assert square_wave(9.99, amplitude=1.0, period=20.0) == 1.0
    assert square_wave(0.0, amplitude=2.0, period=4.0, start_high=False, offset=1.0) == -1.0
    with pytest.raises(ValueError, match=r"^period"):
        square_wave(t, amplitude=1.0, period=0.0)
    with pytest.raises(ValueError, match=r"^duration"):
        time_grid(1.0005, 1e-3)
    with pytest.raises(ValueError, match=r"^dt"):
        time_grid(1.0, -1e-3)


def test_step_signal():
    t = time_grid(60.0, 0.5e-3)
    d = step(t, t0=30.0, value=1.0)
    assert d[59_999] == 0.0 and d[60_000] == 1.0 and d[-1] == 1.0
    v = step(t, t0=30.0, value=[1.0, 0.0, -2.0])
    assert v.shape == (t.size, 3) and np.all(v[60_000] == [1.0, 0.0, -2.0])
    assert np.all(v[:60_000] == 0.0)
    assert step(29.0, t0=30.0, value=1.0) == 0.0
    with pytest.raises(ValueError, match=r"^value"):
        step(t, t0=1.0, value=np.ones((2, 2)))
    with pytest.raises(TypeError, match=r"^t0"):
        step(t, t0="30", value=1.0)


# --------------------------------------------------------------------------------------------
# package hygiene
# --------------------------------------------------------------------------------------------

def test_sim_never_imports_sympy_or_matplotlib_or_derive():
    """sim may import design's SymPy-free part (schema, registry, parameters, designs) only."""
    code = (
        "import sys, sim; assert 'casadi' not in sys.modules;"
        "import sim.engine, sim.engine.signals, sim.output.metrics, sim.output.figures;"
        "sim.simulate; sim.square_wave; sim.rms;"
        "bad = [m for m in ('sympy', 'matplotlib', 'derive', 'design.gains', 'design.errata', "
        "'design.codegen', 'design.derivations') if m in sys.modules];"
        "assert not bad, bad"
    )
    root = __file__.rsplit("/tests/", 1)[0]
    res = subprocess.run([sys.executable, "-c", code], cwd=root, capture_output=True, text=True)
    assert res.returncode == 0, res.stderr


def test_closed_loop_is_frozen(pid_loop):
    assert isinstance(pid_loop, ClosedLoop)
    with pytest.raises(AttributeError):
        pid_loop.plant_dt = 1.0
    assert pid_loop.output_names == ("phi", "phi_dot", "tau_x", "pitch.e", "pitch.integral",
                                     "tau_x.cmd")
    assert pid_loop.input_row_names == ("pitch.u_c", "tau_wx", "noise[0]", "noise[1]")
