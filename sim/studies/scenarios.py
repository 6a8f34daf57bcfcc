"""Scenarios as data: the ``[scenario.<id>]`` tables of a parameter set, run by one function.

A scenario record (:class:`design.parameters.ScenarioParams`) names a controller, design
overrides, a plant and its inertias and step, a disturbance step, noise, duration and figures.
:func:`run_scenario` turns it into: a numeric design (:mod:`design.designs`), a closed loop
built once per *structure* (controller variant, plant kind, steps per period; cached), the
run-time parameter vector ``p = [plant inertias; design numbers]`` and the input sequences,
then simulates and returns a :class:`sim.output.results.SimResult`.  No code here branches on a
controller's name.

The paper's scenarios are those of ``design/params/paper.toml`` (:data:`SCENARIOS`); a user's
parameter file may add or change them.  The reference is the square wave of Section V
(``[reference]``) on all three axes.

Units: radians, rad/s, N m inside every array; degrees only in reports and figures.
"""

from __future__ import annotations

import math
from types import MappingProxyType
from typing import Mapping

import numpy as np

from design.suggest import unknown_name
from design.designs import Design, design_for
from design.parameters import AXES, ParameterSet, ScenarioParams, load_parameters
from design.registry import PLANT_KINDS, design_module
from sim.engine import signals
from sim.controllers import build_controller, initial_state
from sim.controllers._base import check_options, control_period
from sim.engine import ClosedLoop, build_closed_loop, simulate
from sim.plants import PlantSetup, plant_setup
from sim.output.results import SimResult, result_from_trajectory  # SimResult: re-exported

__all__ = [
    "SCENARIOS",
    "SimResult",
    "ScenarioRun",
    "scenario_names",
    "scenario_setup",
    "scenario_loop",
    "scenario_inputs",
    "scenario_disturbance",
    "run_scenario",
]

#: The paper's scenarios (``design/params/paper.toml``): id -> record.
SCENARIOS: Mapping[str, ScenarioParams] = MappingProxyType(dict(load_parameters().scenarios))


def scenario_names(params: ParameterSet | None = None, *, supplementary: bool = True
                   ) -> tuple[str, ...]:
    """Scenario ids of ``params`` (default the paper's), in file order."""
    params = load_parameters() if params is None else _check_params(params)
    return tuple(n for n, s in params.scenarios if supplementary or not s.supplementary)


def _check_params(params) -> ParameterSet:
    if not isinstance(params, ParameterSet):
        raise TypeError(f"params: expected a ParameterSet, got {type(params).__name__}")
    return params


class ScenarioRun:
    """Everything one scenario run needs, resolved from its record (see :func:`scenario_setup`).

    Attributes
    ----------
    name : str
    record : design.parameters.ScenarioParams
    params : design.parameters.ParameterSet
        The parameter set with the scenario's design overrides applied.
    design : design.designs.Design
    plant : str
        Plant kind.
    inertia : tuple of 3 floats
        Inertias of the simulated plant.
    plant_dt : float
    duration : float
    options : dict
        Law options.
    """

    def __init__(self, name, record, params, design, plant, inertia, plant_dt, duration,
                 options):
        self.name, self.record, self.params, self.design = name, record, params, design
        self.plant, self.inertia, self.plant_dt = plant, inertia, plant_dt
        self.duration, self.options = duration, options
        self._setup = None

    @property
    def setup(self) -> PlantSetup:
        """The plant with its sensor, actuator and run-time parameter values."""
        if self._setup is None:
            self._setup = plant_setup(self.plant, inertia=self.inertia, rig=self.params.rig,
                                      plant_dt=self.plant_dt,
                                      control_dt=control_period(self.design),
                                      reference_inertia=self.params.plant.inertia)
        return self._setup

    @property
    def p(self) -> np.ndarray:
        """Run-time parameters ``[plant parameters (inertias, rig values); design numbers]``."""
        return np.concatenate([np.asarray(self.setup.p, float),
                               np.asarray(self.design.vector())])

    def initial_states(self) -> dict:
        """``{'x0', 'z0', 'xs0'}`` at ``t = 0`` from ``simulation.initial_state_deg``: the plant
        state (motor states at the bias on the rig), the controller's initial state and the
        sensor's (None: its default), as :func:`sim.engine.simulate` takes them."""
        body = [math.radians(v) for v in self.params.simulation.initial_state_deg]
        x0 = self.setup.x0(body)
        return {"x0": x0, "z0": initial_state(self.design, body), "xs0": self.setup.xs0(x0)}

    def result(self, traj, loop: ClosedLoop) -> SimResult:
        """The :class:`SimResult` of a trajectory of this run (on the rig: ``u`` the motor
        torques per axis, ``voltages`` the applied voltages, the body state only in ``x``)."""
        result = result_from_trajectory(traj, scenario=self.name, plant=self.plant,
                                        true_values=self.true_values,
                                        steps_per_period=loop.steps_per_period,
                                        params_source=self.params.source)
        setup = self.setup
        if setup.kind != "rig":
            return result
        import dataclasses

        x, u = np.asarray(traj.x), np.asarray(traj.u)
        return dataclasses.replace(result, x=x[:, :6], u=setup.torques(x, u), voltages=u,
                                   voltage_limits=(setup.rig.v_min, setup.rig.v_max))

    @property
    def true_values(self) -> dict:
        """True values of the estimated quantities on the simulated plant."""
        return design_module(self.design.controller).true_values(self.design, self.inertia)


