"""Tests of derive.mrac (full-state MRAC, paper Eq. 30-43) against independent oracles."""

import math

import numpy as np
import pytest
import scipy.linalg
import sympy as sp
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

from derive._checks import DeriveError
from derive.mrac import MRACFullState, lyapunov_closed_form, mrac_full_state, psi_regressor
from derive.symbols import I_x

I_TRUE = sp.Rational("0.0552")


def table2_zeta_wn():
    """Table II reference model (PO 20 %, Ts 5 s), computed here from the formulas."""
    ln = math.log(0.2)
    zeta = -ln / math.sqrt(math.pi**2 + ln**2)
    wn = 4.0 / (5.0 * zeta)
    return zeta, wn


def companion(am1, am2):
    return np.array([[0.0, 1.0], [-am2, -am1]])


@pytest.fixture(scope="module")
def sym():
    return mrac_full_state()


# --------------------------------------------------------------------------- structure
def test_returns_frozen_dataclass(sym):
    assert isinstance(sym, MRACFullState)
    with pytest.raises(Exception):
        sym.P = sp.eye(2)


def test_plant_and_model_matrices(sym):
    I = sym.inertia
    assert sym.A == sp.Matrix([[0, 1], [0, 0]])
    assert sym.B == sp.Matrix([0, 1 / I])
    assert sym.Am == sp.Matrix([[0, 1], [-sym.am2, -sym.am1]])
    assert sym.Bm == sp.Matrix([0, sym.bm0])


def test_closed_loop_matrices_eq35(sym):
    th1, th2, th3 = sym.theta
    I = sym.inertia
    assert sym.Ac == sp.Matrix([[0, 1], [-th2 / I, -th3 / I]])
    assert sym.Bc == sp.Matrix([0, th1 / I])
    x1, x2 = sym.x
    assert sp.expand(sym.u - (th1 * sym.uc - th2 * x1 - th3 * x2)) == 0


def test_ideal_theta_eq36_symbolic(sym):
    I = sym.inertia
    expected = I * sp.Matrix([sym.bm0, sym.am2, sym.am1])
    assert (sym.theta_ideal - expected).applyfunc(sp.expand) == sp.zeros(3, 1)
    # and it really makes Ac = Am, Bc = Bm
    sub = dict(zip(sym.theta, sym.theta_ideal))
    assert (sym.Ac.subs(sub) - sym.Am).applyfunc(sp.simplify) == sp.zeros(2, 2)
    assert (sym.Bc.subs(sub) - sym.Bm).applyfunc(sp.simplify) == sp.zeros(2, 1)


def test_ideal_theta_at_table2_numeric():
    zeta, wn = table2_zeta_wn()
    bm0, am1, am2 = wn**2, 2 * zeta * wn, wn**2
    m = mrac_full_state(inertia=I_TRUE, bm0=sp.Float(bm0), am1=sp.Float(am1), am2=sp.Float(am2))
    got = np.array([float(v) for v in m.theta_ideal])
    np.testing.assert_allclose(got, 0.0552 * np.array([bm0, am2, am1]), rtol=1e-12)
    # Table II numbers: PO 20 % -> zeta = 0.4559, Ts 5 s -> wn = 1.7548 rad/s
    assert zeta == pytest.approx(0.45595, abs=1e-4)
    assert wn == pytest.approx(1.75458, abs=1e-4)


# --------------------------------------------------------------------------- error equation
def test_error_equation_residual_is_zero(sym):
    assert sym.error_equation_residual == sp.zeros(2, 1)


def test_error_rhs_is_plant_minus_model(sym):
    x1, x2 = sym.x
    xm1, xm2 = sym.xm
    I = sym.inertia
    x_dot = sp.Matrix([x2, sym.u / I])
    xm_dot = sp.Matrix([xm2, -sym.am2 * xm1 - sym.am1 * xm2 + sym.bm0 * sym.uc])
    assert (sym.error_rhs - (x_dot - xm_dot)).applyfunc(sp.expand) == sp.zeros(2, 1)
    assert sym.e == sym.x - sym.xm


