"""The paper's five controllers as :class:`sim.engine.Controller` objects (Section IV, Tables II-IV).

Every controller runs three decoupled axes (pitch, roll, yaw; paper phi/I_x, theta/I_y,
psi/I_z) inside one engine controller.  The measurement is the plant state of Eq. 7 (plus noise)
``[phi, phi_dot, theta, theta_dot, psi, psi_dot]``, the reference is ``u_c = [pitch, roll, yaw]``
(rad) and the output the torques ``[tau_x, tau_y, tau_z]`` (N m).  Controller states and log
entries are named ``'<axis>.<signal>'`` (``'pitch.theta1'``, ``'yaw.y_m'``, ...).

All model and control-law arithmetic comes from the emitted modules in :mod:`generated`,
called on CasADi SX scalars; design-time numbers (zeta, wn, reference-model coefficients,
Lyapunov matrix, ideal parameters, low-pass pole) come from the same modules evaluated on floats
of a :class:`design.parameters.ParameterSet`.  Nothing here imports SymPy.

Continuous-time laws and how they are run
-----------------------------------------
The proportional controller (Eq. 14-19), the full-state MRAC (Eq. 32-43) and the output-feedback
MRAC (Eq. 46-57) are continuous-time laws, defined once per axis as an :class:`AxisLaw`:
``zdot = rhs(z, meas, u_c, u)`` and ``u = output(z, meas, u_c)``.  They are run

* SAMPLED (:func:`sampled_controller`, what the rig does at 2 kHz, Tables II-III): at the start
  of each period ``u = output(z, meas, u_c)`` is computed and held, and ``z`` is advanced by one
  classical RK4 step over ``dt`` with ``meas``, ``u_c`` and the held ``u`` constant;
* CONTINUOUS (:func:`continuous_loop`, for oracle tests): the controller state is appended to the
  plant state and ``u = output(z, x, u_c)`` is evaluated inside every RK4 stage of the joint
  system; the reference is the joint plant's input and a pass-through controller feeds it.

The indirect STR (Eq. 20-29, 60-62) is discrete by nature (sampling period ``h``), and the MRAC
with disturbance rejection (Eq. 58-59 + the 45 Hz input low-pass of Section V-E, a ZOH-discrete
filter) is sampled only.
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass, field
from functools import lru_cache
from typing import Callable, Mapping

import casadi as ca
import numpy as np

from design.parameters import AXES, ParameterSet
from generated import istr as _gistr
from generated import mrac_dr as _gdr
from generated import mrac_fsf as _gfsf
from generated import mrac_of as _gof
from generated import proportional as _gprop
from generated import specs as _gspecs
from sim.engine import Controller, Plant, rk4_step

__all__ = [
    "AxisLaw",
    "ControlLaw",
    "ControllerSpec",
    "ContinuousSetup",
    "CONTROLLER_KINDS",
    "PSI_MODES",
    "continuous_reference_model",
    "proportional_law",
    "mrac_fsf_law",
    "mrac_of_law",
    "sampled_controller",
    "continuous_loop",
    "proportional",
    "istr",
    "mrac_fsf",
    "mrac_of",
    "mrac_dr",
    "controller_spec",
]

#: Controller kinds known to :func:`controller_spec`.
CONTROLLER_KINDS = ("proportional", "istr", "mrac_fsf", "mrac_of", "mrac_dr")
#: How Psi (Eq. 39) replaces the unknown 1/I: the estimate theta1/bm0, 1 (absorbed into Gamma),
#: or the true inertia (builder-only option for oracle tests).
PSI_MODES = ("estimate", "absorbed", "true")
_ISTR_DESIGNS = ("cancel", "nocancel")
_WIRINGS = ("paper", "authors")
_DR_FORMS = ("vector", "btpe")


# ============================================================================ data structures
@dataclass(frozen=True, eq=False)
class AxisLaw:
    """Continuous-time control law of one decoupled axis.

    Attributes
    ----------
    axis : str
        'pitch', 'roll' or 'yaw'.
    state_names : tuple of str
        Controller-state names without the axis prefix (``'theta1'``, ``'xm1'``, ...).
    z0 : tuple of float
        Initial controller state.
    rhs : callable
        ``rhs(z, meas, uc, u) -> sequence`` of ``len(z)`` derivatives; ``z`` a list of scalars,
        ``meas = (angle, rate)``, ``uc`` the command, ``u`` the torque applied to the axis.
    output : callable
        ``output(z, meas, uc) -> u`` (torque, N m).
    logs : callable
        ``logs(z, meas, uc) -> dict`` name -> scalar (names without the axis prefix).
    """

    axis: str
    state_names: tuple[str, ...]
    z0: tuple[float, ...]
    rhs: Callable
    output: Callable
    logs: Callable

    @property
    def nz(self) -> int:
        """Number of states of this axis law."""
        return len(self.state_names)


@dataclass(frozen=True, eq=False)
class ControlLaw:
    """Three :class:`AxisLaw` (pitch, roll, yaw) with a nominal sampling period ``dt`` (s)."""

    name: str
    axes: tuple[AxisLaw, AxisLaw, AxisLaw]
    dt: float
    true_values: Mapping[str, tuple[float, float, float]] = field(default_factory=dict)

    @property
    def nz(self) -> int:
        """Number of states of the three axis laws together."""
        return sum(a.nz for a in self.axes)

    @property
    def z0(self) -> np.ndarray:
        """Initial state: the axes' ``z0`` concatenated (pitch, roll, yaw)."""
        return np.array([v for a in self.axes for v in a.z0], dtype=float)

    @property
    def state_names(self) -> tuple[str, ...]:
        """State names ``'<axis>.<name>'``, in the order of :attr:`z0`."""
        return tuple(f"{a.axis}.{n}" for a in self.axes for n in a.state_names)


