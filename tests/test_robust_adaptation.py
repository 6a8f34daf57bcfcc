"""Robust adaptive laws (derive/robust_adaptation.py, generated/robust_adaptation.py, the laws of
sim/controllers) against independent oracles: Lyapunov derivatives in closed form, the analytic
steady state of sigma-modification for a constant regressor (SciPy's ODE solver), projection
invariance of the inertia estimate (Hypothesis on gains and bounds), equality with the paper's
law inside the bounds and above the dead zone, dead-zone freezing, the RLS trace bound and resetting
against the unguarded RLS of Eq. 62, and the drift scenarios' directions."""

from __future__ import annotations

import math

import numpy as np
import pytest
import sympy as sp
from hypothesis import given, settings
from hypothesis import strategies as st

from derive.robust_adaptation import (box_projection, discrete_box_projection, rls_guards,
                                      robust_mrac)
from design.designs import design_for
from design.parameters import ConfigError, load_parameters, parameters_from_dict
from sim.controllers import build_controller


def _params(**sections):
    return parameters_from_dict(sections, source="test")


def _fsf(robust="none", **keys):
    return design_for("mrac_fsf", _params(mrac_fsf=dict(robust=robust, **keys)))


# ----------------------------------------------------------------------------- derive
def test_lyapunov_derivatives_of_the_leakage_laws():
    r = robust_mrac(Q=sp.eye(2))
    m = r.base
    half = sp.Rational(1, 2) * (m.e_sym.T * m.Q * m.e_sym)[0, 0]
    theta = m.theta_tilde + m.theta_ideal
    leak = (m.theta_tilde.T * (theta - r.theta_bar))[0, 0]
    # Ioannou & Sun Sec. 8.5.2: V' = -1/2 e^T Q e - sigma theta~^T (theta - theta_bar)
    assert sp.simplify(r.Vdot_sigma - (-half - r.sigma * leak)) == 0
    assert sp.simplify(r.Vdot_emod - (-half - r.nu * r.e_norm * leak)) == 0
    # dead zone: the nominal V' above it, the unadapted error term below it
    assert sp.simplify(r.Vdot_deadzone.subs(r.chi, 1) + half) == 0
    assert sp.simplify(r.Vdot_projection.subs(r.chi, 0) + half) == 0


def test_projection_never_increases_v_and_stops_the_bound():
    r = robust_mrac(Q=sp.eye(2))
    m, pr = r.base, r.projection
    extra = sp.lambdify(list(sp.ordered((r.Vdot_projection - r.Vdot_projection.subs(r.chi, 0))
                                        .free_symbols)),
                        r.Vdot_projection - r.Vdot_projection.subs(r.chi, 0))
    names = [s.name for s in sp.ordered((r.Vdot_projection - r.Vdot_projection.subs(r.chi, 0))
                                        .free_symbols)]
    rng = np.random.default_rng(0)
    for _ in range(200):
        lo, hi = sorted(rng.uniform(0.05, 1.0, 2))
        th1 = hi if rng.random() < 0.5 else lo            # on a bound
        ideal1 = rng.uniform(lo, hi)                      # theta* admissible
        v = dict(chi=1.0, I_x=rng.uniform(0.02, 0.7), a_m1=rng.uniform(0.5, 3),
                 a_m2=rng.uniform(0.5, 3), b_m0=rng.uniform(0.5, 3), e_1=rng.normal(),
                 e_2=rng.normal(), u_c=rng.normal(), gamma_1=rng.uniform(0.1, 10))
        v["theta_tilde_1"] = th1 - ideal1
        # y1 = -(Psi^T P e)_1 with P of Q = I: only when it points out does chi = 1
        P = sp.lambdify([m.am1, m.am2], m.P)(v["a_m1"], v["a_m2"])
        y1 = -(v["u_c"] / v["I_x"]) * (P[0][1] * v["e_1"] + P[1][1] * v["e_2"])
        if (2 * th1 - lo - hi) * v["gamma_1"] * y1 <= 0:
            continue
        assert extra(*[v[n] for n in names]) <= 1e-12
    # on the boundary the projected theta1 rate is zero, the others unchanged
    assert pr.rate_boundary[0] == 0
    assert sp.simplify(pr.rate_boundary[1:, 0] - pr.rate_nominal[1:, 0]) == sp.zeros(2, 1)


