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

**Per-axis numbers** (issue 19, :mod:`design.rig_model`): a unit identified from voltage logs
gives per axis an input gain ``b`` (rad/s^2 per V of the axis' differential voltage), ``k / J``,
``c / J``, an acceleration bias ``a``, a dead time and a motor lag, and the sign of each encoder
angle.  With ``J`` the inertias of ``[plant]`` the plant applies per axis the motor torque
``J b (M_0 V)_i`` (``M_0`` the mixing with ``l K_f = K_t = 1``), computed as ``s_i (M V)_i``
with the datasheet mixing ``M`` and the gain scale ``s_i = J b / (M_ii-gain)`` (1 when the key
is absent), the restoring and damping torques ``J (k/J) angle``, ``J (c/J) rate`` and a constant
torque ``J a``.  The allocation inverts the same gains (``V = V_bias + M^+ (tau / s)``), as the C
export does, so a torque command gives that torque on the identified unit.  Differing dead
times (or motor lags) per axis delay (or lag) each axis' component of the voltages on its own:
the voltages split into the orthogonal components ``P_i V`` along the rows of ``M_0`` and the
collective ``(1, 1, 1, 1)`` (which moves nothing), ``V_applied = sum_i P_i V(t - tau_i) +
P_c V(t - tau_pitch)``; equal ones use the plain shift register.  The encoders read the unit's
sign, ``angle_sign * angle``, and the controller side converts back (as the C export's
measurement note says), so a flipped sign changes the quantization's rounding and nothing
else.  With every per-axis key absent the rig is bit for bit the datasheet rig.

**A mismatch the controllers do not know** (issue 20): ``[rig] unit_gain_scale = [u_p, u_r,
u_y]`` (default 1) multiplies the plant's motor torque on each axis, ``s_i u_i (M V)_i``, and
nothing else: the allocation and the applied-torque estimate of :func:`rig_actuator`, the
designs, the torque authority (:mod:`design.authority`) and the C export keep the file's model
(``s_i``).  Every other key describes the unit *and* what the controller side assumes of it;
this one makes the simulated unit differ from that model (its three run-time parameters are the
last of :data:`PARAMETER_NAMES`).

Every controller runs on it unchanged: it outputs torques (N m), the actuator turns them into
voltages.  Every number of ``[rig]`` and the inertias is a run-time parameter of the loop (one
built loop serves every value); structural are only whether there is a motor lag (and which
axes have one, when they differ), whether the angles are quantized, the delays in plant steps
and the control period.  The encoder's reversed yaw sign of some units is ``[rig] angle_sign``.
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
    "unit_gain_scale",
    "rig_plant",
    "rig_actuator",
    "rig_voltage_actuator",
    "rig_sensor",
    "delay_steps",
    "motor_torques",
    "max_axis_torques",
    "axis_projectors",
    "rig_model_of",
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
    "rig.motor_lag_s[0]", "rig.motor_lag_s[1]", "rig.motor_lag_s[2]",
    "rig.counts_per_rev", "rig.rate_filter_hz",
    "rig.gain_scale[0]", "rig.gain_scale[1]", "rig.gain_scale[2]",
    "rig.bias_torque_nm[0]", "rig.bias_torque_nm[1]", "rig.bias_torque_nm[2]",
    "rig.angle_sign[0]", "rig.angle_sign[1]", "rig.angle_sign[2]",
    # last, so that the indices above (and sim.export.ccode's list) never move
    "rig.unit_gain_scale[0]", "rig.unit_gain_scale[1]", "rig.unit_gain_scale[2]",
)
_IDX = {name: i for i, name in enumerate(PARAMETER_NAMES)}


def rig_model_of(rig, inertia, *, reference_inertia=None):
    """The effective per-axis numbers (:func:`design.rig_model.rig_model`) of ``rig``.

    ``reference_inertia`` (default ``inertia``) is the ``J`` of ``[plant]`` the per-inertia
    keys are referred to.
    """
    from design.rig_model import rig_model

    ref = inertia if reference_inertia is None else reference_inertia
    return rig_model(rig, inertia=tuple(float(v) for v in ref))


def _gain_scale(rig, model) -> tuple[float, float, float]:
    """``s_i`` = the model's torque per axis volt over the datasheet's (1.0 exactly when the
    input gain is the datasheet's): :attr:`design.rig_model.RigModel.gain_scale`."""
    return model.gain_scale