@dataclass(frozen=True, eq=False)
class ControllerSpec:
    """A built controller with the facts a scenario needs.

    Attributes
    ----------
    kind : str
        One of :data:`CONTROLLER_KINDS`.
    controller : sim.engine.Controller
    true_values : dict
        Signal (without axis prefix) -> true value per axis ``(pitch, roll, yaw)``, e.g.
        ``'inertia_hat'`` -> Table I, ``'theta1'`` -> Eq. 36 at the true inertia.
    plant_dt : float
        Plant integration step to use with it (s): the control period for the 2 kHz laws,
        ``simulation.istr_plant_dt_s`` for the STR.
    """

    kind: str
    controller: Controller
    true_values: Mapping[str, tuple[float, float, float]]
    plant_dt: float


@dataclass(frozen=True, eq=False)
class ContinuousSetup:
    """A continuous-time law integrated jointly with its plant (see :func:`continuous_loop`).

    Attributes
    ----------
    plant : sim.engine.Plant
        Joint plant, state ``[x (plant); z (controller)]`` (controller states named
        ``'<axis>.state.<name>'``), input the reference ``u_c`` (3), disturbance as the
        original plant.
    controller : sim.engine.Controller
        Pass-through (no state): ``u = u_c``; logs the torques ``'<axis>.u'`` and the law's
        logs computed from the joint state.
    z0 : ndarray
        Initial controller state of the law.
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


# ============================================================================ small helpers
def _vcat(items) -> ca.SX:
    items = list(items)
    if not items:
        return ca.SX(0, 1)
    return ca.vertcat(*[ca.SX(v) if isinstance(v, numbers.Number) else v for v in items])


def _split(v) -> list:
    return [] if v.numel() == 0 else ca.vertsplit(v)


def _choice(name: str, value, options, default):
    if value is None:
        value = default
    if not isinstance(value, str) or value not in options:
        raise ValueError(f"{name}: must be one of {', '.join(map(repr, options))}, got {value!r}")
    return value


def _check_bool(name: str, value) -> bool:
    if not isinstance(value, bool):
        raise TypeError(f"{name}: expected bool, got {type(value).__name__}")
    return value


def _check_params(params) -> ParameterSet:
    if not isinstance(params, ParameterSet):
        raise TypeError(f"params: expected a design.parameters.ParameterSet, got "
                        f"{type(params).__name__}")
    return params


def _triples(name: str, value, width: int) -> tuple[tuple[float, ...], ...]:
    """Per-axis parameter override: 3 rows of ``width`` finite floats."""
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


def _initial_axis_state(params: ParameterSet, i: int) -> tuple[float, float]:
    """Initial (angle, rate) of axis ``i`` in rad, rad/s (simulation.initial_state_deg)."""
    x0 = params.simulation.initial_state_deg
    return math.radians(x0[2 * i]), math.radians(x0[2 * i + 1])


def continuous_reference_model(zeta: float, wn: float) -> tuple[float, float, float]:
    """``(bm0, am1, am2)`` of ``Gm = bm0 / (s^2 + am1 s + am2)`` (Eq. 32, 46) as floats.

    From the emitted :func:`generated.mrac_fsf.reference_model_coefficients`
    (``wn^2 / (s^2 + 2 zeta wn s + wn^2)``).
    """
    return tuple(float(v) for v in _gfsf.reference_model_coefficients(zeta, wn))


def _control_dt(params: ParameterSet) -> float:
    return 1.0 / params.simulation.rate_hz


# ============================================================================ law -> Controller
def _axis_rhs_function(law: AxisLaw) -> ca.Function:
    """``f(z, w = [angle, rate, uc, u], d = []) -> zdot`` for :func:`sim.engine.rk4_step`."""
    z = ca.SX.sym("z", law.nz)
    w = ca.SX.sym("w", 4)
    d = ca.SX.sym("d", 0)
    zdot = _vcat(law.rhs(_split(z), (w[0], w[1]), w[2], w[3]))
    return ca.Function(f"{law.axis}_rhs", [z, w, d], [ca.densify(zdot)])


def sampled_controller(law: ControlLaw, *, dt: float | None = None,
                       name: str | None = None) -> Controller:
    """Sample a continuous-time :class:`ControlLaw` (ZOH input, one RK4 step per period).

    At the start ``t_k`` of each period, per axis: ``u_k = output(z_k, meas_k, uc_k)`` (applied
    and held over the period), ``z_{k+1} = RK4(rhs(., meas_k, uc_k, u_k), z_k, dt)`` and the log
    is evaluated at ``(z_k, meas_k, uc_k)``.

    Parameters
    ----------
    law : ControlLaw
    dt : float, optional
        Control period (s); default ``law.dt`` (Tables II-III: 2 kHz).
    name : str, optional
        Controller name (default ``law.name``).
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
    for i, ax in enumerate(law.axes):
        zi = z[off:off + ax.nz]
        off += ax.nz
        m = (meas[2 * i], meas[2 * i + 1])
        ui = ax.output(_split(zi), m, ref[i])
        u.append(ui)
        if ax.nz:
            f = _axis_rhs_function(ax)
            z_next.append(rk4_step(f, zi, ca.vertcat(m[0], m[1], ref[i], ui), ca.SX(0, 1), dt))
        for key, val in ax.logs(_split(zi), m, ref[i]).items():
            log_names.append(f"{ax.axis}.{key}")
            logs.append(val)
    step = ca.Function(f"{name or law.name}_step", [z, meas, ref],
                       [ca.densify(_vcat(z_next)), ca.densify(_vcat(u)),
                        ca.densify(_vcat(logs))], ["z", "meas", "ref"], ["z_next", "u", "log"])
    return Controller(name=name or law.name, step=step, z0=law.z0, dt=dt,
                      state_names=law.state_names, log_names=tuple(log_names),
                      reference_names=tuple(f"{a}.u_c" for a in AXES))


