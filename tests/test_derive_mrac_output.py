"""Tests of derive.mrac_output (output-feedback MRAC, paper Eq. 44-57)."""

import math

import control
import numpy as np
import pytest
import sympy as sp
from scipy.integrate import solve_ivp

from derive.mrac_output import MRACOutputFeedback, mrac_output_feedback
from derive.symbols import s

I_TRUE = 0.0552


def table3_pitch():
    """Table III (pitch): PO 20 %, Ts 5 s, a0 = 4; b0 = 1/I (computed from the formulas)."""
    ln = math.log(0.2)
    zeta = -ln / math.sqrt(math.pi**2 + ln**2)
    wn = 4.0 / (5.0 * zeta)
    return dict(a0=4, zeta=sp.Float(zeta), wn=sp.Float(wn), b0=sp.Float(1 / I_TRUE))


@pytest.fixture(scope="module")
def paper():
    return mrac_output_feedback()


@pytest.fixture(scope="module")
def authors():
    return mrac_output_feedback(wiring="authors")


@pytest.fixture(scope="module")
def numeric():
    return mrac_output_feedback(**table3_pitch())


def laplace_map(m, U, Y, Uc):
    lap = {m.u_sym: U, m.y_sym: Y, m.uc_sym: Uc}
    for w, V in ((m.w_u, U), (m.w_y, Y), (m.w_uc, Uc)):
        for k in range(3):
            lap[w[k]] = s**k * V / m.P_poly
    return lap


# --------------------------------------------------------------------------- structure
def test_types_and_polynomials(paper):
    assert isinstance(paper, MRACOutputFeedback)
    a0, z, wn = paper.a0, paper.zeta, paper.wn
    assert sp.expand(paper.P1 - (s**2 + 2 * z * wn * s + wn**2)) == 0
    assert sp.expand(paper.P2 - (s + a0)) == 0
    assert sp.expand(paper.P_poly - paper.P1 * paper.P2) == 0
    assert paper.regressor_gain == 1
    assert paper.wiring == "paper"


def test_theta_ideal_contains_eq50(paper):
    a0, z, wn, b0 = paper.a0, paper.zeta, paper.wn, paper.b0
    eq50 = {
        "r1": 2 * z * wn + a0,
        "s0": (2 * z * wn * a0 + wn**2) / b0,
        "s1": a0 * wn**2 / b0,
        "t0": wn**2 / b0,
        "t1": a0 * wn**2 / b0,
    }
    expected = sp.Matrix([eq50["r1"] - a0, eq50["s0"], eq50["s1"], eq50["t0"], eq50["t1"]])
    assert (paper.theta_ideal - expected).applyfunc(sp.cancel) == sp.zeros(5, 1)


def test_filter_realization_is_one_over_P(paper):
    A, B = paper.filter_A, paper.filter_B
    resolvent = (s * sp.eye(3) - A).inv() * B
    for k in range(3):
        assert sp.cancel(resolvent[k] - s**k / paper.P_poly) == 0


def test_filter_realization_numeric_vs_control(numeric):
    A = np.array(numeric.filter_A, dtype=float)
    B = np.array(numeric.filter_B, dtype=float)
    den = [float(c) for c in sp.Poly(numeric.P_poly, s).all_coeffs()]
    ref = control.tf([1.0], den)
    for k in range(3):
        C = np.zeros((1, 3))
        C[0, k] = 1.0
        sys = control.ss(A, B, C, 0)
        w = np.array([0.1, 1.0, 3.0, 10.0])
        num_k = [1.0] + [0.0] * k
        ref_k = control.tf(num_k, den)
        np.testing.assert_allclose(sys(1j * w), ref_k(1j * w), rtol=1e-10)
    assert ref.dcgain() == pytest.approx(1.0 / den[-1])


def test_filter_rhs_matches_companion(paper):
    expected = sp.Matrix.vstack(paper.filter_A * paper.w_u + paper.filter_B * paper.u_sym,
                                paper.filter_A * paper.w_y + paper.filter_B * paper.y_sym,
                                paper.filter_A * paper.w_uc + paper.filter_B * paper.uc_sym)
    assert (paper.filter_rhs - expected).applyfunc(sp.expand) == sp.zeros(9, 1)


