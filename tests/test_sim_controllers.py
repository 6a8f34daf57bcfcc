"""Oracle tests of sim.controllers / sim.plants (issue C item 6): facts that hold whatever the tuning.

Independent oracles: textbook formulas for the reference models (bm0 = wn^2, am1 = 2 zeta wn,
Eq. 22-23 poles exp(s h)), Lyapunov theory (Eq. 40-43), batch least squares for the RLS, the
exactness of the ZOH-sampled double integrator (Eq. 20-21), and a plain float composition of the
emitted equations compared with the CasADi step functions.
"""

from __future__ import annotations

import math
import zlib

import numpy as np
import pytest

from design.parameters import AXES, load_parameters, parameters_from_dict
from generated import istr as gistr
from generated import mrac_dr as gdr
from generated import mrac_fsf as gfsf
from generated import mrac_of as gof
from generated import proportional as gprop
from generated import specs as gspecs
from continuous_laws import (continuous_loop, control_law, controller, design_with,
                             sampled_controller)
from design.designs import design_for
from sim import plants as P
from sim.engine import signals
from sim.engine import DivergenceError, build_closed_loop, simulate

PARAMS = load_parameters()
DT = 1.0 / PARAMS.simulation.rate_hz
#: The hover state of Eq. 7 (the plant's state and sensor names).
STATES = ("phi", "phi_dot", "theta", "theta_dot", "psi", "psi_dot")


def _fsf_model(params=PARAMS):
    """Textbook reference model of Table II (Eq. 11, 32): bm0 = wn^2, am1 = 2 zeta wn."""
    zeta, wn = gspecs.second_order(params.mrac_fsf.po_pct, params.mrac_fsf.ts_s)
    return wn**2, 2 * zeta * wn, wn**2


def _square(t, scale=(1.0, -1.0, 0.5)):
    w = signals.square_wave(t, amplitude=math.radians(5.0), period=20.0)
    return np.column_stack([s * w for s in scale])


def _ideal_theta(params=PARAMS):
    bm0, am1, am2 = _fsf_model(params)
    return [gfsf.ideal_parameters(inertia, bm0, am1, am2) for inertia in params.plant.inertia]


# ----------------------------------------------------------------------------- design numbers
def test_continuous_reference_model_is_the_textbook_one():
    zeta, wn = gspecs.second_order(20.0, 5.0)
    bm0, am1, am2 = (float(v) for v in gfsf.reference_model_coefficients(zeta, wn))
    assert bm0 == pytest.approx(wn**2, rel=1e-15)
    assert am1 == pytest.approx(2 * zeta * wn, rel=1e-15)
    assert am2 == pytest.approx(wn**2, rel=1e-15)
    # Eq. 11 with Ts = 5 s: zeta wn = 4 / Ts
    assert zeta * wn == pytest.approx(0.8, rel=1e-12)


def test_controllers_sample_at_the_papers_rates_and_name_logs_by_axis():
    for ctrl in (controller(name, PARAMS) for name in ("proportional", "mrac_fsf", "mrac_of",
                                                        "mrac_dr")):
        assert ctrl.dt == pytest.approx(1 / 2000)
        assert all(n.split(".", 1)[0] in AXES for n in ctrl.log_names)
        assert {f"{a}.y_m" for a in AXES} <= set(ctrl.log_names)
    stc = controller("istr", PARAMS)
    assert stc.dt == PARAMS.istr.h_s == 0.5
    for key in ("a1", "a2", "b0", "b1", "eps", "inertia_hat", "y_m"):
        assert f"pitch.{key}" in stc.log_names


# ----------------------------------------------------------------------------- MRAC full state
def test_mrac_fsf_ideal_parameters_continuous_mode_tracks_reference_model_exactly():
    """Eq. 36: with theta = theta0(I_true) fixed, A_c = A_m and B_c = B_m, so e = x - x_m = 0."""
    law = control_law(design_with("mrac_fsf", PARAMS, theta0=_ideal_theta()), adapt=False)
    setup = continuous_loop(law, P.linear_plant(PARAMS.plant.inertia), dt=DT)
    loop = build_closed_loop(setup.plant, setup.controller, plant_dt=DT)
    tr = simulate(loop, x0=setup.x0(np.zeros(6)), duration=30.0, reference=_square)
    for i, axis in enumerate(AXES):
        y = tr.x[:, 2 * i]
        assert np.abs(y).max() > 0.05  # the axis really moves (5 deg steps, overshoot)
        assert np.abs(y - tr.signal(f"{axis}.y_m")).max() < 1e-9
        assert np.abs(tr.x[:, 2 * i + 1] - tr.signal(f"{axis}.state.xm2")).max() < 1e-9


