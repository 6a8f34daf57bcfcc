"""The paper's five controllers, one module each, behind one protocol (:mod:`._base`).

:func:`build_controller` turns a numeric design (:mod:`design.designs`) into an engine
controller whose run-time parameters are the design's numbers.  The functions below the
protocol (``proportional_controller``, ``istr_controller``, ... and
:func:`controller_spec`) build a controller straight from a parameter set; the ``*_law``
functions and :func:`continuous_loop` give the continuous-time laws for oracle tests (the
controller integrated inside every RK4 stage of the plant).

Measurements are picked by name from the plant-side sensor: per axis the angle (``phi``,
``theta``, ``psi``) and, for the state-feedback laws, the rate (``phi_dot``, ...); the
reference is ``u_c`` (rad) and the output the torques ``[tau_x, tau_y, tau_z]`` (N m).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import lru_cache
from typing import Mapping

import casadi as ca
import numpy as np

from design.designs import Design, design_for
from design.parameters import ParameterSet
from design.registry import CONTROLLER_NAMES, design_module, law_module
from design.schema import AXES
from generated import mrac_fsf as _gfsf
from sim.controllers._base import (MEASUREMENT_NAMES, AxisLaw, AxisStep, build_controller,
                                   check_options, control_period, initial_state, sampled_step,
                                   split, vcat)
from sim.engine import Controller, Plant

__all__ = [
    "AxisLaw",
    "AxisStep",
    "ControlLaw",
    "ControllerSpec",
    "ContinuousSetup",
    "CONTROLLER_KINDS",
    "MEASUREMENT_NAMES",
    "PSI_MODES",
    "build_controller",
    "initial_state",
    "sampled_step",
    "continuous_reference_model",
    "controller_design",
    "proportional_law",
    "mrac_fsf_law",
    "mrac_of_law",
    "sampled_controller",
    "continuous_loop",
    "proportional_controller",
    "istr_controller",
    "mrac_fsf_controller",
    "mrac_of_controller",
    "mrac_dr_controller",
    "controller_spec",
]

#: Controller kinds (the registry's names).
CONTROLLER_KINDS = CONTROLLER_NAMES
#: Psi modes of the full-state MRAC (see :mod:`sim.controllers.mrac_fsf`).
PSI_MODES = ("estimate", "absorbed", "true")

# Builder keyword -> design field, per controller (structural choices and initial estimates).
_DESIGN_OPTIONS = {
    "istr": {"design": "design"},
    "mrac_fsf": {"psi": "psi", "theta0": "theta0"},
    "mrac_of": {"wiring": None},
    "mrac_dr": {"form": "form", "psi": "base.psi", "theta0": "base.theta0"},
}


def continuous_reference_model(zeta: float, wn: float) -> tuple[float, float, float]:
    """``(bm0, am1, am2)`` of ``Gm = bm0 / (s^2 + am1 s + am2)`` (Eq. 32, 46) as floats."""
    return tuple(float(v) for v in _gfsf.reference_model_coefficients(zeta, wn))


def _check_params(params) -> ParameterSet:
    if not isinstance(params, ParameterSet):
        raise TypeError(f"params: expected a design.parameters.ParameterSet, got "
                        f"{type(params).__name__}")
    return params


def _triples(name: str, value, width: int):
    try:
        rows = tuple(tuple(float(v) for v in row) for row in value)
    except (TypeError, ValueError) as exc:
        raise TypeError(f"{name}: expected 3 rows (pitch, roll, yaw) of {width} numbers") from exc
    if len(rows) != 3 or any(len(r) != width for r in rows):
        raise ValueError(f"{name}: expected 3 rows (pitch, roll, yaw) of {width} numbers, got "
                         f"shape {[len(r) for r in rows]}")
    if not all(math.isfinite(v) for r in rows for v in r):
        raise ValueError(f"{name}: must be finite")
    return rows


def _choice(name, value, options):
    if not isinstance(value, str) or value not in options:
        raise ValueError(f"{name}: must be one of {', '.join(map(repr, options))}, got {value!r}")
    return value


def controller_design(kind: str, params: ParameterSet, **choices) -> tuple[Design, dict]:
    """``(design, law options)`` of controller ``kind`` for ``params`` with builder choices.

    ``choices`` are the builders' keywords: ``design`` ('istr'), ``psi``, ``theta0``
    ('mrac_fsf', 'mrac_dr'), ``wiring`` ('mrac_of'), ``form`` ('mrac_dr'), and the law options
    (``adapt``).  Structural choices and initial estimates replace the design's fields; the
    rest are law options.
    """
    params = _check_params(params)
    if kind not in CONTROLLER_NAMES:
        raise ValueError(f"kind: must be one of {', '.join(map(repr, CONTROLLER_NAMES))}, got "
                         f"{kind!r}")
    mapping = _DESIGN_OPTIONS.get(kind, {})
    law_opts = dict(getattr(law_module(kind), "OPTIONS", {}))
    bad = sorted(set(choices) - set(mapping) - set(law_opts))
    if bad:
        raise TypeError(f"options: {kind!r} takes {tuple(mapping) + tuple(law_opts) or 'no options'},"
                        f" got {bad}")
    if choices.get("wiring") is not None:
        _choice("wiring", choices["wiring"], design_module("mrac_of").WIRINGS)
        params = params.with_controller("mrac_of", wiring=choices["wiring"])
    design = design_for(kind, params)
    for key, target in mapping.items():
        value = choices.get(key)
        if value is None or target is None:
            continue
        if key == "theta0":
            rows = _triples("theta0", value, 3)
            for i, axis in enumerate(AXES):
                design = _replace_path(design, target, rows[i], axis)
            continue
        if key == "psi":
            _choice("psi", value, PSI_MODES)
        if key == "design":
            _choice("design", value, design_module("istr").DESIGNS)
            params = params.with_controller("istr", design=value)
            design = design_for("istr", params)
            continue
        if key == "form":
            _choice("form", value, design_module("mrac_dr").FORMS)
        design = _replace_path(design, target, value, None)
    options = {k: choices[k] for k in law_opts if k in choices}
    if "adapt" in options and not isinstance(options["adapt"], bool):
        raise TypeError(f"adapt: expected bool, got {type(options['adapt']).__name__}")
    return design, options


def _replace_path(design: Design, path: str, value, axis):
    from dataclasses import replace

    if "." not in path:
        return design.replace(axis=axis, **{path: value})
    outer, inner = path.split(".", 1)
    axes = tuple(replace(a, **{outer: replace(getattr(a, outer), **{inner: value})})
                 if axis in (None, a.axis) else a for a in design.axes)
    return Design(design.controller, axes, design.source)


def _plant_x0(params: ParameterSet) -> list[float]:
    return [math.radians(v) for v in params.simulation.initial_state_deg]


# ============================================================================ parameter-set API
@dataclass(frozen=True, eq=False)
class ControllerSpec:
    """A built controller with the facts a scenario needs.

    Attributes
    ----------
    kind : str
        A registered controller name.
    controller : sim.engine.Controller
        With ``z0`` at the parameter set's initial state.
    true_values : dict
        Signal (without axis prefix) -> true value per axis ``(pitch, roll, yaw)`` at the
        parameter set's true inertias (Table I).
    plant_dt : float
        The control period (a scenario's ``plant_dt_s`` may refine it).
    design : design.designs.Design
        The numeric design the controller was built from.
    """

    kind: str
    controller: Controller
    true_values: Mapping[str, tuple[float, float, float]]
    plant_dt: float
    design: Design | None = None


def _with_z0(ctrl: Controller, z0) -> Controller:
    from dataclasses import replace

    return replace(ctrl, z0=np.asarray(z0, dtype=float))


def controller_spec(kind: str, params: ParameterSet, **options) -> ControllerSpec:
    """Build (cached per parameter set and options) the controller ``kind`` for ``params``.

    See :func:`controller_design` for the options.  The controller's ``z0`` is set from the
    design and ``simulation.initial_state_deg``.
    """
    params = _check_params(params)
    key = tuple(sorted(options.items()))
    try:
        hash(key)
    except TypeError:                   # e.g. theta0 as nested lists: build, do not cache
        return _controller_spec(kind, params, key)
    return _cached_controller_spec(kind, params, key)


def _controller_spec(kind: str, params: ParameterSet, options: tuple) -> ControllerSpec:
    design, law_opts = controller_design(kind, params, **dict(options))
    ctrl = build_controller(design, **law_opts)
    ctrl = _with_z0(ctrl, initial_state(design, _plant_x0(params)))
    tv = design_module(kind).true_values(design, params.plant.inertia)
    return ControllerSpec(kind, ctrl, tv, control_period(design), design)


_cached_controller_spec = lru_cache(maxsize=64)(_controller_spec)


def proportional_controller(params: ParameterSet) -> Controller:
    """Sampled (2 kHz) proportional controller (Section IV-A)."""
    return controller_spec("proportional", params).controller


def istr_controller(params: ParameterSet, *, design: str | None = None) -> Controller:
    """Indirect STR (Section IV-B); ``design`` 'cancel' or 'nocancel' (default ``istr.design``)."""
    return controller_spec("istr", params, design=design).controller


def mrac_fsf_controller(params: ParameterSet, *, psi: str | None = None, adapt: bool = True,
             theta0=None) -> Controller:
    """Sampled (2 kHz) full-state MRAC (Section IV-C); see :func:`mrac_fsf_law`."""
    return controller_spec("mrac_fsf", params, psi=psi, adapt=adapt, theta0=theta0).controller


def mrac_of_controller(params: ParameterSet, *, wiring: str | None = None) -> Controller:
    """Sampled (2 kHz) output-feedback MRAC (Section IV-D); ``wiring`` 'paper' or 'authors'."""
    return controller_spec("mrac_of", params, wiring=wiring).controller


def mrac_dr_controller(params: ParameterSet, *, form: str | None = None, psi: str | None = None,
            adapt: bool = True, theta0=None) -> Controller:
    """Sampled (2 kHz) full-state MRAC with disturbance rejection (Section IV-E)."""
    return controller_spec("mrac_dr", params, form=form, psi=psi, adapt=adapt,
                           theta0=theta0).controller


# ============================================================================ continuous laws
@dataclass(frozen=True, eq=False)
class ControlLaw:
    """Three continuous :class:`AxisLaw` (pitch, roll, yaw) on numeric designs.

    Attributes
    ----------
    name : str
    axes : tuple of AxisLaw
    dt : float
        Nominal sampling period (s).
    z0 : ndarray
        Initial controller state (the axes' states concatenated).
    state_names : tuple of str
        ``'<axis>.<name>'``.
    kinds : tuple of str
        Measurement kinds each axis reads.
    true_values : dict
    """

    name: str
    axes: tuple
    dt: float
    z0: np.ndarray
    state_names: tuple[str, ...]
    kinds: tuple[str, ...]
    true_values: Mapping[str, tuple[float, float, float]] = field(default_factory=dict)

    @property
    def nz(self) -> int:
        """Number of controller states."""
        return len(self.state_names)


def _control_law(kind: str, params: ParameterSet, **options) -> ControlLaw:
    design, law_opts = controller_design(kind, params, **options)
    module = law_module(kind)
    axes = tuple(module.axis_law(a, **check_options(module, law_opts)) for a in design.axes)
    if not all(isinstance(a, AxisLaw) for a in axes):
        raise ValueError(f"kind: {kind!r} is not a continuous-time law")
    names = tuple(f"{ax}.{n}" for ax, a in zip(AXES, axes, strict=True) for n in a.state_names)
    return ControlLaw(kind, axes, control_period(design),
                      initial_state(design, _plant_x0(params)), names, tuple(module.MEASUREMENTS),
                      design_module(kind).true_values(design, params.plant.inertia))


def proportional_law(params: ParameterSet) -> ControlLaw:
    """The proportional law ``u = N u_c - K x`` per axis (Eq. 14-19) as a :class:`ControlLaw`."""
    return _control_law("proportional", params)


def mrac_fsf_law(params: ParameterSet, *, psi: str | None = None, adapt: bool = True,
                 theta0=None) -> ControlLaw:
    """Full-state MRAC per axis (Eq. 32-43) as a :class:`ControlLaw`.

    ``psi`` in :data:`PSI_MODES` (default ``mrac_fsf.psi``), ``adapt=False`` freezes theta,
    ``theta0`` (3 x 3, rows pitch, roll, yaw) overrides Eq. 36 at the initial inertia.
    """
    return _control_law("mrac_fsf", params, psi=psi, adapt=adapt, theta0=theta0)


def mrac_of_law(params: ParameterSet, *, wiring: str | None = None) -> ControlLaw:
    """Output-feedback MRAC per axis (Eq. 46-57) as a :class:`ControlLaw`."""
    return _control_law("mrac_of", params, wiring=wiring)


def _meas(kinds, i, x):
    m = {"angle": x[2 * i], "rate": x[2 * i + 1]}
    return {k: m[k] for k in kinds}


def sampled_controller(law: ControlLaw, *, dt: float | None = None,
                       name: str | None = None) -> Controller:
    """Sample a :class:`ControlLaw` (ZOH input, one RK4 step per period, no run-time p).

    The controller measures the whole plant state ``[phi, phi_dot, theta, ...]``.
    """
    if not isinstance(law, ControlLaw):
        raise TypeError(f"law: expected a ControlLaw, got {type(law).__name__}")
    dt = law.dt if dt is None else float(dt)
    if not (math.isfinite(dt) and dt > 0):
        raise ValueError(f"dt: must be finite and > 0, got {dt!r}")
    z = ca.SX.sym("z", law.nz)
    meas = ca.SX.sym("meas", 6)
    ref = ca.SX.sym("ref", 3)
    z_next, u, logs, log_names = [], [], [], []
    off = 0
    for i, (axis, ax) in enumerate(zip(AXES, law.axes, strict=True)):
        nz = len(ax.state_names)
        zi = split(z[off:off + nz])
        off += nz
        zn, ui, lg = sampled_step(ax, dt).step(zi, _meas(law.kinds, i, split(meas)), ref[i])
        z_next += list(zn)
        u.append(ui)
        for key, val in lg.items():
            log_names.append(f"{axis}.{key}")
            logs.append(val)
    step = ca.Function(f"{name or law.name}_step", [z, meas, ref],
                       [ca.densify(vcat(z_next)), ca.densify(vcat(u)), ca.densify(vcat(logs))],
                       ["z", "meas", "ref"], ["z_next", "u", "log"])
    return Controller(name=name or law.name, step=step, z0=law.z0, dt=dt,
                      state_names=law.state_names, log_names=tuple(log_names),
                      reference_names=tuple(f"{a}.u_c" for a in AXES))


@dataclass(frozen=True, eq=False)
class ContinuousSetup:
    """A continuous-time law integrated jointly with its plant (see :func:`continuous_loop`).

    Attributes
    ----------
    plant : sim.engine.Plant
        Joint plant, state ``[x (plant); z (controller)]`` (controller states named
        ``'<axis>.state.<name>'``), input the reference ``u_c`` (3).
    controller : sim.engine.Controller
        Pass-through: ``u = u_c``; logs the torques ``'<axis>.u'`` and the law's logs.
    z0 : ndarray
    nx : int
        Number of plant states (the first ``nx`` joint states).
    """

    plant: Plant
    controller: Controller
    z0: np.ndarray
    nx: int

    def x0(self, x_plant) -> np.ndarray:
        """Joint initial state ``[x_plant; z0]``."""
        x = np.asarray(x_plant, dtype=float).reshape(-1)
        if x.size != self.nx:
            raise ValueError(f"x_plant: expected {self.nx} values, got {x.size}")
        return np.concatenate([x, self.z0])


def continuous_loop(law: ControlLaw, plant: Plant, *, dt: float | None = None) -> ContinuousSetup:
    """Integrate a :class:`ControlLaw` jointly with ``plant`` (controller in every RK4 stage).

    The joint plant has state ``[x; z]``, input ``u_c`` and the plant's run-time parameters; its
    right-hand side evaluates ``u = output(z, x, u_c)`` per axis (no noise) and returns
    ``[f(x, u, d, p); rhs(z, x, u_c, u)]``.  The companion pass-through controller (period
    ``dt``, default ``law.dt``) forwards the reference and logs ``'<axis>.u'`` and the law's
    logs.
    """
    if not isinstance(law, ControlLaw):
        raise TypeError(f"law: expected a ControlLaw, got {type(law).__name__}")
    if not isinstance(plant, Plant):
        raise TypeError(f"plant: expected a Plant, got {type(plant).__name__}")
    if plant.nx != 6 or plant.nu != 3:
        raise ValueError(f"plant: expected 6 states and 3 inputs, got {plant.nx} and {plant.nu}")
    dt = law.dt if dt is None else float(dt)
    nx, nz = plant.nx, law.nz

    def torques_and_rates(X, r):
        x, zz = split(X[:nx]), X[nx:]
        us, zdots, logs, names = [], [], [], []
        off = 0
        for i, (axis, ax) in enumerate(zip(AXES, law.axes, strict=True)):
            n = len(ax.state_names)
            zi = split(zz[off:off + n])
            off += n
            m = _meas(law.kinds, i, x)
            ui = ax.output(zi, m, r[i])
            us.append(ui)
            zdots.extend(ax.rhs(zi, m, r[i], ui) if n else [])
            names.append(f"{axis}.u")
            logs.append(ui)
            for key, val in ax.logs(zi, m, r[i]).items():
                names.append(f"{axis}.{key}")
                logs.append(val)
        return vcat(us), vcat(zdots), vcat(logs), names

    X = ca.SX.sym("X", nx + nz)
    r = ca.SX.sym("r", 3)
    d = ca.SX.sym("d", plant.nd)
    pp = ca.SX.sym("p", plant.np)
    u, zdot, _, _ = torques_and_rates(X, r)
    xdot = plant.rhs(X[:nx], u, d, pp)
    rhs = ca.Function(f"{plant.name}_{law.name}_joint_rhs", [X, r, d, pp],
                      [ca.densify(ca.vertcat(xdot, zdot))], ["x", "u", "d", "p"], ["xdot"])
    state_axes = tuple(plant.state_axes or (None,) * nx) + tuple(
        n.split(".", 1)[0] for n in law.state_names)
    joint = Plant(name=f"{plant.name}_{law.name}", rhs=rhs,
                  state_names=plant.state_names + tuple(
                      n.replace(".", ".state.", 1) for n in law.state_names),
                  input_names=tuple(f"{a}.u_c" for a in AXES),
                  disturbance_names=plant.disturbance_names, state_axes=state_axes,
                  input_axes=AXES, parameter_names=plant.parameter_names, p0=plant.p0)
    z = ca.SX.sym("z", 0)
    meas = ca.SX.sym("meas", nx + nz)
    ref = ca.SX.sym("ref", 3)
    _, _, logs, names = torques_and_rates(meas, ref)
    step = ca.Function(f"{law.name}_passthrough", [z, meas, ref],
                       [ca.SX(0, 1), ca.densify(ref), ca.densify(logs)],
                       ["z", "meas", "ref"], ["z_next", "u", "log"])
    ctrl = Controller(name=f"{law.name}_passthrough", step=step, z0=np.zeros(0), dt=dt,
                      state_names=(), log_names=tuple(names),
                      reference_names=tuple(f"{a}.u_c" for a in AXES))
    return ContinuousSetup(plant=joint, controller=ctrl, z0=law.z0, nx=nx)
