"""The real rig as a plant: motor voltages, amplifier limits, transport delay, encoders.

What the paper leaves out and a lab's 3 DOF Hover has (parameters: the ``[rig]`` section,
:class:`design.parameters.RigParams`; arithmetic: :mod:`generated.rig`):

* **Plant** (:func:`rig_plant`): Eq. 6 driven by the four motor voltages ``V = (V_F, V_B,
  V_R, V_L)`` through ``tau = M V`` (``tau_x = l K_f (V_F - V_B)``, ``tau_y = l K_f (V_R -
  V_L)``, ``tau_z = K_t (V_R + V_L - V_F - V_B)``), plus a restoring moment ``-k angle`` and
  viscous damping ``-c rate`` per axis; optionally a first-order motor lag ``V_m' = (V -
  V_m) / T_m`` (four more states ``motor.V_F`` ...).
* **Actuator** (:func:`rig_actuator`, every plant step): the controllers' torque commands are
  allocated to voltages ``V = V_bias + M^+ tau`` (minimum norm; the bias is in the null space
  of ``M``), clipped by the amplifier to ``[v_min, v_max]`` (never negative by default) and
  delayed by ``round(delay_s / plant_dt)`` plant steps (a shift register; the motors run at the
  bias voltage before the start).
* **Sensor** (:func:`rig_sensor`, once per control period): the encoders quantize the angles
  to ``2 pi / counts_per_rev`` (plus optional white noise before quantization); the rates are
  a filtered derivative of the quantized angles, never the true state: the backward-Euler
  discretization of ``w_c s / (s + w_c)`` at the control period ``T``,
  ``r[k] = (r[k-1] + w_c (q[k] - q[k-1])) / (1 + w_c T)``, ``w_c = 2 pi rate_filter_hz``.

Every controller runs on it unchanged: it outputs torques (N m), the actuator turns them into
voltages.  Every number of ``[rig]`` and the inertias is a run-time parameter of the loop (one
built loop serves every value); structural are only whether there is a motor lag, whether the
angles are quantized, the delay in plant steps and the control period.  The encoder's reversed
yaw sign on the real unit is a wiring convention undone by the driver; it is not modelled.
"""

from __future__ import annotations

import math

import casadi as ca
import numpy as np

from design.schema import AXES
from generated import rig as _grig
from generated import saturation as _gsat
from sim.engine import Actuator, Plant, Sensor

__all__ = [
    "VOLTAGE_NAMES",
    "MOTOR_STATE_NAMES",
    "APPLIED_NAMES",
    "DEFICIT_NAMES",
    "ALLOCATIONS",
    "desaturate",
    "PARAMETER_NAMES",
    "rig_parameter_values",
    "rig_plant",
    "rig_actuator",
    "rig_sensor",
    "delay_steps",
    "motor_torques",
    "max_axis_torques",
]

#: Plant input names: the four amplifier output voltages (V).
VOLTAGE_NAMES = ("V_F", "V_B", "V_R", "V_L")
#: What the rig actuator reports it applied: the per-axis torques of the last applied voltages.
APPLIED_NAMES = ("tau_x.applied", "tau_y.applied", "tau_z.applied")
#: ... and the part the amplifier's clip took off the allocated command of that step (N m):
#: ``M (clip(V) - V)``, the saturation deficit alone (no delay in it).
DEFICIT_NAMES = ("tau_x.deficit", "tau_y.deficit", "tau_z.deficit")
#: Motor-lag state names (only with ``motor_lag_s > 0``).
MOTOR_STATE_NAMES = tuple(f"motor.{v}" for v in VOLTAGE_NAMES)
_STATE_NAMES = ("phi", "phi_dot", "theta", "theta_dot", "psi", "psi_dot")
_DISTURBANCE_NAMES = ("tau_wx", "tau_wy", "tau_wz")

#: Run-time parameters of the rig plant (the inertias, then ``[rig]``), in vector order.
PARAMETER_NAMES = (
    "inertia[0]", "inertia[1]", "inertia[2]",
    "rig.kf_n_per_v", "rig.kt_nm_per_v", "rig.arm_m", "rig.v_min", "rig.v_max", "rig.v_bias",
    "rig.stiffness_nm_per_rad[0]", "rig.stiffness_nm_per_rad[1]", "rig.stiffness_nm_per_rad[2]",
    "rig.damping_nms_per_rad[0]", "rig.damping_nms_per_rad[1]", "rig.damping_nms_per_rad[2]",
    "rig.motor_lag_s", "rig.counts_per_rev", "rig.rate_filter_hz",
)
_IDX = {name: i for i, name in enumerate(PARAMETER_NAMES)}


