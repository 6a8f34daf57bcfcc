"""The command blocks of README.md and docs/*.md (convention: docs/docs-convention.md).

Every command line names an existing subcommand and options it has (a concrete ``$ `` line
parses); every sample output marked ``<!-- output of: CMD -->`` is what CMD prints now (the
quick commands are re-run through ``python -m design`` / ``python -m sim``; long ones must be
marked ``not re-run``).  The machinery is ``docs/update_samples.py``, which rewrites the blocks.
"""

from __future__ import annotations

import argparse
import contextlib
import importlib.util
import io
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent


def _load_tool():
    spec = importlib.util.spec_from_file_location("update_samples",
                                                  ROOT / "docs" / "update_samples.py")
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod        # dataclasses look their module up
    spec.loader.exec_module(mod)
    return mod


US = _load_tool()
DOCS = US.doc_files(ROOT)
LINES = [c for p in DOCS for c in US.command_lines(p)]
SAMPLES = [s for p in DOCS for s in US.samples(p)]


def _parser(program: str) -> argparse.ArgumentParser:
    if program == "design":
        from design.cli import build_parser
    else:
        from sim.commands.hover_sim import build_parser
    return build_parser()


def _subparsers(parser) -> dict:
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            return action.choices
    return {}


def _id(c) -> str:
    return f"{c.path.name}:{c.line}"


def test_the_convention_is_documented_and_used():
    assert (ROOT / "docs" / "docs-convention.md").is_file()
    assert any(c.concrete for c in LINES) and any(not c.concrete for c in LINES)
    assert any(s.rerun for s in SAMPLES)


def test_the_scanner_reads_the_convention(tmp_path):
    doc = tmp_path / "x.md"
    doc.write_text("text\n\n    $ .venv/bin/hover-design gains --axis pitch\n"
                   "    .venv/bin/hover-sim run NAME [--duration S]  # synopsis\n\n"
                   "<!-- output of (timings): hover-sim list -->\n\n```text\na 1.5 s\n```\n"
                   "<!-- output of (not re-run: long): hover-sim paper -->\n```\nx\n```\n")
    lines = US.command_lines(doc)
    assert [(c.program, c.args, c.concrete) for c in lines] == [
        ("design", ("gains", "--axis", "pitch"), True),
        ("sim", ("run", "NAME", "[--duration", "S]"), False)]
    found = US.samples(doc)
    assert [(s.command, s.flag, s.text, s.rerun) for s in found] == [
        ("hover-sim list", "timings", "a 1.5 s", True),
        ("hover-sim paper", "not re-run: long", "x", False)]
    assert US.normalize("took 0.25 s (12 ms)  \n\n", "timings") == "took <t> (<t>)"
    assert US.normalize("took 0.25 s") == "took 0.25 s"


def _problems(cmd) -> list[str]:
    """What is wrong with a documented command line (empty when nothing)."""
    subs = _subparsers(_parser(cmd.program))
    if not cmd.args or cmd.args[0].startswith("-"):
        return []                                # `hover-sim --help`
    if cmd.args[0] not in subs:
        return [f"{_id(cmd)}: no subcommand {cmd.args[0]!r}"]
    sub = subs[cmd.args[0]]
    known = {o for a in sub._actions for o in a.option_strings}
    out = []
    for word in cmd.args[1:]:
        opt = word.strip("[]()").split("=")[0]
        if opt.startswith("--") and opt not in known:
            out.append(f"{_id(cmd)}: {cmd.args[0]} has no option {opt}")
    if cmd.concrete and not out:
        with contextlib.redirect_stderr(io.StringIO()) as err:
            try:
                sub.parse_args(list(cmd.args[1:]))
            except SystemExit as exc:
                out.append(f"{_id(cmd)}: does not parse ({exc.code}): {err.getvalue()}")
    return out


@pytest.mark.parametrize("cmd", LINES, ids=_id)
def test_command_line_names_real_subcommands_and_options(cmd):
    assert _problems(cmd) == []


def test_bad_command_lines_are_caught(tmp_path):
    doc = tmp_path / "bad.md"
    doc.write_text("    $ .venv/bin/hover-design gains --varient x\n\n"
                   "    .venv/bin/hover-sim runn X\n\n"
                   "    $ .venv/bin/hover-sim run\n")
    found = [p for c in US.command_lines(doc) for p in _problems(c)]
    assert len(found) == 3
    assert "no option --varient" in found[0] and "no subcommand 'runn'" in found[1]
    assert "does not parse" in found[2]


@pytest.mark.parametrize("sample", SAMPLES, ids=_id)
def test_sample_output_is_what_the_command_prints(sample):
    got = US._split(sample.command)
    assert got is not None, f"{_id(sample)}: not a hover command: {sample.command}"
    if not sample.rerun:
        return
    assert (got[0], got[1][0] if got[1] else "") in US.FAST_COMMANDS, (
        f"{_id(sample)}: {sample.command!r} is not a quick command: mark it "
        f"'output of (not re-run: long)'")
    now = US.run_command(sample.command)
    assert US.normalize(sample.text, sample.flag) == US.normalize(now, sample.flag), (
        f"{_id(sample)}: stale sample of {sample.command!r}; run docs/update_samples.py")


def test_update_rewrites_a_stale_block(tmp_path):
    doc = tmp_path / "y.md"
    doc.write_text("<!-- output of: hover-design gains --axis bogus -->\n```text\nold\n```\nend\n")
    assert US.update([doc], check=True) == [f"{doc}:1: hover-design gains --axis bogus"]
    assert "old" in doc.read_text()                       # --check writes nothing
    US.update([doc])
    text = doc.read_text()
    assert "old" not in text and "invalid choice 'bogus'" in text and text.endswith("```\nend\n")
    assert US.update([doc], check=True) == []


def test_the_claim_list_is_generated_from_claims_json(tmp_path):
    import json

    claims = [{"id": "V-A.1", "verdict": "reproduced", "figure": "Fig. 4", "paper": "x"},
              {"id": "V-E.4", "verdict": "partly", "figure": "Fig. 24", "paper": "y"},
              {"id": "VI.4", "verdict": "not reproduced", "figure": "Fig. 16", "paper": "z",
               "reason": "E9"}]
    src = tmp_path / "claims.json"
    src.write_text(json.dumps({"claims": claims}))
    doc = tmp_path / "r.md"
    doc.write_text("# x\n<!-- begin: not reproduced (hover-sim paper) -->\n- V-A.1 (old)\n"
                   "<!-- end: not reproduced -->\nafter\n")
    assert US.update_claims(src, [doc]) == [str(doc)]
    assert US.listed_claims(doc) == {"V-E.4", "VI.4"}
    text = doc.read_text()
    assert text.startswith("# x\n<!-- begin") and text.endswith("<!-- end: not reproduced -->\nafter\n")
    assert US.update_claims(src, [doc]) == []             # idempotent


def test_claim_lists_in_the_docs_name_real_claims():
    from sim.output.report import CLAIMS

    ids = {c.id for c in CLAIMS}
    for path in DOCS:
        assert US.listed_claims(path) <= ids, path
