"""Codegen spec of ``generated/rig.py``: the real rig: motor voltages, mixing, allocation, voltage-
driven model.

``spec()`` builds the :class:`~design.codegen.base.ModuleSpec` (cached); its source text and
the derive modules it imports are the file's input fingerprint.
"""

from __future__ import annotations

import sympy as sp

from design.codegen.base import FunctionSpec, ModuleSpec
from design.codegen.specs._common import _cached, _verify

__all__ = ["spec"]


@_cached
def _rig_spec() -> ModuleSpec:
    from derive import rig
    from derive.symbols import DISTURBANCES, INERTIAS, INPUTS, STATE

    model = rig.rig_model()
    A, B = rig.voltage_model()
    M = rig.mixing_matrix()
    alloc = rig.allocation()
    # The allocation must invert the mixing: M (V(tau) - V_bias 1) = tau.
    _verify("rig.allocate", list(M * (alloc - sp.ones(4, 1) * rig.V_bias) - sp.Matrix(INPUTS)))
    consts = (("kf", rig.K_f, "Thrust per motor volt K_f (N/V)."),
              ("kt", rig.K_t, "Yaw reaction torque per motor volt K_t (N m/V)."),
              ("arm", rig.arm, "Distance l from the pivot to each motor (m)."))
    coeffs = (("stiffness", rig.STIFFNESS, "Restoring stiffness k per axis (N m/rad)."),
              ("damping", rig.DAMPING, "Viscous damping c per axis (N m s/rad)."))
    inertia = ("inertia", INERTIAS, "Moments of inertia (I_x, I_y, I_z) (kg m^2).")
    volts = ("v", rig.VOLTAGES, "Motor voltages (V_F, V_B, V_R, V_L) (V).")
    rig_domain = {"kf": (0.05, 0.2), "kt": (0.002, 0.01), "arm": (0.1, 0.3),
                  "inertia": (0.02, 0.7), "stiffness": (0.0, 0.5), "damping": (0.0, 0.1),
                  "v": (0.0, 24.0), "x": (-1.0, 1.0), "d": (-0.5, 0.5), "tau": (-0.5, 0.5),
                  "v_bias": (0.0, 4.0)}
    funcs = (
        FunctionSpec(
            "motor_torques", (volts,) + consts, list(M * sp.Matrix(rig.VOLTAGES)),
            doc="Torques of the four motors, tau = M V: tau_x = l K_f (V_F - V_B), tau_y = "
                "l K_f (V_R - V_L), tau_z = K_t (V_R + V_L - V_F - V_B).",
            returns="(tau_x, tau_y, tau_z) (N m).",
            derived_from=("derive.rig.mixing_matrix",), domain=rig_domain,
        ),
        FunctionSpec(
            "allocate", (("tau", INPUTS, "Torque commands (tau_x, tau_y, tau_z) (N m)."),
                         ("v_bias", rig.V_bias, "Bias voltage added to every motor (V).")) + consts,
            list(alloc),
            doc="Motor voltages V = V_bias 1 + M^+ tau producing the torques tau (minimum-norm "
                "allocation, before the amplifier limits).",
            returns="(V_F, V_B, V_R, V_L) (V).",
            derived_from=("derive.rig.allocation",), domain=rig_domain,
        ),
        FunctionSpec(
            "rig_rhs", (("x", STATE, "State of Eq. 7 (rad, rad/s)."), volts,
                        ("d", DISTURBANCES, "Wind disturbance torques of Eq. 9 (N m)."),
                        inertia) + consts + coeffs,
            list(model.rhs),
            doc="Voltage-driven hover x' = f(x, V, d): Eq. 6 with tau = M V - k angle - c rate "
                "per axis (restoring moment and viscous damping of the rig).",
            returns="Time derivative of the state, in the order of Eq. 7.",
            derived_from=("derive.rig.rig_model",), domain=rig_domain,
        ),
        FunctionSpec(
            "voltage_model", (inertia,) + consts + coeffs,
            ([list(A.row(i)) for i in range(6)], [list(B.row(i)) for i in range(6)]),
            doc="Linearization at hover x' = A x + B (V - V_bias 1) of the voltage-driven rig "
                "(the model of Quanser's LQR when k = c = 0).",
            returns="(A, B): 6 x 6 and 6 x 4 nested lists, state order of Eq. 7, voltages "
                    "(F, B, R, L).",
            derived_from=("derive.rig.voltage_model",), domain=rig_domain,
        ),
    )
    return ModuleSpec(
        "rig",
        "The real rig: motor voltages (F, B, R, L), their mixing into torques, the allocation "
        "and the voltage-driven model with restoring moment and damping (beyond the paper).",
        funcs,
    )


#: The builder of this module spec (found through the registry or :mod:`design.codegen.table`).
spec = _rig_spec
