"""Validated parameter sets: the one source of numbers for ``design`` and ``sim``.

A parameter set is a TOML file (the paper's Tables I-IV ship as ``design/params/paper.toml``).
:func:`load_parameters` overlays a user's file on the shipped one, validates every key
(types, shapes, signs, ranges; unknown keys are rejected) and reports *all* problems at once
in a :class:`ConfigError` whose ``problems`` are lines such as
``mrac_fsf.gamma[2]: must be > 0, got -1``.

This module imports neither SymPy nor NumPy, so the simulator can load parameters quickly.
Per-axis values are tuples ordered ``(pitch, roll, yaw)`` (paper: phi/I_x, theta/I_y, psi/I_z).
"""

from __future__ import annotations

import difflib
import math
import tomllib
from dataclasses import dataclass, fields
from importlib import resources
from pathlib import Path
from typing import Any, Callable

__all__ = [
    "AXES",
    "ConfigError",
    "ParameterSet",
    "PlantParams",
    "ReferenceParams",
    "SimulationParams",
    "ProportionalParams",
    "ISTRParams",
    "MRACFullStateParams",
    "MRACOutputParams",
    "DisturbanceStep",
    "MRACDisturbanceParams",
    "load_parameters",
    "paper_parameters_path",
    "parameters_from_dict",
    "parse_overrides",
]

AXES = ("pitch", "roll", "yaw")


class ConfigError(ValueError):
    """A parameter file is invalid; ``problems`` lists every problem as ``key.path: message``."""

    def __init__(self, problems: list[str], *, source: str | None = None):
        self.problems = list(problems)
        self.source = source
        where = f" in {source}" if source else ""
        super().__init__(f"{len(self.problems)} problem(s){where}:\n" + "\n".join(self.problems))


# --------------------------------------------------------------------------- typed results
@dataclass(frozen=True)
class PlantParams:
    """Table I: true inertias ``(I_x, I_y, I_z)`` in kg m^2."""

    inertia: tuple[float, float, float]


@dataclass(frozen=True)
class ReferenceParams:
    """Section V: square-wave reference on all axes (amplitude in degrees)."""

    amplitude_deg: float
    period_s: float
    start_high: bool


@dataclass(frozen=True)
class SimulationParams:
    """Run length, rates, initial state, noise and divergence limits."""

    duration_s: float
    rate_hz: float
    istr_plant_dt_s: float
    initial_state_deg: tuple[float, ...]
    noise_std_deg: float
    seed: int
    max_angle_deg: float
    max_torque_nm: float


@dataclass(frozen=True)
class ProportionalParams:
    """Section IV-A / V-A: specs, design inertias and the (mismatched) plant inertias."""

    po_pct: float
    ts_s: float
    design_inertia: tuple[float, float, float]
    plant_inertia: tuple[float, float, float]


@dataclass(frozen=True)
class ISTRParams:
    """Section IV-B / V-B: sampling, discrete model, MDPP variant and RLS settings."""

    h_s: float
    omega: float
    zeta: float
    design: str
    observer_pole: float
    forgetting: float
    p0: float
    theta0: tuple[tuple[float, float, float, float], ...]


@dataclass(frozen=True)
class MRACFullStateParams:
    """Table II: full-state MRAC."""

    initial_inertia: tuple[float, float, float]
    po_pct: float
    ts_s: float
    q: tuple[tuple[float, float], tuple[float, float]]
    gamma: tuple[float, float, float]
    psi: str


@dataclass(frozen=True)
class MRACOutputParams:
    """Table III: output-feedback MRAC."""

    initial_inertia: tuple[float, float, float]
    po_pct: float
    ts_s: float
    a0: tuple[float, float, float]
    gamma1: tuple[float, float, float]
    gamma2: tuple[float, float, float]
    wiring: str


@dataclass(frozen=True)
class DisturbanceStep:
    """Section V-E: a torque step ``torque_nm`` on ``axis`` from ``time_s`` on."""

    axis: str
    torque_nm: float
    time_s: float


@dataclass(frozen=True)
class MRACDisturbanceParams:
    """Table IV: MRAC with disturbance rejection (on top of :class:`MRACFullStateParams`)."""

    cutoff_hz: float
    d0: tuple[float, float, float]
    form: str
    gamma_d: tuple[tuple[float, float], ...]
    disturbance: DisturbanceStep


