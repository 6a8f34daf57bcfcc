"""The Python target: print SymPy expressions as arithmetic-only Python functions.

Expressions are reduced with :func:`sympy.cse` and printed with SymPy's
:class:`~sympy.printing.pycode.PythonCodePrinter` (``x**(-n)`` as ``1/x**n``).  Dynamic-law
code uses only ``+ - * / **`` on its arguments and exact constants, so one function runs on
floats, NumPy arrays and CasADi ``SX`` scalars; ``allow_math`` admits :mod:`math` calls (only
``generated/specs.py``).
"""

from __future__ import annotations

import keyword
import re
import textwrap

import sympy as sp
from sympy.printing.pycode import PythonCodePrinter

from design.codegen.base import _RESERVED, _WIDTH, CodegenError, FunctionSpec

__all__ = ["emit_function", "render_function"]


# ============================================================================ printing
class _LawPrinter(PythonCodePrinter):
    """PythonCodePrinter that prints ``x**(-n)`` as ``1/x**n`` (safe on integer arrays)."""

    def _print_Pow(self, expr, rational=False):
        base, exp = expr.as_base_exp()
        if exp.is_Integer and exp < -1:
            return "1/" + self._print(sp.Pow(base, -exp, evaluate=False))
        return super()._print_Pow(expr, rational=rational)


def _printer() -> _LawPrinter:
    return _LawPrinter({"fully_qualified_modules": True, "standard": "python3", "strict": True})


_MATH_FUNCS = (sp.log, sp.exp, sp.cos, sp.sin, sp.tan, sp.atan, sp.acos, sp.asin)


def _check_expression(expr: sp.Expr, *, allow_math: bool, where: str) -> None:
    """Raise CodegenError unless ``expr`` is emit-safe (arithmetic only, or math for specs)."""
    for node in sp.preorder_traversal(expr):
        if isinstance(node, (sp.Symbol, sp.Integer, sp.Rational)):
            if isinstance(node, sp.Dummy):
                raise CodegenError(f"{where}: unexpected Dummy symbol {node}")
            continue
        if isinstance(node, sp.Float):
            raise CodegenError(
                f"{where}: a floating-point constant {node} was baked into the expression "
                "(only exact constants of the derivation may appear)"
            )
        if isinstance(node, (sp.Add, sp.Mul)):
            continue
        if isinstance(node, sp.Pow):
            if node.exp.is_Integer:
                continue
            if allow_math and node.exp.is_Rational:
                continue
            raise CodegenError(f"{where}: non-integer power {node} needs math (not allowed here)")
        if node is sp.I or node.has(sp.I):
            raise CodegenError(f"{where}: imaginary unit in {node}")
        if allow_math and (node is sp.pi or node is sp.E or isinstance(node, _MATH_FUNCS)):
            continue
        raise CodegenError(f"{where}: {type(node).__name__} ({node}) is not arithmetic")


# ============================================================================ emitting
def _normalize_args(args):
    """[(argname, symbols, description)] with symbols a Symbol or a tuple of Symbols."""
    out = []
    seen = set()
    for item in args:
        if not isinstance(item, (tuple, list)) or len(item) not in (2, 3):
            raise CodegenError(f"args: expected (argname, symbols[, description]), got {item!r}")
        argname, syms = item[0], item[1]
        desc = item[2] if len(item) == 3 else ""
        if not isinstance(argname, str) or not argname.isidentifier() or keyword.iskeyword(argname):
            raise CodegenError(f"args: argument name must be a Python identifier, got {argname!r}")
        if argname in seen:
            raise CodegenError(f"args: duplicate argument name {argname!r}")
        if argname in _RESERVED:
            raise CodegenError(f"args: argument name {argname!r} is reserved")
        seen.add(argname)
        if isinstance(syms, sp.MatrixBase):
            syms = tuple(syms)
        if isinstance(syms, (list, tuple)):
            syms = tuple(syms)
            if not syms:
                raise CodegenError(f"args: {argname}: empty symbol sequence")
            for sym in syms:
                if not isinstance(sym, sp.Symbol):
                    raise CodegenError(f"args: {argname}: expected Symbols, got {sym!r}")
        elif not isinstance(syms, sp.Symbol):
            raise CodegenError(f"args: {argname}: expected a Symbol or a sequence, got {syms!r}")
        out.append((argname, syms, desc))
    return out


def _flatten(outputs):
    """(structure, flat list): structure is None for a scalar or a nested list of lengths."""
    if isinstance(outputs, sp.MatrixBase):
        if outputs.rows == 1 or outputs.cols == 1:
            outputs = list(outputs)
        else:
            outputs = [list(outputs.row(i)) for i in range(outputs.rows)]
    if isinstance(outputs, (list, tuple)):
        structure, flat = [], []
        for item in outputs:
            sub, items = _flatten(item)
            structure.append(sub)
            flat.extend(items)
        return structure, flat
    return None, [sp.sympify(outputs)]


