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
import tomllib
from dataclasses import dataclass, fields, replace
from importlib import resources
from pathlib import Path
from typing import Any

from design.registry import (CONTROLLER_NAMES, PLANT_KINDS, controller_names, default_scenario,
                             design_module, section_defaults)
from design.suggest import unknown_name
from design.robust import SECTION as _ROBUST_SECTION
from design.robust import Params as RobustParams
from design.schema import (AXES, NONNEG, PO, POS, TRIPLE_INERTIA, TRIPLE_POS, axis_name, boolean,
                           choice, fmt, integer, is_optional, optional, positive, real,
                           scalar_or_vector, sign, spd2, text, vector)

__all__ = [
    "AXES",
    "ConfigError",
    "ParameterSet",
    "PlantParams",
    "ReferenceParams",
    "RobustParams",
    "RigParams",
    "RigChannels",
    "SimulationParams",
    "DisturbanceStep",
    "DEFAULT_FRACTION_OF_AUTHORITY",
    "MonteCarloParams",
    "ScenarioParams",
    "SCENARIO_SCHEMA",
    "load_parameters",
    "paper_parameters_path",
    "parameters_from_dict",
    "parse_overrides",
]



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
    """``[plant]``: true inertias ``(I_x, I_y, I_z)`` in kg m^2 (Table I)."""

    inertia: tuple[float, float, float]


@dataclass(frozen=True)
class RigChannels:
    """``[rig.channels]``: how one unit's logs name their columns (every key optional).

    ``time``, ``pitch``, ``roll``, ``yaw`` (the encoder angles), ``front``, ``back``, ``right``,
    ``left`` (the four motor voltages F, B, R, L) are the log's column names; ``angle_units``
    (``'deg'`` or ``'rad'``) the unit of its angle columns; ``v_operating`` (V) the motors'
    voltage at the operating point (hover trim), removed before the axis inputs are formed.
    ``None``: not given (the readers' defaults apply).
    """

    time: str | None = None
    pitch: str | None = None
    roll: str | None = None
    yaw: str | None = None
    front: str | None = None
    back: str | None = None
    right: str | None = None
    left: str | None = None
    angle_units: str | None = None
    v_operating: float | None = None

    def column(self, name: str) -> str | None:
        """The log column of ``name`` (``'time'``, an axis or a motor), or ``None``."""
        return getattr(self, name)


@dataclass(frozen=True)
class RigParams:
    """``[rig]``: the real rig behind ``--plant rig`` (motors, amplifier, body, encoders).

    Motors F, B, R, L give ``tau = M V`` (:mod:`generated.rig`); torque commands are
    allocated to voltages ``V = v_bias + M^+ tau`` and clipped to ``[v_min, v_max]`` by the
    amplifier.  Per axis the body adds ``-k angle - c rate``.  Encoders quantize the angles to
    ``counts_per_rev`` (0: no quantization); rates come from a filtered derivative of the
    quantized angles with cut-off ``rate_filter_hz``.

    The per-axis keys a voltage log identifies (issue 19; each ``None`` when absent, then
    derived from the datasheet keys above, see :func:`design.rig_model.rig_model`):
    ``input_gain`` (rad/s^2 per V of the axis' differential voltage), ``stiffness_per_inertia``
    (1/s^2), ``damping_per_inertia`` (1/s), ``accel_bias`` (rad/s^2), ``angle_sign`` (+1/-1
    per encoder).  ``delay_s`` and ``motor_lag_s`` are one number for all axes or a tuple
    ``(pitch, roll, yaw)``.  ``channels``: the unit's log column names (:class:`RigChannels`).

    ``unit_gain_scale`` (optional, ``(s_p, s_r, s_y)``, default ``(1, 1, 1)`` when absent): the
    simulated unit's input gain over the file's model, a mismatch nobody identified.  The
    plant's motor torque on each axis is multiplied by it; the allocation, the applied-torque
    estimate, the designs, the torque authority and the C export do not know it (they use the
    model above), so it is the one key that makes the simulated unit differ from the model
    the controllers were built with (:func:`sim.plants.rig.rig_plant`).
    """

    kf_n_per_v: float
    kt_nm_per_v: float
    arm_m: float
    v_min: float
    v_max: float
    v_bias: float
    delay_s: float | tuple[float, float, float]
    motor_lag_s: float | tuple[float, float, float]
    stiffness_nm_per_rad: tuple[float, float, float]
    damping_nms_per_rad: tuple[float, float, float]
    counts_per_rev: int
    rate_filter_hz: float
    allocation: str = "linear"
    input_gain: tuple[float, float, float] | None = None
    stiffness_per_inertia: tuple[float, float, float] | None = None
    damping_per_inertia: tuple[float, float, float] | None = None
    accel_bias: tuple[float, float, float] | None = None
    angle_sign: tuple[int, int, int] | None = None
    unit_gain_scale: tuple[float, float, float] | None = None
    channels: RigChannels = RigChannels()


