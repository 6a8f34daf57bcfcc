"""Pins what the report tells its users (issue 13, items 1-2).

* The 42 verdicts of the paper run (``hover-sim paper`` with ``design/params/paper.toml``) and the
  totals the README quotes (18 reproduced, 15 partly, 9 not): judged on a live run (simulation
  only, no figures: about 3 s) and re-judged from the metrics of that run stored below, so that a
  failure tells a changed rule (both fail) from a changed simulation (only the live one fails).
* Every verdict rule of :data:`sim.output.report.CLAIMS` and every threshold constant at its boundary:
  at the bound, just inside and just outside (relative step 1e-6), with the expected verdict.
  The bounds are written here as literals (2 % of A = 0.2 deg, ...), not read from the module,
  so a changed constant fails too; the constants themselves are pinned by value as well.

Every failure message names the claim id (and the threshold).
"""

from __future__ import annotations

import json
import math
import re
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path

import pytest

from sim.output import report as rp

R, P, N = rp.REPRODUCED, rp.PARTLY, rp.NOT_REPRODUCED
ROOT = Path(__file__).resolve().parents[1]
AX3 = ("pitch", "roll", "yaw")

# --------------------------------------------------------------------------------------------
# item 1: the verdicts of the paper run
# --------------------------------------------------------------------------------------------

#: Verdict of every claim on the paper run at this commit (see report.md / claims.json).
PINNED_VERDICTS = {
    "V-A.1": R, "V-A.2": R, "V-A.3": P, "V-A.4": R,
    "V-B.1": R, "V-B.2": N, "V-B.3": N, "V-B.4": N, "V-B.5": N,
    "V-C.0": R, "V-C.1": R, "V-C.2": P, "V-C.3": R, "V-C.4": R, "V-C.5": R, "V-C.6": P,
    "V-D.1": P, "V-D.2": P, "V-D.3": R, "V-D.4": P, "V-D.5": R, "V-D.6": R, "V-D.6a": P,
    "V-E.1": R, "V-E.2": P, "V-E.3": P, "V-E.4": N, "V-E.5": R, "V-E.6": N, "V-E.7": P,
    "V-E.8": R, "V-E.9": R, "V-E.10": P, "V-E.11": N, "V-E.12": R,
    "VI.1": R, "VI.2": P, "VI.3": N, "VI.4": N, "VI.5": P, "VI.6": P, "VI.7": P,
}
#: The README's totals ("Of the 42 claims ..., 18 are reproduced, 15 partly and 9 not").
PINNED_TOTALS = {R: 18, P: 15, N: 9}