def rig_parameter_values(rig, inertia, *, reference_inertia=None) -> np.ndarray:
    """The run-time parameter vector (:data:`PARAMETER_NAMES` order) of ``rig`` and ``inertia``.

    Parameters
    ----------
    rig : design.parameters.RigParams
    inertia : sequence of 3 floats
        ``(I_x, I_y, I_z)`` (kg m^2) of the simulated body.
    reference_inertia : sequence of 3 floats, keyword-only, optional
        The ``J`` of ``[plant]`` that the per-inertia keys of ``[rig]`` (``input_gain``, ...)
        are referred to (default ``inertia``); unused when those keys are absent.
    """
    m = rig_model_of(rig, inertia, reference_inertia=reference_inertia)
    return np.array([*map(float, inertia), rig.kf_n_per_v, rig.kt_nm_per_v, rig.arm_m,
                     rig.v_min, rig.v_max, rig.v_bias, *m.stiffness_nm_per_rad,
                     *m.damping_nms_per_rad, *m.motor_lag_s, float(rig.counts_per_rev),
                     rig.rate_filter_hz, *_gain_scale(rig, m), *m.bias_torque_nm,
                     *map(float, m.angle_sign), *unit_gain_scale(rig)], dtype=float)


def unit_gain_scale(rig) -> tuple[float, float, float]:
    """``[rig] unit_gain_scale`` (pitch, roll, yaw): the simulated unit's input gain over the
    file's model, ``(1.0, 1.0, 1.0)`` when the key is absent.

    Only :func:`rig_plant` uses it (its torque is multiplied by it); the allocation and the
    applied-torque estimate of :func:`rig_actuator`, the designs, :mod:`design.authority` and
    the C export know the file's model alone, so it is a mismatch the controllers must cope
    with (issue 20's "input gain 0.4 x the datasheet's" when the file keeps the datasheet's
    numbers).
    """
    scale = getattr(rig, "unit_gain_scale", None)
    return (1.0, 1.0, 1.0) if scale is None else tuple(float(v) for v in scale)


def axis_projectors() -> tuple[np.ndarray, ...]:
    """``(P_pitch, P_roll, P_yaw, P_collective)``: orthogonal projectors of R^4 (voltages F, B,
    R, L) onto the rows of the unit mixing ``M_0`` (:data:`design.rig_model.AXIS_MIXING`) and
    onto ``(1, 1, 1, 1)``; they sum to the identity, and ``M_0 P_i`` keeps row ``i`` only."""
    from design.rig_model import AXIS_MIXING

    rows = [np.asarray(r, float) for r in AXIS_MIXING] + [np.ones(4)]
    return tuple(np.outer(r, r) / float(r @ r) for r in rows)


def _combine(parts):
    """``sum_i P_i parts[i]`` (``parts``: 4 CasADi column vectors, pitch, roll, yaw, collective)."""
    total = 0
    for P, part in zip(axis_projectors(), parts):
        total = total + ca.mtimes(ca.DM(P), part)
    return total


class _P:
    """Named views of the rig's parameter symbol vector."""

    def __init__(self, p):
        self.p = p

    def __getattr__(self, name):
        return self.p[_IDX[f"rig.{name}"]]

    def vec(self, name):
        return [self.p[_IDX[f"{name}[{i}]"]] for i in range(3)]

    def rig(self, name):
        return self.vec(f"rig.{name}")


def _unpack(p):
    q = _P(p)
    return q, q.vec("inertia"), q.vec("rig.stiffness_nm_per_rad"), q.vec("rig.damping_nms_per_rad")


def _lag_mask(lags) -> tuple[bool, bool, bool, bool]:
    """Which components (pitch, roll, yaw, collective) are lagged; the collective follows the
    first lagged axis."""
    axes = tuple(float(t) > 0 for t in lags)
    return axes + (any(axes),)


