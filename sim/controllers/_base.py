"""The controller protocol: per-axis discrete steps, one sampling adapter, one assembler.

Every controller of :data:`design.registry.CONTROLLERS` has a module ``sim.controllers.<name>``
with

* ``axis_law(d, **options)`` -> an :class:`AxisStep` (a discrete law, e.g. the STR) or an
  :class:`AxisLaw` (a continuous-time law, sampled by :func:`sampled_step`), where ``d`` is the
  axis's numeric design (:mod:`design.designs.<name>`) whose run-time numbers are CasADi
  symbols;
* ``OPTIONS``: ``{option: default}`` of the structural law options it accepts;
* ``MEASUREMENTS``: per-axis measurement kinds it reads (``'angle'``, ``'rate'``);
  optionally ``reads_applied(d)``: whether the design also reads ``'applied'`` (the input the
  actuator reports it applied, for the saturation protections);
* ``FIGURES``: its figure catalogue ``((kind, axes), ...)``;
* optionally ``TUNABLE``: ``{design field: Tunable}``, the adaptation gains ``hover-design
  tune`` may tune, and ``INITIAL_ESTIMATE``: the :class:`InitialEstimate` that Monte Carlo
  perturbs (an adaptive law's initial guess); a module without them has neither.

:func:`build_controller` turns a :class:`design.designs.Design` into one engine
:class:`~sim.engine.Controller` for the three decoupled axes (pitch, roll, yaw; paper phi/I_x,
theta/I_y, psi/I_z), whose run-time parameters are the design's numbers, so one built loop
serves any design of the same structure.  Logs and states are named ``'<axis>.<signal>'``.
"""

from __future__ import annotations

import numbers
from dataclasses import dataclass
from typing import Callable

import casadi as ca
import numpy as np

from design.registry import law_module
from design.schema import AXES
from sim.engine import Controller, rk4_step

__all__ = [
    "AxisStep",
    "AxisLaw",
    "Tunable",
    "InitialEstimate",
    "MEASUREMENT_NAMES",
    "sampled_step",
    "measurement_kinds",
    "build_controller",
    "initial_state",
    "check_options",
    "control_period",
    "vcat",
    "split",
]

#: Sensor output names of each axis's measurement kinds (the hover state of Eq. 7).
#: ``'applied'`` is the torque the actuator reports it applied over the last plant step
#: (:func:`sim.plants.rig.rig_actuator`; on the paper's plants the previous command,
#: :func:`sim.engine.applied_input_actuator`), ``'deficit'`` what the amplifier's clip took
#: off that step's command (0 on the paper's plants); read by the saturation-aware laws.
MEASUREMENT_NAMES = {
    "pitch": {"angle": "phi", "rate": "phi_dot", "applied": "tau_x.applied",
              "deficit": "tau_x.deficit"},
    "roll": {"angle": "theta", "rate": "theta_dot", "applied": "tau_y.applied",
             "deficit": "tau_y.deficit"},
    "yaw": {"angle": "psi", "rate": "psi_dot", "applied": "tau_z.applied",
            "deficit": "tau_z.deficit"},
}


@dataclass(frozen=True)
class Tunable:
    """A design field ``hover-design tune`` may tune (:mod:`sim.studies.tune`).

    Attributes
    ----------
    key : str
        Where the parameter file keeps it, ``'section.key'`` (e.g. ``'mrac_fsf.gamma'``).
    tie : bool
        One tuned value for all the field's entries (``Gamma = gamma I_3``, Eq. 43); the file
        holds that value per axis.
    shared : bool
        One value for all axes (the file's key is a scalar, e.g. ``istr.forgetting``).
    bounds : (float, float) or None
        None: a positive gain, tuned in log scale between the factors ``--bounds`` on its
        start; else absolute bounds, tuned linearly (the RLS forgetting factor: 0.5 to 1).
    """

    key: str
    tie: bool = False
    shared: bool = False
    bounds: tuple[float, float] | None = None