def continuous_loop(law: ControlLaw, plant: Plant, *, dt: float | None = None) -> ContinuousSetup:
    """Integrate a continuous-time :class:`ControlLaw` jointly with ``plant``.

    The joint plant has state ``[x; z]`` and input ``u_c``; its right-hand side evaluates
    ``u = output(z, x, u_c)`` per axis (no noise) and returns ``[f(x, u, d); rhs(z, x, u_c, u)]``,
    so the engine's RK4 sees the controller inside every stage.  The companion pass-through
    controller (period ``dt``, default ``law.dt``; use ``dt = plant_dt``) forwards the reference
    and logs ``'<axis>.u'`` (the torque at the period start) and the law's logs.

    Parameters
    ----------
    law : ControlLaw
    plant : sim.engine.Plant
        Hover plant (6 states, 3 inputs) from :mod:`sim.plants`.
    dt : float, optional
        Reference sampling period of the pass-through controller.

    Returns
    -------
    ContinuousSetup
    """
    if not isinstance(law, ControlLaw):
        raise TypeError(f"law: expected a ControlLaw, got {type(law).__name__}")
    if not isinstance(plant, Plant):
        raise TypeError(f"plant: expected a Plant, got {type(plant).__name__}")
    if plant.nx != 6 or plant.nu != 3:
        raise ValueError(f"plant: expected 6 states and 3 inputs, got {plant.nx} and {plant.nu}")
    dt = law.dt if dt is None else float(dt)
    nx, nz, nd = plant.nx, law.nz, plant.nd

    def torques_and_rates(X, r):
        x, zz = X[:nx], X[nx:]
        us, zdots, logs, names = [], [], [], []
        off = 0
        for i, ax in enumerate(law.axes):
            zi = _split(zz[off:off + ax.nz])
            off += ax.nz
            m = (x[2 * i], x[2 * i + 1])
            ui = ax.output(zi, m, r[i])
            us.append(ui)
            zdots.extend(ax.rhs(zi, m, r[i], ui) if ax.nz else [])
            names.append(f"{ax.axis}.u")
            logs.append(ui)
            for key, val in ax.logs(zi, m, r[i]).items():
                names.append(f"{ax.axis}.{key}")
                logs.append(val)
        return _vcat(us), _vcat(zdots), _vcat(logs), names

    X = ca.SX.sym("X", nx + nz)
    r = ca.SX.sym("r", 3)
    d = ca.SX.sym("d", nd)
    u, zdot, _, _ = torques_and_rates(X, r)
    xdot = plant.rhs(X[:nx], u, d)
    rhs = ca.Function(f"{plant.name}_{law.name}_joint_rhs", [X, r, d],
                      [ca.densify(ca.vertcat(xdot, zdot))], ["x", "u", "d"], ["xdot"])
    state_axes = tuple(plant.state_axes or (None,) * nx) + tuple(
        a.axis for a in law.axes for _ in a.state_names)
    joint = Plant(name=f"{plant.name}_{law.name}", rhs=rhs,
                  state_names=plant.state_names + tuple(
                      f"{a.axis}.state.{n}" for a in law.axes for n in a.state_names),
                  input_names=tuple(f"{a}.u_c" for a in AXES),
                  disturbance_names=plant.disturbance_names, state_axes=state_axes,
                  input_axes=AXES)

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


# ============================================================================ proportional
def proportional_law(params: ParameterSet) -> ControlLaw:
    """Proportional state feedback per axis ``u = N u_c - K x`` (Section IV-A, Eq. 12-19).

    Gains from ``[proportional]``: ``(zeta, wn) = second_order(po_pct, ts_s)`` (Eq. 11) and
    ``(k1, k2, N) = gains(design_inertia, zeta, wn)`` (Eq. 14-18); the plant used with it has
    ``plant_inertia`` (NOTES item 3).  Logs ``y_m = u_c`` and ``e = angle - u_c``.
    """
    p = _check_params(params).proportional
    zeta, wn = _gspecs.second_order(p.po_pct, p.ts_s)
    axes, gains = [], []
    for i, axis in enumerate(AXES):
        k1, k2, n = (float(v) for v in _gprop.gains(p.design_inertia[i], zeta, wn))
        gains.append((k1, k2, n))

        def output(z, m, uc, k1=k1, k2=k2, n=n):
            return _gprop.control(m[0], m[1], uc, k1, k2, n)

        axes.append(AxisLaw(axis=axis, state_names=(), z0=(), rhs=lambda z, m, uc, u: [],
                            output=output,
                            logs=lambda z, m, uc: {"y_m": uc, "e": m[0] - uc}))
    true_values = {"k1": tuple(g[0] for g in gains), "k2": tuple(g[1] for g in gains),
                   "n": tuple(g[2] for g in gains)}
    return ControlLaw(name="proportional", axes=tuple(axes), dt=_control_dt(params),
                      true_values=true_values)


