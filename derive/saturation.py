"""Saturation-aware adaptive laws: laws that know what the actuator applied.

The paper's laws (Eq. 24-29 and 60-62 for the STR, Eq. 33-43 for the full-state MRAC, Eq. 53-57
for the output-feedback MRAC, Eq. 58-59 for the disturbance estimate) assume that the plant
receives the commanded torque ``u``.  On the rig it receives ``u_a = u + Delta``: the command
allocated to four motors, clipped to the amplifier's range and delayed.  An estimator or an
adaptation law that sees ``u`` where the plant saw ``u_a`` attributes the deficit ``Delta`` to the
parameters and winds up.  This module derives the standard protections, each from the law it
protects (every result carries its residuals, so a test checks them):

Pseudo-control hedging of the reference model (Johnson & Calise 2003; Lavretsky & Wise,
*Robust and Adaptive Control*, 2013, Sec. 12: the reference-model modification for input
saturation) for the full-state MRAC (Eq. 31-43)::

    plant      x'  = A x + B (u + Delta),        Delta = u_applied - u  (the deficit)
    hedged     xm' = Am xm + Bm u_c + B_hat Delta,   B_hat = [0, 1 / I_hat]
    error      e'  = Am e + Psi theta~ + (B - B_hat) Delta                      (Eq. 38 + ...)
    Lyapunov   V'  = -1/2 e^T Q e + e^T P (B - B_hat) Delta                     (Eq. 42 + ...)

With the adaptation law of Eq. 43 unchanged: away from saturation (``Delta = 0``) the hedged
model *is* Eq. 32 and ``V' = -1/2 e^T Q e <= 0`` (Eq. 42); in saturation the hedge takes the
deficit out of the error the law sees (exactly when ``I_hat = I``), so the parameters stop
integrating what the motors could not do.  :func:`hedged_mrac` derives it;
:func:`hedged_mrac` with ``I_hat = I`` checks ``V' = -1/2 e^T Q e`` even at saturation.

Parameter projection onto physical bounds (the inertia estimate in ``[I_min, I_max]``, a
disturbance estimate within the torque authority) is the box projection of
:mod:`derive.robust_adaptation`; :func:`projection_in_bounds` checks that the discrete
projection's result lies in the box for every active set.

RLS with the applied input (Goodwin & Sin 1984, Sec. 3.3; Astrom & Wittenmark, *Adaptive
Control*, 1995, Sec. 11.3 on estimation under saturation): the regressor of Eq. 61 built
from the applied inputs ``[-y1, -y2, ua1, ua2]`` makes the true parameters a fixed point of
Eq. 62 (zero prediction error), the commanded inputs do not (a bias ``b0 (ua1 - u1) + b1 (ua2 -
u2)``); forgetting stops when the data carry no information (the information increment
``phi^T P phi`` below a threshold, so ``P`` cannot grow without data: the trace does not
increase), :func:`applied_rls`.

Anti-windup of the RST law (Astrom & Wittenmark Sec. 9.4, the observer form): ``A_aw u = T
u_c - S y + (A_aw - R) v`` with ``v`` the applied input and ``A_aw = q^deg R``; for ``R = q +
r1`` it is ``u(k) = t0 u_c(k) + t1 u_c(k-1) - s0 y(k) - s1 y(k-1) - r1 v(k-1)``: equal to Eq. 24
when ``v = u``, and the controller's own state is what the motors did, never a command they
could not follow, :func:`rst_anti_windup`.

The output-feedback MRAC needs no separate hedge: with the applied input in its filter ``1/P``
the augmented error's plant identity ``e = b0 [ (1/P) s u_a + theta*^T phi_a ]`` holds whatever
``u_a`` is, :func:`output_feedback_applied_identity` checks it from the Diophantine solution of
Eq. 49-50.

Sign conventions: ``e = x - xm`` (plant minus model), ``Delta = u_applied - u_cmd`` (negative
when the motors give less than asked), ``theta~ = theta - theta*``.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import sympy as sp

from derive.mrac import MRACFullState, mrac_full_state

__all__ = [
    "HedgedMRAC",
    "hedged_mrac",
    "projection_in_bounds",
    "AppliedRLS",
    "applied_rls",
    "RSTAntiWindup",
    "rst_anti_windup",
    "output_feedback_applied_identity",
]


def _expand(m):
    return m.applyfunc(lambda v: sp.cancel(sp.expand(v)))


# ----------------------------------------------------------------------------- MRAC hedge
@dataclass(frozen=True)
class HedgedMRAC:
    """Full-state MRAC (Eq. 31-43) with a hedged reference model.

    Attributes
    ----------
    base : MRACFullState
        The paper's law (:func:`derive.mrac.mrac_full_state`).
    delta : Symbol
        Deficit ``Delta = u_applied - u`` (N m).
    u_applied, u_cmd : Symbol
        What the actuator reports it applied and the command (N m).
    deficit : Expr
        ``u_applied - u_cmd`` (the value ``delta`` stands for).
    inertia_hat : Symbol
        Inertia estimate ``I_hat`` of the hedge gain ``B_hat = [0, 1 / I_hat]``.
    B_hat : sympy.Matrix
        ``[0, 1 / I_hat]``.
    model_rhs : sympy.Matrix
        Hedged reference model ``Am xm + Bm u_c + B_hat Delta``.
    plant_rhs : sympy.Matrix
        Plant driven by the applied input: ``A x + B (u + Delta)``, ``u`` of Eq. 33.
    error_rhs : sympy.Matrix
        ``plant_rhs - model_rhs``.
    """

    base: MRACFullState
    delta: sp.Symbol
    u_applied: sp.Symbol
    u_cmd: sp.Symbol
    deficit: sp.Expr
    inertia_hat: sp.Symbol
    B_hat: sp.Matrix
    model_rhs: sp.Matrix
    plant_rhs: sp.Matrix
    error_rhs: sp.Matrix

    @cached_property
    def error_equation_residual(self) -> sp.Matrix:
        """``error_rhs - (Am e + Psi theta~ + (B - B_hat) Delta)``: zeros."""
        b = self.base
        tt = b.theta - b.theta_ideal
        want = b.Am * b.e + b.Psi * tt + (b.B - self.B_hat) * self.delta
        return _expand(self.error_rhs - want)

    @cached_property
    def plain_model_residual(self) -> sp.Matrix:
        """Hedged model at ``Delta = 0`` minus Eq. 32: zeros (the plain law off saturation)."""
        b = self.base
        return _expand(self.model_rhs.xreplace({self.delta: 0}) - (b.Am * b.xm + b.Bm * b.uc))

    @cached_property
    def Vdot(self) -> sp.Expr:
        """``dV/dt`` of Eq. 40 along the hedged error equation with the law of Eq. 43."""
        b = self.base
        e, tt = b.e_sym, b.theta_tilde
        e_dot = b.Am * e + b.Psi * tt + (b.B - self.B_hat) * self.delta
        law = -b.Gamma * b.Psi.T * b.P * e           # Eq. 43 (theta* constant)
        vdot = sum(sp.diff(b.V, e[i]) * e_dot[i] for i in range(2)) + sum(
            sp.diff(b.V, tt[k]) * law[k] for k in range(3))
        return sp.cancel(sp.expand(vdot))

    @cached_property
    def Vdot_residual(self) -> sp.Expr:
        """``Vdot - (-1/2 e^T Q e + e^T P (B - B_hat) Delta)``: 0 when ``P`` solves Eq. 41."""
        b = self.base
        e = b.e_sym
        want = (-sp.Rational(1, 2) * (e.T * b.Q * e)[0, 0]
                + (e.T * b.P * (b.B - self.B_hat))[0, 0] * self.delta)
        return sp.cancel(sp.expand(self.Vdot - want))

    @cached_property
    def Vdot_off_saturation(self) -> sp.Expr:
        """``Vdot`` at ``Delta = 0`` plus ``1/2 e^T Q e``: 0, i.e. ``V' = -1/2 e^T Q e <= 0``."""
        e = self.base.e_sym
        return sp.cancel(sp.expand(self.Vdot.xreplace({self.delta: 0})
                                   + sp.Rational(1, 2) * (e.T * self.base.Q * e)[0, 0]))

    @cached_property
    def Vdot_exact_hedge(self) -> sp.Expr:
        """``Vdot`` at ``I_hat = I`` plus ``1/2 e^T Q e``: 0 for every deficit ``Delta``."""
        e = self.base.e_sym
        return sp.cancel(sp.expand(self.Vdot.xreplace({self.inertia_hat: self.base.inertia})
                                   + sp.Rational(1, 2) * (e.T * self.base.Q * e)[0, 0]))


