"""The commands start without the heavy libraries they do not need (issue: a fast start).

``hover-design gains`` prints a table: it must not import python-control, SciPy, cvxpy or
matplotlib (the LQR gain comes from the NumPy Riccati solver).  The check reads
``python -X importtime`` of a fresh interpreter, so it sees every module loaded.
"""

import os
import subprocess
import sys

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
HEAVY = ("control", "scipy", "cvxpy", "matplotlib", "sympy", "dask")


def _top_modules(argv):
    p = subprocess.run([sys.executable, "-X", "importtime", *argv], cwd=ROOT,
                       capture_output=True, text=True)
    assert p.returncode == 0, p.stderr[-500:]
    mods = set()
    for line in p.stderr.splitlines():
        if line.startswith("import time:") and "|" in line:
            mods.add(line.rsplit("|", 1)[1].strip().split(".")[0])
    return mods, p.stdout


def test_gains_imports_no_heavy_library():
    mods, out = _top_modules(["-m", "design", "gains"])
    assert "lqr" in out and "mrac_fsf" in out          # it did print every design
    assert not mods & set(HEAVY), sorted(mods & set(HEAVY))


def test_gains_variant_lqr_imports_no_heavy_library():
    mods, out = _top_modules(["-m", "design", "gains", "--variant", "lqr"])
    assert "K" in out
    assert not mods & set(HEAVY), sorted(mods & set(HEAVY))


@pytest.mark.slow
def test_cold_start_record():
    from sim.studies.startup import COMMANDS, cold_starts

    rec = cold_starts(repeats=1)
    assert set(rec["commands"]) == {label for label, _ in COMMANDS}
    base = rec["commands"]["import numpy"]["median_s"]
    for v in rec["commands"].values():
        assert v["ratio_vs_numpy"] == pytest.approx(v["median_s"] / base)
    assert rec["commands"]["import numpy"]["ratio_vs_numpy"] == 1.0
