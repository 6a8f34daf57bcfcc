"""Hover plants for the simulator: the nonlinear rigid body (Eq. 6), its linearization (Eq. 10)
and the voltage-driven rig (:mod:`sim.plants.rig`), each with its sensor and actuator slots.

Both are :class:`sim.engine.Plant` objects built from the emitted right-hand sides
:func:`generated.plant.nonlinear_rhs` and :func:`generated.plant.linear_rhs`, evaluated once on
CasADi SX symbols.  No model arithmetic is written here.

Conventions (paper Section III)
-------------------------------
* state ``x`` in the order of Eq. 7: ``[phi, phi_dot, theta, theta_dot, psi, psi_dot]``
  (rad, rad/s) with phi = pitch (I_x), theta = roll (I_y), psi = yaw (I_z);
* input ``u`` (Eq. 8): torques ``[tau_x, tau_y, tau_z]`` (N m);
* disturbance ``d`` (Eq. 9): wind torques ``[tau_wx, tau_wy, tau_wz]`` (N m), added to ``u``.

The nonlinear plant keeps the gyroscopic coupling of Eq. 5-6, e.g.
``phi'' = (I_y - I_z)/I_x theta' psi' + (tau_x + tau_wx)/I_x``; for yaw the coupling factor is
``I_x - I_y``, which vanishes for the paper's Table I (``I_x = I_y``).
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass
from typing import Sequence

import casadi as ca
import numpy as np

from design.registry import PLANT_KINDS as _REGISTRY_PLANTS
from design.schema import AXES
from generated import plant as _gplant
from sim.engine import Actuator, Plant, Sensor

__all__ = [
    "STATE_NAMES",
    "INPUT_NAMES",
    "DISTURBANCE_NAMES",
    "PLANT_KINDS",
    "PARAMETER_NAMES",
    "nonlinear_plant",
    "linear_plant",
    "PlantSetup",
    "plant_setup",
]

#: Plant state names (Eq. 7; paper symbols, so that :func:`sim.engine.signal_axis` maps them).
STATE_NAMES = ("phi", "phi_dot", "theta", "theta_dot", "psi", "psi_dot")
#: Input torque names (Eq. 8).
INPUT_NAMES = ("tau_x", "tau_y", "tau_z")
#: Disturbance torque names (Eq. 9).
DISTURBANCE_NAMES = ("tau_wx", "tau_wy", "tau_wz")
#: Plant kinds :func:`plant_setup` builds (:data:`design.registry.PLANT_KINDS`).
PLANT_KINDS = _REGISTRY_PLANTS

_STATE_AXES = tuple(a for a in AXES for _ in range(2))
_INPUT_AXES = AXES


def _inertia(inertia) -> tuple[float, float, float]:
    if isinstance(inertia, (str, bytes)) or not isinstance(inertia, Sequence):
        raise TypeError(f"inertia: expected 3 numbers (I_x, I_y, I_z), got "
                        f"{type(inertia).__name__}")
    if len(inertia) != 3:
        raise ValueError(f"inertia: expected 3 values (I_x, I_y, I_z), got {len(inertia)}")
    out = []
    for i, v in enumerate(inertia):
        if isinstance(v, bool) or not isinstance(v, numbers.Real):
            raise TypeError(f"inertia: entry {i} must be a real number, got {v!r}")
        v = float(v)
        if not (math.isfinite(v) and v > 0):
            raise ValueError(f"inertia: entry {i} must be finite and > 0, got {v!r}")
        out.append(v)
    return tuple(out)


#: Run-time parameters of the hover plants: the inertias (kg m^2).
PARAMETER_NAMES = ("inertia[0]", "inertia[1]", "inertia[2]")


def _build(name: str, law, inertia) -> Plant:
    inertia = _inertia(inertia)
    x = ca.SX.sym("x", 6)
    u = ca.SX.sym("u", 3)
    d = ca.SX.sym("d", 3)
    p = ca.SX.sym("inertia", 3)
    xdot = ca.vertcat(*law(ca.vertsplit(x), ca.vertsplit(u), ca.vertsplit(d), ca.vertsplit(p)))
    rhs = ca.Function(f"{name}_rhs", [x, u, d, p], [ca.densify(xdot)], ["x", "u", "d", "p"],
                      ["xdot"])
    return Plant(name=name, rhs=rhs, state_names=STATE_NAMES, input_names=INPUT_NAMES,
                 disturbance_names=DISTURBANCE_NAMES, state_axes=_STATE_AXES,
                 input_axes=_INPUT_AXES, parameter_names=PARAMETER_NAMES, p0=inertia)


def nonlinear_plant(inertia) -> Plant:
    """Nonlinear hover dynamics (Eq. 6, gyroscopic coupling, wind torques).

    Parameters
    ----------
    inertia : sequence of 3 floats
        ``(I_x, I_y, I_z)`` in kg m^2 (> 0), e.g. Table I ``(0.0552, 0.0552, 0.1104)``: the
        default of the run-time parameters ``inertia[0..2]``.

    Returns
    -------
    sim.engine.Plant
        ``x' = f(x, u, d, p)`` (``p`` = the inertias) with ``x`` in Eq. 7 order, ``u = tau`` (Eq. 8), ``d = tau_w``
        (Eq. 9); name ``'nonlinear'``.
    """
    return _build("nonlinear", _gplant.nonlinear_rhs, inertia)


def linear_plant(inertia) -> Plant:
    """Hover linearization ``x' = A x + B u + D d`` (Eq. 10): three decoupled double integrators.

    Parameters
    ----------
    inertia : sequence of 3 floats
        ``(I_x, I_y, I_z)`` in kg m^2 (> 0).

    Returns
    -------
    sim.engine.Plant
        Name ``'linear'``; same signal names as :func:`nonlinear_plant`.
    """
    return _build("linear", _gplant.linear_rhs, inertia)


#: The torque-driven plants of the body by kind (the rig, voltage-driven, is :mod:`.rig`).
_BODY_PLANTS = {"nonlinear": nonlinear_plant, "linear": linear_plant}


@dataclass(frozen=True, eq=False)
class PlantSetup:
    """A plant kind made concrete: plant, sensor and actuator slots and parameter values.

    Attributes
    ----------
    kind : str
        :data:`PLANT_KINDS` entry.
    plant : sim.engine.Plant
    p : ndarray
        Values of the plant's run-time parameters (``plant.parameter_names``).
    sensor, actuator : sim.engine.Sensor, sim.engine.Actuator or None
        None: every state measured (plus noise), the torque command applied as it is.
    structure : tuple
        What a built loop depends on besides the run-time parameters (cache key).
    rig : design.parameters.RigParams or None
        The rig's values (``kind == 'rig'``).
    model : design.rig_model.RigModel or None
        The rig's effective per-axis numbers (``kind == 'rig'``).
    """

    kind: str
    plant: Plant
    p: np.ndarray
    sensor: Sensor | None = None
    actuator: Actuator | None = None
    structure: tuple = ()
    rig: object = None
    model: object = None

    def x0(self, body) -> np.ndarray:
        """Full initial plant state from the hover state of Eq. 7 (motor states at the bias)."""
        body = np.asarray(body, dtype=float).reshape(-1)
        extra = self.plant.nx - body.size
        if extra <= 0:
            return body
        return np.concatenate([body, np.full(extra, float(self.rig.v_bias))])

    def xs0(self, x0) -> np.ndarray | None:
        """Initial sensor state for plant state ``x0`` (None: the sensor's default).

        The rig's encoders: the angles the sensor itself reads at ``x0`` (quantized) as the
        previous reading, and zero rates, so the filtered derivative has no kick at t = 0.
        """
        if self.kind != "rig":
            return None
        y, _ = self.sensor.measure(np.asarray(x0, float), np.zeros(self.sensor.n_noise),
                                   np.zeros(self.sensor.ns), self.p)
        return np.concatenate([np.asarray(y, float).ravel()[0::2], np.zeros(3)])

    def torques(self, x, u) -> np.ndarray:
        """Per-axis torque the plant receives (N, 3) from the recorded state and input."""
        if self.kind != "rig":
            return u
        from sim.plants.rig import motor_torques

        return motor_torques(self.applied_voltages(x, u), self.rig, model=self.model)

    def applied_voltages(self, x, u) -> np.ndarray:
        """The voltages the rig's body receives (N, 4) from the recorded state and input: the
        motor states with a lag (the lagged axes' components of them when the lags differ),
        else the applied input."""
        x, u = np.asarray(x, float), np.asarray(u, float)
        if self.plant.nx != 10:
            return u
        lags = self.structure[1] if len(self.structure) > 1 else True
        if isinstance(lags, bool):
            return x[:, 6:10]
        from sim.plants.rig import axis_projectors

        mask = tuple(lags) + (any(lags),)
        return sum((x[:, 6:10] if m else u) @ P.T for m, P in zip(mask, axis_projectors()))


def plant_setup(kind: str, *, inertia, rig=None, plant_dt: float | None = None,
                control_dt: float | None = None, reference_inertia=None) -> PlantSetup:
    """The :class:`PlantSetup` of plant ``kind``.

    Parameters
    ----------
    kind : str
        ``'nonlinear'``, ``'linear'`` (torque-driven, ideal measurement) or ``'rig'``
        (:mod:`sim.plants.rig`: voltages, amplifier limits, delay, encoders, filtered rates).
    inertia : sequence of 3 floats, keyword-only
        Inertias of the simulated body (kg m^2).
    rig : design.parameters.RigParams, keyword-only
        Required for ``'rig'``.
    plant_dt, control_dt : float, keyword-only
        Plant step and control period (s); required for ``'rig'`` (delay in plant steps,
        derivative filter at the control period).
    reference_inertia : sequence of 3 floats, keyword-only, optional
        The ``[plant]`` inertias ``J`` that the rig's per-inertia keys (``input_gain``,
        ``stiffness_per_inertia``, ...; :mod:`design.rig_model`) are referred to; default
        ``inertia``.  Unused when those keys are absent.
    """
    inertia = _inertia(inertia)
    if kind in _BODY_PLANTS:
        return PlantSetup(kind, _BODY_PLANTS[kind]((1.0, 1.0, 1.0)), np.asarray(inertia, float),
                          structure=(kind,))
    if kind != "rig":
        raise ValueError(f"plant: must be one of {', '.join(map(repr, PLANT_KINDS))}, got "
                         f"{kind!r}")
    if rig is None or plant_dt is None or control_dt is None:
        raise TypeError("plant_setup: the rig needs rig=, plant_dt= and control_dt=")
    from sim.plants import rig as _rig

    ref = inertia if reference_inertia is None else _inertia(reference_inertia)
    model = _rig.rig_model_of(rig, inertia, reference_inertia=ref)
    lags = tuple(t > 0 for t in model.motor_lag_s) if model.per_axis_lag else \
        any(t > 0 for t in model.motor_lag_s)
    lag = bool(lags) if isinstance(lags, bool) else any(lags)
    quantize = rig.counts_per_rev > 0
    n_delay = _rig.delay_steps(model.delay_s if model.per_axis_delay else model.delay_s[0],
                               plant_dt)
    plant = _rig.rig_plant(rig, inertia, motor_lag=lag, reference_inertia=ref)
    sensor = _rig.rig_sensor(control_dt=control_dt, quantize=quantize, nx=plant.nx)
    allocation = getattr(rig, "allocation", "linear")
    actuator = _rig.rig_actuator(delay=n_delay, v_bias=rig.v_bias, allocation=allocation)
    return PlantSetup("rig", plant, _rig.rig_parameter_values(rig, inertia, reference_inertia=ref),
                      sensor=sensor, actuator=actuator,
                      structure=("rig", lags, quantize, n_delay, float(control_dt), allocation),
                      rig=rig, model=model)
