"""Oracle tests of the robust adaptation laws: derive.robust_adaptation (SymPy),
generated.robust_adaptation (the emitted arithmetic) and the switches the simulator computes
(sim.controllers.mrac_fsf.robust_rates, the dead zone ``|e|^2 > e0^2``).

Oracles: the laws written out in NumPy from their textbook statements (Ioannou & Sun 1996,
Goodwin & Sin 1984), evaluated on both sides of every switch (dead zone, box faces, trace
bounds); the SymPy expressions are evaluated by substitution at the same points.
"""

from __future__ import annotations

import math
from types import SimpleNamespace

import casadi as ca
import numpy as np
import pytest
import sympy as sp

from derive import robust_adaptation as dra
from generated import robust_adaptation as gra
from sim.controllers.mrac_fsf import projector, robust_rates

RNG = np.random.default_rng(18)


# ---------------------------------------------------------------- emitted laws vs NumPy
def test_emitted_leakage_laws_match_the_textbook_formulas():
    for _ in range(20):
        rate, th, tb, g, s, nu, en = RNG.normal(size=7)
        g, s, nu, en = abs(g) + 0.1, abs(s), abs(nu), abs(en)
        assert gra.sigma_modification(rate, th, tb, g, s) == pytest.approx(
            rate - s * g * (th - tb), rel=1e-12, abs=1e-14)
        assert gra.e_modification(rate, th, tb, g, nu, en) == pytest.approx(
            rate - nu * en * g * (th - tb), rel=1e-12, abs=1e-14)
        assert gra.dead_zone(rate, 1.0) == rate and gra.dead_zone(rate, 0.0) == 0.0
        assert gra.projected_rate(rate, 0.0) == rate and gra.projected_rate(rate, 1.0) == 0.0
    # leakage pulls towards theta_bar: the sign of the correction
    assert gra.sigma_modification(0.0, 2.0, 1.0, 3.0, 0.5) == pytest.approx(-1.5)
    assert gra.e_modification(0.0, 0.0, 1.0, 3.0, 0.5, 2.0) == pytest.approx(3.0)


def test_emitted_error_norm_and_projection_condition():
    e = (0.3, -1.7)
    assert gra.error_norm_squared(e) == pytest.approx(0.3 ** 2 + 1.7 ** 2)
    lo, hi = 0.02, 0.09
    for theta in (0.01, 0.02, 0.05, 0.09, 0.1):
        for rate in (-2.0, 0.0, 3.0):
            g, out = gra.projection_condition(theta, rate, lo, hi)
            assert g == pytest.approx((theta - lo) * (theta - hi), abs=1e-15)
            assert out == pytest.approx((2 * theta - lo - hi) * rate, abs=1e-15)
    # outside or on the box g >= 0; inside g < 0; outward > 0 points out of the box
    assert gra.projection_condition(0.1, 1.0, lo, hi)[0] > 0
    assert gra.projection_condition(0.05, 1.0, lo, hi)[0] < 0
    assert gra.projection_condition(hi, 1.0, lo, hi)[1] > 0      # at hi, increasing: out
    assert gra.projection_condition(lo, 1.0, lo, hi)[1] < 0      # at lo, increasing: in
    assert gra.projection_condition(lo, -1.0, lo, hi)[1] > 0     # at lo, decreasing: out


@pytest.mark.parametrize("v", [-1.0, 0.02 - 1e-9, 0.02, 0.05, 0.09, 0.09 + 1e-9, 4.0])
def test_emitted_discrete_projection_is_the_clamp(v):
    lo, hi = 0.02, 0.09
    got = gra.discrete_projection(v, lo, hi, float(v < lo), float(v > hi))
    assert got == pytest.approx(min(max(v, lo), hi), abs=1e-15)


def _p(P):
    """Upper triangle, row-major (the layout of istr.rls_update)."""
    return tuple(P[i, j] for i in range(4) for j in range(i, 4))


def _sym(p):
    P = np.zeros((4, 4))
    k = 0
    for i in range(4):
        for j in range(i, 4):
            P[i, j] = P[j, i] = p[k]
            k += 1
    return P


