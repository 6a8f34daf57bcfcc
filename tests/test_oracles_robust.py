"""Oracle tests of the robust design's numbers (design.robust): region check, LMIs, specs.

Oracles: the roots of the closed-loop polynomial ``I s^2 + k2 s + k1`` (numpy.roots) at the
inertias the check states (both ends and SAMPLES geometric points), the overshoot of a
second-order system of damping zeta, exp(-pi zeta / sqrt(1 - zeta^2)), the LMIs evaluated at
hand-built points that violate exactly one of them, and the rig's torque map
(generated.rig.motor_torques). Gains are chosen with distinct real (overdamped) poles, where
the slowest pole sets the decay rate, as well as complex ones.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from design import robust as rb
from design.parameters import load_parameters
from generated import rig as grig

PARAMS = load_parameters()


@pytest.fixture(autouse=True)
def _fresh_solutions():
    """solve_robust memoizes its solutions: each test solves its LMIs itself (so that a test
    checks the solver run it asks for, not one cached by an earlier test or process)."""
    rb._solve_cached.cache_clear()
    yield


def _spec(**kw):
    base = dict(axis="pitch", inertia_min=0.04, inertia_max=0.08, po_pct=10.0, ts_s=1.0)
    base.update(kw)
    return rb.RobustSpec(**base)


def _grid(spec):
    return np.geomspace(spec.inertia_min, spec.inertia_max, rb.SAMPLES + 2)


def _worst_by_hand(K, inertias):
    k1, k2 = K
    decay, damping, mag = [], [], []
    for inertia in inertias:
        s = np.roots([inertia, k2, k1])
        decay.append(min(-s.real))
        damping.append(min(-s.real / np.abs(s)))
        mag.append(max(np.abs(s)))
    return np.array(decay), np.array(damping), np.array(mag)


# overdamped over the whole interval (k2^2 > 4 I k1), complex over the whole interval
OVERDAMPED = (2.0, 1.5)        # I = 0.04..0.08: poles about -1.4 and -36..-17
COMPLEX = (6.0, 0.6)           # poles -7.5 +- 10.0j at I = 0.04


@pytest.mark.parametrize("K", [OVERDAMPED, COMPLEX], ids=["overdamped", "complex"])
def test_worst_case_is_the_slowest_pole_over_the_stated_grid(K):
    spec = _spec()
    w = rb.check_region(K, spec)
    grid = _grid(spec)
    decay, damping, mag = _worst_by_hand(K, grid)
    assert w.samples == rb.SAMPLES + 2 == grid.size
    assert w.decay_rate == pytest.approx(decay.min(), rel=1e-9)
    assert w.min_damping == pytest.approx(damping.min(), rel=1e-9)
    assert w.max_abs_pole == pytest.approx(mag.max(), rel=1e-9)
    assert w.inertia_decay == pytest.approx(grid[decay.argmin()], rel=1e-12)
    assert w.inertia_damping == pytest.approx(grid[damping.argmin()], rel=1e-12)
    if K is OVERDAMPED:
        # the slowest and the fastest pole differ: the decay is the slow one's
        s = np.roots([spec.inertia_max, K[1], K[0]])
        assert np.all(s.imag == 0) and abs(s[0] - s[1]) > 10
        assert w.decay_rate < 2.0 and w.min_damping == pytest.approx(1.0)
        assert w.max_abs_pole > 15


def test_decay_worst_inertia_for_overdamped_gains_is_the_smallest_inertia():
    # slow pole -(k2 - sqrt(k2^2 - 4 I k1)) / (2 I) moves towards 0 as I falls
    spec = _spec()
    w = rb.check_region(OVERDAMPED, spec)
    k1, k2 = OVERDAMPED
    I = spec.inertia_min
    slow = (k2 - math.sqrt(k2 ** 2 - 4 * I * k1)) / (2 * I)
    assert w.decay_rate == pytest.approx(slow, rel=1e-9)
    assert w.inertia_decay == pytest.approx(spec.inertia_min)


@pytest.mark.parametrize("K", [OVERDAMPED, COMPLEX], ids=["overdamped", "complex"])
def test_region_verdict_on_both_sides_of_each_bound(K):
    decay, damping, mag = _worst_by_hand(K, _grid(_spec()))
    d, z, m = decay.min(), damping.min(), mag.max()
    zeta_po = lambda zeta: 100.0 * math.exp(-math.pi * zeta / math.sqrt(1 - zeta ** 2))
    # decay: ts = 4 / alpha
    assert rb.check_region(K, _spec(ts_s=4.0 / (d * 0.99), po_pct=99.0)).in_region
    assert not rb.check_region(K, _spec(ts_s=4.0 / (d * 1.01), po_pct=99.0)).in_region
    # magnitude
    loose = dict(ts_s=4.0 / (d * 0.5), po_pct=99.0)
    assert rb.check_region(K, _spec(max_wn=m * 1.01, **loose)).in_region
    assert not rb.check_region(K, _spec(max_wn=m * 0.99, **loose)).in_region
    if z < 0.999:
        # damping: PO of a slightly lower and a slightly higher zeta_min
        assert rb.check_region(K, _spec(ts_s=loose["ts_s"], po_pct=zeta_po(z * 0.99))).in_region
        assert not rb.check_region(K, _spec(ts_s=loose["ts_s"],
                                            po_pct=zeta_po(min(z * 1.01, 0.999)))).in_region


def test_region_tolerance_is_relative_1e_6():
    K = COMPLEX
    decay, _, mag = _worst_by_hand(K, _grid(_spec()))
    d, m = decay.min(), mag.max()
    loose = dict(po_pct=99.0)
    assert rb.check_region(K, _spec(ts_s=4.0 / (d * (1 + 0.5e-6)), **loose)).in_region
    assert not rb.check_region(K, _spec(ts_s=4.0 / (d * (1 + 2e-6)), **loose)).in_region
    ts = 4.0 / (0.5 * d)
    # damping: zeta_min a hair above the worst damping (within 1e-6) is accepted, beyond is not
    _, damping, _ = _worst_by_hand(K, _grid(_spec()))
    z = damping.min()
    po = lambda zeta: 100.0 * math.exp(-math.pi * zeta / math.sqrt(1 - zeta ** 2))
    assert rb.check_region(K, _spec(ts_s=ts, po_pct=po(z * (1 + 0.5e-6)))).in_region
    assert not rb.check_region(K, _spec(ts_s=ts, po_pct=po(z * (1 + 2e-6)))).in_region
    assert rb.check_region(K, _spec(ts_s=ts, po_pct=99.0, max_wn=m * (1 - 0.5e-6))).in_region
    assert not rb.check_region(K, _spec(ts_s=ts, po_pct=99.0, max_wn=m * (1 - 2e-6))).in_region


def test_single_inertia_interval_and_peak_bound():
    spec = _spec(inertia_min=0.05, inertia_max=0.05, step_rad=0.3)
    w = rb.check_region(COMPLEX, spec)
    assert w.samples == 1 and w.inertia_decay == 0.05
    s = np.roots([0.05, COMPLEX[1], COMPLEX[0]])
    assert w.decay_rate == pytest.approx(-s.real.max())
    # without X: |k1| step; with X: sqrt(K X K^T) step
    assert w.peak_input_bound_nm == pytest.approx(abs(COMPLEX[0]) * 0.3)
    X = np.array([[2.0, -0.3], [-0.3, 0.5]])
    Kv = np.array(COMPLEX)
    w = rb.check_region(COMPLEX, spec, X=X)
    assert w.peak_input_bound_nm == pytest.approx(math.sqrt(Kv @ X @ Kv) * 0.3)
    small = np.array([0.2, 0.1])                    # K X K^T < 1: no floor at 1
    assert rb.check_region(small, spec, X=X).peak_input_bound_nm == pytest.approx(
        math.sqrt(small @ X @ small) * 0.3)
    assert rb.check_region((-2.0, 0.5), spec, X=X).peak_input_bound_nm == pytest.approx(
        math.sqrt(np.array([-2.0, 0.5]) @ X @ np.array([-2.0, 0.5])) * 0.3)


def test_closed_loop_poles_are_the_roots_of_the_axis_polynomial():
    for K in (OVERDAMPED, COMPLEX, (0.3, -0.1)):
        got = rb.closed_loop_poles(K, [0.04, 0.1])
        for row, inertia in zip(got, (0.04, 0.1)):
            ref = np.roots([inertia, K[1], K[0]])
            assert np.sort_complex(row) == pytest.approx(np.sort_complex(ref), rel=1e-9)


# ------------------------------------------------------------------------------------- LMIs
def _symmetric_point():
    X = np.array([[1.3, -0.7], [-0.7, 2.9]])
    Y = np.array([0.8, 1.9])
    return X, Y


@pytest.mark.parametrize("wn,umax", [(None, None), (40.0, 3.0)])
def test_every_lmi_matrix_is_symmetric_as_built(wn, umax):
    X, Y = _symmetric_point()
    mats = rb.lmi_matrices(_spec(max_wn=wn, max_torque_nm=umax), X, Y, 0.7)
    expected = {"X>0", "decay@0.04", "decay@0.08", "sector@0.04", "sector@0.08", "step", "input"}
    if wn is not None:
        expected |= {"disk@0.04", "disk@0.08"}
    if umax is not None:
        expected |= {"mu"}
    assert set(mats) == expected
    for name, m in mats.items():
        assert m.shape[0] == m.shape[1], name
        assert np.array_equal(m, m.T), name


def _lmi_point(spec, K, X=None, mu=None):
    X = np.eye(2) if X is None else np.asarray(X, float)
    Y = np.asarray(K, float) @ X
    mu = float(np.asarray(K) @ X @ np.asarray(K)) * 1.01 if mu is None else mu
    return rb.lmi_matrices(spec, X, Y, mu)


def _max_eig(m):
    return np.linalg.eigvalsh(m).max()


def test_a_solved_point_satisfies_every_lmi_and_known_points_violate_each():
    spec = _spec(max_wn=60.0, max_torque_nm=40.0, step_rad=math.radians(10))
    g = rb.solve_robust(spec)
    X, Y = np.array(g.X), np.array(g.Y)
    ok = rb.lmi_matrices(spec, X, Y, g.mu)
    scale = max(1.0, np.abs(X).max())
    assert all(_max_eig(m) <= 1e-7 * scale for m in ok.values()), \
        {k: _max_eig(m) for k, m in ok.items()}
    assert np.asarray(Y) @ np.linalg.inv(X) == pytest.approx(np.array(g.K), rel=1e-9)
    # X not positive definite
    assert _max_eig(rb.lmi_matrices(spec, -np.eye(2), Y, g.mu)["X>0"]) > 0
    # K = 0: the double integrator does not decay, nor lie in the sector
    bad = rb.lmi_matrices(spec, np.eye(2), np.zeros(2), g.mu)
    for v in (spec.inertia_min, spec.inertia_max):
        assert _max_eig(bad[f"decay@{v:g}"]) > 0 and _max_eig(bad[f"sector@{v:g}"]) > 0
    # a gain that is fast but barely damped (k2 tiny): decay fails at decay rate 4, sector fails
    K = np.array([10.0, 0.01])
    Xl = np.linalg.inv(np.array([[10.0, 0.0], [0.0, 0.05]]))   # a scaled Lyapunov shape
    m = _lmi_point(spec, K, X=Xl)
    assert _max_eig(m["sector@0.04"]) > 0 and _max_eig(m["decay@0.04"]) > 0
    # a huge gain leaves the disk of radius 60
    K = np.array([4000.0, 20.0])
    m = _lmi_point(spec, K, X=np.array([[1.0, -40.0], [-40.0, 4000.0]]))
    assert _max_eig(m["disk@0.04"]) > 0
    # the step [1, 0] outside the ellipsoid of X = 0.5 I
    assert _max_eig(rb.lmi_matrices(spec, 0.5 * np.eye(2), Y, g.mu)["step"]) > 0
    assert _max_eig(rb.lmi_matrices(spec, 1.5 * np.eye(2), Y, g.mu)["step"]) < 0
    # mu below K X K^T breaks the input LMI, above it satisfies it
    kxk = float(np.array(g.K) @ X @ np.array(g.K))
    assert _max_eig(rb.lmi_matrices(spec, X, Y, kxk * 0.99)["input"]) > 0
    assert _max_eig(rb.lmi_matrices(spec, X, Y, kxk * 1.01)["input"]) < 1e-12
    # the bound mu <= (u_max / step)^2 on both sides
    cap = (40.0 / math.radians(10)) ** 2
    assert rb.lmi_matrices(spec, X, Y, cap * 1.001)["mu"][0, 0] > 0
    assert rb.lmi_matrices(spec, X, Y, cap * 0.999)["mu"][0, 0] < 0
    # strictness eps enters the region LMIs
    e0 = rb.lmi_matrices(spec, X, Y, g.mu, eps=0.0)
    e1 = rb.lmi_matrices(spec, X, Y, g.mu, eps=0.5)
    for k in ("decay@0.04", "sector@0.08", "disk@0.04"):
        assert e1[k] - e0[k] == pytest.approx(0.5 * np.eye(e0[k].shape[0]))
    assert e1["X>0"] - e0["X>0"] == pytest.approx(0.5 * np.eye(2))


def test_lmi_matrices_at_a_point_match_their_definitions():
    spec = _spec(max_wn=30.0, max_torque_nm=2.0, step_rad=0.2, po_pct=5.0, ts_s=0.8)
    X, Y = _symmetric_point()
    mats = rb.lmi_matrices(spec, X, Y, 0.7, eps=1e-3)
    zeta = -math.log(0.05) / math.sqrt(math.pi ** 2 + math.log(0.05) ** 2)
    s, c = math.sqrt(1 - zeta ** 2), zeta          # sin, cos of acos(zeta)
    for inertia in (0.04, 0.08):
        A = np.array([[0.0, 1.0], [0.0, 0.0]])
        B = np.array([[0.0], [1.0 / inertia]])
        M = A @ X - B @ Y.reshape(1, 2)
        assert mats[f"decay@{inertia:g}"] == pytest.approx(M + M.T + 2 * 5.0 * X + 1e-3 * np.eye(2))
        S = np.block([[s * (M + M.T), c * (M - M.T)], [c * (M.T - M), s * (M + M.T)]])
        assert mats[f"sector@{inertia:g}"] == pytest.approx(S + 1e-3 * np.eye(4))
        D = np.block([[-30.0 * X, M], [M.T, -30.0 * X]])
        assert mats[f"disk@{inertia:g}"] == pytest.approx(D + 1e-3 * np.eye(4))
    assert mats["X>0"] == pytest.approx(1e-3 * np.eye(2) - X)
    assert mats["step"] == pytest.approx(-np.array([[1, 1, 0], [1, X[0, 0], X[0, 1]],
                                                     [0, X[1, 0], X[1, 1]]]))
    assert mats["input"] == pytest.approx(-np.array([[X[0, 0], X[0, 1], Y[0]],
                                                      [X[1, 0], X[1, 1], Y[1]],
                                                      [Y[0], Y[1], 0.7]]))
    assert mats["mu"][0, 0] == pytest.approx(0.7 - (2.0 / 0.2) ** 2)
    assert "mu" not in rb.lmi_matrices(_spec(max_torque_nm=2.0, step_rad=0.0), X, Y, 0.7)


def test_min_damping_gives_the_po_of_the_spec():
    """zeta_min of Eq. 11: a second-order system of that damping overshoots by exactly PO."""
    spec = _spec(po_pct=10.0)
    zmin = rb.min_damping(10.0)
    assert rb.RobustSpec.min_damping.fget(spec) == zmin
    # PO of the second-order system of damping zeta_min is the spec
    assert 100 * math.exp(-math.pi * zmin / math.sqrt(1 - zmin ** 2)) == pytest.approx(10.0)
    for po in (1.0, 25.0, 60.0):
        z = rb.min_damping(po)
        assert 100 * math.exp(-math.pi * z / math.sqrt(1 - z ** 2)) == pytest.approx(po)
    assert spec.decay_rate == 4.0 / spec.ts_s


# ------------------------------------------------------------------------------ solve_robust
def test_solved_gains_meet_the_region_and_the_input_bound_at_the_ends():
    spec = _spec(max_torque_nm=40.0, step_rad=math.radians(10))
    g = rb.solve_robust(spec)
    for inertia in (spec.inertia_min, spec.inertia_max):
        s = np.roots([inertia, g.K[1], g.K[0]])
        assert -s.real.max() >= spec.decay_rate * (1 - 1e-6)
        assert (-s.real / abs(s)).min() >= spec.min_damping * (1 - 1e-6)
    assert g.worst_case.peak_input_bound_nm <= 40.0 * (1 + 1e-6)
    assert g.worst_case.peak_input_bound_nm == pytest.approx(math.sqrt(g.mu) * spec.step_rad,
                                                             rel=1e-4)
    assert g.N == g.K[0] and g.axis == "pitch" and g.spec == spec
    assert g.status in ("optimal", "optimal_inaccurate")


def test_infeasible_input_bound_names_a_bound_that_is_feasible():
    spec = _spec(max_torque_nm=0.05, step_rad=math.radians(10))
    with pytest.raises(rb.RobustInfeasibleError) as err:
        rb.solve_robust(spec)
    line = err.value.problems[0]
    assert line.startswith("robust.max_torque_nm[0]: |u| <= 0.05 N m cannot guarantee")
    need = float(line.split("robust.max_torque_nm[0] >= ")[1].split(" N m")[0])
    free = rb.solve_robust(spec.with_(max_torque_nm=None))
    # the bound it names is the optimum without a bound, rounded up (3 digits)
    assert need >= math.sqrt(free.mu) * spec.step_rad
    assert need <= math.sqrt(free.mu) * spec.step_rad * 1.01
    rb.solve_robust(spec.with_(max_torque_nm=need))          # feasible


# -------------------------------------------------------------------------- from the params
def test_spec_for_axis_reads_the_section_and_the_defaults():
    r = PARAMS.robust
    for i, axis in enumerate(("pitch", "roll", "yaw")):
        sp = rb.spec_for_axis(PARAMS, axis)
        assert sp.axis == axis
        assert (sp.inertia_min, sp.inertia_max) == (r.inertia_min[i], r.inertia_max[i])
        assert sp.po_pct == r.po_pct and sp.ts_s == r.ts_s
        assert sp.max_wn == (r.max_wn or None)
        assert sp.max_torque_nm == (r.max_torque_nm[i] or None)
        step = r.step_deg or 2 * abs(PARAMS.reference.amplitude_deg)
        assert sp.step_rad == pytest.approx(math.radians(step))
        assert sp.torque_key == f"robust.max_torque_nm[{i}]"
    sp = rb.spec_for_axis(PARAMS, "roll", max_torque_nm=3.5, torque_source="[rig]")
    assert sp.max_torque_nm == 3.5 and sp.torque_key == "the [rig] roll input bound"
    assert rb.spec_for_axis(PARAMS, "yaw", max_torque_nm=1.0).torque_key == \
        "the given yaw input bound"
    assert rb.spec_for_axis(PARAMS, "roll", max_torque_nm=0.0).max_torque_nm is None
    with pytest.raises(ValueError, match="axis: must be one of pitch, roll, yaw"):
        rb.spec_for_axis(PARAMS, "heave")
    p2 = load_parameters(overrides=["robust.step_deg=7.0", "robust.max_wn=50.0",
                                    "robust.max_torque_nm=[0.0, 2.0, 0.0]"])
    sp = rb.spec_for_axis(p2, "roll")
    assert sp.step_rad == pytest.approx(math.radians(7.0))
    assert sp.max_wn == 50.0 and sp.max_torque_nm == 2.0
    assert rb.spec_for_axis(p2, "pitch").max_torque_nm is None
    p3 = load_parameters(overrides=["robust.step_deg=0.0", "reference.amplitude_deg=-4.0"])
    assert rb.spec_for_axis(p3, "yaw").step_rad == pytest.approx(math.radians(8.0))


@pytest.mark.parametrize("bias", [2.0, 20.0])
def test_rig_torque_bounds_are_the_torques_around_the_bias_without_a_clip(bias):
    """Each axis' pair of motors driven +-h about the bias, h the room to the nearer limit."""
    rig = load_parameters(overrides=[f"rig.v_bias={bias}"]).rig
    b = rig.v_bias
    h = min(rig.v_max - b, b - rig.v_min)
    kf, kt, arm = rig.kf_n_per_v, rig.kt_nm_per_v, rig.arm_m
    pitch = grig.motor_torques([b + h, b - h, b, b], kf, kt, arm)[0]
    roll = grig.motor_torques([b, b, b + h, b - h], kf, kt, arm)[1]
    yaw = grig.motor_torques([b - h, b - h, b + h, b + h], kf, kt, arm)[2]
    got = rb.rig_torque_bounds(rig)
    assert got == pytest.approx((pitch, roll, yaw), rel=1e-12)
    assert all(v > 0 for v in got)


