"""Full-state MRAC per axis (Section IV-C, Eq. 32-43; Table II), sampled at 2 kHz.

State per axis ``[theta1, theta2, theta3, xm1, xm2]``: ``theta'`` by the adaptation law of
Eq. 43 (Psi of Eq. 39 with the inertia chosen by ``psi``), ``xm' = Am xm + Bm u_c`` (Eq. 32),
``u = theta1 u_c - theta2 x1 - theta3 x2`` (Eq. 33).  ``theta(0) = d.theta0``, ``xm(0)`` = the
plant's initial angle and rate.  Logs ``y_m, e, theta1..3, inertia_hat (= theta1 / bm0)`` and
the regressor ``regressor1..3 = [u_c, -x1, -x2]``.

``d.robust`` modifies Eq. 43 per parameter with the laws of :mod:`generated.robust_adaptation`
(derived in :mod:`derive.robust_adaptation`; Ioannou & Sun 1996, ch. 8): ``'sigma'`` and
``'emod'`` add the leakage towards ``theta(0)`` (``|e| = sqrt(e1^2 + e2^2)``), ``'deadzone'``
stops adapting while ``|e| <= d.deadzone``, ``'projection'`` removes ``theta1``'s rate on the
boundary of ``d.theta1_bounds`` when it points out (continuous projection, in every RK4 stage)
and clamps ``theta1`` after each step (the discrete projection), so ``I_hat = theta1 / bm0``
stays in ``[inertia_min, inertia_max]``; ``'<law>+projection'`` projects the modified rate.  ``'none'`` is the paper's law, evaluated exactly as
before.  The indicators (``chi``) are CasADi ``if_else`` of the emitted conditions.

``d.saturation = 'hedge'`` (:mod:`derive.saturation`) adds pseudo-control hedging: a second,
hedged reference model ``xh`` driven also by the deficit ``u_applied - u_cmd`` the actuator
reports (measurement ``'deficit'``), ``theta`` adapting on ``x - xh``; the logged ``y_m``,
``e`` stay those of the plain model (Eq. 32).
"""

from __future__ import annotations

import casadi as ca

from generated import mrac_fsf as _gfsf
from generated import robust_adaptation as _gra
from generated import saturation as _gsat
from sim.controllers._base import (AxisLaw, AxisStep, InitialEstimate, Tunable,
                                   sampled_step)

__all__ = ["OPTIONS", "MEASUREMENTS", "FIGURES", "TUNABLE", "INITIAL_ESTIMATE", "PSI_MODES",
           "ROBUST_LAWS", "axis_law", "initial_state", "pieces", "robust_rates", "projector",
           "project_theta", "reads_applied", "hedged_model_rhs", "regressor_logs"]

#: ``adapt=False`` freezes theta (``theta' = 0``).
OPTIONS = {"adapt": True}
MEASUREMENTS = ("angle", "rate")
FIGURES = (("tracking", ("pitch", "yaw")), ("error", ("pitch", "yaw")),
           ("input", ("pitch", "yaw")), ("inertia", ("pitch", "yaw")))
#: ``hover-design tune``: Gamma = gamma I_3 (Eq. 43), one gain per axis.
TUNABLE = {"Gamma": Tunable("mrac_fsf.gamma", tie=True)}
#: Monte Carlo: the initial inertia guess I0 that sets theta(0) by Eq. 36.
INITIAL_ESTIMATE = InitialEstimate("mrac_fsf.initial_inertia")
#: How Psi (Eq. 39) replaces the unknown 1/I: the estimate theta1/bm0, 1 (absorbed into
#: Gamma), or the true inertia (oracle tests).
PSI_MODES = ("estimate", "absorbed", "true")
#: Robust modifications of Eq. 43 (``design.designs.mrac_fsf.ROBUST_LAWS``).
ROBUST_LAWS = ("none", "projection", "sigma", "emod", "deadzone", "sigma+projection",
               "emod+projection", "deadzone+projection")


def reads_applied(d) -> bool:
    """Whether the law of ``d`` reads the applied input (``saturation = 'hedge'``)."""
    return getattr(d, "saturation", "none") == "hedge"


def hedged_model_rhs(d, xh, uc, theta, delta) -> list:
    """The hedged reference model ``xh' = Am xh + Bm u_c + [0, delta / I_hat]``
    (:func:`generated.saturation.hedged_reference_model_rhs`), ``I_hat = theta1 / bm0``."""
    i_hat = _gfsf.inertia_estimate(theta[0], d.bm0)
    return list(_gsat.hedged_reference_model_rhs(xh, uc, d.bm0, d.am1, d.am2, delta, i_hat))


