"""Robust proportional state feedback by LMIs: one gain per axis for every inertia in an interval.

The paper's proportional controller (Section IV-A, Eq. 11-19) places the poles of the design
plant ``1/(I s^2)`` for one inertia; on the Section V-A plant, whose inertias differ (erratum
E3), it misses its own specs.  This module computes, per axis, a state-feedback gain ``K`` that
*guarantees* the specs for every inertia ``I`` in ``[I_min, I_max]``, and checks the result.

Method
------
Per axis the design plant (Eq. 13) is ``x' = A x + B(I) u`` with ``x = [angle, rate]`` (rad,
rad/s), ``A = [[0, 1], [0, 0]]`` and ``B(I) = [0, 1/I]^T``.  ``B`` is affine in ``1/I``, so the
plants of the interval are the convex hull of the two vertices ``B(I_min)`` and ``B(I_max)``.
The law is the paper's ``u = N u_c - K x`` with ``N = k1`` (Eq. 14-19), i.e. ``u = -K e`` in
the error coordinates ``e = x - [u_c, 0]``.

With ``Y = K X`` and one ``X = X^T > 0`` common to both vertices (quadratic D-stability,
Chilali & Gahinet 1996), the closed-loop poles of ``A - B(I) K`` lie in the region for *every*
``I`` of the interval when, at each vertex ``B``, with ``M = A X - B Y``:

* decay rate ``alpha = 4 / Ts`` (every pole has ``Re s < -alpha``; Ts the 2 % settling time of
  Section IV-A): ``M + M^T + 2 alpha X < 0``;
* damping sector from PO (Eq. 11 with its minus sign, erratum E1): ``zeta_min =
  -ln(PO) / sqrt(pi^2 + ln^2(PO))``, ``theta = acos(zeta_min)``:
  ``[[sin(theta) (M + M^T), cos(theta) (M - M^T)], [cos(theta) (M^T - M), sin(theta) (M + M^T)]]
  < 0`` (every pole has damping ``-Re s / |s| >= zeta_min``);
* optionally a disk of radius ``r = max_wn`` (``|s| < r``, moderate gains):
  ``[[-r X, M], [M^T, -r X]] < 0``;
* optionally an input bound ``|u| <= u_max`` while the error starts anywhere in the ellipsoid
  ``E = {e : e^T X^-1 e <= 1}`` (invariant, since ``V = e^T X^-1 e`` decreases), which contains
  the step ``e0 = [+-step, 0]`` (Boyd et al. 1994, Sec. 7.2.3):
  ``[[1, e0^T], [e0, X]] >= 0`` and ``[[X, Y^T], [Y, mu]] >= 0`` with ``mu <= u_max^2``, which
  give ``max_E |K e|^2 = K X K^T <= mu``.

Objective: **minimize** ``mu``, the guaranteed bound on ``u^2`` for the step (Boyd et al. 1994,
LMIs in control).  It is a gain-size measure in physical units (N m for a step of ``step``
rad): among all gains that meet the region it picks the one with the smallest worst-case peak
torque, so the poles sit near the region's boundary instead of far inside it.  The problem is
homogeneous in ``(X, Y, mu)`` except for the step LMI, and scaling the step by ``s`` scales the
optimum by ``s^2`` with the same ``K``: it is solved for a unit step (``e0 = [1, 0]``, so
``X ~ 1``) and the bound is ``u_max >= sqrt(mu) * step``.  Strict inequalities are imposed as
``<= -eps I`` with :data:`EPS` ``= 1e-6`` in those unit-step coordinates (``X >= eps I`` too).
Solver: CLARABEL (bundled with cvxpy), else SCS.

When the requirements cannot all be met the error (:class:`RobustInfeasibleError`) names the
requirement and the closest feasible one: the smallest input bound that the region needs (the
optimum without the bound), and by bisection the shortest settling time (the largest decay
rate) or the smallest PO reachable with every other requirement kept.

Check: for both vertices and 50 inertias between them (geometric spacing), the poles of
``A - B(I) K`` (numpy ``eigvals``) must lie in the region; :class:`WorstCase` reports the worst
decay, damping and pole magnitude over these 52 inertias.

References
----------
M. Chilali and P. Gahinet, "H-infinity design with pole placement constraints: an LMI
approach", IEEE Trans. Automatic Control 41(3), 1996 (LMI regions, D-stability).
S. Boyd, L. El Ghaoui, E. Feron and V. Balakrishnan, *Linear Matrix Inequalities in System
and Control Theory*, SIAM, 1994 (quadratic stabilization of polytopic systems, Ch. 5 and 7;
input bounds on invariant ellipsoids, Sec. 7.2.3).

This module imports neither SymPy nor NumPy at import time (the parameter loader reads its
:data:`SECTION`); NumPy, cvxpy and matplotlib are imported inside the functions that use them.
"""

