"""Adaptation gains tuned through the simulated loop (sim.studies.tune, `hover-design tune`).

Oracles: central finite differences of the cost (the gradient IPOPT uses is CasADi's reverse
mode through the whole run), and the cost recomputed with NumPy from a run of the ordinary
simulator (:func:`sim.studies.tune.trajectory_cost` on :func:`sim.studies.scenarios.run_scenario`).
"""

from __future__ import annotations

import json

import casadi as ca
import numpy as np
import pytest

from design.parameters import load_parameters, parameters_from_dict
from sim.studies import tune as T
from sim.studies.scenarios import run_scenario

PARAMS = load_parameters()


def _cost_of(variant, duration, *, cost="ise", rho=0.0):
    run, loop, W, s0, nper = T._setup(PARAMS.scenario_of(variant)[0], PARAMS, duration, None)
    names = loop.parameter_names
    variables = T._variables(run.design, names, (0.1, 10.0))
    v = ca.MX.sym("v", len(variables))
    values = [var.start * 10.0 ** v[i] if var.log else v[i] for i, var in enumerate(variables)]
    G, chunk = T.cost_function(loop, cost=cost, effort_weight=rho)
    p = T._with_values(T._plant_p(run, run.inertia), names, variables, values)
    J = T._horizon_cost(G, min(chunk, nper), ca.DM(s0), ca.DM(W), p, nper)
    return run, variables, ca.Function("J", [v], [J, ca.gradient(J, v)])


@pytest.mark.parametrize("variant, duration", [("mrac_fsf", 2.0), ("mrac_of", 2.0),
                                               ("mrac_dr", 1.0), ("istr", 3.0)])
def test_gradient_agrees_with_central_differences(variant, duration):
    _, variables, f = _cost_of(variant, duration)
    x = np.full(len(variables), 0.1)
    if not variables[0].log:
        x = np.full(len(variables), 0.97)
    j, g = (np.array(a, float).ravel() for a in f(x))
    for i in range(len(variables)):
        h = 1e-4 * max(1.0, abs(x[i]))
        xp, xm = x.copy(), x.copy()
        xp[i] += h
        xm[i] -= h
        fd = (float(f(xp)[0]) - float(f(xm)[0])) / (2 * h)
        # rel 1e-5 on every sensitivity above the round-off of the differences (1e-9 J)
        assert g[i] == pytest.approx(fd, rel=1e-5, abs=1e-9 * abs(j[0])), variables[i].name


@pytest.mark.parametrize("cost, rho", [("ise", 0.0), ("itae", 0.5)])
def test_symbolic_cost_equals_the_cost_of_a_simulated_run(cost, rho):
    run, variables, f = _cost_of("mrac_fsf", 2.0, cost=cost, rho=rho)
    j = float(f(np.zeros(len(variables)))[0])
    r = run_scenario("mrac_fsf", PARAMS, duration=2.0)
    assert j == pytest.approx(T.trajectory_cost(r, cost=cost, effort_weight=rho), rel=1e-9)


@pytest.fixture(scope="module")
def tuned():
    return T.tune("mrac_fsf", PARAMS, duration=4.0, max_iterations=6)


def test_tuning_lowers_the_training_cost_within_the_bounds(tuned):
    r = tuned
    assert r.objective_after < 0.9 * r.objective_before
    assert r.training[0].cost_after == pytest.approx(r.objective_after, rel=1e-9)
    assert r.training[0].cost_before == pytest.approx(r.objective_before, rel=1e-9)
    for var, after in zip(r.variables, r.after):
        assert var.lower * (1 - 1e-9) <= after <= var.upper * (1 + 1e-9)
    for h in r.heldout:                       # other inertias and the disturbance step
        assert h.cost_after <= h.cost_before, h.name
    assert any("step" in h.name for h in r.heldout)


def test_snippet_is_a_parameter_file_with_the_tuned_gains(tuned, tmp_path):
    import tomllib

    data = tomllib.loads(tuned.snippet)
    params = parameters_from_dict(data, source="snippet")
    assert params.mrac_fsf.gamma == pytest.approx([a.Gamma[0] for a in tuned.design.axes])


def test_cli_tune_json_and_bad_input(capsys, tmp_path):
    from sim.commands.hover_design import main

    snip = tmp_path / "tuned.toml"
    code = main(["tune", "mrac_of", "--duration", "2", "--max-iterations", "2", "--no-heldout",
                 "--format", "json", "--snippet", str(snip)])
    assert code == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["objective"]["after"] <= doc["objective"]["before"]
    assert set(doc["gains"]) == {f"{a}.{g}" for a in ("pitch", "roll", "yaw")
                                 for g in ("gamma1", "gamma2")}
    assert "[mrac_of]" in snip.read_text()
    for argv, key in ((["tune", "proportional"], "VARIANT"),
                      (["tune", "mrac_fsf", "--bounds", "2:3"], "--bounds"),
                      (["tune", "mrac_fsf", "--scenario", "mrac_of"], "--scenario"),
                      (["tune", "mrac_fsf", "--cost", "ise", "--effort-weight", "-1"],
                       "--effort-weight")):
        assert main(argv) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and key in err[0] and "Traceback" not in err[0]


def test_istr_forgetting_is_one_number_and_diverging_heldout_runs_are_json(capsys, tmp_path):
    """[istr] forgetting is one number for all axes: one variable, a scalar in the snippet; a
    held-out run that diverges (the STR under the 1 N m step) has cost "inf" in the JSON."""
    import tomllib

    from sim.commands.hover_design import main

    snip = tmp_path / "istr.toml"
    code = main(["tune", "istr", "--duration", "3", "--max-iterations", "1", "--format", "json",
                 "--snippet", str(snip)])
    assert code == 0
    doc = json.loads(capsys.readouterr().out)
    assert list(doc["gains"]) == ["forgetting"]
    assert 0.5 <= doc["gains"]["forgetting"]["after"] <= 1.0
    costs = [r["cost_after"] for r in doc["heldout"]]
    assert all(isinstance(c, float) or c == "inf" for c in costs)
    params = parameters_from_dict(tomllib.loads(snip.read_text()), source="snippet")
    assert params.istr.forgetting == pytest.approx(doc["gains"]["forgetting"]["after"], rel=1e-5)