@dataclass(frozen=True)
class ParameterSet:
    """A complete, validated parameter set; ``source`` names the file(s) it came from."""

    plant: PlantParams
    reference: ReferenceParams
    simulation: SimulationParams
    proportional: ProportionalParams
    istr: ISTRParams
    mrac_fsf: MRACFullStateParams
    mrac_of: MRACOutputParams
    mrac_dr: MRACDisturbanceParams
    source: str = "paper.toml"

    def to_dict(self) -> dict[str, Any]:
        """Plain nested dict (tuples as lists), e.g. for JSON output."""
        return _to_plain(self)


def _to_plain(obj):
    if hasattr(obj, "__dataclass_fields__"):
        return {f.name: _to_plain(getattr(obj, f.name)) for f in fields(obj) if f.name != "source"}
    if isinstance(obj, tuple):
        return [_to_plain(v) for v in obj]
    return obj


# --------------------------------------------------------------------------- validators
# A validator takes (path, value, problems) and returns the converted value (or None on error).
_Validator = Callable[[str, Any, list], Any]


def _fmt(value) -> str:
    if isinstance(value, float) and value.is_integer():
        return repr(int(value)) if abs(value) < 1e15 else repr(value)
    return repr(value)


def _real(*, gt=None, ge=None, lt=None, le=None, open_interval=None) -> _Validator:
    def check(path, value, problems):
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            problems.append(f"{path}: expected a number, got {type(value).__name__} {value!r}")
            return None
        v = float(value)
        if not math.isfinite(v):
            problems.append(f"{path}: must be finite, got {value!r}")
            return None
        if open_interval is not None:
            lo, hi = open_interval
            if not lo < v < hi:
                problems.append(f"{path}: must be in ({_fmt(lo)}, {_fmt(hi)}), got {_fmt(value)}")
                return None
        if gt is not None and not v > gt:
            problems.append(f"{path}: must be > {_fmt(gt)}, got {_fmt(value)}")
            return None
        if ge is not None and not v >= ge:
            problems.append(f"{path}: must be >= {_fmt(ge)}, got {_fmt(value)}")
            return None
        if lt is not None and not v < lt:
            problems.append(f"{path}: must be < {_fmt(lt)}, got {_fmt(value)}")
            return None
        if le is not None and not v <= le:
            problems.append(f"{path}: must be <= {_fmt(le)}, got {_fmt(value)}")
            return None
        return v

    return check


def _integer(*, ge=None) -> _Validator:
    def check(path, value, problems):
        if isinstance(value, bool) or not isinstance(value, int):
            problems.append(f"{path}: expected an integer, got {type(value).__name__} {value!r}")
            return None
        if ge is not None and value < ge:
            problems.append(f"{path}: must be >= {ge}, got {value}")
            return None
        return value

    return check


def _boolean(path, value, problems):
    if not isinstance(value, bool):
        problems.append(f"{path}: expected true or false, got {value!r}")
        return None
    return value


def _choice(*options: str) -> _Validator:
    def check(path, value, problems):
        if value not in options:
            opts = ", ".join(repr(o) for o in options)
            problems.append(f"{path}: must be one of {opts}, got {value!r}")
            return None
        return value

    return check


def _vector(n: int, item: _Validator) -> _Validator:
    def check(path, value, problems):
        if not isinstance(value, list):
            problems.append(f"{path}: expected a list of {n} values, got {type(value).__name__}")
            return None
        if len(value) != n:
            problems.append(f"{path}: expected {n} values, got {len(value)}")
            return None
        out = [item(f"{path}[{i}]", v, problems) for i, v in enumerate(value)]
        return None if any(o is None for o in out) else tuple(out)

    return check


def _spd2(path, value, problems):
    mat = _vector(2, _vector(2, _real()))(path, value, problems)
    if mat is None:
        return None
    (a, b), (c, d) = mat
    if b != c:
        problems.append(f"{path}: must be symmetric, got {[list(r) for r in mat]}")
        return None
    if not (a > 0 and a * d - b * c > 0):
        problems.append(f"{path}: must be positive definite, got {[list(r) for r in mat]}")
        return None
    return mat


def _axis_name(path, value, problems):
    return _choice(*AXES)(path, value, problems)


_POS = _real(gt=0)
_NONNEG = _real(ge=0)
_PO = _real(open_interval=(0, 100))
_TRIPLE_POS = _vector(3, _POS)

