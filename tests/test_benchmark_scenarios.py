"""The benchmark problems as scenarios of their plants, run through ``hover-sim run``; and a
plant registered at run time from this module (a new plant is one file).

The oracles are those of tests/test_benchmarks.py: the ideal gains from the stated plant, the
divergence of the plain law at the crossover, the true wing-rock weights."""

from __future__ import annotations

import json

import numpy as np
import pytest

pytest.importorskip("control")

from design import registry  # noqa: E402
from sim.commands.hover_sim import EXIT_DIVERGED, main  # noqa: E402
from sim.studies.benchmarks import astrom_wittenmark as aw  # noqa: E402
from tests.test_benchmarks import _ideal  # noqa: E402


def _run(capsys, tmp_path, scenario, *extra):
    rc = main(["run", scenario, "--out", str(tmp_path / scenario), "--no-figures", *extra])
    cap = capsys.readouterr()
    return rc, (json.loads(cap.out) if cap.out else None), cap.err


def test_plant_registry_keeps_the_hover_plants_as_plant_kinds():
    assert tuple(registry.PLANT_KINDS) == ("nonlinear", "linear", "rig")
    assert registry.hover_plant_names() == tuple(registry.PLANT_KINDS)
    for name in ("astrom_wittenmark", "rohrs", "wing_rock"):
        assert name in registry.plant_names() and name not in registry.PLANT_KINDS
    scen = registry.plant_scenarios()
    assert {p for p, _ in scen.values()} == {"astrom_wittenmark", "rohrs", "wing_rock"}


def test_benchmark_scenarios_are_listed_and_not_in_the_paper_run(capsys):
    from design.parameters import load_parameters

    assert main(["list"]) == 0
    out = capsys.readouterr().out
    params = load_parameters()
    for sid in registry.plant_scenarios():
        assert sid in out and sid not in params.scenario_names   # never in `hover-sim paper`


@pytest.mark.parametrize("rule", ["lyapunov", "mit"])
def test_astrom_wittenmark_scenario_recovers_the_ideal_gains(capsys, tmp_path, rule):
    rc, got, _ = _run(capsys, tmp_path, f"astrom_wittenmark_{rule}")
    assert rc == 0
    m = got["scenarios"][f"astrom_wittenmark_{rule}"]
    ideal = _ideal(aw.A, aw.B, aw.AM, aw.BM)                    # (4, 2) for the book's plant
    assert (m["final"]["theta1"], m["final"]["theta2"]) == pytest.approx(ideal, rel=0.05)
    assert m["duration_s"] == 400.0
    tr = np.load(tmp_path / f"astrom_wittenmark_{rule}" / "trajectory.npz")
    th = tr["log"][:, :2]
    err = np.abs(th - np.array(ideal)).max(axis=1)
    assert err[-1] < 0.2 * err[10000]                           # the estimates approach them


def test_rohrs_scenarios_plain_diverges_sigma_bounded(capsys, tmp_path):
    rc, got, err = _run(capsys, tmp_path, "rohrs_plain")
    assert rc == EXIT_DIVERGED and got is None and "diverged at t =" in err
    rc, got, _ = _run(capsys, tmp_path, "rohrs_sigma")
    assert rc == 0
    m = got["scenarios"]["rohrs_sigma"]
    assert max(m["max_abs_state"].values()) < 1.0
    tr = np.load(tmp_path / "rohrs_sigma" / "trajectory.npz")
    y = np.abs(tr["x"]).max(axis=1)
    assert y[-2000:].max() <= 1.05 * y[2000:4000].max()         # bounded, not growing
    rc, got, _ = _run(capsys, tmp_path, "rohrs_constant")
    assert rc == 0 and max(got["scenarios"]["rohrs_constant"]["max_abs_state"].values()) < 1.0


def test_wing_rock_scenarios_recover_the_weights_only_with_concurrent_learning(capsys,
                                                                                tmp_path):
    from sim.studies.benchmarks import wing_rock as wr

    w_true = np.array(wr.W_TRUE)
    rc, got, _ = _run(capsys, tmp_path, "wing_rock_cl")
    assert rc == 0
    final = got["scenarios"]["wing_rock_cl"]["final"]
    w = np.array([final[f"W{i}"] for i in range(6)])
    assert np.abs(w - w_true).max() < 0.01 * np.abs(w_true).max()
    rc, got, _ = _run(capsys, tmp_path, "wing_rock_plain")
    final = got["scenarios"]["wing_rock_plain"]["final"]
    assert rc == 0 and np.abs(np.array([final[f"W{i}"] for i in range(6)]) - w_true).max() > 0.1


def test_a_plant_scenario_refuses_a_hover_plant(capsys, tmp_path):
    rc, _, err = _run(capsys, tmp_path, "rohrs_sigma", "--plant", "linear")
    assert rc == 2 and "own plant" in err


# ------------------------------------------------ a plant registered at run time, this file
K_P, A_TANK, B_TANK = 3.0, 0.5, 2.0
#: This module is the plant's one file: ``plant``, ``DEFAULTS``, ``SCENARIOS``.
DEFAULTS = {"a": A_TANK, "b": B_TANK}
SCENARIOS = {"tank_step": {"description": "a tank under proportional control",
                           "law": "tests.test_benchmark_scenarios:proportional_law",
                           "law_options": {"k": K_P}, "reference": "unit_step",
                           "duration_s": 20.0}}


def plant(a, b):
    """``h' = -a h + b u``."""
    import control

    return control.ss([[-a]], [[b]], [[1.0]], [[0.0]], states=["h"], inputs=["q"],
                      outputs=["h"])


def unit_step(t):
    return np.ones_like(np.asarray(t, float))


def proportional_law(*, outputs, x0, k, dt=0.01):
    """``u = k (r - y)`` as an engine controller (stateless)."""
    import casadi as ca

    from sim.engine import Controller

    z, y, r = ca.SX.sym("z", 1), ca.SX.sym("y", 1), ca.SX.sym("r", 1)
    u = k * (r - y)
    step = ca.Function("p_step", [z, y, r, ca.SX(0, 1)], [z, u, u], ["z", "meas", "ref", "p"],
                       ["z_next", "u", "log"])
    return Controller(name="p", step=step, z0=np.zeros(1), dt=dt, state_names=("unused",),
                      log_names=("u",), reference_names=("r",), measurement_names=outputs)


def test_a_plant_registered_at_run_time_runs_its_scenario(capsys, tmp_path):
    entry = registry.PlantEntry("tank", "A tank", __name__)
    assert "tank_step" not in registry.plant_scenarios()
    with registry.registered(entry):
        rc, got, _ = _run(capsys, tmp_path, "tank_step")
    assert "tank" not in registry.plant_names()
    assert rc == 0
    # the closed loop h' = -(a + b k) h + b k: h(T) = b k / (a + b k) (1 - exp(-(a + b k) T))
    m = got["scenarios"]["tank_step"]
    pole = A_TANK + B_TANK * K_P
    assert m["final_state"]["h"] == pytest.approx(B_TANK * K_P / pole, rel=1e-6)
    assert m["plant"] == "tank"
