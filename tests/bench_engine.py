"""Benchmark of sim.engine (not collected by pytest): ``python tests/bench_engine.py [--jit]``.

Case 1 (MRAC-like): nonlinear rigid body (6 states, Eq. 6 with diagonal inertia) + a synthetic
30-state, 3-axis adaptive-style controller at 2 kHz, plant_dt = controller dt = 0.5 ms (M = 1),
60 s = 120 000 plant steps.  Target: well under 0.5 s of simulation time.
Case 2 (STR-like): same plant, controller dt = 0.5 s, plant_dt = 1 ms (M = 500), 60 s.
The fixtures are stand-ins with realistic operation counts, not the project's controllers.
"""

from __future__ import annotations

import argparse
import os
import sys
import time

import casadi as ca
import numpy as np

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

from sim.engine import Controller, Plant, build_closed_loop, simulate  # noqa: E402
from sim.signals import square_wave  # noqa: E402

INERTIA = (0.0552, 0.0552, 0.1104)


def rigid_body() -> Plant:
    x, u, d = ca.SX.sym("x", 6), ca.SX.sym("u", 3), ca.SX.sym("d", 3)
    Ix, Iy, Iz = INERTIA
    p, q, r = x[1], x[3], x[5]
    xdot = ca.vertcat(p, ((Iy - Iz) * q * r + u[0] + d[0]) / Ix,
                      q, ((Iz - Ix) * p * r + u[1] + d[1]) / Iy,
                      r, ((Ix - Iy) * p * q + u[2] + d[2]) / Iz)
    return Plant("rigid_body", ca.Function("f", [x, u, d], [xdot]),
                 ("phi", "phi_dot", "theta", "theta_dot", "psi", "psi_dot"),
                 ("tau_x", "tau_y", "tau_z"), ("tau_wx", "tau_wy", "tau_wz"))


def synthetic_controller(h: float, *, gamma=5.0, i0=(0.04, 0.04, 0.8)) -> Controller:
    """3 axes x 10 states: reference model (2), theta (3), d_hat, input filter, 3 extras."""
    nz = 30
    z, m, ref = ca.SX.sym("z", nz), ca.SX.sym("m", 6), ca.SX.sym("r", 3)
    zn, us, logs, log_names = [], [], [], []
    for a, axis in enumerate(("pitch", "roll", "yaw")):
        za = z[10 * a:10 * a + 10]
        xm1, xm2, t1, t2, t3, dh, uf = (za[i] for i in range(7))
        y, yd = m[2 * a], m[2 * a + 1]
        e1, e2 = y - xm1, yd - xm2
        i_hat = t1 / 0.64
        pe = 0.3 * e1 + 0.2 * e2
        uc = t1 * ref[a] - t2 * y - t3 * yd - dh
        zn += [xm1 + h * xm2, xm2 + h * (0.64 * ref[a] - 0.64 * xm1 - 1.28 * xm2),
               t1 - h * gamma * ref[a] * pe / i_hat, t2 + h * gamma * y * pe / i_hat,
               t3 + h * gamma * yd * pe / i_hat, dh + h * gamma * (e1 + e2),
               0.75 * uf + 0.25 * uc, za[7] + h * e1, za[8] + h * e2, 0.999 * za[9] + h * pe]
        us.append(uf)
        logs += [xm1, t1, t2, t3, dh]
        log_names += [f"{axis}.y_m", f"{axis}.theta1", f"{axis}.theta2", f"{axis}.theta3",
                      f"{axis}.d_hat"]
    fn = ca.Function("ctrl", [z, m, ref], [ca.vertcat(*zn), ca.vertcat(*us), ca.vertcat(*logs)])
    z0 = np.zeros(nz)
    for a, inertia in enumerate(i0):
        z0[10 * a + 2:10 * a + 5] = inertia * np.array([0.64, 0.64, 1.28])
    return Controller("synthetic", fn, z0, h, tuple(f"z{i}" for i in range(nz)),
                      tuple(log_names))


def run(name, plant_dt, ctrl_dt, duration, jit, repeats=3, **ctrl):
    t0 = time.perf_counter()
    loop = build_closed_loop(rigid_body(), synthetic_controller(ctrl_dt, **ctrl),
                             plant_dt=plant_dt, jit=jit)
    t_build = time.perf_counter() - t0

    def reference(t):
        return np.column_stack([square_wave(t, amplitude=np.radians(5), period=20.0)] * 3)

    kwargs = dict(x0=np.zeros(6), duration=duration, reference=reference)
    t0 = time.perf_counter()
    tr = simulate(loop, **kwargs)  # first run also builds the chunk mapaccum
    t_first = time.perf_counter() - t0
    best = min(_timed(loop, kwargs) for _ in range(repeats))
    n = tr.t.size - 1
    print(f"{name}: M = {loop.steps_per_period}, {n} plant steps, period function "
          f"{loop.period_function.class_name()}{' (jit)' if jit else ''}")
    print(f"  build_closed_loop {t_build:.3f} s, first simulate {t_first:.3f} s, "
          f"best of {repeats} {best:.3f} s -> {n / best:,.0f} plant steps/s")
    return best


def _timed(loop, kwargs):
    t0 = time.perf_counter()
    simulate(loop, **kwargs)
    return time.perf_counter() - t0


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--jit", action="store_true", help="compile the period function (gcc)")
    args = ap.parse_args(argv)
    run("MRAC-like 2 kHz", 0.5e-3, 0.5e-3, 60.0, args.jit)
    # slow sampling: fixed gains on the true inertias (no adaptation) so that the loop is stable
    run("STR-like h = 0.5 s", 1e-3, 0.5, 60.0, args.jit, gamma=0.0, i0=INERTIA)


if __name__ == "__main__":
    main()
