"""pyproject.toml: the runtime dependencies are exactly what the package code imports.

Every third-party module imported anywhere in ``derive/ design/ generated/ sim/`` (lazy imports
included) must be a runtime dependency, and every runtime dependency must be imported by the
package code; what only the tests import belongs in the ``test`` extra.
"""

from __future__ import annotations

import ast
import re
import sys
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PACKAGES = ("derive", "design", "generated", "sim")
#: Distribution name -> import name, for the dependencies where they differ.
IMPORT_NAME: dict[str, str] = {}


def _requirement_names(requirements):
    return {re.split(r"[<>=!~\[; ]", req, maxsplit=1)[0].strip().lower() for req in requirements}


def _imports(paths, *, lazy_only=False):
    """Third-party top-level modules imported by ``paths`` (``lazy_only``: only those imported
    inside a function body)."""
    found = set()
    for path in paths:
        tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
        roots = [n for n in ast.walk(tree) if isinstance(n, (ast.FunctionDef,
                                                             ast.AsyncFunctionDef))] \
            if lazy_only else [tree]
        for root in roots:
            for node in ast.walk(root):
                if isinstance(node, ast.Import):
                    found.update(alias.name.split(".")[0] for alias in node.names)
                elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                    found.add(node.module.split(".")[0])
    return found - set(sys.stdlib_module_names) - set(PACKAGES) - {"__future__"}


#: Optional extras of the package code (imported lazily, only when a feature asks for them).
OPTIONAL_EXTRAS = ("dist",)


def _project():
    return tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))["project"]


def test_runtime_dependencies_are_what_the_package_imports():
    project = _project()
    runtime = {IMPORT_NAME.get(n, n) for n in _requirement_names(project["dependencies"])}
    files = [p for pkg in PACKAGES for p in (ROOT / pkg).rglob("*.py")]
    imported = _imports(files)
    optional = {IMPORT_NAME.get(n, n) for extra in OPTIONAL_EXTRAS
                for n in _requirement_names(project["optional-dependencies"][extra])}
    assert imported - optional == runtime, (
        f"imported but not a dependency: {sorted(imported - runtime - optional)}; "
        f"a dependency nothing imports: {sorted(runtime - imported)}")
    # an optional extra is imported only inside functions (never when a module loads), and is
    # imported somewhere (else the extra is dead)
    eager = imported - _imports(files, lazy_only=True)
    assert not (eager & optional), f"optional extras imported at module level: {eager & optional}"
    assert optional <= imported, f"an optional extra nothing imports: {optional - imported}"


def test_test_extra_covers_what_only_the_tests_import():
    project = _project()
    runtime = _requirement_names(project["dependencies"])
    extras = project["optional-dependencies"]
    test = _requirement_names(extras["test"])
    assert {"pytest", "hypothesis"} <= test and not (test & runtime)
    imported = _imports(sorted((ROOT / "tests").glob("*.py")))
    # the suite's own modules: conftest, test oracles (continuous_laws), tests/extra_pd (a test
    # controller)
    local = {"tests"} | {p.stem for p in (ROOT / "tests").glob("*.py")}
    assert imported - local <= runtime | test, sorted(imported - local - runtime - test)
    assert _requirement_names(extras["opt"]) == {"cvxpy"}


def test_every_subpackage_is_listed_for_setuptools():
    """``[tool.setuptools] packages`` is an explicit list: a subpackage missing from it is
    missing from the wheel (the editable install maps whole top-level directories and would
    not notice)."""
    listed = set(tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))
                 ["tool"]["setuptools"]["packages"])
    found = {".".join(p.parent.relative_to(ROOT).parts)
             for pkg in PACKAGES for p in (ROOT / pkg).rglob("__init__.py")}
    assert found == listed, (f"not listed: {sorted(found - listed)}; "
                             f"listed but not a package: {sorted(listed - found)}")
