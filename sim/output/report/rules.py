"""The measurements and verdict rules of the claims table (:mod:`.claims`).

Measurement helpers read ``{scenario: {axis: {metric: float}}}`` (nan when missing); each rule
maps measured values to one of the verdicts of :mod:`.verdicts`, with its thresholds.
"""

from __future__ import annotations

import math
from typing import Sequence

from sim.output.report.verdicts import (CLOSE, CONVERGED, FAIR_TRACKING, FROZEN, GOOD_TRACKING,
                                        NOT_REPRODUCED, PARTLY, REPRODUCED, RINGING, ROUGH,
                                        UNCHANGED, VISIBLE_PO, ZERO_ERROR, _Metrics)

# --------------------------------------------------------------------------------------------
# measurement helpers
# --------------------------------------------------------------------------------------------

def _g(metrics: _Metrics, scenario: str, axis: str, key: str) -> float:
    try:
        v = metrics[scenario][axis][key]
    except (KeyError, TypeError):
        return math.nan
    return math.nan if v is None else float(v)


def _per_axis(scenario: str, key: str, axes=("pitch", "roll", "yaw")):
    return lambda m: {a: _g(m, scenario, a, key) for a in axes}


def _step(m: _Metrics, scenario: str) -> float:
    """Reference step A (deg) of a scenario (pitch axis; all axes share the reference)."""
    return _g(m, scenario, "pitch", "reference_step_deg")


def _near(value: float, target: float) -> str:
    """reproduced within CLOSE, partly within ROUGH (relative), else not reproduced."""
    rel = abs(abs(value) - target) / abs(target)
    return REPRODUCED if rel <= CLOSE else PARTLY if rel <= ROUGH else NOT_REPRODUCED


def _all_some(flags: Sequence[bool]) -> str:
    flags = list(flags)
    return REPRODUCED if all(flags) else PARTLY if any(flags) else NOT_REPRODUCED


def _tracking(values: Sequence[float], step: float) -> str:
    if all(v <= GOOD_TRACKING * step for v in values):
        return REPRODUCED
    if all(v <= FAIR_TRACKING * step for v in values):
        return PARTLY
    return NOT_REPRODUCED


def _measure(*pairs):
    """Build a measure from ``(label, scenario, axis, key)`` tuples."""
    def fn(m):
        return {label: _g(m, sc, ax, key) for label, sc, ax, key in pairs}
    return fn


def _with_step(scenario: str, inner):
    def fn(m):
        out = inner(m)
        out["A"] = _step(m, scenario)
        return out
    return fn


def _scen_axes(scenarios, axes, key):
    return _measure(*[(f"{s}.{a}", s, a, key) for s in scenarios for a in axes])


# --------------------------------------------------------------------------------------------
# verdict rules (one function per claim where a lambda would be unreadable)
# --------------------------------------------------------------------------------------------

def _rule_overshoot_all(v):
    po = [v[a] for a in ("pitch", "roll", "yaw")]
    if all(p > VISIBLE_PO for p in po):
        return REPRODUCED
    if all(p > 0 for p in po):
        return PARTLY
    return NOT_REPRODUCED


def _rule_error_pm_step(v):
    A = v["A"]
    ok = [abs(v[f"{a}.max"] - A) <= 0.1 * A and abs(v[f"{a}.min"] + A) <= 0.1 * A
          for a in ("pitch", "roll", "yaw")]
    return _all_some(ok)


def _rule_no_ringing(v):
    counts = [v[a] for a in ("pitch", "roll", "yaw")]
    if all(c <= 1 for c in counts):
        return REPRODUCED
    if any(c <= RINGING - 1 for c in counts):
        return PARTLY
    return NOT_REPRODUCED


def _rule_requirements_missed(v):
    missed = [v[f"{a}.po"] > 20.0 or v[f"{a}.ts"] > 1.05 for a in ("pitch", "roll", "yaw")]
    return REPRODUCED if any(missed) else NOT_REPRODUCED


def _rule_not_converged(v):
    # claim: estimates do NOT converge
    return _all_some([v[a] > CONVERGED for a in ("pitch", "roll", "yaw")])


