"""Nonlinear rotational dynamics of the 3 DOF Hover (paper Section III, Eq. 1-9).

The model is Euler's rotation equation for a rigid body with a diagonal inertia tensor,
written in the paper's angles: ``phi`` = pitch (inertia ``I_x``), ``theta`` = roll (``I_y``),
``psi`` = yaw (``I_z``). As in the paper (Eq. 2), the body rates are identified with the
Euler-angle rates, ``w = (phi_dot, theta_dot, psi_dot)``; torques ``tau_x, tau_y, tau_z`` and
wind torques ``tau_wx, tau_wy, tau_wz`` are positive about the same axes as the angles.
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

from ._checks import check_positive
from .symbols import (
    DISTURBANCES,
    INERTIAS,
    INPUTS,
    STATE,
    phi_dot,
    psi_dot,
    theta_dot,
)

__all__ = [
    "phi_ddot",
    "theta_ddot",
    "psi_ddot",
    "ACCELERATIONS",
    "RigidBodyModel",
    "rigid_body_model",
]

#: Angular accelerations used as unknowns of the Euler residual (Eq. 1-2).
phi_ddot, theta_ddot, psi_ddot = sp.symbols("phi_ddot theta_ddot psi_ddot", real=True)
ACCELERATIONS = (phi_ddot, theta_ddot, psi_ddot)


@dataclass(frozen=True)
class RigidBodyModel:
    """Nonlinear hover dynamics, Eq. 1, 5, 6 and 7.

    Attributes
    ----------
    state : tuple
        ``STATE`` = (phi, phi_dot, theta, theta_dot, psi, psi_dot), Eq. 7.
    inputs : tuple
        ``INPUTS`` = (tau_x, tau_y, tau_z), Eq. 8 (N m).
    disturbances : tuple
        ``DISTURBANCES`` = (tau_wx, tau_wy, tau_wz), Eq. 9 (N m).
    inertia : tuple
        Diagonal of the inertia tensor (I_x, I_y, I_z), symbols or numbers.
    euler : sympy.Matrix
        3x1 residual of Eq. 1/2, ``I w' + w x (I w) - tau`` with ``w = (phi_dot, theta_dot,
        psi_dot)`` and ``w' = (phi_ddot, theta_ddot, psi_ddot)`` (module symbols). Setting it
        to zero is Eq. 5.
    accelerations : sympy.Matrix
        3x1 right-hand sides of Eq. 6 (the Euler equation solved for the accelerations with
        the wind torque added to the input torque: ``tau -> tau + tau_w``).
    rhs : sympy.Matrix
        6x1 ``f(x, u, d)`` of ``x' = f(x, u, d)`` in the state order of Eq. 7.
    """

    state: tuple
    inputs: tuple
    disturbances: tuple
    inertia: tuple
    euler: sp.Matrix
    accelerations: sp.Matrix
    rhs: sp.Matrix


def rigid_body_model(*, inertia=None) -> RigidBodyModel:
    """Build the nonlinear rotational model of the hover from Euler's equation.

    Parameters
    ----------
    inertia : sequence of 3 numbers or SymPy expressions, optional
        (I_x, I_y, I_z); default ``INERTIAS`` (positive symbols). Numeric values must be > 0.

    Returns
    -------
    RigidBodyModel
        ``euler`` is Eq. 1 with diagonal ``I`` (its components reproduce Eq. 5:
        ``I_x phi'' = (I_y - I_z) theta' psi' + tau_x`` and cyclic), ``accelerations`` is
        Eq. 6 (``phi'' = (I_y - I_z)/I_x theta' psi' + tau_x/I_x + tau_wx/I_x`` and cyclic) and
        ``rhs`` stacks ``(phi', phi'', theta', theta'', psi', psi'')``.

    Raises
    ------
    TypeError
        ``inertia`` is not a sequence of three scalars.
    SpecificationError
        A numeric inertia is not > 0.
    """
    if inertia is None:
        inertia = INERTIAS
    if isinstance(inertia, (str, bytes)) or not hasattr(inertia, "__len__") or len(inertia) != 3:
        raise TypeError(f"inertia: expected a sequence of 3 values (I_x, I_y, I_z), got {inertia!r}")
    inertia = tuple(check_positive(f"inertia[{i}]", value) for i, value in enumerate(inertia))

    I_mat = sp.diag(*inertia)
    w = sp.Matrix([phi_dot, theta_dot, psi_dot])
    w_dot = sp.Matrix(ACCELERATIONS)
    tau = sp.Matrix(INPUTS)
    tau_w = sp.Matrix(DISTURBANCES)

    # Eq. 1 / Eq. 2: I w' + w x I w = tau  (residual form).
    euler = (I_mat * w_dot + w.cross(I_mat * w) - tau).applyfunc(sp.expand)

    # Eq. 6: solve Eq. 1 (tau -> tau + tau_w) for the accelerations. The system is diagonal
    # in the accelerations, so this is a division by I_i; do it as a linear solve so that
    # nothing of Eq. 5/6 is typed in by hand.
    with_wind = euler - tau_w
    M, rhs_vec = sp.linear_eq_to_matrix(list(with_wind), list(ACCELERATIONS))
    accelerations = sp.Matrix(
        [sp.expand(rhs_vec[i] / M[i, i]) for i in range(3)]
    ) if M.is_diagonal() else M.LUsolve(rhs_vec).applyfunc(sp.expand)

    rhs = sp.Matrix(
        [phi_dot, accelerations[0], theta_dot, accelerations[1], psi_dot, accelerations[2]]
    )
    return RigidBodyModel(
        state=STATE,
        inputs=INPUTS,
        disturbances=DISTURBANCES,
        inertia=inertia,
        euler=euler,
        accelerations=accelerations,
        rhs=rhs,
    )