# Schema: section -> {key: validator | nested schema dict}
_SCHEMA: dict[str, dict[str, Any]] = {
    "plant": {"inertia": _TRIPLE_POS},
    "reference": {"amplitude_deg": _real(), "period_s": _POS, "start_high": _boolean},
    "simulation": {
        "duration_s": _POS,
        "rate_hz": _POS,
        "istr_plant_dt_s": _POS,
        "initial_state_deg": _vector(6, _real()),
        "noise_std_deg": _NONNEG,
        "seed": _integer(ge=0),
        "max_angle_deg": _POS,
        "max_torque_nm": _POS,
    },
    "proportional": {
        "po_pct": _PO,
        "ts_s": _POS,
        "design_inertia": _TRIPLE_POS,
        "plant_inertia": _TRIPLE_POS,
    },
    "istr": {
        "h_s": _POS,
        "omega": _POS,
        "zeta": _real(open_interval=(0, 1)),
        "design": _choice("cancel", "nocancel"),
        "observer_pole": _real(gt=-1, lt=1),
        "forgetting": _real(gt=0, le=1),
        "p0": _POS,
        "theta0": _vector(3, _vector(4, _real())),
    },
    "mrac_fsf": {
        "initial_inertia": _TRIPLE_POS,
        "po_pct": _PO,
        "ts_s": _POS,
        "q": _spd2,
        "gamma": _TRIPLE_POS,
        "psi": _choice("estimate", "absorbed"),
    },
    "mrac_of": {
        "initial_inertia": _TRIPLE_POS,
        "po_pct": _PO,
        "ts_s": _POS,
        "a0": _TRIPLE_POS,
        "gamma1": _TRIPLE_POS,
        "gamma2": _TRIPLE_POS,
        "wiring": _choice("paper", "authors"),
    },
    "mrac_dr": {
        "cutoff_hz": _POS,
        "d0": _vector(3, _real()),
        "form": _choice("vector", "btpe"),
        "gamma_d": _vector(3, _vector(2, _POS)),
        "disturbance": {"axis": _axis_name, "torque_nm": _real(), "time_s": _NONNEG},
    },
}

_CLASSES = {
    "plant": PlantParams,
    "reference": ReferenceParams,
    "simulation": SimulationParams,
    "proportional": ProportionalParams,
    "istr": ISTRParams,
    "mrac_fsf": MRACFullStateParams,
    "mrac_of": MRACOutputParams,
    "mrac_dr": MRACDisturbanceParams,
    "mrac_dr.disturbance": DisturbanceStep,
}


def _unknown(path: str, key: str, known) -> str:
    close = difflib.get_close_matches(key, list(known), n=1)
    hint = f" (did you mean {close[0]!r}?)" if close else ""
    where = f"{path}.{key}" if path else key
    return f"{where}: unknown key{hint}"


def _merge(base: dict, over: dict) -> dict:
    out = dict(base)
    for key, value in over.items():
        if isinstance(value, dict) and isinstance(out.get(key), dict):
            out[key] = _merge(out[key], value)
        else:
            out[key] = value
    return out


def _validate(schema: dict, data: dict, path: str, problems: list) -> dict:
    out = {}
    for key in data:
        if key not in schema:
            problems.append(_unknown(path, key, schema))
    for key, rule in schema.items():
        where = f"{path}.{key}" if path else key
        if key not in data:
            problems.append(f"{where}: missing")
            continue
        value = data[key]
        if isinstance(rule, dict):
            if not isinstance(value, dict):
                problems.append(f"{where}: expected a table, got {type(value).__name__}")
                continue
            out[key] = _validate(rule, value, where, problems)
        else:
            out[key] = rule(where, value, problems)
    return out


def _build(section: str, values: dict):
    cls = _CLASSES[section]
    kwargs = {}
    for f in fields(cls):
        v = values[f.name]
        if isinstance(v, dict):
            v = _build(f"{section}.{f.name}", v)
        kwargs[f.name] = v
    return cls(**kwargs)


def paper_parameters_path() -> Path:
    """Path of the shipped paper parameter set (``design/params/paper.toml``)."""
    return Path(str(resources.files("design.params").joinpath("paper.toml")))


def _read_toml(path: Path, what: str) -> dict:
    try:
        with open(path, "rb") as fh:
            return tomllib.load(fh)
    except FileNotFoundError:
        raise ConfigError([f"{what}: file not found: {path}"], source=str(path)) from None
    except IsADirectoryError:
        raise ConfigError([f"{what}: is a directory, expected a TOML file: {path}"]) from None
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError([f"{what}: not valid TOML ({exc})"], source=str(path)) from None


