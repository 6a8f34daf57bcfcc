"""Adaptation gains tuned through the simulated closed loop (CasADi NLP, exact gradients).

The closed loop of a scenario is a CasADi function of its run-time parameters (the design's
numbers, :mod:`sim.engine`), so a tracking cost over a whole run is a differentiable function
of any gain.  :func:`tune` chooses the adaptation gains of an adaptive variant,

* ``mrac_fsf``: ``gamma`` per axis (``Gamma = gamma I_3``, Eq. 43, Table II),
* ``mrac_of``: ``gamma1``, ``gamma2`` per axis (Eq. 55-57, Table III),
* ``mrac_dr``: ``gamma_d`` (two entries per axis, Eq. 58, Table IV),
* ``istr``: the RLS forgetting factor per axis (Eq. 60-62),

that minimize

    J = (1 / n) sum_i [ int_0^T sum_axes w(t) e(t)^2 dt + rho int_0^T sum_axes u(t)^2 dt ]

over ``n`` training runs (the scenario on its own plant, or on ``n`` sampled inertias at once:
robust tuning), with ``e = y - y_m`` (output minus reference-model output, rad) and ``u`` the
applied torques (N m); ``w = 1`` (``cost='ise'``) or ``w = t`` with ``|e|`` for ``e^2``
(``'itae'``, smoothed as ``sqrt(e^2 + eps^2)``, ``eps = 1e-6`` rad).  Integrals are sums over
the plant steps (``dt`` times the sample before each step), exactly what
:func:`trajectory_cost` computes from a recorded run.

Method: the gains enter as ``log10`` factors on the starting (paper) values, bounded to
``[lo, hi]`` (default ``[0.1, 10]`` times the start; the forgetting factor is bounded to
``[0.5, 1]`` directly), so every gain stays positive.  The cost is built as one CasADi graph
(the loop's period function, its cost accumulated in an extra state, nested ``mapaccum`` over
the horizon); IPOPT (bundled with CasADi) minimizes it with the exact reverse-mode gradient and
a limited-memory Hessian.  A trial point at which the simulation diverges evaluates to a
non-finite cost: IPOPT treats it as an evaluation error and cuts the step back (a failed point,
not a crash); such points are counted.  Held-out runs (other inertias, and the
training scenario under the parameter set's disturbance step) are simulated with the SX/compiled engine
before and after, with their costs and metrics.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from design.suggest import unknown_name
from design.designs import Design
from design.schema import AXES
from sim.output.progress import format_seconds, progress_line

__all__ = ["tunable", "tunable_variants", "COSTS", "Variable", "TuneRun", "TuneResult", "tune",
           "cost_function", "trajectory_cost", "render_tune", "plot_tune"]

#: Cost names.
COSTS = ("ise", "itae")


def tunable(variant: str) -> dict:
    """``{design field: Tunable}`` of controller ``variant`` (its law module's ``TUNABLE``;
    empty when it has no adaptation gains, or is not registered)."""
    from design.registry import CONTROLLER_NAMES, law_module

    if variant not in CONTROLLER_NAMES:
        return {}
    return dict(getattr(law_module(variant), "TUNABLE", {}))


def tunable_variants() -> tuple[str, ...]:
    """The registered controllers with adaptation gains to tune, in registry order."""
    from design.registry import CONTROLLER_NAMES

    return tuple(n for n in CONTROLLER_NAMES if tunable(n))


_EPS = 1e-6


def _fail(msg: str):
    from design.parameters import ConfigError

    return ConfigError([msg])


@dataclass(frozen=True)
class Variable:
    """One tuned number: ``name`` (``'pitch.Gamma'``), the loop parameters it sets, its start.

    ``log``: the optimizer works on ``log10(value / start)``.
    """

    name: str
    axis: str
    field: str
    index: int | None
    parameter_names: tuple[str, ...]
    start: float
    log: bool
    lower: float
    upper: float


@dataclass(frozen=True)
class TuneRun:
    """Cost and metrics of one training or held-out run, before and after tuning."""

    name: str
    inertia: tuple[float, float, float]
    cost_before: float
    cost_after: float
    rms_error_deg_before: dict = field(default_factory=dict)
    rms_error_deg_after: dict = field(default_factory=dict)


@dataclass(frozen=True)
class TuneResult:
    """What :func:`tune` found.

    Attributes
    ----------
    variant, scenario, cost : str
    effort_weight, duration : float
    variables : tuple of Variable
    before, after : tuple of float
        The tuned numbers at the start and at the optimum.
    objective_before, objective_after : float
        The training objective ``J`` (mean over the training runs).
    training, heldout : tuple of TuneRun
    status : str
        IPOPT's return status.
    iterations, evaluations, failed_points : int
    seconds : float
    design : design.designs.Design
        The scenario's design with the tuned gains (simulate it with ``run_scenario(...,
        design=...)``).
    snippet : str
        Parameter-file lines with the tuned gains.
    plant : str
        The plant kind trained on.
    """

    variant: str
    scenario: str
    cost: str
    effort_weight: float
    duration: float
    variables: tuple
    before: tuple
    after: tuple
    objective_before: float
    objective_after: float
    training: tuple
    heldout: tuple
    status: str
    iterations: int
    evaluations: int
    failed_points: int
    seconds: float
    design: Design
    snippet: str
    plant: str = ""

    def to_dict(self) -> dict:
        """JSON-able form."""
        def runs(rs):
            return [{"name": r.name, "inertia": list(r.inertia), "cost_before": r.cost_before,
                     "cost_after": r.cost_after, "rms_error_deg_before": r.rms_error_deg_before,
                     "rms_error_deg_after": r.rms_error_deg_after} for r in rs]
        return _finite_json({"variant": self.variant, "scenario": self.scenario,
                             "plant": self.plant,
                "cost": self.cost,
                "effort_weight": self.effort_weight, "duration_s": self.duration,
                "gains": {v.name: {"before": b, "after": a, "bounds": [v.lower, v.upper]}
                          for v, b, a in zip(self.variables, self.before, self.after)},
                "objective": {"before": self.objective_before, "after": self.objective_after},
                "training": runs(self.training), "heldout": runs(self.heldout),
                "solver": {"status": self.status, "iterations": self.iterations,
                           "evaluations": self.evaluations,
                           "failed_points": self.failed_points, "seconds": self.seconds},
                "snippet": self.snippet})


def _finite_json(obj):
    """``obj`` with non-finite floats as the strings ``"inf"``, ``"-inf"``, ``"nan"`` (a run
    that diverges has an infinite cost), as in ``metrics.json``."""
    if isinstance(obj, dict):
        return {k: _finite_json(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_finite_json(v) for v in obj]
    if isinstance(obj, float) and not math.isfinite(obj):
        return "nan" if math.isnan(obj) else ("inf" if obj > 0 else "-inf")
    return obj


# --------------------------------------------------------------------------------------------
# variables
# --------------------------------------------------------------------------------------------

def _variables(design: Design, names: tuple[str, ...], bounds) -> list[Variable]:
    variant = design.controller
    spec = tunable(variant)
    if not spec:
        raise _fail(f"VARIANT: {variant!r} has no adaptation gains to tune; tunable: "
                    f"{', '.join(tunable_variants())}")
    lo, hi = bounds
    out = []
    for a in design.axes:
        for fname, how in spec.items():
            tie = how.tie
            value = getattr(a, fname)
            flat = list(np.ravel(np.asarray(value, dtype=float)))
            pnames = [n for n in names if n == f"{a.axis}.{fname}"
                      or n.startswith(f"{a.axis}.{fname}[")]
            if len(pnames) != len(flat):  # pragma: no cover - guarded by the registry tests
                raise RuntimeError(f"{a.axis}.{fname}: {len(pnames)} loop parameters for "
                                   f"{len(flat)} values")
            groups = [(None, tuple(pnames), flat[0])] if tie else \
                [(i if len(flat) > 1 else None, (pn,), v) for i, (pn, v) in
                 enumerate(zip(pnames, flat))]
            for index, pn, start in groups:
                name = f"{a.axis}.{fname}" + ("" if index is None else f"[{index}]")
                if how.bounds is None:      # a gain: log scale, factors on its start
                    out.append(Variable(name, a.axis, fname, index, pn, float(start), True,
                                        float(start) * lo, float(start) * hi))
                else:                       # absolute bounds (the forgetting factor)
                    out.append(Variable(name, a.axis, fname, index, pn, float(start), False,
                                        float(how.bounds[0]), float(how.bounds[1])))
    # a field whose parameter-file key is one number for all axes is one variable
    for fname, how in spec.items():
        if how.shared:
            mine = [v for v in out if v.field == fname]
            merged = Variable(fname, "", fname, None,
                              tuple(n for v in mine for n in v.parameter_names), mine[0].start,
                              mine[0].log, mine[0].lower, mine[0].upper)
            out = [v for v in out if v.field != fname] + [merged]
    return out


def _to_values(variables, v):
    return [var.start * 10.0 ** x if var.log else x for var, x in zip(variables, v)]


def _to_opt(variables, values):
    return [math.log10(val / var.start) if var.log else val for var, val in zip(variables,
                                                                                   values)]


def _with_values(p0: np.ndarray, names, variables, values):
    p = ca.MX(ca.DM(np.asarray(p0, float))) if isinstance(values[0], ca.MX) else \
        np.array(p0, dtype=float)
    for var, val in zip(variables, values):
        for pn in var.parameter_names:
            p[names.index(pn)] = val
    return p


# --------------------------------------------------------------------------------------------
# cost
# --------------------------------------------------------------------------------------------

def _rows(loop):
    names = loop.output_names
    iy = [names.index(k) for k in ("phi", "theta", "psi")]
    iym = [names.index(f"{a}.y_m") for a in AXES]
    nx = loop.plant.nx
    iu = list(range(nx, nx + loop.plant.nu))
    return iy, iym, iu


def cost_function(loop, *, cost: str = "ise", effort_weight: float = 0.0,
                  chunk: int = 2000) -> ca.Function:
    """``C(s0, W, p) -> J``: the cost of one run of ``loop`` as a CasADi function.

    ``W`` holds the period inputs of the whole horizon (``nw x n_periods M``), ``s0`` the
    closed-loop initial state; the number of periods must be a multiple of ``chunk`` (or
    smaller than it).  Differentiable in every argument.
    """
    if cost not in COSTS:
        raise _fail(f"--cost: must be one of {', '.join(COSTS)}, got {cost!r}")
    F, M, dt = loop.period_function, loop.steps_per_period, loop.plant_dt
    iy, iym, iu = _rows(loop)
    s = ca.MX.sym("s", loop.n_state)
    c = ca.MX.sym("c", 2)              # [accumulated cost, time]
    w = ca.MX.sym("w", loop.n_w, M)
    p = ca.MX.sym("p", loop.n_p)
    s1, Y = F(s, w, p)
    e = Y[iy, :] - Y[iym, :]
    tk = c[1] + dt * ca.DM(np.arange(M)).T
    if cost == "ise":
        track = ca.sum1(e ** 2)
    else:
        track = ca.sum1(ca.sqrt(e ** 2 + _EPS ** 2)) * tk
    effort = ca.sum1(Y[iu, :] ** 2)
    inc = dt * ca.sum2(track + effort_weight * effort)
    G = ca.Function("cost_period", [ca.vertcat(s, c), w, p],
                    [ca.vertcat(s1, c[0] + inc, c[1] + M * dt)])
    return G, chunk


def _horizon_cost(G, chunk, s0, W, p, n_periods):
    M = W.shape[1] // n_periods
    k = min(chunk, n_periods)
    if n_periods % k:
        raise ValueError(f"duration: {n_periods} control periods are not a multiple of {k}")
    inner = G.mapaccum("cost_inner", k)
    outer = inner.mapaccum("cost_outer", n_periods // k) if n_periods > k else inner
    S = outer(ca.vertcat(s0, 0.0, 0.0), W, ca.repmat(p, 1, n_periods))
    return S[-2, -1]


def trajectory_cost(result, *, cost: str = "ise", effort_weight: float = 0.0) -> float:
    """The same cost from a recorded run (:class:`sim.output.results.SimResult`): the oracle of the
    symbolic one (sums over the samples before each plant step)."""
    dt = float(result.dt_plant)
    e = np.asarray(result.e, float)[:-1]
    u = np.asarray(result.u, float)[:-1]
    t = np.asarray(result.t, float)[:-1]
    if cost == "ise":
        track = np.sum(e ** 2, axis=1)
    else:
        track = np.sum(np.sqrt(e ** 2 + _EPS ** 2), axis=1) * t
    return float(dt * np.sum(track + effort_weight * np.sum(u ** 2, axis=1)))


# --------------------------------------------------------------------------------------------
# runs
# --------------------------------------------------------------------------------------------

def _inertias(base, n: int, seed: int) -> list[tuple[float, float, float]]:
    """``n`` inertia triples, log-uniform in [0.5, 2] x ``base`` per axis (seeded)."""
    rng = np.random.default_rng(seed)
    f = 10.0 ** rng.uniform(math.log10(0.5), math.log10(2.0), size=(n, 3))
    return [tuple(float(b * x) for b, x in zip(base, row)) for row in f]


def _setup(name, params, duration, plant):
    from sim.engine import signals
    from sim.engine.run import _initial_state
    from sim.studies.scenarios import _cached_loop, scenario_inputs, scenario_setup

    run = scenario_setup(name, params, duration=duration, plant=plant)
    loop = _cached_loop(run)
    n = signals.step_count(run.duration, loop.plant_dt)
    M = loop.steps_per_period
    n_periods = n // M
    t = np.arange(n_periods * M) * loop.plant_dt
    inp = scenario_inputs(name, run.params, t, n_noise=loop.n_noise, plant=run.plant)
    noise = inp["noise"] if inp["noise"] is not None else np.zeros((t.size, loop.n_noise))
    W = np.hstack([inp["reference"], inp["disturbance"], noise]).T
    s0 = _initial_state(loop, **run.initial_states())
    return run, loop, W, s0, n_periods


def _plant_p(run, inertia):
    """``run.p`` with the plant's inertias (its run-time parameters ``inertia[i]``) replaced."""
    p = np.array(run.p, dtype=float)
    names = run.setup.plant.parameter_names
    for i, value in enumerate(inertia):
        p[names.index(f"inertia[{i}]")] = float(value)
    return p


