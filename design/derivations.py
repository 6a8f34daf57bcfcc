"""Text and LaTeX rendering of the derivation catalog (``hover-design derive``)."""

from __future__ import annotations

import textwrap

__all__ = ["render_derivations"]


def render_derivations(*, latex: bool = False) -> str:
    """Render every result of :func:`derive.catalog.derivations`, labelled ``Eq. N``.

    Parameters
    ----------
    latex : bool, optional
        If True, each result is an ``equation`` environment tagged with its number; otherwise
        SymPy's pretty printer (Unicode) is used.
    """
    import sympy as sp

    from derive.catalog import derivations

    blocks = []
    for r in derivations():
        if latex:
            note = f"  % {r.note}" if r.note else ""
            blocks.append(
                f"% Eq. {r.eq}: {r.title}{note}\n\\begin{{equation}}\\tag{{{r.eq}}}\n"
                f"{sp.latex(r.lhs)} = {sp.latex(r.rhs)}\n\\end{{equation}}"
            )
            continue
        body = _side_by_side(_pretty(r.lhs), " = ", _pretty(r.rhs))
        head = f"Eq. {r.eq}  {r.title}"
        note = f"\n    note: {r.note}" if r.note else ""
        blocks.append(head + "\n" + textwrap.indent(body, "    ") + note)
    return "\n\n".join(blocks)


def _pretty(expr):
    """``(lines, baseline)`` of SymPy's Unicode pretty form (no line wrapping)."""
    from sympy.printing.pretty.pretty import PrettyPrinter

    form = PrettyPrinter({"use_unicode": True, "wrap_line": False})._print(expr)
    return str(form).split("\n"), form.baseline


def _side_by_side(left, sep: str, right) -> str:
    """Join two pretty-printed blocks horizontally, aligned on their baselines."""
    (lrows, lbase), (rrows, rbase) = left, right
    base = max(lbase, rbase)
    lrows = [""] * (base - lbase) + lrows
    rrows = [""] * (base - rbase) + rrows
    n = max(len(lrows), len(rrows))
    lrows += [""] * (n - len(lrows))
    rrows += [""] * (n - len(rrows))
    lw = max(len(x) for x in lrows)
    return "\n".join(
        f"{lr.ljust(lw)}{sep if i == base else ' ' * len(sep)}{rr}".rstrip()
        for i, (lr, rr) in enumerate(zip(lrows, rrows))
    )
