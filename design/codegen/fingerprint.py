"""Input fingerprints: what a generated file is generated from, known without deriving.

Like acados decides whether to regenerate, the recorded fingerprint is compared with the
current one: the generator and SymPy versions, the source of the spec's builder (and of the
codegen helpers it calls) and the text of every derive module it imports, transitively.
"""

from __future__ import annotations

import ast
import functools
import hashlib
import inspect
import textwrap
from dataclasses import dataclass
from pathlib import Path

import sympy as sp

from design.codegen.base import DERIVE_DIR, GENERATOR_VERSION, CodegenError
from design.codegen.table import MODULE_SPECS

__all__ = ["InputFingerprint", "input_fingerprint"]

_PACKAGE = __name__.rsplit(".", 1)[0]  # design.codegen

_INIT = "__init__"


@dataclass(frozen=True)
class InputFingerprint:
    """What one generated file is generated from, and the sha256 over all of it.

    Attributes
    ----------
    spec : str
        Module spec name (``"__init__"`` for the package file).
    generator_version : int
        :data:`GENERATOR_VERSION`.
    sympy_version : str
        ``sympy.__version__``.
    derive_sources : tuple of str
        The derive modules whose source text is hashed (``"derive/mrac.py"``, ...): those the
        spec's builder imports, and everything they import from ``derive``, transitively.
    sha256 : str
        Hex digest over the generator and SymPy versions, the source of the spec's builder
        (and of the helpers of this module it calls) and each derive source's text.
    """

    spec: str
    generator_version: int
    sympy_version: str
    derive_sources: tuple
    sha256: str


def _normalized_text(path: Path) -> str:
    return path.read_text(encoding="utf-8").replace("\r\n", "\n")


def _derive_imports(tree: ast.AST, *, relative_base: str | None) -> set[str]:
    """Dotted ``derive.<module>`` names imported anywhere in ``tree`` (lazy imports too)."""
    found: set[str] = set()

    def add(dotted: str) -> None:
        parts = dotted.split(".")
        if parts[0] == "derive" and len(parts) >= 2:
            found.add(".".join(parts[:2]))

    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                add(alias.name)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                if relative_base is None:
                    continue
                base = relative_base
                module = f"{base}.{node.module}" if node.module else base
            else:
                module = node.module or ""
            if module == "derive":
                for alias in node.names:  # from derive import symbols
                    if (DERIVE_DIR / f"{alias.name}.py").is_file():
                        found.add(f"derive.{alias.name}")
            else:
                add(module)
    return found


def _derive_closure(modules) -> tuple[str, ...]:
    """``derive/<m>.py`` paths of ``modules`` and of every derive module they import."""
    todo, seen = list(modules), set()
    while todo:
        name = todo.pop()
        if name in seen:
            continue
        path = DERIVE_DIR / (name.split(".", 1)[1] + ".py")
        if not path.is_file():
            raise CodegenError(f"inputs: {name} imported by a module spec is not a file of derive/")
        seen.add(name)
        tree = ast.parse(_normalized_text(path), filename=str(path))
        todo.extend(_derive_imports(tree, relative_base="derive") - seen)
    return tuple(sorted("derive/" + name.split(".", 1)[1] + ".py" for name in seen))


def _own_function(obj, home: str | None = None):
    """The plain function behind ``obj`` when it is a function of the code generator
    (:mod:`design.codegen` and its spec modules) or of the module ``home``, else None."""
    fn = getattr(obj, "__wrapped__", obj)
    if inspect.isfunction(fn) and (fn.__module__ == home or fn.__module__ == _PACKAGE
                                   or fn.__module__.startswith(_PACKAGE + ".")):
        return fn
    return None


