"""Tests of derive.diophantine (paper Eq. 24-29 and 47-50) against independent oracles."""

from __future__ import annotations

import math

import control
import numpy as np
import pytest
import sympy as sp
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from derive._checks import (
    CausalityError,
    CompatibilityError,
    CoprimeError,
    DegreeError,
    DeriveError,
)
from derive.diophantine import (
    OutputFeedbackDesign,
    PolePlacementDesign,
    continuous_output_feedback_design,
    minimum_degree_pole_placement,
    solve_diophantine,
)
from derive.symbols import I_x, q, s

am1, am2, bm0 = sp.symbols("a_m1 a_m2 b_m0")
a1, a2, b0s, b1s = sp.symbols("a1 a2 b0 b1")
H = sp.Rational(1, 2)  # sampling period of the paper's STR (Section IV-B)
# Eq. 20 with h = 1/2: H(q) = (h^2/(2I) q + h^2/(2I)) / (q^2 - 2 q + 1).
B0_PAPER = H**2 / (2 * I_x)
A_PAPER = q**2 - 2 * q + 1
B_PAPER = B0_PAPER * q + B0_PAPER
AM_SYM = q**2 + am1 * q + am2


def _coeffs(expr, var=q):
    """Descending float coefficients of a numeric polynomial."""
    return [float(c) for c in sp.Poly(sp.expand(expr), var).all_coeffs()]


def _zero(expr) -> bool:
    return sp.simplify(sp.expand(expr)) == 0


def _discrete_model_formula(omega, zeta, h):
    """Sampled poles exp(s_i h) of s^2 + 2 zeta omega s + omega^2 (Eq. 22-23), exact."""
    am1_ = -2 * sp.exp(-zeta * omega * h) * sp.cos(omega * h * sp.sqrt(1 - zeta**2))
    am2_ = sp.exp(-2 * zeta * omega * h)
    return am1_, am2_, 1 + am1_ + am2_


# ----------------------------------------------------------------------------- paper
def test_eq21_b0_is_0125_over_I():
    assert sp.simplify(B0_PAPER - sp.Rational(125, 1000) / I_x) == 0


def test_eq26_paper_plant_symbolic_model():
    d = minimum_degree_pole_placement(A_PAPER, B_PAPER, AM_SYM, bm0 * q, cancel="all")
    assert isinstance(d, PolePlacementDesign)
    b0 = B0_PAPER
    assert d.cancel == "all"
    assert _zero(d.Bplus - (q + 1))
    assert _zero(d.Bminus - b0)
    assert d.A0 == 1
    assert d.R_prime == 1
    assert _zero(d.R - (q + 1))  # step 8: R = q + b1/b0 = q + 1
    # Eq. 26 with a1 = -2, a2 = 1.
    assert _zero(d.S - (((am1 + 2) * q + (am2 - 1)) / b0))
    assert _zero(d.T - bm0 / b0 * q)  # step 5
    assert _zero(d.Bm_prime - bm0 / b0 * q)  # step 4
    assert d.degrees == {
        "A": 2, "B": 1, "Am": 2, "Bm": 1, "A0": 0, "Bplus": 1, "Bminus": 0,
        "R": 1, "S": 1, "T": 1,
    }
    assert _zero(sp.cancel(d.closed_loop - bm0 * q / AM_SYM))


def test_eq26_fully_symbolic():
    A = q**2 + a1 * q + a2
    B = b0s * q + b1s
    d = minimum_degree_pole_placement(A, B, AM_SYM, bm0 * q)
    assert _zero(d.R - (q + b1s / b0s))  # Eq. 27: R = q + b1/b0
    assert _zero(d.S - ((am1 - a1) / b0s * q + (am2 - a2) / b0s))  # Eq. 26
    assert _zero(d.T - bm0 / b0s * q)
    assert _zero(d.characteristic - d.Ac)
    assert _zero(sp.cancel(d.closed_loop - bm0 * q / AM_SYM))


