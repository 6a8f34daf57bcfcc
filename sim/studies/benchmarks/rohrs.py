"""Rohrs' counterexample (Rohrs, Valavani, Athans & Stein 1985; Ioannou & Sun 1996, Sec. 8.2):
the first-order MRAC designed for ``2 / (s + 1)`` on the plant with unmodelled dynamics

    G(s) = 2 / (s + 1) * 229 / (s^2 + 30 s + 229),

reference model ``3 / (s + 3)``, ``gamma = 1``, ``theta(0) = (1.14, 0.65)`` (``u = theta1 r -
theta2 y``).  With ``r = 0.3 + 1.85 sin(w r t)`` at the frequency where ``G`` has a phase of
-180 deg (16.1 rad/s) the parameters drift and the loop goes unstable; sigma-modification keeps
it bounded."""

from __future__ import annotations

import numpy as np

__all__ = ["plant", "phase_crossover", "THETA0", "AM", "BM", "GAMMA"]

AM, BM, GAMMA = 3.0, 3.0, 1.0
THETA0 = (1.14, 0.65)


def plant():
    """``G(s)`` as a continuous python-control ``StateSpace`` (output ``y``, input ``u``, no
    feedthrough)."""
    import control

    sys = control.tf([2 * 229.0], np.polymul([1.0, 1.0], [1.0, 30.0, 229.0]))
    ss = control.tf2ss(sys)
    return control.ss(ss.A, ss.B, ss.C, ss.D, name="rohrs", states=["x1", "x2", "x3"],
                      inputs=["u"], outputs=["y"])


def phase_crossover() -> float:
    """The frequency (rad/s) where ``G`` has a phase of -180 deg (bisection on its phase)."""
    def phase(w):
        return -np.arctan(w) - np.arctan2(30 * w, 229 - w * w)

    lo, hi = 1.0, 100.0
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if phase(mid) > -np.pi else (lo, mid)
    return 0.5 * (lo + hi)