#: The metrics of the paper run that the claims read (from ``metrics.json`` of ``hover-sim
#: paper`` at the commit the verdicts were pinned).
PAPER_METRICS = {
    "istr_linear": {
        "pitch": {
            "estimation_error_max": 0.01727645308036968,
            "estimation_error_max_late": 0.002549109752365261,
            "parameter_change_max": 0.4917359312325147,
            "parameter_rel_error_final": 0.027684862144107997,
            "reference_step_deg": 10.0,
            "rms_error_deg": 0.13208907238362208,
        },
        "roll": {
            "parameter_change_max": 0.4917359312325147,
            "parameter_rel_error_final": 0.027684862144107997,
            "rms_error_deg": 0.13208907238362208,
        },
        "yaw": {
            "parameter_change_max": 0.493771238468787,
            "parameter_rel_error_final": 0.011348701950329684,
            "rms_error_deg": 0.11332006489813119,
        },
    },
    "istr_nonlinear": {
        "pitch": {
            "reference_step_deg": 10.0,
            "rms_error_deg": 0.1775889562647945,
        },
        "roll": {
            "rms_error_deg": 0.2491709760031855,
        },
        "yaw": {
            "rms_error_deg": 0.11332006489813119,
        },
    },
    "mrac_dr": {
        "pitch": {
            "disturbance_estimate_before": -0.0008053582173254564,
            "disturbance_estimate_final": 1.0680132795907311,
            "disturbance_true_before": 0.0,
            "disturbance_true_final": 1.0,
            "final_abs_error_deg": 0.007051693874300777,
            "inertia_estimate_at_disturbance": 0.04176803340772006,
            "inertia_estimate_drop_pct": 0.0,
            "inertia_estimate_final": 0.11611563172243258,
            "inertia_rel_error_final": 1.1035440529426193,
            "input_after_disturbance_nm": -1.4505256011482248,
            "peak_error_after_disturbance_deg": 9.217119161567148,
            "recovery_time_s": 5.159406221092745,
            "reference_step_deg": 10.0,
            "rms_error_before_disturbance_deg": 0.030895256692648386,
            "rms_error_deg": 0.8563747402895301,
            "rms_error_first_half_deg": 0.030345895695600325,
        },
        "roll": {
            "final_abs_error_deg": 0.00016221601775377913,
        },
        "yaw": {
            "disturbance_estimate_final": -0.000614957526102235,
            "final_abs_error_deg": 0.0016895154725138648,
            "inertia_estimate_final": 0.7999806396034179,
            "inertia_rel_error_final": 6.246201445683133,
            "max_abs_input_nm": 0.3877696878964404,
            "peak_error_after_disturbance_deg": 1.813065862845751,
            "peak_error_same_phase_before_deg": 1.8340098552406319,
            "rms_error_before_disturbance_deg": 0.4825450092138749,
            "rms_error_deg": 0.4807640171135542,
            "rms_error_first_period_deg": 0.38255013225383794,
        },
    },
    "mrac_fsf": {
        "pitch": {
            "error_peak_last_deg": 0.10942249508789242,
            "final_abs_error_deg": 0.002724623174824226,
            "inertia_estimate_final": 0.05460587476295475,
            "inertia_estimate_initial": 0.04,
            "inertia_rel_error_final": -0.010763138352269065,
            "inertia_true": 0.0552,
            "input_reversals": 2.0,
            "reference_step_deg": 10.0,
            "rms_error_deg": 0.03798356227776416,
            "rms_error_first_half_deg": 0.08030124035755931,
            "rms_error_first_period_deg": 0.0869622367071035,
        },
        "roll": {
            "final_abs_error_deg": 0.004632253998726842,
            "inertia_estimate_final": 0.05597547144179212,
            "rms_error_deg": 0.03127030502856253,
        },
        "yaw": {
            "error_peak_last_deg": 2.4353476346304976,
            "error_peak_ratio": 0.8113411919407438,
            "final_abs_error_deg": 0.23402698702434685,
            "inertia_estimate_drift_last_period": -0.035044361308545456,
            "inertia_estimate_final": 0.7927548357654295,
            "inertia_rel_error_final": 6.180750323962223,
            "input_reversals": 1.0,
            "max_abs_input_nm": 0.4297671721094666,
            "rms_error_deg": 0.8955730342971348,
            "rms_error_first_period_deg": 0.7620408302141569,
        },
    },
    "mrac_of": {
        "pitch": {
            "error_peak_ratio": 0.8159140968061429,
            "error_peaks_decreasing": 0.0,
            "final_abs_error_deg": 0.22418982730878312,
            "inertia_estimate_change": -2.8422509876918634e-06,
            "inertia_rel_error_final": -0.2753643784427447,
            "input_reversals": 2.0,
            "reference_step_deg": 10.0,
            "rms_error_deg": 0.5893135090207126,
            "settled": 0.0,
        },
        "roll": {
            "final_abs_error_deg": 0.2246942688812762,
            "rms_error_deg": 0.5863677852259702,
        },
        "yaw": {
            "error_peak_ratio": 0.9937766943118723,
            "error_peaks_decreasing": 1.0,
            "final_abs_error_deg": 0.3927708120043654,
            "inertia_estimate_change": -0.002486415419477722,
            "inertia_rel_error_final": 6.22835930855451,
            "input_reversals": 6.0,
            "model_overshoot_pct": 20.00636563470547,
            "model_reversals": 2.0,
            "output_reversals": 6.0,
            "overshoot_pct": 17.784989726485207,
            "rms_error_deg": 1.9522724983188184,
        },
    },
    "mrac_of_authors": {
        "pitch": {
            "inertia_estimate_change": -1.4118815382102579e-05,
            "inertia_rel_error_final": -0.2753725498662189,
        },
        "yaw": {
            "inertia_estimate_change": -0.019419426621785918,
            "inertia_rel_error_final": 6.105656328827639,
        },
    },
    "proportional": {
        "pitch": {
            "error_range_deg": 20.000000000000007,
            "input_reversals": 1.0,
            "max_error_deg": 10.00000000000012,
            "min_error_deg": -9.999999999999885,
            "overshoot_pct": 9.473590704299108,
            "reference_step_deg": 10.0,
            "settling_time_s": 0.8462147437262786,
        },
        "roll": {
            "error_range_deg": 20.000000000000018,
            "input_reversals": 1.0,
            "max_error_deg": 10.000000000000068,
            "min_error_deg": -9.99999999999995,
            "overshoot_pct": 3.7554016181824457,
            "settling_time_s": 0.9998772664308291,
        },
        "yaw": {
            "error_range_deg": 20.011502085022304,
            "input_reversals": 4.0,
            "max_error_deg": 10.005705248344874,
            "min_error_deg": -10.00579683667743,
            "overshoot_pct": 44.57009000355684,
            "settling_time_s": 4.91851999808415,
        },
    },
}

#: The PE shares of the paper run's MRAC regressors (``pe_fraction``, sim.output.excitation), read
#: by VI.6 since it is judged on the measured excitation.
for _s, (_pitch, _yaw) in {"mrac_fsf": (1.0, 0.0), "mrac_of": (0.0, 0.0),
                           "mrac_dr": (1.0, 0.9707753653079336)}.items():
    PAPER_METRICS[_s]["pitch"]["pe_fraction"] = _pitch
    PAPER_METRICS[_s]["yaw"]["pe_fraction"] = _yaw


# --------------------------------------------------------------------------------------------
# the run the verdicts come from
# --------------------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def paper_run(tmp_path_factory):
    """The paper run without figures and trajectory files (the simulations take about 3 s)."""
    from design.parameters import load_parameters
    from sim.studies.paper import run_paper

    out = tmp_path_factory.mktemp("paper")
    res = run_paper(load_parameters(), out=out, progress=None, figures=False,
                    trajectories=False, workers=0)
    assert not res.diverged, res.diverged
    return res


def _verdict_problems(verdicts: dict[str, str], measured: dict[str, dict] | None = None):
    problems = []
    for cid, want in PINNED_VERDICTS.items():
        got = verdicts.get(cid, "<missing>")
        if got != want:
            extra = f" (measured {measured[cid]})" if measured and cid in measured else ""
            problems.append(f"claim {cid}: verdict {got!r}, pinned {want!r}{extra}")
    for cid in sorted(set(verdicts) - set(PINNED_VERDICTS)):
        problems.append(f"claim {cid}: not pinned (add its verdict to PINNED_VERDICTS)")
    return problems


def test_claim_table_is_the_pinned_one():
    ids = [c.id for c in rp.CLAIMS]
    assert len(ids) == 42 == len(PINNED_VERDICTS), len(ids)
    assert ids == list(PINNED_VERDICTS), "claim ids or their order changed"
    assert sum(PINNED_TOTALS.values()) == 42
    assert Counter(PINNED_VERDICTS.values()) == PINNED_TOTALS


