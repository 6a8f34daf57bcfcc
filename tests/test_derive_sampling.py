"""Exact ZOH sampling and pulse transfer functions (Eq. 20-21).

Oracles: the paper's Eq. 20-21 (right), SciPy (``expm``, ``cont2discrete``) and
python-control (``sample_system``) at random parameters (fixed seed), plus residual
identities (``C (qI - Phi)^-1 Gamma`` vs the returned H(q)).
"""

import control
import numpy as np
import pytest
import scipy.linalg
import scipy.signal
import sympy as sp
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from derive._checks import CausalityError, ShapeError, SpecificationError
from derive.linearize import decouple, linearize, transfer_function
from derive.rigid_body import rigid_body_model
from derive.sampling import (
    PulseTransferFunction,
    ZOHDiscretization,
    controllable_canonical_form,
    pulse_transfer_function,
    pulse_transfer_function_tf,
    zoh,
)
from derive.symbols import AXES, I_x, h, q, s


_ROOT_VALUES = {}


def num(expr, prec=20):
    """Numeric value of an exact expression (CRootOf replaced by a cached 17-digit value)."""
    expr = sp.sympify(expr)
    for r in expr.atoms(sp.CRootOf):
        if r not in _ROOT_VALUES:
            _ROOT_VALUES[r] = r.evalf(17)
    roots = {r: _ROOT_VALUES[r] for r in expr.atoms(sp.CRootOf)}
    return complex(expr.xreplace(roots).evalf(prec))


def coeffs(values, n):
    """Real coefficient vector, padded on the left to length n."""
    arr = np.array([num(v) for v in values])
    assert np.all(np.abs(arr.imag) < 1e-9 * (1 + np.abs(arr.real)))
    arr = arr.real
    return np.concatenate([np.zeros(n - len(arr)), arr])


def oracle_zoh_tf(num_c, den_c, hv):
    """python-control ZOH pulse transfer function, normalized: monic den, num padded."""
    sysd = control.sample_system(control.tf(num_c, den_c), hv, method="zoh")
    n_d = np.atleast_1d(sysd.num[0][0]).astype(float)
    d_d = np.atleast_1d(sysd.den[0][0]).astype(float)
    lead = d_d[0]
    n = len(d_d)
    return np.concatenate([np.zeros(n - len(n_d)), n_d]) / lead, d_d / lead


def assert_matches_control(ptf, num_c, den_c, hv, rtol=1e-9):
    on, od = oracle_zoh_tf(num_c, den_c, hv)
    n = len(od)
    assert len(ptf.denominator) == n
    np.testing.assert_allclose(coeffs(ptf.denominator, n), od, rtol=rtol, atol=1e-12)
    np.testing.assert_allclose(coeffs(ptf.numerator, n), on, rtol=rtol, atol=1e-12)


# --------------------------------------------------------------------------- Eq. 20-21
def test_eq20_symbolic_double_integrator():
    axes = decouple(linearize(rigid_body_model()))
    for name in AXES:
        ax = axes[name]
        I = ax.inertia
        ptf = pulse_transfer_function(ax.A, ax.B, ax.C, h=h)
        assert isinstance(ptf, PulseTransferFunction)
        assert ptf.denominator == (1, -2, 1)
        assert ptf.numerator == (h**2 / (2 * I), h**2 / (2 * I))
        assert sp.simplify(ptf.expr - h**2 / (2 * I) * (q + 1) / (q - 1) ** 2) == 0
        assert ptf.h == h


def test_eq21_h_half():
    ptf = pulse_transfer_function_tf(1, I_x * s**2, h=sp.Rational(1, 2))
    b0, b1 = ptf.numerator
    assert b0 == b1 == sp.Rational(125, 1000) / I_x  # 0.125 / I_x exactly
    assert ptf.denominator == (1, -2, 1)  # a1 = -2, a2 = 1
    # and numerically against python-control for I_x = 0.0552
    assert_matches_control(
        pulse_transfer_function_tf(1, sp.Rational("0.0552") * s**2, h=sp.Rational(1, 2)),
        [1], [0.0552, 0, 0], 0.5,
    )


def test_zoh_double_integrator_exact():
    Z = zoh(sp.Matrix([[0, 1], [0, 0]]), sp.Matrix([0, 1 / I_x]), h)
    assert isinstance(Z, ZOHDiscretization)
    assert Z.Phi == sp.Matrix([[1, h], [0, 1]])
    assert Z.Gamma == sp.Matrix([h**2 / (2 * I_x), h / I_x])