def rig_parameter_values(rig, inertia) -> np.ndarray:
    """The run-time parameter vector (:data:`PARAMETER_NAMES` order) of ``rig`` and ``inertia``.

    Parameters
    ----------
    rig : design.parameters.RigParams
    inertia : sequence of 3 floats
        ``(I_x, I_y, I_z)`` (kg m^2) of the simulated body.
    """
    return np.array([*map(float, inertia), rig.kf_n_per_v, rig.kt_nm_per_v, rig.arm_m,
                     rig.v_min, rig.v_max, rig.v_bias, *rig.stiffness_nm_per_rad,
                     *rig.damping_nms_per_rad, rig.motor_lag_s, float(rig.counts_per_rev),
                     rig.rate_filter_hz], dtype=float)


class _P:
    """Named views of the rig's parameter symbol vector."""

    def __init__(self, p):
        self.p = p

    def __getattr__(self, name):
        return self.p[_IDX[f"rig.{name}"]]

    def vec(self, name):
        return [self.p[_IDX[f"{name}[{i}]"]] for i in range(3)]


def _unpack(p):
    q = _P(p)
    return q, q.vec("inertia"), q.vec("rig.stiffness_nm_per_rad"), q.vec("rig.damping_nms_per_rad")


def rig_plant(rig, inertia, *, motor_lag: bool | None = None) -> Plant:
    """The voltage-driven hover (name ``'rig'``).

    Parameters
    ----------
    rig : design.parameters.RigParams
        Default values of the run-time parameters (with ``inertia``).
    inertia : sequence of 3 floats
        ``(I_x, I_y, I_z)`` (kg m^2).
    motor_lag : bool, keyword-only
        Default ``rig.motor_lag_s > 0``.
        Add the first-order motor lag (four states ``motor.V_*``, time constant the run-time
        parameter ``rig.motor_lag_s``, which must then be > 0).

    Returns
    -------
    sim.engine.Plant
        State Eq. 7 order (+ motor states), inputs :data:`VOLTAGE_NAMES` (V), disturbances the
        wind torques (N m), parameters :data:`PARAMETER_NAMES`.
    """
    if motor_lag is None:
        motor_lag = rig.motor_lag_s > 0
    nx = 10 if motor_lag else 6
    x = ca.SX.sym("x", nx)
    v = ca.SX.sym("v", 4)
    d = ca.SX.sym("d", 3)
    p = ca.SX.sym("p", len(PARAMETER_NAMES))
    q, inertia_sym, k, c = _unpack(p)
    body = ca.vertsplit(x[:6])
    if motor_lag:
        vm = x[6:10]
        motor_dot = (v - vm) / q.motor_lag_s
        volts = ca.vertsplit(vm)
    else:
        motor_dot = None
        volts = ca.vertsplit(v)
    xdot = ca.vertcat(*_grig.rig_rhs(body, volts, ca.vertsplit(d), inertia_sym, q.kf_n_per_v,
                                     q.kt_nm_per_v, q.arm_m, k, c))
    if motor_dot is not None:
        xdot = ca.vertcat(xdot, motor_dot)
    rhs = ca.Function("rig_rhs", [x, v, d, p], [ca.densify(xdot)], ["x", "u", "d", "p"],
                      ["xdot"])
    names = _STATE_NAMES + (MOTOR_STATE_NAMES if motor_lag else ())
    axes = tuple(a for a in AXES for _ in range(2)) + ((None,) * 4 if motor_lag else ())
    p0 = rig_parameter_values(rig, inertia)
    return Plant(name="rig", rhs=rhs, state_names=names, input_names=VOLTAGE_NAMES,
                 disturbance_names=_DISTURBANCE_NAMES, state_axes=axes,
                 input_axes=(None,) * 4, parameter_names=PARAMETER_NAMES, p0=p0)


def delay_steps(delay_s: float, plant_dt: float) -> int:
    """Transport delay in whole plant steps: ``round(delay_s / plant_dt)``."""
    return int(round(float(delay_s) / float(plant_dt)))


