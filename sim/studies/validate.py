"""How well a rig model predicts a unit's logs: replay the logged voltages (``hover-sim validate``).

A lab logs what its real-time target sees: the four motor voltages it writes (absolute, around
an operating point) and the encoder angles (its units and signs).  :func:`read_log` maps the
log's columns onto ours (``--columns``, else ``[rig.channels]``, else our names) and converts
the angles to radians in our sign (``[rig] angle_sign``).  :func:`validate` replays the logged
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

import array
import csv
import math
import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from design.parameters import ConfigError
from design.schema import AXES

__all__ = [
    "ROLES",
    "DEFAULT_COLUMNS",
    "MIN_SAMPLES",
    "MAX_ROWS",
    "PLANT_STEP_BUDGET",
    "HORIZON_STEP_BUDGET",
    "ValidationLog",
    "AxisValidation",
    "Validation",
    "read_log",
    "fit_metrics",
    "replay",
    "validate",
    "validation_json",
    "render_validation",
    "plot_validation",
    "parse_columns",
    "command",
]

#: Column roles of a log: time (s), the three encoder angles, the four motor voltages (V).
ROLES = ("time", "pitch", "roll", "yaw", "front", "back", "right", "left")
#: Our column names (used when neither ``--columns`` nor ``[rig.channels]`` names a role).
DEFAULT_COLUMNS = {"time": "time", "pitch": "pitch", "roll": "roll", "yaw": "yaw",
                   "front": "V_F", "back": "V_B", "right": "V_R", "left": "V_L"}
_MOTORS = ("front", "back", "right", "left")
#: Fewest samples a log must have.
MIN_SAMPLES = 50
#: Most rows read (a longer log: one line, exit 2).
MAX_ROWS = 2_000_000
#: Relative deviation of a sampling interval from the median accepted as uniform.
SAMPLING_TOLERANCE = 0.01
#: Most plant steps of one replay (rows x sub-steps per row).
PLANT_STEP_BUDGET = 4_000_000
#: Most plant steps of the horizon predictions (starts x horizon rows x sub-steps).
HORIZON_STEP_BUDGET = 4_000_000
#: Half-width (s) of the local least-squares slope that estimates the logged rates.
RATE_WINDOW_S = 0.05


def _fail(msg: str):
    return ConfigError([msg])


# ---------------------------------------------------------------------------------- the log
@dataclass(frozen=True)
class ValidationLog:
    """A unit's log in our units and signs.

    Attributes
    ----------
    t : ndarray (N,)
        Time (s), uniform.
    volts : ndarray (N, 4)
        Motor voltages ``V_F, V_B, V_R, V_L`` (V), absolute.
    angles : dict
        ``{axis: ndarray (N,)}`` of the logged axes (rad, our sign).
    dt : float
        Sampling interval (s).
    source : str
    columns : dict
        Role -> the column read.
    """

    t: np.ndarray
    volts: np.ndarray
    angles: dict
    dt: float
    source: str
    columns: dict = field(default_factory=dict)

    @property
    def n(self) -> int:
        return int(self.t.size)


def _resolve_columns(columns, channels) -> dict:
    names = dict(DEFAULT_COLUMNS)
    if channels is not None:
        for role in ROLES:
            own = getattr(channels, role, None)
            if own is not None:
                names[role] = own
    for role, name in (columns or {}).items():
        if role not in ROLES:
            import difflib

            close = difflib.get_close_matches(role, ROLES, n=1)
            hint = f" (did you mean {close[0]!r}?)" if close else ""
            raise _fail(f"--columns: unknown role {role!r}{hint}; expected {', '.join(ROLES)}")
        names[role] = name
    return names


def _read_columns(p: Path, wanted: dict, optional: dict):
    """The columns ``wanted`` (role -> name; required) and ``optional`` (read when present)."""
    try:
        if p.suffix.lower() == ".gz":
            import gzip

            fh = gzip.open(p, "rt", newline="", encoding="utf-8-sig")
        else:
            fh = p.open(newline="", encoding="utf-8-sig")
    except OSError as exc:
        raise _fail(f"{p}: cannot read ({exc.strerror or exc})") from None
    with fh:
        try:
            reader = csv.reader(fh)
            header = next(reader, None)
            if header is None:
                raise _fail(f"{p}: empty file; expected a header row and samples")
            header = [h.strip() for h in header]
            missing = [f"{role} column {name!r}" for role, name in wanted.items()
                       if name not in header]
            if missing:
                raise _fail(f"{p}: no {', no '.join(missing)} (columns present: "
                            f"{', '.join(header) or 'none'}); name them with --columns "
                            f"ROLE=NAME,... or [rig.channels]")
            roles = dict(wanted)
            roles.update({r: n for r, n in optional.items() if n in header})
            index = {r: header.index(n) for r, n in roles.items()}
            cols = {r: array.array("d") for r in roles}
            order = list(index.items())
            rows = 0
            for line_no, row in enumerate(reader, start=2):
                if not row or all(not c.strip() for c in row):
                    continue
                rows += 1
                if rows > MAX_ROWS:
                    raise _fail(f"{p}: more than {MAX_ROWS} rows; validate a shorter log (split "
                                f"it, or decimate it to a lower rate)")
                for role, j in order:
                    try:
                        cols[role].append(float(row[j]))
                    except (ValueError, IndexError):
                        got = repr(row[j]) if j < len(row) else "nothing"
                        raise _fail(f"{p}: column {roles[role]!r}: not a number ({got}) at "
                                    f"line {line_no}") from None
        except UnicodeDecodeError:
            raise _fail(f"{p}: not a UTF-8 text CSV file") from None
        except (OSError, EOFError) as exc:       # a broken .gz
            raise _fail(f"{p}: cannot read ({exc})") from None
        except csv.Error as exc:
            raise _fail(f"{p}: not a CSV file ({exc})") from None
    return {r: np.frombuffer(c, dtype=float) if len(c) else np.zeros(0) for r, c in cols.items()}, roles


def _check_finite(p, name, arr):
    bad = np.flatnonzero(~np.isfinite(arr))
    if bad.size:
        i = int(bad[0])
        raise _fail(f"{p}: column {name!r}: not finite ({float(arr[i])!r}) at line {i + 2}"
                    + (f" and {bad.size - 1} more" if bad.size > 1 else ""))


def _check_time(p, name, t) -> float:
    d = np.diff(t)
    bad = np.flatnonzero(d <= 0)
    if bad.size:
        i = int(bad[0]) + 1
        what = "repeated" if d[i - 1] == 0 else "decreasing"
        raise _fail(f"{p}: column {name!r}: time not strictly increasing ({what}: "
                    f"{float(t[i])!r} after {float(t[i - 1])!r} at line {i + 2})")
    dt = float(np.median(d))
    dev = np.abs(d - dt) / dt
    worst = int(np.argmax(dev))
    if dev[worst] > SAMPLING_TOLERANCE:
        raise _fail(f"{p}: column {name!r}: non-uniform sampling (interval {d[worst]:.6g} s at "
                    f"line {worst + 3}, median {dt:.6g} s, tolerance {SAMPLING_TOLERANCE:.0%}); "
                    f"resample the log to a uniform rate")
    return dt


def read_log(path, *, axes=AXES, columns=None, channels=None, angle_units=None,
             angle_sign=(1, 1, 1)) -> ValidationLog:
    """Read a unit's CSV log (a header row, one sample per row; ``.gz``: gzip-compressed) in
    our units and signs.

    Parameters
    ----------
    path : str or os.PathLike
    axes : sequence of str, keyword-only
        The axes whose angle columns must be present (the others are read when present).
    columns : mapping, keyword-only, optional
        Role (:data:`ROLES`) -> column name; overrides ``channels``.
    channels : design.parameters.RigChannels, keyword-only, optional
        The unit's column names and ``angle_units`` (``[rig.channels]``).
    angle_units : {'deg', 'rad'}, keyword-only, optional
        Default ``channels.angle_units``, else ``'rad'``.
    angle_sign : sequence of 3 ints, keyword-only
        The unit's encoder angle is ``sign * ours`` (``[rig] angle_sign``); converted to ours.

    Returns
    -------
    ValidationLog

    Raises
    ------
    ConfigError
        One line: a missing file or column (naming those present), a cell that is not a
        number or not finite (naming the column and line), time not strictly increasing or not
        uniform, fewer than :data:`MIN_SAMPLES` rows, more than :data:`MAX_ROWS`, or constant
        voltages (nothing excites the body).
    """
    units = angle_units or (getattr(channels, "angle_units", None) if channels else None) \
        or "rad"
    if units not in ("deg", "rad"):
        raise _fail(f"--angle-units: expected deg or rad, got {units!r}")
    names = _resolve_columns(columns, channels)
    p = Path(os.fspath(path))
    if not p.exists():
        raise _fail(f"{p}: no such file")
    if not p.is_file():
        raise _fail(f"{p}: not a regular file")
    wanted = {r: names[r] for r in ("time", *axes, *_MOTORS)}
    optional = {a: names[a] for a in AXES if a not in axes}
    cols, used = _read_columns(p, wanted, optional)
    n = cols["time"].size
    if n < MIN_SAMPLES:
        raise _fail(f"{p}: {n} sample(s); at least {MIN_SAMPLES} needed")
    for role in used:
        _check_finite(p, used[role], cols[role])
    dt = _check_time(p, used["time"], cols["time"])
    volts = np.column_stack([cols[m] for m in _MOTORS])
    if not np.any(np.ptp(volts, axis=0) > 0):
        raise _fail(f"{p}: the voltages are constant: nothing excites the body; log a PRBS "
                    f"or step experiment")
    scale = math.pi / 180.0 if units == "deg" else 1.0
    angles = {a: cols[a] * (scale * angle_sign[AXES.index(a)]) for a in AXES if a in cols}
    return ValidationLog(t=np.array(cols["time"]), volts=volts, angles=angles, dt=dt,
                         source=str(p), columns=dict(used))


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
        """Full state ``[body; motor states; delay line]`` for the body state ``body`` (6,)
        whose past voltages (``(n_plant_steps, 4)``, oldest first, already clipped) fill the
        delay line and set the motor states."""
        out = list(np.asarray(body, float))
        last = volts_before[-1] if len(volts_before) else None
        if self.nx == 10:
            out += list(last)
        n = self.na // 4
        if n:
            past = np.asarray(volts_before[-n:], float)
            out += list(past.ravel())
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
        """The delay line's contents at each start row ``(len(starts), 4 n)``: the plant steps
        before the start, the first row's voltages before the log."""
        n = self.na // 4
        if n == 0:
            return np.zeros((len(starts), 0))
        steps = np.asarray(starts)[:, None] * self.m - n + np.arange(n)[None, :]
        rows = np.clip(np.floor_divide(steps, self.m), 0, None)
        return volts_clipped[rows].reshape(len(starts), 4 * n)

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
    x0 = r.initial_state(body, np.repeat(clipped[:1], max(r.na // 4, 1), axis=0))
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
    past0 = np.repeat(clipped[:1], max(r.na // 4, 1), axis=0)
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
    past = np.repeat(clipped[:1], max(r.na // 4, 1), axis=0)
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


# ---------------------------------------------------------------------------------- output
def _num(x):
    if x is None:
        return None
    x = float(x)
    return x if math.isfinite(x) else ("nan" if math.isnan(x) else ("inf" if x > 0 else "-inf"))


def validation_json(v: Validation) -> dict:
    """``{"schema_version": 1, "log", "config", "dt_s", "duration_s", "plant_dt_s", "axes":
    {axis: {"r2", "fit_pct", "rms_deg", "n"[, "horizon_s", "r2_horizon", "fit_pct_horizon",
    "rms_deg_horizon", "horizon_starts", "start_stride"]}}}`` (non-finite numbers as strings)."""
    return {"schema_version": 1, "log": v.source, "config": v.config, "dt_s": v.dt,
            "duration_s": v.duration_s, "plant_dt_s": v.plant_dt_s,
            "axes": {a: {k: (_num(x) if not isinstance(x, int) else x)
                         for k, x in r.to_dict().items()} for a, r in v.axes.items()}}


def render_validation(v: Validation, *, fmt: str = "text") -> str:
    """Text (one block per axis) or JSON (:func:`validation_json`) of a :class:`Validation`."""
    if fmt == "json":
        import json

        return json.dumps(validation_json(v), indent=2, allow_nan=False) + "\n"
    lines = [f"validation of {v.source} against {v.config}: {v.duration_s:g} s at "
             f"{1.0 / v.dt:g} Hz, replayed with plant step {v.plant_dt_s * 1e3:g} ms"]
    for a, r in v.axes.items():
        lines.append(f"  {a:<5} open-loop replay: R^2 {r.r2:.4f}, fit {r.fit_pct:.2f} %, "
                     f"RMS error {r.rms_deg:.3g} deg")
        if r.horizon_s is not None:
            every = ("every sample" if r.start_stride == 1 else
                     f"every {r.start_stride} samples")
            lines.append(f"        {r.horizon_s:g} s ahead ({r.horizon_starts} starts, {every}):"
                         f" R^2 {r.r2_horizon:.4f}, fit {r.fit_pct_horizon:.2f} %, RMS error "
                         f"{r.rms_deg_horizon:.3g} deg")
    return "\n".join(lines) + "\n"


def plot_validation(v: Validation, path) -> Path:
    """Measured against replayed angle and the residual per axis (two rows each), in
    degrees over the log's time; long logs are drawn as min/max envelopes per pixel column."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    path = Path(path)
    axes = list(v.axes.values())
    fig, grid = plt.subplots(2 * len(axes), 1, figsize=(13, 3.2 * len(axes) + 0.6),
                             sharex=True, squeeze=False,
                             gridspec_kw={"height_ratios": [2, 1] * len(axes)})
    t = v.t - v.t[0]
    for j, r in enumerate(axes):
        top, bottom = grid[2 * j, 0], grid[2 * j + 1, 0]
        deg = 180.0 / math.pi
        if r.horizon_predicted is not None:
            _envelope(top, r.horizon_t - v.t[0], r.horizon_predicted * deg, color="tab:blue",
                      label=f"{r.horizon_s:g} s ahead", lw=0.6, alpha=0.6)
        _envelope(top, t, r.replayed * deg, color="tab:orange", label="replayed", lw=0.8)
        _envelope(top, t, r.measured * deg, color="0.15", label="measured", lw=0.6)
        title = f"{r.axis}: R^2 {r.r2:.3f}, fit {r.fit_pct:.1f} %, RMS {r.rms_deg:.3g} deg"
        if r.horizon_s is not None:
            title += f"; {r.horizon_s:g} s ahead R^2 {r.r2_horizon:.3f}"
        top.set_title(title, fontsize=10)
        top.set_ylabel("angle (deg)")
        top.legend(loc="upper right", fontsize=8, ncol=3)
        top.grid(alpha=0.3)
        _envelope(bottom, t, (r.measured - r.replayed) * deg, color="tab:red", lw=0.6)
        bottom.axhline(0.0, color="0.5", lw=0.5)
        bottom.set_ylabel("residual (deg)")
        bottom.grid(alpha=0.3)
    grid[-1, 0].set_xlabel("time (s)")
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _envelope(ax, t, y, *, columns: int = 3000, **kw):
    """``y`` over ``t``; beyond ``columns`` points, the min/max per column (readable over
    minutes of data)."""
    n = y.size
    if n <= 2 * columns:
        ax.plot(t, y, **kw)
        return
    k = n // columns
    m = k * columns
    lo = y[:m].reshape(columns, k).min(axis=1)
    hi = y[:m].reshape(columns, k).max(axis=1)
    tc = t[:m].reshape(columns, k).mean(axis=1)
    label = kw.pop("label", None)
    ax.fill_between(tc, lo, hi, color=kw.get("color"), alpha=kw.get("alpha", 0.6), lw=0,
                    label=label)


# ---------------------------------------------------------------------------------- command
def parse_columns(text: str | None) -> dict:
    """``'time=t_s,pitch=p_meas'`` -> ``{'time': 't_s', 'pitch': 'p_meas'}`` (one line on a
    malformed item)."""
    out = {}
    for item in (text or "").split(","):
        if not item.strip():
            continue
        role, sep, name = item.partition("=")
        if not sep or not role.strip() or not name.strip():
            raise _fail(f"--columns: expected ROLE=NAME items separated by commas (roles "
                        f"{', '.join(ROLES)}), got {item.strip()!r}")
        out[role.strip()] = name.strip()
    return out


def command(args, params) -> int:
    """``hover-sim validate`` (see :mod:`sim.commands.hover_sim`): read, replay, print, plot."""
    import sys

    from design.rig_model import rig_model

    asked = list(args.axis or [])
    if "all" in asked:
        asked = list(AXES)
    for a in asked:
        if a not in AXES:
            raise _fail(f"--axis: expected one of {', '.join(AXES)} or all, got {a!r}")
    asked = list(dict.fromkeys(asked))
    columns = parse_columns(args.columns)
    if args.plot and Path(args.plot).is_dir():
        raise _fail(f"--plot: {args.plot} is a directory; expected a .png file name")
    log = read_log(args.log, axes=tuple(asked), columns=columns, channels=params.rig.channels,
                   angle_units=args.angle_units, angle_sign=rig_model(params).angle_sign)
    axes = tuple(asked) or tuple(a for a in AXES if a in log.angles)
    if not axes:
        raise _fail(f"{log.source}: no angle column (pitch, roll or yaw); name them with "
                    f"--columns or [rig.channels]")
    result = validate(log, params, axes=axes, horizon_s=args.horizon)
    sys.stdout.write(render_validation(result, fmt=args.format))
    if args.plot:
        target = Path(args.plot)
        try:
            written = plot_validation(result, target)
        except OSError as exc:
            raise _fail(f"--plot: cannot write {target} ({exc.strerror or exc})") from None
        print(f"wrote {written}", file=sys.stderr if args.format == "json" else sys.stdout)
    return 0