def test_mrac_fsf_ideal_parameters_sampled_mode_error_is_of_order_dt():
    """Sampled at 2 kHz (u held over dt) the error is O(dt): measured 4.9e-5 rad (2.8e-3 deg)
    for the 5 deg square wave, i.e. about |x_dot|max * dt / 2."""
    law = control_law(design_with("mrac_fsf", PARAMS, theta0=_ideal_theta()), adapt=False)
    loop = build_closed_loop(P.linear_plant(PARAMS.plant.inertia), sampled_controller(law),
                             plant_dt=DT)
    tr = simulate(loop, x0=np.zeros(6), duration=12.0, reference=_square)
    err = np.abs(tr.x[:, 0] - tr.signal("pitch.y_m")).max()
    rate = np.abs(tr.x[:, 1]).max()
    assert 1e-7 < err < rate * DT


@pytest.mark.parametrize("psi", ["true", "absorbed"])
def test_mrac_fsf_lyapunov_function_never_increases(psi):
    """Eq. 40-43: V' = -1/2 e^T Q e <= 0 on the linear plant when Psi uses the true 1/I
    ('true'), or when 1/I is absorbed in Gamma ('absorbed', then Gamma_eff = I Gamma)."""
    bm0, am1, am2 = _fsf_model()
    (q11, q12), (_, q22) = PARAMS.mrac_fsf.q
    p = gfsf.lyapunov(am1, am2, q11, q12, q22)
    law = control_law(design_with("mrac_fsf", PARAMS, psi=psi))
    setup = continuous_loop(law, P.linear_plant(PARAMS.plant.inertia), dt=DT)
    loop = build_closed_loop(setup.plant, setup.controller, plant_dt=DT)
    tr = simulate(loop, x0=setup.x0(np.zeros(6)), duration=30.0, reference=_square)
    for i, axis in enumerate(AXES):
        inertia = PARAMS.plant.inertia[i]
        gamma = PARAMS.mrac_fsf.gamma[i] * (inertia if psi == "absorbed" else 1.0)
        e = [tr.x[:, 2 * i] - tr.signal(f"{axis}.state.xm1"),
             tr.x[:, 2 * i + 1] - tr.signal(f"{axis}.state.xm2")]
        theta_err = [tr.signal(f"{axis}.theta{k + 1}") - _ideal_theta()[i][k] for k in range(3)]
        V = gfsf.lyapunov_function(e, theta_err, p, (gamma,) * 3)
        assert np.max(np.diff(V)) < 1e-9 * V[0]
        assert V[-1] < V[0]
    # adaptation is active: pitch starts at I0 = 0.04 and moves toward 0.0552
    i_hat = tr.signal("pitch.inertia_hat")
    assert i_hat[0] == pytest.approx(PARAMS.mrac_fsf.initial_inertia[0])
    assert i_hat[-1] > i_hat[0] + 1e-3


