"""Writing one axis' identified numbers into a parameter file (``identify --into FILE``).

The ``[rig]`` per-axis keys (:mod:`design.rig_model`, lists ordered pitch, roll, yaw) that a
voltage log identifies: ``input_gain`` (b), ``stiffness_per_inertia`` (k/J),
``damping_per_inertia`` (c/J), ``accel_bias`` (a), ``delay_s`` (tau, one per axis) and
``angle_sign``; ``motor_lag_s`` only when the fit modelled a lag (it does not: the key is left
as it is).  A list key needs all three entries: the other axes' come from the file when it has
them (through :func:`design.rig_model.rig_model` of the file, so a key the file derives from
the datasheet keys keeps that value), else the datasheet defaults.

The file is created (a parameter file holding only this ``[rig]`` section) or edited in place:
inside ``[rig]`` the assignments of these keys are replaced (other keys, sections and comments
are kept), and a comment line ``# identify: <axis> from <log>`` records which axes were
identified, so that a second run on an axis says it replaced that axis' numbers.  A log read through the
four motor columns also sets ``[rig.channels]``: its column names (``time``, the axis' angle,
``front, back, right, left``), ``angle_units`` (``deg`` or ``rad``) and ``v_operating`` (the
mean motor voltage over the rest segment), so that ``hover-sim validate`` reads the unit's logs
without ``--columns`` (the last run's names win where logs differ).  The new text
is loaded with :func:`design.parameters.load_parameters` before it replaces the file, and it
replaces it atomically (a temporary file in the same folder, then :func:`os.replace`).
"""

from __future__ import annotations

import json
import math
import os
import re
import tempfile
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from design.parameters import ConfigError
from design.schema import AXES

__all__ = ["WRITTEN_KEYS", "IntoResult", "rig_keys", "log_channels", "write_into"]

#: The per-axis keys ``--into`` writes (``motor_lag_s`` only when a lag was fitted).
WRITTEN_KEYS = ("input_gain", "stiffness_per_inertia", "damping_per_inertia", "accel_bias",
                "delay_s", "angle_sign")
_MARK = re.compile(r"^#\s*identify:\s*(pitch|roll|yaw)\b")
_HEADER = re.compile(r"^\s*\[\s*([A-Za-z0-9_.\-\" ]+?)\s*\]\s*(#.*)?$")


@dataclass(frozen=True)
class IntoResult:
    """What ``--into`` wrote: ``file``, ``axis``, ``keys`` (key -> the axis' value),
    ``replaced`` (the file held numbers identified for this axis before), ``channels`` (the
    ``[rig.channels]`` entries set)."""

    file: str
    axis: str
    keys: dict
    replaced: bool
    channels: dict = field(default_factory=dict)

    def to_dict(self) -> dict:
        return {"file": self.file, "axis": self.axis, "keys": dict(self.keys),
                "replaced": self.replaced, "channels": dict(self.channels)}


def _num(x: float) -> str:
    if not math.isfinite(x):   # pragma: no cover - estimates are finite
        raise ConfigError([f"--into: cannot write a non-finite number ({x!r})"])
    return repr(float(f"{x:.8g}"))


def rig_keys(ident, base) -> dict:
    """The per-axis lists of :data:`WRITTEN_KEYS` with ``ident.axis``' entry identified.

    Parameters
    ----------
    ident : Identification
        Of an axis, with the input in volts (the axis' differential voltage).
    base : design.parameters.ParameterSet
        The parameter set the other axes' values come from.

    Returns
    -------
    dict
        key -> list of 3 (floats; ints for ``angle_sign``).
    """
    from design.rig_model import rig_model

    if ident.axis not in AXES:
        raise ConfigError([f"--into: needs --axis (one of {', '.join(AXES)})"])
    if ident.input_units != "V":
        raise ConfigError(["--into: the [rig] numbers are per volt of the axis' differential "
                           "voltage; give the motor columns or --input-units V"])
    j = AXES.index(ident.axis)
    have = rig_model(base).to_dict()
    e = ident.estimates
    mine = {"input_gain": e["input_gain"].value,
            "stiffness_per_inertia": max(e["stiffness"].value, 0.0),
            "damping_per_inertia": max(e["damping"].value, 0.0),
            "accel_bias": e["accel_bias"].value,
            "delay_s": e["dead_time_s"].value,
            "angle_sign": int(ident.angle_sign)}
    out = {}
    for key in WRITTEN_KEYS:
        values = list(have[key])
        values[j] = mine[key]
        out[key] = [int(v) for v in values] if key == "angle_sign" else \
            [float(f"{float(v):.8g}") for v in values]
    return out


def _line(key, values) -> str:
    if key == "angle_sign":
        return f"{key} = [{', '.join(str(int(v)) for v in values)}]"
    return f"{key} = [{', '.join(_num(v) for v in values)}]"


def _assignment_end(lines, i) -> int:
    """The index after the (possibly multi-line) assignment starting at ``lines[i]``."""
    depth = 0
    k = i
    while k < len(lines):
        text = re.sub(r'"[^"]*"|\'[^\']*\'', "", lines[k].split("#", 1)[0])
        depth += text.count("[") - text.count("]")
        k += 1
        if depth <= 0:
            break
    return k