def test_eq25_as_printed_is_not_the_closed_loop_identity():
    """Erratum E4: A R + B S = B+ A0 Am holds identically, the printed Eq. 25 does not."""
    d = minimum_degree_pole_placement(A_PAPER, B_PAPER, AM_SYM, bm0 * q)
    real = sp.expand(d.A * d.R + d.B * d.S - d.Bplus * d.A0 * d.Am)
    printed = sp.expand(d.A * d.R + d.B * d.S - d.A0 * d.Am)
    assert real == 0
    assert printed != 0
    assert _zero(printed - d.eq25_residual)
    assert _zero(printed - q * AM_SYM)  # (B+ - 1) A0 Am with B+ = q + 1, A0 = 1
    assert sp.degree(d.A * d.R + d.B * d.S, q) == 3 != sp.degree(d.A0 * d.Am, q)
    # the degree-consistent form that the design actually solves
    assert _zero(d.A * d.R_prime + d.Bminus * d.S - d.A0 * d.Am)


def test_paper_numbers_eq23_and_numeric_design():
    am1_, am2_, bm0_ = _discrete_model_formula(1, sp.Rational(7, 10), H)
    # cross-check the exact expressions against a plain-float evaluation of the formula
    f_am1 = -2 * math.exp(-0.35) * math.cos(0.5 * math.sqrt(0.51))
    f_am2 = math.exp(-0.7)
    assert float(am1_) == pytest.approx(f_am1, abs=1e-14)
    assert float(am2_) == pytest.approx(f_am2, abs=1e-14)
    # Eq. 23 printed values (rounded to 4 decimals)
    assert round(float(bm0_), 4) == 0.1761
    assert round(float(am1_), 4) == -1.3205
    assert round(float(am2_), 4) == 0.4966

    inertia = sp.Rational(552, 10000)
    b0 = B0_PAPER.subs(I_x, inertia)
    Am = q**2 + am1_ * q + am2_
    d = minimum_degree_pole_placement(A_PAPER.subs(I_x, inertia), B_PAPER.subs(I_x, inertia),
                                      Am, bm0_ * q)
    s0, s1 = _coeffs(d.S)
    assert s0 == pytest.approx(float((am1_ + 2) / b0), rel=1e-12)
    assert s1 == pytest.approx(float((am2_ - 1) / b0), rel=1e-12)
    assert _coeffs(d.R) == pytest.approx([1.0, 1.0])
    assert _coeffs(d.T) == pytest.approx([float(bm0_ / b0), 0.0])

    # closed-loop poles: roots of A R + B S are the model poles plus the cancelled zero -1
    char_roots = np.sort_complex(np.roots(_coeffs(d.characteristic)))
    expected = np.sort_complex(np.concatenate([np.roots(_coeffs(Am)), [-1.0]]))
    np.testing.assert_allclose(char_roots, expected, atol=1e-9)

    # python-control: y/uc = (T/R) * feedback(B/A, S/R) equals Bm/Am on the unit circle
    plant = control.tf(_coeffs(d.B), _coeffs(d.A), 0.5)
    feedforward = control.tf(_coeffs(d.T), _coeffs(d.R), 0.5)
    feedback_ = control.tf(_coeffs(d.S), _coeffs(d.R), 0.5)
    loop = feedforward * control.feedback(plant, feedback_)
    model = control.tf(_coeffs(d.Bm), _coeffs(Am), 0.5)
    for w in (0.05, 0.3, 1.0, 3.0, 6.0):
        z = np.exp(1j * w * 0.5)
        assert complex(loop(z)) == pytest.approx(complex(model(z)), rel=1e-8, abs=1e-10)
    assert float(np.real(control.dcgain(model))) == pytest.approx(1.0, rel=1e-12)


def test_discrete_model_matches_specs_module():
    specs = pytest.importorskip("derive.specs")
    model = specs.discrete_reference_model(1, sp.Rational(7, 10), H)
    am1_, am2_, bm0_ = _discrete_model_formula(1, sp.Rational(7, 10), H)
    assert float(model.am1) == pytest.approx(float(am1_), rel=1e-12)
    assert float(model.am2) == pytest.approx(float(am2_), rel=1e-12)
    assert float(model.bm0) == pytest.approx(float(bm0_), rel=1e-12)
    d = minimum_degree_pole_placement(A_PAPER, B_PAPER, model.Am, model.Bm)
    assert _zero(d.R - (q + 1))
    assert _zero(d.characteristic - d.Ac)


