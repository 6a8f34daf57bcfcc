"""Full-state MRAC with disturbance rejection per axis (Section IV-E, V-E; Eq. 58-59; Table IV).

Per period: ``u = theta1 u_c - theta2 x1 - theta3 x2`` (Eq. 33), ``u_d = u - d_hat`` (Eq. 59),
``uf_next = alpha uf + (1 - alpha) u_d`` (the ZOH-sampled 45 Hz low-pass of Section V-E); the
applied torque is ``uf_next``, held over the period.  ``theta``, ``xm`` follow
:mod:`sim.controllers.mrac_fsf` and ``d_hat`` Eq. 58 (``form`` 'vector': ``gamma_d . [e1,
e2]``; 'btpe': ``gamma_d[0] B^T P e`` with ``B = [0, 1/inertia_used]``), advanced together by
one RK4 step with the measurement held; the base's ``robust`` law (``[mrac_dr]``'s own keys)
modifies ``theta'`` as in :mod:`sim.controllers.mrac_fsf` (with projection, ``theta1`` is clamped
after the step).  Logs ``y_m, e, theta1..3, inertia_hat, d_hat, u_mrac
(Eq. 33), u_d (Eq. 59)`` and the regressor ``regressor1..3`` of Eq. 39.
"""

from __future__ import annotations

from generated import mrac_dr as _gdr
from sim.controllers import mrac_fsf as _fsf
from sim.controllers._base import AxisLaw, AxisStep, sampled_step

__all__ = ["OPTIONS", "MEASUREMENTS", "FIGURES", "FORMS", "axis_law", "initial_state"]

OPTIONS = {"adapt": True}
MEASUREMENTS = ("angle", "rate")
FIGURES = (("tracking", ("pitch", "yaw")), ("error", ("pitch", "yaw")),
           ("dhat", ("pitch", "yaw")), ("input", ("pitch", "yaw")),
           ("inertia", ("pitch", "yaw")))
FORMS = ("vector", "btpe")


def axis_law(d, *, adapt: bool = True) -> AxisStep:
    """The discrete law of one axis for design ``d`` (an MRACDisturbanceDesign)."""
    if d.form not in FORMS:
        raise ValueError(f"form: must be one of {', '.join(map(repr, FORMS))}, got {d.form!r}")
    b = d.base
    th_xm_rhs, out, lg, inertia_used = _fsf.pieces(b, adapt=adapt)
    p12, p22 = b.P[0][1], b.P[1][1]
    project = _fsf.projector(b) if adapt else None

    def rhs(z, m, uc, u):
        th, xm = z[0:3], z[3:5]
        e = [m["angle"] - xm[0], m["rate"] - xm[1]]
        if d.form == "vector":
            dh_dot = _gdr.disturbance_rhs(e, d.gamma_d)
        else:
            dh_dot = _gdr.disturbance_rhs_btpe(e, p12, p22, inertia_used(th), d.gamma_d[0])
        return th_xm_rhs(th, xm, m, uc) + [dh_dot]

    inner = sampled_step(AxisLaw(state_names=("theta1", "theta2", "theta3", "xm1", "xm2",
                                              "d_hat"),
                                 rhs=rhs, output=lambda z, m, uc: 0.0,
                                 logs=lambda z, m, uc: {}), d.dt)

    def step(z, m, uc):
        theta, xm, d_hat, uf = z[0:3], z[3:5], z[5], z[6]
        u_mrac = out(theta, m, uc)                          # Eq. 33
        u_d = _gdr.applied_input(u_mrac, d_hat)             # Eq. 59
        uf_next = _gdr.lowpass_step(uf, u_d, d.alpha)       # 45 Hz low-pass (Section V-E)
        zc_next, _, _ = inner.step(z[0:6], m, uc)
        if project is not None:                             # robust = 'projection'
            zc_next = [project(zc_next[0])] + list(zc_next[1:])
        logs = dict(lg(theta, xm, m))
        logs.update({"d_hat": d_hat, "u_mrac": u_mrac, "u_d": u_d})
        logs.update(_fsf.regressor_logs(m, uc))
        return list(zc_next) + [uf_next], uf_next, logs

    return AxisStep(("theta1", "theta2", "theta3", "xm1", "xm2", "d_hat", "u_filtered"), step)


def initial_state(d, angle: float, rate: float) -> tuple:
    """``theta0``, the reference model at the plant's initial state, ``d0`` and a filter at 0."""
    return tuple(d.base.theta0) + (angle, rate, d.d0, 0.0)
