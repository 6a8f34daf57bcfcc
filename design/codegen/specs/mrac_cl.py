"""Codegen spec of ``generated/mrac_cl.py``: concurrent-learning MRAC (beyond the paper;
:mod:`derive.mrac_cl`): recorded points, model error, smoother, Lyapunov rates.

``spec()`` builds the :class:`~design.codegen.base.ModuleSpec` (cached); its source text and
the derive modules it imports are the file's input fingerprint.
"""

from __future__ import annotations

import sympy as sp

from design.codegen.base import FunctionSpec, ModuleSpec
from design.codegen.specs._common import _cached, _sym, _verify

__all__ = ["spec"]


@_cached
def _mrac_cl_spec() -> ModuleSpec:
    from derive.mrac_cl import concurrent_learning_mrac, smoother_derivative

    cl = concurrent_learning_mrac(n_points=1)
    m, pt = cl.base, cl.points[0]
    gammas = tuple(m.Gamma[i, i] for i in range(3))
    phi = tuple(_sym(f"phi{i + 1}", real=True) for i in range(3))
    y = _sym("y", real=True)
    on_point = dict(zip(phi, list(cl.phi[0]))) | {y: cl.y[0]}
    eps = (m.theta.T * sp.Matrix(phi))[0, 0] - y
    _verify("mrac_cl.model_error", [eps.xreplace(on_point) - cl.eps[0]])
    cl_rhs = -cl.kc * m.Gamma * sp.Matrix(phi) * eps
    _verify("mrac_cl.concurrent_rhs",
            list(cl_rhs.xreplace(on_point) - (cl.theta_dot - m.theta_dot)))
    sm = smoother_derivative()
    rates = cl.rates
    point_args = (("x", (pt["x1"], pt["x2"]), "Recorded angle and rate."),
                  ("u", pt["u"], "Torque at the recorded time (N m; the smoothed u_f)."),
                  ("a", pt["a"], "Estimated angular acceleration at the recorded time."),
                  ("bm0", m.bm0, "Reference-model gain."),
                  ("am1", m.am1, "Reference model Am = [[0, 1], [-am2, -am1]]."),
                  ("am2", m.am2, ""))
    funcs = (
        FunctionSpec(
            "smoother_weights", (("k", sm.k, "Offset from the window centre, -L..L."),
                                 ("half_window", sm.L, "L (samples)."),
                                 ("h", sm.h, "Sample spacing (s).")),
            [sm.value_weight, sm.weight, sm.curvature_weight],
            doc="Savitzky-Golay weights (v_k, w_k, q_k) of the angle sample k: the value, slope "
                "and curvature at the centre of 2L+1 samples are sum_k (v_k, w_k, q_k) y_k.",
            returns="(v_k, w_k (1/s), q_k (1/s^2)).",
            derived_from=("derive.mrac_cl.smoother_derivative",),
            domain={"half_window": (1.0, 10.0), "h": (1e-3, 0.1)},
        ),
        FunctionSpec(
            "smoother_torque_weights", (("s", sm.s, "Index of the sample interval, -L+1..L."),
                                        ("half_window", sm.L, "L (samples)."),
                                        ("h", sm.h, "Sample spacing (s).")),
            list(sm.torque_weights),
            doc="Weights (A_s, B_s) of the torque integrals dU_s, dM_s of interval s: u_f = "
                "sum_s (A_s dU_s + B_s dM_s) is the torque consistent with the smoothed "
                "acceleration.",
            returns="(A_s (1/s), B_s (1/s^2)).",
            derived_from=("derive.mrac_cl.smoother_derivative",),
            domain={"half_window": (1.0, 10.0), "h": (1e-3, 0.1)},
        ),
        FunctionSpec(
            "recorded_point", point_args, list(cl.phi[0]) + [cl.y[0]],
            doc="Regressor phi_j = [(a_j + am2 x1_j + am1 x2_j) / bm0, -x1_j, -x2_j] and target "
                "y_j = u_j of a recorded point (theta*^T phi_j = y_j on the plant).",
            returns="(phi1, phi2, phi3, y).",
            derived_from=("derive.mrac_cl.concurrent_learning_mrac",),
        ),
        FunctionSpec(
            "model_error", (("theta", tuple(m.theta), "Current parameters."),
                            ("phi", phi, "Recorded regressor."), ("y", y, "Recorded target.")),
            eps,
            doc="Model error eps_j = theta^T phi_j - y_j of a recorded point (= theta~^T phi_j "
                "on the plant).",
            returns="eps_j.",
            derived_from=("derive.mrac_cl.concurrent_learning_mrac",),
        ),
        FunctionSpec(
            "concurrent_rhs", (("theta", tuple(m.theta), "Current parameters."),
                               ("phi", phi, "Recorded regressor."), ("y", y, "Recorded target."),
                               ("gamma", gammas, "Diagonal of Gamma."),
                               ("kc", cl.kc, "Concurrent-learning weight.")),
            list(cl_rhs),
            doc="One recorded point's term -kc Gamma phi_j eps_j of theta' (added to Eq. 43).",
            returns="theta' contribution.",
            derived_from=("derive.mrac_cl.concurrent_learning_mrac",),
        ),
        FunctionSpec(
            "information_increment", (("phi", phi, "Recorded regressor."),),
            [phi[0] ** 2, phi[0] * phi[1], phi[0] * phi[2], phi[1] ** 2, phi[1] * phi[2],
             phi[2] ** 2],
            doc="Upper triangle of phi_j phi_j^T, one point's share of Omega (rank condition).",
            returns="(O11, O12, O13, O22, O23, O33).",
            derived_from=("derive.mrac_cl.concurrent_learning_mrac",),
        ),
        FunctionSpec(
            "exponential_rates", (("q_min", rates["q_min"], "lambda_min(Q)."),
                                  ("p_max", rates["p_max"], "lambda_max(P)."),
                                  ("gamma", rates["gamma"], "Gamma = gamma I."),
                                  ("omega_min", rates["omega_min"], "lambda_min(Omega)."),
                                  ("kc", cl.kc, "Concurrent-learning weight.")),
            [rates["tracking"], rates["parameter"]],
            doc="Rates of V' <= -min(tracking, parameter) V (the Lyapunov bound).",
            returns="(tracking, parameter) (1/s).",
            derived_from=("derive.mrac_cl.concurrent_learning_mrac",),
        ),
    )
    return ModuleSpec(
        "mrac_cl",
        "Concurrent-learning full-state MRAC of one axis: recorded points, model error, "
        "smoother, Lyapunov rates (beyond the paper; Chowdhary & Johnson 2011).",
        funcs,
    )


#: The builder of this module spec (found through the registry or :mod:`design.codegen.table`).
spec = _mrac_cl_spec
