"""A unit's logs in our units and signs: the CSV reader of ``hover-sim validate``.

A lab logs what its real-time target sees: the four motor voltages it writes (absolute, around
an operating point) and the encoder angles, in its own column names, units and signs.
:func:`read_log` maps the columns onto ours (``--columns``, else ``[rig.channels]`` of the
parameter file, else :data:`DEFAULT_COLUMNS`), converts the angles to radians and to our sign
(``[rig] angle_sign``) and checks the log (one line per problem: a missing column, a cell that
is not a finite number, time not strictly increasing or not uniform, too few or too many rows,
constant voltages).  ``.gz`` files are read through gzip.
"""

from __future__ import annotations

import array
import csv
import math
import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from design.identify.logs import SAMPLING_TOLERANCE  # the rule of identification too
from design.parameters import ConfigError
from design.schema import AXES

__all__ = ["ROLES", "DEFAULT_COLUMNS", "MIN_SAMPLES", "MAX_ROWS", "SAMPLING_TOLERANCE",
           "ValidationLog", "read_log", "parse_columns"]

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
    from design.identify.logs import open_text

    try:
        fh = open_text(p)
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
    dt = float(f"{float(np.median(d)):.12g}")     # 0.01, not 0.009999999999999787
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
