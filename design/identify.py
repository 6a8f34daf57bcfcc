"""System identification of one Hover axis from a logged step or PRBS experiment.

``hover-design identify`` fits, for one axis, the second-order model

.. math::

    J \\ddot\\theta + c \\dot\\theta + k \\theta = g\\, u(t - \\tau)

written per unit inertia as ``theta'' = -a1 theta' - a0 theta + b u(t - tau)`` with

* ``b = g / J``: ``input_gain``, rad/s^2 per input unit (per N m when the input is a torque,
  so that ``J = 1 / b``: the hover model Eq. 10/44, ``I theta'' = tau``, has ``b = 1 / I``);
* ``a1 = c / J``: ``damping``, 1/s;
* ``a0 = k / J``: ``stiffness``, 1/s^2 (a pendulum-like restoring torque);
* ``tau``: ``dead_time_s``, s.

The ``"double-integrator"`` model is the paper's decoupled axis (Eq. 10, 44): ``a0 = a1 = 0``;
the ``"pendulum"`` model fits all three.  Angles are in radians, the input in its own unit
(volts or N m, never converted), times in seconds.  Signs: a positive input accelerates the
angle positively (``b >= 0``), damping and stiffness oppose the motion (``a1, a0 >= 0``).

Operating point: ``theta`` and ``u`` are deviations from ``(y_op, u_op)``, the means over the
samples before the input first moves by 5 % of its range (the first sample when it moves at
once).  That point need not be an equilibrium (a closed-loop log starts with the input already
moving; an unknown trim input or gravity torque holds the rest angle), so the fitted deviation
model carries a constant acceleration ``d`` (``Identification.bias``), and
``trim_input = u_op - d / b`` is the input that holds ``y_op`` at rest.  Before the first
sample the input is taken as ``u_op`` (the log starts at rest or at its first value).

Method: a state-variable filter (SVF), not differentiation
---------------------------------------------------------
Encoder angles are quantized (8192 counts/rev: 7.7e-4 rad, 0.044 deg) and noisy, so the
acceleration is never formed by differencing.  Both sides of the model are passed through the
same filter ``F(s) = 1 / (s + lambda)^3``: with ``x1 = F theta``, ``x2 = s F theta``,
``x3 = s^2 F theta`` (the three states of one filter, so no derivative of data is taken),

    x3(t) = b [F u](t - tau) - a1 x2(t) - a0 x1(t) + d g3(t) + theta(0) g1(t) + c g2(t),

where ``g1 = L^-1{s F}``, ``g2 = L^-1{F}`` carry the initial conditions (the filter starts at
rest at the first sample), ``c = theta'(0) + a1 theta(0)`` and ``g3 = L^-1{F / s}`` the
constant ``d``. This is linear in ``(b, a1, a0, d, theta(0), c)``. Pure double integration of
the model (``theta(t) - theta(0) - theta'(0) t = -a1 int theta - a0 int int theta + b int int
u``) is the same regression with ``lambda = 0``: it needs no filter constant, but its equation
error is the *integrated* noise and any small modelling error (an input offset, friction)
accumulates as ``t^2`` over the whole record, so long PRBS logs are dominated by their end and
the residuals are non-stationary, which leaves no honest confidence interval. The filter
forgets at the rate ``lambda``: the equation error is the measurement noise band-passed by
``s^2 F`` (stationary, correlated over about ``3 / lambda``), the noise above ``lambda`` is
attenuated as ``lambda / omega``, and the regressors ``x1, x2`` are low-passed, so their noise
(the errors-in-variables bias of equation-error least squares) is small for ``lambda`` a few
times the plant bandwidth. The default ``lambda`` is ``2 pi * 2 Hz``, raised to twice the
fitted natural frequency ``sqrt(a0)`` when that is higher (one refit). The filter is
discretized exactly: the input is held between samples (zero-order hold, as a digital
controller applies it) and the angle is taken linear between samples (first-order hold).

Estimation
----------
* For a fixed ``tau`` the parameters solve a constrained least-squares problem (``b, a1, a0 >=
  0``), solved with cvxpy on the ``QR``-reduced problem (the unconstrained solution is used as
  is when it is already feasible: then it *is* the constrained optimum).
* ``tau`` minimizes the residual sum of squares: a grid over every whole sample in
  ``[0, max_delay]`` (every k-th sample when there are more than 400), then a golden-section
  search between the neighbours of the best grid point.
  Fractional delays are exact: the filter state of the held input is propagated over the
  fraction of a sample.
* 95 % intervals of ``b, a1, a0``: ``theta_hat +- t_{0.975} sqrt(diag C)`` with the
  least-squares covariance corrected for autocorrelated residuals by the Newey-West
  (Bartlett-kernel) sandwich, ``C = (X^T X)^-1 S (X^T X)^-1``, ``S`` the kernel-weighted sum of
  the lagged products of ``x_t r_t`` up to ``L`` lags, ``L`` twice the lag where the residual
  autocorrelation first falls below 0.05.  With white residuals this is ``sigma^2 (X^T X)^-1``.
  Assumptions: the model structure is right, the residuals are stationary with a finite
  correlation time, the regressors are (nearly) noise-free, the input is known exactly, and the
  intervals are conditional on the estimated ``tau`` (their correlation with ``tau`` is
  ignored).  The lower bound of a constrained parameter is clipped at 0.
* 95 % interval of ``tau``: the profile of the residual, ``{tau : RSS(tau) <= RSS_min (1 +
  F_{1,nu} / nu)}`` (the F-test of one extra parameter), ``nu = n_eff - p`` with the effective
  sample size ``n_eff = N / sum_l w_l rho_l`` from the same autocorrelations ``rho_l``.
  Student-t and F quantiles use the Cornish-Fisher expansion of the normal one (no SciPy).

Fit quality is the *simulated* angle (the model run from the fitted initial state on the
logged input with the fitted delay, exactly discretized), not the one-step prediction:
``rms_residual`` (rad) and ``R^2 = 1 - sum (y - y_sim)^2 / sum (y - mean y)^2``.

Logs
----
:func:`read_log` reads a CSV with a header row (columns ``time, input, angle`` unless
``columns`` names others) or a trajectory ``.npz`` of ``hover-sim`` (read with NumPy only:
keys ``t``, ``y`` (N, 3) angles in rad and ``u`` (N, 3) applied torques in N m, columns
pitch, roll, yaw; ``columns`` may pick e.g. ``input='u_cmd'``, the commanded torque, when the
file holds one; the disturbance ``d`` is not part of the input).  Every problem of a log (a
missing file or column, non-finite values, time not strictly increasing, non-uniform sampling
beyond :data:`SAMPLING_TOLERANCE`: such logs are refused, not resampled, too few samples, no
excitation) raises :class:`design.parameters.ConfigError` with one line.

This module imports NumPy; cvxpy (only when a constraint binds) and matplotlib (``--plot``)
lazily.  It imports neither SymPy nor :mod:`sim`.
"""

