"""``hover-design`` through ``design.cli.main(argv)``: formats, exit codes, error lines."""

from __future__ import annotations

import json

import pytest

from design import registry
from design.cli import main

#: The paper's controllers (symbolic tables) and every registered one (numeric designs).
VARIANTS = list(registry.PAPER_CONTROLLER_NAMES)
ALL = list(registry.CONTROLLER_NAMES)
#: Controllers whose design module exports matrices (the LQR's voltage gain).
MATRICES = [n for n in ALL if hasattr(registry.design_module(n), "matrices")]


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_gains_all_formats(capsys):
    # --tables: the symbolic gain tables (design.gains, JSON v1)
    code, out, err = run(capsys, "gains", "--tables")
    assert code == 0 and err == ""
    assert all(f"{v}:" in out for v in VARIANTS) and "K " in out
    code, out, err = run(capsys, "gains", "--tables", "--format", "json")
    assert code == 0
    doc = json.loads(out)
    assert list(doc) == VARIANTS and all(list(doc[v]) == ["pitch", "roll", "yaw"] for v in VARIANTS)
    assert doc["proportional"]["pitch"]["K"][0] == pytest.approx(2.527, abs=5e-4)
    code, out, _ = run(capsys, "gains", "--tables", "--format", "latex")
    assert code == 0 and out.count(r"\begin{tabular}") == len(VARIANTS)
    # default: the numeric designs (design.designs, JSON schema_version 2)
    code, out, err = run(capsys, "gains")
    assert code == 0 and err == ""
    assert all(v in out.splitlines() for v in VARIANTS) and "K " in out
    code, out, err = run(capsys, "gains", "--format", "json")
    assert code == 0
    doc = json.loads(out)
    assert list(doc) == ["schema_version", "source", "designs", "matrices"]
    assert list(doc["matrices"]) == MATRICES == ["lqr"]   # the LQR's 4 x 6 voltage gain
    assert doc["schema_version"] == 2 and doc["source"] == "paper.toml"
    designs = doc["designs"]
    assert list(designs) == ALL
    assert all(list(designs[v]) == ["pitch", "roll", "yaw"] for v in ALL)
    assert designs["proportional"]["pitch"]["K"][0] == pytest.approx(2.527, abs=5e-4)
    code, out, _ = run(capsys, "gains", "--format", "latex")
    assert code == 0 and out.count(r"\begin{tabular}") == len(ALL)


def test_gains_filtering(capsys):
    code, out, _ = run(capsys, "gains", "--tables", "--variant", "mrac_of", "--axis", "roll",
                       "--format", "json")
    assert code == 0
    doc = json.loads(out)
    assert list(doc) == ["mrac_of"] and list(doc["mrac_of"]) == ["roll"]
    code, out, _ = run(capsys, "gains", "--tables", "--variant", "istr", "--axis", "yaw")
    assert code == 0 and "istr:" in out and "mrac_fsf" not in out and "pitch" not in out
    code, out, _ = run(capsys, "gains", "--variant", "mrac_of", "--axis", "roll", "--format", "json")
    assert code == 0
    doc = json.loads(out)["designs"]
    assert list(doc) == ["mrac_of"] and list(doc["mrac_of"]) == ["roll"]
    code, out, _ = run(capsys, "gains", "--variant", "istr", "--axis", "yaw")
    assert code == 0 and out.splitlines()[0] == "istr" and "mrac_fsf" not in out
    assert "pitch" not in out
    code, _, err = run(capsys, "gains", "--variant", "pid")
    assert code == 2 and "invalid choice" in err


def test_polynomials(capsys):
    code, out, _ = run(capsys, "polynomials")
    assert code == 0
    assert "R(q)   = q + 1" in out and "R(s)   = s + 5.6" in out and "H(q)" in out
    code, out, _ = run(capsys, "polynomials", "--variant", "mrac_of", "--axis", "yaw")
    assert code == 0 and "A_0(s) = s + 1" in out and "istr" not in out


def test_errata_json(capsys):
    code, out, err = run(capsys, "errata", "--format", "json")
    assert code == 0 and err == ""
    doc = json.loads(out)
    ids = [e["id"] for e in doc]
    assert {f"E{k}" for k in (1, 3, 4, 5, 6, 7, 9, 10)} <= set(ids)
    assert {"E2a", "E2b", "E2c", "E8a", "E8b", "E8c", "I1", "I9", "C1"} <= set(ids)
    assert len(ids) == len(set(ids))
    assert {e["kind"] for e in doc} == {"erratum", "check", "interpretation"}
    code, out, _ = run(capsys, "errata")
    assert code == 0 and "DISAGREES" in out and "interpretation" in out


def test_errata_markdown(capsys):
    code, out, err = run(capsys, "errata", "--format", "markdown")
    assert code == 0 and err == ""
    assert out.startswith("# Errata and interpretation choices\n") and out.endswith("\n")
    assert "### E1 " in out and "### I9 " in out and "**What we chose:**" in out


