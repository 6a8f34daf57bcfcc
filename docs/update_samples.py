"""Command blocks and sample outputs of README.md and docs/*.md: find them, re-run, rewrite.

The convention (docs/docs-convention.md):

- A *command line* is a line of a fenced block or an indented block that starts with ``$ ``
  (a concrete command, e.g. ``$ .venv/bin/hover-design gains --axis pitch``) or with
  ``.venv/bin/hover-`` (a synopsis line; ``[...]`` and ``CAPS`` are placeholders).  Programs:
  ``hover-design`` / ``python -m design`` and ``hover-sim`` / ``python -m sim``.
- A *sample output* is a fenced block right after an HTML comment (blank lines between are
  allowed)::

      <!-- output of: hover-design gains --variant proportional -->

  The block holds what the command prints on stdout (and on stderr when it writes nothing on
  stdout, as for a rejected input).  ``<!-- output of (timings): CMD -->`` compares with every
  time (a number followed by ``s`` or ``ms``) replaced by ``<t>``; ``<!-- output of (not
  re-run: long): CMD -->`` marks the output of a long command (``paper``, ``montecarlo``,
  ``tune``...) that neither the test nor this script re-runs.
- Commands run as ``python -m design ...`` / ``python -m sim ...`` of this checkout in a
  temporary working directory (a file a command writes goes there), with ``COLUMNS=100``.
- The list of the paper's claims that are not reproduced is generated from a paper run's
  ``claims.json`` between two comments, each at the start of a line::

      <!-- begin: not reproduced (hover-sim paper) -->
      ...
      <!-- end: not reproduced -->

  ``--claims out/claims.json`` rewrites it (:func:`sim.output.report.not_reproduced_section`
  without its heading); the slow full paper-run test checks it against the run's verdicts.

Usage::

    .venv/bin/python docs/update_samples.py            # rewrite every sample block in place
    .venv/bin/python docs/update_samples.py --check    # exit 1 naming the stale blocks
    .venv/bin/python docs/update_samples.py --claims out/claims.json   # and the claim list

``tests/test_docs_commands.py`` imports this file and checks the same blocks.
"""

from __future__ import annotations

import argparse
import os
import re
import shlex
import subprocess
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path

__all__ = ["ROOT", "FAST_COMMANDS", "CommandLine", "Sample", "doc_files", "command_lines",
           "samples", "run_command", "normalize", "update", "unreproduced_region",
           "listed_claims", "update_claims", "main"]

ROOT = Path(__file__).resolve().parent.parent

#: The subcommands quick enough to re-run (a sample of any other must be marked not re-run).
FAST_COMMANDS = {("design", "gains"), ("design", "errata"), ("design", "polynomials"),
                 ("design", "derive"), ("design", "robust"), ("sim", "list")}

_PROGRAMS = {"hover-design": "design", "hover-sim": "sim"}
_MARK = re.compile(r"^<!--\s*output of(?:\s*\((?P<flag>[^)]*)\))?:\s*(?P<cmd>.+?)\s*-->\s*$")
_FENCE = re.compile(r"^(?P<indent> {0,3})(?P<fence>```+|~~~+)(?P<info>.*)$")
_TIME = re.compile(r"\b\d+(?:\.\d+)?\s?(?:ms|s)\b")


@dataclass(frozen=True)
class CommandLine:
    """A command line of a doc (``$ ...`` or a ``.venv/bin/hover-...`` synopsis).

    Attributes
    ----------
    path : Path
    line : int
        1-based line number.
    program : str
        ``'design'`` or ``'sim'``.
    args : tuple of str
        The arguments after the program (``shlex``-split; a trailing ``# comment`` removed).
    concrete : bool
        A ``$ `` line (every argument real) rather than a synopsis with placeholders.
    """

    path: Path
    line: int
    program: str
    args: tuple[str, ...]
    concrete: bool


@dataclass(frozen=True)
class Sample:
    """A sample-output block.

    Attributes
    ----------
    path : Path
    line : int
        1-based line of the marker comment.
    command : str
        The command as written in the marker.
    flag : str
        ``''``, ``'timings'`` or ``'not re-run: ...'``.
    start, end : int
        0-based line indices of the block's content (``lines[start:end]``).
    text : str
        The block's content.
    """

    path: Path
    line: int
    command: str
    flag: str
    start: int
    end: int
    text: str

    @property
    def rerun(self) -> bool:
        """Whether the block is re-run (not marked ``not re-run``)."""
        return not self.flag.startswith("not re-run")