@dataclass(frozen=True)
class ReferenceParams:
    """``[reference]``: square-wave reference on all axes (amplitude in degrees; Section V)."""

    amplitude_deg: float
    period_s: float
    start_high: bool


@dataclass(frozen=True)
class SimulationParams:
    """``[simulation]``: run length, control rate, initial state, noise and divergence limits."""

    duration_s: float
    rate_hz: float
    initial_state_deg: tuple[float, ...]
    noise_std_deg: float
    seed: int
    max_angle_deg: float
    max_torque_nm: float


@dataclass(frozen=True)
class MonteCarloParams:
    """``[montecarlo]``: distributions of ``hover-sim montecarlo`` (:mod:`sim.studies.montecarlo`).

    Attributes
    ----------
    distribution : {'uniform', 'lognormal'}
        Shape of the relative spreads: factor uniform in ``[1 - s, 1 + s]``, or
        ``ln(factor) ~ N(0, s^2)``.
    inertia_rel_spread : tuple of 3 floats
        Relative spread ``s`` of the true inertias around the scenario's (pitch, roll, yaw).
    disturbance_scale : (float, float)
        Range of the factor on the scenario's disturbance torque (uniform).
    disturbance_time_s : (float, float)
        Range of the disturbance time (s, uniform).
    noise_std_deg : (float, float)
        Range of the measurement-noise standard deviation (deg, uniform).
    initial_estimate_rel_spread : float
        Relative spread of the adaptive controllers' initial estimates.
    max_rms_error_deg : float
        Requirement: ``rms_error_deg`` of every axis at most this (deg; 0 = none).
    require_settled : bool
        Requirement: every axis settled (2 %) after the last switch.
    runs_per_task : int
        Runs simulated together in one task (a batch).
    """

    distribution: str
    inertia_rel_spread: tuple[float, float, float]
    disturbance_scale: tuple[float, float]
    disturbance_time_s: tuple[float, float]
    noise_std_deg: tuple[float, float]
    initial_estimate_rel_spread: float
    max_rms_error_deg: float
    require_settled: bool
    runs_per_task: int


#: Default share of an axis' torque authority a disturbance step has on the rig.
DEFAULT_FRACTION_OF_AUTHORITY = 0.5


@dataclass(frozen=True)
class DisturbanceStep:
    """A torque step ``torque_nm`` on ``axis`` from ``time_s`` on (Section V-E).

    On the paper's plants the step is ``torque_nm``.  On the rig it is ``fraction_of_authority``
    times the axis' torque authority computed from ``[rig]`` (:mod:`design.authority`), with the
    sign of ``torque_nm``; a fraction above 1 is refused there (the motors cannot reject it).
    """

    axis: str
    torque_nm: float
    time_s: float
    fraction_of_authority: float = DEFAULT_FRACTION_OF_AUTHORITY


