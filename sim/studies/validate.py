"""How well a rig model predicts a unit's logs: replay the logged voltages (``hover-sim validate``).

A lab logs what its real-time target sees: the four motor voltages it writes (absolute, around
an operating point) and the encoder angles (its units and signs).
:func:`sim.studies.unit_logs.read_log` maps the log's columns onto ours and converts the angles
to radians in our sign (``[rig] angle_sign``).  :func:`validate` replays the logged
voltages through the rig of the parameter file, the same CasADi blocks ``--plant rig`` runs:
the amplifier's clip and the transport delay line (:func:`sim.plants.rig.rig_voltage_actuator`),
the voltage-driven body with its motor lag (:func:`sim.plants.rig.rig_plant`, RK4 at the
``[simulation]`` rate, every per-axis number of :mod:`design.rig_model`) and the encoders'
quantization in the unit's sign (:func:`sim.plants.rig.rig_sensor`), from the logged initial
angles (and the initial rates that fit the first second best: the replay is affine in them).  Each logged voltage is held until
the next sample: row ``k``'s angle is read before row ``k``'s voltages are written.

Per axis it reports, with ``y`` the measured and ``yhat`` the predicted angle over the log:

* ``r2``: the coefficient of determination ``1 - sum (y - yhat)^2 / sum (y - mean y)^2``;
* ``fit_pct``: the NRMSE fit of MATLAB's ``compare``, ``100 (1 - ||y - yhat|| / ||y - mean
  y||)`` (100 % a perfect fit, 0 % no better than the mean, negative worse);
* ``rms_deg``: ``sqrt(mean (y - yhat)^2)`` in degrees;
* with a horizon ``S``: the same for the ``S``-second-ahead prediction, re-started from the
  logged state (angles, rates by a local least-squares slope over +-50 ms, the past voltages
  in the delay line) at every sample and run
  ``S`` seconds on the logged voltages, all start points at once (a CasADi ``map`` of the
  ``fold`` of the sample step: no Python loop over samples).  An integrating axis (yaw) drifts
  in an open-loop replay of minutes, whatever the model; its horizon figure says how well the
  model predicts the next ``S`` seconds.

The work is bounded: the plant step is the ``[simulation]`` step unless the log is so long that
``rows x sub-steps`` would exceed :data:`PLANT_STEP_BUDGET` (then fewer sub-steps per sample,
reported as ``plant_dt_s``), and the horizon starts are every sample unless ``starts x horizon
steps`` would exceed :data:`HORIZON_STEP_BUDGET` (then every ``start_stride``-th sample).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from design.parameters import ConfigError
from design.schema import AXES
from sim.studies.unit_logs import ValidationLog

__all__ = [
    "PLANT_STEP_BUDGET",
    "HORIZON_STEP_BUDGET",
    "AxisValidation",
    "Validation",
    "fit_metrics",
    "replay",
    "validate",
    "default_axes",
]

#: Most plant steps of one replay (rows x sub-steps per row).
PLANT_STEP_BUDGET = 4_000_000
#: Most plant steps of the horizon predictions (starts x horizon rows x sub-steps).
HORIZON_STEP_BUDGET = 4_000_000
#: Half-width (s) of the local least-squares slope that estimates the logged rates.
RATE_WINDOW_S = 0.05


def _fail(msg: str):
    return ConfigError([msg])


# ---------------------------------------------------------------------------------- metrics
def fit_metrics(y, yhat) -> dict:
    """``{'r2', 'fit_pct', 'rms_deg', 'n'}`` of a prediction ``yhat`` of ``y`` (rad).

    ``r2 = 1 - ||y - yhat||^2 / ||y - mean y||^2``, ``fit_pct = 100 (1 - ||y - yhat|| /
    ||y - mean y||)`` (MATLAB ``compare``), ``rms_deg`` the RMS of ``y - yhat`` in degrees.
    """
    y, yhat = np.asarray(y, float), np.asarray(yhat, float)
    err = float(np.linalg.norm(y - yhat))
    spread = float(np.linalg.norm(y - y.mean()))
    if spread == 0.0:
        r2 = fit = float("nan")
    else:
        r2 = 1.0 - (err / spread) ** 2
        fit = 100.0 * (1.0 - err / spread)
    return {"r2": r2, "fit_pct": fit, "rms_deg": math.degrees(err / math.sqrt(max(y.size, 1))),
            "n": int(y.size)}


def _slopes(y: np.ndarray, dt: float) -> np.ndarray:
    """Local least-squares slope (rate) of ``y`` at every sample, window +-RATE_WINDOW_S
    (at least +-2 samples), one-sided at the ends."""
    h = max(2, int(round(RATE_WINDOW_S / dt)))
    n = y.size
    k = np.arange(-h, h + 1, dtype=float)
    kernel = k / (k @ k) / dt
    pad = np.concatenate([np.full(h, np.nan), y, np.full(h, np.nan)])
    win = np.lib.stride_tricks.sliding_window_view(pad, 2 * h + 1)
    out = win @ kernel
    for i in list(range(min(h, n))) + list(range(max(n - h, 0), n)):
        lo, hi = max(0, i - h), min(n, i + h + 1)
        tt = np.arange(lo, hi, dtype=float) * dt
        out[i] = np.polyfit(tt, y[lo:hi], 1)[0] if hi - lo >= 2 else 0.0
    return out


# ---------------------------------------------------------------------------------- replay
class _Replay:
    """The sample step of the rig (clip and delay line, RK4 sub-steps, encoders) for one
    parameter set and sampling interval."""

    def __init__(self, params, dt: float, n_rows: int):
        import casadi as ca

        from design.rig_model import rig_model
        from sim.engine import rk4_step
        from sim.plants.rig import (delay_steps, rig_plant, rig_sensor, rig_voltage_actuator)

        rig = params.rig
        J = tuple(params.plant.inertia)
        model = rig_model(params)
        sim_dt = 1.0 / params.simulation.rate_hz
        m = max(1, math.ceil(dt / sim_dt - 1e-9))
        m = max(1, min(m, PLANT_STEP_BUDGET // max(n_rows, 1)))
        self.m, self.dt, self.plant_dt = m, dt, dt / m
        delays = delay_steps(model.delay_s, self.plant_dt)
        delay = delays if len(set(delays)) > 1 else delays[0]
        lag = any(t > 0 for t in model.motor_lag_s)
        plant = rig_plant(rig, J, motor_lag=lag, reference_inertia=J)
        act = rig_voltage_actuator(delay=delay, v_bias=rig.v_bias)
        sensor = rig_sensor(control_dt=dt, quantize=rig.counts_per_rev > 0, nx=plant.nx)
        self.nx, self.na = plant.nx, act.step.numel_in(1)
        self.n_line = self.na // 4 - 1          # the actuator: the line, then what left it
        self.delays, self.lag = (delays if isinstance(delays, tuple) else (delays,) * 3), lag
        self.v_min, self.v_max = rig.v_min, rig.v_max
        self.model = model
        p = ca.DM(plant.p0)
        x = ca.SX.sym("x", self.nx + self.na)
        v = ca.SX.sym("v", 4)
        noise = ca.SX.sym("noise", 3)
        xb, xa = x[:self.nx], x[self.nx:]
        for _ in range(m):
            applied, xa = act.step(v, xa, p)
            xb = rk4_step(plant.rhs, xb, applied, ca.DM.zeros(3), self.plant_dt, p=p)
        y, _ = sensor.measure(xb, noise, ca.DM.zeros(6), p)
        angles = y[0::2]
        self.step = ca.Function("replay_step", [x, v, noise], [ca.vertcat(xb, xa), angles])
        x0 = ca.SX.sym("x0", self.nx + self.na)
        y0, _ = sensor.measure(x0[:self.nx], noise, ca.DM.zeros(6), p)
        self.measure = ca.Function("replay_measure", [x0, noise], [y0[0::2]])
        only = ca.Function("replay_state", [x, v], [ca.vertcat(xb, xa)])
        self.state_step = only

    def initial_state(self, body, volts_before) -> np.ndarray:
        """Full state ``[body; motor states; actuator]`` for the body state ``body`` (6,)
        whose past voltages (``(k, 4)``, oldest first, already clipped; ``k >= 1``) fill the
        delay line (the actuator's state: the line, then the voltages that left it last) and
        set the motor states."""
        past = np.asarray(volts_before, float).reshape(-1, 4)
        out = list(np.asarray(body, float))
        if self.nx == 10:
            out += list(past[-1])
        n = self.n_line
        line = past[-n:] if n else np.zeros((0, 4))
        if len(line) < n:
            line = np.vstack([np.repeat(past[:1], n - len(line), axis=0), line])
        left = past[-n - 1] if len(past) > n else past[0]
        out += list(line.ravel()) + list(left)
        return np.asarray(out, float)

    def clipped(self, volts) -> np.ndarray:
        return np.clip(np.asarray(volts, float), self.v_min, self.v_max)

    def run(self, x0, volts, noise=None, *, motors=None) -> np.ndarray:
        """Angles measured at every row ``(N, 3)``: row 0 from ``x0``, row ``k + 1`` after row
        ``k``'s voltages were held for one interval.  ``motors``: an ``(N, 4)`` array that
        receives the motor-lag states at every row (with a motor lag)."""
        import casadi as ca

        volts = np.asarray(volts, float)
        n = volts.shape[0]
        noise = np.zeros((n, 3)) if noise is None else np.asarray(noise, float)
        out = np.empty((n, 3))
        out[0] = np.asarray(self.measure(x0, noise[0])).ravel()
        keep = motors is not None and self.nx == 10
        if keep:
            motors[0] = np.asarray(x0, float)[6:10]
        if n < 2:
            return out
        chunk = max(1, min(n - 1, _CHUNK_ROWS))
        acc = self._accumulated(chunk)
        x = ca.DM(x0)
        k = 0
        while k < n - 1:        # chunks of rows (the rows of a chunk run inside CasADi)
            size = min(chunk, n - 1 - k)
            v_in, w_in = volts[k:k + size], noise[k + 1:k + 1 + size]
            if size < chunk:     # the last chunk, padded with its last row (outputs dropped)
                v_in = np.vstack([v_in, np.repeat(v_in[-1:], chunk - size, axis=0)])
                w_in = np.vstack([w_in, np.zeros((chunk - size, 3))])
            xs, ys = acc(x, v_in.T, w_in.T)
            xs, ys = xs[:, :size], ys[:, :size]
            out[k + 1:k + 1 + size] = np.asarray(ys).T
            if keep:
                motors[k + 1:k + 1 + size] = np.asarray(xs[6:10, :]).T
            x = xs[:, -1]
            k += size
        return out

    def _accumulated(self, rows: int):
        """The sample step's ``mapaccum`` over ``rows`` rows (built once per size)."""
        cache = self.__dict__.setdefault("_acc", {})
        if rows not in cache:
            cache[rows] = self.step.mapaccum("replay_chunk", rows, [0], [0])
        return cache[rows]

    def past_voltages(self, volts_clipped, starts) -> np.ndarray:
        """The actuator's state at each start row ``(len(starts), 4 n + 4)``: the delay line
        (the plant steps before the start, oldest first; the first row's voltages before the
        log), then the voltages that left it at the step before."""
        n = self.n_line
        steps = np.asarray(starts)[:, None] * self.m - n + np.arange(-1, n)[None, :]
        rows = np.clip(np.floor_divide(steps, self.m), 0, None)
        v = volts_clipped[rows]                      # (starts, n + 1, 4): V(s-n-1) ... V(s-1)
        return np.concatenate([v[:, 1:], v[:, :1]], axis=1).reshape(len(starts), 4 * n + 4)

    def predict(self, x0s, volts, starts, horizon: int) -> np.ndarray:
        """The angles ``horizon`` rows after each start ``(len(starts), 3)``: one ``map`` over
        the starts of the ``fold`` of the sample step over the horizon."""
        import casadi as ca

        starts = np.asarray(starts)
        fold = self.state_step.fold(horizon)
        out = np.empty((starts.size, 3))
        per_call = max(1, min(starts.size, 2_000_000 // max(horizon * 4, 1),
                              20_000_000 // max(self.nx + self.na, 1)))
        for lo in range(0, starts.size, per_call):
            idx = starts[lo:lo + per_call]
            rows = idx[:, None] + np.arange(horizon)[None, :]
            window = np.asarray(volts, float)[rows].reshape(idx.size * horizon, 4).T
            mapped = fold.map(idx.size)
            xf = mapped(ca.DM(x0s[lo:lo + per_call].T), window)
            meas = self.measure.map(idx.size)(xf, ca.DM.zeros(3, idx.size))
            out[lo:lo + idx.size] = np.asarray(meas).T
        return out


def replay(params, volts, dt: float, *, body0=None, noise_rad=None) -> np.ndarray:
    """The encoder angles (rad, our sign, ``(N, 3)``) the rig of ``params`` would log for the
    logged voltages ``volts`` (``(N, 4)``, row ``k`` held for ``[t_k, t_k + dt)``).

    Parameters
    ----------
    params : design.parameters.ParameterSet
    volts : array_like (N, 4)
        ``V_F, V_B, V_R, V_L`` (V), absolute.
    dt : float
        Sampling interval (s).
    body0 : array_like (6,), keyword-only, optional
        Initial state of Eq. 7 (rad, rad/s); default at rest, level.  The motors ran at the
        first row's voltages before the start.
    noise_rad : array_like (N, 3), keyword-only, optional
        White noise added to the encoder angles before quantization (rad, in the unit's sign).

    Returns
    -------
    ndarray (N, 3)
    """
    volts = np.asarray(volts, float)
    r = _Replay(params, float(dt), volts.shape[0])
    clipped = r.clipped(volts)
    body = np.zeros(6) if body0 is None else np.asarray(body0, float)
    x0 = r.initial_state(body, clipped[:1])
    return r.run(x0, clipped, noise_rad)


# ---------------------------------------------------------------------------------- results
@dataclass(frozen=True)
class AxisValidation:
    """The scores of one axis (``nan`` where not measurable); ``measured`` / ``replayed``
    (rad) and ``horizon_measured`` / ``horizon_predicted`` for the plot."""

    axis: str
    r2: float
    fit_pct: float
    rms_deg: float
    n: int
    horizon_s: float | None = None
    r2_horizon: float | None = None
    fit_pct_horizon: float | None = None
    rms_deg_horizon: float | None = None
    horizon_starts: int | None = None
    start_stride: int | None = None
    measured: np.ndarray = field(default=None, repr=False, compare=False)
    replayed: np.ndarray = field(default=None, repr=False, compare=False)
    horizon_t: np.ndarray = field(default=None, repr=False, compare=False)
    horizon_predicted: np.ndarray = field(default=None, repr=False, compare=False)

    def to_dict(self) -> dict:
        out = {"r2": self.r2, "fit_pct": self.fit_pct, "rms_deg": self.rms_deg, "n": self.n}
        if self.horizon_s is not None:
            out.update(horizon_s=self.horizon_s, r2_horizon=self.r2_horizon,
                       fit_pct_horizon=self.fit_pct_horizon,
                       rms_deg_horizon=self.rms_deg_horizon,
                       horizon_starts=self.horizon_starts, start_stride=self.start_stride)
        return out


@dataclass(frozen=True)
class Validation:
    """The result of :func:`validate`: ``axes`` ``{axis: AxisValidation}`` and what was run."""

    axes: dict
    source: str
    config: str
    dt: float
    duration_s: float
    plant_dt_s: float
    t: np.ndarray = field(default=None, repr=False, compare=False)


def validate(log: ValidationLog, params, *, axes=AXES, horizon_s: float | None = None
             ) -> Validation:
    """Replay ``log`` through the rig of ``params`` and score the prediction per axis.

    Parameters
    ----------
    log : ValidationLog
        From :func:`read_log` (our units and signs).
    params : design.parameters.ParameterSet
        The unit's parameter file (``[rig]``, ``[plant] inertia``, ``[simulation] rate_hz``).
    axes : sequence of str, keyword-only
        Axes to score (each must be logged).
    horizon_s : float, keyword-only, optional
        Also score the ``horizon_s``-ahead prediction re-started from the logged state at every
        sample (see the module docstring).

    Returns
    -------
    Validation

    Raises
    ------
    ConfigError
        An axis not in the log, a horizon not shorter than half the log, an angle that never
        moves.
    """
    for a in axes:
        if a not in AXES:
            raise _fail(f"--axis: expected one of {', '.join(AXES)} or all, got {a!r}")
        if a not in log.angles:
            raise _fail(f"{log.source}: no {a} angle column")
        if np.ptp(log.angles[a]) == 0.0:
            raise _fail(f"{log.source}: the {a} angle is constant ({log.angles[a][0]!r}): it "
                        f"never moves (check the column and the encoder)")
        u = log.volts @ np.asarray(_mixing_row(a))
        if np.ptp(u) == 0.0:
            raise _fail(f"{log.source}: the {a} input (its differential voltage) is constant: "
                        f"nothing excites the {a} axis")
    n, dt = log.n, log.dt
    horizon = None
    if horizon_s is not None:
        if not (math.isfinite(horizon_s) and horizon_s > 0):
            raise _fail(f"--horizon: expected a number of seconds > 0, got {horizon_s!r}")
        horizon = max(1, int(round(horizon_s / dt)))
        if horizon > (n - 1) // 2:
            raise _fail(f"--horizon: {horizon_s:g} s is {horizon} samples; the log has {n} "
                        f"({(n - 1) * dt:g} s): at most half of it")
    r = _Replay(params, dt, n)
    clipped = r.clipped(log.volts)
    rates = {a: _slopes(log.angles[a], dt) for a in log.angles}
    body = np.zeros((n, 6))
    for a, y in log.angles.items():
        i = AXES.index(a)
        body[:, 2 * i], body[:, 2 * i + 1] = y, rates[a]
    past0 = clipped[:1]
    body0 = _initial_rates(r, body[0], clipped, log, dt)
    motors = np.zeros((n, 4)) if r.nx == 10 else None
    pred = r.run(r.initial_state(body0, past0), clipped, motors=motors)

    hz = {}
    if horizon is not None:
        starts_all = n - horizon
        stride = max(1, math.ceil(starts_all * horizon * r.m / HORIZON_STEP_BUDGET))
        starts = np.arange(0, starts_all, stride)
        past = r.past_voltages(clipped, starts)
        # the motor states depend on the logged voltages only: those of the replay
        lag = motors[starts] if r.nx == 10 else np.zeros((starts.size, 0))
        x0s = np.hstack([body[starts], lag, past])
        ahead = r.predict(x0s, clipped, starts, horizon)
        hz = {"starts": starts, "ahead": ahead, "stride": stride, "horizon": horizon}

    results = {}
    for a in axes:
        i = AXES.index(a)
        y = log.angles[a]
        m = fit_metrics(y, pred[:, i])
        extra = {}
        if hz:
            target = hz["starts"] + hz["horizon"]
            mh = fit_metrics(y[target], hz["ahead"][:, i])
            extra = dict(horizon_s=hz["horizon"] * dt, r2_horizon=mh["r2"],
                         fit_pct_horizon=mh["fit_pct"], rms_deg_horizon=mh["rms_deg"],
                         horizon_starts=int(hz["starts"].size), start_stride=hz["stride"],
                         horizon_t=log.t[target], horizon_predicted=hz["ahead"][:, i])
        results[a] = AxisValidation(axis=a, r2=m["r2"], fit_pct=m["fit_pct"],
                                    rms_deg=m["rms_deg"], n=m["n"], measured=y,
                                    replayed=pred[:, i], **extra)
    return Validation(axes=results, source=log.source, config=params.source, dt=dt,
                      duration_s=float(log.t[-1] - log.t[0]), plant_dt_s=r.plant_dt, t=log.t)


def _initial_rates(r: _Replay, body0, clipped, log: ValidationLog, dt: float) -> np.ndarray:
    """The initial state of the replay: the logged angles, and the rates that make the
    replay's first :data:`INITIAL_FIT_S` seconds fit the logged angles best (least squares;
    the replay is affine in the initial rates).  A slope of a few quantized samples at the
    log's edge would start the replay with a spurious swing."""
    n0 = min(log.n, max(int(round(INITIAL_FIT_S / dt)) + 1, 3))
    axes = [a for a in AXES if a in log.angles]
    past = clipped[:1]
    base = np.array(body0, float)
    for a in axes:
        base[2 * AXES.index(a) + 1] = 0.0
    runs = [r.run(r.initial_state(base, past), clipped[:n0])]
    for a in axes:
        bumped = base.copy()
        bumped[2 * AXES.index(a) + 1] = _RATE_STEP
        runs.append(r.run(r.initial_state(bumped, past), clipped[:n0]))
    cols = [AXES.index(a) for a in axes]
    y = np.concatenate([log.angles[a][:n0] for a in axes]) - runs[0][:, cols].T.ravel()
    S = np.column_stack([((run - runs[0]) / _RATE_STEP)[:, cols].T.ravel() for run in runs[1:]])
    rates, *_ = np.linalg.lstsq(S, y, rcond=None)
    for a, w in zip(axes, rates):
        base[2 * AXES.index(a) + 1] = w
    return base


#: Rows per CasADi call of the replay (its build time grows faster than linearly with it).
_CHUNK_ROWS = 500
#: Length (s) of the log's start that the initial rates are fitted to.
INITIAL_FIT_S = 1.0
_RATE_STEP = 0.05      # rad/s: a bump far above the encoder's resolution over 1 s


def _mixing_row(axis: str):
    from design.rig_model import AXIS_MIXING

    return AXIS_MIXING[AXES.index(axis)]


def default_axes(log: ValidationLog) -> tuple[str, ...]:
    """The axes the log has, excited (their differential voltage moves) and moving."""
    return tuple(a for a in AXES if a in log.angles and np.ptp(log.angles[a]) > 0
                 and np.ptp(log.volts @ np.asarray(_mixing_row(a))) > 0)
