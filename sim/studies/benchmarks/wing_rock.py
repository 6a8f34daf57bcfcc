"""Wing rock with concurrent learning (Monahemi & Krstic 1996; Chowdhary & Johnson 2010, 2011).

The roll dynamics of a slender delta wing at high angle of attack,

    x1' = x2,   x2' = delta + Delta(x),   Delta(x) = W*^T Phi(x),
    Phi(x) = [1, x1, x2, |x1| x2, |x2| x2, x1^3],

with ``W*`` unknown to the controller.  The controller (pure CasADi, one step per period):
reference model ``xrm' = [[0, 1], [-am2, -am1]] xrm + [0, bm] r``, ``e = x - xrm``,
``delta = u_rm - K e - W^T Phi(x)`` (``u_rm`` the model's acceleration, ``K = [am2, am1]`` so
that ``e' = Am e - B W~^T Phi``), and the concurrent-learning law

    W' = Gamma (Phi(x) e^T P B - kc sum_j Phi_j eps_j),   eps_j = W^T Phi_j - Delta_j,

``P`` from ``Am^T P + P Am = -I`` (:func:`generated.mrac_fsf.lyapunov`).  ``Delta_j = a_j -
delta_j`` of a recorded point is measured, not known: the angle's Savitzky-Golay fit gives
``x1, x2, a`` at the window's centre and the same smoother applied to ``delta``'s integrals gives
the consistent ``delta_j`` (:func:`generated.mrac_cl.smoother_weights`,
:func:`generated.mrac_cl.smoother_torque_weights`, as in :mod:`sim.controllers.mrac_cl`).  With
6 weights the stack's minimum singular value has no closed form in the step, so a full stack
replaces the point whose replacement most increases ``det Omega`` (D-optimal, the same
information-maximizing idea; Chowdhary & Johnson use the minimum singular value).  Points are
recorded only once the window holds real samples (the first ``2L + 1`` records fill it).

A plant of the registry (``wing_rock``) with two scenarios: ``wing_rock_cl`` (concurrent
learning) and ``wing_rock_plain`` (the Lyapunov law alone), both on two reference pulses and
then none (:func:`pulses`).
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from generated import mrac_cl as _gcl
from generated import mrac_fsf as _gfsf
from sim.engine import Controller

__all__ = ["W_TRUE", "DEFAULTS", "SCENARIOS", "phi", "plant", "pulses", "WingRockCL",
           "controller", "scenario_law", "run"]

#: The plant's weights in the literature's wing-rock model (Chowdhary & Johnson 2011): the
#: plant a user states, unknown to the controller.
W_TRUE = (0.8, 0.2314, 0.6918, -0.6245, 0.0095, 0.0214)


#: The plant's parameters.
DEFAULTS = {"weights": list(W_TRUE)}


def phi(x1, x2):
    """The regressor ``[1, x1, x2, |x1| x2, |x2| x2, x1^3]`` (floats, NumPy or CasADi)."""
    return [1.0 + 0 * x1, x1, x2, abs(x1) * x2, abs(x2) * x2, x1 * x1 * x1]


def plant(weights=W_TRUE):
    """The wing-rock roll dynamics as a continuous python-control ``NonlinearIOSystem``
    (states and outputs ``x1, x2``: roll angle and rate, input ``delta``)."""
    import control

    w = tuple(float(v) for v in weights)

    def upd(t, x, u, params):
        f = phi(x[0], x[1])
        return [x[1], u[0] + sum(wi * fi for wi, fi in zip(w, f))]

    return control.NonlinearIOSystem(upd, lambda t, x, u, params: [x[0], x[1]],
                                     inputs=["delta"], outputs=["x1", "x2"],
                                     states=["x1", "x2"], name="wing_rock")


@dataclass(frozen=True)
class WingRockCL:
    """Design of the wing-rock controller (see the module docstring)."""

    am1: float = 2.8
    am2: float = 4.0
    bm: float = 4.0
    gamma: float = 3.0
    kc: float = 1.0
    learn: bool = True
    stack_size: int = 12
    half_window: int = 3
    record_every: int = 2
    novelty: float = 0.3
    dt: float = 0.005


def controller(d: WingRockCL) -> Controller:
    """The concurrent-learning controller as an engine :class:`~sim.engine.Controller`."""
    n, N, L = 6, int(d.stack_size), int(d.half_window)
    h = d.record_every * d.dt
    wts = [_gcl.smoother_weights(k, L, h) for k in range(-L, L + 1)]
    tws = [_gcl.smoother_torque_weights(s, L, h) for s in range(-L + 1, L + 1)]
    p11, p12, p22 = _gfsf.lyapunov(d.am1, d.am2, 1.0, 0.0, 1.0)
    nw = 2 * L + 1
    nz = n + 2 + 1 + 3 * nw + N * (n + 1) + 1 + n + 3
    z = ca.SX.sym("z", nz)
    meas = ca.SX.sym("meas", 2)
    r = ca.SX.sym("ref", 1)
    zs = ca.vertsplit(z)
    W, xr = zs[0:n], zs[n:n + 2]
    count = zs[n + 2]
    off = n + 3
    win = [zs[off + 3 * s: off + 3 * s + 3] for s in range(nw)]
    off += 3 * nw
    phis = [zs[off + (n + 1) * j: off + (n + 1) * j + n] for j in range(N)]
    dels = [zs[off + (n + 1) * j + n] for j in range(N)]
    off += N * (n + 1)
    filled, last, acc, accm = zs[off], zs[off + 1: off + 1 + n], zs[off + 1 + n], zs[off + 2 + n]
    warm = zs[off + 3 + n]                   # recorded samples so far (saturates at 2L + 1)
    x1, x2 = ca.vertsplit(meas)
    f = phi(x1, x2)
    e1, e2 = x1 - xr[0], x2 - xr[1]
    u_rm = -d.am2 * xr[0] - d.am1 * xr[1] + d.bm * r
    nu = sum(wi * fi for wi, fi in zip(W, f))
    delta = u_rm - d.am2 * e1 - d.am1 * e2 - nu
    bpe = p12 * e1 + p22 * e2                                  # B^T P e, B = [0, 1]

    def rates(Wv, xrv):
        out = [d.gamma * fi * bpe for fi in f]
        if d.learn:
            for ph, dl in zip(phis, dels, strict=True):
                eps = sum(wi * pi for wi, pi in zip(Wv, ph)) - dl
                out = [o - d.gamma * d.kc * pi * eps for o, pi in zip(out, ph)]
        xr_dot = [xrv[1], -d.am2 * xrv[0] - d.am1 * xrv[1] + d.bm * r]
        return out + xr_dot

    y0 = W + xr
    k1 = rates(y0[:n], y0[n:])
    y1 = [a + d.dt / 2 * b for a, b in zip(y0, k1)]
    k2 = rates(y1[:n], y1[n:])
    y2 = [a + d.dt / 2 * b for a, b in zip(y0, k2)]
    k3 = rates(y2[:n], y2[n:])
    y3 = [a + d.dt * b for a, b in zip(y0, k3)]
    k4 = rates(y3[:n], y3[n:])
    y_next = [a + d.dt / 6 * (b1 + 2 * b2 + 2 * b3 + b4)
              for a, b1, b2, b3, b4 in zip(y0, k1, k2, k3, k4)]

    rec = count >= d.record_every - 1
    count_next = ca.if_else(rec, 0.0, count + 1.0)
    acc0, accm0 = ca.if_else(rec, 0.0, acc), ca.if_else(rec, 0.0, accm)
    acc_next, accm_next = acc0 + delta * d.dt, accm0 + acc0 * d.dt + delta * d.dt * d.dt / 2
    flat = [v for s in win for v in s]
    shifted = flat[3:] + [x1, acc, accm]
    win_next = [ca.if_else(rec, a, b) for a, b in zip(shifted, flat)]
    ws = [win_next[3 * s: 3 * s + 3] for s in range(nw)]
    cx1, cx2, accel = (sum(w[i] * s[0] for w, s in zip(wts, ws)) for i in range(3))
    d_f = sum(w[0] * s[1] + w[1] * s[2] for w, s in zip(tws, ws[1:]))
    ph_new = phi(cx1, cx2)
    dl_new = accel - d_f
    norm2 = sum(v * v for v in ph_new)
    diff2 = sum((a - b) ** 2 for a, b in zip(ph_new, last))
    # only windows of real samples (the start's window is filled with the initial angle)
    warm_next = ca.if_else(rec, ca.fmin(warm + 1.0, float(nw)), warm)
    novel = ca.logic_and(diff2 >= d.novelty ** 2 * norm2, warm_next >= nw - 0.5)

    def omega(pts):
        M = ca.SX.zeros(n, n)
        for ph in pts:
            v = ca.vertcat(*ph)
            M += v @ v.T
        return M

    cur = ca.det(omega(phis))
    best, best_val = -1.0, cur
    for j in range(N):
        cand = ca.det(omega(phis[:j] + [ph_new] + phis[j + 1:]))
        better = cand > best_val
        best, best_val = ca.if_else(better, float(j), best), ca.if_else(better, cand, best_val)
    full = filled >= N - 0.5
    slot = ca.if_else(full, best, ca.if_else(novel, filled, -1.0))
    take = ca.logic_and(ca.logic_and(rec, slot >= 0), warm_next >= nw - 0.5)
    stack_next = []
    for j, (ph, dl) in enumerate(zip(phis, dels)):
        here = ca.logic_and(take, slot == float(j))
        stack_next += [ca.if_else(here, a, b) for a, b in zip(ph_new, ph)]
        stack_next.append(ca.if_else(here, dl_new, dl))
    filled_next = ca.if_else(ca.logic_and(take, ca.logic_not(full)), filled + 1.0, filled)
    last_next = [ca.if_else(take, a, b) for a, b in zip(ph_new, last)]
    z_next = ca.vertcat(*(y_next + [count_next] + win_next + stack_next + [filled_next]
                          + last_next + [acc_next, accm_next, warm_next]))
    logs = ca.vertcat(*W, xr[0], e1, filled, cur)
    step = ca.Function("wing_rock_step", [z, meas, r, ca.SX(0, 1)], [z_next, delta, logs],
                       ["z", "meas", "ref", "p"], ["z_next", "u", "log"])
    names = (tuple(f"W{i}" for i in range(n)) + ("xrm1", "xrm2", "count")
             + tuple(f"win{s}.{k}" for s in range(nw) for k in ("x1", "dU", "dM"))
             + tuple(nm for j in range(N)
                     for nm in [f"phi{j}.{i}" for i in range(n)] + [f"Delta{j}"])
             + ("filled",) + tuple(f"last{i}" for i in range(n))
             + ("u_integral", "u_moment", "warm"))
    return Controller(name="wing_rock_cl", step=step, z0=np.zeros(nz), dt=d.dt,
                      state_names=names,
                      log_names=tuple(f"W{i}" for i in range(n)) + ("y_m", "e", "filled",
                                                                     "det_omega"),
                      reference_names=("r",), measurement_names=("x1", "x2"))


def pulses(t):
    """Two reference pulses (+1 over 5-10 s, -1 over 15-20 s), then nothing: no PE."""
    t = np.asarray(t, float)
    return np.where((t >= 5) & (t < 10), 1.0, 0.0) + np.where((t >= 15) & (t < 20), -1.0, 0.0)


def _initial_state(design: WingRockCL, ctrl: Controller, x0) -> np.ndarray:
    z0 = ctrl.z0.copy()
    nw = 2 * design.half_window + 1
    z0[9:9 + 3 * nw:3] = x0[0]                  # the window starts at the initial angle
    return z0


def scenario_law(*, outputs=("x1", "x2"), x0=(0.0, 0.0), **options) -> Controller:
    """The law of a plant scenario (:mod:`sim.studies.plant_scenarios`): ``options`` are
    :class:`WingRockCL`'s fields; the window starts at the initial angle ``x0[0]``."""
    import dataclasses

    if tuple(outputs) != ("x1", "x2"):
        raise ValueError(f"outputs: the wing-rock law measures ('x1', 'x2'), got {outputs!r}")
    d = WingRockCL(**options)
    ctrl = controller(d)
    return dataclasses.replace(ctrl, z0=_initial_state(d, ctrl, x0))