def rig_plant(rig, inertia, *, motor_lag: bool | None = None, reference_inertia=None) -> Plant:
    """The voltage-driven hover (name ``'rig'``).

    Parameters
    ----------
    rig : design.parameters.RigParams
        Default values of the run-time parameters (with ``inertia``).
    inertia : sequence of 3 floats
        ``(I_x, I_y, I_z)`` (kg m^2).
    motor_lag : bool, keyword-only
        Default: some axis has ``motor_lag_s > 0``.
        Add the first-order motor lag (four states ``motor.V_*``, time constants the run-time
        parameters ``rig.motor_lag_s[i]``, which must then be > 0).  Equal lags lag the four
        voltages alike (``V_m' = (V - V_m) / T``); differing ones lag each axis' component of
        the voltages with its own (an axis with 0 gets its component unlagged).
    reference_inertia : sequence of 3 floats, keyword-only, optional
        ``J`` of ``[plant]`` for the per-inertia keys (default ``inertia``).

    Returns
    -------
    sim.engine.Plant
        State Eq. 7 order (+ motor states), inputs :data:`VOLTAGE_NAMES` (V), disturbances the
        wind torques (N m), parameters :data:`PARAMETER_NAMES`.  The motor torque on axis ``i``
        is ``s_i u_i (M V)_i``: ``s_i`` the model's gain scale (the allocation inverts it),
        ``u_i`` = ``rig.unit_gain_scale[i]`` (:func:`unit_gain_scale`; the allocation does not).
    """
    model = rig_model_of(rig, inertia, reference_inertia=reference_inertia)
    if motor_lag is None:
        motor_lag = any(t > 0 for t in model.motor_lag_s)
    nx = 10 if motor_lag else 6
    x = ca.SX.sym("x", nx)
    v = ca.SX.sym("v", 4)
    d = ca.SX.sym("d", 3)
    p = ca.SX.sym("p", len(PARAMETER_NAMES))
    q, inertia_sym, k, c = _unpack(p)
    lags = q.rig("motor_lag_s")
    body = ca.vertsplit(x[:6])
    motor_dot = None
    if motor_lag and not model.per_axis_lag:
        vm = x[6:10]
        motor_dot = (v - vm) / lags[0]
        volts = vm
    elif motor_lag:
        vm = x[6:10]
        mask = _lag_mask(model.motor_lag_s)
        first = next(i for i in range(3) if mask[i])
        taus = [lags[i] if mask[i] else None for i in range(3)] + [lags[first]]
        volts = _combine([vm if m else v for m in mask])
        motor_dot = _combine([(v - vm) / t if t is not None else ca.SX.zeros(4)
                              for t in taus])
    else:
        volts = v
    volts = ca.vertsplit(volts)
    # the identified gains, the unit's unknown gain mismatch u_i and the trim enter as an extra
    # torque: (s_i u_i - 1) (M V)_i + J a_i, exactly 0 with the datasheet gains, u = 1, no bias
    tau_motor = _grig.motor_torques(volts, q.kf_n_per_v, q.kt_nm_per_v, q.arm_m)
    scale, bias = q.rig("gain_scale"), q.rig("bias_torque_nm")
    unit = q.rig("unit_gain_scale")
    dist = [di + ((s * u - 1) * t + b)
            for di, s, u, t, b in zip(ca.vertsplit(d), scale, unit, tau_motor, bias)]
    xdot = ca.vertcat(*_grig.rig_rhs(body, volts, dist, inertia_sym, q.kf_n_per_v,
                                     q.kt_nm_per_v, q.arm_m, k, c))
    if motor_dot is not None:
        xdot = ca.vertcat(xdot, motor_dot)
    rhs = ca.Function("rig_rhs", [x, v, d, p], [ca.densify(xdot)], ["x", "u", "d", "p"],
                      ["xdot"])
    names = _STATE_NAMES + (MOTOR_STATE_NAMES if motor_lag else ())
    axes = tuple(a for a in AXES for _ in range(2)) + ((None,) * 4 if motor_lag else ())
    p0 = rig_parameter_values(rig, inertia, reference_inertia=reference_inertia)
    return Plant(name="rig", rhs=rhs, state_names=names, input_names=VOLTAGE_NAMES,
                 disturbance_names=_DISTURBANCE_NAMES, state_axes=axes,
                 input_axes=(None,) * 4, parameter_names=PARAMETER_NAMES, p0=p0)


def delay_steps(delay_s, plant_dt: float):
    """Transport delay in whole plant steps: ``round(delay_s / plant_dt)``.

    ``delay_s`` one number (returns an int) or one per axis (returns a tuple of 3 ints).
    """
    if isinstance(delay_s, (tuple, list)):
        return tuple(int(round(float(t) / float(plant_dt))) for t in delay_s)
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