@dataclass(frozen=True)
class ScenarioParams:
    """``[scenario.<id>]``: one simulation as data.

    Attributes
    ----------
    controller : str
        Registered controller (:data:`design.registry.CONTROLLER_NAMES`).
    description : str
    plant : str
        Plant kind (:data:`design.registry.PLANT_KINDS`).
    plant_inertia : tuple of 3 floats or None
        Inertias of the simulated plant; None = ``[plant].inertia`` (Table I).
    plant_dt_s : float or None
        Plant integration step; None = the controller's period.
    design : tuple of (key, value)
        Overrides of the controller section's keys for this scenario.
    disturbance : DisturbanceStep or None
        Torque step; None = no disturbance.
    noise_std_deg, duration_s : float or None
        Overrides of ``[simulation]``; None = the section's value.
    figures : tuple of int
        Paper figure numbers, one per figure of the controller's catalogue (0 = none).
    plot : bool
        Whether ``hover-sim paper`` draws its figures.
    supplementary : bool
        A supplementary run (checks a claim; not one of the paper's Section V runs).
    paper_run : bool
        Whether ``hover-sim paper`` runs it (default true; false for long studies such as the
        600 s drift runs, which ``hover-sim run <id>`` runs on their own).
    purpose : str
        What it checks (shown in the report).
    beside : str
        A scenario id: ``hover-sim paper`` runs this (supplementary) scenario whenever it runs
        that one on the scenarios' own plants, and the report sets the two side by side (e.g.
        ``mrac_cl`` beside ``mrac_fsf``: "Concurrent learning (beyond the paper)"); ``""``:
        none.
    """

    controller: str
    description: str = ""
    plant: str = "nonlinear"
    plant_inertia: tuple[float, float, float] | None = None
    plant_dt_s: float | None = None
    design: tuple = ()
    disturbance: DisturbanceStep | None = None
    noise_std_deg: float | None = None
    duration_s: float | None = None
    figures: tuple[int, ...] = ()
    plot: bool = True
    supplementary: bool = False
    paper_run: bool = True
    purpose: str = ""
    beside: str = ""

    def design_overrides(self) -> dict:
        """``design`` as a dict ``{key: value}``."""
        return dict(self.design)


@dataclass(frozen=True)
class ParameterSet:
    """A complete, validated parameter set; ``source`` names the file(s) it came from.

    Controller sections are reached as attributes named after the controller
    (``params.mrac_fsf.gamma``); scenarios with :meth:`scenario`.
    """

    plant: PlantParams
    reference: ReferenceParams
    simulation: SimulationParams
    rig: RigParams
    robust: RobustParams
    montecarlo: MonteCarloParams
    controllers: tuple
    scenarios: tuple
    source: str = "paper.toml"
    #: ``((controller, ((key, value), ...)), ...)``: each section's ``on_rig`` table, the keys
    #: ``--plant rig`` changes (:meth:`for_plant`).
    on_rig: tuple = ()

    def __getattr__(self, name):
        if name.startswith("__"):
            raise AttributeError(name)
        for key, value in object.__getattribute__(self, "controllers"):
            if key == name:
                return value
        raise AttributeError(f"ParameterSet has no section {name!r}")

    def controller(self, name: str):
        """The section of controller ``name``.

        Raises
        ------
        ValueError
            ``name`` is not a registered controller.
        """
        for key, value in self.controllers:
            if key == name:
                return value
        raise ValueError(f"controller: must be one of {', '.join(controller_names())}, "
                         f"got {name!r}")

    @property
    def scenario_names(self) -> tuple[str, ...]:
        """Scenario ids, in file order."""
        return tuple(k for k, _ in self.scenarios)

    def scenario(self, name: str) -> ScenarioParams:
        """The scenario record ``name``.

        Raises
        ------
        ValueError
            ``name`` is not a scenario of this parameter set (the message lists them).
        """
        for key, value in self.scenarios:
            if key == name:
                return value
        raise ValueError(f"scenario: {unknown_name('scenario', name, self.scenario_names)}")

    def scenario_of(self, controller: str) -> tuple[str | None, ScenarioParams | None]:
        """``(id, record)`` of the first scenario running ``controller`` (``(None, None)``)."""
        for key, value in self.scenarios:
            if value.controller == controller:
                return key, value
        return None, None

    def with_controller(self, name: str, **changes) -> "ParameterSet":
        """A copy with keys of controller section ``name`` changed (values already validated)."""
        section = replace(self.controller(name), **changes)
        ctrl = tuple((k, section if k == name else v) for k, v in self.controllers)
        return replace(self, controllers=ctrl)

    def rig_changes(self, name: str) -> dict:
        """The keys of controller section ``name`` that ``--plant rig`` changes (its
        ``[<name>.on_rig]`` table), ``{}`` when none."""
        for key, changes in self.on_rig:
            if key == name:
                return dict(changes)
        return {}

    def for_plant(self, kind: str) -> "ParameterSet":
        """The set as a run on plant ``kind`` sees it: on ``'rig'`` every controller section
        with its ``on_rig`` keys applied (the saturation-aware defaults of the real rig); on
        the paper's plants (``'nonlinear'``, ``'linear'``) the set itself."""
        if kind != "rig" or not self.on_rig:
            return self
        out = self
        for key, changes in self.on_rig:
            if changes:
                out = out.with_controller(key, **dict(changes))
        return out

    def with_scenario(self, name: str, **changes) -> "ParameterSet":
        """A copy with fields of scenario ``name`` changed (values already validated), e.g.
        ``with_scenario('mrac_fsf', plant_inertia=(0.06, 0.05, 0.12))``."""
        rec = replace(self.scenario(name), **changes)
        return replace(self, scenarios=tuple((k, rec if k == name else v)
                                             for k, v in self.scenarios))

    def to_dict(self) -> dict[str, Any]:
        """Plain nested dict (tuples as lists) in the file's layout, e.g. for JSON output."""
        out = {name: _to_plain(getattr(self, name)) for name in _COMMON}
        out.update({k: _to_plain(v) for k, v in self.controllers})
        for k, changes in self.on_rig:
            out[k]["on_rig"] = {kk: _to_plain(vv) for kk, vv in changes}
        scen = {}
        for k, s in self.scenarios:
            d = {}
            for f in fields(s):
                v = getattr(s, f.name)
                if v is None:
                    continue
                if f.name == "design":
                    v = {kk: _to_plain(vv) for kk, vv in v}
                else:
                    v = _to_plain(v)
                d[f.name] = v
            scen[k] = d
        out["scenario"] = scen
        return out