def test_psi_is_eq39_and_matches_regressor(sym):
    x1, x2 = sym.x
    I = sym.inertia
    expected = sp.Matrix([[0, 0, 0], [sym.uc / I, -x1 / I, -x2 / I]])
    assert sym.Psi == expected
    assert psi_regressor(x1, x2, sym.uc, I) == expected
    # with an estimate in place of I
    I_hat = sp.Symbol("I_hat", positive=True)
    assert psi_regressor(x1, x2, sym.uc, I_hat)[1, 0] == sym.uc / I_hat


def test_eq37_as_printed_is_wrong_by_u_vs_uc(sym):
    """Erratum E8b: the last term of Eq. 37 multiplies u_c; with u the residual is not 0."""
    th1 = sym.theta[0]
    I = sym.inertia
    tt1 = th1 - sym.theta_ideal[0]
    assert sym.eq37_printed_residual[0] == 0
    assert sp.expand(sym.eq37_printed_residual[1] - tt1 / I * (sym.uc - sym.u)) == 0
    assert sp.expand(sym.eq37_printed_residual[1]) != 0


# --------------------------------------------------------------------------- Lyapunov
def test_lyapunov_residual_is_zero(sym):
    assert sym.lyapunov_residual == sp.zeros(2, 2)
    assert sym.P == sym.P.T


def test_lyapunov_closed_form_symbolic_q():
    a1, a2 = sp.symbols("a1 a2", positive=True)
    q11, q12, q22 = sp.symbols("q11 q12 q22", real=True)
    Am = sp.Matrix([[0, 1], [-a2, -a1]])
    Q = sp.Matrix([[q11, q12], [q12, q22]])
    P = lyapunov_closed_form(Am, Q)
    assert (Am.T * P + P * Am + Q).applyfunc(sp.cancel) == sp.zeros(2, 2)
    assert sp.cancel(P[0, 1] - q11 / (2 * a2)) == 0


def test_lyapunov_vs_scipy_random():
    rng = np.random.default_rng(12345)
    a1, a2 = sp.symbols("a1 a2", positive=True)
    q11, q12, q22 = sp.symbols("q11 q12 q22", real=True)
    P_sym = lyapunov_closed_form(sp.Matrix([[0, 1], [-a2, -a1]]),
                                 sp.Matrix([[q11, q12], [q12, q22]]))
    for _ in range(6):
        am1, am2 = rng.uniform(0.1, 10.0, size=2)
        M = rng.normal(size=(2, 2))
        Q = M @ M.T + 0.1 * np.eye(2)
        ref = scipy.linalg.solve_continuous_lyapunov(companion(am1, am2).T, -Q)
        sub = {a1: am1, a2: am2, q11: Q[0, 0], q12: Q[0, 1], q22: Q[1, 1]}
        got = np.array(P_sym.subs(sub).evalf(), dtype=float)
        np.testing.assert_allclose(got, ref, rtol=1e-10, atol=1e-12)
        # direct numeric call too
        got2 = np.array(lyapunov_closed_form(sp.Matrix(companion(am1, am2)), sp.Matrix(Q)),
                        dtype=float)
        np.testing.assert_allclose(got2, ref, rtol=1e-9, atol=1e-12)


def test_lyapunov_table2_design_vs_scipy_and_positive_definite():
    zeta, wn = table2_zeta_wn()
    m = mrac_full_state(inertia=I_TRUE, bm0=sp.Float(wn**2), am1=sp.Float(2 * zeta * wn),
                        am2=sp.Float(wn**2), Gamma=5)
    P = np.array(m.P, dtype=float)
    ref = scipy.linalg.solve_continuous_lyapunov(companion(2 * zeta * wn, wn**2).T, -np.eye(2))
    np.testing.assert_allclose(P, ref, rtol=1e-10)
    assert np.all(np.linalg.eigvalsh(P) > 0)
    assert m.Gamma == 5 * sp.eye(3)


