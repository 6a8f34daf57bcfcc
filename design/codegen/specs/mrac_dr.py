"""Codegen spec of ``generated/mrac_dr.py``: disturbance rejection and input low-pass (Section
IV-E, Eq. 58-59).

``spec()`` builds the :class:`~design.codegen.base.ModuleSpec` (cached); its source text and
the derive modules it imports are the file's input fingerprint.
"""

from __future__ import annotations

from design.codegen.base import CodegenError, FunctionSpec, ModuleSpec
from design.codegen.specs._common import _cached, _sym

__all__ = ["spec"]


@_cached
def _mrac_dr_spec() -> ModuleSpec:
    from derive.disturbance import disturbance_rejection, input_lowpass

    dv = disturbance_rejection(form="vector")
    inertia_used = _sym("inertia_used", positive=True)
    db = disturbance_rejection(form="btpe", inertia=inertia_used)
    p12, p22 = db.P[0, 1], db.P[1, 1]
    if db.d_hat_dot.has(db.P[0, 0]):
        raise CodegenError("mrac_dr: the btpe law unexpectedly depends on p11")
    fc, hl = _sym("cutoff_hz", positive=True), _sym("h", positive=True)
    lp = input_lowpass(cutoff_hz=fc, h=hl)
    alpha = _sym("alpha", positive=True)
    step = lp.update.xreplace({lp.alpha: alpha})
    if not step.free_symbols <= {lp.uf, lp.u, alpha}:
        raise CodegenError(f"mrac_dr.lowpass_step: cannot express {lp.update} in alpha")
    funcs = (
        FunctionSpec(
            "disturbance_rhs", (("e", tuple(dv.e), "Tracking error [e1, e2] = x - xm."),
                                ("gamma_d", tuple(dv.gamma_d), "Adaptation gains (Table IV: "
                                                               "[5, 5]).")),
            dv.d_hat_dot,
            doc="Disturbance estimate d_hat' = gamma_d . e (Eq. 58, vector form, erratum E10).",
            returns="d_hat'.",
            derived_from=("derive.disturbance.disturbance_rejection",),
        ),
        FunctionSpec(
            "disturbance_rhs_btpe", (("e", tuple(db.e), "Tracking error [e1, e2] = x - xm."),
                                     ("p12", p12, "Lyapunov matrix entry P[0, 1] (Eq. 41)."),
                                     ("p22", p22, "Lyapunov matrix entry P[1, 1]."),
                                     ("inertia_used", inertia_used, "Inertia in B = [0, 1/I]."),
                                     ("gamma_d", db.gamma_d, "Adaptation gain.")),
            db.d_hat_dot,
            doc="Disturbance estimate d_hat' = gamma_d B^T P e (Eq. 58, Lyapunov form).",
            returns="d_hat'.",
            derived_from=("derive.disturbance.disturbance_rejection",),
            domain={"inertia_used": (0.02, 0.7)},
        ),
        FunctionSpec(
            "applied_input", (("u", dv.u, "MRAC input (Eq. 33)."),
                              ("d_hat", dv.d_hat, "Disturbance estimate.")),
            dv.u_d,
            doc="Disturbance-compensated input u_d = u - d_hat (Eq. 59).",
            returns="u_d (N m).",
            derived_from=("derive.disturbance.disturbance_rejection",),
        ),
        FunctionSpec(
            "lowpass_step", (("uf", lp.uf, "Filter state (filtered input)."),
                             ("u", lp.u, "Raw input held over the step."),
                             ("alpha", alpha, "Pole exp(-2 pi fc h) (specs.lowpass_alpha).")),
            step,
            doc="One step of the ZOH-sampled low-pass wc/(s + wc) on the applied input "
                "(Section V-E).",
            returns="uf_next = alpha uf + (1 - alpha) u.",
            derived_from=("derive.disturbance.input_lowpass",),
            domain={"alpha": (0.0, 1.0)},
        ),
    )
    return ModuleSpec(
        "mrac_dr",
        "Disturbance estimation and rejection for the full-state MRAC, and the input low-pass "
        "filter (Section IV-E, V-E, Eq. 58-59).",
        funcs,
    )


#: The builder of this module spec (found through the registry or :mod:`design.codegen.table`).
spec = _mrac_dr_spec