from __future__ import annotations

import functools
import math
import warnings
from dataclasses import dataclass

from design.schema import AXES, PO, SETTLING_S, TRIPLE_INERTIA, fmt, real, vector

__all__ = [
    "SECTION",
    "Params",
    "EPS",
    "SAMPLES",
    "RobustSpec",
    "WorstCase",
    "RobustGains",
    "RobustInfeasibleError",
    "min_damping",
    "spec_for_axis",
    "rig_torque_bounds",
    "solve_robust",
    "robust_gains",
    "closed_loop_poles",
    "check_region",
    "lmi_matrices",
    "ROBUST_SCHEMA_VERSION",
    "robust_to_dict",
    "render_robust",
    "plot_robust",
]

#: Parameter section ``[robust]`` (per-axis lists ordered pitch, roll, yaw).
SECTION = {
    "inertia_min": TRIPLE_INERTIA,
    "inertia_max": TRIPLE_INERTIA,
    "po_pct": PO,
    "ts_s": SETTLING_S,
    # rad/s; 0 = no bound on the poles' magnitude
    "max_wn": real(ge=0, le=1e5),
    # N m per axis; 0 = no input bound
    "max_torque_nm": vector(3, real(ge=0, le=1e4)),
    # deg; 0 = the square wave's switch, 2 |reference.amplitude_deg|
    "step_deg": real(ge=0, le=180),
}


@dataclass(frozen=True)
class Params:
    """``[robust]``: the inertia interval per axis and the region the gains guarantee on it.

    Attributes
    ----------
    inertia_min, inertia_max : tuple of 3 floats
        Interval ``[I_min, I_max]`` per axis (kg m^2); ``inertia_min <= inertia_max``.
    po_pct, ts_s : float
        Percent overshoot (sets the minimum damping, Eq. 11) and 2 % settling time (sets the
        decay rate ``4 / ts_s``).
    max_wn : float
        Largest pole magnitude (rad/s); 0 = none.
    max_torque_nm : tuple of 3 floats
        Input bound ``|u| <= max_torque_nm`` per axis for a step of ``step_deg`` (N m); 0 = none.
    step_deg : float
        Step of the input bound (deg); 0 = ``2 |reference.amplitude_deg|``.
    """

    inertia_min: tuple[float, float, float]
    inertia_max: tuple[float, float, float]
    po_pct: float
    ts_s: float
    max_wn: float
    max_torque_nm: tuple[float, float, float]
    step_deg: float


#: Strictness of the region LMIs (``<= -EPS I``) in unit-step coordinates (``X ~ 1``).
EPS = 1e-6
#: Inertias sampled between the vertices by :func:`check_region` (geometric spacing).
SAMPLES = 50
#: Relative tolerance of the a-posteriori pole check (solver accuracy).
_CHECK_RTOL = 1e-6
#: Relative width at which a bisection stops.
_BISECT_RTOL = 1e-3


def min_damping(po_pct: float) -> float:
    """``zeta_min = -ln(PO) / sqrt(pi^2 + ln^2(PO))``, PO as a fraction (Eq. 11, erratum E1)."""
    lp = math.log(po_pct / 100.0)
    return -lp / math.sqrt(math.pi ** 2 + lp ** 2)


@dataclass(frozen=True)
class RobustSpec:
    """The requirements on one axis.

    Attributes
    ----------
    axis : str
    inertia_min, inertia_max : float
        Interval (kg m^2).
    po_pct, ts_s : float
        Specs; ``decay_rate = 4 / ts_s`` (1/s), ``min_damping`` from ``po_pct``.
    max_wn : float or None
        Disk radius (rad/s); None = none.
    max_torque_nm : float or None
        Input bound (N m); None = none.
    step_rad : float
        Step of the input bound (rad).
    torque_key : str
        What the input bound is called in messages (default ``robust.max_torque_nm[i]``).
    """

    axis: str
    inertia_min: float
    inertia_max: float
    po_pct: float
    ts_s: float
    max_wn: float | None = None
    max_torque_nm: float | None = None
    step_rad: float = math.radians(10.0)
    torque_key: str = ""

    @property
    def decay_rate(self) -> float:
        """``alpha = 4 / ts_s`` (1/s)."""
        return 4.0 / self.ts_s

    @property
    def min_damping(self) -> float:
        """``zeta_min`` of ``po_pct`` (Eq. 11)."""
        return min_damping(self.po_pct)

    def with_(self, **changes) -> "RobustSpec":
        """A copy with fields changed."""
        from dataclasses import replace

        return replace(self, **changes)