@lru_cache(maxsize=64)
def _proportional_spec(params: ParameterSet) -> ControllerSpec:
    law = proportional_law(params)
    return ControllerSpec("proportional", sampled_controller(law), law.true_values,
                          _control_dt(params))


def proportional(params: ParameterSet) -> Controller:
    """Sampled (2 kHz) proportional controller, see :func:`proportional_law`."""
    return _proportional_spec(_check_params(params)).controller


# ============================================================================ MRAC full state
def _fsf_design(params: ParameterSet):
    """(bm0, am1, am2, (p11, p12, p22)) of Table II: reference model (Eq. 32) and P (Eq. 41)."""
    m = params.mrac_fsf
    zeta, wn = _gspecs.second_order(m.po_pct, m.ts_s)
    bm0, am1, am2 = continuous_reference_model(zeta, wn)
    (q11, q12), (_, q22) = m.q
    p = tuple(float(v) for v in _gfsf.lyapunov(am1, am2, q11, q12, q22))
    return bm0, am1, am2, p


def _fsf_pieces(params, i, psi, adapt, theta0_row, bm0, am1, am2, p):
    """theta/xm dynamics, control and logs of the full-state MRAC of axis ``i`` (Eq. 32-43)."""
    m = params.mrac_fsf
    gamma = (m.gamma[i],) * 3
    true_inertia = params.plant.inertia[i]

    def inertia_used(theta):
        if psi == "estimate":
            return _gfsf.inertia_estimate(theta[0], bm0)
        if psi == "absorbed":
            return 1.0
        return true_inertia

    def theta_xm_rhs(theta, xm, meas, uc):
        x = [meas[0], meas[1]]
        if adapt:
            th_dot = list(_gfsf.adaptation_rhs(theta, x, xm, uc, p, gamma, inertia_used(theta)))
        else:
            th_dot = [0.0, 0.0, 0.0]
        return th_dot + list(_gfsf.reference_model_rhs(xm, uc, bm0, am1, am2))

    def output(theta, meas, uc):
        return _gfsf.control(theta, [meas[0], meas[1]], uc)

    def logs(theta, xm, meas):
        return {"y_m": xm[0], "e": meas[0] - xm[0], "theta1": theta[0], "theta2": theta[1],
                "theta3": theta[2], "inertia_hat": _gfsf.inertia_estimate(theta[0], bm0)}

    if theta0_row is None:
        theta0_row = tuple(float(v) for v in
                           _gfsf.ideal_parameters(m.initial_inertia[i], bm0, am1, am2))
    return theta_xm_rhs, output, logs, inertia_used, tuple(theta0_row)


def _fsf_true_values(params, bm0, am1, am2):
    ideal = [tuple(float(v) for v in _gfsf.ideal_parameters(I, bm0, am1, am2))
             for I in params.plant.inertia]
    return {"theta1": tuple(t[0] for t in ideal), "theta2": tuple(t[1] for t in ideal),
            "theta3": tuple(t[2] for t in ideal), "inertia_hat": tuple(params.plant.inertia)}


def mrac_fsf_law(params: ParameterSet, *, psi: str | None = None, adapt: bool = True,
                 theta0=None) -> ControlLaw:
    """Full-state MRAC per axis (Section IV-C, Eq. 32-43; Table II).

    State per axis ``[theta1, theta2, theta3, xm1, xm2]``:
    ``theta' = adaptation_rhs(theta, x, xm, u_c, P, Gamma, inertia_used)`` (Eq. 43, Psi of
    Eq. 39), ``xm' = Am xm + Bm u_c`` (Eq. 32), ``u = theta1 u_c - theta2 x1 - theta3 x2``
    (Eq. 33).  Reference model from ``mrac_fsf.po_pct, ts_s`` (Eq. 11, 46), ``P`` from Eq. 41 with
    ``Q = mrac_fsf.q``, ``Gamma = gamma I3``, ``theta(0) = I0 [bm0, am2, am1]`` (Eq. 36 at
    ``initial_inertia``), ``xm(0)`` = initial plant state.

    Parameters
    ----------
    params : ParameterSet
    psi : {'estimate', 'absorbed', 'true'}, optional
        Inertia used in Psi: ``theta1 / bm0`` (default ``mrac_fsf.psi``), 1, or Table I's true
        value (oracle tests).
    adapt : bool
        ``False`` freezes theta (``theta' = 0``).
    theta0 : 3 x 3 array_like, optional
        Initial ``theta`` per axis (rows pitch, roll, yaw), overriding Eq. 36 at ``I0``.

    Logs per axis: ``y_m, e, theta1, theta2, theta3, inertia_hat`` (``= theta1 / bm0``).
    """
    params = _check_params(params)
    psi = _choice("psi", psi, PSI_MODES, params.mrac_fsf.psi)
    _check_bool("adapt", adapt)
    rows = (None,) * 3 if theta0 is None else _triples("theta0", theta0, 3)
    bm0, am1, am2, p = _fsf_design(params)
    axes = []
    for i, axis in enumerate(AXES):
        th_xm_rhs, out, lg, _, th0 = _fsf_pieces(params, i, psi, adapt, rows[i], bm0, am1,
                                                 am2, p)
        axes.append(AxisLaw(
            axis=axis, state_names=("theta1", "theta2", "theta3", "xm1", "xm2"),
            z0=th0 + _initial_axis_state(params, i),
            rhs=lambda z, m, uc, u, f=th_xm_rhs: f(z[:3], z[3:5], m, uc),
            output=lambda z, m, uc, f=out: f(z[:3], m, uc),
            logs=lambda z, m, uc, f=lg: f(z[:3], z[3:5], m)))
    return ControlLaw(name="mrac_fsf", axes=tuple(axes), dt=_control_dt(params),
                      true_values=_fsf_true_values(params, bm0, am1, am2))