def test_symbolic_low_order_plants():
    a, b = sp.symbols("a b", positive=True)
    # 1/(s(s + a)): classic result (Astrom & Wittenmark, Table 2.1)
    ptf = pulse_transfer_function_tf(b, s * (s + a), h=h)
    e = sp.exp(-a * h)
    expected_num = (b * (a * h - 1 + e) / a**2, b * (1 - e - a * h * e) / a**2)
    assert [sp.simplify(x - y) for x, y in zip(ptf.numerator, expected_num)] == [0, 0]
    assert [sp.simplify(x - y) for x, y in zip(ptf.denominator, (1, -(1 + e), e))] == [0, 0, 0]
    # b/(s^2 + a1 s + a2) symbolic, then evaluated vs python-control
    a1, a2 = sp.symbols("a1 a2", positive=True)
    ptf = pulse_transfer_function_tf(b, s**2 + a1 * s + a2, h=h)
    vals = {a1: 5, a2: 4, b: 3, h: sp.Rational(3, 10)}
    sub = PulseTransferFunction(
        numerator=tuple(c.subs(vals) for c in ptf.numerator),
        denominator=tuple(c.subs(vals) for c in ptf.denominator),
        expr=ptf.expr.subs(vals), h=vals[h],
    )
    assert_matches_control(sub, [3], [1, 5, 4], 0.3)


def test_triple_integrator_and_repeated_poles():
    ptf = pulse_transfer_function_tf(1, s**3, h=h)
    assert ptf.numerator == (h**3 / 6, 2 * h**3 / 3, h**3 / 6)
    assert ptf.denominator == (1, -3, 3, -1)
    ptf = pulse_transfer_function_tf(3, (s + 1) ** 3, h=sp.Rational(2, 5))
    assert_matches_control(ptf, [3], [1, 3, 3, 1], 0.4)


# --------------------------------------------------------------------------- numeric oracles
def test_zoh_vs_scipy_expm_random_matrices():
    """Phi = expm(A h) and Gamma from the augmented exponential, random integer A, B."""
    rng = np.random.default_rng(0)
    hv = sp.Rational(1, 2)
    # orders 1-3, including an irreducible cubic (CRootOf eigenvalues) and complex pairs
    for n in (1, 2, 2, 3, 3):
        A = rng.integers(-3, 4, size=(n, n))
        B = rng.integers(-2, 3, size=(n, 1))
        Z = zoh(sp.Matrix(A), sp.Matrix(B), hv)
        M = np.zeros((n + 1, n + 1))
        M[:n, :n], M[:n, n:] = A, B
        E = scipy.linalg.expm(M * float(hv))
        Phi = np.array([[num(Z.Phi[i, j]) for j in range(n)] for i in range(n)])
        Gam = np.array([[num(Z.Gamma[i, 0])] for i in range(n)])
        np.testing.assert_allclose(Phi, E[:n, :n], rtol=1e-10, atol=1e-12)
        np.testing.assert_allclose(Gam, E[:n, n:], rtol=1e-10, atol=1e-12)


def test_pulse_tf_vs_control_random_plants():
    """Random 1st-3rd order plants (distinct, repeated, complex poles), fixed seed."""
    rng = np.random.default_rng(0)
    for case in range(6):
        n = 1 + case % 3
        poles = [sp.Rational(int(v), 4) for v in rng.integers(-12, 1, size=n)]
        if case == 4:  # complex pair + real pole
            den = sp.expand((s**2 + 2 * s + 5) * (s - poles[0]))
        elif case == 5:
            den = sp.expand((s - poles[0]) ** 2 * (s - 1))  # repeated + unstable
        else:
            den = sp.expand(sp.prod([s - p for p in poles]))
        order = sp.degree(den, s)
        num_c = [int(v) for v in rng.integers(-3, 4, size=order)]
        if all(c == 0 for c in num_c):
            num_c[-1] = 1
        hv = sp.Rational(int(rng.integers(1, 20)), 20)
        ptf = pulse_transfer_function_tf(num_c, den, h=hv)
        den_c = [float(c) for c in sp.Poly(den, s).all_coeffs()]
        assert_matches_control(ptf, num_c, den_c, float(hv))


def test_biproper_transfer_function():
    ptf = pulse_transfer_function_tf(s**2 + 1, s**2 + 3 * s + 2, h=sp.Rational(1, 2))
    assert_matches_control(ptf, [1, 0, 1], [1, 3, 2], 0.5)
    assert ptf.numerator[0] == 1  # direct term D = 1


def test_state_space_residual_identity():
    """H(q) returned equals C (qI - Phi)^-1 Gamma + D computed from zoh() (exact, then
    sampled at random q), for a random 3rd-order state-space model."""
    rng = np.random.default_rng(0)
    A = sp.Matrix([[0, 1, 0], [0, 0, 1], [-6, -11, -6]])
    B = sp.Matrix([0, 0, 1])
    C = sp.Matrix([[int(v) for v in rng.integers(-3, 4, size=3)]])
    hv = sp.Rational(3, 10)
    ptf = pulse_transfer_function(A, B, C, 2, h=hv)
    Z = zoh(A, B, hv)
    H = transfer_function(Z.Phi, Z.Gamma, C, 2, var=q)
    for qv in rng.normal(size=2) + 1j * rng.normal(size=2):
        qv = sp.Float(qv.real, 30) + sp.I * sp.Float(qv.imag, 30)
        assert abs(num(ptf.expr.subs(q, qv)) - num(H.subs(q, qv))) < 1e-10
    # the monic denominator is det(qI - Phi)
    det = sp.Poly((q * sp.eye(3) - Z.Phi).det(), q).all_coeffs()
    np.testing.assert_allclose(coeffs(det, 4), coeffs(ptf.denominator, 4), rtol=1e-12)


