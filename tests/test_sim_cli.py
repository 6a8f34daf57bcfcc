"""Tests of the ``hover-sim`` command line (sim.commands.hover_sim) and the paper run (sim.studies.paper).

Through ``main(argv)``: ``--help``, ``run`` (JSON on stdout, NPZ/CSV/PNG on disk), bad
configuration (exit 2, one line per problem), divergence (exit 3, one line), ``paper`` on a
short run (metrics.json, report.md, figures).  The import hygiene (no SymPy behind ``import
sim`` and ``hover-sim --help``) is checked in fresh subprocesses.  The full 60 s paper run is
``@pytest.mark.slow``.
"""

from __future__ import annotations

import json
import math
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from sim.commands import hover_sim as cli
from sim.output.evaluate import METRIC_FAMILIES, METRIC_NAMES
from sim.output.report import CLAIMS, NOT_MEASURABLE, SUPPLEMENTARY_SCENARIOS, VERDICTS, assess_all
from sim.output.results import read_metrics
from sim.studies.scenarios import SCENARIOS

ROOT = Path(__file__).resolve().parents[1]


def _run_py(code: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True,
                          text=True, timeout=120)


# --------------------------------------------------------------------------------------------
# parser
# --------------------------------------------------------------------------------------------

@pytest.mark.parametrize("argv", [["--help"], ["run", "--help"], ["paper", "--help"],
                                  ["list", "--help"]])
def test_help_returns_zero(argv, capsys):
    assert cli.main(argv) == 0
    assert "usage: hover-sim" in capsys.readouterr().out


def test_scenario_ids_match_the_registry():
    assert tuple(SCENARIOS) == cli.SCENARIO_IDS


@pytest.mark.parametrize("argv", [["run"], ["frobnicate"],
                                  ["run", "mrac_fsf", "--duration", "-1"],
                                  ["run", "mrac_fsf", "--duration", "abc"],
                                  ["run", "mrac_fsf", "--plant", "wobbly"]])
def test_usage_errors_exit_2_without_traceback(argv, capsys):
    assert cli.main(argv) == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err and "error:" in err


def test_unknown_scenario_exits_2_naming_the_known_ones(capsys):
    # scenario ids come from the parameter set (--config may add some): checked after loading
    # it, reported like a configuration problem (one line, no traceback)
    assert cli.main(["run", "nope"]) == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err and len(err.splitlines()) == 1
    assert "unknown scenario 'nope'" in err and all(name in err for name in SCENARIOS)


def test_list(capsys):
    assert cli.main(["list"]) == 0
    out = capsys.readouterr().out
    for name in SCENARIOS:
        assert name in out


# --------------------------------------------------------------------------------------------
# run
# --------------------------------------------------------------------------------------------

def test_run_writes_json_npz_csv_png(tmp_path, capsys):
    out = tmp_path / "fsf"
    assert cli.main(["run", "mrac_fsf", "--duration", "2", "--out", str(out), "--csv"]) == 0
    doc = json.loads(capsys.readouterr().out)
    m = doc["scenarios"]["mrac_fsf"]
    assert set(m) == {"pitch", "roll", "yaw"}
    # only the families that apply to the full-state MRAC; "nan" = not measurable
    fsf = ("reference", "step_response", "tracking", "input", "inertia", "excitation")
    assert set(m["pitch"]) == {k for f in fsf for k in METRIC_FAMILIES[f]}
    assert m["pitch"]["switch_time_s"] == "nan"                 # no switch in 2 s
    assert m["pitch"]["inertia_estimate_initial"] == pytest.approx(0.04)
    assert m["pitch"]["inertia_true"] == pytest.approx(0.0552)
    assert json.loads((out / "metrics.json").read_text()) == doc
    npz = np.load(out / "trajectory.npz")
    assert npz["t"][-1] == pytest.approx(2.0) and npz["y"].shape == (npz["t"].size, 3)
    assert "est_inertia_hat" in npz.files and str(npz["scenario"]) == "mrac_fsf"
    header = (out / "trajectory.csv").read_text().splitlines()[0].split(",")
    assert header[0] == "t_s" and "pitch_y_deg" in header and "yaw_inertia_hat" in header
    csv = np.loadtxt(out / "trajectory.csv", delimiter=",", skiprows=1)
    assert csv[-1, 0] == pytest.approx(2.0)
    # the CSV is in degrees: the command column is +5 deg
    assert csv[0, header.index("pitch_u_c_deg")] == pytest.approx(5.0)
    pngs = sorted(p.name for p in out.glob("*.png"))
    assert pngs == ["fig16_pitch_yaw_tracking.png", "fig17_pitch_yaw_error.png",
                    "fig18_pitch_yaw_input.png", "fig19_pitch_yaw_inertia.png"]
    assert all((out / p).stat().st_size > 10_000 for p in pngs)


