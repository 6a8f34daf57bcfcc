"""End-to-end oracle tests of the simulator (sim/) against python-control and SciPy.

Every expected value here is computed in this file from textbook formulas with independent
tools -- ``control.place``, ``control.sample_system`` (ZOH), ``control.forced_response``,
``scipy.signal.lsim`` / ``dlsim`` / ``lfilter``, ``scipy.integrate.solve_ivp`` and NumPy
polynomial algebra -- never from ``generated/`` or ``derive/``.  The simulator is run through
its public API (``sim.studies.scenarios.run_scenario``, or ``sim.controllers`` builders with
``sim.engine.build_closed_loop`` / ``simulate`` where a scenario cannot express the case).

Why the tolerances are so tight: the plant step is RK4 with the input held, and RK4 integrates
the double integrator ``I x'' = u`` (u constant on the step) exactly, so a sampled-data loop on
the linear plant equals its ZOH discretization up to round-off.  The continuous reference model
is integrated by one RK4 step per 0.5 ms, whose error (~(wn h)^5 / 120 ~ 1e-17 per step) is far
below the tolerances used.
"""

from __future__ import annotations

import math

import casadi as ca
import control
import numpy as np
import pytest
import scipy.integrate
import scipy.signal

from design.parameters import AXES, load_parameters, parameters_from_dict
from continuous_laws import continuous_loop, control_law, controller, design_with
from design.designs import design_for
from design.registry import design_module
from sim import plants as P
from sim.engine import Controller, build_closed_loop, simulate
from sim.studies.scenarios import run_scenario

PARAMS = load_parameters()
DT = 1.0 / PARAMS.simulation.rate_hz


# ----------------------------------------------------------------------------- textbook helpers
def _zeta_wn(po_pct, ts_s):
    """Textbook second-order specs: PO = 100 exp(-zeta pi / sqrt(1 - zeta^2)), Ts = 4/(zeta wn)."""
    lg = math.log(po_pct / 100.0)
    zeta = -lg / math.sqrt(math.pi**2 + lg**2)
    return zeta, 4.0 / (zeta * ts_s)


def _axis_ss(inertia):
    """Double integrator of one axis: x = [angle, rate], x' = [[0, 1], [0, 0]] x + [0, 1/I] u."""
    return control.ss([[0.0, 1.0], [0.0, 0.0]], [[0.0], [1.0 / inertia]], [[1.0, 0.0]],
                      [[0.0]])


def _sampled_state_feedback(inertia, K, N, dt):
    """ZOH discretization of the axis closed with u = N uc - K x (u computed at t_k, held)."""
    d = control.sample_system(_axis_ss(inertia), dt, method="zoh")
    K = np.atleast_2d(K)
    return control.ss(d.A - d.B @ K, d.B * N, d.C, [[0.0]], dt)


def _discrete_response(sysd, u):
    """y[k] of a discrete SISO system from rest driven by u[k] (python-control)."""
    return np.asarray(control.forced_response(sysd, inputs=u).outputs).ravel()


def _grid(duration, dt=DT):
    """t_i = i dt, i = 0..N (the simulator's grid)."""
    return np.arange(round(duration / dt) + 1) * dt


def _square(t, amplitude, period):
    """+A on [0, T/2), -A on [T/2, T), ... evaluated on grid times i dt (exact edges)."""
    k = np.floor(t / (period / 2.0) + 1e-9)
    return np.where(k % 2 == 0, amplitude, -amplitude)


# ----------------------------------------------------------------------------- 1. proportional
def test_proportional_gains_are_the_pole_placement_gains():
    """Eq. 14-18: K from control.place on the design inertias, N = 1 / (C (BK - A)^-1 B)."""
    p = PARAMS.proportional
    zeta, wn = _zeta_wn(p.po_pct, p.ts_s)
    poles = [complex(-zeta * wn, wn * math.sqrt(1 - zeta**2)),
             complex(-zeta * wn, -wn * math.sqrt(1 - zeta**2))]
    tv = design_module("proportional").true_values(design_for("proportional", PARAMS),
                                                  PARAMS.plant.inertia)
    for i, inertia in enumerate(p.design_inertia):
        sys = _axis_ss(inertia)
        K = control.place(sys.A, sys.B, poles)
        N = 1.0 / (sys.C @ np.linalg.solve(sys.B @ K - sys.A, sys.B)).item()
        np.testing.assert_allclose([tv["k1"][i], tv["k2"][i], tv["n"][i]],
                                   [K[0, 0], K[0, 1], N], rtol=1e-9)


