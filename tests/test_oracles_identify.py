"""Oracle tests of the identification's numbers (design.identify): the Newey-West covariance
against a plain double loop over the residual products written here, and a known input offset
(the trim input) recovered with its sign by a double-integrator fit of an exactly simulated log.

Oracles: S = sum_{|t - s| <= L} (1 - |t - s| / (L + 1)) x_t r_t r_s x_s^T (both lag
directions: the transposed terms), C = (X^T X)^-1 S (X^T X)^-1 n / (n - p), L twice the first
lag where the residual autocorrelation (np.correlate) falls below 0.05; the double integrator
theta'' = b (u - u_trim) advanced exactly over each held input sample.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from design.identify.intervals import hac
from design.identify import identify

RNG = np.random.default_rng(20)


def _newey_west_by_hand(X, r):
    n, p = X.shape
    max_lag = max(1, n // 4)
    d = r - r.mean()
    acov = np.correlate(d, d, mode="full")[n - 1:n + max_lag] / n
    rho = acov / acov[0]
    lag = next((k for k in range(max_lag + 1) if rho[k] < 0.05), max_lag)
    L = min(max_lag, max(2, 2 * lag))
    S = np.zeros((p, p))
    for t in range(n):
        for s in range(max(0, t - L), min(n, t + L + 1)):
            w = 1.0 - abs(t - s) / (L + 1.0)
            S += w * r[t] * r[s] * np.outer(X[t], X[s])
    XtX_inv = np.linalg.inv(X.T @ X)
    cov = XtX_inv @ S @ XtX_inv * n / (n - p)
    long_run = 1.0 + 2.0 * sum((1.0 - k / (L + 1.0)) * rho[k] for k in range(1, L + 1))
    n_eff = min(n, max(p + 3.0, n / long_run))
    return cov, n_eff, L


def _ar1(n, phi, scale=1.0):
    e = RNG.normal(scale=scale, size=n)
    out = np.empty(n)
    out[0] = e[0]
    for i in range(1, n):
        out[i] = phi * out[i - 1] + e[i]
    return out


@pytest.mark.parametrize("phi", [0.0, 0.6, 0.9])
def test_newey_west_covariance_matches_a_plain_double_loop(phi):
    n = 400
    # regressors with different autocorrelations, so the lag products are not symmetric
    X = np.column_stack([np.ones(n), np.sin(np.arange(n) * 0.05), _ar1(n, 0.8), _ar1(n, -0.3)])
    r = _ar1(n, phi, scale=0.1)
    cov, n_eff = hac(X, r)
    ref, n_eff_ref, L = _newey_west_by_hand(X, r)
    assert cov == pytest.approx(ref, rel=1e-9, abs=1e-14)
    assert cov == pytest.approx(cov.T, rel=1e-12, abs=1e-16)
    assert n_eff == pytest.approx(n_eff_ref, rel=1e-9)
    if phi >= 0.6:
        assert L > 2 and n_eff < 0.8 * n
    # dropping the transposed lag terms changes the covariance visibly
    G = sum((1.0 - k / (L + 1.0)) * (X[k:] * r[k:, None]).T @ (X[:-k] * r[:-k, None])
            for k in range(1, L + 1))
    assert np.abs(G - G.T).max() > 1e-3 * np.abs(G).max()


def test_newey_west_with_white_residuals_is_near_the_ols_covariance():
    n = 2000
    X = np.column_stack([np.ones(n), RNG.normal(size=n)])
    r = RNG.normal(scale=0.5, size=n)
    cov, n_eff = hac(X, r)
    ols = 0.25 * np.linalg.inv(X.T @ X)
    assert np.diag(cov) == pytest.approx(np.diag(ols), rel=0.25)
    assert n_eff > 0.7 * n


# ------------------------------------------------------------------------------ the trim
def _double_integrator_log(b, u_trim, u, dt, y0=0.1):
    """theta'' = b (u - u_trim), u held over each sample, exact."""
    y = np.empty(u.size)
    th, w = y0, 0.0
    for i, ui in enumerate(u):
        y[i] = th
        a = b * (ui - u_trim)
        th, w = th + w * dt + 0.5 * a * dt * dt, w + a * dt
    return y


def _prbs(n, hold, amp, seed):
    rng = np.random.default_rng(seed)
    levels = rng.choice([-amp, amp], size=n // hold + 1)
    return np.repeat(levels, hold)[:n]


@pytest.mark.parametrize("u_trim", [0.05, -0.08])
def test_known_input_offset_is_recovered_with_its_sign(u_trim):
    """The log starts at rest at u = 0 (not the trim): the fit's constant acceleration d
    must give trim_input = u_op - d / b = u_trim (a flipped sign gives -u_trim)."""
    b, dt, n = 18.0, 0.01, 600
    u = np.concatenate([np.zeros(50), _prbs(n - 50, 15, 0.1, seed=3)])
    u_all = u + 0.0
    # the angle drifts from the start: u_op = 0 is not the trim
    y = _double_integrator_log(b, u_trim, u_all, dt)
    t = np.arange(n) * dt
    ident = identify(t, u_all, y, model="double-integrator", max_delay=0.05)
    assert ident.operating_point[0] == pytest.approx(0.0, abs=1e-12)
    assert ident.input_gain.value == pytest.approx(b, rel=1e-3)
    assert ident.trim_input == pytest.approx(u_trim, rel=1e-3, abs=1e-5)
    assert ident.bias == pytest.approx(b * (0.0 - u_trim), rel=1e-3)
    assert ident.dead_time_s.value == pytest.approx(0.0, abs=1e-3)
    assert ident.fit.r2 > 0.9999
    # the interval (no noise: model error only) is narrow and not empty
    lo, hi = ident.input_gain.ci95
    assert lo < ident.input_gain.value < hi and hi - lo < 0.01 * b


def test_trim_with_a_nonzero_operating_input_and_a_dead_time():
    b, dt, n, u_trim, u_op = 25.0, 0.01, 700, 0.32, 0.3
    steps = _prbs(n - 60, 12, 0.05, seed=9)
    u = np.concatenate([np.full(60, u_op), u_op + steps])
    delay = 3                                   # 30 ms: whole samples
    u_delayed = np.concatenate([np.full(delay, u_op), u[:-delay]])
    y = _double_integrator_log(b, u_trim, u_delayed, dt, y0=-0.2)
    t = np.arange(n) * dt
    ident = identify(t, u, y, model="double-integrator", max_delay=0.1)
    assert ident.operating_point[0] == pytest.approx(u_op)
    assert ident.dead_time_s.value == pytest.approx(0.03, abs=2e-4)
    assert ident.input_gain.value == pytest.approx(b, rel=2e-3)
    assert ident.trim_input == pytest.approx(u_trim, rel=2e-3)
    assert ident.trim_input > u_op
