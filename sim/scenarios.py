"""The paper's Section V simulations as named scenarios returning a :class:`SimResult`.

Each scenario pairs a controller of :mod:`sim.controllers` with a plant of :mod:`sim.plants`,
drives all three axes with the square wave of Section V (``reference.amplitude_deg``,
``reference.period_s``, starting high) and runs for ``simulation.duration_s`` (60 s) unless told
otherwise.  Plants use Table I's inertias, except the proportional scenario, whose gains are
designed on ``proportional.design_inertia`` and applied to a plant with
``proportional.plant_inertia`` (Section V-A, NOTES item 3).  ``mrac_dr`` adds the Section V-E
torque step (``mrac_dr.disturbance``: 1 N m on pitch at 30 s).

Built closed loops (CasADi functions and their ``mapaccum`` chunks) are cached per
``(scenario, parameter set, plant)`` within the process, so repeated runs only evaluate.

Units: radians, rad/s, N m inside every array; degrees only in reports and figures.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache
from typing import Callable, Mapping

import numpy as np

from design.parameters import AXES, ParameterSet, load_parameters
from sim import controllers, signals
from sim.controllers import ControllerSpec, controller_spec
from sim.engine import ClosedLoop, Controller, Trajectory, build_closed_loop, simulate
from sim.plants import PLANT_KINDS, make_plant

__all__ = [
    "Scenario",
    "SCENARIOS",
    "SimResult",
    "run_scenario",
    "scenario_loop",
    "scenario_inputs",
]


@dataclass(frozen=True)
class Scenario:
    """One Section V simulation.

    Attributes
    ----------
    name : str
        Scenario id (key of :data:`SCENARIOS`).
    description : str
        One-line description, citing the paper's sections (and tables).
    figures : tuple of int
        Paper figure numbers it reproduces.
    plant : str
        Default plant, ``'nonlinear'`` or ``'linear'``.
    controller : str
        Controller kind (:data:`sim.controllers.CONTROLLER_KINDS`); :attr:`builder` is the
        matching builder function of :mod:`sim.controllers`.
    """

    name: str
    description: str
    figures: tuple[int, ...]
    plant: str
    controller: str

    def build(self, params: ParameterSet) -> ControllerSpec:
        """The controller (with true values and plant step) for ``params``.

        Parameters
        ----------
        params : ParameterSet
            Parameter set the controller is designed from.

        Returns
        -------
        sim.controllers.ControllerSpec
            The built controller, its true values per axis (pitch, roll, yaw) and its plant step.
        """
        return controller_spec(self.controller, params)

    @property
    def builder(self) -> Callable[[ParameterSet], Controller]:
        """The controller builder of :mod:`sim.controllers` (e.g. :func:`~sim.controllers.istr`).

        Returns
        -------
        callable
            ``ParameterSet -> sim.engine.Controller``.
        """
        return getattr(controllers, self.controller)


#: The six scenarios of Section V.
SCENARIOS: Mapping[str, Scenario] = {
    s.name: s for s in (
        Scenario("proportional",
                 "Proportional state feedback (Sec. IV-A, V-A): gains from PO/Ts on the nominal "
                 "inertias, nonlinear plant with the mismatched inertias.",
                 tuple(range(4, 13)), "nonlinear", "proportional"),
        Scenario("istr_linear",
                 "Indirect STR (Sec. IV-B, V-B): RLS + MDPP at h = 0.5 s on the linearized "
                 "plant (Table I), integrated at 1 ms between samples.",
                 (13, 14, 15), "linear", "istr"),
        Scenario("istr_nonlinear",
                 "Indirect STR (Sec. V-B, last paragraph) on the nonlinear plant (Table I).",
                 (13, 14, 15), "nonlinear", "istr"),
        Scenario("mrac_fsf",
                 "MRAC with full state feedback (Sec. IV-C, V-C, Table II) at 2 kHz on the "
                 "nonlinear plant.",
                 (16, 17, 18, 19), "nonlinear", "mrac_fsf"),
        Scenario("mrac_of",
                 "MRAC with output feedback and augmented error (Sec. IV-D, V-D, Table III) at "
                 "2 kHz on the nonlinear plant.",
                 (20, 21, 22, 23), "nonlinear", "mrac_of"),
        Scenario("mrac_dr",
                 "MRAC with disturbance rejection and a 45 Hz input low-pass (Sec. IV-E, V-E, "
                 "Table IV): 1 N m step on the pitch torque at 30 s, nonlinear plant.",
                 (24, 25, 26, 27, 28), "nonlinear", "mrac_dr"),
    )
}


@dataclass(frozen=True, eq=False)
class SimResult:
    """Result of :func:`run_scenario` (one row per plant sample, radians inside).

    Attributes
    ----------
    scenario : str
        Scenario id.
    plant : str
        ``'nonlinear'`` or ``'linear'``.
    t : ndarray (N,)
        Times (s).
    x : ndarray (N, 6)
        Plant state (Eq. 7 order; rad, rad/s).
    y : ndarray (N, 3)
        Angles ``[pitch, roll, yaw]`` (rad) = ``x[:, [0, 2, 4]]``.
    y_m : ndarray (N, 3)
        Reference-model output (proportional: ``u_c``; STR: discrete model output held between
        samples; MRAC: continuous reference model, sampled at 2 kHz).
    u_c : ndarray (N, 3)
        Command (rad).
    u : ndarray (N, 3)
        Torque applied by the controller (after the low-pass, before the disturbance), N m,
        held on ``[t_i, t_{i+1})``.
    d : ndarray (N, 3)
        Disturbance torque (N m).
    e : ndarray (N, 3)
        ``y - y_m``.
    estimates : dict of str -> ndarray (N, 3)
        Every other per-axis controller log (``'inertia_hat'``, STR ``'a1', 'a2', 'b0', 'b1',
        'eps'``, MRAC ``'theta1'...``, OF ``'b0_hat'``, DR ``'d_hat'``, ...).
    true_values : dict of str -> tuple of 3 floats
        True value per axis where one exists (same keys as ``estimates``).
    sample_mask : ndarray (N,) bool
        Controller sampling instants.
    dt_plant, dt_control : float
        Plant step and control period (s).
    params_source : str
        ``ParameterSet.source``.

    Notes
    -----
    Every ``(N, 3)`` array has one column per axis in the order pitch, roll, yaw.  Angles are
    in radians, rates in rad/s, torques in N m (degrees only in reports and figures).  The
    error is ``e = y - y_m`` (output minus reference-model output), recomputed at the plant
    rate.
    """

    scenario: str
    plant: str
    t: np.ndarray
    x: np.ndarray
    y: np.ndarray
    y_m: np.ndarray
    u_c: np.ndarray
    u: np.ndarray
    d: np.ndarray
    e: np.ndarray
    estimates: Mapping[str, np.ndarray]
    true_values: Mapping[str, tuple[float, float, float]]
    sample_mask: np.ndarray
    dt_plant: float
    dt_control: float
    params_source: str


def _scenario(name) -> Scenario:
    if not isinstance(name, str) or name not in SCENARIOS:
        raise ValueError(f"name: unknown scenario {name!r}; known: {', '.join(SCENARIOS)}")
    return SCENARIOS[name]


def _plant_kind(scn: Scenario, plant) -> str:
    kind = scn.plant if plant is None else plant
    if kind not in PLANT_KINDS:
        raise ValueError(f"plant: must be one of {', '.join(map(repr, PLANT_KINDS))}, got "
                         f"{plant!r}")
    return kind


def _plant_inertia(scn: Scenario, params: ParameterSet):
    if scn.controller == "proportional":
        return params.proportional.plant_inertia
    return params.plant.inertia


@lru_cache(maxsize=32)
def _loop(name: str, params: ParameterSet, plant: str) -> tuple[ClosedLoop, ControllerSpec]:
    scn = SCENARIOS[name]
    spec = scn.build(params)
    loop = build_closed_loop(make_plant(plant, _plant_inertia(scn, params)), spec.controller,
                             plant_dt=spec.plant_dt)
    return loop, spec


def scenario_loop(name: str, params: ParameterSet | None = None, *,
                  plant: str | None = None) -> tuple[ClosedLoop, ControllerSpec]:
    """The (cached) closed loop and controller spec of scenario ``name``.

    Parameters
    ----------
    name : str
        A key of :data:`SCENARIOS`.
    params : ParameterSet, optional
        Default: the paper's set (:func:`design.parameters.load_parameters`).
    plant : {'nonlinear', 'linear'}, optional
        Override the scenario's default plant.

    Returns
    -------
    tuple of (sim.engine.ClosedLoop, sim.controllers.ControllerSpec)
        Cached per ``(scenario, parameter set, plant)`` within the process.

    Raises
    ------
    TypeError
        When ``params`` is not a :class:`~design.parameters.ParameterSet`.
    ValueError
        When ``name`` is not a known scenario or ``plant`` not a known plant kind.
    """
    params = load_parameters() if params is None else params
    if not isinstance(params, ParameterSet):
        raise TypeError(f"params: expected a ParameterSet, got {type(params).__name__}")
    scn = _scenario(name)
    return _loop(scn.name, params, _plant_kind(scn, plant))


def scenario_inputs(name: str, params: ParameterSet, t: np.ndarray) -> dict:
    """Reference ``(N, 3)``, disturbance ``(N, 3)``, noise ``(N, 6)`` and limits of a scenario.

    Parameters
    ----------
    name : str
        A key of :data:`SCENARIOS`.
    params : ParameterSet
        Parameter set the inputs are read from.
    t : ndarray (N,)
        Times (s).

    Returns
    -------
    dict
        ``{'reference', 'disturbance', 'noise', 'limits'}``:

        * reference: ``square_wave(amplitude_deg, period_s, start_high)`` in rad on all three
          axes.
        * disturbance: zero, except ``mrac_dr``: ``mrac_dr.disturbance`` (torque step on one
          axis, N m).
        * noise: white Gaussian, ``simulation.noise_std_deg`` (rad after conversion) on every
          measured state, seeded with ``simulation.seed``; None when the standard deviation
          is 0.
        * limits: ``simulation.max_angle_deg`` (converted to rad) on the three angles
          (``'phi'``, ``'theta'``, ``'psi'``), ``simulation.max_torque_nm`` on the torques
          (``'u'``).

    Raises
    ------
    ValueError
        When ``name`` is not a known scenario.

    Notes
    -----
    Per-axis columns in the order pitch, roll, yaw.  The parameter set holds degrees; every
    returned array is in radians (angles) or N m (torques).
    """
    scn = _scenario(name)
    ref = params.reference
    wave = signals.square_wave(t, amplitude=math.radians(ref.amplitude_deg),
                               period=ref.period_s, start_high=ref.start_high)
    reference = np.repeat(np.asarray(wave, dtype=float).reshape(-1, 1), 3, axis=1)
    if scn.controller == "mrac_dr":
        dist = params.mrac_dr.disturbance
        value = [dist.torque_nm if a == dist.axis else 0.0 for a in AXES]
        disturbance = signals.step(t, t0=dist.time_s, value=value)
    else:
        disturbance = np.zeros((t.size, 3))
    sim = params.simulation
    if sim.noise_std_deg > 0:
        rng = np.random.default_rng(sim.seed)
        noise = rng.normal(0.0, math.radians(sim.noise_std_deg), size=(t.size, 6))
    else:
        noise = None
    max_angle = math.radians(sim.max_angle_deg)
    limits = {"phi": max_angle, "theta": max_angle, "psi": max_angle,
              "u": sim.max_torque_nm}
    return {"reference": reference, "disturbance": disturbance, "noise": noise,
            "limits": limits}


def _result(name, kind, params, traj: Trajectory, spec: ControllerSpec, M: int) -> SimResult:
    logs = {n: traj.log[:, j] for j, n in enumerate(traj.log_names)}
    signals_per_axis: dict[str, list] = {}
    for n in traj.log_names:
        axis, _, sig = n.partition(".")
        if axis in AXES:
            signals_per_axis.setdefault(sig, [None, None, None])[AXES.index(axis)] = logs[n]
    stacked = {k: np.column_stack(v) for k, v in signals_per_axis.items()
               if all(c is not None for c in v)}
    y = traj.x[:, [0, 2, 4]]
    y_m = stacked.pop("y_m")
    stacked.pop("e", None)  # e is recomputed at the plant rate below
    true_values = {k: tuple(v) for k, v in spec.true_values.items() if k in stacked}
    mask = np.zeros(traj.t.size, dtype=bool)
    mask[::M] = True
    return SimResult(
        scenario=name, plant=kind, t=traj.t, x=traj.x, y=y, y_m=y_m, u_c=traj.reference,
        u=traj.u, d=traj.disturbance, e=y - y_m, estimates=stacked, true_values=true_values,
        sample_mask=mask, dt_plant=traj.plant_dt, dt_control=traj.control_dt,
        params_source=params.source)


def run_scenario(name: str, params: ParameterSet | None = None, *, duration: float | None = None,
                 plant: str | None = None) -> SimResult:
    """Run a Section V scenario.

    Parameters
    ----------
    name : str
        A key of :data:`SCENARIOS`: 'proportional', 'istr_linear', 'istr_nonlinear',
        'mrac_fsf', 'mrac_of', 'mrac_dr'.
    params : ParameterSet, optional
        Default: the paper's set (:func:`design.parameters.load_parameters`).
    duration : float, optional
        Simulated time (s); default ``simulation.duration_s``.  Must be a multiple of the plant
        step.
    plant : {'nonlinear', 'linear'}, optional
        Override the scenario's default plant.

    Returns
    -------
    SimResult

    Raises
    ------
    sim.engine.DivergenceError
        When an angle exceeds ``simulation.max_angle_deg``, a torque ``simulation.max_torque_nm``
        or any value becomes non-finite (message: time, signal, axis).
    TypeError
        When ``params`` is not a :class:`~design.parameters.ParameterSet`.
    ValueError
        When ``name`` or ``plant`` is unknown, or ``duration`` is not a positive multiple of
        the plant step.

    Notes
    -----
    Initial state ``simulation.initial_state_deg`` is converted to radians; the result is in
    radians, rad/s and N m, per-axis order pitch, roll, yaw, with ``e = y - y_m``.
    """
    params = load_parameters() if params is None else params
    loop, spec = scenario_loop(name, params, plant=plant)
    kind = _plant_kind(SCENARIOS[name], plant)
    duration = params.simulation.duration_s if duration is None else duration
    n = signals.step_count(duration, loop.plant_dt)
    t = np.arange(n + 1) * loop.plant_dt
    inputs = scenario_inputs(name, params, t)
    x0 = [math.radians(v) for v in params.simulation.initial_state_deg]
    traj = simulate(loop, x0=x0, duration=duration, reference=inputs["reference"],
                    disturbance=inputs["disturbance"], noise=inputs["noise"],
                    limits=inputs["limits"])
    return _result(name, kind, params, traj, spec, loop.steps_per_period)