def _unflatten(structure, flat_iter):
    if structure is None:
        return next(flat_iter)
    return [_unflatten(sub, flat_iter) for sub in structure]


def _local_names(args):
    """Map each derive symbol to a local Python name; return (mapping, unpack lines, names)."""
    taken = {argname for argname, _, _ in args} | set(_RESERVED)
    mapping: dict = {}
    unpack: list[tuple[str, list[str]]] = []
    element_names: dict[str, list[str]] = {}
    for argname, syms, _ in args:
        if isinstance(syms, sp.Symbol):
            if syms in mapping:
                raise CodegenError(f"args: symbol {syms} appears in two arguments")
            mapping[syms] = sp.Symbol(argname)
            continue
        names = []
        for i, sym in enumerate(syms):
            if sym in mapping:
                raise CodegenError(f"args: symbol {sym} appears in two arguments")
            candidate = sym.name
            if (not candidate.isidentifier() or keyword.iskeyword(candidate)
                    or candidate in taken):
                candidate = f"{argname}_{i}"
                k = 0
                while candidate in taken:
                    k += 1
                    candidate = f"{argname}_{i}_{k}"
            taken.add(candidate)
            names.append(candidate)
            mapping[sym] = sp.Symbol(candidate)
        unpack.append((argname, names))
        element_names[argname] = names
    return mapping, unpack, element_names, taken


def _cse_prefix(taken) -> str:
    for prefix in ("x", "t", "c", "tmp", "_x"):
        if not any(re.fullmatch(rf"{re.escape(prefix)}_?\d+", name) for name in taken):
            return prefix
    raise CodegenError("args: cannot find a free prefix for CSE temporaries")  # pragma: no cover


def _format_return(structure, printed, indent: str) -> list[str]:
    """Lines of ``return ...`` for the nested ``structure`` of printed expressions."""
    if structure is None:
        return [f"{indent}return {printed}"]

    def render(sub, value, level):
        pad = indent + "    " * level
        if sub is None:
            return [f"{pad}{value},"]
        lines = [f"{pad}("]
        for s_, v_ in zip(sub, value):
            lines.extend(render(s_, v_, level + 1))
        lines.append(f"{pad}),")
        return lines

    lines = [f"{indent}return ("]
    for sub, value in zip(structure, printed):
        lines.extend(render(sub, value, 1))
    lines.append(f"{indent})")
    return lines


def _count(structure) -> str:
    """Human description of a return structure for the docstring."""
    if structure is None:
        return "scalar"
    parts = []
    for sub in structure:
        parts.append("scalar" if sub is None else f"tuple of {len(sub)}")
    if all(p == "scalar" for p in parts):
        return f"tuple of {len(structure)} scalars"
    return "tuple (" + ", ".join(parts) + ")"


def _wrap(text: str, indent: str) -> list[str]:
    """Wrap paragraphs (separated by blank lines) of ``text`` at the docstring width."""
    lines: list[str] = []
    for k, para in enumerate(text.strip().split("\n\n")):
        if k:
            lines.append("")
        para = " ".join(para.split())
        lines.extend(textwrap.wrap(para, width=_WIDTH, initial_indent=indent,
                                   subsequent_indent=indent, break_on_hyphens=False,
                                   break_long_words=False) or [indent.rstrip()])
    return lines


def _check_doc(text: str, where: str) -> None:
    if '"""' in text or "\\" in text:
        raise CodegenError(f"{where}: docstring text may not contain triple quotes or backslashes")


def _docstring(summary_doc: str, args, element_names, structure, returns, derived_from,
               allow_math: bool) -> list[str]:
    ind = "    "
    _check_doc(summary_doc, "doc")
    _check_doc(returns or "", "returns")
    paras = summary_doc.strip().split("\n\n")
    summary = " ".join(paras[0].split())
    lines = [f'{ind}"""{summary}']
    if len(paras) > 1:
        lines.append("")
        lines.extend(_wrap("\n\n".join(paras[1:]), ind))
    lines += ["", f"{ind}Parameters", f"{ind}----------"]
    for argname, syms, desc in args:
        _check_doc(desc, f"args: {argname}")
        if isinstance(syms, sp.Symbol):
            lines.append(f"{ind}{argname} : scalar")
            text = desc
        else:
            lines.append(f"{ind}{argname} : sequence of {len(syms)} scalars")
            text = (desc + " " if desc else "") + "Elements: " + ", ".join(
                element_names[argname]) + "."
        if text:
            lines.extend(_wrap(text, ind * 2))
    lines += ["", f"{ind}Returns", f"{ind}-------", f"{ind}{_count(structure)}"]
    if returns:
        lines.extend(_wrap(returns, ind * 2))
    lines += ["", f"{ind}Notes", f"{ind}-----"]
    used = ", ".join(f"``{name}``" for name in derived_from) or "(no derive function)"
    if allow_math:
        note = (f"Derived with {used}. Design-time helper: floats only (uses ``math``).")
    else:
        note = (f"Derived with {used}. Arithmetic only (``+ - * / **``): evaluates on floats, "
                "NumPy arrays (elementwise) and CasADi SX scalars.")
    lines.extend(_wrap(note, ind))
    lines.append(f'{ind}"""')
    return lines