def hedged_mrac(*, inertia=None, Q=None, P=None) -> HedgedMRAC:
    """Pseudo-control hedging of the full-state MRAC's reference model (see the module doc).

    Parameters
    ----------
    inertia : Expr, optional
        Axis inertia (default ``I_x`` of :func:`derive.mrac.mrac_full_state`).
    Q, P : optional
        As :func:`derive.mrac.mrac_full_state` (default the closed-form ``P`` of Eq. 41).

    Returns
    -------
    HedgedMRAC
    """
    kw = {} if inertia is None else {"inertia": inertia}
    b = mrac_full_state(Q=Q, P=P, **kw)
    delta = sp.Symbol("Delta", real=True)
    u_applied, u_cmd = sp.symbols("u_applied u_cmd", real=True)
    i_hat = sp.Symbol("I_hat", positive=True)
    B_hat = sp.Matrix([0, 1 / i_hat])
    model = b.Am * b.xm + b.Bm * b.uc + B_hat * delta
    plant = (b.A * b.x + b.B * (b.u + delta)).applyfunc(sp.expand)
    return HedgedMRAC(base=b, delta=delta, u_applied=u_applied, u_cmd=u_cmd,
                      deficit=u_applied - u_cmd, inertia_hat=i_hat, B_hat=B_hat, model_rhs=model,
                      plant_rhs=plant, error_rhs=(plant - model).applyfunc(sp.expand))


