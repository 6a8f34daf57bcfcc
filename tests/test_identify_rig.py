"""`hover-design identify` on logs the project's rig plant writes (sim.plants.rig).

The experiment is what a lab runs: one axis excited open loop by a PRBS around the operating
voltage (6 V on every motor, small enough that no motor reaches an amplifier limit), the four
commanded motor voltages logged, the angle read by the 8192-count encoders with white noise
before quantization, the motors' transport delay.  The unit differs from the datasheet (other
K_f, inertias, stiffness, damping, delay), and the delay is 12.5 samples of the 250 Hz log
(the plant runs at 500 Hz).  The oracle is the unit's own parameter set through
:func:`design.rig_model.rig_model`: ``input_gain``, ``stiffness_per_inertia``,
``damping_per_inertia`` (the body's numbers per unit inertia), ``delay_s`` and an
``accel_bias`` of 0 (the motors run at equal voltages at rest).
"""

from __future__ import annotations

import json
import math

import casadi as ca
import numpy as np
import pytest

from design.identify import identify, read_log
from design.parameters import load_parameters
from design.rig_model import rig_model
from generated import rig as grig
from sim.engine import Controller, build_closed_loop, simulate
from sim.plants import plant_setup

PLANT_RATE = 500.0
LOG_EVERY = 2                      # the log at 250 Hz
AXES = ("pitch", "roll", "yaw")
UNIT = {"rig.kf_n_per_v": 0.15, "rig.delay_s": 0.05, "rig.v_bias": 6.0,
        "plant.inertia": [0.060, 0.045, 0.120],
        "rig.stiffness_nm_per_rad": [0.30, 0.18, 0.0],
        "rig.damping_nms_per_rad": [0.015, 0.030, 0.012]}
AMPLITUDE = {"pitch": 0.03, "roll": 0.02, "yaw": 0.0036 * 4}   # torque commands (N m)
NOISE_RAD = 2e-4
LSB = 2 * math.pi / 8192


def _params():
    return load_parameters(overrides=[f"{k}={json.dumps(v)}" for k, v in UNIT.items()])


PARAMS = _params()
TRUTH = rig_model(PARAMS)


def _feedforward(dt: float) -> Controller:
    """An open-loop 'controller': the torque command is the reference input itself."""
    z = ca.SX.sym("z", 0)
    m = ca.SX.sym("meas", 6)
    r = ca.SX.sym("ref", 3)
    p = ca.SX.sym("p", 0)
    step = ca.Function("feedforward", [z, m, r, p], [z, r, ca.SX(0, 1)])
    return Controller(name="feedforward", step=step, dt=dt, z0=(), state_names=(), log_names=(),
                      reference_names=("tau_x.ref", "tau_y.ref", "tau_z.ref"))