@dataclass(frozen=True)
class WorstCase:
    """Closed-loop poles of ``A - B(I) K`` over the interval (both ends and :data:`SAMPLES`).

    Attributes
    ----------
    decay_rate : float
        ``min_I min_s -Re s`` (1/s).
    min_damping : float
        ``min_I min_s -Re s / |s|``.
    max_abs_pole : float
        ``max_I max_s |s|`` (rad/s).
    inertia_decay, inertia_damping : float
        Inertias where the decay and the damping are worst (kg m^2).
    peak_input_bound_nm : float
        Guaranteed ``max |u|`` for the step, ``sqrt(K X K^T)`` (N m).
    samples : int
        Number of inertias checked.
    in_region : bool
        Every pole inside the region (within a relative tolerance of 1e-6).
    """

    decay_rate: float
    min_damping: float
    max_abs_pole: float
    inertia_decay: float
    inertia_damping: float
    peak_input_bound_nm: float
    samples: int
    in_region: bool


@dataclass(frozen=True)
class RobustGains:
    """The LMI solution of one axis.

    Attributes
    ----------
    axis : str
    K : tuple of 2 floats
        ``(k1, k2)`` on ``(angle, rate)``: ``u = N u_c - K x`` with ``N = k1`` (N m/rad,
        N m s/rad).
    spec : RobustSpec
    status : str
        cvxpy status (``'optimal'``).
    solver : str
    X : tuple of 2 tuples
        The Lyapunov matrix in unit-step coordinates (``X`` of the step ``step_rad`` is
        ``step_rad^2 X``).
    Y : tuple of 2 floats
        ``Y = K X``.
    mu : float
        Optimal ``mu`` (unit step): the guaranteed peak input is ``sqrt(mu) step_rad``.
    worst_case : WorstCase
    """

    axis: str
    K: tuple
    spec: RobustSpec
    status: str
    solver: str
    X: tuple
    Y: tuple
    mu: float
    worst_case: WorstCase

    @property
    def N(self) -> float:
        """Reference gain ``N = k1`` (unity static gain, Eq. 19)."""
        return self.K[0]


class RobustInfeasibleError(ValueError):
    """The requirements of one or more axes cannot all be met.

    Attributes
    ----------
    problems : list of str
        One line per axis: ``'robust.<key>: <why>; closest feasible: <key> ...'``.
    """

    def __init__(self, problems):
        self.problems = list(problems)
        super().__init__("; ".join(self.problems))


# --------------------------------------------------------------------------------------------
# specs from the parameter set
# --------------------------------------------------------------------------------------------

def spec_for_axis(params, axis: str, *, max_torque_nm: float | None = None,
                  torque_source: str = "given") -> RobustSpec:
    """The :class:`RobustSpec` of ``axis`` from ``params.robust`` (and ``params.reference``).

    Parameters
    ----------
    params : design.parameters.ParameterSet
    axis : str
    max_torque_nm : float, optional
        Input bound replacing ``robust.max_torque_nm`` of the axis (e.g. from
        :func:`rig_torque_bounds`); 0 = none.
    torque_source : str
        Where that bound comes from, for messages (``"[rig]"`` reads "the [rig] pitch input
        bound").

    Raises
    ------
    ValueError
        ``axis`` is not one of :data:`design.schema.AXES`.
    """
    if axis not in AXES:
        raise ValueError(f"axis: must be one of {', '.join(AXES)}, got {axis!r}")
    r = params.robust
    i = AXES.index(axis)
    step_deg = r.step_deg or 2.0 * abs(params.reference.amplitude_deg)
    torque = r.max_torque_nm[i] if max_torque_nm is None else max_torque_nm
    key = f"robust.max_torque_nm[{i}]" if max_torque_nm is None else f"the {torque_source} {axis} input bound"
    return RobustSpec(axis=axis, inertia_min=r.inertia_min[i], inertia_max=r.inertia_max[i],
                      po_pct=r.po_pct, ts_s=r.ts_s, max_wn=r.max_wn or None,
                      max_torque_nm=torque or None, step_rad=math.radians(step_deg),
                      torque_key=key)


