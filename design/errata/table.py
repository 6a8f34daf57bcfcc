"""The errata table as data: ``design/errata/errata.toml`` read once into plain records.

:data:`PRINTED` (values and formulas as printed in the paper, each with where), :data:`STATED`
(what the paper states on each interpretation point), :data:`ERRATA` and
:data:`INTERPRETATIONS` (the rows, in display order).  Arrays become tuples.  Nothing read
here is a result: each row names the computation that derives its value live.
"""

from __future__ import annotations

import tomllib
from dataclasses import dataclass, field
from importlib import resources
from typing import Any

__all__ = ["PRINTED", "STATED", "ERRATA", "INTERPRETATIONS", "ErratumRow",
           "InterpretationRow", "TABLE_FILE"]

#: The table's file name inside the package.
TABLE_FILE = "errata.toml"


def _tuples(value):
    if isinstance(value, list):
        return tuple(_tuples(v) for v in value)
    if isinstance(value, dict):
        return {k: _tuples(v) for k, v in value.items()}
    return value


@dataclass(frozen=True)
class ErratumRow:
    """One ``[[erratum]]`` row: what the paper claims and how the value is computed.

    Attributes
    ----------
    id, kind, title : str
        Stable id (``E..``, ``C..``), ``"erratum"`` or ``"check"``, one-line title.
    claim : str
        Key of :data:`PRINTED` holding the paper's value (empty when the printed values are
        the parameter set's, as for Tables II-III).
    where : str
        Equation, table or section (default: the claim's ``where``).
    computation : str
        ``"<module>.<function>"`` of :mod:`design.errata` (``compute_<module>.py``).
    arguments : dict
        Keyword arguments of the computation besides ``params``.
    source : str
        The derive functions the computation rests on (documentation).
    choice : str
        What the project uses: a template with ``{p.section.key}`` fields.
    choice_function : str
        Or a function of :mod:`design.errata.choices` ``f(params, fields) -> str``.
    """

    id: str
    kind: str
    title: str
    computation: str
    claim: str = ""
    where: str = ""
    arguments: dict = field(default_factory=dict)
    source: str = ""
    choice: str = ""
    choice_function: str = ""


@dataclass(frozen=True)
class InterpretationRow:
    """One ``[[interpretation]]`` row: a point the paper leaves open and the reading chosen.

    ``stated`` is a key of :data:`STATED`; ``open``, ``alternatives`` and ``chosen`` are
    templates with ``{p.section.key}`` fields, or ``chosen_function`` names a function of
    :mod:`design.errata.interpretations` ``f(params) -> str``.
    """

    id: str
    title: str
    stated: str
    open: str
    alternatives: str
    keys: tuple = ()
    chosen: str = ""
    chosen_function: str = ""


def _load() -> dict[str, Any]:
    text = resources.files(__package__).joinpath(TABLE_FILE).read_text(encoding="utf-8")
    return tomllib.loads(text)


_DATA = _load()

#: Values and formulas AS PRINTED in the paper (Daoud, Haddad, Khalife, "Adaptive Control of
#: the Quanser 3DOF Hover"), each with the equation/table it is quoted from: data to compare
#: against, never used as a result.
PRINTED: dict[str, dict[str, Any]] = _tuples(_DATA["printed"])

#: What the paper states about each interpretation choice (quoted or closely paraphrased).
STATED: dict[str, dict[str, str]] = _tuples(_DATA["stated"])

#: The errata and checks, in display order.
ERRATA: tuple[ErratumRow, ...] = tuple(ErratumRow(**_tuples(row)) for row in _DATA["erratum"])

#: The interpretation choices, in order.
INTERPRETATIONS: tuple[InterpretationRow, ...] = tuple(
    InterpretationRow(**_tuples(row)) for row in _DATA["interpretation"])
