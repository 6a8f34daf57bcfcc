"""The rig's torque authority per axis, from the mixing over the voltage box (beyond the paper).

The rig's actuator (:func:`sim.plants.rig.rig_actuator`) allocates a torque command symmetrically
around the bias, ``V = v_bias 1 + M^+ tau`` (:func:`generated.rig.allocate`, minimum norm: the
bias is in the null space of ``M``), and the amplifier clips every motor to ``[v_min, v_max]``.
Two numbers per axis follow from that, both computed here from the generated mixing (never
typed in):

* **authority** (:attr:`AxisAuthority.authority_nm`): the largest ``|tau_i|`` (the other two
  torques zero) whose allocated voltages all stay inside the box, i.e. the torque the actuator
  gives the axis *without* a motor at a limit.  With the column ``c = M^+ e_i`` of the
  allocation, ``tau_i <= min_k h_k / |c_k|`` where ``h_k`` is the head room of motor ``k`` in
  the direction it moves (``v_max - v_bias`` up, ``v_bias - v_min`` down).  For the hover's
  mixing every column moves motors both ways by the same amount, so it is ``min(v_max - v_bias,
  v_bias - v_min) / max_k |c_k|``: pitch and roll ``2 l K_f min(v_max - v_bias, v_bias -
  v_min)``, yaw ``4 K_t min(v_max - v_bias, v_bias - v_min)``.  With Quanser's 2 V bias and no
  negative voltage the "down" head room (2 V) is what limits: 0.0936 N m on pitch and roll,
  0.0288 N m on yaw for the datasheet's ``K_f, K_t``.  This is the input bound of a linear
  design (:func:`design.robust.rig_torque_bounds`) and the authority a disturbance step is
  measured against.
* **box limit** (:attr:`AxisAuthority.box_limit_nm`): the largest ``|(M V)_i|`` over the whole
  box ``[v_min, v_max]^4``, ``(v_max - v_min) / 2 * sum_k |M_ik|`` (every row of ``M`` sums to
  zero): pitch and roll ``l K_f (v_max - v_min)``, yaw ``2 K_t (v_max - v_min)``.  The motors
  reach it only with some motors at a limit and the common-mode voltage moved off the bias
  (the other axes' loops re-balancing the clipped side): a ceiling no allocation around the
  bias gives without saturating.

Both are the authority of the model the controller side knows (``[rig]``'s gains, an identified
``input_gain``): ``[rig] unit_gain_scale``, the simulated unit's gain over that model, is
unknown to the allocation and the designs and deliberately not used here, so a disturbance
step sized as a fraction of the authority is the step the lab would choose from its model (the
unit's true authority is ``unit_gain_scale`` times it).

Units: N m, V.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from design.parameters import DEFAULT_FRACTION_OF_AUTHORITY
from design.schema import AXES
from generated import rig as _grig

__all__ = [
    "DEFAULT_FRACTION_OF_AUTHORITY",
    "AxisAuthority",
    "AuthorityError",
    "RigDisturbance",
    "axis_authority",
    "torque_authority",
    "rig_disturbance",
]


#: The hand formula of each axis' authority (for messages; the value is computed generically).
_FORMULA = {"pitch": "2 l K_f", "roll": "2 l K_f", "yaw": "4 K_t"}


class AuthorityError(ValueError):
    """A disturbance step the rig's motors cannot reject (above the axis' torque authority)."""


@dataclass(frozen=True)
class AxisAuthority:
    """The torque authority of one axis of the rig.

    Attributes
    ----------
    axis : str
    authority_nm : float
        Largest ``|tau|`` on the axis (others zero) without a motor at a limit (N m).
    box_limit_nm : float
        Largest ``|(M V)_axis|`` over the voltage box (N m; needs motors at their limits).
    head_up_v, head_down_v : float
        ``v_max - v_bias`` and ``v_bias - v_min`` (V).
    volts_per_nm : float
        ``max_k |(M^+)_k,axis|``: the largest motor voltage change per N m (V/(N m)).
    gain_text : str
        ``1 / volts_per_nm`` as the rig's numbers, e.g. ``2 x 0.197 m x 0.1188 N/V``.
    """

    axis: str
    authority_nm: float
    box_limit_nm: float
    head_up_v: float
    head_down_v: float
    volts_per_nm: float
    gain_text: str = ""

    @property
    def arithmetic(self) -> str:
        """``authority = formula min(up, down) = ... N m`` in words and numbers."""
        head = min(self.head_up_v, self.head_down_v)
        return (f"{_FORMULA.get(self.axis, '1 / max|M+|')} min(v_max - v_bias, v_bias - v_min)"
                f" = {self.gain_text or f'1 / {self.volts_per_nm:.4g} V/(N m)'} x "
                f"min({self.head_up_v:g}, {self.head_down_v:g}) V = {self.authority_nm:.4g} N m")


def _columns(rig):
    """``M^+ e_i`` (allocation columns, bias 0) and ``M e_k`` (mixing columns) of ``rig``."""
    args = (rig.kf_n_per_v, rig.kt_nm_per_v, rig.arm_m)
    alloc = [tuple(float(v) for v in _grig.allocate([1.0 if j == i else 0.0 for j in range(3)],
                                                    0.0, *args)) for i in range(3)]
    mix = [tuple(float(v) for v in _grig.motor_torques([1.0 if j == k else 0.0
                                                          for j in range(4)], *args))
           for k in range(4)]
    return alloc, mix


def torque_authority(rig, *, model=None) -> tuple[AxisAuthority, AxisAuthority, AxisAuthority]:
    """:class:`AxisAuthority` of pitch, roll and yaw for ``rig`` (``[rig]``).

    Parameters
    ----------
    rig : design.parameters.RigParams
        Needs ``kf_n_per_v, kt_nm_per_v, arm_m, v_min, v_max, v_bias``.
    model : design.rig_model.RigModel, keyword-only, optional
        The unit's effective numbers (an identified ``input_gain``): its torque per axis volt
        replaces the datasheet's (every torque scales by ``model.gain_scale``, the allocation
        inverting the same gains).  Default: the datasheet's.  ``[rig] unit_gain_scale`` (the
        simulated unit's unknown mismatch) is never used: this is the authority of the model
        the controller knows.
    """
    if model is not None and any(g != 1.0 for g in model.gain_scale):
        out = []
        for a, g in zip(torque_authority(rig), model.gain_scale):
            out.append(AxisAuthority(a.axis, a.authority_nm * g, a.box_limit_nm * g,
                                     a.head_up_v, a.head_down_v, a.volts_per_nm / g,
                                     f"{a.gain_text} x {g:.4g} (the unit's gain)"))
        return tuple(out)
    up, down = rig.v_max - rig.v_bias, rig.v_bias - rig.v_min
    alloc, mix = _columns(rig)
    out = []
    for i, axis in enumerate(AXES):
        col = alloc[i]
        # +tau: motors with c_k > 0 rise (head room up), c_k < 0 fall (down); -tau: mirrored
        pos = min((up if c > 0 else down) / abs(c) for c in col if c != 0)
        neg = min((down if c > 0 else up) / abs(c) for c in col if c != 0)
        box = (rig.v_max - rig.v_min) / 2.0 * sum(abs(m[i]) for m in mix)
        gain = (f"2 x {rig.arm_m:g} m x {rig.kf_n_per_v:g} N/V" if axis != "yaw" else
                f"4 x {rig.kt_nm_per_v:g} N m/V")
        out.append(AxisAuthority(axis, max(0.0, min(pos, neg)), box, up, down,
                                 max(abs(c) for c in col), gain))
    return tuple(out)


def axis_authority(rig, axis: str, *, model=None) -> AxisAuthority:
    """:class:`AxisAuthority` of one axis (``'pitch'``, ``'roll'`` or ``'yaw'``; ``model`` as
    in :func:`torque_authority`)."""
    if axis not in AXES:
        raise ValueError(f"axis: must be one of {', '.join(AXES)}, got {axis!r}")
    return torque_authority(rig, model=model)[AXES.index(axis)]


@dataclass(frozen=True)
class RigDisturbance:
    """A scenario's disturbance step as the rig runs it.

    Attributes
    ----------
    axis : str
    torque_nm : float
        The step on the rig: ``sign(torque_nm of the record) * fraction * authority`` (N m).
    time_s : float
    fraction : float
        Share of the axis' authority.
    authority : AxisAuthority
    paper_torque_nm : float
        The record's ``torque_nm`` (what the paper's plants get).
    """

    axis: str
    torque_nm: float
    time_s: float
    fraction: float
    authority: AxisAuthority
    paper_torque_nm: float

    @property
    def text(self) -> str:
        """One sentence: the step, the authority and its arithmetic."""
        a = self.authority
        return (f"the {self.axis} step is {self.fraction:g} x the axis' torque authority: "
                f"{abs(self.torque_nm):.4g} N m = {self.fraction:g} x {a.authority_nm:.4g} N m "
                f"(authority {a.arithmetic}; motors at their limits could give at most "
                f"{a.box_limit_nm:.3g} N m); the paper's plants get {self.paper_torque_nm:g} N m")


def rig_disturbance(rig, disturbance, *, key: str = "disturbance",
                    model=None) -> RigDisturbance | None:
    """The rig's version of a disturbance step (:class:`design.parameters.DisturbanceStep`).

    Parameters
    ----------
    rig : design.parameters.RigParams
    disturbance : design.parameters.DisturbanceStep or None
    key : str, keyword-only
        Key path for the message (e.g. ``scenario.mrac_dr.disturbance``).
    model : design.rig_model.RigModel, keyword-only, optional
        The unit's effective numbers (see :func:`torque_authority`).

    Returns
    -------
    RigDisturbance or None
        None without a disturbance.

    Raises
    ------
    AuthorityError
        ``fraction_of_authority > 1``: the step is above what the motors give the axis without
        saturating, so the loop cannot reject it; the message gives the arithmetic.
    """
    if disturbance is None:
        return None
    frac = float(getattr(disturbance, "fraction_of_authority", DEFAULT_FRACTION_OF_AUTHORITY))
    a = axis_authority(rig, disturbance.axis, model=model)
    sign = -1.0 if disturbance.torque_nm < 0 else 1.0
    torque = sign * frac * a.authority_nm
    if not math.isfinite(frac) or frac > 1.0:
        raise AuthorityError(
            f"{key}.fraction_of_authority = {frac:g}: a {abs(torque):.4g} N m {a.axis} step "
            f"cannot be rejected on the rig: it is above the axis' torque authority "
            f"{a.arithmetic} (motors at their limits: at most {a.box_limit_nm:.3g} N m); use a "
            f"fraction <= 1")
    return RigDisturbance(disturbance.axis, torque, disturbance.time_s, frac, a,
                          disturbance.torque_nm)