def test_emitted_covariance_guards_match_the_matrix_operations():
    A = RNG.normal(size=(4, 4))
    P = A @ A.T + 0.1 * np.eye(4)
    p = _p(P)
    assert gra.covariance_trace(p) == pytest.approx(np.trace(P))
    tmax = 0.4 * np.trace(P)
    bounded = _sym(gra.covariance_trace_bound(p, tmax, 1.0))
    assert bounded == pytest.approx(P * tmax / np.trace(P))
    assert np.trace(bounded) == pytest.approx(tmax)
    assert _sym(gra.covariance_trace_bound(p, tmax, 0.0)) == pytest.approx(P)
    reset = _sym(gra.covariance_reset(p, 7.5, 1.0))
    assert reset == pytest.approx(7.5 * np.eye(4))
    assert _sym(gra.covariance_reset(p, 7.5, 0.0)) == pytest.approx(P)


# ---------------------------------------------------------------- derivations vs NumPy
def _num(expr, subs):
    return float(sp.N(expr.xreplace(subs)))


def test_derived_scalar_laws_evaluate_to_the_formulas():
    th = sp.Matrix(sp.symbols("t1:3"))
    tb = sp.Matrix(sp.symbols("b1:3"))
    r = sp.Matrix(sp.symbols("r1:3"))
    G = sp.diag(2, 5)
    vals = {th[0]: 0.3, th[1]: -1.0, tb[0]: 0.1, tb[1]: 0.4, r[0]: 1.5, r[1]: -0.5}
    sig = dra.sigma_modification(r, th, tb, G, sp.Rational(1, 4))
    emod = dra.e_modification(r, th, tb, G, 3, sp.Rational(1, 2))
    for i, g in enumerate((2, 5)):
        t, b, rr = vals[th[i]], vals[tb[i]], vals[r[i]]
        assert _num(sig[i], vals) == pytest.approx(rr - 0.25 * g * (t - b))
        assert _num(emod[i], vals) == pytest.approx(rr - 3 * 0.5 * g * (t - b))
    dz = dra.dead_zone(r, 0)
    assert dz == sp.zeros(2, 1)
    assert dra.dead_zone(r, 1) == r
    # a scalar Gamma is Gamma I
    assert dra.sigma_modification(r, th, tb, 2, 1) == r - 2 * (th - tb)


def test_derived_projection_removes_the_outward_component():
    t = sp.Matrix(sp.symbols("u1:3"))
    y = sp.Matrix([sp.Symbol("y1"), sp.Symbol("y2")])
    G = sp.diag(3, 2)
    res = dra.box_projection(y, t, G, 1, 4, index=0)
    assert sp.expand(res.g - (t[0] - 1) * (t[0] - 4)) == 0
    assert res.grad == sp.Matrix([2 * t[0] - 5, 0])
    assert sp.expand(res.outward - (2 * t[0] - 5) * 3 * y[0]) == 0
    assert res.rate_nominal == G * y
    assert sp.simplify(res.rate_boundary - sp.Matrix([0, 2 * y[1]])) == sp.zeros(2, 1)
    chi = res.chi
    assert sp.expand(res.rate.subs(chi, 0) - G * y) == sp.zeros(2, 1)
    assert sp.expand(res.rate.subs(chi, 1) - sp.Matrix([0, 2 * y[1]])) == sp.zeros(2, 1)
    # a general (non-box) constraint: the boundary rate is tangent, grad^T rate_boundary = 0
    G2 = sp.Matrix([[2, 0], [0, 1]])
    gen = dra.gradient_projection(y, t, G2, t[0] ** 2 + t[1] ** 2 - 1)
    assert sp.simplify((gen.grad.T * gen.rate_boundary)[0, 0]) == 0
    # on the boundary moving outward the nominal law leaves the set
    pt = {t[0]: 1.0, t[1]: 0.0, y[0]: 1.0, y[1]: 0.0}
    assert _num(gen.outward, pt) > 0
    with pytest.raises(ValueError, match="g: must depend on theta"):
        dra.gradient_projection(y, t, G2, sp.Symbol("z") - 1)
    with pytest.raises(ValueError, match="y: must have 2 rows"):
        dra.gradient_projection(sp.Matrix([1, 2, 3]), t, G2, t[0] - 1)


@pytest.mark.parametrize("v", [-3.0, 1.0, 2.5, 4.0, 9.0])
def test_derived_discrete_projection_is_the_clamp(v):
    vs, lo, hi, b, a = sp.symbols("v lo hi below above")
    expr = dra.discrete_box_projection(vs, lo, hi, b, a)
    got = _num(expr, {vs: v, lo: 1.0, hi: 4.0, b: float(v < 1.0), a: float(v > 4.0)})
    assert got == pytest.approx(min(max(v, 1.0), 4.0))