def rig_torque_bounds(rig, *, model=None) -> tuple[float, float, float]:
    """Input bounds ``(pitch, roll, yaw)`` (N m) of the real rig (``[rig]``).

    The torque each axis gets from the rig's allocation around the bias without a motor at an
    amplifier limit (:func:`design.authority.torque_authority`): pitch and roll ``2 l K_f
    min(v_max - v_bias, v_bias - v_min)``, yaw ``4 K_t min(v_max - v_bias, v_bias - v_min)``.
    Beyond it the actuator clips and is no longer the linear input of the LMI design.  With
    ``model`` (a :class:`design.rig_model.RigModel`, e.g. of an identified unit) the unit's
    torque per axis volt replaces ``l K_f`` and ``K_t``.
    """
    from design.authority import torque_authority

    return tuple(a.authority_nm for a in torque_authority(rig, model=model))


# --------------------------------------------------------------------------------------------
# the LMIs
# --------------------------------------------------------------------------------------------

def _plant(inertia: float):
    import numpy as np

    return np.array([[0.0, 1.0], [0.0, 0.0]]), np.array([[0.0], [1.0 / inertia]])


def lmi_matrices(spec: RobustSpec, X, Y, mu: float, *, eps: float = EPS) -> dict:
    """The LMI matrices at ``(X, Y, mu)`` (unit-step coordinates), each required ``<= 0``.

    Parameters
    ----------
    spec : RobustSpec
    X : (2, 2) array_like
    Y : (2,) or (1, 2) array_like
    mu : float
    eps : float
        Strictness of the region LMIs (they read ``L + eps I <= 0``).

    Returns
    -------
    dict of str -> ndarray
        ``'decay@I'``, ``'sector@I'`` (and ``'disk@I'``) for both vertices ``I``, ``'X>0'``,
        ``'step'`` and ``'input'`` (the ``>= 0`` LMIs negated) and, with an input bound,
        ``'mu'``: every eigenvalue of every matrix is ``<= 0`` at a feasible point.
    """
    import numpy as np

    X = np.asarray(X, float).reshape(2, 2)
    Y = np.asarray(Y, float).reshape(1, 2)
    theta = math.acos(spec.min_damping)
    s, c = math.sin(theta), math.cos(theta)
    out = {"X>0": eps * np.eye(2) - X}
    for inertia in (spec.inertia_min, spec.inertia_max):
        A, B = _plant(inertia)
        M = A @ X - B @ Y
        tag = f"@{inertia:g}"
        out["decay" + tag] = M + M.T + 2.0 * spec.decay_rate * X + eps * np.eye(2)
        out["sector" + tag] = np.block([[s * (M + M.T), c * (M - M.T)],
                                        [c * (M.T - M), s * (M + M.T)]]) + eps * np.eye(4)
        if spec.max_wn is not None:
            r = spec.max_wn
            out["disk" + tag] = np.block([[-r * X, M], [M.T, -r * X]]) + eps * np.eye(4)
    e0 = np.array([[1.0], [0.0]])
    out["step"] = -np.block([[np.ones((1, 1)), e0.T], [e0, X]])
    out["input"] = -np.block([[X, Y.T], [Y, np.full((1, 1), mu)]])
    if spec.max_torque_nm is not None and spec.step_rad > 0:
        out["mu"] = np.array([[mu - (spec.max_torque_nm / spec.step_rad) ** 2]])
    return out


def _solver_name(solver: str | None) -> str:
    import cvxpy as cp

    if solver is not None:
        return solver
    installed = cp.installed_solvers()
    for name in ("CLARABEL", "SCS"):
        if name in installed:
            return name
    raise RuntimeError("cvxpy has neither CLARABEL nor SCS installed")  # pragma: no cover


def _solve_lmis(spec: RobustSpec, *, eps: float, solver: str | None):
    """``(status, solver, X, Y, mu)`` of the LMI problem (X, Y, mu None unless solved)."""
    import cvxpy as cp
    import numpy as np

    theta = math.acos(spec.min_damping)
    s, c = math.sin(theta), math.cos(theta)
    X = cp.Variable((2, 2), symmetric=True)
    Y = cp.Variable((1, 2))
    mu = cp.Variable((1, 1))
    I2, I4 = np.eye(2), np.eye(4)
    cons = [X >> eps * I2]
    for inertia in (spec.inertia_min, spec.inertia_max):
        A, B = _plant(inertia)
        M = A @ X - B @ Y
        cons.append(M + M.T + 2.0 * spec.decay_rate * X << -eps * I2)
        cons.append(cp.bmat([[s * (M + M.T), c * (M - M.T)],
                             [c * (M.T - M), s * (M + M.T)]]) << -eps * I4)
        if spec.max_wn is not None:
            r = spec.max_wn
            cons.append(cp.bmat([[-r * X, M], [M.T, -r * X]]) << -eps * I4)
    e0 = np.array([[1.0], [0.0]])
    cons.append(cp.bmat([[np.ones((1, 1)), e0.T], [e0, X]]) >> 0)
    cons.append(cp.bmat([[X, Y.T], [Y, mu]]) >> 0)
    if spec.max_torque_nm is not None and spec.step_rad > 0:
        cons.append(mu <= (spec.max_torque_nm / spec.step_rad) ** 2)
    problem = cp.Problem(cp.Minimize(mu[0, 0]), cons)
    name = _solver_name(solver)
    try:
        with warnings.catch_warnings():   # "may be inaccurate": the status says so
            warnings.simplefilter("ignore", UserWarning)
            problem.solve(solver=name)
    except cp.error.SolverError:
        return "solver_error", name, None, None, None
    if problem.status not in ("optimal", "optimal_inaccurate") or X.value is None:
        return problem.status, name, None, None, None
    return problem.status, name, np.array(X.value), np.array(Y.value).ravel(), float(mu.value[0, 0])