def test_phi_and_P1_phi_in_laplace_domain(paper):
    U, Y, Uc = sp.symbols("U Y U_c")
    lap = laplace_map(paper, U, Y, Uc)
    raw = sp.Matrix([U, s * Y, Y, -s * Uc, -Uc])
    assert (paper.phi.xreplace(lap) - raw / paper.P_poly).applyfunc(sp.cancel) == sp.zeros(5, 1)
    assert (paper.P1_phi.xreplace(lap) - raw / paper.P2).applyfunc(sp.cancel) == sp.zeros(5, 1)
    inv = paper.inverse_P1_u.xreplace(lap)
    assert sp.cancel(inv - U / paper.P1) == 0


def test_control_law_is_explicit_eq54(paper):
    assert paper.u_sym not in paper.u.free_symbols
    assert sp.expand(paper.u + (paper.theta.T * paper.P1_phi)[0]) == 0
    # current y and uc enter only through the s*y and s*uc channels (highest derivative)
    assert paper.y_sym in paper.u.free_symbols and paper.uc_sym in paper.u.free_symbols


def test_eta_epsilon_and_laws(paper):
    th = paper.theta
    assert sp.expand(paper.eta + paper.inverse_P1_u + (paper.phi.T * th)[0]) == 0
    assert paper.e_f == paper.y_sym - paper.ym_sym
    assert sp.expand(paper.epsilon - (paper.e_f + paper.b0_hat * paper.eta)) == 0
    assert sp.expand(paper.b0_hat_dot + paper.gamma1 * paper.eta * paper.epsilon) == 0
    assert (paper.theta_dot - paper.gamma2 * paper.phi * paper.epsilon).applyfunc(
        sp.expand) == sp.zeros(5, 1)


def test_eq56_57_are_steepest_descent_of_eps_squared(paper):
    """Sign check: theta' and b0_hat' point down the gradient of eps^2/2 (positive factors)."""
    J = paper.epsilon**2 / 2
    grad_theta = sp.Matrix([sp.diff(J, v) for v in paper.theta])
    assert (paper.theta_dot + paper.gamma2 / paper.b0_hat * grad_theta).applyfunc(
        sp.expand) == sp.zeros(5, 1)
    assert sp.expand(paper.b0_hat_dot + paper.gamma1 * sp.diff(J, paper.b0_hat)) == 0


# --------------------------------------------------------------------------- identities
@pytest.mark.parametrize("fixture", ["paper", "authors"])
def test_residuals_are_zero(fixture, request):
    m = request.getfixturevalue(fixture)
    assert m.error_identity_residual == 0
    assert m.model_matching_residual == 0
    assert m.e_identity_residual == 0
    assert m.epsilon_identity_residual == 0
    assert sp.cancel(m.closed_loop - m.wn**2 / m.P1) == 0


def test_model_matching_independent_check(paper):
    """Recompute u_c -> y from the control law by hand (not from the module's residual)."""
    U, Y, Uc = sp.symbols("U Y U_c")
    lap = laplace_map(paper, U, Y, Uc)
    u_lap = paper.u.xreplace(dict(zip(paper.theta, paper.theta_ideal))).xreplace(lap)
    Ysol = sp.solve([sp.Eq(U, u_lap), sp.Eq(Y, paper.b0 * U / s**2)], [U, Y], dict=True)[0][Y]
    assert sp.cancel(Ysol / Uc - paper.wn**2 / paper.P1) == 0
    # with a wrong theta (r1' = r1, i.e. forgetting - a0) the match fails
    wrong = dict(zip(paper.theta, paper.theta_ideal))
    wrong[paper.theta[0]] = paper.theta_ideal[0] + paper.a0
    u_bad = paper.u.xreplace(wrong).xreplace(lap)
    Ybad = sp.solve([sp.Eq(U, u_bad), sp.Eq(Y, paper.b0 * U / s**2)], [U, Y], dict=True)[0][Y]
    assert sp.cancel(Ybad / Uc - paper.wn**2 / paper.P1) != 0


