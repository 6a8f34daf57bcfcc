"""Fixed-step integration of a continuous plant: the classical fourth-order Runge-Kutta step."""

from __future__ import annotations

import casadi as ca

from sim._checks import integer as _integer
from sim._checks import real as _real
from sim.engine.blocks import _check_function

__all__ = ["rk4_step", "rk4_function"]


def rk4_step(rhs: ca.Function, x, u, d, dt, *, n_sub: int = 1, p=None):
    """One fixed step of the classical Runge-Kutta method with ``u`` and ``d`` held.

    ``n_sub`` sub-steps of ``h = dt / n_sub``:
    ``x <- x + h/6 (k1 + 2 k2 + 2 k3 + k4)`` with ``k1 = f(x)``, ``k2 = f(x + h/2 k1)``,
    ``k3 = f(x + h/2 k2)``, ``k4 = f(x + h k3)`` (local error O(h^5), global O(h^4)).

    Parameters
    ----------
    rhs : casadi.Function
        ``(x, u, d) -> xdot`` or ``(x, u, d, p) -> xdot``.
    x, u, d : casadi SX/MX/DM or array_like
        Symbolic arguments give a symbolic expression (to build Functions), numeric ones a DM.
    p : optional
        Run-time parameters, passed as the fourth argument when ``rhs`` takes one.
    dt : float
        Step length (s), > 0.
    n_sub : int, keyword-only
        Number of RK4 sub-steps (>= 1).
    """
    if not isinstance(rhs, ca.Function):
        raise TypeError(f"rhs: expected a casadi.Function, got {type(rhs).__name__}")
    dt = _real("dt", dt, positive=True)
    n_sub = _integer("n_sub", n_sub)
    h = dt / n_sub
    extra = () if rhs.n_in() == 3 else ((ca.DM(0, 1) if p is None else p),)
    for _ in range(n_sub):
        k1 = rhs(x, u, d, *extra)
        k2 = rhs(x + (h / 2) * k1, u, d, *extra)
        k3 = rhs(x + (h / 2) * k2, u, d, *extra)
        k4 = rhs(x + h * k3, u, d, *extra)
        x = x + (h / 6) * (k1 + 2 * k2 + 2 * k3 + k4)
    return x


def rk4_function(rhs: ca.Function, dt, *, n_sub: int = 1, name: str = "rk4") -> ca.Function:
    """:func:`rk4_step` as a ``casadi.Function`` ``(x, u, d[, p]) -> x_next`` (SX when possible).

    The ``p`` input is there when ``rhs`` takes one.
    """
    if not (isinstance(rhs, ca.Function) and rhs.n_in() == 4):
        _check_function("rhs", rhs, 3, 1)
    with_p = rhs.n_in() == 4
    last = None
    for sym in (ca.SX, ca.MX):
        try:
            x = sym.sym("x", rhs.numel_in(0))
            u = sym.sym("u", rhs.numel_in(1))
            d = sym.sym("d", rhs.numel_in(2))
            pp = sym.sym("p", rhs.numel_in(3) if with_p else 0)
            x_next = rk4_step(rhs, x, u, d, dt, n_sub=n_sub, p=pp)
            args, names = ([x, u, d, pp], ["x", "u", "d", "p"]) if with_p else \
                ([x, u, d], ["x", "u", "d"])
            return ca.Function(name, args, [ca.densify(x_next)], names, ["x_next"])
        except (RuntimeError, NotImplementedError) as exc:  # rhs not SX-evaluable
            last = exc
    raise last  # pragma: no cover
