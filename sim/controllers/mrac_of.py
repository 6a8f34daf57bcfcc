"""Output-feedback MRAC with augmented error per axis (Section IV-D, Eq. 46-57; Table III).

State per axis (17): filters ``wu, wy, wuc`` of ``1/P``, ``P = (s + a0) Am`` (Eq. 51) driven by
``u``, ``y`` and ``u_c``; reference model ``xm`` (Eq. 46); ``b0_hat``; ``theta = [r1', s0, s1,
t0, t1]`` (Eq. 54).  ``u = -theta^T P1 phi`` (Eq. 54); ``eta, eps`` (Eq. 53, 55);
``b0_hat' = -gamma1 eta eps``, ``theta' = gamma2 phi eps`` (Eq. 56-57).  Only the angle is
measured.  Logs ``y_m, e, b0_hat, theta1..theta5, inertia_hat (= 1/b0_hat), eta, eps``.

``d.robust`` modifies the six rates ``[b0_hat', theta']`` as the full-state MRAC's
(:func:`sim.controllers.mrac_fsf.robust_rates`, ``|e| = |eps|``, priors ``b0_initial`` and
``theta0``, gains ``gamma1``, ``gamma2``); the projection bounds ``b0_hat`` (clamped after each
step too).

``d.saturation = 'applied'`` (:mod:`derive.saturation`) drives the filter of ``u`` with the
torque the actuator reports it applied over the last plant step (measurement ``'applied'``):
the regressor, the augmented error and the ``R`` part of Eq. 54 then see what the motors did,
so the identity behind Eq. 55-57 holds in saturation and the law's own filter cannot wind up.
"""

from __future__ import annotations

from types import SimpleNamespace

from generated import mrac_of as _gof
from sim.controllers._base import (AxisLaw, AxisStep, InitialEstimate, Tunable,
                                   sampled_step)
from sim.controllers.mrac_fsf import ROBUST_LAWS, projector, robust_rates

__all__ = ["OPTIONS", "MEASUREMENTS", "FIGURES", "TUNABLE", "INITIAL_ESTIMATE", "STATE_NAMES",
           "axis_law", "initial_state", "reads_applied"]

OPTIONS: dict = {}
MEASUREMENTS = ("angle",)
FIGURES = (("tracking", ("pitch", "yaw")), ("error", ("pitch", "yaw")),
           ("input", ("pitch", "yaw")), ("inertia", ("pitch", "yaw")))
#: ``hover-design tune``: the adaptation gains gamma1, gamma2 (Eq. 55-57).
TUNABLE = {"gamma1": Tunable("mrac_of.gamma1"), "gamma2": Tunable("mrac_of.gamma2")}
#: Monte Carlo: the initial inertia guess that sets theta(0) and b0_hat(0).
INITIAL_ESTIMATE = InitialEstimate("mrac_of.initial_inertia")
STATE_NAMES = ("wu0", "wu1", "wu2", "wy0", "wy1", "wy2", "wuc0", "wuc1", "wuc2", "xm1", "xm2",
               "b0_hat", "theta1", "theta2", "theta3", "theta4", "theta5")


def _parts(z):
    return z[0:3], z[3:6], z[6:9], z[9:11], z[11], z[12:17]


def _robust_view(d):
    """``d``'s robust settings in the form of :func:`robust_rates` (parameters [b0_hat, theta])."""
    return SimpleNamespace(robust=d.robust, sigma=d.sigma, nu=d.nu, deadzone=d.deadzone,
                           theta1_bounds=d.b0_bounds, theta0=(d.b0_initial,) + tuple(d.theta0),
                           Gamma=(d.gamma1,) + (d.gamma2,) * 5)


def reads_applied(d) -> bool:
    """Whether the law of ``d`` reads the applied input (``saturation = 'applied'``)."""
    return getattr(d, "saturation", "none") == "applied"


def axis_law(d) -> AxisLaw | AxisStep:
    """The law of one axis for design ``d`` (an MRACOutputDesign).

    A continuous :class:`AxisLaw`; with a projection the sampled :class:`AxisStep` that clamps
    ``b0_hat`` after each step.
    """
    if d.robust not in ROBUST_LAWS:
        raise ValueError(f"robust: must be one of {', '.join(map(repr, ROBUST_LAWS))}, got "
                         f"{d.robust!r}")
    a0, zeta, wn, gain = d.a0, d.zeta, d.wn, d.gain
    view = _robust_view(d)
    applied = reads_applied(d)

    def m_applied(meas, u):
        """The input driving the filter of ``u``: the applied one (``'applied'``) or ``u``."""
        return meas["applied"] if applied else u

    def rhs(z, meas, uc, u):
        wu, wy, wuc, xm, b0h, th = _parts(z)
        y = meas["angle"]
        eta, eps = _gof.augmented_error(th, b0h, wu, wy, wuc, y, xm[0], a0, gain)
        phi = _gof.regressor(wu, wy, wuc, gain)
        rates = list(_gof.adaptation_rhs(th, b0h, phi, eta, eps, d.gamma1, d.gamma2))
        if d.robust != "none":
            rates = robust_rates(view, rates, [b0h] + list(th), [eps])
        u_in = m_applied(meas, u)
        return (list(_gof.filter_rhs(wu, u_in, a0, zeta, wn))
                + list(_gof.filter_rhs(wy, y, a0, zeta, wn))
                + list(_gof.filter_rhs(wuc, uc, a0, zeta, wn))
                + list(_gof.reference_model_rhs(xm, uc, zeta, wn))
                + rates)

    def output(z, meas, uc):
        wu, wy, wuc, _, _, th = _parts(z)
        return _gof.control(th, wu, wy, wuc, meas["angle"], uc, a0, zeta, wn, gain)

    def logs(z, meas, uc):
        wu, wy, wuc, xm, b0h, th = _parts(z)
        eta, eps = _gof.augmented_error(th, b0h, wu, wy, wuc, meas["angle"], xm[0], a0, gain)
        out = {"y_m": xm[0], "e": meas["angle"] - xm[0], "b0_hat": b0h}
        out.update({f"theta{k + 1}": th[k] for k in range(5)})
        out.update({"inertia_hat": 1 / b0h, "eta": eta, "eps": eps})
        # the regressor [eta, phi] of [b0_hat, theta]'s laws (Eq. 56-57), whose excitation
        # sim.output.excitation measures
        phi = [eta] + list(_gof.regressor(wu, wy, wuc, gain))
        out.update({f"regressor{k + 1}": v for k, v in enumerate(phi)})
        return out

    law = AxisLaw(state_names=STATE_NAMES, rhs=rhs, output=output, logs=logs)
    project = projector(view)
    if project is None:
        return law
    inner = sampled_step(law, d.dt)
    k = STATE_NAMES.index("b0_hat")

    def step(z, m, uc):
        z_next, u, lg = inner.step(z, m, uc)
        z_next = list(z_next)
        z_next[k] = project(z_next[k])
        return z_next, u, lg

    return AxisStep(STATE_NAMES, step)


def initial_state(d, angle: float, rate: float) -> tuple:
    """Filters at rest, the reference model at the initial state, ``b0_initial``, ``theta0``."""
    return (0.0,) * 9 + (angle, rate, d.b0_initial) + tuple(d.theta0)
