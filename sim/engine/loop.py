"""The closed loop: plant, sensor, actuator and controller as one CasADi function per period.

See :mod:`sim.engine` for the timing convention (zero-order hold, RK4 sub-steps).
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from typing import Mapping

import casadi as ca
import numpy as np

from sim._checks import integer as _integer
from sim._checks import real as _real
from sim.engine.blocks import (Actuator, Controller, Plant, Sensor, _parameter_values,
                               identity_sensor)
from sim.engine.integrate import rk4_function, rk4_step

__all__ = ["ClosedLoop", "build_closed_loop", "APPLIED_SUFFIX", "DEFICIT_SUFFIX",
           "applied_input_actuator"]

#: Above this many plant steps per control period the period function is built in MX around an
#: inner ``mapaccum`` of the plant step (instead of unrolling every step in SX).
_UNROLL_MAX = 32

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
            (:func:`sim.engine.compiled.compiled_chunk`: generated, compiled and cached on disk),
            ``C(s0, W[nw x K M], p[np], lim[n_out]) -> (s_end[ns], Y[n_out x K M], status[2])``
            with every output row checked against ``|y| <= lim`` in the loop.

        Raises
        ------
        sim.engine.compiled.CompileError
            ``engine='compiled'`` without a working C compiler.
        """
        n_periods = _integer("n_periods", n_periods)
        if engine == "compiled":
            key = ("compiled", n_periods)
            fn = self._chunks.get(key)
            if fn is None:
                from sim.engine.compiled import compiled_chunk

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


#: Suffix of the measurement names of the applied inputs (``'tau_x.applied'``) and of the
#: saturation deficits (``'tau_x.deficit'``: what the actuator's limits took off, 0 here).
APPLIED_SUFFIX = ".applied"
DEFICIT_SUFFIX = ".deficit"


def applied_input_actuator(plant: Plant) -> Actuator:
    """The pass-through actuator of a torque-driven plant that reports what it applied.

    ``u_applied = u_cmd`` (no mixing, limits or delay); its state is the input applied over the
    last plant step, reported as ``'<input>.applied'`` (e.g. ``'tau_x.applied'``), so a law that
    reads the applied input sees exactly its previous command on the paper's plants; the
    saturation deficits ``'<input>.deficit'`` are 0.
    :func:`build_closed_loop` adds it when a controller asks for these names and no actuator is
    given.
    """
    u = ca.SX.sym("u_cmd", plant.nu)
    xa = ca.SX.sym("xa", plant.nu)
    pp = ca.SX.sym("p", plant.np)
    step = ca.Function("applied_input", [u, xa, pp], [u, u], ["u_cmd", "xa", "p"],
                       ["u", "xa_next"])
    report = ca.Function("applied_report", [xa, pp], [ca.vertcat(xa, ca.SX.zeros(plant.nu))],
                         ["xa", "p"], ["applied"])
    return Actuator("applied_input", step, xa0=np.zeros(plant.nu),
                    state_names=tuple(f"{n}.last_applied" for n in plant.input_names),
                    command_names=tuple(f"{n}.cmd" for n in plant.input_names), report=report,
                    report_names=tuple(f"{n}{APPLIED_SUFFIX}" for n in plant.input_names)
                    + tuple(f"{n}{DEFICIT_SUFFIX}" for n in plant.input_names))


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
    if actuator is None and any(n.endswith((APPLIED_SUFFIX, DEFICIT_SUFFIX)) for n in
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
