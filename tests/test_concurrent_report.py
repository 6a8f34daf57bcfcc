"""`hover-sim paper` runs mrac_cl beside mrac_fsf, and the report's section "Concurrent learning
(beyond the paper)" gives both laws' final inertia estimates against the truth."""

from __future__ import annotations

import re

import pytest

from design.parameters import ConfigError, load_parameters, parameters_from_dict
from design.schema import AXES


def test_paper_run_reports_concurrent_learning_beside_mrac_fsf(tmp_path):
    from sim.studies.paper import run_paper

    params = load_parameters()
    assert params.scenario("mrac_cl").beside == "mrac_fsf"
    res = run_paper(params, out=tmp_path, progress=None, scenarios=["mrac_fsf"], figures=False,
                    trajectories=False, workers=0)
    assert {o.name for o in res.outcomes} == {"mrac_fsf", "mrac_cl"}
    text = res.report_path.read_text()
    assert "## Concurrent learning (beyond the paper)" in text
    section = text.split("## Concurrent learning (beyond the paper)")[1].split("\n## ")[0]
    true = params.plant.inertia                                  # the plant the run simulates
    for i, axis in enumerate(AXES):
        row = re.search(rf"^\| {axis} \| (.+) \|$", section, re.M).group(1).split(" | ")
        fsf = res.metrics["mrac_fsf"][axis]["inertia_estimate_final"]
        cl = res.metrics["mrac_cl"][axis]["inertia_estimate_final"]
        assert float(row[0]) == pytest.approx(true[i], rel=1e-3)
        assert float(row[1]) == pytest.approx(fsf, rel=1e-3)
        assert float(row[3]) == pytest.approx(cl, rel=1e-3)
        assert float(row[4].rstrip(" %")) == pytest.approx(100 * abs(cl / true[i] - 1),
                                                           rel=1e-2, abs=1e-9)
        assert abs(cl / true[i] - 1) < 0.05                      # issue 21: within 5 %
        assert float(row[5]) > 0                                 # the rank condition holds
    yaw = res.metrics["mrac_fsf"]["yaw"]["inertia_estimate_final"]
    assert yaw / true[2] > 5                                     # Eq. 43's yaw: not converged


def test_beside_must_name_another_scenario():
    data = {"scenario": {"mrac_cl": {"controller": "mrac_cl", "beside": "nope",
                                     "supplementary": True}}}
    with pytest.raises(ConfigError, match=r"scenario\.mrac_cl\.beside: must be another"):
        parameters_from_dict(data)
