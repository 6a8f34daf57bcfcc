"""Indirect self-tuning regulator per axis (Section IV-B, V-B; Eq. 20-29, 60-62).

Every sample ``k`` (period ``h``): ``y = angle``; ``phi = [-y1, -y2, u1, u2]`` (Eq. 61 with its
minus signs); RLS with forgetting (Eq. 62, ``P(0) = p0 I``); RST from the current estimates
('cancel': Eq. 26-27, a controller pole at ``q = -b1/b0 ~ -1``; 'nocancel': ``A0 = q -
observer_pole``, ``T = beta A0``); ``u = (T uc - S y) / R`` (Eq. 24); the discrete reference
model ``Am ym = Bm uc`` (``Bm = c0 q + c1``).  Logs ``y_m, e (sampled), a1, a2, b0, b1, eps,
inertia_hat (= b0_unit / b0_hat, via Eq. 20-21), r1, s0, s1, t0, t1, p_trace`` (``tr P``
after the update).

``d.robust`` guards the updated covariance with :mod:`generated.robust_adaptation`:
``'trace'`` scales ``P`` back to ``tr P = trace_max`` when it exceeds it, ``'reset'`` sets ``P =
p0 I`` when ``tr P < trace_min`` (Goodwin & Sin 1984); ``'none'`` is Eq. 62 as is.

``d.saturation = 'applied'`` (:mod:`derive.saturation`): ``u(k-1)`` in the regressor and in
the ``R`` part of the law is the torque the actuator reports it applied at the end of the last
period (measurement ``'applied'``; the state slot ``u1`` then holds the last command, ``u2``
the last applied input), so the RLS is unbiased in saturation and the RST cannot wind up
(:func:`generated.saturation.rst_anti_windup`); the RLS forgets only while ``phi^T P phi >=
d.info_threshold`` and ``b0_hat`` is projected onto ``d.b0_bounds``.
"""

from __future__ import annotations

import casadi as ca

from generated import istr as _gistr
from generated import robust_adaptation as _gra
from generated import saturation as _gsat
from sim.controllers._base import AxisStep, InitialEstimate, Tunable

__all__ = ["OPTIONS", "MEASUREMENTS", "FIGURES", "TUNABLE", "INITIAL_ESTIMATE", "STATE_NAMES",
           "axis_law", "initial_state", "reads_applied"]

OPTIONS: dict = {}
MEASUREMENTS = ("angle",)
_ALL = ("pitch", "roll", "yaw")
FIGURES = (("tracking", _ALL), ("str_estimates", _ALL), ("eps", ("pitch",)), ("input", _ALL))
#: ``hover-design tune``: the RLS forgetting factor, one for all axes (a scalar in the file).
TUNABLE = {"forgetting": Tunable("istr.forgetting", shared=True, bounds=(0.5, 1.0))}
#: Monte Carlo: theta(0) = [a1, a2, b0, b1]; b0, b1 scale as h^2 / I (Eq. 60-62).
INITIAL_ESTIMATE = InitialEstimate("istr.theta0", powers=(0, 0, -1, -1))
STATE_NAMES = ("a1", "a2", "b0", "b1", "p00", "p01", "p02", "p03", "p11", "p12", "p13",
               "p22", "p23", "p33", "y1", "y2", "u1", "u2", "uc1", "uc2", "ym1", "ym2")


def _discrete_model_step(ym1, ym2, uc1, uc2, am1, am2, c0, c1):
    """``ym(k) = -am1 ym(k-1) - am2 ym(k-2) + c0 uc(k-1) + c1 uc(k-2)`` (Am ym = Bm uc).

    Evaluated with the emitted first-order RST difference equation
    :func:`generated.istr.control` taking ``r1 = 0``, ``S = am1 q + am2`` on the past model
    outputs and ``T = c0 q + c1`` on the past commands.
    """
    return _gistr.control(0.0, am1, am2, c0, c1, ym1, ym2, uc1, uc2, 0.0)