def test_derived_rls_guards_scale_and_reset():
    gd = dra.rls_guards(n=4)
    A = RNG.normal(size=(4, 4))
    P = A @ A.T + 0.2 * np.eye(4)
    subs = dict(zip(gd.P_entries, _p(P)))
    assert _num(gd.trace, subs) == pytest.approx(np.trace(P))
    subs_b = {**subs, gd.trace_max: 0.5 * np.trace(P), gd.chi: 1}
    B = np.array(gd.P_bounded.xreplace(subs_b).evalf(), float)
    assert B == pytest.approx(P * 0.5)
    subs_0 = {**subs, gd.trace_max: 0.5 * np.trace(P), gd.chi: 0}
    assert np.array(gd.P_bounded.xreplace(subs_0).evalf(), float) == pytest.approx(P)
    R = np.array(gd.P_reset.xreplace({**subs, gd.p_reset: 3.0, gd.chi: 1}).evalf(), float)
    assert R == pytest.approx(3.0 * np.eye(4))
    R0 = np.array(gd.P_reset.xreplace({**subs, gd.p_reset: 3.0, gd.chi: 0}).evalf(), float)
    assert R0 == pytest.approx(P)


def test_derived_robust_mrac_laws_and_lyapunov_rates():
    rm = dra.robust_mrac()
    m = rm.base
    y = -m.Psi.T * m.P * m.e
    nominal = m.Gamma * y
    sig = nominal - rm.sigma * m.Gamma * (m.theta - rm.theta_bar)
    assert sp.expand(rm.theta_dot_sigma - sig) == sp.zeros(3, 1)
    assert sp.expand(rm.theta_dot_emod - (nominal - rm.nu * rm.e_norm * m.Gamma
                                          * (m.theta - rm.theta_bar))) == sp.zeros(3, 1)
    assert sp.expand(rm.theta_dot_deadzone - rm.chi * nominal) == sp.zeros(3, 1)
    assert (rm.lo, rm.hi) == (sp.Symbol("theta1_min", positive=True),
                              sp.Symbol("theta1_max", positive=True))
    # sigma-modification: V' = (nominal V') - sigma theta~^T (theta - theta_bar)
    nominal_vdot = rm._vdot(nominal)
    tt = m.theta_tilde
    th = tt + m.theta_ideal
    extra = -rm.sigma * sum(tt[i] * (th[i] - rm.theta_bar[i]) for i in range(3))
    assert sp.expand(rm.Vdot_sigma - nominal_vdot - extra) == 0
    extra_e = -rm.nu * rm.e_norm * sum(tt[i] * (th[i] - rm.theta_bar[i]) for i in range(3))
    assert sp.expand(rm.Vdot_emod - nominal_vdot - extra_e) == 0
    assert sp.expand(rm.Vdot_deadzone.subs(rm.chi, 1) - nominal_vdot) == 0
    assert sp.expand(rm.Vdot_projection.subs(rm.chi, 0) - nominal_vdot) == 0


# ---------------------------------------------------------------- the simulator's switches
def _design(law, **kw):
    base = dict(robust=law, sigma=0.3, nu=0.7, deadzone=0.5, theta1_bounds=(0.02, 0.09),
                theta0=(0.05, 1.0, 0.2), Gamma=(2.0, 3.0, 4.0))
    base.update(kw)
    return SimpleNamespace(**base)


def _eval(values):
    return [float(ca.DM(v)) if not isinstance(v, float) else v for v in values]


@pytest.mark.parametrize("factor,adapts", [(0.99, False), (1.0, False), (1.01, True),
                                           (1.3, True), (0.7, False)])
def test_dead_zone_switches_at_the_error_size_e0_two_states(factor, adapts):
    """|e| = factor e0 with e0 = 0.5 (|e|^2 vs e0^2: a mutant comparing with e0 switches at
    |e| = 0.707); the two-state error of the full-state MRAC."""
    d = _design("deadzone")
    ang = math.radians(30.0)
    e = [0.5 * factor * math.cos(ang), 0.5 * factor * math.sin(ang)]
    rates = [1.0, -2.0, 0.5]
    got = _eval(robust_rates(d, rates, [0.05, 1.0, 0.2], e))
    assert got == pytest.approx(rates if adapts else [0.0, 0.0, 0.0])


