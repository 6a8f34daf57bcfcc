"""Scenario results: from an engine run to a :class:`SimResult`, its metrics and its files.

One public way from a simulation to what is reported about it::

    traj = sim.engine.simulate(loop, ...)                     # engine run
    result = result_from_trajectory(traj, scenario=..., plant=..., true_values=...,
                                    steps_per_period=loop.steps_per_period,
                                    params_source=params.source)
    metrics = result.metrics()                                # {axis: {metric: float}}
    response = result.to_timeresponse()                       # python-control TimeResponseData

and the JSON form of the metrics (``metrics.json``), written by :func:`metrics_to_json` and read
back by :func:`read_metrics` to the very same floats.

``metrics.json`` encoding (:data:`METRICS_SCHEMA_VERSION`)
---------------------------------------------------------
``{"schema_version": 2, "non_finite": {...}, "scenarios": {id: {axis: {metric: value}}},
"diverged": {id: message}}``.  Each scenario holds only the metric families that apply to it
(:func:`sim.output.evaluate.metric_families`).  Finite values are JSON numbers; the non-finite ones
are the JSON strings of :data:`NON_FINITE` and keep their meaning:

* ``"inf"``: measurable, but not settled / never recovered within its window;
* ``"nan"``: not measurable in this run (a window outside the run, too few edges);
* ``"-inf"``: kept as such (no metric produces it today).

``null`` is never written.  Units as measured: angles in degrees, torques in N m, times in s.

This module loads NumPy only (python-control inside :meth:`SimResult.to_timeresponse`); it never
imports SymPy, CasADi or matplotlib.
"""

from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Mapping

import numpy as np

__all__ = [
    "AXES",
    "SIGNAL_UNITS",
    "SimResult",
    "result_from_trajectory",
    "distinct_u_cmd",
    "METRICS_SCHEMA_VERSION",
    "NON_FINITE",
    "encode_metrics",
    "decode_metrics",
    "metrics_to_json",
    "read_metrics",
]

#: Per-axis column order of every ``(N, 3)`` array.
AXES = ("pitch", "roll", "yaw")
#: Plant-state labels in Eq. 7 order (``x = [phi, phi_dot, theta, theta_dot, psi, psi_dot]``).
_STATE_LABELS = tuple(f"{a}.{q}" for a in AXES for q in ("angle", "rate"))
#: Units of the signals and estimates of :meth:`SimResult.to_timeresponse` (SI, as stored);
#: an estimate whose unit depends on the controller's parametrization is not listed.
SIGNAL_UNITS = {
    "y": "rad", "y_m": "rad", "u": "N m", "u_c": "rad", "d": "N m", "u_cmd": "N m",
    "angle": "rad", "rate": "rad/s",
    "inertia_hat": "kg m^2", "d_hat": "N m", "u_mrac": "N m", "u_d": "N m",
    "b0_hat": "1/(kg m^2)", "eps": "rad",
    # the STR (Eqs. 20-27): A(q) = q^2 + a1 q + a2, B(q) = b0 q + b1 from N m to rad,
    # R(q) = q + r1, S and T from rad to N m
    "a1": "1", "a2": "1", "b0": "rad/(N m)", "b1": "rad/(N m)", "r1": "1",
    "s0": "N m/rad", "s1": "N m/rad", "t0": "N m/rad", "t1": "N m/rad",
}
#: The full-state MRAC law u = theta1 u_c - theta2 x1 - theta3 x2 (Eq. 33; MRAC-DR too).
_FSF_THETA_UNITS = {"theta1": "N m/rad", "theta2": "N m/rad", "theta3": "N m s/rad"}


def _labelled(name: str, unit: str | None) -> str:
    """``'pitch.u'`` -> ``'pitch.u (N m)'`` (unchanged without a unit)."""
    return f"{name} ({unit})" if unit else name


#: Columns of ``x`` holding the angles ``y = [pitch, roll, yaw]``.
_ANGLE_COLUMNS = [0, 2, 4]


# --------------------------------------------------------------------------------------------
# SimResult
# --------------------------------------------------------------------------------------------