#: Allocations of the rig actuator: ``'linear'`` (``V = V_bias + M^+ tau``, then the clip:
#: Quanser's) and ``'desaturate'`` (the same, shifted along the null space of ``M`` into the
#: voltage box before the clip).
ALLOCATIONS = ("linear", "desaturate")


def desaturate(volts, v_min, v_max):
    """``volts + s 1`` with the common shift ``s`` that brings them into ``[v_min, v_max]``.

    Every row of the mixing sums to zero (``M 1 = 0``: the bias is in its null space), so a
    common shift leaves the torques unchanged: ``s = clip(0, v_min - min V, v_max - max V)``
    when the span ``max V - min V`` fits in the box (the torques are then delivered exactly),
    else the shift that centres the span (the clip then trims both ends alike).  Multirotor
    mixers call this desaturation (e.g. PX4's "airmode").  CasADi expressions or floats.
    """
    lo = v_min - ca.mmin(volts)
    hi = v_max - ca.mmax(volts)
    s = ca.if_else(lo <= hi, ca.fmin(ca.fmax(0.0, lo), hi), 0.5 * (lo + hi))
    return volts + s


def rig_actuator(*, delay: int = 0, v_bias: float = 2.0, allocation: str = "linear") -> Actuator:
    """Allocation, amplifier limits and transport delay (advanced every plant step).

    Parameters
    ----------
    delay : int, keyword-only
        Transport delay in plant steps (>= 0; see :func:`delay_steps`).
    v_bias : float, keyword-only
        Voltage the motors run at before the start (the initial contents of the delay line).
    allocation : {'linear', 'desaturate'}, keyword-only
        ``'desaturate'``: the allocated voltages are shifted along the null space of the
        mixing into the box before the clip (:func:`desaturate`), so every torque within the
        motors' authority is delivered (``'linear'`` loses half the gain once a motor of a pair
        reaches 0 V: beyond ``4 l K_f`` = 0.094 N m on pitch with the datasheet numbers).

    Returns
    -------
    sim.engine.Actuator
        ``(tau_cmd[3], xa[4 delay + 4], p) -> (V[4], xa_next)``: commands ``tau_x, tau_y,
        tau_z`` (N m), applied voltages ``V`` (V) clipped to ``[rig.v_min, rig.v_max]``; the
        state is the delay line of allocated voltages, then the allocated voltages of the last
        plant step.  It reports ``tau_x.applied, tau_y.applied, tau_z.applied``: the per-axis
        torque ``M clip(V)`` those last voltages imply (N m), and ``tau_x.deficit, ...``:
        ``M (clip(V) - V)``, what the clip took off (the saturation deficit, without the
        delay).  That is the rig's estimate of what it applied, made
        from the commands alone (allocation, clipping, the nominal delay, the datasheet mixing
        ``M`` of ``[rig]``), which a real controller computes the same way without measuring a
        torque; a motor lag (``rig.motor_lag_s``) is not in it.
    """
    if isinstance(delay, bool) or not isinstance(delay, (int, np.integer)) or delay < 0:
        raise ValueError(f"delay: expected an int >= 0 (plant steps), got {delay!r}")
    if allocation not in ALLOCATIONS:
        raise ValueError(f"allocation: must be one of {', '.join(map(repr, ALLOCATIONS))}, got "
                         f"{allocation!r}")
    delay = int(delay)
    tau = ca.SX.sym("tau_cmd", 3)
    xa = ca.SX.sym("xa", 4 * delay + 4)
    p = ca.SX.sym("p", len(PARAMETER_NAMES))
    q = _P(p)
    volts = ca.vertcat(*_grig.allocate(ca.vertsplit(tau), q.v_bias, q.kf_n_per_v,
                                       q.kt_nm_per_v, q.arm_m))
    if allocation == "desaturate":
        volts = desaturate(volts, q.v_min, q.v_max)
    def clip(v):
        return ca.fmin(ca.fmax(v, q.v_min), q.v_max)

    # the delay line holds the allocated voltages, the amplifier clips what leaves it (the
    # same input to the plant as clipping before the line: the clip is memoryless)
    if delay:
        allocated, line_next = xa[:4], ca.vertcat(xa[4:4 * delay], volts)
    else:
        allocated, line_next = volts, ca.SX(0, 1)
    out = clip(allocated)
    xa_next = ca.vertcat(line_next, allocated)
    step = ca.Function("rig_actuator", [tau, xa, p], [out, xa_next], ["u_cmd", "xa", "p"],
                       ["u", "xa_next"])
    last = xa[4 * delay:]

    def torques(v):
        return ca.vertcat(*_grig.motor_torques(ca.vertsplit(v), q.kf_n_per_v, q.kt_nm_per_v,
                                               q.arm_m))

    applied = torques(clip(last))
    deficit = _gsat.deficit(applied, torques(last))     # u_applied - u_cmd of this step
    report = ca.Function("rig_applied", [xa, p], [ca.densify(ca.vertcat(applied, deficit))],
                         ["xa", "p"], ["applied"])
    names = tuple(f"delay[{k}].{v}" for k in range(delay) for v in VOLTAGE_NAMES) + \
        tuple(f"allocated.{v}" for v in VOLTAGE_NAMES)
    return Actuator("rig", step, xa0=np.full(4 * delay + 4, float(v_bias)), state_names=names,
                    command_names=("tau_x.cmd", "tau_y.cmd", "tau_z.cmd"), report=report,
                    report_names=APPLIED_NAMES + DEFICIT_NAMES)


