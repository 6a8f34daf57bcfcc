"""Recursive least squares for the indirect self-tuning regulator (paper Eq. 60-62).

Model (Eq. 21, ARX form): ``y(t) = -a1 y(t-1) - a2 y(t-2) + b0 u(t-1) + b1 u(t-2)``,
i.e. ``y(t) = phi(t)^T theta`` with ``theta = [a1, a2, b0, b1]`` (Eq. 60) and the
regressor ``phi(t) = [-y(t-1), -y(t-2), u(t-1), u(t-2)]``.  The paper's Eq. 61
prints the regressor without the minus signs (design note 6); with it, RLS
converges to ``[-a1, -a2, b0, b1]`` instead of the true parameters.

RLS with exponential forgetting factor ``lam`` (Åström & Wittenmark Eq. 2.21)::

    eps     = y - phi^T theta                  (Eq. 62)
    K       = P phi / (lam + phi^T P phi)
    theta+  = theta + K eps
    P+      = (I - K phi^T) P / lam = (P - (P phi)(P phi)^T / (lam + phi^T P phi)) / lam

The expressions are written in terms of the shared sub-expressions ``P phi`` and
``lam + phi^T P phi`` (not expanded) so that code generation with CSE stays compact.
"""

from __future__ import annotations

import operator
from dataclasses import dataclass

import sympy as sp

from derive._checks import DeriveError, check_number_or_symbol

__all__ = ["regressor", "RLSUpdate", "rls_update"]


def regressor(y1, y2, u1, u2) -> sp.Matrix:
    """Regressor of the second-order ARX model (Eq. 61 with the minus signs restored).

    Parameters
    ----------
    y1, y2 : number or sympy.Expr
        Past outputs ``y(t-1)``, ``y(t-2)``.
    u1, u2 : number or sympy.Expr
        Past inputs ``u(t-1)``, ``u(t-2)``.

    Returns
    -------
    sympy.Matrix
        4x1 ``[-y1, -y2, u1, u2]``, so that ``y(t) = regressor^T [a1, a2, b0, b1]``.
    """
    y1 = check_number_or_symbol("y1", y1)
    y2 = check_number_or_symbol("y2", y2)
    u1 = check_number_or_symbol("u1", u1)
    u2 = check_number_or_symbol("u2", u2)
    return sp.Matrix([-y1, -y2, u1, u2])


@dataclass(frozen=True)
class RLSUpdate:
    """One symbolic RLS step (Eq. 62 and Å&W Eq. 2.21).

    Attributes
    ----------
    theta : sympy.Matrix
        n x 1 symbols ``theta_0 .. theta_{n-1}`` (current estimate theta(t-1)).
    P_entries : tuple[sympy.Symbol, ...]
        The n(n+1)/2 upper-triangle symbols ``p00, p01, ..., p{n-1}{n-1}`` (row-major).
    phi : sympy.Matrix
        n x 1 regressor symbols ``phi_0 .. phi_{n-1}``.
    y : sympy.Symbol
        Current measurement y(t).
    lam : sympy.Symbol
        Forgetting factor (0 < lam <= 1).
    epsilon : sympy.Expr
        Prediction error ``y - phi^T theta`` (Eq. 62).
    gain : sympy.Matrix
        ``K = P phi / (lam + phi^T P phi)``.
    theta_next : sympy.Matrix
        ``theta + K epsilon``.
    P_next : sympy.Matrix
        ``(P - K phi^T P) / lam`` written symmetrically; ``P_next[i, j]`` and
        ``P_next[j, i]`` are the same expression.
    P : sympy.Matrix
        n x n symmetric matrix built from ``P_entries``.
    """

    theta: sp.Matrix
    P_entries: tuple
    phi: sp.Matrix
    y: sp.Symbol
    lam: sp.Symbol
    epsilon: sp.Expr
    gain: sp.Matrix
    theta_next: sp.Matrix
    P_next: sp.Matrix
    P: sp.Matrix = None


def _p_name(i: int, j: int, n: int) -> str:
    return f"p{i}{j}" if n <= 10 else f"p{i}_{j}"


def rls_update(*, n=4) -> RLSUpdate:
    """Symbolic recursive-least-squares update with forgetting factor.

    Parameters
    ----------
    n : int, optional
        Number of parameters (4 for Eq. 60: ``[a1, a2, b0, b1]``).

    Returns
    -------
    RLSUpdate
        Symbols and update expressions; see the module docstring for the equations.

    Raises
    ------
    TypeError
        ``n`` is not an int.
    DeriveError
        ``n`` < 1.
    """
    if isinstance(n, bool):
        raise TypeError("n: expected a positive int, got bool")
    try:
        n = operator.index(n)
    except TypeError as exc:
        raise TypeError(f"n: expected a positive int, got {type(n).__name__}") from exc
    if n < 1:
        raise DeriveError(f"n: must be >= 1, got {n}")

    theta = sp.Matrix(sp.symbols(f"theta_0:{n}", real=True))
    phi = sp.Matrix(sp.symbols(f"phi_0:{n}", real=True))
    y = sp.Symbol("y", real=True)
    lam = sp.Symbol("lam", positive=True)
    entries = {}
    for i in range(n):
        for j in range(i, n):
            entries[(i, j)] = sp.Symbol(_p_name(i, j, n), real=True)
    P = sp.Matrix(n, n, lambda i, j: entries[(min(i, j), max(i, j))])

    epsilon = y - (phi.T * theta)[0, 0]
    P_phi = P * phi  # n x 1, linear in the p's
    denom = lam + (phi.T * P_phi)[0, 0]
    gain = P_phi / denom
    theta_next = theta + gain * epsilon
    P_next = sp.zeros(n, n)
    for i in range(n):
        for j in range(i, n):
            value = (P[i, j] - P_phi[i] * P_phi[j] / denom) / lam
            P_next[i, j] = value
            P_next[j, i] = value
    return RLSUpdate(
        theta=theta,
        P_entries=tuple(entries[key] for key in sorted(entries)),
        phi=phi,
        y=y,
        lam=lam,
        epsilon=epsilon,
        gain=gain,
        theta_next=theta_next,
        P_next=P_next,
        P=P,
    )
