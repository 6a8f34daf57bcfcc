"""derive on float data (issue 8 item 5): float inputs give the exact-rational answer, rounded.

Floats are read as the decimals they print as, solved exactly and rounded back, so every
result is compared both with the exact-rational computation (``Rational(str(x))`` inputs,
evaluated to 30 digits) and with an independent numeric oracle: python-control
``sample_system(..., 'zoh')``, SciPy ``cont2discrete`` and ``expm`` of the augmented matrix,
and NumPy polynomial residuals ``A R + B S - Ac``. Common factors in float data raise
:class:`CoprimeError`; results are real (no ``I``). Also the real form of conjugate
eigenvalues with an irrational imaginary part (no ``I``, no ``cos^2 + sin^2``).
"""

import subprocess
import sys

import control
import numpy as np
import pytest
import scipy.linalg
import scipy.signal
import sympy as sp
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from derive._checks import CoprimeError, DeriveError
from derive.diophantine import (
    continuous_output_feedback_design,
    minimum_degree_pole_placement,
    solve_diophantine,
)
from derive.placement import ackermann
from derive.sampling import pulse_transfer_function, pulse_transfer_function_tf, zoh
from derive.symbols import h, q, s

RTOL = 1e-9  # the bar: float results equal the exact-rational ones to 1e-9 relative


# --------------------------------------------------------------------------- helpers
def exact(x):
    """The rational a float prints as (what derive solves for)."""
    return sp.Rational(str(sp.Float(x)))


def floats(values) -> np.ndarray:
    """Coefficients returned for float data: real SymPy numbers, no ``I``, as an array."""
    out = []
    for v in values:
        v = sp.sympify(v)
        assert v.is_number and not v.has(sp.I), v
        out.append(float(v))
    return np.array(out)


_ROOTS: dict = {}


def _root_value(r: sp.CRootOf) -> sp.Expr:
    """A 50-digit value of a CRootOf (nroots, matched by a 10-digit evalf; cached): much
    faster than ``CRootOf.evalf(50)`` for the large rationals of float data."""
    if r not in _ROOTS:
        candidates = sp.Poly(r.poly.as_expr(), r.poly.gens[0]).nroots(n=50)
        approx = complex(r.evalf(10))
        _ROOTS[r] = min(candidates, key=lambda c: abs(complex(c) - approx))
    return _ROOTS[r]


def real_values(values, prec=30) -> np.ndarray:
    """Exact results evaluated to ``prec`` digits (CRootOf terms give round-off ``I``)."""
    out = []
    for v in values:
        v = sp.sympify(v)
        v = v.xreplace({r: _root_value(r) for r in v.atoms(sp.CRootOf)})
        c = complex(sp.N(v, prec))
        assert abs(c.imag) <= 1e-20 * max(1.0, abs(c.real))
        out.append(c.real)
    return np.array(out)


def pad(arr, n):
    arr = np.atleast_1d(np.asarray(arr, dtype=float))
    return np.concatenate([np.zeros(n - len(arr)), arr])


def control_zoh(num, den, hv):
    """python-control ZOH pulse TF: numerator padded to len(den), monic denominator."""
    sysd = control.sample_system(control.tf(num, den), hv, method="zoh")
    n_d = np.atleast_1d(sysd.num[0][0]).astype(float)
    d_d = np.atleast_1d(sysd.den[0][0]).astype(float)
    return pad(n_d, len(d_d)) / d_d[0], d_d / d_d[0]


def expm_zoh(A, B, hv):
    """SciPy: Phi, Gamma from expm([[A, B], [0, 0]] h)."""
    A, B = np.asarray(A, float), np.asarray(B, float)
    n, m = A.shape[0], B.shape[1]
    M = np.zeros((n + m, n + m))
    M[:n, :n], M[:n, n:] = A, B
    E = scipy.linalg.expm(M * hv)
    return E[:n, :n], E[:n, n:]


