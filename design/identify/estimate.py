"""``identify``: least squares, then output-error refinement, intervals and the held-out check.

Steps (see :mod:`design.identify` for the model and the conventions):

1. Operating point: the means of input and angle over the samples before the input first
   moves by 5 % of its range (the log's rest segment, typically its first second; the first
   sample when it moves at once) are removed.  The residual trim is the fitted constant
   acceleration ``d``, reported for the absolute model as ``accel_bias = d - b u_op + a0 y_op``.
2. The state-variable-filter least squares (:mod:`design.identify.least_squares`) gives the
   start ``(b, a1, a0, d, tau)``.
3. Output error (:mod:`design.identify.output_error`, CasADi + IPOPT) at each dead time of a
   local grid around the least-squares one (five points ``h`` apart, ``h`` a quarter of the
   least-squares interval of ``tau``, at least half a sample; extended while the minimum lies at
   its edge), a parabola through the three best points for the fractional minimum, a fit
   there, and the 95 % interval of ``tau`` where the profile crosses ``RSS_min (1 + F_{1,nu} /
   nu)`` (secant steps on the profile, each a fit).
4. Intervals of the other numbers: ``t_{nu} sqrt(diag C)`` with the Newey-West covariance
   ``C`` of the output-error Jacobian (the dead time's column included, by a central
   difference, so that its uncertainty widens the others'), ``nu = n_eff - p``.
5. Held out: the same fit on the first 70 % of the log at the estimated dead time, predicting
   the rest (open loop, or ``k`` steps ahead on yaw).

Yaw has no restoring moment: its pendulum model is ``a0 = 0`` (``damped-integrator``) and its
criterion the ``horizon``-ahead prediction error (segments of ``horizon`` seconds, default 2 s,
each from its own fitted state), since an open-loop simulation of an integrator drifts.
"""

from __future__ import annotations

import math

import numpy as np

from design.identify.intervals import hac, profile_limit, t_quantile
from design.identify.least_squares import STRUCTURES, least_squares
from design.identify.linear import simulate
from design.identify.logs import INPUT_UNITS, check_signals, vector
from design.identify.output_error import fit_output_error, predict
from design.identify.results import MODELS, Estimate, Fit, HeldOut, Identification, fit_figures
from design.parameters import ConfigError

__all__ = ["DEFAULT_MAX_DELAY", "DEFAULT_YAW_HORIZON", "HELDOUT_FRACTION", "identify"]

#: Default upper bound of the dead-time search (s).
DEFAULT_MAX_DELAY = 0.2
#: Default horizon of yaw's k-step-ahead criterion (s).
DEFAULT_YAW_HORIZON = 2.0
#: Share of the log the held-out check fits (its first part).
HELDOUT_FRACTION = 0.7


def _operating_point(u, y):
    span = float(np.ptp(u))
    moved = np.flatnonzero(np.abs(u - u[0]) > 0.05 * span)
    k = int(moved[0]) if moved.size else 1
    k = max(k, 1)
    return float(np.mean(u[:k])), float(np.mean(y[:k])), k


def _number(name, value, *, lo=None, allow_none=False):
    if value is None and allow_none:
        return None
    if isinstance(value, bool) or not isinstance(value, (int, float)) \
            or not math.isfinite(value) or (lo is not None and value < lo):
        raise ConfigError([f"{name}: expected a number >= {lo}, got {value!r}"])
    return float(value)