def scenario_setup(name: str, params: ParameterSet | None = None, *, plant: str | None = None,
                   design: Design | None = None, duration: float | None = None,
                   **options) -> ScenarioRun:
    """Resolve scenario ``name`` of ``params``: design, plant, step, duration, options.

    Parameters
    ----------
    name : str
        A scenario id of ``params`` (:func:`scenario_names`).
    params : ParameterSet, optional
        Default: the paper's set.
    plant : str, optional
        Override the record's plant kind (:data:`design.registry.PLANT_KINDS`).
    design : design.designs.Design, optional
        A numeric design to simulate instead of the one the parameter set gives (any source:
        formula, tuning, identification); it must be of the scenario's controller.
    duration : float, optional
        Simulated time (s); default the record's, else ``simulation.duration_s``.
    **options
        Law options of the controller (e.g. ``adapt=False``).
    """
    params = load_parameters() if params is None else _check_params(params)
    if not isinstance(name, str):
        raise TypeError(f"name: expected a scenario id (str), got {type(name).__name__}")
    if name not in params.scenario_names:
        raise ValueError(f"name: {unknown_name('scenario', name, params.scenario_names)}")
    rec = params.scenario(name)
    kind = rec.plant if plant is None else plant
    if kind not in PLANT_KINDS:
        raise ValueError(f"plant: must be one of {', '.join(map(repr, PLANT_KINDS))}, got "
                         f"{plant!r}")
    # on the rig, each section's ``on_rig`` keys (saturation protections), then the scenario's
    seen = params.for_plant(kind)
    sparams = seen.with_controller(rec.controller, **rec.design_overrides()) if rec.design \
        else seen
    if design is None:
        design = design_for(rec.controller, sparams)
    elif not isinstance(design, Design) or design.controller != rec.controller:
        raise TypeError(f"design: expected a design.designs.Design of {rec.controller!r}, got "
                        f"{getattr(design, 'controller', type(design).__name__)!r}")
    period = control_period(design)
    plant_dt = period if rec.plant_dt_s is None else rec.plant_dt_s
    inertia = rec.plant_inertia or params.plant.inertia
    given = duration is not None
    duration = (rec.duration_s or params.simulation.duration_s) if duration is None else duration
    _check_duration(duration, plant_dt, period, "duration" if given else
                    (f"scenario.{name}.duration_s" if rec.duration_s else "simulation.duration_s"))
    from design.registry import law_module

    opts = check_options(law_module(rec.controller), options)
    scenario_disturbance(name, params, plant=kind)      # refuse a step above authority now
    return ScenarioRun(name, rec, sparams, design, kind, tuple(inertia), plant_dt, duration, opts)