def assert_tf_matches(ptf, num, den, hv, *, rtol=RTOL, exact_ref=True):
    """Float pulse TF vs python-control and (``exact_ref``) vs the exact-rational derivation
    (slow for irreducible cubics: SymPy's exact CRootOf path)."""
    on, od = control_zoh(num, den, hv)
    n = len(od)
    got_n, got_d = pad(floats(ptf.numerator), n), floats(ptf.denominator)
    np.testing.assert_allclose(got_d, od, rtol=rtol, atol=1e-13)
    np.testing.assert_allclose(got_n, on, rtol=rtol, atol=1e-13)
    assert not ptf.expr.has(sp.I)
    if not exact_ref:
        return
    ref = pulse_transfer_function_tf([exact(c) for c in num], [exact(c) for c in den],
                                     h=exact(hv))
    np.testing.assert_allclose(got_d, real_values(ref.denominator), rtol=1e-13, atol=1e-15)
    np.testing.assert_allclose(got_n, pad(real_values(ref.numerator), n), rtol=1e-12,
                               atol=1e-15)


def np_coeffs(expr, var=q):
    return np.array([float(c) for c in sp.Poly(sp.expand(expr), var).all_coeffs()])


def assert_poly_identity(A, R, B, S, Ac, var=q, tol=1e-10):
    """NumPy residual of A R + B S - Ac, relative to the size of the terms."""
    lhs = np.polyadd(np.polymul(np_coeffs(A, var), np_coeffs(R, var)),
                     np.polymul(np_coeffs(B, var), np_coeffs(S, var)))
    rhs = np_coeffs(Ac, var)
    scale = max(np.max(np.abs(lhs)), np.max(np.abs(rhs)))
    np.testing.assert_allclose(pad(lhs, max(len(lhs), len(rhs))),
                               pad(rhs, max(len(lhs), len(rhs))), atol=tol * scale)


# --------------------------------------------------------------------------- reproducers
def test_repro_double_pole_tf():
    """Was [0.0902, -0.2679 + 3.05e-5*I]; correct [0.090204, 0.064614]."""
    ptf = pulse_transfer_function_tf([1.0], [1.0, 2.0, 1.0], h=0.5)
    np.testing.assert_allclose(floats(ptf.numerator), [0.0902040104310499, 0.0646141113151256],
                               rtol=1e-12)
    assert_tf_matches(ptf, [1.0], [1.0, 2.0, 1.0], 0.5)
    assert all(isinstance(c, sp.Float) for c in ptf.numerator)


def test_repro_triple_pole_tf():
    """Raised mpmath NoConvergence."""
    ptf = pulse_transfer_function_tf([1.0], [1.0, 3.0, 3.0, 1.0], h=0.5)
    assert_tf_matches(ptf, [1.0], [1.0, 3.0, 3.0, 1.0], 0.5)


def test_repro_jordan_block_zoh():
    """Raised mpmath NoConvergence."""
    A = [[-2.0, 1.0, 0], [0, -2.0, 1.0], [0, 0, -2.0]]
    B = [[0], [0], [1.0]]
    Z = zoh(A, B, 0.3)
    Phi, Gam = expm_zoh(A, B, 0.3)
    np.testing.assert_allclose(floats(Z.Phi).reshape(3, 3), Phi, rtol=RTOL, atol=1e-14)
    np.testing.assert_allclose(floats(Z.Gamma).reshape(3, 1), Gam, rtol=RTOL, atol=1e-14)


def test_repro_near_zero_eigenvalue():
    """An eigenvalue of about -1.5e-15: the numerator was wrong (0.0156, 0.0220, 0.00331)."""
    den = [1.0, 5.3, 6.46, 1e-14]
    ptf = pulse_transfer_function_tf([1.0], den, h=0.5)
    np.testing.assert_allclose(floats(ptf.numerator),
                               [0.0112822371105455, 0.0245043509406497, 0.00300804550555348],
                               rtol=1e-12)
    assert_tf_matches(ptf, [1.0], den, 0.5)