def test_paper_run_verdicts_are_pinned(paper_run):
    verdicts = {a.claim.id: a.verdict for a in paper_run.assessments}
    measured = {a.claim.id: a.measured for a in paper_run.assessments}
    problems = _verdict_problems(verdicts, measured)
    assert not problems, "paper run verdicts changed:\n" + "\n".join(problems)


def test_paper_run_totals_are_the_readme_totals(paper_run):
    counts = Counter(a.verdict for a in paper_run.assessments)
    assert dict(counts) == PINNED_TOTALS, (
        f"totals of the paper run {dict(counts)} != pinned {PINNED_TOTALS} (the README quotes "
        "18 / 15 / 9); claims off: "
        + ", ".join(_verdict_problems({a.claim.id: a.verdict for a in paper_run.assessments})))
    report = paper_run.report_path.read_text()
    line = (f"**Verdicts**: {PINNED_TOTALS[R]} reproduced, {PINNED_TOTALS[P]} partly, "
            f"{PINNED_TOTALS[N]} not reproduced (of 42 claims).")
    assert line in report, "report.md verdict summary changed"
    claims = json.loads(paper_run.claims_path.read_text())["claims"]
    problems = _verdict_problems({c["id"]: c["verdict"] for c in claims})
    assert not problems, "claims.json verdicts changed:\n" + "\n".join(problems)


def test_readme_quotes_the_pinned_totals():
    text = " ".join((ROOT / "README.md").read_text(encoding="utf-8").split())
    m = re.search(r"Of the (\d+) claims in Sections V and VI, (\d+) are reproduced, (\d+) "
                  r"partly and (\d+) not\b", text)
    assert m, "README: the sentence with the verdict totals is gone"
    assert tuple(int(g) for g in m.groups()) == (42, PINNED_TOTALS[R], PINNED_TOTALS[P],
                                                 PINNED_TOTALS[N]), m.group(0)


def test_readme_table_lists_the_pinned_verdicts():
    """The README's table of claim ids by verdict (one row per section) is the pinned table."""
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    shown = {}
    for line in text.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) < 4 or not re.match(r"^(V-[A-E]|VI)\b", cells[0]):
            continue
        for verdict, cell in zip((R, P, N), cells[1:4]):
            for id_ in re.findall(r"\b(?:V-[A-E]|VI)\.\d+a?\b", cell):
                assert id_ not in shown, f"README: {id_} listed twice"
                shown[id_] = verdict
    assert shown == PINNED_VERDICTS, {k: (shown.get(k), v) for k, v in PINNED_VERDICTS.items()
                                      if shown.get(k) != v}


def test_stored_paper_metrics_rejudged_give_the_pinned_verdicts():
    """Independent of the simulation: only the measures and rules of sim.output.report are used."""
    assessments = rp.assess_all(PAPER_METRICS)
    verdicts = {a.claim.id: a.verdict for a in assessments}
    measured = {a.claim.id: a.measured for a in assessments}
    problems = _verdict_problems(verdicts, measured)
    assert not problems, "re-judged stored metrics:\n" + "\n".join(problems)
    assert dict(Counter(verdicts.values())) == PINNED_TOTALS


# --------------------------------------------------------------------------------------------
# item 2: threshold constants, by value
# --------------------------------------------------------------------------------------------

#: The threshold constants of sim.output.report (fractions of the reference step A, or as stated).
PINNED_THRESHOLDS = {
    "GOOD_TRACKING": 0.02, "FAIR_TRACKING": 0.10, "ZERO_ERROR": 0.01, "CONVERGED": 0.05,
    "UNCHANGED": 0.01, "CLOSE": 0.25, "ROUGH": 1.0, "VISIBLE_PO": 1.0, "FROZEN": 1e-3,
    "RINGING": 3,
}


def test_threshold_constants_are_pinned():
    problems = [f"sim.output.report.{name} = {getattr(rp, name, '<missing>')!r}, pinned {want!r}"
                for name, want in PINNED_THRESHOLDS.items() if getattr(rp, name, None) != want]
    # every exported numeric constant is a threshold and is pinned here
    exported = {n for n in rp.__all__ if n.isupper()
                and isinstance(getattr(rp, n), (int, float))
                and not isinstance(getattr(rp, n), bool)}
    problems += [f"sim.output.report.{n}: exported threshold not pinned in PINNED_THRESHOLDS"
                 for n in sorted(exported - set(PINNED_THRESHOLDS))]
    assert not problems, "\n".join(problems)


# --------------------------------------------------------------------------------------------
# item 2: every rule at every bound
# --------------------------------------------------------------------------------------------

_CLAIMS = {c.id: c for c in rp.CLAIMS}


@dataclass(frozen=True)
class Edge:
    """``values[key] OP bound`` decides between verdicts ``yes`` and ``no``, all else fixed.

    Three cases: the bound itself (``yes`` for <= and >=, ``no`` for < and >), just below and
    just above it (relative step 1e-6, or 1e-9 at a zero bound).  ``exact=False`` skips the
    case at the bound where floating point cannot place a value exactly on it.
    """

    cid: str
    what: str
    base: dict = field(hash=False)
    key: str
    bound: float
    op: str
    yes: str
    no: str
    exact: bool = True

    @property
    def id(self):
        return f"{self.cid}:{self.what}:{self.key}{self.op}{self.bound:g}"

    def cases(self):
        d = abs(self.bound) * 1e-6 if self.bound else 1e-9
        below = self.yes if self.op in ("<", "<=") else self.no
        above = self.yes if self.op in (">", ">=") else self.no
        out = [("just below", self.bound - d, below), ("just above", self.bound + d, above)]
        if self.exact:
            out.append(("at", self.bound, self.yes if self.op in ("<=", ">=") else self.no))
        return out