def test_run_linear_plant_override(tmp_path, capsys):
    assert cli.main(["run", "proportional", "--duration", "1", "--plant", "linear", "--out",
                     str(tmp_path), "--no-figures"]) == 0
    json.loads(capsys.readouterr().out)
    npz = np.load(tmp_path / "trajectory.npz")
    assert str(npz["plant"]) == "linear"
    assert not list(tmp_path.glob("*.png"))


def test_bad_config_exits_2_with_one_line_per_problem(tmp_path, capsys):
    cfg = tmp_path / "bad.toml"
    cfg.write_text("[mrac_fsf]\ngamma = [5.0, -1.0, 10.0]\n[simulation]\nrate_hz = 0\n"
                   "[istr]\nzeta = 2.0\nbogus = 1\n")
    assert cli.main(["run", "mrac_fsf", "--config", str(cfg), "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert "Traceback" not in "\n".join(err)
    assert "hover-sim: mrac_fsf.gamma[1]: must be > 0, got -1" in err
    assert any(line.startswith("hover-sim: simulation.rate_hz:") for line in err)
    assert any(line.startswith("hover-sim: istr.zeta:") for line in err)
    assert any(line.startswith("hover-sim: istr.bogus: unknown key") for line in err)
    assert len(err) == 4
    assert cli.main(["paper", "--config", str(tmp_path / "missing.toml"),
                     "--out", str(tmp_path)]) == 2
    assert "file not found" in capsys.readouterr().err


def test_duration_not_a_multiple_of_the_step_exits_2(tmp_path, capsys):
    assert cli.main(["run", "mrac_fsf", "--duration", "0.00033", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("hover-sim: duration:") and "Traceback" not in err


def test_divergence_exits_3_with_one_line(tmp_path, capsys):
    cfg = tmp_path / "tight.toml"
    cfg.write_text("[simulation]\nmax_angle_deg = 1.0\n")   # the 5 deg command exceeds it
    assert cli.main(["run", "mrac_fsf", "--config", str(cfg), "--duration", "3",
                     "--out", str(tmp_path / "o")]) == 3
    captured = capsys.readouterr()
    assert captured.out == ""
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1
    m = re.search(r"diverged at t = ([0-9.]+) s: signal '(\w+)' on axis (pitch|roll|yaw)", lines[0])
    assert m, lines[0]
    assert 0 < float(m.group(1)) < 3 and m.group(2) in ("phi", "theta", "psi")
    assert not (tmp_path / "o").exists() or not list((tmp_path / "o").glob("*.png"))


# --------------------------------------------------------------------------------------------
# import hygiene (fresh interpreters)
# --------------------------------------------------------------------------------------------

def test_import_sim_and_help_do_not_load_sympy():
    code = ("import sys, sim, sim.commands.hover_sim\n"
            "rc = sim.commands.hover_sim.main(['--help'])\n"
            "rc2 = sim.commands.hover_sim.main(['run', '--help'])\n"
            "bad = sorted(m for m in sys.modules if m.split('.')[0] in "
            "('sympy', 'derive', 'matplotlib', 'casadi'))\n"
            "print(rc, rc2, bad)\n")
    p = _run_py(code)
    assert p.returncode == 0, p.stderr
    assert p.stdout.strip().splitlines()[-1] == "0 0 []"


def test_python_m_sim_help():
    p = subprocess.run([sys.executable, "-m", "sim", "--help"], cwd=ROOT, capture_output=True,
                       text=True, timeout=60)
    assert p.returncode == 0 and "usage: hover-sim" in p.stdout


def test_run_does_not_load_sympy(tmp_path):
    code = ("import sys, sim.commands.hover_sim\n"
            f"rc = sim.commands.hover_sim.main(['run', 'proportional', '--duration', '0.5', '--no-figures', "
            f"'--out', {str(tmp_path)!r}])\n"
            "print('RC', rc, [m for m in sys.modules if m.split('.')[0] in ('sympy', "
            "'derive')])\n")
    p = _run_py(code)
    assert p.returncode == 0, p.stderr
    assert p.stdout.strip().splitlines()[-1] == "RC 0 []"


# --------------------------------------------------------------------------------------------
# paper
# --------------------------------------------------------------------------------------------

def _check_paper_outputs(out: Path, *, source: str):
    doc = json.loads((out / "metrics.json").read_text())
    from design.registry import PAPER_CONTROLLER_NAMES

    expected = {n for n, s in SCENARIOS.items()
                if (s.controller in PAPER_CONTROLLER_NAMES or s.beside) and s.paper_run}
    assert set(doc["scenarios"]) | set(doc["diverged"]) == expected
    for name, axes in doc["scenarios"].items():
        assert set(axes) == {"pitch", "roll", "yaw"}
        for vals in axes.values():
            assert set(vals) <= set(METRIC_NAMES)
            assert all(v in ("inf", "-inf", "nan") if isinstance(v, str) else math.isfinite(v)
                       for v in vals.values())
    for name in doc["scenarios"]:
        sup = SUPPLEMENTARY_SCENARIOS.get(name)
        drawn = [*(out / name).glob("fig*.png"), *(out / name).glob("supp_*.png")]
        assert bool(drawn) == (sup is None or sup.figures), name
        assert (out / name / "trajectory.npz").exists()
        assert not (out / name / "trajectory.csv").exists()      # CSV only with --csv
    report = (out / "report.md").read_text()
    assert "## Claims" in report and f"`{source}`" in report
    for c in CLAIMS:
        assert f"| {c.id} |" in report
    claims = json.loads((out / "claims.json").read_text())["claims"]
    assert [c["id"] for c in claims] == [c.id for c in CLAIMS]
    assert all(c["verdict"] in VERDICTS + (NOT_MEASURABLE,) for c in claims)
    # the claims re-judged from metrics.json get the verdicts of the run
    again = assess_all(read_metrics(out / "metrics.json")["scenarios"])
    assert [(a.claim.id, a.verdict) for a in again] == [(c["id"], c["verdict"]) for c in claims]
    return doc, claims


def test_paper_short_run(tmp_path, capsys):
    cfg = tmp_path / "short.toml"
    cfg.write_text("[simulation]\nduration_s = 12.0\n")
    out = tmp_path / "paper"
    assert cli.main(["paper", "--config", str(cfg), "--out", str(out)]) == 0
    captured = capsys.readouterr()
    progress = [ln for ln in captured.err.splitlines() if ln.startswith("[")]
    # SCENARIOS holds every scenario of paper.toml, the supplementary ones included; the paper
    # run is every scenario of the paper's controllers (Quanser's lqr runs with --plant rig)
    # but the long studies marked paper_run = false (the 600 s drift runs), and the scenarios
    # run beside one of them (mrac_cl beside mrac_fsf); Section V's first, then the others
    from design.registry import PAPER_CONTROLLER_NAMES

    assert set(SUPPLEMENTARY_SCENARIOS) <= set(SCENARIOS)
    ran = [n for n, s in SCENARIOS.items()
           if (s.controller in PAPER_CONTROLLER_NAMES or s.beside) and s.paper_run]
    ran = ([n for n in ran if not SCENARIOS[n].supplementary]
           + [n for n in ran if SCENARIOS[n].supplementary])
    assert "lqr" in SCENARIOS and "lqr" not in ran and "drift" not in ran
    assert "mrac_cl" in ran and "mrac_cl_rig" not in ran
    assert [ln.split()[1] for ln in progress] == ran
    assert all("elapsed" in ln for ln in progress)
    assert "report.md" in captured.out
    # every file written is named on stdout (the top files, then one line per folder)
    named = set()
    for line in captured.out.splitlines():
        if line.startswith("  ") and "/: " in line:
            folder, _, files = line.strip().partition("/: ")
            named |= {Path(folder) / f for f in files.split(", ")}
    named |= {out / n for n in ("report.md", "metrics.json", "claims.json")}
    assert named == {p for p in out.rglob("*") if p.is_file()}
    doc, claims = _check_paper_outputs(out, source=str(cfg))
    # 12 s: no full half period after a downward edge, no disturbance yet -> "nan" metrics
    pitch = doc["scenarios"]["mrac_dr"]["pitch"]
    assert pitch["switch_time_s"] == "nan" and pitch["recovery_time_s"] == "nan"
    assert pitch["rms_window_start_s"] == 0.0
    by_id = {c["id"]: c for c in claims}
    assert by_id["V-E.3"]["verdict"] == NOT_MEASURABLE
    assert by_id["V-A.2"]["verdict"] in VERDICTS       # +-10 deg is seen at the 10 s edge


@pytest.mark.slow
def test_paper_full_run(tmp_path):
    from design.parameters import load_parameters
    from sim.studies.paper import run_paper

    res = run_paper(load_parameters(), out=tmp_path, progress=None)
    assert not res.diverged
    doc, claims = _check_paper_outputs(tmp_path, source="paper.toml")
    # the docs' generated lists of the claims not reproduced are this run's
    import importlib.util
    import sys

    spec = importlib.util.spec_from_file_location("update_samples",
                                                  Path(__file__).parent.parent / "docs"
                                                  / "update_samples.py")
    us = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = us
    spec.loader.exec_module(us)
    expected = {c["id"] for c in claims if c["verdict"] != "reproduced"}
    for path in us.doc_files():
        if us.unreproduced_region(path) is not None:
            assert us.listed_claims(path) == expected, (
                f"{path}: run docs/update_samples.py --claims out/claims.json")
    assert all(c["verdict"] != NOT_MEASURABLE for c in claims), \
        [c["id"] for c in claims if c["verdict"] == NOT_MEASURABLE]
    prop = doc["scenarios"]["proportional"]
    for axis in ("pitch", "roll", "yaw"):
        assert prop[axis]["switch_time_s"] == pytest.approx(50.0)
        assert prop[axis]["max_error_deg"] == pytest.approx(10.0, abs=0.05)
        assert prop[axis]["min_error_deg"] == pytest.approx(-10.0, abs=0.05)
    dr = doc["scenarios"]["mrac_dr"]["pitch"]
    assert dr["disturbance_time_s"] == pytest.approx(30.0)
    assert dr["disturbance_true_final"] == pytest.approx(1.0)
    n_png = sum(len(list((tmp_path / s).glob("*.png"))) for s in doc["scenarios"])
    assert n_png >= 9 + 4 + 4 + 4 + 4 + 5


# --------------------------------------------------------------------------------------------
# error mapping: the simulator's own errors exit 2, anything else is an internal error
# --------------------------------------------------------------------------------------------

def test_internal_error_exits_1_not_usage(tmp_path, capsys, monkeypatch):
    import sim.studies.paper

    monkeypatch.delenv("HOVER_DEBUG", raising=False)

    def broken(*_a, **_k):
        raise ValueError("result: something internal")

    monkeypatch.setattr(sim.studies.paper, "run_one", broken)
    assert cli.main(["run", "proportional", "--out", str(tmp_path)]) == 1
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err
    assert err.startswith("hover-sim: internal error (ValueError: result: something internal)")
    monkeypatch.setenv("HOVER_DEBUG", "1")
    with pytest.raises(ValueError, match="something internal"):
        cli.main(["run", "proportional", "--out", str(tmp_path)])


def test_argument_errors_and_user_paths_exit_2(tmp_path, capsys, monkeypatch):
    import sim.studies.paper
    from sim._checks import ArgumentError, ArgumentTypeError, real

    with pytest.raises(ArgumentError, match="^x: must be > 0") as info:
        real("x", -1.0, positive=True)
    assert isinstance(info.value, ValueError)
    with pytest.raises(ArgumentTypeError, match="^x: expected a real number") as info:
        real("x", "1")
    assert isinstance(info.value, TypeError)

    def bad_argument(*_a, **_k):
        raise ArgumentError("duration: too short")

    monkeypatch.setattr(sim.studies.paper, "run_one", bad_argument)
    assert cli.main(["run", "proportional", "--out", str(tmp_path)]) == 2
    assert capsys.readouterr().err == "hover-sim: duration: too short\n"
    monkeypatch.undo()

    blocker = tmp_path / "file"
    blocker.write_text("not a directory")
    assert cli.main(["run", "proportional", "--duration", "0.5", "--no-figures",
                     "--out", str(blocker / "sub")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and str(blocker) in err and "Traceback" not in err
