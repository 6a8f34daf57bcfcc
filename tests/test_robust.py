"""Robust proportional gains by LMIs (design.robust, ``hover-design robust``, gains = "robust").

Oracles: python-control (``ss(A - B K).poles()`` and ``feedback``), the closed-form damping of
Eq. 11, the LMIs and the Lyapunov inequality rebuilt here from the solution ``(X, Y)``, the
matrix exponential of the closed loop (SciPy) for the input bound, the rig's torque map
(``generated.rig.motor_torques``) and trajectories of the simulator for the scenario.
"""

from __future__ import annotations

import json
import math
import re

import control
import numpy as np
import pytest
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st
from scipy.linalg import expm

from design import robust as rb
from design.cli import main
from design.designs import design_for
from design.parameters import ConfigError, load_parameters, parameters_from_dict
from design.schema import AXES

PARAMS = load_parameters()
A = np.array([[0.0, 1.0], [0.0, 0.0]])
TOL = 1e-6


def _B(inertia):
    return np.array([[0.0], [1.0 / inertia]])


def _zeta_min(po_pct):
    """Eq. 11 (with its minus sign, E1) solved for zeta: PO = exp(-pi zeta / sqrt(1 - zeta^2))."""
    lp = math.log(po_pct / 100.0)
    return -lp / math.sqrt(math.pi ** 2 + lp ** 2)