from __future__ import annotations

import csv
import json
import math
import os
import zipfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Mapping

import numpy as np

from design.parameters import ConfigError
from design.schema import AXES

__all__ = [
    "MODELS",
    "INPUT_UNITS",
    "ANGLE_UNITS",
    "COUNTS_PER_REV",
    "MIN_SAMPLES",
    "SAMPLING_TOLERANCE",
    "DEFAULT_MAX_DELAY",
    "Estimate",
    "Fit",
    "Log",
    "Identification",
    "read_log",
    "identify",
    "render_identification",
    "identification_json",
    "render_snippet",
    "plot_identification",
]

#: Model structures: ``double-integrator`` (``a0 = a1 = 0``, Eq. 10/44) and ``pendulum``.
MODELS = ("double-integrator", "pendulum")
#: Input units: the input is never converted, ``input_gain`` is per this unit.
INPUT_UNITS = ("V", "Nm")
#: Angle units of a log (converted to rad).
ANGLE_UNITS = ("deg", "rad", "counts")
#: Encoder resolution of the Quanser 3 DOF Hover (counts per revolution).
COUNTS_PER_REV = 8192
#: Fewest samples a log must hold.
MIN_SAMPLES = 50
#: Largest relative deviation of a sampling interval from the median one.
SAMPLING_TOLERANCE = 0.01
#: Default upper bound of the dead-time search (s).
DEFAULT_MAX_DELAY = 0.2
#: Default state-variable-filter constant lambda (rad/s).
DEFAULT_FILTER = 2.0 * math.pi * 2.0

_ESTIMATES = ("input_gain", "damping", "stiffness", "dead_time_s")
_ROLES = ("time", "input", "angle")
_NPZ_DEFAULTS = {"time": "t", "input": "u", "angle": "y"}
_Z975 = 1.959963984540054


# --------------------------------------------------------------------------- results
@dataclass(frozen=True)
class Estimate:
    """One identified number: ``value`` and its 95 % interval ``ci95 = (lo, hi)``."""

    value: float
    ci95: tuple[float, float]

    def to_dict(self) -> dict:
        return {"value": self.value, "ci95": [self.ci95[0], self.ci95[1]]}


@dataclass(frozen=True)
class Fit:
    """Quality of the simulated angle: ``rms_residual`` (rad) and ``r2`` (dimensionless)."""

    rms_residual: float
    r2: float


@dataclass(frozen=True, eq=False)
class Log:
    """A log read by :func:`read_log`, in SI units (angle rad; input in its own unit).

    Attributes
    ----------
    t, u, y : ndarray (N,)
        Times (s), input (``input_units``), angle (rad).
    axis : str
    input_units : str
    source : str
        The file.
    columns : mapping
        Role (``time, input, angle``) -> the column or key read.
    """

    t: np.ndarray
    u: np.ndarray
    y: np.ndarray
    axis: str
    input_units: str
    source: str
    columns: Mapping[str, str] = field(default_factory=dict)