def _delays(delay):
    """``(per_axis, delays)``: validated delay(s) in plant steps (3 equal ones count as one)."""
    def bad(value):
        return isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 0

    per_axis = isinstance(delay, (tuple, list))
    if (per_axis and (len(delay) != 3 or any(bad(dk) for dk in delay))) or \
            (not per_axis and bad(delay)):
        raise ValueError(f"delay: expected an int >= 0 (plant steps) or 3 of them, got {delay!r}")
    delays = tuple(int(dk) for dk in delay) if per_axis else (int(delay),) * 3
    return len(set(delays)) > 1, delays


def _line(name, command, volts, p, delay, v_bias, command_names) -> Actuator:
    """The transport delay line of the voltages ``volts`` (of the symbol ``command``) and the
    amplifier's clip of what leaves it, with the report of :func:`rig_actuator`.

    The state is the line (oldest first), then the voltages that left it at the last plant
    step.  Equal delays shift the line; differing ones take each axis' component of the
    voltages from its own tap (:func:`axis_projectors`; the collective follows pitch).
    """
    q = _P(p)

    def clip(v):
        return ca.fmin(ca.fmax(v, q.v_min), q.v_max)

    per_axis, delays = _delays(delay)
    n = max(delays)
    xa = ca.SX.sym("xa", 4 * n + 4)
    line_next = ca.vertcat(xa[4:4 * n], volts) if n else ca.SX(0, 1)
    if per_axis:
        def tap(k):    # V(t - k): the line holds V(t - n) ... V(t - 1), oldest first
            return volts if k == 0 else xa[4 * (n - k):4 * (n - k) + 4]

        leaving = _combine([tap(delays[0]), tap(delays[1]), tap(delays[2]), tap(delays[0])])
    else:
        leaving = xa[:4] if n else volts
    # the line holds the allocated voltages, the amplifier clips what leaves it (the same input
    # to the plant as clipping before the line: the clip is memoryless)
    out = clip(leaving)
    xa_next = ca.vertcat(line_next, leaving)
    step = ca.Function(name, [command, xa, p], [out, xa_next], ["u_cmd", "xa", "p"],
                       ["u", "xa_next"])
    last = xa[4 * n:]
    scale = q.rig("gain_scale")

    def torques(v):
        return ca.vertcat(*[s * t for s, t in zip(scale, _grig.motor_torques(
            ca.vertsplit(v), q.kf_n_per_v, q.kt_nm_per_v, q.arm_m))])

    applied = torques(clip(last))
    deficit = _gsat.deficit(applied, torques(last))     # u_applied - u_cmd of this step
    report = ca.Function("rig_applied", [xa, p], [ca.densify(ca.vertcat(applied, deficit))],
                         ["xa", "p"], ["applied"])
    names = tuple(f"delay[{k}].{v}" for k in range(n) for v in VOLTAGE_NAMES) + \
        tuple(f"allocated.{v}" for v in VOLTAGE_NAMES)
    return Actuator("rig", step, xa0=np.full(4 * n + 4, float(v_bias)), state_names=names,
                    command_names=command_names, report=report,
                    report_names=APPLIED_NAMES + DEFICIT_NAMES)


def rig_actuator(*, delay=0, v_bias: float = 2.0, allocation: str = "linear") -> Actuator:
    """Allocation, amplifier limits and transport delay (advanced every plant step).

    Parameters
    ----------
    delay : int or tuple of 3 ints, keyword-only
        Transport delay in plant steps (>= 0; see :func:`delay_steps`), one for all axes or
        one per axis (pitch, roll, yaw; the collective follows pitch).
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
        ``(tau_cmd[3], xa[4 max delay + 4], p) -> (V[4], xa_next)``: commands ``tau_x,
        tau_y, tau_z`` (N m), allocated with the unit's gains (``V = V_bias + M^+ (tau / s)``,
        ``s`` the gain scale of :mod:`design.rig_model`, 1 with the datasheet's), applied
        voltages ``V`` (V) clipped to ``[rig.v_min, rig.v_max]``; the state is the delay line
        of allocated voltages, then the allocated voltages of the last plant step.  It reports
        ``tau_x.applied, tau_y.applied, tau_z.applied``: the per-axis torque ``s M clip(V)``
        those last voltages imply (N m), and ``tau_x.deficit, ...``: ``s M (clip(V) - V)``,
        what the clip took off (the saturation deficit, without the delay).  That is the rig's
        estimate of what it applied, made from the commands alone (allocation, clipping, the
        nominal delay, the mixing of ``[rig]``), which a real controller computes the same way
        without measuring a torque; a motor lag (``rig.motor_lag_s``) is not in it.
    """
    _delays(delay)
    if allocation not in ALLOCATIONS:
        raise ValueError(f"allocation: must be one of {', '.join(map(repr, ALLOCATIONS))}, got "
                         f"{allocation!r}")
    tau = ca.SX.sym("tau_cmd", 3)
    p = ca.SX.sym("p", len(PARAMETER_NAMES))
    q = _P(p)
    scaled = [t / s for t, s in zip(ca.vertsplit(tau), q.rig("gain_scale"))]
    volts = ca.vertcat(*_grig.allocate(scaled, q.v_bias, q.kf_n_per_v, q.kt_nm_per_v, q.arm_m))
    if allocation == "desaturate":
        volts = desaturate(volts, q.v_min, q.v_max)
    return _line("rig_actuator", tau, volts, p, delay, v_bias,
                 ("tau_x.cmd", "tau_y.cmd", "tau_z.cmd"))