def test_lyapunov_3x3_vs_scipy():
    Am = sp.Matrix([[0, 1, 0], [0, 0, 1], [-6, -11, -6]])  # poles -1, -2, -3
    Q = sp.Matrix([[2, 1, 0], [1, 3, 0], [0, 0, 1]])
    P = lyapunov_closed_form(Am, Q)
    assert all(v.is_Rational for v in P)
    ref = scipy.linalg.solve_continuous_lyapunov(np.array(Am, dtype=float).T,
                                                 -np.array(Q, dtype=float))
    np.testing.assert_allclose(np.array(P, dtype=float), ref, rtol=1e-12)


@settings(deadline=None, max_examples=20)
@given(st.fractions(min_value=1, max_value=50, max_denominator=20),
       st.fractions(min_value=1, max_value=50, max_denominator=20),
       st.fractions(min_value=-3, max_value=3, max_denominator=10))
def test_lyapunov_property_rational(am1, am2, q12):
    Am = sp.Matrix([[0, 1], [-sp.Rational(am2), -sp.Rational(am1)]])
    Q = sp.Matrix([[4, sp.Rational(q12)], [sp.Rational(q12), 4]])
    P = lyapunov_closed_form(Am, Q)
    assert Am.T * P + P * Am + Q == sp.zeros(2, 2)
    assert P[0, 0] > 0 and P.det() > 0  # Q > 0 and Am Hurwitz -> P > 0


# --------------------------------------------------------------------------- V, Vdot, law
def test_vdot_chain_rule_equals_eq42(sym):
    assert sym.Vdot_residual == 0


def test_vdot_closed_is_minus_half_eQe(sym):
    e1, e2 = sym.e_sym
    assert sym.Vdot_closed_residual == 0
    assert sp.expand(sym.Vdot_closed - (-(e1**2 + e2**2) / 2)) == 0


def test_vdot_closed_with_symbolic_q():
    q11, q12, q22 = sp.symbols("q11 q12 q22", real=True)
    m = mrac_full_state(Q=sp.Matrix([[q11, q12], [q12, q22]]))
    assert m.Vdot_residual == 0
    assert m.Vdot_closed_residual == 0
    assert m.lyapunov_residual == sp.zeros(2, 2)


def test_adaptation_law_eq43(sym):
    expected = -sym.Gamma * sym.Psi.T * sym.P * sym.e
    assert (sym.theta_dot - expected).applyfunc(sp.expand) == sp.zeros(3, 1)


def test_V_is_eq40(sym):
    e = sym.e_sym
    tt = sym.theta_tilde
    expected = (e.T * sym.P * e)[0] / 2 + (tt.T * sym.Gamma.inv() * tt)[0] / 2
    assert sp.expand(sym.V - expected) == 0


