"""Codegen spec of ``generated/plant.py``: Rigid-body model of the 3 DOF Hover (Eq. 6, 10).

``spec()`` builds the :class:`~design.codegen.base.ModuleSpec` (cached); its source text and
the derive modules it imports are the file's input fingerprint.
"""

from __future__ import annotations

import sympy as sp

from design.codegen.base import FunctionSpec, ModuleSpec
from design.codegen.specs._common import _cached, _plant_models

__all__ = ["spec"]


@_cached
def _plant_spec() -> ModuleSpec:
    from derive.symbols import DISTURBANCES, INPUTS, STATE

    model, linear, _ = _plant_models()
    x = sp.Matrix(STATE)
    u = sp.Matrix(INPUTS)
    d = sp.Matrix(DISTURBANCES)
    args = (
        ("x", STATE, "State of Eq. 7 (rad, rad/s): pitch, pitch rate, roll, roll rate, yaw, "
                     "yaw rate."),
        ("u", INPUTS, "Input torques of Eq. 8 (N m)."),
        ("d", DISTURBANCES, "Wind disturbance torques of Eq. 9 (N m)."),
        ("inertia", tuple(model.inertia), "Moments of inertia (I_x, I_y, I_z) (kg m^2)."),
    )
    linear_rhs = linear.A * x + linear.B * u + linear.D * d
    domain = {"inertia": (0.02, 0.7), "x": (-1.0, 1.0), "u": (-1.0, 1.0), "d": (-0.5, 0.5)}
    funcs = (
        FunctionSpec(
            "nonlinear_rhs", args, list(model.rhs),
            doc="Nonlinear hover dynamics x' = f(x, u, d) (Eq. 6 in the state order of Eq. 7).\n\n"
                "Euler's equation for a diagonal inertia with the body rates identified with the "
                "Euler-angle rates (Eq. 1-2, 5); the wind torque adds to the input torque.",
            returns="Time derivative of the state, in the order of Eq. 7.",
            derived_from=("derive.rigid_body.rigid_body_model",),
            domain=domain,
        ),
        FunctionSpec(
            "linear_rhs", args, list(linear_rhs),
            doc="Hover linearization x' = A x + B u + D d (Eq. 10).",
            returns="Time derivative of the state, in the order of Eq. 7.",
            derived_from=("derive.rigid_body.rigid_body_model", "derive.linearize.linearize"),
            domain=domain,
        ),
    )
    return ModuleSpec(
        "plant",
        "Rigid-body model of the 3 DOF Hover: nonlinear (Eq. 6) and linearized (Eq. 10) "
        "right-hand sides.\n\nState order of Eq. 7: [phi, phi_dot, theta, theta_dot, psi, "
        "psi_dot] with phi = pitch (I_x), theta = roll (I_y), psi = yaw (I_z).",
        funcs,
    )


#: The builder of this module spec (found through the registry or :mod:`design.codegen.table`).
spec = _plant_spec