def test_bad_config_three_problems(capsys, tmp_path):
    cfg = tmp_path / "bad.toml"
    cfg.write_text(
        "[plant]\ninertia = [-0.0552, 0.0552, 0.1104]\n\n"
        "[proportional]\npo_pct = 120.0\n\n"
        "[mrac_fsf]\ngama = [5.0, 5.0, 10.0]\n"
    )
    for command in ("gains", "polynomials", "errata"):
        code, out, err = run(capsys, command, "--config", str(cfg))
        assert code == 2 and out == ""
        lines = err.strip().splitlines()
        assert len(lines) == 3, lines
        assert "Traceback" not in err
        assert any("plant.inertia[0]" in line and "> 0" in line for line in lines)
        assert any("proportional.po_pct" in line and "120" in line for line in lines)
        assert any("mrac_fsf.gama" in line and "gamma" in line for line in lines)


def test_missing_config(capsys, tmp_path):
    missing = tmp_path / "nope.toml"
    code, out, err = run(capsys, "gains", "--config", str(missing))
    assert code == 2 and out == ""
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "not found" in lines[0] and str(missing) in lines[0]


@pytest.mark.parametrize("command", [None, "derive", "gains", "polynomials", "errata", "generate"])
def test_help(capsys, command):
    argv = ["--help"] if command is None else [command, "--help"]
    code, out, _ = run(capsys, *argv)
    assert code == 0 and "usage: hover-design" in out


# ---------------------------------------------------------------------------- error mapping
def _raising(exc):
    def command(_args):
        raise exc

    return command


@pytest.fixture
def commands(monkeypatch):
    """Replace the ``derive`` command by one that raises the given exception."""
    import design.cli as cli

    def use(exc):
        monkeypatch.setitem(cli.COMMANDS, "derive", _raising(exc))

    monkeypatch.delenv("HOVER_DEBUG", raising=False)
    return use


def test_internal_error_exits_1_with_one_line(capsys, commands):
    commands(ZeroDivisionError("float division by zero"))
    code, out, err = run(capsys, "derive")
    assert code == 1 and out == ""
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in err
    assert lines[0].startswith("hover-design: internal error (ZeroDivisionError: float division")
    assert "HOVER_DEBUG=1" in lines[0]
    # A plain ValueError/TypeError is not the project's user error: internal too, not usage.
    for exc in (ValueError("x: must be > 0"), TypeError("y: expected a number"),
                KeyError("missing"), RuntimeError("multi\nline")):
        commands(exc)
        code, _, err = run(capsys, "derive")
        assert code == 1 and len(err.strip().splitlines()) == 1, err
        assert f"internal error ({type(exc).__name__}" in err


def test_hover_debug_reraises_internal_errors(capsys, commands, monkeypatch):
    commands(ZeroDivisionError("boom"))
    monkeypatch.setenv("HOVER_DEBUG", "1")
    with pytest.raises(ZeroDivisionError, match="boom"):
        main(["derive"])
    monkeypatch.setenv("HOVER_DEBUG", "0")
    assert main(["derive"]) == 1
    capsys.readouterr()


def test_project_errors_exit_2(capsys, commands, tmp_path):
    from derive._checks import SpecificationError
    from design.parameters import ConfigError

    commands(SpecificationError("po_pct: must be in (0, 100), got 120"))
    code, _, err = run(capsys, "derive")
    assert (code, err) == (2, "hover-design: po_pct: must be in (0, 100), got 120\n")
    commands(ConfigError(["a.b: bad", "c.d: worse"]))
    code, _, err = run(capsys, "derive")
    assert code == 2 and err.splitlines() == ["hover-design: a.b: bad", "hover-design: c.d: worse"]
    commands(PermissionError(13, "Permission denied", str(tmp_path / "p.toml")))
    code, _, err = run(capsys, "derive")
    assert (code, err) == (2, f"hover-design: {tmp_path / 'p.toml'}: Permission denied\n")
    # An OSError that names no file is not a user path: internal.
    commands(OSError("no file involved"))
    assert run(capsys, "derive")[0] == 1


def test_closed_pipe_is_not_an_error(commands):
    commands(BrokenPipeError(32, "Broken pipe"))
    with pytest.raises(BrokenPipeError):  # console_entry turns it into a quiet exit 0
        main(["derive"])


def test_unwritable_generate_out_exits_2(capsys, tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("not a directory")
    code, out, err = run(capsys, "generate", "--out", str(blocker / "sub"))
    assert code == 2 and len(err.strip().splitlines()) == 1
    assert str(blocker) in err and "Traceback" not in err


def test_console_entry_quiet_on_closed_pipe():
    import subprocess
    import sys

    code = ("import sys; sys.argv = ['hover-design', 'derive']; "
            "from sim.commands.hover_design import main_entry; main_entry()")
    proc = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE)
    proc.stdout.readline()
    proc.stdout.close()  # the reader goes away after one line (`| head -1`)
    err = proc.stderr.read().decode()
    proc.stderr.close()
    assert proc.wait(timeout=120) == 0
    assert "Traceback" not in err and "Exception ignored" not in err, err