@lru_cache(maxsize=64)
def _mrac_fsf_spec(params, psi, adapt, theta0) -> ControllerSpec:
    law = mrac_fsf_law(params, psi=psi, adapt=adapt, theta0=theta0)
    return ControllerSpec("mrac_fsf", sampled_controller(law), law.true_values,
                          _control_dt(params))


def mrac_fsf(params: ParameterSet, *, psi: str | None = None, adapt: bool = True,
             theta0=None) -> Controller:
    """Sampled (2 kHz) full-state MRAC, see :func:`mrac_fsf_law` for the options."""
    params = _check_params(params)
    theta0 = None if theta0 is None else _triples("theta0", theta0, 3)
    return _mrac_fsf_spec(params, psi, _check_bool("adapt", adapt), theta0).controller


# ============================================================================ MRAC output feedback
def _of_design(params: ParameterSet, wiring: str):
    m = params.mrac_of
    zeta, wn = _gspecs.second_order(m.po_pct, m.ts_s)
    bm0, _, _ = continuous_reference_model(zeta, wn)
    gain = 1.0 if wiring == "paper" else bm0  # NOTES item 9: the authors' extra wn^2 = bm0
    return zeta, wn, gain


_OF_STATES = ("wu0", "wu1", "wu2", "wy0", "wy1", "wy2", "wuc0", "wuc1", "wuc2", "xm1", "xm2",
              "b0_hat", "theta1", "theta2", "theta3", "theta4", "theta5")


def mrac_of_law(params: ParameterSet, *, wiring: str | None = None) -> ControlLaw:
    """Output-feedback MRAC with augmented error per axis (Section IV-D, Eq. 46-57; Table III).

    State per axis (17): filters ``wu, wy, wuc`` of ``1/P``, ``P = (s + a0) Am`` (Eq. 51) driven by
    ``u``, ``y`` and ``u_c``; reference model ``xm`` (Eq. 46); ``b0_hat``; ``theta = [r1', s0, s1,
    t0, t1]`` (Eq. 54).  ``u = -theta^T P1 phi`` (Eq. 54); ``eta, eps`` (Eq. 53, 55);
    ``b0_hat' = -gamma1 eta eps``, ``theta' = gamma2 phi eps`` (Eq. 56-57).  Initial values:
    ``b0_hat(0) = 1/I0``, ``theta(0) = ideal_parameters(1/I0, a0, zeta, wn)`` (Eq. 50), filters
    at rest, ``xm(0)`` = initial plant state.

    Parameters
    ----------
    params : ParameterSet
    wiring : {'paper', 'authors'}, optional
        Regressor gain 1 (Eq. 53) or ``wn^2`` (NOTES item 9); default ``mrac_of.wiring``.  With
        ``'authors'``, ``b0_hat`` estimates ``b0 / wn^2``.

    Logs per axis: ``y_m, e, b0_hat, theta1..theta5, inertia_hat (= 1/b0_hat), eta, eps``.
    """
    params = _check_params(params)
    wiring = _choice("wiring", wiring, _WIRINGS, params.mrac_of.wiring)
    m = params.mrac_of
    zeta, wn, gain = _of_design(params, wiring)
    axes, ideal = [], []
    for i, axis in enumerate(AXES):
        a0, g1, g2 = m.a0[i], m.gamma1[i], m.gamma2[i]
        b0_init = 1.0 / m.initial_inertia[i]
        theta_init = tuple(float(v) for v in _gof.ideal_parameters(b0_init, a0, zeta, wn))
        ideal.append(tuple(float(v) for v in
                           _gof.ideal_parameters(1.0 / params.plant.inertia[i], a0, zeta, wn)))

        def parts(z):
            return z[0:3], z[3:6], z[6:9], z[9:11], z[11], z[12:17]

        def rhs(z, meas, uc, u, a0=a0, g1=g1, g2=g2):
            wu, wy, wuc, xm, b0h, th = parts(z)
            y = meas[0]
            eta, eps = _gof.augmented_error(th, b0h, wu, wy, wuc, y, xm[0], a0, gain)
            phi = _gof.regressor(wu, wy, wuc, gain)
            return (list(_gof.filter_rhs(wu, u, a0, zeta, wn))
                    + list(_gof.filter_rhs(wy, y, a0, zeta, wn))
                    + list(_gof.filter_rhs(wuc, uc, a0, zeta, wn))
                    + list(_gof.reference_model_rhs(xm, uc, zeta, wn))
                    + list(_gof.adaptation_rhs(th, b0h, phi, eta, eps, g1, g2)))

        def output(z, meas, uc, a0=a0):
            wu, wy, wuc, _, _, th = parts(z)
            return _gof.control(th, wu, wy, wuc, meas[0], uc, a0, zeta, wn, gain)

        def logs(z, meas, uc, a0=a0):
            wu, wy, wuc, xm, b0h, th = parts(z)
            eta, eps = _gof.augmented_error(th, b0h, wu, wy, wuc, meas[0], xm[0], a0, gain)
            out = {"y_m": xm[0], "e": meas[0] - xm[0], "b0_hat": b0h}
            out.update({f"theta{k + 1}": th[k] for k in range(5)})
            out.update({"inertia_hat": 1 / b0h, "eta": eta, "eps": eps})
            return out

        axes.append(AxisLaw(axis=axis, state_names=_OF_STATES,
                            z0=(0.0,) * 9 + _initial_axis_state(params, i) + (b0_init,)
                            + theta_init,
                            rhs=rhs, output=output, logs=logs))
    true_values = {"b0_hat": tuple(1.0 / (I * gain) for I in params.plant.inertia),
                   "inertia_hat": tuple(params.plant.inertia)}
    true_values.update({f"theta{k + 1}": tuple(t[k] for t in ideal) for k in range(5)})
    return ControlLaw(name="mrac_of", axes=tuple(axes), dt=_control_dt(params),
                      true_values=true_values)


