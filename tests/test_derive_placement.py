"""State-feedback pole placement (Eq. 12-19) and the gain errata E2 (hover-design errata).

Oracles: python-control ``place``/``acker`` at random parameters (fixed seed), exact
characteristic-polynomial residuals, and the paper's printed gains where they are right
(they are right for PO 10 %, not for the stated PO 20 %).
"""

import control
import numpy as np
import pytest
import sympy as sp

from derive._checks import DeriveError, ShapeError, SpecificationError
from derive.linearize import decouple, linearize
from derive.placement import AxisStateFeedback, ackermann, axis_state_feedback, full_state_feedback
from derive.rigid_body import rigid_body_model
from derive.specs import second_order_from_specs
from derive.symbols import AXES, I_x, I_y, I_z, s

AXES_MODELS = decouple(linearize(rigid_body_model()))
I_TABLE = sp.Rational("0.0552")  # Table I pitch/roll
I_YAW_SCRIPT = sp.Rational("0.110")  # yaw inertia of the authors' / Quanser's files
I_YAW_TABLE = sp.Rational("0.1104")  # Table I yaw


def f(expr):
    return float(sp.N(expr, 30))


def charpoly_coeffs(M):
    lam = sp.Dummy("lam")
    return sp.Poly((lam * sp.eye(M.rows) - M).det(method="berkowitz"), lam).all_coeffs()


# --------------------------------------------------------------------------- Ackermann
def test_ackermann_vs_control_acker_and_place():
    rng = np.random.default_rng(0)
    for n in (1, 2, 3, 3):
        while True:
            A = rng.integers(-3, 4, size=(n, n))
            B = rng.integers(-2, 3, size=(n, 1))
            if abs(np.linalg.det(control.ctrb(A, B))) > 0.5:
                break
        poles = sorted({sp.Rational(int(v), 2) for v in rng.integers(-12, -1, size=n)})
        while len(poles) < n:  # place needs distinct poles
            poles.append(poles[-1] - 1)
        coeffs = sp.Poly(sp.prod([s - p for p in poles]), s).all_coeffs()
        K = ackermann(sp.Matrix(A), sp.Matrix(B), coeffs)
        assert K.shape == (1, n)
        Kf = np.array(K.evalf(), dtype=float)
        pf = [float(p) for p in poles]
        np.testing.assert_allclose(Kf, np.atleast_2d(control.acker(A, B, pf)), rtol=1e-9, atol=1e-9)
        np.testing.assert_allclose(Kf, control.place(A, B, pf), rtol=1e-7, atol=1e-7)


def test_ackermann_characteristic_polynomial_exact():
    """Residual identity: det(sI - (A - B K)) equals the requested polynomial exactly, for
    symbolic coefficients c1..c3 and a random rational controllable (A, B)."""
    rng = np.random.default_rng(0)
    A = sp.Matrix(rng.integers(-3, 4, size=(3, 3)).tolist()) / 2
    B = sp.Matrix([1, 0, 2])
    c = sp.symbols("c1:4")
    K = ackermann(A, B, [1, *c])
    got = charpoly_coeffs(A - B * K)
    assert [sp.simplify(g - e) for g, e in zip(got, [1, *c])] == [0, 0, 0, 0]
    # polynomial-expression form of the same argument
    K2 = ackermann(A, B, s**3 + c[0] * s**2 + c[1] * s + c[2])
    assert (K2 - K).applyfunc(sp.simplify) == sp.zeros(1, 3)


def test_ackermann_errors():
    A = sp.Matrix([[0, 1], [0, 0]])
    B = sp.Matrix([0, 1])
    with pytest.raises(SpecificationError, match="^characteristic_coeffs"):
        ackermann(A, B, [1, 2])
    with pytest.raises(SpecificationError, match="^characteristic_coeffs: must be monic"):
        ackermann(A, B, [2, 2, 1])
    with pytest.raises(DeriveError, match="^B: the pair \\(A, B\\) is not controllable"):
        ackermann(sp.Matrix([[1, 0], [0, 2]]), sp.Matrix([1, 0]), [1, 2, 1])
    with pytest.raises(ShapeError, match="^B"):
        ackermann(A, sp.eye(2), [1, 2, 1])
    with pytest.raises(ShapeError, match="^A"):
        ackermann(sp.Matrix([[0, 1]]), B, [1, 2, 1])