def emit_function(name, args, outputs, *, doc, returns="", derived_from=(),
                  allow_math=False) -> str:
    """Return the Python source of one generated function.

    Parameters
    ----------
    name : str
        Function name (a Python identifier).
    args : list of (argname, symbol or sequence of symbols[, description])
        Positional arguments, in order. A sequence argument is unpacked at the top of the
        function (local names are the symbols' names when they are valid and unique, else
        ``argname_i``). Every free symbol of ``outputs`` must appear in exactly one argument.
    outputs : sympy expression, or (nested) list of sympy expressions / Matrix
        A single expression is returned as a scalar; a list as a tuple (nested lists as
        nested tuples; a column or row Matrix as a flat tuple).
    doc : str
        Summary line (naming the paper's equation), optionally followed by a blank line and
        an extended description.
    returns : str, optional
        Description of the returned values (the Returns section).
    derived_from : sequence of str, optional
        Dotted names of the derive functions the expressions came from (Notes section).
    allow_math : bool, optional
        Allow ``math`` functions and constants (only for ``generated/specs.py``).

    Returns
    -------
    str
        Source text ending with a newline.

    Raises
    ------
    CodegenError
        Bad argument names, unbound symbols, or an expression that is not arithmetic (when
        ``allow_math`` is False).
    """
    if not isinstance(name, str) or not name.isidentifier() or keyword.iskeyword(name):
        raise CodegenError(f"name: must be a Python identifier, got {name!r}")
    args = _normalize_args(args)
    mapping, unpack, element_names, taken = _local_names(args)
    structure, flat = _flatten(outputs)
    bound = set(mapping.values())
    exprs = []
    for k, expr in enumerate(flat):
        if not isinstance(expr, sp.Expr):
            raise CodegenError(f"outputs: {name}[{k}] is not a scalar expression: {expr!r}")
        local = expr.xreplace(mapping)
        unbound = sorted((str(sym) for sym in local.free_symbols - bound))
        if unbound:
            raise CodegenError(
                f"outputs: {name}[{k}] depends on {', '.join(unbound)}, which is not an argument"
            )
        _check_expression(local, allow_math=allow_math, where=f"outputs: {name}[{k}]")
        exprs.append(local)

    prefix = _cse_prefix(taken)
    replacements, reduced = sp.cse(exprs, symbols=sp.numbered_symbols(prefix), order="canonical")
    printer = _printer()
    body = []
    for argname, names in unpack:
        target = ", ".join(names) + ("," if len(names) == 1 else "")
        body.append(f"    {target} = {argname}")
    for sym, value in replacements:
        body.append(f"    {sym} = {printer.doprint(value)}")
    printed = [printer.doprint(expr) for expr in reduced]
    printed_nested = _unflatten(structure, iter(printed))
    body.extend(_format_return(structure, printed_nested, "    "))

    signature = ", ".join(argname for argname, _, _ in args)
    lines = [f"def {name}({signature}):"]
    lines.extend(_docstring(doc, args, element_names, structure, returns, tuple(derived_from),
                            allow_math))
    lines.extend(body)
    source = "\n".join(lines) + "\n"
    if not allow_math and "math." in source.replace("``math``", ""):
        raise CodegenError(f"{name}: printed code uses math")  # pragma: no cover - guarded above
    return source


def render_function(spec: FunctionSpec, *, allow_math: bool = False) -> str:
    """Source of one :class:`FunctionSpec` (see :func:`emit_function`).

    Parameters
    ----------
    spec : FunctionSpec
    allow_math : bool, optional
        Allow ``math`` calls in the printed code (only ``generated/specs.py``).

    Returns
    -------
    str
    """
    return emit_function(spec.name, list(spec.args), spec.outputs, doc=spec.doc,
                         returns=spec.returns, derived_from=spec.derived_from,
                         allow_math=allow_math)