def test_closed_loop_numeric_rst_vs_control(numeric):
    """Eq. 47-50 with numbers: b0 T / (A R + b0 S) equals wn^2/Am (python-control)."""
    a0 = float(numeric.a0)
    b0 = float(numeric.b0)
    r1p, s0, s1, t0, t1 = [float(v) for v in numeric.theta_ideal]
    R = np.array([1.0, a0 + r1p])
    S = np.array([s0, s1])
    T = np.array([t0, t1])
    G = control.tf([b0], [1.0, 0.0, 0.0])
    Kff = control.tf(T, R)
    Kfb = control.tf(S, R)
    cl = control.minreal(Kff * control.feedback(G, Kfb), tol=1e-8, verbose=False)
    wn, zeta = float(numeric.wn), float(numeric.zeta)
    Gm = control.tf([wn**2], [1.0, 2 * zeta * wn, wn**2])
    w = np.logspace(-2, 2, 25)
    np.testing.assert_allclose(cl(1j * w), Gm(1j * w), rtol=1e-8)
    np.testing.assert_allclose(np.sort_complex(cl.poles()), np.sort_complex(Gm.poles()),
                               rtol=1e-6)


def test_closed_loop_filter_implementation_step_matches_model(numeric):
    """Build the 11-state closed loop (plant + 9 filter states + Eq. 54 at theta_ideal)."""
    m = numeric
    y, yd = sp.symbols("y_pl yd_pl")
    u_cl = m.u.xreplace(dict(zip(m.theta, m.theta_ideal))).xreplace({m.y_sym: y})
    z = sp.Matrix([y, yd, *m.w_u, *m.w_y, *m.w_uc])
    rhs = sp.Matrix([yd, m.b0 * u_cl, *m.filter_rhs.xreplace({m.u_sym: u_cl, m.y_sym: y})])
    A = np.array(rhs.jacobian(z), dtype=float)
    B = np.array(rhs.jacobian(sp.Matrix([m.uc_sym])), dtype=float)
    C = np.zeros((1, 11))
    C[0, 0] = 1.0
    sys = control.ss(A, B, C, 0)
    wn, zeta = float(m.wn), float(m.zeta)
    Gm = control.tf([wn**2], [1.0, 2 * zeta * wn, wn**2])
    T = np.linspace(0, 10, 501)
    _, y_cl = control.step_response(sys, T)
    _, y_m = control.step_response(Gm, T)
    np.testing.assert_allclose(y_cl, y_m, atol=1e-7)
    assert np.all(np.linalg.eigvals(A).real < 0)


def test_error_identity_time_domain(numeric):
    """Open loop, arbitrary u(t), zero initial state: y - ym == b0 ((1/P1) u + theta0^T phi)."""
    m = numeric
    b0 = float(m.b0)
    wn, zeta = float(m.wn), float(m.zeta)
    FA = np.array(m.filter_A, dtype=float)
    FB = np.array(m.filter_B, dtype=float).ravel()
    th0 = np.array(m.theta_ideal, dtype=float).ravel()
    args = [*m.w_u, *m.w_y, *m.w_uc, m.u_sym, m.y_sym, m.uc_sym]
    f_phi = sp.lambdify(args, list(m.phi), "numpy")
    f_inv = sp.lambdify(args, m.inverse_P1_u, "numpy")

    def u_of(t):
        return 0.3 * np.sin(1.3 * t) + 0.1 * np.cos(4.0 * t) - 0.1

    def uc_of(t):
        return 0.2 * np.sin(0.7 * t) + 0.05 * t

    def rhs(t, x):
        y, ydot, ym, ymdot = x[:4]
        wu, wy, wuc = x[4:7], x[7:10], x[10:13]
        u, uc = u_of(t), uc_of(t)
        return np.concatenate([[ydot, b0 * u, ymdot, wn**2 * (uc - ym) - 2 * zeta * wn * ymdot],
                               FA @ wu + FB * u, FA @ wy + FB * y, FA @ wuc + FB * uc])

    sol = solve_ivp(rhs, (0, 8), np.zeros(13), rtol=1e-11, atol=1e-13, dense_output=True)
    for t in np.linspace(0.5, 8, 16):
        x = sol.sol(t)
        a = (*x[4:13], u_of(t), x[0], uc_of(t))
        lhs = x[0] - x[2]
        rhs_v = b0 * (f_inv(*a) + np.dot(th0, np.array(f_phi(*a), dtype=float)))
        assert lhs == pytest.approx(rhs_v, rel=1e-6, abs=1e-9)