def _to_plain(obj):
    if hasattr(obj, "__dataclass_fields__"):
        # an optional key left out (None, its default) is left out of the file's layout too
        return {f.name: _to_plain(getattr(obj, f.name)) for f in fields(obj)
                if f.name != "source" and not (getattr(obj, f.name) is None and f.default is None)}
    if isinstance(obj, tuple):
        return [_to_plain(v) for v in obj]
    return obj


# --------------------------------------------------------------------------- schema
_real, _integer, _boolean, _choice, _vector = real, integer, boolean, choice, vector
_spd2, _axis_name, _fmt = spd2, axis_name, fmt
_POS, _NONNEG, _PO, _TRIPLE_POS = POS, NONNEG, PO, TRIPLE_POS

# Ranges (issue 8): physically sensible for a hover-like rig; see design.schema.
_DURATION_S = real(gt=0, le=1e5)
_NOISE_DEG = real(ge=0, le=90)

_COMMON: dict[str, dict[str, Any]] = {
    "plant": {"inertia": TRIPLE_INERTIA},
    "reference": {"amplitude_deg": real(ge=-90, le=90), "period_s": positive(1e-3, 1e5),
                  "start_high": boolean},
    "simulation": {
        "duration_s": _DURATION_S,
        "rate_hz": positive(1.0, 1e5),
        "initial_state_deg": vector(6, real(ge=-1e4, le=1e4)),
        "noise_std_deg": _NOISE_DEG,
        "seed": integer(ge=0, le=2**63 - 1),
        "max_angle_deg": positive(1e-6, 1e6),     # > 0 in radians too (no underflow)
        "max_torque_nm": real(gt=0, le=1e8),
    },
    "rig": {
        "kf_n_per_v": positive(1e-4, 10.0),
        "kt_nm_per_v": positive(1e-6, 1.0),
        "arm_m": positive(1e-3, 10.0),
        "v_min": real(ge=-100, le=100),
        "v_max": real(gt=0, le=1000),
        "v_bias": real(ge=-100, le=100),
        "delay_s": scalar_or_vector(3, real(ge=0, le=1.0)),
        "motor_lag_s": scalar_or_vector(3, real(ge=0, le=10.0)),
        "stiffness_nm_per_rad": vector(3, real(ge=0, le=1e3)),
        "damping_nms_per_rad": vector(3, real(ge=0, le=1e3)),
        "counts_per_rev": integer(ge=0, le=2**31),
        "rate_filter_hz": positive(1e-2, 1e5),
        "allocation": choice("linear", "desaturate"),
        # per-axis numbers a voltage log identifies (issue 19); absent: from the keys above
        "input_gain": optional(vector(3, positive(1e-6, 1e4))),
        "stiffness_per_inertia": optional(vector(3, real(ge=0, le=1e5))),
        "damping_per_inertia": optional(vector(3, real(ge=0, le=1e4))),
        "accel_bias": optional(vector(3, real(ge=-1e4, le=1e4))),
        "angle_sign": optional(vector(3, sign)),
        # the simulated unit's input gain over the model above, unknown to the controller side
        "unit_gain_scale": optional(vector(3, real(gt=0.01, le=100.0))),
        "channels": {
            **{name: optional(text(max_length=200)) for name in
               ("time", "pitch", "roll", "yaw", "front", "back", "right", "left")},
            "angle_units": optional(choice("deg", "rad")),
            "v_operating": optional(real(ge=-100, le=100)),
        },
    },
    # robust proportional gains over an inertia interval (design.robust; not a controller)
    "robust": _ROBUST_SECTION,
    # hover-sim montecarlo (sim.studies.montecarlo): distributions of the draws and requirements
    "montecarlo": {
        "distribution": choice("uniform", "lognormal"),
        "inertia_rel_spread": vector(3, real(ge=0, le=0.9)),
        "disturbance_scale": vector(2, real(ge=0, le=10)),
        "disturbance_time_s": vector(2, real(ge=0, le=1e5)),
        "noise_std_deg": vector(2, _NOISE_DEG),
        "initial_estimate_rel_spread": real(ge=0, le=0.9),
        "max_rms_error_deg": real(ge=0, le=1e4),
        "require_settled": boolean,
        "runs_per_task": integer(ge=1, le=10000),
    },
}