def test_controllable_canonical_form():
    a0, a1, b0, b1 = sp.symbols("a0 a1 b0 b1")
    A, B, C, D = controllable_canonical_form(b0 * s + b1, 2 * s**2 + 2 * a1 * s + 2 * a0)
    assert A == sp.Matrix([[0, 1], [-a0, -a1]])
    assert B == sp.Matrix([0, 1]) and D == sp.Matrix([[0]])
    G = transfer_function(A, B, C, D)
    assert sp.simplify(G - (b0 * s + b1) / (2 * s**2 + 2 * a1 * s + 2 * a0)) == 0


# --------------------------------------------------------------------------- property test
@st.composite
def plants(draw):
    n = draw(st.integers(1, 3))
    poles = draw(st.lists(st.integers(-8, 2).map(lambda v: sp.Rational(v, 2)), min_size=n, max_size=n))
    num_c = draw(st.lists(st.integers(-4, 4), min_size=1, max_size=n))
    while len(num_c) > 1 and num_c[0] == 0:  # no leading zeros (scipy warns on them)
        num_c = num_c[1:]
    if all(c == 0 for c in num_c):
        num_c[-1] = 1
    hv = sp.Rational(draw(st.integers(1, 40)), 40)
    return poles, num_c, hv


@settings(max_examples=20, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(plants())
def test_property_zoh_vs_scipy_cont2discrete(plant):
    poles, num_c, hv = plant
    den = sp.expand(sp.prod([s - p for p in poles]))
    ptf = pulse_transfer_function_tf(num_c, den, h=hv)
    den_c = [float(c) for c in sp.Poly(den, s).all_coeffs()]
    n_d, d_d, _ = scipy.signal.cont2discrete((num_c, den_c), float(hv), method="zoh")
    n_d = np.atleast_2d(n_d)[0]
    n = len(d_d)
    np.testing.assert_allclose(coeffs(ptf.denominator, n), d_d / d_d[0], rtol=1e-8, atol=1e-10)
    np.testing.assert_allclose(
        coeffs(ptf.numerator, n), np.concatenate([np.zeros(n - len(n_d)), n_d]) / d_d[0],
        rtol=1e-7, atol=1e-9,
    )


# --------------------------------------------------------------------------- bad inputs
def test_bad_inputs():
    A = sp.Matrix([[0, 1], [0, 0]])
    B = sp.Matrix([0, 1])
    C = sp.Matrix([[1, 0]])
    with pytest.raises(ShapeError, match="^B"):
        pulse_transfer_function(A, sp.eye(2), C, h=1)  # two inputs: not SISO
    with pytest.raises(ShapeError, match="^C"):
        pulse_transfer_function(A, B, sp.eye(2), h=1)  # two outputs
    with pytest.raises(ShapeError, match="^D"):
        pulse_transfer_function(A, B, C, sp.Matrix([[1, 1]]), h=1)
    with pytest.raises(ShapeError, match="^A"):
        zoh(sp.Matrix([[0, 1]]), B, 1)
    with pytest.raises(ShapeError, match="^B"):
        zoh(A, sp.Matrix([1, 2, 3]), 1)
    for hv in (0, -1, -sp.Rational(1, 2)):
        with pytest.raises(SpecificationError, match="^h: must be > 0"):
            zoh(A, B, hv)
        with pytest.raises(SpecificationError, match="^h"):
            pulse_transfer_function(A, B, C, h=hv)
        with pytest.raises(SpecificationError, match="^h"):
            pulse_transfer_function_tf(1, s**2, h=hv)
    with pytest.raises(CausalityError, match="^num: improper"):
        pulse_transfer_function_tf(s**3, s**2 + 1, h=1)
    with pytest.raises(CausalityError, match="^num"):
        pulse_transfer_function_tf([1, 0, 0], [1, 1], h=1)
    with pytest.raises(SpecificationError, match="^den"):
        pulse_transfer_function_tf(1, 3, h=1)
    with pytest.raises(TypeError, match="^num"):
        pulse_transfer_function_tf(sp.sin(s), s**2, h=1)
    with pytest.raises(TypeError, match="^h"):
        pulse_transfer_function_tf(1, s**2, h="x")
    assert issubclass(ShapeError, ValueError) and issubclass(CausalityError, ValueError)