def _rule_frozen(v):
    return _all_some([v[a] <= FROZEN for a in ("pitch", "roll", "yaw")])


def _rule_eps_tiny(v):
    e = v["pitch"]
    return REPRODUCED if e < 1e-11 else PARTLY if e < 1e-6 else NOT_REPRODUCED


def _rule_no_tracking_nonlinear(v):
    A = v["A"]
    worst = max(v[a] for a in ("pitch", "roll", "yaw"))
    if worst > FAIR_TRACKING * A:
        return REPRODUCED
    if worst > FAIR_TRACKING * A / 2:
        return PARTLY
    return NOT_REPRODUCED


def _rule_istr_tracking_no_convergence(v):
    A = v["A"]
    track = all(v[f"{a}.rms"] <= GOOD_TRACKING * A for a in ("pitch", "roll", "yaw"))
    noconv = any(v[f"{a}.param_err"] > CONVERGED for a in ("pitch", "roll", "yaw"))
    if track and noconv:
        return REPRODUCED
    return PARTLY if track else NOT_REPRODUCED


def _rule_eps_negligible(v):
    late = v["pitch.late"] < 1e-6
    whole = v["pitch.all"] < 1e-6
    return REPRODUCED if late and whole else PARTLY if late else NOT_REPRODUCED


def _rule_symmetry(v):
    def close(a, b, tol):
        return abs(a - b) <= tol * max(abs(a), abs(b), 1e-12)
    ok = [close(v["pitch.rms"], v["roll.rms"], CLOSE),
          close(v["pitch.I"], v["roll.I"], CONVERGED)]
    return _all_some(ok)


def _rule_start_bad_end_good(v):
    A = v["A"]
    good_end = v["last"] <= GOOD_TRACKING * A
    improved = v["first"] > 2.0 * v["last"]
    return REPRODUCED if good_end and improved else PARTLY if (good_end or improved) else \
        NOT_REPRODUCED


def _rule_yaw_zero_but_unlike_model(v):
    A = v["A"]
    zero = v["final"] <= ZERO_ERROR * A
    unlike = v["rms"] > GOOD_TRACKING * A
    return REPRODUCED if zero and unlike else PARTLY if zero or unlike else NOT_REPRODUCED


def _rule_pitch_to_zero_yaw_fluct(v):
    A = v["A"]
    ok = [v["pitch.last_peak"] <= GOOD_TRACKING * A,
          v["yaw.peak_ratio"] < 1.0,
          v["yaw.last_peak"] > v["pitch.last_peak"]]
    return _all_some(ok)


def _rule_richer(first: str, second: str):
    def rule(v):
        return REPRODUCED if v[first] > v[second] else NOT_REPRODUCED
    return rule


def _rule_converged(v):
    rel = abs(v["rel_err"])
    if rel <= CONVERGED:
        return REPRODUCED
    if rel <= 4 * CONVERGED and abs(v["final"] - v["true"]) < abs(v["initial"] - v["true"]):
        return PARTLY
    return NOT_REPRODUCED


def _rule_slow_wrong(v):
    wrong = abs(v["rel_err"]) > CONVERGED
    settled = abs(v["drift"]) <= 0.01
    return REPRODUCED if wrong and settled else PARTLY if wrong else NOT_REPRODUCED


def _rule_similar_and_settles(v):
    A = v["A"]
    return _all_some([v["rms"] <= FAIR_TRACKING * A, v["settled"] == 1.0])


def _rule_underdamped_more(v):
    return _all_some([v["po"] > v["model_po"], v["rev"] > v["model_rev"]])


def _rule_not_settled_in_half(v):
    A = v["A"]
    return _all_some([v[f"{a}.final"] > ZERO_ERROR * A for a in ("pitch", "yaw")])


def _rule_shrinking(v):
    mono = [v[f"{a}.decreasing"] == 1.0 for a in ("pitch", "yaw")]
    overall = [v[f"{a}.ratio"] < 1.0 for a in ("pitch", "yaw")]
    if all(mono):
        return REPRODUCED
    return PARTLY if all(overall) or any(mono) else NOT_REPRODUCED


def _rule_inertia_unchanged(v):
    return _all_some([abs(v[f"{a}.change"]) <= UNCHANGED and abs(v[f"{a}.rel_err"]) > CONVERGED
                      for a in ("pitch", "yaw")])


