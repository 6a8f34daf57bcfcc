"""Concurrent-learning full-state MRAC (beyond the paper; Chowdhary & Johnson 2010, 2011).

The paper's law (Eq. 43, :mod:`derive.mrac`) makes the tracking error converge but its
parameters only under persistent excitation (Sections V-C, VI).  Concurrent learning adds
recorded data to the adaptation: with a *history stack* of ``N`` recorded points ``j`` whose
model error ``eps_j`` is computable from measured data, the law

    theta' = -Gamma (Psi^T P e + kc sum_j phi_j eps_j)

(``Psi^T P e = Phi(x) e^T P b`` of Eq. 43: ``Psi = b omega^T``) drives ``theta~`` to zero
exponentially as soon as the stack's information matrix ``Omega = sum_j phi_j phi_j^T`` is
positive definite (the *rank condition*: ``rank [phi_1 ... phi_N] = 3``), without persistent
excitation of the current signals.

Everything below is derived from the full-state MRAC of one axis (:func:`derive.mrac.mrac_full_state`,
Eq. 30-43, reused, not copied):

* ``Psi = b omega^T`` with ``b = [0, 1/I]^T`` and ``omega = [u_c, -x1, -x2]^T`` (Eq. 39 factored;
  the factorization is verified);
* the *model error of a recorded point* ``j``: the axis with a restoring stiffness ``k`` and
  damping ``c`` (zero in Eq. 31; the rig has both), ``I x2' = u - k x1 - c x2``, has the ideal
  parameters ``theta* = [I bm0, I am2 - k, I am1 - c]`` (Eq. 36 solved for this plant); solved
  back for ``(I, k, c)`` and put into the plant equation at the recorded point,
  ``u_j = I a_j + k x1_j + c x2_j`` (``a_j`` the angular acceleration at the recorded time,
  estimated from measured rates by a fixed-lag smoother; ``u_j`` the applied torque) is the
  regression ``theta*^T phi_j = u_j`` with ``phi_j = [(a_j + am2 x1_j + am1 x2_j) / bm0, -x1_j,
  -x2_j]``: linear in ``theta*`` and free of the unknowns.  So ``eps_j = theta^T phi_j - u_j``
  is computable, and equals ``theta~^T phi_j`` on the plant (verified, for Eq. 31 and for the
  plant with ``k, c``);
* the Lyapunov argument: with ``V`` of Eq. 40, ``V' = -1/2 e^T Q e - kc theta~^T Omega theta~``
  (chain rule along Eq. 38, verified), hence, for ``Gamma = gamma I``,
  ``V' <= -min(q_min / p_max, 2 kc gamma omega_min) V``: ``(e, theta~)`` decays exponentially
  at half that rate once ``omega_min = lambda_min(Omega) > 0`` (the bound's identity is verified);
* the rank condition: ``det Omega = sum over 3-subsets of the 3x3 minors of [phi_1 ... phi_N]
  squared`` (Cauchy-Binet, verified), so ``Omega > 0`` iff the stack has rank 3;
* the fixed-lag smoother: the least-squares quadratic through ``2L + 1`` measured angles ``h``
  apart (Savitzky-Golay) gives the point's angle, rate and acceleration at the window's centre,
  ``L h`` in the past (weights derived from the normal equations with symbolic ``L``, e.g. the
  slope's ``w_k = 3 k / (h L (L + 1) (2L + 1))``).  The recorded torque ``u_j`` is the same
  smoother applied to the input (through its integrals over each sample interval), so
  ``I a_j = u_j`` holds exactly on the double integrator even across a step of the input.

Sign conventions as in :mod:`derive.mrac`: ``e = x - xm``, ``theta~ = theta - theta0``.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass
from functools import cached_property

import sympy as sp

from derive._checks import DeriveError, check_nonnegative_int
from derive.mrac import MRACFullState, _unique_linear_solution, mrac_full_state

__all__ = [
    "ConcurrentLearningMRAC",
    "SmootherDerivative",
    "concurrent_learning_mrac",
    "smoother_derivative",
]


@dataclass(frozen=True)
class SmootherDerivative:
    """Savitzky-Golay smoother at the centre of a ``2L + 1`` window (degree-2 fit of the angle).

    The recorded point's angle, rate and acceleration are the value, slope and curvature at the
    window's centre of the least-squares quadratic through ``2L + 1`` measured angles ``h``
    apart: ``x1 = sum_k v_k y_k``, ``x2 = sum_k w_k y_k``, ``a = sum_k q_k y_k``.  Fitting the
    angle (not differentiating a measured rate twice) keeps encoder quantization from being
    amplified.

    Attributes
    ----------
    L : Symbol
        Half-window (samples), a positive integer symbol.
    h : Symbol
        Sample spacing (s).
    k : Symbol
        Sample offset from the centre, ``-L..L``.
    value_weight, weight, curvature_weight : Expr
        ``v_k`` (1), ``w_k`` (1/s) and ``q_k`` (1/s^2).
    moments : tuple of Expr
        ``(S0, S2, S4)``: ``sum k^0, k^2, k^4`` over the window (odd moments vanish).
    s : Symbol
        Index of a sample interval ``(t_(s-1), t_s]``, ``-L+1..L``.
    torque_weights : tuple of Expr
        ``(A_s, B_s) = (h sum_{k>=s} q_k (k - s), sum_{k>=s} q_k)``: with the torque's
        integrals over each interval, ``dU_s = int u dt`` and ``dM_s = int (t_s - t) u dt``,
        the double integrator ``I x1'' = u`` gives ``I sum_k q_k x1_k = sum_s (A_s dU_s + B_s
        dM_s)`` exactly (the curvature weights annihilate ``1`` and ``k``): ``u_f`` is the
        torque consistent with the smoothed acceleration, for any input (steps included).
    """

    L: sp.Symbol
    h: sp.Symbol
    k: sp.Symbol
    value_weight: sp.Expr
    weight: sp.Expr
    curvature_weight: sp.Expr
    moments: tuple
    s: sp.Symbol
    torque_weights: tuple

    def double_integrator_residual(self, half_window: int) -> sp.Expr:
        """``I sum_k q_k x1_k - sum_s (A_s dU_s + B_s dM_s)`` on ``I x1'' = u``, any ``u``: 0.

        ``x1_k = x1_(-L) + x2_(-L) h (k + L) + sum_(s<=k) ((t_k - t_s) dU_s + dM_s) / I``.
        """
        n = check_nonnegative_int("half_window", half_window, error=DeriveError)
        inertia, x0, v0, hh = sp.symbols("I x1_0 x2_0 h_", positive=True)
        dU = {j: sp.Symbol(f"dU_{j + n}") for j in range(-n + 1, n + 1)}
        dM = {j: sp.Symbol(f"dM_{j + n}") for j in range(-n + 1, n + 1)}
        x1 = {k: x0 + v0 * hh * (k + n) + sum(((k - j) * hh * dU[j] + dM[j]
                                               for j in range(-n + 1, k + 1)), sp.S.Zero) / inertia
              for k in range(-n, n + 1)}
        sub = {self.L: n, self.h: hh}
        lhs = inertia * sum(self.curvature_weight.subs(sub | {self.k: k}) * x1[k] for k in x1)
        A, B = self.torque_weights
        rhs = sum(A.subs(sub | {self.s: j}) * dU[j] + B.subs(sub | {self.s: j}) * dM[j]
                  for j in dU)
        return sp.simplify(sp.expand(lhs - rhs))

    def weights(self, half_window: int, spacing=1, *, which: str = "weight") -> list:
        """The exact weights ``[., ...]`` (``k = -L..L``) of ``which`` for a concrete window."""
        n = check_nonnegative_int("half_window", half_window, error=DeriveError)
        if n < 1:
            raise DeriveError(f"half_window: must be >= 1, got {half_window}")
        expr = getattr(self, which)
        return [expr.subs({self.L: n, self.h: spacing, self.k: j}) for j in range(-n, n + 1)]


def smoother_derivative() -> SmootherDerivative:
    """Derive the fixed-lag smoother's weights for a symbolic half-window ``L``.

    The quadratic ``y ~ c0 + c1 k + c2 k^2`` fitted by least squares to ``y_k``, ``k = -L..L``,
    has normal equations ``M c = r`` with the window moments ``S_i = sum k^i`` and ``r = [R0,
    R1, R2]``, ``R_i = sum k^i y_k``; ``S1 = S3 = 0`` on the symmetric window.  The value at the
    centre is ``c0``, the slope ``c1 / h``, the curvature ``2 c2 / h^2``; each is linear in the
    ``R_i``, so the weight of ``y_k`` follows by the chain rule ``d/dR_i * k^i``.

    Returns
    -------
    SmootherDerivative
    """
    L = sp.Symbol("L", positive=True, integer=True)
    h = sp.Symbol("h", positive=True)
    k = sp.Symbol("k", integer=True)
    S = [sp.factor(sp.summation(k**i, (k, -L, L))) for i in range(5)]
    if S[1] != 0 or S[3] != 0:
        raise DeriveError("smoother: odd moments of the symmetric window must vanish")  # pragma: no cover
    R = sp.symbols("R0:3")
    c = sp.symbols("c0:3")
    M = sp.Matrix([[S[i + j] for j in range(3)] for i in range(3)])
    sol = sp.solve(list(M * sp.Matrix(c) - sp.Matrix(R)), c, dict=True)
    if len(sol) != 1:
        raise DeriveError("smoother: the normal equations must have a unique solution")  # pragma: no cover

    def weight_of(expr):
        return sp.factor(sum(sp.diff(expr, R[i]) * k**i for i in range(3)))

    value = weight_of(sol[0][c[0]])
    slope = weight_of(sol[0][c[1]] / h)
    curvature = weight_of(2 * sol[0][c[2]] / h**2)
    s = sp.Symbol("s", integer=True)
    A = sp.factor(h * sp.summation(curvature * (k - s), (k, s, L)))
    B = sp.factor(sp.summation(curvature, (k, s, L)))
    return SmootherDerivative(L=L, h=h, k=k, value_weight=value, weight=slope,
                              curvature_weight=curvature, moments=(S[0], S[2], S[4]), s=s,
                              torque_weights=(A, B))


@dataclass(frozen=True)
class ConcurrentLearningMRAC:
    """Concurrent-learning full-state MRAC of one axis (see the module docstring).

    Attributes
    ----------
    base : MRACFullState
        The paper's full-state MRAC (Eq. 30-43) it extends.
    b : sympy.Matrix
        2x1 input direction ``[0, 1/I]`` (Eq. 31).
    omega : sympy.Matrix
        3x1 regressor ``[u_c, -x1, -x2]``: ``Psi = b omega^T``.
    general : dict
        The plant with stiffness and damping: symbols ``I, k, c`` and ``theta_ideal``
        (``theta*`` of that plant).
    kc : Symbol
        Concurrent-learning weight (> 0).
    points : tuple of dict
        Per recorded point ``j``: symbols ``x1, x2, u, a`` (angle, rate, applied torque,
        estimated acceleration at its recorded time).
    phi : tuple of sympy.Matrix
        ``phi_j = [(a_j + am2 x1_j + am1 x2_j) / bm0, -x1_j, -x2_j]`` (3x1).
    y : tuple of Expr
        ``y_j = u_j``.
    eps : tuple of Expr
        ``eps_j = theta^T phi_j - y_j``: the model error of point ``j``.
    Omega : sympy.Matrix
        3x3 information matrix ``sum_j phi_j phi_j^T``.
    theta_dot : sympy.Matrix
        ``-Gamma (Psi^T P e + kc sum_j phi_j eps_j)``.
    """

    base: MRACFullState
    b: sp.Matrix
    omega: sp.Matrix
    general: dict
    kc: sp.Symbol
    points: tuple
    phi: tuple
    y: tuple
    eps: tuple
    Omega: sp.Matrix
    theta_dot: sp.Matrix

    # ------------------------------------------------------------------ verification (lazy)
    @cached_property
    def factorization_residual(self) -> sp.Matrix:
        """``Psi - b omega^T``: zeros (Eq. 39 factored)."""
        return (self.base.Psi - self.b * self.omega.T).applyfunc(sp.cancel)

    @cached_property
    def plant_substitution(self) -> dict:
        """The recorded points' plant equations ``u_j = I a_j`` (Eq. 31, second row)."""
        return {p["u"]: self.base.inertia * p["a"] for p in self.points}

    @cached_property
    def model_error_residual(self) -> tuple:
        """``eps_j - theta~^T phi_j`` on the plant (``u_j = I a_j``): zeros."""
        tt = self.base.theta - self.base.theta_ideal
        return tuple(sp.expand((e - (tt.T * f)[0, 0]).xreplace(self.plant_substitution))
                     for e, f in zip(self.eps, self.phi, strict=True))

    @cached_property
    def general_model_error_residual(self) -> tuple:
        """As :attr:`model_error_residual` on the plant with stiffness and damping: zeros."""
        g = self.general
        tt = self.base.theta - g["theta_ideal"]
        sub = {p["u"]: g["I"] * p["a"] + g["k"] * p["x1"] + g["c"] * p["x2"] for p in self.points}
        return tuple(sp.expand((e - (tt.T * f)[0, 0]).xreplace(sub))
                     for e, f in zip(self.eps, self.phi, strict=True))

    @cached_property
    def Vdot_closed_residual(self) -> sp.Expr:
        """``V' + 1/2 e^T Q e + kc theta~^T Omega theta~`` along Eq. 38 with this law: 0.

        ``theta`` in ``eps_j`` is ``theta0 + theta~`` and ``u_j = I a_j``; ``P`` must solve
        Eq. 41 (the closed form of :func:`derive.mrac.lyapunov_closed_form`).
        """
        m = self.base
        tt = m.theta_tilde
        to_tilde = dict(zip(m.theta, list(m.theta_ideal + tt)))
        law = self.theta_dot.xreplace(to_tilde).xreplace(self.plant_substitution)
        Vdot = m.Vdot_chain_rule.xreplace(dict(zip(m.theta_tilde_dot, law)))
        # the law is written in e = x - xm, V's chain rule in e_sym: x = e_sym + xm.
        Vdot = sp.expand(Vdot.xreplace({m.x[0]: m.e_sym[0] + m.xm[0],
                                        m.x[1]: m.e_sym[1] + m.xm[1]}))
        target = (-sp.Rational(1, 2) * (m.e_sym.T * m.Q * m.e_sym)[0, 0]
                  - self.kc * (tt.T * self.Omega * tt)[0, 0])
        return sp.cancel(Vdot - sp.expand(target))

    @cached_property
    def cauchy_binet_residual(self) -> sp.Expr:
        """``det Omega - sum of the squared 3x3 minors of [phi_1 ... phi_N]``: 0 (rank condition)."""
        Z = sp.Matrix.hstack(*self.phi)
        minors = sum(Z.extract([0, 1, 2], list(cols)).det() ** 2
                     for cols in itertools.combinations(range(Z.cols), 3))
        return sp.expand(self.Omega.det() - minors)

    @cached_property
    def rates(self) -> dict:
        """Symbols and expressions of the exponential bound ``V' <= -alpha V``.

        Keys ``q_min, p_max, gamma, omega_min`` (symbols) and ``tracking`` (``q_min / p_max``),
        ``parameter`` (``2 kc gamma omega_min``).  ``alpha = min(tracking, parameter)``; the
        state ``(e, theta~)`` decays as ``exp(-alpha t / 2)``.
        """
        q_min, p_max, gamma, omega_min = sp.symbols("q_min p_max gamma omega_min", positive=True)
        return {"q_min": q_min, "p_max": p_max, "gamma": gamma, "omega_min": omega_min,
                "tracking": q_min / p_max, "parameter": 2 * self.kc * gamma * omega_min}

    @cached_property
    def parameter_bound_residual(self) -> sp.Expr:
        """With ``Gamma = gamma I``: ``-kc tt^T Omega tt + parameter * tt^T Gamma^-1 tt / 2``
        minus ``-kc tt^T (Omega - omega_min I) tt``: 0.  The last form is <= 0 because
        ``Omega - omega_min I >= 0``, which is the parameter half of the bound."""
        r = self.rates
        tt = self.base.theta_tilde
        Ginv = sp.eye(3) / r["gamma"]
        lhs = (-self.kc * (tt.T * self.Omega * tt)[0, 0]
               + r["parameter"] * sp.Rational(1, 2) * (tt.T * Ginv * tt)[0, 0])
        rhs = -self.kc * (tt.T * (self.Omega - r["omega_min"] * sp.eye(3)) * tt)[0, 0]
        return sp.expand(lhs - rhs)


