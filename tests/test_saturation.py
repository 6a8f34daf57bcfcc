"""Saturation-aware laws (issue 20): derivations, the applied-input report, the laws on the rig.

Oracles: the symbolic residuals of :mod:`derive.saturation` (each protection's error equation
and Lyapunov derivative), NumPy's pseudo-inverse of the mixing written from the rig's motor
layout, SciPy's ZOH discretization of the rig's per-axis model, and the paper's plain law run
beside the protected one.
"""

from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest
import sympy as sp

from derive import saturation as ds
from design.parameters import load_parameters, paper_parameters_path
from generated import istr as gistr
from generated import mrac_fsf as gfsf
from generated import saturation as gsat


# ------------------------------------------------------------------ derivations (symbolic)
def test_hedged_error_equation_and_lyapunov():
    h = ds.hedged_mrac()
    assert h.error_equation_residual == sp.zeros(2, 1)
    assert h.plain_model_residual == sp.zeros(2, 1)          # Delta = 0: Eq. 32 exactly
    assert h.Vdot_residual == 0                              # V' = -1/2 e'Qe + e'P(B-B^)D
    assert h.Vdot_off_saturation == 0                        # V' = -1/2 e'Qe <= 0
    assert h.Vdot_exact_hedge == 0                           # I_hat = I: for every Delta
    # and the deficit term is really there when I_hat != I (the residual is not vacuous)
    e = h.base.e_sym
    extra = sp.cancel(h.Vdot + sp.Rational(1, 2) * (e.T * h.base.Q * e)[0, 0])
    assert extra != 0 and extra.has(h.delta) and extra.has(h.inertia_hat)


def test_projection_keeps_the_estimate_in_bounds():
    got = ds.projection_in_bounds()
    v, lo, hi, _, _ = got["symbols"]
    assert (got["inside"], got["below"], got["above"]) == (v, lo, hi)
    from generated import robust_adaptation as gra  # the emitted clamp
    rng = np.random.default_rng(1)
    for _ in range(200):
        a, b = sorted(rng.uniform(-2, 2, 2))
        x = rng.uniform(-5, 5)
        out = gra.discrete_projection(x, a, b, float(x < a), float(x > b))
        assert a - 1e-15 <= out <= b + 1e-15
        assert out == pytest.approx(min(max(x, a), b))


def test_rls_with_applied_input_is_unbiased_and_gating_stops_trace_growth():
    r = ds.applied_rls()
    assert r.eps_applied == 0                    # theta* is a fixed point with applied input
    assert r.bias_residual == 0                  # ... and biased with the command
    assert r.eps_commanded != 0
    assert r.trace_decrease_residual == 0        # chi = 0: tr P - tr P+ = |P phi|^2/(1+.) >= 0
    assert sp.simplify(r.lam_gated.xreplace({r.chi: 1}) - r.lam) == 0
    assert r.lam_gated.xreplace({r.chi: 0}) == 1


def test_rst_anti_windup_is_eq24_without_saturation():
    aw = ds.rst_anti_windup()
    assert aw.plain_residual == 0
    s = aw.symbols
    assert aw.u.coeff(s["v1"]) == -s["r1"] and not aw.u.has(s["u1"])
    vals = dict(r1=0.9, s0=2.0, s1=-1.5, t0=0.7, t1=0.1, y=0.05, y1=0.04, uc=0.1, uc1=0.1)
    assert gsat.rst_anti_windup(**vals, v1=0.3) == pytest.approx(
        gistr.control(vals["r1"], vals["s0"], vals["s1"], vals["t0"], vals["t1"], vals["y"],
                      vals["y1"], vals["uc"], vals["uc1"], 0.3))


def test_output_feedback_identity_holds_for_any_applied_input():
    assert ds.output_feedback_applied_identity() == 0


def test_emitted_hedged_model_is_eq32_at_zero_deficit():
    rng = np.random.default_rng(2)
    for _ in range(20):
        xm, uc = rng.normal(size=2), rng.normal()
        bm0, am1, am2 = rng.uniform(0.5, 3, 3)
        plain = gfsf.reference_model_rhs(xm, uc, bm0, am1, am2)
        hedged = gsat.hedged_reference_model_rhs(xm, uc, bm0, am1, am2, 0.0, 0.07)
        assert np.allclose(plain, hedged, rtol=0, atol=1e-15)
        dl = rng.normal()
        h2 = gsat.hedged_reference_model_rhs(xm, uc, bm0, am1, am2, dl, 0.07)
        assert h2[1] - plain[1] == pytest.approx(dl / 0.07)


