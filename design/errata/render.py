"""Rendering the errata and interpretations: text blocks, a JSON list or markdown."""

from __future__ import annotations

import json
import textwrap

from design.errata._helpers import _fmt
from design.errata.types import Erratum, Interpretation

__all__ = ["render_errata"]

_FORMATS = ("table", "json", "markdown")


def _md_code(value) -> str:
    text = _fmt(value).replace("`", "'")
    return f"`{text}`"


def _render_markdown(errata, interpretations) -> str:
    lines = ["# Errata and interpretation choices", "",
             "Written by `hover-design errata --format markdown`: every number below is "
             "computed live from `derive` and the parameter set (it changes with "
             "`--config`). The ids are stable; the report of `hover-sim paper`, docs/reproduction.md "
             "and the docstrings cite them.", "",
             "- **E** -- a discrepancy in the paper (a letter suffix marks one of several "
             "checks of the same discrepancy: E2 means E2a, E2b and E2c);",
             "- **C** -- a check of a printed equation that holds;",
             "- **I** -- an interpretation choice: a point the paper leaves open, our default "
             "reading and the parameter keys that select another.", ""]
    groups = (("Discrepancies in the paper", [e for e in errata if e.kind == "erratum"]),
              ("Checks of printed equations", [e for e in errata if e.kind != "erratum"]))
    for heading, items in groups:
        if not items:
            continue
        lines += [f"## {heading}", ""]
        for e in items:
            status = "the printed value holds" if e.agrees else "the printed value does not hold"
            lines += [f"### {e.id} \u2014 {e.title}", "",
                      f"*{e.where}; {status}.*", "",
                      f"- **The paper prints:** {_md_code(e.printed)}",
                      f"- **What follows:** {e.summary} Derived: {_md_code(e.derived)}"]
            if e.reproduced_by is not None:
                rb = e.reproduced_by
                lines.append(f"- **What reproduces the printed value:** {rb['assumption']} "
                             f"gives {_md_code(rb['value'])}")
            lines += [f"- **What we chose:** {e.choice}", ""]
    if interpretations:
        lines += ["## Interpretation choices", ""]
        for i in interpretations:
            keys = ", ".join(f"`{k}`" for k in i.keys) if i.keys else "none (scenario choice)"
            lines += [f"### {i.id} \u2014 {i.title}", "", f"*{i.where}; keys: {keys}.*", "",
                      f"- **The paper says:** {i.paper}",
                      f"- **What it leaves open:** {i.open}",
                      f"- **What we chose:** {i.chosen}",
                      f"- **Alternatives:** {i.alternatives}", ""]
    return "\n".join(lines).rstrip() + "\n"


def render_errata(errata, *, fmt: str = "table") -> str:
    """Render errata and interpretation choices as text blocks, a JSON list or markdown.

    Parameters
    ----------
    errata : sequence of Erratum and Interpretation
        E.g. ``compute_errata(p) + compute_interpretations(p)``; rendered in that order
        (interpretations after the errata).
    fmt : {"table", "json", "markdown"}
        ``"json"``: a list of the items' dicts, each with ``id`` and ``kind`` (``"erratum"``,
        ``"check"`` or ``"interpretation"``); ``"markdown"``: a document explaining each item
        (what the paper prints, what follows, what we chose).

    Returns
    -------
    str

    Raises
    ------
    ValueError
        Unknown ``fmt``.
    TypeError
        An item is neither an Erratum nor an Interpretation.
    """
    if fmt not in _FORMATS:
        raise ValueError(f"fmt: must be 'table', 'json' or 'markdown', got {fmt!r}")
    items = tuple(errata)
    for e in items:
        if not isinstance(e, (Erratum, Interpretation)):
            raise TypeError(f"errata: expected Erratum or Interpretation items, got "
                            f"{type(e).__name__}")
    found = [e for e in items if isinstance(e, Erratum)]
    choices = [e for e in items if isinstance(e, Interpretation)]
    if fmt == "json":
        return json.dumps([e.to_dict() for e in found + choices], indent=2)
    if fmt == "markdown":
        return _render_markdown(found, choices)
    blocks = []
    n_bad = sum(not e.agrees for e in found)
    blocks.append(f"{len(found)} checks, {n_bad} discrepancies (agrees = printed value holds)"
                  + (f"; {len(choices)} interpretation choices" if choices else ""))

    def wrap(label, text):
        return textwrap.wrap(f"{label}{text}", width=96, initial_indent="     ",
                             subsequent_indent="     " + " " * len(label))

    for e in found:
        head = f"{e.id:<4} {e.where:<28} {e.kind:<8} {'agrees' if e.agrees else 'DISAGREES'}"
        lines = [head, f"     {e.title}"]
        lines += textwrap.wrap(e.summary, width=96, initial_indent="     ",
                               subsequent_indent="     ")
        lines.append(f"     printed:       {_fmt(e.printed)}")
        lines.append(f"     derived:       {_fmt(e.derived)}")
        if e.reproduced_by is not None:
            rb = e.reproduced_by
            lines.append(f"     reproduced by: {rb['assumption']} -> {_fmt(rb['value'])}")
        lines += wrap("chosen:        ", e.choice)
        blocks.append("\n".join(lines))
    for i in choices:
        lines = [f"{i.id:<4} {i.where:<28} interpretation", f"     {i.title}"]
        lines += wrap("paper:         ", i.paper)
        lines += wrap("left open:     ", i.open)
        lines += wrap("chosen:        ", i.chosen)
        lines += wrap("alternatives:  ", i.alternatives)
        blocks.append("\n".join(lines))
    return "\n\n".join(blocks)