def test_simulated_lyapunov_function_never_increases():
    """Numeric oracle: integrate plant + model + Eq. 43 (true I in Psi), V(t) must not grow."""
    zeta, wn = table2_zeta_wn()
    I0 = 0.0552
    m = mrac_full_state(inertia=sp.Float(I0), bm0=sp.Float(wn**2), am1=sp.Float(2 * zeta * wn),
                        am2=sp.Float(wn**2), Gamma=5)
    args = list(m.x) + list(m.xm) + list(m.theta) + [m.uc]
    f_u = sp.lambdify(args, m.u, "numpy")
    f_td = sp.lambdify(args, list(m.theta_dot), "numpy")
    Am = np.array(m.Am, dtype=float)
    Bm = np.array(m.Bm, dtype=float).ravel()
    th0 = np.array(m.theta_ideal, dtype=float).ravel()
    P = np.array(m.P, dtype=float)

    def uc(t):
        return np.deg2rad(5.0) * (np.sin(0.6 * t) + 0.5 * np.sin(1.7 * t))

    def rhs(t, z):
        x, xm, th = z[:2], z[2:4], z[4:]
        a = (*x, *xm, *th, uc(t))
        u = f_u(*a)
        dx = [x[1], u / I0]
        dxm = Am @ xm + Bm * uc(t)
        return np.concatenate([dx, dxm, np.array(f_td(*a), dtype=float)])

    z0 = np.concatenate([[0.05, 0.0], [0.0, 0.0], 0.04 / I0 * th0])  # theta(0) = I0_guess [..]
    sol = solve_ivp(rhs, (0, 20), z0, rtol=1e-10, atol=1e-12, max_step=0.01)
    e = sol.y[:2] - sol.y[2:4]
    tt = sol.y[4:] - th0[:, None]
    V = 0.5 * np.einsum("it,ij,jt->t", e, P, e) + 0.5 * np.sum(tt * tt, axis=0) / 5.0
    assert np.all(np.diff(V) <= 1e-9 * V[0])
    assert V[-1] < 0.9 * V[0]


# --------------------------------------------------------------------------- symbolic P
@pytest.fixture(scope="module")
def p_syms():
    return sp.symbols("p11 p12 p22", real=True)


@pytest.fixture(scope="module")
def with_p(p_syms):
    p11, p12, p22 = p_syms
    return mrac_full_state(P=sp.Matrix([[p11, p12], [p12, p22]]))


def test_symbolic_P_theta_dot_and_V(with_p, p_syms, sym):
    p11, p12, p22 = p_syms
    P = sp.Matrix([[p11, p12], [p12, p22]])
    assert with_p.P == P
    expected = -with_p.Gamma * with_p.Psi.T * P * with_p.e
    assert (with_p.theta_dot - expected).applyfunc(sp.expand) == sp.zeros(3, 1)
    e, tt = with_p.e_sym, with_p.theta_tilde
    V = (e.T * P * e)[0] / 2 + (tt.T * with_p.Gamma.inv() * tt)[0] / 2
    assert sp.expand(with_p.V - V) == 0
    # substituting the closed-form P of Eq. 41 gives the default derivation
    closed = {p11: sym.P[0, 0], p12: sym.P[0, 1], p22: sym.P[1, 1]}
    residual = (with_p.theta_dot.xreplace(closed) - sym.theta_dot).applyfunc(sp.expand)
    assert residual == sp.zeros(3, 1)
    assert sp.cancel(with_p.V.xreplace(closed) - sym.V) == 0
    assert with_p.theta_ideal == sym.theta_ideal


def test_symbolic_P_residuals_vanish_on_the_lyapunov_solution(with_p, p_syms, sym):
    p11, p12, p22 = p_syms
    L = with_p.lyapunov_residual
    assert L != sp.zeros(2, 2)
    closed = {p11: sym.P[0, 0], p12: sym.P[0, 1], p22: sym.P[1, 1]}
    assert L.xreplace(closed).applyfunc(sp.cancel) == sp.zeros(2, 2)
    # Eq. 42 holds up to 1/2 e^T (Am^T P + P Am + Q) e, i.e. whenever P solves Eq. 41
    e = with_p.e_sym
    half_eLe = (e.T * L * e)[0] / 2
    assert sp.cancel(with_p.Vdot_residual - half_eLe) == 0
    assert sp.cancel(with_p.Vdot_closed_residual - half_eLe) == 0


def test_numeric_P_vs_scipy_solution():
    am1, am2 = sp.Rational(3), sp.Rational(2)
    ref = scipy.linalg.solve_continuous_lyapunov(companion(3.0, 2.0).T, -np.eye(2))
    P = sp.Matrix((ref + ref.T) / 2).applyfunc(lambda v: sp.Float(v, 30))
    m = mrac_full_state(am1=am1, am2=am2, P=P)
    assert max(abs(float(v)) for v in m.lyapunov_residual) < 1e-12
    assert abs(float(m.Vdot_residual.subs({m.e_sym[0]: 1, m.e_sym[1]: -2}))) < 1e-12