# ----------------------------------------------------------------------------- non-cancelling
def test_non_cancelling_design_paper_plant():
    d = minimum_degree_pole_placement(A_PAPER, B_PAPER, AM_SYM, cancel="none")
    beta = AM_SYM.subs(q, 1) / B_PAPER.subs(q, 1)
    assert d.cancel == "none"
    assert d.Bplus == 1
    assert _zero(d.Bminus - B_PAPER)
    assert d.A0 == q  # default A0 = q**(deg A - 1)
    assert _zero(d.Bm - beta * B_PAPER)
    assert d.degrees["R"] == d.degrees["S"] == d.degrees["T"] == 1
    assert _zero(d.characteristic - d.A0 * d.Am)
    assert _zero(d.characteristic - d.Ac)
    # closed loop = beta B- A0 / (A0 Am) = beta B- / Am, unity static gain
    assert _zero(sp.cancel(d.closed_loop - beta * B_PAPER / AM_SYM))
    assert _zero(sp.cancel(d.B * d.T / d.characteristic - beta * B_PAPER * q / (q * AM_SYM)))
    assert _zero(d.closed_loop.subs(q, 1) - 1)


def test_non_cancelling_controller_pole_inside_unit_circle():
    """Erratum E5: cancel='all' gives R = q + 1 (on the unit circle), 'none' does not."""
    am1_, am2_, _ = _discrete_model_formula(1, sp.Rational(7, 10), H)
    Am = q**2 + am1_ * q + am2_
    B = B_PAPER.subs(I_x, sp.Rational(552, 10000))
    paper = minimum_degree_pole_placement(A_PAPER, B, Am)
    assert np.abs(np.roots(_coeffs(paper.R))) == pytest.approx([1.0])
    for A0 in (None, q - sp.Rational(1, 2)):
        d = minimum_degree_pole_placement(A_PAPER, B, Am, cancel="none", A0=A0)
        assert np.all(np.abs(np.roots(_coeffs(d.R))) < 1)
        np.testing.assert_allclose(
            np.sort_complex(np.roots(_coeffs(d.characteristic))),
            np.sort_complex(np.roots(_coeffs(sp.expand(d.A0 * Am)))), atol=1e-9)
        assert float(d.closed_loop.subs(q, 1)) == pytest.approx(1.0, rel=1e-12)


def test_user_observer_a0():
    d = minimum_degree_pole_placement(A_PAPER, B_PAPER, AM_SYM, cancel="none",
                                      A0=q - sp.Rational(1, 2))
    assert _zero(d.A0 - (q - sp.Rational(1, 2)))
    assert _zero(d.characteristic - (q - sp.Rational(1, 2)) * AM_SYM)
    beta = AM_SYM.subs(q, 1) / B_PAPER.subs(q, 1)
    assert _zero(sp.cancel(d.closed_loop - beta * B_PAPER / AM_SYM))


def test_stable_cancellation():
    # zero at -1 (unit circle) is not cancelled: same as "none"
    d = minimum_degree_pole_placement(A_PAPER, B_PAPER, AM_SYM, cancel="stable")
    assert d.Bplus == 1 and d.cancel == "stable"
    # symbolic B: treated as "none"
    d = minimum_degree_pole_placement(q**2 + a1 * q + a2, b0s * q + b1s, AM_SYM, cancel="stable")
    assert d.Bplus == 1
    # numeric B with zeros 1/2 (inside), (-1 +- sqrt 5)/2 (one inside, one outside)
    A = (q - 1) * (q - 2) * (q + 3)
    B = 3 * (q**2 + q - 1) * (q - sp.Rational(1, 2))
    Am = (q - sp.Rational(1, 4)) * (q - sp.Rational(1, 3)) * (q + sp.Rational(1, 5))
    d = minimum_degree_pole_placement(A, B, Am, cancel="stable")
    assert _zero(d.Bplus * d.Bminus - B)
    assert sp.Poly(d.Bplus, q).LC() == 1
    assert np.all(np.abs(np.roots(_coeffs(d.Bplus))) < 1)
    assert np.all(np.abs(np.roots(_coeffs(d.Bminus))) >= 1)
    assert d.degrees["Bplus"] == 2 and d.degrees["Bminus"] == 1
    assert _zero(d.characteristic - d.Ac)
    assert _zero(sp.cancel(d.closed_loop - d.Bm / Am, extension=True))
    np.testing.assert_allclose(
        np.sort(np.abs(np.roots(_coeffs(d.characteristic)))),
        np.sort(np.abs(np.concatenate([np.roots(_coeffs(d.Bplus * d.A0)), [0.25, 1 / 3, 0.2]]))),
        atol=1e-9)