def projection_in_bounds() -> dict:
    """The discrete box projection of :mod:`derive.robust_adaptation` per active set.

    Returns
    -------
    dict
        ``{'inside': ..., 'below': ..., 'above': ...}``: the projected value ``v (1 - below -
        above) + below lo + above hi`` for the indicators of ``v`` in ``[lo, hi]``, ``v < lo``
        and ``v > hi``: ``v``, ``lo`` and ``hi``, so the estimate (the inertia ``I_hat`` or a
        disturbance ``d_hat``) never leaves its physical bounds.
    """
    from derive.robust_adaptation import discrete_box_projection

    v, lo, hi = sp.symbols("v lo hi", real=True)
    below, above = sp.symbols("below above", nonnegative=True)
    clamp = discrete_box_projection(v, lo, hi, below, above)
    return {"inside": sp.expand(clamp.xreplace({below: 0, above: 0})),
            "below": sp.expand(clamp.xreplace({below: 1, above: 0})),
            "above": sp.expand(clamp.xreplace({below: 0, above: 1})),
            "symbols": (v, lo, hi, below, above), "clamp": clamp}


# ----------------------------------------------------------------------------- RLS
@dataclass(frozen=True)
class AppliedRLS:
    """The STR's RLS (Eq. 60-62) with the applied input and information-gated forgetting.

    Attributes
    ----------
    theta_true : sympy.Matrix
        ``[a1, a2, b0, b1]`` of the ARX model ``y = -a1 y1 - a2 y2 + b0 ua1 + b1 ua2``.
    y1, y2, ua1, ua2, u1, u2 : Symbol
        Past outputs, applied and commanded inputs.
    y : Expr
        The output the plant gives (driven by the applied inputs).
    phi_applied, phi_commanded : sympy.Matrix
        Regressors of Eq. 61 with the applied and with the commanded inputs.
    eps_applied, eps_commanded : Expr
        Prediction errors of Eq. 62 at ``theta = theta_true``: 0 and the bias ``b0 (ua1 - u1) +
        b1 (ua2 - u2)``.
    information : Expr
        ``phi^T P phi`` (the data's information increment, in the RLS's own covariance).
    kappa, chi : Symbol
        Information threshold and indicator ``chi = [phi^T P phi >= kappa]``.
    lam, lam_gated : Expr
        Forgetting factor and ``chi lam + (1 - chi)``: no forgetting without information.
    P, P_next_gated : sympy.Matrix
        Covariance and its update with ``lam_gated`` (``n = 2``, enough for the argument).
    trace_decrease_no_info : Expr
        ``tr P - tr P_next`` at ``chi = 0``, which equals ``|P phi|^2 / (1 + phi^T P phi) >= 0``
        (checked by :attr:`trace_decrease_residual`).
    """

    theta_true: sp.Matrix
    y1: sp.Symbol
    y2: sp.Symbol
    ua1: sp.Symbol
    ua2: sp.Symbol
    u1: sp.Symbol
    u2: sp.Symbol
    y: sp.Expr
    phi_applied: sp.Matrix
    phi_commanded: sp.Matrix
    eps_applied: sp.Expr
    eps_commanded: sp.Expr
    information: sp.Expr
    kappa: sp.Symbol
    chi: sp.Symbol
    lam: sp.Symbol
    lam_gated: sp.Expr
    P: sp.Matrix
    phi2: sp.Matrix
    P_next_gated: sp.Matrix
    trace_decrease_no_info: sp.Expr

    @cached_property
    def bias_residual(self) -> sp.Expr:
        """``eps_commanded - (b0 (ua1 - u1) + b1 (ua2 - u2))``: 0."""
        b0, b1 = self.theta_true[2], self.theta_true[3]
        return sp.expand(self.eps_commanded - (b0 * (self.ua1 - self.u1)
                                               + b1 * (self.ua2 - self.u2)))

    @cached_property
    def trace_decrease_residual(self) -> sp.Expr:
        """``trace_decrease_no_info - |P phi|^2 / (1 + phi^T P phi)``: 0."""
        Pphi = self.P * self.phi2
        want = (Pphi.T * Pphi)[0, 0] / (1 + (self.phi2.T * Pphi)[0, 0])
        return sp.cancel(self.trace_decrease_no_info - want)