def _recorded(name, params, design, duration, plant, inertia, cost, rho):
    """(cost, rms per axis) of a recorded run with ``design`` on ``inertia`` (SX engine)."""
    from sim.engine import DivergenceError
    from sim.studies.scenarios import run_scenario

    p2 = params.with_scenario(name, plant_inertia=tuple(inertia))
    try:
        r = run_scenario(name, p2, duration=duration, plant=plant, design=design)
    except DivergenceError:
        return math.inf, {a: math.inf for a in AXES}
    m = r.metrics()
    return trajectory_cost(r, cost=cost, effort_weight=rho), \
        {a: float(m[a]["rms_error_deg"]) for a in AXES}


def _design_with(design: Design, variables, values) -> Design:
    out = design
    for var, val in zip(variables, values):
        cur = getattr(out[var.axis or AXES[0]], var.field)
        if isinstance(cur, tuple):
            arr = np.array(cur, dtype=float)
            flat = arr.reshape(-1)
            if var.index is None:
                flat[:] = val
            else:
                flat[var.index] = val
            new = _tuplify(flat.reshape(arr.shape))
        else:
            new = float(val)
        out = out.replace(axis=var.axis or None, **{var.field: new})
    return Design(design.controller, out.axes, f"{design.source} with tuned gains")


