"""Mutation testing of one module (or of the modules a change touched), with mutmut 3.

A developer's tool, not part of CI (``pip install -e '.[mutation]'`` installs mutmut)::

    .venv/bin/python tests/mutation.py design/designs/lqr.py      # one module
    .venv/bin/python tests/mutation.py --diff main                # the .py files changed vs main
    .venv/bin/python tests/mutation.py sim/output/metrics.py --tests tests/test_sim_metrics.py
    .venv/bin/python tests/mutation.py sim/output/metrics.py --list      # the tests it would select
    .venv/bin/python tests/mutation.py design/robust.py --functions check_region lmi_matrices
    .venv/bin/python tests/mutation.py sim/output/metrics.py --show MUTANT_NAME  # one diff

For each module it copies the git-tracked files into a scratch directory
(``/tmp/hover-mutation/<module>``, never the work tree), writes a ``setup.cfg`` ``[mutmut]``
section that mutates only that file and runs only its related tests (``-m "not slow"``), runs
``mutmut run`` with one worker by default (the machine is shared: run one module at a time),
then prints and writes (``summary.json`` in the scratch directory) the counts: generated,
killed, survived, no tests, timeout, and the names of the survivors, whose diffs go to
``survivors.diff`` there (``--show NAME`` prints one mutant's diff).

The related tests are :data:`RELATED` (module -> test files, by topic) for the modules it
lists, else every test file that imports the module (``import a.b`` / ``from a.b import x`` /
``from a import b``); ``--tests`` overrides both.  mutmut then runs, for each mutant, only
those of the selected tests that call the mutated function (its stats phase records which).
Each mutant is bounded by mutmut's own CPU-time limit (``--timeout-multiplier`` times the
tests' clean duration, plus a constant); ``--max-children`` is the number of parallel workers.
"""

from __future__ import annotations

import argparse
import ast
import fnmatch
import json
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PACKAGES = ("derive", "design", "generated", "sim")

#: module path -> test files that exercise it (besides those that import it by name).
RELATED: dict[str, tuple[str, ...]] = {
    "design/designs/lqr.py": ("tests/test_oracles_design.py", "tests/test_rig.py"),
    "design/robust.py": ("tests/test_oracles_robust.py", "tests/test_robust.py"),
    "derive/robust_adaptation.py": ("tests/test_oracles_adaptation.py",
                                    "tests/test_robust_adaptation.py"),
    "generated/robust_adaptation.py": ("tests/test_oracles_adaptation.py",
                                       "tests/test_robust_adaptation.py"),
    "sim/engine/batch.py": ("tests/test_oracles_sim.py", "tests/test_batch.py"),
    "sim/plants/rig.py": ("tests/test_oracles_rig.py", "tests/test_rig.py",
                          "tests/test_saturation.py"),
    "sim/output/metrics.py": ("tests/test_oracles_sim.py", "tests/test_sim_metrics.py",
                       "tests/test_pin_metrics.py"),
    "design/parameters.py": ("tests/test_oracles_parameters.py", "tests/test_parameters.py",
                             "tests/test_pin_schema.py"),
    "design/schema.py": ("tests/test_oracles_parameters.py", "tests/test_parameters.py",
                         "tests/test_pin_schema.py"),
    "design/identify/intervals.py": ("tests/test_oracles_identify.py", "tests/test_identify.py"),
    "design/identify/results.py": ("tests/test_oracles_identify.py", "tests/test_identify.py"),
}


