"""The paper's discrepancies and our interpretation choices, with stable ids (``hover-design errata``).

Every :class:`Erratum` sets a value *printed* in the paper (quoted in :data:`PRINTED`, read
from the table ``design/errata/errata.toml``, the only place where the paper's numbers
appear) against a value *derived* with :mod:`derive` under the paper's stated assumptions, and -- where one exists -- the assumption
that *reproduces* the printed value, also computed. ``agrees`` tells whether the printed
claim holds (numbers compared at the precision they are printed with).

Every :class:`Interpretation` names a point the paper leaves open (what it says, what is left
open), the reading this project uses by default (read from the parameter set) and the keys that
select the alternatives.

Ids are stable (the report of ``hover-sim paper``, docs/reproduction.md and the docstrings cite
them):

``E1`` ... ``E12``
    Discrepancies in the paper. A letter suffix (``E2a``, ``E2b``, ...) marks the separate
    checks of one discrepancy; ``E2`` cites them all.
``C1`` ... ``C10``
    Checks of printed equations that hold (they would become discrepancies if they did not).
``I1`` ... ``I9``
    Interpretation choices.

Inputs: the paper's stated specifications that the parameter set deliberately overrides (e.g.
Section IV-A's PO 20 %, which ``paper.toml`` replaces by the authors' 10 % to reproduce the
figures, I2) come from :data:`PRINTED`; everything the parameter set holds (Tables I-IV, the STR
settings, the reproducing assumptions of E2, E3, E9, E10) comes from ``params``, so
``--config`` changes the computed side. ``--format markdown`` explains each entry: what the
paper prints, what follows, what we chose.

The errata are data: a row of ``errata.toml`` (:mod:`design.errata.table`) names the claim,
where it is printed, the computation that derives the value (a function of
``compute_feedback``, ``compute_istr`` or ``compute_mrac``, evaluated live), its derive
sources and the choice; an interpretation row names what the paper states and the reading
chosen.  Adding an erratum is a table row plus, for new arithmetic, one function.
"""

from __future__ import annotations

import importlib
from functools import lru_cache

from design.errata.render import render_errata
from design.errata.table import ERRATA, INTERPRETATIONS, PRINTED, STATED
from design.errata.types import Erratum, Interpretation
from design.parameters import ParameterSet

__all__ = ["PRINTED", "STATED", "ERRATUM_IDS", "INTERPRETATION_IDS", "Erratum",
           "Interpretation", "compute_errata", "compute_interpretations", "render_errata"]

#: The ids of :func:`compute_errata`, in display order (E discrepancies, then C checks).
ERRATUM_IDS: tuple[str, ...] = tuple(row.id for row in ERRATA)

#: The ids of :func:`compute_interpretations`, in order.
INTERPRETATION_IDS: tuple[str, ...] = tuple(row.id for row in INTERPRETATIONS)


def _function(dotted: str, *, package: str, what: str):
    """The function ``module.name`` of ``design.errata.<package><module>``."""
    module, _, name = dotted.rpartition(".")
    mod = importlib.import_module(f"{__name__}.{package}{module}")
    fn = getattr(mod, name, None)
    if not callable(fn):
        raise ValueError(f"errata table: {what} {dotted!r} is not a function of {mod.__name__}")
    return fn


def compute_errata(params: ParameterSet) -> tuple[Erratum, ...]:
    """Compute every erratum and check live from ``derive`` and the parameter set.

    Parameters
    ----------
    params : ParameterSet
        Supplies Tables I-IV, the STR settings and the reproducing assumptions.

    Returns
    -------
    tuple of Erratum
        In the order of :data:`ERRATUM_IDS`: discrepancies ``E1`` ... ``E12`` (letters for
        the checks of one discrepancy), then checks that hold, ``C1`` ... ``C10``.

    Raises
    ------
    TypeError
        ``params`` is not a ParameterSet.
    """
    if not isinstance(params, ParameterSet):
        raise TypeError(f"params: expected a ParameterSet, got {type(params).__name__}")
    return _compute_errata(params)


@lru_cache(maxsize=4)
def _compute_errata(params: ParameterSet) -> tuple[Erratum, ...]:
    out = []
    for row in ERRATA:
        compute = _function(row.computation, package="compute_", what="computation")
        fields_ = compute(params, **row.arguments)
        if row.choice_function:
            choice = _function(f"choices.{row.choice_function}", package="",
                               what="choice_function")(params, fields_)
        else:
            choice = row.choice.format(p=params)
        where = row.where or PRINTED[row.claim]["where"]
        out.append(Erratum(id=row.id, kind=row.kind, title=row.title, where=where,
                           choice=choice, **fields_))
    return tuple(out)


def compute_interpretations(params: ParameterSet) -> tuple[Interpretation, ...]:
    """The interpretation choices, with the readings of the parameter set.

    Parameters
    ----------
    params : ParameterSet

    Returns
    -------
    tuple of Interpretation
        In the order of :data:`INTERPRETATION_IDS`.

    Raises
    ------
    TypeError
        ``params`` is not a ParameterSet.
    """
    if not isinstance(params, ParameterSet):
        raise TypeError(f"params: expected a ParameterSet, got {type(params).__name__}")
    out = []
    for row in INTERPRETATIONS:
        if row.chosen_function:
            chosen = _function(f"interpretations.{row.chosen_function}", package="",
                               what="chosen_function")(params)
        else:
            chosen = row.chosen.format(p=params)
        stated = STATED[row.stated]
        out.append(Interpretation(id=row.id, title=row.title, where=stated["where"],
                                  paper=stated["value"], open=row.open.format(p=params),
                                  chosen=chosen, alternatives=row.alternatives.format(p=params),
                                  keys=tuple(row.keys)))
    return tuple(out)