def _edit(text: str, section_name: str, lines_new: list, keys, *, mark: str | None = None,
          axis: str | None = None):
    """Replace the assignments of ``keys`` in the table ``[section_name]`` (appending the
    table when absent) by ``lines_new``; with ``mark``, drop ``axis``' old mark and add it.

    Returns the new text and whether ``axis`` had a mark (its numbers are replaced)."""
    lines = text.splitlines()
    start = None
    for i, line in enumerate(lines):
        m = _HEADER.match(line)
        if m and m.group(1).replace(" ", "") == section_name:
            start = i
            break
    head = [mark] if mark else []
    if start is None:
        body = ([] if not lines or not lines[-1].strip() else [""]) \
            + [f"[{section_name}]"] + head + lines_new
        return "\n".join(lines + body) + "\n", False
    end = len(lines)
    for i in range(start + 1, len(lines)):
        if _HEADER.match(lines[i]) and not lines[i].lstrip().startswith("#"):
            end = i
            break
    section = lines[start + 1:end]
    kept, replaced = [], False
    i = 0
    pattern = re.compile(r"^\s*(" + "|".join(map(re.escape, keys)) + r")\s*=")
    while i < len(section):
        line = section[i]
        mk = _MARK.match(line.strip())
        if mk and mark:
            if mk.group(1) == axis:
                replaced = True
            else:
                kept.append(line)
            i += 1
            continue
        if pattern.match(line):
            i = _assignment_end(section, i)
            continue
        kept.append(line)
        i += 1
    while kept and not kept[-1].strip():
        kept.pop()
    tail = [""] if end < len(lines) else []
    out = lines[:start + 1] + kept + head + lines_new + tail + lines[end:]
    return "\n".join(out) + "\n", replaced


def _channel_line(key, value) -> str:
    if isinstance(value, str):
        return f"{key} = {json.dumps(value)}"
    return f"{key} = {_num(float(value))}"


def write_into(path, ident, *, source: str | None = None,
               channels: dict | None = None) -> IntoResult:
    """Create or update the parameter file ``path`` with ``ident``'s axis (atomically).

    Parameters
    ----------
    path : str or os.PathLike
    ident : Identification
    source : str, optional
        The log's name (recorded in the file's comment).
    channels : dict, optional
        ``[rig.channels]`` entries to set (the log's column names ``time``, the axis' angle,
        ``front, back, right, left``; ``angle_units``; ``v_operating``), other entries kept.

    Returns
    -------
    IntoResult

    Raises
    ------
    ConfigError
        One line: the folder does not exist, the file is not a valid parameter file (named by
        the loader's first problem), the input is not in volts, no axis.
    """
    from design.parameters import load_parameters

    p = Path(os.fspath(path))
    folder = p.parent if str(p.parent) else Path(".")
    if not folder.is_dir():
        raise ConfigError([f"--into: no such directory {folder}"])
    if p.exists():
        if not p.is_file():
            raise ConfigError([f"--into: {p} is not a regular file"])
        try:
            text = p.read_text(encoding="utf-8")
            tomllib.loads(text)
        except (UnicodeDecodeError, tomllib.TOMLDecodeError) as exc:
            raise ConfigError([f"--into: {p} is not a TOML parameter file ({exc})"]) from None
        try:
            base = load_parameters(p)
        except ConfigError as exc:
            raise ConfigError([f"--into: {p}: {exc.problems[0]}"]) from None
    else:
        text, base = "", load_parameters()
    keys = rig_keys(ident, base)
    if not text:
        text = ("# Parameter file written by `hover-design identify --into`: the [rig] numbers of "
                "one unit\n# (per axis: pitch, roll, yaw). Keys not set keep the paper's "
                "values.\n")
    mark = f"# identify: {ident.axis}" + (f" from {source}" if source else "")
    new_text, replaced = _edit(text, "rig", [_line(k, v) for k, v in keys.items()], keys,
                               mark=mark, axis=ident.axis)
    if channels:
        new_text, _ = _edit(new_text, "rig.channels",
                            [_channel_line(k, v) for k, v in channels.items()], channels)
    fd, tmp = tempfile.mkstemp(prefix=f".{p.name}.", suffix=".tmp", dir=folder)
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            fh.write(new_text)
        try:
            load_parameters(tmp)
        except ConfigError as exc:
            raise ConfigError([f"--into: the updated {p} would not load: "
                               f"{exc.problems[0]}"]) from None
        os.replace(tmp, p)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)
    j = AXES.index(ident.axis)
    return IntoResult(file=str(p), axis=ident.axis, keys={k: v[j] for k, v in keys.items()},
                      replaced=replaced, channels=dict(channels or {}))


def log_channels(log, ident) -> dict:
    """The ``[rig.channels]`` entries of a log read through the motor columns (else ``{}``).

    Parameters
    ----------
    log : design.identify.logs.Log
    ident : Identification
        Its operating point's rest segment gives ``v_operating``.
    """
    if log.motors is None or ident.axis not in AXES:
        return {}
    names = log.columns
    out = {"time": names["time"], ident.axis: names["angle"]}
    out.update({r: names[r] for r in ("front", "back", "right", "left")})
    if log.source and getattr(log, "angle_units", None) in ("deg", "rad"):
        out["angle_units"] = log.angle_units
    u = np.asarray(log.u)
    moved = np.flatnonzero(np.abs(u - u[0]) > 0.05 * float(np.ptp(u)))
    k = max(int(moved[0]) if moved.size else 1, 1)
    out["v_operating"] = float(f"{float(np.mean(log.motors[:k])):.6g}")
    return out