# ----------------------------------------------------------------------------- MRAC output feedback
def test_mrac_of_ideal_parameters_continuous_mode_tracks_reference_model_exactly():
    """Eq. 47-57 with theta(0) = theta0 and b0_hat(0) = 1/I (initial_inertia = Table I): the
    closed loop realizes wn^2 / Am, so e = 0, eps = 0 and nothing adapts."""
    params = parameters_from_dict({"mrac_of": {"initial_inertia": list(PARAMS.plant.inertia)}})
    law = control_law(design_for("mrac_of", params))
    setup = continuous_loop(law, P.linear_plant(params.plant.inertia), dt=DT)
    loop = build_closed_loop(setup.plant, setup.controller, plant_dt=DT)
    tr = simulate(loop, x0=setup.x0(np.zeros(6)), duration=30.0, reference=_square)
    for i, axis in enumerate(AXES):
        y = tr.x[:, 2 * i]
        assert np.abs(y).max() > 0.05
        assert np.abs(y - tr.signal(f"{axis}.y_m")).max() < 1e-9
        assert np.abs(tr.signal(f"{axis}.eps")).max() < 1e-9
        b0 = tr.signal(f"{axis}.b0_hat")
        assert np.abs(b0 - 1 / params.plant.inertia[i]).max() < 1e-9
    # with the paper's I0 = 0.04 the same loop does not follow the model exactly
    setup0 = continuous_loop(control_law(design_for("mrac_of", PARAMS)), P.linear_plant(PARAMS.plant.inertia),
                               dt=DT)
    loop0 = build_closed_loop(setup0.plant, setup0.controller, plant_dt=DT)
    tr0 = simulate(loop0, x0=setup0.x0(np.zeros(6)), duration=5.0, reference=_square)
    assert np.abs(tr0.x[:, 0] - tr0.signal("pitch.y_m")).max() > 1e-4


# ----------------------------------------------------------------------------- indirect STR
def _random_steps(t, seed=1, hold=1.0, max_deg=10.0):
    rng = np.random.default_rng(seed)
    k = np.floor(t / hold + 1e-9).astype(int)
    return np.radians(rng.uniform(-max_deg, max_deg, size=(k.max() + 1, 3))[k])


def _run_istr(params, *, design="cancel", duration=60.0, reference=_random_steps):
    ctrl = controller("istr", params.with_controller("istr", design=design))
    loop = build_closed_loop(P.linear_plant(params.plant.inertia), ctrl,
                             plant_dt=params.scenario("istr_linear").plant_dt_s)
    return simulate(loop, x0=np.zeros(6), duration=duration, reference=reference), loop


@pytest.mark.parametrize("design", ["cancel", "nocancel"])
def test_istr_rls_recovers_the_sampled_double_integrator(design):
    """On the linear plant the ZOH model (Eq. 20-21) is exact: RLS with forgetting 1 and a
    diffuse prior recovers a1 = -2, a2 = 1, b0 = b1 = h^2 / (2 I)."""
    params = parameters_from_dict({"istr": {"forgetting": 1.0, "p0": 1e10}})
    tr, _ = _run_istr(params, design=design)
    for i, axis in enumerate(AXES):
        inertia = params.plant.inertia[i]
        est = np.array([tr.signal(f"{axis}.{k}")[-1] for k in ("a1", "a2", "b0", "b1")])
        b = params.istr.h_s**2 / (2 * inertia)
        np.testing.assert_allclose(est, [-2.0, 1.0, b, b], rtol=1e-6, atol=1e-6)
        assert tr.signal(f"{axis}.inertia_hat")[-1] == pytest.approx(inertia, rel=1e-6)
        assert np.abs(tr.signal(f"{axis}.eps")[-1000:]).max() < 1e-9


def test_istr_rls_equals_batch_regularized_least_squares():
    """With forgetting 1, RLS from (theta0, p0 I) is the minimizer of
    sum eps^2 + (theta - theta0)^T (p0 I)^-1 (theta - theta0) (paper's P0 = 100 I)."""
    params = parameters_from_dict({"istr": {"forgetting": 1.0}})
    tr, loop = _run_istr(params, duration=40.0)
    M = loop.steps_per_period
    for i, axis in enumerate(AXES):
        y, u = tr.x[::M, 2 * i], tr.u[::M, i]
        phi = np.column_stack([-np.r_[0.0, y[:-1]], -np.r_[0.0, 0.0, y[:-2]],
                               np.r_[0.0, u[:-1]], np.r_[0.0, 0.0, u[:-2]]])
        p0, theta0 = params.istr.p0, np.array(params.istr.theta0[i])
        batch = np.linalg.solve(phi.T @ phi + np.eye(4) / p0, phi.T @ y + theta0 / p0)
        est = np.array([tr.signal(f"{axis}.{k}")[-1] for k in ("a1", "a2", "b0", "b1")])
        np.testing.assert_allclose(est, batch, rtol=1e-10, atol=1e-12)