def test_explicit_bplus_is_normalized_and_matches_all():
    d = minimum_degree_pole_placement(A_PAPER, B_PAPER, AM_SYM, bm0 * q, Bplus=2 * q + 2)
    ref = minimum_degree_pole_placement(A_PAPER, B_PAPER, AM_SYM, bm0 * q)
    assert d.cancel == "explicit"
    assert _zero(d.Bplus - (q + 1))
    for name in ("R", "S", "T", "Bminus", "A0"):
        assert _zero(getattr(d, name) - getattr(ref, name)), name


DESIGNS = [
    dict(A=A_PAPER, B=B_PAPER, Am=AM_SYM, Bm=bm0 * q, cancel="all"),
    dict(A=A_PAPER, B=B_PAPER, Am=AM_SYM, Bm=None, cancel="all"),
    dict(A=A_PAPER, B=B_PAPER, Am=AM_SYM, Bm=None, cancel="none"),
    dict(A=q**2 + a1 * q + a2, B=b0s * q + b1s, Am=AM_SYM, Bm=None, cancel="none",
         A0=q - sp.Rational(1, 3)),
    dict(A=q**3 - q, B=q + sp.Rational(1, 2), Am=(q - sp.Rational(1, 5)) ** 3, Bm=None,
         cancel="stable"),
    dict(A=q**3 - q, B=q + sp.Rational(1, 2), Am=(q - sp.Rational(1, 5)) ** 2, Bm=None,
         cancel="all"),
]


@pytest.mark.parametrize("kw", DESIGNS)
def test_residual_and_closed_loop_every_design(kw):
    kw = dict(kw)
    is_default_bm = kw["Bm"] is None
    d = minimum_degree_pole_placement(kw.pop("A"), kw.pop("B"), kw.pop("Am"), kw.pop("Bm"), **kw)
    # sp.cancel after sp.expand: symbolic designs have rational-function coefficients
    assert sp.cancel(sp.expand(d.A * d.R + d.B * d.S - d.Ac)) == 0
    assert sp.cancel(sp.expand(d.Bplus * d.A0 * d.Am - d.Ac)) == 0
    assert sp.cancel(sp.expand(d.Bplus * d.Bminus - d.B)) == 0
    assert sp.cancel(sp.expand(d.Bminus * d.Bm_prime - d.Bm)) == 0
    assert sp.cancel(d.closed_loop - d.Bm / d.Am) == 0
    assert d.degrees["S"] <= d.degrees["R"] and d.degrees["T"] <= d.degrees["R"]
    assert d.degrees["S"] < d.degrees["A"]
    # the default Bm (Bm=None) gives unity static gain
    if is_default_bm:
        assert sp.simplify(d.closed_loop.subs(q, 1) - 1) == 0


# ----------------------------------------------------------------------------- Eq. 47-50
def test_eq50_exact():
    b0, zeta, wn, a0 = sp.symbols("b_0 zeta omega_n a_0", positive=True)
    d = continuous_output_feedback_design(b0=b0, zeta=zeta, wn=wn, a0=a0)
    assert isinstance(d, OutputFeedbackDesign)
    assert _zero(d.r1 - (2 * zeta * wn + a0))
    assert _zero(d.s0 - (2 * zeta * wn * a0 + wn**2) / b0)
    assert _zero(d.s1 - a0 * wn**2 / b0)
    assert _zero(d.t0 - wn**2 / b0)
    assert _zero(d.t1 - a0 * wn**2 / b0)
    assert _zero(d.r1_prime - 2 * zeta * wn)
    Am = s**2 + 2 * zeta * wn * s + wn**2
    assert _zero(d.A0 - (s + a0))
    assert _zero(d.R - (s + d.r1))
    assert _zero(d.S - (d.s0 * s + d.s1))
    assert _zero(d.T - d.t0 * (s + a0))
    assert _zero(d.T - (d.t0 * s + d.t1))
    # Eq. 49: A R1 + b0 S = A0 Am
    assert sp.expand(s**2 * d.R + b0 * d.S - (s + a0) * Am) == 0
    # closed loop b0 T / (A R1 + b0 S) = wn^2 / Am (Eq. 46)
    assert sp.cancel(d.closed_loop - wn**2 / Am) == 0
    # same result from the general pole-placement routine
    g = minimum_degree_pole_placement(s**2, b0, Am, wn**2, var=s, A0=s + a0)
    for name in ("R", "S", "T"):
        assert _zero(getattr(g, name) - getattr(d, name)), name


