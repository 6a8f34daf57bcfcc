"""Codegen spec of ``generated/istr.py``: indirect self-tuning regulator (Section IV-B, Eq. 20-29,
60-62).

``spec()`` builds the :class:`~design.codegen.base.ModuleSpec` (cached); its source text and
the derive modules it imports are the file's input fingerprint.
"""

from __future__ import annotations

import sympy as sp

from design.codegen.base import CodegenError, FunctionSpec, ModuleSpec
from design.codegen.specs._common import _cached, _plant_models, _coeffs_desc, _is_zero

__all__ = ["spec"]


def _difference_law(R, S, T, var, u_name="u", y_name="y", uc_name="uc"):
    """``u(t)`` from ``R u = T uc - S y`` with monic ``R`` (shift operator ``var``).

    Signals are symbols ``u1`` = u(t-1), ``y`` = y(t), ``y1`` = y(t-1), ...
    """
    dR = sp.degree(R, var)
    rc = sp.Poly(R, var).all_coeffs()
    if not _is_zero(rc[0] - 1):
        raise CodegenError(f"R: must be monic, got {R}")

    def signal(name, lag):
        return sp.Symbol(name if lag == 0 else f"{name}{lag}", real=True)

    def apply(poly, name):
        coeffs = sp.Poly(poly, var).all_coeffs()
        deg = len(coeffs) - 1
        # (sum c_k q^k) x(t - dR) = sum c_k x(t - dR + k)
        return sp.Add(*[c * signal(name, dR - (deg - i)) for i, c in enumerate(coeffs)])

    past_u = sp.Add(*[c * signal(u_name, i) for i, c in enumerate(rc) if i > 0])
    return apply(T, uc_name) - apply(S, y_name) - past_u