def test_repro_mdpp_default_bm_float():
    """The default Bm = beta B- q^k was rejected (a 1e-17 remainder taken as nonzero)."""
    A, B, Am = q**2 - 1.5 * q + 0.7, -0.9 * q - 0.7, q**2 - 0.3 * q
    d = minimum_degree_pole_placement(A, B, Am, cancel="none")
    ref = minimum_degree_pole_placement(
        q**2 - sp.Rational(3, 2) * q + sp.Rational(7, 10), -sp.Rational(9, 10) * q
        - sp.Rational(7, 10), q**2 - sp.Rational(3, 10) * q, cancel="none")
    for name in ("R", "S", "T", "Bm", "Ac"):
        np.testing.assert_allclose(np_coeffs(getattr(d, name)), np_coeffs(getattr(ref, name)),
                                   rtol=1e-14)
    assert_poly_identity(d.A, d.R, d.B, d.S, d.Ac)
    # Bm = B- Bm' and unity static gain
    np.testing.assert_allclose(np_coeffs(d.Bm), np_coeffs(d.Bminus * d.Bm_prime), rtol=1e-14)
    assert float(d.closed_loop.subs(q, 1)) == pytest.approx(1.0, rel=1e-14)


COMMON = (q - 0.5) * (q - 0.25), 0.3 * (q - 0.5)


def test_repro_common_factor_solve_diophantine():
    """Returned a 1e15 design."""
    A, B = sp.expand(COMMON[0]), sp.expand(COMMON[1])
    with pytest.raises(CoprimeError, match=r"^A, B: must be coprime, common factor q - 0\.5"):
        solve_diophantine(A, B, q**2)
    with pytest.raises(CoprimeError, match="^A, B"):
        solve_diophantine(A, B, q**3)


@pytest.mark.parametrize("cancel", ["all", "none", "stable"])
def test_repro_common_factor_pole_placement(cancel):
    """cancel='all' silently cancelled a pole of A."""
    A, B = sp.expand(COMMON[0]), sp.expand(COMMON[1])
    with pytest.raises(CoprimeError, match=r"^A, B: must be coprime, common factor q - 0\.5"):
        minimum_degree_pole_placement(A, B, q**2, cancel=cancel)


def test_common_factor_split_by_round_off():
    """Coefficients computed from roots: not exact in decimals, a common factor within 1e-9."""
    A = sp.Poly(np.poly([0.123456789, 0.987654321]).tolist(), q).as_expr()
    B = sp.Poly((0.3 * np.poly([0.123456789])).tolist(), q).as_expr()
    with pytest.raises(CoprimeError, match="^A, B: must be coprime, A has a root"):
        solve_diophantine(A, B, q**3)
    with pytest.raises(CoprimeError, match="^A, B"):
        minimum_degree_pole_placement(A, B, q**2 - 0.2 * q, cancel="none")
    # clearly distinct roots are fine
    R, S = solve_diophantine(A, sp.Poly((0.3 * np.poly([0.2])).tolist(), q).as_expr(), q**3)
    assert_poly_identity(A, R, 0.3 * q - 0.06, S, q**3)


def test_float_uncontrollable_pair():
    """det [B, AB] is -1.4e-17 in floats, exactly 0 in the decimals: not controllable."""
    A = [[0.1768, -0.2484], [-0.4462, 0.3381]]
    B = [0.27, -0.46]
    with pytest.raises(DeriveError, match="not controllable"):
        ackermann(A, B, [1, 2.0, 1.0])


# --------------------------------------------------------------------------- "Also": real form
def _no_trig_powers(expr) -> bool:
    return not any(p.base.func in (sp.sin, sp.cos) for p in sp.sympify(expr).atoms(sp.Pow))