# --------------------------------------------------------------------------- axis feedback
def test_axis_state_feedback_symbolic():
    z, w = sp.symbols("zeta omega_n", positive=True)
    for name in AXES:
        ax = AXES_MODELS[name]
        I = ax.inertia
        fb = axis_state_feedback(ax, zeta=z, wn=w)
        assert isinstance(fb, AxisStateFeedback)
        assert fb.axis == name and fb.inertia == I and fb.zeta == z and fb.wn == w
        assert (fb.K - sp.Matrix([[I * w**2, 2 * z * w * I]])).applyfunc(sp.simplify) == sp.zeros(1, 2)
        assert sp.simplify(fb.N - fb.K[0]) == 0
        got = charpoly_coeffs(fb.closed_loop)
        assert [sp.simplify(g - e) for g, e in zip(got, [1, 2 * z * w, w**2])] == [0, 0, 0]
        p1, p2 = fb.poles
        assert sp.expand((s - p1) * (s - p2) - (s**2 + 2 * z * w * s + w**2)) == 0
        expected = sp.zeros(3, 2)
        expected[ax.index, :] = fb.K  # Eq. 14 / 16 / 18 layout
        assert fb.K_embedded == expected


def test_full_state_feedback_eq19():
    z, w = sp.symbols("zeta omega_n", positive=True)
    gains = {n: axis_state_feedback(AXES_MODELS[n], zeta=z, wn=w) for n in AXES}
    K = full_state_feedback(gains)
    assert K.shape == (3, 6)
    expected = sp.Matrix(
        [
            [I_x * w**2, 2 * z * w * I_x, 0, 0, 0, 0],
            [0, 0, I_y * w**2, 2 * z * w * I_y, 0, 0],
            [0, 0, 0, 0, I_z * w**2, 2 * z * w * I_z],
        ]
    )
    assert (K - expected).applyfunc(sp.simplify) == sp.zeros(3, 6)
    # the full closed loop A - B K of Eq. 10 has each pair of poles three times
    lin = linearize(rigid_body_model())
    got = charpoly_coeffs(lin.A - lin.B * K)
    want = sp.Poly((s**2 + 2 * z * w * s + w**2) ** 3, s).all_coeffs()
    assert [sp.simplify(g - e) for g, e in zip(got, want)] == [0] * 7


def test_axis_feedback_numeric_vs_control():
    """Random (zeta, wn, I): K vs control.place, unity static gain with N (control.dcgain)."""
    rng = np.random.default_rng(0)
    for _ in range(4):
        zeta = sp.Rational(int(rng.integers(10, 95)), 100)
        wn = sp.Rational(int(rng.integers(5, 200)), 10)
        I = sp.Rational(int(rng.integers(10, 700)), 1000)
        fb = axis_state_feedback(AXES_MODELS["roll"], zeta=zeta, wn=wn, inertia=I)
        A = np.array([[0.0, 1.0], [0.0, 0.0]])
        B = np.array([[0.0], [1.0 / float(I)]])
        poles = [complex(sp.N(p)) for p in fb.poles]
        np.testing.assert_allclose(np.array(fb.K.evalf(), dtype=float), control.place(A, B, poles), rtol=1e-8)
        Kf = np.array(fb.K.evalf(), dtype=float)
        cl = control.ss(A - B @ Kf, B * f(fb.N), [[1, 0]], 0)
        assert abs(control.dcgain(cl) - 1) < 1e-10
        np.testing.assert_allclose(np.array(fb.closed_loop.evalf(), dtype=float), A - B @ Kf, rtol=1e-12)


