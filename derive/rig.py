"""The real rig: four motor voltages, their mixing into torques, the allocation and the
voltage-input model of the Quanser 3 DOF Hover (beyond the paper, which stops at torques).

Conventions
-----------
Motors front ``F``, back ``B``, right ``R``, left ``L``; ``V = (V_F, V_B, V_R, V_L)`` in volts.
Each propeller gives a thrust ``K_f V`` (N) at the arm ``l`` (m) from the pivot and a reaction
torque ``K_t V`` (N m) about the yaw axis (front and back spin one way, right and left the
other).  With the paper's angles (phi = pitch about x, theta = roll about y, psi = yaw about z,
all positive about the same axes as the torques of Eq. 8)::

    tau_x = l K_f (V_F - V_B)
    tau_y = l K_f (V_R - V_L)
    tau_z = K_t (V_R + V_L - V_F - V_B)

i.e. ``tau = M V`` with the 3 x 4 mixing matrix ``M`` (:func:`mixing_matrix`).  ``M`` has rank 3;
its null space is the collective voltage ``(1, 1, 1, 1)``: a common bias voltage (Quanser adds
2 V to every motor so that no propeller stops) changes no torque.  The allocation
(:func:`allocation`) is the minimum-norm inverse ``V = V_bias 1 + M^+ tau`` with
``M^+ = M^T (M M^T)^-1``; ``M M^+ = I_3``.

On top of Eq. 6 the rig adds, per axis ``i``, a restoring moment ``-k_i angle_i`` (the body
hangs below the pivot like a pendulum) and viscous damping ``-c_i rate_i`` (yaw: bearing
friction): ``tau_i -> (M V)_i - k_i angle_i - c_i rate_i`` (:func:`rig_model`).  Linearized at
hover with ``V = V_bias 1`` this is ``x' = A x + B (V - V_bias 1)`` (:func:`voltage_model`), the
model Quanser's LQR is designed on (with ``k = c = 0``).
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

from .rigid_body import rigid_body_model
from .symbols import DISTURBANCES, INERTIAS, INPUTS, STATE

__all__ = [
    "K_f", "K_t", "arm", "V_bias", "V_F", "V_B", "V_R", "V_L", "VOLTAGES",
    "STIFFNESS", "DAMPING",
    "mixing_matrix", "allocation_matrix", "allocation", "RigModel", "rig_model",
    "voltage_model", "lqr_torque_gain",
]

#: Thrust per volt (N/V), yaw reaction torque per volt (N m/V), arm (m), bias voltage (V).
K_f, K_t, arm = sp.symbols("K_f K_t l", positive=True)
V_bias = sp.Symbol("V_bias", real=True)
V_F, V_B, V_R, V_L = sp.symbols("V_F V_B V_R V_L", real=True)
#: Motor voltages in the order front, back, right, left.
VOLTAGES = (V_F, V_B, V_R, V_L)
#: Restoring stiffness k_i (N m/rad) and viscous damping c_i (N m s/rad) per axis.
STIFFNESS = sp.symbols("k_x k_y k_z", nonnegative=True)
DAMPING = sp.symbols("c_x c_y c_z", nonnegative=True)


def mixing_matrix(kf=K_f, kt=K_t, l=arm) -> sp.Matrix:
    """The 3 x 4 matrix ``M`` of ``tau = M V`` (rows tau_x, tau_y, tau_z; columns F, B, R, L)."""
    return sp.Matrix([[l * kf, -l * kf, 0, 0],
                      [0, 0, l * kf, -l * kf],
                      [-kt, -kt, kt, kt]])


def allocation_matrix(kf=K_f, kt=K_t, l=arm) -> sp.Matrix:
    """The 4 x 3 minimum-norm right inverse ``M^+ = M^T (M M^T)^-1`` (``M M^+ = I_3``).

    The rows of ``M`` are orthogonal, so ``M M^T = diag(2 l^2 K_f^2, 2 l^2 K_f^2, 4 K_t^2)``:
    ``V_F = tau_x / (2 l K_f) - tau_z / (4 K_t)`` and so on.
    """
    M = mixing_matrix(kf, kt, l)
    out = (M.T * (M * M.T).inv()).applyfunc(sp.simplify)
    if (M * out - sp.eye(3)).applyfunc(sp.simplify) != sp.zeros(3, 3):  # pragma: no cover
        raise ArithmeticError("allocation: M M^+ is not the identity")
    return out


def allocation(tau=INPUTS, v_bias=V_bias, kf=K_f, kt=K_t, l=arm) -> sp.Matrix:
    """Motor voltages ``V = v_bias 1 + M^+ tau`` that produce the torques ``tau`` (before the
    amplifier's limits)."""
    return (sp.ones(4, 1) * v_bias + allocation_matrix(kf, kt, l) * sp.Matrix(tau)).applyfunc(
        sp.expand)


@dataclass(frozen=True)
class RigModel:
    """Voltage-driven hover with restoring moment and damping.

    Attributes
    ----------
    state : tuple
        Eq. 7 order ``(phi, phi_dot, theta, theta_dot, psi, psi_dot)``.
    voltages : tuple
        ``(V_F, V_B, V_R, V_L)``.
    disturbances : tuple
        Wind torques of Eq. 9 (N m).
    torques : sympy.Matrix
        3 x 1 net torques ``M V - k angle - c rate`` fed to Eq. 6.
    rhs : sympy.Matrix
        6 x 1 ``x' = f(x, V, d)``.
    """

    state: tuple
    voltages: tuple
    disturbances: tuple
    torques: sp.Matrix
    rhs: sp.Matrix


def rig_model(*, inertia=INERTIAS, stiffness=STIFFNESS, damping=DAMPING) -> RigModel:
    """Eq. 6 driven by the motor torques of :func:`mixing_matrix`, plus stiffness and damping."""
    body = rigid_body_model(inertia=inertia)
    angles, rates = STATE[0::2], STATE[1::2]
    motor = mixing_matrix() * sp.Matrix(VOLTAGES)
    net = sp.Matrix([motor[i] - stiffness[i] * angles[i] - damping[i] * rates[i]
                     for i in range(3)])
    rhs = body.rhs.subs(dict(zip(INPUTS, net)), simultaneous=True).applyfunc(sp.expand)
    return RigModel(state=STATE, voltages=VOLTAGES, disturbances=DISTURBANCES, torques=net,
                    rhs=rhs)


def voltage_model(*, inertia=INERTIAS, stiffness=STIFFNESS, damping=DAMPING):
    """Linearization of :func:`rig_model` at hover (``x = 0``, ``V = V_bias 1``, ``d = 0``).

    Returns
    -------
    (A, B) : sympy.Matrix
        6 x 6 and 6 x 4: ``x' = A x + B dV``, ``dV = V - V_bias 1`` (the bias is in the null
        space of ``M``, so it drops out).  Per axis ``angle'' = (-k angle - c rate + (M dV)_i)
        / I_i``; the gyroscopic terms are of second order and vanish.
    """
    model = rig_model(inertia=inertia, stiffness=stiffness, damping=damping)
    x, v = sp.Matrix(STATE), sp.Matrix(VOLTAGES)
    at = {**{s: 0 for s in STATE}, **{s: V_bias for s in VOLTAGES},
          **{s: 0 for s in DISTURBANCES}}
    A = model.rhs.jacobian(x).subs(at).applyfunc(sp.simplify)
    B = model.rhs.jacobian(v).subs(at).applyfunc(sp.simplify)
    return A, B


def lqr_torque_gain(K=None, kf=K_f, kt=K_t, l=arm) -> sp.Matrix:
    """The torque form ``K_tau = M K`` (3 x 6) of a voltage feedback ``dV = -K (x - x_ref)``.

    A voltage gain whose columns lie in the row space of ``M`` (every LQR gain of
    :func:`voltage_model` with ``R = r I``: ``K = R^-1 B^T P`` and ``B = [0; J^-1 M]``) is
    recovered from its torque form by the allocation, ``M^+ M K = K``, so a law that outputs
    ``tau = -K_tau (x - x_ref)`` and the rig's allocation apply exactly ``V = V_bias 1 + dV``.

    Parameters
    ----------
    K : sympy.Matrix (4 x 6), optional
        Voltage gain (rows F, B, R, L; columns in the state order of Eq. 7); default symbols
        ``K_ij``.
    """
    if K is None:
        K = sp.Matrix(4, 6, lambda i, j: sp.Symbol(f"K_{i}{j}", real=True))
    return (mixing_matrix(kf, kt, l) * K).applyfunc(sp.expand)

