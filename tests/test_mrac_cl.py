"""Concurrent-learning MRAC (derive.mrac_cl, design.designs.mrac_cl, sim.controllers.mrac_cl).

Oracles: SymPy residuals of the derivation, NumPy's polyfit and eigvalsh, a NumPy
re-implementation of the recording rule (window, smoother, admission, singular-value-maximizing
replacement) driven with the same inputs as the CasADi step, and the simulated hover's truth.
"""

from __future__ import annotations

import numpy as np
import pytest

from design.designs import mrac_cl as dcl
from design.parameters import load_parameters
from generated import mrac_cl as gcl

PARAMS = load_parameters()


# ----------------------------------------------------------------------------- derivation
def test_derivation_residuals_vanish():
    from derive.mrac_cl import concurrent_learning_mrac

    m = concurrent_learning_mrac(n_points=4)
    assert all(v == 0 for v in m.factorization_residual)
    assert m.model_error_residual == (0, 0, 0, 0)
    assert m.general_model_error_residual == (0, 0, 0, 0)   # stiffness and damping too
    assert m.Vdot_closed_residual == 0
    assert m.cauchy_binet_residual == 0
    assert m.parameter_bound_residual == 0


def test_smoother_is_the_least_squares_quadratic():
    from derive.mrac_cl import smoother_derivative

    sm = smoother_derivative()
    rng = np.random.default_rng(0)
    for L in (1, 2, 5, 9):
        h = 0.01
        k = np.arange(-L, L + 1)
        y = rng.normal(size=k.size)
        c2, c1, c0 = np.polyfit(k * h, y, 2)
        w = np.array([[float(v) for v in gcl.smoother_weights(j, L, h)] for j in k])
        assert w.T @ y == pytest.approx([c0, c1, 2 * c2], rel=1e-9)
        assert [float(v) for v in sm.weights(L, h)] == pytest.approx(list(w[:, 1]), rel=1e-12)
        if L <= 5:
            assert sm.double_integrator_residual(L) == 0


def test_smoothed_torque_matches_smoothed_acceleration_across_a_step():
    """I sum q x1 = sum (A dU + B dM) for a ZOH torque with a step inside the window (exact)."""
    L, h, inertia, sub = 4, 0.01, 0.0552, 10
    dt = h / sub
    u = np.where(np.arange(2 * L * sub) < 37, 0.3, -0.5)       # a step mid-window
    x1, x2 = [0.02], [0.1]
    for ui in u:                                                 # exact ZOH double integrator
        x1.append(x1[-1] + x2[-1] * dt + ui * dt * dt / (2 * inertia))
        x2.append(x2[-1] + ui * dt / inertia)
    x1 = np.array(x1)[::sub]
    blocks = u.reshape(2 * L, sub)
    tau = (np.arange(sub)[::-1] + 0.5) * dt                      # t_s - midpoint of each step
    dU = blocks.sum(axis=1) * dt
    dM = (blocks * tau).sum(axis=1) * dt
    q = [gcl.smoother_weights(k, L, h)[2] for k in range(-L, L + 1)]
    AB = np.array([gcl.smoother_torque_weights(s, L, h) for s in range(-L + 1, L + 1)])
    assert inertia * np.dot(q, x1) == pytest.approx(AB[:, 0] @ dU + AB[:, 1] @ dM, rel=1e-9)


def test_exponential_rates_bound_vdot():
    """V' = -1/2 e'Qe - kc tt' Omega tt <= -min(rates) V at random points (Gamma = g I)."""
    rng = np.random.default_rng(1)
    for _ in range(50):
        Q = np.diag(rng.uniform(0.5, 2, 2))
        A = rng.normal(size=(2, 2))
        P = A @ A.T + np.eye(2)
        Z = rng.normal(size=(3, 6))
        Om = Z @ Z.T
        g, kc = rng.uniform(1, 10), rng.uniform(1, 100)
        e, tt = rng.normal(size=2), rng.normal(size=3)
        V = 0.5 * e @ P @ e + 0.5 * tt @ tt / g
        Vdot = -0.5 * e @ Q @ e - kc * tt @ Om @ tt
        rates = gcl.exponential_rates(np.linalg.eigvalsh(Q)[0], np.linalg.eigvalsh(P)[-1], g,
                                      np.linalg.eigvalsh(Om)[0], kc)
        assert Vdot <= -min(rates) * V + 1e-12