def test_eq54_control_law_realizes_R_equals_A0_plus_r1_prime():
    """u = -theta^T (P1 phi), phi = (1/P)[u, s y, y, -s uc, -uc], P = A0 Am, P1 = Am.

    Multiplying by A0: A0 u = -(r1' u + S y - T uc), i.e. (A0 + r1') u = T uc - S y,
    which is Eq. 47 iff A0 + r1' = R.
    """
    b0, zeta, wn, a0 = sp.symbols("b_0 zeta omega_n a_0", positive=True)
    U, Y, UC = sp.symbols("U Y U_c")
    d = continuous_output_feedback_design(b0=b0, zeta=zeta, wn=wn, a0=a0)
    theta = sp.Matrix([d.r1_prime, d.s0, d.s1, d.t0, d.t1])
    P = (s + a0) * (s**2 + 2 * zeta * wn * s + wn**2)
    P1 = s**2 + 2 * zeta * wn * s + wn**2
    phi = sp.Matrix([U, s * Y, Y, -s * UC, -UC]) / P
    law = U + (theta.T * (P1 * phi))[0, 0]  # u + theta^T P1 phi = 0
    eq47 = d.R * U + d.S * Y - d.T * UC  # R u - T uc + S y = 0
    assert sp.simplify(law * d.A0 - eq47) == 0
    assert _zero(d.A0 + d.r1_prime - d.R)
    # the naive choice theta_1 = r1 does not realize the controller
    wrong = theta.copy()
    wrong[0] = d.r1
    law_wrong = U + (wrong.T * (P1 * phi))[0, 0]
    assert sp.simplify(law_wrong * d.A0 - eq47) != 0


def test_eq50_numeric_closed_loop_poles_python_control():
    inertia, zeta, wn, a0 = 0.0552, 0.7, 2.0, 3.0
    d = continuous_output_feedback_design(
        b0=1 / sp.Rational(552, 10000), zeta=sp.Rational(7, 10), wn=2, a0=3)
    b0 = 1 / inertia
    plant = control.tf([b0], [1, 0, 0])
    loop = control.tf(_coeffs(d.T, s), _coeffs(d.R, s)) * control.feedback(
        plant, control.tf(_coeffs(d.S, s), _coeffs(d.R, s)))
    model = control.tf([wn**2], [1, 2 * zeta * wn, wn**2])
    for w in (0.1, 1.0, 2.0, 10.0):
        assert complex(loop(1j * w)) == pytest.approx(complex(model(1j * w)), rel=1e-9)
    expected = np.concatenate([np.roots([1, 2 * zeta * wn, wn**2]), [-a0]])
    got = np.roots(np.polyadd(np.polymul([1, 0, 0], _coeffs(d.R, s)),
                              b0 * np.array(_coeffs(d.S, s))))
    np.testing.assert_allclose(np.sort_complex(got), np.sort_complex(expected), atol=1e-9)


@pytest.mark.parametrize(
    "kw, err, start",
    [
        (dict(b0=0, zeta=0.7, wn=1, a0=1), DeriveError, "b0:"),
        (dict(b0=1, zeta=-0.7, wn=1, a0=1), DeriveError, "zeta:"),
        (dict(b0=1, zeta=0.7, wn=0, a0=1), DeriveError, "wn:"),
        (dict(b0=1, zeta=0.7, wn=1, a0=-1), DeriveError, "a0:"),
        (dict(b0="x", zeta=0.7, wn=1, a0=1), TypeError, "b0:"),
    ],
)
def test_output_feedback_bad_inputs(kw, err, start):
    with pytest.raises(err) as info:
        continuous_output_feedback_design(**kw)
    assert str(info.value).startswith(start)


# ----------------------------------------------------------------------------- oracles
def _numpy_sylvester_solve(a, b, ac):
    """Independent oracle: unknowns [R desc, S desc], columns built by np.convolve."""
    n = len(a) - 1
    deg_r = len(ac) - 1 - n
    deg_s = n - 1
    cols = []
    for i in range(deg_r + 1):
        e = np.zeros(deg_r + 1)
        e[i] = 1
        cols.append(np.convolve(a, e))
    for j in range(deg_s + 1):
        e = np.zeros(deg_s + 1)
        e[j] = 1
        cols.append(np.convolve(b, e))
    size = len(ac)
    M = np.column_stack([np.concatenate([np.zeros(size - len(c)), c]) for c in cols])
    x, *_ = np.linalg.lstsq(M, np.asarray(ac, float), rcond=None)
    return x[: deg_r + 1], x[deg_r + 1:]


