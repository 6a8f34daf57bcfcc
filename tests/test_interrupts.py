"""Ctrl-C and SIGTERM during a long command: one line, exit 130 / 143, the output untouched.

Each test starts a real ``python -m sim ...`` child in its own session, waits until it is
computing, sends the signal to the whole process group (as a terminal's Ctrl-C does, so the
worker processes get it too) and checks the exit code, that stderr has one interrupt line and
no traceback, that the output folder holds exactly what the earlier run left there and that
no staging folder is left beside it.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def _earlier_run(out: Path) -> dict:
    out.mkdir(parents=True)
    (out / "metrics.json").write_text('{"earlier": true}\n')
    (out / "keep.txt").write_text("not ours\n")
    return {p.name: p.read_text() for p in out.iterdir()}


def _interrupt(argv, sig, *, wait_for: str | None, after_s: float, timeout_s: float = 90):
    proc = subprocess.Popen([sys.executable, "-m", "sim", *argv], cwd=ROOT,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=True)
    t0 = time.monotonic()
    seen = []
    if wait_for is not None:
        while time.monotonic() - t0 < timeout_s:
            line = proc.stderr.readline()
            if not line:
                break
            seen.append(line)
            if wait_for in line:
                break
    time.sleep(after_s)
    assert proc.poll() is None, "the command ended before it could be interrupted"
    os.killpg(proc.pid, sig)
    out, err = proc.communicate(timeout=timeout_s)
    return proc.returncode, "".join(seen) + err


def _check(out: Path, before: dict, code: int, err: str, want_code: int, name: str):
    assert code == want_code, err
    assert "Traceback" not in err, err
    lines = [ln for ln in err.splitlines() if "interrupted" in ln]
    assert len(lines) == 1 and lines[0].startswith(f"hover-sim: interrupted ({name})"), err
    assert "left as it was" in lines[0], lines[0]
    assert {p.name: p.read_text() for p in out.iterdir()} == before
    assert not [p for p in out.parent.iterdir() if ".partial-" in p.name or ".old-" in p.name]


@pytest.mark.parametrize("sig, code, name", [(signal.SIGINT, 130, "SIGINT"),
                                             (signal.SIGTERM, 143, "SIGTERM")])
def test_paper_interrupted_leaves_the_earlier_output(tmp_path, sig, code, name):
    out = tmp_path / "out"
    before = _earlier_run(out)
    got, err = _interrupt(["paper", "--out", str(out)], sig, wait_for="[2/", after_s=0.3)
    _check(out, before, got, err, code, name)


@pytest.mark.slow
def test_montecarlo_with_workers_interrupted(tmp_path):
    out = tmp_path / "mc"
    before = _earlier_run(out)
    got, err = _interrupt(["montecarlo", "mrac_fsf", "--n", "400", "--workers", "2",
                           "--no-figures", "--out", str(out)], signal.SIGINT, wait_for=None,
                          after_s=6.0)
    _check(out, before, got, err, 130, "SIGINT")


def test_failed_run_leaves_no_folder(tmp_path):
    out = tmp_path / "a" / "b"
    p = subprocess.run([sys.executable, "-m", "sim", "run", "mrac_fsf", "--duration", "1e-4",
                        "--out", str(out)], cwd=ROOT, capture_output=True, text=True)
    assert p.returncode == 2 and p.stderr.count("\n") == 1
    assert not (tmp_path / "a").exists()


def test_unwritable_out_is_refused_before_computing(tmp_path):
    f = tmp_path / "file"
    f.write_text("x")
    p = subprocess.run([sys.executable, "-m", "sim", "paper", "--out", str(f / "sub")],
                       cwd=ROOT, capture_output=True, text=True, timeout=60)
    assert p.returncode == 2
    assert p.stderr.startswith("hover-sim: --out:") and p.stderr.count("\n") == 1
