"""``[rig] unit_gain_scale``: a simulated unit whose input gain differs from the model the
controller side knows (sim.plants.rig, issue 20's mismatched rig).

Oracles: the motor equations written out by hand in NumPy (``tau = u_i l K_f (V_F - V_B)``, ...)
against the plant's right-hand side; the allocation's voltages and the applied-torque report
recomputed with and without the factor (they must not change); the default (key absent) against
an explicit ``[1, 1, 1]``, bit for bit.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from design.parameters import ConfigError, load_parameters, parameters_from_dict

PARAMS = load_parameters()
RIG = PARAMS.rig
KF, KT, L = RIG.kf_n_per_v, RIG.kt_nm_per_v, RIG.arm_m
INERTIA = (0.0552, 0.0601, 0.1104)
SCALE = (0.4, 0.7, 1.3)


def _with_scale(rig, scale):
    return dataclasses.replace(rig, unit_gain_scale=None if scale is None else tuple(scale))


def _accel_by_hand(x, v, d, scale):
    """Eq. 6 with the rig's torques ``u_i (M V)_i - k angle - c rate + d`` (NumPy)."""
    k, c = RIG.stiffness_nm_per_rad, RIG.damping_nms_per_rad
    Ix, Iy, Iz = INERTIA
    ph, ph_d, th, th_d, ps, ps_d = x
    tx = scale[0] * L * KF * (v[0] - v[1]) - k[0] * ph - c[0] * ph_d + d[0]
    ty = scale[1] * L * KF * (v[2] - v[3]) - k[1] * th - c[1] * th_d + d[1]
    tz = scale[2] * KT * (v[2] + v[3] - v[0] - v[1]) - k[2] * ps - c[2] * ps_d + d[2]
    return np.array([ph_d, ((Iy - Iz) * th_d * ps_d + tx) / Ix,
                     th_d, ((Iz - Ix) * ph_d * ps_d + ty) / Iy,
                     ps_d, ((Ix - Iy) * ph_d * th_d + tz) / Iz])


def test_the_plant_torque_is_scaled_and_the_allocation_is_not():
    from sim.plants.rig import rig_actuator, rig_parameter_values, rig_plant

    model, unit = RIG, _with_scale(RIG, SCALE)
    plant = rig_plant(unit, INERTIA)
    p1, ps = rig_parameter_values(model, INERTIA), rig_parameter_values(unit, INERTIA)
    rng = np.random.default_rng(3)
    for _ in range(10):
        x, v, d = rng.uniform(-0.5, 0.5, 6), rng.uniform(0, 24, 4), rng.uniform(-0.2, 0.2, 3)
        f = np.array(plant.rhs(x, v, d, ps)).ravel()
        assert f == pytest.approx(_accel_by_hand(x, v, d, SCALE), rel=1e-10, abs=1e-12)
    # acceleration per axis volt (at rest, no disturbance): u_i times the model's
    x0, d0, bias = np.zeros(6), np.zeros(3), np.full(4, RIG.v_bias)
    axis_volt = (np.array([0.5, -0.5, 0, 0]), np.array([0, 0, 0.5, -0.5]),
                 np.array([-0.25, -0.25, 0.25, 0.25]))
    for i, dv in enumerate(axis_volt):
        def accel(p, dv=dv, i=i):
            return float(np.array(plant.rhs(x0, bias + dv, d0, p)).ravel()[2 * i + 1])
        model_gain = [L * KF, L * KF, KT][i] / INERTIA[i]       # rad/s^2 per axis volt
        assert accel(p1) == pytest.approx(model_gain, rel=1e-12)
        assert accel(ps) == pytest.approx(SCALE[i] * model_gain, rel=1e-12)
    # the allocation's voltages and the applied-torque estimate do not know the factor
    act = rig_actuator(delay=3, v_bias=RIG.v_bias)
    for _ in range(10):
        tau = rng.uniform(-0.3, 0.3, 3)
        xa = rng.uniform(0, 24, act.na)
        v1, xa1 = (np.asarray(o, float) for o in act.step(tau, xa, p1))
        vs, xas = (np.asarray(o, float) for o in act.step(tau, xa, ps))
        np.testing.assert_array_equal(v1, vs)
        np.testing.assert_array_equal(xa1, xas)
        np.testing.assert_array_equal(np.asarray(act.report(xa, p1), float),
                                      np.asarray(act.report(xa, ps), float))


def test_the_parameters_are_appended_and_the_default_is_one():
    from sim.export.ccode import RIG_NAMES
    from sim.plants.rig import PARAMETER_NAMES, rig_parameter_values, unit_gain_scale

    assert PARAMETER_NAMES[-3:] == tuple(f"rig.unit_gain_scale[{i}]" for i in range(3))
    assert all(f"rig.{n}" in PARAMETER_NAMES[:-3] for n in RIG_NAMES)
    assert unit_gain_scale(RIG) == (1.0, 1.0, 1.0) and RIG.unit_gain_scale is None
    p0 = rig_parameter_values(RIG, INERTIA)
    p1 = rig_parameter_values(_with_scale(RIG, (1.0, 1.0, 1.0)), INERTIA)
    ps = rig_parameter_values(_with_scale(RIG, SCALE), INERTIA)
    np.testing.assert_array_equal(p0, p1)
    np.testing.assert_array_equal(ps[:-3], p0[:-3])
    np.testing.assert_array_equal(ps[-3:], SCALE)


def test_an_explicit_one_runs_bit_for_bit_like_the_absent_key():
    from sim.studies.scenarios import run_scenario

    ones = dataclasses.replace(PARAMS, rig=_with_scale(RIG, (1.0, 1.0, 1.0)))
    a = run_scenario("lqr", PARAMS, plant="rig", duration=2.0)
    b = run_scenario("lqr", ones, plant="rig", duration=2.0)
    np.testing.assert_array_equal(a.x, b.x)
    np.testing.assert_array_equal(a.u_cmd, b.u_cmd)
    c = run_scenario("lqr", dataclasses.replace(PARAMS, rig=_with_scale(RIG, SCALE)),
                     plant="rig", duration=2.0)
    assert not np.array_equal(a.x, c.x)                      # the factor does reach the plant


def test_the_controller_side_does_not_know_it():
    from design.authority import torque_authority
    from design.designs import design_for
    from sim.export.ccode import _rig_values

    unit = dataclasses.replace(PARAMS, rig=_with_scale(RIG, SCALE))
    assert torque_authority(unit.rig) == torque_authority(RIG)
    assert _rig_values(unit) == _rig_values(PARAMS)            # the C export's rig defaults
    lqr0 = design_for("lqr", PARAMS.for_plant("rig"))
    lqr1 = design_for("lqr", unit.for_plant("rig"))
    assert lqr0 == lqr1


def test_the_key_is_validated():
    with pytest.raises(ConfigError, match=r"rig\.unit_gain_scale\[0\]: must be > 0\.01"):
        parameters_from_dict({"rig": {"unit_gain_scale": [0.01, 1.0, 1.0]}}, overlay=True)
    with pytest.raises(ConfigError, match=r"rig\.unit_gain_scale: expected 3 values"):
        parameters_from_dict({"rig": {"unit_gain_scale": [0.5, 0.5]}}, overlay=True)
    ok = parameters_from_dict({"rig": {"unit_gain_scale": [0.4, 1.0, 100.0]}}, overlay=True)
    assert ok.rig.unit_gain_scale == (0.4, 1.0, 100.0)
    assert "unit_gain_scale" not in PARAMS.to_dict()["rig"]    # absent stays absent
