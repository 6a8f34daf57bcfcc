"""Cold start of the commands, as a ratio to ``python -c "import numpy"`` in the same run.

A command-line tool that prints a table should start in well under half a second; the
measure here is machine-independent because each command's wall time (a fresh interpreter,
median of ``repeats``) is divided by that of a NumPy import measured interleaved with it.

Commands measured (:data:`COMMANDS`): ``hover-design gains`` (target <= 3x a NumPy import:
:data:`TARGET_RATIO`) and ``hover-sim run proportional --duration 1`` (reported).  Used by
:mod:`sim.studies.bench` (``python -m sim.studies.bench --startup-only`` runs this part alone).
"""

from __future__ import annotations

import os
import statistics
import subprocess
import sys
import tempfile
import time

__all__ = ["COMMANDS", "TARGET_RATIO", "cold_starts"]

#: ``(label, argv after the interpreter)``; ``{out}`` is replaced by a temporary folder.
COMMANDS = (
    ("import numpy", ["-c", "import numpy"]),
    ("hover-design gains", ["-m", "design", "gains"]),
    ("hover-sim run proportional --duration 1",
     ["-m", "sim", "run", "proportional", "--duration", "1", "--no-figures", "--out", "{out}"]),
)
#: Target of ``hover-design gains`` over the NumPy import (reported, never asserted).
TARGET_RATIO = {"hover-design gains": 3.0}


def _root() -> str:
    return os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def cold_starts(*, repeats: int = 5) -> dict:
    """Median wall time of each command in a fresh interpreter, and its ratio to NumPy's.

    Parameters
    ----------
    repeats : int, keyword-only
        Runs per command (interleaved across commands, so a burst of load hits all).

    Returns
    -------
    dict
        ``{"repeats", "commands": {label: {"median_s", "times_s", "ratio_vs_numpy"}},
        "targets"}``.

    Raises
    ------
    RuntimeError
        A command exits non-zero (its stderr's last line is in the message).
    """
    if repeats < 1:
        raise ValueError(f"repeats: must be >= 1, got {repeats}")
    times: dict[str, list[float]] = {label: [] for label, _ in COMMANDS}
    env = dict(os.environ, PYTHONDONTWRITEBYTECODE="0")
    with tempfile.TemporaryDirectory() as tmp:
        for i in range(repeats + 1):            # the first pass warms the disk cache only
            for label, argv in COMMANDS:
                args = [a.replace("{out}", os.path.join(tmp, f"run{i}")) for a in argv]
                t0 = time.perf_counter()
                p = subprocess.run([sys.executable, *args], cwd=_root(), env=env,
                                   capture_output=True, text=True)
                sec = time.perf_counter() - t0
                if p.returncode != 0:
                    last = (p.stderr.strip().splitlines() or ["(no output)"])[-1]
                    raise RuntimeError(f"{label}: exit {p.returncode}: {last}")
                if i:
                    times[label].append(sec)
    base = statistics.median(times["import numpy"])
    out = {label: {"median_s": statistics.median(v), "times_s": v,
                   "ratio_vs_numpy": statistics.median(v) / base}
           for label, v in times.items()}
    return {"repeats": repeats, "commands": out, "targets": dict(TARGET_RATIO)}
