"""The state-variable-filter least squares: the start of the output-error refinement.

Both sides of ``theta'' = -a1 theta' - a0 theta + b u(t - tau) + d`` pass through the same
filter ``F(s) = 1 / (s + lambda)^3`` (the three states of one filter, so no derivative of data
is taken); the filtered equation is linear in ``(b, a1, a0, d, theta(0), c)`` and solved, for a
fixed ``tau``, as a constrained least-squares problem (``b, a1, a0 >= 0``; cvxpy on the
QR-reduced problem when a constraint binds).  ``tau`` minimizes the residual over a grid of
whole samples and a golden-section search between the best one's neighbours; its interval is
the F-test profile of the residual.  See :mod:`design.identify` for the method's assumptions.
"""

from __future__ import annotations

import math

import numpy as np

from design.identify.intervals import hac, profile_limit
from design.identify.linear import foh, recur, zoh

__all__ = ["DEFAULT_FILTER", "STRUCTURES", "least_squares"]

#: Default state-variable-filter constant lambda (rad/s).
DEFAULT_FILTER = 2.0 * math.pi * 2.0
#: Model structures of the regression: which of ``(a1, a0)`` are estimated.
STRUCTURES = {"double-integrator": (False, False), "damped-integrator": (True, False),
              "pendulum": (True, True)}


def _filter_matrices(lam: float):
    A = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [-lam ** 3, -3.0 * lam ** 2, -3.0 * lam]])
    B = np.array([0.0, 0.0, 1.0])
    return A, B


def _svf_held(u: np.ndarray, lam: float, dt: float) -> np.ndarray:
    """States ``(F u, s F u, s^2 F u) / 1`` of ``F = 1/(s+lam)^3`` at the samples, ``u`` held."""
    A, B = _filter_matrices(lam)
    Phi, G = zoh(A, B, dt)
    return recur(Phi, np.outer(u[:-1], G))


def _svf_linear(y: np.ndarray, lam: float, dt: float) -> np.ndarray:
    """The same filter with ``y`` linear between samples (first-order hold)."""
    A, B = _filter_matrices(lam)
    Phi, G0, G1 = foh(A, B, dt)
    return recur(Phi, np.outer(y[:-1], G0) + np.outer(np.diff(y), G1))


def _delayed(Xu: np.ndarray, u: np.ndarray, tau: float, lam: float, dt: float) -> np.ndarray:
    """``[F u](t_k - tau)`` for the held input (zero before the first sample), exactly."""
    n = Xu.shape[0]
    m = int(math.floor(tau / dt + 1e-9))
    f = tau / dt - m
    if f < 1e-9:
        f = 0.0
    out = np.zeros(n)
    if f == 0.0:
        if m < n:
            out[m:] = Xu[:n - m, 0]
        return out
    # t_k - tau = t_j + (1 - f) dt with j = k - m - 1: propagate the state at t_j over (1-f) dt
    A, B = _filter_matrices(lam)
    Phi, G = zoh(A, B, (1.0 - f) * dt)
    j0 = m + 1
    if j0 < n:
        states = Xu[:n - j0] @ Phi[0] + G[0] * u[:n - j0]
        out[j0:] = states
    return out


def _ic_regressors(t0: np.ndarray, lam: float):
    """``g1 = L^-1{s F}``, ``g2 = L^-1{F}``, ``g3 = L^-1{F / s}`` (``F = 1/(s+lam)^3``) at
    the times ``t0`` from 0: the initial conditions and a constant from the first sample on."""
    lt = lam * t0
    e = np.exp(-lt)
    g2 = 0.5 * t0 ** 2 * e
    g1 = t0 * e - lam * g2
    # 1 - e (1 + lt + lt^2/2) without cancellation for small lt
    small = lt < 0.1
    g3 = np.empty_like(t0)
    g3[~small] = (1.0 - e[~small] * (1.0 + lt[~small] + 0.5 * lt[~small] ** 2)) / lam ** 3
    x = lt[small]
    g3[small] = (x ** 3 / 6.0 - x ** 4 / 8.0 + x ** 5 / 20.0 - x ** 6 / 72.0) / lam ** 3
    return g1, g2, g3