def _rule_yaw_unaffected(v):
    diff = abs(v["after"] - v["before"])
    if diff <= max(0.10 * v["before"], 0.05):
        return REPRODUCED
    return PARTLY if diff <= max(0.5 * v["before"], 0.25) else NOT_REPRODUCED


def _rule_perfect_before_after(v):
    A = v["A"]
    vals = [v[k] for k in v if k != "A"]
    return _tracking(vals, A)


def _rule_recovery_4s(v):
    return _near(v["pitch"], 4.0) if math.isfinite(v["pitch"]) else NOT_REPRODUCED


def _rule_first_half_fluct(v):
    more_than_fsf = v["dr"] > 1.2 * v["fsf"]
    more_than_later = v["dr"] > 2.0 * v["dr_before"]
    return REPRODUCED if more_than_fsf else PARTLY if more_than_later else NOT_REPRODUCED


def _rule_12deg(v):
    return _near(v["pitch"], 12.0)


def _rule_same_as(tol_rel: float, tol_abs: float):
    def rule(v):
        pairs = [(v[k], v[k.replace(".dr", ".fsf")]) for k in v if k.endswith(".dr")]
        ok = [abs(a - b) <= max(tol_rel * max(abs(a), abs(b)), tol_abs) for a, b in pairs]
        return _all_some(ok)
    return rule


def _rule_accurate_d(v):
    scale = max(abs(v["d_final"]), 1e-12)
    before = abs(v["dhat_before"] - v["d_before"]) <= CONVERGED * scale
    final = abs(v["dhat_final"] - v["d_final"]) <= CONVERGED * scale
    return REPRODUCED if before and final else PARTLY if before or final else NOT_REPRODUCED


def _rule_yaw_dhat_zero(v):
    return REPRODUCED if abs(v["yaw"]) <= 0.01 else PARTLY if abs(v["yaw"]) <= 0.1 else \
        NOT_REPRODUCED


def _rule_jump_08(v):
    return _near(v["pitch"], 0.8)


def _rule_drop_and_back(v):
    drop = v["drop_pct"] > 5.0
    back = abs(v["final"] - v["at_d"]) <= 0.10 * abs(v["at_d"])
    return REPRODUCED if drop and back else PARTLY if drop else NOT_REPRODUCED


def _rule_overshoot_20deg(v):
    A = v["A"]
    po = all(v[f"{a}.po"] > 0 for a in ("pitch", "roll", "yaw"))
    rng = all(abs(v[f"{a}.range"] - 2 * A) <= 0.1 * 2 * A for a in ("pitch", "roll", "yaw"))
    return REPRODUCED if po and rng else PARTLY if po or rng else NOT_REPRODUCED


def _rule_mrac_tracking(v):
    return _tracking([v[k] for k in v if k != "A"], v["A"])


def _rule_error_to_zero(v):
    A = v["A"]
    flags = [v[k] <= ZERO_ERROR * A for k in v if k != "A"]
    if all(flags):
        return REPRODUCED
    return PARTLY if sum(flags) >= len(flags) / 2 else NOT_REPRODUCED


#: A regressor is called persistently exciting in a run when PE holds at the level of
#: :mod:`sim.output.excitation` over at least this share of its windows.
PE_SHARE = 0.5


def _rule_pe_dependent(v):
    """Convergence differs between the estimates, and the measured PE of each estimate's
    regressor tells which converge: reproduced; convergence differs but PE does not explain it
    (or none converges): partly; all converge: not reproduced."""
    keys = [k[:-len(".err")] for k in v if k.endswith(".err")]
    conv = [abs(v[f"{k}.err"]) <= CONVERGED for k in keys]
    pe = [v[f"{k}.pe"] >= PE_SHARE for k in keys]
    if all(conv):
        return NOT_REPRODUCED
    if any(conv) and all(c == p for c, p in zip(conv, pe, strict=True)):
        return REPRODUCED
    return PARTLY


def _rule_leq_4s(v):
    r = v["pitch"]
    return REPRODUCED if r <= 4.0 else PARTLY if r <= 8.0 else NOT_REPRODUCED