def concurrent_learning_mrac(*, n_points: int = 3, **mrac_options) -> ConcurrentLearningMRAC:
    """Derive the concurrent-learning MRAC of one axis with a stack of ``n_points`` points.

    Parameters
    ----------
    n_points : int, default 3
        Recorded points written out symbolically (the law's form does not depend on it; 3 is
        the least that can satisfy the rank condition).
    **mrac_options
        Passed to :func:`derive.mrac.mrac_full_state` (``inertia, bm0, am1, am2, Q, Gamma,
        P``).

    Returns
    -------
    ConcurrentLearningMRAC

    Raises
    ------
    DeriveError
        ``n_points`` not an integer >= 1; the errors of :func:`derive.mrac.mrac_full_state`.
    """
    n = check_nonnegative_int("n_points", n_points, error=DeriveError)
    if n < 1:
        raise DeriveError(f"n_points: must be >= 1, got {n_points}")
    m = mrac_full_state(**mrac_options)
    x1, x2 = m.x
    # Psi = b omega^T with b the plant's input column (Eq. 31): omega = Psi's second row / b2.
    b = m.B
    omega = (m.Psi[1, :] / b[1]).T.applyfunc(sp.cancel)
    # The axis with stiffness k and damping c: ideal parameters by Eq. 36's matching.
    Ig = sp.Symbol("I_g", positive=True)
    kg, cg = sp.symbols("k_g c_g", real=True)
    Ag = sp.Matrix([[0, 1], [-kg / Ig, -cg / Ig]])
    closed = (Ag * m.x + sp.Matrix([0, 1 / Ig]) * m.u).applyfunc(sp.expand)
    match = [sp.expand(v) for v in list(closed.jacobian(m.x) - m.Am)
             + list(closed.jacobian(sp.Matrix([m.uc])) - m.Bm)]
    sol = _unique_linear_solution([eq for eq in match if eq != 0], list(m.theta))
    if sol is None:
        raise DeriveError("plant: no unique ideal parameters for the axis with stiffness")  # pragma: no cover
    theta_g = m.theta.xreplace(sol)
    # ... solved back for (I, k, c): the plant equation at a point becomes linear in theta.
    back = _unique_linear_solution([sp.expand(t - v) for t, v in zip(m.theta, theta_g)],
                                   [Ig, kg, cg])
    if back is None:
        raise DeriveError("plant: theta* does not determine (I, k, c)")  # pragma: no cover
    kc = sp.Symbol("k_c", positive=True)
    points, phi, y, eps = [], [], [], []
    for j in range(1, n + 1):
        p = {name: sp.Symbol(f"{name}_{j}", real=True) for name in ("x1", "x2", "u", "a")}
        torque = sp.expand((Ig * p["a"] + kg * p["x1"] + cg * p["x2"]).xreplace(back))
        phi_j = sp.Matrix([torque]).jacobian(m.theta).T.applyfunc(sp.factor)
        if sp.expand(torque - (m.theta.T * phi_j)[0, 0]) != 0:
            raise DeriveError("regression: the torque must be linear in theta")  # pragma: no cover
        points.append(p)
        phi.append(phi_j)
        y.append(p["u"])
        eps.append(sp.expand((m.theta.T * phi_j)[0, 0] - p["u"]))
    Omega = sum((f * f.T for f in phi), sp.zeros(3, 3))
    cl = sum((f * e for f, e in zip(phi, eps, strict=True)), sp.zeros(3, 1))
    theta_dot = m.theta_dot - kc * m.Gamma * cl
    return ConcurrentLearningMRAC(base=m, b=b, omega=omega,
                                  general={"I": Ig, "k": kg, "c": cg, "theta_ideal": theta_g},
                                  kc=kc, points=tuple(points),
                                  phi=tuple(phi), y=tuple(y), eps=tuple(eps), Omega=Omega,
                                  theta_dot=theta_dot)
