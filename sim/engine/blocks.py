"""The blocks of a closed loop and their named ports: plant, sensor, actuator, controller.

Each block is a frozen record around CasADi functions with declared sizes and names (paper
Eq. 7-9 for the plants, the discrete laws of Section IV for the controllers); the loop that
wires them is :mod:`sim.engine.loop`, the run is :mod:`sim.engine.run`.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from design.schema import AXES as _AXES

from sim._checks import real as _real

__all__ = ["AXES", "Plant", "Sensor", "Actuator", "identity_sensor", "Controller", "signal_axis"]

#: Axis names (:data:`design.schema.AXES`).  Paper naming: phi = pitch (I_x), theta = roll
#: (I_y), psi = yaw (I_z).
AXES = _AXES

# Paper symbol names (derive/symbols.py) -> axis.
_NAME_AXIS = {
    "phi": "pitch", "phi_dot": "pitch", "tau_x": "pitch", "tau_wx": "pitch",
    "theta": "roll", "theta_dot": "roll", "tau_y": "roll", "tau_wy": "roll",
    "psi": "yaw", "psi_dot": "yaw", "tau_z": "yaw", "tau_wz": "yaw",
}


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
        (:func:`sim.plants.rig.rig_actuator`).  Controllers read it like a sensor output, by name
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