class _Regression:
    """The SVF regression of one log for one model and filter constant (delay varies)."""

    def __init__(self, t0, u, y, dt, lam, model):
        self.dt, self.lam, self.model, self.u = dt, lam, model, u
        Xy = _svf_linear(y, lam, dt)
        self.Xu = _svf_held(u, lam, dt)
        g1, g2, g3 = _ic_regressors(t0, lam)
        self.z = Xy[:, 2]
        damped, stiff = STRUCTURES[model]
        fixed = ([-Xy[:, 1]] if damped else []) + ([-Xy[:, 0]] if stiff else []) + [g3, g1, g2]
        self.fixed = np.column_stack(fixed)
        # b >= 0 (and a1, a0 >= 0): the leading columns; the bias d, theta(0), c are free
        self.n_constrained = 1 + int(damped) + int(stiff)
        self._problem = None
        # the columns that do not depend on tau, scaled and factored once
        self.fixed_scale = _rms(self.fixed)
        self.Qf, self.Rf = np.linalg.qr(self.fixed / self.fixed_scale)
        self.zf = self.Qf.T @ self.z
        self.zz = float(self.z @ self.z)

    def column(self, tau):
        """The regressor of the delayed input, ``[F u](t - tau)``."""
        return _delayed(self.Xu, self.u, tau, self.lam, self.dt)

    def design(self, tau):
        return np.column_stack([self.column(tau), self.fixed])

    def solve(self, v, *, force_cvxpy=False):
        """Constrained least squares with the input column ``v``; returns ``(theta, rss)``.

        ``[v, fixed] = Q M`` with ``Q = [q, Q_f]`` orthonormal (``q`` the part of ``v``
        orthogonal to the fixed columns), so the problem is the ``p x p`` one
        ``min |M theta - Q^T z|^2`` plus the constant ``|z|^2 - |Q^T z|^2``.
        """
        sv = _rms(v[:, None])[0]
        vs = v / sv
        w = self.Qf.T @ vs
        perp = vs - self.Qf @ w
        rho = float(np.linalg.norm(perp))
        p = 1 + self.Rf.shape[1]
        M = np.zeros((p, p))
        M[1:, 0], M[1:, 1:] = w, self.Rf
        d = np.empty(p)
        d[1:] = self.zf
        if rho > 1e-9 * max(1.0, float(np.linalg.norm(w))):
            M[0, 0] = rho
            d[0] = float(perp @ self.z) / rho
        else:   # the input column lies in the span of the others: b is not identifiable
            d[0] = 0.0
        rss0 = self.zz - float(d @ d)
        theta_s = np.linalg.lstsq(M, d, rcond=None)[0]
        k = self.n_constrained
        if force_cvxpy or np.any(theta_s[:k] < 0):
            theta_s = self._cvx(M, d)
        r = M @ theta_s - d
        scale = np.concatenate([[sv], self.fixed_scale])
        return theta_s / scale, max(rss0, 0.0) + float(r @ r)

    def _cvx(self, R, d):
        import cvxpy as cp

        p = R.shape[1]
        if self._problem is None:
            Rp, dp = cp.Parameter((p, p)), cp.Parameter(p)
            th = cp.Variable(p)
            prob = cp.Problem(cp.Minimize(cp.sum_squares(Rp @ th - dp)),
                              [th[:self.n_constrained] >= 0])
            self._problem = (prob, Rp, dp, th)
        prob, Rp, dp, th = self._problem
        Rp.value, dp.value = R, d
        solver = "CLARABEL" if "CLARABEL" in cp.installed_solvers() else None
        try:
            prob.solve(solver=solver)
        except cp.error.SolverError:
            prob.solve()
        if th.value is None:  # pragma: no cover - a 5-variable QP
            raise RuntimeError(f"the constrained least-squares problem failed ({prob.status})")
        theta = np.array(th.value, dtype=float)
        theta[:self.n_constrained] = np.maximum(theta[:self.n_constrained], 0.0)
        return theta


def _rms(X: np.ndarray) -> np.ndarray:
    """Column RMS values (1 for an all-zero column)."""
    scale = np.sqrt(np.mean(X ** 2, axis=0))
    scale[scale == 0] = 1.0
    return scale


def _golden(f, lo, hi, *, tol):
    g = (math.sqrt(5.0) - 1.0) / 2.0
    a, b = lo, hi
    c, d = b - g * (b - a), a + g * (b - a)
    fc, fd = f(c), f(d)
    while b - a > tol:
        if fc <= fd:
            b, d, fd = d, c, fc
            c = b - g * (b - a)
            fc = f(c)
        else:
            a, c, fc = c, d, fd
            d = a + g * (b - a)
            fd = f(d)
    return (c, fc) if fc <= fd else (d, fd)