def applied_rls() -> AppliedRLS:
    """RLS with the applied input and forgetting gated by the information (module doc)."""
    from derive.estimation import regressor, rls_update

    a1, a2, b0, b1 = sp.symbols("a_1 a_2 b_0 b_1", real=True)
    y1, y2, ua1, ua2, u1, u2 = sp.symbols("y_1 y_2 u_a1 u_a2 u_1 u_2", real=True)
    theta = sp.Matrix([a1, a2, b0, b1])
    y = -a1 * y1 - a2 * y2 + b0 * ua1 + b1 * ua2          # the plant's ARX output
    phi_a = regressor(y1, y2, ua1, ua2)
    phi_c = regressor(y1, y2, u1, u2)
    eps_a = sp.expand(y - (phi_a.T * theta)[0, 0])
    eps_c = sp.expand(y - (phi_c.T * theta)[0, 0])
    kappa = sp.Symbol("kappa", positive=True)
    chi = sp.Symbol("chi", nonnegative=True)
    rls = rls_update(n=2)
    lam = rls.lam
    lam_gated = chi * lam + (1 - chi)
    P_next = rls.P_next.xreplace({lam: lam_gated})
    info = (rls.phi.T * rls.P * rls.phi)[0, 0]
    decrease = sp.cancel(rls.P.trace() - P_next.xreplace({chi: 0}).trace())
    return AppliedRLS(theta_true=theta, y1=y1, y2=y2, ua1=ua1, ua2=ua2, u1=u1, u2=u2, y=y,
                      phi_applied=phi_a, phi_commanded=phi_c, eps_applied=eps_a,
                      eps_commanded=eps_c, information=info, kappa=kappa, chi=chi, lam=lam,
                      lam_gated=lam_gated, P=rls.P, phi2=rls.phi, P_next_gated=P_next,
                      trace_decrease_no_info=decrease)