@dataclass(frozen=True, eq=False)
class Identification:
    """The identified model of one axis (see the module docstring for the method).

    Attributes
    ----------
    model : str
        ``'double-integrator'`` or ``'pendulum'``.
    estimates : mapping
        ``input_gain`` (b, rad/s^2 per input unit), ``damping`` (a1, 1/s), ``stiffness``
        (a0, 1/s^2), ``dead_time_s`` (tau, s): each an :class:`Estimate` (the double
        integrator's damping and stiffness are 0 by structure, interval ``(0, 0)``).
    fit : Fit
        RMS residual (rad) and R^2 of the simulated angle.
    n_samples : int
    dt : float
        Sampling interval (s).
    input_units : str
    axis : str or None
    operating_point : tuple of 2 floats
        ``(u_op, y_op)``: input (its unit) and angle (rad) removed before fitting (the means
        over the samples before the input first moves, or the first sample).
    bias : float
        Fitted constant acceleration ``d`` (rad/s^2) of the deviation model: the operating
        point need not be an equilibrium (an unknown trim input, a gravity torque).
        ``trim_input = u_op - d / b`` holds the angle ``y_op`` at rest.
    initial_state : tuple of 2 floats
        Fitted deviation angle (rad) and rate (rad/s) at the first sample.
    filter_bandwidth : float
        The SVF constant lambda used (rad/s).
    n_eff : float
        Effective number of independent residuals (autocorrelation-corrected).
    t, u, y, y_fit : ndarray (N,)
        The data as fitted (s, input unit, rad; absolute values) and the simulated angle.
    """

    model: str
    estimates: Mapping[str, Estimate]
    fit: Fit
    n_samples: int
    dt: float
    input_units: str
    axis: str | None
    operating_point: tuple[float, float]
    bias: float
    initial_state: tuple[float, float]
    filter_bandwidth: float
    n_eff: float
    t: np.ndarray
    u: np.ndarray
    y: np.ndarray
    y_fit: np.ndarray

    @property
    def input_gain(self) -> Estimate:
        return self.estimates["input_gain"]

    @property
    def damping(self) -> Estimate:
        return self.estimates["damping"]

    @property
    def stiffness(self) -> Estimate:
        return self.estimates["stiffness"]

    @property
    def dead_time_s(self) -> Estimate:
        return self.estimates["dead_time_s"]

    @property
    def trim_input(self) -> float:
        """The input that holds the angle ``y_op`` at rest, ``u_op - bias / b`` (its unit;
        NaN when ``b = 0``)."""
        b = self.input_gain.value
        return self.operating_point[0] - self.bias / b if b > 0 else float("nan")

    def simulate(self, t, u, *, initial=(0.0, 0.0)) -> np.ndarray:
        """The model's angle for the input ``u`` held between the uniform times ``t``.

        Parameters
        ----------
        t : array_like (N,)
            Uniformly spaced times (s).
        u : array_like (N,)
            Absolute input (``input_units``), held from each sample to the next and equal to
            ``u[0]`` before ``t[0]``.
        initial : pair of floats
            Deviation angle (rad) and rate (rad/s) at ``t[0]`` (default: at rest at the
            operating point).

        Returns
        -------
        ndarray (N,)
            Absolute angle (rad): ``y_op`` plus the deviation of ``theta'' = -a1 theta' -
            a0 theta + b (u(t - tau) - u_op) + bias``, exactly discretized (zero-order hold,
            fractional dead time included).

        Raises
        ------
        ConfigError
            When ``t`` and ``u`` are not finite 1-D arrays of one length, or ``t`` is not
            strictly increasing and uniform.
        """
        t = _vector("t", t)
        u = _vector("u", u)
        if u.size != t.size:
            raise ConfigError([f"u: expected {t.size} samples like t, got {u.size}"])
        dt = _check_time("t", t, first_row=0)
        u_op, y_op = self.operating_point
        return y_op + _simulate(self.input_gain.value, self.damping.value, self.stiffness.value,
                                self.dead_time_s.value, dt, u - u_op,
                                (float(initial[0]), float(initial[1])), bias=self.bias,
                                before=float(u[0]) - u_op)


# --------------------------------------------------------------------------- reading logs
def _vector(name, value) -> np.ndarray:
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ConfigError([f"{name}: expected a 1-D array of numbers"]) from None
    if arr.ndim != 1:
        raise ConfigError([f"{name}: expected a 1-D array, got shape {arr.shape}"])
    return arr


def _check_finite(label, arr, first_row):
    bad = np.flatnonzero(~np.isfinite(arr))
    if bad.size:
        i = int(bad[0])
        raise ConfigError([f"{label}: not finite ({float(arr[i])!r}) at row {i + first_row}"
                           + (f" and {bad.size - 1} more row(s)" if bad.size > 1 else "")])


def _check_time(label, t, *, first_row) -> float:
    """Check strictly increasing, uniform times; return the sampling interval."""
    _check_finite(label, t, first_row)
    if t.size < 2:
        raise ConfigError([f"{label}: {t.size} sample(s); at least {MIN_SAMPLES} needed"])
    d = np.diff(t)
    bad = np.flatnonzero(d <= 0)
    if bad.size:
        i = int(bad[0]) + 1
        what = "repeated" if d[i - 1] == 0 else "decreasing"
        raise ConfigError([f"{label}: not strictly increasing ({what}: {float(t[i])!r} after "
                           f"{float(t[i - 1])!r} at row {i + first_row})"])
    dt = float(np.median(d))
    dev = np.abs(d - dt) / dt
    worst = int(np.argmax(dev))
    if dev[worst] > SAMPLING_TOLERANCE:
        raise ConfigError([f"{label}: non-uniform sampling (interval {d[worst]:.6g} s at row "
                           f"{worst + 1 + first_row}, median {dt:.6g} s, tolerance "
                           f"{SAMPLING_TOLERANCE:.0%}); resample the log to a uniform rate"])
    return dt


def _check_signals(t, u, y, *, labels=("t", "u", "y"), first_row=0) -> float:
    for label, arr in zip(labels, (t, u, y)):
        _check_finite(label, arr, first_row)
    if not (t.size == u.size == y.size):
        raise ConfigError([f"{labels[1]}, {labels[2]}: expected {t.size} samples like "
                           f"{labels[0]}, got {u.size} and {y.size}"])
    if t.size < MIN_SAMPLES:
        raise ConfigError([f"{labels[0]}: {t.size} samples; at least {MIN_SAMPLES} needed"])
    dt = _check_time(labels[0], t, first_row=first_row)
    if np.ptp(u) == 0.0:
        raise ConfigError([f"{labels[1]}: constant ({float(u[0])!r}): nothing excites the "
                           f"plant; log a step or PRBS experiment that starts before the input "
                           f"moves"])
    if np.ptp(y) == 0.0:
        raise ConfigError([f"{labels[2]}: constant ({float(y[0])!r}): the angle never moves "
                           f"(check the column and the encoder)"])
    return dt


def _parse_float(text):
    try:
        return float(text)
    except ValueError:
        return None


