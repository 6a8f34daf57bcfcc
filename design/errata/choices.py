"""The named ``choice_function`` of the errata table: what the project uses, where the text
needs more than ``{p.section.key}`` fields.  Each is ``f(params, fields) -> str`` with the
computed fields of the erratum (``fields["agrees"]``, ...)."""

from __future__ import annotations

from design.errata._helpers import _list, _proportional_plant_inertia

__all__ = ["choice_printed_holds", "gains", "plant_inertia"]


def choice_printed_holds(params, e) -> str:
    """The printed result holds (or not) and the derived one is used."""
    return ("The printed result holds and is used as derived." if e["agrees"] else
            "The derived result is used (the printed one does not hold for this parameter set).")


def gains(params, e) -> str:
    """E2b, E2c: the proportional specifications and design inertias used."""
    p = params.proportional
    return (f"The proportional controller uses proportional.po_pct = {p.po_pct:g} %, "
            f"proportional.ts_s = {p.ts_s:g} s on proportional.design_inertia = "
            f"{_list(p.design_inertia)}, the authors' values, which reproduce the printed gains; "
            "po_pct = 20 gives the stated poles instead (I2).")


def plant_inertia(params, e) -> str:
    """E3: the design and plant inertias of the proportional scenario."""
    return (f"The proportional scenario designs on proportional.design_inertia = "
            f"{_list(params.proportional.design_inertia)} and simulates plant inertias "
            f"{_list(_proportional_plant_inertia(params))}, as the authors' script (I2).")
