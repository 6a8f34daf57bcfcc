"""The rig's effective numbers per axis, in volts: what a voltage log can identify (issue 19).

A voltage log of one axis identifies, with ``u`` the axis' differential voltage (the row of the
mixing ``tau = M V`` of :mod:`derive.rig` with ``l K_f = K_t = 1``)::

    pitch  u = V_F - V_B            roll  u = V_R - V_L            yaw  u = V_R + V_L - V_F - V_B

    angle'' = b u(t - tau) - (k / J) angle - (c / J) rate + a          (per axis, at hover)

the input gain ``b`` (rad/s^2 per V), the stiffness and damping per unit inertia ``k / J``
(1/s^2) and ``c / J`` (1/s), the acceleration bias ``a`` (rad/s^2, the trim at the operating
point), the dead time ``tau`` (s) and, optionally, a first-order motor lag (s).  ``b = g / J``
does not separate the torque per volt ``g`` from ``J``, so the file keeps the per-inertia
numbers and :func:`rig_model` turns them into torques with the inertias ``J`` of ``[plant]``:
``g = J b``, ``k = J (k / J)``, ``c = J (c / J)``, a bias torque ``J a``.  A body simulated with
the inertias of ``[plant]`` then has exactly the identified accelerations; a study that varies
the inertias varies them about those torques, as it does with the datasheet keys.

Each per-axis key of ``[rig]`` is optional; when it is absent its value is derived from the
datasheet keys, so that a file without them means what it meant before:

=========================  ===============================================================
key (order pitch, roll,    default (J = ``[plant] inertia``)
yaw)
=========================  ===============================================================
``input_gain``             ``[l K_f / J_x, l K_f / J_y, K_t / J_z]``
``stiffness_per_inertia``  ``stiffness_nm_per_rad / J``
``damping_per_inertia``    ``damping_nms_per_rad / J``
``accel_bias``             ``[0, 0, 0]``
``delay_s``                the scalar ``delay_s`` on every axis (or a list, one per axis)
``motor_lag_s``            the scalar ``motor_lag_s`` on every axis (or a list)
``angle_sign``             ``[1, 1, 1]``: the sign of the unit's encoder angle relative to ours
=========================  ===============================================================

The torque-level numbers of an absent key are the datasheet's own (``l K_f``, not ``J (l K_f /
J)``), so a rig built from them is bit for bit the rig built before these keys existed.
"""

from __future__ import annotations

from dataclasses import dataclass

from design.schema import AXES

__all__ = ["RigAxisModel", "RigModel", "rig_model", "axis_inputs", "AXIS_MIXING",
           "PER_AXIS_KEYS"]

#: The axis' differential voltage per motor (columns F, B, R, L): the rows of the mixing
#: ``M`` of :func:`derive.rig.mixing_matrix` with ``l K_f = K_t = 1``.
AXIS_MIXING = ((1.0, -1.0, 0.0, 0.0), (0.0, 0.0, 1.0, -1.0), (-1.0, -1.0, 1.0, 1.0))

#: The optional per-axis keys of ``[rig]`` (lists ordered pitch, roll, yaw).
PER_AXIS_KEYS = ("input_gain", "stiffness_per_inertia", "damping_per_inertia", "accel_bias",
                 "delay_s", "motor_lag_s", "angle_sign")


def axis_inputs(volts):
    """The three axis inputs ``(u_pitch, u_roll, u_yaw)`` of motor voltages ``(V_F, V_B, V_R,
    V_L)``, through the derived mixing (:func:`generated.rig.motor_torques` with ``l K_f = K_t
    = 1``); works on floats, NumPy arrays and CasADi symbols."""
    from generated import rig as _grig

    return _grig.motor_torques(volts, 1.0, 1.0, 1.0)


@dataclass(frozen=True)
class RigAxisModel:
    """The effective numbers of one axis (see the module docstring for the model).

    Attributes
    ----------
    axis : {'pitch', 'roll', 'yaw'}
    input_gain : float
        ``b`` (rad/s^2 per V of the axis' differential voltage).
    stiffness_per_inertia, damping_per_inertia : float
        ``k / J`` (1/s^2) and ``c / J`` (1/s).
    accel_bias : float
        ``a`` (rad/s^2).
    delay_s, motor_lag_s : float
        Dead time and motor-lag time constant (s; 0 = none).
    angle_sign : int
        +1 or -1: the unit's encoder angle is ``angle_sign`` times ours.
    inertia : float
        ``J`` of ``[plant]`` (kg m^2) the torque-level numbers are referred to.
    torque_gain, stiffness_nm_per_rad, damping_nms_per_rad, bias_torque_nm : float
        ``J b`` (N m/V), ``J k/J`` (N m/rad), ``J c/J`` (N m s/rad), ``J a`` (N m); the
        datasheet's own numbers when the per-axis key is absent.
    """

    axis: str
    input_gain: float
    stiffness_per_inertia: float
    damping_per_inertia: float
    accel_bias: float
    delay_s: float
    motor_lag_s: float
    angle_sign: int
    inertia: float
    torque_gain: float
    stiffness_nm_per_rad: float
    damping_nms_per_rad: float
    bias_torque_nm: float