# --------------------------------------------------------------------------- authors' wiring
def test_authors_wiring_scales_regressor(paper, authors):
    g = authors.wn**2
    assert authors.regressor_gain == g
    assert (authors.phi - g * paper.phi).applyfunc(sp.expand) == sp.zeros(5, 1)
    assert sp.expand(authors.inverse_P1_u - g * paper.inverse_P1_u) == 0
    assert sp.expand(authors.eta - g * paper.eta) == 0
    # the control law is the same (theta0 still realizes R, S, T)
    assert sp.expand(authors.u - paper.u) == 0


def test_authors_wiring_b0_hat_estimates_b0_over_wn2(paper, authors):
    """Show symbolically that eps vanishes at theta0 only for b0_hat = b0/wn^2 (not b0)."""
    th0 = dict(zip(authors.theta, authors.theta_ideal))
    # plant error from the (wiring-independent) identity e = b0 ((1/P1) u + theta0^T phi_paper)
    e_plant = paper.b0 * (paper.inverse_P1_u + (paper.phi.T * paper.theta_ideal)[0])
    eps = (e_plant + authors.b0_hat * authors.eta).xreplace(th0)
    assert sp.expand(eps.xreplace({authors.b0_hat: authors.b0 / authors.wn**2})) == 0
    assert sp.expand(eps.xreplace({authors.b0_hat: authors.b0})) != 0
    assert sp.cancel(authors.b0_hat_ideal - authors.b0 / authors.wn**2) == 0
    assert paper.b0_hat_ideal == paper.b0
    # with b0 = 1/I: 1/b0_hat -> wn^2 I, which is not I
    I = sp.Symbol("I", positive=True)
    inv = sp.cancel(1 / authors.b0_hat_ideal.xreplace({authors.b0: 1 / I}))
    assert sp.cancel(inv - authors.wn**2 * I) == 0
    assert sp.cancel(inv - I) != 0
    # paper wiring: same check with b0 itself
    eps_p = (e_plant + paper.b0_hat * paper.eta).xreplace(dict(zip(paper.theta,
                                                                    paper.theta_ideal)))
    assert sp.expand(eps_p.xreplace({paper.b0_hat: paper.b0})) == 0


def test_authors_wiring_table3_numbers():
    p = table3_pitch()
    m = mrac_output_feedback(wiring="authors", **p)
    inv_b0_hat = float(1 / m.b0_hat_ideal)
    assert inv_b0_hat == pytest.approx(float(p["wn"]) ** 2 * I_TRUE, rel=1e-12)
    assert inv_b0_hat > 3 * I_TRUE  # about 0.17 kg m^2 against the true 0.0552