def test_solve_diophantine_matches_numpy_lstsq():
    rng = np.random.default_rng(20240607)
    checked = 0
    while checked < 6:
        n = int(rng.integers(2, 5))
        m = int(rng.integers(0, n))
        a = np.concatenate([[1], rng.integers(-4, 5, n)]).astype(float)
        b = np.concatenate([[rng.choice([-3, -2, -1, 1, 2, 3])], rng.integers(-4, 5, m)])
        ac = np.poly(rng.uniform(-0.9, 0.9, 2 * n - 1))
        A = sum(sp.Integer(int(c)) * q ** (n - k) for k, c in enumerate(a))
        B = sum(sp.Integer(int(c)) * q ** (m - k) for k, c in enumerate(b))
        if sp.degree(sp.gcd(A, B), q) > 0:
            continue
        Ac = sum(sp.Float(c, 30) * q ** (2 * n - 1 - k) for k, c in enumerate(ac))
        R, S = solve_diophantine(A, B, Ac)
        r_ref, s_ref = _numpy_sylvester_solve(a, b.astype(float), ac)
        r = _coeffs(R)
        s_ = [float(sp.Poly(S, q).coeff_monomial(q**k)) for k in range(n - 1, -1, -1)]
        np.testing.assert_allclose(r, r_ref, rtol=1e-7, atol=1e-8)
        np.testing.assert_allclose(s_, s_ref, rtol=1e-7, atol=1e-8)
        # and the closed-loop poles are the requested ones
        char = np.polyadd(np.polymul(a, r), np.polymul(b, s_))
        np.testing.assert_allclose(char, ac, atol=1e-8)
        checked += 1


_coef = st.integers(-6, 6)
_nonzero = st.integers(-6, 6).filter(lambda v: v != 0)
_root = st.fractions(min_value=-3, max_value=3, max_denominator=4)


@st.composite
def _coprime_problem(draw):
    n = draw(st.integers(1, 3))
    m = draw(st.integers(0, n - 1))
    a = [draw(_nonzero)] + [draw(_coef) for _ in range(n)]
    b = [draw(_nonzero)] + [draw(_coef) for _ in range(m)]
    if draw(st.booleans()):  # rational coefficients too
        b = [sp.Rational(c, 3) for c in b]
    roots = [draw(_root) for _ in range(2 * n - 1)]
    A = sum(sp.sympify(c) * q ** (n - k) for k, c in enumerate(a))
    B = sum(sp.sympify(c) * q ** (m - k) for k, c in enumerate(b))
    Ac = sp.expand(sp.Mul(*[q - sp.Rational(r.numerator, r.denominator) for r in roots]))
    return A, B, Ac, n


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.filter_too_much])
@given(_coprime_problem())
def test_property_residual_zero_and_minimum_degree(problem):
    A, B, Ac, n = problem
    assume(sp.degree(sp.gcd(A, B), q) == 0)
    R, S = solve_diophantine(A, B, Ac)
    assert sp.expand(A * R + B * S - Ac) == 0
    assert sp.degree(S, q) < n
    assert sp.degree(R, q) == sp.degree(Ac, q) - n


def test_symbolic_coefficients():
    R, S = solve_diophantine(q**2 + a1 * q + a2, b0s * q + b1s, q**3 + am1 * q**2 + am2 * q)
    assert sp.simplify(sp.expand((q**2 + a1 * q + a2) * R + (b0s * q + b1s) * S
                                 - (q**3 + am1 * q**2 + am2 * q))) == 0
    assert sp.degree(S, q) <= 1 and sp.degree(R, q) == 1


def test_user_degrees_non_minimal():
    A, B = q**2 - 2 * q + 1, q + 1
    Ac = q**4
    R, S = solve_diophantine(A, B, Ac, deg_R=2, deg_S=1)
    assert sp.expand(A * R + B * S - Ac) == 0
    R2, S2 = solve_diophantine(A, B, q**2 * (q - sp.Rational(1, 2)), deg_R=2)
    assert sp.expand(A * R2 + B * S2 - q**2 * (q - sp.Rational(1, 2))) == 0


# ----------------------------------------------------------------------------- bad input
AM_NUM = q**2 - q + sp.Rational(1, 2)


