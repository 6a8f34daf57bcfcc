"""Output-error (prediction-error) refinement of the axis model with CasADi + IPOPT.

The least-squares fit of :mod:`design.identify.least_squares` minimizes an *equation* error;
this module refines it to the numbers that best predict the *angle*: it simulates

.. math::

    \\ddot\\theta = b\\, u(t - \\tau) - a_1 \\dot\\theta - a_0 \\theta + d

from the logged input (zero-order hold, the dead time ``tau = (m + f) dt`` split into whole
samples ``m`` and a fraction ``f``: each sample interval is integrated in two pieces, ``f dt``
with ``u[k - m - 1]`` and ``(1 - f) dt`` with ``u[k - m]``, one classical Runge-Kutta step
each, which is exact to ``(omega dt)^5 / 120``) and minimizes ``sum (y - y_sim)^2`` over
``p = (b, a1, a0, d)`` and the initial state.

Segments (``k``-step-ahead criterion): the log may be cut into segments of ``L`` samples,
each with its own initial state (a nuisance parameter) and the model parameters shared.  With
one segment this is the open-loop output error (pendulum axes); with segments of a few seconds
it is the ``L``-step-ahead prediction error, the criterion that suits an integrator (yaw: no
restoring moment, so an open-loop simulation drifts from any small error in the bias or the
input).

Derivatives: the recursion carries the exact parametric sensitivities ``J = dy_sim/dq`` of
the local parameters ``q = (p, x0)`` (CasADi differentiates the step symbolically), so the
gradient ``-2 J^T r`` is exact and costs one forward sweep; IPOPT gets it through ``grad_f``
and the Gauss-Newton Hessian ``2 J^T J`` through ``hess_lag`` (the neglected term ``-2 sum_k
r_k d^2 y_k / dq^2`` vanishes with the residuals of a consistent fit; carrying the second
sensitivities made each iteration six times dearer for the same optimum).  The
dead time is not a decision variable: it is profiled (:func:`profile`).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

from design.identify.linear import delayed_input, split_delay

__all__ = ["OutputErrorFit", "fit_output_error", "predict"]

_NP = 4          # b, a1, a0, d
_NQ = _NP + 2    # local parameters of one segment: (b, a1, a0, d, theta0, omega0)


@dataclass(frozen=True, eq=False)
class OutputErrorFit:
    """One output-error fit at a fixed dead time.

    Attributes
    ----------
    params : ndarray (4,)
        ``(b, a1, a0, d)``.
    initial : ndarray (n_seg, 2)
        Deviation angle (rad) and rate (rad/s) at the start of each segment.
    rss : float
        ``sum (y - y_sim)^2`` over the fitted samples (rad^2).
    y_sim : ndarray (n_seg * L,)
        The simulated deviation angle of the fitted samples.
    jacobian : ndarray (n_seg * L, 4 + 2 n_seg)
        ``d y_sim / d (p, x0_1, ..., x0_S)``.
    tau : float
    success : bool
        IPOPT's verdict.
    iterations : int
    """

    params: np.ndarray
    initial: np.ndarray
    rss: float
    y_sim: np.ndarray
    jacobian: np.ndarray
    tau: float
    success: bool
    iterations: int


@functools.lru_cache(maxsize=4)
def _step_functions(dt: float):
    """The Runge-Kutta step ``(x, v, w, s, f) -> x+`` and its sensitivity-augmented form
    ``(z, v, w, s, f) -> z+`` with ``z = (x, vec dx/dw)``."""
    import casadi as ca

    x = ca.SX.sym("x", 2)
    v = ca.SX.sym("v", 2)                    # (u[k-m-1], u[k-m])
    w = ca.SX.sym("w", _NQ)                  # scaled local parameters
    s = ca.SX.sym("s", _NQ)                  # their scales
    f = ca.SX.sym("f")                       # fractional delay
    q = s * w
    b, a1, a0, d = q[0], q[1], q[2], q[3]

    def rhs(xx, u):
        return ca.vertcat(xx[1], b * u - a1 * xx[1] - a0 * xx[0] + d)

    def rk4(xx, u, h):
        k1 = rhs(xx, u)
        k2 = rhs(xx + 0.5 * h * k1, u)
        k3 = rhs(xx + 0.5 * h * k2, u)
        k4 = rhs(xx + h * k3, u)
        return xx + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)

    xn = rk4(rk4(x, v[0], f * dt), v[1], (1.0 - f) * dt)
    S = ca.SX.sym("S", 2, _NQ)               # dx/dw
    Sn = ca.jacobian(xn, x) @ S + ca.jacobian(xn, w)
    z = ca.vertcat(x, ca.vec(S))
    zn = ca.vertcat(xn, ca.vec(Sn))
    opts = _jit_options()
    try:
        plain = ca.Function("oe_step", [x, v, w, s, f], [xn], opts)
        aug = ca.Function("oe_step_aug", [z, v, w, s, f], [zn], opts)
    except RuntimeError:   # no C compiler: CasADi's virtual machine, about twice slower
        plain = ca.Function("oe_step", [x, v, w, s, f], [xn])
        aug = ca.Function("oe_step_aug", [z, v, w, s, f], [zn])
    return plain, aug


@functools.lru_cache(maxsize=1)
def _jit_directory() -> str:
    """A private temporary folder for the compiled steps (removed at exit), never the cwd."""
    import atexit
    import shutil
    import tempfile

    folder = tempfile.mkdtemp(prefix="hover_identify_jit_")

    def cleanup():   # free the compiled functions (CasADi removes its files), then the folder
        import gc

        _solver.cache_clear()
        _step_functions.cache_clear()
        gc.collect()
        shutil.rmtree(folder, ignore_errors=True)

    atexit.register(cleanup)
    return folder


def _jit_options() -> dict:
    """Compile the two step functions with the system's C compiler (``HOVER_NO_JIT=1``: do
    not); the per-sample sweeps are then about twice as fast.  Sources and objects go to a
    private temporary folder."""
    import os

    if os.environ.get("HOVER_NO_JIT"):
        return {}
    return {"jit": True, "compiler": "shell", "jit_name": "hover_oe_step",
            "jit_temp_suffix": True,
            "jit_options": {"flags": ["-O2"], "verbose": False,
                            "directory": _jit_directory() + os.sep}}


@functools.lru_cache(maxsize=8)
def _solver(dt: float, n_seg: int, length: int):
    """IPOPT for ``n_seg`` segments of ``length`` samples (cached: data are parameters)."""
    import casadi as ca

    plain, aug = _step_functions(dt)
    L = length
    w = ca.MX.sym("w", _NQ)
    s = ca.MX.sym("s", _NQ)
    f = ca.MX.sym("f")
    V = ca.MX.sym("V", 2, L - 1)
    Y = ca.MX.sym("Y", L, 1)
    scale = ca.MX.sym("c")                   # objective scale (rad^2)
    x0 = s[4:6] * w[4:6]
    # plain simulation: the objective
    X = plain.mapaccum("oe_sim", L - 1)(x0, V, w, s, f)
    y = ca.vertcat(x0[0], X[0, :].T)
    r = Y - y
    seg_f = ca.Function("oe_seg_f", [w, s, f, V, Y, scale], [ca.sumsqr(r) / scale, y])
    # augmented with the exact sensitivities: gradient and Gauss-Newton Hessian
    z0 = ca.vertcat(x0, ca.vec(ca.horzcat(ca.MX.zeros(2, _NP), ca.diag(s[4:6]))))
    Z = aug.mapaccum("oe_sens", L - 1)(z0, V, w, s, f)
    Z = ca.horzcat(z0, Z)                    # (2 + 2 NQ) x L
    ra = Y - Z[0, :].T
    J = Z[2::2, :]                           # NQ x L: dy/dw
    g = -2.0 * (J @ ra) / scale
    H = 2.0 * (J @ J.T) / scale
    seg_gh = ca.Function("oe_seg_gh", [w, s, f, V, Y, scale], [ca.sumsqr(ra) / scale, g, H, J])
    # all segments: shared (b, a1, a0, d), each its own initial state
    S_ = n_seg
    wg = ca.MX.sym("wg", _NP + 2 * S_)
    sp = ca.MX.sym("sp", _NQ)
    fp = ca.MX.sym("fp")
    Vp = ca.MX.sym("Vp", 2, (L - 1) * S_)
    Yp = ca.MX.sym("Yp", L, S_)
    cp = ca.MX.sym("cp")
    Wloc = ca.vertcat(ca.repmat(wg[:_NP], 1, S_), ca.reshape(wg[_NP:], 2, S_))  # NQ x S
    fs, ys = seg_f.map(S_)(Wloc, sp, fp, Vp, Yp, cp)
    fa, gs, Hs, Js = seg_gh.map(S_)(Wloc, sp, fp, Vp, Yp, cp)
    obj = ca.sum2(fs)
    grad = ca.vertcat(ca.sum2(gs[:_NP, :]), ca.vec(gs[_NP:, :]))
    blocks = [Hs[:, i * _NQ:(i + 1) * _NQ] for i in range(S_)]
    Hpp = functools.reduce(lambda a, bb: a + bb, [B[:_NP, :_NP] for B in blocks])
    Hpx = ca.horzcat(*[B[:_NP, _NP:] for B in blocks])
    Hxx = ca.diagcat(*[B[_NP:, _NP:] for B in blocks])
    Hfull = ca.vertcat(ca.horzcat(Hpp, Hpx), ca.horzcat(Hpx.T, Hxx))
    P = ca.vertcat(sp, fp, ca.vec(Vp), ca.vec(Yp), cp)
    lam_f = ca.MX.sym("lam_f")
    lam_g = ca.MX.sym("lam_g", 0, 1)
    grad_f = ca.Function("grad_f", [wg, P], [ca.sum2(fa), grad], ["x", "p"], ["f", "grad"])
    hess = ca.Function("hess_lag", [wg, P, lam_f, lam_g], [ca.triu(lam_f * Hfull)],
                       ["x", "p", "lam_f", "lam_g"], ["triu_hess_gamma_x_x"])
    nlp = {"x": wg, "p": P, "f": obj}
    # The objective is scaled by the noise variance: a change of 1 is about one standard error
    # of the estimates.  A gradient of 1e-6 leaves less than 1e-12 of it; when the rounding of
    # a sweep over the log keeps the gradient above that (noise-free or very long logs), two
    # steps that change the objective by less than 1e-10 of it end the fit ("acceptable").
    opts = {"ipopt.print_level": 0, "print_time": 0, "ipopt.sb": "yes",
            "ipopt.tol": 1e-6, "ipopt.acceptable_tol": 1e3, "ipopt.acceptable_iter": 2,
            "ipopt.acceptable_obj_change_tol": 1e-10,
            "ipopt.nlp_scaling_method": "none", "ipopt.max_iter": 60, "grad_f": grad_f,
            "hess_lag": hess}
    solver = ca.nlpsol("oe", "ipopt", nlp, opts)
    out = ca.Function("oe_out", [wg, P], [ys, Js, fa])
    return solver, out


def fit_output_error(ud: np.ndarray, yd: np.ndarray, dt: float, tau: float, *,
                     start: np.ndarray, start_initial: np.ndarray, segment: int | None,
                     free: tuple[bool, bool, bool, bool], noise_var: float,
                     before: float = 0.0) -> OutputErrorFit:
    """Minimize the angle error at the dead time ``tau``.

    Parameters
    ----------
    ud, yd : ndarray (N,)
        Deviation input and angle (rad).
    dt : float
        Sampling interval (s).
    tau : float
        Dead time (s).
    start : ndarray (4,)
        ``(b, a1, a0, d)`` to start from (the least-squares estimate).
    start_initial : ndarray (2,)
        Initial deviation angle and rate of the whole log (segments start from the angle
        sample and this rate scale).
    segment : int or None
        Samples per segment (``None``: one segment, the open-loop output error).
    free : 4 bools
        Which of ``(b, a1, a0, d)`` are estimated (the others stay at ``start``, 0 for a
        double integrator's damping and stiffness, or yaw's stiffness).
    noise_var : float
        Scale of the objective (rad^2; the least-squares residual variance).
    before : float
        The input before the first sample.

    Returns
    -------
    OutputErrorFit
    """
    n = yd.size
    L = n if segment is None else int(segment)
    n_seg = max(1, n // L)
    used = n_seg * L
    m, frac = split_delay(tau, dt)
    v_prev, v_now = delayed_input(ud, m, before=before)
    V = np.vstack([v_prev, v_now])                     # 2 x (N - 1)
    # per segment the L - 1 intervals after its first sample
    Vs = np.hstack([V[:, i * L:i * L + L - 1] for i in range(n_seg)])
    Ys = yd[:used].reshape(n_seg, L).T                 # L x S
    start = np.asarray(start, dtype=float)
    span = max(float(np.ptp(yd)), 1e-6)
    s_p = np.array([max(abs(start[0]), 1e-6), max(abs(start[1]), 0.1),
                    max(abs(start[2]), 0.1), max(abs(start[3]), 1e-3 * max(abs(start[0]), 1.0))])
    s = np.concatenate([s_p, [span, span * max(1.0, math.sqrt(max(start[2], 0.0)))]])
    w0 = np.zeros(_NP + 2 * n_seg)
    w0[:_NP] = start / s_p
    rate0 = float(start_initial[1])
    for i in range(n_seg):
        w0[_NP + 2 * i] = (yd[i * L] if i else float(start_initial[0])) / s[4]
        w0[_NP + 2 * i + 1] = (rate0 if i == 0 else _rate(yd, i * L, dt)) / s[5]
    lbx = np.full(w0.size, -np.inf)
    ubx = np.full(w0.size, np.inf)
    for j in range(_NP):
        if not free[j]:
            lbx[j] = ubx[j] = w0[j]
    scale = max(float(noise_var), 1e-16) * used
    P = np.concatenate([s, [frac], Vs.ravel(order="F"), Ys.ravel(order="F"), [scale]])
    solver, out = _solver(float(dt), n_seg, L)
    # the signs b, a1, a0 >= 0 are bounds only when they bind: an interior optimum is found
    # in a few Gauss-Newton steps without a barrier
    sol = solver(x0=w0, p=P, lbx=lbx, ubx=ubx)
    wopt = np.asarray(sol["x"], dtype=float).ravel()
    if np.any(wopt[:3] < 0):
        lbx[:3] = np.minimum(0.0, ubx[:3])
        sol = solver(x0=np.maximum(w0, np.where(np.arange(w0.size) < 3, 1e-6, -np.inf)),
                     p=P, lbx=lbx, ubx=ubx)
        wopt = np.asarray(sol["x"], dtype=float).ravel()
    stats = solver.stats()
    ys, Js, _ = out(wopt, P)
    ys = np.asarray(ys, dtype=float)                   # L x S
    Js = np.asarray(Js, dtype=float)                   # NQ x (L S)
    y_sim = ys.T.ravel()
    # global Jacobian of y_sim w.r.t. the physical parameters (unscaled)
    Jac = np.zeros((used, _NP + 2 * n_seg))
    for i in range(n_seg):
        block = Js[:, i * L:(i + 1) * L].T             # L x NQ, per scaled w
        Jac[i * L:(i + 1) * L, :_NP] = block[:, :_NP] / s_p
        Jac[i * L:(i + 1) * L, _NP + 2 * i:_NP + 2 * i + 2] = block[:, _NP:] / s[4:6]
    for j in range(_NP):
        if not free[j]:
            Jac[:, j] = 0.0
    params = wopt[:_NP] * s_p
    initial = (wopt[_NP:].reshape(n_seg, 2) * s[4:6])
    res = yd[:used] - y_sim
    return OutputErrorFit(params=params, initial=initial, rss=float(res @ res), y_sim=y_sim,
                          jacobian=Jac, tau=float(tau),
                          success=bool(stats.get("success", False)),
                          iterations=int(stats.get("iter_count", 0)))


def _rate(y: np.ndarray, k: int, dt: float) -> float:
    """A rough rate at sample ``k`` (a least-squares line over 11 samples) for a start."""
    lo, hi = max(0, k - 5), min(y.size, k + 6)
    tt = np.arange(lo, hi) * dt
    return float(np.polyfit(tt, y[lo:hi], 1)[0]) if hi - lo >= 2 else 0.0


def predict(ud: np.ndarray, dt: float, tau: float, params, initial, *, length: int,
            before: float = 0.0) -> np.ndarray:
    """The simulated deviation angle of segments of ``length`` samples (``initial``: one
    state per segment) at the dead time ``tau`` with ``params = (b, a1, a0, d)``."""
    initial = np.atleast_2d(np.asarray(initial, dtype=float))
    n_seg, L = initial.shape[0], int(length)
    m, frac = split_delay(tau, dt)
    v_prev, v_now = delayed_input(ud, m, before=before)
    V = np.vstack([v_prev, v_now])
    Vs = np.hstack([V[:, i * L:i * L + L - 1] for i in range(n_seg)])
    s = np.ones(_NQ)
    w = np.concatenate([np.asarray(params, dtype=float), initial.ravel()])
    P = np.concatenate([s, [frac], Vs.ravel(order="F"), np.zeros(L * n_seg), [1.0]])
    _, out = _solver(float(dt), n_seg, L)
    ys, _, _ = out(w, P)
    return np.asarray(ys, dtype=float).T.ravel()
