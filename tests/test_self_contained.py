"""The project is self-contained: nothing in it points at a file outside the repository.

Errata and interpretation choices are cited by the ids of ``hover-design errata`` (E1..., I1...,
explained by ``hover-design errata --format markdown``), never by an external notes file. The
patterns below are assembled from pieces so that this file does not match itself.
"""

from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
_SKIP_DIRS = {".git", ".venv", "out", "__pycache__", ".pytest_cache"}
_SUFFIXES = {".py", ".md", ".toml", ".txt", ".cfg", ".ini", ".json", ".csv"}
_OUTSIDE = re.compile("|".join([re.escape("../" + "shared"), "NOT" + "ES(?: item|\\b)"]))

#: Files whose owners still have to replace their citations (the external notes' item N is
#: erratum E<N>; its interpretation choices are I1-I9). Delete an entry once its file is clean.
PENDING = frozenset()


def _files():
    for path in sorted(ROOT.rglob("*")):
        rel = path.relative_to(ROOT)
        if any(part in _SKIP_DIRS or part.endswith(".egg-info") for part in rel.parts):
            continue
        if path.is_file() and path.suffix in _SUFFIXES:
            yield rel.as_posix(), path


def test_nothing_points_outside_the_repository():
    offenders = {}
    for rel, path in _files():
        if rel in PENDING:
            continue
        text = path.read_text(encoding="utf-8", errors="replace")
        hits = [n for n, line in enumerate(text.splitlines(), 1) if _OUTSIDE.search(line)]
        if hits:
            offenders[rel] = hits
    assert not offenders, f"cite the ids of `hover-design errata` instead: {offenders}"