def _edges_all_some(cid, what, passing, failing, key, bound, op, *, exact=True):
    """Edges of an 'all: reproduced, some: partly, none: not' rule for one condition.

    ``passing`` / ``failing``: values of the other inputs that make every other condition
    hold / fail.  With the others holding the edge decides R vs P, with them failing P vs N.
    """
    return [Edge(cid, what, dict(passing), key, bound, op, R, P, exact),
            Edge(cid, what + " (others fail)", dict(failing), key, bound, op, P, N, exact)]


def _tracking_edges(cid, keys, A):
    """``_tracking``: every value <= 2 % of A: R; every value <= 10 % of A: P; else N."""
    base = {**{k: 0.0 for k in keys}, "A": A}
    out = []
    for k in keys:
        out.append(Edge(cid, f"GOOD_TRACKING(A={A:g})", base, k, 0.02 * A, "<=", R, P))
        out.append(Edge(cid, f"FAIR_TRACKING(A={A:g})", base, k, 0.1 * A, "<=", P, N))
    return out


def _same_as_edges(cid, pairs, tol_rel, tol_abs):
    """``_rule_same_as(tol_rel, tol_abs)``: |dr - fsf| <= max(tol_rel max(|dr|, |fsf|), tol_abs)."""
    out = []
    # a scale b where tol_rel * b is exact: |b(1 - tol) - b| = tol b
    b = {0.10: 10.0, 0.05: 20.0}[tol_rel]
    lo = b - tol_rel * b
    for dr, fsf in pairs:
        others = [p for p in pairs if p != (dr, fsf)]
        ok = {k: 1.0 for p in others for k in p}
        bad = {p[0]: 1.0 for p in others} | {p[1]: 1000.0 for p in others}
        single = not others
        yes_no = [(ok, R, N if single else P)] + ([] if single else [(bad, P, N)])
        for other, yes, no in yes_no:
            tag = "" if other is ok else " (others fail)"
            out.append(Edge(cid, f"rel {tol_rel:g} below{tag}", {**other, fsf: b}, dr, lo,
                            ">=", yes, no))
            out.append(Edge(cid, f"rel {tol_rel:g} above{tag}", {**other, fsf: lo}, dr, b,
                            "<=", yes, no))
            out.append(Edge(cid, f"abs {tol_abs:g}{tag}", {**other, fsf: 0.0}, dr, tol_abs,
                            "<=", yes, no))
            out.append(Edge(cid, f"abs {tol_abs:g} negative{tag}", {**other, fsf: 0.0}, dr,
                            -tol_abs, ">=", yes, no))
    return out


def _near_edges(cid, key, target, *, exact_low=True, exact_high=True):
    """``_near(value, target)``: | |v| - target | / target <= CLOSE (0.25): R, <= ROUGH (1): P."""
    out = []
    for sign in (1.0, -1.0):   # the magnitude is compared
        s = "" if sign > 0 else " (negative)"
        hi_op, lo_op = ("<=", ">=") if sign > 0 else (">=", "<=")
        out += [Edge(cid, "CLOSE high" + s, {}, key, sign * 1.25 * target, hi_op, R, P,
                     exact_high),
                Edge(cid, "CLOSE low" + s, {}, key, sign * 0.75 * target, lo_op, R, P,
                     exact_low),
                Edge(cid, "ROUGH high" + s, {}, key, sign * 2.0 * target, hi_op, P, N)]
    return out


