"""Scenario metrics: the numbers behind every Section V claim, per scenario and axis.

:func:`scenario_metrics` turns one :class:`sim.output.results.SimResult` into
``{axis: {metric: float}}`` using the generic functions of :mod:`sim.output.metrics`.  Every metric is
a plain float; ``nan`` means *not measurable* (run too short for the window, signal absent,
not applicable to the scenario) and ``inf`` means *measurable but never settled / recovered
within its window*.  Angles are reported in degrees, torques in N m, times in s.

The metrics come in families (:data:`METRIC_FAMILIES`); :func:`metric_families` tells which
apply to a result from its signals (an inertia estimate, the STR parameters, an estimation
error, a disturbance, a sampled controller).  ``scenario_metrics(result, applicable_only=True)``
(what :meth:`sim.output.results.SimResult.metrics` and ``metrics.json`` use) keeps only those, so a
``nan`` left in it means "not measurable in this run", never "not applicable".

Windows are derived from the signals themselves, so any parameter set works:

* **Reference edges** are read off ``u_c`` (one column per axis): an edge is a sample where
  ``u_c`` changes; its *step* is the jump (``-10 deg`` for the paper's +5 -> -5 deg switch).
  The *half period* ``H`` is the median spacing of the edges (the first edge time when there is
  only one, since the square wave starts at ``t = 0``); the *period* is ``P = 2 H``.
* **The step-response switch** is the *last downward edge that has at least ``H`` of run after
  it* (paper, 60 s run: the +5 -> -5 deg switch at ``t = 50`` s).  Its time is recorded as
  ``switch_time_s``; with no such edge (a run shorter than ``P``) every step metric is nan.
* Half-period windows are half-open, ``[t0, t0 + H)`` (they stop half a plant step before the
  next edge, whose sample already belongs to the next phase).
* **The tracking window** is the last full period ``[T - P, T]`` (paper: 40-60 s), or the whole
  run when ``T < P`` (recorded as ``rms_window_start_s``).
* **The disturbance time** ``t_d`` is the first sample where any disturbance torque is nonzero
  (paper Section V-E: 30 s); the recovery window is ``[t_d, min(t_d + H, T))``.

Sampled-data scenarios (STR: ``dt_control > dt_plant``) compare ``y`` with the discrete
reference model only at the sampling instants (``result.sample_mask``); ``y`` itself is still
measured continuously for overshoot, settling and the intersample ripple.

Metric definitions (per axis)
-----------------------------
reference_step_deg
    ``max u_c - min u_c``: the square wave's step ``A`` (10 deg in the paper).
switch_time_s, step_deg
    Time and signed size of the step-response switch (see above).
overshoot_pct, settling_time_s
    :func:`sim.output.metrics.step_response_metrics` of ``y`` on ``[t_s, t_s + H]`` with the levels
    of ``u_c`` before and after the switch: largest excursion beyond the new level relative to
    the step (the 10 deg jump) and the 2 % settling time (Eq. 11); ``inf`` = not settled
    within the half period.  ``settled`` is 1.0/0.0.
model_overshoot_pct, model_settling_time_s
    The same on the reference-model output ``y_m`` (proportional scenario: ``y_m = u_c``).
output_reversals, model_reversals
    Direction reversals of ``y`` (``y_m``) on ``[t_s, t_s + H]`` larger than 2 % of the step
    (hysteresis count: 0 = monotone, 1 = one overshoot, more = oscillation).
rms_error_deg, rms_window_start_s
    RMS of ``e = y - y_m`` over the tracking window (at the sampling instants for the STR).
tracks, lost_at_s
    The tracking verdict of :mod:`sim.output.verdict` (one definition of "stable"): 1.0 when
    ``rms_error_deg <= sim.output.verdict.TRACKING_BOUND_DEG`` (3 deg), else 0.0; the time from which
    ``|e|`` stays above that bound to the end of the tracking record, when that is at least a
    half period ``H`` (nan: not lost).
rms_error_first_period_deg, rms_error_first_half_deg
    RMS of ``e`` over ``[0, P]`` and ``[0, H]`` (clipped to the run).
max_abs_error_deg, max_error_deg, min_error_deg, error_range_deg
    Largest ``|e|``, the signed extremes of ``e`` over the whole run and their difference.
final_abs_error_deg
    Largest ``|e|`` over the last second of the run (or the last 5 % when shorter; samples only
    for the STR): the error "settled to" at the end of a half period.  An edge in that second
    (the paper's runs end on one, at 60 s) ends the window, and every whole-run or end-of-run
    window, half a plant step before it: its sample belongs to a phase the run does not show.
error_peak_first_deg, error_peak_last_deg, error_peak_ratio, error_peaks_decreasing
    Peak ``|e|`` on every *full* half period that starts at an edge (the initial interval from
    rest is excluded): the first, the last, last/first, and 1.0 when every peak is at most the
    previous one (0.0 otherwise); nan with fewer than two such half periods.
max_abs_input_nm
    Largest ``|u|`` (applied torque, after the input low-pass, before the disturbance).
input_sign_changes_per_s
    Sign changes of ``u`` (exact zeros skipped) per second of run; about ``1/h`` for the STR's
    alternating input (erratum E5), a few per period for the MRAC.
input_reversals
    Direction reversals of ``u`` on ``[t_s, t_s + H]`` larger than 5 % of the input jump at
    the switch.  A double integrator needs one (accelerate, then brake); more is ringing.
intersample_ripple_deg
    Sampled-data scenarios only: ``max |y(t) - y(t_k)|`` (``t_k`` the last sampling instant
    before ``t``) over the settled second half of the switch window ``[t_s + H/2, t_s + H]``;
    nan when the controller runs at the plant rate.
inertia_true, inertia_estimate_initial, inertia_estimate_final
    ``result.true_values['inertia_hat']`` and the first / last sample of
    ``result.estimates['inertia_hat']`` (MRAC FSF: theta1/bm0; STR: h^2/(2 b0_hat); OF:
    1/b0_hat), kg m^2.
inertia_rel_error_final, inertia_estimate_change, inertia_estimate_drift_last_period
    ``(final - true)/true``, ``(final - initial)/initial`` and
    ``(I_hat(T) - I_hat(T - P))/true`` (still moving at the end?).
inertia_estimate_mid, inertia_estimate_min, inertia_estimate_max
    ``I_hat(T/2)`` (with the initial and final values: the estimate at 0, T/2 and T) and the
    extremes of ``I_hat`` over the run (a projection keeps them in its bounds; a minimum near
    0 is the burst of the Psi that divides by it).
theta_norm_initial, theta_norm_mid, theta_norm_max, theta_norm_final
    Euclidean norm of the adapted parameters (``theta1, theta2, ...`` of the MRAC; the STR's
    ``a1, a2, b0, b1``) at 0, ``T/2``, its maximum over the run and at ``T``: parameter drift
    shows as a norm still growing at the end.
parameter_change_max, parameter_rel_error_final
    STR (estimates 'a1', 'a2', 'b0', 'b1'): largest ``|theta_i(T) - theta_i(0)|`` and largest
    ``|theta_i(T) - theta_i,true| / |theta_i,true|``.
estimation_error_max, estimation_error_max_late
    Largest ``|eps|`` of the controller's ``'eps'`` log over the whole run and over the
    tracking window (after the transients): STR, the RLS error of Eq. 62 at the sampling
    instants; output-feedback MRAC, the augmented error of Eq. 55.
disturbance_time_s
    ``t_d`` (nan when the scenario has no disturbance; then all disturbance metrics are nan).
peak_error_after_disturbance_deg, recovery_time_s
    Peak ``|e|`` on ``[t_d, t_d + H]`` and :func:`sim.output.metrics.recovery_time` with the 0.2 deg
    band on the same window (``inf`` = never back in the band before the next edge).
peak_error_same_phase_before_deg
    Peak ``|e|`` on ``[t_d - P, t_d - P + H]``: the same reference phase one period earlier,
    without the disturbance (to tell its effect from the switch's).
rms_error_before_disturbance_deg
    RMS of ``e`` on ``[t_d - H, t_d]``.
disturbance_true_before, disturbance_true_final, disturbance_estimate_before,
disturbance_estimate_final, disturbance_estimate_error_final
    ``d`` and ``result.estimates['d_hat']`` just before ``t_d`` and at the end (N m), and
    ``d_hat(T) - d(T)``.
input_before_disturbance_nm, input_after_disturbance_nm
    ``u`` just before ``t_d`` and its largest-magnitude value (signed) on ``[t_d, t_d + 1 s]``.
inertia_estimate_at_disturbance, inertia_estimate_min_after_disturbance,
inertia_estimate_drop_pct
    ``I_hat(t_d)``, ``min I_hat`` on ``[t_d, t_d + H]`` and the drop in % of ``I_hat(t_d)``.
saturated_fraction, max_voltage
    Rig plant only (``result.voltages``): the share of samples at which any motor serving the
    axis (pitch: front and back; roll: right and left; yaw: all four) sits at an amplifier
    limit (within 1e-9 V of ``v_min`` or ``v_max``), and the largest voltage of those motors
    (V).
oscillation_pkpk_deg
    Rig plant only: peak-to-peak of ``e`` over the last quarter of the last half period,
    ``[T - H/4, T)`` (long after the switch: a limit cycle, e.g. from the delay or the
    quantized rates, shows here; a settled loop gives about 0).
excitation_window_s, excitation_min_eig, excitation_max_eig, excitation_final_eig,
excitation_run_min_eig, excitation_run_max_eig, pe_level, pe_fraction, pe_interval_start_s,
pe_interval_end_s
    Adaptive laws that log their regressor (``regressor1..n``): the excitation of the regressor
    over windows of one reference period ``P`` (the whole run's half when shorter), from the
    windowed information matrix (:func:`sim.output.excitation.excitation_metrics`, at the
    control instants): its least, largest and last minimum eigenvalue, the whole run's
    extreme eigenvalues, the PE level ``alpha`` (1 % of the run's largest), the share of
    windows with PE at ``alpha`` and the longest interval over which it holds.
"""

