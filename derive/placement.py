"""State-feedback pole placement for the decoupled axes (paper Section IV-A, Eq. 12-19).

Control law ``u = -K x + N u_c`` (the paper uses MATLAB ``place``, i.e. ``A - B K`` has the
requested poles). For the double integrator ``x' = [[0, 1], [0, 0]] x + [0, 1/I] u`` with the
desired characteristic polynomial ``s^2 + 2 zeta wn s + wn^2`` the gains are
``K = [I wn^2, 2 zeta wn I]`` and the unity-static-gain reference gain is ``N = K[0]``.
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

from ._checks import (
    DeriveError,
    SpecificationError,
    check_matrix,
    check_positive,
    float_fields,
    float_result,
    rationalize_floats,
)
from .linearize import AxisModel
from .symbols import AXES, s

__all__ = [
    "ackermann",
    "AxisStateFeedback",
    "axis_state_feedback",
    "full_state_feedback",
]


def ackermann(A, B, characteristic_coeffs) -> sp.Matrix:
    """SISO pole-placement gain by Ackermann's formula.

    Parameters
    ----------
    A : matrix-like, n x n
    B : matrix-like, n x 1
    characteristic_coeffs : sequence of n + 1 scalars, or a polynomial in ``s``
        Desired monic characteristic polynomial ``[1, c1, ..., cn]`` (descending powers)
        of ``A - B K``.

    Returns
    -------
    sympy.Matrix
        1 x n ``K = [0 ... 0 1] W_c^-1 p(A)`` with ``W_c = [B, A B, ..., A^(n-1) B]`` and
        ``p(A) = A^n + c1 A^(n-1) + ... + cn I``, so that
        ``det(s I - (A - B K)) = s^n + c1 s^(n-1) + ... + cn``. Float data give the exact
        gain for the decimals the floats print as, rounded to floats.

    Raises
    ------
    ShapeError
        ``A`` not square or ``B`` not n x 1.
    SpecificationError
        ``characteristic_coeffs`` not of length n + 1 or not monic.
    DeriveError
        ``(A, B)`` is not controllable (``det W_c`` is identically zero).
    """
    A = check_matrix("A", A, square=True)
    n = A.rows
    B = check_matrix("B", B, rows=n, cols=1)
    if isinstance(characteristic_coeffs, sp.Expr):
        coeffs = sp.Poly(characteristic_coeffs, s).all_coeffs()
    else:
        try:
            coeffs = [sp.sympify(c, strict=True) for c in characteristic_coeffs]
        except (TypeError, sp.SympifyError) as exc:
            raise TypeError(
                "characteristic_coeffs: expected a sequence of scalars [1, c1, ..., cn]"
            ) from exc
    if len(coeffs) != n + 1:
        raise SpecificationError(
            f"characteristic_coeffs: expected {n + 1} coefficients [1, c1, ..., c{n}], "
            f"got {len(coeffs)}"
        )
    if sp.simplify(coeffs[0] - 1) != 0:
        raise SpecificationError(
            f"characteristic_coeffs: must be monic (leading coefficient 1), got {coeffs[0]}"
        )
    (A_x, B_x, coeffs_x), digits = rationalize_floats(A, B, coeffs)
    if digits is not None:
        # Float data: exact for the decimals the floats print as (an uncontrollable pair
        # then has det W_c = 0 exactly instead of round-off), rounded at the end.
        return float_result(ackermann(A_x, B_x, list(coeffs_x)), digits)
    Wc = sp.zeros(n, n)
    col = B
    for k in range(n):
        Wc[:, k] = col
        col = A * col
    det = sp.cancel(Wc.det(method="berkowitz"))
    if det == 0:
        raise DeriveError("B: the pair (A, B) is not controllable (det of [B, AB, ...] is 0)")
    pA = sp.zeros(n, n)
    power = sp.eye(n)
    for c in reversed(coeffs):
        pA += c * power
        power = A * power
    last_row = sp.zeros(1, n)
    last_row[0, n - 1] = 1
    K = last_row * (Wc.adjugate(method="berkowitz") / det) * pA
    return K.applyfunc(sp.cancel)


@dataclass(frozen=True)
class AxisStateFeedback:
    """State feedback ``u = -K x + N u_c`` for one axis (Eq. 12-18).

    Attributes
    ----------
    axis : str
        'pitch', 'roll' or 'yaw'.
    inertia : sympy.Expr
        Inertia used for the design (the axis' own symbol unless overridden).
    zeta, wn : sympy.Expr
        Desired damping ratio and natural frequency.
    K : sympy.Matrix
        1x2 ``[I wn^2, 2 zeta wn I]``.
    K_embedded : sympy.Matrix
        3x2 gain with ``K`` in the row of the axis input (Eq. 14, 16, 18).
    N : sympy.Expr
        Reference gain ``-1 / (C (A - B K)^-1 B)`` giving unity static gain from ``u_c`` to
        the angle (``= K[0]`` for the double integrator).
    closed_loop : sympy.Matrix
        ``A - B K`` (design inertia).
    poles : tuple
        ``(-zeta wn + j wn sqrt(1 - zeta^2), -zeta wn - j wn sqrt(1 - zeta^2))`` (Eq. 12).
    """

    axis: str
    inertia: sp.Expr
    zeta: sp.Expr
    wn: sp.Expr
    K: sp.Matrix
    K_embedded: sp.Matrix
    N: sp.Expr
    closed_loop: sp.Matrix
    poles: tuple


def axis_state_feedback(axis: AxisModel, *, zeta, wn, inertia=None) -> AxisStateFeedback:
    """Place the poles of one decoupled axis at ``s^2 + 2 zeta wn s + wn^2`` (Eq. 12-18).

    Parameters
    ----------
    axis : AxisModel
        From :func:`derive.linearize.decouple`.
    zeta : number or sympy.Expr, keyword-only
        Damping ratio, numeric > 0.
    wn : number or sympy.Expr, keyword-only
        Natural frequency (rad/s), numeric > 0.
    inertia : number or sympy.Expr, optional, keyword-only
        Design (nominal) inertia substituted for ``axis.inertia``; default the axis' own.

    Returns
    -------
    AxisStateFeedback
        With the paper's PO 10 %, Ts 1 s (the value its script uses, erratum E2) and
        ``I = 0.0552`` this gives ``K = [2.527, 0.442]`` (Eq. 14); with PO 20 % (the stated
        spec, Eq. 12) ``K = [4.248, 0.442]``.

    Raises
    ------
    TypeError
        ``axis`` is not an AxisModel.
    SpecificationError
        ``zeta``, ``wn`` or ``inertia`` numeric and not > 0.
    """
    if not isinstance(axis, AxisModel):
        raise TypeError(f"axis: expected an AxisModel, got {type(axis).__name__}")
    zeta = check_positive("zeta", zeta)
    wn = check_positive("wn", wn)
    (zeta_x, wn_x, inertia_x), digits = rationalize_floats(zeta, wn, inertia)
    if digits is not None:
        exact = axis_state_feedback(axis, zeta=zeta_x, wn=wn_x, inertia=inertia_x)
        return float_fields(exact, digits)
    if inertia is None:
        inertia = axis.inertia
        A, B = axis.A, axis.B
    else:
        inertia = check_positive("inertia", inertia)
        # B = [0, 1/I] scales with 1/I; rescale instead of substituting (a numeric axis
        # inertia cannot be substituted safely). A does not depend on I at hover.
        A = axis.A
        B = (axis.B * axis.inertia / inertia).applyfunc(sp.cancel)
    K = ackermann(A, B, [1, 2 * zeta * wn, wn**2]).applyfunc(sp.factor)
    closed = (A - B * K).applyfunc(sp.cancel)
    dc = (axis.C * closed.adjugate() * B)[0, 0] / closed.det()  # = C (A-BK)^-1 B
    N = sp.factor(-1 / dc)
    K_embedded = sp.zeros(3, 2)
    K_embedded[axis.index, :] = K
    omega_d = wn * sp.sqrt(sp.together(1 - zeta**2))
    poles = (-zeta * wn + sp.I * omega_d, -zeta * wn - sp.I * omega_d)
    return AxisStateFeedback(
        axis=axis.name,
        inertia=inertia,
        zeta=zeta,
        wn=wn,
        K=K,
        K_embedded=K_embedded,
        N=N,
        closed_loop=closed,
        poles=poles,
    )


def full_state_feedback(gains: dict) -> sp.Matrix:
    """Concatenate the three axis gains into the 3x6 gain of Eq. 19.

    Parameters
    ----------
    gains : dict of str to AxisStateFeedback
        One entry per axis of ``AXES`` ('pitch', 'roll', 'yaw'), key equal to ``.axis``.

    Returns
    -------
    sympy.Matrix
        3x6 block-diagonal ``K`` with ``u = -K x`` for ``x`` ordered as Eq. 7.

    Raises
    ------
    TypeError
        ``gains`` is not a dict of AxisStateFeedback.
    DeriveError
        An axis is missing or unknown, or a key does not match its entry's ``axis``.
    """
    if not isinstance(gains, dict):
        raise TypeError(f"gains: expected a dict axis -> AxisStateFeedback, got {type(gains).__name__}")
    unknown = set(gains) - set(AXES)
    if unknown:
        raise DeriveError(f"gains: unknown axes {sorted(unknown)}, expected {AXES}")
    missing = [name for name in AXES if name not in gains]
    if missing:
        raise DeriveError(f"gains: missing axes {missing}")
    K = sp.zeros(3, 6)
    for index, name in enumerate(AXES):
        fb = gains[name]
        if not isinstance(fb, AxisStateFeedback):
            raise TypeError(f"gains: entry {name!r} is not an AxisStateFeedback")
        if fb.axis != name:
            raise DeriveError(f"gains: key {name!r} holds the gains of axis {fb.axis!r}")
        K[index, 2 * index: 2 * index + 2] = fb.K
    return K
