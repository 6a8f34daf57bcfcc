"""Codegen spec of ``generated/mrac_of.py``: output-feedback MRAC with augmented error (Section
IV-D, Eq. 44-57).

``spec()`` builds the :class:`~design.codegen.base.ModuleSpec` (cached); its source text and
the derive modules it imports are the file's input fingerprint.
"""

from __future__ import annotations

import sympy as sp

from design.codegen.base import CodegenError, FunctionSpec, ModuleSpec
from design.codegen.specs._common import _cached, _sym

__all__ = ["spec"]


@_cached
def _mrac_of_spec() -> ModuleSpec:
    from derive.mrac_output import mrac_output_feedback
    from derive.specs import continuous_reference_model
    from derive.symbols import s

    # The regressor gain g as an argument (g = 1: Eq. 53 as printed; g = wn^2: the authors'
    # wiring, erratum E9): one derivation covers both.
    gain = _sym("gain", positive=True)
    m = mrac_output_feedback(regressor_gain=gain)
    if m.u.has(gain):
        raise CodegenError("mrac_of.control: the control law must not depend on the regressor gain")

    P_coeffs = sp.Poly(m.P_poly, s).all_coeffs()
    if len(P_coeffs) != 4 or P_coeffs[0] != 1:
        raise CodegenError(f"mrac_of: P must be monic cubic, got {m.P_poly}")
    _, p2, p1, p0 = P_coeffs
    filter_rhs = list(m.filter_rhs[0:3, 0])  # driven by u: rename (w_u, u) -> (w, v)
    v = m.u_sym

    xm = sp.Matrix(sp.symbols("x_m1 x_m2", real=True))
    uc_ref = _sym("uc", real=True)
    crm = continuous_reference_model(m.zeta, m.wn)
    ref_rhs = crm.Am * xm + crm.Bm * uc_ref

    th = (("theta", tuple(m.theta), "Estimates [r1', s0, s1, t0, t1] (Eq. 54)."),)
    filt = (("wu", tuple(m.w_u), "Filter state [w, w', w''] of (1/P) u."),
            ("wy", tuple(m.w_y), "Filter state of (1/P) y."),
            ("wuc", tuple(m.w_uc), "Filter state of (1/P) uc."))
    ref = (("a0", m.a0, "Observer root, A0 = s + a0."),
           ("zeta", m.zeta, "Reference damping ratio."),
           ("wn", m.wn, "Reference natural frequency (rad/s)."))
    gain_arg = (("gain", gain, "Regressor gain: 1 as Eq. 53, wn^2 as the authors' wiring "
                               "(erratum E9)."),)
    dom = {"zeta": (0.2, 0.95), "wn": (0.3, 3.0), "a0": (0.5, 5.0), "gain": (0.5, 4.0)}
    funcs = (
        FunctionSpec(
            "ideal_parameters", (("b0", m.b0, "Plant gain 1/I (Eq. 45)."),) + ref,
            list(m.theta_ideal),
            doc="Ideal parameters [r1', s0, s1, t0, t1] of the output-feedback design (Eq. 50)."
                "\n\nr1' = r1 - a0 = 2 zeta wn, s0 = (2 zeta wn a0 + wn^2)/b0, s1 = a0 wn^2/b0, "
                "t0 = wn^2/b0, t1 = a0 wn^2/b0.",
            returns="theta0 (5 values).",
            derived_from=("derive.mrac_output.mrac_output_feedback",
                          "derive.diophantine.continuous_output_feedback_design"),
            domain=dict(dom, b0=(1.0, 50.0)),
        ),
        FunctionSpec(
            "filter_coefficients", ref, [p0, p1, p2],
            doc="Coefficients of the filter polynomial P = (s + a0)(s^2 + 2 zeta wn s + wn^2) "
                "(Eq. 51).",
            returns="(p0, p1, p2) of P = s^3 + p2 s^2 + p1 s + p0.",
            derived_from=("derive.mrac_output.mrac_output_feedback",),
            domain=dom,
        ),
        FunctionSpec(
            "filter_rhs", (("w", tuple(m.w_u), "Filter state [w, w', w'']."),
                           ("v", v, "Filter input (u, y or uc).")) + ref,
            filter_rhs,
            doc="State derivative of the filter 1/P in controllable canonical form (Eq. 51, 54)."
                "\n\nw''' = v - p2 w'' - p1 w' - p0 w.",
            returns="(w', w'', w''').",
            derived_from=("derive.mrac_output.mrac_output_feedback",),
            domain=dom,
        ),
        FunctionSpec(
            "regressor", filt + gain_arg, list(m.phi),
            doc="Regressor phi = gain (1/P) [u, s y, y, -s uc, -uc] from filter states (Eq. 54).",
            returns="phi (5 values) = gain [w_u, w_y', w_y, -w_uc', -w_uc] (filter states "
                    "w = wu[0], w' = wu[1], ...).",
            derived_from=("derive.mrac_output.mrac_output_feedback",),
            domain=dom,
        ),
        FunctionSpec(
            "control", th + filt + (("y", m.y_sym, "Current output y."),
                                    ("uc", m.uc_sym, "Current command uc.")) + ref + (
                ("gain", gain, "Regressor gain (not used: the control law always uses the "
                               "unscaled P1 phi; kept for a uniform signature)."),),
            m.u,
            doc="Output-feedback MRAC law u = -theta^T (P1 phi) (Eq. 54), explicit in u.\n\n"
                "P1 phi = (1/A0) [u, s y, y, -s uc, -uc] from the filter states and the current y "
                "and uc; at theta = theta0 it realizes R u = T uc - S y (Eq. 47-50).",
            returns="u: axis torque (N m).",
            derived_from=("derive.mrac_output.mrac_output_feedback",),
            domain=dom,
        ),
        FunctionSpec(
            "augmented_error", th + (("b0_hat", m.b0_hat, "Estimate of the plant gain."),) + filt
            + (("y", m.y_sym, "Current output y."),
               ("ym", m.ym_sym, "Reference-model output ym."),
               ("a0", m.a0, "Observer root, A0 = s + a0.")) + gain_arg,
            [m.eta, m.epsilon],
            doc="Augmented error (Eq. 52-55).\n\neta = -gain ((1/P1) u + phi^T theta) with "
                "(1/P1) u = A0 (1/P) u = w_u' + a0 w_u; eps = (y - ym) + b0_hat eta.",
            returns="(eta, eps).",
            derived_from=("derive.mrac_output.mrac_output_feedback",),
            domain=dom,
        ),
        FunctionSpec(
            "adaptation_rhs", th + (("b0_hat", m.b0_hat, "Estimate of the plant gain (not used "
                                                         "by the law)."),
                                    ("phi", tuple(m.phi_sym), "Regressor (see regressor)."),
                                    ("eta", m.eta_sym, "Error augmentation (Eq. 53)."),
                                    ("eps", m.eps_sym, "Augmented error (Eq. 55)."),
                                    ("gamma1", m.gamma1, "Adaptation gain of b0_hat."),
                                    ("gamma2", m.gamma2, "Adaptation gain of theta.")),
            [m.b0_hat_dot_law] + list(m.theta_dot_law),
            doc="Gradient adaptation laws b0_hat' = -gamma1 eta eps, theta' = gamma2 phi eps "
                "(Eq. 56-57).",
            returns="(b0_hat', theta'[0], ..., theta'[4]): 6 values.",
            derived_from=("derive.mrac_output.mrac_output_feedback",),
        ),
        FunctionSpec(
            "reference_model_rhs", (("xm", tuple(xm), "Reference-model state [ym, ym']."),
                                    ("uc", uc_ref, "Command."),
                                    ("zeta", crm.zeta, "Damping ratio."),
                                    ("wn", crm.wn, "Natural frequency (rad/s).")),
            list(ref_rhs),
            doc="Reference model wn^2/(s^2 + 2 zeta wn s + wn^2) in companion form (Eq. 46).",
            returns="xm'.",
            derived_from=("derive.specs.continuous_reference_model",),
            domain=dom,
        ),
    )
    return ModuleSpec(
        "mrac_of",
        "Output-feedback MRAC with augmented error of one axis (Section IV-D, Eq. 44-57).",
        funcs,
    )


#: The builder of this module spec (found through the registry or :mod:`design.codegen.table`).
spec = _mrac_of_spec
