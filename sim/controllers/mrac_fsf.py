"""Full-state MRAC per axis (Section IV-C, Eq. 32-43; Table II), sampled at 2 kHz.

State per axis ``[theta1, theta2, theta3, xm1, xm2]``: ``theta'`` by the adaptation law of
Eq. 43 (Psi of Eq. 39 with the inertia chosen by ``psi``), ``xm' = Am xm + Bm u_c`` (Eq. 32),
``u = theta1 u_c - theta2 x1 - theta3 x2`` (Eq. 33).  ``theta(0) = d.theta0``, ``xm(0)`` = the
plant's initial angle and rate.  Logs ``y_m, e, theta1..3, inertia_hat (= theta1 / bm0)``.
"""

from __future__ import annotations

from generated import mrac_fsf as _gfsf
from sim.controllers._base import AxisLaw

__all__ = ["OPTIONS", "MEASUREMENTS", "FIGURES", "PSI_MODES", "axis_law", "initial_state",
           "pieces"]

#: ``adapt=False`` freezes theta (``theta' = 0``).
OPTIONS = {"adapt": True}
MEASUREMENTS = ("angle", "rate")
FIGURES = (("tracking", ("pitch", "yaw")), ("error", ("pitch", "yaw")),
           ("input", ("pitch", "yaw")), ("inertia", ("pitch", "yaw")))
#: How Psi (Eq. 39) replaces the unknown 1/I: the estimate theta1/bm0, 1 (absorbed into
#: Gamma), or the true inertia (oracle tests).
PSI_MODES = ("estimate", "absorbed", "true")


def pieces(d, *, adapt: bool = True):
    """``(theta_xm_rhs, output, logs, inertia_used)`` of the law of design ``d``.

    Shared with :mod:`sim.controllers.mrac_dr`, which adds the disturbance estimate.
    """
    if d.psi not in PSI_MODES:
        raise ValueError(f"psi: must be one of {', '.join(map(repr, PSI_MODES))}, got {d.psi!r}")
    p = (d.P[0][0], d.P[0][1], d.P[1][1])
    gamma = tuple(d.Gamma)

    def inertia_used(theta):
        if d.psi == "estimate":
            return _gfsf.inertia_estimate(theta[0], d.bm0)
        if d.psi == "absorbed":
            return 1.0
        return d.inertia

    def theta_xm_rhs(theta, xm, meas, uc):
        x = [meas["angle"], meas["rate"]]
        if adapt:
            th_dot = list(_gfsf.adaptation_rhs(theta, x, xm, uc, p, gamma, inertia_used(theta)))
        else:
            th_dot = [0.0, 0.0, 0.0]
        return th_dot + list(_gfsf.reference_model_rhs(xm, uc, d.bm0, d.am1, d.am2))

    def output(theta, meas, uc):
        return _gfsf.control(theta, [meas["angle"], meas["rate"]], uc)

    def logs(theta, xm, meas):
        return {"y_m": xm[0], "e": meas["angle"] - xm[0], "theta1": theta[0],
                "theta2": theta[1], "theta3": theta[2],
                "inertia_hat": _gfsf.inertia_estimate(theta[0], d.bm0)}

    return theta_xm_rhs, output, logs, inertia_used


def axis_law(d, *, adapt: bool = True) -> AxisLaw:
    """The continuous law of one axis for design ``d`` (an MRACFullStateDesign)."""
    th_xm_rhs, out, lg, _ = pieces(d, adapt=adapt)
    return AxisLaw(state_names=("theta1", "theta2", "theta3", "xm1", "xm2"),
                   rhs=lambda z, m, uc, u: th_xm_rhs(z[:3], z[3:5], m, uc),
                   output=lambda z, m, uc: out(z[:3], m, uc),
                   logs=lambda z, m, uc: lg(z[:3], z[3:5], m))


def initial_state(d, angle: float, rate: float) -> tuple:
    """``theta0`` and the reference model at the plant's initial angle and rate."""
    return tuple(d.theta0) + (angle, rate)