def _schema() -> dict[str, dict[str, Any]]:
    """Schema: section -> {key: validator | nested schema}; controller sections read from the
    registry at every call (``_SCHEMA`` is the same, as a module attribute)."""
    return {**_COMMON, **{name: design_module(name).SECTION for name in controller_names()}}


class _ControllerName:
    """Validator of a scenario's ``controller``: a registered name, read from the registry
    when validating (``options`` is the registry's current list)."""

    kind = "choice"

    @property
    def options(self) -> tuple[str, ...]:
        return controller_names()

    def __call__(self, path, value, problems):
        return choice(*self.options)(path, value, problems)


_controller_name = _ControllerName()

_DISTURBANCE = {"axis": axis_name, "torque_nm": real(ge=-1e3, le=1e3), "time_s": real(ge=0, le=1e5),
                "fraction_of_authority": real(ge=0, le=100)}
#: Keys of a ``disturbance`` table that may be left out, with their defaults.
_DISTURBANCE_DEFAULTS = {"fraction_of_authority": DEFAULT_FRACTION_OF_AUTHORITY}

#: Schema of one ``[scenario.<id>]`` table: key -> (validator or nested schema, required).
SCENARIO_SCHEMA: dict[str, tuple[Any, bool]] = {
    "controller": (_controller_name, True),
    "description": (text(), False),
    "plant": (choice(*PLANT_KINDS), False),
    "plant_inertia": (TRIPLE_INERTIA, False),
    "plant_dt_s": (positive(1e-5, 100.0), False),
    "design": (None, False),            # validated against the controller's section
    "disturbance": (_DISTURBANCE, False),
    "noise_std_deg": (_NOISE_DEG, False),
    "duration_s": (_DURATION_S, False),
    "figures": (None, False),
    "plot": (boolean, False),
    "supplementary": (boolean, False),
    "paper_run": (boolean, False),
    "purpose": (text(), False),
    "beside": (text(), False),
}

_COMMON_CLASSES = {"plant": PlantParams, "reference": ReferenceParams,
                   "simulation": SimulationParams, "rig": RigParams,
                   "rig.channels": RigChannels, "robust": RobustParams,
                   "montecarlo": MonteCarloParams}


def _classes() -> dict:
    """Section -> dataclass; controller sections read from the registry."""
    return {**_COMMON_CLASSES,
            **{name: design_module(name).Params for name in controller_names()}}


def __getattr__(name: str):
    # live views of the registry-derived tables (kept for code that reads them by name)
    if name == "_SCHEMA":
        return _schema()
    if name == "_CLASSES":
        return _classes()
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def _key_name(key: str) -> str:
    """``key`` as written in a message: quoted when it is empty or has spaces or control
    characters (a key ``"a\\nb"`` must not break the one-line-per-problem output)."""
    return key if key.isprintable() and key and not any(c.isspace() for c in key) else repr(key)


def _unknown(path: str, key: str, known) -> str:
    close = difflib.get_close_matches(key, list(known), n=1)
    hint = f" (did you mean {close[0]!r}?)" if close else ""
    where = f"{path}.{_key_name(key)}" if path else _key_name(key)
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
            if not is_optional(rule):
                problems.append(f"{where}: missing")
            elif isinstance(rule, dict):
                out[key] = {}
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


