"""Outputs a user can keep (issue 8 item 2): the size of a paper run, no partial or stale files
after a divergence or a failure, ``--out`` checked before anything is simulated, and ``run``
kept apart from the figures of a ``paper`` run."""

from __future__ import annotations

import json
import os
import zipfile
from pathlib import Path

import numpy as np
import pytest

from sim.commands import hover_sim as cli
from sim.studies import paper as P
from sim.output import trajectory_files as TF

#: The issue's budget for a default 60 s ``hover-sim paper`` run.
BUDGET_60S = 20e6
DIVERGE = ["--set", "simulation.max_angle_deg=0.001"]


def _files(root: Path):
    return sorted(p.relative_to(root).as_posix() for p in root.rglob("*") if p.is_file())


def _no_temporaries(root: Path):
    left = [p for p in root.rglob("*") if ".tmp" in p.name or p.name.startswith(".hover-")]
    assert not left, left


@pytest.fixture(scope="module")
def short_paper(tmp_path_factory):
    root = tmp_path_factory.mktemp("short")
    cfg = root / "short.toml"
    cfg.write_text("[simulation]\nduration_s = 12.0\n")
    out = root / "paper"
    code = cli.main(["paper", "--config", str(cfg), "--out", str(out), "--quiet"])
    return code, out


def test_short_paper_run_stays_within_the_budget(short_paper):
    code, out = short_paper
    assert code == 0
    _no_temporaries(out)
    npz = sorted(out.glob("*/trajectory.npz"))
    assert npz and not list(out.rglob("*.csv"))                    # CSV only with --csv
    # the trajectories scale with the duration: 12 s of the 60 s budget, leaving a quarter of
    # it to the figures
    traj = sum(p.stat().st_size for p in npz)
    assert traj <= BUDGET_60S * 12.0 / 60.0 * 0.75, traj
    pngs = list(out.rglob("*.png"))
    assert pngs and all(p.stat().st_size < 400_000 for p in pngs)
    total = sum(p.stat().st_size for p in out.rglob("*") if p.is_file())
    png = sum(p.stat().st_size for p in pngs)
    assert png + traj * 60.0 / 12.0 <= BUDGET_60S, (png, traj, total)
    for p in npz:
        with zipfile.ZipFile(p) as z:
            assert {i.compress_type for i in z.infolist()} == {zipfile.ZIP_DEFLATED}
        r = TF.read_trajectory(p)
        assert r.t[-1] == pytest.approx(12.0)
        # at most NPZ_RATE_HZ rows per second, except the last sample (always kept)
        assert np.all(np.diff(r.t[:-1]) >= 1.0 / TF.NPZ_RATE_HZ - 1e-9)
    report = (out / "report.md").read_text()
    assert f"{TF.NPZ_RATE_HZ:g} Hz, compressed" in report


def test_full_rate_and_csv_flags(tmp_path, capsys):
    out = tmp_path / "r"
    assert cli.main(["run", "proportional", "--duration", "1", "--no-figures", "--out",
                     str(out), "--full-rate", "--csv"]) == 0
    assert _files(out) == ["metrics.json", "trajectory.csv", "trajectory.npz"]
    r = TF.read_trajectory(out / "trajectory.npz")
    assert np.allclose(np.diff(r.t), r.dt_plant)                   # every plant step
    assert cli.main(["run", "proportional", "--duration", "1", "--no-figures", "--out",
                     str(out)]) == 0
    assert _files(out) == ["metrics.json", "trajectory.npz"]       # the old CSV is gone
    r2 = TF.read_trajectory(out / "trajectory.npz")
    assert r2.t.size < r.t.size
    for argv in (["run", "--help"], ["paper", "--help"]):
        with pytest.raises(SystemExit):
            cli.build_parser().parse_args(argv)
        text = capsys.readouterr().out
        assert "--full-rate" in text and "--csv" in text
        assert f"{TF.NPZ_RATE_HZ:g} Hz" in text


def test_run_divergence_removes_the_earlier_results(tmp_path, capsys):
    out = tmp_path / "fsf"
    (out).mkdir()
    (out / "notes.txt").write_text("mine")                          # not ours: kept
    assert cli.main(["run", "mrac_fsf", "--duration", "1", "--out", str(out)]) == 0
    assert "metrics.json" in _files(out) and list(out.glob("fig*.png"))
    capsys.readouterr()
    assert cli.main(["run", "mrac_fsf", "--duration", "1", "--out", str(out)] + DIVERGE) == 3
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "diverged" in err[0]
    assert _files(out) == ["notes.txt"]
    _no_temporaries(tmp_path)


