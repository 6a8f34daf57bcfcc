"""Test oracles: the continuous-time laws of the package, integrated with the plant.

A law module's ``axis_law(d)`` on a numeric design with float numbers (not CasADi symbols) is
the continuous law of one axis (:class:`sim.controllers.AxisLaw`).  :func:`continuous_loop`
integrates it *jointly* with the plant (the controller evaluated inside every RK4 stage), an
oracle for the sampled controllers the package builds: with ideal parameters the continuous
loop follows the reference model to round-off, and the Lyapunov function of Eq. 40-43 never
increases.  :func:`sampled_controller` samples the same law with one RK4 step per period
without run-time parameters, an independent path to the package's
:func:`sim.controllers.build_controller`.

:func:`design_with` and :func:`controller` are the tests' shorthand for the one way in:
``design_for(kind, params)`` with fields replaced (``theta0`` per axis, nested ``base.`` fields of
the disturbance-rejection design), then ``build_controller``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import casadi as ca
import numpy as np

from design.designs import Design, design_for
from design.registry import law_module
from design.schema import AXES
from sim.controllers import AxisLaw, build_controller, initial_state, sampled_step
from sim.controllers._base import check_options, control_period, split, vcat
from sim.engine import Controller, Plant

__all__ = ["design_with", "controller", "ControlLaw", "control_law", "sampled_controller",
           "ContinuousSetup", "continuous_loop"]


def _replace(design: Design, key: str, value, axis):
    nested = "base" if hasattr(design.axes[0], "base") and key in ("psi", "theta0") else None
    if nested is None:
        return design.replace(axis=axis, **{key: value})
    axes = tuple(replace(a, base=replace(a.base, **{key: value})) if axis in (None, a.axis)
                 else a for a in design.axes)
    return Design(design.controller, axes, design.source)


def design_with(kind: str, params, *, theta0=None, **fields) -> Design:
    """``design_for(kind, params)`` with ``fields`` replaced on every axis and ``theta0``
    (rows pitch, roll, yaw) per axis."""
    design = design_for(kind, params)
    for key, value in fields.items():
        design = _replace(design, key, value, None)
    if theta0 is not None:
        rows = [tuple(float(v) for v in row) for row in theta0]
        if len(rows) != len(AXES):
            raise ValueError(f"theta0: expected {len(AXES)} rows (pitch, roll, yaw), got "
                             f"{len(rows)}")
        for axis, row in zip(AXES, rows):
            design = _replace(design, "theta0", row, axis)
    return design


def controller(kind: str, params, *, theta0=None, options=None, **fields) -> Controller:
    """``build_controller(design_with(kind, params, ...), **options)``."""
    return build_controller(design_with(kind, params, theta0=theta0, **fields),
                            **(options or {}))


@dataclass(frozen=True, eq=False)
class ControlLaw:
    """Three continuous :class:`~sim.controllers.AxisLaw` (pitch, roll, yaw) on float designs.

    Attributes
    ----------
    name : str
    axes : tuple of AxisLaw
    dt : float
        The design's control period (s).
    z0 : ndarray
        Initial controller state at the plant at rest (the axes' states concatenated).
    state_names : tuple of str
        ``'<axis>.<name>'``.
    kinds : tuple of str
        Measurement kinds each axis reads.
    """

    name: str
    axes: tuple
    dt: float
    z0: np.ndarray
    state_names: tuple[str, ...]
    kinds: tuple[str, ...]

    @property
    def nz(self) -> int:
        """Number of controller states."""
        return len(self.state_names)


def control_law(design: Design, **options) -> ControlLaw:
    """The continuous law of ``design`` (its module's ``axis_law`` on the float design)."""
    module = law_module(design.controller)
    axes = tuple(module.axis_law(a, **check_options(module, options)) for a in design.axes)
    if not all(isinstance(a, AxisLaw) for a in axes):
        raise ValueError(f"design: {design.controller!r} is not a continuous-time law")
    names = tuple(f"{ax}.{n}" for ax, a in zip(AXES, axes, strict=True) for n in a.state_names)
    return ControlLaw(design.controller, axes, control_period(design),
                      initial_state(design, np.zeros(6)), names, tuple(module.MEASUREMENTS))


def _meas(kinds, i, x):
    m = {"angle": x[2 * i], "rate": x[2 * i + 1]}
    return {k: m[k] for k in kinds}


def sampled_controller(law: ControlLaw, *, dt: float | None = None) -> Controller:
    """Sample a :class:`ControlLaw` (ZOH input, one RK4 step per period, no run-time p); the
    controller measures the whole plant state ``[phi, phi_dot, theta, ...]``."""
    dt = law.dt if dt is None else float(dt)
    if not (math.isfinite(dt) and dt > 0):
        raise ValueError(f"dt: must be finite and > 0, got {dt!r}")
    z, meas, ref = ca.SX.sym("z", law.nz), ca.SX.sym("meas", 6), ca.SX.sym("ref", 3)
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
    step = ca.Function(f"{law.name}_step", [z, meas, ref],
                       [ca.densify(vcat(z_next)), ca.densify(vcat(u)), ca.densify(vcat(logs))],
                       ["z", "meas", "ref"], ["z_next", "u", "log"])
    return Controller(name=law.name, step=step, z0=law.z0, dt=dt, state_names=law.state_names,
                      log_names=tuple(log_names),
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

    X, r = ca.SX.sym("X", nx + nz), ca.SX.sym("r", 3)
    d, pp = ca.SX.sym("d", plant.nd), ca.SX.sym("p", plant.np)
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
    z, meas, ref = ca.SX.sym("z", 0), ca.SX.sym("meas", nx + nz), ca.SX.sym("ref", 3)
    _, _, logs, names = torques_and_rates(meas, ref)
    step = ca.Function(f"{law.name}_passthrough", [z, meas, ref],
                       [ca.SX(0, 1), ca.densify(ref), ca.densify(logs)],
                       ["z", "meas", "ref"], ["z_next", "u", "log"])
    ctrl = Controller(name=f"{law.name}_passthrough", step=step, z0=np.zeros(0), dt=dt,
                      state_names=(), log_names=tuple(names),
                      reference_names=tuple(f"{a}.u_c" for a in AXES))
    return ContinuousSetup(plant=joint, controller=ctrl, z0=law.z0, nx=nx)