def doc_files(root: Path = ROOT) -> list[Path]:
    """README.md and docs/*.md of ``root`` (those that exist)."""
    root = Path(root)
    return [p for p in [root / "README.md", *sorted((root / "docs").glob("*.md"))] if p.is_file()]


def _split(command: str) -> tuple[str, tuple[str, ...]] | None:
    """``(program, args)`` of a command string, or None when it is not a hover command."""
    command = re.sub(r"\s+#\s.*$", "", command.strip())
    try:
        words = shlex.split(command)
    except ValueError:
        words = command.split()
    if not words:
        return None
    head = Path(words[0]).name
    if head in _PROGRAMS:
        return _PROGRAMS[head], tuple(words[1:])
    if head.startswith("python") and len(words) >= 3 and words[1] == "-m" \
            and words[2] in _PROGRAMS.values():
        return words[2], tuple(words[3:])
    return None


def _blocks(lines: list[str]):
    """``(start, end, fenced)`` of every code block: content lines ``lines[start:end]``."""
    i, n = 0, len(lines)
    while i < n:
        m = _FENCE.match(lines[i])
        if m:
            j = i + 1
            while j < n and not lines[j].lstrip().startswith(m.group("fence")):
                j += 1
            yield i + 1, j, True
            i = j + 1
            continue
        if lines[i].startswith("    ") and (i == 0 or not lines[i - 1].strip()):
            j = i
            while j < n and (lines[j].startswith("    ") or not lines[j].strip()):
                j += 1
            yield i, j, False
            i = j
            continue
        i += 1


def command_lines(path: Path) -> list[CommandLine]:
    """Every command line of one doc (see the module docstring)."""
    lines = Path(path).read_text(encoding="utf-8").splitlines()
    out = []
    for start, end, _fenced in _blocks(lines):
        for k in range(start, end):
            text = lines[k].strip()
            concrete = text.startswith("$ ")
            if concrete:
                text = text[2:]
            elif not text.startswith(".venv/bin/hover-"):
                continue
            # chained commands (a && b): each hover command of the chain
            for part in re.split(r"\s*&&\s*", text):
                got = _split(part)
                if got is not None:
                    out.append(CommandLine(Path(path), k + 1, got[0], got[1], concrete))
    return out


def samples(path: Path) -> list[Sample]:
    """Every sample-output block of one doc (a marker comment, then a fenced block)."""
    lines = Path(path).read_text(encoding="utf-8").splitlines()
    out = []
    for i, line in enumerate(lines):
        m = _MARK.match(line.strip())
        if not m:
            continue
        j = i + 1
        while j < len(lines) and not lines[j].strip():
            j += 1
        f = _FENCE.match(lines[j]) if j < len(lines) else None
        if not f:
            raise ValueError(f"{path}:{i + 1}: 'output of' comment not followed by a fenced "
                             f"block")
        k = j + 1
        while k < len(lines) and not lines[k].lstrip().startswith(f.group("fence")):
            k += 1
        out.append(Sample(Path(path), i + 1, m.group("cmd"), (m.group("flag") or "").strip(),
                          j + 1, k, "\n".join(lines[j + 1:k])))
    return out


def run_command(command: str, *, timeout: float = 120.0) -> str:
    """Run a documented command from this checkout; its stdout (or stderr when stdout is empty).

    Parameters
    ----------
    command : str
        As written in a marker (``hover-design gains --axis pitch``).
    timeout : float
        Seconds.

    Returns
    -------
    str
        The output, as printed.

    Raises
    ------
    ValueError
        ``command`` is not a hover-design / hover-sim command.
    """
    got = _split(command)
    if got is None:
        raise ValueError(f"not a hover-design/hover-sim command: {command!r}")
    program, args = got
    env = {**os.environ, "COLUMNS": "100", "PYTHONPATH": str(ROOT)}
    env.pop("HOVER_DEBUG", None)
    with tempfile.TemporaryDirectory(prefix="hover-doc-") as cwd:
        p = subprocess.run([sys.executable, "-m", program, *args], cwd=cwd, env=env,
                           capture_output=True, text=True, timeout=timeout)
    return p.stdout if p.stdout.strip() else p.stderr


def normalize(text: str, flag: str = "") -> str:
    """Text as compared: trailing spaces and blank lines dropped; times as ``<t>`` with
    the ``timings`` flag."""
    lines = [ln.rstrip() for ln in str(text).splitlines()]
    if "timings" in flag:
        lines = [_TIME.sub("<t>", ln) for ln in lines]
    while lines and not lines[-1]:
        lines.pop()
    while lines and not lines[0]:
        lines.pop(0)
    return "\n".join(lines)