from __future__ import annotations

import math
import re
from typing import Any, Mapping

import numpy as np

from sim.output import metrics as _m
from sim.output.excitation import EXCITATION_KEYS as _EXCITATION_KEYS
from sim.output.excitation import excitation_metrics, regressor_names
from sim.output import verdict as _verdict

__all__ = [
    "AXES",
    "METRIC_NAMES",
    "METRIC_FAMILIES",
    "metric_families",
    "RECOVERY_BAND_DEG",
    "SETTLING_BAND",
    "reference_edges",
    "scenario_metrics",
    "INPUT_REVERSAL_FRACTION",
    "INPUT_JUMP_WINDOW_S",
]

AXES = ("pitch", "roll", "yaw")

#: Settling band (fraction of the step), Eq. 11's 2 % criterion.
SETTLING_BAND = 0.02
#: Error band (deg) that defines "recovered" after the disturbance (Section V-E).
RECOVERY_BAND_DEG = 0.2
#: Hysteresis of the input reversal count, fraction of the input jump at the switch.
INPUT_REVERSAL_FRACTION = 0.05
#: Window after the disturbance in which the input jump is looked for (s).
INPUT_JUMP_WINDOW_S = 1.0

_DEG = 180.0 / math.pi
_NAN = math.nan
_TOL = 1e-9

