"""Codegen spec of the PD controller: ``gains(inertia, zeta, wn)`` and ``control(...)``."""

from design.codegen import FunctionSpec, ModuleSpec
from design.codegen.specs._common import _cached

__all__ = ["spec"]


@_cached
def spec() -> ModuleSpec:
    """The emitted module ``pd`` (its name is the generated file's stem)."""
    from tests.extra_pd.derive_pd import pd_law

    d = pd_law()
    return ModuleSpec("pd", "PD on the angle error of one decoupled axis (a controller added at "
                            "run time).", (
        FunctionSpec(
            "gains", (("inertia", d.inertia, "Design inertia of the axis (kg m^2)."),
                      ("zeta", d.zeta, "Desired damping ratio."),
                      ("wn", d.wn, "Desired natural frequency (rad/s).")),
            list(d.gains),
            doc="Gains placing I s^2 + kd s + kp at I (s^2 + 2 zeta wn s + wn^2).",
            returns="(kp, kd).",
            derived_from=("tests.extra_pd.derive_pd.pd_law",)),
        FunctionSpec(
            "control", (("angle", d.angle, "Angle (rad)."), ("rate", d.rate, "Rate (rad/s)."),
                        ("uc", d.uc, "Command angle (rad)."), ("kp", d.kp, "Angle gain."),
                        ("kd", d.kd, "Rate gain.")),
            d.u,
            doc="PD law u = kp (uc - angle) - kd rate.",
            returns="u: axis torque (N m).",
            derived_from=("tests.extra_pd.derive_pd.pd_law",)),
    ))
