"""The paper's claims (Sections V and VI), measured and judged, and report.md.

``verdicts``  verdicts, thresholds, :class:`Claim`, :class:`Assessment`, :class:`Observation`,
              :func:`assess`, :func:`assess_all`
``rules``     the measurements and verdict rules the table uses
``claims``    the table: :data:`CLAIMS`, :data:`OBSERVATIONS`, the supplementary scenarios
``render``    report.md (:func:`render_report`, :func:`rig_section`, :func:`format_value`,
              :func:`not_reproduced`: every claim whose verdict is not 'reproduced')
``citations`` the ids a text cites and those that name nothing (:func:`unknown_citations`)

Each claim quotes (or closely paraphrases) one statement of the paper, names the figure it
rests on, measures values from the metrics of :func:`sim.output.evaluate.scenario_metrics`
and judges them; when the verdict is not ``'reproduced'`` its ``reason`` cites an erratum
(``E`` id), an interpretation choice (``I`` id) or explains the reading
(``hover-design errata --format markdown`` explains every id).  The public names of the
modules are re-exported here.
"""

from __future__ import annotations

from sim.output.report.claims import CLAIMS, OBSERVATIONS, SUPPLEMENTARY_SCENARIOS, Supplementary
from sim.output.report.citations import cited_ids, unknown_citations
from sim.output.report.render import (format_value, not_reproduced, not_reproduced_section,
                                      render_report, rig_section)
from sim.output.report.verdicts import (CLOSE, CONVERGED, FAIR_TRACKING, FROZEN, GOOD_TRACKING,
                                        NOT_MEASURABLE, NOT_REPRODUCED, PARTLY, REPRODUCED,
                                        RINGING, ROUGH, UNCHANGED, VERDICTS, VISIBLE_PO,
                                        ZERO_ERROR, Assessment, Claim, Observation, assess,
                                        assess_all)

__all__ = [
    "REPRODUCED",
    "PARTLY",
    "NOT_REPRODUCED",
    "NOT_MEASURABLE",
    "VERDICTS",
    "Claim",
    "Assessment",
    "CLAIMS",
    "Observation",
    "OBSERVATIONS",
    "SUPPLEMENTARY_SCENARIOS",
    "Supplementary",
    "assess",
    "assess_all",
    "render_report",
    "rig_section",
    "format_value",
    "not_reproduced",
    "not_reproduced_section",
    "cited_ids",
    "unknown_citations",
    "GOOD_TRACKING",
    "FAIR_TRACKING",
    "ZERO_ERROR",
    "CONVERGED",
    "UNCHANGED",
    "VISIBLE_PO",
    "FROZEN",
    "RINGING",
    "CLOSE",
    "ROUGH",
]
