"""`hover-design identify` on logs the rig plant writes (sim.plants.rig): quantized, noisy, delayed.

The experiment is what a lab runs: one axis excited open loop by a PRBS torque command around
the bias voltage (small enough that no motor reaches an amplifier limit), the angle read by the
8192-count encoders at 500 Hz with white noise before quantization, and the motors' 60 ms
transport delay.  The oracle is the rig's own parameter set: ``b = 1 / I``, ``a1 = c / I``,
``a0 = k / I`` and ``tau = delay_s`` of ``[rig]`` and ``[plant]``.
"""

from __future__ import annotations

import json
import math

import casadi as ca
import numpy as np
import pytest

from design.identify import identify
from design.parameters import load_parameters
from sim.engine import Controller, build_closed_loop, simulate
from sim.plants import plant_setup

PARAMS = load_parameters()
RIG = PARAMS.rig
RATE = 500.0                       # Quanser's sample rate (Hz)
AXES = {"pitch": 0, "roll": 1}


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


def _rig_log(axis: str, *, duration=40.0, amplitude=0.04, noise_rad=2e-4, seed=0):
    dt = 1.0 / RATE
    setup = plant_setup("rig", inertia=PARAMS.plant.inertia, rig=RIG, plant_dt=dt,
                        control_dt=dt)
    loop = build_closed_loop(setup.plant, _feedforward(dt), plant_dt=dt, sensor=setup.sensor,
                             actuator=setup.actuator)
    n = int(round(duration * RATE)) + 1
    tau = np.zeros((n, 3))
    tau[:, AXES[axis]] = _prbs(n, hold=int(0.4 * RATE), amplitude=amplitude, seed=seed)
    tau[: int(1.0 * RATE)] = 0.0                   # one second at rest first
    x0 = setup.x0(np.zeros(6))
    traj = simulate(loop, x0=x0, duration=duration, reference=tau, p=setup.p,
                    xs0=setup.xs0(x0))
    volts = np.asarray(traj.u)
    assert np.all((volts > RIG.v_min) & (volts < RIG.v_max)), "the experiment saturated"
    rng = np.random.default_rng(seed + 1)
    lsb = 2 * math.pi / RIG.counts_per_rev
    angle = np.asarray(traj.x)[:, 2 * AXES[axis]] + rng.normal(0.0, noise_rad, n)
    counts = np.floor(angle / lsb + 0.5)
    return np.asarray(traj.t), tau[:, AXES[axis]], counts


@pytest.fixture(scope="module")
def pitch_log():
    return _rig_log("pitch")


def test_rig_parameters_are_recovered_inside_their_intervals(pitch_log, tmp_path):
    t, u, counts = pitch_log
    lsb = 2 * math.pi / RIG.counts_per_rev
    ident = identify(t, u, counts * lsb, model="pendulum", axis="pitch", input_units="Nm")
    I = PARAMS.plant.inertia[0]
    truth = {"input_gain": 1 / I, "damping": RIG.damping_nms_per_rad[0] / I,
             "stiffness": RIG.stiffness_nm_per_rad[0] / I, "dead_time_s": RIG.delay_s}
    for key, value in truth.items():
        est = ident.estimates[key]
        lo, hi = est.ci95
        assert lo <= value <= hi, f"{key}: {value} outside {est.ci95} (estimate {est.value})"
    assert ident.estimates["input_gain"].value == pytest.approx(truth["input_gain"], rel=0.02)
    assert ident.estimates["stiffness"].value == pytest.approx(truth["stiffness"], rel=0.02)
    assert ident.estimates["dead_time_s"].value == pytest.approx(RIG.delay_s, abs=1 / RATE)
    assert ident.fit.r2 > 0.99


def test_identify_cli_reads_a_rig_log_in_counts(pitch_log, tmp_path, capsys):
    from design.cli import main

    t, u, counts = pitch_log
    path = tmp_path / "rig_pitch.csv"
    rows = "\n".join(f"{a:.6f},{b:.6f},{int(c)}" for a, b, c in zip(t, u, counts))
    path.write_text("time,input,angle\n" + rows + "\n")
    code = main(["identify", str(path), "--axis", "pitch", "--model", "pendulum",
                 "--angle-units", "counts", "--input-units", "Nm", "--format", "json"])
    assert code == 0
    doc = json.loads(capsys.readouterr().out)
    b = doc["estimates"]["input_gain"]
    lo, hi = b["ci95"]
    assert lo <= 1 / PARAMS.plant.inertia[0] <= hi
    lo, hi = doc["estimates"]["dead_time_s"]["ci95"]
    assert lo <= RIG.delay_s <= hi