@lru_cache(maxsize=64)
def _mrac_of_spec(params, wiring) -> ControllerSpec:
    law = mrac_of_law(params, wiring=wiring)
    return ControllerSpec("mrac_of", sampled_controller(law), law.true_values,
                          _control_dt(params))


def mrac_of(params: ParameterSet, *, wiring: str | None = None) -> Controller:
    """Sampled (2 kHz) output-feedback MRAC, see :func:`mrac_of_law`."""
    return _mrac_of_spec(_check_params(params), wiring).controller


# ============================================================================ MRAC + disturbance
@lru_cache(maxsize=64)
def _mrac_dr_spec(params, form, psi, adapt, theta0) -> ControllerSpec:
    m, dr = params.mrac_fsf, params.mrac_dr
    form = _choice("form", form, _DR_FORMS, dr.form)
    psi = _choice("psi", psi, PSI_MODES, m.psi)
    rows = (None,) * 3 if theta0 is None else theta0
    dt = _control_dt(params)
    alpha = float(_gspecs.lowpass_alpha(dr.cutoff_hz, dt))
    bm0, am1, am2, p = _fsf_design(params)
    _, p12, p22 = p

    nza = 7  # theta(3), xm(2), d_hat, uf
    z = ca.SX.sym("z", 3 * nza)
    meas = ca.SX.sym("meas", 6)
    ref = ca.SX.sym("ref", 3)
    z_next, u_out, logs, log_names, state_names, z0 = [], [], [], [], [], []
    for i, axis in enumerate(AXES):
        th_xm_rhs, out, lg, inertia_used, th0 = _fsf_pieces(params, i, psi, adapt, rows[i],
                                                            bm0, am1, am2, p)
        gd = dr.gamma_d[i]
        zi = z[i * nza:(i + 1) * nza]
        mi = (meas[2 * i], meas[2 * i + 1])
        uc = ref[i]
        theta, xm, d_hat, uf = _split(zi[0:3]), _split(zi[3:5]), zi[5], zi[6]

        def rhs_fn(zc, w, d, th_xm_rhs=th_xm_rhs, inertia_used=inertia_used, gd=gd):
            th, x_m = _split(zc[0:3]), _split(zc[3:5])
            mm, ucc = (w[0], w[1]), w[2]
            e = [mm[0] - x_m[0], mm[1] - x_m[1]]
            if form == "vector":
                dh_dot = _gdr.disturbance_rhs(e, gd)
            else:
                dh_dot = _gdr.disturbance_rhs_btpe(e, p12, p22, inertia_used(th), gd[0])
            return ca.densify(_vcat(th_xm_rhs(th, x_m, mm, ucc) + [dh_dot]))

        zc_sym = ca.SX.sym("zc", 6)
        w_sym = ca.SX.sym("w", 3)
        f = ca.Function(f"{axis}_dr_rhs", [zc_sym, w_sym, ca.SX.sym("d", 0)],
                        [rhs_fn(zc_sym, w_sym, None)])
        u_mrac = out(theta, mi, uc)                          # Eq. 33
        u_d = _gdr.applied_input(u_mrac, d_hat)              # Eq. 59
        uf_next = _gdr.lowpass_step(uf, u_d, alpha)          # 45 Hz low-pass (Section V-E)
        zc_next = rk4_step(f, zi[0:6], ca.vertcat(mi[0], mi[1], uc), ca.SX(0, 1), dt)
        z_next += [zc_next, uf_next]
        u_out.append(uf_next)
        entries = dict(lg(theta, xm, mi))
        entries.update({"d_hat": d_hat, "u_mrac": u_mrac, "u_d": u_d})
        for key, val in entries.items():
            log_names.append(f"{axis}.{key}")
            logs.append(val)
        state_names += [f"{axis}.{n}" for n in ("theta1", "theta2", "theta3", "xm1", "xm2",
                                                "d_hat", "u_filtered")]
        z0 += list(th0) + list(_initial_axis_state(params, i)) + [dr.d0[i], 0.0]
    step = ca.Function("mrac_dr_step", [z, meas, ref],
                       [ca.densify(_vcat(z_next)), ca.densify(_vcat(u_out)),
                        ca.densify(_vcat(logs))], ["z", "meas", "ref"], ["z_next", "u", "log"])
    ctrl = Controller(name="mrac_dr", step=step, z0=np.array(z0), dt=dt,
                      state_names=tuple(state_names), log_names=tuple(log_names),
                      reference_names=tuple(f"{a}.u_c" for a in AXES))
    return ControllerSpec("mrac_dr", ctrl, _fsf_true_values(params, bm0, am1, am2), dt)