@pytest.mark.parametrize(
    "call, err, start",
    [
        (lambda: solve_diophantine((q - 1) ** 2, q - 1, q**3), CoprimeError, "A, B:"),
        (lambda: solve_diophantine((q - 1) ** 2, q - 1, (q - 1) * q**2), CoprimeError, "A, B:"),
        (lambda: solve_diophantine(q**2, q + 1, q), DegreeError, "Ac:"),
        (lambda: solve_diophantine(q**2 - 2 * q + 1, q**2 + 1, q**2, deg_R=0), DegreeError,
         "deg_R:"),
        (lambda: solve_diophantine(q**2 - 2 * q + 1, q + 1, q**3, deg_S=0), DegreeError,
         "deg_S:"),
        (lambda: solve_diophantine(q**2 - 2 * q + 1, q + 1, q**3, deg_R=1, deg_S=2),
         DegreeError, "deg_S:"),
        (lambda: solve_diophantine(q**2 - 2 * q + 1, q + 1, q**3, deg_R=-1), DegreeError,
         "deg_R:"),
        (lambda: solve_diophantine(q**2 - 2 * q + 1, q + 1, q**3, deg_R=1.5), TypeError,
         "deg_R:"),
        (lambda: solve_diophantine(sp.Integer(3), q + 1, q**3), DegreeError, "A:"),
        (lambda: solve_diophantine(q**2, 0, q**3), DegreeError, "B:"),
        (lambda: solve_diophantine(q**2 - 1, 1 / q, q**3), TypeError, "B:"),
        (lambda: solve_diophantine(sp.sin(q), q, q**3), TypeError, "A:"),
        (lambda: solve_diophantine(q**2, q + 1, "x"), TypeError, "Ac:"),
        (lambda: solve_diophantine(q**2, q + 1, q**3, var="q"), TypeError, "var:"),
        (lambda: minimum_degree_pole_placement((q - 1) ** 2, q - 1, AM_NUM), CoprimeError,
         "A, B:"),
        (lambda: minimum_degree_pole_placement(A_PAPER, B_PAPER, AM_NUM, q**2),
         CompatibilityError, "Am, Bm: pole excess deg Am - deg Bm = 0 is smaller than the "
                             "process pole excess 1"),
        (lambda: minimum_degree_pole_placement(A_PAPER, B_PAPER, AM_NUM, q, cancel="none"),
         CompatibilityError, "Bm:"),
        (lambda: minimum_degree_pole_placement(A_PAPER, B_PAPER, AM_NUM, cancel="maybe"),
         DeriveError, "cancel:"),
        (lambda: minimum_degree_pole_placement(A_PAPER, B_PAPER, AM_NUM, cancel=1),
         TypeError, "cancel:"),
        (lambda: minimum_degree_pole_placement(A_PAPER, B_PAPER, AM_NUM, cancel="none",
                                               A0=sp.Integer(1)), CausalityError, "A0:"),
        (lambda: minimum_degree_pole_placement(A_PAPER, q**3 + 1, AM_NUM), CausalityError,
         "B:"),
        (lambda: minimum_degree_pole_placement(A_PAPER, B_PAPER, AM_NUM, Bplus=q + 2),
         CompatibilityError, "Bplus:"),
        (lambda: minimum_degree_pole_placement(A_PAPER, q - 1, AM_NUM), CoprimeError,
         "A, B:"),
        (lambda: minimum_degree_pole_placement(q**2 + 1, q - 1, AM_NUM, cancel="none"),
         CompatibilityError, "B:"),
        (lambda: minimum_degree_pole_placement(A_PAPER, B_PAPER, 1 / q), TypeError, "Am:"),
        (lambda: minimum_degree_pole_placement(A_PAPER, B_PAPER, AM_NUM, sp.sin(q)),
         TypeError, "Bm:"),
        (lambda: minimum_degree_pole_placement(A_PAPER, B_PAPER, AM_NUM, A0=sp.exp(q)),
         TypeError, "A0:"),
    ],
)
def test_bad_inputs(call, err, start):
    with pytest.raises(err) as info:
        call()
    assert str(info.value).startswith(start), str(info.value)


def test_errors_are_value_or_type_errors():
    assert issubclass(CoprimeError, ValueError) and issubclass(CausalityError, ValueError)
    with pytest.raises(ValueError):
        solve_diophantine((q - 1) ** 2, q - 1, q**3)
