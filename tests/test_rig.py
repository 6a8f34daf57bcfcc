"""The rig plant (sim.plants.rig), Quanser's LQR baseline and `hover-sim paper --plant rig`.

Oracles: the motor equations written out by hand from the rig's documentation, SciPy's
Riccati solver, a continuous derivative filter by scipy.signal, NumPy re-computations of the
allocation, clipping and delay from the recorded commands.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
import scipy.linalg
import scipy.signal

from design.parameters import load_parameters
from generated import rig as grig
from sim.studies.scenarios import run_scenario, scenario_names

PARAMS = load_parameters()
RIG = PARAMS.rig
KF, KT, L = RIG.kf_n_per_v, RIG.kt_nm_per_v, RIG.arm_m


def _allocate_by_hand(tau, bias):
    """V_F = b + tx/(2 l Kf) - tz/(4 Kt), V_B = b - tx/(2 l Kf) - tz/(4 Kt), ..."""
    tx, ty, tz = tau
    a, c = 1 / (2 * L * KF), 1 / (4 * KT)
    return np.array([bias + a * tx - c * tz, bias - a * tx - c * tz,
                     bias + a * ty + c * tz, bias - a * ty + c * tz])


def test_mixing_matches_the_rig_equations_and_allocation_inverts_it():
    rng = np.random.default_rng(1)
    for _ in range(20):
        v = rng.uniform(0, 24, 4)
        tau = np.array(grig.motor_torques(v, KF, KT, L), float)
        assert tau == pytest.approx([L * KF * (v[0] - v[1]), L * KF * (v[2] - v[3]),
                                     KT * (v[2] + v[3] - v[0] - v[1])], rel=1e-12)
        t = rng.uniform(-0.3, 0.3, 3)
        volts = np.array(grig.allocate(t, 2.0, KF, KT, L), float)
        assert volts == pytest.approx(_allocate_by_hand(t, 2.0), rel=1e-12, abs=1e-12)
        assert np.array(grig.motor_torques(volts, KF, KT, L), float) == pytest.approx(t, abs=1e-12)
    # the bias is in the null space of the mixing: it changes no torque
    assert np.array(grig.motor_torques([2.0] * 4, KF, KT, L), float) == pytest.approx([0, 0, 0])


def test_torque_authority_is_what_the_motors_can_give():
    from sim.plants.rig import max_axis_torques

    tx, ty, tz = max_axis_torques(RIG)
    assert tx == pytest.approx(0.197 * 0.1188 * 24.0) == pytest.approx(ty)
    assert tx == pytest.approx(0.56, abs=0.005)       # the "about 0.56 N m"
    v = [24.0, 0.0, 24.0, 24.0]
    # the largest yaw torque: right and left at the top, front and back at the bottom
    assert tz == pytest.approx(float(grig.motor_torques([0, 0, 24, 24], KF, KT, L)[2]))
    assert abs(float(grig.motor_torques(v, KF, KT, L)[0])) <= tx + 1e-12


def test_rig_plant_rhs_against_the_equations_by_hand():
    from sim.plants.rig import rig_parameter_values, rig_plant

    inertia = (0.0552, 0.0601, 0.1104)
    plant = rig_plant(RIG, inertia)
    p = rig_parameter_values(RIG, inertia)
    rng = np.random.default_rng(2)
    k, c = RIG.stiffness_nm_per_rad, RIG.damping_nms_per_rad
    Ix, Iy, Iz = inertia
    for _ in range(10):
        x = rng.uniform(-0.5, 0.5, 6)
        v = rng.uniform(0, 24, 4)
        d = rng.uniform(-0.2, 0.2, 3)
        f = np.array(plant.rhs(x, v, d, p)).ravel()
        ph, ph_d, th, th_d, ps, ps_d = x
        tx = L * KF * (v[0] - v[1]) - k[0] * ph - c[0] * ph_d + d[0]
        ty = L * KF * (v[2] - v[3]) - k[1] * th - c[1] * th_d + d[1]
        tz = KT * (v[2] + v[3] - v[0] - v[1]) - k[2] * ps - c[2] * ps_d + d[2]
        expect = [ph_d, ((Iy - Iz) * th_d * ps_d + tx) / Ix,
                  th_d, ((Iz - Ix) * ph_d * ps_d + ty) / Iy,
                  ps_d, ((Ix - Iy) * ph_d * th_d + tz) / Iz]
        assert f == pytest.approx(expect, rel=1e-10, abs=1e-12)


@pytest.fixture(scope="module")
def lqr_rig():
    return run_scenario("lqr", PARAMS, duration=3.0)


def test_actuator_applies_clipped_allocated_commands_after_the_delay(lqr_rig):
    r = lqr_rig
    n = int(round(RIG.delay_s / r.dt_plant))
    assert n == 120
    expect = np.clip(_allocate_by_hand(r.u_cmd.T, RIG.v_bias).T, RIG.v_min, RIG.v_max)
    assert r.voltages[n:] == pytest.approx(expect[:-n], abs=1e-9)
    assert np.all(r.voltages[:n] == RIG.v_bias)        # the delay line starts at the bias
    # the per-axis input u is the motor torque M V of the applied voltages
    tau = np.column_stack(grig.motor_torques(r.voltages.T, KF, KT, L))
    assert r.u == pytest.approx(tau, abs=1e-12)


def test_saturation_metrics_recomputed_from_the_voltages(lqr_rig):
    r = lqr_rig
    m = r.metrics()
    motors = {"pitch": [0, 1], "roll": [2, 3], "yaw": [0, 1, 2, 3]}
    for axis, cols in motors.items():
        v = r.voltages[:, cols]
        at = np.any(np.isclose(v, 0.0, atol=1e-9) | np.isclose(v, 24.0, atol=1e-9), axis=1)
        assert m[axis]["saturated_fraction"] == pytest.approx(at.mean())
        assert m[axis]["max_voltage"] == pytest.approx(v.max())
    assert m["pitch"]["saturated_fraction"] > 0.05     # 10 deg steps drive the motors to 24 V
    assert m["pitch"]["max_voltage"] == pytest.approx(24.0)


def test_oscillation_metric_is_the_peak_to_peak_error_at_the_end_of_the_last_phase():
    r = run_scenario("lqr", PARAMS, duration=20.0)
    m = r.metrics()
    H = PARAMS.reference.period_s / 2
    T = r.t[-1]
    w = (r.t >= T - H / 4 - 1e-9) & (r.t < T - r.dt_plant / 2)
    for j, axis in enumerate(("pitch", "roll", "yaw")):
        e = np.degrees(r.e[w, j])
        assert m[axis]["oscillation_pkpk_deg"] == pytest.approx(e.max() - e.min(), rel=1e-12)
    # Quanser's LQR on the default rig (60 ms delay, quantized rates): a limit cycle of about
    # one degree on pitch and roll, none on yaw
    assert m["pitch"]["oscillation_pkpk_deg"] > 0.3 > m["yaw"]["oscillation_pkpk_deg"]


def test_encoders_quantize_the_measured_angle():
    from sim.plants.rig import rig_parameter_values, rig_sensor

    sensor = rig_sensor(control_dt=1 / 2000, quantize=True)
    p = rig_parameter_values(RIG, PARAMS.plant.inertia)
    lsb = 2 * math.pi / RIG.counts_per_rev
    assert math.degrees(lsb) == pytest.approx(0.0439, abs=1e-4)
    rng = np.random.default_rng(3)
    for _ in range(50):
        x = rng.uniform(-1, 1, 6)
        noise = rng.normal(0, 1e-3, 3)
        y, _ = sensor.measure(x, noise, np.zeros(6), p)
        ang = np.array(y).ravel()[[0, 2, 4]]
        counts = ang / lsb
        assert np.max(np.abs(counts - np.round(counts))) < 1e-9
        assert np.max(np.abs(ang - (x[[0, 2, 4]] + noise))) <= lsb / 2 + 1e-12


def test_filtered_derivative_matches_the_continuous_filter():
    from sim.plants.rig import rig_parameter_values, rig_sensor

    T = 1 / 2000
    sensor = rig_sensor(control_dt=T, quantize=False)
    p = rig_parameter_values(RIG, PARAMS.plant.inertia)
    t = np.arange(0, 2.0, T)
    w = 3.0
    angle = 0.1 * np.sin(w * t)
    xs = np.zeros(6)
    xs[0] = angle[0]
    rates = []
    for a in angle:
        x = np.array([a, 0, 0, 0, 0, 0])
        y, xs = sensor.measure(x, np.zeros(3), xs, p)
        rates.append(float(y[1]))
        xs = np.array(xs).ravel()
    wc = 2 * math.pi * RIG.rate_filter_hz
    _, ref, _ = scipy.signal.lsim(([wc, 0], [1, wc]), angle, t)
    # backward Euler at T = 0.5 ms against the continuous filter wc s / (s + wc)
    tail = t > 0.5
    assert np.max(np.abs(np.array(rates)[tail] - ref[tail])) < 0.01 * 0.1 * w
    assert np.max(np.abs(np.array(rates)[tail] - 0.1 * w * np.cos(w * t[tail]))) < 0.03 * 0.1 * w


def test_lqr_gain_is_the_riccati_solution_in_quanser_order():
    from design.designs import design_for
    from design.designs.lqr import matrices

    d = design_for("lqr", PARAMS)
    K = np.array(matrices(d)["K"])
    Jp, Jr, Jy = PARAMS.lqr.design_inertia
    # Quanser's model in its own order [y, p, r, y', p', r'], inputs [F, B, R, L]
    A = np.zeros((6, 6))
    A[0:3, 3:6] = np.eye(3)
    B = np.zeros((6, 4))
    B[3] = np.array([-KT, -KT, KT, KT]) / Jy
    B[4] = np.array([L * KF, -L * KF, 0, 0]) / Jp
    B[5] = np.array([0, 0, L * KF, -L * KF]) / Jr
    Q = np.diag([500.0, 350.0, 350.0, 0.0, 20.0, 20.0])
    R = 0.01 * np.eye(4)
    P = scipy.linalg.solve_continuous_are(A, B, Q, R)
    K_ref = np.linalg.solve(R, B.T @ P)
    assert K == pytest.approx(K_ref, rel=1e-6, abs=1e-6)
    assert np.all(np.linalg.eigvals(A - B @ K).real < 0)
    # per-axis torque gains = M K restricted to the axis (the law the simulator runs)
    assert d["pitch"].K[0] == pytest.approx(L * KF * (K_ref[0, 1] - K_ref[1, 1]), rel=1e-9)
    assert d["yaw"].K[1] == pytest.approx(KT * (K_ref[2, 3] + K_ref[3, 3] - K_ref[0, 3]
                                                - K_ref[1, 3]), rel=1e-9)


def test_gains_cli_prints_the_4x6_lqr_gain(capsys):
    from design.cli import main

    assert main(["gains", "--variant", "lqr", "--format", "json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    K = doc["matrices"]["lqr"]["K"]
    assert len(K) == 4 and all(len(row) == 6 for row in K)
    assert doc["matrices"]["lqr"]["state_order"][:3] == ["yaw", "pitch", "roll"]


@pytest.mark.parametrize("name", [n for n in scenario_names() if n != "lqr"])
def test_every_scenario_runs_on_the_rig(name):
    r = run_scenario(name, PARAMS, duration=1.0, plant="rig")
    m = r.metrics()
    assert r.voltages.shape == (r.t.size, 4)
    assert np.all((r.voltages >= RIG.v_min - 1e-12) & (r.voltages <= RIG.v_max + 1e-12))
    assert set(m["pitch"]) >= {"saturated_fraction", "max_voltage"}


def test_the_ideal_plants_have_no_actuator_metrics():
    r = run_scenario("proportional", PARAMS, duration=1.0)
    assert r.voltages is None and "saturated_fraction" not in r.metrics()["pitch"]


def test_paper_on_the_rig_writes_a_rig_section(tmp_path, capsys):
    from sim.commands.hover_sim import main

    out = tmp_path / "rig"
    code = main(["paper", "--plant", "rig", "--set", "simulation.duration_s=2",
                 "--no-figures", "--quiet", "--out", str(out)])
    assert code in (0, 3)                 # 3: a controller diverged on the rig (reported)
    doc = json.loads((out / "metrics.json").read_text())
    assert "lqr" in doc["scenarios"]
    assert "saturated_fraction" in doc["scenarios"]["lqr"]["pitch"]
    report = (out / "report.md").read_text()
    assert "## On the rig" in report
    from design.authority import torque_authority

    a = torque_authority(RIG)[0].authority_nm                  # 2 l K_f min(22, 2) V
    assert a == pytest.approx(2 * L * KF * min(RIG.v_max - RIG.v_bias, RIG.v_bias - RIG.v_min))
    assert f"the pitch step is 0.5 x the axis' torque authority: {0.5 * a:.4g} N m = 0.5 x " \
           f"{a:.4g} N m" in report
    assert "### Against Quanser's LQR on the same rig" in report
    v = doc["verdicts"]["scenarios"]["lqr"]
    assert v["bounded"] and set(v["axes"]) == {"pitch", "roll", "yaw"}


def test_sensor_starts_without_a_derivative_kick():
    """xs0 holds what the encoders read at x0: the first filtered rates are exactly zero."""
    from sim.plants import plant_setup

    setup = plant_setup("rig", inertia=PARAMS.plant.inertia, rig=RIG, plant_dt=5e-4,
                        control_dt=5e-4)
    x0 = np.array([0.01234, 0.0, -0.2, 0.0, 0.5, 0.0])
    y, _ = setup.sensor.measure(x0, np.zeros(3), setup.xs0(x0), setup.p)
    y = np.asarray(y).ravel()
    lsb = 2 * math.pi / RIG.counts_per_rev
    assert y[1::2] == pytest.approx([0.0, 0.0, 0.0], abs=0)
    assert y[0::2] == pytest.approx(np.round(x0[[0, 2, 4]] / lsb) * lsb, abs=1e-15)