@dataclass(frozen=True)
class RigModel:
    """The effective per-axis numbers of a ``[rig]`` section; each field a tuple (pitch, roll,
    yaw).  Field meanings as in :class:`RigAxisModel`; ``given`` names the per-axis keys the
    file set explicitly (the others were derived from the datasheet keys); ``gain_scale`` is
    ``torque_gain`` over the datasheet's ``(l K_f, l K_f, K_t)`` (exactly 1 without
    ``input_gain``)."""

    input_gain: tuple[float, float, float]
    stiffness_per_inertia: tuple[float, float, float]
    damping_per_inertia: tuple[float, float, float]
    accel_bias: tuple[float, float, float]
    delay_s: tuple[float, float, float]
    motor_lag_s: tuple[float, float, float]
    angle_sign: tuple[int, int, int]
    inertia: tuple[float, float, float]
    torque_gain: tuple[float, float, float]
    stiffness_nm_per_rad: tuple[float, float, float]
    damping_nms_per_rad: tuple[float, float, float]
    bias_torque_nm: tuple[float, float, float]
    given: frozenset = frozenset()
    gain_scale: tuple[float, float, float] = (1.0, 1.0, 1.0)

    def axis(self, name: str) -> RigAxisModel:
        """The numbers of axis ``name`` (``'pitch'``, ``'roll'`` or ``'yaw'``).

        Raises
        ------
        ValueError
            ``name`` is not an axis.
        """
        if name not in AXES:
            raise ValueError(f"axis: must be one of {', '.join(AXES)}, got {name!r}")
        i = AXES.index(name)
        return RigAxisModel(axis=name, **{f: getattr(self, f)[i] for f in (
            "input_gain", "stiffness_per_inertia", "damping_per_inertia", "accel_bias",
            "delay_s", "motor_lag_s", "angle_sign", "inertia", "torque_gain",
            "stiffness_nm_per_rad", "damping_nms_per_rad", "bias_torque_nm")})

    @property
    def per_axis_delay(self) -> bool:
        """Whether the axes' dead times differ."""
        return len(set(self.delay_s)) > 1

    @property
    def per_axis_lag(self) -> bool:
        """Whether the axes' motor lags differ."""
        return len(set(self.motor_lag_s)) > 1

    def to_dict(self) -> dict:
        """``{key: [pitch, roll, yaw]}`` of the per-axis keys (as a file would write them)."""
        return {k: list(getattr(self, k)) for k in PER_AXIS_KEYS}


def _triple(value) -> tuple[float, float, float]:
    if isinstance(value, tuple):
        return tuple(float(v) for v in value)
    return (float(value),) * 3


def rig_model(params, *, inertia=None) -> RigModel:
    """The effective per-axis rig numbers of a parameter set, whichever keys it gives.

    Parameters
    ----------
    params : design.parameters.ParameterSet or design.parameters.RigParams
        A parameter set (its ``[rig]`` and ``[plant] inertia``), or a ``[rig]`` section alone
        (then ``inertia`` is required).
    inertia : sequence of 3 floats, keyword-only, optional
        ``J`` (kg m^2) the per-inertia numbers are referred to; default ``[plant] inertia``.

    Returns
    -------
    RigModel

    Raises
    ------
    TypeError
        ``params`` is a ``[rig]`` section and ``inertia`` is not given.
    """
    rig = getattr(params, "rig", params)
    if inertia is None:
        plant = getattr(params, "plant", None)
        if plant is None:
            raise TypeError("inertia: required when params is a [rig] section alone")
        inertia = plant.inertia
    J = tuple(float(j) for j in inertia)
    given = frozenset(k for k in PER_AXIS_KEYS if k not in ("delay_s", "motor_lag_s")
                      and getattr(rig, k) is not None)
    given |= {k for k in ("delay_s", "motor_lag_s") if isinstance(getattr(rig, k), tuple)}

    datasheet_gain = (rig.arm_m * rig.kf_n_per_v, rig.arm_m * rig.kf_n_per_v, rig.kt_nm_per_v)
    if rig.input_gain is None:
        torque_gain = datasheet_gain
        input_gain = tuple(g / j for g, j in zip(torque_gain, J))
    else:
        input_gain = tuple(rig.input_gain)
        torque_gain = tuple(j * b for j, b in zip(J, input_gain))

    def per_inertia(key, datasheet):
        own = getattr(rig, key)
        if own is None:
            return tuple(datasheet), tuple(v / j for v, j in zip(datasheet, J))
        return tuple(j * v for j, v in zip(J, own)), tuple(own)

    k_nm, k_j = per_inertia("stiffness_per_inertia", rig.stiffness_nm_per_rad)
    c_nm, c_j = per_inertia("damping_per_inertia", rig.damping_nms_per_rad)
    bias = tuple(rig.accel_bias) if rig.accel_bias is not None else (0.0, 0.0, 0.0)
    bias_nm = tuple(j * a for j, a in zip(J, bias))
    sign = tuple(rig.angle_sign) if rig.angle_sign is not None else (1, 1, 1)
    return RigModel(input_gain=input_gain, stiffness_per_inertia=k_j, damping_per_inertia=c_j,
                    accel_bias=bias, delay_s=_triple(rig.delay_s),
                    motor_lag_s=_triple(rig.motor_lag_s), angle_sign=sign, inertia=J,
                    torque_gain=torque_gain, stiffness_nm_per_rad=k_nm,
                    damping_nms_per_rad=c_nm, bias_torque_nm=bias_nm, given=given,
                    gain_scale=tuple(g / g0 for g, g0 in zip(torque_gain, datasheet_gain)))
