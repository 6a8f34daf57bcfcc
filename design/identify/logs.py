"""Reading a logged experiment of one axis and mapping it onto the toolkit's conventions.

A CSV with a header row (or a ``hover-sim`` trajectory ``.npz``).  Roles and their columns:
``time``, ``angle`` and either one ``input`` column (the axis input itself, in N m or V) or the
four motor voltages ``front, back, right, left`` (volts, absolute, e.g. around 6 V each), from
which the axis input is formed through the mixing of :mod:`derive.rig` (evaluated by
:func:`design.rig_model.axis_inputs`, i.e. :func:`generated.rig.motor_torques` at ``l K_f =
K_t = 1``): the *differential voltage*

* pitch ``V_F - V_B``, roll ``V_R - V_L``, yaw ``V_R + V_L - V_F - V_B``,

so that ``input_gain`` is per volt of it (``l K_f / J_x`` on pitch, ``K_t / J_z`` on yaw).  The
angle is converted to rad (``deg``, ``rad`` or encoder ``counts``) and multiplied by
``angle_sign`` (+1 or -1: the lab's encoder sign against ours; -1 flips it).  Every problem of
a log raises :class:`design.parameters.ConfigError` with one line: a missing file or column
(naming those present), a cell that is not a number, a non-finite value, time not strictly
increasing or not uniform (:data:`SAMPLING_TOLERANCE`: such logs are refused, not resampled),
too few samples, a constant input or angle.  Rows are read by the C parser of NumPy when the
file is regular, so a million rows take about a second and 100 MB.
"""

from __future__ import annotations

import csv
import math
import os
import zipfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Mapping

import numpy as np

from design.parameters import ConfigError
from design.schema import AXES

__all__ = ["INPUT_UNITS", "ANGLE_UNITS", "COUNTS_PER_REV", "MIN_SAMPLES", "MAX_SAMPLES",
           "SAMPLING_TOLERANCE", "ROLES", "MOTOR_ROLES", "Log", "read_log", "axis_input",
           "check_signals", "vector", "check_time", "open_text"]

#: Input units: the input is never converted, ``input_gain`` is per this unit.
INPUT_UNITS = ("V", "Nm")
#: Angle units of a log (converted to rad).
ANGLE_UNITS = ("deg", "rad", "counts")
#: Encoder resolution of the Quanser 3 DOF Hover (counts per revolution).
COUNTS_PER_REV = 8192
#: Fewest samples a log must hold.
MIN_SAMPLES = 50
#: Most samples a log may hold (400 s at 500 Hz: the fit's time and memory stay bounded).
MAX_SAMPLES = 200_000
#: Largest relative deviation of a sampling interval from the median one.
SAMPLING_TOLERANCE = 0.01
#: Column roles: one input column, or the four motor voltages.
ROLES = ("time", "input", "angle", "front", "back", "right", "left")
MOTOR_ROLES = ("front", "back", "right", "left")
_NPZ_DEFAULTS = {"time": "t", "input": "u", "angle": "y"}


@dataclass(frozen=True, eq=False)
class Log:
    """A log read by :func:`read_log`, in SI units (angle rad, our sign; input in its unit).

    Attributes
    ----------
    t, u, y : ndarray (N,)
        Times (s), axis input (``input_units``; with motor columns the differential voltage),
        angle (rad, multiplied by ``angle_sign``).
    axis : str
    input_units : str
    source : str
        The file.
    columns : mapping
        Role -> the column or key read.
    angle_sign : int
        +1 or -1 (the sign applied to the logged angle).
    motors : ndarray (N, 4) or None
        The motor voltages (F, B, R, L) when the log gave them.
    angle_units : str
        The logged angle's unit (converted).
    """

    t: np.ndarray
    u: np.ndarray
    y: np.ndarray
    axis: str
    input_units: str
    source: str
    columns: Mapping[str, str] = field(default_factory=dict)
    angle_sign: int = 1
    motors: np.ndarray | None = None
    angle_units: str = "rad"


def vector(name, value) -> np.ndarray:
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ConfigError([f"{name}: expected a 1-D array of numbers"]) from None
    if arr.ndim != 1:
        raise ConfigError([f"{name}: expected a 1-D array, got shape {arr.shape}"])
    return arr


