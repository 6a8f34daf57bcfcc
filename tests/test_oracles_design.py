"""Oracle tests of the LQR design (design.designs.lqr): the numbers `hover-design gains` prints.

Oracles: the rig's linear model written out in the test from the motor equations (Eq. 6
driven by tau = M V, linearized at hover, with the restoring stiffness and damping), SciPy's
continuous Riccati solver, and numpy.linalg.eigvals of the full closed loop A - B K. The
reported poles are continuous-time (s-plane) eigenvalues, u = -K x.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg

from design.designs import design_for
from design.designs.lqr import (INPUT_ORDER, QUANSER_STATE_ORDER, control_period, matrices,
                                true_values)
from design.parameters import load_parameters

PARAMS = load_parameters()
STIFF = load_parameters(overrides=["lqr.model_stiffness=true"])
OTHER = load_parameters(overrides=["lqr.q=[100.0, 40.0, 900.0, 3.0, 1.0, 50.0]", "lqr.r=0.5",
                                   "lqr.design_inertia=[0.05, 0.07, 0.2]",
                                   "simulation.rate_hz=500.0"])


def _model_by_hand(params):
    """A, B in the state order of Eq. 7 (pitch, pitch', roll, roll', yaw, yaw'), inputs F B R L."""
    rig, p = params.rig, params.lqr
    kf, kt, arm = rig.kf_n_per_v, rig.kt_nm_per_v, rig.arm_m
    k = rig.stiffness_nm_per_rad if p.model_stiffness else (0.0, 0.0, 0.0)
    c = rig.damping_nms_per_rad if p.model_stiffness else (0.0, 0.0, 0.0)
    A = np.zeros((6, 6))
    B = np.zeros((6, 4))
    rows = ([arm * kf, -arm * kf, 0, 0], [0, 0, arm * kf, -arm * kf], [-kt, -kt, kt, kt])
    for i, J in enumerate(p.design_inertia):
        A[2 * i, 2 * i + 1] = 1.0
        A[2 * i + 1, 2 * i] = -k[i] / J
        A[2 * i + 1, 2 * i + 1] = -c[i] / J
        B[2 * i + 1] = np.array(rows[i]) / J
    quanser_to_eq7 = (4, 0, 2, 5, 1, 3)
    Q = np.zeros((6, 6))
    for iq, ix in enumerate(quanser_to_eq7):
        Q[ix, ix] = p.q[iq]
    R = p.r * np.eye(4)
    P = scipy.linalg.solve_continuous_are(A, B, Q, R)
    K = np.linalg.solve(R, B.T @ P)
    return A, B, K, Q


def _sorted(z):
    z = np.asarray(z, complex)
    return z[np.lexsort((z.imag, z.real))]


@pytest.mark.parametrize("params", [PARAMS, STIFF, OTHER], ids=["paper", "stiffness", "other"])
def test_reported_poles_are_the_eigenvalues_of_a_minus_bk(params):
    A, B, K, _ = _model_by_hand(params)
    full = np.linalg.eigvals(A - B @ K)
    assert np.all(full.real < 0)
    d = design_for("lqr", params)
    reported = []
    for i, a in enumerate(d.axes):
        poles = np.array([complex(re, im) for re, im in a.poles])
        block = (A - B @ K)[2 * i:2 * i + 2, 2 * i:2 * i + 2]
        assert _sorted(poles) == pytest.approx(_sorted(np.linalg.eigvals(block)), rel=1e-7,
                                               abs=1e-9)
        # continuous-time convention: left half plane, not the unit disc of exp(s dt)
        assert all(p.real < 0 for p in poles)
        # the reported pair is the pole pair of the axis' torque law J s^2 + (c + k2) s + k + k1
        J = params.lqr.design_inertia[i]
        kk = params.rig.stiffness_nm_per_rad[i] if params.lqr.model_stiffness else 0.0
        cc = params.rig.damping_nms_per_rad[i] if params.lqr.model_stiffness else 0.0
        k1, k2 = a.K
        assert _sorted(poles) == pytest.approx(
            _sorted(np.roots([J, cc + k2, kk + k1])), rel=1e-7, abs=1e-9)
        reported.extend(poles)
    assert _sorted(reported) == pytest.approx(_sorted(full), rel=1e-7, abs=1e-9)


def test_paper_poles_are_overdamped_on_pitch_roll_and_complex_on_yaw():
    d = design_for("lqr", PARAMS)
    for axis in ("pitch", "roll"):
        (r1, i1), (r2, i2) = d[axis].poles
        assert i1 == 0.0 and i2 == 0.0 and r1 != pytest.approx(r2, rel=1e-3)
    (r1, i1), (r2, i2) = d["yaw"].poles
    assert i1 == pytest.approx(-i2) and abs(i1) > 0.1 and r1 == pytest.approx(r2)


@pytest.mark.parametrize("params", [PARAMS, STIFF, OTHER], ids=["paper", "stiffness", "other"])
def test_gain_table_matches_the_riccati_gain(params):
    A, B, K, Q = _model_by_hand(params)
    d = design_for("lqr", params)
    kf, kt, arm = params.rig.kf_n_per_v, params.rig.kt_nm_per_v, params.rig.arm_m
    M = np.array([[arm * kf, -arm * kf, 0, 0], [0, 0, arm * kf, -arm * kf], [-kt, -kt, kt, kt]])
    Kt = M @ K
    for i, a in enumerate(d.axes):
        cols = [2 * i, 2 * i + 1]
        assert np.array(a.voltage_gain) == pytest.approx(K[:, cols], rel=1e-6, abs=1e-6)
        assert a.K == pytest.approx(tuple(Kt[i, cols]), rel=1e-6)
        assert a.N == a.K[0]
        assert a.q_angle == Q[cols[0], cols[0]] and a.q_rate == Q[cols[1], cols[1]]
        assert a.r == params.lqr.r
        assert a.inertia == params.lqr.design_inertia[i]
        assert a.dt == pytest.approx(1.0 / params.simulation.rate_hz)
    # the printed 4 x 6 matrix is K in Quanser's state order
    Kq = np.array(matrices(d)["K"])
    assert Kq == pytest.approx(K[:, [4, 0, 2, 5, 1, 3]], rel=1e-6, abs=1e-6)
    assert matrices(d)["state_order"] == list(QUANSER_STATE_ORDER)
    assert matrices(d)["input_order"] == list(INPUT_ORDER) == ["V_F", "V_B", "V_R", "V_L"]
    tv = true_values(d, None)
    assert tv["k1"] == tuple(a.K[0] for a in d.axes)
    assert tv["k2"] == tuple(a.K[1] for a in d.axes)
    assert control_period(params.lqr, params.simulation) == pytest.approx(
        1.0 / params.simulation.rate_hz)


def test_zero_entries_are_exact_and_nonzero_entries_are_kept():
    """The round-off clean-up zeroes only entries ~1e-9 of the largest, never a real gain."""
    d = design_for("lqr", OTHER)
    _, _, K, _ = _model_by_hand(OTHER)
    Kq = np.array(matrices(d)["K"])
    ref = K[:, [4, 0, 2, 5, 1, 3]]
    tiny = np.abs(ref) < 1e-9 * np.abs(ref).max()
    assert np.all(Kq[tiny] == 0.0)
    assert np.all(Kq[~tiny] != 0.0)
    # the yaw rate weight is 3 here: its gain column is small but not zero
    assert np.abs(Kq[:, 3]).min() > 0


def test_matrices_shape_law_and_source():
    d = design_for("lqr", PARAMS)
    m = matrices(d)
    assert np.array(m["K"]).shape == (4, 6)
    assert m["law"] == "dV = -K (x - x_ref), V = V_bias + dV"
    assert d.source == PARAMS.source == "paper.toml"


def test_round_off_zeroing_is_relative_to_the_largest_gain():
    """With R tiny the gains are large (~1e4) and the round-off of the zero entries ~1e-9:
    they are still zeroed, because the threshold scales with the largest gain."""
    params = load_parameters(overrides=["lqr.r=1e-6"])
    d = design_for("lqr", params)
    Kq = np.array(matrices(d)["K"])
    assert np.abs(Kq).max() > 1e3
    assert d["pitch"].voltage_gain[2] == (0.0, 0.0) and d["roll"].voltage_gain[0] == (0.0, 0.0)


def _coupled(monkeypatch, eps):
    """Add ``eps`` to the pitch row's roll-angle torque gain (a coupling the guard must see)."""
    import design.designs.lqr as lqr_mod

    real = lqr_mod._glqr.torque_gain

    def torque_gain(*a):
        Kt = [list(row) for row in real(*a)]
        Kt[0][2] += eps
        return Kt

    monkeypatch.setattr(lqr_mod._glqr, "torque_gain", torque_gain)


@pytest.mark.parametrize("params", [PARAMS, load_parameters(overrides=[
    "lqr.q=[0.01, 0.01, 0.01, 0.0, 0.0, 0.0]", "lqr.r=100.0"])], ids=["paper", "small_gains"])
def test_coupling_guard_threshold_is_1e_8_of_the_largest_torque_gain_or_of_one(params,
                                                                               monkeypatch):
    d = design_for("lqr", params)
    scale = max(1.0, max(max(abs(k) for k in a.K) for a in d.axes))
    _coupled(monkeypatch, 0.5e-8 * scale)
    design_for("lqr", params)                              # below the threshold: accepted
    monkeypatch.undo()
    _coupled(monkeypatch, 1.5e-8 * scale)
    with pytest.raises(ValueError, match="lqr: the torque gain couples axis pitch"):
        design_for("lqr", params)
    if params is PARAMS:
        monkeypatch.undo()
        _coupled(monkeypatch, 1e-6 * scale)
        with pytest.raises(ValueError, match="needs diagonal Q"):
            design_for("lqr", params)