@pytest.mark.parametrize("hv", [sp.Rational(1, 2), h])
def test_conjugate_pair_irrational_imaginary_part_is_real(hv):
    """zoh([[0,1],[-4,-2]], [[0],[1]], 1/2): eigenvalues -1 +/- j sqrt(3)."""
    A, B, C = sp.Matrix([[0, 1], [-4, -2]]), sp.Matrix([0, 1]), sp.Matrix([[1, 0]])
    Z = zoh(A, B, hv)
    ptf = pulse_transfer_function(A, B, C, h=hv)
    parts = list(Z.Phi) + list(Z.Gamma) + list(ptf.numerator) + list(ptf.denominator)
    for e in parts:
        assert not sp.sympify(e).has(sp.I), e
        assert _no_trig_powers(e), e
    assert sum(sp.count_ops(e) for e in parts) < 150
    # the printed form of Gamma (was 8 terms with I and cos^2 + sin^2 denominators)
    if hv == sp.Rational(1, 2):
        e = sp.exp(-sp.Rational(1, 2))
        c, sn = sp.cos(sp.sqrt(3) / 2), sp.sin(sp.sqrt(3) / 2)
        assert sp.expand(Z.Gamma[0] - (3 - 3 * e * c - sp.sqrt(3) * e * sn) / 12) == 0
        assert sp.expand(Z.Gamma[1] - sp.sqrt(3) * e * sn / 3) == 0
    vals = {h: sp.Rational(1, 2)}
    Phi, Gam = expm_zoh([[0, 1], [-4, -2]], [[0], [1]], 0.5)
    np.testing.assert_allclose(real_values(Z.Phi.subs(vals)).reshape(2, 2), Phi, rtol=1e-13)
    np.testing.assert_allclose(real_values(Z.Gamma.subs(vals)).reshape(2, 1), Gam, rtol=1e-13)
    on, od = control_zoh([1], [1, 2, 4], 0.5)
    np.testing.assert_allclose(pad(real_values([c.subs(vals) for c in ptf.numerator]), 3), on,
                               rtol=1e-12)
    np.testing.assert_allclose(real_values([c.subs(vals) for c in ptf.denominator]), od,
                               rtol=1e-12)


def test_conjugate_pair_float_h():
    """The issue's literal call: ``1/2`` is the float 0.5, so the results are floats."""
    Z = zoh([[0, 1], [-4, -2]], [[0], [1]], 1 / 2)
    Phi, Gam = expm_zoh([[0, 1], [-4, -2]], [[0], [1]], 0.5)
    np.testing.assert_allclose(floats(Z.Phi).reshape(2, 2), Phi, rtol=1e-13)
    np.testing.assert_allclose(floats(Z.Gamma).reshape(2, 1), Gam, rtol=1e-13)


@pytest.mark.parametrize("den", [
    (s + 1) * (s**2 + s + 1),      # -1/2 +/- j sqrt(3)/2: took 3-6 s, 1184 ops with I
    (s + 2) * (s**2 + s + 3),      # -1/2 +/- j sqrt(11)/2
    s * (s**2 + 2 * s + 4),        # integrator and -1 +/- j sqrt(3)
    (s**2 + 1) ** 2,               # repeated pair
])
def test_third_order_sqrt_pairs_small_real_and_right(den):
    den = sp.expand(den)
    ptf = pulse_transfer_function_tf([1, 2, 3], den, h=sp.Rational(1, 2))
    for c in ptf.numerator + ptf.denominator:
        assert not sp.sympify(c).has(sp.I)
    assert sum(sp.count_ops(c) for c in ptf.numerator) < 300
    den_c = [float(c) for c in sp.Poly(den, s).all_coeffs()]
    on, od = control_zoh([1, 2, 3], den_c, 0.5)
    n = len(od)
    np.testing.assert_allclose(real_values(ptf.denominator), od, rtol=1e-12)
    np.testing.assert_allclose(pad(real_values(ptf.numerator), n), on, rtol=1e-10, atol=1e-13)


