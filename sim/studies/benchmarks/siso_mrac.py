"""First-order model-reference adaptive control of a SISO plant (Astrom & Wittenmark 1995,
Sec. 5.2 and 5.3; Ioannou & Sun 1996, Sec. 6.2), as an engine controller.

Reference model ``ym' = -am ym + bm uc``; control ``u = theta1 uc - theta2 y``; tracking error
``e = y - ym``.  For the plant ``y' = -a y + b u`` (``b > 0``) the ideal parameters are
``theta1 = bm / b``, ``theta2 = (am - a) / b`` (perfect model following).  Adaptation laws:

* ``'lyapunov'``: ``theta1' = -gamma uc e``, ``theta2' = gamma y e`` (from ``V = e^2 / 2 +
  b (theta~^T theta~) / (2 gamma)``, ``V' = -am e^2``);
* ``'mit'``: the MIT rule with the sensitivity derivatives approximated by the model filter,
  ``theta1' = -gamma (am / (p + am) uc) e``, ``theta2' = gamma (am / (p + am) y) e``;

optionally with sigma-modification ``- sigma gamma (theta - theta(0))`` (Ioannou & Kokotovic
1983; :func:`generated.robust_adaptation.sigma_modification`, the project's robust law).
The law is advanced one RK4 step per control period with the measurement held.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from generated import robust_adaptation as _gra
from sim.engine import Controller

__all__ = ["RULES", "SisoMRAC", "siso_mrac_controller", "scenario_law"]

RULES = ("lyapunov", "mit")


@dataclass(frozen=True)
class SisoMRAC:
    """Design of the first-order MRAC (see the module docstring)."""

    am: float
    bm: float
    gamma: float
    theta0: tuple[float, float]
    rule: str = "lyapunov"
    sigma: float = 0.0
    dt: float = 0.01


def siso_mrac_controller(d: SisoMRAC, *, output: str = "y") -> Controller:
    """The law as an engine :class:`~sim.engine.Controller` measuring ``output``.

    State ``[theta1, theta2, ym, f_uc, f_y]`` (the last two: the MIT rule's filters); logs
    ``theta1, theta2, y_m, e``.
    """
    if d.rule not in RULES:
        raise ValueError(f"rule: must be one of {', '.join(map(repr, RULES))}, got {d.rule!r}")
    z = ca.SX.sym("z", 5)
    y = ca.SX.sym("meas", 1)
    uc = ca.SX.sym("ref", 1)
    p = ca.SX(0, 1)

    def rhs(zz):
        th1, th2, ym, fuc, fy = ca.vertsplit(zz)
        e = y - ym
        if d.rule == "lyapunov":
            g1, g2 = uc, y
        else:
            g1, g2 = fuc, fy
        t0a, t0b = d.theta0
        # the project's sigma-modification (generated.robust_adaptation; sigma = 0: none)
        r1 = _gra.sigma_modification(-d.gamma * g1 * e, th1, t0a, d.gamma, d.sigma)
        r2 = _gra.sigma_modification(d.gamma * g2 * e, th2, t0b, d.gamma, d.sigma)
        return ca.vertcat(r1, r2,
                          -d.am * ym + d.bm * uc,
                          -d.am * fuc + d.am * uc,
                          -d.am * fy + d.am * y)

    k1 = rhs(z)
    k2 = rhs(z + d.dt / 2 * k1)
    k3 = rhs(z + d.dt / 2 * k2)
    k4 = rhs(z + d.dt * k3)
    z_next = z + d.dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    u = z[0] * uc - z[1] * y
    logs = ca.vertcat(z[0], z[1], z[2], y - z[2])
    step = ca.Function("siso_mrac_step", [z, y, uc, p], [z_next, u, logs],
                       ["z", "meas", "ref", "p"], ["z_next", "u", "log"])
    return Controller(name=f"siso_mrac_{d.rule}", step=step,
                      z0=np.array([*d.theta0, 0.0, 0.0, 0.0]), dt=d.dt,
                      state_names=("theta1", "theta2", "ym", "f_uc", "f_y"),
                      log_names=("theta1", "theta2", "y_m", "e"), reference_names=("u_c",),
                      measurement_names=(output,))


def scenario_law(*, outputs, x0=None, am, bm, gamma, theta0=(0.0, 0.0), rule="lyapunov",
                 sigma=0.0, dt=0.01) -> Controller:
    """The law of a plant scenario (:mod:`sim.studies.plant_scenarios`): the record's
    ``law_options`` are :class:`SisoMRAC`'s fields; it measures the plant's first output."""
    d = SisoMRAC(am=float(am), bm=float(bm), gamma=float(gamma),
                 theta0=tuple(float(v) for v in theta0), rule=rule, sigma=float(sigma),
                 dt=float(dt))
    return siso_mrac_controller(d, output=outputs[0])
