"""Robust adaptive laws: projection, sigma- and e-modification, dead zone, RLS guards.

The paper's laws (Eq. 43 for the full-state MRAC, Eq. 56-57 for the output-feedback MRAC,
Eq. 62 for the STR's RLS) are the ideal ones: under measurement noise, bounded disturbances and
unmodelled dynamics their estimates can drift without bound and the loop can burst (Rohrs et
al., 1985; Ioannou & Sun, *Robust Adaptive Control*, 1996, ch. 8).  This module derives the
standard modifications, each from the nominal law it modifies, so that ``design/codegen.py``
emits them like the paper's laws.

Notation: a nominal gradient law ``theta' = Gamma y`` (full-state MRAC, Eq. 43:
``y = -Psi^T P e``; output-feedback MRAC, Eq. 56-57: ``y = phi eps`` or ``-eta eps``) with a
diagonal, positive ``Gamma``; ``theta_bar`` a prior estimate (the laws' initial ``theta(0)``).

Fixed sigma-modification (Ioannou & Sun Sec. 8.5.2, Ioannou & Kokotovic 1983)::

    theta' = Gamma y - sigma Gamma (theta - theta_bar),            sigma > 0

e-modification (Narendra & Annaswamy 1987; the leakage scaled by the error size)::

    theta' = Gamma y - nu |e| Gamma (theta - theta_bar),           nu > 0, |e| = sqrt(e^T e)

Dead zone (Ioannou & Sun Sec. 8.5.7; Peterson & Narendra 1982): no adaptation while the error
is below the level the noise and disturbance can produce::

    theta' = chi Gamma y,    chi = 1 if |e| > e0 else 0

Gradient projection onto a convex set ``S = {theta : g(theta) <= 0}`` (Ioannou & Sun Sec. 4.4,
8.5.6), here the box ``theta1 in [lo, hi]`` written as ``g = (theta1 - lo)(theta1 - hi)``::

    theta' = Gamma y - chi Gamma grad_g grad_g^T Gamma y / (grad_g^T Gamma grad_g),
    chi = 1 if g(theta) >= 0 and grad_g^T Gamma y > 0 (on the boundary, moving out) else 0

For a diagonal ``Gamma`` and ``g`` of ``theta1`` alone this is ``theta1' = (1 - chi) (Gamma
y)_1`` and leaves the other rates unchanged (:func:`box_projection` derives it).  A sampled law
adds the discrete projection (Goodwin & Sin, *Adaptive Filtering, Prediction and Control*, 1984,
Sec. 3.6): ``theta_next = argmin (theta - v)^T Gamma^-1 (theta - v)`` over the box, with ``v``
the unprojected step, which for a diagonal ``Gamma`` is the clamp of ``theta1``
(:func:`discrete_box_projection`).

RLS guards (Goodwin & Sin Sec. 3.3-3.4, 6.7; the STR's Eq. 62 with forgetting ``lam < 1``
winds ``P`` up as ``lam^-k`` when excitation is lost):

* trace bound: ``P <- P trace_max / tr P`` whenever ``tr P > trace_max`` (same eigenvectors,
  the trace held at the bound);
* covariance resetting: ``P <- p_reset I`` whenever ``tr P < trace_min`` (the estimator stays
  alert; Goodwin & Sin's resetting at instants where ``P`` has become small).

Every switched law carries its switch as an indicator symbol ``chi`` in {0, 1}: the emitted
code stays arithmetic and the caller computes ``chi`` from the emitted conditions.  With
``chi = 0`` (inside the bounds, above the dead zone) a law is the nominal one exactly.

Sign conventions: ``e = x - xm`` (plant minus model, as in :mod:`derive.mrac`); ``theta~ =
theta - theta*``; leakage pulls towards ``theta_bar``, not to zero, so that a leaking inertia
estimate ``theta1 / bm0`` tends to the prior guess instead of to zero (where Psi, which divides
by it, would blow up).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import sympy as sp

from derive._checks import DeriveError, ShapeError, check_matrix, check_number_or_symbol
from derive.mrac import MRACFullState, mrac_full_state

__all__ = [
    "sigma_modification",
    "e_modification",
    "dead_zone",
    "ProjectionResult",
    "gradient_projection",
    "box_projection",
    "discrete_box_projection",
    "RobustMRAC",
    "robust_mrac",
    "RLSGuards",
    "rls_guards",
]


# ----------------------------------------------------------------------------- helpers
def _column(name: str, value) -> sp.Matrix:
    if isinstance(value, (list, tuple)):
        value = sp.Matrix(value)
    mat = check_matrix(name, value)
    if mat.cols != 1:
        raise ShapeError(f"{name}: must be a column, got shape {mat.shape}")
    return mat


def _gain(name: str, Gamma, n: int) -> sp.Matrix:
    if isinstance(Gamma, sp.MatrixBase) or isinstance(Gamma, (list, tuple)):
        G = check_matrix(name, Gamma, square=True)
        if G.shape != (n, n):
            raise ShapeError(f"{name}: must be {n}x{n}, got shape {G.shape}")
        return G
    return check_number_or_symbol(name, Gamma) * sp.eye(n)


# ----------------------------------------------------------------------------- leakage
def sigma_modification(rate, theta, theta_bar, Gamma, sigma) -> sp.Matrix:
    """Fixed sigma-modification of a gradient law (Ioannou & Sun Sec. 8.5.2).

    Parameters
    ----------
    rate : column (n x 1)
        The nominal rate ``Gamma y`` (e.g. Eq. 43's ``-Gamma Psi^T P e``).
    theta, theta_bar : column (n x 1)
        Estimate and prior estimate.
    Gamma : n x n matrix or scalar
        Adaptation gain of the nominal law.
    sigma : Expr
        Leakage rate (1/s), ``>= 0``; 0 gives the nominal law.

    Returns
    -------
    sympy.Matrix
        ``rate - sigma Gamma (theta - theta_bar)``.
    """
    rate, theta, theta_bar = (_column(n, v) for n, v in
                              (("rate", rate), ("theta", theta), ("theta_bar", theta_bar)))
    G = _gain("Gamma", Gamma, rate.rows)
    sigma = check_number_or_symbol("sigma", sigma)
    return rate - sigma * G * (theta - theta_bar)


def e_modification(rate, theta, theta_bar, Gamma, nu, e_norm) -> sp.Matrix:
    """e-modification of a gradient law (Narendra & Annaswamy 1987).

    Parameters
    ----------
    rate, theta, theta_bar, Gamma
        As :func:`sigma_modification`.
    nu : Expr
        Leakage gain, ``>= 0``.
    e_norm : Expr
        Size of the tracking error ``|e| = sqrt(e^T e)`` (>= 0): the leakage vanishes with
        the error, so an exact model is followed without bias.

    Returns
    -------
    sympy.Matrix
        ``rate - nu |e| Gamma (theta - theta_bar)``.
    """
    return sigma_modification(rate, theta, theta_bar, Gamma,
                              check_number_or_symbol("nu", nu)
                              * check_number_or_symbol("e_norm", e_norm))


def dead_zone(rate, chi) -> sp.Matrix:
    """Dead-zone law (Ioannou & Sun Sec. 8.5.7): ``chi rate``, ``chi = 1`` iff ``|e| > e0``."""
    return check_number_or_symbol("chi", chi) * _column("rate", rate)


# ----------------------------------------------------------------------------- projection
@dataclass(frozen=True)
class ProjectionResult:
    """Gradient projection of ``theta' = Gamma y`` onto ``{g(theta) <= 0}`` (Sec. 4.4).

    Attributes
    ----------
    g : Expr
        Constraint function (convex); ``g <= 0`` is the admissible set.
    grad : sympy.Matrix
        ``dg/dtheta`` (n x 1).
    outward : Expr
        ``grad^T Gamma y``: > 0 when the nominal rate leaves the set.
    rate_nominal : sympy.Matrix
        ``Gamma y``.
    rate_boundary : sympy.Matrix
        ``Gamma y - Gamma grad grad^T Gamma y / (grad^T Gamma grad)``, cancelled.
    chi : Symbol
        Indicator: 1 on the boundary (``g >= 0``) with ``outward > 0``, else 0.
    rate : sympy.Matrix
        ``rate_nominal + chi (rate_boundary - rate_nominal)``: the projected law.
    """

    g: sp.Expr
    grad: sp.Matrix
    outward: sp.Expr
    rate_nominal: sp.Matrix
    rate_boundary: sp.Matrix
    chi: sp.Symbol
    rate: sp.Matrix


def gradient_projection(y, theta, Gamma, g, *, chi=None) -> ProjectionResult:
    """Project the gradient law ``theta' = Gamma y`` onto ``{theta : g(theta) <= 0}``.

    Ioannou & Sun (1996) Sec. 4.4 and 8.5.6: inside the set, or on its boundary moving
    inwards, the law is unchanged; on the boundary moving outwards, the component of ``Gamma y``
    along ``Gamma grad g`` is removed, so that ``d g/dt = 0`` there.

    Parameters
    ----------
    y : column (n x 1)
        Unprojected direction (``-Psi^T P e`` for Eq. 43).
    theta : column (n x 1)
        Parameter symbols ``g`` depends on.
    Gamma : n x n matrix or scalar
        Positive-definite gain.
    g : Expr
        Convex constraint function of ``theta``.
    chi : Symbol, optional
        Indicator symbol (default ``chi``).

    Returns
    -------
    ProjectionResult

    Raises
    ------
    DeriveError
        ``g`` does not depend on ``theta``.
    """
    y, theta = _column("y", y), _column("theta", theta)
    if y.rows != theta.rows:
        raise ShapeError(f"y: must have {theta.rows} rows like theta, got {y.rows}")
    G = _gain("Gamma", Gamma, theta.rows)
    g = check_number_or_symbol("g", g)
    if not g.has(*theta):
        raise DeriveError(f"g: must depend on theta, got {g}")
    chi = sp.Symbol("chi", nonnegative=True) if chi is None else chi
    grad = sp.Matrix([sp.diff(g, t) for t in theta])
    nominal = G * y
    outward = sp.expand((grad.T * G * y)[0, 0])
    denom = (grad.T * G * grad)[0, 0]
    boundary = (nominal - G * grad * (grad.T * G * y)[0, 0] / denom).applyfunc(sp.cancel)
    rate = (nominal + chi * (boundary - nominal)).applyfunc(sp.expand)
    return ProjectionResult(g=g, grad=grad, outward=outward, rate_nominal=nominal,
                            rate_boundary=boundary, chi=chi, rate=rate)


def box_projection(y, theta, Gamma, lo, hi, *, index=0, chi=None) -> ProjectionResult:
    """:func:`gradient_projection` onto the box ``lo <= theta[index] <= hi``.

    ``g = (theta_i - lo)(theta_i - hi)`` is convex, ``<= 0`` exactly on ``[lo, hi]``, and its
    gradient ``(2 theta_i - lo - hi) e_i`` is outward on both faces.  For a diagonal
    ``Gamma`` the boundary rate is ``Gamma y`` with its ``index`` entry set to 0 (the factor
    ``(2 theta_i - lo - hi)^2`` cancels).

    Returns
    -------
    ProjectionResult
    """
    theta = _column("theta", theta)
    ti = theta[index]
    lo, hi = check_number_or_symbol("lo", lo), check_number_or_symbol("hi", hi)
    return gradient_projection(y, theta, Gamma, (ti - lo) * (ti - hi), chi=chi)


def discrete_box_projection(v, lo, hi, below, above) -> sp.Expr:
    """Discrete projection of one coordinate onto ``[lo, hi]`` (Goodwin & Sin Sec. 3.6).

    ``argmin_theta (theta - v)^2 / gamma`` subject to ``lo <= theta <= hi``, solved with SymPy
    on each active set of the KKT conditions: the unconstrained minimum ``v`` when both are
    inactive, ``lo`` when the lower bound is active (``v < lo``), ``hi`` when the upper one is
    (``v > hi``).  Combined with the indicators ``below = [v < lo]``, ``above = [v > hi]``.

    Returns
    -------
    Expr
        ``v (1 - below - above) + below lo + above hi``.
    """
    v, lo, hi = (check_number_or_symbol(n, x) for n, x in (("v", v), ("lo", lo), ("hi", hi)))
    th, mu, gamma = sp.Symbol("theta"), sp.Symbol("mu"), sp.Symbol("gamma", positive=True)
    cost = (th - v) ** 2 / gamma
    free = sp.solve(sp.diff(cost, th), th)[0]

    def active(bound):
        lagr = cost + mu * (th - bound)
        sol = sp.solve([sp.diff(lagr, th), th - bound], [th, mu], dict=True)[0]
        return sol[th]

    # collected in v, so that an active bound is returned exactly (v * 0 + hi in floats)
    return sp.collect(sp.expand(free + below * (active(lo) - free) + above * (active(hi) - free)),
                      v)


# ----------------------------------------------------------------------------- MRAC
@dataclass(frozen=True)
class RobustMRAC:
    """Robust versions of the full-state MRAC adaptation law (Eq. 43).

    Attributes
    ----------
    base : MRACFullState
        The nominal derivation (with the ``Q``, ``P`` given to :func:`robust_mrac`).
    theta_bar : sympy.Matrix
        Prior estimate symbols ``theta_bar_1..3`` (the law's ``theta(0)``).
    sigma, nu, e_norm, chi : Symbol
        Leakage rate, e-modification gain, ``|e|`` and the switch indicator.
    lo, hi : Symbol
        Bounds of ``theta1 = bm0 I_hat`` (Eq. 36) for the projection.
    theta_dot_sigma, theta_dot_emod, theta_dot_deadzone : sympy.Matrix
        The modified laws.
    projection : ProjectionResult
        Eq. 43 projected onto ``theta1 in [lo, hi]``.
    Vdot_sigma, Vdot_emod, Vdot_deadzone, Vdot_projection : Expr (lazy)
        ``dV/dt`` of Eq. 40 along the error equation (Eq. 38) with each law, in the error
        symbols ``e_1, e_2``, ``theta~`` and ``theta = theta~ + theta*``.
    """

    base: MRACFullState
    theta_bar: sp.Matrix
    sigma: sp.Symbol
    nu: sp.Symbol
    e_norm: sp.Symbol
    chi: sp.Symbol
    lo: sp.Symbol
    hi: sp.Symbol
    theta_dot_sigma: sp.Matrix
    theta_dot_emod: sp.Matrix
    theta_dot_deadzone: sp.Matrix
    projection: ProjectionResult

    def _vdot(self, law: sp.Matrix) -> sp.Expr:
        m = self.base
        sub = {xm: x - e for xm, x, e in zip(m.xm, m.x, m.e_sym)}  # the law in e symbols
        sub.update(dict(zip(m.theta, m.theta_tilde + m.theta_ideal)))
        rates = law.xreplace(sub)
        # theta* is constant, so theta~' = theta'; x enters the law through Psi only
        expr = m.Vdot_chain_rule.xreplace(dict(zip(m.theta_tilde_dot, rates)))
        return sp.expand(expr)

    @cached_property
    def Vdot_sigma(self) -> sp.Expr:
        """``V'`` with sigma-modification: ``-1/2 e^T Q e - sigma theta~^T (theta - theta_bar)``."""
        return self._vdot(self.theta_dot_sigma)

    @cached_property
    def Vdot_emod(self) -> sp.Expr:
        """``V'`` with e-modification: ``-1/2 e^T Q e - nu |e| theta~^T (theta - theta_bar)``."""
        return self._vdot(self.theta_dot_emod)

    @cached_property
    def Vdot_deadzone(self) -> sp.Expr:
        """``V'`` with the dead zone: ``-1/2 e^T Q e`` (chi = 1) or ``e^T P Psi theta~`` (0)."""
        return self._vdot(self.theta_dot_deadzone)

    @cached_property
    def Vdot_projection(self) -> sp.Expr:
        """``V'`` with projection: nominal minus ``chi theta~_1 y_1`` (>= 0 removed, see tests)."""
        return self._vdot(self.projection.rate)


def robust_mrac(*, Q=None, P=None) -> RobustMRAC:
    """Derive the robust full-state MRAC laws from Eq. 43 (:func:`derive.mrac.mrac_full_state`).

    Parameters
    ----------
    Q, P : 2x2 matrix-like, optional
        As :func:`derive.mrac.mrac_full_state` (e.g. symbols, so that the laws take ``P`` as
        a parameter).

    Returns
    -------
    RobustMRAC
        The nominal law is ``theta' = Gamma y`` with ``y = -Psi^T P e`` (Eq. 43); each
        modification is applied to it with the prior ``theta_bar``.
    """
    m = mrac_full_state(Q=Q, P=P)
    G = m.Gamma
    if not G.is_diagonal():  # pragma: no cover - mrac_full_state's default is diagonal
        raise DeriveError("Gamma: the robust laws are derived for a diagonal Gamma")
    theta_bar = sp.Matrix(sp.symbols("theta_bar_1:4", real=True))
    sigma, nu = sp.Symbol("sigma", nonnegative=True), sp.Symbol("nu", nonnegative=True)
    e_norm, chi = sp.Symbol("e_norm", nonnegative=True), sp.Symbol("chi", nonnegative=True)
    lo, hi = sp.Symbol("theta1_min", positive=True), sp.Symbol("theta1_max", positive=True)
    y = -m.Psi.T * m.P * m.e
    nominal = G * y
    if any(sp.expand(v) != 0 for v in nominal - m.theta_dot):
        raise DeriveError("theta_dot: Eq. 43 is not Gamma (-Psi^T P e)")  # pragma: no cover
    return RobustMRAC(
        base=m, theta_bar=theta_bar, sigma=sigma, nu=nu, e_norm=e_norm, chi=chi, lo=lo, hi=hi,
        theta_dot_sigma=sigma_modification(nominal, m.theta, theta_bar, G, sigma),
        theta_dot_emod=e_modification(nominal, m.theta, theta_bar, G, nu, e_norm),
        theta_dot_deadzone=dead_zone(nominal, chi),
        projection=box_projection(y, m.theta, G, lo, hi, index=0, chi=chi),
    )


# ----------------------------------------------------------------------------- RLS
@dataclass(frozen=True)
class RLSGuards:
    """Covariance guards of the RLS of Eq. 62 (Goodwin & Sin Sec. 3.3-3.4).

    Attributes
    ----------
    P : sympy.Matrix
        Symmetric n x n covariance in the upper-triangle symbols ``P_entries``.
    P_entries : tuple of Symbol
        ``p00, p01, ..., p{n-1}{n-1}`` (row-major upper triangle, as
        :func:`derive.estimation.rls_update`).
    trace : Expr
        ``tr P``.
    trace_max, trace_min, p_reset : Symbol
        Bounds and the reset level.
    chi : Symbol
        Indicator (1: the guard acts).
    P_bounded : sympy.Matrix
        ``P`` when ``chi = 0``, ``P trace_max / tr P`` when ``chi = 1`` (``chi = [tr P >
        trace_max]``).
    P_reset : sympy.Matrix
        ``P`` when ``chi = 0``, ``p_reset I`` when ``chi = 1`` (``chi = [tr P < trace_min]``).
    """

    P: sp.Matrix
    P_entries: tuple
    trace: sp.Expr
    trace_max: sp.Symbol
    trace_min: sp.Symbol
    p_reset: sp.Symbol
    chi: sp.Symbol
    P_bounded: sp.Matrix
    P_reset: sp.Matrix


def rls_guards(*, n=4) -> RLSGuards:
    """Trace bound and covariance resetting for an ``n``-parameter RLS (Eq. 62).

    The trace bound scales ``P`` (a positive multiple keeps it symmetric positive definite and
    its eigenvectors) so that ``tr P_bounded = trace_max`` whenever the guard acts; resetting
    replaces it by ``p_reset I``.

    Returns
    -------
    RLSGuards
    """
    from derive.estimation import rls_update

    rls = rls_update(n=n)
    P = rls.P
    tr = P.trace()
    trace_max = sp.Symbol("trace_max", positive=True)
    trace_min = sp.Symbol("trace_min", positive=True)
    p_reset = sp.Symbol("p_reset", positive=True)
    chi = sp.Symbol("chi", nonnegative=True)
    bounded = P * (1 - chi + chi * trace_max / tr)
    reset = P * (1 - chi) + chi * p_reset * sp.eye(P.rows)
    return RLSGuards(P=P, P_entries=rls.P_entries, trace=tr, trace_max=trace_max,
                     trace_min=trace_min, p_reset=p_reset, chi=chi, P_bounded=bounded,
                     P_reset=reset)