def test_projection_of_a_general_gain_keeps_g_constant():
    y = sp.Matrix(sp.symbols("y1:4"))
    th = sp.Matrix(sp.symbols("t1:4"))
    G = sp.Matrix([[2, 1, 0], [1, 3, 0], [0, 0, 1]])
    pr = box_projection(y, th, G, 1, 2)
    # d g / dt = grad^T theta' = 0 on the boundary (Ioannou & Sun Sec. 4.4)
    assert sp.simplify((pr.grad.T * pr.rate_boundary)[0, 0]) == 0


def test_discrete_projection_is_the_clamp():
    v, b, a = sp.symbols("v b a")
    expr = discrete_box_projection(v, 1, 2, b, a)
    f = sp.lambdify([v, b, a], expr)
    for x in (-3.0, 0.5, 1.0, 1.7, 2.0, 5.0):
        assert f(x, float(x < 1), float(x > 2)) == min(max(x, 1.0), 2.0)


def test_trace_bound_and_reset_in_closed_form():
    g = rls_guards()
    Pb = g.P_bounded.subs(g.chi, 1)
    assert sp.simplify(Pb.trace() - g.trace_max) == 0
    assert g.P_reset.subs(g.chi, 1) == g.p_reset * sp.eye(4)
    assert g.P_bounded.subs(g.chi, 0) == g.P and g.P_reset.subs(g.chi, 0) == g.P


# ----------------------------------------------------------------------------- sigma steady state
def test_sigma_modification_steady_state_for_a_constant_regressor():
    from scipy.integrate import solve_ivp

    from sim.controllers.mrac_fsf import pieces

    d = _fsf("sigma", sigma=[0.3, 0.3, 0.3], psi="absorbed")["pitch"]
    rhs, *_ = pieces(d)
    x, xm, uc = [0.02, -0.01], [0.015, 0.004], 0.05
    meas = {"angle": x[0], "rate": x[1]}

    def f(_t, th):
        return [float(v) for v in rhs(list(th), xm, meas, uc)[:3]]

    sol = solve_ivp(f, (0.0, 60.0), list(d.theta0), rtol=1e-10, atol=1e-12)
    # oracle: theta' = -Gamma Psi^T P e - sigma Gamma (theta - theta_bar) = 0
    P = np.array(d.P)
    Psi = np.array([[0.0, 0.0, 0.0], [uc, -x[0], -x[1]]])      # psi = 'absorbed': 1/I -> 1
    e = np.subtract(x, xm)
    want = np.array(d.theta0) - Psi.T @ P @ e / d.sigma
    assert sol.y[:, -1] == pytest.approx(want, rel=1e-7, abs=1e-10)


# ----------------------------------------------------------------------------- sampled laws
_CTRL = {}


def _controller(robust):
    if robust not in _CTRL:
        _CTRL[robust] = build_controller(_fsf(robust))
    return _CTRL[robust]


def _p(ctrl, **values):
    names = ctrl.parameter_names
    p = np.array(ctrl.p0, dtype=float)
    for key, v in values.items():
        for ax in ("pitch", "roll", "yaw"):
            idx = names.index(f"{ax}.{key}")
            p[idx] = v
    return p


def _step(ctrl, z, meas, ref, p):
    zn, u, _ = ctrl.step(z, meas, ref, p)
    return np.asarray(zn).ravel(), float(np.asarray(u).ravel()[0])


@settings(max_examples=25, deadline=None)
@given(gamma=st.floats(1.0, 500.0), lo=st.floats(0.01, 0.06), width=st.floats(0.005, 0.2),
       seed=st.integers(0, 2**31 - 1))
