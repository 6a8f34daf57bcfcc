"""Codegen spec of ``generated/mrac_fsf.py``: full-state MRAC (Section IV-C, Eq. 30-43).

``spec()`` builds the :class:`~design.codegen.base.ModuleSpec` (cached); its source text and
the derive modules it imports are the file's input fingerprint.
"""

from __future__ import annotations

import sympy as sp

from design.codegen.base import CodegenError, FunctionSpec, ModuleSpec
from design.codegen.specs._common import _cached, _sym, _verify

__all__ = ["spec"]


@_cached
def _mrac_fsf_spec() -> ModuleSpec:
    from derive.mrac import lyapunov_closed_form, mrac_full_state, psi_regressor

    # Q and P as symbols: the laws take the Lyapunov matrix as a parameter (Eq. 40, 43) and
    # the closed form of Eq. 41 is emitted separately (lyapunov).
    q11, q12, q22 = sp.symbols("q11 q12 q22", real=True)
    p11, p12, p22 = sp.symbols("p11 p12 p22", real=True)
    m = mrac_full_state(Q=sp.Matrix([[q11, q12], [q12, q22]]),
                        P=sp.Matrix([[p11, p12], [p12, p22]]))
    P_closed = lyapunov_closed_form(m.Am, m.Q)
    gammas = tuple(m.Gamma[i, i] for i in range(3))
    if not m.Gamma.is_diagonal():
        raise CodegenError("mrac_fsf: Gamma must be diagonal")
    inertia_used = _sym("inertia_used", positive=True)
    x1, x2 = m.x
    uc = m.uc

    # Eq. 43 with Psi (Eq. 39) evaluated with the inertia in use (the unknown I enters the law
    # through Psi only): Psi must then be psi_regressor(x1, x2, uc, inertia_used).
    in_use = {m.inertia: inertia_used}
    _verify("mrac_fsf.adaptation_rhs",
            list(m.Psi.xreplace(in_use) - psi_regressor(x1, x2, uc, inertia_used)))
    theta_dot = m.theta_dot.xreplace(in_use)
    e_sym = m.e_sym

    # Eq. 36 inverted for the inertia estimate.
    theta1 = _sym("theta1", real=True)
    # theta1 = I bm0 is linear in I: invert it exactly (no ``solve``/``simplify``).
    try:
        lin = sp.Poly(m.theta_ideal[0] - theta1, m.inertia)
    except sp.PolynomialError:
        lin = None
    if lin is None or lin.degree() != 1:
        raise CodegenError(f"mrac_fsf.inertia_estimate: no unique inertia from {m.theta_ideal[0]}")
    i_hat = -lin.coeff_monomial(1) / lin.coeff_monomial(m.inertia)

    from derive.specs import continuous_reference_model

    zeta_s, wn_s = _sym("zeta", positive=True), _sym("wn", positive=True)
    crm = continuous_reference_model(zeta_s, wn_s)

    model_rhs = m.Am * m.xm + m.Bm * uc
    ref_args = (("bm0", m.bm0, "Reference-model gain."),
                ("am1", m.am1, "Reference model Am = [[0, 1], [-am2, -am1]]."),
                ("am2", m.am2, ""))
    funcs = (
        FunctionSpec(
            "reference_model_coefficients", (("zeta", zeta_s, "Damping ratio, 0 < zeta < 1."),
                                             ("wn", wn_s, "Natural frequency (rad/s).")),
            [crm.bm0, crm.am1, crm.am2],
            doc="Coefficients of G_m(s) = bm0 / (s^2 + am1 s + am2) = wn^2 / (s^2 + 2 zeta wn s "
                "+ wn^2) (Eq. 32, 46).",
            returns="(bm0, am1, am2).",
            derived_from=("derive.specs.continuous_reference_model",),
            domain={"zeta": (0.1, 0.9)},
        ),
        FunctionSpec(
            "reference_model_rhs", (("xm", tuple(m.xm), "Reference-model state."),
                                    ("uc", uc, "Command (rad).")) + ref_args,
            list(model_rhs),
            doc="Reference model xm' = Am xm + Bm uc (Eq. 32).",
            returns="xm'.",
            derived_from=("derive.mrac.mrac_full_state",),
        ),
        FunctionSpec(
            "lyapunov", (("am1", m.am1, "Reference model coefficient am1 (> 0)."),
                         ("am2", m.am2, "Reference model coefficient am2 (> 0)."),
                         ("q11", q11, "Q = [[q11, q12], [q12, q22]], symmetric positive "
                                      "definite."),
                         ("q12", q12, ""), ("q22", q22, "")),
            [P_closed[0, 0], P_closed[0, 1], P_closed[1, 1]],
            doc="Closed-form solution P of Am^T P + P Am = -Q (Eq. 41).",
            returns="(p11, p12, p22) of the symmetric P.",
            derived_from=("derive.mrac.mrac_full_state", "derive.mrac.lyapunov_closed_form"),
            domain={"q12": (-0.2, 0.2)},
        ),
        FunctionSpec(
            "ideal_parameters", (("inertia", m.inertia, "Axis inertia (kg m^2)."),) + ref_args,
            list(m.theta_ideal),
            doc="Ideal controller parameters for perfect model following (Eq. 36).",
            returns="theta0 = I [bm0, am2, am1].",
            derived_from=("derive.mrac.mrac_full_state",),
            domain={"inertia": (0.02, 0.7)},
        ),
        FunctionSpec(
            "control", (("theta", tuple(m.theta), "Controller parameters [M, L1, L2]."),
                        ("x", tuple(m.x), "Plant state [angle, rate]."),
                        ("uc", uc, "Command (rad).")),
            m.u,
            doc="Full-state MRAC law u = theta1 uc - theta2 x1 - theta3 x2 (Eq. 33).",
            returns="u: axis torque (N m).",
            derived_from=("derive.mrac.mrac_full_state",),
        ),
        FunctionSpec(
            "adaptation_rhs", (("theta", tuple(m.theta), "Controller parameters (not used by "
                                                         "the law; kept for a uniform "
                                                         "signature)."),
                               ("x", tuple(m.x), "Plant state."),
                               ("xm", tuple(m.xm), "Reference-model state; e = x - xm."),
                               ("uc", uc, "Command."),
                               ("p", (p11, p12, p22), "Lyapunov matrix (p11, p12, p22) of "
                                                      "Eq. 41."),
                               ("gamma", gammas, "Diagonal of the adaptation gain Gamma."),
                               ("inertia_used", inertia_used, "Inertia used in Psi where the "
                                                              "unknown I appears (e.g. the "
                                                              "estimate theta1/bm0).")),
            list(theta_dot),
            doc="Adaptation law theta' = -Gamma Psi^T P e (Eq. 43) with Psi of Eq. 39.",
            returns="theta'.",
            derived_from=("derive.mrac.mrac_full_state", "derive.mrac.psi_regressor"),
            domain={"inertia_used": (0.02, 0.7), "x": (-1.0, 1.0), "xm": (-1.0, 1.0)},
        ),
        FunctionSpec(
            "inertia_estimate", (("theta1", theta1, "Current feedforward parameter theta1."),
                                 ("bm0", m.bm0, "Reference-model gain.")),
            i_hat,
            doc="Inertia estimate I_hat = theta1 / bm0 from Eq. 36.",
            returns="I_hat (kg m^2).",
            derived_from=("derive.mrac.mrac_full_state",),
        ),
        FunctionSpec(
            "lyapunov_function", (("e", tuple(e_sym), "Tracking error x - xm."),
                                  ("theta_err", tuple(m.theta_tilde), "Parameter error theta - "
                                                                      "theta0."),
                                  ("p", (p11, p12, p22), "Lyapunov matrix (p11, p12, p22)."),
                                  ("gamma", gammas, "Diagonal of Gamma.")),
            sp.expand(m.V),
            doc="Lyapunov function V = 1/2 e^T P e + 1/2 theta~^T Gamma^-1 theta~ (Eq. 40).",
            returns="V.",
            derived_from=("derive.mrac.mrac_full_state",),
        ),
    )
    return ModuleSpec(
        "mrac_fsf",
        "Full-state model-reference adaptive control of one axis by Lyapunov design "
        "(Section IV-C, Eq. 30-43).",
        funcs,
    )


#: The builder of this module spec (found through the registry or :mod:`design.codegen.table`).
spec = _mrac_fsf_spec