#: Largest trajectory record a run may allocate (bytes; about 64 float columns per sample).
MAX_RECORD_BYTES = 2_000_000_000


def _check_duration(duration, plant_dt: float, period: float, key: str) -> None:
    """Refuse durations shorter than a period or whose record would not fit, before allocating.

    Raises :class:`sim._checks.ArgumentError` (``duration: ...``, the keyword / ``--duration``)
    or :class:`design.parameters.ConfigError` (naming the parameter-file key).
    """
    from design.parameters import ConfigError
    from sim._checks import ArgumentError

    def fail(msg):
        return ArgumentError(msg) if key == "duration" else ConfigError([msg])

    if isinstance(duration, bool) or not isinstance(duration, (int, float)) or \
            not math.isfinite(duration) or duration <= 0:
        raise fail(f"{key}: must be a finite number of seconds > 0, got {duration!r}")
    if duration < max(2 * period, 3 * plant_dt):
        raise fail(f"{key}: must cover at least two control periods ({2 * period:g} s), got "
                   f"{duration:g}")
    rows = duration / plant_dt + 1
    if rows * 64 * 8 > MAX_RECORD_BYTES:
        raise fail(f"{key}: {duration:g} s at a plant step of {plant_dt:g} s is {rows:.3g} "
                   f"samples, more than a run records (at most {MAX_RECORD_BYTES / 512:.3g} "
                   f"samples); shorten it")


def _cached_loop(run: ScenarioRun) -> ClosedLoop:
    """The loop of ``run``'s structure, built once per process: the design's numbers and the
    inertias are run-time parameters, so every scenario of the same structure shares it."""
    options = tuple(sorted(run.options.items()))
    setup = run.setup
    key = (run.design.structure(), setup.structure, float(run.plant_dt), options)
    loop = _LOOPS.get(key)
    if loop is None:
        ctrl = build_controller(run.design, **dict(options))
        loop = _LOOPS[key] = build_closed_loop(setup.plant, ctrl, plant_dt=run.plant_dt,
                                               sensor=setup.sensor, actuator=setup.actuator)
    return loop


_LOOPS: dict = {}


def scenario_loop(name: str, params: ParameterSet | None = None, *, plant: str | None = None
                  ) -> tuple[ClosedLoop, ScenarioRun]:
    """The (cached) closed loop of scenario ``name`` and the resolved run.

    The loop is shared by every scenario of the same structure; pass the run's parameters
    (``ScenarioRun.p``) and initial states (``ScenarioRun.initial_states()``) to
    :func:`sim.engine.simulate`.
    """
    run = scenario_setup(name, params, plant=plant)
    return _cached_loop(run), run


def scenario_disturbance(name: str, params: ParameterSet, *, plant: str | None = None
                         ) -> tuple[str, float, float] | None:
    """The disturbance step of scenario ``name`` on ``plant``: ``(axis, torque_nm, time_s)``.

    On the paper's plants it is the record's ``torque_nm``; on the rig it is
    ``fraction_of_authority`` times the axis' torque authority from ``[rig]``
    (:func:`design.authority.rig_disturbance`), with the record's sign.  None without a
    disturbance.

    Raises
    ------
    design.parameters.ConfigError
        On the rig, a fraction above 1 (the step cannot be rejected: the message gives the
        arithmetic).
    """
    rec = params.scenario(name)
    dist = rec.disturbance
    if dist is None:
        return None
    kind = rec.plant if plant is None else plant
    if kind != "rig":
        return (dist.axis, float(dist.torque_nm), float(dist.time_s))
    from design.authority import AuthorityError, rig_disturbance
    from design.parameters import ConfigError

    try:
        from design.rig_model import rig_model

        got = rig_disturbance(params.rig, dist, key=f"scenario.{name}.disturbance",
                              model=rig_model(params))
    except AuthorityError as exc:
        raise ConfigError([str(exc)], source=params.source) from None
    return (got.axis, got.torque_nm, got.time_s)