def _feasible(spec: RobustSpec, *, eps: float, solver: str | None) -> bool:
    return _solve_lmis(spec, eps=eps, solver=solver)[0] in ("optimal", "optimal_inaccurate")


def _bisect(feasible, good: float, bad: float) -> float:
    """The boundary between ``good`` (feasible) and ``bad`` (not), for a feasibility that is
    monotone between them; the returned end is feasible, within :data:`_BISECT_RTOL`."""
    while abs(bad - good) > _BISECT_RTOL * max(abs(good), abs(bad)):
        mid = 0.5 * (good + bad)
        if feasible(mid):
            good = mid
        else:
            bad = mid
    return good


def _up(x: float) -> float:
    """``x`` rounded up to 3 significant digits (the feasible side of a bound)."""
    if x <= 0 or not math.isfinite(x):
        return x
    e = math.floor(math.log10(x)) - 2
    return math.ceil(x / 10 ** e - 1e-9) * 10 ** e


def _g(x: float) -> str:
    return f"{x:.3g}"


def _infeasible_line(spec: RobustSpec, *, eps: float, solver: str | None) -> str:
    """One line naming the requirement that cannot be met and the closest feasible values."""
    ax = AXES.index(spec.axis) if spec.axis in AXES else 0
    what = (f"PO <= {fmt(spec.po_pct)} % and ts_s = {fmt(spec.ts_s)} s (decay rate "
            f"{_g(spec.decay_rate)}/s)"
            + (f" with max_wn = {fmt(spec.max_wn)} rad/s" if spec.max_wn is not None else "")
            + f" on {spec.axis} for inertias in [{_g(spec.inertia_min)}, "
              f"{_g(spec.inertia_max)}] kg m^2")

    def decay_ok(alpha, sp):
        return _feasible(sp.with_(ts_s=4.0 / alpha), eps=eps, solver=solver)

    def longest_ts(sp) -> str:
        tiny = spec.decay_rate * 1e-4
        if not decay_ok(tiny, sp):
            return ""
        alpha = _bisect(lambda a: decay_ok(a, sp), tiny, spec.decay_rate)
        return f"robust.ts_s >= {_g(_up(4.0 / alpha))} s"

    free = spec.with_(max_torque_nm=None)
    if spec.max_torque_nm is not None:
        status, _, _, _, mu = _solve_lmis(free, eps=eps, solver=solver)
        if mu is not None:
            need = _up(math.sqrt(mu) * spec.step_rad * (1 + 1e-4))
            alt = longest_ts(spec)
            umax = _g(spec.max_torque_nm)
            alt = f", or {alt} with {umax} N m" if alt else ""
            key = spec.torque_key or f"robust.max_torque_nm[{ax}]"
            return (f"{key}: |u| <= {umax} N m cannot guarantee {what} on a "
                    f"{_g(math.degrees(spec.step_rad))} deg step; closest feasible: "
                    f"{key} >= {_g(need)} N m{alt}")
    options = []
    ts = longest_ts(spec)
    if ts:
        options.append(ts)
    hi_po = 99.9
    if _feasible(spec.with_(po_pct=hi_po), eps=eps, solver=solver):
        po = _bisect(lambda v: _feasible(spec.with_(po_pct=v), eps=eps, solver=solver),
                     hi_po, spec.po_pct)
        options.append(f"robust.po_pct >= {_g(_up(po))} %")
    closest = " or ".join(options) if options else "none with the other requirements kept"
    return f"robust.ts_s: cannot guarantee {what}; closest feasible: {closest}"