#: Every metric key, in report order (each axis dict has all of them).
METRIC_NAMES = (
    "reference_step_deg", "switch_time_s", "step_deg", "overshoot_pct", "settling_time_s", "settled",
    "model_overshoot_pct", "model_settling_time_s", "output_reversals", "model_reversals",
    "rms_error_deg", "rms_window_start_s", "tracks", "lost_at_s", "rms_error_first_period_deg",
    "rms_error_first_half_deg", "max_abs_error_deg", "max_error_deg", "min_error_deg",
    "error_range_deg", "final_abs_error_deg", "error_peak_first_deg", "error_peak_last_deg", "error_peak_ratio",
    "error_peaks_decreasing", "max_abs_input_nm", "input_sign_changes_per_s",
    "input_reversals", "intersample_ripple_deg",
    "inertia_true", "inertia_estimate_initial", "inertia_estimate_final",
    "inertia_rel_error_final", "inertia_estimate_change", "inertia_estimate_drift_last_period",
    "inertia_estimate_mid", "inertia_estimate_min", "inertia_estimate_max",
    "theta_norm_initial", "theta_norm_mid", "theta_norm_max", "theta_norm_final",
    "parameter_change_max", "parameter_rel_error_final",
    "estimation_error_max", "estimation_error_max_late",
    "disturbance_time_s", "peak_error_after_disturbance_deg", "recovery_time_s",
    "peak_error_same_phase_before_deg", "rms_error_before_disturbance_deg",
    "disturbance_true_before", "disturbance_true_final", "disturbance_estimate_before",
    "disturbance_estimate_final", "disturbance_estimate_error_final",
    "input_before_disturbance_nm", "input_after_disturbance_nm",
    "inertia_estimate_at_disturbance", "inertia_estimate_min_after_disturbance",
    "inertia_estimate_drop_pct",
    "saturated_fraction", "max_voltage", "oscillation_pkpk_deg",
    *_EXCITATION_KEYS,
)

#: Metric families, family -> its keys (a partition of :data:`METRIC_NAMES`).  The first
#: four apply to every scenario; the others only where :func:`metric_families` finds their
#: signals.
METRIC_FAMILIES: Mapping[str, tuple[str, ...]] = {
    "reference": ("reference_step_deg",),
    "step_response": ("switch_time_s", "step_deg", "overshoot_pct", "settling_time_s",
                      "settled", "model_overshoot_pct", "model_settling_time_s",
                      "output_reversals", "model_reversals", "input_reversals"),
    "tracking": ("rms_error_deg", "rms_window_start_s", "tracks", "lost_at_s",
                 "rms_error_first_period_deg",
                 "rms_error_first_half_deg", "max_abs_error_deg", "max_error_deg",
                 "min_error_deg", "error_range_deg", "final_abs_error_deg",
                 "error_peak_first_deg", "error_peak_last_deg", "error_peak_ratio",
                 "error_peaks_decreasing"),
    "input": ("max_abs_input_nm", "input_sign_changes_per_s"),
    "intersample": ("intersample_ripple_deg",),
    "inertia": ("inertia_true", "inertia_estimate_initial", "inertia_estimate_final",
                "inertia_rel_error_final", "inertia_estimate_change",
                "inertia_estimate_drift_last_period", "inertia_estimate_mid",
                "inertia_estimate_min", "inertia_estimate_max", "theta_norm_initial",
                "theta_norm_mid", "theta_norm_max", "theta_norm_final"),
    "str_parameters": ("parameter_change_max", "parameter_rel_error_final"),
    "estimation_error": ("estimation_error_max", "estimation_error_max_late"),
    "disturbance": ("disturbance_time_s", "peak_error_after_disturbance_deg", "recovery_time_s",
                    "peak_error_same_phase_before_deg", "rms_error_before_disturbance_deg",
                    "disturbance_true_before", "disturbance_true_final",
                    "input_before_disturbance_nm", "input_after_disturbance_nm"),
    "disturbance_estimate": ("disturbance_estimate_before", "disturbance_estimate_final",
                             "disturbance_estimate_error_final"),
    "inertia_at_disturbance": ("inertia_estimate_at_disturbance",
                               "inertia_estimate_min_after_disturbance",
                               "inertia_estimate_drop_pct"),
    "actuator": ("saturated_fraction", "max_voltage", "oscillation_pkpk_deg"),
    "excitation": _EXCITATION_KEYS,
}