# ------------------------------------------------------------------ the applied-input report
def _mixing(rig):
    """M of tau = M V from the rig's layout (front/back pitch, right/left roll, yaw torque)."""
    lk, kt = rig.arm_m * rig.kf_n_per_v, rig.kt_nm_per_v
    return np.array([[lk, -lk, 0, 0], [0, 0, lk, -lk], [-kt, -kt, kt, kt]])


def test_rig_actuator_reports_the_torque_of_the_applied_voltages():
    from sim.plants.rig import rig_actuator, rig_parameter_values

    params = load_parameters()
    rig = params.rig
    act = rig_actuator(delay=3, v_bias=rig.v_bias)
    p = rig_parameter_values(rig, params.plant.inertia)
    M = _mixing(rig)
    Mp = np.linalg.pinv(M)
    cmds = [np.array([0.4, -0.05, 0.1]), np.array([-0.02, 0.3, -0.15]), np.zeros(3),
            np.array([0.01, 0.0, 0.0]), np.array([0.5, 0.5, 0.17]), np.zeros(3)]
    xa = np.asarray(act.xa0, float)
    applied = []
    assert act.report_names[3:] == ("tau_x.deficit", "tau_y.deficit", "tau_z.deficit")
    for k, c in enumerate(cmds):
        volts, xa = act.step(c, xa, p)
        xa = np.asarray(xa, float).ravel()
        applied.append(np.asarray(volts, float).ravel())
        rep = np.asarray(act.report(xa, p), float).ravel()
        assert np.allclose(rep[:3], M @ applied[-1], atol=1e-12)
        # the deficit: applied minus the command it came from (3 steps back; the bias before)
        asked = cmds[k - 3] if k >= 3 else np.zeros(3)
        assert np.allclose(rep[3:], M @ applied[-1] - asked, atol=1e-12)
    # what was applied: the bias for 3 steps, then the commands allocated and clipped
    for k in range(3):
        assert np.allclose(applied[k], rig.v_bias)
    for k in range(3, len(cmds)):
        assert np.allclose(applied[k], np.clip(rig.v_bias + Mp @ cmds[k - 3], rig.v_min,
                                               rig.v_max))
    # the saturating pitch command of step 0 was applied at step 3: less than commanded
    assert (M @ applied[3])[0] < 0.4 - 0.1


def test_paper_plant_applied_equals_command_and_hedge_is_the_plain_law():
    from sim.studies.scenarios import run_scenario

    params = load_parameters()
    plain = run_scenario("mrac_fsf", params, duration=2.0, engine="sx")
    hedged = run_scenario("mrac_fsf", params.with_controller("mrac_fsf", saturation="hedge"),
                          duration=2.0, engine="sx")
    assert np.array_equal(plain.y, hedged.y)
    assert np.array_equal(plain.u, hedged.u)


# ------------------------------------------------------------------ RLS on a clipped log
def test_rls_with_applied_input_converges_to_the_rigs_true_numbers_on_a_clipped_log():
    from scipy.signal import cont2discrete

    from sim.plants.rig import rig_actuator, rig_parameter_values

    params = load_parameters()
    rig, h = params.rig, params.istr.h_s
    inertia = params.plant.inertia
    act = rig_actuator(delay=0, v_bias=rig.v_bias)
    p = rig_parameter_values(rig, inertia)
    M = _mixing(rig)
    rng = np.random.default_rng(3)
    n = 300
    cmd = rng.uniform(-0.3, 0.3, n)                         # pitch commands, often clipped
    applied = np.empty(n)
    for k in range(n):
        v, _ = act.step(np.array([cmd[k], 0.0, 0.0]), np.full(act.na, rig.v_bias), p)
        applied[k] = (M @ np.asarray(v, float).ravel())[0]
    assert np.mean(np.abs(applied - cmd) > 1e-6) > 0.5     # the log is mostly clipped
    # the rig's pitch axis, I x'' + c x' + k x = tau, ZOH-sampled (SciPy as the oracle)
    I, c, kk = inertia[0], rig.damping_nms_per_rad[0], rig.stiffness_nm_per_rad[0]
    num, den, _ = cont2discrete(([1.0], [I, c, kk]), h, method="zoh")
    b = np.ravel(num)[-2:]
    a = np.ravel(den)
    true = np.array([a[1], a[2], b[0], b[1]])
    y = np.zeros(n)
    for k in range(2, n):
        y[k] = -a[1] * y[k - 1] - a[2] * y[k - 2] + b[0] * applied[k - 1] + b[1] * applied[k - 2]

    def run(u):
        theta = (-1.5, 0.5, 2.0, 2.0)
        P = tuple(1e8 if r == c_ else 0.0 for r in range(4) for c_ in range(r, 4))
        for k in range(2, n):
            phi = gistr.regressor(y[k - 1], y[k - 2], u[k - 1], u[k - 2])
            theta, P, _ = gistr.rls_update(theta, P, phi, y[k], 1.0)
        return np.array(theta, float)

    got_applied, got_cmd = run(applied), run(cmd)
    assert np.allclose(got_applied, true, rtol=1e-5, atol=0)
    assert np.max(np.abs(got_cmd - true) / np.abs(true)) > 0.1   # the command is biased