def _edges():
    E = []
    add = E.extend
    # V-A.1 overshoot > VISIBLE_PO (1 %) on every axis: R; > 0 on every axis: P; else N
    for a in AX3:
        others = {b: 10.0 for b in AX3}
        add([Edge("V-A.1", "VISIBLE_PO", others, a, 1.0, ">", R, P),
             Edge("V-A.1", "> 0", others, a, 0.0, ">", P, N)])
    # V-A.2 max e within 10 % of +A and min e within 10 % of -A on every axis (all/some)
    for A in (10.0, 2.5):
        good = {f"{a}.{k}": (A if k == "max" else -A) for a in AX3 for k in ("max", "min")}
        for a in AX3:
            bad = {k: (0.0 if not k.startswith(a) else v) for k, v in good.items()}
            for key, lo, hi in ((f"{a}.max", A - 0.1 * A, A + 0.1 * A),
                                (f"{a}.min", -A - 0.1 * A, -A + 0.1 * A)):
                add(_edges_all_some("V-A.2", f"+-10% of A={A:g}", {**good, "A": A},
                                    {**bad, "A": A}, key, lo, ">="))
                add(_edges_all_some("V-A.2", f"+-10% of A={A:g}", {**good, "A": A},
                                    {**bad, "A": A}, key, hi, "<="))
    # V-A.3 reversals: <= 1 on every axis: R; <= RINGING - 1 (2) on some axis: P; else N
    for a in AX3:
        add([Edge("V-A.3", "<= 1", {b: 1.0 for b in AX3}, a, 1.0, "<=", R, P),
             Edge("V-A.3", "RINGING-1", {b: 4.0 for b in AX3}, a, 2.0, "<=", P, N)])
    # V-A.4 some axis with overshoot > 20 % or settling time > 1.05 s: R, else N
    base = {f"{a}.{k}": v for a in AX3 for k, v in (("po", 5.0), ("ts", 0.5))}
    for a in AX3:
        add([Edge("V-A.4", "PO 20 %", base, f"{a}.po", 20.0, ">", R, N),
             Edge("V-A.4", "Ts 1.05 s", base, f"{a}.ts", 1.05, ">", R, N)])
    # V-B.1, VI.4, V-E.2: _tracking
    for A in (10.0, 2.5):
        add(_tracking_edges("V-B.1", AX3, A))
        add(_tracking_edges("VI.4", [f"{s}.{a}" for s in ("mrac_fsf", "mrac_of") for a in AX3],
                            A))
        add(_tracking_edges("V-E.2", [f"{a}.{k}" for a in ("pitch", "yaw")
                                      for k in ("before", "after")], A))
    # V-B.2 parameter error > CONVERGED (5 %) on every axis (all/some)
    for a in AX3:
        add(_edges_all_some("V-B.2", "CONVERGED", {b: 1.0 for b in AX3},
                            {b: 0.0 for b in AX3}, a, 0.05, ">"))
    # V-B.3 parameter change <= FROZEN (1e-3) on every axis (all/some)
    for a in AX3:
        add(_edges_all_some("V-B.3", "FROZEN", {b: 0.0 for b in AX3},
                            {b: 1.0 for b in AX3}, a, 1e-3, "<="))
    # V-B.4 |eps| < 1e-11: R; < 1e-6: P
    add([Edge("V-B.4", "1e-11", {}, "pitch", 1e-11, "<", R, P),
         Edge("V-B.4", "1e-6", {}, "pitch", 1e-6, "<", P, N)])
    # V-B.5 worst RMS > FAIR_TRACKING A: R; > FAIR_TRACKING A / 2: P
    for A in (10.0, 2.5):
        for a in AX3:
            base = {**{b: 0.0 for b in AX3}, "A": A}
            add([Edge("V-B.5", f"FAIR_TRACKING(A={A:g})", base, a, 0.1 * A, ">", R, P),
                 Edge("V-B.5", f"FAIR_TRACKING/2(A={A:g})", base, a, 0.1 * A / 2, ">", P, N)])
    # V-C.0 roll RMS within CLOSE of pitch's, roll I within CONVERGED of pitch's (all/some)
    good = {"pitch.rms": 3.0, "roll.rms": 3.0, "pitch.I": 20.0, "roll.I": 20.0}
    for key, other, lo, hi in (("roll.rms", "pitch.rms", 2.25, 4.0),
                               ("roll.I", "pitch.I", 19.0, 20.0)):
        failing = dict(good)
        failing["pitch.I" if key == "roll.rms" else "pitch.rms"] = 1000.0
        add(_edges_all_some("V-C.0", "CLOSE" if key == "roll.rms" else "CONVERGED", good,
                            failing, key, lo, ">="))
        if key == "roll.rms":
            add(_edges_all_some("V-C.0", "CLOSE", good, failing, key, hi, "<="))
        else:   # pitch 19: |19 - 20| = 0.05 * 20 exactly
            add(_edges_all_some("V-C.0", "CONVERGED", {**good, other: 19.0},
                                {**failing, other: 19.0}, key, hi, "<="))
    # V-C.1 last <= GOOD_TRACKING A and first > 2 last: R; one of them: P
    for A in (10.0, 2.5):
        add(_edges_all_some("V-C.1", f"GOOD_TRACKING(A={A:g})", {"first": 100.0, "A": A},
                            {"first": 0.0, "A": A}, "last", 0.02 * A, "<="))
        for last, tag, yes, no in ((0.01 * A, "", R, P), (10.0 * A, " (not good end)", P, N)):
            add([Edge("V-C.1", "first > 2 last" + tag, {"last": last, "A": A}, "first",
                      2.0 * last, ">", yes, no)])
    # V-C.2 final <= ZERO_ERROR A and rms > GOOD_TRACKING A: R; one: P
    for A in (10.0, 2.5):
        add(_edges_all_some("V-C.2", f"ZERO_ERROR(A={A:g})", {"rms": A, "A": A},
                            {"rms": 0.0, "A": A}, "final", 0.01 * A, "<="))
        add(_edges_all_some("V-C.2", f"GOOD_TRACKING(A={A:g})", {"final": 0.0, "A": A},
                            {"final": A, "A": A}, "rms", 0.02 * A, ">"))
    # V-C.3 [pitch last peak <= GOOD_TRACKING A, yaw ratio < 1, yaw peak > pitch peak]
    A = 10.0
    add(_edges_all_some("V-C.3", "GOOD_TRACKING",
                        {"yaw.peak_ratio": 0.5, "yaw.last_peak": 5.0, "A": A},
                        {"yaw.peak_ratio": 2.0, "yaw.last_peak": 0.0, "A": A},
                        "pitch.last_peak", 0.2, "<="))
    add(_edges_all_some("V-C.3", "ratio < 1",
                        {"pitch.last_peak": 0.1, "yaw.last_peak": 5.0, "A": A},
                        {"pitch.last_peak": 5.0, "yaw.last_peak": 1.0, "A": A},
                        "yaw.peak_ratio", 1.0, "<"))
    for pitch_peak, tag, base, yes, no in (
            (0.1, "", {"yaw.peak_ratio": 0.5}, R, P),
            (1.0, " (others fail)", {"yaw.peak_ratio": 2.0}, P, N)):
        add([Edge("V-C.3", "yaw peak > pitch peak" + tag,
                  {**base, "pitch.last_peak": pitch_peak, "A": A}, "yaw.last_peak",
                  pitch_peak, ">", yes, no)])
    # V-C.4 / V-D.5: more reversals on the first axis than on the second: R, else N
    for cid, first, second in (("V-C.4", "pitch", "yaw"), ("V-D.5", "yaw", "pitch")):
        add([Edge(cid, f"{first} > {second}", {second: 2.0}, first, 2.0, ">", R, N),
             Edge(cid, f"{second} < {first}", {first: 2.0}, second, 2.0, "<", R, N)])
    # V-C.5 |rel_err| <= CONVERGED: R; <= 4 CONVERGED and closer than at t = 0: P
    closer = {"final": 0.5, "initial": 1.0, "true": 0.0}
    farther = {"final": 1.5, "initial": 1.0, "true": 0.0}
    for sign, op_in in ((1.0, "<="), (-1.0, ">=")):
        add([Edge("V-C.5", "CONVERGED", closer, "rel_err", sign * 0.05, op_in, R, P),
             Edge("V-C.5", "CONVERGED (not closer)", farther, "rel_err", sign * 0.05, op_in,
                  R, N),
             Edge("V-C.5", "4 CONVERGED", closer, "rel_err", sign * 0.2, op_in, P, N)])
    add([Edge("V-C.5", "closer than at t=0", {"rel_err": 0.1, "initial": 1.0, "true": 0.0},
              "final", 1.0, "<", P, N),
         Edge("V-C.5", "closer than at t=0 (below)",
              {"rel_err": 0.1, "initial": 1.0, "true": 0.0}, "final", -1.0, ">", P, N)])
    # V-C.6 |rel_err| > CONVERGED and |drift| <= 0.01: R; wrong only: P; else N
    for sign, op_wrong, op_set in ((1.0, ">", "<="), (-1.0, "<", ">=")):
        add([Edge("V-C.6", "CONVERGED", {"drift": 0.0}, "rel_err", sign * 0.05, op_wrong, R, N),
             Edge("V-C.6", "CONVERGED (drifting)", {"drift": 1.0}, "rel_err", sign * 0.05,
                  op_wrong, P, N),
             Edge("V-C.6", "drift 1 %", {"rel_err": 1.0}, "drift", sign * 0.01, op_set, R, P),
             Edge("V-C.6", "drift 1 % (converged)", {"rel_err": 0.0}, "drift", sign * 0.01,
                  op_set, N, N)])
    # V-D.1 [rms <= FAIR_TRACKING A, settled == 1] (all/some)
    for A in (10.0, 2.5):
        add(_edges_all_some("V-D.1", f"FAIR_TRACKING(A={A:g})", {"settled": 1.0, "A": A},
                            {"settled": 0.0, "A": A}, "rms", 0.1 * A, "<="))
    # V-D.2 [po > model po, reversals > model reversals] (all/some)
    add(_edges_all_some("V-D.2", "po > model", {"model_po": 20.0, "rev": 6.0, "model_rev": 2.0},
                        {"model_po": 20.0, "rev": 1.0, "model_rev": 2.0}, "po", 20.0, ">"))
    add(_edges_all_some("V-D.2", "rev > model", {"po": 30.0, "model_po": 20.0, "model_rev": 2.0},
                        {"po": 10.0, "model_po": 20.0, "model_rev": 2.0}, "rev", 2.0, ">"))
    add(_edges_all_some("V-D.2", "model po", {"po": 20.0, "rev": 6.0, "model_rev": 2.0},
                        {"po": 20.0, "rev": 1.0, "model_rev": 2.0}, "model_po", 20.0, "<"))
    # V-D.3 |e| over the last second > ZERO_ERROR A on pitch and yaw (all/some)
    for A in (10.0, 2.5):
        for a, b in (("pitch", "yaw"), ("yaw", "pitch")):
            add(_edges_all_some("V-D.3", f"ZERO_ERROR(A={A:g})", {f"{b}.final": A, "A": A},
                                {f"{b}.final": 0.0, "A": A}, f"{a}.final", 0.01 * A, ">"))
    # V-D.4 all monotone: R; all ratios < 1 or any monotone: P; else N
    for a, b in (("pitch", "yaw"), ("yaw", "pitch")):
        add([Edge("V-D.4", "ratio < 1", {"pitch.decreasing": 0.0, "yaw.decreasing": 0.0,
                                        f"{b}.ratio": 0.5}, f"{a}.ratio", 1.0, "<", P, N),
             Edge("V-D.4", "ratio < 1 (other > 1)",
                  {"pitch.decreasing": 0.0, "yaw.decreasing": 0.0, f"{b}.ratio": 2.0},
                  f"{a}.ratio", 1.0, "<", N, N)])
    # V-D.6 / V-D.6a [|change| <= UNCHANGED and |rel_err| > CONVERGED] on pitch and yaw
    for cid in ("V-D.6", "V-D.6a"):
        for a, b in (("pitch", "yaw"), ("yaw", "pitch")):
            ok = {f"{b}.change": 0.0, f"{b}.rel_err": 1.0}
            bad = {f"{b}.change": 1.0, f"{b}.rel_err": 1.0}
            for sign, op_c, op_e in ((1.0, "<=", ">"), (-1.0, ">=", "<")):
                add(_edges_all_some(cid, "UNCHANGED", {**ok, f"{a}.rel_err": 1.0},
                                    {**bad, f"{a}.rel_err": 1.0}, f"{a}.change", sign * 0.01,
                                    op_c))
                add(_edges_all_some(cid, "CONVERGED", {**ok, f"{a}.change": 0.0},
                                    {**bad, f"{a}.change": 0.0}, f"{a}.rel_err", sign * 0.05,
                                    op_e))
    # V-E.1 |after - before| <= max(10 % before, 0.05): R; <= max(50 % before, 0.25): P
    add([Edge("V-E.1", "10 %", {"before": 10.0}, "after", 11.0, "<=", R, P),
         Edge("V-E.1", "10 % below", {"before": 10.0}, "after", 9.0, ">=", R, P),
         Edge("V-E.1", "50 %", {"before": 10.0}, "after", 15.0, "<=", P, N),
         Edge("V-E.1", "50 % below", {"before": 10.0}, "after", 5.0, ">=", P, N),
         Edge("V-E.1", "0.05 deg", {"before": 0.0}, "after", 0.05, "<=", R, P),
         Edge("V-E.1", "0.25 deg", {"before": 0.0}, "after", 0.25, "<=", P, N)])
    # V-E.3: _near(recovery, 4 s) when finite; V-E.5: _near(peak, 12 deg); V-E.10: _near(0.8)
    add(_near_edges("V-E.3", "pitch", 4.0))
    add(_near_edges("V-E.5", "pitch", 12.0))
    add(_near_edges("V-E.10", "pitch", 0.8, exact_low=False))
    # V-E.4 dr > 1.2 fsf: R; dr > 2 dr_before: P; else N
    add([Edge("V-E.4", "1.2 x fsf", {"fsf": 10.0, "dr_before": 100.0}, "dr", 12.0, ">", R, N),
         Edge("V-E.4", "1.2 x fsf (vs own)", {"fsf": 10.0, "dr_before": 0.0}, "dr", 12.0, ">",
              R, P),
         Edge("V-E.4", "2 x before", {"fsf": 100.0, "dr_before": 5.0}, "dr", 10.0, ">", P, N)])
    # V-E.6, V-E.9, V-E.12: _rule_same_as
    add(_same_as_edges("V-E.6", [("first.dr", "first.fsf"), ("last.dr", "last.fsf")], 0.10,
                       0.01))
    add(_same_as_edges("V-E.9", [("yaw.dr", "yaw.fsf")], 0.10, 0.001))
    add(_same_as_edges("V-E.12", [("yaw.dr", "yaw.fsf")], 0.05, 1e-4))
    # V-E.7 |d_hat - d| <= CONVERGED |d_final| before t_d and at the end: R; one: P
    for d_final in (20.0, -20.0):
        ok_f = {"d_final": d_final, "dhat_final": d_final}
        bad_f = {"d_final": d_final, "dhat_final": 0.0}
        ok_b = {"d_before": 0.0, "dhat_before": 0.0}
        bad_b = {"d_before": 0.0, "dhat_before": 10.0}
        for bound, op in ((1.0, "<="), (-1.0, ">=")):
            add(_edges_all_some("V-E.7", f"CONVERGED before (d={d_final:g})",
                                {**ok_f, "d_before": 0.0}, {**bad_f, "d_before": 0.0},
                                "dhat_before", bound, op))
        for bound, op in ((d_final + 1.0, "<="), (d_final - 1.0, ">=")):
            add(_edges_all_some("V-E.7", f"CONVERGED final (d={d_final:g})",
                                {**ok_b, "d_final": d_final}, {**bad_b, "d_final": d_final},
                                "dhat_final", bound, op))
    # V-E.8 |yaw d_hat| <= 0.01: R; <= 0.1: P
    for sign, op in ((1.0, "<="), (-1.0, ">=")):
        add([Edge("V-E.8", "0.01 N m", {}, "yaw", sign * 0.01, op, R, P),
             Edge("V-E.8", "0.1 N m", {}, "yaw", sign * 0.1, op, P, N)])
    # V-E.11 drop > 5 % and back within 10 % of at_d: R; drop only: P; else N
    add([Edge("V-E.11", "drop 5 %", {"at_d": 10.0, "final": 10.0}, "drop_pct", 5.0, ">", R, N),
         Edge("V-E.11", "drop 5 % (not back)", {"at_d": 10.0, "final": 20.0}, "drop_pct", 5.0,
              ">", P, N),
         Edge("V-E.11", "back 10 %", {"at_d": 10.0, "drop_pct": 10.0}, "final", 11.0, "<=", R, P),
         Edge("V-E.11", "back 10 % below", {"at_d": 10.0, "drop_pct": 10.0}, "final", 9.0, ">=",
              R, P),
         Edge("V-E.11", "back 10 % (no drop)", {"at_d": 10.0, "drop_pct": 0.0}, "final", 11.0,
              "<=", N, N),
         Edge("V-E.11", "back 10 % (negative at_d)", {"at_d": -10.0, "drop_pct": 10.0}, "final",
              -11.0, ">=", R, P)])
    # VI.1 overshoot > 0 on every axis and error range within 10 % of 2A: R; one: P
    for A in (10.0, 2.5):
        po_ok = {f"{a}.po": 5.0 for a in AX3}
        rng_ok = {f"{a}.range": 2 * A for a in AX3}
        for a in AX3:
            add(_edges_all_some("VI.1", "po > 0", {**po_ok, **rng_ok, "A": A},
                                {**po_ok, **rng_ok, f"{AX3[AX3.index(a) - 1]}.range": 0.0,
                                 "A": A}, f"{a}.po", 0.0, ">"))
            for bound, op in ((2 * A + 0.1 * 2 * A, "<="), (2 * A - 0.1 * 2 * A, ">=")):
                add(_edges_all_some("VI.1", f"range 10 % of 2A (A={A:g})",
                                    {**po_ok, **rng_ok, "A": A},
                                    {**po_ok, **rng_ok, f"{AX3[AX3.index(a) - 1]}.po": 0.0,
                                     "A": A}, f"{a}.range", bound, op))
    # VI.2 all RMS <= GOOD_TRACKING A and some parameter error > CONVERGED: R; tracking: P
    for A in (10.0, 2.5):
        rms0 = {f"{a}.rms": 0.0 for a in AX3}
        for a in AX3:
            add([Edge("VI.2", f"GOOD_TRACKING(A={A:g})",
                      {**rms0, **{f"{b}.param_err": 1.0 for b in AX3}, "A": A}, f"{a}.rms",
                      0.02 * A, "<=", R, N),
                 Edge("VI.2", "CONVERGED (some axis)",
                      {**rms0, **{f"{b}.param_err": 0.0 for b in AX3}, "A": A},
                      f"{a}.param_err", 0.05, ">", R, P)])
    # VI.3 late < 1e-6 and whole < 1e-6: R; late only: P
    add([Edge("VI.3", "late 1e-6", {"pitch.all": 0.0}, "pitch.late", 1e-6, "<", R, N),
         Edge("VI.3", "whole 1e-6", {"pitch.late": 0.0}, "pitch.all", 1e-6, "<", R, P),
         Edge("VI.3", "whole 1e-6 (late fails)", {"pitch.late": 1.0}, "pitch.all", 1e-6, "<",
              N, N)])
    # VI.5 |e| <= ZERO_ERROR A on all 9: R; on at least half: P
    keys = [f"{s}.{a}" for s in ("mrac_fsf", "mrac_of", "mrac_dr") for a in AX3]
    for A in (10.0, 2.5):
        for i, k in enumerate(keys):
            others = [o for o in keys if o != k]
            add([Edge("VI.5", f"ZERO_ERROR(A={A:g})", {**{o: 0.0 for o in others}, "A": A}, k,
                      0.01 * A, "<=", R, P),
                 # 4 others hold: this one makes 5 of 9 (>= half): P, else 4 of 9: N
                 Edge("VI.5", f"half (A={A:g})",
                      {**{o: (0.0 if j < 4 else A) for j, o in enumerate(others)}, "A": A}, k,
                      0.01 * A, "<=", P, N)])
    # VI.6 some estimates converge (|err| <= CONVERGED) and some not, and PE (pe >= PE_SHARE)
    # tells which: R; convergence differs but PE does not tell which, or none converges: P;
    # all converge: N
    ests = [f"{s}.{a}" for s in ("mrac_fsf", "mrac_of", "mrac_dr") for a in ("pitch", "yaw")]
    for k in ests:
        others = [o for o in ests if o != k]
        conv_pe = {**{f"{o}.err": 0.0 for o in others}, **{f"{o}.pe": 1.0 for o in ests}}
        for s, op in ((1.0, "<="), (-1.0, ">=")):
            add([Edge("VI.6", "CONVERGED (others converge, all PE)", conv_pe, f"{k}.err",
                      s * 0.05, op, N, P),
                 Edge("VI.6", "CONVERGED (none else converges, none PE)",
                      {**{f"{o}.err": 1.0 for o in others}, **{f"{o}.pe": 0.0 for o in others},
                       f"{k}.pe": 1.0}, f"{k}.err", s * 0.05, op, R, P)])
        # k does not converge, the others converge with PE: k's PE share decides
        add([Edge("VI.6", "PE_SHARE (others converge with PE)", {**conv_pe, f"{k}.err": 1.0},
                  f"{k}.pe", 0.5, ">=", P, R)])
    # VI.7 recovery <= 4 s: R; <= 8 s: P
    add([Edge("VI.7", "4 s", {}, "pitch", 4.0, "<=", R, P),
         Edge("VI.7", "8 s", {}, "pitch", 8.0, "<=", P, N)])
    return E


