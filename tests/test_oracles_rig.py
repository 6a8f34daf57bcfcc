"""Oracle tests of the rig's actuator, sensor, plant and dead time (sim.plants.rig), step by step.

Oracles: a NumPy model written here from the rig's documented equations: the allocation
``V = V_bias + M^+ tau`` (pseudo-inverse by numpy.linalg.pinv of the mixing written out from
the motor equations), the amplifier clip, a shift register for the delay, the encoder
quantization ``round(angle / lsb) lsb`` and the backward-Euler filtered derivative
``r[k] = (r[k-1] + w_c (q[k] - q[k-1])) / (1 + w_c T)``; Euler's equations at a state with
one axis moving; the motor lag ``V_m' = (V - V_m) / T_m``.  Dead times that are not whole
numbers of plant steps are rounded to the nearest step.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from design.parameters import load_parameters
from sim.plants.rig import (PARAMETER_NAMES, delay_steps, max_axis_torques, motor_torques,
                     rig_actuator, rig_parameter_values, rig_plant, rig_sensor)

PARAMS = load_parameters()
RIG = PARAMS.rig
INERTIA = (0.0552, 0.0552, 0.1104)
RNG = np.random.default_rng(7)


def _mixing(kf, kt, arm):
    return np.array([[arm * kf, -arm * kf, 0.0, 0.0],
                     [0.0, 0.0, arm * kf, -arm * kf],
                     [-kt, -kt, kt, kt]])


def _p(**changes):
    p = rig_parameter_values(RIG, INERTIA)
    for k, v in changes.items():
        p[PARAMETER_NAMES.index(k)] = v
    return p


# ---------------------------------------------------------------------------- dead time
@pytest.mark.parametrize("delay_s,dt,steps", [
    (0.29, 0.01, 29),          # 28.999999999999996: rounds, never truncates
    (0.06, 0.0005, 120),
    (0.0612, 0.005, 12),       # 12.24
    (0.0638, 0.005, 13),       # 12.76
    (0.0625, 0.005, 13),       # 12.5: halves round up
    (0.0125, 0.005, 3),        # 2.5: halves round up (not to the even 2)
    (0.0024, 0.005, 0),        # 0.48
    (0.0026, 0.005, 1),        # 0.52
    (0.0, 0.001, 0),
    (0.007, 0.002, 4),         # 3.5
])
def test_dead_time_in_plant_steps_rounds_to_the_nearest_step(delay_s, dt, steps):
    assert delay_steps(delay_s, dt) == steps
    assert isinstance(delay_steps(delay_s, dt), int)
    assert abs(delay_steps(delay_s, dt) * dt - delay_s) <= dt / 2 + 1e-12


# ----------------------------------------------------------------------------- actuator
def _run_actuator(act, taus, p):
    xa = np.array(act.xa0, float)
    out = []
    for tau in taus:
        v, xa = act.step(tau, xa, p)
        out.append(np.array(v, float).ravel())
        xa = np.array(xa, float).ravel()
    return np.array(out)


@pytest.mark.parametrize("delay", [0, 1, 3])
def test_actuator_allocates_clips_and_delays_like_a_numpy_model(delay):
    kf, kt, arm = RIG.kf_n_per_v, RIG.kt_nm_per_v, RIG.arm_m
    bias, vmin, vmax = 3.0, 0.5, 12.0
    p = _p(**{"rig.v_bias": bias, "rig.v_min": vmin, "rig.v_max": vmax})
    act = rig_actuator(delay=delay, v_bias=bias)
    assert act.na == 4 * delay + 4 and np.all(np.array(act.xa0) == bias)
    taus = np.random.default_rng(12).normal(scale=[0.08, 0.08, 0.005], size=(12, 3))
    taus[3] = [5.0, -5.0, 0.3]         # saturates both ends
    got = _run_actuator(act, taus, p)
    Mp = np.linalg.pinv(_mixing(kf, kt, arm))
    want = np.clip(bias + taus @ Mp.T, vmin, vmax)
    line = [np.full(4, bias)] * delay + list(want)    # shift register, bias before the start
    assert got == pytest.approx(np.array(line[:len(taus)]), rel=1e-12, abs=1e-12)
    # unclipped commands are reproduced by the mixing exactly: M (V - bias) = tau
    free = np.all((want > vmin) & (want < vmax), axis=1)
    assert free.sum() >= 8
    assert (want[free] - bias) @ _mixing(kf, kt, arm).T == pytest.approx(taus[free], abs=1e-12)
    assert np.any(want == vmin) and np.any(want == vmax)
    assert act.command_names == ("tau_x.cmd", "tau_y.cmd", "tau_z.cmd")
    volts = ("V_F", "V_B", "V_R", "V_L")
    assert act.state_names == tuple(f"delay[{k}].{v}" for k in range(delay) for v in volts) \
        + tuple(f"allocated.{v}" for v in volts)


def test_actuator_rejects_bad_delays():
    for bad in (-1, 1.5, True, "2"):
        with pytest.raises(ValueError, match="delay: expected an int >= 0"):
            rig_actuator(delay=bad)
    assert rig_actuator(delay=np.int64(2)).na == 12


def test_clip_bounds_on_both_sides():
    p = _p(**{"rig.v_bias": 2.0, "rig.v_min": 0.0, "rig.v_max": 24.0})
    act = rig_actuator(delay=0, v_bias=2.0)
    lk = RIG.arm_m * RIG.kf_n_per_v
    # V_F = 2 + tau_x / (2 l Kf): exactly 24 at tau_x = 44 l Kf, exactly 0 at -4 l Kf
    v = _run_actuator(act, [[44 * lk, 0, 0], [44.2 * lk, 0, 0], [-4 * lk, 0, 0],
                            [-4.2 * lk, 0, 0]], p)
    assert v[0, 0] == pytest.approx(24.0) and v[1, 0] == 24.0
    assert v[2, 0] == pytest.approx(0.0, abs=1e-12) and v[3, 0] == 0.0
    assert v[0, 1] == 0.0 and v[1, 1] == 0.0          # V_B = 2 - 22 l Kf ... clipped at 0


# ------------------------------------------------------------------------------- sensor
def _sensor_by_hand(angles_true, noise, T, counts, fc, quantize=True):
    lsb = 2 * math.pi / counts
    wc = 2 * math.pi * fc
    q_prev, r_prev = np.zeros(3), np.zeros(3)
    out = []
    for a, n in zip(angles_true, noise):
        q = a + n
        if quantize:
            q = np.floor(q / lsb + 0.5) * lsb
        r = (r_prev + wc * (q - q_prev)) / (1 + wc * T)
        out.append(np.column_stack([q, r]).ravel())
        q_prev, r_prev = q, r
    return np.array(out)


@pytest.mark.parametrize("quantize,counts,fc", [(True, 8192, 50.0), (True, 1000, 20.0),
                                                (False, 8192, 5.0)])
def test_sensor_quantizes_and_filters_like_a_numpy_model(quantize, counts, fc):
    T = 1e-3
    sensor = rig_sensor(control_dt=T, quantize=quantize)
    p = _p(**{"rig.counts_per_rev": float(counts), "rig.rate_filter_hz": fc})
    n = 200
    t = np.arange(n) * T
    angles = np.column_stack([0.3 * np.sin(5 * t), -0.2 * np.cos(3 * t) + 0.2, 0.01 * t])
    noise = RNG.normal(scale=1e-4, size=(n, 3))
    xs = np.zeros(6)
    got = []
    for a, nz in zip(angles, noise):
        x = np.array([a[0], 9.0, a[1], 9.0, a[2], 9.0])    # true rates never reach y
        y, xs = sensor.measure(x, nz, xs, p)
        got.append(np.array(y, float).ravel())
        xs = np.array(xs, float).ravel()
    want = _sensor_by_hand(angles, noise, T, counts, fc, quantize)
    assert np.array(got) == pytest.approx(want, rel=1e-12, abs=1e-12)
    assert sensor.measurement_names == ("phi", "phi_dot", "theta", "theta_dot", "psi",
                                        "psi_dot")


def test_quantization_rounds_to_the_nearest_count():
    sensor = rig_sensor(control_dt=1e-3)
    p = _p(**{"rig.counts_per_rev": 8.0})
    lsb = 2 * math.pi / 8
    for a, q in ((0.49 * lsb, 0.0), (0.51 * lsb, lsb), (-0.51 * lsb, -lsb),
                 (-0.49 * lsb, 0.0), (2.6 * lsb, 3 * lsb)):
        y, _ = sensor.measure([a, 0, a, 0, a, 0], [0, 0, 0], np.zeros(6), p)
        assert np.array(y, float).ravel()[[0, 2, 4]] == pytest.approx([q] * 3, abs=1e-15)


def test_sensor_rejects_bad_periods():
    for bad in (0.0, -1e-3, math.inf, math.nan):
        with pytest.raises(ValueError, match="control_dt: expected a period > 0"):
            rig_sensor(control_dt=bad)


# -------------------------------------------------------------------------------- plant
def test_plant_rhs_is_the_voltage_driven_euler_equations_with_stiffness():
    kf, kt, arm = RIG.kf_n_per_v, RIG.kt_nm_per_v, RIG.arm_m
    k, c = RIG.stiffness_nm_per_rad, RIG.damping_nms_per_rad
    plant = rig_plant(RIG, INERTIA, motor_lag=False)
    p = rig_parameter_values(RIG, INERTIA)
    V = np.array([3.0, 1.5, 2.5, 2.0])
    d = np.array([0.01, -0.02, 0.003])
    tau = _mixing(kf, kt, arm) @ V
    for axis in range(3):
        x = np.zeros(6)
        x[2 * axis], x[2 * axis + 1] = 0.1, -0.3      # only this axis moves
        xdot = np.array(plant.rhs(x, V, d, p), float).ravel()
        acc = (tau[axis] + d[axis] - k[axis] * 0.1 - c[axis] * -0.3) / INERTIA[axis]
        assert xdot[2 * axis] == pytest.approx(-0.3)
        assert xdot[2 * axis + 1] == pytest.approx(acc, rel=1e-9)
    assert plant.parameter_names == PARAMETER_NAMES and plant.nx == 6


def test_motor_lag_is_first_order_and_drives_the_body():
    lag = 0.02
    rig = type(RIG)(**{**RIG.__dict__, "motor_lag_s": lag})
    plant = rig_plant(rig, INERTIA)
    assert plant.nx == 10
    p = rig_parameter_values(rig, INERTIA)
    V = np.array([5.0, 1.0, 2.0, 2.0])
    Vm = np.array([2.0, 2.0, 3.0, 1.0])
    x = np.concatenate([np.zeros(6), Vm])
    xdot = np.array(plant.rhs(x, V, np.zeros(3), p), float).ravel()
    assert xdot[6:] == pytest.approx((V - Vm) / lag)
    tau = _mixing(RIG.kf_n_per_v, RIG.kt_nm_per_v, RIG.arm_m) @ Vm     # the motors' voltages
    assert xdot[[1, 3, 5]] == pytest.approx(tau / np.array(INERTIA), rel=1e-9)
    assert rig_plant(rig, INERTIA, motor_lag=False).nx == 6


def test_parameter_vector_order_and_torque_helpers():
    p = rig_parameter_values(RIG, (1.0, 2.0, 3.0))
    assert len(p) == len(PARAMETER_NAMES)
    named = dict(zip(PARAMETER_NAMES, p))
    assert named["inertia[1]"] == 2.0 and named["rig.v_max"] == RIG.v_max
    assert named["rig.stiffness_nm_per_rad[0]"] == RIG.stiffness_nm_per_rad[0]
    assert named["rig.damping_nms_per_rad[2]"] == RIG.damping_nms_per_rad[2]
    assert named["rig.counts_per_rev"] == RIG.counts_per_rev
    assert named["rig.rate_filter_hz"] == RIG.rate_filter_hz
    V = RNG.uniform(0, 24, size=(5, 4))
    M = _mixing(RIG.kf_n_per_v, RIG.kt_nm_per_v, RIG.arm_m)
    assert motor_torques(V, RIG) == pytest.approx(V @ M.T)
    # the largest |(M V)_i| over the box, by brute force over its corners
    corners = np.array(np.meshgrid(*[[RIG.v_min, RIG.v_max]] * 4)).reshape(4, -1).T
    best = np.abs(corners @ M.T).max(axis=0)
    assert max_axis_torques(RIG) == pytest.approx(tuple(best), rel=1e-12)


def test_block_interfaces_names_and_defaults():
    """The names a result, a log or a C export shows: blocks, ports, states, axes."""
    act = rig_actuator()
    assert act.na == 4 and act.name == "rig"
    assert rig_actuator(delay=1).xa0.tolist() == [2.0] * 8
    assert act.step.name() == "rig_actuator"
    assert act.step.name_in() == ["u_cmd", "xa", "p"] and act.step.name_out() == ["u", "xa_next"]
    sensor = rig_sensor(control_dt=1e-3)
    assert sensor.name == "encoders"
    assert sensor.measure.name() == "rig_sensor"
    assert sensor.measure.name_in() == ["x", "noise", "xs", "p"]
    assert sensor.measure.name_out() == ["y", "xs_next"]
    assert sensor.state_names == ("pitch.angle_prev", "roll.angle_prev", "yaw.angle_prev",
                                  "pitch.rate_prev", "roll.rate_prev", "yaw.rate_prev")
    plant = rig_plant(RIG, INERTIA, motor_lag=True)
    assert plant.name == "rig"
    assert plant.rhs.name() == "rig_rhs"
    assert plant.rhs.name_in() == ["x", "u", "d", "p"] and plant.rhs.name_out() == ["xdot"]
    assert plant.state_axes == ("pitch", "pitch", "roll", "roll", "yaw", "yaw") + (None,) * 4
    assert plant.input_axes == (None,) * 4
    assert plant.state_names[6:] == ("motor.V_F", "motor.V_B", "motor.V_R", "motor.V_L")
    assert rig_plant(RIG, INERTIA, motor_lag=False).state_axes == (
        "pitch", "pitch", "roll", "roll", "yaw", "yaw")


def test_axis_torque_bounds_with_a_nonzero_lower_voltage():
    rig = type(RIG)(**{**RIG.__dict__, "v_min": 1.0, "v_max": 13.0})
    M = _mixing(rig.kf_n_per_v, rig.kt_nm_per_v, rig.arm_m)
    corners = np.array(np.meshgrid(*[[rig.v_min, rig.v_max]] * 4)).reshape(4, -1).T
    assert max_axis_torques(rig) == pytest.approx(tuple(np.abs(corners @ M.T).max(axis=0)),
                                                  rel=1e-12)