def test_paper_divergence_leaves_no_stale_files(tmp_path, capsys):
    out = tmp_path / "paper"
    # an earlier run's files
    for name in ("mrac_fsf", "proportional"):
        (out / name).mkdir(parents=True)
        (out / name / "fig16_pitch_yaw_tracking.png").write_bytes(b"old")
        (out / name / "trajectory.npz").write_bytes(b"old")
        (out / name / "trajectory.csv").write_text("old")
    for f in ("report.md", "metrics.json", "claims.json"):
        (out / f).write_text("old")
    assert cli.main(["paper", "--out", str(out), "--quiet"] + DIVERGE) == 3
    assert sorted(p.name for p in out.iterdir()) == ["claims.json", "metrics.json", "report.md"]
    doc = json.loads((out / "metrics.json").read_text())
    assert doc["scenarios"] == {} and "mrac_fsf" in doc["diverged"]
    report = (out / "report.md").read_text()
    assert "**Diverged**" in report and "old" != report
    _no_temporaries(tmp_path)


def test_a_failed_render_leaves_the_earlier_files_untouched(tmp_path, monkeypatch):
    from design.parameters import load_parameters

    out = tmp_path / "p"
    P.run_one("proportional", load_parameters(), out=out, duration=1.0, figures=False,
              write_metrics=True)
    before = {n: (out / n).read_bytes() for n in _files(out)}

    def boom(*a, **k):
        raise RuntimeError("disk full")

    monkeypatch.setattr(P, "write_trajectories", boom)
    with pytest.raises(RuntimeError):
        P.run_one("proportional", load_parameters(), out=out, duration=2.0, figures=False,
                  write_metrics=True)
    assert {n: (out / n).read_bytes() for n in _files(out)} == before
    _no_temporaries(tmp_path)


def _no_simulation(monkeypatch):
    def fail(*a, **k):
        raise AssertionError("simulated before checking --out")

    monkeypatch.setattr(P, "_simulate", fail)


@pytest.mark.parametrize("cmd", [["run", "proportional"], ["paper"]])
@pytest.mark.parametrize("case", ["file", "under_file"])
def test_bad_out_is_refused_before_simulating(tmp_path, capsys, monkeypatch, cmd, case):
    _no_simulation(monkeypatch)
    f = tmp_path / "a_file"
    f.write_text("x")
    target = f if case == "file" else f / "sub" / "dir"
    assert cli.main(cmd + ["--out", str(target)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and str(target) in err[0] and "Traceback" not in err[0], err
    assert f.read_text() == "x"


@pytest.mark.skipif(not hasattr(os, "geteuid") or os.geteuid() == 0,
                    reason="root can write into a read-only directory")
@pytest.mark.parametrize("cmd", [["run", "proportional"], ["paper"]])
def test_unwritable_out_is_refused_before_simulating(tmp_path, capsys, monkeypatch, cmd):
    _no_simulation(monkeypatch)
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o500)
    try:
        for target in (ro, ro / "new"):
            assert cli.main(cmd + ["--out", str(target)]) == 2
            err = capsys.readouterr().err.strip().splitlines()
            assert len(err) == 1 and str(target) in err[0], err
    finally:
        ro.chmod(0o700)


def test_check_out_dir_creates_nothing_and_staging_creates_the_parents(tmp_path):
    from sim.output.staging import staged_output

    target = tmp_path / "a" / "b" / "c"
    assert P.check_out_dir(target) == target and not (tmp_path / "a").exists()
    assert not list(tmp_path.iterdir())                             # no probe left
    with staged_output(target) as stage:
        (stage / "x.txt").write_text("x")
    assert sorted(p.name for p in target.iterdir()) == ["x.txt"]
    assert sorted(p.name for p in target.parent.iterdir()) == ["c"]  # no staging left


def test_run_defaults_to_out_runs_and_keeps_the_paper_figures(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    paper_fig = tmp_path / "out" / "proportional" / "fig04_all_tracking.png"
    paper_fig.parent.mkdir(parents=True)
    paper_fig.write_bytes(b"paper figure")
    assert cli.main(["run", "proportional", "--duration", "1", "--no-figures"]) == 0
    run_dir = tmp_path / "out" / "runs" / "proportional"
    assert _files(run_dir) == ["metrics.json", "trajectory.npz"]
    assert json.loads((run_dir / "metrics.json").read_text()) == \
        json.loads(capsys.readouterr().out)
    assert paper_fig.read_bytes() == b"paper figure"
    with pytest.raises(SystemExit):
        cli.build_parser().parse_args(["run", "--help"])
    assert "out/runs/<SCENARIO>" in " ".join(capsys.readouterr().out.split())