def scenario_inputs(name: str, params: ParameterSet, t: np.ndarray, *, n_noise: int = 6,
                    plant: str | None = None) -> dict:
    """Reference ``(N, 3)``, disturbance ``(N, 3)``, noise ``(N, n_noise)`` and limits.

    ``n_noise`` is the loop's noise width (6 for the ideal sensor: every state; 3 for the rig's
    encoders: the angles).

    * reference: ``square_wave(amplitude_deg, period_s, start_high)`` (rad) on all three axes;
    * disturbance: the record's torque step on ``plant`` (default the record's;
      :func:`scenario_disturbance`: on the rig a fraction of the axis' authority), else zero
      (N m);
    * noise: white Gaussian, the record's ``noise_std_deg`` or ``simulation.noise_std_deg``
      (rad after conversion) on every measured state, seeded with ``simulation.seed``; None
      when the standard deviation is 0;
    * limits: ``simulation.max_angle_deg`` (rad) on the three angles, ``max_torque_nm`` on the
      torques.

    Per-axis columns in the order pitch, roll, yaw.
    """
    rec = params.scenario(name)
    ref = params.reference
    wave = signals.square_wave(t, amplitude=math.radians(ref.amplitude_deg),
                               period=ref.period_s, start_high=ref.start_high)
    reference = np.repeat(np.asarray(wave, dtype=float).reshape(-1, 1), 3, axis=1)
    step = scenario_disturbance(name, params, plant=plant)
    if step is not None:
        axis, torque, t0 = step
        value = [torque if a == axis else 0.0 for a in AXES]
        disturbance = signals.step(t, t0=t0, value=value)
    else:
        disturbance = np.zeros((t.size, 3))
    sim = params.simulation
    std = sim.noise_std_deg if rec.noise_std_deg is None else rec.noise_std_deg
    if std > 0:
        rng = np.random.default_rng(sim.seed)
        noise = rng.normal(0.0, math.radians(std), size=(t.size, int(n_noise)))
    else:
        noise = None
    max_angle = math.radians(sim.max_angle_deg)
    limits = {"phi": max_angle, "theta": max_angle, "psi": max_angle,
              "u": sim.max_torque_nm}
    return {"reference": reference, "disturbance": disturbance, "noise": noise,
            "limits": limits}


def run_scenario(name: str, params: ParameterSet | None = None, *, duration: float | None = None,
                 plant: str | None = None, design: Design | None = None,
                 engine: str = "auto", **options) -> SimResult:
    """Run a scenario of ``params`` (default: the paper's set).

    Parameters
    ----------
    name : str
        A scenario id (:func:`scenario_names`): 'proportional', 'istr_linear', 'istr_nonlinear',
        'mrac_fsf', 'mrac_of', 'mrac_dr', 'mrac_of_authors', 'proportional_linear', or one of
        the user's.
    params : ParameterSet, optional
    duration : float, optional
        Simulated time (s); a multiple of the plant step.
    plant : {'nonlinear', 'linear'}, optional
        Override the record's plant.
    design : design.designs.Design, optional
        Simulate this numeric design instead of the parameter set's (e.g. a changed Gamma).
    engine : {'auto', 'sx', 'compiled'}
        Simulation engine (:func:`sim.engine.simulate`; 'auto': compiled C for long runs when
        a C compiler exists).
    **options
        Law options (``adapt=False``).

    Returns
    -------
    SimResult

    Raises
    ------
    sim.engine.DivergenceError
        When an angle exceeds ``simulation.max_angle_deg``, a torque ``max_torque_nm`` or any
        value becomes non-finite (message: time, signal, axis).
    TypeError, ValueError
        Unknown scenario or plant, bad parameter set, design or duration.
    """
    run = scenario_setup(name, params, plant=plant, design=design, duration=duration, **options)
    loop = _cached_loop(run)
    n = signals.step_count(run.duration, loop.plant_dt)
    t = np.arange(n + 1) * loop.plant_dt
    inputs = scenario_inputs(name, run.params, t, n_noise=loop.n_noise, plant=run.plant)
    traj = simulate(loop, duration=run.duration, reference=inputs["reference"],
                    disturbance=inputs["disturbance"], noise=inputs["noise"],
                    limits=inputs["limits"], p=run.p, engine=engine, **run.initial_states())
    return run.result(traj, loop)
