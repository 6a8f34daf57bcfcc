"""Concurrent-learning full-state MRAC per axis (beyond the paper; :mod:`derive.mrac_cl`).

The law of :mod:`sim.controllers.mrac_fsf` (Eq. 32-43, Table II; its pieces are reused) with the
recorded points' term: ``theta' = -Gamma Psi^T P e + sum_j concurrent_rhs(theta, phi_j, y_j)``
(:func:`generated.mrac_cl.concurrent_rhs`: ``-kc Gamma phi_j eps_j``), advanced with ``xm`` by one
RK4 step per period with the measurement and the stack held.

Recording, pure CasADi arithmetic inside the step (``if_else`` on a period counter, no Python per
step): every ``record_every`` periods the sample ``(x1, dU, dM, sat)`` enters a window of ``2L +
1 + D`` samples: the measured angle and, since the previous sample, the applied torque's
integrals ``dU = int u dt``, ``dM = int (t_s - t) u dt`` and ``sat`` (1 when the commanded
``|u|`` exceeded ``torque_limit``: a window with one is not recorded, since an actuator that
saturates does not apply the recorded torque).  The Savitzky-Golay quadratic through the ``2L +
1`` newest angles (:func:`generated.mrac_cl.smoother_weights`, a fixed-lag smoother: neither the
true derivative nor the measured rate is used) gives the centre's angle, rate and acceleration
``a``, and the same smoother applied to the torque integrals that acted over those intervals
(:func:`generated.mrac_cl.smoother_torque_weights`; ``D = input_delay`` samples older: a known
actuator delay) the torque ``u_f``; the candidate point is ``phi = [(a + am2 x1 + am1 x2) / bm0,
-x1, -x2]``, ``y = u_f`` (:func:`generated.mrac_cl.recorded_point`).  While the stack fills it
takes the next slot when ``|phi| >= phi_floor`` and ``|phi - phi_last| >= novelty |phi|``; once
full, the slot whose replacement gives the largest minimum eigenvalue of ``Omega = sum_j phi_j
phi_j^T`` (the squared minimum singular value of the stack) takes it, if that beats the current
one (Chowdhary & Johnson 2011).  The 3x3 minimum eigenvalue is the closed form of the symmetric
eigenproblem (trigonometric solution of the characteristic cubic).

State per axis: ``theta1..3, xm1, xm2, count``, the window ``win<s>.{x1,du,dm,sat}`` (oldest first),
the stack ``phi<j>.{1,2,3}, y<j>``, ``filled``, ``last.{1,2,3}``, ``u_integral``,
``u_moment``, ``over_limit`` and ``warm`` (records so far, up to the window's length: points are
taken only once the window holds real samples).  Logs those of
:mod:`sim.controllers.mrac_fsf` plus ``sigma_min`` (minimum singular value of the stack),
``filled`` and the regressor ``regressor1..3`` (``omega = [u_c, -x1, -x2]``).
"""

from __future__ import annotations

import math

import casadi as ca

from generated import mrac_cl as _gcl
from sim.controllers import mrac_fsf as _fsf
from sim.controllers._base import AxisLaw, AxisStep, sampled_step

__all__ = ["OPTIONS", "MEASUREMENTS", "FIGURES", "axis_law", "initial_state", "eig_min_sym3",
           "state_names"]

#: ``adapt=False`` freezes theta; ``learn=False`` drops the recorded term (the paper's law).
OPTIONS = {"adapt": True, "learn": True}
MEASUREMENTS = ("angle", "rate")
FIGURES = (("tracking", ("pitch", "yaw")), ("error", ("pitch", "yaw")),
           ("input", ("pitch", "yaw")), ("inertia", ("pitch", "roll", "yaw")))

_WIN = ("x1", "du", "dm", "sat")
_NW = len(_WIN)