def test_axis_feedback_errors():
    ax = AXES_MODELS["pitch"]
    with pytest.raises(SpecificationError, match="^zeta"):
        axis_state_feedback(ax, zeta=0, wn=1)
    with pytest.raises(SpecificationError, match="^wn"):
        axis_state_feedback(ax, zeta=sp.Rational(1, 2), wn=-1)
    with pytest.raises(SpecificationError, match="^inertia"):
        axis_state_feedback(ax, zeta=sp.Rational(1, 2), wn=1, inertia=0)
    with pytest.raises(TypeError, match="^axis"):
        axis_state_feedback("pitch", zeta=sp.Rational(1, 2), wn=1)
    with pytest.raises(TypeError):
        axis_state_feedback(ax, sp.Rational(1, 2), 1)  # options are keyword-only
    good = {n: axis_state_feedback(AXES_MODELS[n], zeta=1, wn=1) for n in AXES}
    with pytest.raises(DeriveError, match="^gains: missing"):
        full_state_feedback({"pitch": good["pitch"]})
    with pytest.raises(DeriveError, match="^gains: key"):
        full_state_feedback({"pitch": good["roll"], "roll": good["pitch"], "yaw": good["yaw"]})
    with pytest.raises(DeriveError, match="^gains: unknown"):
        full_state_feedback({**good, "heave": good["yaw"]})


# --------------------------------------------------------------------------- errata (E2)
PRINTED_PITCH_ROLL = (2.527, 0.442)  # Eq. 14, 16
PRINTED_YAW = (5.036, 0.88)  # Eq. 18


def _gains(po, ts, axis, inertia):
    spec = second_order_from_specs(po, ts)
    fb = axis_state_feedback(AXES_MODELS[axis], zeta=spec.zeta, wn=spec.wn, inertia=inertia)
    return f(fb.K[0]), f(fb.K[1])


def test_errata_printed_gains_do_not_follow_from_stated_poles():
    """Eq. 12's stated design (PO 20 %, Ts 1 s -> -4 +/- j7.8079) with I = 0.0552 gives
    K = I [wn^2, 2 zeta wn] = [4.248, 0.442], not the printed [2.527, 0.442]. The rate gain
    matches only because 2 zeta wn = 8/Ts does not depend on PO."""
    k1, k2 = _gains(20, 1, "pitch", I_TABLE)
    assert round(k1, 3) == 4.248 and abs(k1 - PRINTED_PITCH_ROLL[0]) > 1
    assert round(k2, 3) == PRINTED_PITCH_ROLL[1]
    k1, _ = _gains(20, 1, "yaw", I_YAW_SCRIPT)
    assert abs(k1 - PRINTED_YAW[0]) > 1
    # the printed gains place the poles at -4.0 +/- j5.46, not at Eq. 12's -4 +/- j7.8079
    A = np.array([[0.0, 1.0], [0.0, 0.0]])
    B = np.array([[0.0], [1.0 / 0.0552]])
    eig = np.linalg.eigvals(A - B @ np.array([PRINTED_PITCH_ROLL]))
    assert abs(abs(eig[0].imag) - 7.8079) > 2


def test_errata_printed_gains_follow_from_po10():
    """PO 10 %, Ts 1 s (the authors' script) reproduces Eq. 14/16 with I = 0.0552 and
    Eq. 18 with I = 0.110 (not Table I's 0.1104, which gives 5.055)."""
    k1, k2 = _gains(10, 1, "pitch", I_TABLE)
    assert (round(k1, 3), round(k2, 3)) == PRINTED_PITCH_ROLL
    k1, k2 = _gains(10, 1, "roll", I_TABLE)
    assert (round(k1, 3), round(k2, 3)) == PRINTED_PITCH_ROLL
    k1, k2 = _gains(10, 1, "yaw", I_YAW_SCRIPT)
    assert (round(k1, 3), round(k2, 2)) == PRINTED_YAW
    k1, _ = _gains(10, 1, "yaw", I_YAW_TABLE)
    assert round(k1, 3) == 5.055 != PRINTED_YAW[0]
    # independent oracle: MATLAB-like control.place with the PO 10 % poles
    spec = second_order_from_specs(10, 1)
    poles = [complex(sp.N(p)) for p in spec.poles]
    Kp = control.place(np.array([[0.0, 1.0], [0.0, 0.0]]), np.array([[0.0], [1 / 0.0552]]), poles)
    np.testing.assert_allclose(Kp[0], PRINTED_PITCH_ROLL, atol=5e-4)
    Ky = control.place(np.array([[0.0, 1.0], [0.0, 0.0]]), np.array([[0.0], [1 / 0.110]]), poles)
    np.testing.assert_allclose(Ky[0], PRINTED_YAW, atol=5e-3)
