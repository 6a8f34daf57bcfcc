"""Every file a command writes is named: ``wrote PATH`` on stdout, on stderr when stdout
carries JSON (issue 22, item 2).  ``paper`` is checked in tests/test_sim_cli.py
(``test_paper_short_run``), ``identify`` text in tests/test_identify.py, ``run`` below.
"""

from __future__ import annotations

import json
import re

import numpy as np
import pytest

from design.cli import main as design_main
from sim.commands.hover_design import main as design_sim_main
from sim.commands.hover_sim import main as sim_main


def _wrote(text: str) -> set[str]:
    return set(re.findall(r"^(?:hover-sim: )?wrote (.+)$", text, flags=re.M))


def _log(path):
    """A step experiment of a double integrator with a dead time (rad, N m)."""
    t = np.arange(0.0, 3.0, 0.002)
    u = np.where(t >= 0.5, 0.2, 0.0)
    b, tau = 18.0, 0.03
    ud = np.where(t >= 0.5 + tau, 0.2, 0.0)
    y = np.cumsum(np.cumsum(b * ud) * 0.002) * 0.002
    y += np.random.default_rng(1).normal(0.0, 1e-4, t.size)
    np.savetxt(path, np.column_stack([t, u, y]), delimiter=",", header="time,input,angle",
               comments="")
    return path


def test_identify_json_names_plot_and_snippet_on_stderr(tmp_path, capsys):
    log = _log(tmp_path / "step.csv")
    png, toml = tmp_path / "fit.png", tmp_path / "fit.toml"
    assert design_main(["identify", str(log), "--axis", "pitch", "--format", "json",
                        "--plot", str(png), "--snippet", str(toml)]) == 0
    cap = capsys.readouterr()
    json.loads(cap.out)                                   # stdout is the JSON alone
    assert _wrote(cap.err) == {str(png), str(toml)}
    assert png.is_file() and toml.is_file()


def test_robust_plot_named_in_text_and_json(tmp_path, capsys):
    png = tmp_path / "poles.png"
    assert design_main(["robust", "--axis", "pitch", "--plot", str(png)]) == 0
    cap = capsys.readouterr()
    assert _wrote(cap.out) == {str(png)} and png.is_file()
    png.unlink()
    assert design_main(["robust", "--axis", "pitch", "--format", "json",
                        "--plot", str(png)]) == 0
    cap = capsys.readouterr()
    json.loads(cap.out)
    assert _wrote(cap.err) == {str(png)} and png.is_file()


def test_robust_plot_folder_checked_before_the_lmis(tmp_path, capsys, monkeypatch):
    import design.robust

    def never(*a, **k):
        raise AssertionError("the LMIs ran before the --plot folder was checked")

    monkeypatch.setattr(design.robust, "robust_gains", never)
    (tmp_path / "file").write_text("x")
    bad = tmp_path / "file" / "sub" / "poles.png"      # under a file: cannot be created
    assert design_main(["robust", "--plot", str(bad)]) == 2
    err = capsys.readouterr().err
    assert "--plot:" in err and "cannot be created" in err and len(err.strip().splitlines()) == 1


def test_tune_names_snippet_and_plot(tmp_path, capsys):
    toml, png = tmp_path / "gains.toml", tmp_path / "tune.png"
    assert design_sim_main(["tune", "mrac_fsf", "--duration", "2", "--max-iterations", "1",
                            "--no-heldout", "--snippet", str(toml), "--plot", str(png)]) == 0
    cap = capsys.readouterr()
    assert _wrote(cap.out) == {str(toml), str(png)}
    assert toml.is_file() and png.is_file()
    assert design_sim_main(["tune", "mrac_fsf", "--duration", "2", "--max-iterations", "1",
                            "--no-heldout", "--format", "json", "--snippet", str(toml)]) == 0
    cap = capsys.readouterr()
    json.loads(cap.out)
    assert _wrote(cap.err) == {str(toml)}


@pytest.mark.parametrize("fmt", ["text", "json"])
def test_montecarlo_names_its_files(tmp_path, capsys, fmt):
    out = tmp_path / "mc"
    assert sim_main(["montecarlo", "proportional", "--n", "2", "--duration", "1", "--out",
                     str(out), "--format", fmt, "--quiet"]) == 0
    cap = capsys.readouterr()
    stream = cap.err if fmt == "json" else cap.out
    if fmt == "json":
        json.loads(cap.out)
    assert _wrote(stream) == {str(p) for p in out.iterdir()}


def test_run_names_every_file_on_stderr(tmp_path, capsys):
    out = tmp_path / "run"
    assert sim_main(["run", "proportional", "--duration", "1", "--out", str(out)]) == 0
    cap = capsys.readouterr()
    json.loads(cap.out)
    named = {p for line in _wrote(cap.err) for p in line.split(", ")}
    assert named == {str(p) for p in out.iterdir()}