def test_proportional_linear_plant_equals_python_control_sampled_loop():
    """Sampled 2 kHz loop, gains on the design inertias, linear plant with the (mismatched)
    plant inertias (Section V-A): y(t_k) equals the ZOH closed loop of python-control."""
    params = parameters_from_dict({"reference": {"period_s": 2.0}})
    p = params.proportional
    plant_inertia = params.scenario("proportional").plant_inertia
    r = run_scenario("proportional", params, plant="linear", duration=3.0)
    amp = math.radians(params.reference.amplitude_deg)
    # the scenario drives all axes with the square wave (independent construction)
    np.testing.assert_array_equal(r.u_c, np.column_stack([_square(r.t, amp, 2.0)] * 3))
    zeta, wn = _zeta_wn(p.po_pct, p.ts_s)
    poles = [complex(-zeta * wn, wn * math.sqrt(1 - zeta**2)),
             complex(-zeta * wn, -wn * math.sqrt(1 - zeta**2))]
    for i in range(3):
        design = _axis_ss(p.design_inertia[i])
        K = control.place(design.A, design.B, poles)
        N = K[0, 0]  # double integrator: N = k1 (static gain 1)
        cl = _sampled_state_feedback(plant_inertia[i], K, N, r.dt_plant)
        y = _discrete_response(cl, r.u_c[:, i])
        assert np.abs(y).max() > 0.5 * amp
        np.testing.assert_allclose(r.y[:, i], y, rtol=0, atol=1e-12)
        # the input is u = N uc - K x, held
        np.testing.assert_allclose(r.u[:, i], N * r.u_c[:, i] - r.x[:, 2 * i:2 * i + 2] @ K[0],
                                   rtol=0, atol=1e-12)


# ----------------------------------------------------------------------------- 2. MRAC frozen
def _fsf_ideal(params):
    m = params.mrac_fsf
    zeta, wn = _zeta_wn(m.po_pct, m.ts_s)
    bm0, am1, am2 = wn**2, 2 * zeta * wn, wn**2
    theta = [[inertia * bm0, inertia * am2, inertia * am1] for inertia in params.plant.inertia]
    return zeta, wn, theta


def test_frozen_ideal_mrac_fsf_equals_python_control_and_continuous_reference_model():
    """Eq. 33 with theta = Eq. 36 at the true inertia, adaptation off, linear plant, 2 kHz.

    (a) y(t_k) equals the ZOH loop with K = [theta2, theta3], N = theta1 (python-control);
    (b) y_m equals the continuous G_m(s) = wn^2 / (s^2 + 2 zeta wn s + wn^2) fed the
        zero-order-held u_c (scipy.signal.lsim, interp=False);
    (c) since the ideal loop realizes G_m only in continuous time, y - y_m is O(dt), not 0.
    """
    zeta, wn, theta = _fsf_ideal(PARAMS)
    ctrl = controller("mrac_fsf", PARAMS, theta0=theta, options={"adapt": False})
    loop = build_closed_loop(P.linear_plant(PARAMS.plant.inertia), ctrl, plant_dt=DT)
    t = _grid(12.0)
    amp = math.radians(5.0)
    ref = np.column_stack([_square(t, a, 10.0) for a in (amp, -amp, 0.5 * amp)])
    tr = simulate(loop, x0=np.zeros(6), duration=12.0, reference=ref)
    gm = scipy.signal.lti([wn**2], [1.0, 2 * zeta * wn, wn**2])
    for i, axis in enumerate(AXES):
        th1, th2, th3 = theta[i]
        cl = _sampled_state_feedback(PARAMS.plant.inertia[i], [[th2, th3]], th1, DT)
        y = _discrete_response(cl, ref[:, i])
        np.testing.assert_allclose(tr.x[:, 2 * i], y, rtol=0, atol=1e-12)
        _, ym, _ = scipy.signal.lsim(gm, ref[:, i], t, interp=False)
        y_m = tr.signal(f"{axis}.y_m")
        np.testing.assert_allclose(y_m, ym, rtol=0, atol=1e-10)
        gap = np.abs(tr.x[:, 2 * i] - y_m).max()
        assert 1e-6 * abs(ref[0, i]) < gap < 1e-2 * abs(ref[0, i])