@pytest.mark.parametrize("design", ["cancel", "nocancel"])
def test_istr_with_true_parameters_follows_the_discrete_model_at_the_samples(design):
    """theta(0) = Eq. 21 at Table I: eps = 0 (exact ZOH model), the RST design of Eq. 24-29
    gives B T / (A R + B S) = Bm / Am, so y(t_k) = y_m(t_k)."""
    ideal = [list(gistr.ideal_parameters(inertia, PARAMS.istr.h_s))
             for inertia in PARAMS.plant.inertia]
    params = parameters_from_dict({"istr": {"theta0": ideal}})
    tr, loop = _run_istr(params, design=design, duration=40.0,
                         reference=lambda t: _square(t, (1.0, 1.0, 1.0)))
    M = loop.steps_per_period
    for i, axis in enumerate(AXES):
        y, ym = tr.x[::M, 2 * i], tr.signal(f"{axis}.y_m")[::M]
        assert np.abs(ym).max() > 0.05
        np.testing.assert_allclose(y, ym, atol=1e-12)
        np.testing.assert_allclose(tr.signal(f"{axis}.b0")[-1], ideal[i][2], rtol=1e-12)


def test_istr_cancelling_design_puts_a_controller_pole_at_minus_one():
    """erratum E5: R = q + b1/b0 -> q + 1; u alternates sign nearly every sample, unlike the
    non-cancelling design."""
    fractions = {}
    for design in ("cancel", "nocancel"):
        tr, loop = _run_istr(PARAMS, design=design, duration=40.0,
                             reference=lambda t: _square(t, (1.0, 1.0, 1.0)))
        u = tr.u[::loop.steps_per_period, 0]
        fractions[design] = np.mean(np.sign(u[1:]) != np.sign(u[:-1]))
        if design == "cancel":
            assert tr.signal("pitch.r1")[-1] == pytest.approx(1.0, abs=0.02)
    assert fractions["cancel"] > 0.8
    assert fractions["nocancel"] < 0.5


# ----------------------------------------------------------------------------- disturbance
@pytest.mark.parametrize("form, tol", [("vector", 1e-6), ("btpe", 1e-3)])
def test_mrac_dr_estimate_converges_to_the_applied_step(form, tol):
    params = parameters_from_dict({
        "reference": {"amplitude_deg": 0.0},
        "mrac_dr": {"form": form},
        "scenario": {"mrac_dr": {"disturbance": {"axis": "roll", "torque_nm": 0.5,
                                                 "time_s": 1.0}}}})
    ctrl = controller("mrac_dr", params)
    loop = build_closed_loop(P.linear_plant(params.plant.inertia), ctrl, plant_dt=DT)
    dist = lambda t: signals.step(t, t0=1.0, value=[0.0, 0.5, -0.2])  # noqa: E731
    tr = simulate(loop, x0=np.zeros(6), duration=30.0, reference=0.0, disturbance=dist)
    d_hat = np.array([tr.signal(f"{a}.d_hat")[-1] for a in AXES])
    np.testing.assert_allclose(d_hat, [0.0, 0.5, -0.2], atol=tol)
    # and the applied (filtered) torque cancels it
    np.testing.assert_allclose(tr.u[-1], [0.0, -0.5, 0.2], atol=tol)


# ----------------------------------------------------------------------------- plants
def _run_fsf(plant, amplitude_deg, inertia=None, duration=5.0):
    params = PARAMS if inertia is None else parameters_from_dict({"plant": {"inertia": inertia}})
    loop = build_closed_loop(plant(params.plant.inertia), controller("mrac_fsf", params), plant_dt=DT)
    ref = lambda t: _square(t) * amplitude_deg / 5.0  # noqa: E731
    return simulate(loop, x0=np.zeros(6), duration=duration, reference=ref).x


