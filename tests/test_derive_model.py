"""Rigid-body model (Eq. 1, 5, 6), linearization (Eq. 10), decoupling (Eq. 13, 15, 17) and
transfer functions (Eq. 44-45), checked against hand-typed paper equations, a NumPy
cross-product oracle and python-control."""

import subprocess
import sys
from pathlib import Path

import control
import numpy as np
import pytest
import sympy as sp

from derive._checks import DeriveError, ShapeError, SpecificationError
from derive.linearize import AxisModel, LinearModel, decouple, linearize, transfer_function
from derive.rigid_body import ACCELERATIONS, RigidBodyModel, rigid_body_model
from derive.symbols import (
    AXES,
    DISTURBANCES,
    INERTIAS,
    INPUTS,
    STATE,
    I_x,
    I_y,
    I_z,
    phi,
    phi_dot,
    psi,
    psi_dot,
    q,
    s,
    tau_wx,
    tau_wy,
    tau_wz,
    tau_x,
    tau_y,
    tau_z,
    theta,
    theta_dot,
)

phi_dd, theta_dd, psi_dd = ACCELERATIONS
ROOT = Path(__file__).resolve().parents[1]


def is_zero_matrix(M):
    return all(sp.simplify(e) == 0 for e in M)


# --------------------------------------------------------------------------- rigid body
def test_model_fields_and_types():
    m = rigid_body_model()
    assert isinstance(m, RigidBodyModel)
    assert m.state == STATE and m.inputs == INPUTS and m.disturbances == DISTURBANCES
    assert m.inertia == INERTIAS
    assert m.euler.shape == (3, 1) and m.accelerations.shape == (3, 1) and m.rhs.shape == (6, 1)
    with pytest.raises(Exception):
        m.inertia = (1, 2, 3)  # frozen


def test_euler_residual_is_eq5():
    """Eq. 5 typed from the paper equals Eq. 1 expanded by the cross product."""
    m = rigid_body_model()
    eq5 = sp.Matrix(
        [
            I_x * phi_dd - ((I_y - I_z) * theta_dot * psi_dot + tau_x),
            I_y * theta_dd - ((I_z - I_x) * phi_dot * psi_dot + tau_y),
            I_z * psi_dd - ((I_x - I_y) * phi_dot * theta_dot + tau_z),
        ]
    )
    assert is_zero_matrix(m.euler - eq5)


def test_euler_residual_matches_numpy_cross_product():
    rng = np.random.default_rng(0)
    m = rigid_body_model()
    for _ in range(5):
        Iv = rng.uniform(0.01, 1.0, 3)
        w = rng.normal(size=3)
        wd = rng.normal(size=3)
        tau = rng.normal(size=3)
        vals = dict(zip(INERTIAS, Iv))
        vals.update(zip((phi_dot, theta_dot, psi_dot), w))
        vals.update(zip(ACCELERATIONS, wd))
        vals.update(zip(INPUTS, tau))
        ours = np.array([float(e.subs(vals)) for e in m.euler])
        Imat = np.diag(Iv)
        oracle = Imat @ wd + np.cross(w, Imat @ w) - tau
        np.testing.assert_allclose(ours, oracle, rtol=1e-12, atol=1e-12)


def test_accelerations_are_eq6():
    m = rigid_body_model()
    eq6 = sp.Matrix(
        [
            (I_y - I_z) / I_x * theta_dot * psi_dot + tau_x / I_x + tau_wx / I_x,
            (I_z - I_x) / I_y * phi_dot * psi_dot + tau_y / I_y + tau_wy / I_y,
            (I_x - I_y) / I_z * phi_dot * theta_dot + tau_z / I_z + tau_wz / I_z,
        ]
    )
    assert is_zero_matrix(m.accelerations - eq6)
    # residual identity: the accelerations solve Eq. 1 with tau -> tau + tau_w
    back = m.euler.subs(dict(zip(ACCELERATIONS, m.accelerations)))
    assert is_zero_matrix(back - sp.Matrix(DISTURBANCES))


def test_rhs_is_eq7_order():
    m = rigid_body_model()
    assert list(m.rhs[0::2]) == [phi_dot, theta_dot, psi_dot]
    assert list(m.rhs[1::2]) == list(m.accelerations)