def closed_loop_poles(K, inertias):
    """Poles of ``A - B(I) K`` for each inertia: ``(n, 2)`` complex array.

    ``s^2 + (k2 / I) s + k1 / I`` (Eq. 13 closed by ``u = -K x``).
    """
    import numpy as np

    k1, k2 = (float(v) for v in K)
    out = []
    for inertia in np.atleast_1d(np.asarray(inertias, float)):
        A, B = _plant(float(inertia))
        out.append(np.linalg.eigvals(A - B @ np.array([[k1, k2]])))
    return np.array(out)


def check_region(K, spec: RobustSpec, *, X=None, samples: int = SAMPLES) -> WorstCase:
    """Worst case of the closed-loop poles over both ends and ``samples`` inertias between.

    Parameters
    ----------
    K : (2,) array_like
    spec : RobustSpec
    X : (2, 2) array_like, optional
        Unit-step Lyapunov matrix (for ``peak_input_bound_nm``; ``|k1| step`` without it).
    samples : int
        Inertias strictly between the ends (geometric spacing).
    """
    import numpy as np

    inertias = np.geomspace(spec.inertia_min, spec.inertia_max, samples + 2) \
        if spec.inertia_max > spec.inertia_min else np.array([spec.inertia_min])
    poles = closed_loop_poles(K, inertias)
    decay = -poles.real.max(axis=1)
    damping = (-poles.real / np.abs(poles)).min(axis=1)
    mag = np.abs(poles).max(axis=1)
    Kv = np.asarray(K, float).reshape(1, 2)
    if X is not None:
        peak = math.sqrt(max(float((Kv @ np.asarray(X, float) @ Kv.T)[0, 0]), 0.0)) * spec.step_rad
    else:
        peak = abs(float(Kv[0, 0])) * spec.step_rad
    tol = _CHECK_RTOL
    inside = (decay.min() >= spec.decay_rate * (1 - tol)
              and damping.min() >= spec.min_damping * (1 - tol)
              and (spec.max_wn is None or mag.max() <= spec.max_wn * (1 + tol)))
    return WorstCase(decay_rate=float(decay.min()), min_damping=float(damping.min()),
                     max_abs_pole=float(mag.max()),
                     inertia_decay=float(inertias[int(decay.argmin())]),
                     inertia_damping=float(inertias[int(damping.argmin())]),
                     peak_input_bound_nm=peak, samples=int(inertias.size),
                     in_region=bool(inside))


def solve_robust(spec: RobustSpec, *, eps: float = EPS, solver: str | None = None
                 ) -> RobustGains:
    """Solve the LMIs of one axis and check the poles over the interval.

    Parameters
    ----------
    spec : RobustSpec
    eps : float, optional
        Strictness of the region LMIs (:data:`EPS`).
    solver : str, optional
        A cvxpy solver name; default CLARABEL, else SCS.

    Returns
    -------
    RobustGains

    Raises
    ------
    RobustInfeasibleError
        The requirements cannot all be met (the line names the requirement and the closest
        feasible value), or the solver's gain misses the region at a sampled inertia.
    """
    return _solve_cached(spec, eps, solver)


@functools.lru_cache(maxsize=64)
def _solve_cached(spec: RobustSpec, eps: float, solver: str | None) -> RobustGains:
    import numpy as np

    status, name, X, Y, mu = _solve_lmis(spec, eps=eps, solver=solver)
    if X is None:
        raise RobustInfeasibleError([_infeasible_line(spec, eps=eps, solver=solver)])
    K = Y @ np.linalg.inv(X)
    worst = check_region(K, spec, X=X)
    if not worst.in_region:
        raise RobustInfeasibleError([
            f"robust: the {spec.axis} gain K = [{_g(K[0])}, {_g(K[1])}] of solver {name} "
            f"({status}) misses the region at a sampled inertia (decay {_g(worst.decay_rate)}"
            f"/s, damping {_g(worst.min_damping)}); the requirements are at the edge of "
            f"feasibility: relax robust.ts_s or robust.po_pct"])
    return RobustGains(axis=spec.axis, K=(float(K[0]), float(K[1])), spec=spec, status=status,
                       solver=name, X=tuple(tuple(float(v) for v in row) for row in X),
                       Y=(float(Y[0]), float(Y[1])), mu=float(mu), worst_case=worst)


