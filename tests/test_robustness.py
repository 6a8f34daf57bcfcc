"""The robustness map (sim.studies.robustness, hover-sim robustness) on a 2 x 2 grid.

Oracles: every batched cell against its own single run (sim.studies.scenarios.run_scenario on
the cell's parameter set, ``[rig] unit_gain_scale`` = the cell's scale, the nominal design), and
one cell decided by arithmetic: at a unit input gain of 2 % of the model's the motors can give
the pitch axis at most 0.02 x 0.562 = 0.011 N m, while holding the body at the reference's 5 deg
against the rig's spring takes k 5 deg = 0.019 N m: the axis cannot track.
"""

from __future__ import annotations

import dataclasses
import json
import math

import pytest

from design.authority import torque_authority
from design.parameters import load_parameters

PARAMS = load_parameters()
GAINS, DELAYS = (0.02, 1.0), (0.0, 0.06)


@pytest.fixture(scope="module")
def rmap():
    from sim.studies.robustness import robustness_map

    return robustness_map("mrac_fsf", PARAMS, gain_scales=GAINS, delays_s=DELAYS,
                          duration=20.0, threads=1)


def test_cells_equal_their_single_runs(rmap):
    from design.designs import design_for
    from sim.studies.scenarios import run_scenario

    design = design_for("mrac_fsf", PARAMS.for_plant("rig"))   # the rig defaults (on_rig)
    for i, d in enumerate(DELAYS):
        for j, g in enumerate(GAINS):
            rig = dataclasses.replace(PARAMS.rig, unit_gain_scale=(g, g, g), delay_s=d)
            cell = rmap.cells[i][j]
            try:
                m = run_scenario("mrac_fsf", dataclasses.replace(PARAMS, rig=rig), plant="rig",
                                 duration=20.0, design=design).metrics()
            except Exception as exc:                        # diverged alone: diverged batched
                assert type(exc).__name__ == "DivergenceError" and not cell["bounded"]
                continue
            assert cell["bounded"]
            for a in ("pitch", "roll", "yaw"):
                assert cell["axes"][a]["rms_error_deg"] == pytest.approx(
                    m[a]["rms_error_deg"], rel=1e-9)


def test_the_predictable_cells(rmap):
    rig = PARAMS.rig
    box = GAINS[0] * torque_authority(rig)[0].box_limit_nm  # the unit's: 2 % of the model's
    hold = rig.stiffness_nm_per_rad[0] * math.radians(PARAMS.reference.amplitude_deg)
    assert box < 0.6 * hold                                 # 0.011 N m against 0.019 N m
    cls = rmap.classes()
    assert list(cls[:, 0]) != [2, 2]                        # the 2 % column is never stable
    assert not rmap.cells[0][0]["stable"]
    assert rmap.cells[0][1]["stable"]                       # the nominal rig without delay


def test_command_writes_json_and_heat_map(tmp_path, capsys):
    from sim.commands.hover_sim import main

    out = tmp_path / "rob"
    code = main(["robustness", "lqr", "--gain-scale", "1:1:1", "--delay", "0,0.02",
                 "--duration", "4", "--out", str(out), "--quiet", "--threads", "1"])
    assert code == 0
    text = capsys.readouterr().out
    assert "lqr (lqr on the rig, 4 s)" in text and f"wrote {out / 'lqr' / 'robustness.png'}" in text
    doc = json.loads((out / "lqr" / "robustness.json").read_text())
    assert doc["gain_scales"] == [1.0] and doc["delays_s"] == [0.0, 0.02]
    assert (out / "lqr" / "robustness.png").read_bytes()[:4] == b"\x89PNG"
    assert main(["robustness", "lqr", "--gain-scale", "1:2", "--out", str(out)]) == 2
    assert "--gain-scale: expected LO:HI:N" in capsys.readouterr().err
    assert main(["robustness", "lqr", "--gain-scale", "0.01,1", "--out", str(out)]) == 2
    assert "--gain-scale: expected scales in (0.01, 100]" in capsys.readouterr().err
    assert main(["robustness", "nope", "--out", str(out)]) == 2
