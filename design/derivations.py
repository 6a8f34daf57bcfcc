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
        lhs = sp.pretty(r.lhs, use_unicode=True, wrap_line=False)
        rhs = sp.pretty(r.rhs, use_unicode=True, wrap_line=False)
        body = _side_by_side(lhs, " = ", rhs)
        head = f"Eq. {r.eq}  {r.title}"
        note = f"\n    note: {r.note}" if r.note else ""
        blocks.append(head + "\n" + textwrap.indent(body, "    ") + note)
    return "\n\n".join(blocks)


def _side_by_side(left: str, sep: str, right: str) -> str:
    """Join two pretty-printed blocks horizontally, vertically centred."""
    lrows, rrows = left.split("\n"), right.split("\n")
    n = max(len(lrows), len(rrows))
    lw = max(len(x) for x in lrows)

    mid = (n - 1) // 2

    def pad(rows):
        top = max(0, min(mid - (len(rows) - 1) // 2, n - len(rows)))
        return [""] * top + rows + [""] * (n - len(rows) - top)

    lrows, rrows = pad(lrows), pad(rrows)
    return "\n".join(
        f"{lr.ljust(lw)}{sep if i == mid else ' ' * len(sep)}{rr}".rstrip()
        for i, (lr, rr) in enumerate(zip(lrows, rrows))
    )