def robust_gains(params, *, axes=None, max_torque_nm=None, torque_source: str = "given") -> dict:
    """``{axis: RobustGains}`` for ``params.robust`` (all axes, or those of ``axes``).

    Parameters
    ----------
    params : design.parameters.ParameterSet
    axes : sequence of str, optional
        Default all of :data:`design.schema.AXES`.
    max_torque_nm : sequence of 3 floats, optional
        Input bounds (pitch, roll, yaw) replacing ``robust.max_torque_nm`` (0 = none).
    torque_source : str
        Where they come from, for messages (e.g. ``"[rig]"``).

    Raises
    ------
    RobustInfeasibleError
        Listing every infeasible axis, one line each.
    """
    axes = AXES if axes is None else tuple(axes)
    out, problems = {}, []
    for axis in axes:
        torque = None if max_torque_nm is None else max_torque_nm[AXES.index(axis)]
        try:
            out[axis] = solve_robust(spec_for_axis(params, axis, max_torque_nm=torque,
                                                   torque_source=torque_source))
        except RobustInfeasibleError as exc:
            problems += exc.problems
    if problems:
        raise RobustInfeasibleError(problems)
    return out


# --------------------------------------------------------------------------------------------
# output: JSON, text, figure
# --------------------------------------------------------------------------------------------

#: Version of the JSON form of ``hover-design robust --format json``.
ROBUST_SCHEMA_VERSION = 1


def robust_to_dict(gains: dict, *, source: str = "") -> dict:
    """JSON document ``{"schema_version": 1, "source", "axes": {axis: {...}}}``.

    Per axis: ``{"K": [k1, k2], "N": k1, "inertia_interval": [lo, hi], "region":
    {"decay_rate", "min_damping", "max_wn", "max_torque_nm", "step_deg"}, "status",
    "solver", "worst_case": {"decay_rate", "min_damping", "max_abs_pole", "inertia_decay",
    "inertia_damping", "peak_input_bound_nm", "samples", "in_region"}}``; ``max_wn`` and
    ``max_torque_nm`` are null when not bounded.
    """
    axes = {}
    for axis, g in gains.items():
        sp, w = g.spec, g.worst_case
        axes[axis] = {
            "K": list(g.K), "N": g.N,
            "inertia_interval": [sp.inertia_min, sp.inertia_max],
            "region": {"decay_rate": sp.decay_rate, "min_damping": sp.min_damping,
                       "max_wn": sp.max_wn, "max_torque_nm": sp.max_torque_nm,
                       "step_deg": math.degrees(sp.step_rad)},
            "status": g.status, "solver": g.solver,
            "worst_case": {"decay_rate": w.decay_rate, "min_damping": w.min_damping,
                           "max_abs_pole": w.max_abs_pole, "inertia_decay": w.inertia_decay,
                           "inertia_damping": w.inertia_damping,
                           "peak_input_bound_nm": w.peak_input_bound_nm,
                           "samples": w.samples, "in_region": w.in_region},
        }
    return {"schema_version": ROBUST_SCHEMA_VERSION, "source": source, "axes": axes}


def render_robust(gains: dict, *, source: str = "", fmt: str = "text") -> str:
    """``hover-design robust`` output: a text block per axis, or JSON (:func:`robust_to_dict`).

    Raises
    ------
    ValueError
        ``fmt`` is not 'text' or 'json'.
    """
    import json

    if fmt not in ("text", "json"):
        raise ValueError(f"fmt: must be 'text' or 'json', got {fmt!r}")
    doc = robust_to_dict(gains, source=source)
    if fmt == "json":
        return json.dumps(doc, indent=2)
    lines = [f"robust proportional gains (LMI, quadratic D-stability) for {source}"]
    for axis, d in doc["axes"].items():
        r, w = d["region"], d["worst_case"]
        bounds = []
        if r["max_wn"] is not None:
            bounds.append(f"|s| <= {_g(r['max_wn'])} rad/s")
        if r["max_torque_nm"] is not None:
            bounds.append(f"|u| <= {_g(r['max_torque_nm'])} N m")
        extra = (", " + ", ".join(bounds)) if bounds else ""
        lo, hi = d["inertia_interval"]
        lines += [
            "",
            f"{axis}: I in [{_g(lo)}, {_g(hi)}] kg m^2, solver {d['solver']}: {d['status']}",
            f"  K = [{d['K'][0]:.5g}, {d['K'][1]:.5g}]   N = k1 = {d['N']:.5g}",
            f"  guaranteed: Re s <= -{_g(r['decay_rate'])} (ts <= {_g(4 / r['decay_rate'])} s), "
            f"damping >= {r['min_damping']:.4f}{extra}",
            f"  worst case over {w['samples']} inertias: decay {w['decay_rate']:.4g}/s at "
            f"I = {_g(w['inertia_decay'])}, damping {w['min_damping']:.4f} at I = "
            f"{_g(w['inertia_damping'])}, max |s| {w['max_abs_pole']:.4g} rad/s",
            f"  peak |u| for a {_g(r['step_deg'])} deg step <= {w['peak_input_bound_nm']:.4g} "
            f"N m; in region: {'yes' if w['in_region'] else 'NO'}",
        ]
    return "\n".join(lines)


