"""Code generation: emit the ``generated/`` package from the ``derive`` results.

Every function in ``generated/`` is printed from a SymPy expression returned by a ``derive``
function (nothing is typed in here except the *wiring*: which derive field goes to which
argument and output). Expressions are reduced with :func:`sympy.cse` and printed with SymPy's
:class:`~sympy.printing.pycode.PythonCodePrinter`.

Contract of the emitted code (SPEC, "generated/ -- emitted code contract"):

* dynamic-law modules use only ``+ - * / **`` on their arguments and exact constants, so the
  same function runs on floats, NumPy arrays (elementwise) and CasADi ``SX`` scalars; they
  import nothing;
* ``generated/specs.py`` (design time, floats only) may use :mod:`math`;
* sequence arguments are unpacked at the top of each function; a function returns a tuple of
  scalars (a tuple of tuples where noted) or, when its contract names one value, that scalar;
* every file starts with a header naming the command and the derive functions used, then
  ``# inputs-sha256:`` -- a fingerprint of everything the file is generated from (the source
  text of the derive modules it uses, the module spec, :data:`GENERATOR_VERSION` and the SymPy
  version, see :func:`input_fingerprint`) -- and ``# body-sha256:``, the checksum of the text
  below the header; there are no timestamps and regeneration is byte-identical (independent
  of ``PYTHONHASHSEED``).

Staleness is decided like acados decides whether to regenerate: the recorded fingerprint is
compared with the current one, which needs no derivation; only when every fingerprint still
matches is the file regenerated and compared as text (this catches a generator change made
without bumping :data:`GENERATOR_VERSION`).

Modules (one idea each)
-----------------------
``base``        paths, header constants, :class:`FunctionSpec` / :class:`ModuleSpec`
``python``      the Python target: CSE and printing of one function
``render``      a whole file: header with fingerprints, a module, the package index
``fingerprint`` the inputs of a file and their sha256, without deriving
``table``       which module specs exist: support modules here, controllers from the registry
``writer``      writing ``generated/`` atomically and checking it for staleness
``specs/``      one codegen spec per generated module (``specs/<name>.py``, ``spec()``)

The C target (the closed-loop controllers as C99 for the rig) is ``hover-design generate
--c DIR`` (:mod:`sim.ccode`, which prints the simulator's CasADi controllers).

Public API
----------
``emit_function(name, args, outputs, *, doc, ...) -> str``
    Source of one function.
``MODULES``
    Module name -> builder returning the module source.
``input_fingerprint(name) -> InputFingerprint``
    What a generated file depends on, and its sha256 (no derivation run).
``write_generated(*, out=None) -> list[Path]`` / ``check_generated(*, out=None) -> list[str]``
    Used by ``hover-design generate [--check]``; ``stale_files`` gives the reasons.
"""

from __future__ import annotations

from design.codegen.base import (DERIVE_DIR, GENERATED_DIR, GENERATOR_VERSION, HEADER_LINE,
                                 CodegenError, FunctionSpec, ModuleSpec)
from design.codegen.fingerprint import InputFingerprint, _spec_sources, input_fingerprint
from design.codegen.python import emit_function, render_function
from design.codegen.render import render_init, render_module
from design.codegen.table import MODULE_SPECS, MODULES, module_specs
from design.codegen.writer import (StaleFile, check_generated, generated_file_names,
                                   generated_sources, stale_files, write_generated)

__all__ = [
    "CodegenError",
    "FunctionSpec",
    "ModuleSpec",
    "emit_function",
    "render_function",
    "render_module",
    "render_init",
    "MODULE_SPECS",
    "MODULES",
    "module_specs",
    "GENERATED_DIR",
    "GENERATOR_VERSION",
    "HEADER_LINE",
    "InputFingerprint",
    "StaleFile",
    "input_fingerprint",
    "generated_file_names",
    "generated_sources",
    "write_generated",
    "stale_files",
    "check_generated",
]