def _read_csv(p: Path, names: Mapping[str, str]):
    try:
        with p.open(newline="", encoding="utf-8-sig") as fh:
            reader = csv.reader(fh)
            header = next(reader, None)
            if header is None:
                raise ConfigError([f"{p}: empty file; expected a header row and samples"])
            header = [h.strip() for h in header]
            missing = [f"{role} column '{names[role]}'" for role in _ROLES
                       if names[role] not in header]
            if missing:
                raise ConfigError([f"{p}: no {', no '.join(missing)} (columns present: "
                                   f"{', '.join(header) or 'none'}); choose them with "
                                   f"--columns time=NAME,input=NAME,angle=NAME"])
            index = {role: header.index(names[role]) for role in _ROLES}
            cols = {role: [] for role in _ROLES}
            for row_no, row in enumerate(reader, start=2):
                if not row or all(not c.strip() for c in row):
                    continue
                for role in _ROLES:
                    j = index[role]
                    value = _parse_float(row[j]) if j < len(row) else None
                    if value is None:
                        got = repr(row[j]) if j < len(row) else "nothing"
                        raise ConfigError([f"{p}: column '{names[role]}': not a number ({got}) "
                                           f"at line {row_no}"])
                    cols[role].append(value)
    except UnicodeDecodeError:
        raise ConfigError([f"{p}: not a UTF-8 text CSV file"]) from None
    except csv.Error as exc:
        raise ConfigError([f"{p}: not a CSV file ({exc})"]) from None
    return tuple(np.asarray(cols[r], dtype=float) for r in _ROLES), 2, "line"


def _read_npz(p: Path, names: Mapping[str, str], axis: str):
    try:
        data = np.load(p, allow_pickle=False)
    except (ValueError, OSError, zipfile.BadZipFile) as exc:
        raise ConfigError([f"{p}: not an .npz trajectory file ({exc})"]) from None
    if not isinstance(data, np.lib.npyio.NpzFile):
        raise ConfigError([f"{p}: not an .npz trajectory file (a single array)"])
    with data:
        files = list(data.files)
        missing = [f"{role} key '{names[role]}'" for role in _ROLES if names[role] not in files]
        if missing:
            raise ConfigError([f"{p}: no {', no '.join(missing)} (keys present: "
                               f"{', '.join(files) or 'none'}); choose them with "
                               f"--columns time=KEY,input=KEY,angle=KEY"])
        j = AXES.index(axis)
        out = []
        for role in _ROLES:
            arr = np.asarray(data[names[role]], dtype=float)
            if role == "time":
                arr = arr.reshape(-1)
            elif arr.ndim == 2 and arr.shape[1] == len(AXES):
                arr = arr[:, j]
            elif arr.ndim != 1:
                raise ConfigError([f"{p}: key '{names[role]}' has shape {arr.shape}; expected "
                                   f"(N,) or (N, 3) with columns {', '.join(AXES)}"])
            out.append(arr)
    return tuple(out), 0, "row"


def read_log(path, *, axis: str = "pitch", columns: Mapping[str, str] | None = None,
             input_units: str = "Nm", angle_units: str = "rad",
             counts_per_rev: float = COUNTS_PER_REV) -> Log:
    """Read a logged experiment of one axis, in SI units.

    Parameters
    ----------
    path : str or os.PathLike
        A CSV file with a header row, or a ``hover-sim`` trajectory ``.npz`` (angles in rad,
        torques in N m; the axis picks column 0, 1, 2 = pitch, roll, yaw of ``y`` and ``u``).
    axis : {'pitch', 'roll', 'yaw'}
        The axis (names the result; selects the ``.npz`` column).
    columns : mapping, optional
        Role -> column name (CSV) or key (``.npz``) for the roles ``time``, ``input``,
        ``angle``; defaults ``time, input, angle`` (CSV) and ``t, u, y`` (``.npz``).
    input_units : {'V', 'Nm'}
        The input's unit (kept: ``input_gain`` is per this unit).  An ``.npz`` holds N m.
    angle_units : {'deg', 'rad', 'counts'}
        The angle's unit, converted to rad (``counts``: ``2 pi / counts_per_rev`` per count).
        An ``.npz`` holds rad.
    counts_per_rev : float
        Encoder counts per revolution (default :data:`COUNTS_PER_REV`).

    Returns
    -------
    Log

    Raises
    ------
    ConfigError
        One line: a bad option, a missing file, column or key (naming those present), a cell
        that is not a number, a non-finite value (naming the column and line), time not
        strictly increasing or not uniform, too few samples, a constant input or angle.
    """
    if axis not in AXES:
        raise ConfigError([f"axis: expected one of {', '.join(AXES)}, got {axis!r}"])
    if input_units not in INPUT_UNITS:
        raise ConfigError([f"input_units: expected one of {', '.join(INPUT_UNITS)}, "
                           f"got {input_units!r}"])
    if angle_units not in ANGLE_UNITS:
        raise ConfigError([f"angle_units: expected one of {', '.join(ANGLE_UNITS)}, "
                           f"got {angle_units!r}"])
    if isinstance(counts_per_rev, bool) or not isinstance(counts_per_rev, (int, float)) \
            or not math.isfinite(counts_per_rev) or counts_per_rev <= 0:
        raise ConfigError([f"counts_per_rev: expected a positive number, got {counts_per_rev!r}"])
    columns = dict(columns or {})
    unknown = sorted(set(columns) - set(_ROLES))
    if unknown:
        raise ConfigError([f"columns: unknown role(s) {', '.join(unknown)}; expected "
                           f"{', '.join(_ROLES)}"])
    p = Path(os.fspath(path))
    if not p.exists():
        raise ConfigError([f"{p}: no such file"])
    if not p.is_file():
        raise ConfigError([f"{p}: not a regular file"])
    is_npz = p.suffix.lower() == ".npz"
    if is_npz:
        if input_units != "Nm" or angle_units != "rad":
            raise ConfigError([f"{p}: an .npz trajectory holds angles in rad and torques in "
                               f"N m; drop --input-units/--angle-units (got {input_units}, "
                               f"{angle_units})"])
        names = {**_NPZ_DEFAULTS, **columns}
        (t, u, y), first_row, unit = _read_npz(p, names, axis)
    else:
        names = {**{r: r for r in _ROLES}, **columns}
        (t, u, y), first_row, unit = _read_csv(p, names)
    labels = tuple(f"{p}: {'key' if is_npz else 'column'} '{names[r]}'" for r in _ROLES)
    # rows of a CSV are its lines (the header is line 1); of an .npz, array indices
    try:
        _check_signals(t, u, y, labels=labels, first_row=first_row)
    except ConfigError as exc:
        raise ConfigError([exc.problems[0].replace(" at row ", f" at {unit} ")]) from None
    if angle_units == "deg":
        y = np.deg2rad(y)
    elif angle_units == "counts":
        y = y * (2.0 * math.pi / float(counts_per_rev))
    return Log(t=t, u=u, y=y, axis=axis, input_units=input_units, source=str(p),
               columns=names)