def test_linear_and_nonlinear_plants_agree_for_small_angles():
    rel = {}
    for amp in (0.01, 0.1):
        lin, nl = _run_fsf(P.linear_plant, amp), _run_fsf(P.nonlinear_plant, amp)
        y_lin, y_nl = lin[:, [0, 2, 4]], nl[:, [0, 2, 4]]
        rel[amp] = np.abs(y_lin - y_nl).max(0) / np.abs(y_lin).max(0)
        # yaw: coupling factor (I_x - I_y) / I_z vanishes for Table I (I_x = I_y)
        assert np.abs(y_lin[:, 2] - y_nl[:, 2]).max() <= 1e-14 * np.abs(y_lin[:, 2]).max()
    assert np.all(rel[0.01][:2] < 1e-4)
    assert np.all(rel[0.01][:2] > 0)  # the gyroscopic terms are really there
    # the coupling is quadratic in the rates: the relative difference scales with amplitude
    np.testing.assert_allclose(rel[0.1][:2] / rel[0.01][:2], 10.0, rtol=0.05)


def test_yaw_coupling_appears_when_inertias_differ():
    inertia = [0.05, 0.06, 0.11]
    lin = _run_fsf(P.linear_plant, 1.0, inertia)
    nl = _run_fsf(P.nonlinear_plant, 1.0, inertia)
    assert np.abs(lin[:, 4] - nl[:, 4]).max() > 1e-8


def test_plant_rhs_is_the_emitted_model():
    rng = np.random.default_rng(3)
    x, u, d = rng.normal(size=6), rng.normal(size=3), rng.normal(size=3)
    inertia = (0.0552, 0.0552, 0.1104)
    plant = P.nonlinear_plant(inertia)
    assert plant.state_names == STATES
    assert plant.parameter_names == ("inertia[0]", "inertia[1]", "inertia[2]")
    np.testing.assert_array_equal(plant.p0, inertia)
    nl = np.asarray(plant.rhs(x, u, d, plant.p0)).ravel()
    # Eq. 6 written out (independent of the generated code)
    phi_d, th_d, psi_d = x[1], x[3], x[5]
    Ix, Iy, Iz = inertia
    expected = [phi_d, ((Iy - Iz) * th_d * psi_d + u[0] + d[0]) / Ix,
                th_d, ((Iz - Ix) * phi_d * psi_d + u[1] + d[1]) / Iy,
                psi_d, ((Ix - Iy) * phi_d * th_d + u[2] + d[2]) / Iz]
    np.testing.assert_allclose(nl, expected, rtol=1e-13)
    lin_plant = P.linear_plant(inertia)
    lin = np.asarray(lin_plant.rhs(x, u, d, lin_plant.p0)).ravel()
    np.testing.assert_allclose(lin, [phi_d, (u[0] + d[0]) / Ix, th_d, (u[1] + d[1]) / Iy,
                                     psi_d, (u[2] + d[2]) / Iz], rtol=1e-13)


def test_plant_inertia_is_validated():
    with pytest.raises(ValueError, match=r"^inertia:"):
        P.nonlinear_plant([0.05, -1.0, 0.1])
    with pytest.raises(ValueError, match=r"^inertia:"):
        P.linear_plant([0.05, 0.1])
    with pytest.raises(ValueError, match=r"^plant:"):
        P.plant_setup("quadratic", inertia=[1, 1, 1])


# ----------------------------------------------------------------------------- float composition
def _rk4(f, z, dt):
    k1 = f(z)
    k2 = f(z + dt / 2 * k1)
    k3 = f(z + dt / 2 * k2)
    k4 = f(z + dt * k3)
    return z + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)


def _fsf_axis_rhs(i, x, uc, psi, bm0, am1, am2, p):
    gamma = (PARAMS.mrac_fsf.gamma[i],) * 3

    def f(z):
        theta, xm = z[:3], z[3:5]
        used = {"estimate": theta[0] / bm0, "absorbed": 1.0}[psi]
        return np.array(list(gfsf.adaptation_rhs(theta, x, xm, uc, p, gamma, used))
                        + list(gfsf.reference_model_rhs(xm, uc, bm0, am1, am2)))
    return f


def _float_proportional(z, meas, ref):
    pr = PARAMS.proportional
    zeta, wn = gspecs.second_order(pr.po_pct, pr.ts_s)
    u, logs = [], {}
    for i, a in enumerate(AXES):
        k1, k2, n = gprop.gains(pr.design_inertia[i], zeta, wn)
        u.append(gprop.control(meas[2 * i], meas[2 * i + 1], ref[i], k1, k2, n))
        logs[f"{a}.y_m"] = ref[i]
    return np.zeros(0), np.array(u), logs


