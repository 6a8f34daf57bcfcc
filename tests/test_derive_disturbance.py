"""Tests of derive.disturbance (paper Eq. 58-59 and the Section V-E input low-pass)."""

import math

import control
import numpy as np
import pytest
import sympy as sp
from scipy.integrate import solve_ivp

from derive.disturbance import (
    DisturbanceRejection,
    LowPassFilter,
    disturbance_rejection,
    input_lowpass,
)
from derive.mrac import mrac_full_state
from derive.symbols import I_x, q, s

I_TRUE = 0.0552


def table2_reference():
    ln = math.log(0.2)
    zeta = -ln / math.sqrt(math.pi**2 + ln**2)
    wn = 4.0 / (5.0 * zeta)
    return zeta, wn


# --------------------------------------------------------------------------- Eq. 58-59
def test_vector_form_default():
    d = disturbance_rejection()
    assert isinstance(d, DisturbanceRejection)
    assert d.form == "vector"
    g1, g2 = d.gamma_d
    e1, e2 = d.e
    assert sp.expand(d.d_hat_dot - (g1 * e1 + g2 * e2)) == 0
    assert sp.expand(d.u_d - (d.u - d.d_hat)) == 0
    assert d.inertia == I_x


def test_vector_form_sign_table4():
    d = disturbance_rejection(gamma_d=[5, 5])
    e1, e2 = d.e
    rate = sp.lambdify((e1, e2), d.d_hat_dot)
    assert rate(1.0, 0.0) == 5.0 and rate(0.0, 1.0) == 5.0  # positive e -> d_hat increases
    assert rate(-0.1, -0.2) < 0


def test_plant_sees_u_when_estimate_is_exact():
    d = disturbance_rejection()
    assert sp.expand(d.plant_input - (d.u_d + d.d)) == 0
    assert sp.expand(d.input_error - (d.d - d.d_hat)) == 0
    assert sp.expand(d.plant_input.xreplace({d.d_hat: d.d}) - d.u) == 0


def test_btpe_form_cross_term_and_sign():
    d = disturbance_rejection(form="btpe")
    assert d.lyapunov_cross_term == 0
    p12, p22 = d.P[0, 1], d.P[1, 1]
    e1, e2 = d.e
    expected = d.gamma_d * (p12 * e1 + p22 * e2) / d.inertia
    assert sp.expand(d.d_hat_dot - expected) == 0
    # with the Table II Lyapunov matrix, positive e -> increasing d_hat
    # (exact numbers: PO 20 %, Ts 5 s)
    ln = sp.log(sp.Rational(1, 5))
    zeta = -ln / sp.sqrt(sp.pi**2 + ln**2)
    wn = 4 / (5 * zeta)
    inertia = sp.Rational("0.0552")
    m = mrac_full_state(inertia=inertia, bm0=wn**2, am1=2 * zeta * wn, am2=wn**2)
    dn = disturbance_rejection(form="btpe", inertia=inertia, gamma_d=5, P=m.P)
    rate = sp.lambdify((e1, e2), dn.d_hat_dot)
    assert rate(1.0, 0.0) > 0 and rate(0.0, 1.0) > 0
    assert sp.simplify(dn.lyapunov_cross_term) == 0


@pytest.mark.parametrize("form", ["vector", "btpe"])
def test_step_disturbance_is_estimated_and_rejected(form):
    """Ideal MRAC gains, 1 N m step on the input at t = 1 s: d_hat -> d and e -> 0."""
    zeta, wn = table2_reference()
    m = mrac_full_state(inertia=sp.Float(I_TRUE), bm0=sp.Float(wn**2),
                        am1=sp.Float(2 * zeta * wn), am2=sp.Float(wn**2))
    if form == "vector":
        dr = disturbance_rejection(form="vector", inertia=sp.Float(I_TRUE), gamma_d=[5, 5])
    else:
        dr = disturbance_rejection(form="btpe", inertia=sp.Float(I_TRUE), gamma_d=5, P=m.P)
    f_dhat = sp.lambdify(tuple(dr.e), dr.d_hat_dot)
    th = [float(v) for v in m.theta_ideal]

    def d_of(t):
        return 1.0 if t >= 1.0 else 0.0

    def rhs(t, z):
        x1, x2, xm1, xm2, d_hat = z
        uc = 0.0
        u = th[0] * uc - th[1] * x1 - th[2] * x2
        u_d = u - d_hat                       # Eq. 59
        dx2 = (u_d + d_of(t)) / I_TRUE        # disturbance adds to the input torque
        dxm2 = -wn**2 * xm1 - 2 * zeta * wn * xm2 + wn**2 * uc
        return [x2, dx2, xm2, dxm2, f_dhat(x1 - xm1, x2 - xm2)]

    sol = solve_ivp(rhs, (0, 40), np.zeros(5), max_step=0.01, rtol=1e-9, atol=1e-12)
    assert sol.y[4, -1] == pytest.approx(1.0, abs=1e-3)
    assert abs(sol.y[0, -1]) < 1e-4
    assert np.max(np.abs(sol.y[0])) > 1e-3  # the step did disturb the axis


