"""How a claim of the paper is judged: verdicts, thresholds, :class:`Claim`,
:class:`Assessment`, :class:`Observation` and :func:`assess`.

A claim carries two functions:

``measure(metrics) -> dict[str, float]``
    The measured values, computed only from the metrics of
    :func:`sim.output.evaluate.scenario_metrics` arranged as ``{scenario: {axis: {metric:
    float}}}`` (so the table can be judged on synthetic metrics in tests, and re-judged from
    ``metrics.json``).
``rule(values) -> verdict``
    One of :data:`VERDICTS`: ``'reproduced'``, ``'partly'``, ``'not reproduced'``.  The rule is
    stated in words in ``criterion``; its thresholds are the constants below (interpretations,
    chosen before looking at the results, relative to the reference step ``A`` = 10 deg).

:func:`assess` adds a fourth status, ``'not measurable'``, when a needed value is nan (a run too
short for the window, a missing or diverged scenario); the rule is then not called.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable, Mapping, Sequence

__all__ = ["REPRODUCED", "PARTLY", "NOT_REPRODUCED", "NOT_MEASURABLE", "VERDICTS",
           "GOOD_TRACKING", "FAIR_TRACKING", "ZERO_ERROR", "CONVERGED", "UNCHANGED",
           "VISIBLE_PO", "FROZEN", "RINGING", "CLOSE", "ROUGH", "Claim", "Assessment",
           "Observation", "assess", "assess_all"]

REPRODUCED = "reproduced"
PARTLY = "partly"
NOT_REPRODUCED = "not reproduced"
NOT_MEASURABLE = "not measurable"
#: The verdicts a rule may return.
VERDICTS = (REPRODUCED, PARTLY, NOT_REPRODUCED)

# Thresholds (fractions of the reference step A = |u_c jump|, 10 deg in the paper).
#: "tracks almost perfectly": RMS of e over the last period <= 2 % of A (0.2 deg).
GOOD_TRACKING = 0.02
#: "similar behaviour": RMS of e <= 10 % of A (1 deg).
FAIR_TRACKING = 0.10
#: "settles to zero error": |e| over the last second <= 1 % of A (0.1 deg).
ZERO_ERROR = 0.01
#: An estimate "converges to its true value": relative error <= 5 %.
CONVERGED = 0.05
#: An estimate "does not change": relative change <= 1 %.
UNCHANGED = 0.01
#: A quantitative match "~x": within 25 % (reproduced) or a factor of 2 (partly).
CLOSE, ROUGH = 0.25, 1.0
#: "Visible" overshoot (percent of the step).
VISIBLE_PO = 1.0
#: STR parameters "not updated": largest absolute change <= 1e-3.
FROZEN = 1e-3
#: "Ringing": at least this many direction reversals of u after a switch (one is the braking
#: of a double integrator, a second a small return lobe of a PO ~ 10 % loop).
RINGING = 3


_Metrics = Mapping[str, Mapping[str, Mapping[str, float]]]
_Values = dict[str, float]


@dataclass(frozen=True)
class Claim:
    """One statement of the paper with its measurement and verdict rule.

    Attributes
    ----------
    id : str
        ``'V-A.1'`` ... (section and running number).
    section : str
        Paper section (``'V-A'`` ... ``'VI'``).
    scenario : str
        Scenario id(s) the claim is measured on (``'+'``-joined when several).
    figure : str
        The paper's figure(s), e.g. ``'Figs. 4-6'`` (``'text'`` when none).
    paper : str
        The paper's words (short quote, or paraphrase in brackets).
    criterion : str
        The verdict rule in words.
    measure : callable
        ``metrics -> {name: float}``.
    rule : callable
        ``{name: float} -> verdict`` (one of :data:`VERDICTS`).
    reason : str
        Why the claim is not (fully) reproduced when that happens: an erratum id ``E...``
        or an interpretation-choice id ``I...`` of ``hover-design errata``, or
        ``interpretation: ...`` (a reading of the claim explained in place).
    unit : str
        Unit of the measured values, for display.

    Notes
    -----
    ``measure`` reads only the metrics of :func:`sim.output.evaluate.scenario_metrics`, arranged as
    ``{scenario: {axis: {metric: float}}}`` (angles in degrees); a missing value is nan.
    Thresholds are fractions of the reference step ``A`` (10 deg in the paper).
    """

    id: str
    section: str
    scenario: str
    figure: str
    paper: str
    criterion: str
    measure: Callable[[_Metrics], _Values]
    rule: Callable[[_Values], str]
    reason: str
    unit: str = ""


@dataclass(frozen=True)
class Assessment:
    """A judged claim: measured values, verdict and (when not reproduced) the reason.

    Attributes
    ----------
    claim : Claim
        The judged claim.
    measured : dict of str -> float
        ``claim.measure(metrics)``.
    verdict : str
        One of :data:`VERDICTS` or :data:`NOT_MEASURABLE`.
    reason : str
        Empty when reproduced; else ``claim.reason`` (or why it is not measurable).
    """

    claim: Claim
    measured: _Values
    verdict: str
    reason: str

    def to_dict(self) -> dict:
        """JSON-able dict: claim fields, measured values (non-finite -> None), verdict, reason.

        Returns
        -------
        dict
            Keys ``id, section, scenario, figure, paper, criterion, unit, measured, verdict,
            reason``.
        """
        c = self.claim
        return {"id": c.id, "section": c.section, "scenario": c.scenario, "figure": c.figure,
                "paper": c.paper, "criterion": c.criterion, "unit": c.unit,
                "measured": {k: _json_float(v) for k, v in self.measured.items()},
                "verdict": self.verdict, "reason": self.reason}


def _json_float(v):
    """A finite number as it is; ``inf``/``-inf``/``nan`` as the strings of metrics.json."""
    if not isinstance(v, (int, float)):
        return None
    v = float(v)
    if math.isfinite(v):
        return v
    return "nan" if math.isnan(v) else ("inf" if v > 0 else "-inf")


@dataclass(frozen=True)
class Observation:
    """A measured fact worth reporting that the paper does not state (no verdict).

    Attributes
    ----------
    id : str
        ``'O.1'`` ...
    scenario : str
        Scenario id(s) it is measured on (``'+'``-joined when several).
    text : str
        The observation in words.
    measure : callable
        ``metrics -> {name: float}`` (as :attr:`Claim.measure`).
    unit : str
        Unit of the measured values, for display.
    """

    id: str
    scenario: str
    text: str
    measure: Callable[[_Metrics], _Values]
    unit: str = ""


# --------------------------------------------------------------------------------------------
# assessment
# --------------------------------------------------------------------------------------------

def assess(claim: Claim, metrics: _Metrics) -> Assessment:
    """Measure and judge one claim; ``'not measurable'`` when a needed value is nan.

    Parameters
    ----------
    claim : Claim
        The claim to judge.
    metrics : dict
        ``{scenario: {axis: {metric: float}}}``.

    Returns
    -------
    Assessment
        With verdict :data:`NOT_MEASURABLE` (and the missing scenarios or windows as reason)
        when a measured value is nan; the rule is then not called.

    Raises
    ------
    RuntimeError
        When the claim's rule returns something other than one of :data:`VERDICTS` (a bug in
        the table, not user input).
    """
    values = claim.measure(metrics)
    if any(isinstance(v, float) and math.isnan(v) for v in values.values()):
        missing = sorted({s for s in claim.scenario.split("+") if s not in metrics})
        why = (f"scenario(s) {', '.join(missing)} not run or diverged" if missing
               else "a needed window lies outside the run (too short) or the signal is absent")
        return Assessment(claim, values, NOT_MEASURABLE, why)
    verdict = claim.rule(values)
    if verdict not in VERDICTS:  # a bug in the table, not user input
        raise RuntimeError(f"claim {claim.id}: rule returned {verdict!r}")
    return Assessment(claim, values, verdict, "" if verdict == REPRODUCED else claim.reason)


def assess_all(metrics: _Metrics, claims: Sequence[Claim] | None = None
               ) -> tuple[Assessment, ...]:
    """:func:`assess` every claim of ``claims`` (default: :data:`CLAIMS`).

    Parameters
    ----------
    metrics : dict
        ``{scenario: {axis: {metric: float}}}``.
    claims : sequence of Claim
        Claims to judge (default :data:`CLAIMS`).

    Returns
    -------
    tuple of Assessment
        In the order of ``claims``.

    Raises
    ------
    RuntimeError
        As :func:`assess`.
    """
    if claims is None:
        from sim.output.report.claims import CLAIMS as claims
    return tuple(assess(c, metrics) for c in claims)