def _scenario(learn: bool) -> dict:
    what = "concurrent learning" if learn else "the Lyapunov law alone"
    return {"description": f"Wing rock, {what}: two reference pulses, then none (no PE)",
            "law": "sim.studies.benchmarks.wing_rock:scenario_law",
            "law_options": {"learn": learn}, "reference": "pulses", "x0": [1.2, 1.0],
            "duration_s": 40.0, "limits": {"x": 1e3, "u": 1e4, "log": 1e12},
            "purpose": "the six weights recovered without PE" if learn else
            "without the recorded data the weights are not recovered"}


#: ``hover-sim run wing_rock_cl``, ``hover-sim run wing_rock_plain``.
SCENARIOS = {"wing_rock_cl": _scenario(True), "wing_rock_plain": _scenario(False)}


def run(design: WingRockCL, *, duration: float, reference, x0=(1.2, 1.0), weights=W_TRUE):
    """Simulate the wing-rock loop; returns the engine :class:`~sim.engine.Trajectory`."""
    from sim.engine import build_closed_loop, simulate
    from sim.export.pycontrol import plant_from_control

    pl, sensor = plant_from_control(plant(weights))
    ctrl = controller(design)
    loop = build_closed_loop(pl, ctrl, plant_dt=design.dt, sensor=sensor)
    n = round(duration / design.dt)
    t = np.arange(n + 1) * design.dt
    z0 = _initial_state(design, ctrl, x0)
    return simulate(loop, x0=np.asarray(x0, float), duration=duration,
                    reference=np.asarray(reference(t), float)[:, None], z0=z0, engine="sx",
                    limits={"x": 1e3, "u": 1e4, "log": 1e12})