# --------------------------------------------------------------------------- random float plants
def _random_den(rng, n):
    """Monic float denominator of order n: real poles, or a complex pair plus real poles."""
    if n >= 2 and rng.random() < 0.5:
        w, zeta = rng.uniform(0.5, 4), rng.uniform(0.1, 0.9)
        poles = [complex(-zeta * w, w * np.sqrt(1 - zeta**2))]
        poles.append(poles[0].conjugate())
        poles += list(-rng.uniform(0.1, 4, n - 2))
    else:
        poles = list(-rng.uniform(0.1, 4, n))
    return np.real(np.poly(poles)).tolist()


def _random_plants(seed, count):
    rng = np.random.default_rng(seed)
    for case in range(count):
        n = 1 + case % 3
        den = _random_den(rng, n)
        num = rng.normal(size=int(rng.integers(1, n + 1))).tolist()
        yield num, den, float(rng.uniform(0.05, 1.0))


def test_random_float_plants_vs_control():
    """Random 1st-3rd order float plants (real and complex poles), fixed seed: python-control,
    and the exact-rational result up to second order."""
    for num, den, hv in _random_plants(20240805, 9):
        ptf = pulse_transfer_function_tf(num, den, h=hv)
        assert_tf_matches(ptf, num, den, hv, exact_ref=len(den) <= 3)


@pytest.mark.slow
def test_random_float_plants_vs_exact_third_order():
    """The third-order ones against the exact-rational derivation too (CRootOf, slow)."""
    for num, den, hv in _random_plants(20240805, 9):
        if len(den) == 4:
            ptf = pulse_transfer_function_tf(num, den, h=hv)
            assert_tf_matches(ptf, num, den, hv)


def test_random_float_matrices_vs_expm():
    """Random float A, B (orders 1-3, CRootOf eigenvalues for the cubics) vs SciPy expm."""
    rng = np.random.default_rng(7)
    for n in (1, 2, 2, 3, 3):
        A = rng.normal(size=(n, n))
        B = rng.normal(size=(n, 1))
        hv = float(rng.uniform(0.1, 1.0))
        Z = zoh(A, B, hv)
        Phi, Gam = expm_zoh(A, B, hv)
        np.testing.assert_allclose(floats(Z.Phi).reshape(n, n), Phi, rtol=RTOL, atol=1e-13)
        np.testing.assert_allclose(floats(Z.Gamma).reshape(n, 1), Gam, rtol=RTOL, atol=1e-13)


def test_float_state_space_with_feedthrough():
    rng = np.random.default_rng(3)
    A = rng.normal(size=(3, 3))
    B = rng.normal(size=(3, 1))
    C = rng.normal(size=(1, 3))
    D = 0.7
    ptf = pulse_transfer_function(A, B, C, D, h=0.2)
    Phi, Gam = expm_zoh(A, B, 0.2)
    sysd = control.ss(Phi, Gam, C, [[D]], 0.2)
    tfd = control.ss2tf(sysd)
    od = np.atleast_1d(tfd.den[0][0]) / tfd.den[0][0][0]
    on = np.atleast_1d(tfd.num[0][0]) / tfd.den[0][0][0]
    np.testing.assert_allclose(floats(ptf.denominator), od, rtol=RTOL)
    np.testing.assert_allclose(floats(ptf.numerator), pad(on, 4), rtol=RTOL, atol=1e-12)
    assert float(ptf.numerator[0]) == pytest.approx(D, rel=1e-14)


def test_float_repeated_and_clustered_poles():
    """Repeated poles exact in the decimals and clustered ones (1e-7 apart)."""
    for den in ([1.0, 2.5, 2.0, 0.5],                      # (s + 1)^2 (s + 0.5)
                [1.0, 2.0000001, 1.0000001],               # -1, -1.0000001
                np.poly([-1, -1.0000001, -1.0000002]).tolist()):
        ptf = pulse_transfer_function_tf([1.0], den, h=0.5)
        assert_tf_matches(ptf, [1.0], den, 0.5, rtol=1e-8)