def rig_voltage_actuator(*, delay=0, v_bias: float = 2.0) -> Actuator:
    """The transport delay and amplifier limits of :func:`rig_actuator`, for voltage commands.

    What a logged experiment replays (:mod:`sim.studies.validate`): the four voltages the
    unit's real-time target wrote, delayed like the allocated ones and clipped to
    ``[rig.v_min, rig.v_max]``.  ``(V_cmd[4], xa, p) -> (V[4], xa_next)``.
    """
    _delays(delay)
    cmd = ca.SX.sym("v_cmd", 4)
    p = ca.SX.sym("p", len(PARAMETER_NAMES))
    return _line("rig_voltage_actuator", cmd, cmd, p, delay, v_bias,
                 tuple(f"{v}.cmd" for v in VOLTAGE_NAMES))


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
    sign = ca.vertcat(*q.rig("angle_sign"))
    angles = sign * x[[0, 2, 4]] + v        # what the unit's encoders read (its signs)
    if quantize:
        lsb = 2 * math.pi / q.counts_per_rev
        angles = ca.floor(angles / lsb + 0.5) * lsb
    angles = sign * angles                  # the controller side's conversion to ours
    wc = 2 * math.pi * q.rate_filter_hz
    rates = (xs[3:6] + wc * (angles - xs[0:3])) / (1 + wc * T)
    y = ca.vertcat(*[ca.vertcat(angles[i], rates[i]) for i in range(3)])
    fn = ca.Function("rig_sensor", [x, v, xs, p], [y, ca.vertcat(angles, rates)],
                     ["x", "noise", "xs", "p"], ["y", "xs_next"])
    return Sensor("encoders", fn, _STATE_NAMES,
                  state_names=tuple(f"{a}.{k}" for k in ("angle_prev", "rate_prev")
                                    for a in AXES))


def motor_torques(volts, rig, *, model=None) -> np.ndarray:
    """Per-axis motor torques (N m) of voltages ``volts`` (N, 4): columns pitch, roll, yaw.

    ``M V`` with the datasheet mixing, times the gain scale of ``model`` (a
    :class:`design.rig_model.RigModel`; default none, i.e. the datasheet torques).
    """
    V = np.asarray(volts, float)
    tau = _grig.motor_torques([V[:, i] for i in range(4)], rig.kf_n_per_v, rig.kt_nm_per_v,
                              rig.arm_m)
    out = np.column_stack([np.broadcast_to(np.asarray(c, float), V.shape[:1]) for c in tau])
    if model is not None:
        out = out * np.asarray(_gain_scale(rig, model))
    return out


def max_axis_torques(rig, *, model=None) -> tuple[float, float, float]:
    """Largest torque magnitude the motors can give each axis alone (N m), with motors at
    their limits: the box limit of :func:`design.authority.torque_authority` (pitch and roll
    ``l K_f (v_max - v_min)``, yaw ``2 K_t (v_max - v_min)``; with ``model``, a
    :class:`design.rig_model.RigModel`, the unit's torque per volt).  Without a motor at a
    limit the allocation around the bias gives less: ``AxisAuthority.authority_nm``."""
    from design.authority import torque_authority

    return tuple(a.box_limit_nm for a in torque_authority(rig, model=model))