@dataclass(frozen=True)
class InitialEstimate:
    """An adaptive law's initial estimate, as Monte Carlo perturbs it (:mod:`sim.studies.draws`).

    Attributes
    ----------
    key : str
        Where the parameter file keeps it, ``'section.key'`` (``'mrac_fsf.initial_inertia'``).
    powers : int or tuple of int
        How it scales with a factor ``f`` on the axis inertia: each entry times ``f**power``
        (1: an inertia guess; per entry of a row, e.g. the STR's ``theta0 = [a1, a2, b0, b1]``
        has ``(0, 0, -1, -1)``: ``b0, b1`` scale as ``h^2 / I``, Eq. 60-62).
    """

    key: str
    powers: int | tuple[int, ...] = 1

    def perturbed(self, base, factor) -> tuple:
        """``base`` (one value or row per axis) with the axes' factors applied."""
        def scale(v, power, f):
            return float(v) if power == 0 else float(v * f ** power) if power > 0 else \
                float(v / f ** -power)

        if isinstance(self.powers, int):
            return tuple(scale(b, self.powers, f) for b, f in zip(base, factor))
        return tuple(tuple(scale(v, pw, f) for v, pw in zip(row, self.powers, strict=True))
                     for row, f in zip(base, factor))


def vcat(items) -> ca.SX:
    """Column of scalars (numbers allowed); an empty list gives a 0 x 1 SX."""
    items = list(items)
    if not items:
        return ca.SX(0, 1)
    return ca.vertcat(*[ca.SX(v) if isinstance(v, numbers.Number) else v for v in items])


def split(v) -> list:
    """The scalars of a column (empty list for an empty column)."""
    return [] if v.numel() == 0 else ca.vertsplit(v)


@dataclass(frozen=True, eq=False)
class AxisStep:
    """Discrete law of one axis: ``(z_next, u, logs) = step(z, meas, uc)`` once per period.

    Attributes
    ----------
    state_names : tuple of str
        Controller-state names without the axis prefix.
    step : callable
        ``step(z, meas, uc) -> (z_next, u, logs)``: ``z`` a list of scalars, ``meas`` a dict
        kind -> scalar (``'angle'``, ``'rate'``), ``uc`` the command; ``logs`` a dict name ->
        scalar (names without the axis prefix).
    """

    state_names: tuple[str, ...]
    step: Callable


@dataclass(frozen=True, eq=False)
class AxisLaw:
    """Continuous-time law of one axis: ``z' = rhs(z, meas, uc, u)``, ``u = output(z, meas, uc)``.

    ``logs(z, meas, uc) -> dict`` as for :class:`AxisStep`.  Run through :func:`sampled_step`.
    """

    state_names: tuple[str, ...]
    rhs: Callable
    output: Callable
    logs: Callable


def sampled_step(law: AxisLaw, dt: float, *, name: str = "axis") -> AxisStep:
    """Sample a continuous law: ``u`` computed at the period start and held, one RK4 step.

    At ``t_k``: ``u_k = output(z_k, meas_k, uc_k)`` (applied and held over the period),
    ``z_{k+1} = RK4(rhs(., meas_k, uc_k, u_k), z_k, dt)``; logs at ``(z_k, meas_k, uc_k)``.
    The rhs's free symbols (the design's run-time numbers) pass through the RK4 stages.
    """
    nz = len(law.state_names)

    def step(z, meas, uc):
        u = law.output(z, meas, uc)
        if not nz:
            return [], u, law.logs(z, meas, uc)
        kinds = sorted(meas)
        zs = ca.SX.sym("zs", nz)
        w = ca.SX.sym("w", len(kinds) + 2)
        mm = {k: w[j] for j, k in enumerate(kinds)}
        zdot = ca.densify(vcat(law.rhs(split(zs), mm, w[len(kinds)], w[len(kinds) + 1])))
        # the design's symbols stay free in zdot: they become the rhs's parameter input
        own = ca.vertcat(zs, w)
        free = [v for v in ca.symvar(zdot) if not ca.depends_on(v, own)]
        pf = vcat(free)
        f = ca.Function("axis_rhs", [zs, w, ca.SX(0, 1), pf], [zdot])
        wv = vcat([meas[k] for k in kinds] + [uc, u])
        z_next = split(rk4_step(f, vcat(z), wv, ca.SX(0, 1), dt, p=pf))
        return z_next, u, law.logs(z, meas, uc)

    return AxisStep(law.state_names, step)


def _axis_step(module, d, options) -> AxisStep:
    law = module.axis_law(d, **options)
    if isinstance(law, AxisLaw):
        return sampled_step(law, d.dt)
    return law


def check_options(module, options: dict) -> dict:
    """``options`` merged over ``module.OPTIONS``.

    Raises
    ------
    TypeError
        An unknown option name, or a value not of its default's type (``adapt='yes'``).
    """
    allowed = dict(getattr(module, "OPTIONS", {}))
    bad = sorted(set(options) - set(allowed))
    if bad:
        raise TypeError(f"options: {module.__name__.rsplit('.', 1)[-1]!r} takes "
                        f"{tuple(allowed) or 'no options'}, got {bad}")
    for key, value in options.items():
        kind = type(allowed[key])
        if not isinstance(value, kind):
            raise TypeError(f"{key}: expected {kind.__name__}, got {type(value).__name__}")
    allowed.update(options)
    return allowed