# --------------------------------------------------------------------------- numerics
def _expm(M: np.ndarray) -> np.ndarray:
    """Matrix exponential of a small matrix (scaling and squaring, Taylor degree 18)."""
    norm = float(np.max(np.sum(np.abs(M), axis=1))) if M.size else 0.0
    s = max(0, int(math.ceil(math.log2(norm))) + 1) if norm > 0.5 else 0
    A = M / (2.0 ** s)
    E = np.eye(M.shape[0])
    term = np.eye(M.shape[0])
    for k in range(1, 19):
        term = term @ A / k
        E = E + term
    for _ in range(s):
        E = E @ E
    return E


def _zoh(A: np.ndarray, B: np.ndarray, h: float):
    """``(Phi, Gamma)`` of ``x' = A x + B u`` over ``h`` with ``u`` held."""
    n = A.shape[0]
    M = np.zeros((n + 1, n + 1))
    M[:n, :n], M[:n, n] = A * h, B * h
    E = _expm(M)
    return E[:n, :n], E[:n, n]


def _foh(A: np.ndarray, B: np.ndarray, h: float):
    """``(Phi, G0, G1)``: ``x+ = Phi x + G0 v_k + G1 (v_{k+1} - v_k)``, ``v`` linear in between."""
    n = A.shape[0]
    M = np.zeros((n + 2, n + 2))
    M[:n, :n], M[:n, n], M[n, n + 1] = A * h, B * h, 1.0
    E = _expm(M)
    return E[:n, :n], E[:n, n], E[:n, n + 1]


def _recur(Phi: np.ndarray, W: np.ndarray, x0=None) -> np.ndarray:
    """Rows ``x_k`` of ``x_{k+1} = Phi x_k + W_k`` from ``x_0`` (zeros), k = 0..len(W)."""
    n = Phi.shape[0]
    out = np.empty((W.shape[0] + 1, n))
    P = Phi.tolist()
    x = [0.0] * n if x0 is None else [float(v) for v in x0]
    out[0] = x
    rows = W.tolist()
    if n == 2:
        (p00, p01), (p10, p11) = P
        a, b = x
        res = []
        for w0, w1 in rows:
            a, b = p00 * a + p01 * b + w0, p10 * a + p11 * b + w1
            res.append((a, b))
    elif n == 3:
        (p00, p01, p02), (p10, p11, p12), (p20, p21, p22) = P
        a, b, c = x
        res = []
        for w0, w1, w2 in rows:
            a, b, c = (p00 * a + p01 * b + p02 * c + w0, p10 * a + p11 * b + p12 * c + w1,
                       p20 * a + p21 * b + p22 * c + w2)
            res.append((a, b, c))
    else:  # pragma: no cover - only 2 and 3 states are used
        res = []
        xv = np.asarray(x)
        for w in W:
            xv = Phi @ xv + w
            res.append(tuple(xv))
    if res:
        out[1:] = res
    return out


def _filter_matrices(lam: float):
    A = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [-lam ** 3, -3.0 * lam ** 2, -3.0 * lam]])
    B = np.array([0.0, 0.0, 1.0])
    return A, B


def _svf_held(u: np.ndarray, lam: float, dt: float) -> np.ndarray:
    """States ``(F u, s F u, s^2 F u) / 1`` of ``F = 1/(s+lam)^3`` at the samples, ``u`` held."""
    A, B = _filter_matrices(lam)
    Phi, G = _zoh(A, B, dt)
    return _recur(Phi, np.outer(u[:-1], G))


def _svf_linear(y: np.ndarray, lam: float, dt: float) -> np.ndarray:
    """The same filter with ``y`` linear between samples (first-order hold)."""
    A, B = _filter_matrices(lam)
    Phi, G0, G1 = _foh(A, B, dt)
    return _recur(Phi, np.outer(y[:-1], G0) + np.outer(np.diff(y), G1))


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
    Phi, G = _zoh(A, B, (1.0 - f) * dt)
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
        fixed = [g3, g1, g2] if model == "double-integrator" \
            else [-Xy[:, 1], -Xy[:, 0], g3, g1, g2]
        self.fixed = np.column_stack(fixed)
        # b >= 0 (and a1, a0 >= 0): the leading columns; the bias d, theta(0), c are free
        self.n_constrained = 1 if model == "double-integrator" else 3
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


def _t_quantile(nu: float) -> float:
    """Two-sided 95 % Student-t quantile (Cornish-Fisher in 1/nu; the normal one for nu -> inf)."""
    z = _Z975
    nu = max(float(nu), 3.0)
    return (z + (z ** 3 + z) / (4 * nu) + (5 * z ** 5 + 16 * z ** 3 + 3 * z) / (96 * nu ** 2)
            + (3 * z ** 7 + 19 * z ** 5 + 17 * z ** 3 - 15 * z) / (384 * nu ** 3))


def _autocorrelation(r: np.ndarray, max_lag: int) -> np.ndarray:
    n = r.size
    size = 1 << int(math.ceil(math.log2(2 * n)))
    spec = np.fft.rfft(r - r.mean(), size)
    acov = np.fft.irfft(spec * np.conj(spec), size)[:max_lag + 1] / n
    return acov / acov[0] if acov[0] > 0 else np.zeros(max_lag + 1)


