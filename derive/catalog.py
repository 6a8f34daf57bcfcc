"""Every derived result, labelled with the paper's equation number.

:func:`derivations` assembles the symbolic results of the other ``derive`` modules into a tuple of
:class:`LabelledResult` — one entry per equation, in the paper's order — for
``hover-design derive``. Numeric entries use only the specifications the paper states next to
the equation (e.g. Eq. 12: PO 20 %, Ts 1 s; Eq. 21: h = 0.5 s; Eq. 23: omega = 1, zeta = 0.7),
never a printed result; where the paper's printed value differs, the entry's ``note`` says so and
``hover-design errata`` quantifies it.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import sympy as sp

from derive import symbols as S

__all__ = ["LabelledResult", "derivations", "REQUIRED_EQUATIONS"]

#: Equations the catalog must label (issue A, "Done when").
REQUIRED_EQUATIONS = (
    6, 10, 12, 14, 16, 18, 19, 20, 21, 22, 23, 26, 27, 36, 37, 38, 39, 41, 42, 43,
    50, 53, 54, 55, 56, 57, 58, 59,
)


@dataclass(frozen=True)
class LabelledResult:
    """One derived result.

    Attributes
    ----------
    eq : str
        The paper's equation number, e.g. ``"21"``.
    title : str
        What the result is.
    lhs : sympy object
        Left-hand side (a symbol, matrix or name).
    rhs : sympy object
        The derived right-hand side.
    note : str
        Conventions, corrections against the printed equation, or ``""``.
    """

    eq: str
    title: str
    lhs: object
    rhs: object
    note: str = ""


def _sym(name: str) -> sp.Symbol:
    return sp.Symbol(name)


@lru_cache(maxsize=1)
def derivations() -> tuple[LabelledResult, ...]:
    """All labelled results, in equation order (cached: derived once per process).

    Returns
    -------
    tuple of LabelledResult
        ``lhs = rhs`` pairs with the paper's equation number ``eq`` (e.g. ``"21"``), as
        printed by ``hover-design derive``.
    """
    from derive.diophantine import continuous_output_feedback_design, minimum_degree_pole_placement
    from derive.disturbance import disturbance_rejection
    from derive.estimation import regressor
    from derive.linearize import decouple, linearize
    from derive.mrac import mrac_full_state
    from derive.mrac_output import mrac_output_feedback
    from derive.placement import axis_state_feedback, full_state_feedback
    from derive.rigid_body import rigid_body_model
    from derive.sampling import pulse_transfer_function
    from derive.specs import (
        discrete_reference_model,
        second_order_from_specs,
    )

    out: list[LabelledResult] = []
    add = lambda *a, **k: out.append(LabelledResult(*a, **k))  # noqa: E731

    # ---- Section III: dynamic model
    body = rigid_body_model()
    from derive.rigid_body import ACCELERATIONS

    ddots = sp.Matrix(ACCELERATIONS)
    add("5", "Euler's equation (Eq. 1) for diagonal I, solved component-wise: I w' + w x I w - tau = 0",
        sp.Matrix([S.I_x * ddots[0], S.I_y * ddots[1], S.I_z * ddots[2]]),
        (sp.Matrix([S.I_x * ddots[0], S.I_y * ddots[1], S.I_z * ddots[2]]) - body.euler).expand(),
        note="w = (phi_dot, theta_dot, psi_dot); positive torques about the same axes")
    add("6", "Angular accelerations with wind disturbance torques", ddots, body.accelerations)
    lin = linearize(body)
    add("10", "Linearization at hover: x' = A x + B u + D d (Jacobians at x = 0)",
        sp.Symbol("(A, B, D)"), sp.Tuple(lin.A, lin.B, lin.D),
        note="state order of Eq. 7: [phi, phi_dot, theta, theta_dot, psi, psi_dot]")

    # ---- Section IV-A: proportional (state feedback)
    po, ts = sp.Integer(20), sp.Integer(1)
    spec = second_order_from_specs(po, ts)
    add("11", "Specifications: damping and natural frequency (corrected sign)",
        sp.Matrix([_sym("zeta"), _sym("omega_n")]),
        sp.Matrix([spec.zeta, spec.wn]).applyfunc(lambda e: sp.N(e, 6)),
        note="PO = 100 exp(-zeta pi / sqrt(1 - zeta^2)) (the paper drops the minus); PO 20 %, Ts 1 s")
    add("12", "Closed-loop poles for PO 20 %, Ts 1 s",
        _sym("(s_1, s_2)"), sp.Tuple(*[sp.N(p, 6) for p in spec.poles]))
    zeta, wn = sp.symbols("zeta omega_n", positive=True)
    axes = decouple(lin)
    gains = {}
    for eqno, name in (("14", "pitch"), ("16", "roll"), ("18", "yaw")):
        ax = axes[name]
        sub = {"pitch": "13", "roll": "15", "yaw": "17"}[name]
        add(sub, f"Decoupled {name} subsystem: x' = A x + B u",
            sp.Symbol(f"({ax.angle}, {ax.rate})'"), sp.Tuple(ax.A, ax.B_full))
        gains[name] = axis_state_feedback(ax, zeta=zeta, wn=wn)
        add(eqno, f"State-feedback gain, {name} (poles of s^2 + 2 zeta wn s + wn^2)",
            sp.Symbol(f"K_{ax.angle}"), gains[name].K_embedded,
            note="the printed numbers follow from PO 10 %, not the stated 20 % (errata E2)")
    add("19", "Concatenated gain u = -K x", sp.Symbol("K"), full_state_feedback(gains))

    # ---- Section IV-B: indirect STR
    pitch = axes["pitch"]
    ptf = pulse_transfer_function(pitch.A, pitch.B, pitch.C, h=S.h)
    add("20", "ZOH pulse transfer function of the pitch axis", sp.Symbol("H_phi(q)"), ptf.expr)
    ptf_half = pulse_transfer_function(pitch.A, pitch.B, pitch.C, h=sp.Rational(1, 2))
    add("21", "Pulse transfer function for h = 0.5 s (b0 = b1 = 0.125/I_x, a1 = -2, a2 = 1)",
        sp.Symbol("H_phi(q)"), ptf_half.expr)
    am1, am2, bm0 = sp.symbols("a_m1 a_m2 b_m0")
    add("22", "Desired discrete closed loop (unity static gain: bm0 = 1 + am1 + am2)",
        sp.Symbol("G_phi(q)"), bm0 * S.q / (S.q**2 + am1 * S.q + am2))
    dm = discrete_reference_model(1, sp.Rational(7, 10), sp.Rational(1, 2))
    add("23", "Discrete model for omega = 1, zeta = 0.7, h = 0.5 s", sp.Symbol("G_phi(q)"),
        sp.N(dm.bm0, 5) * S.q / (S.q**2 + sp.N(dm.am1, 5) * S.q + sp.N(dm.am2, 5)))
    a1, a2, b0, b1 = sp.symbols("a_1 a_2 b_0 b_1")
    A_q = S.q**2 + a1 * S.q + a2
    B_q = b0 * S.q + b1
    mdpp = minimum_degree_pole_placement(A_q, B_q, S.q**2 + am1 * S.q + am2, bm0 * S.q,
                                         var=S.q, cancel="all")
    add("25", "Diophantine equation, degree-consistent form with B+ cancelled",
        sp.Symbol("A*R' + Bminus*S"), sp.expand(mdpp.A0 * mdpp.Am),
        note="printed as A R + B S = A0 Am, which cannot hold with R = R' B+ (errata E4)")
    add("26", "Feedback polynomial S", sp.Symbol("S_phi(q)"), sp.collect(sp.expand(mdpp.S), S.q))
    add("27", "STR design (cancelling the process zero, A0 = 1)",
        sp.Symbol("(R, S, T)"), sp.Tuple(mdpp.R, sp.collect(sp.expand(mdpp.S), S.q), mdpp.T),
        note="R = q + b1/b0 puts a controller pole at q = -1 when b1 = b0 (errata E5)")

    # ---- Section IV-C: full-state MRAC
    m = mrac_full_state(inertia=S.I_x)
    add("33", "Control law", sp.Symbol("u"), m.u)
    add("35", "Closed loop", sp.Symbol("(A_c, B_c)"), sp.Tuple(m.Ac, m.Bc))
    add("36", "Ideal parameters (A_c = A_m, B_c = B_m)", m.theta, m.theta_ideal)
    add("37", "Error dynamics e' = x' - x_m'", sp.Symbol("e'"), m.error_rhs,
        note="the last term multiplies u_c, not u (errata E8)")
    theta_t = sp.Matrix(sp.symbols("theta~1:4"))
    add("38", "Error equation e' = A_m e + Psi theta~", sp.Symbol("e'"),
        m.Am * m.e + m.Psi * theta_t, note="residual against Eq. 37 simplifies to 0")
    add("39", "Regressor Psi", sp.Symbol("Psi"), m.Psi, note="contains the unknown 1/I_x")
    add("40", "Lyapunov function", sp.Symbol("V"), m.V)
    add("41", "Lyapunov equation A_m^T P + P A_m = -Q, closed-form P", sp.Symbol("P"), m.P)
    add("42", "Derivative of V along the error equation", sp.Symbol("V'"), m.Vdot)
    add("43", "Adaptation law", sp.Symbol("theta'"), m.theta_dot)

    # ---- Section IV-D: output-feedback MRAC
    a0 = sp.Symbol("a_0", positive=True)
    b0s = sp.Symbol("b_0", positive=True)
    add("44", "Pitch transfer function", sp.Symbol("G(s)"), pitch.transfer_function)
    of = continuous_output_feedback_design(b0=b0s, zeta=zeta, wn=wn, a0=a0)
    add("50", "Output-feedback RST (A R1 + b0 S = A0 A_m)",
        sp.Matrix(sp.symbols("r_1 s_0 s_1 t_0 t_1")), sp.Matrix([of.r1, of.s0, of.s1, of.t0, of.t1]))
    mo = mrac_output_feedback(a0=a0, zeta=zeta, wn=wn, b0=b0s)
    add("51", "SPR filter choice Q = P = P2 P1 = A0 A_m", sp.Symbol("P"),
        sp.Mul(mo.P2, mo.P1, evaluate=False))
    add("52", "Filtered error (Q/P = 1)", sp.Symbol("e_f"), mo.e_f)
    add("54", "Regressor phi = (1/P)[u, s y, y, -s u_c, -u_c] in the states of the 1/P filters",
        mo.phi_sym, mo.phi,
        note="w' = filter_A w + [0, 0, v] for v in (u, y, u_c); w_v0 = v/P, w_v1 = s v/P, ...")
    add("53", "Error augmentation eta = -((1/P1) u + phi^T theta), (1/P1) u = A0 (u/P)",
        mo.eta_sym, -(mo.inverse_P1_u + (mo.phi_sym.T * mo.theta)[0, 0]))
    add("54", "Control law u = -theta^T (P1 phi), explicit in filter states and y, u_c",
        sp.Symbol("u"), mo.u, note="theta = [r1', s0, s1, t0, t1] with r1' = r1 - a0")
    add("55", "Augmented error", mo.eps_sym, mo.e_f + mo.b0_hat * mo.eta_sym)
    add("56", "Gain adaptation", sp.Symbol("b0_hat'"), mo.b0_hat_dot_law)
    add("57", "Parameter adaptation", sp.Symbol("theta'"), mo.theta_dot_law)

    # ---- Section IV-E: disturbance rejection
    dr = disturbance_rejection(form="vector", inertia=S.I_x)
    add("58", "Disturbance estimate (Table IV gamma_d = [5 5]: d_hat' = gamma_d . e)",
        sp.Symbol("d_hat'"), dr.d_hat_dot, note="the B^T P e form is selectable (errata E10, I7)")
    add("59", "Applied input", sp.Symbol("u_d"), dr.u_d)

    # ---- Section V-B: RLS regressor
    y1, y2, u1, u2 = sp.symbols("y(t-1) y(t-2) u(t-1) u(t-2)")
    add("61", "RLS regressor (signs restored)", sp.Symbol("beta(t)"), regressor(y1, y2, u1, u2),
        note="printed without the minus signs (errata E6)")

    order = {r.eq: i for i, r in enumerate(out)}
    return tuple(sorted(out, key=lambda r: (int(r.eq), order[r.eq])))
