"""PD on the angle error for one decoupled axis ``I angle'' = u`` (pure SymPy).

``u = kp (u_c - angle) - kd rate``; matching ``I s^2 + kd s + kp`` with
``I (s^2 + 2 zeta wn s + wn^2)`` gives ``kp = I wn^2``, ``kd = 2 zeta wn I``.
"""

from dataclasses import dataclass

import sympy as sp

__all__ = ["PDLaw", "pd_law"]


@dataclass(frozen=True)
class PDLaw:
    """The symbols, the law ``u`` and the gains that place the closed loop."""

    inertia: sp.Symbol
    zeta: sp.Symbol
    wn: sp.Symbol
    angle: sp.Symbol
    rate: sp.Symbol
    uc: sp.Symbol
    kp: sp.Symbol
    kd: sp.Symbol
    u: sp.Expr
    gains: tuple          # (kp, kd) as functions of (inertia, zeta, wn)
    closed_loop: sp.Expr  # characteristic polynomial in s with the gains substituted


def pd_law() -> PDLaw:
    """Derive the law and its pole-placing gains (solved, not typed in)."""
    inertia, zeta, wn = sp.symbols("inertia zeta wn", positive=True)
    angle, rate, uc, kp, kd, s = sp.symbols("angle rate uc kp kd s", real=True)
    u = kp * (uc - angle) - kd * rate
    # I angle'' = u with uc = 0: I s^2 + kd s + kp must equal I (s^2 + 2 zeta wn s + wn^2)
    loop = sp.Poly(inertia * s**2 - u.subs({uc: 0, angle: 1, rate: s}), s)
    target = sp.Poly(inertia * (s**2 + 2 * zeta * wn * s + wn**2), s)
    sol = sp.solve([a - b for a, b in zip(loop.all_coeffs(), target.all_coeffs())], [kp, kd],
                   dict=True)[0]
    gains = (sp.factor(sol[kp]), sp.factor(sol[kd]))
    closed = sp.expand(loop.as_expr().subs({kp: gains[0], kd: gains[1]}))
    return PDLaw(inertia, zeta, wn, angle, rate, uc, kp, kd, u, gains, closed)