def measurement_kinds(module, design) -> tuple[str, ...]:
    """The per-axis measurement kinds the law of ``design`` reads: ``module.MEASUREMENTS``,
    plus ``'applied'`` and ``'deficit'`` when ``module.reads_applied(axis_design)`` says its
    saturation protection needs the applied input."""
    kinds = tuple(module.MEASUREMENTS)
    reads = getattr(module, "reads_applied", None)
    if reads is not None and reads(design.axes[0]) and "applied" not in kinds:
        kinds += ("applied", "deficit")
    return kinds


def control_period(design) -> float:
    """The design's control period (s)."""
    a = design.axes[0]
    return a.dt if hasattr(a, "dt") else a.h


def build_controller(design, *, name: str | None = None, **options) -> Controller:
    """One engine :class:`~sim.engine.Controller` for the three axes of ``design``.

    Parameters
    ----------
    design : design.designs.Design
        Numeric design; its run-time numbers become the controller's parameters
        (``parameter_names`` = :meth:`Design.parameter_names`, ``p0`` = :meth:`Design.vector`).
    name : str, optional
        Controller name (default the design's controller).
    **options
        Structural law options of the controller module (``OPTIONS``), e.g. ``adapt=False``.

    Returns
    -------
    sim.engine.Controller
        ``step(z, meas, ref, p)``; ``meas`` picked by name from the sensor
        (:data:`MEASUREMENT_NAMES`), ``ref = u_c`` (rad), ``u`` the torques (N m); ``z0`` the
        design's initial state with the plant at rest (:func:`initial_state` at ``x0 = 0``; a
        run from another state passes its own).
    """
    module = law_module(design.controller)
    options = check_options(module, options)
    names = design.parameter_names()
    psym = ca.SX.sym("p", len(names))
    lookup = {n: psym[j] for j, n in enumerate(names)}
    kinds = measurement_kinds(module, design)
    meas_names = tuple(MEASUREMENT_NAMES[a][k] for a in AXES for k in kinds)
    meas = ca.SX.sym("meas", len(meas_names))
    ref = ca.SX.sym("ref", len(AXES))
    steps = [_axis_step(module, a.symbolic(lambda n, ax=a.axis: lookup[f"{ax}.{n}"]), options)
             for a in design.axes]
    nzs = [len(s.state_names) for s in steps]
    z = ca.SX.sym("z", sum(nzs))
    z_next, u, logs, log_names = [], [], [], []
    off = 0
    for i, (axis, st) in enumerate(zip(AXES, steps, strict=True)):
        zi = split(z[off:off + nzs[i]])
        off += nzs[i]
        mi = {k: meas[i * len(kinds) + j] for j, k in enumerate(kinds)}
        zn, ui, lg = st.step(zi, mi, ref[i])
        z_next += list(zn)
        u.append(ui)
        for key, val in lg.items():
            log_names.append(f"{axis}.{key}")
            logs.append(val)
    cname = name or design.controller
    step = ca.Function(f"{cname}_step", [z, meas, ref, psym],
                       [ca.densify(vcat(z_next)), ca.densify(vcat(u)), ca.densify(vcat(logs))],
                       ["z", "meas", "ref", "p"], ["z_next", "u", "log"])
    return Controller(name=cname, step=step, z0=initial_state(design, np.zeros(2 * len(AXES))),
                      dt=control_period(design),
                      state_names=tuple(f"{a}.{n}" for a, s in zip(AXES, steps, strict=True)
                                        for n in s.state_names),
                      log_names=tuple(log_names), reference_names=tuple(f"{a}.u_c" for a in AXES),
                      measurement_names=meas_names, parameter_names=names, p0=design.vector())


def initial_state(design, x0) -> np.ndarray:
    """Controller initial state of ``design`` for the plant's initial state ``x0`` (Eq. 7 order).

    Each law module's ``initial_state(d, angle, rate)`` gives one axis's state.
    """
    module = law_module(design.controller)
    x0 = np.asarray(x0, dtype=float).reshape(-1)
    out = []
    for i, a in enumerate(design.axes):
        out += list(module.initial_state(a, float(x0[2 * i]), float(x0[2 * i + 1])))
    return np.array(out, dtype=float)