def axis_input(axis: str, motors) -> np.ndarray:
    """The differential voltage of ``axis`` from the motor voltages ``(V_F, V_B, V_R, V_L)``.

    Parameters
    ----------
    axis : {'pitch', 'roll', 'yaw'}
    motors : array_like (N, 4)
        Voltages in the order front, back, right, left (V).

    Returns
    -------
    ndarray (N,)
        ``V_F - V_B`` (pitch), ``V_R - V_L`` (roll), ``V_R + V_L - V_F - V_B`` (yaw): the row
        of the mixing ``tau = M V`` of :mod:`derive.rig` per unit ``l K_f`` (``K_t``).
    """
    from design.rig_model import axis_inputs

    v = np.asarray(motors, dtype=float)
    return np.asarray(axis_inputs(tuple(v.T))[AXES.index(axis)], dtype=float)


def _check_finite(label, arr, first_row):
    bad = np.flatnonzero(~np.isfinite(arr))
    if bad.size:
        i = int(bad[0])
        raise ConfigError([f"{label}: not finite ({float(arr[i])!r}) at row {i + first_row}"
                           + (f" and {bad.size - 1} more row(s)" if bad.size > 1 else "")])


def check_time(label, t, *, first_row) -> float:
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


def check_signals(t, u, y, *, labels=("t", "u", "y"), first_row=0) -> float:
    for label, arr in zip(labels, (t, u, y)):
        _check_finite(label, arr, first_row)
    if not (t.size == u.size == y.size):
        raise ConfigError([f"{labels[1]}, {labels[2]}: expected {t.size} samples like "
                           f"{labels[0]}, got {u.size} and {y.size}"])
    if t.size < MIN_SAMPLES:
        raise ConfigError([f"{labels[0]}: {t.size} samples; at least {MIN_SAMPLES} needed"])
    dt = check_time(labels[0], t, first_row=first_row)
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


def open_text(p: Path):
    """The CSV text of ``p`` (``.gz``: through gzip, as NumPy's reader opens it too)."""
    if p.suffix.lower() == ".gz":
        import gzip

        return gzip.open(p, "rt", newline="", encoding="utf-8-sig")
    return p.open(newline="", encoding="utf-8-sig")


def _read_csv(p: Path, names: Mapping[str, str], roles):
    try:
        with open_text(p) as fh:
            reader = csv.reader(fh)
            header = next(reader, None)
            if header is None:
                raise ConfigError([f"{p}: empty file; expected a header row and samples"])
            header = [h.strip() for h in header]
            missing = [f"{role} column '{names[role]}'" for role in roles
                       if names[role] not in header]
            if missing:
                raise ConfigError([f"{p}: no {', no '.join(missing)} (columns present: "
                                   f"{', '.join(header) or 'none'}); choose them with "
                                   f"--columns {','.join(r + '=NAME' for r in roles)}"])
            index = [header.index(names[role]) for role in roles]
    except UnicodeDecodeError:
        raise ConfigError([f"{p}: not a UTF-8 text CSV file"]) from None
    except csv.Error as exc:
        raise ConfigError([f"{p}: not a CSV file ({exc})"]) from None
    try:   # the fast path: NumPy's C parser, at most MAX_SAMPLES + 1 rows
        data = np.loadtxt(p, delimiter=",", skiprows=1, usecols=index, ndmin=2,
                          max_rows=MAX_SAMPLES + 1, encoding="utf-8-sig", dtype=float)
    except (ValueError, IndexError):
        data = _read_rows(p, names, roles, index)
    if data.shape[0] > MAX_SAMPLES:
        raise ConfigError([f"{p}: more than {MAX_SAMPLES} samples; cut the log (or decimate "
                           f"it) to at most {MAX_SAMPLES} rows"])
    return tuple(data[:, j].copy() for j in range(len(roles))), 2, "line"


