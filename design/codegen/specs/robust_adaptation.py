"""Codegen spec of ``generated/robust_adaptation.py``: robust adaptive laws (sigma/e-modification,
dead zone, projection, RLS guards).

``spec()`` builds the :class:`~design.codegen.base.ModuleSpec` (cached); its source text and
the derive modules it imports are the file's input fingerprint.
"""

from __future__ import annotations

import sympy as sp

from design.codegen.base import FunctionSpec, ModuleSpec
from design.codegen.specs._common import _cached, _sym, _verify

__all__ = ["spec"]


@_cached
def _robust_adaptation_spec() -> ModuleSpec:
    from derive.robust_adaptation import (box_projection, dead_zone, discrete_box_projection,
                                          e_modification, rls_guards, robust_mrac,
                                          sigma_modification)

    rate, theta, theta_bar = sp.symbols("rate theta theta_bar", real=True)
    gamma = _sym("gamma", positive=True)
    sigma, nu = _sym("sigma", nonnegative=True), _sym("nu", nonnegative=True)
    e_norm, chi = _sym("e_norm", nonnegative=True), _sym("chi", nonnegative=True)
    lo, hi = _sym("lo", real=True), _sym("hi", real=True)
    below, above, v = _sym("below", nonnegative=True), _sym("above", nonnegative=True), _sym(
        "v", real=True)

    # One coordinate of each law (a diagonal Gamma acts per coordinate).
    one = lambda expr: sp.Matrix([expr])  # noqa: E731
    sig = sigma_modification(one(rate), one(theta), one(theta_bar), gamma, sigma)[0]
    emod = e_modification(one(rate), one(theta), one(theta_bar), gamma, nu, e_norm)[0]
    dz = dead_zone(one(rate), chi)[0]
    # Projection of a 3-parameter law onto theta_1 in [lo, hi]: rate_i = gamma_i y_i.
    ys, ths = sp.symbols("y_1:4", real=True), sp.symbols("theta_1:4", real=True)
    gs = sp.symbols("gamma_1:4", positive=True)
    proj = box_projection(sp.Matrix(ys), sp.Matrix(ths), sp.diag(*gs), lo, hi, chi=chi)
    to_rate = {ys[0]: rate / gs[0], ths[0]: theta}
    proj_rate = [sp.expand(r.xreplace(to_rate)) for r in proj.rate]
    _verify("robust_adaptation.projected_rate",
            [proj_rate[1] - gs[1] * ys[1], proj_rate[2] - gs[2] * ys[2]])
    projected = proj_rate[0]
    outward = sp.expand(proj.outward.xreplace(to_rate))
    boundary = sp.expand(proj.g.xreplace(to_rate))
    clamp = discrete_box_projection(v, lo, hi, below, above)

    # The per-coordinate laws applied to Eq. 43 give robust_mrac's vector laws.
    p11, p12, p22 = sp.symbols("p11 p12 p22", real=True)
    rm = robust_mrac(P=sp.Matrix([[p11, p12], [p12, p22]]))
    nominal = rm.base.theta_dot
    G = rm.base.Gamma
    for k in range(3):
        args = {rate: nominal[k], theta: rm.base.theta[k], theta_bar: rm.theta_bar[k],
                gamma: G[k, k], sigma: rm.sigma, nu: rm.nu, e_norm: rm.e_norm, chi: rm.chi}
        _verify("robust_adaptation.sigma_modification",
                [sig.xreplace(args) - rm.theta_dot_sigma[k]])
        _verify("robust_adaptation.e_modification",
                [emod.xreplace(args) - rm.theta_dot_emod[k]])
        _verify("robust_adaptation.dead_zone", [dz.xreplace(args) - rm.theta_dot_deadzone[k]])
    _verify("robust_adaptation.projected_rate",
            [projected.xreplace({rate: nominal[0], chi: rm.chi}) - rm.projection.rate[0]])
    e_sq = sp.expand((rm.base.e_sym.T * rm.base.e_sym)[0, 0])

    guards = rls_guards(n=4)
    n = guards.P.rows
    upper = lambda M: [M[i, j] for i in range(n) for j in range(i, n)]  # noqa: E731
    p_arg = ("p", tuple(guards.P_entries), "Covariance P, upper triangle row-major (as "
                                           "istr.rls_update).")
    chi_arg = ("chi", guards.chi, "Indicator in {0, 1}: 1 where the guard acts.")
    rate_arg = ("rate", rate, "Nominal rate of one parameter, (Gamma y)_i (e.g. Eq. 43).")
    th_args = (("theta", theta, "Current estimate of that parameter."),
               ("theta_bar", theta_bar, "Prior estimate (the law's theta(0))."),
               ("gamma", gamma, "Its adaptation gain Gamma_ii (> 0)."))
    bounds = (("lo", lo, "Lower bound."), ("hi", hi, "Upper bound (> lo)."))
    law_dom = {"gamma": (0.5, 20.0), "sigma": (0.0, 2.0), "nu": (0.0, 5.0),
               "e_norm": (0.0, 1.0), "chi": (0.0, 1.0), "lo": (0.1, 1.0), "hi": (1.5, 3.0),
               "theta": (-1.0, 4.0), "v": (-1.0, 4.0), "below": (0.0, 1.0),
               "above": (0.0, 1.0), "rate": (-2.0, 2.0)}
    funcs = (
        FunctionSpec(
            "sigma_modification", (rate_arg,) + th_args + (
                ("sigma", sigma, "Leakage rate sigma (1/s), >= 0."),),
            sig,
            doc="Fixed sigma-modification of one parameter's rate (Ioannou & Sun 1996, Sec. "
                "8.5.2): rate - sigma gamma (theta - theta_bar).",
            returns="The modified rate.",
            derived_from=("derive.robust_adaptation.sigma_modification",
                          "derive.robust_adaptation.robust_mrac"),
            domain=law_dom,
        ),
        FunctionSpec(
            "e_modification", (rate_arg,) + th_args + (
                ("nu", nu, "Leakage gain nu, >= 0."),
                ("e_norm", e_norm, "Tracking-error size |e| (>= 0).")),
            emod,
            doc="e-modification of one parameter's rate (Narendra & Annaswamy 1987): rate - "
                "nu |e| gamma (theta - theta_bar).",
            returns="The modified rate.",
            derived_from=("derive.robust_adaptation.e_modification",
                          "derive.robust_adaptation.robust_mrac"),
            domain=law_dom,
        ),
        FunctionSpec(
            "dead_zone", (rate_arg, ("chi", chi, "1 when the error is above the dead zone "
                                                 "(|e| > e0), else 0.")),
            dz,
            doc="Dead-zone law of one parameter (Ioannou & Sun 1996, Sec. 8.5.7): chi rate.",
            returns="The rate, or 0 inside the dead zone.",
            derived_from=("derive.robust_adaptation.dead_zone",),
            domain=law_dom,
        ),
        FunctionSpec(
            "error_norm_squared", (("e", tuple(rm.base.e_sym), "Tracking error x - xm."),),
            e_sq,
            doc="Squared size e^T e of the tracking error (its square root is the |e| of the "
                "e-modification and the dead zone).",
            returns="e1^2 + e2^2.",
            derived_from=("derive.robust_adaptation.robust_mrac",),
        ),
        FunctionSpec(
            "projection_condition", (("theta", theta, "The bounded parameter."),
                                     ("rate", rate, "Its nominal rate (Gamma y)_1.")) + bounds,
            [boundary, outward],
            doc="Switching condition of the gradient projection onto theta in [lo, hi] "
                "(Ioannou & Sun 1996, Sec. 4.4, 8.5.6) with g = (theta - lo)(theta - hi).\n\n"
                "The projection acts (chi = 1) when g >= 0 (on or beyond a bound) and "
                "grad_g^T Gamma y > 0 (the nominal rate points out of the box).",
            returns="(g, grad_g^T Gamma y) = ((theta - lo)(theta - hi), (2 theta - lo - hi) "
                    "rate).",
            derived_from=("derive.robust_adaptation.box_projection",),
            domain=law_dom,
        ),
        FunctionSpec(
            "projected_rate", (rate_arg, ("chi", chi, "Projection indicator (see "
                                                      "projection_condition).")),
            projected,
            doc="Gradient projection of the bounded parameter's rate (Ioannou & Sun 1996, "
                "Sec. 4.4): for a diagonal Gamma the component along grad_g is the whole "
                "rate, so it is removed on the boundary; the other rates are unchanged.",
            returns="(1 - chi) rate.",
            derived_from=("derive.robust_adaptation.box_projection",
                          "derive.robust_adaptation.robust_mrac"),
            domain=law_dom,
        ),
        FunctionSpec(
            "discrete_projection", (("v", v, "Unprojected value after the step."),) + bounds
            + (("below", below, "1 when v < lo, else 0."),
               ("above", above, "1 when v > hi, else 0.")),
            clamp,
            doc="Discrete projection of one parameter onto [lo, hi] (Goodwin & Sin 1984, Sec. "
                "3.6): argmin (theta - v)^2 / gamma over the box, from the KKT conditions of "
                "each active set.",
            returns="v, lo or hi: v (1 - below - above) + below lo + above hi.",
            derived_from=("derive.robust_adaptation.discrete_box_projection",),
            domain=law_dom,
        ),
        FunctionSpec(
            "covariance_trace", (p_arg,), guards.trace,
            doc="Trace of the RLS covariance P (Eq. 62).",
            returns="tr P = p00 + p11 + p22 + p33.",
            derived_from=("derive.robust_adaptation.rls_guards",),
            domain={"p": (0.1, 2.0)},
        ),
        FunctionSpec(
            "covariance_trace_bound", (p_arg, ("trace_max", guards.trace_max, "Trace bound "
                                                                              "(> 0)."),
                                       chi_arg),
            upper(guards.P_bounded),
            doc="Trace bound of the RLS covariance (Goodwin & Sin 1984, Sec. 3.4): P scaled "
                "to trace trace_max where chi = [tr P > trace_max], else unchanged.",
            returns="P (10 entries, the layout of p).",
            derived_from=("derive.robust_adaptation.rls_guards",),
            domain={"p": (0.1, 2.0), "trace_max": (0.5, 5.0), "chi": (0.0, 1.0)},
        ),
        FunctionSpec(
            "covariance_reset", (p_arg, ("p_reset", guards.p_reset, "Reset level: P = "
                                                                    "p_reset I (> 0)."),
                                 chi_arg),
            upper(guards.P_reset),
            doc="Covariance resetting of the RLS (Goodwin & Sin 1984, Sec. 3.3): P = p_reset I "
                "where chi = [tr P < trace_min], else unchanged.",
            returns="P (10 entries, the layout of p).",
            derived_from=("derive.robust_adaptation.rls_guards",),
            domain={"p": (0.1, 2.0), "p_reset": (1.0, 100.0), "chi": (0.0, 1.0)},
        ),
    )
    return ModuleSpec(
        "robust_adaptation",
        "Robust adaptive laws (beyond the paper; Ioannou & Sun 1996, ch. 8): sigma- and "
        "e-modification, dead zone and parameter projection of the gradient laws, and the trace "
        "bound and covariance resetting of the RLS.",
        funcs,
    )


#: The builder of this module spec (found through the registry or :mod:`design.codegen.table`).
spec = _robust_adaptation_spec