def mrac_dr(params: ParameterSet, *, form: str | None = None, psi: str | None = None,
            adapt: bool = True, theta0=None) -> Controller:
    """Sampled (2 kHz) full-state MRAC with disturbance rejection (Section IV-E, V-E; Table IV).

    Per axis and period: ``u = theta1 u_c - theta2 x1 - theta3 x2`` (Eq. 33), ``u_d = u - d_hat``
    (Eq. 59), ``uf_next = alpha uf + (1 - alpha) u_d`` (ZOH-sampled ``wc / (s + wc)``,
    ``alpha = exp(-2 pi fc dt)``, ``fc = mrac_dr.cutoff_hz``); the applied torque is ``uf_next``
    (held over the period).  ``theta``, ``xm`` follow :func:`mrac_fsf_law` and ``d_hat`` Eq. 58,
    advanced together by one RK4 step with the measurement held.

    Parameters
    ----------
    params : ParameterSet
    form : {'vector', 'btpe'}, optional
        Eq. 58 as ``gamma_d . [e1, e2]`` (NOTES item 10, default ``mrac_dr.form``) or
        ``gamma_d[0] B^T P e`` with ``B = [0, 1/inertia_used]`` (same inertia as Psi).
    psi, adapt, theta0
        As for :func:`mrac_fsf_law`.

    Logs per axis: ``y_m, e, theta1..3, inertia_hat, d_hat, u_mrac (Eq. 33), u_d (Eq. 59)``.
    """
    params = _check_params(params)
    theta0 = None if theta0 is None else _triples("theta0", theta0, 3)
    return _mrac_dr_spec(params, form, psi, _check_bool("adapt", adapt), theta0).controller


# ============================================================================ indirect STR
_ISTR_AXIS_STATES = ("a1", "a2", "b0", "b1", "p00", "p01", "p02", "p03", "p11", "p12", "p13",
                     "p22", "p23", "p33", "y1", "y2", "u1", "u2", "uc1", "uc2", "ym1", "ym2")


def _istr_design(params: ParameterSet, design: str):
    """Discrete model (Eq. 22-23) and the reference-model numerator ``Bm = c0 q + c1``.

    cancel: ``Bm = bm0 q`` (Eq. 22).  nocancel: ``Bm = beta B`` with the process zero kept, from
    the nominal pulse transfer function (Eq. 20-21, ``ideal_parameters``) and ``beta = Am(1) /
    B(1)`` (the ``t0`` of ``rst_nocancel`` with ``A0 = q``).
    """
    s = params.istr
    am1, am2, bm0 = (float(v) for v in _gspecs.discrete_model(s.omega, s.zeta, s.h_s))
    if design == "cancel":
        c0, c1 = bm0, 0.0
    else:
        a1n, a2n, b0n, b1n = (float(v) for v in _gistr.ideal_parameters(1.0, s.h_s))
        beta = float(_gistr.rst_nocancel(a1n, a2n, b0n, b1n, am1, am2, 0.0)[3])
        c0, c1 = beta * b0n, beta * b1n
    return am1, am2, bm0, c0, c1


def _discrete_model_step(ym1, ym2, uc1, uc2, am1, am2, c0, c1):
    """``ym(k) = -am1 ym(k-1) - am2 ym(k-2) + c0 uc(k-1) + c1 uc(k-2)`` (Am ym = Bm uc, Eq. 22).

    Evaluated with the emitted first-order RST difference equation
    :func:`generated.istr.control` (``v = -r1 v1 + t0 w + t1 w1 - s0 z - s1 z1``) taking
    ``r1 = 0``, ``S = am1 q + am2`` on the past model outputs and ``T = c0 q + c1`` on the past
    commands.
    """
    return _gistr.control(0.0, am1, am2, c0, c1, ym1, ym2, uc1, uc2, 0.0)