def eig_min_sym3(a11, a12, a13, a22, a23, a33):
    """Minimum eigenvalue of the symmetric 3x3 ``[[a11, a12, a13], [., a22, a23], [., ., a33]]``.

    Closed form (trigonometric roots of the characteristic cubic, Smith 1961): arithmetic,
    ``sqrt``, ``acos`` and ``cos`` only, so it runs on floats and CasADi SX alike.
    """
    fmax, fmin = (ca.fmax, ca.fmin) if isinstance(a11, (ca.SX, ca.MX, ca.DM)) else (max, min)
    sqrt, acos, cos = ((ca.sqrt, ca.acos, ca.cos) if isinstance(a11, (ca.SX, ca.MX, ca.DM))
                       else (math.sqrt, math.acos, math.cos))
    q = (a11 + a22 + a33) / 3
    p1 = a12 * a12 + a13 * a13 + a23 * a23
    b11, b22, b33 = a11 - q, a22 - q, a33 - q
    p2 = b11 * b11 + b22 * b22 + b33 * b33 + 2 * p1
    p = sqrt(fmax(p2, 0.0) / 6)
    ps = fmax(p, 1e-100)  # ps**3 must not underflow (p = 0: a multiple of I, r = 0)
    det = (b11 * (b22 * b33 - a23 * a23) - a12 * (a12 * b33 - a23 * a13)
           + a13 * (a12 * a23 - b22 * a13))
    r = fmin(fmax(det / (2 * ps * ps * ps), -1.0), 1.0)
    return q + 2 * p * cos(acos(r) / 3 + 2 * math.pi / 3)


def state_names(d) -> tuple:
    """Controller-state names of one axis (see the module docstring)."""
    win = tuple(f"win{s}.{k}" for s in range(2 * d.half_window + 1 + d.input_delay)
                for k in _WIN)
    stack = tuple(n for j in range(d.stack_size)
                  for n in (f"phi{j}.1", f"phi{j}.2", f"phi{j}.3", f"y{j}"))
    return (("theta1", "theta2", "theta3", "xm1", "xm2", "count") + win + stack
            + ("filled", "last.1", "last.2", "last.3", "u_integral", "u_moment", "over_limit",
               "warm"))


def _information(phis):
    """Upper triangle of ``sum_j phi_j phi_j^T``."""
    out = [0.0] * 6
    for ph in phis:
        out = [o + v for o, v in zip(out, _gcl.information_increment(ph), strict=True)]
    return out