def test_continuous_mode_ideal_mrac_fsf_is_the_reference_model():
    """Continuous-time law integrated with the plant (tests/continuous_laws.py): with
    theta at Eq. 36 the closed loop is G_m(s) exactly, so y equals lsim of G_m."""
    zeta, wn, theta = _fsf_ideal(PARAMS)
    law = control_law(design_with("mrac_fsf", PARAMS, theta0=theta), adapt=False)
    setup = continuous_loop(law, P.linear_plant(PARAMS.plant.inertia), dt=DT)
    loop = build_closed_loop(setup.plant, setup.controller, plant_dt=DT)
    t = _grid(6.0)
    ref = np.column_stack([_square(t, a, 6.0) for a in (0.1, -0.05, 0.02)])
    tr = simulate(loop, x0=setup.x0(np.zeros(6)), duration=6.0, reference=ref)
    gm = scipy.signal.lti([wn**2], [1.0, 2 * zeta * wn, wn**2])
    for i in range(3):
        _, ym, _ = scipy.signal.lsim(gm, ref[:, i], t, interp=False)
        np.testing.assert_allclose(tr.x[:, 2 * i], ym, rtol=0, atol=1e-10)


# ----------------------------------------------------------------------------- 3. indirect STR
def _zoh_arx(inertia, h):
    """[a1, a2, b0, b1] of the ZOH of 1/(I s^2): (b0 q + b1) / (q^2 + a1 q + a2) (python-control)."""
    g = control.sample_system(control.tf([1.0], [inertia, 0.0, 0.0]), h, method="zoh")
    num = np.ravel(g.num[0][0]) / g.den[0][0][0]
    den = np.ravel(g.den[0][0]) / g.den[0][0][0]
    num = num[-2:]
    return float(den[1]), float(den[2]), float(num[0]), float(num[1])


def _discrete_model(omega, zeta, h):
    """Am = (q - exp(s1 h))(q - exp(s2 h)) for the roots s of s^2 + 2 zeta omega s + omega^2."""
    s_roots = np.roots([1.0, 2 * zeta * omega, omega**2])
    am = np.real(np.poly(np.exp(s_roots * h)))
    return am  # [1, am1, am2]


def _rst(design, a1, a2, b0, b1, am, ao):
    """R, S, T (descending coefficients in q) computed here with NumPy.

    cancel (Eq. 26-27): R = q + b1/b0, S = ((am1 - a1) q + (am2 - a2)) / b0, T = (bm0/b0) q.
    nocancel: solve A R + B S = A0 Am (A0 = q - ao) for monic R = q + r1, S = s0 q + s1 (a
    Sylvester system), T = beta A0 with beta = Am(1) / B(1).
    """
    A, B = np.array([1.0, a1, a2]), np.array([b0, b1])
    if design == "cancel":
        R = np.array([1.0, b1 / b0])
        S = np.array([am[1] - a1, am[2] - a2]) / b0
        T = np.array([am.sum() / b0, 0.0])
        target = np.polymul(R, am)            # A R + B S = B+ Am
    else:
        A0 = np.array([1.0, -ao])
        target = np.polymul(A0, am)           # degree 3
        # unknowns r1, s0, s1: A (q + r1) + B (s0 q + s1) = target
        M = np.array([[1.0, b0, 0.0],         # q^2: a1 + r1 + b0 s0
                      [a1, b1, b0],           # q^1: a2 + a1 r1 + b1 s0 + b0 s1
                      [a2, 0.0, b1]])         # q^0: a2 r1 + b1 s1
        rhs = target[1:] - np.array([a1, a2, 0.0])
        r1, s0, s1 = np.linalg.solve(M, rhs)
        R, S = np.array([1.0, r1]), np.array([s0, s1])
        T = am.sum() / B.sum() * A0
    np.testing.assert_allclose(np.polyadd(np.polymul(A, R), np.polymul(B, S)), target,
                               atol=1e-12)
    return R, S, T


