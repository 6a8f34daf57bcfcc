"""Full-state model-reference adaptive control (MRAC) by Lyapunov design (paper Eq. 30-43).

One decoupled axis of the linearized hover (pitch shown; roll and yaw are identical with
their own inertia) is the double integrator of Eq. 31::

    x' = A x + B u,   A = [[0, 1], [0, 0]],   B = [0, 1/I]^T,   x = [x1, x2] = [phi, phi_dot]

(Eq. 30 prints the state vector as ``[phi_dot, phi_ddot]``; it is ``[phi, phi_dot]``,
erratum E8a).  The reference model is Eq. 32, ``xm' = Am xm + Bm uc`` with the companion
``Am = [[0, 1], [-am2, -am1]]`` and ``Bm = [0, bm0]^T``.  The control law is Eq. 33,
``u = theta1 uc - theta2 x1 - theta3 x2``, which gives the closed loop ``x' = Ac x + Bc uc``
(Eq. 34-35).  Everything below is *derived* (Jacobians, ``sp.solve``, the Lyapunov linear
system, the chain rule); nothing from the paper is typed in:

* ideal parameters ``theta0`` from ``Ac(theta) = Am, Bc(theta) = Bm`` (Eq. 36);
* error equation ``e' = Am e + Psi (theta - theta0)`` with ``e = x - xm`` (Eq. 37-39), where
  ``Psi`` is the Jacobian of the closed-loop error right-hand side with respect to theta.  The
  last term of Eq. 37 multiplies ``u_c``, not ``u`` as printed (erratum E8b);
* ``P`` solving ``Am^T P + P Am = -Q`` (Eq. 41) in closed form;
* ``V`` (Eq. 40), its time derivative by the chain rule along the error equation (Eq. 42) and
  the adaptation law ``theta' = -Gamma Psi^T P e`` (Eq. 43; ``theta0`` is constant so
  ``theta~' = theta'``), for which ``V' = -1/2 e^T Q e``.

Sign conventions: ``e = x - xm`` (plant minus model); ``theta~ = theta - theta0``; ``Psi``
contains the unknown ``1/I`` (Eq. 39), which an implementation replaces by an estimate
(:func:`psi_regressor` takes the inertia to use) or absorbs into ``Gamma``.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import sympy as sp

from derive._checks import (
    DeriveError,
    ShapeError,
    check_matrix,
    check_number_or_symbol,
    check_positive,
)
from derive.symbols import I_x

__all__ = [
    "MRACFullState",
    "mrac_full_state",
    "lyapunov_closed_form",
    "psi_regressor",
]


# ----------------------------------------------------------------------------- helpers
def _is_numeric_matrix(mat: sp.Matrix) -> bool:
    return all(sp.sympify(x).is_number for x in mat)


def _routh_hurwitz(coeffs) -> bool:
    """Exact Routh test: True iff the polynomial with ``coeffs`` (descending) is Hurwitz.

    A Hurwitz polynomial has every entry of the first column of its Routh array strictly of
    the sign of the leading coefficient; a zero entry means a root on or right of the axis.
    """
    coeffs = [sp.sympify(c) for c in coeffs]
    if bool(coeffs[0] < 0):
        coeffs = [-c for c in coeffs]
    if any(not bool(c > 0) for c in coeffs):
        return False  # necessary condition: all coefficients strictly positive
    n = len(coeffs) - 1
    upper = coeffs[0::2]
    lower = coeffs[1::2] + [sp.S.Zero] * (len(coeffs[0::2]) - len(coeffs[1::2]))
    for _ in range(n - 1):
        if not bool(lower[0] > 0):
            return False
        new = [(lower[0] * upper[j + 1] - upper[0] * lower[j + 1]) / lower[0]
               for j in range(len(upper) - 1)] + [sp.S.Zero]
        upper, lower = lower, new
    return bool(lower[0] > 0)


def _unique_linear_solution(eqs, unknowns) -> dict | None:
    """Unique solution ``{unknown: value}`` of a linear system, or None (none or infinitely many).

    :func:`sympy.linsolve` (Gaussian elimination over the coefficient field) is an order of
    magnitude cheaper than :func:`sympy.solve` for these small linear systems.
    """
    sol = sp.linsolve(list(eqs), list(unknowns))
    if not isinstance(sol, sp.FiniteSet) or len(sol) != 1:
        return None
    (values,) = sol.args
    if any(v.has(*unknowns) for v in values):
        return None  # a free parameter: the system is singular
    return dict(zip(unknowns, values))


def _check_symmetric(name: str, mat: sp.Matrix) -> None:
    if any(sp.expand(d) != 0 for d in (mat - mat.T)):
        raise DeriveError(f"{name}: must be symmetric, got {mat.tolist()}")


def _check_positive_definite_if_numeric(name: str, mat: sp.Matrix) -> None:
    """Sylvester's criterion (leading principal minors > 0) when every entry is a number."""
    if not _is_numeric_matrix(mat):
        return
    for k in range(1, mat.rows + 1):
        minor = mat[:k, :k].det()
        if not bool(minor > 0):
            raise DeriveError(f"{name}: must be positive definite, got {mat.tolist()}")