def dotted(path: str) -> str:
    """``design/designs/lqr.py`` -> ``design.designs.lqr``."""
    p = Path(path).with_suffix("")
    parts = list(p.parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


def importers(module: str) -> list[str]:
    """Test files (relative paths) that import ``module`` by name."""
    parent, _, leaf = module.rpartition(".")
    found = []
    for f in sorted((ROOT / "tests").glob("test_*.py")):
        try:
            tree = ast.parse(f.read_text())
        except SyntaxError:
            continue
        for node in ast.walk(tree):
            if isinstance(node, ast.Import):
                hit = any(a.name == module or a.name.startswith(module + ".")
                          for a in node.names)
            elif isinstance(node, ast.ImportFrom) and node.module:
                hit = (node.module == module or node.module.startswith(module + ".")
                       or (node.module == parent and any(a.name == leaf for a in node.names)))
            else:
                continue
            if hit:
                found.append(str(f.relative_to(ROOT)))
                break
    return found


def related_tests(path: str) -> list[str]:
    tests = list(RELATED[path]) if path in RELATED else importers(dotted(path))
    return [t for t in dict.fromkeys(tests) if (ROOT / t).exists()]


def changed_files(rev: str) -> list[str]:
    out = subprocess.run(["git", "diff", "--name-only", rev, "--", *PACKAGES], cwd=ROOT,
                         check=True, capture_output=True, text=True).stdout.split()
    return [f for f in out if f.endswith(".py") and (ROOT / f).exists()]


def _cfg_list(items) -> str:
    return "\n" + "\n".join(f"    {i}" for i in items)


def prepare(path: str, tests: list[str], work: Path, timeout_multiplier: float) -> None:
    """A fresh scratch copy of the tracked and untracked (not ignored) files, with a
    ``[mutmut]`` section for ``path``."""
    if work.exists():
        shutil.rmtree(work)
    work.mkdir(parents=True)
    files = subprocess.run(["git", "ls-files", "--cached", "--others", "--exclude-standard"],
                           cwd=ROOT, check=True, capture_output=True,
                           text=True).stdout.split("\n")
    for f in filter(None, files):
        src = ROOT / f
        if src.is_file():
            dst = work / f
            dst.parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(src, dst)
    # pyproject's [tool.mutmut] would win over setup.cfg: the copy has none.
    (work / "setup.cfg").write_text(
        "[mutmut]\n"
        f"source_paths ={_cfg_list(PACKAGES)}\n"
        f"only_mutate ={_cfg_list([path])}\n"
        f"pytest_add_cli_args_test_selection ={_cfg_list(tests)}\n"
        f"pytest_add_cli_args ={_cfg_list(['-m', 'not slow', '-p', 'no:cacheprovider', '-n', '0', '-x'])}\n"
        f"timeout_multiplier = {timeout_multiplier}\n"
        "timeout_constant = 5.0\n")


def results(work: Path) -> dict[str, str]:
    out = subprocess.run([sys.executable, "-m", "mutmut", "results", "--all", "true"], cwd=work,
                         capture_output=True, text=True).stdout
    status = {}
    for line in out.splitlines():
        m = re.match(r"\s+(\S+): (.+)$", line)
        if m:
            status[m.group(1)] = m.group(2).strip()
    return status


def mutant_patterns(path: str, functions) -> list[str]:
    """mutmut's names of the mutants of ``functions`` (``f`` or ``Class.method``)."""
    out = []
    for f in functions or ():
        cls, _, meth = f.rpartition(".")
        out.append(f"{dotted(path)}.x\u01c1{cls}\u01c1{meth}__mutmut_*" if cls
                   else f"{dotted(path)}.x_{f}__mutmut_*")
    return out


def summarize(path: str, status: dict[str, str]) -> dict:
    counts: dict[str, int] = {}
    for s in status.values():
        counts[s] = counts.get(s, 0) + 1
    survivors = sorted(k for k, s in status.items() if s in ("survived", "no tests"))
    killed = counts.get("killed", 0) + counts.get("timeout", 0) + counts.get("segfault", 0)
    total = len(status)
    return {"module": path, "generated": total, "killed": killed, "counts": counts,
            "survivors": survivors, "score": round(100.0 * killed / total, 1) if total else None}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("modules", nargs="*", help="module files, e.g. sim/output/metrics.py")
    ap.add_argument("--diff", metavar="REV", help="mutate the package .py files changed vs REV")
    ap.add_argument("--tests", nargs="+", help="test files to run instead of the related ones")
    ap.add_argument("--functions", nargs="+", metavar="NAME",
                    help="mutate only these functions (or Class.method) of the module")
    ap.add_argument("--list", action="store_true", help="print the selected tests and stop")
    ap.add_argument("--show", metavar="MUTANT", help="print one mutant's diff (after a run)")
    ap.add_argument("--max-children", type=int, default=1, help="parallel workers (default 1)")
    ap.add_argument("--timeout-multiplier", type=float, default=5.0)
    ap.add_argument("--workdir", default="/tmp/hover-mutation")
    args = ap.parse_args(argv)

    modules = list(args.modules) + (changed_files(args.diff) if args.diff else [])
    if not modules:
        print("mutation.py: name a module (e.g. sim/output/metrics.py) or --diff REV",
              file=sys.stderr)
        return 2
    for path in modules:
        if not (ROOT / path).is_file() or Path(path).parts[0] not in PACKAGES:
            print(f"mutation.py: {path} is not a module of {', '.join(PACKAGES)}",
                  file=sys.stderr)
            return 2
    summaries = []
    for path in modules:
        work = Path(args.workdir) / dotted(path)
        if args.show:
            subprocess.run([sys.executable, "-m", "mutmut", "show", args.show], cwd=work)
            continue
        tests = args.tests or related_tests(path)
        if args.list or not tests:
            print(f"{path}: {' '.join(tests) or 'no related tests'}")
            continue
        prepare(path, tests, work, args.timeout_multiplier)
        print(f"== {path}: {len(tests)} test files, scratch {work}", flush=True)
        env = dict(os.environ, PYTHONDONTWRITEBYTECODE="1")
        names = mutant_patterns(path, args.functions)
        run = subprocess.run([sys.executable, "-m", "mutmut", "run", "--max-children",
                              str(args.max_children), *names], cwd=work, env=env)
        if run.returncode != 0:
            print(f"mutation.py: mutmut run failed on {path} (exit {run.returncode}): the "
                  f"selected tests must pass unmutated; see the output above", file=sys.stderr)
            return 1
        status = results(work)
        if names:
            status = {k: v for k, v in status.items()
                      if any(fnmatch.fnmatch(k, n) for n in names)}
        summary = summarize(path, status)
        summary["functions"] = args.functions or "all"
        (work / "summary.json").write_text(json.dumps(summary, indent=1))
        summaries.append(summary)
        print(f"{path}: generated {summary['generated']}, killed {summary['killed']}, "
              f"{summary['counts']}, score {summary['score']} %")
        with open(work / "survivors.diff", "w") as fh:
            for s in summary["survivors"]:
                print(f"    survivor {s}")
                fh.write(subprocess.run([sys.executable, "-m", "mutmut", "show", s], cwd=work,
                                        capture_output=True, text=True).stdout)
        print(f"    diffs of the survivors: {work / 'survivors.diff'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