def _fit(t0, ud, yd, dt, lam, model, max_delay):
    """Least squares over the delay grid; a dict of theta, cov, n_eff, tau, tau_ci, rss."""
    reg = _Regression(t0, ud, yd, dt, lam, model)
    cache: dict[float, float] = {}

    def rss(tau):
        tau = min(max(float(tau), 0.0), max_delay)
        if tau not in cache:
            cache[tau] = reg.solve(reg.column(tau))[1]
        return cache[tau]

    n_grid = int(math.floor(max_delay / dt + 1e-9))
    step = max(1, int(math.ceil((n_grid + 1) / 400)))
    grid = [m * dt for m in range(0, n_grid + 1, step)]
    if grid[-1] < max_delay - 1e-12:
        grid.append(max_delay)
    values = [rss(tau) for tau in grid]
    i = int(np.argmin(values))
    lo = grid[max(i - 1, 0)] if step > 1 else max(grid[i] - dt, 0.0)
    hi = grid[min(i + 1, len(grid) - 1)] if step > 1 else min(grid[i] + dt, max_delay)
    if hi - lo > 0:
        tau, best = _golden(rss, lo, hi, tol=1e-4 * dt)
        if values[i] < best:
            tau, best = grid[i], values[i]
    else:
        tau, best = grid[i], values[i]
    X = reg.design(tau)
    theta, rss_min = reg.solve(X[:, 0], force_cvxpy=True)
    r = reg.z - X @ theta
    cov, n_eff = hac(X, r)
    # profile of the residual: tau's interval by the F-test of one parameter
    limit = profile_limit(rss_min, n_eff, X.shape[1])
    tau_ci = (_profile_edge(rss, tau, 0.0, limit, dt), _profile_edge(rss, tau, max_delay, limit,
                                                                     dt))
    return {"theta": theta, "cov": cov, "n_eff": n_eff, "tau": tau, "tau_ci": tau_ci,
            "rss": rss_min, "n": int(r.size)}


def _profile_edge(rss, tau, end, limit, dt):
    """The point between ``tau`` and ``end`` where ``rss`` crosses ``limit`` (or ``end``)."""
    direction = 1.0 if end > tau else -1.0
    inside = tau
    step = 0.25 * dt
    while True:
        probe = inside + direction * step
        if direction * (probe - end) >= 0:
            if rss(end) <= limit:
                return float(end)
            outside = end
            break
        if rss(probe) > limit:
            outside = probe
            break
        inside = probe
        step *= 2.0
    for _ in range(30):   # bisection to a 1e-9 fraction of the bracket
        mid = 0.5 * (inside + outside)
        if rss(mid) <= limit:
            inside = mid
        else:
            outside = mid
        if abs(outside - inside) < 1e-4 * dt:
            break
    return float(inside)




def least_squares(t0, ud, yd, dt, *, model: str, max_delay: float,
                  filter_bandwidth: float | None):
    """The SVF least-squares fit of a deviation log.

    Parameters
    ----------
    t0 : ndarray (N,)
        Times from 0 (s).
    ud, yd : ndarray (N,)
        Deviation input and angle (rad).
    dt : float
    model : {'double-integrator', 'damped-integrator', 'pendulum'}
    max_delay : float
        Upper end of the dead-time search (s).
    filter_bandwidth : float or None
        lambda (rad/s); default ``2 pi * 2 Hz`` (at most ``0.5 / dt``), raised to twice the
        fitted natural frequency when that is higher (one refit).

    Returns
    -------
    dict
        ``b, a1, a0, bias, initial (theta0, rate0), tau, tau_ci, cov (of the regression's
        leading parameters), n_eff, lam, rss``.
    """
    lam = float(filter_bandwidth) if filter_bandwidth is not None \
        else min(DEFAULT_FILTER, 0.5 / dt)
    fit = _fit(t0, ud, yd, dt, lam, model, max_delay)
    if filter_bandwidth is None and STRUCTURES[model][1]:
        wn = math.sqrt(max(fit["theta"][2], 0.0))
        if 2.0 * wn > lam and 2.0 * wn * dt <= 0.5:
            lam = 2.0 * wn
            fit = _fit(t0, ud, yd, dt, lam, model, max_delay)
    damped, stiff = STRUCTURES[model]
    theta = fit["theta"]
    names = ["b"] + (["a1"] if damped else []) + (["a0"] if stiff else []) \
        + ["bias", "y0", "c"]
    vals = dict(zip(names, (float(v) for v in theta)))
    a1 = vals.get("a1", 0.0)
    y0, c = vals["y0"], vals["c"]
    return {"b": vals["b"], "a1": a1, "a0": vals.get("a0", 0.0), "bias": vals["bias"],
            "initial": (y0, c - a1 * y0), "tau": float(fit["tau"]),
            "tau_ci": tuple(float(v) for v in fit["tau_ci"]), "cov": fit["cov"],
            "names": tuple(names), "n_eff": fit["n_eff"], "lam": lam, "rss": fit["rss"]}