# ----------------------------------------------------------------------------- RST
@dataclass(frozen=True)
class RSTAntiWindup:
    """The first-order RST law (Eq. 24, ``R = q + r1``) in the observer anti-windup form.

    Attributes
    ----------
    u : Expr
        ``u(k) = t0 uc(k) + t1 uc(k-1) - s0 y(k) - s1 y(k-1) - r1 v(k-1)`` from ``A_aw u = T uc -
        S y + (A_aw - R) v`` with ``A_aw = q`` (shifted back one sample).
    u_plain : Expr
        Eq. 24 solved for ``u(k)``: the same with ``u(k-1)`` in place of ``v(k-1)``.
    symbols : dict
        Name -> Symbol of ``r1 s0 s1 t0 t1 y y1 uc uc1 u1 v1``.
    """

    u: sp.Expr
    u_plain: sp.Expr
    symbols: dict

    @cached_property
    def plain_residual(self) -> sp.Expr:
        """``u - u_plain`` at ``v(k-1) = u(k-1)`` (no saturation): 0."""
        s = self.symbols
        return sp.expand(self.u.xreplace({s["v1"]: s["u1"]}) - self.u_plain)


def rst_anti_windup() -> RSTAntiWindup:
    """Anti-windup of the STR's first-order RST law (Astrom & Wittenmark Sec. 9.4)."""
    names = "r1 s0 s1 t0 t1 y y1 uc uc1 u1 v1"
    syms = dict(zip(names.split(), sp.symbols(names, real=True)))
    q = sp.Symbol("q")
    r1, s0, s1, t0, t1 = (syms[k] for k in ("r1", "s0", "s1", "t0", "t1"))
    R, S, T = q + r1, s0 * q + s1, t0 * q + t1
    A_aw = q                                            # observer polynomial, deg R
    # Operator identity A_aw u = T uc - S y + (A_aw - R) v, divided by q: coefficient of q^0
    # acts on the current sample, q^-1 on the previous one.
    seq = {"uc": (syms["uc"], syms["uc1"]), "y": (syms["y"], syms["y1"]),
           "v": (sp.Symbol("v0"), syms["v1"])}

    def apply(poly, pair):
        c = sp.Poly(poly, q).all_coeffs()
        c = [0] * (2 - len(c)) + c
        return c[0] * pair[0] + c[1] * pair[1]

    u = sp.expand(apply(T, seq["uc"]) - apply(S, seq["y"]) + apply(sp.expand(A_aw - R), seq["v"]))
    u_plain = sp.expand(t0 * syms["uc"] + t1 * syms["uc1"] - s0 * syms["y"] - s1 * syms["y1"]
                        - r1 * syms["u1"])
    return RSTAntiWindup(u=u, u_plain=u_plain, symbols=syms)


# ----------------------------------------------------------------------------- MRAC-OF
def output_feedback_applied_identity() -> sp.Expr:
    """Residual of ``e = b0 [(1/P) s u_a + theta*^T phi_a]`` for a plant driven by ``u_a``.

    Laplace domain, the double integrator ``y = b0 u_a / s^2`` (Eq. 44-45), ``P = A0 Am``
    (Eq. 51), ``theta* = [r1, s0, s1, t0, t1]`` of Eq. 50, ``phi_a = (1/P) [u_a, s y, y, -s uc,
    -uc]`` (Eq. 54 with the applied input), ``ym = Gm uc`` (Eq. 46).  Returns the residual
    (0): the augmented error's plant identity does not assume ``u_a`` equals the control law.
    """
    s = sp.Symbol("s")
    a0, zeta, wn, b0 = sp.symbols("a_0 zeta omega_n b_0", positive=True)
    ua, uc = sp.symbols("U_a U_c")
    Am = s**2 + 2 * zeta * wn * s + wn**2
    P = (s + a0) * Am
    r1 = 2 * zeta * wn + a0                               # Eq. 50
    s0 = (2 * zeta * wn * a0 + wn**2) / b0
    s1 = a0 * wn**2 / b0
    t0 = wn**2 / b0
    t1 = a0 * wn**2 / b0
    y = b0 * ua / s**2
    ym = wn**2 / Am * uc
    phi = sp.Matrix([ua, s * y, y, -s * uc, -uc]) / P
    theta = sp.Matrix([r1, s0, s1, t0, t1])
    ident = b0 * (s * ua / P + (theta.T * phi)[0, 0])
    return sp.cancel(sp.together((y - ym) - ident))