def plot_robust(gains: dict, path, *, samples: int = SAMPLES):
    """Closed-loop poles over each axis's interval with the region's boundary, as a PNG.

    Two panels per axis, each on its own scale: every pole of ``A - B(I) K`` for both ends
    and ``samples`` inertias between (coloured by inertia), and the dominant poles near the
    region's boundary (``Re s`` in ``[-3 alpha, 0]``, so a wide spread such as yaw's does not
    squash them); the decay line ``Re s = -alpha``, the damping sector's rays
    and, when bounded, the disk ``|s| = max_wn``.  Matplotlib's Agg canvas, no pyplot.

    Returns
    -------
    pathlib.Path
        The written file (parent folders created).
    """
    from pathlib import Path

    import numpy as np
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.colors import LogNorm
    from matplotlib.figure import Figure

    path = Path(path)
    if path.suffix.lower() != ".png":
        raise ValueError(f"path: expected a .png file, got {str(path)!r}")
    n = len(gains)
    # two rows: every pole (its own scale per axis), then the dominant poles near the region's
    # boundary (Re s in [-3 alpha, 0]), where a wide spread (yaw) would squash them
    fig = Figure(figsize=(4.4 * n, 7.6), dpi=120, layout="constrained")
    FigureCanvasAgg(fig)
    grid = fig.subplots(2, n, squeeze=False)
    for col, (axis, g) in enumerate(gains.items()):
        sp = g.spec
        inertias = np.geomspace(sp.inertia_min, sp.inertia_max, samples + 2)
        poles = closed_loop_poles(g.K, inertias)
        colour = np.repeat(inertias, 2)
        norm = LogNorm(vmin=sp.inertia_min, vmax=max(sp.inertia_max, sp.inertia_min * 1.001))
        full_left = min(poles.real.min(), -sp.decay_rate) * 1.15
        if sp.max_wn is not None:
            full_left = min(full_left, -sp.max_wn * 1.05)
        near = poles.real >= -3.0 * sp.decay_rate
        views = ((full_left, max(abs(poles.imag).max(), 1.5 * sp.decay_rate) * 1.3,
                  "all poles"),
                 (-3.0 * sp.decay_rate,
                  max(abs(poles.imag[near]).max() if near.any() else 0.0,
                      1.5 * sp.decay_rate) * 1.3,
                  "near the boundary"))
        for row, (left, top, what) in enumerate(views):
            ax = grid[row, col]
            sc = ax.scatter(poles.real.ravel(), poles.imag.ravel(), c=colour, s=10,
                            cmap="viridis", norm=norm, zorder=3)
            ax.axvline(-sp.decay_rate, color="tab:red", lw=1.2,
                       label=f"Re s = -{_g(sp.decay_rate)} 1/s (ts {_g(sp.ts_s)} s)")
            theta = math.acos(sp.min_damping)
            rho = np.array([0.0, 2.0 * max(abs(left), top) / math.cos(theta)])
            for sign in (1, -1):
                ax.plot(-rho * math.cos(theta), sign * rho * math.sin(theta),
                        color="tab:orange", lw=1.2,
                        label=(f"damping {sp.min_damping:.3f} (PO {_g(sp.po_pct)} %)"
                               if sign > 0 else None))
            if sp.max_wn is not None:
                phi = np.linspace(math.pi / 2, 3 * math.pi / 2, 200)
                ax.plot(sp.max_wn * np.cos(phi), sp.max_wn * np.sin(phi), color="tab:purple",
                        lw=1.2, label=f"|s| = {_g(sp.max_wn)} rad/s")
            ax.set_xlim(left, abs(left) * 0.05)
            ax.set_ylim(-top, top)
            ax.axhline(0, color="0.6", lw=0.6)
            ax.axvline(0, color="0.6", lw=0.6)
            ax.grid(True, alpha=0.3)
            ax.set_title(f"{axis}: {what}\nK = [{g.K[0]:.3g}, {g.K[1]:.3g}], "
                         f"I in [{_g(sp.inertia_min)}, {_g(sp.inertia_max)}] kg m$^2$",
                         fontsize=9)
            ax.set_xlabel("Re s (1/s)")
            ax.set_ylabel("Im s (rad/s)")
            if row == 0:
                ax.legend(fontsize=7, loc="upper left")
            fig.colorbar(sc, ax=ax, label="inertia (kg m$^2$)")
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, format="png")
    return path
