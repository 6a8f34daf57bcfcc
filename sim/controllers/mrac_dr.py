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

import casadi as ca

from generated import mrac_dr as _gdr
from generated import robust_adaptation as _gra
from sim.controllers import mrac_fsf as _fsf
from sim.controllers._base import (AxisLaw, AxisStep, InitialEstimate, Tunable,
                                   sampled_step)

__all__ = ["OPTIONS", "MEASUREMENTS", "FIGURES", "TUNABLE", "INITIAL_ESTIMATE", "FORMS",
           "axis_law", "initial_state", "reads_applied"]

OPTIONS = {"adapt": True}
MEASUREMENTS = ("angle", "rate")
FIGURES = (("tracking", ("pitch", "yaw")), ("error", ("pitch", "yaw")),
           ("dhat", ("pitch", "yaw")), ("input", ("pitch", "yaw")),
           ("inertia", ("pitch", "yaw")))
#: ``hover-design tune``: the disturbance-estimate gains gamma_d (Eq. 58).
TUNABLE = {"gamma_d": Tunable("mrac_dr.gamma_d")}
#: Monte Carlo: the initial inertia guess of the full-state base (built on ``[mrac_fsf]``).
INITIAL_ESTIMATE = InitialEstimate("mrac_fsf.initial_inertia")
FORMS = ("vector", "btpe")


def reads_applied(d) -> bool:
    """Whether the law of ``d`` reads the applied input (the base's ``saturation = 'hedge'``)."""
    return _fsf.reads_applied(d.base)


def axis_law(d, *, adapt: bool = True) -> AxisStep:
    """The discrete law of one axis for design ``d`` (an MRACDisturbanceDesign).

    With ``d.base.saturation = 'hedge'`` the state gains the hedged model ``xh`` (after
    ``d_hat``): ``theta`` and ``d_hat`` adapt on ``x - xh``, ``xh`` is driven by the deficit
    ``u_applied - u_cmd`` the actuator reports (measurement ``'deficit'``); with ``d.d_bounded`` ``d_hat`` is projected onto
    ``d.d_bounds`` (the rate on the boundary and the value after the step).
    """
    if d.form not in FORMS:
        raise ValueError(f"form: must be one of {', '.join(map(repr, FORMS))}, got {d.form!r}")
    b = d.base
    hedge = reads_applied(d)
    th_xm_rhs, out, lg, inertia_used = _fsf.pieces(b, adapt=adapt)
    p12, p22 = b.P[0][1], b.P[1][1]
    project = _fsf.projector(b) if adapt else None
    lo, hi = d.d_bounds
    nc = 8 if hedge else 6                   # continuous states: theta, xm, d_hat (, xh)

    def rhs(z, m, uc, u):
        th, xm, d_hat = z[0:3], z[3:5], z[5]
        xh = z[6:8] if hedge else None
        xa = xm if xh is None else xh
        e = [m["angle"] - xa[0], m["rate"] - xa[1]]
        if d.form == "vector":
            dh_dot = _gdr.disturbance_rhs(e, d.gamma_d)
        else:
            dh_dot = _gdr.disturbance_rhs_btpe(e, p12, p22, inertia_used(th), d.gamma_d[0])
        if d.d_bounded:
            g, outward = _gra.projection_condition(d_hat, dh_dot, lo, hi)
            dh_dot = _gra.projected_rate(dh_dot, ca.if_else(ca.logic_and(g >= 0, outward > 0),
                                                            1.0, 0.0))
        rates = th_xm_rhs(th, xm, m, uc, xh) + [dh_dot]
        if hedge:
            rates += _fsf.hedged_model_rhs(b, xh, uc, th, m["deficit"])
        return rates

    names = ("theta1", "theta2", "theta3", "xm1", "xm2", "d_hat") + \
        (("xh1", "xh2") if hedge else ())
    inner = sampled_step(AxisLaw(state_names=names, rhs=rhs, output=lambda z, m, uc: 0.0,
                                 logs=lambda z, m, uc: {}), d.dt)
    k_uf = nc  # index of u_filtered in the state

    def step(z, m, uc):
        theta, xm, d_hat, uf = z[0:3], z[3:5], z[5], z[k_uf]
        u_mrac = out(theta, m, uc)                          # Eq. 33
        u_d = _gdr.applied_input(u_mrac, d_hat)             # Eq. 59
        uf_next = _gdr.lowpass_step(uf, u_d, d.alpha)       # 45 Hz low-pass (Section V-E)
        zc_next = list(inner.step(list(z[0:nc]), m, uc)[0])
        if project is not None:                             # robust = 'projection'
            zc_next[0:3] = _fsf.project_theta(b, zc_next[0:3])
        if d.d_bounded:
            zc_next[5] = _gra.discrete_projection(zc_next[5], lo, hi,
                                                  ca.if_else(zc_next[5] < lo, 1.0, 0.0),
                                                  ca.if_else(zc_next[5] > hi, 1.0, 0.0))
        logs = dict(lg(theta, xm, m))
        logs.update({"d_hat": d_hat, "u_mrac": u_mrac, "u_d": u_d})
        logs.update(_fsf.regressor_logs(m, uc))
        if hedge:
            logs.update({"y_h": z[6], "deficit": m["deficit"]})
        return zc_next + [uf_next], uf_next, logs

    state = ("theta1", "theta2", "theta3", "xm1", "xm2", "d_hat") + \
        (("xh1", "xh2") if hedge else ()) + ("u_filtered",)
    return AxisStep(state, step)


def initial_state(d, angle: float, rate: float) -> tuple:
    """``theta0``, the reference model at the plant's initial state, ``d0`` (the hedged model
    there too) and a filter at 0."""
    hedged = (angle, rate) if reads_applied(d) else ()
    return tuple(d.base.theta0) + (angle, rate, d.d0) + hedged + (0.0,)
