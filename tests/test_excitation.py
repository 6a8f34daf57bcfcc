"""Excitation of the adaptive laws' regressors (sim.output.excitation, the 'excitation' metrics).

Oracles: a per-window information matrix summed in the test, closed-form cases (a rotating
vector: R = I/2; a constant vector: rank 1), and the registry's controllers' logs.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from design.parameters import load_parameters
from sim.output.excitation import excitation_metrics, regressor_names, windowed_information

PARAMS = load_parameters()


def test_windowed_information_matches_a_direct_sum():
    rng = np.random.default_rng(0)
    t = np.cumsum(rng.uniform(0.01, 0.02, size=400))
    phi = rng.normal(size=(400, 3))
    T = 1.0
    t_end, lo, hi = windowed_information(t, phi, T)
    for k in rng.choice(t_end.size, size=10, replace=False):
        i1 = int(np.searchsorted(t, t_end[k]))
        i0 = int(np.searchsorted(t, t_end[k] - T * (1 - 1e-12)))
        R = sum(np.outer(phi[i], phi[i]) * (t[i + 1] - t[i]) for i in range(i0, i1)) / T
        ev = np.linalg.eigvalsh(R)
        assert (lo[k], hi[k]) == pytest.approx((ev[0], ev[-1]), rel=1e-9)


def test_rotating_regressor_is_pe_and_a_constant_one_is_not():
    t = np.linspace(0, 20 * math.pi, 20001)
    rot = np.stack([np.sin(t), np.cos(t)], axis=1)
    m = excitation_metrics(t, rot, window_s=2 * math.pi)
    assert m["excitation_min_eig"] == pytest.approx(0.5, rel=2e-3)
    assert m["pe_fraction"] == 1.0
    assert m["pe_interval_start_s"] == pytest.approx(2 * math.pi, rel=1e-3)
    assert m["pe_interval_end_s"] == pytest.approx(t[-1])
    const = np.ones((t.size, 2))
    m = excitation_metrics(t, const, window_s=2 * math.pi)
    assert abs(m["excitation_min_eig"]) < 1e-9 and m["pe_fraction"] == 0.0
    assert math.isnan(m["pe_interval_start_s"])
    # a regressor that stops moving halfway: PE holds over the first part only
    half = np.where(t[:, None] < 10 * math.pi, rot, [[1.0, 0.0]])
    m = excitation_metrics(t, half, window_s=2 * math.pi)
    assert 0 < m["pe_fraction"] < 1
    assert m["pe_interval_end_s"] < 10 * math.pi + 2 * math.pi


def test_every_adaptive_controller_logs_its_regressor():
    """Adaptive = estimates an inertia (logs inertia_hat); read off the registry."""
    from design.designs import design_for
    from design.registry import CONTROLLER_NAMES
    from sim.controllers import build_controller

    adaptive = []
    for name in CONTROLLER_NAMES:
        ctrl = build_controller(design_for(name, PARAMS))
        logs = {n.split(".", 1)[1] for n in ctrl.log_names}
        if "inertia_hat" in logs:
            adaptive.append(name)
            assert regressor_names({k: None for k in logs}), name
    assert {"istr", "mrac_fsf", "mrac_of", "mrac_dr", "mrac_cl"} <= set(adaptive)


def test_scenario_metrics_carry_the_excitation_of_the_logged_regressor():
    from sim.studies.scenarios import run_scenario

    r = run_scenario("mrac_fsf", PARAMS, duration=4.0, plant="linear", engine="sx")
    m = r.metrics()
    est = r.estimates
    assert regressor_names(est) == ("regressor1", "regressor2", "regressor3")
    # the logged regressor is omega = [u_c, -x1, -x2] of Eq. 39
    np.testing.assert_allclose(est["regressor1"], r.u_c, atol=1e-12)
    np.testing.assert_allclose(est["regressor2"], -r.x[:, [0, 2, 4]], atol=1e-12)
    for j, axis in enumerate(("pitch", "roll", "yaw")):
        phi = np.stack([est[k][:, j] for k in regressor_names(est)], axis=1)
        want = excitation_metrics(r.t, phi, window_s=m[axis]["excitation_window_s"])
        for key, value in want.items():
            assert m[axis][key] == pytest.approx(value, nan_ok=True), (axis, key)
    assert m["pitch"]["excitation_window_s"] == pytest.approx(2.0)   # run shorter than P