# ----------------------------------------------------------------------------- the law's parts
def test_eig_min_sym3_matches_eigvalsh():
    from sim.controllers.mrac_cl import eig_min_sym3

    rng = np.random.default_rng(2)
    mats = [rng.normal(size=(3, 3)) for _ in range(40)]
    mats = [m @ m.T * 10.0 ** rng.uniform(-8, 1) for m in mats]
    mats += [np.eye(3) * 0.3, np.diag([1e-6, 1e-6, 2e-6]), np.zeros((3, 3)),
             np.outer([1, 2, 3], [1, 2, 3]) * 1e-4]
    for M in mats:
        got = eig_min_sym3(M[0, 0], M[0, 1], M[0, 2], M[1, 1], M[1, 2], M[2, 2])
        assert got == pytest.approx(np.linalg.eigvalsh(M)[0], abs=1e-9 * max(1, np.abs(M).max()))


def test_paper_toml_section_is_the_design_defaults():
    got = PARAMS.controller("mrac_cl")
    for key, value in dcl.DEFAULTS.items():
        v = getattr(got, key)
        assert (tuple(v) if isinstance(v, tuple) else v) == value, key


def _reference_recording(d, meas, ref, us):
    """NumPy re-implementation of the recording rule of sim.controllers.mrac_cl (one axis)."""
    b = d.base
    N, L, D = d.stack_size, d.half_window, d.input_delay
    win = [np.array([meas[0][0], 0.0, 0.0, 0.0])] * (2 * L + 1 + D)
    phis, ys = np.zeros((N, 3)), np.zeros(N)
    filled, last, acc, accm, sat, count, replaced = 0, np.zeros(3), 0.0, 0.0, 0.0, 0, 0
    warm = 0
    w, AB = np.array(d.weights), np.array(d.torque_weights)
    for (x1, _), u in zip(meas, us, strict=True):
        rec = count >= d.record_every - 1
        count = 0 if rec else count + 1
        if rec:
            win = win[1:] + [np.array([x1, acc, accm, sat])]
            warm = min(warm + 1, len(win))
        acc0, accm0 = (0.0, 0.0) if rec else (acc, accm)
        acc, accm = acc0 + u * b.dt, accm0 + acc0 * b.dt + u * b.dt ** 2 / 2
        sat = max(0.0 if rec else sat, float(u * u > d.torque_limit ** 2))
        if not rec:
            continue
        S = np.array(win)
        cx1, cx2, a = w.T @ S[D:, 0]
        acted = S[1:2 * L + 1]
        uf = AB[:, 0] @ acted[:, 1] + AB[:, 1] @ acted[:, 2]
        phi, y = np.array([(a + b.am2 * cx1 + b.am1 * cx2) / b.bm0, -cx1, -cx2]), uf
        clean = acted[:, 3].sum() < 0.5
        big = phi @ phi >= d.phi_floor ** 2 and clean and warm >= len(win)
        novel = (phi - last) @ (phi - last) >= d.novelty ** 2 * (phi @ phi)
        if filled >= N:
            Om = phis.T @ phis
            best, best_val = -1, np.linalg.eigvalsh(Om)[0]
            for j in range(N):
                cand = np.linalg.eigvalsh(Om - np.outer(phis[j], phis[j]) + np.outer(phi, phi))[0]
                if cand > best_val + 1e-15 * max(1.0, abs(best_val)):
                    best, best_val = j, cand
            slot = best
        else:
            slot = filled if (big and novel) else -1
        if big and slot >= 0:
            phis[slot], ys[slot] = phi, y
            last = phi
            if filled < N:
                filled += 1
            else:
                replaced += 1
    return phis, ys, filled, replaced