def _rst_loop(A, B, R, S, T, uc):
    """Independent discrete closed loop: A y = B u (ARX), R u = T uc - S y, from rest."""
    n = uc.size
    y, u = np.zeros(n), np.zeros(n)
    for k in range(n):
        y[k] = (-A[1] * (y[k - 1] if k >= 1 else 0) - A[2] * (y[k - 2] if k >= 2 else 0)
                + B[0] * (u[k - 1] if k >= 1 else 0) + B[1] * (u[k - 2] if k >= 2 else 0))
        u[k] = (-R[1] * (u[k - 1] if k >= 1 else 0) + T[0] * uc[k]
                + T[1] * (uc[k - 1] if k >= 1 else 0) - S[0] * y[k]
                - S[1] * (y[k - 1] if k >= 1 else 0))
    return y, u


@pytest.mark.parametrize("rls", [{"p0": 1e-9, "forgetting": 1.0}, {}],
                         ids=["rls_frozen", "rls_paper"])
@pytest.mark.parametrize("design", ["cancel", "nocancel"])
def test_istr_with_known_parameters_equals_independent_rst_loop(design, rls):
    """STR with theta(0) = the true ZOH parameters (python-control): the linear plant is exactly
    the ARX model, eps = 0 up to round-off, so the estimates stay at the truth -- with P(0) ~ 0
    and no forgetting, and also with the paper's P(0) = 100 I, lambda = 0.95.  Then the sampled
    output equals an RST loop designed (NumPy Diophantine) and run here, equals dlsim of the
    discrete model (bm0 q / Am, or beta B / Am), and the plant output between samples equals
    the 1 ms ZOH response of 1/(I s^2) to the held u."""
    h = PARAMS.istr.h_s
    truth = [_zoh_arx(inertia, h) for inertia in PARAMS.plant.inertia]
    params = parameters_from_dict({
        "istr": {"design": design, "theta0": [list(t) for t in truth], **rls},
        "reference": {"period_s": 10.0}})
    s = params.istr
    r = run_scenario("istr_linear", params, duration=20.0)
    m = r.sample_mask
    M = round(h / r.dt_plant)
    am = _discrete_model(s.omega, s.zeta, h)
    for i in range(3):
        a1, a2, b0, b1 = truth[i]
        R, S, T = _rst(design, a1, a2, b0, b1, am, s.observer_pole)
        uc = r.u_c[m, i]
        y_o, u_o = _rst_loop([1.0, a1, a2], [b0, b1], R, S, T, uc)
        assert np.abs(y_o).max() > 0.05
        np.testing.assert_allclose(r.y[m, i], y_o, rtol=0, atol=1e-10)
        np.testing.assert_allclose(r.u[m, i], u_o, rtol=0, atol=1e-8 * np.abs(u_o).max())
        # closed loop = discrete reference model
        num = [am.sum(), 0.0] if design == "cancel" else list(am.sum() / (b0 + b1)
                                                               * np.array([b0, b1]))
        _, ym = scipy.signal.dlsim((num, am, h), uc)
        np.testing.assert_allclose(r.y[m, i], ym.ravel(), rtol=0, atol=1e-10)
        # estimates stayed at the truth
        for k, key in enumerate(("a1", "a2", "b0", "b1")):
            np.testing.assert_allclose(r.estimates[key][:, i], truth[i][k], rtol=1e-10,
                                       atol=1e-12)
        # intersample: 1 ms ZOH discretization of the plant driven by the held u
        fine = control.sample_system(_axis_ss(PARAMS.plant.inertia[i]), r.dt_plant, "zoh")
        u_fine = np.repeat(u_o, M)[:r.t.size]
        y_fine = _discrete_response(fine, u_fine)
        np.testing.assert_allclose(r.y[:, i], y_fine, rtol=0, atol=1e-10)


# ----------------------------------------------------------------------------- 4. nonlinear plant
def _run_fsf_engine(plant_kind, ref, inertia, duration):
    params = parameters_from_dict({"plant": {"inertia": list(inertia)}})
    plant = {"nonlinear": P.nonlinear_plant, "linear": P.linear_plant}[plant_kind](
        params.plant.inertia)
    loop = build_closed_loop(plant, controller("mrac_fsf", params), plant_dt=DT)
    return simulate(loop, x0=np.zeros(6), duration=duration, reference=ref)