@_cached
def _istr_spec() -> ModuleSpec:
    from derive.diophantine import minimum_degree_pole_placement
    from derive.estimation import regressor, rls_update
    from derive.sampling import pulse_transfer_function
    from derive.symbols import h, q

    _, _, axes = _plant_models()
    axis = axes["pitch"]

    # Regressor (Eq. 61, erratum E6) and RLS (Eq. 62).
    y1, y2, u1, u2 = sp.symbols("y1 y2 u1 u2", real=True)
    reg = regressor(y1, y2, u1, u2)
    rls = rls_update(n=4)
    n = rls.theta.rows
    p_next = [rls.P_next[i, j] for i in range(n) for j in range(i, n)]
    expected_entries = tuple(rls.P[i, j] for i in range(n) for j in range(i, n))
    if tuple(rls.P_entries) != expected_entries:
        raise CodegenError("rls_update: P_entries are not the row-major upper triangle of P")

    # Ideal parameters from the ZOH of the decoupled axis (Eq. 20-21).
    ptf = pulse_transfer_function(axis.A, axis.B, axis.C, h=h)
    den = list(ptf.denominator)
    num = list(ptf.numerator)
    if len(den) != 3 or not _is_zero(den[0] - 1):
        raise CodegenError(f"ideal_parameters: expected a monic second-order A(q), got {den}")
    num = [sp.S.Zero] * (2 - len(num)) + num
    if len(num) != 2:
        raise CodegenError(f"ideal_parameters: expected B(q) = b0 q + b1, got {num}")

    # RST designs (Eq. 24-29) with symbolic process and model.
    a1, a2, b0, b1 = sp.symbols("a1 a2 b0 b1", real=True)
    am1, am2, bm0, ao = sp.symbols("am1 am2 bm0 ao", real=True)
    A = q**2 + a1 * q + a2
    B = b0 * q + b1
    Am = q**2 + am1 * q + am2
    cancel = minimum_degree_pole_placement(A, B, Am, bm0 * q, cancel="all")
    nocancel = minimum_degree_pole_placement(A, B, Am, None, cancel="none", A0=q - ao)

    def rst(design):
        r = _coeffs_desc(design.R, q, 1)
        s_ = _coeffs_desc(design.S, q, 1)
        t_ = _coeffs_desc(design.T, q, 1)
        if not _is_zero(r[0] - 1):
            raise CodegenError(f"rst: R must be monic of degree 1, got {design.R}")
        return [sp.cancel(c) for c in (r[1], s_[0], s_[1], t_[0], t_[1])]

    # Control law R u = T uc - S y for the degree-1 structure of both designs.
    r1, s0, s1, t0, t1 = sp.symbols("r1 s0 s1 t0 t1", real=True)
    law = _difference_law(q + r1, s0 * q + s1, t0 * q + t1, q)
    y_, y1_, uc_, uc1_, u1_ = sp.symbols("y y1 uc uc1 u1", real=True)  # as in _difference_law

    model_args = (("a1", a1, "Estimated a1 of A(q) = q^2 + a1 q + a2."),
                  ("a2", a2, "Estimated a2."),
                  ("b0", b0, "Estimated b0 of B(q) = b0 q + b1."),
                  ("b1", b1, "Estimated b1."),
                  ("am1", am1, "Reference model am1 of Am(q) = q^2 + am1 q + am2."),
                  ("am2", am2, "Reference model am2."))
    rst_domain = {"a1": (-2.2, -1.5), "a2": (0.6, 1.2), "b0": (0.5, 3.0), "b1": (0.5, 3.0),
                  "am1": (-1.5, -1.0), "am2": (0.3, 0.6), "bm0": (0.1, 0.3), "ao": (0.0, 0.5)}
    funcs = (
        FunctionSpec(
            "regressor", (("y1", y1, "Output y(t-1)."), ("y2", y2, "Output y(t-2)."),
                          ("u1", u1, "Input u(t-1)."), ("u2", u2, "Input u(t-2).")),
            list(reg),
            doc="Regressor of the second-order ARX model (Eq. 61 with the minus signs restored, "
                "erratum E6).",
            returns="[-y1, -y2, u1, u2], so that y(t) = regressor^T [a1, a2, b0, b1].",
            derived_from=("derive.estimation.regressor",),
        ),
        FunctionSpec(
            "rls_update", (("theta", tuple(rls.theta), "Estimate theta(t-1) = [a1, a2, b0, b1] "
                                                        "(Eq. 60)."),
                           ("p", tuple(rls.P_entries), "Covariance P(t-1), upper triangle "
                                                       "row-major: p00 p01 p02 p03 p11 p12 p13 "
                                                       "p22 p23 p33."),
                           ("phi", tuple(rls.phi), "Regressor phi(t) (see regressor)."),
                           ("y", rls.y, "Measurement y(t)."),
                           ("lam", rls.lam, "Forgetting factor, in (0, 1].")),
            [list(rls.theta_next), p_next, rls.epsilon],
            doc="One recursive-least-squares step with forgetting (Eq. 62; Astrom-Wittenmark "
                "Eq. 2.21).\n\neps = y - phi^T theta, K = P phi / (lam + phi^T P phi), "
                "theta_next = theta + K eps, P_next = (P - K phi^T P) / lam.",
            returns="(theta_next[4], p_next[10] in the layout of p, eps).",
            derived_from=("derive.estimation.rls_update",),
            domain={"theta": (-2.0, 2.0), "p": (0.1, 2.0), "phi": (-1.0, 1.0),
                    "y": (-1.0, 1.0), "lam": (0.9, 1.0)},
        ),
        FunctionSpec(
            "rst_cancel", model_args + (("bm0", bm0, "Reference model numerator Bm = bm0 q."),),
            rst(cancel),
            doc="Minimum-degree pole placement cancelling the process zero (Eq. 24-29).\n\n"
                "B- = b0, B+ = q + b1/b0, A0 = 1: R = q + b1/b0, S = s0 q + s1 (Eq. 26), T = "
                "(bm0/b0) q (t1 = 0). Cancels q = -b1/b0, i.e. q = -1 for the sampled double "
                "integrator (erratum E5: a controller pole on the unit circle).",
            returns="(r1, s0, s1, t0, t1) of R = q + r1, S = s0 q + s1, T = t0 q + t1.",
            derived_from=("derive.diophantine.minimum_degree_pole_placement",),
            domain=rst_domain,
        ),
        FunctionSpec(
            "rst_nocancel", model_args + (("ao", ao, "Observer root, A0 = q - ao."),),
            rst(nocancel),
            doc="Minimum-degree pole placement without zero cancellation (Eq. 24-25, erratum "
                "E5).\n\nB+ = 1, B- = B, A0 = q - ao, Bm = beta B with beta = Am(1)/B(1) "
                "(unity static gain); solves A R + B S = A0 Am, T = beta A0.",
            returns="(r1, s0, s1, t0, t1) of R = q + r1, S = s0 q + s1, T = t0 q + t1.",
            derived_from=("derive.diophantine.minimum_degree_pole_placement",),
            domain=rst_domain,
        ),
        FunctionSpec(
            "control", (("r1", r1, "R = q + r1."), ("s0", s0, "S = s0 q + s1."),
                        ("s1", s1, ""), ("t0", t0, "T = t0 q + t1."), ("t1", t1, ""),
                        ("y", y_, "Output y(t)."), ("y1", y1_, "Output y(t-1)."),
                        ("uc", uc_, "Command uc(t)."), ("uc1", uc1_, "Command uc(t-1)."),
                        ("u1", u1_, "Input u(t-1).")),
            law,
            doc="RST control law R u = T uc - S y (Eq. 24) for deg R = deg S = deg T = 1.",
            returns="u(t) = -r1 u(t-1) + t0 uc(t) + t1 uc(t-1) - s0 y(t) - s1 y(t-1).",
            derived_from=("derive.diophantine.minimum_degree_pole_placement",),
        ),
        FunctionSpec(
            "ideal_parameters", (("inertia", axis.inertia, "Axis inertia (kg m^2)."),
                                 ("h", h, "Sampling period (s).")),
            [den[1], den[2], num[0], num[1]],
            doc="True ARX parameters of the ZOH-sampled axis 1/(I s^2) (Eq. 20-21).",
            returns="(a1, a2, b0, b1) = (-2, 1, h^2/(2I), h^2/(2I)).",
            derived_from=("derive.linearize.decouple",
                          "derive.sampling.pulse_transfer_function"),
            domain={"inertia": (0.02, 0.7), "h": (0.05, 1.0)},
        ),
    )
    return ModuleSpec(
        "istr",
        "Indirect self-tuning regulator of one axis: RLS estimator and RST pole placement "
        "(Section IV-B, Eq. 20-29, 60-62).",
        funcs,
    )


#: The builder of this module spec (found through the registry or :mod:`design.codegen.table`).
spec = _istr_spec
