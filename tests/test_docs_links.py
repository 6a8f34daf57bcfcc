"""The docs point at things that exist: links, modules, dotted paths, files, options.

For README.md and docs/*.md: every relative link resolves to a file (a target another branch
is still writing may be listed in PENDING, which the coordinator empties when it merges them),
every ``python -m X`` names a module that exists, every ``sim.x.y`` / ``design.x.y`` /
``derive.x`` / ``generated.x`` dotted path in backticks resolves to a module or an attribute,
every package file path in backticks exists, and docs/commands.md names every option of every
subcommand of both programs.
"""

from __future__ import annotations

import argparse
import importlib
import importlib.util
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
DOCS = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]

#: Link targets other branches are writing (the coordinator empties this when they are merged).
PENDING: set = set()

_LINK = re.compile(r"\]\(([^)\s]+)\)")
_PYM = re.compile(r"python3?\s+-m\s+([A-Za-z_][\w.]*)")
_TICK = re.compile(r"`([^`\n]+)`")
_DOTTED = re.compile(r"^((?:sim|design|derive|generated)(?:\.[A-Za-z_]\w*)+)")
_PATH = re.compile(r"^((?:derive|design|generated|sim|tests|docs)/[\w./-]*[\w/])$")


def _text(path: Path) -> str:
    return path.read_text(encoding="utf-8")


def _id(path: Path) -> str:
    return path.relative_to(ROOT).as_posix()


def _resolve(dotted: str) -> bool:
    parts = dotted.split(".")
    for n in range(len(parts), 0, -1):
        name = ".".join(parts[:n])
        try:
            spec = importlib.util.find_spec(name)
        except ModuleNotFoundError:
            spec = None
        if spec is None:
            continue
        obj = importlib.import_module(name)
        for attr in parts[n:]:
            if not hasattr(obj, attr):
                return False
            obj = getattr(obj, attr)
        return True
    return False


@pytest.mark.parametrize("doc", DOCS, ids=_id)
def test_relative_links_resolve(doc):
    missing = []
    for target in _LINK.findall(_text(doc)):
        if re.match(r"^[a-z]+:", target) or target.startswith("#"):
            continue
        path = (doc.parent / target.split("#")[0]).resolve()
        rel = path.relative_to(ROOT).as_posix() if path.is_relative_to(ROOT) else str(path)
        if not path.exists() and rel not in PENDING:
            missing.append(target)
    assert not missing, f"{_id(doc)}: links to missing files: {missing}"


@pytest.mark.parametrize("doc", DOCS, ids=_id)
def test_python_m_modules_exist(doc):
    missing = [m for m in sorted(set(_PYM.findall(_text(doc))))
               if importlib.util.find_spec(m) is None]
    assert not missing, f"{_id(doc)}: python -m of missing modules: {missing}"


@pytest.mark.parametrize("doc", DOCS, ids=_id)
def test_dotted_module_paths_resolve(doc):
    bad = []
    for span in _TICK.findall(_text(doc)):
        m = _DOTTED.match(span.strip())
        if m and not _resolve(m.group(1)):
            bad.append(m.group(1))
    assert not bad, f"{_id(doc)}: dotted paths that do not resolve: {sorted(set(bad))}"


@pytest.mark.parametrize("doc", DOCS, ids=_id)
def test_package_file_paths_exist(doc):
    bad = []
    for span in _TICK.findall(_text(doc)):
        m = _PATH.match(span.strip())
        if m and "<" not in span and not (ROOT / m.group(1)).exists():
            bad.append(m.group(1))
    assert not bad, f"{_id(doc)}: paths that do not exist: {sorted(set(bad))}"


def test_the_checks_catch_what_they_check(tmp_path):
    assert _resolve("sim.studies.bench") and _resolve("design.registry.CONTROLLER_NAMES")
    assert not _resolve("sim.bench") and not _resolve("sim.studies.nothing_here")
    assert _PYM.findall("run `python -m sim.bench`") == ["sim.bench"]
    assert importlib.util.find_spec("sim.bench") is None          # the old path is gone
    assert _DOTTED.match("sim.controllers.build_controller(design)").group(1) == \
        "sim.controllers.build_controller"
    assert _PATH.match("sim/export/ccode.py") and not _PATH.match("sim/export/ccode.py x")


def _subcommands(parser: argparse.ArgumentParser) -> dict:
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            return dict(action.choices)
    return {}


def test_commands_page_names_every_option_of_every_subcommand():
    from design.cli import build_parser as design_parser
    from sim.commands.hover_design import main as _  # noqa: F401  (tune, generate --c live here)
    from sim.commands.hover_sim import build_parser as sim_parser

    text = _text(ROOT / "docs" / "commands.md")
    missing = []
    for program, parser in (("hover-design", design_parser()), ("hover-sim", sim_parser())):
        for name, sub in _subcommands(parser).items():
            lines = [ln for ln in text.splitlines() if ln.strip().startswith(
                f".venv/bin/{program} {name}")]
            if not lines:
                missing.append(f"{program} {name}")
                continue
            shown = " ".join(lines)
            for action in sub._actions:
                opts = [o for o in action.option_strings if o.startswith("--") and o != "--help"]
                if opts and not any(re.search(rf"{re.escape(o)}(?![\w-])", shown) for o in opts):
                    missing.append(f"{program} {name} {opts[0]}")
    assert not missing, f"docs/commands.md does not show: {missing}"


def test_readme_is_a_front_door_linking_every_page():
    text = _text(ROOT / "README.md")
    assert len(text.splitlines()) <= 250, "README.md: keep it a front door (<= 250 lines)"
    linked = {(ROOT / t.split("#")[0]).resolve() for t in _LINK.findall(text)
              if not re.match(r"^[a-z]+:", t)}
    unlinked = [_id(p) for p in DOCS[1:] if p.resolve() not in linked]
    assert not unlinked, f"README.md links no page for: {unlinked}"
