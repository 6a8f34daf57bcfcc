"""The result types of ``hover-design errata``: an erratum (or check) and an interpretation."""

from __future__ import annotations

from dataclasses import dataclass, fields
from typing import Any

__all__ = ["Erratum", "Interpretation"]


@dataclass(frozen=True)
class Erratum:
    """One discrepancy (or check) of the paper, computed live.

    Attributes
    ----------
    id : str
        Stable id: ``"E1"`` ... for discrepancies (``"E2a"``, ``"E2b"``: checks of one
        discrepancy), ``"C1"`` ... for checks of printed equations that hold.
    kind : str
        ``"erratum"`` (an ``E`` id) or ``"check"`` (a ``C`` id); fixed per id, while
        ``agrees`` is computed.
    title : str
        One line naming the discrepancy or check.
    where : str
        Equation, table or section, e.g. ``"Eq. 11"``.
    summary : str
        One or two sentences with the computed numbers.
    printed : object
        The value as printed in the paper (from :data:`PRINTED`), JSON-able.
    derived : object
        The value derived with the stated assumptions, JSON-able.
    reproduced_by : dict or None
        ``{"assumption": str, "value": ...}``: what reproduces the printed value (computed),
        or None.
    agrees : bool
        True when the printed value/claim holds at its printed precision.
    choice : str
        What this project uses, naming the parameter keys (their current values) where the
        parameter set decides.
    """

    id: str
    kind: str
    title: str
    where: str
    summary: str
    printed: Any
    derived: Any
    reproduced_by: Any
    agrees: bool
    choice: str

    def to_dict(self) -> dict[str, Any]:
        """JSON-able dict of the fields."""
        return {f.name: _plain(getattr(self, f.name)) for f in fields(self)}


@dataclass(frozen=True)
class Interpretation:
    """A point the paper leaves open, and the reading this project uses.

    Attributes
    ----------
    id : str
        Stable id ``"I1"`` ...
    title : str
        One line naming the choice.
    where : str
        Section, table or equation concerned.
    paper : str
        What the paper says (quoted or closely paraphrased from :data:`STATED`).
    open : str
        What it leaves open, or what follows from an erratum.
    chosen : str
        The default reading, with the parameter keys and their current values.
    alternatives : str
        The other readings and how to select them.
    keys : tuple of str
        Parameter keys that select the reading (``section.key``).
    kind : str
        Always ``"interpretation"`` (so that a JSON list of errata and interpretations can
        be told apart item by item).
    """

    id: str
    title: str
    where: str
    paper: str
    open: str
    chosen: str
    alternatives: str
    keys: tuple
    kind: str = "interpretation"

    def to_dict(self) -> dict[str, Any]:
        """JSON-able dict of the fields."""
        return {f.name: _plain(getattr(self, f.name)) for f in fields(self)}


def _plain(v):
    if isinstance(v, tuple):
        return [_plain(x) for x in v]
    if isinstance(v, list):
        return [_plain(x) for x in v]
    if isinstance(v, dict):
        return {str(k): _plain(x) for k, x in v.items()}
    if isinstance(v, float) and v == 0:
        return 0.0
    return v