def update(paths=None, *, check: bool = False) -> list[str]:
    """Re-run every re-runnable sample and rewrite its block (or, with ``check``, only compare).

    Parameters
    ----------
    paths : sequence of Path, optional
        Default :func:`doc_files`.
    check : bool
        Write nothing; return the stale blocks.

    Returns
    -------
    list of str
        ``"<file>:<line>: <command>"`` of each block rewritten (or stale, with ``check``).
    """
    changed = []
    for path in (doc_files() if paths is None else paths):
        found = [s for s in samples(path) if s.rerun]
        if not found:
            continue
        lines = Path(path).read_text(encoding="utf-8").splitlines()
        stale = False
        for s in reversed(found):          # from the end: earlier indices stay valid
            new = normalize(run_command(s.command))
            if normalize(s.text, s.flag) == normalize(new, s.flag):
                continue
            changed.append(f"{path}:{s.line}: {s.command}")
            lines[s.start:s.end] = new.splitlines()
            stale = True
        if stale and not check:
            Path(path).write_text("\n".join(lines) + "\n", encoding="utf-8")
    return sorted(changed)


_BEGIN = re.compile(r"^<!--\s*begin: not reproduced.*-->\s*$")
_END = re.compile(r"^<!--\s*end: not reproduced\s*-->\s*$")


def unreproduced_region(path: Path) -> tuple[int, int] | None:
    """``(start, end)`` 0-based line indices of the generated claim list in a doc (content
    ``lines[start:end]``), or None when the doc has none."""
    lines = Path(path).read_text(encoding="utf-8").splitlines()
    start = next((i for i, ln in enumerate(lines) if _BEGIN.match(ln)), None)
    if start is None:
        return None
    end = next((i for i in range(start + 1, len(lines)) if _END.match(lines[i])), None)
    if end is None:
        raise ValueError(f"{path}:{start + 1}: 'begin: not reproduced' without its 'end'")
    return start + 1, end


def listed_claims(path: Path) -> set[str]:
    """The claim ids the generated list of a doc names (``- <id> (...)`` items)."""
    region = unreproduced_region(path)
    if region is None:
        return set()
    lines = Path(path).read_text(encoding="utf-8").splitlines()[region[0]:region[1]]
    return {m.group(1) for ln in lines if (m := re.match(r"^- (\S+) \(", ln))}


def update_claims(claims_json: Path, paths=None) -> list[str]:
    """Rewrite the generated claim list of every doc from a paper run's ``claims.json``.

    Returns
    -------
    list of str
        The docs rewritten.
    """
    import json

    sys.path.insert(0, str(ROOT))
    from sim.output.report import not_reproduced_section

    claims = json.loads(Path(claims_json).read_text(encoding="utf-8"))["claims"]
    body = not_reproduced_section(claims).splitlines()[2:]      # without the heading
    changed = []
    for path in (doc_files() if paths is None else paths):
        region = unreproduced_region(path)
        if region is None:
            continue
        lines = Path(path).read_text(encoding="utf-8").splitlines()
        new = lines[:region[0]] + [""] + body + [""] + lines[region[1]:]
        if new != lines:
            Path(path).write_text("\n".join(new).rstrip("\n") + "\n", encoding="utf-8")
            changed.append(str(path))
    return changed


def main(argv=None) -> int:
    """``update_samples.py [--check] [FILE ...]``: exit 0, or 1 with ``--check`` when stale."""
    parser = argparse.ArgumentParser(prog="update_samples.py",
                                     description="Re-run the sample outputs of the docs.")
    parser.add_argument("--check", action="store_true",
                        help="write nothing; exit 1 naming the stale blocks")
    parser.add_argument("files", nargs="*", type=Path, help="default: README.md, docs/*.md")
    parser.add_argument("--claims", type=Path, metavar="CLAIMS_JSON",
                        help="also rewrite the 'not reproduced' lists from this claims.json")
    args = parser.parse_args(argv)
    if args.claims is not None and not args.check:
        for path in update_claims(args.claims, args.files or None):
            print(f"updated: {path}: the claims not reproduced")
    changed = update(args.files or None, check=args.check)
    for c in changed:
        print(("stale: " if args.check else "updated: ") + c)
    if not changed:
        print("every sample output is up to date")
    return 1 if (args.check and changed) else 0


if __name__ == "__main__":
    sys.exit(main())