# ------------------------------------------------------------------ parameters
def test_on_rig_defaults_apply_only_on_the_rig_and_the_real_unit_loads():
    params = load_parameters()
    assert params.mrac_fsf.saturation == "none" and params.istr.saturation == "none"
    rig = params.for_plant("rig")
    for name, changes in params.on_rig:
        for k, v in changes:
            assert getattr(rig.controller(name), k) == v
    assert params.for_plant("nonlinear") is params
    real = load_parameters(paper_parameters_path().parent / "real_unit.toml")
    paper = params.rig
    # the model the controllers know is the datasheet's; the unit's 0.4 x gain is plant-only
    assert (real.rig.kf_n_per_v, real.rig.kt_nm_per_v) == (paper.kf_n_per_v, paper.kt_nm_per_v)
    assert real.rig.input_gain is None and paper.unit_gain_scale is None
    assert real.rig.unit_gain_scale == (0.4, 0.4, 0.4)
    assert real.rig.damping_nms_per_rad[0] == pytest.approx(paper.damping_nms_per_rad[0] / 3)
    assert real.rig.delay_s == 0.07
    assert real.on_rig == params.on_rig


def test_on_rig_keys_are_validated():
    from design.parameters import ConfigError, parameters_from_dict

    with pytest.raises(ConfigError, match=r"mrac_fsf\.on_rig\.saturaton: unknown key"):
        parameters_from_dict({"mrac_fsf": {"on_rig": {"saturaton": "hedge"}}})
    with pytest.raises(ConfigError, match=r"istr\.on_rig\.saturation: must be one of"):
        parameters_from_dict({"istr": {"on_rig": {"saturation": "hedge"}}})


# ------------------------------------------------------------------ the laws on the rig
def _adaptive():
    from design.registry import CONTROLLER_NAMES, law_module

    return [c for c in CONTROLLER_NAMES if hasattr(law_module(c), "reads_applied")]


@pytest.mark.slow
@pytest.mark.parametrize("controller", _adaptive())
def test_each_adaptive_law_bounded_over_120_s_at_saturation_on_the_rig(controller):
    from sim.studies.scenarios import run_scenario

    from dataclasses import replace

    from sim.plants.rig import max_axis_torques, unit_gain_scale

    # the real unit (0.4 x the motors' gain, unknown to the laws, 70 ms): every law saturates
    params = load_parameters(paper_parameters_path().parent / "real_unit.toml")
    name, rec = params.scenario_of(controller)
    if rec.disturbance is not None:   # a step the unit's motors can reject: half their limit
        i = ("pitch", "roll", "yaw").index(rec.disturbance.axis)
        half = 0.5 * max_axis_torques(params.rig)[i] * unit_gain_scale(params.rig)[i]
        params = params.with_scenario(name, disturbance=replace(rec.disturbance,
                                                                torque_nm=half))
    res = run_scenario(name, params, plant="rig", duration=120.0)
    sat = np.asarray(res.voltages)
    assert np.any((sat <= params.rig.v_min + 1e-9) | (sat >= params.rig.v_max - 1e-9))
    assert np.all(np.isfinite(res.y))
    last = res.t >= res.t[-1] - 20.0
    assert np.max(np.abs(np.degrees(res.y[last]))) < 45.0
    assert math.isfinite(float(np.max(np.abs(res.u))))