def _axis_motors() -> dict[str, tuple[int, ...]]:
    """Motors (columns of ``voltages``: F, B, R, L) whose voltage moves each axis: the nonzero
    entries of the rig's mixing ``tau = M V`` (:func:`generated.rig.motor_torques`)."""
    from generated import rig as _grig

    cols = [_grig.motor_torques([1.0 if j == k else 0.0 for j in range(4)], 1.0, 1.0, 1.0)
            for k in range(4)]
    return {a: tuple(k for k in range(4) if cols[k][i] != 0) for i, a in enumerate(AXES)}


#: Motors (columns of ``voltages``: F, B, R, L) serving each axis: pitch F, B; roll R, L; yaw
#: all four.
AXIS_MOTORS: Mapping[str, tuple[int, ...]] = _axis_motors()

_STR_PARAMS = ("a1", "a2", "b0", "b1")
_THETA_KEY = re.compile(r"theta\d+")
_EPS_KEYS = ("eps", "epsilon", "estimation_error")


# --------------------------------------------------------------------------------------------
# small helpers
# --------------------------------------------------------------------------------------------

def reference_edges(t, u_c) -> list[tuple[float, int, float]]:
    """Edges of a piecewise-constant reference: ``[(time, index, jump), ...]``.

    Parameters
    ----------
    t : array_like (n,)
        Times (s).
    u_c : array_like (n,)
        Reference of one axis (e.g. a column of ``SimResult.u_c``, radians).

    Returns
    -------
    list of (float, int, float)
        One ``(time, index, jump)`` per edge, in time order: ``index`` is the first sample at
        the new level, ``time = t[index]`` and ``jump = u_c[index] - u_c[index - 1]`` (same
        unit as ``u_c``).

    Notes
    -----
    An edge is a change larger than ``1e-12 max(1, max |u_c|)`` between two samples.  For the
    paper's square wave (Section V) the +5 -> -5 deg switch has ``jump = -10 deg`` (in
    radians here).
    """
    tt = np.asarray(t, dtype=float)
    uc = np.asarray(u_c, dtype=float)
    d = np.diff(uc)
    idx = np.nonzero(np.abs(d) > 1e-12 * max(1.0, float(np.max(np.abs(uc), initial=0.0))))[0]
    return [(float(tt[i + 1]), int(i + 1), float(d[i])) for i in idx]


def _half_period(edges, t_end) -> float:
    times = [e[0] for e in edges]
    if len(times) >= 2:
        return float(np.median(np.diff(times)))
    if len(times) == 1 and times[0] > 0:
        return float(times[0])
    return _NAN


def _win(t, t0, t1):
    """Index slice of the samples in ``[t0, t1]`` (inclusive, tolerance)."""
    i0 = int(np.searchsorted(t, t0 - _TOL, side="left"))
    i1 = int(np.searchsorted(t, t1 + _TOL, side="right"))
    return slice(i0, i1)


def _enough(t, t0, t1) -> bool:
    return t0 >= t[0] - _TOL and t1 <= t[-1] + _TOL and t1 - t0 > _TOL and \
        _win(t, t0, t1).stop - _win(t, t0, t1).start >= 2


def _reversals(v, hysteresis: float) -> int:
    """Number of direction reversals of ``v`` larger than ``hysteresis`` (zigzag count)."""
    v = np.asarray(v, dtype=float)
    if v.size < 3 or not hysteresis > 0:
        return 0
    count, direction, ref = 0, 0, float(v[0])   # direction: +1 rising, -1 falling, 0 unknown
    ext = ref
    for x in v[1:].tolist():
        if direction == 0:
            if x - ref > hysteresis:
                direction, ext = 1, x
            elif ref - x > hysteresis:
                direction, ext = -1, x
        elif direction == 1:
            if x > ext:
                ext = x
            elif ext - x > hysteresis:
                count, direction, ext = count + 1, -1, x
        else:
            if x < ext:
                ext = x
            elif x - ext > hysteresis:
                count, direction, ext = count + 1, 1, x
    return count


