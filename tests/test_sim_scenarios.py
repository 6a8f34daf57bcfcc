"""Tests of sim.studies.scenarios: the six Section V runs, SimResult contract, inputs and limits."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.signal

from design.parameters import AXES, load_parameters, parameters_from_dict
from generated import specs as gspecs
from sim.engine import DivergenceError
from sim.studies.scenarios import SCENARIOS, SimResult, run_scenario, scenario_loop

PARAMS = load_parameters()
AMP = math.radians(PARAMS.reference.amplitude_deg)


def test_registry_lists_the_six_section_v_scenarios():
    import tomllib

    from design import registry
    from design.parameters import paper_parameters_path

    # the shipped file's [scenario.*] tables in file order (read here with tomllib), then the
    # default scenario of each registered controller the file runs none of
    shipped = tomllib.loads(paper_parameters_path().read_text(encoding="utf-8"))["scenario"]
    run = {rec["controller"] for rec in shipped.values()}
    defaults = tuple(n for n in registry.CONTROLLER_NAMES
                     if n not in run and registry.default_scenario(n) is not None)
    assert tuple(SCENARIOS) == tuple(shipped) + defaults
    assert {s.controller for s in SCENARIOS.values()} == set(registry.CONTROLLER_NAMES)
    section_v = tuple(k for k, s in SCENARIOS.items() if not s.supplementary)
    assert section_v == ("proportional", "istr_linear", "istr_nonlinear", "mrac_fsf",
                         "mrac_of", "mrac_dr")
    figures = {k: s.figures for k, s in SCENARIOS.items()}
    assert figures["proportional"] == tuple(range(4, 13))
    assert figures["istr_linear"] == figures["istr_nonlinear"] == (13, 14, 15)
    assert figures["mrac_fsf"] == (16, 17, 18, 19)
    assert figures["mrac_of"] == (20, 21, 22, 23)
    assert figures["mrac_dr"] == (24, 25, 26, 27, 28)
    assert figures["mrac_of_authors"] == figures["mrac_of"]
    plants = {k: s.plant for k, s in SCENARIOS.items()}
    assert plants["istr_linear"] == plants["proportional_linear"] == "linear"
    assert plants["lqr"] == plants["mrac_cl_rig"] == "rig"
    assert all(v == "nonlinear" for k, v in plants.items()
               if k not in ("istr_linear", "proportional_linear", "lqr", "mrac_cl_rig"))
    assert all(s.description for s in SCENARIOS.values())


@pytest.mark.parametrize("name", list(SCENARIOS))
def test_short_run_has_the_contract_shapes_and_finite_values(name):
    r = run_scenario(name, PARAMS, duration=3.0)
    assert isinstance(r, SimResult) and r.scenario == name
    assert r.plant == SCENARIOS[name].plant
    n = r.t.size
    dt_plant = 1e-3 if name.startswith("istr") else 1 / 2000
    assert r.dt_plant == pytest.approx(dt_plant)
    assert r.dt_control == pytest.approx(0.5 if name.startswith("istr") else 1 / 2000)
    assert n == round(3.0 / dt_plant) + 1 and r.t[-1] == pytest.approx(3.0)
    assert r.x.shape == (n, 6)
    for arr in (r.y, r.y_m, r.u_c, r.u, r.d, r.e):
        assert arr.shape == (n, 3) and np.all(np.isfinite(arr))
    np.testing.assert_array_equal(r.y, r.x[:, [0, 2, 4]])
    np.testing.assert_array_equal(r.e, r.y - r.y_m)
    np.testing.assert_allclose(r.u_c, AMP)  # first half period: +5 deg on all axes
    assert r.sample_mask.shape == (n,) and r.sample_mask[0]
    assert np.all(np.diff(np.nonzero(r.sample_mask)[0]) == round(r.dt_control / r.dt_plant))
    for key, value in r.estimates.items():
        assert value.shape == (n, 3) and np.all(np.isfinite(value)), key
    assert set(r.true_values) <= set(r.estimates)
    for key, value in r.true_values.items():
        assert len(value) == 3 and all(isinstance(v, float) for v in value)
    if SCENARIOS[name].controller not in ("proportional", "lqr"):   # the adaptive ones
        assert "inertia_hat" in r.estimates
        np.testing.assert_allclose(r.true_values["inertia_hat"], PARAMS.plant.inertia)
    assert r.params_source == PARAMS.source
    assert np.abs(r.y).max() > 0.2 * AMP  # the plant follows the command


def test_proportional_y_m_is_the_command_and_the_plant_has_the_wrong_inertias():
    r = run_scenario("proportional", PARAMS, duration=2.0)
    np.testing.assert_array_equal(r.y_m, r.u_c)
    # initial angular acceleration = N u_c / I_plant (Eq. 14-19 gains on nominal inertias)
    zeta, wn = gspecs.second_order(PARAMS.proportional.po_pct, PARAMS.proportional.ts_s)
    n_gain = np.array(PARAMS.proportional.design_inertia) * wn**2
    np.testing.assert_allclose(r.u[0], n_gain * AMP, rtol=1e-12)
    acc = r.x[1, [1, 3, 5]] / r.dt_plant
    plant_inertia = PARAMS.scenario("proportional").plant_inertia
    assert plant_inertia == (0.0235, 0.0494, 0.6121)      # Section V-A (erratum E3)
    np.testing.assert_allclose(acc, n_gain * AMP / np.array(plant_inertia), rtol=1e-3)


def _step_response(zeta, wn, t):
    sys = scipy.signal.lti([wn**2], [1.0, 2 * zeta * wn, wn**2])
    return scipy.signal.step(sys, T=t)[1]


@pytest.mark.parametrize("name, section", [("mrac_fsf", "mrac_fsf"), ("mrac_dr", "mrac_fsf"),
                                           ("mrac_of", "mrac_of")])
def test_mrac_y_m_is_the_continuous_reference_model(name, section):
    """Eq. 32 / 46: y_m is the step response of wn^2 / (s^2 + 2 zeta wn s + wn^2)."""
    r = run_scenario(name, PARAMS, duration=5.0)
    sec = getattr(PARAMS, section)
    zeta, wn = gspecs.second_order(sec.po_pct, sec.ts_s)
    expected = AMP * _step_response(zeta, wn, r.t)
    for i in range(3):
        np.testing.assert_allclose(r.y_m[:, i], expected, atol=1e-10)


@pytest.mark.parametrize("design", ["cancel", "nocancel"])
def test_istr_y_m_is_the_discrete_model_held_between_samples(design):
    params = parameters_from_dict({"istr": {"design": design}})
    r = run_scenario("istr_linear", params, duration=8.0)
    m = r.sample_mask
    am1, am2, bm0 = gspecs.discrete_model(params.istr.omega, params.istr.zeta, params.istr.h_s)
    # Eq. 23 as printed: 0.1761 q / (q^2 - 1.3205 q + 0.4966)
    assert (am1, am2, bm0) == pytest.approx((-1.3205, 0.4966, 0.1761), abs=1e-4)
    num = [bm0, 0.0] if design == "cancel" else [bm0 / 2, bm0 / 2]
    _, ym = scipy.signal.dlsim((num, [1.0, am1, am2], params.istr.h_s), r.u_c[m, 0])
    for i in range(3):
        np.testing.assert_allclose(r.y_m[m, i], ym.ravel(), atol=1e-12)
    # held: constant on every sampling period
    idx = np.cumsum(m) - 1
    np.testing.assert_array_equal(r.y_m, r.y_m[m][idx])


def test_mrac_dr_disturbance_enters_d_at_30_s():
    r = run_scenario("mrac_dr", PARAMS, duration=31.0)
    before, after = r.t < 30.0 - 1e-9, r.t >= 30.0 - 1e-9
    np.testing.assert_array_equal(r.d[before], 0.0)
    np.testing.assert_array_equal(r.d[after], [[1.0, 0.0, 0.0]] * int(after.sum()))
    # the pitch output jumps, and d_hat starts estimating it
    assert np.abs(r.e[after, 0]).max() > 10 * np.abs(r.e[(r.t > 20) & before, 0]).max()
    assert r.estimates["d_hat"][-1, 0] > 0.5
    # u is the controller's torque (before the disturbance): it pushes back
    assert r.u[-1, 0] < -0.5


def test_default_duration_plant_override_and_errors():
    short = parameters_from_dict({"simulation": {"duration_s": 1.0}})
    r = run_scenario("istr_linear", short, plant="nonlinear")
    assert r.t[-1] == pytest.approx(1.0) and r.plant == "nonlinear"
    with pytest.raises(ValueError, match=r"^plant:"):
        run_scenario("mrac_fsf", short, plant="rigid")
    with pytest.raises(ValueError, match=r"^name:"):
        run_scenario("mrac", short)
    with pytest.raises(ValueError, match=r"^duration:"):
        run_scenario("mrac_fsf", short, duration=0.00025)


def test_closed_loops_are_cached_per_scenario_and_parameters():
    a, run = scenario_loop("mrac_fsf", PARAMS)
    assert run.design.controller == "mrac_fsf" and a.n_p == run.p.size
    assert scenario_loop("mrac_fsf", PARAMS)[0] is a
    assert scenario_loop("mrac_fsf", PARAMS, plant="linear")[0] is not a
    # cached by structure: other numbers (p at simulate time) share the loop
    other = parameters_from_dict({"mrac_fsf": {"gamma": [1.0, 2.0, 3.0]}})
    assert scenario_loop("mrac_fsf", other)[0] is a


def test_measurement_noise_is_seeded():
    noisy = parameters_from_dict({"simulation": {"noise_std_deg": 0.1, "seed": 7}})
    a = run_scenario("mrac_fsf", noisy, duration=0.5)
    b = run_scenario("mrac_fsf", noisy, duration=0.5)
    c = run_scenario("mrac_fsf", PARAMS, duration=0.5)
    np.testing.assert_array_equal(a.u, b.u)
    assert np.abs(a.u - c.u).max() > 1e-4


def test_divergence_limits_come_from_the_parameters():
    tight = parameters_from_dict({"simulation": {"max_angle_deg": 1.0}})
    with pytest.raises(DivergenceError) as info:
        run_scenario("mrac_fsf", tight, duration=5.0)
    err = info.value
    assert err.signal in ("phi", "theta", "psi") and err.axis in AXES
    assert err.limit == pytest.approx(math.radians(1.0))
    weak = parameters_from_dict({"simulation": {"max_torque_nm": 0.1}})
    with pytest.raises(DivergenceError) as info:
        run_scenario("proportional", weak, duration=1.0)
    assert info.value.signal in ("tau_x", "tau_y", "tau_z")


def test_mismatched_plant_makes_the_proportional_loop_diverge():
    """Design on the nominal inertias, plant 1e4 times lighter: the 2 kHz sampled loop is
    unstable (|1 - k2 dt / I| > 1), reported with time, signal and axis."""
    params = parameters_from_dict(
        {"scenario": {"proportional": {"plant_inertia": [1e-6, 0.0494, 0.6121]}}})
    with pytest.raises(DivergenceError) as info:
        run_scenario("proportional", params, duration=2.0)
    err = info.value
    assert err.axis == "pitch" and err.time < 2.0
    assert f"'{err.signal}'" in str(err) and "pitch" in str(err)


def test_simulation_layer_never_loads_sympy_or_the_derivations():
    import subprocess
    import sys

    code = ("import sys; import sim.studies.scenarios, sim.controllers, sim.plants; "
            "bad = [m for m in ('sympy', 'derive', 'design.codegen', 'design.gains') "
            "if m in sys.modules]; print(bad)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True, cwd=str(__import__("pathlib").Path(__file__).parents[1]))
    assert out.stdout.strip() == "[]"