def _prbs(n: int, *, hold: int, amplitude: float, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    levels = rng.choice([-amplitude, amplitude], size=n // hold + 1)
    return np.repeat(levels, hold)[:n]


def rig_run(axis: str, *, duration: float = 20.0, seed: int = 0):
    """Times, commanded motor voltages (N, 4) and the true angle of ``axis`` at 250 Hz."""
    rig = PARAMS.rig
    dt = 1.0 / PLANT_RATE
    setup = plant_setup("rig", inertia=PARAMS.plant.inertia, rig=rig, plant_dt=dt,
                        control_dt=dt)
    loop = build_closed_loop(setup.plant, _feedforward(dt), plant_dt=dt, sensor=setup.sensor,
                             actuator=setup.actuator)
    n = int(round(duration * PLANT_RATE)) + 1
    j = AXES.index(axis)
    tau = np.zeros((n, 3))
    tau[:, j] = _prbs(n, hold=int(0.4 * PLANT_RATE), amplitude=AMPLITUDE[axis], seed=seed)
    tau[: int(1.0 * PLANT_RATE)] = 0.0                   # one second at rest first
    x0 = setup.x0(np.zeros(6))
    traj = simulate(loop, x0=x0, duration=duration, reference=tau, p=setup.p,
                    xs0=setup.xs0(x0))
    volts = np.column_stack(grig.allocate(tuple(tau.T), rig.v_bias, rig.kf_n_per_v,
                                          rig.kt_nm_per_v, rig.arm_m))
    assert np.all((volts > rig.v_min) & (volts < rig.v_max)), "the experiment saturated"
    angle = np.asarray(traj.x)[:, 2 * j]
    k = slice(None, None, LOG_EVERY)
    return np.asarray(traj.t)[k], volts[k], angle[k]


def measured(angle, seed):
    """The encoder reading: white noise, then quantization (rad)."""
    rng = np.random.default_rng(1000 + seed)
    return np.floor((angle + rng.normal(0.0, NOISE_RAD, angle.size)) / LSB + 0.5) * LSB


def truth(axis):
    a = TRUTH.axis(axis)
    return {"input_gain": a.input_gain, "stiffness": a.stiffness_per_inertia,
            "damping": a.damping_per_inertia, "dead_time_s": a.delay_s, "accel_bias": 0.0}


@pytest.fixture(scope="module")
def runs():
    return {axis: rig_run(axis) for axis in AXES}


def _covered(ident, axis):
    out = {}
    for key, value in truth(axis).items():
        if axis == "yaw" and key == "stiffness":
            continue
        lo, hi = ident.estimates[key].ci95
        out[key] = lo <= value <= hi
    return out


def _identify(run, axis, seed):
    t, volts, angle = run
    from design.identify import axis_input

    return identify(t, axis_input(axis, volts), measured(angle, seed), model="pendulum",
                    axis=axis, input_units="V", heldout=False)


@pytest.mark.parametrize("axis", AXES)
def test_the_units_numbers_are_recovered_inside_their_intervals(runs, axis):
    """Three noise seeds per axis (the fast variant of the 20-seed coverage study)."""
    misses = []
    for seed in range(3):
        ident = _identify(runs[axis], axis, seed)
        for key, ok in _covered(ident, axis).items():
            if not ok:
                misses.append((seed, key, ident.estimates[key]))
        b = ident.input_gain.value
        assert b == pytest.approx(TRUTH.axis(axis).input_gain, rel=0.05)
        assert abs(ident.dead_time_s.value - PARAMS.rig.delay_s) < 0.5 / (PLANT_RATE / LOG_EVERY)
        if axis == "yaw":
            assert ident.structure == "damped-integrator" and ident.stiffness.value == 0.0
            assert ident.criterion == "k-step-ahead"
    # 3 seeds x 5 numbers: a 95 % interval may miss once
    assert len(misses) <= 1, misses


@pytest.mark.slow
@pytest.mark.parametrize("axis", AXES)
def test_interval_coverage_over_twenty_noise_seeds(runs, axis):
    """Each estimate inside its 95 % interval in at least 90 % of 20 noise seeds."""
    hits: dict[str, int] = {}
    for seed in range(20):
        for key, ok in _covered(_identify(runs[axis], axis, seed), axis).items():
            hits[key] = hits.get(key, 0) + int(ok)
    for key, count in hits.items():
        assert count >= 18, f"{axis} {key}: inside its interval in {count} of 20 seeds"


def test_the_cli_reads_motor_columns_in_degrees_with_a_flipped_sign(runs, tmp_path, capsys):
    """The issue's contract on a pitch log whose encoder counts the other way."""
    from design.cli import main

    t, volts, angle = runs["pitch"]
    y = measured(angle, 7)
    path = tmp_path / "pitch.csv"
    header = "t_s,p_meas,F_u,B_u,R_u,L_u"
    rows = np.column_stack([t, -np.degrees(y), volts])
    np.savetxt(path, rows, delimiter=",", header=header, comments="", fmt="%.9g")
    into = tmp_path / "rig.toml"
    code = main(["identify", str(path), "--axis", "pitch", "--model", "pendulum", "--columns",
                 "time=t_s,angle=p_meas,front=F_u,back=B_u,right=R_u,left=L_u",
                 "--input-units", "V", "--angle-units", "deg", "--angle-sign", "-1",
                 "--into", str(into), "--format", "json"])
    captured = capsys.readouterr()
    assert code == 0, captured.err
    doc = json.loads(captured.out)
    for key, value in truth("pitch").items():
        lo, hi = doc["estimates"][key]["ci95"]
        assert lo <= value <= hi, (key, value, doc["estimates"][key])
    assert doc["written"]["file"] == str(into) and doc["written"]["axis"] == "pitch"
    assert doc["written"]["replaced"] is False
    assert doc["written"]["keys"]["angle_sign"] == -1
    loaded = rig_model(load_parameters(into))
    assert loaded.angle_sign == (-1, 1, 1)
    assert loaded.input_gain[0] == pytest.approx(doc["estimates"]["input_gain"]["value"],
                                                 rel=1e-7)
    assert doc["heldout"]["r2"] > 0.95
    # the same log unflipped, with its own column names: the same estimates
    plain_path = tmp_path / "plain.csv"
    rows = np.column_stack([t, np.degrees(y), volts])
    np.savetxt(plain_path, rows, delimiter=",", header="time,angle,front,back,right,left",
               comments="", fmt="%.9g")
    flipped = read_log(path, axis="pitch", angle_units="deg", angle_sign=-1,
                       columns={"time": "t_s", "angle": "p_meas", "front": "F_u",
                                "back": "B_u", "right": "R_u", "left": "L_u"})
    plain = read_log(plain_path, axis="pitch", angle_units="deg",
                     columns={r: r for r in ("time", "angle", "front", "back", "right",
                                             "left")})
    np.testing.assert_array_equal(flipped.y, plain.y)
    np.testing.assert_array_equal(flipped.u, plain.u)
    np.testing.assert_allclose(plain.u, volts[:, 0] - volts[:, 1], rtol=0, atol=1e-7)
    ident = identify(plain.t, plain.u, plain.y, model="pendulum", axis="pitch",
                     input_units="V")
    for key in truth("pitch"):
        assert ident.estimates[key].value == pytest.approx(
            doc["estimates"][key]["value"], rel=1e-9, abs=1e-12), key