@pytest.mark.parametrize("factor,adapts", [(0.99, False), (1.01, True), (-1.01, True),
                                           (-0.99, False)])
def test_dead_zone_switches_at_e0_one_output_error(factor, adapts):
    d = _design("deadzone", deadzone=2.0)
    got = _eval(robust_rates(d, [1.0, 1.0], [0.05, 1.0], [2.0 * factor]))
    assert got == pytest.approx([1.0, 1.0] if adapts else [0.0, 0.0])


def test_sigma_and_emod_rates_in_the_simulator():
    theta, rates = [0.07, 0.8, 0.1], [1.0, -2.0, 0.5]
    e = [0.3, -0.4]                           # |e| = 0.5
    d = _design("sigma")
    got = _eval(robust_rates(d, rates, theta, e))
    ref = [r - 0.3 * g * (t - b) for r, g, t, b in zip(rates, d.Gamma, theta, d.theta0)]
    assert got == pytest.approx(ref)
    d = _design("emod")
    got = _eval(robust_rates(d, rates, theta, e))
    ref = [r - 0.7 * 0.5 * g * (t - b) for r, g, t, b in zip(rates, d.Gamma, theta, d.theta0)]
    assert got == pytest.approx(ref)
    assert robust_rates(_design("none"), rates, theta, e) == rates
    with pytest.raises(ValueError, match="robust: must be one of"):
        robust_rates(_design("leak"), rates, theta, e)


@pytest.mark.parametrize("theta,rate,stops", [
    (0.09, 1.0, True),      # on the upper face, moving out
    (0.09, -1.0, False),    # on the upper face, moving in
    (0.095, 1.0, True),     # beyond it, moving out
    (0.02, -1.0, True),     # on the lower face, moving out
    (0.02, 1.0, False),
    (0.05, 1.0, False),     # inside
    (0.05, -1.0, False),
])
def test_projection_switch_on_both_faces(theta, rate, stops):
    d = _design("projection")
    got = _eval(robust_rates(d, [rate, 2.0, 3.0], [theta, 1.0, 0.2], [0.1, 0.1]))
    assert got == pytest.approx([0.0 if stops else rate, 2.0, 3.0])


def test_projection_follows_the_modified_rate_and_the_clamp():
    # sigma+projection: the sigma-modified rate is projected (inside: unchanged)
    d = _design("sigma+projection")
    theta = [0.05, 1.0, 0.2]
    got = _eval(robust_rates(d, [1.0, 2.0, 3.0], theta, [0.1, 0.1]))
    assert got == pytest.approx([1.0 - 0.3 * 2.0 * 0.0, 2.0, 3.0])
    d = _design("deadzone+projection")
    got = _eval(robust_rates(d, [1.0, 2.0, 3.0], [0.09, 1.0, 0.2], [1.0, 0.0]))
    assert got == pytest.approx([0.0, 2.0, 3.0])
    clamp = projector(_design("projection"))
    for v in (0.0, 0.02, 0.05, 0.09, 0.2):
        assert float(ca.DM(clamp(v))) == pytest.approx(min(max(v, 0.02), 0.09))
    assert projector(_design("sigma")) is None


# ------------------------------------------------- names and assumptions the generated code uses
def test_derived_symbols_carry_the_names_and_signs_of_the_generated_arguments():
    """generated/robust_adaptation.py's arguments are these symbols: their names and
    assumptions (nonnegative leakage, positive bounds) are part of the derivation."""
    rm = dra.robust_mrac()
    assert rm.sigma == sp.Symbol("sigma", nonnegative=True)
    assert rm.nu == sp.Symbol("nu", nonnegative=True)
    assert rm.e_norm == sp.Symbol("e_norm", nonnegative=True)
    assert rm.chi == sp.Symbol("chi", nonnegative=True)
    assert rm.theta_bar == sp.Matrix(sp.symbols("theta_bar_1:4", real=True))
    assert rm.projection.chi is rm.chi
    assert sp.expand(rm.projection.g - (rm.base.theta[0] - rm.lo) * (rm.base.theta[0] - rm.hi)) == 0
    gd = dra.rls_guards(n=2)
    assert (gd.trace_max, gd.trace_min, gd.p_reset) == (
        sp.Symbol("trace_max", positive=True), sp.Symbol("trace_min", positive=True),
        sp.Symbol("p_reset", positive=True))
    assert gd.chi == sp.Symbol("chi", nonnegative=True)
    assert gd.P.shape == (2, 2) and gd.P == gd.P.T
    # the Q, P given are the ones the laws use
    Ps = sp.Matrix(2, 2, sp.symbols("p11 p12 p12 p22"))
    Qs = sp.Matrix(2, 2, sp.symbols("q11 q12 q12 q22"))
    assert dra.robust_mrac(Q=Qs, P=Ps).base.P == Ps
    assert dra.robust_mrac(Q=Qs).base.Q == Qs