def test_recording_rule_matches_a_numpy_reimplementation():
    from sim.controllers._base import build_controller, initial_state

    params = PARAMS.with_controller("mrac_cl", stack_size=4, half_window=2,
                                    record_period_s=0.0005 * 3, novelty=0.05,
                                    torque_limit=(0.25, 0.25, 0.25), input_delay_s=0.0015 * 2)
    design = dcl.design(params)
    ctrl = build_controller(design, adapt=False)      # theta frozen: u follows the inputs
    rng = np.random.default_rng(3)
    n = 400
    t = np.arange(n) * design.axes[0].dt
    # smooth angles (the curvature of noise over 1.5 ms would swamp the comparison's digits)
    f = rng.uniform(2, 6, size=6)
    meas = np.stack([0.1 * np.sin(f[i] * t + i) + 0.03 * np.sin(3 * f[i] * t) for i in range(6)], 1)
    ref = np.stack([0.08 * np.sign(np.sin(2 * t + i)) for i in range(3)], 1)
    z = initial_state(design, [meas[0, 0], meas[0, 1], meas[0, 2], meas[0, 3], meas[0, 4],
                               meas[0, 5]])
    us = []
    for k in range(n):
        z, u, _ = ctrl.step(z, meas[k], ref[k], ctrl.p0)
        z = np.asarray(z).ravel()
        us.append(np.asarray(u).ravel())
    us = np.array(us)
    names = ctrl.state_names
    fills = []
    for i, axis in enumerate(("pitch", "roll", "yaw")):
        d = design.axes[i]
        phis, ys, filled, replaced = _reference_recording(
            d, list(zip(meas[:, 2 * i], meas[:, 2 * i + 1], strict=True)), ref[:, i], us[:, i])
        got = {nm.split(".", 1)[1]: z[j] for j, nm in enumerate(names) if nm.startswith(axis)}
        assert got["filled"] == filled
        fills.append((filled, replaced))
        for j in range(d.stack_size):
            assert [got[f"phi{j}.{q}"] for q in (1, 2, 3)] == pytest.approx(list(phis[j]),
                                                                            rel=1e-9, abs=1e-15)
            assert got[f"y{j}"] == pytest.approx(ys[j], rel=1e-9, abs=1e-15)
    # pitch and roll fill their stacks and then replace points by the singular-value rule;
    # yaw's torque (theta(0) 7x too large) is mostly over the limit
    assert all(f == 4 and r > 0 for f, r in fills[:2]), fills


# ----------------------------------------------------------------------------- the hover
def test_concurrent_learning_recovers_every_inertia_where_eq43_does_not():
    """Short run (6 s, linear plant, CasADi's VM: no C compilation in the fast suite)."""
    from sim.studies.scenarios import run_scenario

    cl = run_scenario("mrac_cl", PARAMS, duration=6.0, plant="linear", engine="sx")
    fsf = run_scenario("mrac_fsf", PARAMS, duration=6.0, plant="linear", engine="sx")
    true = np.array(PARAMS.plant.inertia)
    assert np.all(np.abs(cl.estimates["inertia_hat"][-1] / true - 1) < 0.05)
    assert fsf.estimates["inertia_hat"][-1, 2] / true[2] > 5.0   # Eq. 43's yaw: far off
    assert np.all(cl.estimates["sigma_min"][-1] > 0)             # rank condition met


@pytest.mark.slow
def test_paper_run_every_axis_within_5_percent():
    from sim.studies.concurrent import compare_concurrent

    cmp = compare_concurrent(PARAMS)
    err = cmp.final_relative_errors()
    assert max(err["mrac_cl"]) < 0.05
    assert err["mrac_fsf"][2] > 5.0