def test_wrong_sign_would_diverge():
    """The oracle above can fail: with d_hat' = -gamma_d^T e the loop is unstable."""
    zeta, wn = table2_reference()
    am1, am2 = 2 * zeta * wn, wn**2
    # linear error dynamics e' = Am e + B (d - d_hat), d_hat' = sign * gamma^T e
    for sign, stable in ((+1, True), (-1, False)):
        M = np.array([[0, 1, 0], [-am2, -am1, -1 / I_TRUE], [5 * sign, 5 * sign, 0]])
        assert bool(np.all(np.linalg.eigvals(M).real < 0)) is stable


# --------------------------------------------------------------------------- low-pass
def test_lowpass_alpha_45hz_2khz():
    f = input_lowpass(cutoff_hz=45, h=sp.Rational(1, 2000))
    assert isinstance(f, LowPassFilter)
    assert f.wc == 90 * sp.pi
    assert sp.simplify(f.alpha - sp.exp(-2 * sp.pi * 45 / 2000)) == 0
    assert float(f.alpha) == pytest.approx(math.exp(-2 * math.pi * 45 / 2000), rel=1e-15)
    uf, u = f.uf, f.u
    assert sp.expand(f.update - (f.alpha * uf + (1 - f.alpha) * u)) == 0
    assert sp.cancel(f.transfer_function - f.wc / (s + f.wc)) == 0
    assert sp.simplify(f.discretization.Phi[0, 0] - f.alpha) == 0


def test_lowpass_matches_control_sample_system():
    fc, h = 45.0, 1.0 / 2000
    f = input_lowpass(cutoff_hz=45, h=sp.Rational(1, 2000))
    wc = 2 * math.pi * fc
    d = control.sample_system(control.tf([wc], [1, wc]), h, method="zoh")
    num = np.ravel(d.num[0][0])
    den = np.ravel(d.den[0][0])
    num, den = num / den[0], den / den[0]
    alpha = float(f.alpha)
    np.testing.assert_allclose(den, [1.0, -alpha], rtol=1e-12)
    np.testing.assert_allclose(num[-1], 1 - alpha, rtol=1e-12)
    # the module's pulse transfer function agrees at a few points on the unit circle
    H = sp.lambdify(q, f.pulse_transfer_function)
    for z in np.exp(1j * np.array([0.1, 0.7, 2.0])):
        assert H(z) == pytest.approx(d(z), rel=1e-12)


def test_lowpass_update_simulates_zoh_step():
    f = input_lowpass(cutoff_hz=45, h=sp.Rational(1, 2000))
    step = sp.lambdify((f.uf, f.u), f.update)
    uf, out = 0.0, []
    for _ in range(40):
        uf = step(uf, 1.0)
        out.append(uf)
    k = np.arange(1, 41)
    exact = 1 - np.exp(-2 * math.pi * 45 * k / 2000)  # continuous step response at t = k h
    np.testing.assert_allclose(out, exact, rtol=1e-12)


def test_lowpass_symbolic():
    fc, hh = sp.symbols("f_c h_s", positive=True)
    f = input_lowpass(cutoff_hz=fc, h=hh)
    assert sp.simplify(f.alpha - sp.exp(-2 * sp.pi * fc * hh)) == 0


# --------------------------------------------------------------------------- bad inputs
def test_bad_inputs():
    with pytest.raises(ValueError, match=r"^form:"):
        disturbance_rejection(form="scalar")
    with pytest.raises(ValueError, match=r"^inertia:"):
        disturbance_rejection(inertia=-1)
    with pytest.raises(ValueError, match=r"^gamma_d:"):
        disturbance_rejection(gamma_d=[5, 5, 5])
    with pytest.raises(ValueError, match=r"^gamma_d:"):
        disturbance_rejection(gamma_d=[5, -5])
    with pytest.raises(ValueError, match=r"^gamma_d:"):
        disturbance_rejection(form="btpe", gamma_d=[5, 5])
    with pytest.raises(ValueError, match=r"^P:"):
        disturbance_rejection(form="btpe", P=sp.eye(3))
    with pytest.raises(ValueError, match=r"^P:"):
        disturbance_rejection(form="btpe", P=[[1, 2], [0, 1]])
    with pytest.raises(ValueError, match=r"^P:"):
        disturbance_rejection(form="vector", P=sp.eye(2))
    with pytest.raises(ValueError, match=r"^cutoff_hz:"):
        input_lowpass(cutoff_hz=0, h=0.001)
    with pytest.raises(ValueError, match=r"^h:"):
        input_lowpass(cutoff_hz=45, h=-0.001)