def test_projection_keeps_the_inertia_estimate_in_its_bounds(gamma, lo, width, seed):
    ctrl = _controller("projection")
    bm0 = _fsf()["pitch"].bm0
    hi = lo + width
    p = _p(ctrl, **{"Gamma[0]": gamma, "Gamma[1]": gamma, "Gamma[2]": gamma,
                    "theta1_bounds[0]": bm0 * lo, "theta1_bounds[1]": bm0 * hi})
    rng = np.random.default_rng(seed)
    z = np.array(ctrl.z0, dtype=float)
    for k in range(3):
        z[5 * k] = bm0 * rng.uniform(lo, hi)
    for _ in range(300):
        meas = rng.normal(0.0, 0.5, 6)
        z, _ = _step(ctrl, z, meas, rng.normal(0.0, 0.5, 3), p)
        th1 = z[0::5]
        assert np.all(th1 >= bm0 * lo) and np.all(th1 <= bm0 * hi)
        ih = th1 / bm0
        assert np.all(ih >= lo * (1 - 1e-12)) and np.all(ih <= hi * (1 + 1e-12))


@pytest.mark.parametrize("robust", ["projection", "deadzone"])
def test_inside_the_bounds_and_above_the_dead_zone_the_law_is_the_papers(robust):
    ctrl, ref_ctrl = _controller(robust), _controller("none")
    bm0 = _fsf()["pitch"].bm0
    p = _p(ctrl, deadzone=1e-4, **{"theta1_bounds[0]": bm0 * 0.01,
                                   "theta1_bounds[1]": bm0 * 10.0})
    p_ref = np.array(ref_ctrl.p0, dtype=float)
    rng = np.random.default_rng(3)
    z = np.array(ctrl.z0, dtype=float)
    for k in range(3):
        z[5 * k:5 * k + 5] = [bm0 * 0.05, 0.1, 0.1, 0.0, 0.0]
    for _ in range(50):
        meas, ref = rng.normal(0.0, 0.2, 6), rng.normal(0.0, 0.2, 3)
        assert np.all(np.hypot(meas[0::2] - z[3::5], meas[1::2] - z[4::5]) > 1e-4)
        zn, u = _step(ctrl, z, meas, ref, p)
        zr, ur = _step(ref_ctrl, z, meas, ref, p_ref)
        assert np.array_equal(zn, zr) and u == ur     # bit for bit
        z = zn


def test_dead_zone_freezes_the_estimates_below_the_threshold():
    ctrl, ref_ctrl = _controller("deadzone"), _controller("none")
    e0 = math.radians(1.5)
    rng = np.random.default_rng(4)
    z = np.array(ctrl.z0, dtype=float)
    for k in range(3):
        z[5 * k:5 * k + 5] = [0.1, 0.2, 0.3, 0.05, -0.02]
    for _ in range(20):
        r, ang = rng.uniform(0.0, 0.99 * e0), rng.uniform(0, 2 * np.pi)
        meas = np.tile([0.05 + r * np.cos(ang), -0.02 + r * np.sin(ang)], 3)
        ref = rng.normal(0.0, 0.2, 3)
        zn, _ = _step(ctrl, z, meas, ref, np.array(ctrl.p0))
        zr, _ = _step(ref_ctrl, z, meas, ref, np.array(ref_ctrl.p0))
        for k in range(3):
            assert np.array_equal(zn[5 * k:5 * k + 3], z[5 * k:5 * k + 3])   # frozen
            assert np.array_equal(zn[5 * k + 3:5 * k + 5], zr[5 * k + 3:5 * k + 5])
        assert not np.array_equal(zr[0:3], z[0:3])                         # the paper's moves


# ----------------------------------------------------------------------------- RLS guards
@pytest.mark.parametrize("robust", ["trace", "reset"])
def test_rls_trace_bound_and_reset_against_the_unguarded_rls(robust):
    keys = ({"trace_max": 410.0, "trace_min": 1.0} if robust == "trace"
            else {"trace_max": 1e4, "trace_min": 420.0})
    d = design_for("istr", _params(istr={"robust": robust, **keys}))
    ctrl = build_controller(d)
    plain = build_controller(design_for("istr", _params(istr={"robust": "none", **keys})))
    a = d["pitch"]
    rng = np.random.default_rng(5)
    z = np.array(ctrl.z0, dtype=float)
    iu = np.triu_indices(4)
    for k in range(3):
        z[22 * k:22 * k + 4] = a.theta0
        z[22 * k + 4:22 * k + 14] = (a.p0 * np.eye(4))[iu]
    acted = 0
    for _ in range(60):
        zprev = z.copy()
        meas = rng.normal(0.0, 0.05, 3)
        z, _ = _step(ctrl, zprev, meas, np.zeros(3), np.array(ctrl.p0))
        zp, _ = _step(plain, zprev, meas, np.zeros(3), np.array(plain.p0))
        tr = zp[4] + zp[8] + zp[11] + zp[13]
        if robust == "trace" and tr > a.trace_max:
            want, acted = zp[4:14] * (a.trace_max / tr), acted + 1
        elif robust == "reset" and tr < a.trace_min:
            want, acted = (a.p0 * np.eye(4))[iu], acted + 1
        else:
            want = zp[4:14]
        assert z[4:14] == pytest.approx(want, rel=1e-12, abs=1e-12)
        assert np.array_equal(z[0:4], zp[0:4])          # the estimates are Eq. 62's
        if robust == "trace":
            assert z[4] + z[8] + z[11] + z[13] <= a.trace_max * (1 + 1e-12)
    assert acted > 0