def identify(t, u, y, *, model: str = "double-integrator",
             max_delay: float = DEFAULT_MAX_DELAY, filter_bandwidth: float | None = None,
             input_units: str = "Nm", axis: str | None = None, horizon: float | None = None,
             heldout: bool = True, angle_sign: int = 1) -> Identification:
    """Identify ``theta'' = -a1 theta' - a0 theta + b u(t - tau) + d`` from a logged experiment.

    Parameters
    ----------
    t : array_like (N,)
        Uniformly sampled, strictly increasing times (s).
    u : array_like (N,)
        Input, held between samples (``input_units``).
    y : array_like (N,)
        Angle (rad, our sign).
    model : {'double-integrator', 'pendulum'}
        ``double-integrator`` fixes ``a0 = a1 = 0`` (Eq. 10/44); ``pendulum`` fits both (on
        yaw ``a0 = 0``: no restoring moment).
    max_delay : float
        Upper end of the dead-time search of the least squares (s, default 0.2), at most half
        the record.
    filter_bandwidth : float, optional
        The state-variable-filter constant lambda (rad/s) of the least-squares start.
    input_units : {'V', 'Nm'}
        The input's unit (labels only).
    axis : str, optional
        The axis' name; ``'yaw'`` selects the integrator's model and criterion.
    horizon : float, optional
        Segment length (s) of the k-step-ahead criterion (default on yaw 2 s, at most a third
        of the log; open loop elsewhere).
    heldout : bool
        Run the held-out check (default True).
    angle_sign : int
        Recorded in the result (the sign already applied to ``y``).

    Returns
    -------
    Identification

    Raises
    ------
    ConfigError
        (a ValueError) One line: an option out of range, arrays of different lengths,
        non-finite values, time not strictly increasing or not uniform, fewer than
        :data:`design.identify.logs.MIN_SAMPLES` samples, a constant input or angle, or an
        input that does not excite the angle (no identifiable gain).
    """
    if model not in MODELS:
        raise ConfigError([f"model: expected one of {', '.join(MODELS)}, got {model!r}"])
    if input_units not in INPUT_UNITS:
        raise ConfigError([f"input_units: expected one of {', '.join(INPUT_UNITS)}, "
                           f"got {input_units!r}"])
    t, u, y = vector("t", t), vector("u", u), vector("y", y)
    dt = check_signals(t, u, y)
    duration = float(t[-1] - t[0])
    max_delay = _number("max_delay", max_delay, lo=0)
    if max_delay > duration / 2:
        raise ConfigError([f"max_delay: must be at most half the record ({duration / 2:.6g} s), "
                           f"got {max_delay!r}"])
    if filter_bandwidth is not None and (
            isinstance(filter_bandwidth, bool) or not isinstance(filter_bandwidth, (int, float))
            or not math.isfinite(filter_bandwidth) or not 0 < filter_bandwidth * dt <= 0.5):
        raise ConfigError([f"filter_bandwidth: expected a number in (0, {0.5 / dt:.6g}] rad/s "
                           f"(0.5 / dt), got {filter_bandwidth!r}"])
    structure = model
    if model == "pendulum" and axis == "yaw":
        structure = "damped-integrator"
    horizon = _number("horizon", horizon, lo=0, allow_none=True)
    if horizon is None and axis == "yaw":   # at most a third of a short log
        horizon = min(DEFAULT_YAW_HORIZON, (t.size // 3) * dt)
    segment = None
    if horizon is not None:
        segment = int(round(horizon / dt))
        if segment < 10 or segment * 2 > t.size:
            raise ConfigError([f"horizon: expected 10 samples to half the record "
                               f"({10 * dt:.6g} to {t.size * dt / 2:.6g} s), got {horizon!r}"])
    damped, stiff = STRUCTURES[structure]
    free = (True, damped, stiff, True)

    u_op, y_op, _ = _operating_point(u, y)
    ud, yd, t0 = u - u_op, y - y_op, t - t[0]
    ls = least_squares(t0, ud, yd, dt, model=structure, max_delay=max_delay,
                       filter_bandwidth=filter_bandwidth)
    start = np.array([ls["b"], ls["a1"], ls["a0"], ls["bias"]])
    y_ls = simulate(ls["b"], ls["a1"], ls["a0"], ls["tau"], dt, ud, ls["initial"],
                    bias=ls["bias"])
    noise_var = max(float(np.mean((yd - y_ls) ** 2)), (1e-9 * max(np.ptp(yd), 1e-9)) ** 2)
    if ls["b"] <= 0:
        raise ConfigError(["u: the input does not excite the angle (the fitted gain is 0); "
                           "log a step or PRBS experiment with a larger amplitude"])

    best = _profile(ud, yd, dt, ls, start, noise_var, segment, free, max_delay)
    oe, tau, tau_ci, profile = best["fit"], best["tau"], best["tau_ci"], best["profile"]
    p = oe.params
    # covariance: the Jacobian of the free parameters, the initial states and tau
    used = oe.y_sim.size
    res = yd[:used] - oe.y_sim
    hstep = 0.25 * dt
    L = used if segment is None else segment
    lo_t, hi_t = max(tau - hstep, 0.0), tau + hstep
    dtau = (predict(ud, dt, hi_t, p, oe.initial, length=L)
            - predict(ud, dt, lo_t, p, oe.initial, length=L)) / (hi_t - lo_t)
    keep = [j for j in range(4) if free[j]] + list(range(4, oe.jacobian.shape[1]))
    X = np.column_stack([oe.jacobian[:, keep], dtau])
    cov_full, n_eff = hac(X, res)
    cov = np.zeros((4, 4))
    idx = [j for j in range(4) if free[j]]
    cov[np.ix_(idx, idx)] = cov_full[:len(idx), :len(idx)]
    q = t_quantile(n_eff - X.shape[1])
    half = q * np.sqrt(np.maximum(np.diag(cov), 0.0))

    def est(j, *, clip=True):
        if not free[j]:
            return Estimate(0.0, (0.0, 0.0))
        lo, hi = p[j] - half[j], p[j] + half[j]
        return Estimate(float(p[j]), (float(max(lo, 0.0) if clip else lo), float(hi)))

    g = np.array([-u_op, 0.0, y_op, 1.0])
    acc = float(p[3] - p[0] * u_op + p[2] * y_op)
    acc_half = q * math.sqrt(max(float(g @ cov @ g), 0.0))
    estimates = {"input_gain": est(0), "damping": est(1), "stiffness": est(2),
                 "dead_time_s": Estimate(float(tau), (float(tau_ci[0]), float(tau_ci[1]))),
                 "accel_bias": Estimate(acc, (acc - acc_half, acc + acc_half))}
    y_fit = np.full(y.size, np.nan)
    if segment is None:   # the exact discretization (the fit's Runge-Kutta agrees to 1e-9)
        y_fit = y_op + simulate(p[0], p[1], p[2], tau, dt, ud, tuple(oe.initial[0]), bias=p[3])
    else:
        y_fit[:used] = y_op + oe.y_sim
    r2, _, rms = fit_figures(y[:used], y_fit[:used])
    check = _heldout(ud, yd, dt, oe, tau, segment, free, noise_var) if heldout else None
    criterion = "open-loop" if segment is None else "k-step-ahead"
    return Identification(
        model=model, estimates=estimates, fit=Fit(rms_residual=rms, r2=r2),
        n_samples=int(t.size), dt=dt, input_units=input_units, axis=axis,
        operating_point=(u_op, y_op), bias=float(p[3]),
        initial_state=(float(oe.initial[0, 0]), float(oe.initial[0, 1])),
        filter_bandwidth=ls["lam"], n_eff=n_eff, t=t, u=u, y=y, y_fit=y_fit,
        structure=structure, criterion=criterion,
        horizon_s=None if segment is None else segment * dt, heldout=check,
        least_squares={"b": ls["b"], "a1": ls["a1"], "a0": ls["a0"], "bias": ls["bias"],
                       "tau": ls["tau"]},
        angle_sign=int(angle_sign), profile=tuple(profile))


def _profile(ud, yd, dt, ls, start, noise_var, segment, free, max_delay):
    """The output-error profile over the dead time around the least-squares one."""
    cache: dict[float, object] = {}
    warm = {"p": start, "x0": np.array(ls["initial"])}

    def fit_at(tau):
        tau = float(min(max(tau, 0.0), max_delay))
        key = round(tau / dt, 9)
        if key not in cache:
            fit = fit_output_error(ud, yd, dt, tau, start=warm["p"], start_initial=warm["x0"],
                                   segment=segment, free=free, noise_var=noise_var)
            if not np.all(np.isfinite(fit.params)):   # pragma: no cover - IPOPT failure
                fit = fit_output_error(ud, yd, dt, tau, start=start,
                                       start_initial=np.array(ls["initial"]), segment=segment,
                                       free=free, noise_var=noise_var)
            cache[key] = fit
            if fit.success:          # the next dead time starts from this fit
                warm["p"], warm["x0"] = fit.params, fit.initial[0]
        return cache[key]

    tau_ls = ls["tau"]
    width = max(ls["tau_ci"][1] - ls["tau_ci"][0], 0.0)
    h = max(0.5 * dt, 0.25 * width)
    grid = sorted({min(max(tau_ls + k * h, 0.0), max_delay) for k in range(-2, 3)})
    for _ in range(20):                # extend while the minimum is at an open edge
        rss = [fit_at(g).rss for g in grid]
        i = int(np.argmin(rss))
        if i == 0 and grid[0] > 0.0:
            grid.insert(0, max(grid[0] - h, 0.0))
        elif i == len(grid) - 1 and grid[-1] < max_delay:
            grid.append(min(grid[-1] + h, max_delay))
        else:
            break
    rss = [fit_at(g).rss for g in grid]
    i = int(np.argmin(rss))
    tau = grid[i]
    if 0 < i < len(grid) - 1:
        x = np.array(grid[i - 1:i + 2])
        r = np.array(rss[i - 1:i + 2])
        span = x[2] - x[0]
        c2 = np.polyfit((x - x[1]) / span, r / max(float(r.min()), 1e-300), 2)
        if c2[0] > 0:
            tau = float(min(max(x[1] - span * c2[1] / (2 * c2[0]), x[0]), x[2]))
    best = fit_at(tau)
    if best.rss > rss[i]:
        tau, best = grid[i], fit_at(grid[i])
    used = best.y_sim.size
    res = yd[:used] - best.y_sim
    _, n_eff = hac(best.jacobian[:, [j for j in range(4) if free[j]]], res)
    n_par = sum(free) + 1 + best.initial.size
    limit = profile_limit(best.rss, n_eff, n_par)
    edges = []
    for direction in (-1.0, 1.0):
        edges.append(_edge(fit_at, tau, best.rss, limit, direction, h, max_delay))
    profile = sorted((float(k * dt), float(v.rss)) for k, v in cache.items())
    return {"fit": best, "tau": float(tau), "tau_ci": (min(edges), max(edges)),
            "profile": profile}


def _edge(fit_at, tau, rss_min, limit, direction, h, max_delay):
    """Where the profile crosses ``limit`` on one side of ``tau`` (secant on a quadratic)."""
    end = 0.0 if direction < 0 else max_delay
    inside, r_in = tau, rss_min
    step = h
    outside = None
    for _ in range(12):                # bracket
        probe = min(max(inside + direction * step, 0.0), max_delay)
        r = fit_at(probe).rss
        if r > limit:
            outside, r_out = probe, r
            break
        inside, r_in = probe, r
        if probe == end:
            return float(end)
        step *= 2.0
    if outside is None:
        return float(inside)
    for _ in range(4):                 # interpolate sqrt(rss - rss_min): linear near the min
        a, b = math.sqrt(max(r_in - rss_min, 0.0)), math.sqrt(max(r_out - rss_min, 0.0))
        target = math.sqrt(limit - rss_min)
        frac = (target - a) / (b - a) if b > a else 0.5
        probe = inside + frac * (outside - inside)
        if abs(probe - inside) < 1e-6 * h or abs(outside - probe) < 1e-6 * h:
            break
        r = fit_at(probe).rss
        if abs(r - limit) < 1e-3 * (limit - rss_min):
            return float(probe)
        if r > limit:
            outside, r_out = probe, r
        else:
            inside, r_in = probe, r
    a, b = math.sqrt(max(r_in - rss_min, 0.0)), math.sqrt(max(r_out - rss_min, 0.0))
    target = math.sqrt(limit - rss_min)
    frac = (target - a) / (b - a) if b > a else 0.5
    return float(inside + frac * (outside - inside))


def _heldout(ud, yd, dt, oe, tau, segment, free, noise_var) -> HeldOut:
    """Fit the first :data:`HELDOUT_FRACTION` of the log, predict the rest."""
    n = yd.size
    n1 = int(HELDOUT_FRACTION * n)
    if segment is not None:
        n1 = max(segment, (n1 // segment) * segment)
    part = fit_output_error(ud[:n1], yd[:n1], dt, tau, start=oe.params,
                            start_initial=oe.initial[0], segment=segment, free=free,
                            noise_var=noise_var)
    b, a1, a0, d = part.params
    whole = simulate(b, a1, a0, tau, dt, ud, tuple(part.initial[0]), bias=d)
    if segment is None:
        y_true, y_hat = yd[n1:], whole[n1:]
        r2, pct, rms = fit_figures(y_true, y_hat)
        return HeldOut(HELDOUT_FRACTION, "open-loop", None, r2, pct, math.degrees(rms),
                       int(y_true.size))
    # k steps ahead: each segment of the rest from the state fitted over its first tenth
    L = segment
    m0 = max(3, L // 10)
    free0 = simulate(0.0, a1, a0, 0.0, dt, np.zeros(L), (1.0, 0.0))
    free1 = simulate(0.0, a1, a0, 0.0, dt, np.zeros(L), (0.0, 1.0))
    B = np.column_stack([free0, free1])
    trues, hats = [], []
    for s0 in range(n1, n - L + 1, L):
        seg_y, seg_w = yd[s0:s0 + L], whole[s0:s0 + L]
        eta = np.linalg.lstsq(B[:m0], seg_y[:m0] - seg_w[:m0], rcond=None)[0]
        trues.append(seg_y[m0:])
        hats.append(seg_w[m0:] + B[m0:] @ eta)
    if not trues:
        return HeldOut(HELDOUT_FRACTION, "k-step-ahead", L * dt, float("nan"), float("nan"),
                       float("nan"), 0)
    y_true, y_hat = np.concatenate(trues), np.concatenate(hats)
    r2, pct, rms = fit_figures(y_true, y_hat)
    return HeldOut(HELDOUT_FRACTION, "k-step-ahead", L * dt, r2, pct, math.degrees(rms),
                   int(y_true.size))