@lru_cache(maxsize=64)
def _istr_spec(params: ParameterSet, design: str | None) -> ControllerSpec:
    s = params.istr
    design = _choice("design", design, _ISTR_DESIGNS, s.design)
    am1, am2, bm0, c0, c1 = _istr_design(params, design)
    b0_unit = float(_gistr.ideal_parameters(1.0, s.h_s)[2])   # b0 at I = 1 (b0 ~ 1/I)
    nza = len(_ISTR_AXIS_STATES)
    z = ca.SX.sym("z", 3 * nza)
    meas = ca.SX.sym("meas", 6)
    ref = ca.SX.sym("ref", 3)
    z_next, u_out, logs, log_names, z0 = [], [], [], [], []
    p0_upper = [s.p0 if r == c else 0.0 for r in range(4) for c in range(r, 4)]
    for i, axis in enumerate(AXES):
        zi = _split(z[i * nza:(i + 1) * nza])
        theta, p = zi[0:4], zi[4:14]
        y1, y2, u1, u2, uc1, uc2, ym1, ym2 = zi[14:22]
        y, uc = meas[2 * i], ref[i]
        phi = _gistr.regressor(y1, y2, u1, u2)                            # Eq. 61 (NOTES 6)
        theta_n, p_n, eps = _gistr.rls_update(theta, p, phi, y, s.forgetting)  # Eq. 62
        a1, a2, b0, b1 = theta_n
        if design == "cancel":
            rst = _gistr.rst_cancel(a1, a2, b0, b1, am1, am2, bm0)       # Eq. 26-27
        else:
            rst = _gistr.rst_nocancel(a1, a2, b0, b1, am1, am2, s.observer_pole)
        r1, s0, s1, t0, t1 = rst
        u = _gistr.control(r1, s0, s1, t0, t1, y, y1, uc, uc1, u1)        # Eq. 24
        ym = _discrete_model_step(ym1, ym2, uc1, uc2, am1, am2, c0, c1)
        z_next += list(theta_n) + list(p_n) + [y, y1, u, u1, uc, uc1, ym, ym1]
        u_out.append(u)
        entries = {"y_m": ym, "e": y - ym, "a1": a1, "a2": a2, "b0": b0, "b1": b1, "eps": eps,
                   "inertia_hat": b0_unit / b0, "r1": r1, "s0": s0, "s1": s1, "t0": t0,
                   "t1": t1}
        for key, val in entries.items():
            log_names.append(f"{axis}.{key}")
            logs.append(val)
        angle0 = _initial_axis_state(params, i)[0]
        z0 += list(s.theta0[i]) + p0_upper + [angle0, angle0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
    step = ca.Function(f"istr_{design}_step", [z, meas, ref],
                       [ca.densify(_vcat(z_next)), ca.densify(_vcat(u_out)),
                        ca.densify(_vcat(logs))], ["z", "meas", "ref"], ["z_next", "u", "log"])
    ctrl = Controller(name=f"istr_{design}", step=step, z0=np.array(z0), dt=s.h_s,
                      state_names=tuple(f"{a}.{n}" for a in AXES for n in _ISTR_AXIS_STATES),
                      log_names=tuple(log_names),
                      reference_names=tuple(f"{a}.u_c" for a in AXES))
    ideal = [tuple(float(v) for v in _gistr.ideal_parameters(I, s.h_s))
             for I in params.plant.inertia]
    true_values = {k: tuple(t[j] for t in ideal) for j, k in enumerate(("a1", "a2", "b0", "b1"))}
    true_values["inertia_hat"] = tuple(params.plant.inertia)
    true_values["eps"] = (0.0, 0.0, 0.0)
    return ControllerSpec("istr", ctrl, true_values, params.simulation.istr_plant_dt_s)


def istr(params: ParameterSet, *, design: str | None = None) -> Controller:
    """Indirect self-tuning regulator per axis (Section IV-B, V-B; Eq. 20-29, 60-62).

    Every sample ``k`` (period ``h = istr.h_s``): ``y = angle``; ``phi = [-y1, -y2, u1, u2]``
    (Eq. 61, NOTES item 6); RLS with forgetting ``istr.forgetting`` (``P(0) = p0 I``,
    ``theta(0) = istr.theta0``); RST from the current estimates (``'cancel'``: Eq. 26-27 with the
    discrete model of Eq. 22-23, a controller pole at ``q = -b1/b0 ~ -1``, NOTES item 5;
    ``'nocancel'``: ``A0 = q - observer_pole``, ``T = beta A0``); ``u = (T uc - S y) / R``
    (Eq. 24); the discrete reference model ``Am ym = Bm uc`` (``Bm = bm0 q`` or ``beta B``).

    Parameters
    ----------
    params : ParameterSet
    design : {'cancel', 'nocancel'}, optional
        Default ``istr.design``.

    Logs per axis: ``y_m, e (sampled), a1, a2, b0, b1, eps, inertia_hat (= h^2 / (2 b0_hat),
    via Eq. 20-21), r1, s0, s1, t0, t1``.
    """
    return _istr_spec(_check_params(params), design).controller


# ============================================================================ dispatcher
def controller_spec(kind: str, params: ParameterSet, **options) -> ControllerSpec:
    """Build (cached per parameter set and options) the controller ``kind`` with its facts.

    ``kind`` is one of :data:`CONTROLLER_KINDS`; ``options`` are the builder's keyword options
    (``design`` for 'istr'; ``psi, adapt, theta0`` for 'mrac_fsf'; ``wiring`` for 'mrac_of';
    ``form, psi, adapt, theta0`` for 'mrac_dr').
    """
    params = _check_params(params)
    allowed = {"proportional": (), "istr": ("design",),
               "mrac_fsf": ("psi", "adapt", "theta0"), "mrac_of": ("wiring",),
               "mrac_dr": ("form", "psi", "adapt", "theta0")}
    if kind not in allowed:
        raise ValueError(f"kind: must be one of {', '.join(map(repr, CONTROLLER_KINDS))}, got "
                         f"{kind!r}")
    bad = sorted(set(options) - set(allowed[kind]))
    if bad:
        raise TypeError(f"options: {kind!r} takes {allowed[kind] or 'no options'}, got {bad}")
    if options.get("theta0") is not None:
        options["theta0"] = _triples("theta0", options["theta0"], 3)
    if "adapt" in options:
        _check_bool("adapt", options["adapt"])
    if kind == "proportional":
        return _proportional_spec(params)
    if kind == "istr":
        return _istr_spec(params, options.get("design"))
    if kind == "mrac_fsf":
        return _mrac_fsf_spec(params, options.get("psi"), options.get("adapt", True),
                              options.get("theta0"))
    if kind == "mrac_of":
        return _mrac_of_spec(params, options.get("wiring"))
    return _mrac_dr_spec(params, options.get("form"), options.get("psi"),
                         options.get("adapt", True), options.get("theta0"))