DAMPED = dict(inertia_min=0.002, inertia_max=0.004, po_pct=1.0, ts_s=4.0)   # sector binds


def test_minimum_gain_solution_sits_on_the_region_boundary():
    """min mu pushes the poles to the boundary the requirements set: the worst decay is the
    spec's decay rate (to a few %) when the decay binds, the worst damping the spec's when
    the sector binds; the unit step lies on the invariant ellipsoid, e0^T X^-1 e0 = 1."""
    spec = _spec()
    g = rb.solve_robust(spec)
    assert g.worst_case.decay_rate == pytest.approx(spec.decay_rate, rel=0.03)
    e0 = np.array([1.0, 0.0])
    assert e0 @ np.linalg.inv(np.array(g.X)) @ e0 == pytest.approx(1.0, rel=1e-4)
    spec = _spec(**DAMPED)
    g = rb.solve_robust(spec)
    assert g.worst_case.min_damping == pytest.approx(spec.min_damping, rel=0.01)
    assert g.worst_case.decay_rate == pytest.approx(spec.decay_rate, rel=0.1)
    assert e0 @ np.linalg.inv(np.array(g.X)) @ e0 == pytest.approx(1.0, rel=1e-4)
    # mu is the guaranteed bound on u^2 for the unit step: K X K^T (tight at the optimum)
    K = np.array(g.K)
    assert g.mu == pytest.approx(float(K @ np.array(g.X) @ K), rel=1e-4)


def test_input_bound_on_both_sides_of_the_optimum():
    """mu* < 1 here, so a bound of sqrt(mu*) step (1 +- 1%) is feasible above, not below."""
    spec = _spec(**DAMPED, step_rad=0.2)
    free = rb.solve_robust(spec)
    assert free.mu < 1
    need = math.sqrt(free.mu) * spec.step_rad
    g = rb.solve_robust(spec.with_(max_torque_nm=need * 1.01))
    assert g.worst_case.peak_input_bound_nm <= need * 1.01 * (1 + 1e-6)
    with pytest.raises(rb.RobustInfeasibleError):
        rb.solve_robust(spec.with_(max_torque_nm=need * 0.99))
    # a zero step has no input bound to guarantee
    g0 = rb.solve_robust(spec.with_(max_torque_nm=need * 0.5, step_rad=0.0))
    assert g0.K == pytest.approx(free.K, rel=1e-6)


def test_the_named_solver_is_used():
    g = rb.solve_robust(_spec(), solver="SCS")
    assert g.solver == "SCS"
    assert rb.solve_robust(_spec()).solver == "CLARABEL"