def _tuplify(a):
    if a.ndim == 1:
        return tuple(float(v) for v in a)
    return tuple(_tuplify(r) for r in a)


def _snippet(design: Design, variables, values) -> str:
    spec = tunable(design.controller)
    tuned = _design_with(design, variables, values)
    lines = ["# Adaptation gains tuned by `hover-design tune` (paste into your parameter file)."]
    fields = list(dict.fromkeys(var.field for var in variables))   # in order, once each
    for field_name in fields:
        how = spec[field_name]
        section, key = how.key.split(".")
        vals = []
        for a in tuned.axes:
            v = getattr(a, field_name)
            if how.tie:                                 # one value for the field's entries
                v = v[0]
            vals.append(v)
        if how.shared:                                  # one number for all axes
            vals = vals[0]
        lines += [f"[{section}]", f"{key} = {_toml(vals)}"]
    return "\n".join(lines) + "\n"


def _toml(v):
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_toml(x) for x in v) + "]"
    return f"{float(v):.6g}"


# --------------------------------------------------------------------------------------------
# tune
# --------------------------------------------------------------------------------------------

def tune(variant: str, params=None, *, scenario: str | None = None, cost: str = "ise",
         effort_weight: float = 0.0, inertias: int = 0, bounds=(0.1, 10.0),
         duration: float | None = None, plant: str | None = None, seed: int = 0,
         max_iterations: int = 30, heldout: bool = True, progress=None) -> TuneResult:
    """Tune the adaptation gains of ``variant`` through the simulated closed loop.

    Parameters
    ----------
    variant : str
        A controller with adaptation gains (:func:`tunable_variants`: its law module's
        ``TUNABLE``; the paper's ``'mrac_fsf'``, ``'mrac_of'``, ``'mrac_dr'``, ``'istr'``).
    params : design.parameters.ParameterSet, optional
        Default: the paper's set.
    scenario : str, keyword-only
        Training scenario (default: the variant's scenario in the parameter set).
    cost : {'ise', 'itae'}, keyword-only
    effort_weight : float, keyword-only
        ``rho >= 0`` on ``int u^2 dt`` (N^2 m^2 s).
    inertias : int, keyword-only
        0: train on the scenario's own plant; N > 0: on N sampled inertia triples (log-uniform
        in [0.5, 2] x the plant's, seeded) at once (robust tuning).
    bounds : (float, float), keyword-only
        Factors on the starting gains (log-scaled gains; the forgetting factor uses [0.5, 1]).
    duration : float, keyword-only
        Training horizon (s); default the scenario's.
    plant : str, keyword-only
        Plant kind override.
    seed : int, keyword-only
        Seed of the sampled inertias (held-out ones use ``seed + 1``).
    max_iterations : int, keyword-only
        IPOPT iterations.
    heldout : bool, keyword-only
        Also evaluate held-out runs: 3 other inertias (seed + 1), and the training scenario
        with the parameter set's first disturbance step (``[scenario.mrac_dr]``'s 1 N m
        pitch step at 30 s in the paper set) over that scenario's horizon.
    progress : callable, optional
        Receives progress lines.

    Returns
    -------
    TuneResult

    Raises
    ------
    design.parameters.ConfigError
        Unknown variant or scenario, bad bounds, cost or weight (one line each).
    """
    from design.parameters import load_parameters

    params = load_parameters() if params is None else params
    say = progress or (lambda _line: None)
    if not tunable(variant):
        raise _fail(f"VARIANT: must be one of {', '.join(tunable_variants())} (the adaptive "
                    f"variants), got {variant!r}")
    if scenario is None:
        scenario = params.scenario_of(variant)[0]
    if scenario not in params.scenario_names:
        raise _fail(f"--scenario: {unknown_name('scenario', scenario, params.scenario_names)}")
    if params.scenario(scenario).controller != variant:
        raise _fail(f"--scenario: {scenario!r} runs {params.scenario(scenario).controller!r}, "
                    f"not {variant!r}")
    if cost not in COSTS:
        raise _fail(f"--cost: must be one of {', '.join(COSTS)}, got {cost!r}")
    if not (math.isfinite(effort_weight) and effort_weight >= 0):
        raise _fail(f"--effort-weight: must be a finite number >= 0, got {effort_weight!r}")
    lo, hi = (float(b) for b in bounds)
    if not (0 < lo <= 1 <= hi < math.inf):
        raise _fail(f"--bounds: expected factors LO:HI with 0 < LO <= 1 <= HI, got {lo:g}:{hi:g}")
    if isinstance(inertias, bool) or not isinstance(inertias, int) or not 0 <= inertias <= 64:
        raise _fail(f"--inertias: expected an integer in [0, 64], got {inertias!r}")

    t_start = time.perf_counter()
    run, loop, W, s0, n_periods = _setup(scenario, params, duration, plant)
    names = loop.parameter_names
    variables = _variables(run.design, names, (lo, hi))
    G, chunk = cost_function(loop, cost=cost, effort_weight=effort_weight)
    chunk = math.gcd(n_periods, chunk) if n_periods > chunk else n_periods
    train = [tuple(run.inertia)] if inertias == 0 else _inertias(run.inertia, inertias, seed)
    v = ca.MX.sym("v", len(variables))
    values = [var.start * 10.0 ** v[i] if var.log else v[i] for i, var in enumerate(variables)]
    J = 0
    for inertia in train:
        p = _with_values(_plant_p(run, inertia), names, variables, values)
        J = J + _horizon_cost(G, chunk, ca.DM(s0), ca.DM(W), p, n_periods)
    J = J / len(train)
    x_lo = [math.log10(lo) if var.log else var.lower for var in variables]
    x_hi = [math.log10(hi) if var.log else var.upper for var in variables]
    x0 = _to_opt(variables, [var.start for var in variables])
    j0 = float(ca.Function("J0", [v], [J])(x0))
    if not (math.isfinite(j0) and j0 > 0):
        raise _fail(f"{scenario}: the starting gains diverge in training (J = {j0}); start "
                    f"elsewhere")
    J = J / j0                          # the optimizer sees J / J(start): 1 at the start
    fJ = ca.Function("J", [v], [J])
    say(f"tune {variant} on {scenario}: {len(variables)} gains, {len(train)} training run(s) "
        f"of {run.duration:g} s, J = {j0:.6g}")
    counter = {"evals": 0, "failed": 0, "best": 1.0, "last": 0.0}
    t_opt = time.perf_counter()

    def _eval_line(value: float) -> None:
        """At most one line a second: evaluations, J / J(start), best so far, rate."""
        now = time.perf_counter()
        if np.isfinite(value):
            counter["best"] = min(counter["best"], value)
        if now - counter["last"] < 1.0:
            return
        counter["last"] = now
        el = now - t_opt
        n = counter["evals"]
        say(f"  optimizing  eval {n:>5d}  J/J0 {value:10.6g}  best {counter['best']:10.6g}  "
            f"{n / el if el > 0 else 0.0:6.2f} evals/s  elapsed {format_seconds(el)}  "
            f"(at most {int(max_iterations)} iterations)")

    class _Counted(ca.Callback):
        def __init__(self):
            ca.Callback.__init__(self)
            self.construct("J_counted", {})

        def get_n_in(self):
            return 1

        def get_n_out(self):
            return 1

        def get_sparsity_in(self, i):
            return ca.Sparsity.dense(len(variables), 1)

        def eval(self, arg):
            out = fJ(arg[0])
            counter["evals"] += 1
            if not np.isfinite(float(out)):
                counter["failed"] += 1
            _eval_line(float(out))
            return [out]

        def has_jacobian(self):
            return True

        def get_jacobian(self, name, inames, onames, opts):
            x = ca.MX.sym("x", len(variables))
            out = ca.MX.sym("out", 1)
            grad = ca.Function("g", [v], [ca.jacobian(J, v)])
            return ca.Function(name, [x, out], [grad(x)], inames, onames, opts)

    counted = _Counted()
    x = ca.MX.sym("x", len(variables))
    nlp = {"x": x, "f": counted(x)}
    opts = {"ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes",
            "ipopt.max_iter": int(max_iterations),
            "ipopt.hessian_approximation": "limited-memory", "ipopt.tol": 1e-6}
    solver = ca.nlpsol("tune", "ipopt", nlp, opts)
    sol = solver(x0=x0, lbx=x_lo, ubx=x_hi)
    stats = solver.stats()
    x_opt = [float(a) for a in np.asarray(sol["x"]).ravel()]
    j1 = float(sol["f"]) * j0
    if not (math.isfinite(j1) and j1 <= j0):   # never return worse than the start
        x_opt, j1 = x0, j0
    after = _to_values(variables, x_opt)
    before = [var.start for var in variables]
    tuned = _design_with(run.design, variables, after)
    say(f"J: {j0:.6g} -> {j1:.6g} ({stats.get('return_status', '?')}, "
        f"{stats.get('iter_count', 0)} iterations, {counter['evals']} evaluations, "
        f"{counter['failed']} failed points)")

    def evaluate(name, inertia, base_design, new_design, p, horizon=run.duration):
        cb, rb = _recorded(name, p, base_design, horizon, plant, inertia, cost,
                           effort_weight)
        ca_, ra = _recorded(name, p, new_design, horizon, plant, inertia, cost,
                            effort_weight)
        return TuneRun(name, tuple(inertia), cb, ca_, rb, ra)

    step_run = heldout and params.scenario(scenario).disturbance is None and any(
        r.disturbance is not None for _, r in params.scenarios)
    n_eval = len(train) + (3 if heldout else 0) + int(step_run)
    t_eval = time.perf_counter()
    done = [0]
    name_width = len("checked ") + len(scenario) + max(len(n) for n in params.scenario_names) + 6

    def _counted(r):
        done[0] += 1
        say(progress_line(done[0], n_eval, elapsed=time.perf_counter() - t_eval,
                          label=f"checked {r.name}", label_width=name_width,
                          detail="before and after", unit="runs"))
        return r

    training = tuple(_counted(evaluate(scenario, i, run.design, tuned, run.params))
                     for i in train)
    held = []
    if heldout:
        for inertia in _inertias(run.inertia, 3, seed + 1):
            held.append(_counted(evaluate(scenario, inertia, run.design, tuned, run.params)))
        # the tuned controller under a disturbance it was not trained for: the first
        # disturbance step of the parameter set, over that scenario's horizon
        dist = next(((n, r) for n, r in params.scenarios if r.disturbance is not None), None)
        if dist is not None and params.scenario(scenario).disturbance is None:
            from dataclasses import replace

            dname, drec = dist
            horizon = drec.duration_s or params.simulation.duration_s
            pd = run.params.with_scenario(scenario, disturbance=drec.disturbance)
            r = evaluate(scenario, run.inertia, run.design, tuned, pd, horizon)
            held.append(_counted(replace(r, name=f"{scenario}+{dname} step")))
    return TuneResult(
        variant=variant, scenario=scenario, cost=cost, effort_weight=float(effort_weight),
        duration=float(run.duration), variables=tuple(variables), before=tuple(before),
        after=tuple(after), objective_before=j0, objective_after=j1, training=training,
        heldout=tuple(held), status=str(stats.get("return_status", "")),
        iterations=int(stats.get("iter_count", 0)), evaluations=counter["evals"],
        failed_points=counter["failed"], seconds=time.perf_counter() - t_start,
        design=tuned, snippet=_snippet(run.design, variables, after), plant=str(run.plant))


