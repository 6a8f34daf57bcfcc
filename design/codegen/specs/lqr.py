"""Codegen spec of ``generated/lqr.py``: Quanser's baseline LQR on the voltage-driven rig model.

``spec()`` builds the :class:`~design.codegen.base.ModuleSpec` (cached); its source text and
the derive modules it imports are the file's input fingerprint.
"""

from __future__ import annotations

import sympy as sp

from design.codegen.base import FunctionSpec, ModuleSpec
from design.codegen.specs._common import _cached, _verify

__all__ = ["spec"]


@_cached
def _lqr_spec() -> ModuleSpec:
    from derive import rig

    K = sp.Matrix(4, 6, lambda i, j: sp.Symbol(f"K_{i}{j}", real=True))
    Kt = rig.lqr_torque_gain(K)
    # Row space: for K = M^+ G (any G), the allocation recovers K from M K.
    G = sp.Matrix(3, 6, lambda i, j: sp.Symbol(f"G_{i}{j}", real=True))
    Kr = rig.allocation_matrix() * G
    _verify("lqr.torque_gain", list(rig.allocation_matrix() * rig.lqr_torque_gain(Kr) - Kr))
    x1, x2, uc, k1, k2 = sp.symbols("x1 x2 uc k1 k2", real=True)
    consts = (("kf", rig.K_f, "Thrust per motor volt K_f (N/V)."),
              ("kt", rig.K_t, "Yaw reaction torque per motor volt K_t (N m/V)."),
              ("arm", rig.arm, "Distance l from the pivot to each motor (m)."))
    funcs = (
        FunctionSpec(
            "torque_gain", (("K", tuple(K), "Voltage gain K (4 x 6, row-major: rows F, B, R, L; "
                                            "columns the state of Eq. 7)."),) + consts,
            [list(Kt.row(i)) for i in range(3)],
            doc="Torque form K_tau = M K of the voltage feedback dV = -K (x - x_ref): the "
                "allocation of the rig recovers K exactly when K lies in the row space of M "
                "(every LQR gain with R = r I does).",
            returns="K_tau: 3 x 6 nested lists (rows tau_x, tau_y, tau_z).",
            derived_from=("derive.rig.lqr_torque_gain",),
            domain={"K": (-50.0, 50.0), "kf": (0.05, 0.2), "kt": (0.002, 0.01),
                    "arm": (0.1, 0.3)},
        ),
        FunctionSpec(
            "control", (("x1", x1, "Angle (rad)."), ("x2", x2, "Angular rate (rad/s)."),
                        ("uc", uc, "Set-point angle (rad)."), ("k1", k1, "Angle gain (N m/rad)."),
                        ("k2", k2, "Rate gain (N m s/rad).")),
            k1 * (uc - x1) - k2 * x2,
            doc="One axis of the LQR law in torque form, tau = -k1 (x1 - uc) - k2 x2 (the "
                "set-point enters as x_ref = (uc, 0)).",
            returns="tau: axis torque command (N m).",
            derived_from=("derive.rig.lqr_torque_gain",),
            domain={"x1": (-1.0, 1.0), "x2": (-1.0, 1.0), "uc": (-1.0, 1.0),
                    "k1": (0.0, 10.0), "k2": (0.0, 5.0)},
        ),
    )
    return ModuleSpec(
        "lqr",
        "Quanser's baseline controller: LQR on the voltage-driven rig model, in torque form "
        "(beyond the paper).",
        funcs,
    )


#: The builder of this module spec (found through the registry or :mod:`design.codegen.table`).
spec = _lqr_spec
