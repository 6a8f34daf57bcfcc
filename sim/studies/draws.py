"""The seeded draws of a Monte Carlo study: every run's uncertain quantities, fixed before
dispatch.

:func:`sim.studies.montecarlo.run_montecarlo` runs ``N`` simulations of one scenario whose
uncertain quantities are drawn from the distributions of the ``[montecarlo]`` section
(:class:`design.parameters.MonteCarloParams`):

* the **true inertias** of the simulated plant, a relative spread per axis around the
  scenario's (``plant_inertia``, else ``[plant].inertia``; kg m^2);
* the **disturbance** torque (a factor on the scenario's step, N m) and its time (s), when the
  scenario has a disturbance;
* the **measurement noise**: its standard deviation (deg, on every measured angle and rate, as
  ``noise_std_deg``) and the seed of its realisation (``simulation.seed`` of the run);
* the **initial estimates** of the adaptive controllers, a relative spread per axis around
  the design's (:func:`initial_estimate`, each law module's ``INITIAL_ESTIMATE``: the MRAC
  initial inertia guess ``I0`` that sets ``theta(0)`` by Eq. 36, the STR's ``b0, b1`` of
  ``theta(0)`` for Eq. 60-62; none for the proportional and LQR controllers).

Draw order (:func:`draw_runs`)
------------------------------
One ``numpy.random.default_rng(seed)``; for each run ``i = 0 .. N-1`` in turn it gives
``u = rng.random(9)`` then ``noise_seed = rng.integers(0, 2**63)``.  The nine uniforms are,
in order: the inertia factors (pitch, roll, yaw), the disturbance scale, the disturbance time,
the noise standard deviation, the initial-estimate factors (pitch, roll, yaw).  All nine are
drawn whether or not the quantity applies, so run ``i``'s draws depend on ``seed`` and ``i``
only (never on ``N``, the scenario or the worker count).  A relative spread ``s`` turns ``u``
into a factor ``f = 1 + s (2u - 1)`` (``distribution = "uniform"``: ``f`` uniform in
``[1 - s, 1 + s]``) or ``f = exp(s Phi^-1(u))`` (``"lognormal"``: ``ln f ~ N(0, s^2)``, ``u``
clipped to ``[2^-53, 1 - 2^-53]``); a range ``[lo, hi]`` gives ``lo + (hi - lo) u``.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from design.parameters import DisturbanceStep, ParameterSet
from sim._checks import ArgumentError, ArgumentTypeError
from sim._checks import integer as _integer

__all__ = ["Draws", "draw_runs", "run_parameters", "initial_estimate"]

#: Uniforms drawn per run (see the module docstring for their order).
_N_UNIFORM = 9
_TINY = 2.0 ** -53


def initial_estimate(controller: str):
    """The :class:`~sim.controllers._base.InitialEstimate` of ``controller`` that the draws
    perturb (its law module's ``INITIAL_ESTIMATE``; None: it has no initial estimate)."""
    from design.registry import law_module

    return getattr(law_module(controller), "INITIAL_ESTIMATE", None)


@dataclass(frozen=True, eq=False)
class Draws:
    """The drawn values of runs ``first .. first + n_runs - 1`` (see :func:`draw_runs`).

    Attributes
    ----------
    seed : int
        Seed of ``numpy.random.default_rng``.
    first : int
        Index of the first run held.
    inertia : ndarray (n, 3)
        True plant inertias (kg m^2), pitch, roll, yaw.
    disturbance_torque_nm, disturbance_time_s : ndarray (n,) or None
        The disturbance step of each run (None: the scenario has no disturbance).
    noise_std_deg : ndarray (n,)
        Measurement-noise standard deviation (deg; 0 = no noise).
    noise_seed : ndarray (n,) of int
        Seed of each run's noise realisation (its ``simulation.seed``).
    estimate_factor : ndarray (n, 3) or None
        Factor on the initial estimate per axis (None: the controller has none).
    estimate_key : str or None
        ``'section.key'`` of the perturbed initial estimate (:func:`initial_estimate`).
    """

    seed: int
    first: int
    inertia: np.ndarray
    disturbance_torque_nm: np.ndarray | None
    disturbance_time_s: np.ndarray | None
    noise_std_deg: np.ndarray
    noise_seed: np.ndarray
    estimate_factor: np.ndarray | None
    estimate_key: str | None

    @property
    def n_runs(self) -> int:
        """Number of runs held."""
        return int(self.noise_std_deg.shape[0])

    def block(self, start: int, stop: int) -> "Draws":
        """Runs ``start .. stop - 1`` (indices relative to this object)."""
        def cut(a):
            return None if a is None else a[start:stop].copy()
        return Draws(self.seed, self.first + start, cut(self.inertia),
                     cut(self.disturbance_torque_nm), cut(self.disturbance_time_s),
                     cut(self.noise_std_deg), cut(self.noise_seed), cut(self.estimate_factor),
                     self.estimate_key)

    def to_dict(self) -> dict:
        """JSON-ready lists (one entry per run)."""
        def lst(a):
            return None if a is None else a.tolist()
        return {"inertia_kgm2": lst(self.inertia),
                "disturbance_torque_nm": lst(self.disturbance_torque_nm),
                "disturbance_time_s": lst(self.disturbance_time_s),
                "noise_std_deg": lst(self.noise_std_deg),
                "noise_seed": [int(s) for s in self.noise_seed],
                "initial_estimate_key": self.estimate_key,
                "initial_estimate_factor": lst(self.estimate_factor)}


def _factor(u: np.ndarray, spread, distribution: str) -> np.ndarray:
    s = np.asarray(spread, dtype=float)
    if distribution == "uniform":
        return 1.0 + s * (2.0 * u - 1.0)
    from statistics import NormalDist

    inv = NormalDist().inv_cdf
    z = np.vectorize(inv, otypes=[float])(np.clip(u, _TINY, 1.0 - _TINY))
    return np.exp(s * z)


def _check_seed(seed) -> int:
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)):
        raise ArgumentTypeError(f"seed: expected an integer, got {type(seed).__name__}")
    if not 0 <= seed <= 2 ** 63 - 1:
        raise ArgumentError(f"seed: must be in [0, 2**63 - 1], got {seed}")
    return int(seed)