def test_projection_defaults_and_a_given_indicator():
    t = sp.Matrix(sp.symbols("u1:3"))
    y = sp.Matrix(sp.symbols("y1:3"))
    res = dra.box_projection(y, t, 1, 0, 1)               # index 0 by default
    assert sp.expand(res.g - t[0] * (t[0] - 1)) == 0
    assert res.chi == sp.Symbol("chi", nonnegative=True)
    k = sp.Symbol("k")
    assert dra.box_projection(y, t, 1, 0, 1, index=1, chi=k).chi is k
    assert dra.gradient_projection(y, t, 1, t[0] - 1, chi=k).chi is k
    assert sp.expand(dra.box_projection(y, t, 1, 0, 1, index=1).g - t[1] * (t[1] - 1)) == 0


@pytest.mark.parametrize("call,message", [
    (lambda r, th: dra.sigma_modification(r, th, th, [[1, 0], [0, 2]], 1), None),
    (lambda r, th: dra.sigma_modification(r, th, th, [[1, 2, 3], [4, 5, 6]], 1),
     "Gamma: must be square, got shape (2, 3)"),
    (lambda r, th: dra.sigma_modification(r, th, th, sp.eye(3), 1),
     "Gamma: must be 2x2, got shape (3, 3)"),
    (lambda r, th: dra.sigma_modification(r, th, th, "x", 1), "Gamma: expected"),
    (lambda r, th: dra.sigma_modification([[1, 2]], th, th, 1, 1),
     "rate: must be a column, got shape (1, 2)"),
    (lambda r, th: dra.sigma_modification(r, [[1, 2]], th, 1, 1), "theta: must be a column"),
    (lambda r, th: dra.sigma_modification(r, th, [[1, 2]], 1, 1), "theta_bar: must be a column"),
    (lambda r, th: dra.sigma_modification(r, th, th, 1, "q"), "sigma: expected"),
    (lambda r, th: dra.sigma_modification(r, "x", th, 1, 1), "theta: expected"),
    (lambda r, th: dra.e_modification(r, th, th, 1, "a", 1), "nu: expected"),
    (lambda r, th: dra.e_modification(r, th, th, 1, 1, "b"), "e_norm: expected"),
    (lambda r, th: dra.dead_zone(r, "q"), "chi: expected"),
    (lambda r, th: dra.dead_zone([[1, 2]], 1), "rate: must be a column"),
    (lambda r, th: dra.box_projection(r, th, 1, "l", 1), "lo: expected"),
    (lambda r, th: dra.box_projection(r, th, 1, 1, "h"), "hi: expected"),
    (lambda r, th: dra.box_projection(r, [[1, 2]], 1, 0, 1), "theta: must be a column"),
    (lambda r, th: dra.gradient_projection(r, th, 1, "h"), "g: expected"),
    (lambda r, th: dra.gradient_projection([[1, 2]], th, 1, th[0]), "y: must be a column"),
    (lambda r, th: dra.gradient_projection(r, [[1, 2]], 1, th[0]), "theta: must be a column"),
    (lambda r, th: dra.gradient_projection(r, th, sp.eye(3), th[0]), "Gamma: must be 2x2"),
    (lambda r, th: dra.discrete_box_projection("a", 1, 2, 0, 0), "v: expected"),
    (lambda r, th: dra.discrete_box_projection(1, "a", 2, 0, 0), "lo: expected"),
    (lambda r, th: dra.discrete_box_projection(1, 0, "a", 0, 0), "hi: expected"),
])
def test_bad_arguments_are_named(call, message):
    r = sp.Matrix(sp.symbols("r1:3"))
    th = sp.Matrix(sp.symbols("t1:3"))
    if message is None:                      # a list Gamma is a matrix, not a scalar
        assert call(r, th) == r - sp.diag(1, 2) * (th - th)
        return
    with pytest.raises((TypeError, ValueError)) as err:
        call(r, th)
    assert str(err.value).startswith(message)