# ----------------------------------------------------------------------------- public API
def psi_regressor(x1, x2, uc, inertia) -> sp.Matrix:
    """Regressor ``Psi`` of the full-state MRAC error equation (Eq. 39).

    Parameters
    ----------
    x1, x2 : Expr
        Plant state (angle, rate).
    uc : Expr
        Command signal.
    inertia : Expr
        Inertia used where the unknown ``I`` appears; an implementation passes its current
        estimate (e.g. ``theta1 / bm0``, interpretation I5).

    Returns
    -------
    sympy.Matrix
        2x3 matrix ``[[0, 0, 0], [uc/I, -x1/I, -x2/I]]`` so that ``e' = Am e + Psi theta~``.

    Raises
    ------
    SpecificationError
        A numeric ``inertia`` that is not > 0.
    TypeError
        A non-numeric, non-SymPy argument.
    """
    x1 = check_number_or_symbol("x1", x1)
    x2 = check_number_or_symbol("x2", x2)
    uc = check_number_or_symbol("uc", uc)
    inertia = check_positive("inertia", inertia)
    return sp.Matrix([[0, 0, 0], [uc / inertia, -x1 / inertia, -x2 / inertia]])


def lyapunov_closed_form(Am, Q) -> sp.Matrix:
    """Solve the continuous Lyapunov equation ``Am^T P + P Am = -Q`` for symmetric ``P`` (Eq. 41).

    The ``n (n + 1) / 2`` independent entries of ``P`` are the unknowns of a linear system
    that is solved exactly, so symbolic ``Am`` and ``Q`` give a closed form.

    Parameters
    ----------
    Am : matrix-like
        Square ``n x n`` system matrix (numbers or SymPy expressions).  When numeric it must be
        Hurwitz (checked exactly with the Routh array of its characteristic polynomial).
    Q : matrix-like
        Symmetric ``n x n`` right-hand side (``Q > 0`` for a Lyapunov function; not enforced
        here so that symbolic entries are allowed).

    Returns
    -------
    sympy.Matrix
        Symmetric ``P`` with factored entries.

    Raises
    ------
    DeriveError
        ``Am: must be Hurwitz ...``, ``Q: must be symmetric`` or ``Am: Lyapunov equation is
        singular ...``; :class:`ShapeError` (a ``DeriveError``) ``Am: must be square ...`` /
        ``Q: must be square ...``.
    """
    Am = check_matrix("Am", Am, square=True)
    n = Am.rows
    Q = check_matrix("Q", Q, square=True)
    if Q.shape != (n, n):
        raise ShapeError(f"Q: must be {n}x{n} like Am, got shape {Q.shape}")
    _check_symmetric("Q", Q)
    if _is_numeric_matrix(Am):
        lam = sp.Symbol("lambda")
        coeffs = Am.charpoly(lam).all_coeffs()
        if not _routh_hurwitz(coeffs):
            raise DeriveError(
                f"Am: must be Hurwitz (all eigenvalues in the open left half-plane), got "
                f"{Am.tolist()}"
            )
    unknowns = {}
    for i in range(n):
        for j in range(i, n):
            unknowns[(i, j)] = sp.Dummy(f"p{i}{j}")
    P = sp.Matrix(n, n, lambda i, j: unknowns[(min(i, j), max(i, j))])
    R = Am.T * P + P * Am + Q
    eqs = [sp.expand(R[i, j]) for i in range(n) for j in range(i, n)]
    syms = list(unknowns.values())
    sol = _unique_linear_solution(eqs, syms)
    if sol is None:
        raise DeriveError(
            "Am: Lyapunov equation is singular (eigenvalues with lambda_i + lambda_j = 0), "
            f"no unique P for Am = {Am.tolist()}"
        )
    tidy = {p: sp.factor(sp.cancel(v)) for p, v in sol.items()}  # each entry once
    return P.xreplace(tidy)


