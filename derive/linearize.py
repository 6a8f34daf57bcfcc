"""Linearization at hover, decoupling into three axes and SISO transfer functions.

Paper Section III (Eq. 10) and Section IV-A/D (Eq. 13, 15, 17, 44-45). State order, inputs
and disturbances follow Eq. 7-9; ``phi`` = pitch (``I_x``), ``theta`` = roll (``I_y``),
``psi`` = yaw (``I_z``).
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

from ._checks import DeriveError, ShapeError, check_matrix
from .rigid_body import RigidBodyModel
from .symbols import AXES, s

__all__ = [
    "LinearModel",
    "linearize",
    "AxisModel",
    "decouple",
    "transfer_function",
]


@dataclass(frozen=True)
class LinearModel:
    """Linear state-space model ``x' = A x + B u + D d`` (Eq. 10).

    Attributes
    ----------
    A, B, D : sympy.Matrix
        Jacobians of ``f(x, u, d)`` with respect to the state (6x6), the inputs (6x3) and the
        disturbances (6x3), evaluated at ``equilibrium``.
    state, inputs, disturbances : tuple
        The symbols the Jacobians were taken with respect to (Eq. 7-9).
    equilibrium : dict
        Operating point, symbol -> value (hover: every state, input and disturbance 0).
    """

    A: sp.Matrix
    B: sp.Matrix
    D: sp.Matrix
    state: tuple
    inputs: tuple
    disturbances: tuple
    equilibrium: dict


def linearize(model: RigidBodyModel, *, at=None) -> LinearModel:
    """Linearize the nonlinear hover model (Eq. 6-7) at an equilibrium, giving Eq. 10.

    Parameters
    ----------
    model : RigidBodyModel
        Output of :func:`derive.rigid_body.rigid_body_model`.
    at : dict, optional
        Operating point overrides, symbol -> value, for symbols of ``model.state``,
        ``model.inputs`` or ``model.disturbances``; unspecified symbols are 0. Default: the
        hover condition ``phi = phi' = theta = theta' = psi = psi' = 0`` with zero torques.

    Returns
    -------
    LinearModel
        At hover ``A`` is block-diagonal with three double-integrator blocks
        ``[[0, 1], [0, 0]]`` and ``B = D`` has ``1/I_x, 1/I_y, 1/I_z`` in rows 2, 4, 6 (Eq. 10).

    Raises
    ------
    TypeError
        ``model`` is not a RigidBodyModel or ``at`` is not a dict.
    DeriveError
        ``at`` names an unknown symbol or is not an equilibrium (``f(at) != 0``).
    """
    if not isinstance(model, RigidBodyModel):
        raise TypeError(f"model: expected a RigidBodyModel, got {type(model).__name__}")
    variables = tuple(model.state) + tuple(model.inputs) + tuple(model.disturbances)
    point = {v: sp.S.Zero for v in variables}
    if at is not None:
        if not isinstance(at, dict):
            raise TypeError(f"at: expected a dict symbol -> value, got {type(at).__name__}")
        for key, value in at.items():
            if key not in point:
                raise DeriveError(
                    f"at: {key!r} is not a state, input or disturbance symbol of the model"
                )
            point[key] = sp.sympify(value)
        residual = model.rhs.subs(point).applyfunc(sp.simplify)
        if any(entry != 0 for entry in residual):
            raise DeriveError(
                f"at: not an equilibrium, f(x, u, d) = {list(residual)} (must be all zero)"
            )
    f = model.rhs
    A = f.jacobian(sp.Matrix(model.state)).subs(point)
    B = f.jacobian(sp.Matrix(model.inputs)).subs(point)
    D = f.jacobian(sp.Matrix(model.disturbances)).subs(point)
    return LinearModel(
        A=A,
        B=B,
        D=D,
        state=tuple(model.state),
        inputs=tuple(model.inputs),
        disturbances=tuple(model.disturbances),
        equilibrium=point,
    )


@dataclass(frozen=True)
class AxisModel:
    """One decoupled axis of the linear model (Eq. 13, 15, 17; Eq. 44-45).

    Attributes
    ----------
    name : str
        'pitch', 'roll' or 'yaw'.
    angle, rate : sympy.Symbol
        The axis angle and its rate (phi/phi_dot, theta/theta_dot, psi/psi_dot).
    inertia : sympy.Expr
        The axis inertia (I_x, I_y or I_z), read back from ``B`` as ``1/B[1, 0]``.
    index : int
        0, 1 or 2: position of the axis in AXES, its input in ``u`` (Eq. 8) and its block in x.
    A : sympy.Matrix
        2x2 axis dynamics ``[[0, 1], [0, 0]]``.
    B : sympy.Matrix
        2x1 input column ``[0, 1/I]`` for the axis torque only.
    B_full : sympy.Matrix
        2x3 block of Eq. 10's ``B`` multiplying the full ``u = (tau_x, tau_y, tau_z)``, as
        printed in Eq. 13/15/17.
    C : sympy.Matrix
        1x2 output matrix ``[1, 0]`` (the angle is measured).
    transfer_function : sympy.Expr
        ``G(s) = C (sI - A)^-1 B = 1/(I s^2)`` (Eq. 44).
    b0 : sympy.Expr
        High-frequency gain ``1/I`` (Eq. 45).
    """

    name: str
    angle: sp.Symbol
    rate: sp.Symbol
    inertia: sp.Expr
    index: int
    A: sp.Matrix
    B: sp.Matrix
    B_full: sp.Matrix
    C: sp.Matrix
    transfer_function: sp.Expr
    b0: sp.Expr


def decouple(linear: LinearModel) -> dict[str, AxisModel]:
    """Split the hover linear model (Eq. 10) into pitch, roll and yaw (Eq. 13, 15, 17).

    Parameters
    ----------
    linear : LinearModel
        A 6-state, 3-input model in the state order of Eq. 7 (e.g. from :func:`linearize`).

    Returns
    -------
    dict of str to AxisModel
        Keys in ``AXES`` order ('pitch', 'roll', 'yaw').

    Raises
    ------
    TypeError
        ``linear`` is not a LinearModel.
    ShapeError
        The matrices are not 6x6 / 6x3.
    DeriveError
        The model is not decoupled: an off-diagonal block of ``A`` or an input of another axis
        in ``B`` is nonzero (e.g. linearized away from hover with coupling terms).
    """
    if not isinstance(linear, LinearModel):
        raise TypeError(f"linear: expected a LinearModel, got {type(linear).__name__}")
    if linear.A.shape != (6, 6) or linear.B.shape != (6, 3):
        raise ShapeError(
            f"linear: expected A 6x6 and B 6x3, got {linear.A.shape} and {linear.B.shape}"
        )
    axes: dict[str, AxisModel] = {}
    for index, name in enumerate(AXES):
        rows = slice(2 * index, 2 * index + 2)
        for other in range(3):
            if other == index:
                continue
            block = linear.A[rows, 2 * other: 2 * other + 2]
            if any(sp.simplify(entry) != 0 for entry in block):
                raise DeriveError(
                    f"linear: A couples {name} with {AXES[other]} (block {block.tolist()})"
                )
            if sp.simplify(linear.B[rows, other][0]) != 0 or sp.simplify(
                linear.B[rows, other][1]
            ) != 0:
                raise DeriveError(
                    f"linear: B drives {name} with the {AXES[other]} torque"
                )
        A_ax = linear.A[rows, rows]
        B_full = linear.B[rows, :]
        B_ax = B_full[:, index]
        if B_ax[0] != 0 or B_ax[1] == 0:
            raise DeriveError(
                f"linear: expected the {name} input column [0, 1/I], got {list(B_ax)}"
            )
        C = sp.Matrix([[1, 0]])
        b0 = B_ax[1]
        axes[name] = AxisModel(
            name=name,
            angle=linear.state[2 * index],
            rate=linear.state[2 * index + 1],
            inertia=sp.cancel(1 / b0),
            index=index,
            A=A_ax,
            B=B_ax,
            B_full=B_full,
            C=C,
            transfer_function=transfer_function(A_ax, B_ax, C),
            b0=b0,
        )
    return axes


def transfer_function(A, B, C, D=None, *, var=s) -> sp.Expr:
    """SISO transfer function ``G(var) = C (var I - A)^-1 B + D`` as a cancelled rational.

    Parameters
    ----------
    A : matrix-like, n x n
    B : matrix-like, n x 1
    C : matrix-like, 1 x n
    D : scalar or 1x1 matrix-like, optional
        Feedthrough, default 0.
    var : sympy.Symbol, keyword-only
        Transform variable (default ``s``; use ``q`` for a discrete-time model).

    Returns
    -------
    sympy.Expr
        ``C adj(var I - A) B / det(var I - A) + D`` after ``sympy.cancel`` (common factors
        removed). For an axis of Eq. 13 this is Eq. 44, ``1/(I s^2)``.

    Raises
    ------
    ShapeError
        Non-square ``A`` or a non-SISO ``B``/``C``/``D``.
    TypeError
        ``var`` is not a SymPy symbol.
    """
    A = check_matrix("A", A, square=True)
    n = A.rows
    B = check_matrix("B", B, rows=n, cols=1)
    C = check_matrix("C", C, rows=1, cols=n)
    D = sp.zeros(1, 1) if D is None else check_matrix("D", D, rows=1, cols=1)
    if not isinstance(var, sp.Symbol):
        raise TypeError(f"var: expected a SymPy Symbol, got {type(var).__name__}")
    M = var * sp.eye(n) - A
    den = M.det(method="berkowitz")
    num = (C * M.adjugate(method="berkowitz") * B)[0, 0]
    return sp.cancel(num / den + D[0, 0])
