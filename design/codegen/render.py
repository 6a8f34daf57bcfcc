"""Whole generated files: the header (inputs and body fingerprints), a module, the index.

Every file starts with :data:`~design.codegen.base.HEADER_LINE`, names the command and the
derive functions used, then ``# inputs-sha256:``
(:func:`design.codegen.fingerprint.input_fingerprint`) and ``# body-sha256:``, the checksum of the text below the header.
"""

from __future__ import annotations

import hashlib
import textwrap

from design.codegen.base import (_BODY_PREFIX, _INPUTS_PREFIX, _WIDTH, HEADER_LINE,
                                 CodegenError, ModuleSpec)
from design.codegen.fingerprint import (_INIT, InputFingerprint, _fingerprint,
                                        input_fingerprint)
from design.codegen.python import _check_doc, _wrap, render_function
from design.codegen.table import MODULE_SPECS

__all__ = ["render_module", "render_init"]


def _header(derived_from, body: str, inputs: "InputFingerprint") -> str:
    lines = [HEADER_LINE, "# Command: hover-design generate (design/codegen.py)."]
    if derived_from:
        lines.append("# Derive functions used:")
        lines.extend(f"#   {name}" for name in derived_from)
    described = (f"Inputs: generator version {inputs.generator_version}, SymPy "
                 f"{inputs.sympy_version}, module spec {inputs.spec}"
                 + (", derive sources " + ", ".join(inputs.derive_sources)
                    if inputs.derive_sources else "") + ".")
    lines.extend(textwrap.wrap(described, width=_WIDTH, initial_indent="# ",
                               subsequent_indent="#   ", break_on_hyphens=False,
                               break_long_words=False))
    lines.append(_INPUTS_PREFIX + inputs.sha256)
    lines.append(_BODY_PREFIX + hashlib.sha256(body.encode("utf-8")).hexdigest())
    return "\n".join(lines) + "\n"


def render_module(spec: ModuleSpec, *, inputs: "InputFingerprint | None" = None) -> str:
    """Full source of a generated module (header, docstring, ``__all__``, functions).

    Parameters
    ----------
    spec : ModuleSpec
    inputs : InputFingerprint, optional
        Fingerprint recorded in the header; default :func:`input_fingerprint` of
        ``spec.name`` (a spec outside :data:`MODULE_SPECS` is fingerprinted by its name, the
        generator and the SymPy version only).

    Returns
    -------
    str
        Header comment (inputs fingerprint, sha256 of everything below it), then the body.

    Raises
    ------
    CodegenError
        Duplicate function names, or a function that cannot be emitted.
    """
    _check_doc(spec.doc, f"{spec.name}: module doc")
    parts = ['"""' + "\n".join(_wrap(spec.doc, "")) + '\n"""\n']
    if spec.allow_math:
        parts.append("import math\n")
    names = [f.name for f in spec.functions]
    if len(set(names)) != len(names):
        raise CodegenError(f"{spec.name}: duplicate function names")
    parts.append("__all__ = [\n" + "".join(f'    "{n}",\n' for n in names) + "]\n")
    for fn in spec.functions:
        parts.append("\n" + render_function(fn, allow_math=spec.allow_math))
    body = "\n".join(parts)
    used = []
    for fn in spec.functions:
        for name in fn.derived_from:
            if name not in used:
                used.append(name)
    if inputs is None:
        inputs = input_fingerprint(spec.name) if spec.name in MODULE_SPECS else \
            _fingerprint(spec.name, "", ())
    return _header(used, body, inputs) + body


def render_init(module_specs) -> str:
    """Source of ``generated/__init__.py``: docstring listing the modules, and ``__all__``.

    Parameters
    ----------
    module_specs : sequence of ModuleSpec
        In the order of ``__all__``.

    Returns
    -------
    str
        The header's inputs fingerprint is :func:`input_fingerprint` of ``"__init__"`` (it
        covers every module of :data:`MODULE_SPECS`).
    """
    lines = ["Control and model laws emitted from the symbolic derivations of hover-adaptive.",
             "",
             "Written only by ``hover-design generate`` (design/codegen.py); never edit by hand.",
             "Dynamic-law modules use arithmetic only, so they run on floats, NumPy arrays and",
             "CasADi SX scalars; ``specs`` is a design-time helper that uses ``math``.",
             "",
             "Modules",
             "-------"]
    for spec in module_specs:
        first = spec.doc.strip().split("\n\n")[0]
        lines.append(f"{spec.name}")
        lines.extend(_wrap(first, "    "))
    body = '"""' + "\n".join(lines) + '\n"""\n\n__all__ = [\n' + "".join(
        f'    "{spec.name}",\n' for spec in module_specs) + "]\n"
    return _header([], body, input_fingerprint(_INIT)) + body
