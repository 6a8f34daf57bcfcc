"""``hover-design`` through ``design.cli.main(argv)``: formats, exit codes, error lines."""

from __future__ import annotations

import json

import pytest

from design.cli import main

VARIANTS = ["proportional", "istr", "mrac_fsf", "mrac_of", "mrac_dr"]


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_gains_all_formats(capsys):
    code, out, err = run(capsys, "gains")
    assert code == 0 and err == ""
    assert all(f"{v}:" in out for v in VARIANTS) and "K " in out
    code, out, err = run(capsys, "gains", "--format", "json")
    assert code == 0
    doc = json.loads(out)
    assert list(doc) == VARIANTS and all(list(doc[v]) == ["pitch", "roll", "yaw"] for v in VARIANTS)
    assert doc["proportional"]["pitch"]["K"][0] == pytest.approx(2.527, abs=5e-4)
    code, out, _ = run(capsys, "gains", "--format", "latex")
    assert code == 0 and out.count(r"\begin{tabular}") == 5


def test_gains_filtering(capsys):
    code, out, _ = run(capsys, "gains", "--variant", "mrac_of", "--axis", "roll", "--format", "json")
    assert code == 0
    doc = json.loads(out)
    assert list(doc) == ["mrac_of"] and list(doc["mrac_of"]) == ["roll"]
    code, out, _ = run(capsys, "gains", "--variant", "istr", "--axis", "yaw")
    assert code == 0 and "istr:" in out and "mrac_fsf" not in out and "pitch" not in out
    code, _, err = run(capsys, "gains", "--variant", "pid")
    assert code == 2 and "invalid choice" in err


def test_polynomials(capsys):
    code, out, _ = run(capsys, "polynomials")
    assert code == 0
    assert "R(q)   = q + 1" in out and "R(s)   = s + 5.6" in out and "H(q)" in out
    code, out, _ = run(capsys, "polynomials", "--variant", "mrac_of", "--axis", "yaw")
    assert code == 0 and "A_0(s) = s + 1" in out and "istr" not in out


def test_errata_json(capsys):
    code, out, err = run(capsys, "errata", "--format", "json")
    assert code == 0 and err == ""
    doc = json.loads(out)
    assert {e["notes_item"] for e in doc} >= set(range(1, 11))
    code, out, _ = run(capsys, "errata")
    assert code == 0 and "DISAGREES" in out


def test_bad_config_three_problems(capsys, tmp_path):
    cfg = tmp_path / "bad.toml"
    cfg.write_text(
        "[plant]\ninertia = [-0.0552, 0.0552, 0.1104]\n\n"
        "[proportional]\npo_pct = 120.0\n\n"
        "[mrac_fsf]\ngama = [5.0, 5.0, 10.0]\n"
    )
    for command in ("gains", "polynomials", "errata"):
        code, out, err = run(capsys, command, "--config", str(cfg))
        assert code == 2 and out == ""
        lines = err.strip().splitlines()
        assert len(lines) == 3, lines
        assert "Traceback" not in err
        assert any("plant.inertia[0]" in line and "> 0" in line for line in lines)
        assert any("proportional.po_pct" in line and "120" in line for line in lines)
        assert any("mrac_fsf.gama" in line and "gamma" in line for line in lines)


def test_missing_config(capsys, tmp_path):
    missing = tmp_path / "nope.toml"
    code, out, err = run(capsys, "gains", "--config", str(missing))
    assert code == 2 and out == ""
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "not found" in lines[0] and str(missing) in lines[0]


@pytest.mark.parametrize("command", [None, "derive", "gains", "polynomials", "errata", "generate"])
def test_help(capsys, command):
    argv = ["--help"] if command is None else [command, "--help"]
    code, out, _ = run(capsys, *argv)
    assert code == 0 and "usage: hover-design" in out