@dataclass(frozen=True, eq=False)
class SimResult:
    """Result of one scenario run (one row per plant sample, radians inside).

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
        Torque applied to the plant (after the controller's low-pass and any actuator, before
        the disturbance), N m, held on ``[t_i, t_{i+1})``.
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
    u_cmd : ndarray (N, nc), optional
        Command of the controller before the plant-side actuator (``nc = 3`` torques unless
        an actuator takes other commands).  Default None: the same array as ``u`` (no
        actuator), which the attribute then holds.
    voltages : ndarray (N, 4), optional
        Rig plant (:mod:`sim.plants.rig`): the amplifier output voltages ``V_F, V_B, V_R, V_L``
        (V); ``u`` then holds the torques the motors produce, ``M V`` per axis.  None otherwise.
    voltage_limits : (float, float), optional
        The amplifier range ``(v_min, v_max)`` (V) with ``voltages``.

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
    u_cmd: np.ndarray | None = None
    voltages: np.ndarray | None = None
    voltage_limits: tuple[float, float] | None = None

    def __post_init__(self):
        if self.u_cmd is None:
            object.__setattr__(self, "u_cmd", self.u)

    def metrics(self, *, half_period_s: float | None = None) -> dict[str, dict[str, float]]:
        """The scenario metrics of this run, only the families that apply.

        Parameters
        ----------
        half_period_s : float, optional
            Half period of the square-wave reference; default inferred from ``u_c``.

        Returns
        -------
        dict
            ``{axis: {metric: float}}``, :func:`sim.output.evaluate.scenario_metrics` with
            ``applicable_only=True`` (nan = not measurable, inf = not settled / never
            recovered; definitions in :mod:`sim.output.evaluate`).
        """
        from sim.output.evaluate import scenario_metrics

        return scenario_metrics(self, half_period_s=half_period_s, applicable_only=True)

    def to_timeresponse(self):
        """This run as a python-control ``TimeResponseData`` with labelled signals.

        Returns
        -------
        control.TimeResponseData
            Every label carries its unit: ``time`` = :attr:`t` (s); ``outputs`` (6, N):
            ``'pitch (rad)', 'roll (rad)', 'yaw (rad)'`` (:attr:`y`) then ``'pitch.y_m
            (rad)', ...``; ``inputs``: ``'<axis>.u (N m)'`` (:attr:`u`), ``'<axis>.u_c
            (rad)'``, ``'<axis>.d (N m)'`` and, when it differs from ``u``, ``'<axis>.u_cmd
            (N m)'`` (``'u_cmd[i]'``, no unit stated, when there are not three commands); ``states``: the plant state ``'pitch.angle (rad)', 'pitch.rate
            (rad/s)', 'roll.angle (rad)', ...`` (:attr:`x`, Eq. 7 order) then every estimate
            ``'<axis>.<name> (<unit>)'`` (estimates in :attr:`estimates` order, axes inner;
            the unit is left out where it depends on the controller's parametrization, see
            :data:`SIGNAL_UNITS`).  ``params`` holds ``dt_plant``, ``dt_control``,
            ``params_source``, ``units`` (label without unit -> unit) and the true values as
            ``'<axis>.<name>'``; ``sysname`` and ``title`` name the scenario.

        Notes
        -----
        SI units as stored (rad, rad/s, N m); python-control's convention of one row per
        signal, so ``response.outputs[0]`` is ``y[:, 0]``.  python-control is imported here,
        not when :mod:`sim.output.results` is.
        """
        import control  # lazy: only this method needs python-control

        units = dict(SIGNAL_UNITS)
        if "b0_hat" not in self.estimates:          # output-feedback thetas: other units
            units.update(_FSF_THETA_UNITS)
        names: dict[str, str] = {}                  # label without unit -> unit

        def lab(name, kind):
            unit = units.get(kind)
            if unit:
                names[name] = unit
            return _labelled(name, unit)

        outputs = np.vstack([np.asarray(self.y, float).T, np.asarray(self.y_m, float).T])
        out_labels = [lab(a, "y") for a in AXES] + [lab(f"{a}.y_m", "y_m") for a in AXES]
        blocks = [("u", self.u), ("u_c", self.u_c), ("d", self.d)]
        in_labels = [lab(f"{a}.{k}", k) for k, _ in blocks for a in AXES]
        if distinct_u_cmd(self):
            blocks.append(("u_cmd", self.u_cmd))
            n_cmd = np.shape(self.u_cmd)[1]
            # three commands are torques; any other width has no stated unit
            in_labels += [lab(c, "u_cmd" if n_cmd == len(AXES) else None)
                          for c in _command_labels(n_cmd)]
        inputs = np.vstack([np.asarray(v, float).T for _, v in blocks])
        states = [np.asarray(self.x, float).T]
        st_labels = [lab(name, name.split(".")[1]) for name in _STATE_LABELS]
        for k, v in self.estimates.items():
            states.append(np.asarray(v, float).T)
            st_labels += [lab(f"{a}.{k}", k) for a in AXES]
        params = {"dt_plant": float(self.dt_plant), "dt_control": float(self.dt_control),
                  "params_source": str(self.params_source), "units": names}
        for k, v in self.true_values.items():
            params.update({f"{a}.{k}": float(x) for a, x in zip(AXES, v)})
        name = f"{self.scenario} ({self.plant} plant)"
        return control.TimeResponseData(
            np.asarray(self.t, float), outputs, states=np.vstack(states), inputs=inputs,
            output_labels=out_labels, input_labels=in_labels, state_labels=st_labels,
            issiso=False, title=name, sysname=str(self.scenario), params=params)


def result_from_trajectory(traj, *, scenario: str, plant: str,
                           true_values: Mapping[str, tuple[float, float, float]],
                           steps_per_period: int, params_source: str) -> SimResult:
    """The :class:`SimResult` of an engine run (:func:`sim.engine.simulate`).

    Parameters
    ----------
    traj : sim.engine.Trajectory
        The engine run: ``t``, ``x`` (N, 6), ``u`` (applied), ``reference``, ``disturbance``,
        ``log`` with ``log_names`` ``'<axis>.<signal>'`` (at least ``'<axis>.y_m'`` on all three
        axes), ``plant_dt``, ``control_dt``; optionally ``u_cmd`` (the commanded input, when
        the engine records it apart from the applied one).
    scenario : str
        Scenario id.
    plant : str
        Plant kind (``'nonlinear'`` or ``'linear'``).
    true_values : dict of str -> sequence of 3 floats
        True value per axis of the estimated quantities (e.g.
        ``sim.studies.scenarios.ScenarioRun.true_values``); only the names that are logged on all
        three axes are kept.
    steps_per_period : int
        Plant steps per control period (``ClosedLoop.steps_per_period``): the sampling mask.
    params_source : str
        ``ParameterSet.source`` of the run.

    Returns
    -------
    SimResult
        Every per-axis log on all three axes becomes an estimate except ``y_m`` (the model
        output) and ``e`` (recomputed at the plant rate as ``y - y_m``).

    Raises
    ------
    TypeError
        When ``steps_per_period`` is not an int or ``true_values`` not a mapping.
    ValueError
        When ``steps_per_period < 1`` or the trajectory has no ``'<axis>.y_m'`` log on every
        axis.
    """
    if isinstance(steps_per_period, bool) or not isinstance(steps_per_period,
                                                            (int, np.integer)):
        raise TypeError(f"steps_per_period: expected an int, got "
                        f"{type(steps_per_period).__name__}")
    if steps_per_period < 1:
        raise ValueError(f"steps_per_period: must be >= 1, got {steps_per_period}")
    if not isinstance(true_values, Mapping):
        raise TypeError(f"true_values: expected a mapping name -> 3 floats, got "
                        f"{type(true_values).__name__}")
    log = np.asarray(traj.log)
    per_axis: dict[str, list] = {}
    for j, n in enumerate(traj.log_names):
        axis, _, sig = n.partition(".")
        if axis in AXES:
            per_axis.setdefault(sig, [None, None, None])[AXES.index(axis)] = j
    stacked = {k: _axis_columns(log, v) for k, v in per_axis.items()
               if all(c is not None for c in v)}
    if "y_m" not in stacked:
        raise ValueError("traj: no reference-model output log '<axis>.y_m' on every axis "
                         f"(logs: {', '.join(traj.log_names) or 'none'})")
    x = np.asarray(traj.x)
    y = _axis_columns(x, _ANGLE_COLUMNS)
    y_m = stacked.pop("y_m")
    stacked.pop("e", None)  # e is recomputed at the plant rate below
    true = {k: tuple(float(c) for c in v) for k, v in true_values.items() if k in stacked}
    t = np.asarray(traj.t)
    # controller sampling instants: plant samples i with i % steps_per_period == 0 (read off
    # the times, so that a decimated record, simulate(record_every=k), keeps the right ones)
    if int(steps_per_period) == 1:       # i % 1 == 0 for every sample
        mask = np.ones(t.shape, dtype=bool)
    else:
        i = np.rint(t / float(traj.plant_dt)).astype(np.int64)
        mask = (i % int(steps_per_period)) == 0
    u_cmd = getattr(traj, "u_cmd", None)
    return SimResult(
        scenario=str(scenario), plant=str(plant), t=t, x=x, y=y, y_m=y_m, u_c=traj.reference,
        u=traj.u, d=traj.disturbance, e=y - y_m, estimates=stacked, true_values=true,
        sample_mask=mask, dt_plant=float(traj.plant_dt), dt_control=float(traj.control_dt),
        params_source=str(params_source), u_cmd=None if u_cmd is None else np.asarray(u_cmd))


def _axis_columns(a: np.ndarray, cols) -> np.ndarray:
    """``a[:, cols]`` for the three per-axis columns ``cols``: a strided view of ``a`` (no
    copy) when they are equally spaced (every engine log is: the axes' logs interleave with
    one stride), else a copy."""
    c0, c1, c2 = (int(c) for c in cols)
    step = c1 - c0
    if step > 0 and c2 - c1 == step:
        return a[:, c0:c2 + 1:step]
    return a[:, [c0, c1, c2]]


def _command_labels(n: int) -> list[str]:
    return [f"{a}.u_cmd" for a in AXES] if n == len(AXES) else [f"u_cmd[{i}]" for i in range(n)]


def distinct_u_cmd(result) -> bool:
    """Whether a result's commanded input differs from the applied one.

    Parameters
    ----------
    result : SimResult
        A result (any object with ``u`` and optionally ``u_cmd``).

    Returns
    -------
    bool
        False when ``u_cmd`` is missing, None, the ``u`` array itself or equal to it element
        by element (no actuator between controller and plant).
    """
    u_cmd = getattr(result, "u_cmd", None)
    return u_cmd is not None and u_cmd is not result.u and not np.array_equal(u_cmd, result.u)


# --------------------------------------------------------------------------------------------
# metrics.json
# --------------------------------------------------------------------------------------------

#: Version of the ``metrics.json`` layout (2: non-finite values as strings, applicable
#: families only; the unversioned layout before wrote ``null`` for both nan and inf).
METRICS_SCHEMA_VERSION = 2

#: JSON strings of the non-finite values and their meaning.
NON_FINITE: Mapping[str, str] = {
    "inf": "measurable, but not settled / never recovered within its window",
    "-inf": "negative infinity (no metric produces it today)",
    "nan": "not measurable in this run (window outside the run, too few edges)",
}
_DECODE = {"inf": math.inf, "-inf": -math.inf, "nan": math.nan}


def _encode_value(v):
    if isinstance(v, (bool, np.bool_)):
        return bool(v)
    if isinstance(v, (float, np.floating)):
        v = float(v)
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return v
    if isinstance(v, (int, np.integer)):
        return int(v)
    if isinstance(v, Mapping):
        return {str(k): _encode_value(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_encode_value(x) for x in v]
    return v


def encode_metrics(metrics):
    """Metrics (nested dicts of floats) as JSON-ready values, non-finite floats as strings.

    Parameters
    ----------
    metrics : dict, list or float
        E.g. ``{scenario: {axis: {metric: float}}}``; NumPy scalars are accepted.

    Returns
    -------
    dict, list, float, int or str
        The same structure with keys as str, ``nan -> "nan"``, ``inf -> "inf"``,
        ``-inf -> "-inf"`` (:data:`NON_FINITE`); finite floats and ints unchanged.
    """
    return _encode_value(metrics)


def _decode_value(v, where: str):
    if isinstance(v, bool):
        return v
    if isinstance(v, (int, float)):
        return float(v)
    if isinstance(v, str):
        if v in _DECODE:
            return _DECODE[v]
        raise ValueError(f"{where}: expected a number or one of "
                         f"{', '.join(map(repr, NON_FINITE))}, got {v!r}")
    if isinstance(v, Mapping):
        return {k: _decode_value(x, f"{where}.{k}") for k, x in v.items()}
    if isinstance(v, list):
        return [_decode_value(x, f"{where}[{i}]") for i, x in enumerate(v)]
    if v is None:
        raise ValueError(f"{where}: null is not a metric value (write 'nan' for not measurable, "
                         f"'inf' for not settled)")
    raise TypeError(f"{where}: unexpected {type(v).__name__} in metrics")


def decode_metrics(data, *, where: str = "metrics"):
    """Inverse of :func:`encode_metrics`: numbers as floats, ``"inf"/"-inf"/"nan"`` as floats.

    Parameters
    ----------
    data : dict, list, number or str
        Decoded JSON of a metrics tree.
    where : str
        Name of the tree in error messages (default ``'metrics'``).

    Returns
    -------
    dict, list or float
        Every number as a float (``bool`` kept).

    Raises
    ------
    ValueError
        When a value is ``null`` or a string other than those of :data:`NON_FINITE` (the
        message gives its place, e.g. ``metrics.mrac_dr.pitch.recovery_time_s``).
    TypeError
        When ``data`` holds something JSON metrics never hold.
    """
    return _decode_value(data, where)


def metrics_to_json(metrics: Mapping, *, diverged: Mapping[str, str] | None = None,
                    extra: Mapping | None = None, verdicts: Mapping | None = None) -> str:
    """The ``metrics.json`` text of a run (layout in the module docstring).

    Parameters
    ----------
    metrics : dict
        ``{scenario: {axis: {metric: float}}}`` (:meth:`SimResult.metrics` per scenario).
    diverged : dict of str -> str, optional
        Scenario id -> divergence message.
    extra : dict, optional
        Further top-level keys merged into the document (values encoded the same way; not
        ``'schema_version'``, ``'non_finite'``, ``'scenarios'``, ``'diverged'`` or
        ``'verdicts'``).
    verdicts : dict, optional
        The ``'verdicts'`` key as it is (:func:`sim.output.verdict.verdicts_json`: stable / tracks /
        lost at, per scenario and axis; plain JSON, ``"nan"`` for not measurable).

    Returns
    -------
    str
        Indented JSON, ending with a newline.

    Raises
    ------
    TypeError
        When ``metrics`` is not a mapping.
    ValueError
        When ``extra`` redefines a reserved key.
    """
    if not isinstance(metrics, Mapping):
        raise TypeError(f"metrics: expected a mapping scenario -> axis -> metric, got "
                        f"{type(metrics).__name__}")
    doc = {"schema_version": METRICS_SCHEMA_VERSION, "non_finite": dict(NON_FINITE),
           "scenarios": encode_metrics(metrics), "diverged": dict(diverged or {})}
    if verdicts is not None:
        doc["verdicts"] = dict(verdicts)
    if extra:
        clash = sorted(set(extra) & set(doc))
        if clash:
            raise ValueError(f"extra: reserved key(s) {', '.join(clash)}")
        doc.update(encode_metrics(dict(extra)))
    return json.dumps(doc, indent=2, allow_nan=False) + "\n"


def read_metrics(path) -> dict:
    """Read a ``metrics.json`` written by :func:`metrics_to_json` back to the same floats.

    Parameters
    ----------
    path : str or os.PathLike
        The file.

    Returns
    -------
    dict
        ``{'schema_version': int, 'scenarios': {id: {axis: {metric: float}}},
        'diverged': {id: str}, ...}`` with ``inf`` / ``-inf`` / ``nan`` restored; further
        top-level keys (``extra``) decoded the same way, ``non_finite`` as written.

    Raises
    ------
    FileNotFoundError
        When the file does not exist.
    ValueError
        When the file is not JSON, has no or another ``schema_version`` than
        :data:`METRICS_SCHEMA_VERSION`, or holds a value that is neither a number nor a string
        of :data:`NON_FINITE` (messages name the file).
    """
    p = Path(os.fspath(path))
    try:
        doc = json.loads(p.read_text())
    except json.JSONDecodeError as exc:
        raise ValueError(f"{p}: not a JSON file ({exc})") from None
    if not isinstance(doc, dict) or "scenarios" not in doc:
        raise ValueError(f"{p}: not a metrics file (no 'scenarios')")
    version = doc.get("schema_version")
    if version != METRICS_SCHEMA_VERSION:
        found = "no schema_version (written before versioning, null for nan and inf)" \
            if version is None else f"schema_version {version!r}"
        raise ValueError(f"{p}: {found}; this reader reads metrics schema version "
                         f"{METRICS_SCHEMA_VERSION}")
    out = {}
    for key, value in doc.items():
        if key in ("schema_version", "non_finite", "diverged", "verdicts"):
            out[key] = value
        else:
            try:
                out[key] = decode_metrics(value, where=key)
            except (ValueError, TypeError) as exc:
                raise type(exc)(f"{p}: {exc}") from None
    return out