def _indicator(cond):
    return ca.if_else(cond, 1.0, 0.0)


def robust_rates(d, rates, theta, e, *, bounded: int = 0) -> list:
    """``rates`` (the nominal law's, one per parameter) modified by ``d.robust``.

    Parameters
    ----------
    d : design with ``robust, sigma, nu, deadzone, theta1_bounds, theta0, Gamma``
        (``MRACFullStateDesign``; the output-feedback MRAC passes an adapter).
    rates, theta : list
        Nominal rates ``Gamma y`` and the current estimates.
    e : list
        The tracking error whose size drives e-modification and the dead zone.
    bounded : int
        Index of the projected parameter.
    """
    if d.robust == "none":
        return list(rates)
    if d.robust not in ROBUST_LAWS:
        raise ValueError(f"robust: must be one of {', '.join(map(repr, ROBUST_LAWS))}, got "
                         f"{d.robust!r}")
    law, _, proj = d.robust.partition("+")
    gamma, prior = tuple(d.Gamma), tuple(d.theta0)
    out = list(rates)
    if law == "sigma":
        out = [_gra.sigma_modification(r, th, tb, g, d.sigma)
               for r, th, tb, g in zip(out, theta, prior, gamma, strict=True)]
    elif law in ("emod", "deadzone"):
        e_sq = _gra.error_norm_squared(e) if len(e) == 2 else e[0] * e[0]
        if law == "emod":
            e_norm = ca.sqrt(e_sq)
            out = [_gra.e_modification(r, th, tb, g, d.nu, e_norm)
                   for r, th, tb, g in zip(out, theta, prior, gamma, strict=True)]
        else:
            chi = _indicator(e_sq > d.deadzone * d.deadzone)
            out = [_gra.dead_zone(r, chi) for r in out]
    if "projection" in (law, proj):  # projection last: it bounds the modified rate
        boxes = [(bounded, d.theta1_bounds)]
        if getattr(d, "project_gains", False):
            boxes += [(1, d.gain_bounds[0]), (2, d.gain_bounds[1])]
        for k, (lo, hi) in boxes:
            g, outward = _gra.projection_condition(theta[k], out[k], lo, hi)
            chi = _indicator(ca.logic_and(g >= 0, outward > 0))
            out[k] = _gra.projected_rate(out[k], chi)
    return out


def _clamp(v, lo, hi):
    return _gra.discrete_projection(v, lo, hi, _indicator(v < lo), _indicator(v > hi))


def projector(d):
    """``v -> v`` clamped to ``d.theta1_bounds`` (the discrete projection), or None."""
    if "projection" not in d.robust:
        return None
    lo, hi = d.theta1_bounds

    def project(v):
        return _clamp(v, lo, hi)

    return project


def project_theta(d, theta: list) -> list:
    """``theta`` after the discrete projection of ``d`` (``theta1``; with ``project_gains``
    also ``theta2, theta3`` onto ``d.gain_bounds``); unchanged without a projection law."""
    if "projection" not in d.robust:
        return list(theta)
    out = [_clamp(theta[0], *d.theta1_bounds)] + list(theta[1:])
    if getattr(d, "project_gains", False):
        out[1] = _clamp(out[1], *d.gain_bounds[0])
        out[2] = _clamp(out[2], *d.gain_bounds[1])
    return out


def pieces(d, *, adapt: bool = True):
    """``(theta_xm_rhs, output, logs, inertia_used)`` of the law of design ``d``.

    Shared with :mod:`sim.controllers.mrac_dr`, which adds the disturbance estimate.
    """
    if d.psi not in PSI_MODES:
        raise ValueError(f"psi: must be one of {', '.join(map(repr, PSI_MODES))}, got {d.psi!r}")
    if d.robust not in ROBUST_LAWS:
        raise ValueError(f"robust: must be one of {', '.join(map(repr, ROBUST_LAWS))}, got "
                         f"{d.robust!r}")
    p = (d.P[0][0], d.P[0][1], d.P[1][1])
    gamma = tuple(d.Gamma)

    def inertia_used(theta):
        if d.psi == "estimate":
            return _gfsf.inertia_estimate(theta[0], d.bm0)
        if d.psi == "absorbed":
            return 1.0
        return d.inertia

    def theta_xm_rhs(theta, xm, meas, uc, xh=None):
        """``theta'`` (adapting on the error to ``xh``, the hedged model, when given) and
        ``xm'`` (the plain reference model of Eq. 32)."""
        x = [meas["angle"], meas["rate"]]
        xa = xm if xh is None else xh
        if adapt:
            th_dot = list(_gfsf.adaptation_rhs(theta, x, xa, uc, p, gamma, inertia_used(theta)))
            if d.robust != "none":
                th_dot = robust_rates(d, th_dot, theta, [x[0] - xa[0], x[1] - xa[1]])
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


