"""The scenario metrics computed on slices of arrays prepared once per axis equal, to the bit,
the per-window implementation they replaced (``tests/metrics_oracle.py``, a frozen copy).

Oracle: that copy, which calls the validated functions of :mod:`sim.output.metrics` on every
window.  Inputs: random trajectories (square-wave references with random periods, noisy
responses, sampled and unsampled controllers, disturbance steps, every estimate family, rig
voltages at their limits) and the real runs of three paper scenarios.  Equality is exact
(``nan`` equal to ``nan``): the same floats are summed in the same order.
"""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest

import metrics_oracle as oracle
from sim.output import evaluate as ev

AXES = ("pitch", "roll", "yaw")


def _same(a: dict, b: dict) -> list:
    """Keys whose values differ (bitwise; nan == nan)."""
    bad = []
    assert a.keys() == b.keys()
    for axis in a:
        assert a[axis].keys() == b[axis].keys(), axis
        for k, v in a[axis].items():
            w = b[axis][k]
            if not (v == w or (math.isnan(v) and math.isnan(w))):
                bad.append((axis, k, v, w))
    return bad


def _random_result(seed: int):
    rng = np.random.default_rng(seed)
    dt = float(rng.choice([1e-3, 5e-4, 2e-3]))
    M = int(rng.choice([1, 1, 5, 20]))
    n = int(rng.integers(400, 6000))
    t = np.arange(n) * dt
    T = t[-1]
    half = float(rng.uniform(0.05, 0.4)) * T
    amp = math.radians(float(rng.uniform(1, 10)))
    uc1 = np.where(np.floor(t / half) % 2 == 0, amp, -amp)
    uc = np.repeat(uc1[:, None], 3, axis=1)
    tau = rng.uniform(0.02, 0.3, 3) * half
    y = np.empty((n, 3))
    for j in range(3):              # first-order-like response plus ringing plus noise
        k = np.exp(-dt / tau[j])
        acc, prev = 0.0, np.empty(n)
        for i in range(n):
            acc = k * acc + (1 - k) * uc1[i]
            prev[i] = acc
        y[:, j] = prev + 0.02 * amp * np.sin(t * rng.uniform(5, 40)) * np.exp(-t / half) \
            + rng.normal(0, 1e-3 * amp, n)
    y_m = uc + rng.normal(0, 1e-4, (n, 3)) * (seed % 2)
    u = rng.normal(0, 0.1, (n, 3)) + np.diff(uc, axis=0, prepend=uc[:1]) * 5
    d = np.zeros((n, 3))
    if seed % 3:
        d[int(n * rng.uniform(0.3, 0.8)):, int(rng.integers(0, 3))] = rng.uniform(-1, 1)
    est = {"inertia_hat": 0.1 + 0.01 * np.cumsum(rng.normal(0, 0.01, (n, 3)), axis=0)}
    true = {"inertia_hat": (0.1, 0.11, 0.2)}
    if seed % 2:
        for q in ("theta1", "theta2", "theta3"):
            est[q] = rng.normal(0, 1, (n, 3)).cumsum(axis=0) * 1e-3
    else:
        for q in ("a1", "a2", "b0", "b1"):
            est[q] = 1 + rng.normal(0, 1e-3, (n, 3)).cumsum(axis=0)
            true[q] = tuple(rng.uniform(0.5, 1.5, 3))
        est["eps"] = rng.normal(0, 1e-3, (n, 3))
    if seed % 4 == 1:
        est["d_hat"] = rng.normal(0, 0.1, (n, 3))
    if seed % 3 == 0:               # an adaptive law that logs its regressor (excitation)
        est["regressor1"] = np.sin(np.outer(t, [1.0, 1.3, 0.7])) + rng.normal(0, 1e-2, (n, 3))
        est["regressor2"] = np.cos(np.outer(t, [0.5, 2.0, 1.1]))
    mask = (np.arange(n) % M) == 0
    volts = None
    if seed % 5 == 0:
        volts = np.clip(rng.normal(0, 15, (n, 4)), -24.0, 24.0)
    return SimpleNamespace(t=t, y=y, y_m=y_m, u_c=uc, u=u, d=d, e=y - y_m, estimates=est,
                           true_values=true, sample_mask=mask, dt_plant=dt,
                           dt_control=dt * M, voltages=volts, voltage_limits=(-24.0, 24.0))


@pytest.mark.parametrize("seed", range(12))
def test_metrics_equal_the_per_window_oracle_on_random_trajectories(seed):
    r = _random_result(seed)
    for only in (False, True):
        got = ev.scenario_metrics(r, applicable_only=only)
        want = oracle.scenario_metrics(r, applicable_only=only)
        assert not _same(got, want)
    # a given half period and a run too short for a period: the nan paths agree too
    assert not _same(ev.scenario_metrics(r, half_period_s=r.t[-1] * 0.7),
                     oracle.scenario_metrics(r, half_period_s=r.t[-1] * 0.7))


def test_metrics_of_a_non_finite_error_agree_with_the_oracle():
    """A nan in the error: the windowed RMS values are nan (not measurable) in both."""
    r = _random_result(3)
    e = r.e.copy()
    e[len(e) // 2, 0] = math.nan
    r.e = e
    got, want = ev.scenario_metrics(r), oracle.scenario_metrics(r)
    assert math.isnan(got["pitch"]["rms_error_deg"])
    assert not _same(got, want)


@pytest.mark.parametrize("name, duration", [("mrac_fsf", 12.0), ("istr_nonlinear", 12.0),
                                            ("mrac_dr", 34.0)])
def test_metrics_of_paper_runs_equal_the_oracle(name, duration):
    from sim.studies.scenarios import run_scenario

    r = run_scenario(name, duration=duration)
    assert not _same(r.metrics(), oracle.scenario_metrics(r, applicable_only=True))


def test_reversal_count_equals_the_per_sample_state_machine():
    """The windowed running-extremum count equals the per-sample state machine, on random
    walks and with nan samples (which change nothing)."""
    rng = np.random.default_rng(7)
    for _ in range(50):
        v = np.cumsum(rng.normal(size=int(rng.integers(3, 400))))
        h = float(rng.uniform(0.1, 3))
        assert ev._reversals(v, h) == oracle._reversals(v, h)
        v[rng.integers(0, v.size, 3)] = np.nan
        assert ev._reversals(v, h) == oracle._reversals(v, h)
    long = np.cumsum(rng.normal(size=50_000))          # many windows, many turns
    assert ev._reversals(long, 2.0) == oracle._reversals(long, 2.0) > 100


def test_sign_change_count_equals_the_oracle_with_zeros_and_nan():
    rng = np.random.default_rng(11)
    for _ in range(300):
        u = rng.normal(size=int(rng.integers(2, 60)))
        if rng.random() < 0.3:
            u[rng.integers(0, u.size, 3)] = 0.0
        if rng.random() < 0.2:
            u[0] = -0.0
        if rng.random() < 0.1:
            u[-1] = np.nan
        assert ev._sign_changes(u) == oracle._sign_changes(u)
    assert ev._sign_changes(np.array([1.0, -2.0, 3.0])) == 2
