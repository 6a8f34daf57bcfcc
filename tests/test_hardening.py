"""Bad input gets one line and exit 2, never a traceback (issue 8 item 1)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from sim.commands import hover_design as dcli
from sim.commands import hover_sim as scli

ROOT = Path(__file__).resolve().parent.parent


def _one_line_exit_2(capsys, main, argv, *, expect: str):
    code = main(argv)
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2, (argv, err)
    assert len(err) == 1 and "Traceback" not in err[0] and "internal error" not in err[0], err
    assert expect in err[0], err[0]


@pytest.mark.parametrize("content, expect", [
    (b"\xef\xbb\xbf[plant]\ninertia = [0.05, 0.05, 0.1]\n", "byte-order mark"),
    (b"\xff\xfe\x00junk", "not UTF-8"),
    (("a = " + "[" * 5000 + "]" * 5000 + "\n").encode(), "nested too deeply"),
    (b"[plant\ninertia = 1", "not valid TOML"),
    (b"x" * 1_000_001, "more than a parameter file can be"),
])
def test_unreadable_parameter_files_give_one_line(tmp_path, capsys, content, expect):
    f = tmp_path / "bad.toml"
    f.write_bytes(content)
    assert f.read_bytes() == content
    for main, argv in ((dcli.main, ["gains", "--config", str(f)]),
                       (scli.main, ["run", "mrac_fsf", "--config", str(f), "--no-figures",
                                    "--duration", "0.01", "--out", str(tmp_path / "o")])):
        _one_line_exit_2(capsys, main, argv, expect=expect)


@pytest.mark.parametrize("path, expect", [("/dev/zero", "not a regular file"),
                                          ("/dev/urandom", "not a regular file")])
def test_device_files_are_refused_before_reading(capsys, path, expect):
    if not Path(path).exists():
        pytest.skip(f"{path} does not exist here")
    _one_line_exit_2(capsys, dcli.main, ["gains", "--config", path], expect=expect)


def test_unreadable_file_is_named(tmp_path, capsys):
    import os

    f = tmp_path / "secret.toml"
    f.write_text("[plant]\n")
    f.chmod(0)
    if os.access(f, os.R_OK):        # root reads everything
        pytest.skip("running as a user who can read a mode-000 file")
    _one_line_exit_2(capsys, dcli.main, ["gains", "--config", str(f)], expect="permission")


@pytest.mark.parametrize("duration, expect", [("1e9", "more than a run records"),
                                              ("0.0005", "at least two control periods")])
def test_durations_that_cannot_run_are_refused_before_allocating(tmp_path, capsys, duration,
                                                                  expect):
    _one_line_exit_2(capsys, scli.main, ["run", "mrac_fsf", "--duration", duration,
                                         "--no-figures", "--out", str(tmp_path)],
                     expect="duration: ")
    _one_line_exit_2(capsys, scli.main, ["run", "mrac_fsf", "--duration", duration,
                                         "--no-figures", "--out", str(tmp_path)], expect=expect)


def test_unknown_scenario_names_the_known_ones(capsys):
    _one_line_exit_2(capsys, scli.main, ["run", "nosuch"], expect="known: proportional")


def test_closed_pipe_is_quiet():
    res = subprocess.run(f"{sys.executable} -m sim list | head -1", shell=True, cwd=ROOT,
                         capture_output=True, text=True)
    assert res.stdout.startswith("proportional")
    assert res.stderr == "", res.stderr


def _failing_design(params):
    raise ZeroDivisionError("float division by zero")


def test_design_arithmetic_failure_names_the_section(monkeypatch):
    """An arithmetic failure inside a design becomes a ConfigError naming its keys."""
    from design.designs import design_for
    from design.designs import mrac_of as mod
    from design.parameters import ConfigError, load_parameters

    monkeypatch.setattr(mod, "design", _failing_design)
    with pytest.raises(ConfigError) as info:
        design_for("mrac_of", load_parameters())
    (line,) = info.value.problems
    assert line.startswith("mrac_of: the design cannot be computed from mrac_of.")
    assert "simulation.rate_hz = 2000.0" in line and "float division by zero" in line


def test_paper_run_records_a_failed_scenario_and_writes_the_rest(tmp_path, capsys,
                                                                   monkeypatch):
    """`hover-sim paper`: a scenario whose design fails is reported; the others are written."""
    import json

    from design.designs import mrac_of as mod

    monkeypatch.setattr(mod, "design", _failing_design)
    out = tmp_path / "paper"
    code = scli.main(["paper", "--set", "simulation.duration_s=2", "--no-figures", "--quiet",
                      "--out", str(out)])
    err = capsys.readouterr().err
    assert code == 2
    assert "Traceback" not in err
    failed_lines = [ln for ln in err.splitlines() if "not run" in ln]
    assert {ln.split(":")[1].strip() for ln in failed_lines} == {"mrac_of", "mrac_of_authors"}
    doc = json.loads((out / "metrics.json").read_text())
    assert set(doc["failed"]) == {"mrac_of", "mrac_of_authors"}
    assert "mrac_of" not in doc["scenarios"]
    assert {"proportional", "istr_linear", "mrac_fsf", "mrac_dr"} <= set(doc["scenarios"])
    report = (out / "report.md").read_text()
    assert "**Failed**: mrac_of: the design cannot be computed" in report
    assert not (out / "mrac_of" / "trajectory.npz").exists()
    assert (out / "mrac_fsf" / "trajectory.npz").exists()