@pytest.mark.parametrize("axis", [0, 1, 2])
def test_nonlinear_plant_equals_linear_with_one_axis_excited(axis):
    """Eq. 6: the gyroscopic terms are products of two different rates, so with one axis
    moving (the others at zero reference and zero state) the nonlinear plant is the linear one,
    whatever the amplitude (here 30 deg) and even with three distinct inertias.  With two axes
    excited the products appear (control case)."""
    inertia = (0.0452, 0.0652, 0.1204)
    t = _grid(2.0)
    ref = np.zeros((t.size, 3))
    ref[:, axis] = _square(t, math.radians(30.0), 2.0)
    lin = _run_fsf_engine("linear", ref, inertia, 2.0)
    nl = _run_fsf_engine("nonlinear", ref, inertia, 2.0)
    assert np.abs(lin.x[:, 2 * axis]).max() > math.radians(10.0)
    # bit-for-bit: the coupling terms are products with an exact 0.0
    np.testing.assert_array_equal(nl.x, lin.x)
    np.testing.assert_array_equal(nl.u, lin.u)
    np.testing.assert_array_equal(nl.log, lin.log)
    others = [j for j in range(6) if j // 2 != axis]
    np.testing.assert_array_equal(nl.x[:, others], 0.0)
    # control: a second axis excited -> the third axis is driven by the coupling
    ref2 = ref.copy()
    ref2[:, (axis + 1) % 3] = _square(t, math.radians(30.0), 2.0)
    nl2 = _run_fsf_engine("nonlinear", ref2, inertia, 2.0)
    lin2 = _run_fsf_engine("linear", ref2, inertia, 2.0)
    assert np.abs(nl2.x - lin2.x).max() > 1e-4


def test_nonlinear_plant_integrates_euler_equations_like_solve_ivp():
    """Open-loop torques (pass-through controller, piecewise constant every 50 ms) into the
    nonlinear plant: RK4 at 1 ms equals scipy's solve_ivp of Euler's equation
    I w' + w x (I w) = tau (w = Euler-angle rates, Eq. 1-5) to O(dt^4)."""
    inertia = np.array([0.0452, 0.0652, 0.1204])
    dt, hold, duration = 1e-3, 50, 1.0
    rng = np.random.default_rng(3)
    n = round(duration / dt)
    tau_levels = rng.uniform(-0.05, 0.05, size=(n // hold + 1, 3))
    tau = np.repeat(tau_levels, hold, axis=0)[:n + 1]
    zs, meas, ref = ca.SX.sym("z", 0), ca.SX.sym("m", 6), ca.SX.sym("r", 3)
    passthrough = Controller(
        name="torque", step=ca.Function("torque", [zs, meas, ref], [ca.SX(0, 1), ref, ref]),
        z0=np.zeros(0), dt=dt, state_names=(), log_names=("a", "b", "c"))
    loop = build_closed_loop(P.nonlinear_plant(tuple(inertia)), passthrough, plant_dt=dt)
    x0 = np.array([0.0, 1.0, 0.0, -2.0, 0.0, 3.0])  # large rates: strong coupling
    tr = simulate(loop, x0=x0, duration=duration, reference=tau)

    def euler(_, x, tq):
        w = x[1::2]
        wdot = (tq - np.cross(w, inertia * w)) / inertia
        out = np.empty(6)
        out[0::2], out[1::2] = w, wdot
        return out

    x, expected = x0.copy(), [x0.copy()]
    for k in range(0, n, hold):
        tk = np.arange(k, min(k + hold, n) + 1) * dt
        sol = scipy.integrate.solve_ivp(euler, (tk[0], tk[-1]), x, t_eval=tk, args=(tau[k],),
                                        method="DOP853", rtol=1e-12, atol=1e-14)
        expected.extend(sol.y.T[1:])
        x = sol.y[:, -1]
    expected = np.array(expected)
    # coupling is significant: the linear model would be far off
    lin = build_closed_loop(P.linear_plant(tuple(inertia)), passthrough, plant_dt=dt)
    lin_x = simulate(lin, x0=x0, duration=duration, reference=tau).x
    assert np.abs(lin_x - expected).max() > 0.1
    np.testing.assert_allclose(tr.x, expected, rtol=0, atol=1e-10)


# ----------------------------------------------------------------------------- 5. disturbance
def test_mrac_dr_linear_plant_steady_state_cancels_the_step():
    """Section V-E on the linear plant with zero command: at equilibrium x' = 0 needs
    u + d = 0 and d_hat' = gamma_d . e = 0 needs e = 0, hence u = -1 N m and (u_mrac = 0)
    d_hat = +1 N m on pitch; the other axes stay at rest."""
    params = parameters_from_dict({
        "reference": {"amplitude_deg": 0.0},
        "scenario": {"mrac_dr": {"disturbance": {"time_s": 1.0}}}})
    r = run_scenario("mrac_dr", params, plant="linear", duration=12.0)
    d = params.scenario("mrac_dr").disturbance.torque_nm
    np.testing.assert_allclose(r.d[-1], [d, 0.0, 0.0])
    np.testing.assert_allclose(r.estimates["d_hat"][-1], [d, 0.0, 0.0], rtol=0, atol=1e-4)
    np.testing.assert_allclose(r.u[-1], [-d, 0.0, 0.0], rtol=0, atol=1e-4)
    assert np.abs(r.u[r.t > 1.0, 0] + d).max() > 0.1  # it was not trivially there


def test_mrac_dr_frozen_equilibrium_with_nonzero_command():
    """Frozen theta with theta1 != theta2, constant command uc: the equilibrium of the loop is
    x1 = uc, x2 = 0, u = -d, d_hat = d + (theta1 - theta2) uc (u_d = u_mrac - d_hat = -d)."""
    _, _, ideal = _fsf_ideal(PARAMS)
    # theta3 = 1 N m s / rad damps the d_hat loop (with Eq. 36's theta3 the loop
    # I s^3 + theta3 s^2 + (theta2 + gd1) s + gd1 has poles -0.31 +/- 9.6j: too slow for a test)
    theta = [[1.3 * row[0], row[1], 1.0] for row in ideal]
    params = parameters_from_dict({"mrac_dr": {"d0": [0.0, 0.0, 0.0]}})
    ctrl = controller("mrac_dr", params, theta0=theta, options={"adapt": False})
    loop = build_closed_loop(P.linear_plant(params.plant.inertia), ctrl, plant_dt=DT)
    uc = np.array([0.05, -0.03, 0.02])
    d = np.array([1.0, -0.5, 0.2])
    tr = simulate(loop, x0=np.zeros(6), duration=20.0, reference=uc, disturbance=d)
    for i, axis in enumerate(AXES):
        th1, th2, _ = theta[i]
        np.testing.assert_allclose(tr.x[-1, 2 * i:2 * i + 2], [uc[i], 0.0], rtol=0, atol=1e-6)
        np.testing.assert_allclose(tr.u[-1, i], -d[i], rtol=0, atol=1e-6)
        np.testing.assert_allclose(tr.signal(f"{axis}.d_hat")[-1], d[i] + (th1 - th2) * uc[i],
                                   rtol=0, atol=1e-6)


def _lowpass_zoh(params, dt):
    wc = 2 * math.pi * params.mrac_dr.cutoff_hz
    g = control.sample_system(control.tf([wc], [1.0, wc]), dt, method="zoh")
    num = np.ravel(g.num[0][0])
    den = np.ravel(g.den[0][0])
    return g, num / den[0], den / den[0]


def test_lowpass_step_response_is_the_zoh_of_wc_over_s_plus_wc():
    """Controller step evaluated open loop (zero measurement and command, d_hat(0) = -1 so that
    u_d = 1): the applied torque is the step response of the ZOH-sampled wc/(s + wc)
    (python-control), ADVANCED by one sample -- the filter output that includes u_d(k) is
    applied over [t_k, t_k+1), i.e. H(q) = (1 - alpha) q / (q - alpha)."""
    params = parameters_from_dict({"mrac_dr": {"d0": [-1.0, -1.0, -1.0]}})
    ctrl = controller("mrac_dr", params)
    n = 200
    z = np.array(ctrl.z0)
    u = np.empty((n, 3))
    for k in range(n):
        z, uk, _ = ctrl.step(z, np.zeros(len(ctrl.measurement_names)), np.zeros(3), ctrl.p0)
        u[k] = np.asarray(uk).ravel()
    g, _, _ = _lowpass_zoh(params, ctrl.dt)
    y = np.asarray(control.step_response(g, T=np.arange(n + 1) * ctrl.dt).outputs).ravel()
    for i in range(3):
        np.testing.assert_allclose(u[:, i], y[1:], rtol=0, atol=1e-14)
    assert y[1] > 0.1 and y[0] == 0.0  # the advance matters at this cut-off (alpha ~ 0.87)


def test_frozen_mrac_dr_equals_independent_discrete_loop():
    """Section IV-E / V-E with theta frozen at Eq. 36 (linear plant, square wave, 1 N m step at
    1 s): the whole sampled loop equals a discrete LTI loop assembled here from python-control
    ZOH discretizations -- plant 1/(I s^2); [x_m; d_hat] with x_m' = Am x_m + Bm u_c (Eq. 32),
    d_hat' = gamma_d . (x - x_m) (Eq. 58, vector form) driven by the held u_c and measurement;
    u_d = theta1 u_c - theta2 x1 - theta3 x2 - d_hat (Eq. 33, 59) through the ZOH low-pass
    applied with its one-sample advance (see the low-pass test)."""
    zeta, wn, theta = _fsf_ideal(PARAMS)
    ctrl = controller("mrac_dr", PARAMS, theta0=theta, options={"adapt": False})
    loop = build_closed_loop(P.linear_plant(PARAMS.plant.inertia), ctrl, plant_dt=DT)
    t = _grid(3.0)
    ref = np.column_stack([_square(t, a, 2.0) for a in (0.1, -0.05, 0.02)])
    dist = np.where(t[:, None] >= 1.0 - 1e-12, [1.0, -0.3, 0.1], 0.0)
    tr = simulate(loop, x0=np.zeros(6), duration=3.0, reference=ref, disturbance=dist)
    _, _, den = _lowpass_zoh(PARAMS, DT)
    alpha = -den[1]
    Am = np.array([[0.0, 1.0], [-wn**2, -2 * zeta * wn]])
    for i, axis in enumerate(AXES):
        gd = np.array(PARAMS.mrac_dr.gamma_d[i])
        th1, th2, th3 = theta[i]
        plant = control.sample_system(_axis_ss(PARAMS.plant.inertia[i]), DT, "zoh")
        # xi = [xm1, xm2, d_hat], inputs [uc, x1, x2] held over the period
        est = control.sample_system(control.ss(
            np.block([[Am, np.zeros((2, 1))], [-gd[None, :], np.zeros((1, 1))]]),
            np.block([[np.array([[0.0], [wn**2]]), np.zeros((2, 2))],
                      [np.zeros((1, 1)), gd[None, :]]]),
            np.eye(3), np.zeros((3, 3))), DT, "zoh")
        x, xi, uf = np.zeros(2), np.zeros(3), 0.0
        xs, dh, us = [], [], []
        for k in range(t.size):
            xs.append(x.copy())
            dh.append(xi[2])
            u_d = th1 * ref[k, i] - th2 * x[0] - th3 * x[1] - xi[2]
            uf = alpha * uf + (1 - alpha) * u_d
            us.append(uf)
            x_next = plant.A @ x + plant.B[:, 0] * (uf + dist[k, i])
            xi = est.A @ xi + est.B @ np.r_[ref[k, i], x]
            x = x_next
        xs = np.array(xs)
        assert np.abs(xs[:, 0]).max() > 0.5 * abs(ref[0, i])
        np.testing.assert_allclose(tr.x[:, 2 * i:2 * i + 2], xs, rtol=0, atol=1e-11)
        np.testing.assert_allclose(tr.u[:, i], us, rtol=0, atol=1e-10)
        np.testing.assert_allclose(tr.signal(f"{axis}.d_hat"), dh, rtol=0, atol=1e-11)


def test_mrac_dr_scenario_applied_torque_is_low_passed_u_d():
    """Whole scenario (adaptive, square wave, 1 N m step): u = (1 - alpha) q / (q - alpha) u_d
    with the ZOH coefficients of python-control (scipy.signal.lfilter)."""
    params = parameters_from_dict({"scenario": {"mrac_dr": {"disturbance": {"time_s": 1.0}}},
                                   "reference": {"period_s": 2.0}})
    r = run_scenario("mrac_dr", params, plant="linear", duration=3.0)
    _, num, den = _lowpass_zoh(params, r.dt_control)
    num_adv = np.r_[num[-1], 0.0]  # (1 - alpha) q
    for i in range(3):
        expected = scipy.signal.lfilter(num_adv, den, r.estimates["u_d"][:, i])
        np.testing.assert_allclose(r.u[:, i], expected, rtol=0,
                                   atol=1e-12 * max(1.0, np.abs(expected).max()))
    assert np.abs(r.estimates["u_d"][:, 0]).max() > 0.5