def test_float_symbolic_mix_and_exact_unchanged():
    a = sp.Symbol("a", positive=True)
    ptf = pulse_transfer_function_tf([1.0], [1.0, a, 0.0], h=0.5)
    ref = pulse_transfer_function_tf([1], [1, a, 0], h=sp.Rational(1, 2))
    assert ptf.numerator[0].has(sp.Float) and ptf.denominator[0].is_Float
    for got, want in zip(ptf.numerator + ptf.denominator, ref.numerator + ref.denominator):
        assert float(got.subs(a, 3)) == pytest.approx(float(want.subs(a, 3)), rel=1e-13)
    # exact inputs stay exact
    ptf = pulse_transfer_function_tf(1, s**2, h=sp.Rational(1, 2))
    assert ptf.numerator == (sp.Rational(1, 8), sp.Rational(1, 8))
    assert not any(c.has(sp.Float) for c in ptf.numerator + ptf.denominator)


def test_float_path_loads_no_numpy():
    code = (
        "import sys; from derive.sampling import pulse_transfer_function_tf, zoh; "
        "from derive.diophantine import solve_diophantine; from derive.symbols import q; "
        "pulse_transfer_function_tf([1.0], [1.0, 0.2, 4.01, 0.7], h=0.1); "
        "solve_diophantine(q**2 - 0.5*q, 0.3*q + 0.1, q**3); "
        "print('numpy' in sys.modules, 'casadi' in sys.modules)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True)
    assert out.stdout.split() == ["False", "False"]


# --------------------------------------------------------------------------- property test
@st.composite
def float_plants(draw):
    n = draw(st.integers(1, 3))
    poles = draw(st.lists(st.floats(-4, -0.1), min_size=n, max_size=n))
    num = draw(st.lists(st.floats(-3, 3).filter(lambda v: abs(v) > 0.05), min_size=1,
                        max_size=n))
    hv = draw(st.floats(0.05, 1.0))
    return np.poly(poles).tolist(), num, hv


@settings(max_examples=10, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(float_plants())
def test_property_float_zoh_vs_cont2discrete(plant):
    den, num, hv = plant
    ptf = pulse_transfer_function_tf(num, den, h=hv)
    n_d, d_d, _ = scipy.signal.cont2discrete((num, den), hv, method="zoh")
    n_d = np.atleast_2d(n_d)[0]
    n = len(d_d)
    # the oracle itself loses digits when poles cluster; 1e-7 is its accuracy here
    np.testing.assert_allclose(floats(ptf.denominator), d_d / d_d[0], rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(pad(floats(ptf.numerator), n), pad(n_d, n) / d_d[0], rtol=1e-7,
                               atol=1e-9)


# --------------------------------------------------------------------------- Diophantine, float
def _np_sylvester(a, b, ac):
    """Minimum-degree R, S of A R + B S = Ac by a NumPy least-squares Sylvester solve."""
    na, nb = len(a) - 1, len(b) - 1
    dR, dS = len(ac) - 1 - na, na - 1
    n_eq = len(ac)
    M = np.zeros((n_eq, dR + dS + 2))
    for i in range(dR + 1):
        M[i:i + na + 1, i] = a
    for j in range(dS + 1):
        off = n_eq - (nb + 1) - (dS - j)
        M[off:off + nb + 1, dR + 1 + j] = b
    x, *_ = np.linalg.lstsq(M, ac, rcond=None)
    return x[: dR + 1], x[dR + 1:]


def test_random_float_diophantine_vs_numpy():
    rng = np.random.default_rng(11)
    for _ in range(5):
        n = int(rng.integers(2, 4))
        a = np.poly(rng.uniform(-1.5, 1.5, n))
        b = rng.uniform(0.5, 2) * np.poly(rng.uniform(-1.5, 1.5, n - 1))
        ac = np.poly(rng.uniform(-0.9, 0.9, 2 * n - 1))
        A, B, Ac = (sp.Poly(c.tolist(), q).as_expr() for c in (a, b, ac))
        R, S = solve_diophantine(A, B, Ac)
        for c in sp.Poly(R, q).all_coeffs() + sp.Poly(S, q).all_coeffs():
            assert c.is_Float or c == 1
        assert_poly_identity(A, R, B, S, Ac)
        r_ref, s_ref = _np_sylvester(a, b, ac)
        np.testing.assert_allclose(np_coeffs(R), r_ref, rtol=1e-7, atol=1e-9)
        np.testing.assert_allclose(pad(np_coeffs(S), len(s_ref)), s_ref, rtol=1e-7, atol=1e-9)
        # and equal to the exact-rational solution
        Rx, Sx = solve_diophantine(*(sp.Poly([exact(v) for v in c], q).as_expr()
                                     for c in (a, b, ac)))
        np.testing.assert_allclose(np_coeffs(R), real_values(sp.Poly(Rx, q).all_coeffs()),
                                   rtol=1e-13)


@pytest.mark.parametrize("cancel", ["all", "none", "stable"])
def test_random_float_pole_placement(cancel):
    rng = np.random.default_rng({"all": 1, "none": 2, "stable": 3}[cancel])
    for _ in range(3):
        a = np.poly(rng.uniform(-1.2, 1.2, 2))
        b = rng.uniform(0.2, 1) * np.poly(rng.uniform(-1.5, 1.5, 1))
        am = np.poly(rng.uniform(0.1, 0.8, 2))
        A, B, Am = (sp.Poly(c.tolist(), q).as_expr() for c in (a, b, am))
        d = minimum_degree_pole_placement(A, B, Am, cancel=cancel)
        assert_poly_identity(d.A, d.R, d.B, d.S, d.Ac)
        np.testing.assert_allclose(np_coeffs(d.Ac), np_coeffs(d.Bplus * d.A0 * d.Am),
                                   rtol=1e-13)
        assert float(d.closed_loop.subs(q, 1)) == pytest.approx(1.0, rel=1e-12)
        # the closed loop B T / (A R + B S) is Bm / Am at a few points
        for z in (0.3 + 0.4j, -0.7, 1.9j):
            cl = complex((d.B * d.T / (d.A * d.R + d.B * d.S)).subs(q, z))
            assert cl == pytest.approx(complex((d.Bm / d.Am).subs(q, z)), rel=1e-10)


def test_float_output_feedback_design():
    d = continuous_output_feedback_design(b0=1 / 0.0552, zeta=0.7, wn=2.0, a0=3.0)
    x = continuous_output_feedback_design(b0=exact(1 / 0.0552), zeta=sp.Rational(7, 10),
                                          wn=2, a0=3)
    for name in ("r1", "s0", "s1", "t0", "t1"):
        assert getattr(d, name).is_Float
        assert float(getattr(d, name)) == pytest.approx(float(getattr(x, name)), rel=1e-14)
    b0 = 1 / 0.0552
    got = np.roots(np.polyadd(np.polymul([1, 0, 0], np_coeffs(d.R, s)),
                              b0 * np_coeffs(d.S, s)))
    want = np.concatenate([np.roots([1, 2.8, 4.0]), [-3.0]])
    np.testing.assert_allclose(np.sort_complex(got), np.sort_complex(want), atol=1e-9)


def test_float_ackermann_vs_control():
    rng = np.random.default_rng(5)
    for n in (2, 3):
        A = rng.normal(size=(n, n))
        B = rng.normal(size=(n, 1))
        poles = -rng.uniform(0.5, 3, n)
        coeffs = np.poly(poles).tolist()
        K = ackermann(A, B, coeffs)
        np.testing.assert_allclose(floats(K), control.acker(A, B, poles).ravel(), rtol=1e-8)
        np.testing.assert_allclose(np.sort(np.linalg.eigvals(A - B @ floats(K)[None, :]).real),
                                   np.sort(poles), rtol=1e-8)
