"""The rig's torque authority (design.authority) from first principles, and the disturbance
step the rig runs (a fraction of it; refused above it).

Oracles: the rig's own actuator (sim.plants.rig.rig_actuator: allocation, clipping) probed by
bisection for the largest torque it passes unclipped; SciPy's linprog for the largest torque
over the voltage box with the other two torques zero; the hand formulas of the mixing.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from scipy.optimize import linprog

from design.authority import AuthorityError, rig_disturbance, torque_authority
from design.parameters import load_parameters
from generated import rig as grig

PARAMS = load_parameters()
RIGS = [PARAMS.rig,
        dataclasses.replace(PARAMS.rig, v_bias=15.0),                    # the top head limits
        dataclasses.replace(PARAMS.rig, kf_n_per_v=0.04752, kt_nm_per_v=0.00144, v_min=1.0)]


def _applied(rig, tau):
    """Torques the motors give for command ``tau``: the rig actuator's clipped voltages, M V."""
    from sim.plants.rig import rig_actuator, rig_parameter_values

    act = rig_actuator(delay=0, v_bias=rig.v_bias)
    p = rig_parameter_values(rig, (0.0552, 0.0552, 0.1104))
    v, _ = act.step(np.asarray(tau, float), np.zeros(0), p)
    return np.array(grig.motor_torques(np.array(v).ravel(), rig.kf_n_per_v, rig.kt_nm_per_v,
                                       rig.arm_m), float)


@pytest.mark.parametrize("k", range(len(RIGS)))
def test_authority_is_the_largest_torque_the_actuator_passes_unclipped(k):
    rig = RIGS[k]
    auth = torque_authority(rig)
    for i, a in enumerate(auth):
        lo, hi = 0.0, 10.0
        for _ in range(60):                                 # bisection on the real actuator
            mid = 0.5 * (lo + hi)
            for sign in (1.0, -1.0):
                tau = np.zeros(3)
                tau[i] = sign * mid
                if not np.allclose(_applied(rig, tau), tau, rtol=0, atol=1e-12):
                    hi = mid
                    break
            else:
                lo = mid
        assert a.authority_nm == pytest.approx(lo, rel=1e-9)


@pytest.mark.parametrize("k", range(len(RIGS)))
def test_hand_formulas_and_box_limit_by_linear_programming(k):
    rig = RIGS[k]
    head = min(rig.v_max - rig.v_bias, rig.v_bias - rig.v_min)
    auth = torque_authority(rig)
    assert auth[0].authority_nm == pytest.approx(2 * rig.arm_m * rig.kf_n_per_v * head)
    assert auth[1].authority_nm == pytest.approx(2 * rig.arm_m * rig.kf_n_per_v * head)
    assert auth[2].authority_nm == pytest.approx(4 * rig.kt_nm_per_v * head)
    args = (rig.kf_n_per_v, rig.kt_nm_per_v, rig.arm_m)
    M = np.array([grig.motor_torques(np.eye(4)[c], *args) for c in range(4)], float).T
    for i in range(3):
        others = [j for j in range(3) if j != i]
        res = linprog(-M[i], A_eq=M[others], b_eq=np.zeros(2),
                      bounds=[(rig.v_min, rig.v_max)] * 4, method="highs")
        assert res.status == 0
        assert auth[i].box_limit_nm == pytest.approx(-res.fun, rel=1e-9)
        assert auth[i].box_limit_nm > auth[i].authority_nm


def test_the_paper_rig_numbers_and_their_arithmetic():
    a = torque_authority(PARAMS.rig)
    assert a[0].authority_nm == pytest.approx(2 * 0.197 * 0.1188 * 2.0)    # 0.0936 N m
    assert a[2].authority_nm == pytest.approx(4 * 0.0036 * 2.0)            # 0.0288 N m
    assert a[0].arithmetic == ("2 l K_f min(v_max - v_bias, v_bias - v_min) = 2 x 0.197 m x "
                               "0.1188 N/V x min(22, 2) V = 0.09361 N m")


def test_the_rig_disturbance_is_the_stated_fraction_with_the_record_s_sign():
    rec = PARAMS.scenario("mrac_dr").disturbance
    got = rig_disturbance(PARAMS.rig, rec)
    a = torque_authority(PARAMS.rig)[0]
    assert got.torque_nm == pytest.approx(rec.fraction_of_authority * a.authority_nm)
    neg = rig_disturbance(PARAMS.rig, dataclasses.replace(rec, torque_nm=-1.0,
                                                           fraction_of_authority=0.25))
    assert neg.torque_nm == pytest.approx(-0.25 * a.authority_nm)
    assert "0.04681 N m = 0.5 x 0.09361 N m" in got.text
    with pytest.raises(AuthorityError, match=r"fraction_of_authority = 1.5: a 0.1404 N m pitch "
                                             r"step cannot be rejected"):
        rig_disturbance(PARAMS.rig, dataclasses.replace(rec, fraction_of_authority=1.5))


def test_paper_plants_keep_the_record_s_torque_and_the_rig_gets_the_fraction():
    from sim.studies.scenarios import scenario_disturbance

    assert scenario_disturbance("mrac_dr", PARAMS) == ("pitch", 1.0, 30.0)
    axis, torque, t0 = scenario_disturbance("mrac_dr", PARAMS, plant="rig")
    assert (axis, t0) == ("pitch", 30.0)
    assert torque == pytest.approx(0.5 * torque_authority(PARAMS.rig)[0].authority_nm)
    p = load_parameters(overrides=["scenario.mrac_dr.disturbance.fraction_of_authority=0.2"])
    assert scenario_disturbance("mrac_dr", p, plant="rig")[1] == pytest.approx(
        0.2 * torque_authority(PARAMS.rig)[0].authority_nm)


def test_a_step_above_authority_is_refused_with_one_line_and_exit_2(capsys, tmp_path):
    from sim.commands.hover_sim import main

    code = main(["run", "mrac_dr", "--plant", "rig", "--duration", "1", "--no-figures",
                 "--out", str(tmp_path / "o"),
                 "--set", "scenario.mrac_dr.disturbance.fraction_of_authority=1.5"])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2
    assert len(err) == 1 and "cannot be rejected on the rig" in err[0]
    assert "2 x 0.197 m x 0.1188 N/V x min(22, 2) V = 0.09361 N m" in err[0]
    assert not math.isnan(float(err[0].split("a ")[1].split(" N m")[0]))