def _reversals_fast(v, hysteresis: float) -> int:
    """Vectorised pre-filter for :func:`_reversals`: drop samples that are not local extrema."""
    v = np.asarray(v, dtype=float)
    if v.size < 3:
        return 0
    dv = np.diff(v)
    nz = np.nonzero(dv)[0]
    if nz.size == 0:
        return 0
    s = np.sign(dv[nz])
    turn = nz[1:][s[1:] != s[:-1]]        # indices where the slope sign changes
    keep = np.unique(np.concatenate(([0], turn, [v.size - 1])))
    return _reversals(v[keep], hysteresis)


def _sign_changes(u) -> int:
    s = np.sign(np.asarray(u, dtype=float))
    s = s[s != 0]
    return int(np.count_nonzero(s[1:] != s[:-1])) if s.size > 1 else 0


def _value_before(t, v, t0):
    """``v`` at the last sample strictly before ``t0`` (nan if none)."""
    i = int(np.searchsorted(t, t0 - _TOL, side="left")) - 1
    return float(v[i]) if i >= 0 else _NAN


def _interp_at(t, v, t0):
    return float(np.interp(t0, t, v))


def _safe(fn, *args, **kw) -> float:
    """Call a :mod:`sim.output.metrics` function; nan when its window is not measurable."""
    try:
        return float(fn(*args, **kw))
    except ValueError:
        return _NAN


def _nan_to_inf(x: float, measurable: bool) -> float:
    return math.inf if measurable and math.isnan(x) else x


def metric_families(result) -> tuple[str, ...]:
    """The metric families (:data:`METRIC_FAMILIES` keys) that apply to ``result``.

    Parameters
    ----------
    result : SimResult
        A :class:`sim.output.results.SimResult` (or an object with its fields ``d``, ``estimates``,
        ``dt_plant``, ``dt_control``).

    Returns
    -------
    tuple of str
        In :data:`METRIC_FAMILIES` order.  Always ``'reference'``, ``'step_response'``,
        ``'tracking'`` and ``'input'``; further:

        * ``'intersample'``: the controller is sampled (``dt_control > dt_plant``);
        * ``'inertia'``: an ``'inertia_hat'`` estimate is logged;
        * ``'str_parameters'``: the STR estimates ``'a1', 'a2', 'b0', 'b1'`` are logged;
        * ``'estimation_error'``: an estimation-error log (``'eps'``) exists;
        * ``'disturbance'``: the disturbance torque is nonzero somewhere, or the controller
          estimates one (``'d_hat'``: a run too short to reach the step still has the family,
          with nan values = not measurable);
        * ``'disturbance_estimate'``: ``'disturbance'`` and a ``'d_hat'`` estimate;
        * ``'inertia_at_disturbance'``: ``'disturbance'`` and ``'inertia'``;
        * ``'actuator'``: motor voltages are recorded (rig plant);
        * ``'excitation'``: the adaptive law logs its regressor (``regressor1..n``,
          :mod:`sim.output.excitation`).

    Notes
    -----
    Applicability is read off the signals, never off the values: a family that applies but
    cannot be measured in a run (window outside the run) keeps its keys, with nan values.
    """
    est = getattr(result, "estimates", {}) or {}
    sampled = float(result.dt_control) > float(result.dt_plant) * (1 + 1e-9)
    d = np.asarray(result.d, dtype=float)
    disturbance = bool(np.any(np.abs(d) > 0)) or "d_hat" in est
    inertia = "inertia_hat" in est
    has = {"reference": True, "step_response": True, "tracking": True, "input": True,
           "intersample": sampled, "inertia": inertia,
           "str_parameters": all(k in est for k in _STR_PARAMS),
           "estimation_error": any(k in est for k in _EPS_KEYS),
           "disturbance": disturbance,
           "disturbance_estimate": disturbance and "d_hat" in est,
           "inertia_at_disturbance": disturbance and inertia,
           "actuator": getattr(result, "voltages", None) is not None,
           "excitation": bool(regressor_names(est))}
    return tuple(f for f in METRIC_FAMILIES if has[f])


# --------------------------------------------------------------------------------------------
# main entry
# --------------------------------------------------------------------------------------------