@dataclass(frozen=True)
class MRACFullState:
    """Full-state MRAC of one axis (paper Eq. 30-43).  Fields are a contract (see SPEC).

    The design results are dataclass fields, computed by :func:`mrac_full_state`.  The
    verification-only results (residuals, ``Vdot`` and its variants, the printed Eq. 37) are
    read-only attributes computed on first access and cached on the instance
    (:func:`functools.cached_property`), so that designs which only need ``theta_ideal``,
    ``P`` or ``theta_dot`` do not pay for the symbolic checks.  They are not dataclass fields
    (not in ``dataclasses.fields``, ``repr`` or ``==``).

    Attributes
    ----------
    inertia, bm0, am1, am2 : Expr
        Axis inertia and reference-model coefficients (Eq. 32).
    x, xm : sympy.Matrix
        2x1 plant state ``[x1, x2]`` and model state ``[x_m1, x_m2]``.
    uc : Symbol
        Command ``u_c``.
    theta : sympy.Matrix
        3x1 adjustable parameters ``theta_1..3`` (``M = theta1``, ``L = [theta2, theta3]``).
    A, B : sympy.Matrix
        Plant (Eq. 31).
    Am, Bm : sympy.Matrix
        Reference model (Eq. 32).
    u : Expr
        Control law (Eq. 33): ``theta1 uc - theta2 x1 - theta3 x2``.
    Ac, Bc : sympy.Matrix
        Closed loop ``x' = Ac x + Bc uc`` (Eq. 34-35), Jacobians of the closed-loop rhs.
    theta_ideal : sympy.Matrix
        Solution of ``Ac = Am, Bc = Bm`` (Eq. 36): ``I [bm0, am2, am1]``.
    e : sympy.Matrix
        Tracking error ``x - xm``.
    error_rhs : sympy.Matrix
        ``e'`` from the closed loop: ``(Ac x + Bc uc) - (Am xm + Bm uc)`` (Eq. 37, first line).
    Psi : sympy.Matrix
        2x3 regressor (Eq. 39), Jacobian of ``error_rhs`` with respect to ``theta``.
    error_equation_residual : sympy.Matrix (lazy)
        ``error_rhs - (Am e + Psi (theta - theta_ideal))``, expanded: zeros (Eq. 38).
    Q : sympy.Matrix
        Lyapunov weight of Eq. 41.
    P : sympy.Matrix
        By default the closed-form solution of ``Am^T P + P Am = -Q`` (Eq. 41,
        :func:`lyapunov_closed_form`); the ``P`` given to :func:`mrac_full_state` otherwise
        (e.g. symbols, so that ``theta_dot`` and ``V`` are expressed in them).
    lyapunov_residual : sympy.Matrix (lazy)
        ``Am^T P + P Am + Q`` cancelled: zeros for the closed-form ``P``; for a user ``P``
        the condition that makes it a solution of Eq. 41.
    Gamma : sympy.Matrix
        3x3 adaptation gain.
    V : Expr
        Lyapunov function (Eq. 40) in ``e_sym`` and ``theta_tilde``.
    Vdot : Expr (lazy)
        Eq. 42 form: ``-1/2 e^T Q e + theta~^T (Gamma^-1 theta~' + Psi^T P e)``.
    theta_dot : sympy.Matrix
        Adaptation law (Eq. 43): ``-Gamma Psi^T P e`` with ``e = x - xm``.
    Vdot_closed : Expr (lazy)
        ``dV/dt`` with ``theta~' = theta_dot``; equals ``-1/2 e^T Q e`` (verified) when ``P``
        solves Eq. 41.

    Added fields (beyond the SPEC)
    ------------------------------
    e_sym : sympy.Matrix
        2x1 error symbols ``e_1, e_2`` used in ``V``/``Vdot``.
    theta_tilde, theta_tilde_dot : sympy.Matrix
        3x1 symbols for ``theta~`` and its time derivative.
    Vdot_chain_rule : Expr (lazy)
        ``dV/dt`` obtained by the chain rule along ``e' = Am e + Psi theta~`` (Eq. 38).
    Vdot_residual : Expr (lazy)
        ``Vdot_chain_rule - Vdot`` cancelled: 0 (Eq. 42 is right) for the closed-form ``P``;
        ``1/2 e^T lyapunov_residual e`` for a user ``P``.
    Vdot_closed_residual : Expr (lazy)
        ``Vdot_closed + 1/2 e^T Q e`` cancelled: 0 for the closed-form ``P``;
        ``1/2 e^T lyapunov_residual e`` for a user ``P``.
    eq37_printed_residual : sympy.Matrix (lazy)
        ``error_rhs`` minus Eq. 37's third line *as printed* (last term times ``u``):
        ``[0, theta~1/I (uc - u)]``, non-zero -- erratum E8b.
    """

    inertia: sp.Expr
    bm0: sp.Expr
    am1: sp.Expr
    am2: sp.Expr
    x: sp.Matrix
    xm: sp.Matrix
    uc: sp.Symbol
    theta: sp.Matrix
    A: sp.Matrix
    B: sp.Matrix
    Am: sp.Matrix
    Bm: sp.Matrix
    u: sp.Expr
    Ac: sp.Matrix
    Bc: sp.Matrix
    theta_ideal: sp.Matrix
    e: sp.Matrix
    error_rhs: sp.Matrix
    Psi: sp.Matrix
    Q: sp.Matrix
    P: sp.Matrix
    Gamma: sp.Matrix
    V: sp.Expr
    theta_dot: sp.Matrix
    # --- added (not in SPEC) ---
    e_sym: sp.Matrix
    theta_tilde: sp.Matrix
    theta_tilde_dot: sp.Matrix

    # ------------------------------------------------------------------ verification (lazy)
    @cached_property
    def error_equation_residual(self) -> sp.Matrix:
        """``error_rhs - (Am e + Psi (theta - theta_ideal))``, expanded: zeros (Eq. 38)."""
        tt = self.theta - self.theta_ideal
        return (self.error_rhs - (self.Am * self.e + self.Psi * tt)).applyfunc(sp.expand)

    @cached_property
    def eq37_printed_residual(self) -> sp.Matrix:
        """``error_rhs`` minus Eq. 37 as printed (last term times ``u``, erratum E8b)."""
        tt = self.theta - self.theta_ideal
        I = self.inertia
        printed = (self.Am * self.e
                   + sp.Matrix([[0, 0], [-tt[1] / I, -tt[2] / I]]) * self.x
                   + sp.Matrix([0, tt[0] / I]) * self.u)
        return (self.error_rhs - printed).applyfunc(lambda v: sp.factor(sp.expand(v)))

    @cached_property
    def lyapunov_residual(self) -> sp.Matrix:
        """``Am^T P + P Am + Q`` cancelled (Eq. 41)."""
        return (self.Am.T * self.P + self.P * self.Am + self.Q).applyfunc(sp.cancel)

    @cached_property
    def _half_eQe(self) -> sp.Expr:
        return sp.Rational(1, 2) * (self.e_sym.T * self.Q * self.e_sym)[0, 0]

    @cached_property
    def Vdot_chain_rule(self) -> sp.Expr:
        """``dV/dt`` by the chain rule along ``e' = Am e + Psi theta~`` (Eq. 38)."""
        e_sym, tt, ttd = self.e_sym, self.theta_tilde, self.theta_tilde_dot
        e_dot = self.Am * e_sym + self.Psi * tt  # Eq. 38
        return sum(sp.diff(self.V, e_sym[i]) * e_dot[i] for i in range(e_sym.rows)) + sum(
            sp.diff(self.V, tt[k]) * ttd[k] for k in range(tt.rows))

    @cached_property
    def Vdot(self) -> sp.Expr:
        """Eq. 42: ``-1/2 e^T Q e + theta~^T (Gamma^-1 theta~' + Psi^T P e)``."""
        e_sym, tt, ttd = self.e_sym, self.theta_tilde, self.theta_tilde_dot
        return -self._half_eQe + (tt.T * (self.Gamma.inv() * ttd
                                          + self.Psi.T * self.P * e_sym))[0, 0]

    @cached_property
    def Vdot_residual(self) -> sp.Expr:
        """``Vdot_chain_rule - Vdot`` cancelled (0: Eq. 42 is right)."""
        return sp.cancel(sp.expand(self.Vdot_chain_rule - self.Vdot))

    @cached_property
    def Vdot_closed(self) -> sp.Expr:
        """``dV/dt`` with the adaptation law (Eq. 43) substituted for ``theta~'``."""
        theta_dot_e = -self.Gamma * self.Psi.T * self.P * self.e_sym
        return sp.cancel(sp.expand(self.Vdot_chain_rule.xreplace(
            dict(zip(self.theta_tilde_dot, theta_dot_e)))))

    @cached_property
    def Vdot_closed_residual(self) -> sp.Expr:
        """``Vdot_closed + 1/2 e^T Q e`` cancelled (0: ``V' = -1/2 e^T Q e``)."""
        return sp.cancel(self.Vdot_closed + self._half_eQe)


