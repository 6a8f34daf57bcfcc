"""Codegen spec of ``generated/saturation.py``: saturation-aware adaptive laws (the hedged
reference model, the RLS's information-gated forgetting, the RST's anti-windup form).

``spec()`` builds the :class:`~design.codegen.base.ModuleSpec` (cached); its source text and
the derive modules it imports are the file's input fingerprint.
"""

from __future__ import annotations

from design.codegen.base import FunctionSpec, ModuleSpec
from design.codegen.specs._common import _cached, _sym, _verify

__all__ = ["spec"]


@_cached
def _saturation_spec() -> ModuleSpec:
    from derive.estimation import rls_update
    from derive.saturation import applied_rls, hedged_mrac, rst_anti_windup

    h = hedged_mrac()  # the closed-form P of Eq. 41 (the emitted model does not involve P)
    b = h.base
    _verify("saturation.hedged_reference_model_rhs", list(h.error_equation_residual)
            + list(h.plain_model_residual) + [h.Vdot_residual, h.Vdot_off_saturation])
    u_cmd, u_applied = _sym("u_cmd", real=True), _sym("u_applied", real=True)
    rls = applied_rls()
    _verify("saturation.gated_forgetting", [rls.eps_applied, rls.bias_residual,
                                            rls.trace_decrease_residual])
    r4 = rls_update(n=4)
    info = (r4.phi.T * r4.P * r4.phi)[0, 0]
    aw = rst_anti_windup()
    _verify("saturation.rst_anti_windup", [aw.plain_residual])
    sy = aw.symbols
    p_arg = ("p", tuple(r4.P_entries), "Covariance P, upper triangle row-major (as "
                                       "istr.rls_update).")
    funcs = (
        FunctionSpec(
            "deficit", (("u_applied", u_applied, "What the actuator reports it applied (N m)."),
                        ("u_cmd", u_cmd, "The command it was given (N m).")),
            h.deficit.xreplace({h.u_applied: u_applied, h.u_cmd: u_cmd}),
            doc="Input deficit Delta = u_applied - u_cmd of the hedge (negative when the motors "
                "give less than asked).",
            returns="Delta.",
            derived_from=("derive.saturation.hedged_mrac",),
        ),
        FunctionSpec(
            "hedged_reference_model_rhs",
            (("xm", tuple(b.xm), "Hedged reference-model state."),
             ("uc", b.uc, "Command (rad)."),
             ("bm0", b.bm0, "Reference-model gain."),
             ("am1", b.am1, "Reference model Am = [[0, 1], [-am2, -am1]]."),
             ("am2", b.am2, ""),
             ("delta", h.delta, "Deficit u_applied - u_cmd (N m), see deficit."),
             ("inertia_hat", h.inertia_hat, "Inertia estimate of the hedge gain 1 / I_hat.")),
            list(h.model_rhs),
            doc="Pseudo-control hedged reference model xm' = Am xm + Bm uc + [0, Delta / I_hat] "
                "(Johnson & Calise 2003; Lavretsky & Wise 2013): the error the adaptation law "
                "sees obeys Eq. 38 plus (B - B_hat) Delta, so Eq. 43 gives V' = -1/2 e^T Q e "
                "away from saturation and stops integrating the deficit in it; Delta = 0 is "
                "Eq. 32.",
            returns="xm'.",
            derived_from=("derive.saturation.hedged_mrac",),
            domain={"inertia_hat": (0.02, 1.0)},
        ),
        FunctionSpec(
            "information", (p_arg, ("phi", tuple(r4.phi), "Regressor (Eq. 61).")), info,
            doc="Information increment phi^T P phi of one RLS sample (Eq. 62): how much the "
                "sample can still teach the estimator.",
            returns="phi^T P phi.",
            derived_from=("derive.saturation.applied_rls", "derive.estimation.rls_update"),
            domain={"p": (0.1, 2.0)},
        ),
        FunctionSpec(
            "gated_forgetting", (("lam", rls.lam, "Forgetting factor, in (0, 1]."),
                                 ("chi", rls.chi, "1 when information >= the threshold, "
                                                  "else 0.")),
            rls.lam_gated,
            doc="Forgetting that stops when the data carry no information: lam where chi = "
                "[phi^T P phi >= kappa], else 1 (then tr P cannot increase).",
            returns="The forgetting factor of this sample.",
            derived_from=("derive.saturation.applied_rls",),
            domain={"lam": (0.5, 1.0), "chi": (0.0, 1.0)},
        ),
        FunctionSpec(
            "rst_anti_windup",
            tuple((k, sy[k], d) for k, d in (
                ("r1", "R = q + r1."), ("s0", "S = s0 q + s1."), ("s1", ""),
                ("t0", "T = t0 q + t1."), ("t1", ""), ("y", "Output y(k)."),
                ("y1", "y(k-1)."), ("uc", "Command uc(k)."), ("uc1", "uc(k-1)."),
                ("v1", "Applied input v(k-1) (what the actuator reports)."))),
            aw.u,
            doc="First-order RST law (Eq. 24) in the observer anti-windup form (Astrom & "
                "Wittenmark 1995, Sec. 9.4): q u = T uc - S y + (q - R) v with v the applied "
                "input; Eq. 24 when v = u.",
            returns="u(k).",
            derived_from=("derive.saturation.rst_anti_windup",),
        ),
    )
    return ModuleSpec(
        "saturation",
        "Saturation-aware adaptive laws (beyond the paper): the pseudo-control hedged reference "
        "model, the RLS's information-gated forgetting and the RST's anti-windup form.",
        funcs,
    )


#: The builder of this module spec (found through :mod:`design.codegen.table`).
spec = _saturation_spec
