"""Rohrs' counterexample (Rohrs, Valavani, Athans & Stein 1985; Ioannou & Sun 1996, Sec. 8.2):
the first-order MRAC designed for ``2 / (s + 1)`` on the plant with unmodelled dynamics

    G(s) = 2 / (s + 1) * 229 / (s^2 + 30 s + 229),

reference model ``3 / (s + 3)``, ``gamma = 1``, ``theta(0) = (1.14, 0.65)`` (``u = theta1 r -
theta2 y``).  With ``r = 0.3 + 1.85 sin(w r t)`` at the frequency where ``G`` has a phase of
-180 deg (16.1 rad/s) the parameters drift and the loop goes unstable; sigma-modification keeps
it bounded.

A plant of the registry (``rohrs``) with three scenarios: ``rohrs_plain`` (the plain law at
the published reference: diverges), ``rohrs_sigma`` (sigma-modification 0.3: bounded) and
``rohrs_constant`` (the plain law, constant reference 2: stable)."""

from __future__ import annotations

import numpy as np

__all__ = ["plant", "phase_crossover", "crossover_reference", "constant_reference", "THETA0",
           "AM", "BM", "GAMMA", "SCENARIOS"]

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


def crossover_reference(t):
    """The published reference ``r = 0.3 + 1.85 sin(w t)``, ``w`` the plant's -180 deg
    frequency (:func:`phase_crossover`)."""
    return 0.3 + 1.85 * np.sin(phase_crossover() * np.asarray(t, float))


def constant_reference(t):
    """``r = 2``: no excitation at the crossover."""
    return 2.0 + 0.0 * np.asarray(t, float)


def _scenario(sigma: float, reference: str, what: str) -> dict:
    return {"description": f"Rohrs' counterexample, {what}",
            "law": "sim.studies.benchmarks.siso_mrac:scenario_law",
            "law_options": {"am": AM, "bm": BM, "gamma": GAMMA, "theta0": list(THETA0),
                            "sigma": sigma, "dt": 0.005},
            "reference": reference, "duration_s": 60.0}


#: ``hover-sim run rohrs_plain`` (exits 3: diverges), ``rohrs_sigma``, ``rohrs_constant``.
SCENARIOS = {
    "rohrs_plain": _scenario(0.0, "crossover_reference",
                             "plain law, r = 0.3 + 1.85 sin(16.1 t): unstable"),
    "rohrs_sigma": _scenario(0.3, "crossover_reference",
                             "sigma-modification 0.3 (the project's robust law): bounded"),
    "rohrs_constant": _scenario(0.0, "constant_reference", "plain law, r = 2: stable"),
}