def test_verification_fields_are_lazy_and_cached():
    import dataclasses

    m = mrac_full_state()
    names = {f.name for f in dataclasses.fields(m)}
    lazy = ("error_equation_residual", "lyapunov_residual", "Vdot", "Vdot_closed",
            "Vdot_chain_rule", "Vdot_residual", "Vdot_closed_residual", "eq37_printed_residual")
    assert not names & set(lazy)
    assert all(name not in vars(m) for name in lazy)  # nothing computed yet
    assert m.Vdot_residual == 0
    assert "Vdot_residual" in vars(m) and m.Vdot_residual is m.Vdot_residual
    with pytest.raises(dataclasses.FrozenInstanceError):
        m.Vdot = 0


def test_bad_P():
    with pytest.raises(ValueError, match=r"^P: must be symmetric"):
        mrac_full_state(P=[[1, 2], [0, 1]])
    with pytest.raises(ValueError, match=r"^P:"):
        mrac_full_state(P=sp.eye(3))
    with pytest.raises(ValueError, match=r"^P: must be positive definite"):
        mrac_full_state(P=[[1, 0], [0, -1]])


# --------------------------------------------------------------------------- bad inputs
@pytest.mark.parametrize("Am", [
    [[0, 1], [2, -1]],          # saddle
    [[0, 1], [-1, 0]],          # marginal (imaginary axis)
    [[0, 1], [-1, 1]],          # unstable focus
    [[0, 1, 0], [0, 0, 1], [-1, -1, -1]],  # 3rd order, coefficients > 0 but not Hurwitz
])
def test_lyapunov_rejects_non_hurwitz(Am):
    with pytest.raises(DeriveError, match=r"^Am: must be Hurwitz"):
        lyapunov_closed_form(Am, sp.eye(len(Am)))


def test_lyapunov_rejects_bad_shapes_and_asymmetric_q():
    with pytest.raises(ValueError, match=r"^Q:"):
        lyapunov_closed_form([[0, 1], [-1, -1]], [[1, 0, 0], [0, 1, 0]])
    with pytest.raises(ValueError, match=r"^Q:"):
        lyapunov_closed_form([[0, 1], [-1, -1]], sp.eye(3))
    with pytest.raises(ValueError, match=r"^Am:"):
        lyapunov_closed_form([[0, 1, 2], [-1, -1, 0]], sp.eye(2))
    with pytest.raises(ValueError, match=r"^Q: must be symmetric"):
        lyapunov_closed_form([[0, 1], [-1, -1]], [[1, 2], [0, 1]])


def test_mrac_rejects_bad_parameters():
    with pytest.raises(ValueError, match=r"^inertia:"):
        mrac_full_state(inertia=-0.05)
    with pytest.raises(ValueError, match=r"^am1:"):
        mrac_full_state(am1=0)
    with pytest.raises(ValueError, match=r"^am2:"):
        mrac_full_state(am2=-1)
    with pytest.raises(ValueError, match=r"^bm0:"):
        mrac_full_state(bm0=0)
    with pytest.raises(ValueError, match=r"^Q:"):
        mrac_full_state(Q=[[1, 0, 0], [0, 1, 0]])
    with pytest.raises(ValueError, match=r"^Q: must be positive definite"):
        mrac_full_state(Q=[[1, 0], [0, -1]])
    with pytest.raises(ValueError, match=r"^Gamma:"):
        mrac_full_state(Gamma=sp.eye(2))
    with pytest.raises(ValueError, match=r"^Gamma:"):
        mrac_full_state(Gamma=-5)
    with pytest.raises(ValueError, match=r"^inertia:"):
        psi_regressor(1, 2, 3, 0)


def test_default_inertia_is_I_x(sym):
    assert sym.inertia == I_x