def _read_rows(p: Path, names, roles, index) -> np.ndarray:
    """The slow path, for its error message: the first cell that is not a number."""
    out = []
    with open_text(p) as fh:
        reader = csv.reader(fh)
        next(reader, None)
        for row_no, row in enumerate(reader, start=2):
            if not row or all(not c.strip() for c in row):
                continue
            values = []
            for role, j in zip(roles, index):
                value = _parse_float(row[j]) if j < len(row) else None
                if value is None:
                    got = repr(row[j]) if j < len(row) else "nothing"
                    raise ConfigError([f"{p}: column '{names[role]}': not a number ({got}) "
                                       f"at line {row_no}"])
                values.append(value)
            out.append(values)
            if len(out) > MAX_SAMPLES:
                break
    return np.asarray(out, dtype=float).reshape(-1, len(roles))


def _read_npz(p: Path, names: Mapping[str, str], axis: str, roles):
    try:
        data = np.load(p, allow_pickle=False)
    except (ValueError, OSError, zipfile.BadZipFile) as exc:
        raise ConfigError([f"{p}: not an .npz trajectory file ({exc})"]) from None
    if not isinstance(data, np.lib.npyio.NpzFile):
        raise ConfigError([f"{p}: not an .npz trajectory file (a single array)"])
    with data:
        files = list(data.files)
        missing = [f"{role} key '{names[role]}'" for role in roles if names[role] not in files]
        if missing:
            raise ConfigError([f"{p}: no {', no '.join(missing)} (keys present: "
                               f"{', '.join(files) or 'none'}); choose them with "
                               f"--columns {','.join(r + '=KEY' for r in roles)}"])
        j = AXES.index(axis)
        out = []
        for role in roles:
            arr = np.asarray(data[names[role]], dtype=float)
            if role == "time":
                arr = arr.reshape(-1)
            elif arr.ndim == 2 and arr.shape[1] == len(AXES) and role in ("input", "angle"):
                arr = arr[:, j]
            elif arr.ndim != 1:
                raise ConfigError([f"{p}: key '{names[role]}' has shape {arr.shape}; expected "
                                   f"(N,) or (N, 3) with columns {', '.join(AXES)}"])
            if arr.size > MAX_SAMPLES:
                raise ConfigError([f"{p}: more than {MAX_SAMPLES} samples; cut the log"])
            out.append(arr)
    return tuple(out), 0, "row"