def _spd_matrix(name: str, value, n: int, *, scalar_ok: bool = False) -> sp.Matrix:
    """``value`` as a symmetric n x n matrix, positive definite when numeric (names ``name``)."""
    if scalar_ok and isinstance(value, (int, float, sp.Expr)) and not isinstance(value, sp.MatrixBase):
        return check_positive(name, value, error=DeriveError) * sp.eye(n)
    M = check_matrix(name, value, square=True)
    if M.shape != (n, n):
        extra = " (or a positive scalar)" if scalar_ok else ""
        raise ShapeError(f"{name}: must be a {n}x{n} matrix{extra}, got shape {M.shape}")
    _check_symmetric(name, M)
    _check_positive_definite_if_numeric(name, M)
    return M


def _gamma_matrix(Gamma) -> sp.Matrix:
    if Gamma is None:
        return sp.diag(*sp.symbols("gamma_1:4", positive=True))
    return _spd_matrix("Gamma", Gamma, 3, scalar_ok=True)


def _q_matrix(Q) -> sp.Matrix:
    return sp.eye(2) if Q is None else _spd_matrix("Q", Q, 2)


def _p_matrix(P) -> sp.Matrix:
    return _spd_matrix("P", P, 2)


def mrac_full_state(*, inertia=I_x, bm0=None, am1=None, am2=None, Q=None,
                    Gamma=None, P=None) -> MRACFullState:
    """Derive the full-state Lyapunov MRAC of one axis (paper Eq. 30-43).

    Parameters
    ----------
    inertia : Expr or number, default ``I_x``
        Axis inertia ``I`` (> 0 when numeric).
    bm0, am1, am2 : Expr or number, optional
        Reference model ``bm0 / (s^2 + am1 s + am2)`` (Eq. 32); defaults are the positive
        symbols ``b_m0, a_m1, a_m2``.  Numeric values must be > 0 (``am1, am2 > 0`` is the
        Hurwitz condition of the companion ``Am``).
    Q : 2x2 matrix-like, optional
        Symmetric Lyapunov weight (Eq. 41); default the identity (paper, Table II).  Numeric
        ``Q`` must be positive definite.
    Gamma : 3x3 matrix-like or positive scalar, optional
        Adaptation gain; default ``diag(gamma_1, gamma_2, gamma_3)`` (positive symbols).  A
        scalar ``g`` means ``g I`` (Table II: 5 for pitch/roll, 10 for yaw).
    P : 2x2 matrix-like, optional
        Symmetric matrix used for ``P`` in ``V`` (Eq. 40) and ``theta_dot`` (Eq. 43), e.g.
        symbols ``[[p11, p12], [p12, p22]]`` so that the laws take ``P`` as a parameter.
        Default: the closed-form solution of ``Am^T P + P Am = -Q`` (Eq. 41).  A numeric
        ``P`` must be positive definite; that it solves Eq. 41 is *not* required (see
        ``lyapunov_residual``).

    Returns
    -------
    MRACFullState

    Raises
    ------
    SpecificationError
        A numeric ``inertia``, ``bm0``, ``am1`` or ``am2`` not > 0.
    DeriveError
        ``Q``, ``Gamma`` or ``P`` not symmetric, not positive definite (numeric) or of the
        wrong shape (:class:`ShapeError`).
    """
    inertia = check_positive("inertia", inertia)
    bm0 = sp.Symbol("b_m0", positive=True) if bm0 is None else check_positive("bm0", bm0)
    am1 = sp.Symbol("a_m1", positive=True) if am1 is None else check_positive("am1", am1)
    am2 = sp.Symbol("a_m2", positive=True) if am2 is None else check_positive("am2", am2)
    Qm = _q_matrix(Q)
    G = _gamma_matrix(Gamma)
    Pm = None if P is None else _p_matrix(P)

    x1, x2 = sp.symbols("x_1 x_2", real=True)
    xm1, xm2 = sp.symbols("x_m1 x_m2", real=True)
    uc = sp.Symbol("u_c", real=True)
    th = sp.Matrix(sp.symbols("theta_1:4", real=True))
    x = sp.Matrix([x1, x2])
    xm = sp.Matrix([xm1, xm2])

    # Plant (Eq. 31) and reference model (Eq. 32).
    A = sp.Matrix([[0, 1], [0, 0]])
    B = sp.Matrix([0, 1 / inertia])
    Am = sp.Matrix([[0, 1], [-am2, -am1]])
    Bm = sp.Matrix([0, bm0])

    # Control law (Eq. 33) and closed loop (Eq. 34-35) by substitution + Jacobians.
    u = th[0] * uc - th[1] * x1 - th[2] * x2
    closed_rhs = (A * x + B * u).applyfunc(sp.expand)
    Ac = closed_rhs.jacobian(x)
    Bc = closed_rhs.jacobian(sp.Matrix([uc]))

    # Ideal parameters (Eq. 36): solve the linear system Ac(theta) = Am, Bc(theta) = Bm.
    eqs = [sp.expand(v) for v in list(Ac - Am) + list(Bc - Bm)]
    eqs = [eq for eq in eqs if eq != 0]
    sol = _unique_linear_solution(eqs, list(th))
    if sol is None:
        raise DeriveError(  # pragma: no cover - cannot happen for the double integrator
            "inertia: perfect model following (Eq. 36) has no unique solution"
        )
    theta_ideal = th.xreplace(sol)

    # Error equation (Eq. 37-39); its residuals are lazy attributes of the result.
    e = x - xm
    model_rhs = Am * xm + Bm * uc
    error_rhs = (closed_rhs - model_rhs).applyfunc(sp.expand)
    Psi = error_rhs.jacobian(th)

    # Lyapunov equation (Eq. 41), unless P is given.
    if Pm is None:
        Pm = lyapunov_closed_form(Am, Qm)

    # Lyapunov function (Eq. 40) and adaptation law (Eq. 43); V' (Eq. 42) is lazy.
    e_sym = sp.Matrix(sp.symbols("e_1 e_2", real=True))
    tt = sp.Matrix(sp.symbols("theta_tilde_1:4", real=True))
    ttd = sp.Matrix(sp.symbols("theta_tilde_dot_1:4", real=True))
    Ginv = (sp.diag(*[1 / G[i, i] for i in range(G.rows)]) if G.is_diagonal()
            else G.inv())
    V = (sp.Rational(1, 2) * (e_sym.T * Pm * e_sym)[0, 0]
         + sp.Rational(1, 2) * (tt.T * Ginv * tt)[0, 0])
    theta_dot = -G * Psi.T * Pm * e  # left to right, as printed in Eq. 43

    return MRACFullState(
        inertia=inertia, bm0=bm0, am1=am1, am2=am2, x=x, xm=xm, uc=uc, theta=th,
        A=A, B=B, Am=Am, Bm=Bm, u=u, Ac=Ac, Bc=Bc, theta_ideal=theta_ideal, e=e,
        error_rhs=error_rhs, Psi=Psi, Q=Qm, P=Pm, Gamma=G, V=V, theta_dot=theta_dot,
        e_sym=e_sym, theta_tilde=tt, theta_tilde_dot=ttd,
    )