def render_tune(result: TuneResult, *, fmt: str = "text") -> str:
    """Text (gains, objective, runs before/after, snippet) or JSON."""
    import json

    if fmt == "json":
        return json.dumps(result.to_dict(), indent=2, allow_nan=False, default=str)
    r = result
    lines = [f"tune {r.variant} on scenario {r.scenario}, {r.plant} plant ({r.cost}, effort weight "
             f"{r.effort_weight:g}, {r.duration:g} s per run)",
             f"solver: IPOPT {r.status}, {r.iterations} iterations, {r.evaluations} cost "
             f"evaluations, {r.failed_points} failed (diverged) points, {r.seconds:.1f} s",
             f"objective J: {r.objective_before:.6g} -> {r.objective_after:.6g}", "",
             f"{'gain':<20} {'paper':>12} {'tuned':>12} {'bounds':>24}"]
    for var, b, a in zip(r.variables, r.before, r.after):
        lines.append(f"{var.name:<20} {b:12.6g} {a:12.6g} "
                     f"{'[' + format(var.lower, '.3g') + ', ' + format(var.upper, '.3g') + ']':>24}")
    for title, runs in (("training", r.training), ("held-out", r.heldout)):
        if not runs:
            continue
        lines += ["", f"{title} runs: cost before -> after; RMS error (deg) p/r/y before -> after"]
        for t in runs:
            rb = "/".join(f"{t.rms_error_deg_before[a]:.3g}" for a in AXES)
            ra = "/".join(f"{t.rms_error_deg_after[a]:.3g}" for a in AXES)
            lines.append(f"  {t.name:<16} I = [{', '.join(f'{x:.4g}' for x in t.inertia)}]: "
                         f"{t.cost_before:.6g} -> {t.cost_after:.6g}; {rb} -> {ra}")
    lines += ["", r.snippet.rstrip()]
    return "\n".join(lines)


def plot_tune(result: TuneResult, params, path):
    """PNG: the training scenario's tracking error per axis with the paper's and the tuned
    gains (degrees), over the training horizon."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from design.designs import design_for
    from sim.studies.scenarios import run_scenario

    runs = {"paper gains": design_for(result.variant, params), "tuned gains": result.design}
    fig, axes = plt.subplots(3, 1, figsize=(8, 7), sharex=True)
    for label, d in runs.items():
        r = run_scenario(result.scenario, params, duration=result.duration, design=d,
                         plant=result.plant or None)
        for j, axis in enumerate(AXES):
            axes[j].plot(r.t, np.degrees(r.e[:, j]), lw=0.9, label=label)
            axes[j].set_ylabel(f"{axis} e (deg)")
    axes[0].legend(loc="upper right")
    axes[0].set_title(f"{result.variant}: tracking error y - y_m, paper vs tuned adaptation "
                      f"gains ({result.cost}, J {result.objective_before:.3g} -> "
                      f"{result.objective_after:.3g})", fontsize=9)
    axes[-1].set_xlabel("t (s)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