def parameters_from_dict(data: dict, *, source: str = "<dict>", overlay: bool = True) -> ParameterSet:
    """Validate a nested dict (as parsed from TOML) into a :class:`ParameterSet`.

    Parameters
    ----------
    data : dict
        Sections and keys as in ``paper.toml``.
    source : str, optional
        Name used in error messages and stored on the result.
    overlay : bool, optional
        If True (default) keys missing from ``data`` keep the shipped paper values.

    Returns
    -------
    ParameterSet

    Raises
    ------
    TypeError
        ``data`` is not a dict.
    ConfigError
        Listing every problem (unknown keys, wrong types or shapes, values out of range).
    """
    if not isinstance(data, dict):
        raise TypeError(f"data: expected a dict of sections, got {type(data).__name__}")
    if overlay:
        base = _read_toml(paper_parameters_path(), "paper.toml")
        data = _merge(base, data)
    problems: list[str] = []
    values = _validate(_SCHEMA, data, "", problems)
    if not problems:
        _cross_checks(values, problems)
    if problems:
        raise ConfigError(problems, source=source)
    sections = {name: _build(name, values[name]) for name in _SCHEMA}
    return ParameterSet(**sections, source=source)


def _cross_checks(v: dict, problems: list) -> None:
    sim = v["simulation"]
    dt = 1.0 / sim["rate_hz"]
    ratio = v["istr"]["h_s"] / sim["istr_plant_dt_s"]
    if abs(ratio - round(ratio)) > 1e-9 * max(1.0, ratio):
        problems.append(
            f"simulation.istr_plant_dt_s: must divide istr.h_s = {v['istr']['h_s']} "
            f"into a whole number of steps, got {sim['istr_plant_dt_s']}"
        )
    if sim["duration_s"] < dt:
        problems.append(f"simulation.duration_s: must be >= one control period {dt}, got {sim['duration_s']}")


def parse_overrides(items) -> dict:
    """Turn ``["istr.design=nocancel", "plant.inertia=[0.06, 0.06, 0.12]"]`` into a nested dict.

    Each item is ``KEY.PATH=VALUE``; VALUE is read as a TOML value (numbers, booleans, arrays,
    quoted strings) and taken as a bare string when it is not one (``nocancel``).

    Parameters
    ----------
    items : iterable of str or None
        The ``--set`` items, in order (a later item overrides an earlier one).

    Returns
    -------
    dict
        Nested ``{section: {key: value}}``, for :func:`parameters_from_dict` (not validated).

    Raises
    ------
    ConfigError
        For items without ``=`` or with an empty key (all such items at once).
    """
    out: dict = {}
    problems = []
    for item in items or ():
        if not isinstance(item, str) or "=" not in item:
            problems.append(f"--set {item!r}: expected KEY=VALUE, e.g. istr.design=nocancel")
            continue
        key, _, text = item.partition("=")
        path = [k.strip() for k in key.strip().split(".")]
        if not all(path):
            problems.append(f"--set {item!r}: empty key")
            continue
        try:
            value = tomllib.loads(f"v = {text.strip()}")["v"]
        except tomllib.TOMLDecodeError:
            value = text.strip()
        node = out
        for k in path[:-1]:
            node = node.setdefault(k, {})
            if not isinstance(node, dict):
                problems.append(f"--set {item!r}: {k} is set to a value and a table")
                break
        else:
            node[path[-1]] = value
    if problems:
        raise ConfigError(problems)
    return out


def load_parameters(path: str | Path | None = None, *, overrides=None) -> ParameterSet:
    """Load and validate a parameter set.

    Parameters
    ----------
    path : str or Path, optional
        A TOML file; keys it omits keep the paper's values. ``None`` loads the paper's set.
    overrides : sequence of str, optional
        ``KEY.PATH=VALUE`` items applied on top of the file (see :func:`parse_overrides`),
        validated like the file's keys (the CLIs' ``--set``).

    Returns
    -------
    ParameterSet

    Raises
    ------
    ConfigError
        One line per problem, each naming its key path.
    """
    extra = parse_overrides(overrides)
    sets = "".join(f" --set {item}" for item in overrides or ())
    if path is None:
        data = _read_toml(paper_parameters_path(), "paper.toml")
        if not extra:
            return parameters_from_dict(data, source="paper.toml", overlay=False)
        return parameters_from_dict(_merge(data, extra), source="paper.toml" + sets,
                                    overlay=False)
    if not isinstance(path, (str, Path)):
        raise TypeError(f"path: expected a file path, got {type(path).__name__}")
    p = Path(path)
    data = _merge(_read_toml(p, "config"), extra)
    source = str(p) + sets
    return parameters_from_dict(data, source=source, overlay=True)