def test_desaturating_allocation_delivers_every_torque_within_authority():
    from sim.plants.rig import max_axis_torques, rig_actuator, rig_parameter_values

    params = load_parameters()
    rig = params.rig
    p = rig_parameter_values(rig, params.plant.inertia)
    M = _mixing(rig)
    lin = rig_actuator(delay=0, v_bias=rig.v_bias)
    des = rig_actuator(delay=0, v_bias=rig.v_bias, allocation="desaturate")
    auth = np.array(max_axis_torques(rig))
    rng = np.random.default_rng(4)
    delivered_more = 0
    for _ in range(200):
        tau = rng.uniform(-1, 1, 3) * auth * rng.uniform(0, 0.5)
        v_lin = np.asarray(lin.step(tau, np.full(lin.na, rig.v_bias), p)[0], float).ravel()
        v_des = np.asarray(des.step(tau, np.full(des.na, rig.v_bias), p)[0], float).ravel()
        assert np.all((v_des >= rig.v_min - 1e-12) & (v_des <= rig.v_max + 1e-12))
        # the span of the min-norm voltages fits the box: the torque is delivered exactly
        span = np.ptp(rig.v_bias + np.linalg.pinv(M) @ tau)
        if span <= rig.v_max - rig.v_min:
            assert np.allclose(M @ v_des, tau, atol=1e-12)
            delivered_more += not np.allclose(M @ v_lin, tau, atol=1e-9)
    assert delivered_more > 50      # where the linear allocation clips, desaturation does not


def test_scenario_on_the_rig_uses_on_rig_and_its_design_table_wins():
    from sim.studies.scenarios import scenario_setup

    params = load_parameters()
    run = scenario_setup("mrac_dr_sigma", params, plant="rig")
    a = run.design.axes[0]
    assert a.base.robust == "sigma"                        # the scenario's design table
    assert a.base.project_gains is True                    # on_rig, not overridden
    assert a.gamma_d == tuple(params.rig_changes("mrac_dr")["gamma_d"][0])
    assert scenario_setup("mrac_dr", params).design.axes[0].base.project_gains is False
    istr = scenario_setup("istr_nonlinear", params, plant="rig").design.axes[0]
    assert (istr.saturation, istr.design) == ("applied", "nocancel")


def test_c_export_refuses_a_design_that_reads_the_applied_input():
    from design.designs import design_for
    from sim.export.ccode import c_export

    params = load_parameters().with_controller("istr", saturation="applied")
    with pytest.raises(ValueError, match="reads the applied torques"):
        c_export("istr", params, design=design_for("istr", params))


@pytest.mark.slow
@pytest.mark.parametrize("config", [None, "real_unit.toml"])
def test_full_state_mrac_at_least_matches_the_lqr_on_both_rigs(config):
    from sim.output.evaluate import scenario_metrics
    from sim.studies.scenarios import run_scenario

    path = None if config is None else paper_parameters_path().parent / config
    params = load_parameters(path)
    mrac = scenario_metrics(run_scenario("mrac_fsf", params, plant="rig"))
    lqr = scenario_metrics(run_scenario("lqr", params, plant="rig"))
    for axis in ("pitch", "roll", "yaw"):
        assert mrac[axis]["rms_error_deg"] <= lqr[axis]["rms_error_deg"]
        assert mrac[axis]["rms_error_deg"] <= 3.0


def _paper_rig_scenarios(params, controllers):
    """The scenarios ``hover-sim paper --plant rig`` runs for ``controllers`` (the main ones and
    the supplementary ones with ``paper_run``)."""
    return [n for n, rec in params.scenarios if rec.controller in controllers
            and (not rec.supplementary or rec.paper_run)]


REAL_UNIT = paper_parameters_path().parent / "real_unit.toml"


@pytest.mark.slow
@pytest.mark.parametrize("scenario", _paper_rig_scenarios(load_parameters(), _adaptive()))
def test_every_adaptive_law_tracks_on_the_mismatched_real_unit(scenario):
    """Issue 20's done criterion on the real unit (a 0.4 x input gain the allocation and the
    designs do not know, pitch damping a third, 70 ms): bounded, every axis' last-period RMS
    <= 3 deg (the verdict's bound), no axis lost."""
    from sim.output.verdict import TRACKING_BOUND_DEG, scenario_verdict
    from sim.studies.scenarios import run_scenario

    params = load_parameters(REAL_UNIT)
    m = run_scenario(scenario, params, plant="rig").metrics()
    for axis in ("pitch", "roll", "yaw"):
        assert m[axis]["rms_error_deg"] <= TRACKING_BOUND_DEG, (scenario, axis)
        assert not math.isfinite(m[axis].get("lost_at_s", math.nan)), (scenario, axis)
    assert scenario_verdict(scenario, m).stable
