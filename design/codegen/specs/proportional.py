"""Codegen spec of ``generated/proportional.py``: proportional state feedback (Section IV-A, Eq.
12-19).

``spec()`` builds the :class:`~design.codegen.base.ModuleSpec` (cached); its source text and
the derive modules it imports are the file's input fingerprint.
"""

from __future__ import annotations

import sympy as sp

from design.codegen.base import FunctionSpec, ModuleSpec
from design.codegen.specs._common import _cached, _plant_models, _sym, _verify

__all__ = ["spec"]


@_cached
def _proportional_spec() -> ModuleSpec:
    from derive.placement import axis_state_feedback

    _, _, axes = _plant_models()
    axis = axes["pitch"]
    zeta, wn = _sym("zeta", positive=True), _sym("wn", positive=True)
    fb = axis_state_feedback(axis, zeta=zeta, wn=wn)
    k1, k2, n = sp.symbols("k1 k2 n", real=True)
    x1, x2, uc = sp.symbols("x1 x2 uc", real=True)
    K = sp.Matrix([[k1, k2]])
    x = sp.Matrix([x1, x2])
    u = n * uc - (K * x)[0, 0]
    # The law u = n uc - K x must reproduce the derived closed loop A - B K.
    closed = (axis.A * x + axis.B * u).jacobian(x).subs({k1: fb.K[0], k2: fb.K[1]})
    _verify("proportional.control", list(closed - fb.closed_loop))
    funcs = (
        FunctionSpec(
            "gains", (("inertia", axis.inertia, "Design (nominal) inertia of the axis (kg m^2)."),
                      ("zeta", zeta, "Desired damping ratio."),
                      ("wn", wn, "Desired natural frequency (rad/s).")),
            [fb.K[0, 0], fb.K[0, 1], fb.N],
            doc="State-feedback gains of one decoupled axis (Eq. 12-18).\n\n"
                "Places the poles of the double integrator at s^2 + 2 zeta wn s + wn^2; N is the "
                "reference gain giving unity static gain from uc to the angle.",
            returns="(k1, k2, n): K = [k1, k2] = [I wn^2, 2 zeta wn I] and N.",
            derived_from=("derive.linearize.decouple", "derive.placement.axis_state_feedback"),
            domain={"inertia": (0.02, 0.7), "zeta": (0.2, 0.95), "wn": (0.5, 10.0)},
        ),
        FunctionSpec(
            "control", (("x1", x1, "Angle (rad)."), ("x2", x2, "Angular rate (rad/s)."),
                        ("uc", uc, "Command angle (rad)."), ("k1", k1, "Angle gain."),
                        ("k2", k2, "Rate gain."), ("n", n, "Reference gain.")),
            u,
            doc="Proportional state feedback u = n uc - k1 x1 - k2 x2 (Eq. 14-19, one axis).",
            returns="u: axis torque (N m).",
            derived_from=("derive.placement.axis_state_feedback",),
            domain={"x1": (-1.0, 1.0), "x2": (-1.0, 1.0), "uc": (-1.0, 1.0)},
        ),
    )
    return ModuleSpec(
        "proportional",
        "Proportional (state-feedback) controller of one decoupled axis (Section IV-A, "
        "Eq. 12-19).",
        funcs,
    )


#: The builder of this module spec (found through the registry or :mod:`design.codegen.table`).
spec = _proportional_spec