def _inertias(lo, hi, n=50):
    """Both ends and n inertias between them (uniform and geometric halves)."""
    inner = np.concatenate([np.linspace(lo, hi, n // 2 + 2)[1:-1],
                            np.geomspace(lo, hi, n - n // 2 + 2)[1:-1]])
    return np.concatenate([[lo, hi], inner])


def _control_poles(K, inertia):
    return control.ss(A - _B(inertia) @ np.reshape(K, (1, 2)), _B(inertia), np.eye(2),
                      np.zeros((2, 1))).poles()


def _assert_in_region(K, spec, *, lo, hi):
    alpha, zeta = 4.0 / spec.ts_s, _zeta_min(spec.po_pct)
    for inertia in _inertias(lo, hi):
        poles = _control_poles(K, inertia)
        decay = -poles.real.max()
        damping = (-poles.real / np.abs(poles)).min()
        assert decay >= alpha * (1 - TOL), (spec.axis, inertia, poles)
        assert damping >= zeta * (1 - TOL), (spec.axis, inertia, poles)
        if spec.max_wn is not None:
            assert np.abs(poles).max() <= spec.max_wn * (1 + TOL), (spec.axis, inertia, poles)


# -------------------------------------------------------------------------------- paper file
def test_default_gains_meet_the_region_over_each_interval():
    gains = rb.robust_gains(PARAMS)
    r = PARAMS.robust
    assert tuple(gains) == AXES
    for i, axis in enumerate(AXES):
        g = gains[axis]
        assert g.status == "optimal"
        assert (g.spec.inertia_min, g.spec.inertia_max) == (r.inertia_min[i], r.inertia_max[i])
        _assert_in_region(g.K, g.spec, lo=r.inertia_min[i], hi=r.inertia_max[i])
        # the interval holds the design inertia and the Section V-A plant inertia (E3)
        true = PARAMS.scenario("proportional").plant_inertia[i]
        assert r.inertia_min[i] <= min(true, PARAMS.proportional.design_inertia[i])
        assert r.inertia_max[i] >= max(true, PARAMS.proportional.design_inertia[i])
        # the worst case reported is the one python-control finds on the same grid
        grid = np.geomspace(r.inertia_min[i], r.inertia_max[i], rb.SAMPLES + 2)
        decay = min(-_control_poles(g.K, I).real.max() for I in grid)
        assert g.worst_case.decay_rate == pytest.approx(decay, rel=1e-9)
        assert g.worst_case.in_region


def test_feedback_of_the_open_loop_gives_the_same_poles():
    g = rb.robust_gains(PARAMS)["yaw"]
    inertia = PARAMS.scenario("proportional").plant_inertia[2]
    plant = control.ss(A, _B(inertia), np.eye(2), np.zeros((2, 1)))
    closed = control.feedback(plant, np.reshape(g.K, (1, 2)))
    assert np.sort_complex(closed.poles()) == pytest.approx(
        np.sort_complex(_control_poles(g.K, inertia)), rel=1e-9)
    # characteristic polynomial s^2 + (k2/I) s + k1/I
    assert np.sort_complex(np.roots([1.0, g.K[1] / inertia, g.K[0] / inertia])) == \
        pytest.approx(np.sort_complex(closed.poles()), rel=1e-9)


def _lmi_residuals(spec, X, Y, mu, eps):
    """Largest eigenvalue of each LMI, rebuilt from its definition (must be <= 0)."""
    out = {"X>0": np.linalg.eigvalsh(eps * np.eye(2) - X).max()}
    theta = math.acos(_zeta_min(spec.po_pct))
    for inertia in (spec.inertia_min, spec.inertia_max):
        M = A @ X - _B(inertia) @ Y
        out[f"decay{inertia}"] = np.linalg.eigvalsh(
            M + M.T + 2 * spec.decay_rate * X + eps * np.eye(2)).max()
        S = np.block([[math.sin(theta) * (M + M.T), math.cos(theta) * (M - M.T)],
                      [math.cos(theta) * (M.T - M), math.sin(theta) * (M + M.T)]])
        out[f"sector{inertia}"] = np.linalg.eigvalsh(S + eps * np.eye(4)).max()
        if spec.max_wn is not None:
            D = np.block([[-spec.max_wn * X, M], [M.T, -spec.max_wn * X]])
            out[f"disk{inertia}"] = np.linalg.eigvalsh(D + eps * np.eye(4)).max()
    e0 = np.array([[1.0], [0.0]])
    out["step"] = -np.linalg.eigvalsh(np.block([[np.eye(1), e0.T], [e0, X]])).min()
    out["input"] = -np.linalg.eigvalsh(np.block([[X, Y.T], [Y, np.full((1, 1), mu)]])).min()
    return out


@pytest.mark.parametrize("axis", AXES)
def test_lmi_residuals_have_the_right_sign_at_the_solution(axis):
    g = rb.robust_gains(PARAMS)[axis]
    X, Y = np.array(g.X), np.reshape(g.Y, (1, 2))
    assert np.allclose(X, X.T)
    assert Y @ np.linalg.inv(X) == pytest.approx(np.reshape(g.K, (1, 2)), rel=1e-9)
    res = _lmi_residuals(g.spec, X, Y, g.mu, rb.EPS)
    scale = max(1.0, np.abs(X).max())
    assert all(v <= 1e-7 * scale for v in res.values()), res
    # the module's own LMI matrices agree with the definitions
    mats = rb.lmi_matrices(g.spec, X, Y, g.mu)
    assert max(np.linalg.eigvalsh((m + m.T) / 2).max() for m in mats.values()) <= 1e-7 * scale
    # quadratic D-stability: P = X^-1 proves the decay rate for every inertia in between
    P = np.linalg.inv(X)
    for inertia in _inertias(g.spec.inertia_min, g.spec.inertia_max):
        Acl = A - _B(inertia) @ np.reshape(g.K, (1, 2))
        lyap = Acl.T @ P + P @ Acl + 2 * g.spec.decay_rate * P
        assert np.linalg.eigvalsh(lyap).max() <= 1e-7 * np.abs(P).max(), inertia


# -------------------------------------------------------------------------- random intervals
@settings(max_examples=10, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(lo=st.floats(0.005, 0.5), ratio=st.floats(1.0, 20.0), po=st.floats(2.0, 40.0),
       ts=st.floats(0.3, 5.0), disk=st.one_of(st.none(), st.floats(3.0, 30.0)))
@example(lo=0.375, ratio=15.0, po=3.25, ts=0.5, disk=None)
def test_random_intervals_and_specs_meet_the_region_or_say_why(lo, ratio, po, ts, disk):
    spec = rb.RobustSpec(axis="pitch", inertia_min=lo, inertia_max=lo * ratio, po_pct=po,
                         ts_s=ts, max_wn=None if disk is None else disk * 4.0 / ts)
    try:
        g = rb.solve_robust(spec)
    except rb.RobustInfeasibleError as exc:
        (line,) = exc.problems
        assert line.startswith("robust.ts_s: ") and "closest feasible" in line
        if spec.max_wn is None:
            # without a disk the region is always reachable in exact arithmetic; the interior
            # point solver may still miss it by its tolerance at the edge (found by Hypothesis:
            # an inertia ratio of 15 and PO 3.25 %, feasible from ts 0.509 s): then the closest
            # feasible ts it reports is within 3 % of the request
            m = re.search(r"robust\.ts_s >= ([0-9.eE+-]+) s", line)
            assert m and float(m.group(1)) <= 1.03 * ts, line
        return
    _assert_in_region(g.K, spec, lo=lo, hi=lo * ratio)


# ---------------------------------------------------------------------------- input bound
def _bounded_params():
    return load_parameters(overrides=["robust.max_torque_nm=[0.8, 0.8, 8.0]"])


@pytest.mark.parametrize("axis", AXES)
def test_input_bound_holds_on_a_simulated_step_at_the_interval_ends(axis):
    params = _bounded_params()
    g = rb.robust_gains(params)[axis]
    i = AXES.index(axis)
    umax = params.robust.max_torque_nm[i]
    step = math.radians(2 * params.reference.amplitude_deg)
    assert math.degrees(g.spec.step_rad) == pytest.approx(10.0)   # step_deg 0: the switch
    K = np.reshape(g.K, (1, 2))
    Xs = np.array(g.X) * step ** 2                    # the ellipsoid of this step
    dt, n = 1e-3, 5000                                 # 5 s, exact steps of the linear loop
    for inertia in (g.spec.inertia_min, g.spec.inertia_max):
        Acl = A - _B(inertia) @ K
        phi = expm(Acl * dt)
        for sign in (1.0, -1.0):
            e = np.empty((n + 1, 2))
            e[0] = (sign * step, 0.0)                  # e = x - [u_c, 0] after the switch
            for k in range(n):
                e[k + 1] = phi @ e[k]
            u = -(e @ K.T).ravel()                      # u = N u_c - K x = -K e (N = k1)
            assert np.abs(u).max() <= umax * (1 + 1e-6), (axis, inertia)
            assert np.abs(u).max() <= g.worst_case.peak_input_bound_nm * (1 + 1e-6)
            # the ellipsoid e^T X^-1 e <= 1 holds the step (to the solver's accuracy) and is
            # invariant
            level = np.einsum("ij,jk,ik->i", e, np.linalg.inv(Xs), e)
            assert level.max() <= 1 + 1e-5 and np.all(np.diff(level) <= 1e-9)


def test_input_bound_tightens_the_gains():
    free = rb.robust_gains(PARAMS)["pitch"]
    need = free.worst_case.peak_input_bound_nm
    tight = rb.robust_gains(load_parameters(
        overrides=[f"robust.max_torque_nm=[{need * 1.01}, 0, 0]"]))["pitch"]
    assert tight.worst_case.peak_input_bound_nm <= need * 1.01 * (1 + 1e-6)
    with pytest.raises(rb.RobustInfeasibleError, match=r"robust\.max_torque_nm\[0\]"):
        rb.robust_gains(load_parameters(
            overrides=[f"robust.max_torque_nm=[{need * 0.9}, 0, 0]"]), axes=["pitch"])


# ------------------------------------------------------------------------------ infeasible
def _number_after(text, key):
    m = re.search(re.escape(key) + r" >= ([0-9.eE+-]+)", text)
    assert m, text
    return float(m.group(1))


def test_infeasible_request_exits_2_with_one_line_and_a_feasible_alternative(capsys):
    args = ["robust", "--axis", "pitch", "--set", "robust.ts_s=0.05",
            "--set", "robust.max_torque_nm=[0.01, 0, 0]"]
    assert main(args) == 2
    captured = capsys.readouterr()
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1 and captured.out == ""
    line = lines[0]
    assert line.startswith("hover-design: robust.max_torque_nm[0]: ") and "ts_s = 0.05" in line
    assert "Traceback" not in captured.err
    torque = _number_after(line, "robust.max_torque_nm[0]")
    ts = _number_after(line, "robust.ts_s")
    # both closest values are feasible, and just so (a little less is not)
    assert main(["robust", "--axis", "pitch", "--set", "robust.ts_s=0.05",
                 "--set", f"robust.max_torque_nm=[{torque}, 0, 0]"]) == 0
    assert main(["robust", "--axis", "pitch", "--set", f"robust.ts_s={ts}",
                 "--set", "robust.max_torque_nm=[0.01, 0, 0]"]) == 0
    assert main(["robust", "--axis", "pitch", "--set", f"robust.ts_s={ts * 0.98}",
                 "--set", "robust.max_torque_nm=[0.01, 0, 0]"]) == 2
    capsys.readouterr()


def test_region_that_conflicts_with_max_wn_names_ts_s(capsys):
    assert main(["robust", "--axis", "pitch", "--set", "robust.ts_s=0.1",
                 "--set", "robust.max_wn=20"]) == 2
    (line,) = capsys.readouterr().err.strip().splitlines()
    assert line.startswith("hover-design: robust.ts_s: ") and "max_wn = 20" in line
    ts = _number_after(line, "robust.ts_s")
    assert ts > 0.1
    assert main(["robust", "--axis", "pitch", "--set", f"robust.ts_s={ts}",
                 "--set", "robust.max_wn=20"]) == 0
    capsys.readouterr()


def test_scenario_with_infeasible_robust_gains_is_a_config_error():
    params = load_parameters(overrides=["proportional.gains=robust", "robust.ts_s=0.5",
                                        "robust.max_torque_nm=[0, 0, 0.5]"])
    with pytest.raises(ConfigError) as exc:
        design_for("proportional", params)
    assert [p.split(":")[0] for p in exc.value.problems] == ["robust.max_torque_nm[2]"]


def test_interval_and_keys_are_validated():
    with pytest.raises(ConfigError) as exc:
        parameters_from_dict({"robust": {"inertia_min": [0.1, 0.02, 0.05],
                                         "inertia_max": [0.05, 0.08, 0.9], "po_pct": 120,
                                         "max_torque_nm": [-1, 0, 0]}})
    problems = exc.value.problems
    assert "robust.po_pct: must be in (0, 100), got 120" in problems
    assert "robust.max_torque_nm[0]: must be >= 0, got -1" in problems
    with pytest.raises(ConfigError) as exc:
        parameters_from_dict({"robust": {"inertia_min": [0.1, 0.02, 0.05],
                                         "inertia_max": [0.05, 0.08, 0.9]}})
    assert exc.value.problems == ["robust.inertia_min[0]: must be <= robust.inertia_max[0] = "
                                  "0.05 (pitch), got 0.1"]
    with pytest.raises(ConfigError, match="proportional.gains: must be one of"):
        load_parameters(overrides=["proportional.gains=lmi"])


# ------------------------------------------------------------------------------------ CLI
def test_json_output_schema(capsys):
    assert main(["robust", "--format", "json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["schema_version"] == 1 and doc["source"] == "paper.toml"
    assert list(doc["axes"]) == list(AXES)
    r = PARAMS.robust
    for i, axis in enumerate(AXES):
        d = doc["axes"][axis]
        assert set(d) == {"K", "N", "inertia_interval", "region", "status", "solver",
                          "worst_case"}
        assert len(d["K"]) == 2 and all(isinstance(v, float) and v > 0 for v in d["K"])
        assert d["N"] == d["K"][0]
        assert d["inertia_interval"] == [r.inertia_min[i], r.inertia_max[i]]
        assert d["status"] == "optimal" and d["solver"] in ("CLARABEL", "SCS")
        reg = d["region"]
        assert set(reg) == {"decay_rate", "min_damping", "max_wn", "max_torque_nm", "step_deg"}
        assert reg["decay_rate"] == pytest.approx(4.0 / r.ts_s)
        assert reg["min_damping"] == pytest.approx(_zeta_min(r.po_pct), rel=1e-12)
        assert reg["max_wn"] is None and reg["max_torque_nm"] is None
        w = d["worst_case"]
        assert set(w) == {"decay_rate", "min_damping", "max_abs_pole", "inertia_decay",
                          "inertia_damping", "peak_input_bound_nm", "samples", "in_region"}
        assert w["samples"] == 52 and w["in_region"] is True
        assert w["decay_rate"] >= reg["decay_rate"] * (1 - TOL)
        assert w["min_damping"] >= reg["min_damping"] * (1 - TOL)
        assert r.inertia_min[i] <= w["inertia_decay"] <= r.inertia_max[i]
        # |u(0)| = k1 step lies in the guaranteed bound
        assert w["peak_input_bound_nm"] >= d["K"][0] * math.radians(reg["step_deg"])


def test_text_output_and_plot(tmp_path, capsys):
    png = tmp_path / "poles.png"
    assert main(["robust", "--axis", "yaw", "--plot", str(png)]) == 0
    out = capsys.readouterr().out
    assert "yaw: I in [0.055, 0.92]" in out and "optimal" in out and "pitch" not in out
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert main(["robust", "--plot", str(tmp_path / "poles.pdf")]) == 2
    assert "--plot: expected a .png file" in capsys.readouterr().err


def test_rig_torque_bounds_are_the_allocation_s_unclipped_range():
    if not hasattr(PARAMS, "rig"):
        pytest.skip("no [rig] section")
    from generated.rig import allocate

    rig = PARAMS.rig
    args = (rig.kf_n_per_v, rig.kt_nm_per_v, rig.arm_m)
    bounds = rb.rig_torque_bounds(rig)
    for i, b in enumerate(bounds):
        e = [0.0, 0.0, 0.0]
        e[i] = b
        v = np.array(allocate(e, rig.v_bias, *args), float)        # on the bound: in the box
        assert v.min() >= rig.v_min - 1e-9 and v.max() <= rig.v_max + 1e-9
        assert min(v.min() - rig.v_min, rig.v_max - v.max()) == pytest.approx(0.0, abs=1e-9)
        e[i] = b * (1 + 1e-6)                                       # beyond: a motor leaves it
        v = np.array(allocate(e, rig.v_bias, *args), float)
        assert v.min() < rig.v_min or v.max() > rig.v_max


def test_plant_rig_takes_the_input_bound_from_the_rig(capsys):
    if not hasattr(PARAMS, "rig"):
        pytest.skip("no [rig] section")
    bound = rb.rig_torque_bounds(PARAMS.rig)[2]
    need = rb.robust_gains(PARAMS)["yaw"].worst_case.peak_input_bound_nm
    assert bound < need                     # the rig's yaw motors cannot give the interval's K
    assert main(["robust", "--axis", "yaw", "--plant", "rig"]) == 2
    (line,) = capsys.readouterr().err.strip().splitlines()
    assert line.startswith("hover-design: the [rig] yaw input bound: ")
    assert _number_after(line, "the [rig] yaw input bound") == pytest.approx(need, rel=2e-3)


# ------------------------------------------------------------------- design and simulation
def test_gains_robust_fills_the_proportional_design():
    params = load_parameters(overrides=["proportional.gains=robust"])
    d = design_for("proportional", params)
    solved = rb.robust_gains(params)
    for axis in AXES:
        assert d[axis].K == solved[axis].K and d[axis].N == solved[axis].K[0]
        assert d[axis].gains == "robust"
        assert d[axis].decay_rate >= 4.0 / params.robust.ts_s * (1 - TOL)
    nominal = design_for("proportional", PARAMS)
    assert all(nominal[a].gains == "formula" for a in AXES)
    assert nominal.structure() == d.structure()      # the same simulated loop serves both


def _first_step(traj_path, amplitude_deg):
    """Overshoot (%) and 2 % settling time (s) of each axis on the first reference step."""
    from sim.output.trajectory_files import read_trajectory

    res = read_trajectory(traj_path)
    y, uc = np.degrees(res.y), np.degrees(res.u_c)
    over = np.maximum(y.max(axis=0) - amplitude_deg, 0.0) / amplitude_deg * 100
    settle = []
    for i in range(3):
        outside = np.nonzero(np.abs(y[:, i] - uc[:, i]) > 0.02 * amplitude_deg)[0]
        settle.append(res.t[outside[-1] + 1] if outside.size else 0.0)
    return over, np.array(settle)


def test_hover_sim_runs_the_robust_scenario_and_beats_the_nominal_one(tmp_path, capsys):
    from sim.commands.hover_sim import main as sim_main

    amp = PARAMS.reference.amplitude_deg
    rec = PARAMS.scenario("proportional_robust")
    assert rec.supplementary and rec.purpose and dict(rec.design) == {"gains": "robust"}
    assert rec.plant_inertia == PARAMS.scenario("proportional").plant_inertia
    got = {}
    for name in ("proportional", "proportional_robust"):
        out = tmp_path / name
        assert sim_main(["run", name, "--duration", "5", "--no-figures", "--out",
                         str(out)]) == 0
        doc = json.loads(capsys.readouterr().out)
        assert name in doc["scenarios"]
        got[name] = _first_step(out / "trajectory.npz", amp)
    (po_n, ts_n), (po_r, ts_r) = got["proportional"], got["proportional_robust"]
    # measured (5 s, first 5 deg step): nominal PO [0.8, 12, 44] %, Ts [0.65, 0.87, 4.9] s;
    # robust PO [0, 0.25, 0.33] %, Ts [1.0, 0.61, 0.65] s
    assert np.all(po_r <= po_n) and po_r.max() < 1.0 < 10.0 < po_n.max()
    assert ts_r.max() < ts_n.max() and ts_r[2] < 0.5 * ts_n[2]