def regressor_logs(meas, uc) -> dict:
    """The regressor ``omega = [u_c, -x1, -x2]`` of Eq. 39 (``Psi = b omega^T``) as logs
    ``regressor1..3`` (its excitation is measured by :mod:`sim.output.excitation`)."""
    return {"regressor1": uc, "regressor2": -meas["angle"], "regressor3": -meas["rate"]}


def _hedged_axis_law(d, adapt: bool) -> AxisStep:
    """``saturation = 'hedge'``: state ``[theta1..3, xm1, xm2, xh1, xh2]``.

    ``xm`` is the plain reference model (Eq. 32, logged as ``y_m``; ``e = angle - y_m``, so
    the logs judge tracking against the model the user asked for); ``xh`` the hedged model
    driven also by the deficit ``delta = u_applied - u_cmd`` the actuator reports (measurement
    ``'deficit'``: what the amplifier's clip took off the command it applies now), on whose
    error Eq. 43 adapts.
    """
    th_xm_rhs, out, lg, _ = pieces(d, adapt=adapt)

    def rhs(z, m, uc, u):
        theta, xm, xh = z[0:3], z[3:5], z[5:7]
        return (th_xm_rhs(theta, xm, m, uc, xh)
                + hedged_model_rhs(d, xh, uc, theta, m["deficit"]))

    def logs(z, m, uc):
        out_logs = dict(lg(z[0:3], z[3:5], m))
        out_logs.update({"y_h": z[5], "deficit": m["deficit"]})
        out_logs.update(regressor_logs(m, uc))
        return out_logs

    names = ("theta1", "theta2", "theta3", "xm1", "xm2", "xh1", "xh2")
    inner = sampled_step(AxisLaw(state_names=names, rhs=rhs,
                                 output=lambda z, m, uc: out(z[:3], m, uc), logs=logs), d.dt)

    def step(z, m, uc):
        z_next, u, lgs = inner.step(z, m, uc)
        z_next = list(z_next)
        if adapt:
            z_next[0:3] = project_theta(d, z_next[0:3])
        return z_next, u, lgs

    return AxisStep(names, step)


def axis_law(d, *, adapt: bool = True) -> AxisLaw | AxisStep:
    """The law of one axis for design ``d`` (an MRACFullStateDesign).

    A continuous :class:`AxisLaw`; with ``robust = 'projection'`` (and adaptation on) the
    sampled :class:`AxisStep` that clamps ``theta1`` after each step; with ``saturation =
    'hedge'`` the hedged law (:func:`_hedged_axis_law`).
    """
    if getattr(d, "saturation", "none") not in ("none", "hedge"):
        raise ValueError(f"saturation: must be 'none' or 'hedge', got {d.saturation!r}")
    if reads_applied(d):
        return _hedged_axis_law(d, adapt)
    th_xm_rhs, out, lg, _ = pieces(d, adapt=adapt)
    law = AxisLaw(state_names=("theta1", "theta2", "theta3", "xm1", "xm2"),
                  rhs=lambda z, m, uc, u: th_xm_rhs(z[:3], z[3:5], m, uc),
                  output=lambda z, m, uc: out(z[:3], m, uc),
                  logs=lambda z, m, uc: {**lg(z[:3], z[3:5], m), **regressor_logs(m, uc)})
    project = projector(d) if adapt else None
    if project is None:
        return law
    inner = sampled_step(law, d.dt)

    def step(z, m, uc):
        z_next, u, logs = inner.step(z, m, uc)
        return project_theta(d, z_next[0:3]) + list(z_next[3:]), u, logs

    return AxisStep(law.state_names, step)


def initial_state(d, angle: float, rate: float) -> tuple:
    """``theta0`` and the reference model at the plant's initial angle and rate (with the
    hedge: the hedged model there too)."""
    if reads_applied(d):
        return tuple(d.theta0) + (angle, rate, angle, rate)
    return tuple(d.theta0) + (angle, rate)