def test_yaw_unaffected_by_coupling_when_Ix_equals_Iy():
    I = sp.Symbol("I", positive=True)
    sym = rigid_body_model(inertia=(I, I, I_z))
    assert sp.simplify(sym.rhs[5] - (tau_z + tau_wz) / I_z) == 0
    assert not sym.rhs[5].has(phi_dot) and not sym.rhs[5].has(theta_dot)
    # ... but with I_x != I_y the yaw acceleration does depend on phi_dot * theta_dot
    gen = rigid_body_model()
    assert sp.diff(gen.rhs[5], phi_dot, theta_dot) == sp.simplify((I_x - I_y) / I_z)
    # Table I numbers (I_x = I_y = 0.0552): yaw decoupled, pitch/roll still coupled via psi_dot
    tab = rigid_body_model(inertia=(sp.Rational("0.0552"), sp.Rational("0.0552"), sp.Rational("0.1104")))
    assert sp.expand(tab.rhs[5]) == sp.expand((tau_z + tau_wz) / sp.Rational("0.1104"))
    assert sp.diff(tab.rhs[1], theta_dot, psi_dot) == -1  # (0.0552 - 0.1104) / 0.0552


def test_bad_inertia():
    with pytest.raises(SpecificationError, match="^inertia"):
        rigid_body_model(inertia=(0, 1, 1))
    with pytest.raises(SpecificationError, match="^inertia"):
        rigid_body_model(inertia=(1, -2, 1))
    with pytest.raises(TypeError, match="^inertia"):
        rigid_body_model(inertia=(1, 1))
    with pytest.raises(TypeError, match="^inertia"):
        rigid_body_model(inertia="abc")


# --------------------------------------------------------------------------- linearization
EQ10_A = sp.Matrix(
    [
        [0, 1, 0, 0, 0, 0],
        [0, 0, 0, 0, 0, 0],
        [0, 0, 0, 1, 0, 0],
        [0, 0, 0, 0, 0, 0],
        [0, 0, 0, 0, 0, 1],
        [0, 0, 0, 0, 0, 0],
    ]
)
EQ10_B = sp.Matrix(
    [[0, 0, 0], [1 / I_x, 0, 0], [0, 0, 0], [0, 1 / I_y, 0], [0, 0, 0], [0, 0, 1 / I_z]]
)


def test_linearize_is_eq10():
    lin = linearize(rigid_body_model())
    assert isinstance(lin, LinearModel)
    assert lin.A == EQ10_A
    assert lin.B == EQ10_B
    assert lin.D == EQ10_B  # Eq. 10: D = B (wind torque enters like the input torque)
    assert lin.state == STATE and lin.inputs == INPUTS and lin.disturbances == DISTURBANCES
    assert set(lin.equilibrium) == set(STATE + INPUTS + DISTURBANCES)
    assert all(v == 0 for v in lin.equilibrium.values())


def test_jacobian_matches_finite_differences_at_hover():
    """Independent numeric oracle: central differences of f at hover (Table I inertias)."""
    Iv = (0.0552, 0.0552, 0.1104)
    m = rigid_body_model()
    f = sp.lambdify([STATE, INPUTS, DISTURBANCES, INERTIAS], list(m.rhs), "numpy")
    eps = 1e-6
    x0, u0, d0 = np.zeros(6), np.zeros(3), np.zeros(3)
    A_fd = np.column_stack(
        [
            (np.array(f(x0 + eps * e, u0, d0, Iv)) - np.array(f(x0 - eps * e, u0, d0, Iv))) / (2 * eps)
            for e in np.eye(6)
        ]
    )
    B_fd = np.column_stack(
        [
            (np.array(f(x0, u0 + eps * e, d0, Iv)) - np.array(f(x0, u0 - eps * e, d0, Iv))) / (2 * eps)
            for e in np.eye(3)
        ]
    )
    lin = linearize(m)
    vals = dict(zip(INERTIAS, Iv))
    np.testing.assert_allclose(np.array(lin.A.subs(vals), dtype=float), A_fd, atol=1e-8)
    np.testing.assert_allclose(np.array(lin.B.subs(vals), dtype=float), B_fd, rtol=1e-8)


def test_linearize_other_equilibrium_and_errors():
    m = rigid_body_model()
    # balanced torques (tau = -tau_w) are an equilibrium: same Jacobians as at hover
    lin = linearize(m, at={tau_x: 1, tau_wx: -1})
    assert lin.A == EQ10_A and lin.B == EQ10_B
    assert lin.equilibrium[tau_x] == 1
    with pytest.raises(DeriveError, match="^at"):
        linearize(m, at={tau_x: 1})  # unbalanced torque: phi'' != 0
    with pytest.raises(DeriveError, match="^at"):
        linearize(m, at={psi_dot: 2})  # psi' != 0
    with pytest.raises(DeriveError, match="^at"):
        linearize(m, at={sp.Symbol("zz"): 0})
    with pytest.raises(TypeError, match="^at"):
        linearize(m, at=[1, 2])
    with pytest.raises(TypeError, match="^model"):
        linearize("model")