def draw_runs(params: ParameterSet, scenario: str, n_runs: int, *, seed: int) -> Draws:
    """Draw the uncertain quantities of ``n_runs`` runs of ``scenario`` (order: module docstring).

    Parameters
    ----------
    params : design.parameters.ParameterSet
        Its ``[montecarlo]`` section gives the distributions; the scenario record the nominal
        inertias and disturbance; the controller the initial estimate.
    scenario : str
        A scenario id of ``params``.
    n_runs : int
        Number of runs (>= 1).
    seed : int
        Seed of ``numpy.random.default_rng`` (0 .. 2**63 - 1).

    Returns
    -------
    Draws

    Raises
    ------
    sim._checks.ArgumentError, ArgumentTypeError
        Bad ``n_runs`` or ``seed``.
    ValueError
        Unknown scenario.
    """
    n = _integer("n_runs", n_runs)
    seed = _check_seed(seed)
    mc = params.montecarlo
    rec = params.scenario(scenario)
    rng = np.random.default_rng(seed)
    U = np.empty((n, _N_UNIFORM))
    seeds = np.empty(n, dtype=np.int64)
    for i in range(n):
        U[i] = rng.random(_N_UNIFORM)
        seeds[i] = rng.integers(0, 2 ** 63)
    nominal = np.asarray(rec.plant_inertia or params.plant.inertia, dtype=float)
    inertia = nominal * _factor(U[:, 0:3], mc.inertia_rel_spread, mc.distribution)

    def span(u, lo_hi):
        lo, hi = lo_hi
        return lo + (hi - lo) * u

    if rec.disturbance is not None:
        torque = rec.disturbance.torque_nm * span(U[:, 3], mc.disturbance_scale)
        t_d = span(U[:, 4], mc.disturbance_time_s)
    else:
        torque = t_d = None
    noise = span(U[:, 5], mc.noise_std_deg)
    target = initial_estimate(rec.controller)
    if target is not None:
        factor = _factor(U[:, 6:9], (mc.initial_estimate_rel_spread,) * 3, mc.distribution)
        key = target.key
    else:
        factor = key = None
    return Draws(seed, 0, inertia, torque, t_d, noise, seeds, factor, key)


def run_parameters(params: ParameterSet, scenario: str, draws: Draws, j: int) -> ParameterSet:
    """The parameter set of run ``j`` of ``draws`` (index relative to ``draws``).

    It holds the one scenario ``scenario`` (a changed shared section, e.g. ``[mrac_fsf]``'s
    initial inertia for ``mrac_dr``, must not be judged against the other scenarios); its
    record gets ``plant_inertia``, ``noise_std_deg`` and the disturbance step
    of the draw, ``simulation.seed`` the noise seed, and the controller section (or the
    record's own design overrides) the perturbed initial estimate.  Values are set, not
    re-validated here (:func:`run_montecarlo` checks every run's set with the loader before
    dispatch).
    """
    rec = params.scenario(scenario)
    changes = {"plant_inertia": tuple(float(v) for v in draws.inertia[j]),
               "noise_std_deg": float(draws.noise_std_deg[j])}
    if rec.disturbance is not None and draws.disturbance_torque_nm is not None:
        d, torque = rec.disturbance, float(draws.disturbance_torque_nm[j])
        scale = torque / d.torque_nm if d.torque_nm else 1.0   # the same factor on the rig's
        changes["disturbance"] = DisturbanceStep(d.axis, torque,
                                                 float(draws.disturbance_time_s[j]),
                                                 d.fraction_of_authority * scale)
    out = replace(params, simulation=replace(params.simulation, seed=int(draws.noise_seed[j])))
    if draws.estimate_key is not None:
        section, key = draws.estimate_key.split(".")
        own = section == rec.controller
        overrides = rec.design_overrides()
        base = overrides[key] if own and key in overrides else \
            getattr(params.controller(section), key)
        value = initial_estimate(rec.controller).perturbed(base, draws.estimate_factor[j])
        if own:
            changes["design"] = tuple((k, v) for k, v in rec.design if k != key) + \
                ((key, value),)
        else:
            out = out.with_controller(section, **{key: value})
    return replace(out, scenarios=((scenario, replace(rec, **changes)),))