def _spec_sources(builder) -> tuple[str, set[str]]:
    """Source of a spec builder and of the codegen helpers it calls (names resolved in each
    function's own module); derive modules used."""
    plain = getattr(builder, "__wrapped__", builder)
    home = getattr(plain, "__module__", None)
    todo, seen, texts, modules = [_own_function(builder, home)], set(), [], set()
    while todo:
        fn = todo.pop()
        if fn is None or fn.__name__ in seen:
            continue
        seen.add(fn.__name__)
        namespace = fn.__globals__
        try:
            text = textwrap.dedent(inspect.getsource(fn))
        except (OSError, TypeError):  # no source available: the name stands for it
            texts.append(f"{fn.__name__}: <no source>")
            continue
        texts.append(text)
        tree = ast.parse(text)
        modules |= _derive_imports(tree, relative_base=None)
        for node in ast.walk(tree):
            if isinstance(node, ast.Name) and node.id in namespace and node.id not in seen:
                todo.append(_own_function(namespace[node.id], home))
    return "\n".join(sorted(texts)), modules


def _fingerprint(spec: str, spec_source: str, derive_sources, extra=()) -> InputFingerprint:
    lines = [f"generator-version: {GENERATOR_VERSION}", f"sympy: {sp.__version__}",
             f"spec: {spec}",
             "spec-source-sha256: " + hashlib.sha256(spec_source.encode("utf-8")).hexdigest()]
    root = DERIVE_DIR.parent
    for rel in derive_sources:
        digest = hashlib.sha256(_normalized_text(root / rel).encode("utf-8")).hexdigest()
        lines.append(f"{rel}: {digest}")
    for label, path in extra:  # derive modules of registered controllers outside derive/
        digest = hashlib.sha256(_normalized_text(Path(path)).encode("utf-8")).hexdigest()
        lines.append(f"{label}: {digest}")
    digest = hashlib.sha256("\n".join(lines).encode("utf-8")).hexdigest()
    return InputFingerprint(spec, GENERATOR_VERSION, sp.__version__, tuple(derive_sources), digest)


def input_fingerprint(name: str) -> InputFingerprint:
    """Fingerprint of the inputs of one generated file, computed without deriving anything.

    Parameters
    ----------
    name : str
        A key of :data:`MODULE_SPECS`, or ``"__init__"`` for ``generated/__init__.py`` (whose
        fingerprint covers every module spec, since its docstring lists them all).

    Returns
    -------
    InputFingerprint

    Raises
    ------
    CodegenError
        ``name`` is neither a module spec nor ``"__init__"``.
    """
    from design.codegen.render import render_init

    if name == _INIT:
        parts, sources = [render_init.__name__], set()
        for module in MODULE_SPECS:
            fp = input_fingerprint(module)
            parts.append(f"{module}: {fp.sha256}")
            sources.update(fp.derive_sources)
        try:
            parts.append(inspect.getsource(render_init))
        except (OSError, TypeError):  # pragma: no cover - source always shipped
            pass
        return _fingerprint(_INIT, "\n".join(parts), tuple(sorted(sources)))
    if name not in MODULE_SPECS:
        raise CodegenError(f"name: expected one of {', '.join(MODULE_SPECS)} or '__init__', "
                           f"got {name!r}")
    return _input_fingerprint_cached(name)


def _input_fingerprint_cached(name: str) -> InputFingerprint:
    return _input_fingerprint_for(name, MODULE_SPECS[name])


@functools.lru_cache(maxsize=None)
def _input_fingerprint_for(name: str, builder) -> InputFingerprint:
    text, modules = _spec_sources(builder)
    return _fingerprint(name, text, _derive_closure(modules), _outside_derive(name))


def _outside_derive(name: str) -> tuple:
    """``(label, path)`` of the derive module of the registered controller whose generated
    module is ``name``, when that module is not a file of ``derive/`` (a controller added at
    run time); empty otherwise."""
    from design import registry

    for entry in registry.controllers():
        if entry.spec_name != name:
            continue
        try:
            module = registry.resolve(entry.ref("derive"))
        except registry.RegistryError:
            return ()
        path = getattr(module, "__file__", None)
        if path is None or module.__name__.split(".")[0] == "derive":
            return ()  # a module of derive/: covered by the import closure
        return ((f"derive module {module.__name__}", path),)
    return ()