# ----------------------------------------------------------------------------- configuration
def test_robust_keys_are_validated():
    with pytest.raises(ConfigError) as exc:
        _params(mrac_fsf={"robust": "leaky"})
    assert any(p.startswith("mrac_fsf.robust: must be one of") for p in exc.value.problems)
    with pytest.raises(ConfigError) as exc:
        _params(mrac_dr={"inertia_min": [0.2, 0.02, 0.05]})
    assert any(p.startswith("mrac_dr.inertia_min[0]: must be < mrac_dr.inertia_max[0]")
               for p in exc.value.problems)
    with pytest.raises(ConfigError) as exc:
        _params(istr={"trace_min": 5000.0})
    assert any(p.startswith("istr.trace_min: must be < istr.trace_max") for p in
               exc.value.problems)


def test_cli_rejects_a_bad_robust_law_in_one_line(capsys):
    from sim.commands import hover_sim as cli

    assert cli.main(["run", "drift", "--duration", "1", "--no-figures", "--set",
                     "scenario.drift.design.robust=leaky"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "robust: must be one of" in err[0]


def test_paper_defaults_are_the_papers_laws():
    from design import registry

    p = load_parameters()
    robust = [n for n in registry.CONTROLLER_NAMES if "robust" in registry.design_module(n).SECTION]
    assert {"mrac_fsf", "mrac_of", "mrac_dr", "istr"} <= set(robust)   # the adaptive laws
    for name in robust:
        assert p.controller(name).robust == "none"


# ----------------------------------------------------------------------------- scenarios
def test_mrac_dr_sigma_keeps_the_pitch_inertia_estimate_near_its_true_value():
    from sim.studies.scenarios import run_scenario

    true = load_parameters().plant.inertia[0]
    pure = run_scenario("mrac_dr").metrics()["pitch"]
    sigma = run_scenario("mrac_dr_sigma").metrics()["pitch"]
    assert pure["inertia_estimate_final"] > 1.8 * true         # the paper's law: ~2x
    assert abs(sigma["inertia_estimate_final"] - true) < 0.05 * true
    assert sigma["rms_error_deg"] < pure["rms_error_deg"]


@pytest.mark.slow
def test_drift_pure_law_drifts_and_robust_laws_stay_bounded():
    from sim.studies.scenarios import run_scenario

    true = load_parameters().plant.inertia[0]
    pure = run_scenario("drift").metrics()["pitch"]
    # the paper's law: the estimate and the parameter norm still rise in the second half
    assert pure["inertia_estimate_final"] > 2.5 * true
    assert pure["inertia_estimate_final"] > pure["inertia_estimate_mid"] * 1.03
    assert pure["theta_norm_final"] > pure["theta_norm_mid"] * 1.05
    bounds = load_parameters().controller("mrac_fsf")
    for name in ("drift_sigma", "drift_emod", "drift_projection"):
        m = run_scenario(name).metrics()["pitch"]
        assert abs(m["inertia_estimate_final"] - m["inertia_estimate_mid"]) < 0.01 * true, name
        assert m["inertia_estimate_final"] < pure["inertia_estimate_final"], name
        assert bounds.inertia_min[0] <= m["inertia_estimate_min"], name
        assert m["rms_error_deg"] < 1.1 * pure["rms_error_deg"], name