def axis_law(d, *, adapt: bool = True, learn: bool = True) -> AxisStep:
    """The discrete law of one axis for design ``d`` (an MRACConcurrentDesign)."""
    b = d.base
    th_xm_rhs, out, lg, _ = _fsf.pieces(b, adapt=adapt)
    gamma = tuple(b.Gamma)
    N, L, D = int(d.stack_size), int(d.half_window), int(d.input_delay)
    nw = 2 * L + 1 + D    # the rates' 2L + 1 newest samples; the torque's D samples older

    def split_state(z):
        theta, xm, count = z[0:3], z[3:5], z[5]
        off = 6
        win = [z[off + _NW * s: off + _NW * (s + 1)] for s in range(nw)]
        off += _NW * nw
        phis = [z[off + 4 * j: off + 4 * j + 3] for j in range(N)]
        ys = [z[off + 4 * j + 3] for j in range(N)]
        off += 4 * N
        return (theta, xm, count, win, phis, ys, z[off], z[off + 1: off + 4], z[off + 4],
                z[off + 5], z[off + 6], z[off + 7])

    def step(z, m, uc):
        theta, xm, count, win, phis, ys, filled, last, acc, accm, sat_acc, warm = split_state(z)
        use_stack = adapt and learn

        def rhs(zz, mm, ucc, uu):
            base = th_xm_rhs(zz[0:3], zz[3:5], mm, ucc)
            if not use_stack:
                return base
            th_dot = base[0:3]
            for ph, y in zip(phis, ys, strict=True):
                th_dot = [t + c for t, c in zip(th_dot, _gcl.concurrent_rhs(zz[0:3], ph, y,
                                                                             gamma, d.kc),
                                                strict=True)]
            return th_dot + base[3:5]

        inner = sampled_step(AxisLaw(("theta1", "theta2", "theta3", "xm1", "xm2"), rhs,
                                     lambda zz, mm, ucc: 0.0, lambda zz, mm, ucc: {}), b.dt)
        u = out(theta, m, uc)
        zc_next, _, _ = inner.step(list(theta) + list(xm), m, uc)
        project = _fsf.projector(b) if adapt else None
        if project is not None:
            zc_next = [project(zc_next[0])] + list(zc_next[1:])

        # ---- recording clock and window (a sample every record_every periods)
        rec = count >= d.record_every - 1
        count_next = ca.if_else(rec, 0.0, count + 1.0)
        # since the last sample: int u dt, int (t_s - t) u dt, and |u| > limit seen
        sample = [m["angle"], acc, accm, sat_acc]
        acc0, accm0 = ca.if_else(rec, 0.0, acc), ca.if_else(rec, 0.0, accm)
        acc_next = acc0 + u * b.dt
        accm_next = accm0 + acc0 * b.dt + u * b.dt * b.dt / 2
        over = ca.if_else(u * u > d.torque_limit * d.torque_limit, 1.0, 0.0)
        sat_next = ca.fmax(ca.if_else(rec, 0.0, sat_acc), over)
        shifted = [v for s in win[1:] for v in s] + sample
        win_next = [ca.if_else(rec, new, old)
                    for new, old in zip(shifted, [v for s in win for v in s], strict=True)]
        # ---- candidate point from the new window: centre sample, smoothed acceleration
        wsamp = [win_next[_NW * s: _NW * (s + 1)] for s in range(nw)]
        angles = [s[0] for s in wsamp[D:]]
        cx1, cx2, accel = (sum(w[i] * y for w, y in zip(d.weights, angles, strict=True))
                           for i in range(3))
        # the torque integrals that acted over the angles' intervals: D samples older
        acted = wsamp[1:2 * L + 1]
        clean = sum(s[3] for s in acted) < 0.5  # the torque stayed within the limit
        cu = sum(w[0] * s[1] + w[1] * s[2]
                 for w, s in zip(d.torque_weights, acted, strict=True))
        *phi_new, y_new = _gcl.recorded_point([cx1, cx2], cu, accel, b.bm0, b.am1, b.am2)
        norm_sq = sum(v * v for v in phi_new)
        diff_sq = sum((v - w) * (v - w) for v, w in zip(phi_new, last, strict=True))
        # only windows of real samples: the first nw records fill the initial window
        warm_next = ca.if_else(rec, ca.fmin(warm + 1.0, float(nw)), warm)
        real = warm_next >= nw - 0.5
        big = ca.logic_and(ca.logic_and(norm_sq >= d.phi_floor * d.phi_floor, clean), real)
        novel = diff_sq >= d.novelty * d.novelty * norm_sq
        # ---- singular-value-maximizing replacement (stack full)
        omega = _information(phis)
        current = eig_min_sym3(*omega)
        inc_new = _gcl.information_increment(phi_new)
        best, best_val = -1.0, current
        for j, ph in enumerate(phis):
            inc_j = _gcl.information_increment(ph)
            cand = eig_min_sym3(*[o - a + c for o, a, c in zip(omega, inc_j, inc_new,
                                                               strict=True)])
            better = cand > best_val
            best = ca.if_else(better, float(j), best)
            best_val = ca.if_else(better, cand, best_val)
        full = filled >= N - 0.5
        slot = ca.if_else(full, best, ca.if_else(ca.logic_and(big, novel), filled, -1.0))
        take = ca.logic_and(rec, ca.logic_and(big, slot >= 0))
        stack_next = []
        for j, (ph, y) in enumerate(zip(phis, ys, strict=True)):
            here = ca.logic_and(take, slot == float(j))
            stack_next += [ca.if_else(here, new, old) for new, old in zip(phi_new, ph,
                                                                          strict=True)]
            stack_next.append(ca.if_else(here, y_new, y))
        filled_next = ca.if_else(ca.logic_and(take, ca.logic_not(full)), filled + 1.0, filled)
        last_next = [ca.if_else(take, new, old) for new, old in zip(phi_new, last, strict=True)]

        logs = dict(lg(theta, xm, m))
        logs.update({"sigma_min": ca.sqrt(ca.fmax(current, 0.0)), "filled": filled})
        logs.update(_fsf.regressor_logs(m, uc))
        z_next = (list(zc_next) + [count_next] + win_next + stack_next + [filled_next]
                  + last_next + [acc_next, accm_next, sat_next, warm_next])
        return z_next, u, logs

    return AxisStep(state_names(d), step)


def initial_state(d, angle: float, rate: float) -> tuple:
    """``theta0``, the reference model at the plant's state, a window at rest, an empty stack."""
    nw = 2 * int(d.half_window) + 1 + int(d.input_delay)
    return (tuple(d.base.theta0) + (angle, rate, 0.0) + (angle, 0.0, 0.0, 0.0) * nw
            + (0.0,) * (4 * int(d.stack_size)) + (0.0,) * 8)
