"""Bad input gets one line and exit 2, never a traceback (issue 8 item 1)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from design import cli as dcli
from sim import cli as scli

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
