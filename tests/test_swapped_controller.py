"""A scenario whose controller is swapped in the parameter file runs and draws what it can.

Mutated parameter files once crashed the figures (``KeyError: 'inertia_hat'``) when
``[scenario.mrac_fsf] controller = "lqr"``; and a scenario shorter than its controller's
period was accepted by the commands that do not run it (a file is valid or not as a whole).
"""

import pytest

from design.parameters import ConfigError, parameters_from_dict
from design.registry import CONTROLLER_NAMES


@pytest.mark.parametrize("controller", CONTROLLER_NAMES)
def test_swapped_controller_runs_with_figures(controller, tmp_path):
    from sim.studies.paper import run_one

    params = parameters_from_dict({"scenario": {"mrac_fsf": {"controller": controller}}})
    outcome, _ = run_one("mrac_fsf", params, out=tmp_path, duration=2.0, figures=True,
                         write_metrics=True)
    assert not outcome.diverged
    pngs = sorted(p.name for p in tmp_path.glob("*.png"))
    assert pngs and all(p.stat().st_size > 0 for p in tmp_path.glob("*.png"))
    assert (tmp_path / "metrics.json").exists()


def test_scenario_shorter_than_its_control_period_is_refused():
    with pytest.raises(ConfigError, match=r"scenario\.mrac_of\.duration_s: must be >= one "
                                          r"mrac_of control period 0\.0005 s, got 1e-09"):
        parameters_from_dict({"scenario": {"mrac_of": {"duration_s": 1e-9}}})
    # the boundary itself is accepted
    parameters_from_dict({"scenario": {"mrac_of": {"duration_s": 0.0005}}})
