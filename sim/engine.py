"""Sampled-data closed-loop simulation: continuous plant, sampled controller, zero-order hold.

The engine composes a continuous-time :class:`Plant` ``x' = f(x, u, d)`` (paper Eq. 7-9: the
rigid body or one of its linearizations) with a pure sampled :class:`Controller` step
``(z[k+1], u[k], log[k]) = g(z[k], meas[k], r[k])`` (the discrete laws of Section IV, run at the
rates of Section V) into one CasADi function per control period, then iterates that function with
``Function.mapaccum`` over chunks of a few thousand plant steps.  No Python loop runs per time
step.

Timing convention (one control period of ``M = controller.dt / plant_dt`` plant steps)
-------------------------------------------------------------------------------------
At the start ``t_k`` of the period the controller samples ``meas = measure(x(t_k), v(t_k))`` and
the reference ``r(t_k)`` (first sub-step of the period), updates its state and returns ``u_k``,
which is held constant (zero-order hold) over ``[t_k, t_k + M plant_dt)``.  The plant is advanced
by ``M`` fixed steps of the classical fourth-order Runge-Kutta method (:func:`rk4_step`, each step
split into ``n_sub`` sub-steps), the disturbance ``d`` being held over each plant step at its
value at the start of that step.  There is no computational delay: ``u_k`` acts from ``t_k``.

Every array of a :class:`Trajectory` has one row per plant sample ``t_i = i plant_dt``,
``i = 0..N``, and row ``i`` is consistent in time:

* ``x[i]``   plant state at ``t_i`` (row 0 is the initial condition ``x0``),
* ``u[i]``   input held on ``[t_i, t_{i+1})`` (right-continuous ZOH; draw with ``steps-post``),
* ``log[i]`` the controller's log vector of the period that contains ``t_i`` (held),
* ``reference[i]``, ``disturbance[i]`` the input sequences at ``t_i``.

Units are those of the plant and controller (SI, radians inside; the paper's figures show
degrees: convert when plotting, see :mod:`sim.figures`).
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Mapping

import casadi as ca
import numpy as np

from design.schema import AXES as _AXES

from sim._checks import real as _real
from sim._checks import integer as _integer

__all__ = [
    "AXES",
    "DEFAULT_CHUNK_STEPS",
    "AUTO_MIN_STEPS",
    "DEFAULT_LIMITS",
    "DivergenceError",
    "Plant",
    "Sensor",
    "Actuator",
    "APPLIED_SUFFIX",
    "applied_input_actuator",
    "identity_sensor",
    "Controller",
    "ClosedLoop",
    "Trajectory",
    "rk4_step",
    "rk4_function",
    "build_closed_loop",
    "simulate",
    "signal_axis",
]

#: Axis names (:data:`design.schema.AXES`).  Paper naming: phi = pitch (I_x), theta = roll
#: (I_y), psi = yaw (I_z).
AXES = _AXES

#: Plant steps per ``mapaccum`` chunk when ``chunk_periods`` is not given.  Building a
#: ``mapaccum`` of N iterations costs super-linearly in N (about 0.02 s for 2000, 3.5 s for
#: 100 000 on the development machine), evaluation cost is linear: chunks of a few thousand
#: steps keep both small.
DEFAULT_CHUNK_STEPS = 2000

#: Divergence bounds applied unless overridden (keys: group ``'x'``/``'u'``/``'log'``, a signal
#: name, or a dotted prefix such as ``'pitch'`` for ``'pitch.theta1'``).  Non-finite values are
#: always divergence.
DEFAULT_LIMITS: Mapping[str, float] = MappingProxyType({"x": 1e6, "u": 1e9})

#: Above this many plant steps per control period the period function is built in MX around an
#: inner ``mapaccum`` of the plant step (instead of unrolling every step in SX).
_UNROLL_MAX = 32

# Paper symbol names (derive/symbols.py) -> axis.
_NAME_AXIS = {
    "phi": "pitch", "phi_dot": "pitch", "tau_x": "pitch", "tau_wx": "pitch",
    "theta": "roll", "theta_dot": "roll", "tau_y": "roll", "tau_wy": "roll",
    "psi": "yaw", "psi_dot": "yaw", "tau_z": "yaw", "tau_wz": "yaw",
}


# --------------------------------------------------------------------------------------------
# errors and small validators
# --------------------------------------------------------------------------------------------

class DivergenceError(RuntimeError):
    """The simulation left its admissible region (non-finite value or a bound exceeded).

    Attributes
    ----------
    time : float
        First sample time (s) at which an offending value appears.
    signal : str
        Name of the offending signal (plant state, input or controller log entry).
    axis : str or None
        Axis of that signal ('pitch', 'roll', 'yaw') when known (see :func:`signal_axis`).
    value : float
        The offending value (may be ``inf`` or ``nan``).
    limit : float
        The bound that applied (``inf`` when only finiteness was required).
    group : str or None
        ``'x'`` (plant state), ``'u'`` (input) or ``'log'`` (controller log).
    """

    def __init__(self, *, time, signal, axis, value, limit=math.inf, group=None):
        self.time = float(time)
        self.signal = str(signal)
        self.axis = axis
        self.value = float(value)
        self.limit = float(limit)
        self.group = group
        where = f" on axis '{axis}'" if axis else ""
        if math.isfinite(self.value) and math.isfinite(self.limit):
            bound = f"limit {self.limit:.3g}"
        else:
            bound = "non-finite"
        super().__init__(
            f"simulation diverged at t = {self.time:.3f} s: signal '{self.signal}'{where} = "
            f"{self.value:.6g} ({bound})"
        )

    def __reduce__(self):
        return (_rebuild_divergence, (self.time, self.signal, self.axis, self.value,
                                      self.limit, self.group))


def _rebuild_divergence(time, signal, axis, value, limit, group):
    return DivergenceError(time=time, signal=signal, axis=axis, value=value, limit=limit,
                           group=group)






def _names(name: str, value, size: int | None = None) -> tuple[str, ...]:
    if isinstance(value, str) or not isinstance(value, (tuple, list)):
        raise TypeError(f"{name}: expected a tuple of str, got {type(value).__name__}")
    out = tuple(value)
    for item in out:
        if not isinstance(item, str) or not item:
            raise TypeError(f"{name}: expected non-empty str entries, got {item!r}")
    if len(set(out)) != len(out):
        dup = sorted({n for n in out if out.count(n) > 1})
        raise ValueError(f"{name}: names must be unique, duplicated {dup}")
    if size is not None and len(out) != size:
        raise ValueError(f"{name}: expected {size} names, got {len(out)}")
    return out


def _check_function(name: str, fn, n_in: int, n_out: int) -> None:
    if not isinstance(fn, ca.Function):
        raise TypeError(f"{name}: expected a casadi.Function, got {type(fn).__name__}")
    if fn.n_in() != n_in or fn.n_out() != n_out:
        raise ValueError(f"{name}: expected {n_in} inputs and {n_out} outputs, got "
                         f"{fn.n_in()} and {fn.n_out()}")
    for i in range(n_in):
        if fn.size2_in(i) != 1 and fn.numel_in(i) != 0:
            raise ValueError(f"{name}: input {i} must be a column vector, got shape "
                             f"{fn.size_in(i)}")
    for i in range(n_out):
        if fn.size2_out(i) != 1 and fn.numel_out(i) != 0:
            raise ValueError(f"{name}: output {i} must be a column vector, got shape "
                             f"{fn.size_out(i)}")


def _with_parameters(name: str, fn: ca.Function, n_in: int, n_out: int) -> ca.Function:
    """``fn`` with a trailing run-time parameter input (empty when ``fn`` has none)."""
    if isinstance(fn, ca.Function) and fn.n_in() == n_in - 1 and fn.n_out() == n_out:
        sym = ca.MX if fn.is_a("MXFunction") else ca.SX
        args = [sym.sym(fn.name_in(i), fn.sparsity_in(i)) for i in range(n_in - 1)]
        pe = sym.sym("p", 0)
        return ca.Function(fn.name(), args + [pe], fn.call(args),
                           [fn.name_in(i) for i in range(n_in - 1)] + ["p"],
                           [fn.name_out(i) for i in range(n_out)])
    _check_function(name, fn, n_in, n_out)
    return fn


def _parameter_values(name: str, p0, size: int) -> np.ndarray:
    try:
        v = np.array(() if p0 is None else p0, dtype=float).reshape(-1)
    except (TypeError, ValueError) as exc:
        raise TypeError(f"{name}: expected {size} numbers") from exc
    if v.size != size:
        raise ValueError(f"{name}: expected {size} values, got {v.size}")
    if not np.all(np.isfinite(v)):
        raise ValueError(f"{name}: must be finite")
    v.setflags(write=False)
    return v


def _axes_tuple(name: str, value, size: int):
    if value is None:
        return None
    out = tuple(value)
    if len(out) != size:
        raise ValueError(f"{name}: expected {size} entries, got {len(out)}")
    for a in out:
        if a is not None and not isinstance(a, str):
            raise TypeError(f"{name}: entries must be str or None, got {a!r}")
    return out


def signal_axis(name: str) -> str | None:
    """Axis of a signal name, or ``None``.

    Rules, in order: a dotted name whose prefix is an axis (``'pitch.theta1'`` -> ``'pitch'``);
    a paper symbol (``phi``, ``phi_dot``, ``tau_x``, ``tau_wx`` -> ``'pitch'``; ``theta``,
    ``tau_y`` ... -> ``'roll'``; ``psi``, ``tau_z`` ... -> ``'yaw'``); a name containing an axis
    word as a ``_``/``.``-separated token (``'pitch_rate'`` -> ``'pitch'``).
    """
    if "." in name:
        prefix = name.split(".", 1)[0]
        if prefix in AXES:
            return prefix
    if name in _NAME_AXIS:
        return _NAME_AXIS[name]
    tokens = name.replace(".", "_").split("_")
    for axis in AXES:
        if axis in tokens:
            return axis
    return None


# --------------------------------------------------------------------------------------------
# plant, controller, RK4
# --------------------------------------------------------------------------------------------

@dataclass(frozen=True, eq=False)
class Plant:
    """Continuous-time plant ``x' = f(x, u, d, p)``.

    Parameters
    ----------
    name : str
    rhs : casadi.Function
        ``(x[nx], u[nu], d[nd], p[np]) -> xdot[nx]`` (column vectors; ``nd`` and ``np`` may be
        0; a function without the ``p`` input is accepted and gets an empty one).  For the
        hover: Eq. 6-7 (nonlinear) or Eq. 10 (linear), state order ``[phi, phi_dot, theta,
        theta_dot, psi, psi_dot]``, inputs ``tau_x, tau_y, tau_z`` (N m), disturbances
        ``tau_wx, tau_wy, tau_wz`` (N m), parameters the inertias ``I_x, I_y, I_z``.
    state_names, input_names, disturbance_names : tuple of str
        One unique name per entry of ``x``, ``u``, ``d``.
    state_axes, input_axes : tuple of (str or None), optional
        Axis of each state / input for error messages; default from :func:`signal_axis`.
    parameter_names : tuple of str
        Names of the run-time parameters ``p`` (e.g. ``'inertia[0]'``).
    p0 : array_like (np,)
        Their default values (used when :func:`simulate` is not given others).
    """

    name: str
    rhs: ca.Function
    state_names: tuple[str, ...]
    input_names: tuple[str, ...]
    disturbance_names: tuple[str, ...] = ()
    state_axes: tuple[str | None, ...] | None = None
    input_axes: tuple[str | None, ...] | None = None
    parameter_names: tuple[str, ...] = ()
    p0: np.ndarray = ()

    def __post_init__(self):
        if not isinstance(self.name, str):
            raise TypeError(f"name: expected str, got {type(self.name).__name__}")
        object.__setattr__(self, "rhs", _with_parameters("rhs", self.rhs, 4, 1))
        nx, nu, nd, npar = (self.rhs.numel_in(i) for i in range(4))
        object.__setattr__(self, "parameter_names",
                           _names("parameter_names", self.parameter_names, npar))
        object.__setattr__(self, "p0", _parameter_values("p0", self.p0, npar))
        object.__setattr__(self, "state_names", _names("state_names", self.state_names, nx))
        object.__setattr__(self, "input_names", _names("input_names", self.input_names, nu))
        object.__setattr__(self, "disturbance_names",
                           _names("disturbance_names", self.disturbance_names, nd))
        if self.rhs.numel_out(0) != nx:
            raise ValueError(f"rhs: output has {self.rhs.numel_out(0)} entries, expected "
                             f"nx = {nx}")
        object.__setattr__(self, "state_axes", _axes_tuple("state_axes", self.state_axes, nx))
        object.__setattr__(self, "input_axes", _axes_tuple("input_axes", self.input_axes, nu))

    @property
    def nx(self) -> int:
        """Number of plant states."""
        return len(self.state_names)

    @property
    def nu(self) -> int:
        """Number of plant inputs."""
        return len(self.input_names)

    @property
    def nd(self) -> int:
        """Number of disturbance inputs."""
        return len(self.disturbance_names)

    @property
    def np(self) -> int:
        """Number of run-time parameters."""
        return len(self.parameter_names)


@dataclass(frozen=True, eq=False)
class Sensor:
    """Plant-side measurement ``y = h(x, noise, xs, p)``, sampled once per control period.

    A sensor may have its own discrete state ``xs`` (e.g. the previous encoder reading and the
    filtered rate of a derivative filter), advanced once per control period at the sampling
    instant: ``(y, xs_next) = measure(x, noise, xs, p)``.

    Parameters
    ----------
    name : str
    measure : casadi.Function
        ``(x[nx], noise[nv], xs[ns], p[np_plant]) -> (y[ny], xs_next[ns])``, or the stateless
        forms ``(x, noise, p) -> y`` and ``(x, noise) -> y``; ``p`` are the plant's run-time
        parameters.  Stored in the stateful form.
    measurement_names : tuple of str
        One unique name per entry of ``y``; controllers select their measurements by name.
    xs0 : array_like (ns,), optional
        Initial sensor state (default zeros).
    state_names : tuple of str, optional
        Names of the ``ns`` sensor states.
    """

    name: str
    measure: ca.Function
    measurement_names: tuple[str, ...]
    xs0: np.ndarray = ()
    state_names: tuple[str, ...] = ()

    def __post_init__(self):
        fn = self.measure
        if isinstance(fn, ca.Function) and fn.n_out() == 1 and fn.n_in() in (2, 3):
            fn = _with_parameters("measure", fn, 3, 1)
            sym = ca.MX if fn.is_a("MXFunction") else ca.SX
            args = [sym.sym(fn.name_in(i), fn.sparsity_in(i)) for i in range(3)]
            xs = sym.sym("xs", 0)
            fn = ca.Function(fn.name(), [args[0], args[1], xs, args[2]],
                             [fn(*args), sym(0, 1)], ["x", "noise", "xs", "p"], ["y", "xs_next"])
        _check_function("measure", fn, 4, 2)
        ns = fn.numel_in(2)
        if fn.numel_out(1) != ns:
            raise ValueError(f"measure: xs_next has {fn.numel_out(1)} entries, xs has {ns}")
        object.__setattr__(self, "measure", fn)
        object.__setattr__(self, "measurement_names",
                           _names("measurement_names", self.measurement_names,
                                  fn.numel_out(0)))
        xs0 = np.zeros(ns) if len(self.xs0) == 0 and ns else self.xs0
        object.__setattr__(self, "xs0", _parameter_values("xs0", xs0, ns))
        names = self.state_names or tuple(f"xs[{i}]" for i in range(ns))
        object.__setattr__(self, "state_names", _names("state_names", names, ns))

    @property
    def n_noise(self) -> int:
        """Size of the noise input."""
        return self.measure.numel_in(1)

    @property
    def ns(self) -> int:
        """Number of sensor states."""
        return self.measure.numel_in(2)


def identity_sensor(plant: Plant) -> Sensor:
    """The default sensor: every state, plus additive noise (``y = x + noise``)."""
    x = ca.SX.sym("x", plant.nx)
    v = ca.SX.sym("noise", plant.nx)
    pp = ca.SX.sym("p", plant.np)
    return Sensor("state", ca.Function("state_sensor", [x, v, pp], [x + v]), plant.state_names)


@dataclass(frozen=True, eq=False)
class Actuator:
    """Plant-side actuator ``(u_cmd, xa, p) -> (u_applied, xa_next)`` advanced every plant step.

    Parameters
    ----------
    name : str
    step : casadi.Function
        ``(u_cmd[nc], xa[na], p[np_plant]) -> (u_applied[nu], xa_next[na])``, called once per
        plant step ``plant_dt``: ``u_cmd`` is the controller's output held over the control
        period (zero-order hold), ``u_applied`` what the plant receives over this plant step
        (mixing, saturation, transport delay as a shift register of plant steps), ``xa_next``
        the actuator state at the next plant step; ``p`` the plant's run-time parameters.
    xa0 : array_like (na,)
        Initial actuator state.
    state_names : tuple of str
        Names of the ``na`` actuator states.
    command_names : tuple of str, optional
        Names of the ``nc`` commands (default ``'u_cmd[i]'``).
    report : casadi.Function, optional
        ``(xa[na], p[np_plant]) -> r[nrep]``: what the actuator reports it applied, read from
        its state at each sampling instant (before the controller's step), e.g. the rig's
        per-axis torque implied by the voltages it applied over the last plant step
        (:func:`sim.rig.rig_actuator`).  Controllers read it like a sensor output, by name
        (:attr:`report_names`).
    report_names : tuple of str, optional
        One unique name per entry of ``r`` (required with ``report``).
    """

    name: str
    step: ca.Function
    xa0: np.ndarray = ()
    state_names: tuple[str, ...] = ()
    command_names: tuple[str, ...] = ()
    report: ca.Function | None = None
    report_names: tuple[str, ...] = ()

    def __post_init__(self):
        object.__setattr__(self, "step", _with_parameters("step", self.step, 3, 2))
        na = self.step.numel_in(1)
        object.__setattr__(self, "xa0", _parameter_values("xa0", self.xa0, na))
        object.__setattr__(self, "state_names", _names("state_names", self.state_names, na))
        nc = self.step.numel_in(0)
        names = self.command_names or tuple(f"u_cmd[{i}]" for i in range(nc))
        object.__setattr__(self, "command_names", _names("command_names", names, nc))
        if self.report is None:
            if self.report_names:
                raise ValueError("report_names: given without a report function")
            return
        _check_function("report", self.report, 2, 1)
        if self.report.numel_in(0) != na or self.report.numel_in(1) != self.step.numel_in(2):
            raise ValueError(f"report: expects xa of size {self.report.numel_in(0)} and "
                             f"{self.report.numel_in(1)} parameters; the actuator has {na} "
                             f"states and {self.step.numel_in(2)} parameters")
        object.__setattr__(self, "report_names",
                           _names("report_names", self.report_names, self.report.numel_out(0)))

    @property
    def na(self) -> int:
        """Number of actuator states."""
        return len(self.state_names)


@dataclass(frozen=True, eq=False)
class Controller:
    """Pure sampled controller step ``(z, meas, ref, p) -> (z_next, u, log)``.

    Parameters
    ----------
    name : str
    step : casadi.Function
        ``(z[nz], meas[nm], ref[nr], p[np]) -> (z_next[nz], u[nu], log[nl])``; called once per
        control period ``dt`` at its start (see the module docstring for the timing).  ``u`` is
        applied immediately and held (ZOH) until the next call.  ``p`` are the controller's
        run-time parameters (a step without ``p`` is accepted and gets an empty one).
    z0 : array_like, shape (nz,)
        Initial controller state (stored as a read-only float array).
    dt : float
        Control period (s), e.g. 0.5e-3 for the 2 kHz MRAC, 0.5 for the STR.
    state_names : tuple of str
        Names of the ``nz`` controller states.
    log_names : tuple of str
        Names of the ``nl`` log entries, ``'<axis>.<quantity>'`` by convention (``'pitch.y_m'``,
        ``'pitch.theta1'``, ``'roll.d_hat'``) so that divergence reports name the axis.
    measure : casadi.Function or None
        ``(x[nx], noise[nv]) -> meas[nm]``; default ``meas = x + noise`` (``nv = nm = nx``).
    reference_names : tuple of str, optional
        Names of the ``nr`` reference entries (default ``'ref[0]'``, ...).
    measurement_names : tuple of str, optional
        The sensor outputs ``meas`` consists of, picked by name from the plant side's sensor
        (:class:`Sensor`); empty = the whole sensor output (or ``measure``).
    parameter_names : tuple of str
        Names of the run-time parameters ``p`` (e.g. ``'pitch.K[0]'``).
    p0 : array_like (np,)
        Their default values.
    """

    name: str
    step: ca.Function
    z0: np.ndarray
    dt: float
    state_names: tuple[str, ...]
    log_names: tuple[str, ...]
    measure: ca.Function | None = None
    reference_names: tuple[str, ...] = ()
    measurement_names: tuple[str, ...] = ()
    parameter_names: tuple[str, ...] = ()
    p0: np.ndarray = ()

    def __post_init__(self):
        if not isinstance(self.name, str):
            raise TypeError(f"name: expected str, got {type(self.name).__name__}")
        object.__setattr__(self, "step", _with_parameters("step", self.step, 4, 3))
        nz, nm, nr, npar = (self.step.numel_in(i) for i in range(4))
        object.__setattr__(self, "parameter_names",
                           _names("parameter_names", self.parameter_names, npar))
        object.__setattr__(self, "p0", _parameter_values("p0", self.p0, npar))
        if self.measurement_names:
            object.__setattr__(self, "measurement_names",
                               _names("measurement_names", self.measurement_names, nm))
            if self.measure is not None:
                raise ValueError("measure: give either measure or measurement_names, not both")
        if self.step.numel_out(0) != nz:
            raise ValueError(f"step: z_next has {self.step.numel_out(0)} entries, expected "
                             f"nz = {nz}")
        try:
            z0 = np.array(self.z0, dtype=float).reshape(-1)
        except (TypeError, ValueError) as exc:
            raise TypeError(f"z0: expected an array of {nz} numbers") from exc
        if z0.size != nz:
            raise ValueError(f"z0: expected {nz} values, got {z0.size}")
        if not np.all(np.isfinite(z0)):
            raise ValueError("z0: must be finite")
        z0.setflags(write=False)
        object.__setattr__(self, "z0", z0)
        object.__setattr__(self, "dt", _real("dt", self.dt, positive=True))
        object.__setattr__(self, "state_names", _names("state_names", self.state_names, nz))
        object.__setattr__(self, "log_names",
                           _names("log_names", self.log_names, self.step.numel_out(2)))
        if self.reference_names in ((), None):
            ref_names = tuple(f"ref[{i}]" for i in range(nr))
        else:
            ref_names = _names("reference_names", self.reference_names, nr)
        object.__setattr__(self, "reference_names", ref_names)
        if self.measure is not None:
            _check_function("measure", self.measure, 2, 1)
            if self.measure.numel_out(0) != nm:
                raise ValueError(f"measure: returns {self.measure.numel_out(0)} values, step "
                                 f"expects meas of size {nm}")

    @property
    def nz(self) -> int:
        """Number of controller states."""
        return len(self.state_names)

    @property
    def nm(self) -> int:
        """Size of the measurement input ``meas`` of ``step``."""
        return self.step.numel_in(1)

    @property
    def nr(self) -> int:
        """Size of the reference input ``ref`` of ``step``."""
        return self.step.numel_in(2)

    @property
    def nu(self) -> int:
        """Size of the control output ``u`` of ``step``."""
        return self.step.numel_out(1)

    @property
    def nl(self) -> int:
        """Number of log entries."""
        return len(self.log_names)

    @property
    def np(self) -> int:
        """Number of run-time parameters."""
        return len(self.parameter_names)


def rk4_step(rhs: ca.Function, x, u, d, dt, *, n_sub: int = 1, p=None):
    """One fixed step of the classical Runge-Kutta method with ``u`` and ``d`` held.

    ``n_sub`` sub-steps of ``h = dt / n_sub``:
    ``x <- x + h/6 (k1 + 2 k2 + 2 k3 + k4)`` with ``k1 = f(x)``, ``k2 = f(x + h/2 k1)``,
    ``k3 = f(x + h/2 k2)``, ``k4 = f(x + h k3)`` (local error O(h^5), global O(h^4)).

    Parameters
    ----------
    rhs : casadi.Function
        ``(x, u, d) -> xdot`` or ``(x, u, d, p) -> xdot``.
    x, u, d : casadi SX/MX/DM or array_like
        Symbolic arguments give a symbolic expression (to build Functions), numeric ones a DM.
    p : optional
        Run-time parameters, passed as the fourth argument when ``rhs`` takes one.
    dt : float
        Step length (s), > 0.
    n_sub : int, keyword-only
        Number of RK4 sub-steps (>= 1).
    """
    if not isinstance(rhs, ca.Function):
        raise TypeError(f"rhs: expected a casadi.Function, got {type(rhs).__name__}")
    dt = _real("dt", dt, positive=True)
    n_sub = _integer("n_sub", n_sub)
    h = dt / n_sub
    extra = () if rhs.n_in() == 3 else ((ca.DM(0, 1) if p is None else p),)
    for _ in range(n_sub):
        k1 = rhs(x, u, d, *extra)
        k2 = rhs(x + (h / 2) * k1, u, d, *extra)
        k3 = rhs(x + (h / 2) * k2, u, d, *extra)
        k4 = rhs(x + h * k3, u, d, *extra)
        x = x + (h / 6) * (k1 + 2 * k2 + 2 * k3 + k4)
    return x


def rk4_function(rhs: ca.Function, dt, *, n_sub: int = 1, name: str = "rk4") -> ca.Function:
    """:func:`rk4_step` as a ``casadi.Function`` ``(x, u, d[, p]) -> x_next`` (SX when possible).

    The ``p`` input is there when ``rhs`` takes one.
    """
    if not (isinstance(rhs, ca.Function) and rhs.n_in() == 4):
        _check_function("rhs", rhs, 3, 1)
    with_p = rhs.n_in() == 4
    last = None
    for sym in (ca.SX, ca.MX):
        try:
            x = sym.sym("x", rhs.numel_in(0))
            u = sym.sym("u", rhs.numel_in(1))
            d = sym.sym("d", rhs.numel_in(2))
            pp = sym.sym("p", rhs.numel_in(3) if with_p else 0)
            x_next = rk4_step(rhs, x, u, d, dt, n_sub=n_sub, p=pp)
            args, names = ([x, u, d, pp], ["x", "u", "d", "p"]) if with_p else \
                ([x, u, d], ["x", "u", "d"])
            return ca.Function(name, args, [ca.densify(x_next)], names, ["x_next"])
        except (RuntimeError, NotImplementedError) as exc:  # rhs not SX-evaluable
            last = exc
    raise last  # pragma: no cover


# --------------------------------------------------------------------------------------------
# closed loop
# --------------------------------------------------------------------------------------------

@dataclass(frozen=True, eq=False)
class ClosedLoop:
    """Plant, sensor, actuator and controller composed into one CasADi function per period.

    Attributes
    ----------
    plant, controller : Plant, Controller
    sensor : Sensor
        Plant-side measurement (default :func:`identity_sensor`).
    actuator : Actuator or None
        Plant-side actuator (None = the command is applied as it is).
    plant_dt : float
        Plant integration step (s); ``controller.dt = steps_per_period * plant_dt``.
    n_sub : int
        RK4 sub-steps per plant step.
    steps_per_period : int
        ``M``.
    period_function : casadi.Function
        ``F(s, w[nw x M], p) -> (s_next, y[n_out x M])`` with ``s = [z; xa; xs; x]`` (controller
        state, actuator state, sensor state, plant state), ``w`` rows ``[ref (nr); d (nd);
        noise (nv)]``, one column per plant step of the period, ``p = [p_plant; p_controller]`` the run-time
        parameters, and ``y`` rows ``[x (before the step); u_applied; log; u_cmd]``.
    output_names : tuple of str
        Row names of ``y``: plant states, applied inputs, controller log entries, commands
        (``'<input>.cmd'``).
    input_row_names : tuple of str
        Row names of ``w``.
    parameter_names : tuple of str
        Names of ``p``: the plant's, then the controller's.
    p0 : ndarray
        Default ``p`` (the plant's and the controller's ``p0``).
    jit : bool
        Whether ``period_function`` was compiled with CasADi's JIT.
    """

    plant: Plant
    controller: Controller
    plant_dt: float
    n_sub: int
    steps_per_period: int
    period_function: ca.Function
    output_names: tuple[str, ...]
    input_row_names: tuple[str, ...]
    sensor: Sensor | None = None
    actuator: Actuator | None = None
    parameter_names: tuple[str, ...] = ()
    p0: np.ndarray = ()
    jit: bool = False
    _chunks: dict = field(default_factory=dict, init=False, repr=False, compare=False)

    @property
    def na(self) -> int:
        """Number of actuator states."""
        return 0 if self.actuator is None else self.actuator.na

    @property
    def ns(self) -> int:
        """Number of sensor states."""
        return 0 if self.sensor is None else self.sensor.ns

    @property
    def n_state(self) -> int:
        """Size of the closed-loop state ``s = [z; xa; xs; x]``."""
        return self.controller.nz + self.na + self.ns + self.plant.nx

    @property
    def n_noise(self) -> int:
        """Size ``nv`` of the measurement noise."""
        m = self.controller.measure
        if m is not None:
            return m.numel_in(1)
        return self.sensor.n_noise if self.sensor is not None else self.plant.nx

    @property
    def n_w(self) -> int:
        """Number of rows of the period input ``w`` (``nr + nd + nv``)."""
        return len(self.input_row_names)

    @property
    def n_out(self) -> int:
        """Number of rows of the period output ``y``."""
        return len(self.output_names)

    @property
    def n_p(self) -> int:
        """Number of run-time parameters."""
        return len(self.parameter_names)

    def parameters(self, values=None) -> np.ndarray:
        """The run-time parameter vector: ``p0`` updated with ``values``.

        Parameters
        ----------
        values : array_like (n_p,) or dict name -> float, optional
            A whole vector, or some entries by name (``{'inertia[0]': 0.06, 'pitch.K[0]': 3}``).

        Raises
        ------
        ValueError, TypeError
            Wrong size, unknown name (the message lists the names), non-finite value.
        """
        if values is None:
            return self.p0
        if isinstance(values, Mapping):
            out = np.array(self.p0, dtype=float)
            for key, v in values.items():
                if key not in self.parameter_names:
                    raise ValueError(f"p: unknown parameter {key!r}; known: "
                                     f"{', '.join(self.parameter_names)}")
                out[self.parameter_names.index(key)] = _real(f"p[{key!r}]", v)
            out.setflags(write=False)
            return out
        return _parameter_values("p", values, self.n_p)

    def chunk_function(self, n_periods: int, *, engine: str = "sx") -> ca.Function:
        """The loop advanced by ``n_periods`` control periods in one call (built once, cached).

        Parameters
        ----------
        n_periods : int
            Control periods ``K`` per call.
        engine : {'sx', 'compiled'}, keyword-only
            ``'sx'``: ``period_function.mapaccum`` over ``K`` periods, evaluated by CasADi's
            virtual machine, ``C(s0, W[nw x K M], P[np x K]) -> (S[ns x K], Y[n_out x K M])``
            (``S`` the state after each period).  ``'compiled'``: the same periods in C
            (:func:`sim.compiled.compiled_chunk`: generated, compiled and cached on disk),
            ``C(s0, W[nw x K M], p[np], lim[n_out]) -> (s_end[ns], Y[n_out x K M], status[2])``
            with every output row checked against ``|y| <= lim`` in the loop.

        Raises
        ------
        sim.compiled.CompileError
            ``engine='compiled'`` without a working C compiler.
        """
        n_periods = _integer("n_periods", n_periods)
        if engine == "compiled":
            key = ("compiled", n_periods)
            fn = self._chunks.get(key)
            if fn is None:
                from sim.compiled import compiled_chunk

                fn = self._chunks[key] = compiled_chunk(self, n_periods)[0]
            return fn
        if engine != "sx":
            raise ValueError(f"engine: expected 'sx' or 'compiled', got {engine!r}")
        fn = self._chunks.get(n_periods)
        if fn is None:
            fn = self._chunks[n_periods] = _sx_chunk(self.period_function, n_periods,
                                                     expand=not self.jit)
        return fn


#: Periods per expanded SX block of the SX engine's chunks, and the ``base`` (iterations per
#: nesting level) of the ``mapaccum`` over the blocks (see :func:`_sx_chunk`).
_SX_BLOCK, _SX_BASE = 10, 20


def _sx_chunk(F: ca.Function, n: int, *, expand: bool = True) -> ca.Function:
    """``F.mapaccum`` over ``n`` periods, arranged for CasADi's virtual machine.

    An SX period function is expanded into one SX function of ``k`` periods (``k`` the
    largest divisor of ``n`` up to :data:`_SX_BLOCK`), iterated by a ``mapaccum`` of ``n / k``
    calls nested :data:`_SX_BASE` per level: fewer call nodes and fewer copies between the
    levels of ``mapaccum``'s tower of loops (20-40 % faster for the MRAC loops, and faster to
    build).  The operations, and so the results, are those of ``F.mapaccum(n)`` bit for bit;
    an MX (or JIT-compiled) ``F`` is iterated as it is.
    """
    name = f"{F.name()}_x{n}"
    k = max((d for d in range(2, min(_SX_BLOCK, n) + 1) if n % d == 0), default=1)
    if not expand or k == 1 or not F.is_a("SXFunction"):
        return F.mapaccum(name, n)
    block = F.mapaccum(name if k == n else f"{F.name()}_b{k}", k).expand()
    return block if k == n else block.mapaccum(name, n // k, 1, {"base": _SX_BASE})


def _identifier(text: str) -> str:
    """A C identifier derived from ``text`` (CasADi function names end up in generated code)."""
    out = re.sub(r"[^0-9A-Za-z_]", "_", text)
    return out if out[:1].isalpha() else f"f_{out}"


def _jit_options() -> dict:
    import tempfile
    return {"jit": True, "compiler": "shell", "jit_temp_suffix": True,
            "jit_options": {"flags": ["-O2"], "directory": tempfile.gettempdir(),
                            "verbose": False}}


def _measurement(plant: Plant, controller: Controller, sensor: Sensor | None,
                 actuator: Actuator | None = None):
    """``(fn(x, noise, xs, xa, p_plant) -> (meas, xs_next), nv, sensor)`` for the controller.

    The names a controller may pick are the sensor's outputs, then the actuator's reports
    (:attr:`Actuator.report_names`, read from the actuator state ``xa``).
    """
    nx, nm = plant.nx, controller.nm
    if controller.measure is not None:
        if sensor is not None:
            raise ValueError("sensor: the controller brings its own measure; give one or the "
                             "other")
        if controller.measure.numel_in(0) != nx:
            raise ValueError(f"controller: measure expects x of size "
                             f"{controller.measure.numel_in(0)}, plant has {nx} states")
        m = controller.measure
        return (lambda x, v, xs, xa, pp: (m(x, v), xs)), m.numel_in(1), None
    sensor = identity_sensor(plant) if sensor is None else sensor
    if not isinstance(sensor, Sensor):
        raise TypeError(f"sensor: expected a Sensor, got {type(sensor).__name__}")
    if sensor.measure.numel_in(0) != nx or sensor.measure.numel_in(3) != plant.np:
        raise ValueError(f"sensor: expects x of size {sensor.measure.numel_in(0)} and "
                         f"{sensor.measure.numel_in(3)} plant parameters; plant "
                         f"'{plant.name}' has {nx} states and {plant.np} parameters")
    names = sensor.measurement_names
    report = None if actuator is None else actuator.report
    if report is not None:
        names = names + actuator.report_names
    if controller.measurement_names:
        missing = [n for n in controller.measurement_names if n not in names]
        if missing:
            raise ValueError(f"controller: measurements {missing} are not provided by sensor "
                             f"'{sensor.name}' (it measures {', '.join(names)})")
        idx = [names.index(n) for n in controller.measurement_names]

        def pick(x, v, xs, xa, pp):
            y, xs_next = sensor.measure(x, v, xs, pp)
            if report is not None:
                y = ca.vertcat(y, report(xa, pp))
            return y[idx], xs_next
        return pick, sensor.n_noise, sensor
    if len(sensor.measurement_names) != nm:
        raise ValueError(f"controller: measures {nm} values but the plant has {nx} states; "
                         f"give controller.measurement_names (sensor '{sensor.name}' measures "
                         f"{len(sensor.measurement_names)} values)")
    return (lambda x, v, xs, xa, pp: tuple(sensor.measure(x, v, xs, pp))), sensor.n_noise, \
        sensor


#: Suffix of the measurement names of the applied inputs (``'tau_x.applied'``).
APPLIED_SUFFIX = ".applied"


def applied_input_actuator(plant: Plant) -> Actuator:
    """The pass-through actuator of a torque-driven plant that reports what it applied.

    ``u_applied = u_cmd`` (no mixing, limits or delay); its state is the input applied over the
    last plant step, reported as ``'<input>.applied'`` (e.g. ``'tau_x.applied'``), so a law that
    reads the applied input sees exactly its previous command on the paper's plants.
    :func:`build_closed_loop` adds it when a controller asks for these names and no actuator is
    given.
    """
    u = ca.SX.sym("u_cmd", plant.nu)
    xa = ca.SX.sym("xa", plant.nu)
    pp = ca.SX.sym("p", plant.np)
    step = ca.Function("applied_input", [u, xa, pp], [u, u], ["u_cmd", "xa", "p"],
                       ["u", "xa_next"])
    report = ca.Function("applied_report", [xa, pp], [xa], ["xa", "p"], ["applied"])
    return Actuator("applied_input", step, xa0=np.zeros(plant.nu),
                    state_names=tuple(f"{n}.last_applied" for n in plant.input_names),
                    command_names=tuple(f"{n}.cmd" for n in plant.input_names), report=report,
                    report_names=tuple(f"{n}{APPLIED_SUFFIX}" for n in plant.input_names))


def build_closed_loop(plant: Plant, controller: Controller, *, plant_dt, n_sub: int = 1,
                      sensor: Sensor | None = None, actuator: Actuator | None = None,
                      jit: bool = False) -> ClosedLoop:
    """Compose ``plant`` (with its sensor and actuator) and ``controller`` into a loop.

    Parameters
    ----------
    plant : Plant
    controller : Controller
        Its ``u`` must have ``plant.nu`` entries (or the actuator's command size); its
        measurement is picked from the sensor by ``controller.measurement_names`` (all of the
        sensor's outputs when empty).
    plant_dt : float, keyword-only
        Plant integration step (s); ``controller.dt / plant_dt`` must be a positive integer
        ``M`` (relative tolerance 1e-9).  ``M = 1``: MRAC at 2 kHz; STR: ``dt = 0.5``,
        ``plant_dt = 1e-3`` -> ``M = 500`` (intersample ripple visible).
    n_sub : int, keyword-only
        RK4 sub-steps per plant step.
    sensor : Sensor, optional
        Plant-side measurement sampled once per period (default: every state plus noise).
    actuator : Actuator, optional
        Plant-side actuator advanced every plant step (default: none, ``u_applied = u_cmd``).
    jit : bool, keyword-only
        Compile the period function with CasADi's JIT (shell compiler, needs a C compiler).

    Raises
    ------
    ValueError
        ``plant_dt: ...`` when ``controller.dt / plant_dt`` is not an integer; size mismatches
        or measurement names the sensor does not provide.
    """
    if not isinstance(plant, Plant):
        raise TypeError(f"plant: expected a Plant, got {type(plant).__name__}")
    if not isinstance(controller, Controller):
        raise TypeError(f"controller: expected a Controller, got {type(controller).__name__}")
    if actuator is not None and not isinstance(actuator, Actuator):
        raise TypeError(f"actuator: expected an Actuator, got {type(actuator).__name__}")
    plant_dt = _real("plant_dt", plant_dt, positive=True)
    n_sub = _integer("n_sub", n_sub)
    ratio = controller.dt / plant_dt
    M = int(round(ratio))
    if M < 1 or abs(ratio - M) > 1e-9 * max(1.0, ratio):
        raise ValueError(f"plant_dt: controller.dt / plant_dt must be a positive integer, got "
                         f"{controller.dt!r} / {plant_dt!r} = {ratio!r}")
    if actuator is None and any(n.endswith(APPLIED_SUFFIX) for n in
                                controller.measurement_names):
        actuator = applied_input_actuator(plant)
    nx, nu, nd = plant.nx, plant.nu, plant.nd
    nz, nr = controller.nz, controller.nr
    n_pp, n_pc = plant.np, controller.np
    if actuator is None:
        if controller.nu != nu:
            raise ValueError(f"controller: step returns u with {controller.nu} entries, plant "
                             f"'{plant.name}' has {nu} inputs")
        na, cmd_names = 0, tuple(f"{n}.cmd" for n in plant.input_names)
    else:
        if actuator.step.numel_in(0) != controller.nu or actuator.step.numel_out(0) != nu:
            raise ValueError(f"actuator: maps {actuator.step.numel_in(0)} commands to "
                             f"{actuator.step.numel_out(0)} inputs; the controller gives "
                             f"{controller.nu} and plant '{plant.name}' takes {nu}")
        if actuator.step.numel_in(2) != n_pp:
            raise ValueError(f"actuator: expects {actuator.step.numel_in(2)} plant parameters, "
                             f"plant '{plant.name}' has {n_pp}")
        na, cmd_names = actuator.na, actuator.command_names
    measure, nv, sensor = _measurement(plant, controller, sensor, actuator)
    ns = 0 if sensor is None else sensor.ns
    output_names = plant.state_names + plant.input_names + controller.log_names + cmd_names
    if len(set(output_names)) != len(output_names):
        dup = sorted({n for n in output_names if output_names.count(n) > 1})
        raise ValueError(f"controller: log_names duplicate plant signal names {dup}")
    input_row_names = (controller.reference_names + plant.disturbance_names
                       + tuple(f"noise[{i}]" for i in range(nv)))
    opts = _jit_options() if jit else {}

    def build(sym, unroll):
        s = sym.sym("s", nz + na + ns + nx)
        W = sym.sym("w", nr + nd + nv, M)
        P = sym.sym("p", n_pp + n_pc)
        pp, pc = P[:n_pp], P[n_pp:]
        z, xa, xs, x = (s[:nz], s[nz:nz + na], s[nz + na:nz + na + ns], s[nz + na + ns:])
        w0 = W[:, 0]
        ref, noise = w0[:nr], w0[nr + nd:]
        meas, xs_next = measure(x, noise, xs, xa, pp)
        z_next, u_cmd, lg = controller.step(z, meas, ref, pc)
        if unroll:
            cols, xj, xaj = [], x, xa
            for j in range(M):
                uj = u_cmd
                if actuator is not None:
                    uj, xaj = actuator.step(u_cmd, xaj, pp)
                cols.append(ca.vertcat(xj, uj, lg, u_cmd))
                xj = rk4_step(plant.rhs, xj, uj, W[nr:nr + nd, j], plant_dt, n_sub=n_sub, p=pp)
            Y, x_end, xa_next = ca.horzcat(*cols), xj, xaj
        else:
            G = rk4_function(plant.rhs, plant_dt, n_sub=n_sub,
                             name=_identifier(f"{plant.name}_rk4"))
            if actuator is None:
                X = G.mapaccum("plant_steps", M)(x, ca.repmat(u_cmd, 1, M), W[nr:nr + nd, :],
                                                 ca.repmat(pp, 1, M))
                U, xa_next = ca.repmat(u_cmd, 1, M), xa
            else:
                xg, xag = ca.MX.sym("x", nx), ca.MX.sym("xa", na)
                ug, dg, pg = ca.MX.sym("u_cmd", controller.nu), ca.MX.sym("d", nd), \
                    ca.MX.sym("p", n_pp)
                ua, xa1 = actuator.step(ug, xag, pg)
                H = ca.Function(_identifier(f"{plant.name}_actuated_step"),
                                [xg, xag, ug, dg, pg], [G(xg, ua, dg, pg), xa1, ua])
                X, XA, U = H.mapaccum("plant_steps", M, 2)(
                    x, xa, ca.repmat(u_cmd, 1, M), W[nr:nr + nd, :], ca.repmat(pp, 1, M))
                xa_next = XA[:, M - 1]
            Xb = ca.horzcat(x, X[:, :M - 1]) if M > 1 else x
            Y = ca.vertcat(Xb, U, ca.repmat(lg, 1, M), ca.repmat(u_cmd, 1, M))
            x_end = X[:, M - 1]
        return ca.Function(_identifier(f"{controller.name}_{plant.name}_period"),
                           [s, W, P], [ca.densify(ca.vertcat(z_next, xa_next, xs_next, x_end)),
                                       ca.densify(Y)],
                           ["s", "w", "p"], ["s_next", "y"], opts)

    F = None
    if M <= _UNROLL_MAX:
        try:
            F = build(ca.SX, True)
        except (RuntimeError, NotImplementedError):  # pragma: no cover - not SX-evaluable
            F = None
    if F is None:
        F = build(ca.MX, False)
    p0 = np.concatenate([plant.p0, controller.p0])
    p0.setflags(write=False)
    return ClosedLoop(plant=plant, controller=controller, plant_dt=plant_dt, n_sub=n_sub,
                      steps_per_period=M, period_function=F, output_names=output_names,
                      input_row_names=input_row_names, sensor=sensor, actuator=actuator,
                      parameter_names=plant.parameter_names + controller.parameter_names,
                      p0=p0, jit=bool(jit))


# --------------------------------------------------------------------------------------------
# trajectory and simulate
# --------------------------------------------------------------------------------------------

def _readonly(a: np.ndarray) -> np.ndarray:
    a = np.ascontiguousarray(a)
    a.setflags(write=False)
    return a


@dataclass(frozen=True, eq=False)
class Trajectory:
    """Result of :func:`simulate`: one row per plant sample ``t_i = i plant_dt``, ``i = 0..N``.

    Attributes
    ----------
    t : ndarray (N+1,)
        Sample times (s), ``t[0] = 0``.
    x : ndarray (N+1, nx)
        Plant state at ``t_i`` (row 0 = ``x0``).
    u : ndarray (N+1, nu)
        Input held on ``[t_i, t_{i+1})`` (ZOH, right-continuous).
    log : ndarray (N+1, nl)
        Controller log of the control period containing ``t_i`` (held between samples).
    reference : ndarray (N+1, nr)
        Reference sequence at the plant rate (the controller samples it at period starts).
    disturbance : ndarray (N+1, nd)
        Disturbance sequence at the plant rate (held over each plant step).
    state_names, input_names, log_names, reference_names, disturbance_names : tuple of str
    plant_name, controller_name : str
    plant_dt, control_dt : float
        Plant step and control period (s).
    u_cmd : ndarray (N+1, nc)
        The controller's command of the period containing ``t_i`` (before the actuator; equal
        to ``u`` without one).
    command_names : tuple of str
    parameters : ndarray (n_p,)
        The run-time parameters of the run; ``parameter_names`` their names.
    """

    t: np.ndarray
    x: np.ndarray
    u: np.ndarray
    log: np.ndarray
    reference: np.ndarray
    disturbance: np.ndarray
    state_names: tuple[str, ...]
    input_names: tuple[str, ...]
    log_names: tuple[str, ...]
    reference_names: tuple[str, ...]
    disturbance_names: tuple[str, ...]
    plant_name: str
    controller_name: str
    plant_dt: float
    control_dt: float
    u_cmd: np.ndarray | None = None
    command_names: tuple[str, ...] = ()
    parameters: np.ndarray | None = None
    parameter_names: tuple[str, ...] = ()

    @property
    def names(self) -> tuple[str, ...]:
        """All signal names: states, inputs, log, reference, disturbance, commands."""
        return (self.state_names + self.input_names + self.log_names + self.reference_names
                + self.disturbance_names + tuple(self.command_names))

    def signal(self, name: str) -> np.ndarray:
        """Column of the signal ``name`` (searched in x, u, log, reference, disturbance, u_cmd)."""
        for names, data in ((self.state_names, self.x), (self.input_names, self.u),
                            (self.log_names, self.log), (self.reference_names, self.reference),
                            (self.disturbance_names, self.disturbance),
                            (tuple(self.command_names), self.u_cmd)):
            if name in names:
                return data[:, names.index(name)]
        raise KeyError(f"name: no signal {name!r}; known: {', '.join(self.names)}")


def _sequence(name: str, value, t: np.ndarray, width: int, *, default_zero: bool) -> np.ndarray:
    """Evaluate/validate an input sequence to shape (len(t), width)."""
    n = t.size
    if value is None:
        if default_zero:
            return np.zeros((n, width))
        raise TypeError(f"{name}: required")
    if callable(value):
        try:
            arr = value(t.copy())
        except Exception as exc:
            raise ValueError(f"{name}: calling it on the time grid (shape {t.shape}) failed: "
                             f"{exc}") from exc
        origin = f"{name}(t)"
    else:
        arr = value
        origin = name
    if isinstance(arr, (str, bytes)):
        raise TypeError(f"{name}: expected a callable or an array, got {type(arr).__name__}")
    try:
        arr = np.asarray(arr, dtype=float)
    except (TypeError, ValueError) as exc:
        raise TypeError(f"{name}: expected a callable or a numeric array, got "
                        f"{type(value).__name__}") from exc
    if arr.ndim == 0:
        arr = np.full((n, width), float(arr))
    elif arr.ndim == 1 and width == 1 and arr.shape[0] == n:
        arr = arr.reshape(n, 1)
    elif arr.ndim == 1 and arr.shape[0] == width and n != width:
        arr = np.broadcast_to(arr, (n, width))
    if arr.shape != (n, width):
        raise ValueError(f"{name}: {origin} must have shape ({n}, {width}) (one row per plant "
                         f"sample, N+1 = {n}), got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name}: must be finite")
    return arr


def _limit_vector(limits, loop: ClosedLoop):
    """Per-output-row bound (inf = only finiteness) from DEFAULT_LIMITS updated with limits."""
    if limits is not None and not isinstance(limits, Mapping):
        raise TypeError(f"limits: expected a dict name -> bound, got {type(limits).__name__}")
    p, c = loop.plant, loop.controller
    groups = (("x",) * p.nx + ("u",) * p.nu + ("log",) * c.nl
              + ("u",) * (len(loop.output_names) - p.nx - p.nu - c.nl))
    names = loop.output_names
    merged = dict(DEFAULT_LIMITS)
    user = dict(limits or {})
    for key, val in user.items():
        if not isinstance(key, str):
            raise TypeError(f"limits: keys must be str, got {key!r}")
        v = _real(f"limits[{key!r}]", val, positive=True, finite=False)
        if key not in ("x", "u", "log") and not any(
                n == key or n.startswith(key + ".") for n in names):
            raise ValueError(f"limits: key {key!r} matches no signal; use 'x', 'u', 'log', a "
                             f"signal name or a dotted prefix (signals: {', '.join(names)})")
        merged[key] = v
    lim = np.full(len(names), math.inf)
    for j, (n, g) in enumerate(zip(names, groups)):
        best, rank = None, -1
        for key, v in merged.items():
            if key == n:
                r = 10_000
            elif n.startswith(key + "."):
                r = 1 + len(key)
            elif key == g:
                r = 0
            else:
                continue
            if r > rank:
                best, rank = v, r
        if best is not None:
            lim[j] = best
    return lim, groups


def _axis_of_row(loop: ClosedLoop, j: int) -> str | None:
    p = loop.plant
    name = loop.output_names[j]
    if j < p.nx and p.state_axes is not None:
        return p.state_axes[j]
    if p.nx <= j < p.nx + p.nu and p.input_axes is not None:
        return p.input_axes[j - p.nx]
    return signal_axis(name)


#: ``engine='auto'`` compiles (:mod:`sim.compiled`) only runs of at least this many plant steps
#: (10 s at 2 kHz; the paper's 60 s runs have 120 000): a first build of a loop structure costs
#: about 0.2-1 s of C compilation (cached on disk afterwards), the SX engine about 2 us per
#: step, so shorter runs stay on SX unless the loop already holds its compiled chunk.
AUTO_MIN_STEPS = 20_000


def _first_offence(block: np.ndarray, lim_cmp: np.ndarray):
    """``(row, column)`` of the first entry of ``block`` with ``not |v| <= lim``, or None.

    Two column reductions (no temporaries of the block's size) decide; only a failing block is
    searched element by element.  NaN fails every comparison.
    """
    if block.size == 0:
        return None
    if np.all(block.max(axis=0) <= lim_cmp) and np.all(-block.min(axis=0) <= lim_cmp):
        return None
    bad = ~(np.abs(block) <= lim_cmp)
    i, j = (int(a[0]) for a in np.nonzero(bad))
    return i, j


class _Runner:
    """Evaluate one chunk function on NumPy buffers (no DM conversion, no per-step objects).

    ``engine='sx'``: the ``mapaccum`` chunk (``P`` repeated per period), checked afterwards with
    :func:`_first_offence`; ``engine='compiled'``: the compiled chunk, checked in C as written
    (``status``).  ``run(s, W, Y)`` writes the outputs into ``Y`` (C-order ``(K M, n_out)``)
    and returns the state after the chunk; ``offence(n_rows)`` the first offending
    ``(row, column)`` among the first ``n_rows`` rows of the last call, or None.
    """

    def __init__(self, fn: ca.Function, n_periods: int, n_state: int, p: np.ndarray, *,
                 engine: str = "sx", lim_cmp: np.ndarray | None = None):
        self.fn, self.engine = fn, engine
        p = np.asarray(p, dtype=float).reshape(1, -1)
        self.lim = None if lim_cmp is None else np.ascontiguousarray(lim_cmp, dtype=float)
        self.Y = None
        if engine == "compiled":
            self.S = np.zeros((1, n_state))
            self.P = np.ascontiguousarray(p)
            self.status = np.full(2, -1.0)
            if self.lim is None:
                self.lim = np.full(fn.numel_in(3), np.finfo(float).max)
        else:
            self.S = np.zeros((n_periods, n_state))  # col-major (ns x K) == C-order (K x ns)
            self.P = np.ascontiguousarray(np.repeat(p, n_periods, axis=0))
        try:
            self.buf, self.trig = fn.buffer()
        except (AttributeError, NotImplementedError, RuntimeError):  # pragma: no cover
            self.buf = None

    def __call__(self, s: np.ndarray, W: np.ndarray, Y: np.ndarray) -> np.ndarray:
        self.Y = Y
        s = np.ascontiguousarray(s, dtype=float)
        if self.buf is not None:
            b = self.buf
            b.set_arg(0, memoryview(s))
            b.set_arg(1, memoryview(W))
            b.set_arg(2, memoryview(self.P))
            b.set_res(0, memoryview(self.S))
            b.set_res(1, memoryview(Y))
            if self.engine == "compiled":
                b.set_arg(3, memoryview(self.lim))
                b.set_res(2, memoryview(self.status))
            self.trig()
            if b.ret() != 0:  # pragma: no cover
                raise RuntimeError(f"casadi evaluation of {self.fn.name()} failed")
        elif self.engine == "compiled":  # pragma: no cover - old CasADi
            S, Yd, st = self.fn(s, W.T, self.P.T, self.lim)
            self.S[...] = np.asarray(S).T
            Y[...] = np.asarray(Yd).T
            self.status[...] = np.asarray(st).ravel()
        else:  # pragma: no cover - old CasADi
            S, Yd = self.fn(s, W.T, self.P.T)
            self.S[...] = np.asarray(S).T
            Y[...] = np.asarray(Yd).T
        return self.S[-1].copy()

    def offence(self, n_rows: int):
        if self.engine == "compiled":
            i = int(self.status[0])
            return (i, int(self.status[1])) if 0 <= i < n_rows else None
        return _first_offence(self.Y[:n_rows], self.lim)


def _vector(name, value, size):
    """A finite float vector of ``size`` entries (``(1, size)`` and ``(size, 1)`` accepted)."""
    if value is None:
        raise TypeError(f"{name}: required")
    try:
        v = np.array(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise TypeError(f"{name}: expected {size} numbers") from exc
    if v.ndim > 1 and v.size == size:
        v = v.reshape(-1)
    if v.shape != (size,):
        raise ValueError(f"{name}: expected {size} values, got shape {v.shape}")
    if not np.all(np.isfinite(v)):
        raise ValueError(f"{name}: must be finite")
    return v


def _step_count(loop: ClosedLoop, duration) -> int:
    """``N = duration / plant_dt`` (a positive integer, relative tolerance 1e-9;
    :func:`sim.signals.step_count`)."""
    from sim.signals import step_count

    return step_count(duration, loop.plant_dt)


def _initial_state(loop: ClosedLoop, x0, z0=None, xa0=None, xs0=None, *, where: str = ""
                   ) -> np.ndarray:
    """The closed-loop state ``s = [z; xa; xs; x]`` at ``t = 0`` (defaults from the loop).

    ``where`` is appended to the argument names in messages (``'x0[3]'`` for a batch run).
    """
    c = loop.controller
    x0 = _vector(f"x0{where}", x0, loop.plant.nx)
    z0 = c.z0 if z0 is None else _vector(f"z0{where}", z0, c.nz)
    xa0 = (np.zeros(0) if loop.actuator is None else loop.actuator.xa0) if xa0 is None else \
        _vector(f"xa0{where}", xa0, loop.na)
    xs0 = (np.zeros(0) if loop.sensor is None else loop.sensor.xs0) if xs0 is None else \
        _vector(f"xs0{where}", xs0, loop.ns)
    return np.concatenate([z0, xa0, xs0, x0])


def _chunk_periods(loop: ClosedLoop, chunk_periods) -> int:
    if chunk_periods is None:
        return max(1, -(-DEFAULT_CHUNK_STEPS // loop.steps_per_period))
    return _integer("chunk_periods", chunk_periods)


def _choose_engine(loop: ClosedLoop, engine, steps: int, n_periods: int) -> str:
    """``'sx'`` or ``'compiled'`` for ``engine`` and a run of ``steps`` plant steps."""
    from sim.compiled import resolve_engine

    if engine == "auto" and steps < AUTO_MIN_STEPS and \
            ("compiled", n_periods) not in loop._chunks:
        return resolve_engine("sx")
    return resolve_engine(engine)


def _compiled_or_sx(loop: ClosedLoop, engine: str, chosen: str, n_periods: int):
    """The compiled chunk function, or None (SX) when ``'auto'`` cannot build it."""
    if chosen != "compiled":
        return None
    from sim.compiled import CompileError, _notice

    try:
        return loop.chunk_function(n_periods, engine="compiled")
    except (CompileError, RuntimeError, NotImplementedError) as exc:
        if engine == "compiled":
            if isinstance(exc, CompileError):
                raise
            raise CompileError(f"engine: the loop cannot be compiled: {exc}") from exc
        _notice("build", f"hover-adaptive: compiled engine unavailable ("
                         f"{' '.join(str(exc).split())[:200]}); simulating with the SX engine")
        return None


def _record_rows(n: int, every: int) -> np.ndarray | None:
    """Rows kept by ``record_every`` (None = all): every ``every``-th sample and the last, the
    rule of the trajectory files (:func:`sim.trajectory_files._decimation` at a rate of one row
    per ``every`` plant steps)."""
    if every == 1:
        return None
    from sim.trajectory_files import _decimation

    return _decimation(n, 1.0, 1.0 / every)


def simulate(loop: ClosedLoop, *, x0, duration, reference, disturbance=None, noise=None,
             z0=None, xa0=None, xs0=None, p=None, chunk_periods: int | None = None,
             limits=None, engine: str = "auto", record_every: int = 1) -> Trajectory:
    """Simulate a :class:`ClosedLoop` from ``x0`` over ``[0, duration]``.

    Parameters
    ----------
    loop : ClosedLoop
    x0 : array_like (nx,)
        Initial plant state.
    duration : float
        Simulated time (s), > 0, an integer multiple ``N plant_dt`` (relative tol. 1e-9).
    reference : callable or array_like
        ``reference(t)`` evaluated once on the time grid ``t`` (shape (N+1,)), or an array, of
        shape (N+1, nr) ((N+1,) when nr = 1; a scalar or an (nr,) vector = constant).
    disturbance, noise : callable, array_like or None
        Same conventions with widths ``nd`` and ``nv`` (noise entering ``controller.measure``);
        ``None`` = zeros.
    z0 : array_like (nz,), optional
        Controller initial state (default ``loop.controller.z0``).
    xa0 : array_like (na,), optional
        Actuator initial state (default ``loop.actuator.xa0``).
    xs0 : array_like (ns,), optional
        Sensor initial state (default ``loop.sensor.xs0``).
    p : array_like (n_p,) or dict, optional
        Run-time parameters (plant's then controller's, :attr:`ClosedLoop.parameter_names`):
        a whole vector or ``{name: value}`` overrides of ``loop.p0``.  One built loop serves
        every value.
    chunk_periods : int, optional
        Control periods per chunk (default: about DEFAULT_CHUNK_STEPS plant steps).  Results
        do not depend on it.
    limits : dict, optional
        Divergence bounds ``|value| <= limit`` merged over :data:`DEFAULT_LIMITS`.  Keys:
        ``'x'``, ``'u'``, ``'log'`` (whole group), a signal name (``'tau_x'``), or a dotted
        prefix (``'pitch'`` bounds ``'pitch.theta1'``, ...); most specific key wins; ``inf``
        removes a bound.  Non-finite values are always divergence.
    engine : {'auto', 'sx', 'compiled'}
        ``'sx'``: CasADi's virtual machine evaluates the ``mapaccum`` chunks; ``'compiled'``:
        the chunk loop in C, built once per loop structure and cached on disk
        (:mod:`sim.compiled`; agrees with ``'sx'`` to rounding, 6-8x faster); no C
        compiler: a one-line :class:`sim.compiled.CompilerNotice` and ``'sx'``.  ``'auto'``
        (default): ``'compiled'`` for runs of at least :data:`AUTO_MIN_STEPS` plant steps or
        when the loop already holds its compiled chunk, else ``'sx'``.
    record_every : int
        Keep every ``record_every``-th sample (rows ``0, k, 2k, ...`` and always the last, as
        the trajectory files decimate); divergence is still checked on every sample.  Default
        1 (every plant step).

    Returns
    -------
    Trajectory
        With ``record_every > 1`` its arrays hold the kept rows only (``t`` gives their times).

    Raises
    ------
    DivergenceError
        At the end of the first chunk containing an offending sample, naming the first offending
        time, signal and axis (the simulation stops there).
    ValueError, TypeError
        Bad arguments; the message starts with the argument name.
    sim.compiled.CompileError
        ``engine='compiled'`` and the compiler fails on the generated code.
    """
    if not isinstance(loop, ClosedLoop):
        raise TypeError(f"loop: expected a ClosedLoop (see build_closed_loop), got "
                        f"{type(loop).__name__}")
    pv, c = p, loop.controller
    p = loop.plant
    M, dt = loop.steps_per_period, loop.plant_dt
    N = _step_count(loop, duration)
    t = np.arange(N + 1) * dt
    s = _initial_state(loop, x0, z0, xa0, xs0)
    pvec = loop.parameters(pv)
    R = _sequence("reference", reference, t, c.nr, default_zero=c.nr == 0)
    D = _sequence("disturbance", disturbance, t, p.nd, default_zero=True)
    V = _sequence("noise", noise, t, loop.n_noise, default_zero=True)
    K = _chunk_periods(loop, chunk_periods)
    lim, groups = _limit_vector(limits, loop)
    lim_cmp = np.where(np.isfinite(lim), lim, np.finfo(float).max)
    every = _integer("record_every", record_every)
    fn_c = _compiled_or_sx(loop, engine, _choose_engine(loop, engine, N, K), K)

    P = N // M + 1                      # periods needed to reach sample N (row N included)
    if fn_c is not None:                # one compiled chunk length: pad the last chunk
        P = -(-P // K) * K
    rows = P * M
    # the period inputs [ref; d; noise] of one chunk, filled per chunk (cache-resident, no full
    # copy of the sequences); omitted sequences stay zero; rows beyond the horizon repeat
    # sample N (their outputs are discarded)
    Wc = np.zeros((K * M, loop.n_w))
    nr, nd = R.shape[1], D.shape[1]
    sources = [(slice(0, nr), R)] + ([(slice(nr, nr + nd), D)] if disturbance is not None
                                     else []) + \
        ([(slice(nr + nd, loop.n_w), V)] if noise is not None else [])
    keep = _record_rows(N + 1, every)
    if keep is None:
        Y = np.empty((rows, loop.n_out))
    else:
        Y = np.empty((keep.size, loop.n_out))
        Yc = np.empty((K * M, loop.n_out))  # one chunk, reused
    runners: dict[int, _Runner] = {}
    period = 0
    while period < P:
        k = K if fn_c is not None else min(K, P - period)
        run = runners.get(k)
        if run is None:
            run = runners[k] = _Runner(fn_c if fn_c is not None else loop.chunk_function(k), k,
                                       loop.n_state, pvec, lim_cmp=lim_cmp,
                                       engine="sx" if fn_c is None else "compiled")
        r0, r1 = period * M, (period + k) * M
        r1c = min(r1, N + 1)
        Wk = Wc[:r1 - r0]
        for cols, seq in sources:
            Wk[:r1c - r0, cols] = seq[r0:r1c]
            Wk[r1c - r0:, cols] = seq[N]
        out = Y[r0:r1] if keep is None else Yc[:r1 - r0]
        s = run(s, Wk, out)
        bad = run.offence(r1c - r0)
        if bad is not None:
            i, j = bad
            raise DivergenceError(time=t[r0 + i], signal=loop.output_names[j],
                                  axis=_axis_of_row(loop, j), value=out[i, j],
                                  limit=lim[j], group=groups[j])
        if keep is not None:
            a, b = np.searchsorted(keep, (r0, r1c))
            Y[a:b] = out[keep[a:b] - r0]
        period += k

    if keep is None:
        Y = Y[:N + 1]
    else:
        t, R, D = t[keep], R[keep], D[keep]
    Y.setflags(write=False)             # x, u, log are read-only column views of one block
    nx, nu, nl = p.nx, p.nu, c.nl
    return Trajectory(
        t=_readonly(t), x=Y[:, :nx], u=Y[:, nx:nx + nu], log=Y[:, nx + nu:nx + nu + nl],
        reference=_readonly(R), disturbance=_readonly(D),
        state_names=p.state_names, input_names=p.input_names, log_names=c.log_names,
        reference_names=c.reference_names, disturbance_names=p.disturbance_names,
        plant_name=p.name, controller_name=c.name, plant_dt=dt, control_dt=c.dt,
        u_cmd=Y[:, nx + nu + nl:], command_names=loop.output_names[nx + nu + nl:],
        parameters=pvec, parameter_names=loop.parameter_names,
    )
