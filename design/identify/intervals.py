"""Interval arithmetic of the identification: Student-t quantiles, residual autocorrelation,
the Newey-West (Bartlett-kernel) covariance of a least-squares fit and the effective sample
size (NumPy only, no SciPy).

For a fit with residuals ``r`` and the Jacobian (or regressor matrix) ``X`` of the model's
prediction, ``C = (X^T X)^-1 S (X^T X)^-1`` with ``S`` the kernel-weighted sum of the lagged
products of ``x_t r_t`` up to ``L`` lags, ``L`` twice the lag where the residual autocorrelation
first falls below 0.05; with white residuals this is ``sigma^2 (X^T X)^-1``.  The effective
sample size ``n_eff = N / sum_l w_l rho_l`` sets the degrees of freedom of the t quantile and
of the F test of the dead time's profile.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["Z975", "t_quantile", "autocorrelation", "hac", "profile_limit"]

Z975 = 1.959963984540054


def t_quantile(nu: float) -> float:
    """Two-sided 95 % Student-t quantile (Cornish-Fisher in 1/nu; the normal one for nu -> inf)."""
    z = Z975
    nu = max(float(nu), 3.0)
    return (z + (z ** 3 + z) / (4 * nu) + (5 * z ** 5 + 16 * z ** 3 + 3 * z) / (96 * nu ** 2)
            + (3 * z ** 7 + 19 * z ** 5 + 17 * z ** 3 - 15 * z) / (384 * nu ** 3))


def autocorrelation(r: np.ndarray, max_lag: int) -> np.ndarray:
    n = r.size
    size = 1 << int(math.ceil(math.log2(2 * n)))
    spec = np.fft.rfft(r - r.mean(), size)
    acov = np.fft.irfft(spec * np.conj(spec), size)[:max_lag + 1] / n
    return acov / acov[0] if acov[0] > 0 else np.zeros(max_lag + 1)


def hac(X: np.ndarray, r: np.ndarray):
    """Newey-West covariance of least squares and the effective sample size."""
    n, p = X.shape
    max_lag = max(1, n // 4)
    rho = autocorrelation(r, max_lag)
    below = np.flatnonzero(rho < 0.05)
    lag = int(below[0]) if below.size else max_lag
    L = int(min(max_lag, max(2, 2 * lag)))
    w = 1.0 - np.arange(L + 1) / (L + 1.0)
    Xr = X * r[:, None]
    S = Xr.T @ Xr
    for ell in range(1, L + 1):
        G = Xr[ell:].T @ Xr[:-ell]
        S += w[ell] * (G + G.T)
    XtX_inv = np.linalg.pinv(X.T @ X)
    cov = XtX_inv @ S @ XtX_inv * (n / max(n - p, 1))
    long_run = 1.0 + 2.0 * float(np.sum(w[1:] * rho[1:L + 1]))
    n_eff = float(min(n, max(p + 3.0, n / max(long_run, 1e-12))))
    return cov, n_eff




def profile_limit(rss_min: float, n_eff: float, n_params: int) -> float:
    """The 95 % limit of a one-parameter profile of the residual sum of squares:
    ``RSS_min (1 + F_{1,nu} / nu)``, ``F_{1,nu} = t_{nu}^2``, ``nu = n_eff - p - 1``."""
    nu = max(n_eff - n_params - 1, 1.0)
    return rss_min * (1.0 + t_quantile(nu) ** 2 / nu)