def _build(section: str, values: dict, classes=None):
    cls = (classes or _classes())[section]
    kwargs = {}
    for f in fields(cls):
        if f.name not in values:      # an optional key left out: the field's default
            continue
        v = values[f.name]
        if isinstance(v, dict):
            v = _build(f"{section}.{f.name}", v, classes)
        kwargs[f.name] = v
    return cls(**kwargs)


def paper_parameters_path() -> Path:
    """Path of the shipped paper parameter set (``design/params/paper.toml``)."""
    return Path(str(resources.files("design.params").joinpath("paper.toml")))


#: Largest parameter file read (bytes); the paper's is about 6 kB.
MAX_FILE_BYTES = 1_000_000


def _read_toml(path: Path, what: str) -> dict:
    """Parse a TOML file; every failure is one ConfigError line naming the file."""
    import os
    import stat

    def fail(msg):
        return ConfigError([f"{what}: {msg}: {path}"], source=str(path))

    try:
        info = os.stat(path)
    except FileNotFoundError:
        raise fail("file not found") from None
    except PermissionError:
        raise fail("permission denied") from None
    except OSError as exc:
        raise fail(f"cannot read ({exc.strerror or exc})") from None
    if stat.S_ISDIR(info.st_mode):
        raise ConfigError([f"{what}: is a directory, expected a TOML file: {path}"],
                          source=str(path))
    if not stat.S_ISREG(info.st_mode):
        raise fail("not a regular file (a device or pipe?), expected a TOML file")
    if info.st_size > MAX_FILE_BYTES:
        raise fail(f"{info.st_size} bytes, more than a parameter file can be "
                   f"({MAX_FILE_BYTES} bytes)")
    try:
        with open(path, "rb") as fh:
            raw = fh.read(MAX_FILE_BYTES + 1)
    except PermissionError:
        raise fail("permission denied") from None
    except OSError as exc:
        raise fail(f"cannot read ({exc.strerror or exc})") from None
    if raw.startswith(b"\xef\xbb\xbf"):
        raise fail("starts with a UTF-8 byte-order mark; save it as UTF-8 without BOM")
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise fail(f"not UTF-8 text (byte {exc.start}); save it as UTF-8") from None
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise fail(f"not valid TOML ({exc})") from None
    except RecursionError:
        raise fail("nested too deeply to be a parameter file") from None


def _section_changes(controller: str, value: dict, where: str, problems: list) -> tuple:
    """Keys of section ``[controller]`` (a scenario's ``design``, a section's ``on_rig``)
    validated by the section's own rules: ``((key, value), ...)``."""
    schema = design_module(controller).SECTION
    checked = []
    for k, v in value.items():
        if k not in schema:
            problems.append(_unknown(where, k, schema))
            continue
        rule_k = schema[k]
        got = (_validate(rule_k, v, f"{where}.{k}", problems) if isinstance(rule_k, dict)
               else rule_k(f"{where}.{k}", v, problems))
        if got is not None:
            checked.append((k, got))
    return tuple(checked)


def _validate_scenario(name: str, data, sections: dict, problems: list):
    path = f"scenario.{name}"
    if not isinstance(data, dict):
        problems.append(f"{path}: expected a table, got {type(data).__name__}")
        return None
    for key in data:
        if key not in SCENARIO_SCHEMA:
            problems.append(_unknown(path, key, SCENARIO_SCHEMA))
    out = {}
    for key, (rule, required) in SCENARIO_SCHEMA.items():
        where = f"{path}.{key}"
        if key not in data:
            if required:
                problems.append(f"{where}: missing")
            continue
        value = data[key]
        if key == "design":
            controller = out.get("controller")
            if controller is None:
                continue
            if not isinstance(value, dict):
                problems.append(f"{where}: expected a table of [{controller}] keys, got "
                                f"{type(value).__name__}")
                continue
            out[key] = _section_changes(controller, value, where, problems)
        elif key == "figures":
            if not isinstance(value, list) or not all(
                    isinstance(v, int) and not isinstance(v, bool) and 0 <= v <= 999
                    for v in value):
                problems.append(f"{where}: expected a list of figure numbers (integers 0-999), "
                                f"got {value!r}")
                continue
            out[key] = tuple(value)
        elif isinstance(rule, dict):
            if not isinstance(value, dict):
                problems.append(f"{where}: expected a table, got {type(value).__name__}")
                continue
            if key == "disturbance":
                value = {**_DISTURBANCE_DEFAULTS, **value}
            got = _validate(rule, value, where, problems)
            complete = len(got) == len(rule) and None not in got.values()
            out[key] = DisturbanceStep(**got) if complete else None
        else:
            out[key] = rule(where, value, problems)
    if "controller" not in out or any(v is None for v in out.values()):
        return None
    return ScenarioParams(**out)