def _float_fsf(psi):
    def run(z, meas, ref):
        bm0, am1, am2 = _fsf_model()
        (q11, q12), (_, q22) = PARAMS.mrac_fsf.q
        p = gfsf.lyapunov(am1, am2, q11, q12, q22)
        zn, u, logs = [], [], {}
        for i, a in enumerate(AXES):
            zi = z[5 * i:5 * i + 5]
            x = (meas[2 * i], meas[2 * i + 1])
            u.append(gfsf.control(zi[:3], x, ref[i]))
            zn.append(_rk4(_fsf_axis_rhs(i, x, ref[i], psi, bm0, am1, am2, p), zi, DT))
            logs[f"{a}.y_m"] = zi[3]
            logs[f"{a}.theta2"] = zi[1]
            logs[f"{a}.inertia_hat"] = zi[0] / bm0
        return np.concatenate(zn), np.array(u), logs
    return run


def _float_dr(form):
    def run(z, meas, ref):
        bm0, am1, am2 = _fsf_model()
        (q11, q12), (_, q22) = PARAMS.mrac_fsf.q
        p = gfsf.lyapunov(am1, am2, q11, q12, q22)
        alpha = math.exp(-2 * math.pi * PARAMS.mrac_dr.cutoff_hz * DT)
        zn, u, logs = [], [], {}
        for i, a in enumerate(AXES):
            zi = z[7 * i:7 * i + 7]
            x = (meas[2 * i], meas[2 * i + 1])
            f_fsf = _fsf_axis_rhs(i, x, ref[i], "estimate", bm0, am1, am2, p)
            gd = PARAMS.mrac_dr.gamma_d[i]

            def f(zc):
                e = (x[0] - zc[3], x[1] - zc[4])
                if form == "vector":
                    dd = gdr.disturbance_rhs(e, gd)
                else:
                    dd = gdr.disturbance_rhs_btpe(e, p[1], p[2], zc[0] / bm0, gd[0])
                return np.append(f_fsf(zc[:5]), dd)

            u_mrac = gfsf.control(zi[:3], x, ref[i])
            uf = gdr.lowpass_step(zi[6], gdr.applied_input(u_mrac, zi[5]), alpha)
            zn += [_rk4(f, zi[:6], DT), [uf]]
            u.append(uf)
            logs[f"{a}.u_mrac"] = u_mrac
            logs[f"{a}.d_hat"] = zi[5]
        return np.concatenate(zn), np.array(u), logs
    return run


def _float_of(wiring):
    def run(z, meas, ref):
        m = PARAMS.mrac_of
        zeta, wn = gspecs.second_order(m.po_pct, m.ts_s)
        gain = 1.0 if wiring == "paper" else wn**2
        zn, u, logs = [], [], {}
        for i, a in enumerate(AXES):
            zi = z[17 * i:17 * i + 17]
            y, uc, a0 = meas[2 * i], ref[i], m.a0[i]
            wu, wy, wuc, th = zi[0:3], zi[3:6], zi[6:9], zi[12:17]
            ui = gof.control(th, wu, wy, wuc, y, uc, a0, zeta, wn, gain)

            def f(zz):
                wu, wy, wuc, xm, b0h, th = zz[0:3], zz[3:6], zz[6:9], zz[9:11], zz[11], zz[12:17]
                eta, eps = gof.augmented_error(th, b0h, wu, wy, wuc, y, xm[0], a0, gain)
                phi = gof.regressor(wu, wy, wuc, gain)
                return np.array(list(gof.filter_rhs(wu, ui, a0, zeta, wn))
                                + list(gof.filter_rhs(wy, y, a0, zeta, wn))
                                + list(gof.filter_rhs(wuc, uc, a0, zeta, wn))
                                + list(gof.reference_model_rhs(xm, uc, zeta, wn))
                                + list(gof.adaptation_rhs(th, b0h, phi, eta, eps, m.gamma1[i],
                                                          m.gamma2[i])))

            zn.append(_rk4(f, zi, DT))
            u.append(ui)
            eta, eps = gof.augmented_error(th, zi[11], wu, wy, wuc, y, zi[9], a0, gain)
            logs.update({f"{a}.eps": eps, f"{a}.inertia_hat": 1 / zi[11], f"{a}.y_m": zi[9]})
        return np.concatenate(zn), np.array(u), logs
    return run


