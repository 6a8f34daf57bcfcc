"""Output-feedback MRAC with an augmented error (paper Eq. 44-57).

Plant of one axis (Eq. 44-45): ``G(s) = b0 / s^2`` with ``b0 = 1/I`` (``A = s^2``, ``B = 1``).
Reference model (Eq. 46): ``Gm = wn^2 / Am``, ``Am = s^2 + 2 zeta wn s + wn^2``.  The ideal
controller ``R u = T uc - S y`` (Eq. 47-50) comes from
:func:`derive.diophantine.continuous_output_feedback_design` (``A R1 + b0 S = A0 Am``,
``A0 = s + a0``, ``T = t0 A0``).

Error parametrization
---------------------
With ``P = A0 Am`` (Eq. 51: ``Q = P``, ``P1 = Am``, ``P2 = A0``, so ``e_f = e``, Eq. 52) and
``R = s + r1 = A0 + r1'`` (``r1' = r1 - a0``), the plant and the Diophantine equation give,
for any input ``u`` (zero initial conditions)::

    e = y - ym = b0 [ (1/P1) u + theta0^T phi ],   phi = (1/P) [u, s y, y, -s uc, -uc]^T,
    theta0 = [r1', s0, s1, t0, t1]^T,               (1/P1) u = A0 (1/P) u.

The control law ``u = -theta^T (P1 phi)`` (Eq. 54) is ``A0 u = T uc - S y - r1' u`` i.e.
``R u = T uc - S y`` at ``theta = theta0``.  ``P1 phi = (1/A0)[u, s y, y, -s uc, -uc]`` is
computed from the filter states and the *current* ``y`` and ``uc`` (through the highest
filter derivative ``w''' = v - p2 w'' - p1 w' - p0 w``); its ``u`` entry is ``Am w_u``, which
does not contain the current ``u``, so Eq. 54 is explicit (no algebraic loop).

Augmented error (Eq. 53, 55)::

    eta = -((1/P1) u + phi^T theta),    eps = e_f + b0_hat eta
        = -b0 theta~^T phi + (b0_hat - b0) eta       (theta~ = theta - theta0)

and the gradient laws ``b0_hat' = -gamma1 eta eps`` (Eq. 56) and ``theta' = +gamma2 phi eps``
(Eq. 57) are the steepest descent of ``eps^2 / 2`` (the ``b0 > 0`` factor absorbed into
``gamma2``), so their signs are right.

``wiring="authors"`` (erratum E9) multiplies ``phi`` and ``(1/P1) u`` in ``eta`` by
``regressor_gain = wn^2`` (any other gain, e.g. a symbol, can be passed as ``regressor_gain``).
The control law still uses the unscaled ``P1 phi`` (so ``theta -> theta0`` realizes
``R, S, T``), and the error identity becomes
``eps = -(b0/g) theta~^T phi + (b0_hat - b0/g) eta``: ``b0_hat`` then estimates ``b0 / wn^2``,
so ``1 / b0_hat`` tends to ``wn^2 I``, not ``I``.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import sympy as sp

from derive._checks import (
    DeriveError,
    check_open_interval,
    check_positive,
)
from derive.diophantine import continuous_output_feedback_design
from derive.symbols import s

__all__ = ["MRACOutputFeedback", "mrac_output_feedback"]

_WIRINGS = ("paper", "authors")


@dataclass(frozen=True)
class MRACOutputFeedback:
    """Output-feedback MRAC of one axis (paper Eq. 44-57).  Fields are a contract (SPEC).

    The design results are dataclass fields.  The Laplace-domain verifications
    (``error_identity_residual``, ``closed_loop``, ``model_matching_residual``,
    ``e_identity_residual``, ``epsilon_identity_residual``) are read-only attributes computed
    on first access and cached on the instance (:func:`functools.cached_property`); they are
    not dataclass fields (not in ``dataclasses.fields``, ``repr`` or ``==``).

    Attributes
    ----------
    a0, zeta, wn, b0 : Expr
        Observer pole, reference damping and natural frequency, plant gain ``1/I``.
    P_poly, P1, P2 : Expr
        ``P = A0 Am``, ``P1 = Am``, ``P2 = A0`` (Eq. 51), in ``s``.
    filter_A, filter_B : sympy.Matrix
        Controllable canonical realization of ``1/P`` (3x3 companion, 3x1 ``[0, 0, 1]``):
        state ``[w, w', w'']``, ``w''' = v - p2 w'' - p1 w' - p0 w`` with
        ``P = s^3 + p2 s^2 + p1 s + p0``.
    w_u, w_y, w_uc : sympy.Matrix
        3x1 filter-state symbols driven by ``u``, ``y`` and ``u_c``.
    u_sym, y_sym, uc_sym, ym_sym : Symbol
        Current input, output, command and reference-model output.
    theta : sympy.Matrix
        5x1 estimates ``[r1p_hat, s0_hat, s1_hat, t0_hat, t1_hat]`` (Eq. 54).
    b0_hat : Symbol
        Estimate of the plant gain (estimates ``b0 / regressor_gain``).
    theta_ideal : sympy.Matrix
        ``[r1 - a0, s0, s1, t0, t1]`` from the Diophantine design (Eq. 50).
    phi : sympy.Matrix
        5x1 regressor in filter states, ``regressor_gain * [w_u, w_y', w_y, -w_uc', -w_uc]``
        (Eq. 54 with ``1/P``).
    P1_phi : sympy.Matrix
        5x1 ``Am (1/P) [u, s y, y, -s uc, -uc]`` from filter states and current ``y``, ``uc``
        (always unscaled: it drives the control law).
    u : Expr
        Control law (Eq. 54): ``-theta^T P1_phi`` (explicit: no ``u_sym`` in it).
    eta : Expr
        Eq. 53: ``-(g (1/P1) u + phi^T theta)`` with ``(1/P1) u = A0 w_u = w_u' + a0 w_u``.
    e_f : Expr
        Eq. 52: ``y - ym``.
    epsilon : Expr
        Eq. 55: ``e_f + b0_hat eta``.
    b0_hat_dot : Expr
        Eq. 56: ``-gamma1 eta eps`` in the filter states (``b0_hat_dot_law`` with ``eta`` and
        ``epsilon`` substituted).
    theta_dot : sympy.Matrix
        Eq. 57: ``gamma2 phi eps`` in the filter states (``theta_dot_law`` substituted).
    gamma1, gamma2 : Symbol
        Adaptation gains.
    regressor_gain : Expr
        ``g = 1`` (``wiring="paper"``, Eq. 53), ``wn^2`` (``"authors"``, erratum E9) or
        the ``regressor_gain`` argument.
    error_identity_residual : Expr (lazy)
        Model matching with constant ``theta = theta_ideal``: the transfer function from
        ``u_c`` to ``y`` of plant + Eq. 54 (filters in the Laplace domain) minus
        ``wn^2 / Am``, cancelled: 0.

    Added fields (beyond the SPEC)
    ------------------------------
    wiring : str
        ``"paper"``, ``"authors"`` or ``"custom"`` (``regressor_gain`` given).
    design : OutputFeedbackDesign
        The Diophantine design used for ``theta_ideal``.
    filter_rhs : sympy.Matrix
        9x1 time derivatives of ``[w_u; w_y; w_uc]`` (``filter_A w + filter_B v``).
    inverse_P1_u : Expr
        ``g (1/P1) u = g (w_u' + a0 w_u)``, the signal used in ``eta``.
    b0_hat_ideal : Expr
        Value of ``b0_hat`` for which ``eps`` vanishes at ``theta = theta0``: ``b0 / g``.
    eta_sym, eps_sym : Symbol
        The signals ``eta`` (Eq. 53) and ``eps`` (Eq. 55) as symbols (``eta``, ``epsilon``).
    phi_sym : sympy.Matrix
        5x1 symbols ``phi_0 .. phi_4`` for the regressor signal ``phi``.
    b0_hat_dot_law : Expr
        Eq. 56 written in the signals: ``-gamma1 eta_sym eps_sym``.
    theta_dot_law : sympy.Matrix
        Eq. 57 written in the signals: ``gamma2 phi_sym eps_sym``.
    closed_loop : Expr (lazy)
        Transfer function ``u_c -> y`` at ``theta = theta_ideal`` (equals ``wn^2 / Am``).
    model_matching_residual : Expr (lazy)
        Same as ``error_identity_residual``.
    e_identity_residual : Expr (lazy)
        ``(Y - Ym) - (b0/g) (g (1/P1) U + theta0^T Phi)`` in the Laplace domain for an
        arbitrary open-loop input ``U`` and command ``Uc``, cancelled: 0.
    epsilon_identity_residual : Expr (lazy)
        ``eps - (-(b0/g) theta~^T phi + (b0_hat - b0/g) eta)`` with ``e_f`` replaced by the
        error identity, expanded: 0.
    """

    a0: sp.Expr
    zeta: sp.Expr
    wn: sp.Expr
    b0: sp.Expr
    P_poly: sp.Expr
    P1: sp.Expr
    P2: sp.Expr
    filter_A: sp.Matrix
    filter_B: sp.Matrix
    w_u: sp.Matrix
    w_y: sp.Matrix
    w_uc: sp.Matrix
    u_sym: sp.Symbol
    y_sym: sp.Symbol
    uc_sym: sp.Symbol
    ym_sym: sp.Symbol
    theta: sp.Matrix
    b0_hat: sp.Symbol
    theta_ideal: sp.Matrix
    phi: sp.Matrix
    P1_phi: sp.Matrix
    u: sp.Expr
    eta: sp.Expr
    e_f: sp.Expr
    epsilon: sp.Expr
    b0_hat_dot: sp.Expr
    theta_dot: sp.Matrix
    gamma1: sp.Symbol
    gamma2: sp.Symbol
    regressor_gain: sp.Expr
    # --- added (not in SPEC) ---
    wiring: str
    design: object
    filter_rhs: sp.Matrix
    inverse_P1_u: sp.Expr
    b0_hat_ideal: sp.Expr
    eta_sym: sp.Symbol
    eps_sym: sp.Symbol
    phi_sym: sp.Matrix
    b0_hat_dot_law: sp.Expr
    theta_dot_law: sp.Matrix

    # ------------------------------------------ verification in the Laplace domain (lazy)
    @cached_property
    def _laplace(self):
        """``(U, Y, Uc)``, the signal map (zero initial conditions), the plant ``Y = b0 U/s^2``."""
        U, Y, Uc = sp.symbols("U Y U_c")
        lap = {}
        for w, V in ((self.w_u, U), (self.w_y, Y), (self.w_uc, Uc)):
            for k in range(3):
                lap[w[k]] = s**k * V / self.P_poly
        lap.update({self.u_sym: U, self.y_sym: Y, self.uc_sym: Uc})
        return (U, Y, Uc), lap, {Y: self.b0 * U / s**2}

    @cached_property
    def closed_loop(self) -> sp.Expr:
        """Transfer function ``u_c -> y`` of plant + Eq. 54 at ``theta = theta_ideal``."""
        (U, _, Uc), lap, plant = self._laplace
        u_ideal = self.u.xreplace(dict(zip(self.theta, self.theta_ideal))).xreplace(
            lap).xreplace(plant)
        num = sp.expand(sp.numer(sp.together(U - u_ideal)))
        cU, cUc = num.coeff(U), num.coeff(Uc)
        return sp.factor(sp.cancel(self.b0 / s**2 * (-cUc / cU)))

    @cached_property
    def error_identity_residual(self) -> sp.Expr:
        """``closed_loop - wn^2 / Am``, cancelled: 0 (Eq. 47-50 realized by Eq. 54)."""
        return sp.cancel(self.closed_loop - self.wn**2 / self.P1)

    @property
    def model_matching_residual(self) -> sp.Expr:
        """Same as ``error_identity_residual``."""
        return self.error_identity_residual

    @cached_property
    def _e_model(self) -> sp.Expr:
        """``(b0/g) (g (1/P1) u + theta0^T phi)``: the tracking error by the error identity."""
        return self.b0_hat_ideal * (self.inverse_P1_u + (self.phi.T * self.theta_ideal)[0, 0])

    @cached_property
    def e_identity_residual(self) -> sp.Expr:
        """Error identity for an arbitrary open-loop input, Laplace domain: residual 0."""
        (U, Y, Uc), lap, plant = self._laplace
        e_lap = (Y - self.wn**2 / self.P1 * Uc).xreplace(plant)
        return sp.cancel(e_lap - self._e_model.xreplace(lap).xreplace(plant))

    @cached_property
    def epsilon_identity_residual(self) -> sp.Expr:
        """``eps + (b0/g) theta~^T phi - (b0_hat - b0/g) eta`` given the error identity: 0."""
        eps_sub = self._e_model + self.b0_hat * self.eta
        eps_claim = (-self.b0_hat_ideal * ((self.theta - self.theta_ideal).T * self.phi)[0, 0]
                     + (self.b0_hat - self.b0_hat_ideal) * self.eta)
        return sp.expand(eps_sub - eps_claim)


def _derivative(w: sp.Matrix, v, coeffs, k: int) -> sp.Expr:
    """k-th time derivative (k <= 3) of the first state of the ``1/P`` filter driven by ``v``."""
    if k < 3:
        return w[k]
    p2, p1, p0 = coeffs
    return v - p2 * w[2] - p1 * w[1] - p0 * w[0]


def _apply(poly_coeffs, w: sp.Matrix, v, filter_coeffs, j: int) -> sp.Expr:
    """``M(s) (s^j / P) v`` from filter states; ``poly_coeffs`` descending, deg M + j <= 3."""
    m = len(poly_coeffs) - 1
    return sp.expand(sum(c * _derivative(w, v, filter_coeffs, j + m - i)
                         for i, c in enumerate(poly_coeffs)))


def mrac_output_feedback(*, a0=None, zeta=None, wn=None, b0=None, wiring="paper",
                         regressor_gain=None) -> MRACOutputFeedback:
    """Derive the output-feedback MRAC with augmented error of one axis (Eq. 44-57).

    Parameters
    ----------
    a0 : Expr or number, optional
        Observer polynomial root, ``A0 = s + a0`` (> 0 when numeric; Table III: 4 pitch/roll,
        1 yaw).  Default symbol ``a_0``.
    zeta : Expr or number, optional
        Reference damping, in (0, 1) when numeric.  Default symbol ``zeta``.
    wn : Expr or number, optional
        Reference natural frequency (> 0).  Default symbol ``omega_n``.
    b0 : Expr or number, optional
        Plant gain ``1/I`` (> 0).  Default symbol ``b_0``.
    wiring : {"paper", "authors"}
        ``"paper"``: Eq. 53 as printed (``phi`` with ``1/P``, ``regressor_gain = 1``).
        ``"authors"``: ``phi`` and ``(1/P1) u`` multiplied by ``regressor_gain = wn^2``
        (erratum E9); then ``b0_hat -> b0 / wn^2``.
    regressor_gain : Expr or number, optional
        Any other gain ``g`` on ``phi`` and ``(1/P1) u`` (> 0 when numeric), e.g. a symbol so
        that one derivation covers both wirings (``g = 1`` is the paper's, ``g = wn^2`` the
        authors').  Only with the default ``wiring``; the result's ``wiring`` is then
        ``"custom"``.

    Returns
    -------
    MRACOutputFeedback

    Raises
    ------
    DeriveError
        ``wiring`` unknown, ``regressor_gain`` combined with ``wiring="authors"``, or a numeric
        ``regressor_gain`` not > 0.
    SpecificationError
        A numeric ``a0``, ``zeta``, ``wn`` or ``b0`` outside its domain.
    """
    if not isinstance(wiring, str) or wiring not in _WIRINGS:
        raise DeriveError(f"wiring: must be one of {_WIRINGS}, got {wiring!r}")
    if regressor_gain is not None and wiring != "paper":
        raise DeriveError(
            f"regressor_gain: give either wiring={wiring!r} or a regressor_gain, not both"
        )
    a0 = sp.Symbol("a_0", positive=True) if a0 is None else check_positive("a0", a0)
    zeta = (sp.Symbol("zeta", positive=True) if zeta is None
            else check_open_interval("zeta", zeta, 0, 1))
    wn = sp.Symbol("omega_n", positive=True) if wn is None else check_positive("wn", wn)
    b0 = sp.Symbol("b_0", positive=True) if b0 is None else check_positive("b0", b0)
    if regressor_gain is None:
        g = sp.S.One if wiring == "paper" else wn**2
    else:
        g = check_positive("regressor_gain", regressor_gain, error=DeriveError)
        wiring = "custom"

    design = continuous_output_feedback_design(b0=b0, zeta=zeta, wn=wn, a0=a0)
    theta_ideal = sp.Matrix([design.r1_prime, design.s0, design.s1, design.t0, design.t1])

    # Filters (Eq. 51): P = A0 Am, realized in controllable canonical form.
    P1 = s**2 + 2 * zeta * wn * s + wn**2
    P2 = s + a0
    P_poly = sp.expand(P2 * P1)
    _, p2, p1, p0 = sp.Poly(P_poly, s).all_coeffs()
    fc = (p2, p1, p0)
    filter_A = sp.Matrix([[0, 1, 0], [0, 0, 1], [-p0, -p1, -p2]])
    filter_B = sp.Matrix([0, 0, 1])

    w_u = sp.Matrix(sp.symbols("w_u0:3", real=True))
    w_y = sp.Matrix(sp.symbols("w_y0:3", real=True))
    w_uc = sp.Matrix(sp.symbols("w_uc0:3", real=True))
    u_sym, y_sym, uc_sym, ym_sym = sp.symbols("u y u_c y_m", real=True)
    theta = sp.Matrix(sp.symbols("r1p_hat s0_hat s1_hat t0_hat t1_hat", real=True))
    b0_hat = sp.Symbol("b0_hat", real=True)
    gamma1, gamma2 = sp.symbols("gamma_1 gamma_2", positive=True)
    eta_sym, eps_sym = sp.symbols("eta epsilon", real=True)
    phi_sym = sp.Matrix(sp.symbols("phi_0:5", real=True))

    filter_rhs = sp.Matrix.vstack(filter_A * w_u + filter_B * u_sym,
                                  filter_A * w_y + filter_B * y_sym,
                                  filter_A * w_uc + filter_B * uc_sym)

    # phi = (1/P) [u, s y, y, -s uc, -uc] (Eq. 54): (signal states, input, order j, sign).
    entries = ((w_u, u_sym, 0, 1), (w_y, y_sym, 1, 1), (w_y, y_sym, 0, 1),
               (w_uc, uc_sym, 1, -1), (w_uc, uc_sym, 0, -1))
    phi_unscaled = sp.Matrix([sign * _apply([1], w, v, fc, j) for w, v, j, sign in entries])
    phi = (g * phi_unscaled).applyfunc(sp.expand)
    am_coeffs = sp.Poly(P1, s).all_coeffs()
    P1_phi = sp.Matrix([sign * _apply(am_coeffs, w, v, fc, j) for w, v, j, sign in entries])
    a0_coeffs = sp.Poly(P2, s).all_coeffs()
    inverse_P1_u = sp.expand(g * _apply(a0_coeffs, w_u, u_sym, fc, 0))

    # Control law (Eq. 54), solved explicitly for u: it must not depend on the current u.
    # ``u - u_rhs = a u + b`` is linear in u; it is explicit iff ``u_rhs`` has no u (a = 1).
    u_rhs = -(theta.T * P1_phi)[0, 0]
    lhs = sp.expand(u_sym - u_rhs)
    a_u = sp.diff(lhs, u_sym)
    if a_u.free_symbols or a_u == 0:  # pragma: no cover - structural
        raise DeriveError("wiring: control law (Eq. 54) is not solvable for u")
    u = sp.expand(-lhs.xreplace({u_sym: 0}) / a_u)

    # Augmented error (Eq. 52-55) and the gradient laws (Eq. 56-57), written in the signals
    # eta, eps, phi and (substituted) in the filter states.
    eta = -(inverse_P1_u + (phi.T * theta)[0, 0])
    e_f = y_sym - ym_sym
    epsilon = e_f + b0_hat * eta
    b0_hat_dot_law = -gamma1 * eta_sym * eps_sym
    theta_dot_law = gamma2 * phi_sym * eps_sym
    signals = {eta_sym: eta, eps_sym: epsilon, **dict(zip(phi_sym, phi))}
    b0_hat_dot = b0_hat_dot_law.xreplace(signals)
    theta_dot = theta_dot_law.xreplace(signals)

    return MRACOutputFeedback(
        a0=a0, zeta=zeta, wn=wn, b0=b0, P_poly=P_poly, P1=P1, P2=P2,
        filter_A=filter_A, filter_B=filter_B, w_u=w_u, w_y=w_y, w_uc=w_uc,
        u_sym=u_sym, y_sym=y_sym, uc_sym=uc_sym, ym_sym=ym_sym, theta=theta,
        b0_hat=b0_hat, theta_ideal=theta_ideal, phi=phi, P1_phi=P1_phi, u=u, eta=eta,
        e_f=e_f, epsilon=epsilon, b0_hat_dot=b0_hat_dot, theta_dot=theta_dot,
        gamma1=gamma1, gamma2=gamma2, regressor_gain=g,
        wiring=wiring, design=design, filter_rhs=filter_rhs, inverse_P1_u=inverse_P1_u,
        b0_hat_ideal=b0 / g, eta_sym=eta_sym, eps_sym=eps_sym, phi_sym=phi_sym,
        b0_hat_dot_law=b0_hat_dot_law, theta_dot_law=theta_dot_law,
    )