def rig_sensor(*, control_dt: float, quantize: bool = True, nx: int = 6) -> Sensor:
    """Encoders and the filtered derivative (sampled once per control period).

    Parameters
    ----------
    control_dt : float, keyword-only
        Control period ``T`` (s) of the derivative filter.
    quantize : bool, keyword-only
        Quantize the angles to ``2 pi / rig.counts_per_rev`` (which must then be > 0).
    nx : int, keyword-only
        Plant state size (6, or 10 with the motor lag).

    Returns
    -------
    sim.engine.Sensor
        ``(x, noise[3], xs[6], p) -> (y[6], xs_next[6])``: ``y`` named like the hover state
        (``phi, phi_dot, ...``: measured angle and filtered rate per axis), ``noise`` added to
        the angles before quantization (rad), ``xs = [previous quantized angles; previous
        rates]``.
    """
    T = float(control_dt)
    if not (math.isfinite(T) and T > 0):
        raise ValueError(f"control_dt: expected a period > 0 (s), got {control_dt!r}")
    x = ca.SX.sym("x", nx)
    v = ca.SX.sym("noise", 3)
    xs = ca.SX.sym("xs", 6)
    p = ca.SX.sym("p", len(PARAMETER_NAMES))
    q = _P(p)
    angles = x[[0, 2, 4]] + v
    if quantize:
        lsb = 2 * math.pi / q.counts_per_rev
        angles = ca.floor(angles / lsb + 0.5) * lsb
    wc = 2 * math.pi * q.rate_filter_hz
    rates = (xs[3:6] + wc * (angles - xs[0:3])) / (1 + wc * T)
    y = ca.vertcat(*[ca.vertcat(angles[i], rates[i]) for i in range(3)])
    fn = ca.Function("rig_sensor", [x, v, xs, p], [y, ca.vertcat(angles, rates)],
                     ["x", "noise", "xs", "p"], ["y", "xs_next"])
    return Sensor("encoders", fn, _STATE_NAMES,
                  state_names=tuple(f"{a}.{k}" for k in ("angle_prev", "rate_prev")
                                    for a in AXES))


def motor_torques(volts, rig) -> np.ndarray:
    """Per-axis motor torques ``M V`` (N m) of voltages ``volts`` (N, 4): columns pitch, roll,
    yaw."""
    V = np.asarray(volts, float)
    tau = _grig.motor_torques([V[:, i] for i in range(4)], rig.kf_n_per_v, rig.kt_nm_per_v,
                              rig.arm_m)
    return np.column_stack([np.broadcast_to(np.asarray(c, float), V.shape[:1]) for c in tau])


def max_axis_torques(rig) -> tuple[float, float, float]:
    """Largest torque magnitude the motors can give each axis alone (N m), with motors at
    their limits: the box limit of :func:`design.authority.torque_authority` (pitch and roll
    ``l K_f (v_max - v_min)``, yaw ``2 K_t (v_max - v_min)``).  Without a motor at a limit the
    allocation around the bias gives less: ``AxisAuthority.authority_nm``."""
    from design.authority import torque_authority

    return tuple(a.box_limit_nm for a in torque_authority(rig))