def scenario_metrics(result, *, half_period_s: float | None = None,
                     applicable_only: bool = False) -> dict[str, dict[str, float]]:
    """Metrics per axis of one scenario run (definitions in the module docstring).

    Parameters
    ----------
    result : SimResult
        A :class:`sim.output.results.SimResult` (or any object with the same fields: ``t``, ``y``,
        ``y_m``, ``u_c``, ``u``, ``d``, ``e``, ``estimates``, ``true_values``, ``sample_mask``,
        ``dt_plant``, ``dt_control``).  Angles in radians.
    half_period_s : float, optional
        Half period of the square-wave reference; default inferred from the edges of ``u_c``.
    applicable_only : bool
        Keep only the keys of the families of :func:`metric_families` (default False: every
        key of :data:`METRIC_NAMES`, nan where a family does not apply).

    Returns
    -------
    dict
        ``{axis: {metric: float}}`` for ``axis`` in ``('pitch', 'roll', 'yaw')``; every axis
        has every key of :data:`METRIC_NAMES` (nan = not measurable or not applicable, inf =
        not settled), or with ``applicable_only`` the keys of the applicable families, in
        :data:`METRIC_NAMES` order (nan = not measurable).

    Raises
    ------
    TypeError
        When ``applicable_only`` is not a bool.
    ValueError
        When ``result.t`` is not a 1-D time vector of at least 3 samples.

    Notes
    -----
    Inputs are in radians and N m with columns in the order pitch, roll, yaw; the returned
    angles are in degrees (``*_deg`` keys), torques in N m, times in s.  The tracking error
    is ``e = y - y_m`` as stored in ``result.e``.  Settling uses the 2 % band of Eq. 11
    (:data:`SETTLING_BAND`); recovery after the Section V-E disturbance uses
    :data:`RECOVERY_BAND_DEG`.
    """
    if not isinstance(applicable_only, bool):
        raise TypeError(f"applicable_only: expected a bool, got {type(applicable_only).__name__}")
    t = np.asarray(result.t, dtype=float)
    if t.ndim != 1 or t.size < 3:
        raise ValueError(f"result: expected a time vector of at least 3 samples, got shape "
                         f"{t.shape}")
    T = float(t[-1])
    mask = np.asarray(getattr(result, "sample_mask", np.ones_like(t, dtype=bool)), dtype=bool)
    sampled = float(result.dt_control) > float(result.dt_plant) * (1 + 1e-9)
    d_all = np.asarray(result.d, dtype=float)
    nz = np.nonzero(np.any(np.abs(d_all) > 0, axis=1))[0]
    t_d = float(t[nz[0]]) if nz.size else _NAN
    out = {}
    for j, axis in enumerate(AXES):
        out[axis] = _axis_metrics(result, j, axis, t, T, mask, sampled, t_d, half_period_s)
    if applicable_only:
        keep = {k for f in metric_families(result) for k in METRIC_FAMILIES[f]}
        out = {axis: {k: v for k, v in m.items() if k in keep} for axis, m in out.items()}
    return out