def read_log(path, *, axis: str = "pitch", columns: Mapping[str, str] | None = None,
             input_units: str | None = None, angle_units: str = "rad",
             counts_per_rev: float = COUNTS_PER_REV, angle_sign: int = 1) -> Log:
    """Read a logged experiment of one axis, in SI units and our sign convention.

    Parameters
    ----------
    path : str or os.PathLike
        A CSV file with a header row, or a ``hover-sim`` trajectory ``.npz`` (angles in rad,
        torques in N m; the axis picks column 0, 1, 2 = pitch, roll, yaw of ``y`` and ``u``).
    axis : {'pitch', 'roll', 'yaw'}
        The axis (names the result; selects the ``.npz`` column and the mixing row).
    columns : mapping, optional
        Role -> column name (CSV) or key (``.npz``) for the roles ``time``, ``angle`` and
        either ``input`` or all four of ``front, back, right, left`` (motor voltages, V);
        defaults ``time, input, angle`` (CSV) and ``t, u, y`` (``.npz``).
    input_units : {'V', 'Nm'}, optional
        The input's unit (kept: ``input_gain`` is per this unit).  Default ``'V'`` with motor
        columns (which must be volts), else ``'Nm'``.  An ``.npz`` holds N m.
    angle_units : {'deg', 'rad', 'counts'}
        The angle's unit, converted to rad (``counts``: ``2 pi / counts_per_rev`` per count).
    counts_per_rev : float
        Encoder counts per revolution (default :data:`COUNTS_PER_REV`).
    angle_sign : {1, -1}
        Multiplies the logged angle (-1: the lab's encoder counts the other way).

    Returns
    -------
    Log

    Raises
    ------
    ConfigError
        One line: a bad option, a missing file, column or key (naming those present), a cell
        that is not a number, a non-finite value (naming the column and line), time not
        strictly increasing or not uniform, too few or too many samples, a constant input or
        angle.
    """
    if axis not in AXES:
        raise ConfigError([f"axis: expected one of {', '.join(AXES)}, got {axis!r}"])
    columns = dict(columns or {})
    unknown = sorted(set(columns) - set(ROLES))
    if unknown:
        raise ConfigError([f"columns: unknown role(s) {', '.join(unknown)}; expected "
                           f"{', '.join(ROLES)}"])
    motor_given = [r for r in MOTOR_ROLES if r in columns]
    if motor_given and len(motor_given) != 4:
        raise ConfigError([f"columns: the motor voltages need all of front, back, right, left; "
                           f"got only {', '.join(motor_given)}"])
    if motor_given and "input" in columns:
        raise ConfigError(["columns: give either input= or the four motor columns "
                           "front=, back=, right=, left=, not both"])
    motors = bool(motor_given)
    if input_units is None:
        input_units = "V" if motors else "Nm"
    if input_units not in INPUT_UNITS:
        raise ConfigError([f"input_units: expected one of {', '.join(INPUT_UNITS)}, "
                           f"got {input_units!r}"])
    if motors and input_units != "V":
        raise ConfigError([f"input_units: the motor columns are voltages (V), got "
                           f"{input_units!r}"])
    if angle_units not in ANGLE_UNITS:
        raise ConfigError([f"angle_units: expected one of {', '.join(ANGLE_UNITS)}, "
                           f"got {angle_units!r}"])
    if isinstance(counts_per_rev, bool) or not isinstance(counts_per_rev, (int, float)) \
            or not math.isfinite(counts_per_rev) or counts_per_rev <= 0:
        raise ConfigError([f"counts_per_rev: expected a positive number, got {counts_per_rev!r}"])
    if angle_sign not in (1, -1) or isinstance(angle_sign, bool):
        raise ConfigError([f"angle_sign: expected 1 or -1, got {angle_sign!r}"])
    p = Path(os.fspath(path))
    if not p.exists():
        raise ConfigError([f"{p}: no such file"])
    if not p.is_file():
        raise ConfigError([f"{p}: not a regular file"])
    roles = ("time", "angle") + MOTOR_ROLES if motors else ("time", "input", "angle")
    is_npz = p.suffix.lower() == ".npz"
    if is_npz:
        if not motors and (input_units != "Nm" or angle_units != "rad"):
            raise ConfigError([f"{p}: an .npz trajectory holds angles in rad and torques in "
                               f"N m; drop --input-units/--angle-units (got {input_units}, "
                               f"{angle_units})"])
        names = {**_NPZ_DEFAULTS, **columns}
        cols, first_row, unit = _read_npz(p, names, axis, roles)
    else:
        names = {**{r: r for r in ("time", "input", "angle")}, **columns}
        cols, first_row, unit = _read_csv(p, names, roles)
    data = dict(zip(roles, cols))
    label = {r: f"{p}: {'key' if is_npz else 'column'} '{names[r]}'" for r in roles}
    t, y = data["time"], data["angle"]
    try:
        if motors:
            V = np.column_stack([data[r] for r in MOTOR_ROLES]) if t.size else np.zeros((0, 4))
            for r in MOTOR_ROLES:
                _check_finite(label[r], data[r], first_row)
            u = axis_input(axis, V)
            ulabel = (f"{p}: the {axis} input ({_MIX_TEXT[axis]} of columns "
                      + ", ".join(f"'{names[r]}'" for r in MOTOR_ROLES) + ")")
        else:
            V = None
            u = data["input"]
            ulabel = label["input"]
        check_signals(t, u, y, labels=(label["time"], ulabel, label["angle"]),
                      first_row=first_row)
    except ConfigError as exc:
        raise ConfigError([exc.problems[0].replace(" at row ", f" at {unit} ")]) from None
    if angle_units == "deg":
        y = np.deg2rad(y)
    elif angle_units == "counts":
        y = y * (2.0 * math.pi / float(counts_per_rev))
    if angle_sign == -1:
        y = -y
    return Log(t=t, u=u, y=y, axis=axis, input_units=input_units, source=str(p),
               columns={r: names[r] for r in roles}, angle_sign=int(angle_sign), motors=V,
               angle_units=angle_units)


_MIX_TEXT = {"pitch": "V_F - V_B", "roll": "V_R - V_L", "yaw": "V_R + V_L - V_F - V_B"}