def _float_istr(design):
    def run(z, meas, ref):
        s = PARAMS.istr
        # Eq. 22-23 by hand: poles exp(s_i h) of s^2 + 2 zeta omega s + omega^2
        wd = s.omega * math.sqrt(1 - s.zeta**2)
        am1 = -2 * math.exp(-s.zeta * s.omega * s.h_s) * math.cos(wd * s.h_s)
        am2 = math.exp(-2 * s.zeta * s.omega * s.h_s)
        bm0 = 1 + am1 + am2
        zn, u, logs = [], [], {}
        for i, a in enumerate(AXES):
            zi = z[22 * i:22 * i + 22]
            theta, p = zi[0:4], zi[4:14]
            y1, y2, u1, u2, uc1, uc2, ym1, ym2 = zi[14:22]
            y, uc = meas[2 * i], ref[i]
            th, pn, eps = gistr.rls_update(theta, p, gistr.regressor(y1, y2, u1, u2), y,
                                           s.forgetting)
            if design == "cancel":
                rst = gistr.rst_cancel(*th, am1, am2, bm0)
                ym = -am1 * ym1 - am2 * ym2 + bm0 * uc1
            else:
                rst = gistr.rst_nocancel(*th, am1, am2, s.observer_pole)
                # Bm = beta (q + 1) (process zero of Eq. 20 kept), beta B(1) = Am(1)
                ym = -am1 * ym1 - am2 * ym2 + bm0 / 2 * (uc1 + uc2)
            ui = gistr.control(*rst, y, y1, uc, uc1, u1)
            zn.append(np.array(list(th) + list(pn) + [y, y1, ui, u1, uc, uc1, ym, ym1]))
            u.append(ui)
            logs.update({f"{a}.y_m": ym, f"{a}.eps": eps, f"{a}.b0": th[2],
                         f"{a}.inertia_hat": s.h_s**2 / (2 * th[2])})
        return np.concatenate(zn), np.array(u), logs
    return run


def _random_state(ctrl, rng):
    z = np.array(ctrl.z0, dtype=float)
    z = z * (1 + 0.2 * rng.normal(size=z.size)) + 0.01 * rng.normal(size=z.size)
    if ctrl.name.startswith("istr"):
        for i in range(3):  # a random SPD covariance, upper triangle row-major
            A = rng.normal(size=(4, 4))
            Pm = A @ A.T + 0.5 * np.eye(4)
            z[22 * i + 4:22 * i + 14] = Pm[np.triu_indices(4)]
    return z


CASES = [
    ("proportional", lambda: controller("proportional", PARAMS), _float_proportional),
    ("mrac_fsf-estimate", lambda: controller("mrac_fsf", PARAMS, psi="estimate"), _float_fsf("estimate")),
    ("mrac_fsf-absorbed", lambda: controller("mrac_fsf", PARAMS, psi="absorbed"), _float_fsf("absorbed")),
    ("mrac_of-paper", lambda: controller("mrac_of", PARAMS.with_controller("mrac_of", wiring="paper")), _float_of("paper")),
    ("mrac_of-authors", lambda: controller("mrac_of", PARAMS.with_controller("mrac_of", wiring="authors")), _float_of("authors")),
    ("mrac_dr-vector", lambda: controller("mrac_dr", PARAMS, form="vector"), _float_dr("vector")),
    ("mrac_dr-btpe", lambda: controller("mrac_dr", PARAMS, form="btpe"), _float_dr("btpe")),
    ("istr-cancel", lambda: controller("istr", PARAMS.with_controller("istr", design="cancel")), _float_istr("cancel")),
    ("istr-nocancel", lambda: controller("istr", PARAMS.with_controller("istr", design="nocancel")), _float_istr("nocancel")),
]