# --------------------------------------------------------------------------- decoupling
def test_decouple_eq13_15_17_and_eq44_45():
    axes = decouple(linearize(rigid_body_model()))
    assert tuple(axes) == AXES
    expected = {
        "pitch": (0, phi, phi_dot, I_x, sp.Matrix([[0, 0, 0], [1 / I_x, 0, 0]])),  # Eq. 13
        "roll": (1, theta, theta_dot, I_y, sp.Matrix([[0, 0, 0], [0, 1 / I_y, 0]])),  # Eq. 15
        "yaw": (2, psi, psi_dot, I_z, sp.Matrix([[0, 0, 0], [0, 0, 1 / I_z]])),  # Eq. 17
    }
    for name, (index, angle, rate, inertia, B_full) in expected.items():
        ax = axes[name]
        assert isinstance(ax, AxisModel)
        assert ax.name == name and ax.index == index
        assert ax.angle == angle and ax.rate == rate
        assert ax.inertia == inertia
        assert ax.A == sp.Matrix([[0, 1], [0, 0]])
        assert ax.B == sp.Matrix([0, 1 / inertia])
        assert ax.B_full == B_full
        assert ax.C == sp.Matrix([[1, 0]])
        assert sp.simplify(ax.transfer_function - 1 / (inertia * s**2)) == 0  # Eq. 44
        assert ax.b0 == 1 / inertia  # Eq. 45


def test_decouple_numeric_inertias():
    Iv = (sp.Rational("0.0552"), sp.Rational("0.0552"), sp.Rational("0.1104"))
    axes = decouple(linearize(rigid_body_model(inertia=Iv)))
    assert [axes[n].inertia for n in AXES] == list(Iv)
    assert axes["yaw"].b0 == 1 / sp.Rational("0.1104")


def test_decouple_rejects_coupled_model():
    lin = linearize(rigid_body_model())
    A = lin.A.copy()
    A[1, 2] = 1  # pitch acceleration depends on roll angle
    bad = LinearModel(A=A, B=lin.B, D=lin.D, state=lin.state, inputs=lin.inputs,
                      disturbances=lin.disturbances, equilibrium=lin.equilibrium)
    with pytest.raises(DeriveError, match="^linear"):
        decouple(bad)
    B = lin.B.copy()
    B[1, 1] = 1  # roll torque acts on pitch
    bad = LinearModel(A=lin.A, B=B, D=lin.D, state=lin.state, inputs=lin.inputs,
                      disturbances=lin.disturbances, equilibrium=lin.equilibrium)
    with pytest.raises(DeriveError, match="^linear"):
        decouple(bad)
    with pytest.raises(TypeError, match="^linear"):
        decouple(rigid_body_model())


# --------------------------------------------------------------------------- transfer function
def test_transfer_function_vs_python_control():
    rng = np.random.default_rng(0)
    for n in (1, 2, 3):
        A = rng.integers(-4, 5, size=(n, n))
        B = rng.integers(-3, 4, size=(n, 1))
        C = rng.integers(-3, 4, size=(1, n))
        Dv = int(rng.integers(-2, 3))
        G = transfer_function(sp.Matrix(A), sp.Matrix(B), sp.Matrix(C), Dv)
        sys_c = control.ss(A, B, C, Dv)
        for w in (0.3, 1.7, 5.0):
            ours = complex(G.subs(s, sp.I * w))
            np.testing.assert_allclose(ours, complex(sys_c(1j * w)), rtol=1e-10)


def test_transfer_function_options_and_errors():
    a = sp.Symbol("a", positive=True)
    A = sp.Matrix([[0, 1], [0, -a]])
    B = sp.Matrix([0, 1])
    C = sp.Matrix([[1, 0]])
    assert sp.simplify(transfer_function(A, B, C) - 1 / (s * (s + a))) == 0
    assert sp.simplify(transfer_function(A, B, C, var=q) - 1 / (q * (q + a))) == 0
    with pytest.raises(ShapeError, match="^B"):
        transfer_function(A, sp.eye(2), C)
    with pytest.raises(ShapeError, match="^C"):
        transfer_function(A, B, sp.eye(2))
    with pytest.raises(ShapeError, match="^D"):
        transfer_function(A, B, C, sp.Matrix([[1, 2]]))
    with pytest.raises(ShapeError, match="^A"):
        transfer_function(sp.Matrix([[1, 2, 3]]), B, C)
    with pytest.raises(TypeError, match="^var"):
        transfer_function(A, B, C, var="s")


def test_derive_does_not_import_numpy_or_casadi():
    code = (
        "import sys; import derive.rigid_body, derive.linearize, derive.specs, "
        "derive.sampling, derive.placement; "
        "bad = [m for m in ('numpy', 'casadi') if m in sys.modules]; "
        "assert not bad, bad"
    )
    subprocess.run([sys.executable, "-c", code], check=True, cwd=ROOT)
