"""The ids a text cites (errata, interpretations, claims, observations) and those that do not exist.

A report or a document cites four kinds of id:

``E1`` ... ``E12``, ``C1`` ... ``C10``, ``I1`` ... ``I9``
    Errata, checks and interpretation choices of ``hover-design errata``
    (:data:`design.errata.ERRATUM_IDS`, :data:`design.errata.INTERPRETATION_IDS`); ``E2``
    cites the checks ``E2a``, ``E2b``, ... of one discrepancy.
``V-A.1`` ... ``VI.7`` (``V-D.6a``)
    The paper's claims (:data:`sim.output.report.CLAIMS`).
``O.1`` ...
    The observations not stated in the paper (:data:`sim.output.report.OBSERVATIONS`).
any other ``<Letter>.<number>``
    Looks like an id and names nothing (``R.6`` was one): always unknown.

:func:`cited_ids` finds them, :func:`unknown_citations` returns those that name nothing.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

__all__ = ["Citation", "cited_ids", "known_ids", "unknown_citations"]

_LEAD = r"(?<![\w.\-])"
_TRAIL = r"(?![\w])"
_PATTERNS = (
    ("erratum", re.compile(_LEAD + r"([EC]\d+[a-z]?)" + _TRAIL)),
    ("interpretation", re.compile(_LEAD + r"(I\d+)" + _TRAIL)),
    ("claim", re.compile(_LEAD + r"((?:V-[A-Z]|VI|V)\.\d+[a-z]?)" + _TRAIL)),
    ("observation", re.compile(_LEAD + r"(O\.\d+)" + _TRAIL)),
    ("other", re.compile(_LEAD + r"([A-NP-Z]\.\d+[a-z]?)" + _TRAIL)),
)


@dataclass(frozen=True)
class Citation:
    """One id cited in a text.

    Attributes
    ----------
    id : str
        The id as written (``'E8c'``, ``'V-E.4'``, ``'O.5'``, ``'R.6'``).
    kind : str
        ``'erratum'`` (E and C ids), ``'interpretation'``, ``'claim'``, ``'observation'`` or
        ``'other'`` (id-shaped, of no known kind).
    line : int
        1-based line number of its first occurrence.
    """

    id: str
    kind: str
    line: int


def cited_ids(text: str) -> tuple[Citation, ...]:
    """Every id-shaped token of ``text``, first occurrence of each, in order of appearance.

    Parameters
    ----------
    text : str
        Markdown or plain text (a rendered report, a README).

    Returns
    -------
    tuple of Citation
    """
    seen: dict[str, Citation] = {}
    for n, line in enumerate(str(text).splitlines(), 1):
        for kind, pattern in _PATTERNS:
            for m in pattern.finditer(line):
                if m.group(1) not in seen:
                    seen[m.group(1)] = Citation(m.group(1), kind, n)
    return tuple(sorted(seen.values(), key=lambda c: c.line))


def known_ids() -> dict[str, frozenset[str]]:
    """The ids that exist, per kind (read from the errata table and the claim table).

    Returns
    -------
    dict of str -> frozenset of str
        Keys ``'erratum'``, ``'interpretation'``, ``'claim'``, ``'observation'``.
    """
    from design.errata import ERRATUM_IDS, INTERPRETATION_IDS
    from sim.output.report.claims import CLAIMS, OBSERVATIONS

    return {"erratum": frozenset(ERRATUM_IDS), "interpretation": frozenset(INTERPRETATION_IDS),
            "claim": frozenset(c.id for c in CLAIMS),
            "observation": frozenset(o.id for o in OBSERVATIONS)}


def _exists(c: Citation, known: dict[str, frozenset[str]]) -> bool:
    ids = known.get(c.kind)
    if ids is None:
        return False
    if c.id in ids:
        return True
    # a discrepancy cited as a whole ("E2" for E2a, E2b, E2c)
    return c.kind == "erratum" and any(i[:-1] == c.id and i[-1].isalpha() for i in ids)


def unknown_citations(text: str) -> tuple[Citation, ...]:
    """The ids ``text`` cites that name nothing (no erratum, interpretation, claim or observation).

    Parameters
    ----------
    text : str

    Returns
    -------
    tuple of Citation
        Empty when every cited id exists.
    """
    known = known_ids()
    return tuple(c for c in cited_ids(text) if not _exists(c, known))