@pytest.mark.parametrize("case, build, oracle", CASES, ids=[c[0] for c in CASES])
def test_casadi_step_equals_float_composition_of_the_emitted_equations(case, build, oracle):
    ctrl = build()
    rng = np.random.default_rng(zlib.crc32(case.encode()))
    for _ in range(3):
        z = _random_state(ctrl, rng)
        x = 0.1 * rng.normal(size=6)           # the plant state (Eq. 7 order)
        ref = 0.1 * rng.normal(size=3)
        # the controller reads its measurements by name (MRAC-OF and the STR: angles only)
        meas = [x[STATES.index(n)] for n in ctrl.measurement_names]
        z_next, u, log = (np.asarray(v, dtype=float).ravel()
                          for v in ctrl.step(z, meas, ref, ctrl.p0))
        z_exp, u_exp, log_exp = oracle(z, x, ref)
        np.testing.assert_allclose(z_next, z_exp, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(u, u_exp, rtol=1e-12, atol=1e-12)
        for name, value in log_exp.items():
            got = log[ctrl.log_names.index(name)]
            np.testing.assert_allclose(got, value, rtol=1e-12, atol=1e-12, err_msg=name)


# ----------------------------------------------------------------------------- divergence
def test_unstable_mrac_raises_divergence_error_naming_time_signal_axis():
    """Negative effective gain on pitch only (theta2 < 0: positive position feedback)."""
    theta = [list(t) for t in _ideal_theta()]
    theta[0][1] = -0.5
    ctrl = controller("mrac_fsf", PARAMS, theta0=theta, options={"adapt": False})
    loop = build_closed_loop(P.nonlinear_plant(PARAMS.plant.inertia), ctrl, plant_dt=DT)
    with pytest.raises(DivergenceError) as info:
        simulate(loop, x0=np.zeros(6), duration=10.0, reference=_square,
                 limits={"phi": math.radians(360.0)})
    err = info.value
    assert err.signal == "phi" and err.axis == "pitch"
    assert 0.5 < err.time < 10.0
    assert "phi" in str(err) and "pitch" in str(err) and f"{err.time:.3f}" in str(err)


def test_enormous_adaptation_gain_diverges():
    params = parameters_from_dict({"mrac_fsf": {"gamma": [1e9, 5.0, 10.0]}})
    loop = build_closed_loop(P.nonlinear_plant(params.plant.inertia), controller("mrac_fsf", params),
                             plant_dt=DT)
    with pytest.raises(DivergenceError) as info:
        simulate(loop, x0=np.zeros(6), duration=5.0, reference=_square,
                 limits={"phi": math.radians(3600.0), "u": 1e4})
    assert info.value.axis == "pitch"


# ----------------------------------------------------------------------------- option checks
def test_the_one_way_in_validates_choices_and_options():
    """build_controller on a design: structural choices are checked by the law (psi, form),
    parameter-file choices by the schema (istr.design, mrac_of.wiring), changed numbers by
    Design.replace (shape), law options by build_controller (name and type)."""
    from design.parameters import ConfigError
    from sim.controllers import build_controller

    with pytest.raises(ValueError, match=r"^psi:"):
        controller("mrac_fsf", PARAMS, psi="guess")
    with pytest.raises(ValueError, match=r"^form:"):
        controller("mrac_dr", PARAMS, form="matrix")
    with pytest.raises(ConfigError, match=r"istr\.design"):
        parameters_from_dict({"istr": {"design": "bogus"}})
    with pytest.raises(ConfigError, match=r"mrac_of\.wiring"):
        parameters_from_dict({"mrac_of": {"wiring": "spaghetti"}})
    with pytest.raises(ValueError, match=r"^theta0: expected the shape"):
        design_for("mrac_fsf", PARAMS).replace(theta0=(1.0, 2.0))
    with pytest.raises(TypeError, match=r"^params:"):
        design_for("proportional", {"plant": {}})
    with pytest.raises(TypeError, match=r"^adapt: expected bool"):
        build_controller(design_for("mrac_fsf", PARAMS), adapt="yes")
    with pytest.raises(TypeError, match=r"^options: 'proportional' takes no options"):
        build_controller(design_for("proportional", PARAMS), adapt=False)