def parameters_from_dict(data: dict, *, source: str = "<dict>", overlay: bool = True) -> ParameterSet:
    """Validate a nested dict (as parsed from TOML) into a :class:`ParameterSet`.

    Parameters
    ----------
    data : dict
        Sections and keys as in ``paper.toml``: ``plant``, ``reference``, ``simulation``, one
        section per registered controller, and ``scenario.<id>`` tables.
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
    data = _with_registry_defaults(data)
    problems: list[str] = []
    scen_data = data.get("scenario", {})
    data, on_rig = _split_on_rig(data, problems)
    values = _validate(_schema(), {k: v for k, v in data.items() if k != "scenario"}, "",
                       problems)
    scenarios = []
    if not isinstance(scen_data, dict):
        problems.append(f"scenario: expected tables [scenario.<id>], got "
                        f"{type(scen_data).__name__}")
    else:
        for name, entry in scen_data.items():
            if not name.replace("_", "").isalnum() or not name[:1].isalpha():
                problems.append(f"scenario.{_key_name(name)}: scenario ids are letters, digits "
                                f"and '_', "
                                f"starting with a letter")
                continue
            got = _validate_scenario(name, entry, values, problems)
            if got is not None:
                scenarios.append((name, got))
    if problems:
        raise ConfigError(problems, source=source)
    classes = _classes()
    sections = {name: _build(name, values[name], classes) for name in _COMMON}
    controllers = tuple((name, _build(name, values[name], classes))
                        for name in controller_names())
    params = ParameterSet(**sections, controllers=controllers, scenarios=tuple(scenarios),
                          source=source, on_rig=on_rig)
    _cross_checks(params, problems)
    if problems:
        raise ConfigError(problems, source=source)
    return params


def _split_on_rig(data: dict, problems: list) -> tuple[dict, tuple]:
    """``data`` without the controller sections' ``on_rig`` tables, and those tables validated
    (``((controller, ((key, value), ...)), ...)``; an ``on_rig`` key of its own is refused)."""
    out, on_rig = dict(data), []
    for name in controller_names():
        section = out.get(name)
        if not isinstance(section, dict) or "on_rig" not in section:
            continue
        section = dict(section)
        value = section.pop("on_rig")
        out[name] = section
        where = f"{name}.on_rig"
        if not isinstance(value, dict):
            problems.append(f"{where}: expected a table of [{name}] keys, got "
                            f"{type(value).__name__}")
            continue
        on_rig.append((name, _section_changes(name, value, where, problems)))
    return out, tuple(on_rig)


def _with_registry_defaults(data: dict) -> dict:
    """``data`` with the registry's defaults for what it lacks: a controller's whole section
    (its design module's ``DEFAULTS``) and, when no scenario runs the controller, its default
    scenario ``[scenario.<name>]`` (its ``SCENARIO``)."""
    out = dict(data)
    scen = out.get("scenario", {})
    for name in controller_names():
        if name not in out:
            defaults = section_defaults(name)
            if defaults is not None:
                out[name] = defaults
        if isinstance(scen, dict) and name not in scen and not any(
                isinstance(v, dict) and v.get("controller") == name for v in scen.values()):
            record = default_scenario(name)
            if record is not None:
                scen = {**scen, name: {"controller": name, **record}}
                out["scenario"] = scen
    return out


#: ``reference.period_s`` spans at least this many control periods of every scenario.
_REFERENCE_PERIODS = 4


def _cross_checks(p: ParameterSet, problems: list) -> None:
    dt = 1.0 / p.simulation.rate_hz
    rig = p.rig
    if not rig.v_min < rig.v_max:
        problems.append(f"rig.v_max: must be > rig.v_min = {rig.v_min:g}, got {rig.v_max:g}")
    elif not rig.v_min <= rig.v_bias <= rig.v_max:
        problems.append(f"rig.v_bias: must lie in [rig.v_min, rig.v_max] = [{rig.v_min:g}, "
                        f"{rig.v_max:g}], got {rig.v_bias:g}")
    for key in ("disturbance_scale", "disturbance_time_s", "noise_std_deg"):
        lo, hi = getattr(p.montecarlo, key)
        if lo > hi:
            problems.append(f"montecarlo.{key}: a range [low, high] whose low end does not "
                            f"exceed its high end, got [{fmt(lo)}, {fmt(hi)}]")
    for i, axis in enumerate(AXES):
        lo, hi = p.robust.inertia_min[i], p.robust.inertia_max[i]
        if lo > hi:
            problems.append(f"robust.inertia_min[{i}]: must be <= robust.inertia_max[{i}] = "
                            f"{fmt(hi)} ({axis}), got {fmt(lo)}")
    if p.simulation.duration_s < dt:
        problems.append(f"simulation.duration_s: must be >= one control period {dt}, got "
                        f"{p.simulation.duration_s}")
    nyquist = p.simulation.rate_hz / 2.0
    if "mrac_dr" in CONTROLLER_NAMES and p.controller("mrac_dr").cutoff_hz >= nyquist:
        problems.append(f"mrac_dr.cutoff_hz: must be below the Nyquist frequency "
                        f"simulation.rate_hz / 2 = {fmt(nyquist)} Hz, got "
                        f"{fmt(p.controller('mrac_dr').cutoff_hz)}")
    # the reference square wave must span several control periods (else no step is sampled)
    periods = [(dt, "1 / simulation.rate_hz")]
    for name, s in p.scenarios:
        section = p.controller(s.controller)
        if s.design:
            section = replace(section, **dict(s.design))
        period = design_module(s.controller).control_period(section, p.simulation)
        if period != dt:
            if "h_s" in dict(s.design):
                src = f"scenario.{name}.design.h_s"
            elif hasattr(section, "h_s"):
                src = f"{s.controller}.h_s"
            else:
                src = f"the {s.controller} control period"
            periods.append((period, src))
    longest, what = max(periods, key=lambda x: x[0])
    if p.reference.period_s < _REFERENCE_PERIODS * longest:
        problems.append(f"reference.period_s: must be >= {_REFERENCE_PERIODS} control periods "
                        f"({_REFERENCE_PERIODS} x {what} = {fmt(_REFERENCE_PERIODS * longest)} s), "
                        f"got {fmt(p.reference.period_s)}")
    for name, s in p.scenarios:
        section = p.controller(s.controller)
        if s.design:
            section = replace(section, **dict(s.design))
        cutoff = dict(s.design).get("cutoff_hz")
        if cutoff is not None and cutoff >= nyquist:
            problems.append(f"scenario.{name}.design.cutoff_hz: must be below the Nyquist "
                            f"frequency simulation.rate_hz / 2 = {fmt(nyquist)} Hz, got "
                            f"{fmt(cutoff)}")
        period = design_module(s.controller).control_period(section, p.simulation)
        if s.duration_s is not None and s.duration_s < period:
            problems.append(f"scenario.{name}.duration_s: must be >= one {s.controller} "
                            f"control period {fmt(period)} s, got {fmt(s.duration_s)}")
        if s.beside and (s.beside == name or s.beside not in p.scenario_names):
            problems.append(f"scenario.{name}.beside: must be another scenario's id (one of "
                            f"{', '.join(k for k in p.scenario_names if k != name)}), got "
                            f"{s.beside!r}")
        if s.plant_dt_s is not None:
            ratio = period / s.plant_dt_s
            if round(ratio) < 1 or abs(ratio - round(ratio)) > 1e-9 * max(1.0, ratio):
                problems.append(
                    f"scenario.{name}.plant_dt_s: must divide the {s.controller} control period "
                    f"{fmt(period)} s into a whole number of steps, got {fmt(s.plant_dt_s)}")

    # a controller section's own cross-checks (design module ``cross_check``), also on every
    # scenario's overrides of it (e.g. the robust adaptation's bounds)
    for cname in controller_names():
        check = getattr(design_module(cname), "cross_check", None)
        if check is None:
            continue
        check(p.controller(cname), p, cname, problems)
        if p.rig_changes(cname):
            check(replace(p.controller(cname), **p.rig_changes(cname)), p, f"{cname}.on_rig",
                  problems)
        for name, s in p.scenarios:
            if s.controller == cname and s.design:
                check(replace(p.controller(cname), **dict(s.design)), p,
                      f"scenario.{name}.design", problems)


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
        except RecursionError:
            problems.append(f"--set {key.strip()}: value nested too deeply")
            continue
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