def _axis_metrics(r, j, axis, t, T, mask, sampled, t_d, half_period_s) -> dict[str, float]:
    m = {k: _NAN for k in METRIC_NAMES}
    y = np.asarray(r.y, dtype=float)[:, j]
    ym = np.asarray(r.y_m, dtype=float)[:, j]
    uc = np.asarray(r.u_c, dtype=float)[:, j]
    u = np.asarray(r.u, dtype=float)[:, j]
    e = np.asarray(r.e, dtype=float)[:, j]
    # error signal on which tracking is judged: samples only for the STR
    te, ee = (t[mask], e[mask]) if sampled else (t, e)

    m["reference_step_deg"] = float(np.max(uc) - np.min(uc)) * _DEG
    edges = reference_edges(t, uc)
    H = float(half_period_s) if half_period_s is not None else _half_period(edges, T)
    P = 2.0 * H
    # half-open windows [t0, t0 + H): stop half a plant step before the next edge
    half = 0.5 * float(r.dt_plant)
    Hm = H - half

    # ---- step response on the last downward edge with a full half period after it
    cand = [ed for ed in edges if ed[2] < 0 and T - ed[0] >= H - 1e-6] if math.isfinite(H) else []
    if cand:
        ts, i_s, jump = cand[-1]
        t1 = ts + Hm
        y0, y1 = float(uc[i_s - 1]), float(uc[i_s])
        m["switch_time_s"] = ts
        m["step_deg"] = jump * _DEG
        po, st = _m.step_response_metrics(t, y, t_step=ts, y_initial=y0, y_final=y1,
                                          t_end=t1, band=SETTLING_BAND)
        m["overshoot_pct"], m["settling_time_s"] = po, _nan_to_inf(st, True)
        m["settled"] = 0.0 if math.isnan(st) else 1.0
        pom, stm = _m.step_response_metrics(t, ym, t_step=ts, y_initial=y0, y_final=y1,
                                            t_end=t1, band=SETTLING_BAND)
        m["model_overshoot_pct"], m["model_settling_time_s"] = pom, _nan_to_inf(stm, True)
        w = _win(t, ts, t1)
        hyst = SETTLING_BAND * abs(jump)
        m["output_reversals"] = float(_reversals_fast(y[w], hyst))
        m["model_reversals"] = float(_reversals_fast(ym[w], hyst))
        du = abs(float(u[i_s]) - float(u[i_s - 1]))
        m["input_reversals"] = float(_reversals_fast(u[w], INPUT_REVERSAL_FRACTION * du)) \
            if du > 0 else 0.0
        if sampled:
            ws = _win(t, ts + H / 2.0, t1)
            idx = np.nonzero(mask)[0]
            pos = np.clip(np.searchsorted(idx, np.arange(t.size), side="right") - 1, 0, None)
            last = idx[pos]
            ripple = np.abs(y - y[last])
            m["intersample_ripple_deg"] = float(np.max(ripple[ws])) * _DEG

    # ---- tracking error
    # an edge in the last second (the paper: at t = T = 60 s) starts a phase the run does not
    # show: the end-of-run windows stop half a plant step before it
    tail = min(1.0, 0.05 * (T - float(t[0])))
    late_edges = [ed[0] for ed in edges if ed[0] > T - tail - _TOL]
    T_eff = min(late_edges) - half if late_edges else T
    w0 = max(float(t[0]), T - P) if math.isfinite(P) and T >= P - 1e-9 else float(t[0])
    m["rms_window_start_s"] = w0
    m["rms_error_deg"] = _safe(_m.rms, te, ee, t0=w0, t1=T_eff) * _DEG
    m["tracks"] = _verdict.tracks(m["rms_error_deg"])
    keep = te <= T_eff + _TOL
    m["lost_at_s"] = _verdict.lost_at(te[keep], ee[keep] * _DEG, _verdict.TRACKING_BOUND_DEG,
                                      min_duration=H if math.isfinite(H) else 0.0)
    if math.isfinite(P):
        m["rms_error_first_period_deg"] = _safe(_m.rms, te, ee, t0=t[0],
                                                t1=min(P - half, T_eff)) * _DEG
        m["rms_error_first_half_deg"] = _safe(_m.rms, te, ee, t0=t[0],
                                              t1=min(Hm, T_eff)) * _DEG
    seen = ee[te <= T_eff + _TOL]
    m["max_abs_error_deg"] = float(np.max(np.abs(seen))) * _DEG
    m["max_error_deg"] = float(np.max(seen)) * _DEG
    m["min_error_deg"] = float(np.min(seen)) * _DEG
    m["error_range_deg"] = m["max_error_deg"] - m["min_error_deg"]
    wt = _win(te, T - tail, T_eff)
    if wt.stop > wt.start:
        m["final_abs_error_deg"] = float(np.max(np.abs(ee[wt]))) * _DEG
    if math.isfinite(H):
        peaks = []
        for ts_i, _, _ in edges:
            if T - ts_i >= H - 1e-6:
                ww = _win(te, ts_i, ts_i + Hm)
                if ww.stop > ww.start:
                    peaks.append(float(np.max(np.abs(ee[ww]))) * _DEG)
        if len(peaks) >= 2:
            m["error_peak_first_deg"], m["error_peak_last_deg"] = peaks[0], peaks[-1]
            m["error_peak_ratio"] = peaks[-1] / peaks[0] if peaks[0] > 0 else _NAN
            m["error_peaks_decreasing"] = float(all(b <= a * (1 + 1e-9)
                                                    for a, b in zip(peaks, peaks[1:])))

    # ---- input
    m["max_abs_input_nm"] = float(np.max(np.abs(u)))
    m["input_sign_changes_per_s"] = _sign_changes(u[mask] if sampled else u) / max(T - t[0], _TOL)

    # ---- estimates
    est: Mapping[str, Any] = getattr(r, "estimates", {}) or {}
    true: Mapping[str, Any] = getattr(r, "true_values", {}) or {}
    ih = est.get("inertia_hat")
    if ih is not None:
        ih = np.asarray(ih, dtype=float)[:, j]
        i_true = float(true["inertia_hat"][j]) if "inertia_hat" in true else _NAN
        m["inertia_true"] = i_true
        m["inertia_estimate_initial"] = float(ih[0])
        m["inertia_estimate_final"] = float(ih[-1])
        m["inertia_rel_error_final"] = (ih[-1] - i_true) / i_true
        m["inertia_estimate_change"] = (ih[-1] - ih[0]) / ih[0] if ih[0] != 0 else _NAN
        if math.isfinite(P) and T - P >= t[0] - 1e-9:
            m["inertia_estimate_drift_last_period"] = (ih[-1] - _interp_at(t, ih, T - P)) / i_true
        t_mid = 0.5 * (float(t[0]) + T)
        m["inertia_estimate_mid"] = _interp_at(t, ih, t_mid)
        m["inertia_estimate_min"], m["inertia_estimate_max"] = float(ih.min()), float(ih.max())
        names = sorted((k for k in est if _THETA_KEY.fullmatch(k)), key=lambda k: int(k[5:]))
        names = names or [k for k in _STR_PARAMS if k in est]
        if names:
            norm = np.sqrt(sum(np.asarray(est[k], dtype=float)[:, j] ** 2 for k in names))
            m["theta_norm_initial"], m["theta_norm_final"] = float(norm[0]), float(norm[-1])
            m["theta_norm_mid"] = _interp_at(t, norm, t_mid)
            m["theta_norm_max"] = float(norm.max())
    if all(k in est for k in _STR_PARAMS):
        th = np.stack([np.asarray(est[k], dtype=float)[:, j] for k in _STR_PARAMS], axis=1)
        m["parameter_change_max"] = float(np.max(np.abs(th[-1] - th[0])))
        if all(k in true for k in _STR_PARAMS):
            tv = np.array([float(true[k][j]) for k in _STR_PARAMS])
            m["parameter_rel_error_final"] = float(np.max(np.abs(th[-1] - tv) / np.abs(tv)))
    eps_key = next((k for k in _EPS_KEYS if k in est), None)
    if eps_key is not None:
        eps = np.asarray(est[eps_key], dtype=float)[:, j]
        te_, eps_s = (t[mask], eps[mask]) if sampled else (t, eps)
        m["estimation_error_max"] = float(np.max(np.abs(eps_s)))
        wl = _win(te_, w0, T)
        if wl.stop > wl.start:
            m["estimation_error_max_late"] = float(np.max(np.abs(eps_s[wl])))

    # ---- disturbance (Section V-E)
    if math.isfinite(t_d) and math.isfinite(H):
        m["disturbance_time_s"] = t_d
        t1 = min(t_d + Hm, T)
        if _enough(t, t_d, t1):
            m["peak_error_after_disturbance_deg"] = _safe(_m.peak_abs, te, ee, t0=t_d, t1=t1) * _DEG
            rec = _safe(_m.recovery_time, te, ee, t0=t_d, t1=t1,
                        threshold=RECOVERY_BAND_DEG / _DEG)
            m["recovery_time_s"] = _nan_to_inf(rec, True)
        if _enough(t, t_d - P, t_d - P + Hm):
            m["peak_error_same_phase_before_deg"] = _safe(
                _m.peak_abs, te, ee, t0=t_d - P, t1=t_d - P + Hm) * _DEG
        if _enough(t, t_d - H, t_d - half):
            m["rms_error_before_disturbance_deg"] = _safe(_m.rms, te, ee, t0=t_d - H,
                                                          t1=t_d - half) * _DEG
        d = np.asarray(r.d, dtype=float)[:, j]
        m["disturbance_true_before"] = _value_before(t, d, t_d)
        m["disturbance_true_final"] = float(d[-1])
        dh = est.get("d_hat")
        if dh is not None:
            dh = np.asarray(dh, dtype=float)[:, j]
            m["disturbance_estimate_before"] = _value_before(t, dh, t_d)
            m["disturbance_estimate_final"] = float(dh[-1])
            m["disturbance_estimate_error_final"] = float(dh[-1] - d[-1])
        m["input_before_disturbance_nm"] = _value_before(t, u, t_d)
        wj = _win(t, t_d, min(t_d + INPUT_JUMP_WINDOW_S, T))
        if wj.stop > wj.start:
            seg = u[wj]
            m["input_after_disturbance_nm"] = float(seg[np.argmax(np.abs(seg))])
        if ih is not None:
            i_d = _interp_at(t, ih, t_d)
            m["inertia_estimate_at_disturbance"] = i_d
            wd = _win(t, t_d, t1)
            if wd.stop > wd.start:
                lo = float(np.min(ih[wd]))
                m["inertia_estimate_min_after_disturbance"] = lo
                m["inertia_estimate_drop_pct"] = 100.0 * (i_d - lo) / i_d if i_d else _NAN

    # ---- actuator (rig plant)
    volts = getattr(r, "voltages", None)
    if volts is not None:
        v = np.asarray(volts, dtype=float)[:, list(AXIS_MOTORS[axis])]
        lo, hi = r.voltage_limits
        at_limit = np.any((np.abs(v - lo) <= 1e-9) | (np.abs(v - hi) <= 1e-9), axis=1)
        m["saturated_fraction"] = float(np.mean(at_limit))
        m["max_voltage"] = float(np.max(v))
        if math.isfinite(H) and _enough(t, T - H / 4, T - half):
            w = _win(t, T - H / 4, T - half)    # not the last sample (it may sit on a switch)
            m["oscillation_pkpk_deg"] = float(np.ptp(e[w])) * _DEG

    # ---- excitation of the adaptive law's regressor (windows of one reference period)
    names = regressor_names(est)
    if names:
        phi = np.stack([np.asarray(est[k], dtype=float)[:, j] for k in names], axis=1)
        window = P if math.isfinite(P) and P <= T else T / 2
        tt, ph = (t[mask], phi[mask]) if sampled else (t, phi)
        m.update(excitation_metrics(tt, ph, window_s=window))
    return m