EDGES = _edges()


@pytest.mark.parametrize("edge", EDGES, ids=[e.id for e in EDGES])
def test_rule_boundary(edge):
    claim = _CLAIMS[edge.cid]
    # the value set is one the rule reads (else an edge could pass without testing anything)
    labels = set(claim.measure(PAPER_METRICS))
    assert edge.key in labels and set(edge.base) <= labels, \
        f"claim {edge.cid}: edge on {edge.key!r} / {sorted(edge.base)} outside {sorted(labels)}"
    problems = []
    for where, x, want in edge.cases():
        got = claim.rule({**edge.base, edge.key: x})
        if got != want:
            problems.append(f"claim {edge.cid} [{edge.what}]: {edge.key} = {x!r} ({where} the "
                            f"bound {edge.bound!r}, rule {edge.key} {edge.op} bound) -> "
                            f"{got!r}, expected {want!r}")
    assert not problems, "\n".join(problems)


def test_every_claim_has_boundary_tests():
    missing = sorted(set(_CLAIMS) - {e.cid for e in EDGES})
    assert not missing, f"claims without boundary tests: {missing}"


#: Rules on flags and equalities (no threshold to straddle), and the values where a bound
#: cannot be straddled (ROUGH at |v| = 0, a run that never recovers).
EXPLICIT = [
    ("V-A.3", {"pitch": 1.0, "roll": 1.0, "yaw": 4.0}, P),      # the paper run's case
    ("V-A.3", {"pitch": 4.0, "roll": 4.0, "yaw": 4.0}, N),
    ("V-D.1", {"rms": 0.0, "settled": 1.0, "A": 10.0}, R),
    ("V-D.1", {"rms": 0.0, "settled": 0.0, "A": 10.0}, P),
    ("V-D.1", {"rms": 5.0, "settled": 0.0, "A": 10.0}, N),
    ("V-D.4", {"pitch.decreasing": 1.0, "yaw.decreasing": 1.0, "pitch.ratio": 2.0,
               "yaw.ratio": 2.0}, R),
    ("V-D.4", {"pitch.decreasing": 1.0, "yaw.decreasing": 0.0, "pitch.ratio": 2.0,
               "yaw.ratio": 2.0}, P),
    ("V-D.4", {"pitch.decreasing": 0.0, "yaw.decreasing": 1.0, "pitch.ratio": 2.0,
               "yaw.ratio": 2.0}, P),
    ("V-D.4", {"pitch.decreasing": 0.0, "yaw.decreasing": 0.0, "pitch.ratio": 0.5,
               "yaw.ratio": 0.5}, P),
    ("V-D.4", {"pitch.decreasing": 0.0, "yaw.decreasing": 0.0, "pitch.ratio": 0.5,
               "yaw.ratio": 2.0}, N),
    ("V-E.3", {"pitch": math.inf}, N),
    ("V-E.3", {"pitch": 0.0}, P),
    ("V-E.5", {"pitch": 0.0}, P),
    ("V-E.10", {"pitch": 0.0}, P),
    ("VI.7", {"pitch": math.inf}, N),
]


@pytest.mark.parametrize("cid, values, want", EXPLICIT,
                         ids=[f"{c}:{i}" for i, (c, _, _) in enumerate(EXPLICIT)])
def test_rule_explicit_case(cid, values, want):
    assert set(values) == set(_CLAIMS[cid].measure(PAPER_METRICS)), f"claim {cid}: keys"
    got = _CLAIMS[cid].rule(values)
    assert got == want, f"claim {cid}: {values} -> {got!r}, expected {want!r}"
