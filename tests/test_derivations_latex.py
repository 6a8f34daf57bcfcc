"""``hover-design derive --latex`` emits valid LaTeX: every line renders with matplotlib mathtext.

mathtext has no ``matrix`` environment (amsmath has), so each matrix is checked cell by cell:
the environment is replaced by its cells separated by spaces before rendering. Everything else
(symbol names, accents, fractions, delimiters) is rendered as emitted.
"""

from __future__ import annotations

import io
import re

import pytest

from design.derivations import latex_symbol, render_derivations

_LATEX = None


def _latex_text():
    global _LATEX
    if _LATEX is None:
        _LATEX = render_derivations(latex=True)
    return _LATEX


def _equations():
    """(label, math) for every equation environment of the output."""
    text = _latex_text()
    found = re.findall(r"\\begin\{equation\}\\tag\{([^}]*)\}\n(.*?)\n\\end\{equation\}", text,
                       flags=re.S)
    return [(f"Eq. {tag} (block {k})", body) for k, (tag, body) in enumerate(found)]


def _for_mathtext(body: str) -> str:
    """Flatten amsmath ``matrix`` environments (cells and rows become spaced items)."""
    out = body.replace(r"\begin{matrix}", r"\;").replace(r"\end{matrix}", r"\;")
    return out.replace("&", r"\;").replace("\\\\", r"\;;\;")


def _render(math: str) -> None:
    from matplotlib import mathtext

    buf = io.BytesIO()
    mathtext.math_to_image(f"${math}$", buf, dpi=20, format="png")
    assert buf.getvalue()


def test_every_block_is_comment_plus_one_tagged_equation():
    text = _latex_text()
    blocks = text.split("\n\n")
    assert blocks[0].startswith("% ")
    for block in blocks[1:]:
        lines = block.split("\n")
        assert len(lines) == 4, block
        assert lines[0].startswith("% Eq. ")
        assert re.fullmatch(r"\\begin\{equation\}\\tag\{\d+\}", lines[1]), lines[1]
        assert lines[3] == r"\end{equation}"
        assert "%" not in lines[2]  # nothing of the formula is commented out
    assert len(_equations()) == len(blocks) - 1


def _groups_balanced(math: str) -> bool:
    """Braces balance, and so do parentheses and brackets inside every brace group.

    mathtext accepts ``(phi, phi_{dot)'}`` (its braces balance); the group ``{dot)'}`` holding
    an unmatched ``)`` is what gives such a mangled name away.
    """
    stack = [[0, 0]]  # per open brace group: depth of (), depth of []
    for ch in re.sub(r"\\[{}]", "", math):
        if ch == "{":
            stack.append([0, 0])
        elif ch == "}":
            if len(stack) == 1 or stack.pop() != [0, 0]:
                return False
        elif ch in "()[]":
            k = 0 if ch in "()" else 1
            stack[-1][k] += 1 if ch in "([" else -1
            if stack[-1][k] < 0:
                return False
    return stack == [[0, 0]]


def _check(label: str, math: str) -> None:
    """Raise AssertionError naming ``label`` unless ``math`` is valid LaTeX math."""
    assert _groups_balanced(math), f"{label}: unbalanced braces or delimiters: {math}"
    assert math.count(r"\left") == math.count(r"\right"), f"{label}: \\left/\\right: {math}"
    assert math.count(r"\begin{matrix}") == math.count(r"\end{matrix}"), label
    try:
        _render(_for_mathtext(math))
    except ValueError as exc:  # mathtext's parse errors
        raise AssertionError(f"{label}: not valid LaTeX math: {math}\n{exc}") from None


@pytest.mark.parametrize("label, math", _equations(), ids=[lab for lab, _ in _equations()])
def test_every_equation_renders_with_mathtext(label, math):
    _check(label, math)


@pytest.mark.parametrize("name, expected", [
    ("(phi, phi_dot)'", r"(\phi, \dot{\phi})^{\prime}"),
    ("(A_c, B_c)", r"(A_{c}, B_{c})"),
    ("phi_ddot", r"\ddot{\phi}"),
    ("b0_hat'", r"\hat{b}_{0}^{\prime}"),
    ("r1p_hat", r"\hat{r}_{1}^{\prime}"),
    ("theta~2", r"\tilde{\theta}_{2}"),
    ("theta_tilde_dot_1", r"\dot{\tilde{\theta}}_{1}"),
    ("H_phi(q)", r"H_{\phi}(q)"),
    ("A*R' + Bminus*S", r"A R^{\prime} + B^{-} S"),
    ("omega_n", r"\omega_{n}"),
    ("gamma_d1", r"\gamma_{d1}"),
    ("y(t-1)", r"y(t-1)"),
    ("Psi", r"\Psi"),
])
def test_symbol_names(name, expected):
    assert latex_symbol(name) == expected
    _render(expected)


def test_symbol_name_errors():
    with pytest.raises(TypeError, match="^name:"):
        latex_symbol("")
    with pytest.raises(ValueError, match="^name:"):
        latex_symbol("a$b")


@pytest.mark.parametrize("math", [r"(phi, phi_{dot)'} = 1", r"(A_{c, B c)} = 1",
                                  r"\frac{a} + \dotphi", r"\left( x"])
def test_a_broken_line_fails_naming_itself(math):
    with pytest.raises(AssertionError, match=r"^Eq\. 99: "):
        _check("Eq. 99", math)
