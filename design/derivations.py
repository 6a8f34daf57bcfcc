"""Text and LaTeX rendering of the derivation catalog (``hover-design derive``).

The LaTeX form is one ``equation`` environment per result (amsmath: ``\\tag`` and ``matrix``),
preceded by a comment line with the equation number, title and note. Symbol names follow the
catalog's plain-text conventions (``phi_dot``, ``b0_hat'``, ``theta~1``, ``(A_c, B_c)``,
``H_phi(q)``); :func:`latex_symbol` turns them into LaTeX (``\\dot{\\phi}``,
``\\hat{b}_{0}^{\\prime}``, ``\\tilde{\\theta}_{1}``, ``(A_{c}, B_{c})``, ``H_{\\phi}(q)``).
"""

from __future__ import annotations

import re
import textwrap

__all__ = ["render_derivations", "latex_symbol", "latex_expression"]

#: Name suffixes (after ``_``) that become accents, innermost first.
_ACCENTS = {"dot": r"\dot", "ddot": r"\ddot", "dddot": r"\dddot", "hat": r"\hat",
            "tilde": r"\tilde", "bar": r"\bar"}
_IDENT = re.compile(r"[A-Za-z][A-Za-z0-9_~]*")
_BASE = re.compile(r"^([A-Za-z]+?)(\d+)(p?)$")  # b0 -> b_0, r1p -> r_1'
_GREEK = frozenset(
    "alpha beta gamma delta epsilon zeta eta theta iota kappa lambda mu nu xi pi rho sigma tau "
    "upsilon phi chi psi omega Gamma Delta Theta Lambda Xi Pi Sigma Upsilon Phi Psi Omega".split())


def _letters(name: str) -> str:
    if name in _GREEK:
        return "\\" + name
    if name.endswith("minus") and len(name) > 5:
        return _letters(name[:-5]) + "^{-}"
    if name.endswith("plus") and len(name) > 4:
        return _letters(name[:-4]) + "^{+}"
    return name if len(name) == 1 else r"\mathrm{" + name + "}"


def _identifier(token: str) -> str:
    """LaTeX of one identifier such as ``phi_dot``, ``b0_hat``, ``theta~1``, ``gamma_d1``."""
    accents, subs = [], []
    if "~" in token:
        token, _, tail = token.partition("~")
        accents.append(_ACCENTS["tilde"])
        if tail:
            subs.append(tail)
    head, *parts = token.split("_")
    for part in parts:
        if part in _ACCENTS:
            accents.append(_ACCENTS[part])
        elif part:
            subs.append(part)
    prime = False
    m = _BASE.match(head)
    if m and m.group(1):
        head, digits, p = m.groups()
        subs.insert(0, digits)
        prime = p == "p"
    out = _letters(head)
    for accent in accents:
        out = f"{accent}{{{out}}}"
    if subs:
        out += "_{" + ", ".join(_letters(s) if s in _GREEK else s for s in subs) + "}"
    if prime:
        out += r"^{\prime}"
    return out


def latex_symbol(name: str) -> str:
    r"""LaTeX of a catalog symbol name (which may be a compound label such as ``(R, S, T)``).

    Parameters
    ----------
    name : str
        Identifiers joined by ``_`` conventions (``_dot``, ``_hat``, ``~``, digits), possibly
        inside a label with parentheses, commas, ``*``, ``+``, ``-`` and primes ``'``.

    Returns
    -------
    str
        Math-mode LaTeX (no surrounding ``$``).

    Raises
    ------
    TypeError
        ``name`` is not a non-empty string.
    ValueError
        ``name`` holds a character with no LaTeX meaning here.

    Examples
    --------
    >>> print(latex_symbol("(phi, phi_dot)'"))
    (\phi, \dot{\phi})^{\prime}
    >>> print(latex_symbol("b0_hat"), latex_symbol("theta~1"), latex_symbol("H_phi(q)"))
    \hat{b}_{0} \tilde{\theta}_{1} H_{\phi}(q)
    """
    if not isinstance(name, str) or not name:
        raise TypeError(f"name: expected a non-empty str, got {name!r}")
    out, k = [], 0
    while k < len(name):
        ch = name[k]
        m = _IDENT.match(name, k)
        if m:
            out.append(_identifier(m.group(0)))
            k = m.end()
            continue
        if ch == "'":
            n = len(name[k:]) - len(name[k:].lstrip("'"))
            out.append("^{" + r"\prime" * n + "}")
            k += n
            continue
        if ch == "*":
            out.append(" ")
        elif ch.isdigit() or ch in "()[], +-=/.":
            out.append(ch)
        else:
            raise ValueError(f"name: cannot print {ch!r} of {name!r} in LaTeX")
        k += 1
    return "".join(out)


def _printer():
    from sympy.printing.latex import LatexPrinter

    class CatalogLatexPrinter(LatexPrinter):
        """SymPy's LaTeX printer with the catalog's symbol-name conventions."""

        def _print_Symbol(self, expr, style="plain"):
            name = self._settings["symbol_names"].get(expr)
            return name if name is not None else latex_symbol(expr.name)

    return CatalogLatexPrinter({"mat_str": "matrix"})


def latex_expression(expr) -> str:
    """LaTeX of a catalog expression (symbols named as in :func:`latex_symbol`).

    Parameters
    ----------
    expr : sympy object

    Returns
    -------
    str
    """
    return _printer().doprint(expr)


def _comment(text: str) -> str:
    return " ".join(str(text).split())


def render_derivations(*, latex: bool = False) -> str:
    """Render every result of :func:`derive.catalog.derivations`, labelled ``Eq. N``.

    Parameters
    ----------
    latex : bool, optional
        If True, each result is an ``equation`` environment tagged with its number (needs
        amsmath), after a ``%`` comment line with its title and note; otherwise SymPy's pretty
        printer (Unicode) is used.

    Returns
    -------
    str
        Blocks separated by blank lines.
    """
    from derive.catalog import derivations

    blocks = []
    if latex:
        blocks.append("% hover-design derive --latex: one equation per result (needs amsmath)")
    for r in derivations():
        if latex:
            note = f"  ({_comment(r.note)})" if r.note else ""
            blocks.append(
                f"% Eq. {r.eq}: {_comment(r.title)}{note}\n\\begin{{equation}}\\tag{{{r.eq}}}\n"
                f"{latex_expression(r.lhs)} = {latex_expression(r.rhs)}\n\\end{{equation}}"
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
