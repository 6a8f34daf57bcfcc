"""Benchmark of ``hover-sim paper`` (not collected by pytest: run ``python tests/bench_paper.py``).

Prints the measured times, the targets and the ratio measured / target (< 1 is within target):

* ``paper (cold, with figures)``: a fresh ``python -m sim paper`` (interpreter start, imports,
  CasADi construction, all simulations, metrics, 34 figures, trajectories, report), target 15 s;
* ``simulations (cold)``: the six SCENARIOS in a fresh interpreter, CasADi construction
  included, no figures, target 2 s; ``simulations (warm)``: the same again in that process
  (closed loops cached), target 2 s;
* the per-part CPU times that the paper run itself records (``report.md`` timing line).

Options: ``--repeat N`` (best of N, default 1), ``--keep DIR`` (keep the paper output there).
Timings depend on the machine and its load; the script only reports, it never fails.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
TARGETS = {"paper (cold, with figures)": 15.0, "simulations (cold)": 2.0,
           "simulations (warm)": 2.0}

_SIMS = r"""
import json, time
t0 = time.perf_counter()
from design.parameters import load_parameters
from sim.studies.scenarios import SCENARIOS, run_scenario
p = load_parameters()
t_import = time.perf_counter() - t0
per = {}
t1 = time.perf_counter()
for name in SCENARIOS:
    s = time.perf_counter(); run_scenario(name, p); per[name] = time.perf_counter() - s
cold = time.perf_counter() - t1
t2 = time.perf_counter()
for name in SCENARIOS:
    run_scenario(name, p)
warm = time.perf_counter() - t2
print(json.dumps({"import": t_import, "cold": cold, "warm": warm, "per_scenario_cold": per}))
"""


def _env():
    env = dict(os.environ)
    env["PYTHONPATH"] = str(ROOT) + os.pathsep + env.get("PYTHONPATH", "")
    return env


def bench_paper(out: Path) -> tuple[float, dict]:
    t0 = time.perf_counter()
    p = subprocess.run([sys.executable, "-m", "sim", "paper", "--out", str(out), "--quiet"],
                       cwd=ROOT, env=_env(), capture_output=True, text=True)
    wall = time.perf_counter() - t0
    if p.returncode not in (0, 3):
        raise SystemExit(f"paper run failed ({p.returncode}):\n{p.stderr}")
    timing = ""
    for line in (out / "report.md").read_text().splitlines():
        if line.startswith("- **Timing**"):
            timing = line.split(":", 1)[1].strip()
    return wall, {"report timing": timing, "exit": p.returncode}


def bench_sims() -> dict:
    p = subprocess.run([sys.executable, "-c", _SIMS], cwd=ROOT, env=_env(),
                       capture_output=True, text=True)
    if p.returncode != 0:
        raise SystemExit(f"simulation benchmark failed:\n{p.stderr}")
    return json.loads(p.stdout.strip().splitlines()[-1])


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=1, help="best of N runs (default 1)")
    ap.add_argument("--keep", metavar="DIR", help="write the paper output to DIR and keep it")
    args = ap.parse_args(argv)
    best: dict[str, float] = {}
    extra: dict = {}
    for _ in range(max(1, args.repeat)):
        with tempfile.TemporaryDirectory() as tmp:
            out = Path(args.keep) if args.keep else Path(tmp) / "paper"
            wall, info = bench_paper(out)
        sims = bench_sims()
        for key, val in (("paper (cold, with figures)", wall),
                         ("simulations (cold)", sims["cold"]),
                         ("simulations (warm)", sims["warm"])):
            best[key] = min(best.get(key, float("inf")), val)
        extra = {"paper": info, "sims": sims}
    print(f"{'benchmark':<30} {'measured':>9} {'target':>8} {'ratio':>7}")
    for key, target in TARGETS.items():
        print(f"{key:<30} {best[key]:8.2f}s {target:7.1f}s {best[key] / target:7.2f}")
    print(f"\npaper run's own timing line: {extra['paper']['report timing']}")
    print(f"imports before the simulations: {extra['sims']['import']:.2f} s")
    print("cold time per scenario (s): " + ", ".join(
        f"{k} {v:.2f}" for k, v in extra["sims"]["per_scenario_cold"].items()))
    print(f"cpu count: {os.cpu_count()}, load average: "
          f"{', '.join(f'{x:.2f}' for x in os.getloadavg())}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