def _hac(X: np.ndarray, r: np.ndarray):
    """Newey-West covariance of least squares and the effective sample size."""
    n, p = X.shape
    max_lag = max(1, n // 4)
    rho = _autocorrelation(r, max_lag)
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


def _simulate(b, a1, a0, tau, dt, u_dev, initial, *, bias=0.0, before=0.0) -> np.ndarray:
    """Deviation angle of ``theta'' = -a1 theta' - a0 theta + b u(t - tau) + bias``, exactly
    (``u`` held between samples and equal to ``before`` before the first one)."""
    n = u_dev.size
    A = np.array([[0.0, 1.0], [-a0, -a1]])
    B = np.array([0.0, b])
    m = int(math.floor(tau / dt + 1e-9))
    f = tau / dt - m
    if f < 1e-9:
        f = 0.0
    pad = np.concatenate([np.full(m + 1, float(before)), u_dev])   # pad[i+m+1] = u_dev[i]
    k = np.arange(n - 1)
    v_now = pad[k + 1]          # u_dev[k - m]
    v_prev = pad[k]             # u_dev[k - m - 1]
    if f == 0.0:
        Phi, G = _zoh(A, B, dt)
        W = np.outer(v_now, G)
    else:
        # on [t_k, t_k + f dt) the delayed input is u[k-m-1], then u[k-m]
        P1, G1 = _zoh(A, B, f * dt)
        P2, G2 = _zoh(A, B, (1.0 - f) * dt)
        Phi = P2 @ P1
        W = np.outer(v_prev, P2 @ G1) + np.outer(v_now, G2)
    if bias:
        W = W + bias * _zoh(A, np.array([0.0, 1.0]), dt)[1]
    return _recur(Phi, W, x0=initial)[:, 0]


def _operating_point(u, y):
    span = float(np.ptp(u))
    moved = np.flatnonzero(np.abs(u - u[0]) > 0.05 * span)
    k = int(moved[0]) if moved.size else 1
    k = max(k, 1)
    return float(np.mean(u[:k])), float(np.mean(y[:k])), k


def identify(t, u, y, *, model: str = "double-integrator",
             max_delay: float = DEFAULT_MAX_DELAY, filter_bandwidth: float | None = None,
             input_units: str = "Nm", axis: str | None = None) -> Identification:
    """Identify ``theta'' = -a1 theta' - a0 theta + b u(t - tau)`` from a logged experiment.

    Parameters
    ----------
    t : array_like (N,)
        Uniformly sampled, strictly increasing times (s).
    u : array_like (N,)
        Input, held between samples (``input_units``).
    y : array_like (N,)
        Angle (rad).
    model : {'double-integrator', 'pendulum'}
        ``double-integrator`` fixes ``a0 = a1 = 0`` (Eq. 10/44); ``pendulum`` fits both.
    max_delay : float
        Upper end of the dead-time search (s, default 0.2), less than half the record.
    filter_bandwidth : float, optional
        The state-variable-filter constant lambda (rad/s); default ``2 pi * 2 Hz`` raised to
        twice the fitted natural frequency (see the module docstring).
    input_units : {'V', 'Nm'}
        The input's unit (labels only).
    axis : str, optional
        The axis' name (labels only).

    Returns
    -------
    Identification
        Estimates with 95 % intervals, the fit of the simulated angle, the data and the
        simulated angle.

    Raises
    ------
    ConfigError
        (a ValueError) One line: an option out of range, arrays of different lengths,
        non-finite values, time not strictly increasing or not uniform, fewer than
        :data:`MIN_SAMPLES` samples, or a constant input or angle.
    """
    if model not in MODELS:
        raise ConfigError([f"model: expected one of {', '.join(MODELS)}, got {model!r}"])
    if input_units not in INPUT_UNITS:
        raise ConfigError([f"input_units: expected one of {', '.join(INPUT_UNITS)}, "
                           f"got {input_units!r}"])
    t, u, y = _vector("t", t), _vector("u", u), _vector("y", y)
    dt = _check_signals(t, u, y)
    duration = float(t[-1] - t[0])
    if isinstance(max_delay, bool) or not isinstance(max_delay, (int, float)) \
            or not math.isfinite(max_delay) or max_delay < 0:
        raise ConfigError([f"max_delay: expected a number >= 0 (s), got {max_delay!r}"])
    if max_delay > duration / 2:
        raise ConfigError([f"max_delay: must be at most half the record ({duration / 2:.6g} s), "
                           f"got {max_delay!r}"])
    if filter_bandwidth is not None and (
            isinstance(filter_bandwidth, bool) or not isinstance(filter_bandwidth, (int, float))
            or not math.isfinite(filter_bandwidth) or not 0 < filter_bandwidth * dt <= 0.5):
        raise ConfigError([f"filter_bandwidth: expected a number in (0, {0.5 / dt:.6g}] rad/s "
                           f"(0.5 / dt), got {filter_bandwidth!r}"])

    u_op, y_op, _ = _operating_point(u, y)
    ud, yd, t0 = u - u_op, y - y_op, t - t[0]
    lam = float(filter_bandwidth) if filter_bandwidth is not None \
        else min(DEFAULT_FILTER, 0.5 / dt)
    fit = _fit(t0, ud, yd, dt, lam, model, max_delay)
    if filter_bandwidth is None and model == "pendulum":
        wn = math.sqrt(max(fit["theta"][2], 0.0))
        if 2.0 * wn > lam and 2.0 * wn * dt <= 0.5:
            lam = 2.0 * wn
            fit = _fit(t0, ud, yd, dt, lam, model, max_delay)
    theta, cov, n_eff, tau, tau_ci = (fit[k] for k in ("theta", "cov", "n_eff", "tau", "tau_ci"))
    p = theta.size
    q = _t_quantile(n_eff - p)
    half = q * np.sqrt(np.maximum(np.diag(cov), 0.0))

    def est(i):
        lo, hi = theta[i] - half[i], theta[i] + half[i]
        return Estimate(float(theta[i]), (float(max(lo, 0.0)), float(hi)))

    if model == "double-integrator":
        b, a1, a0 = float(theta[0]), 0.0, 0.0
        bias, y0, c = (float(v) for v in theta[1:4])
        estimates = {"input_gain": est(0), "damping": Estimate(0.0, (0.0, 0.0)),
                     "stiffness": Estimate(0.0, (0.0, 0.0))}
    else:
        b, a1, a0 = (float(v) for v in theta[:3])
        bias, y0, c = (float(v) for v in theta[3:6])
        estimates = {"input_gain": est(0), "damping": est(1), "stiffness": est(2)}
    estimates["dead_time_s"] = Estimate(float(tau), (float(tau_ci[0]), float(tau_ci[1])))
    initial = (y0, c - a1 * y0)
    y_fit = y_op + _simulate(b, a1, a0, tau, dt, ud, initial, bias=bias)
    res = y - y_fit
    ss_tot = float(np.sum((y - y.mean()) ** 2))
    quality = Fit(rms_residual=float(np.sqrt(np.mean(res ** 2))),
                  r2=float(1.0 - np.sum(res ** 2) / ss_tot) if ss_tot > 0 else float("nan"))
    return Identification(model=model, estimates=estimates, fit=quality, n_samples=int(t.size),
                          dt=dt, input_units=input_units, axis=axis,
                          operating_point=(u_op, y_op), bias=bias, initial_state=initial,
                          filter_bandwidth=lam, n_eff=n_eff, t=t, u=u, y=y, y_fit=y_fit)


def _fit(t0, ud, yd, dt, lam, model, max_delay):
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
    cov, n_eff = _hac(X, r)
    # profile of the residual: tau's interval by the F-test of one parameter
    nu = max(n_eff - X.shape[1] - 1, 1.0)
    limit = rss_min * (1.0 + _t_quantile(nu) ** 2 / nu)
    tau_ci = (_profile_edge(rss, tau, 0.0, limit, dt), _profile_edge(rss, tau, max_delay, limit,
                                                                     dt))
    return {"theta": theta, "cov": cov, "n_eff": n_eff, "tau": tau, "tau_ci": tau_ci}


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


# --------------------------------------------------------------------------- output
_UNITS = {"input_gain": "rad/s^2 per {u}", "damping": "1/s", "stiffness": "1/s^2",
          "dead_time_s": "s"}
_SYMBOLS = {"input_gain": "b = g/J", "damping": "a1 = c/J", "stiffness": "a0 = k/J",
            "dead_time_s": "tau"}
_UNIT_TEXT = {"Nm": "N m", "V": "V"}


def _g(x: float, digits: int = 5) -> str:
    return f"{x:.{digits}g}"


def _toml(x: float, digits: int = 6) -> str:
    """A TOML float with ``digits`` significant digits (``nan`` as TOML writes it)."""
    if not math.isfinite(x):
        return "nan" if math.isnan(x) else ("inf" if x > 0 else "-inf")
    return repr(float(f"{x:.{digits}g}"))


def render_snippet(ident: Identification, *, source: str | None = None) -> str:
    """A TOML snippet of the identified numbers to paste into a parameter file.

    Every number is explained in a comment.  With the input in N m (``J = 1 / b``) the
    snippet holds ``[plant] inertia`` and the ``[rig]`` keys ``stiffness_nm_per_rad``
    (``k = a0 J``), ``damping_nms_per_rad`` (``c = a1 J``; pendulum model only) and
    ``delay_s`` (``tau``, one dead time for all axes); the per-axis lists carry the shipped
    parameter set's values for the other two axes (edit them if you identified those too).
    With the input in volts only ``[rig] delay_s`` can be pasted (``b = g / J`` does not
    separate ``g`` from ``J``); the gain, damping and stiffness stay comments.  Keys the file
    does not set keep the paper's values.

    Parameters
    ----------
    ident : Identification
    source : str, optional
        The log's name, quoted in the header comment.

    Returns
    -------
    str
        TOML text that :func:`design.parameters.load_parameters` accepts.
    """
    from design.parameters import load_parameters

    axis = ident.axis if ident.axis in AXES else None
    unit = _UNIT_TEXT[ident.input_units]
    e = ident.estimates
    b, a1, a0, tau = (e[k] for k in _ESTIMATES)
    fixed = ident.model == "double-integrator"

    def ci(est, fn=lambda v: v):
        lo, hi = sorted((fn(est.ci95[0]), fn(est.ci95[1])))
        return f"95 %: {_g(lo)} to {_g(hi)}"

    lines = [f"# hover-design identify: {axis or 'one'} axis"
             + (f" from {source}" if source else "")
             + f" ({ident.model} model, {ident.n_samples} samples at {_g(1.0 / ident.dt)} Hz)",
             "# model: theta'' = -a1 theta' - a0 theta + b u(t - tau), per unit inertia J:",
             f"#   b   = g/J = {_g(b.value)} rad/s^2 per {unit} ({ci(b)}): input gain",
             f"#   a1  = c/J = {_g(a1.value)} 1/s"
             + (" (fixed: double integrator)" if fixed else f" ({ci(a1)}): damping"),
             f"#   a0  = k/J = {_g(a0.value)} 1/s^2"
             + (" (fixed: double integrator)" if fixed else f" ({ci(a0)}): stiffness"),
             f"#   tau = {_g(tau.value)} s ({ci(tau)}): dead time",
             f"# fit of the simulated angle: RMS residual {_g(ident.fit.rms_residual, 4)} rad, "
             f"R^2 {ident.fit.r2:.6f}"]
    torque = ident.input_units == "Nm" and b.value > 0
    if axis is None:
        lines.append("# (no axis named: nothing to paste)")
        return "\n".join(lines) + "\n"
    j = AXES.index(axis)
    paper = load_parameters()

    def entries(values, value, what):
        items = [_toml(v) for v in values]
        items[j] = _toml(value)
        others = ", ".join(a for a in AXES if a != axis)
        return f"[{', '.join(items)}]   # {axis}: {what}; {others}: the shipped values"

    if torque:
        J = 1.0 / b.value
        inv = (lambda v: 1.0 / v if v > 0 else float("inf"))
        what = f"J = 1/b (kg m^2, {ci(b, inv)})"
        lines += ["", "[plant]", f"inertia = {entries(paper.plant.inertia, J, what)}"]
    lines += ["", "[rig]"]
    if torque and not fixed:
        lines += [f"stiffness_nm_per_rad = "
                  f"{entries(paper.rig.stiffness_nm_per_rad, a0.value * J, 'k = a0 J (N m/rad)')}",
                  f"damping_nms_per_rad = "
                  f"{entries(paper.rig.damping_nms_per_rad, a1.value * J, 'c = a1 J (N m s/rad)')}"]
    elif torque:
        lines.append("# stiffness and damping: not estimated by the double-integrator model "
                     "(use --model pendulum)")
    else:
        lines.append(f"# the input is in {unit}: b = g/J does not separate the gain g from J, so "
                     f"no inertia, stiffness or damping in N m")
    lines.append(f"delay_s = {_toml(tau.value)}   # tau (s): one dead time for all three axes")
    return "\n".join(lines) + "\n"


def identification_json(ident: Identification, *, source: str | None = None) -> dict:
    """``{"axis", "model", "estimates": {name: {"value", "ci95"}}, "fit": {"rms_residual",
    "r2"}, "n_samples", "snippet"}`` (SI units: rad, s; input_gain per input unit)."""
    return {"axis": ident.axis, "model": ident.model,
            "estimates": {k: ident.estimates[k].to_dict() for k in _ESTIMATES},
            "fit": {"rms_residual": ident.fit.rms_residual, "r2": ident.fit.r2},
            "n_samples": ident.n_samples,
            "snippet": render_snippet(ident, source=source)}


def render_identification(ident: Identification, *, fmt: str = "text",
                          source: str | None = None) -> str:
    """The identification as text (estimates, intervals, units, fit, snippet) or JSON."""
    if fmt == "json":
        return json.dumps(identification_json(ident, source=source), indent=2)
    if fmt != "text":
        raise ValueError(f"fmt: expected 'text' or 'json', got {fmt!r}")
    unit = _UNIT_TEXT[ident.input_units]
    head = (f"{ident.axis or 'axis'}: {ident.model} model, {ident.n_samples} samples at "
            f"{_g(1.0 / ident.dt)} Hz" + (f" from {source}" if source else ""))
    rows = [("quantity", "symbol", "value", "95 % interval", "unit")]
    for key in _ESTIMATES:
        est = ident.estimates[key]
        fixed = ident.model == "double-integrator" and key in ("damping", "stiffness")
        rows.append((key, _SYMBOLS[key], _g(est.value),
                     "0 (fixed by the model)" if fixed
                     else f"[{_g(est.ci95[0])}, {_g(est.ci95[1])}]",
                     _UNITS[key].format(u=unit)))
    widths = [max(len(r[i]) for r in rows) for i in range(5)]
    table = ["  ".join(c.ljust(w) for c, w in zip(r, widths)).rstrip() for r in rows]
    u_op, y_op = ident.operating_point
    lines = [head,
             "model: theta'' = -a1 theta' - a0 theta + b u(t - tau) (deviations from the "
             "operating point)", ""] + table + [
        "",
        f"fit (simulated angle): RMS residual {_g(ident.fit.rms_residual, 4)} rad "
        f"({_g(math.degrees(ident.fit.rms_residual), 4)} deg), R^2 {ident.fit.r2:.6f}",
        f"operating point: input {_g(u_op)} {unit}, angle {_g(math.degrees(y_op))} deg, "
        f"acceleration bias {_g(ident.bias, 4)} rad/s^2 (trim input "
        f"{_g(ident.trim_input, 4)} {unit})",
        f"SVF lambda {_g(ident.filter_bandwidth, 4)} rad/s, "
        f"effective samples {ident.n_eff:.0f} of {ident.n_samples}"]
    if ident.input_units == "Nm" and ident.input_gain.value > 0:
        lines.append(f"inertia J = 1/b = {_g(1.0 / ident.input_gain.value)} kg m^2")
    lines += ["", "parameter-file snippet:", render_snippet(ident, source=source).rstrip()]
    return "\n".join(lines)


def plot_identification(ident: Identification, path) -> Path:
    """Write a figure of the measured and the fitted (simulated) angle, and the input.

    Parameters
    ----------
    ident : Identification
    path : str or os.PathLike
        Image file (its suffix picks the format, e.g. ``.png``).

    Returns
    -------
    Path
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    path = Path(os.fspath(path))
    fig, (ax1, ax2) = plt.subplots(2, 1, sharex=True, figsize=(8, 5.5),
                                   gridspec_kw={"height_ratios": [3, 1]})
    t = ident.t - ident.t[0]
    ax1.plot(t, np.degrees(ident.y), lw=1.0, label="measured")
    ax1.plot(t, np.degrees(ident.y_fit), lw=1.0, ls="--",
             label=f"fitted ({ident.model}, R$^2$ = {ident.fit.r2:.4f})")
    ax1.set_ylabel(f"{ident.axis or 'angle'} (deg)")
    ax1.legend(loc="best")
    ax1.grid(True, alpha=0.3)
    ax2.step(t, ident.u, where="post", lw=1.0, color="C2")
    ax2.set_ylabel(f"input ({_UNIT_TEXT[ident.input_units]})")
    ax2.set_xlabel("time (s)")
    ax2.grid(True, alpha=0.3)
    b, tau = ident.input_gain.value, ident.dead_time_s.value
    per = _UNIT_TEXT[ident.input_units]
    ax1.set_title(f"b = {_g(b, 4)} rad/s$^2$ per {per}, a1 = {_g(ident.damping.value, 4)} 1/s, "
                  f"a0 = {_g(ident.stiffness.value, 4)} 1/s$^2$, tau = {_g(tau, 3)} s",
                  fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