def reads_applied(d) -> bool:
    """Whether the law of ``d`` reads the applied input (``saturation = 'applied'``)."""
    return getattr(d, "saturation", "none") == "applied"


def axis_law(d) -> AxisStep:
    """The discrete law of one axis for design ``d`` (an ISTRDesign)."""
    if d.design not in ("cancel", "nocancel"):
        raise ValueError(f"design: must be 'cancel' or 'nocancel', got {d.design!r}")
    if d.robust not in ("none", "trace", "reset"):
        raise ValueError(f"robust: must be 'none', 'trace' or 'reset', got {d.robust!r}")

    applied = reads_applied(d)
    if applied:
        lo, hi = d.b0_bounds

    def step(z, meas, uc):
        theta, p = z[0:4], z[4:14]
        y1, y2, u1, u2, uc1, uc2, ym1, ym2 = z[14:22]
        y = meas["angle"]
        lam = d.forgetting
        if applied:     # u1 := what the actuator applied over the last period (its end)
            u1 = meas["applied"]
        phi = _gistr.regressor(y1, y2, u1, u2)                             # Eq. 61
        if applied:     # no forgetting while the sample carries no information
            info = _gsat.information(p, phi)
            lam = _gsat.gated_forgetting(lam, ca.if_else(info >= d.info_threshold, 1.0, 0.0))
        theta_n, p_n, eps = _gistr.rls_update(theta, p, phi, y, lam)       # Eq. 62
        if applied:     # b0_hat onto the physical bounds (discrete projection)
            b0p = _gra.discrete_projection(theta_n[2], lo, hi,
                                           ca.if_else(theta_n[2] < lo, 1.0, 0.0),
                                           ca.if_else(theta_n[2] > hi, 1.0, 0.0))
            theta_n = (theta_n[0], theta_n[1], b0p, theta_n[3])
        if d.robust != "none":                                             # P guards
            tr = _gra.covariance_trace(p_n)
            if d.robust == "trace":
                p_n = _gra.covariance_trace_bound(p_n, d.trace_max,
                                                  ca.if_else(tr > d.trace_max, 1.0, 0.0))
            else:
                p_n = _gra.covariance_reset(p_n, d.p0, ca.if_else(tr < d.trace_min, 1.0, 0.0))
        a1, a2, b0, b1 = theta_n
        if d.design == "cancel":
            rst = _gistr.rst_cancel(a1, a2, b0, b1, d.am1, d.am2, d.bm0)  # Eq. 26-27
        else:
            rst = _gistr.rst_nocancel(a1, a2, b0, b1, d.am1, d.am2, d.observer_pole)
        r1, s0, s1, t0, t1 = rst
        if applied:     # the R part on the applied input (anti-windup)
            u = _gsat.rst_anti_windup(r1, s0, s1, t0, t1, y, y1, uc, uc1, u1)
        else:
            u = _gistr.control(r1, s0, s1, t0, t1, y, y1, uc, uc1, u1)     # Eq. 24
        ym = _discrete_model_step(ym1, ym2, uc1, uc2, d.am1, d.am2, d.c0, d.c1)
        z_next = list(theta_n) + list(p_n) + [y, y1, u, u1, uc, uc1, ym, ym1]
        logs = {"y_m": ym, "e": y - ym, "a1": a1, "a2": a2, "b0": b0, "b1": b1, "eps": eps,
                "inertia_hat": d.b0_unit / b0, "r1": r1, "s0": s0, "s1": s1, "t0": t0,
                "t1": t1, "p_trace": _gra.covariance_trace(p_n)}
        logs.update({f"regressor{k + 1}": v for k, v in enumerate(phi)})  # RLS regressor
        return z_next, u, logs

    return AxisStep(STATE_NAMES, step)


def initial_state(d, angle: float, rate: float) -> tuple:
    """``theta0``, ``P(0) = p0 I`` (upper triangle), past outputs at the initial angle, rest 0."""
    p0_upper = [d.p0 if r == c else 0.0 for r in range(4) for c in range(r, 4)]
    return tuple(d.theta0) + tuple(p0_upper) + (angle, angle, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