# --------------------------------------------------------------------------- laws in signals
def test_adaptation_laws_in_signal_symbols_eq56_57(paper):
    """b0_hat_dot_law / theta_dot_law are Eq. 56-57 in eta, eps, phi; substituted = the fields."""
    eta, eps, phi = paper.eta_sym, paper.eps_sym, paper.phi_sym
    assert phi.shape == (5, 1)
    assert sp.expand(paper.b0_hat_dot_law + paper.gamma1 * eta * eps) == 0
    assert (paper.theta_dot_law - paper.gamma2 * phi * eps).applyfunc(sp.expand) == sp.zeros(5, 1)
    assert paper.b0_hat_dot_law.free_symbols == {paper.gamma1, eta, eps}
    signals = {eta: paper.eta, eps: paper.epsilon, **dict(zip(phi, paper.phi))}
    # oracle: the laws written out from the module's eta, epsilon and phi fields
    assert sp.expand(paper.b0_hat_dot_law.xreplace(signals)
                     + paper.gamma1 * paper.eta * paper.epsilon) == 0
    assert (paper.theta_dot_law.xreplace(signals) - paper.gamma2 * paper.phi * paper.epsilon
            ).applyfunc(sp.expand) == sp.zeros(5, 1)
    assert sp.expand(paper.b0_hat_dot_law.xreplace(signals) - paper.b0_hat_dot) == 0
    # the signal symbols do not clash with any filter-state or estimate symbol
    used = set(paper.w_u) | set(paper.w_y) | set(paper.w_uc) | set(paper.theta) | {paper.b0_hat}
    assert not ({eta, eps} | set(phi)) & used


def test_symbolic_regressor_gain_covers_both_wirings(paper, authors):
    g = sp.Symbol("g", positive=True)
    m = mrac_output_feedback(regressor_gain=g)
    assert m.regressor_gain == g and m.wiring == "custom"
    assert (m.phi - g * paper.phi).applyfunc(sp.expand) == sp.zeros(5, 1)
    assert sp.expand(m.u - paper.u) == 0  # the control law never depends on g
    for other in (paper, authors):
        sub = {g: other.regressor_gain}
        assert (m.phi.xreplace(sub) - other.phi).applyfunc(sp.expand) == sp.zeros(5, 1)
        assert sp.expand(m.eta.xreplace(sub) - other.eta) == 0
        assert sp.expand(m.epsilon.xreplace(sub) - other.epsilon) == 0
        assert sp.expand(m.b0_hat_dot.xreplace(sub) - other.b0_hat_dot) == 0
        assert sp.cancel(m.b0_hat_ideal.xreplace(sub) - other.b0_hat_ideal) == 0
    # the identities hold for any g (b0_hat -> b0/g)
    assert sp.cancel(m.b0_hat_ideal - m.b0 / g) == 0
    assert m.e_identity_residual == 0
    assert m.epsilon_identity_residual == 0
    assert m.error_identity_residual == 0


def test_numeric_regressor_gain_equals_authors_at_wn_squared():
    p = table3_pitch()
    m = mrac_output_feedback(regressor_gain=p["wn"] ** 2, **p)
    a = mrac_output_feedback(wiring="authors", **p)
    assert sp.expand(m.eta - a.eta) == 0
    assert float(1 / m.b0_hat_ideal) == pytest.approx(float(1 / a.b0_hat_ideal), rel=1e-14)


def test_verification_results_are_lazy_and_cached(paper):
    import dataclasses

    names = {f.name for f in dataclasses.fields(paper)}
    assert "error_identity_residual" not in names and "closed_loop" not in names
    assert paper.closed_loop is paper.closed_loop  # computed once
    with pytest.raises(dataclasses.FrozenInstanceError):
        paper.closed_loop = 0


# --------------------------------------------------------------------------- bad inputs
@pytest.mark.parametrize("kwargs, name", [
    (dict(regressor_gain=0), "regressor_gain"),
    (dict(regressor_gain=-2.0), "regressor_gain"),
    (dict(regressor_gain=2, wiring="authors"), "regressor_gain"),
    (dict(a0=-4), "a0"),
    (dict(a0=0), "a0"),
    (dict(wn=0), "wn"),
    (dict(wn=-1.5), "wn"),
    (dict(zeta=0), "zeta"),
    (dict(zeta=1), "zeta"),
    (dict(zeta=1.2), "zeta"),
    (dict(b0=-18), "b0"),
    (dict(wiring="simulink"), "wiring"),
    (dict(wiring=None), "wiring"),
])
def test_bad_inputs(kwargs, name):
    with pytest.raises(ValueError, match=rf"^{name}:"):
        mrac_output_feedback(**kwargs)
