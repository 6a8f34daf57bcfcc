"""Oracle tests of sim.output.metrics (against plain NumPy loops written here) and of the exact
divergence row of sim.engine.batch (against the exact sampled double integrator, one run by
sim.engine.simulate and the stated rule "NaN after the first offending sample, which is kept").
"""

from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest

from sim.engine.batch import simulate_batch
from sim.engine import Controller, DivergenceError, Plant, build_closed_loop, simulate
from sim.output.metrics import final_value, peak_abs, recovery_time, rms, step_response_metrics

RNG = np.random.default_rng(1818)


# ------------------------------------------------------------------------------ metrics
def _trapz(t, y):
    s = 0.0
    for i in range(len(t) - 1):
        s += 0.5 * (y[i] + y[i + 1]) * (t[i + 1] - t[i])
    return s


def _in(t, lo, hi):
    return [i for i in range(len(t)) if lo - 1e-9 <= t[i] <= hi + 1e-9]


def _entry_by_hand(t, dev, bound):
    last = None
    for i in range(len(t)):
        if abs(dev[i]) > bound:
            last = i
    if last is None:
        return t[0]
    if last == len(t) - 1:
        return math.nan
    d0, d1 = dev[last], dev[last + 1]
    level = bound if d0 > 0 else -bound
    return t[last] + (d0 - level) / (d0 - d1) * (t[last + 1] - t[last])


def _grid(n=400, T=4.0):
    t = np.sort(RNG.uniform(0, T, n))
    return np.concatenate([[0.0], t[(t > 1e-6) & (t < T - 1e-6)], [T]])


def test_rms_peak_and_final_value_against_numpy_loops():
    t = _grid()
    e = np.sin(3 * t) * np.exp(-0.3 * t) + 0.1 * RNG.normal(size=t.size)
    for lo, hi in ((None, None), (0.5, 2.5), (1.0, 3.999)):
        a, b = (t[0] if lo is None else lo), (t[-1] if hi is None else hi)
        idx = _in(t, a, b)
        tw, ew = t[idx], e[idx]
        ref = math.sqrt(_trapz(tw, ew ** 2) / (tw[-1] - tw[0]))
        assert rms(t, e, t0=lo, t1=hi) == pytest.approx(ref, rel=1e-12)
        assert peak_abs(t, e, t0=lo, t1=hi) == max(abs(v) for v in ew)
    assert final_value(t, e) == e[-1]
    for w in (0.5, 2.0, 4.0):
        idx = _in(t, t[-1] - w, t[-1])
        tw, vw = t[idx], e[idx]
        assert final_value(t, e, window=w) == pytest.approx(_trapz(tw, vw) / (tw[-1] - tw[0]),
                                                            rel=1e-12)


def test_window_is_inclusive_with_a_1e_9_tolerance():
    t = np.array([0.0, 1.0, 2.0, 3.0, 4.0])
    e = np.array([9.0, 1.0, 2.0, 3.0, 8.0])
    assert peak_abs(t, e, t0=1.0, t1=3.0) == 3.0
    assert peak_abs(t, e, t0=1.0 + 0.5e-9, t1=3.0 - 0.5e-9) == 3.0
    assert peak_abs(t, e, t0=1.0 - 0.5e-9, t1=3.0 + 0.5e-9) == 3.0
    assert peak_abs(t, e, t0=1.0 + 2e-9, t1=4.0) == 8.0
    assert peak_abs(t, e, t0=0.0, t1=3.0 + 2e-9) == 9.0
    with pytest.raises(ValueError, match="holds 1 sample"):
        peak_abs(t, e, t0=1.0 + 2e-9, t1=3.0 - 2e-9)
    with pytest.raises(ValueError, match="t1: must be > t0"):
        rms(t, e, t0=2.0, t1=2.0)
    # two samples are enough
    assert rms(t, e, t0=1.0, t1=2.0) == pytest.approx(math.sqrt(0.5 * (1 + 4)))


def test_series_checks_on_both_sides():
    t = np.array([0.0, 1.0, 2.0])
    assert peak_abs(t[:2], [1.0, -2.0]) == 2.0
    with pytest.raises(ValueError, match="at least 2 times"):
        peak_abs(t[:1], [1.0])
    with pytest.raises(ValueError, match="strictly increasing"):
        peak_abs([0.0, 1.0, 1.0], [1.0, 2.0, 3.0])
    with pytest.raises(ValueError, match="t: must be finite"):
        peak_abs([0.0, 1.0, math.inf], [1.0, 2.0, 3.0])
    with pytest.raises(ValueError, match="e: must be finite"):
        peak_abs(t, [1.0, math.nan, 3.0])
    with pytest.raises(ValueError, match=r"e: expected shape \(3,\)"):
        peak_abs(t, [1.0, 2.0])
    with pytest.raises(TypeError, match="t, e: expected numeric arrays"):
        peak_abs(t, ["a", "b", "c"])


def _second_order(t, zeta, wn, t_step, y0, y1):
    tau = np.clip(t - t_step, 0.0, None)
    wd = wn * math.sqrt(1 - zeta ** 2)
    phi = math.acos(zeta)
    resp = 1 - np.exp(-zeta * wn * tau) * np.sin(wd * tau + phi) / math.sqrt(1 - zeta ** 2)
    return y0 + (y1 - y0) * resp


@pytest.mark.parametrize("y0,y1", [(0.0, 1.0), (0.3, -0.2)])
def test_step_metrics_against_the_second_order_response_and_a_loop(y0, y1):
    zeta, wn, t_step = 0.45, 6.0, 0.5
    t = np.linspace(0.0, 5.0, 20001)
    y = _second_order(t, zeta, wn, t_step, y0, y1)
    po, ts = step_response_metrics(t, y, t_step=t_step, y_initial=y0, y_final=y1)
    assert po == pytest.approx(100 * math.exp(-math.pi * zeta / math.sqrt(1 - zeta ** 2)),
                               rel=1e-4)
    delta = y1 - y0
    idx = _in(t, t_step, t[-1])
    entry = _entry_by_hand(t[idx], y[idx] - y1, 0.02 * abs(delta))
    assert ts == pytest.approx(entry - t_step, rel=1e-12)
    # the 2 % envelope bound exp(-zeta wn ts) / sqrt(1 - zeta^2) = 0.02 bounds it from above
    assert ts <= -math.log(0.02 * math.sqrt(1 - zeta ** 2)) / (zeta * wn)
    # a 5 % band settles earlier
    _, ts5 = step_response_metrics(t, y, t_step=t_step, y_initial=y0, y_final=y1, band=0.05)
    entry5 = _entry_by_hand(t[idx], y[idx] - y1, 0.05 * abs(delta))
    assert ts5 == pytest.approx(entry5 - t_step, rel=1e-12) and ts5 < ts


def test_step_metrics_edge_cases():
    t = np.linspace(0, 2, 201)
    y = 1 - np.exp(-5 * t)              # no overshoot
    po, ts = step_response_metrics(t, y, t_step=0.0, y_initial=0.0, y_final=1.0)
    assert po == 0.0
    idx = _in(t, 0.0, 2.0)
    assert ts == pytest.approx(_entry_by_hand(t[idx], y[idx] - 1.0, 0.02))
    # never settles: the last sample outside the band
    po, ts = step_response_metrics(t, y, t_step=0.0, y_initial=0.0, y_final=1.0, t_end=0.5)
    assert math.isnan(ts)
    # every sample inside the band from the step on: 0
    flat = np.ones_like(t)
    assert step_response_metrics(t, flat, t_step=1.0, y_initial=0.0, y_final=1.0) == (0.0, 0.0)
    # overshoot in the direction of a negative step
    y = -1 + 0.0 * t
    y[50] = -1.25
    po, _ = step_response_metrics(t, y, t_step=0.0, y_initial=0.0, y_final=-1.0)
    assert po == pytest.approx(25.0)
    for bad in (0.0, 1.0, -0.1):
        with pytest.raises(ValueError, match="band: must be in"):
            step_response_metrics(t, y, t_step=0.0, y_initial=0.0, y_final=-1.0, band=bad)
    assert step_response_metrics(t, y, t_step=0.0, y_initial=0.0, y_final=-1.0,
                                 band=0.999).settling_time_s >= 0
    with pytest.raises(ValueError, match="zero step"):
        step_response_metrics(t, y, t_step=0.0, y_initial=1.0, y_final=1.0)


def test_recovery_time_against_a_loop_on_both_sides_of_the_threshold():
    t = np.linspace(0, 10, 1001)
    e = np.where(t < 3, 0.0, 0.5 * np.exp(-(t - 3)) * np.cos(4 * (t - 3)))
    for thr in (0.01, 0.05, 0.2):
        idx = _in(t, 3.0, 10.0)
        ref = _entry_by_hand(t[idx], e[idx], thr) - 3.0
        assert recovery_time(t, e, t0=3.0, threshold=thr) == pytest.approx(ref, rel=1e-12)
    # below the threshold throughout: 0; equal to it counts as recovered
    assert recovery_time(t, e, t0=3.0, threshold=0.5) == 0.0
    assert recovery_time(t, e, t0=3.0, threshold=0.4999) > 0.0
    # still out at the end of the window: nan
    assert math.isnan(recovery_time(t, e, t0=3.0, t1=3.05, threshold=0.01))
    with pytest.raises(ValueError):
        recovery_time(t, e, t0=3.0, threshold=0.0)
    # the crossing is interpolated linearly into the band of the same sign
    tt = np.array([0.0, 1.0, 2.0, 3.0])
    assert recovery_time(tt, [0.0, 1.0, -3.0, 0.0], t0=0.0, threshold=1.0) == \
        pytest.approx(2.0 + (-3.0 + 1.0) / (-3.0 - 0.0))
    assert recovery_time(tt, [0.0, 2.0, 0.0, 0.0], t0=0.0, threshold=1.0) == pytest.approx(1.5)


def test_final_value_window_bounds():
    t = np.linspace(0, 2, 21)
    v = t ** 2
    assert final_value(t, v, window=2.0) == pytest.approx(_trapz(t, v) / 2.0)
    assert final_value(t, v, window=2.0 + 0.5e-9) == pytest.approx(_trapz(t, v) / 2.0)
    with pytest.raises(ValueError, match="window: longer than the record"):
        final_value(t, v, window=2.0 + 2e-9)
    with pytest.raises(ValueError):
        final_value(t, v, window=0.0)


# ------------------------------------------------------------------------- batch divergence
I_TEST = 0.05


def _loop():
    x, u, d = ca.SX.sym("x", 2), ca.SX.sym("u", 1), ca.SX.sym("d", 1)
    rhs = ca.Function("f", [x, u, d], [ca.vertcat(x[1], (u + d) / I_TEST)])
    plant = Plant("double_integrator", rhs, ("phi", "phi_dot"), ("tau_x",), ("tau_wx",))
    z, m, r, g = ca.SX.sym("z", 0), ca.SX.sym("m", 2), ca.SX.sym("r", 1), ca.SX.sym("k", 1)
    u = g[0] * m[0]
    ctrl = Controller("gain", ca.Function("gain", [z, m, r, g], [z, u, ca.vertcat(u)]),
                      np.zeros(0), 1e-3, (), ("pitch.u",), parameter_names=("k",), p0=[0.0])
    return build_closed_loop(plant, ctrl, plant_dt=1e-3)


def _first_row(k, limit, x0=1e-3, n=3000):
    """Exact sampled loop x[i+1] = A x[i] (RK4 is exact on this polynomial motion)."""
    h = 1e-3
    A = np.array([[1 + k * h * h / (2 * I_TEST), h], [k * h / I_TEST, 1.0]])
    x, rows = np.array([x0, 0.0]), [np.array([x0, 0.0])]
    for i in range(n):
        x = A @ x
        rows.append(x)
        if np.any(np.abs(x) > limit):
            return i + 1, np.array(rows)
    return None, np.array(rows)


@pytest.mark.parametrize("every", [1, 7])
def test_diverging_run_keeps_its_offending_row_and_is_nan_after_it(every):
    loop = _loop()
    ks = np.array([[0.8], [-0.5], [1.5], [0.4]])
    br = simulate_batch(loop, duration=2.0, x0=[1e-3, 0.0], p=ks, reference=0.0,
                        limits={"x": 0.5}, engine="sx", record_every=every)
    rows_t = br.t
    for r, k in enumerate(ks[:, 0]):
        row, exact = _first_row(k, 0.5, n=2000)
        st = br.status[r]
        if row is None:
            assert st.completed and np.all(np.isfinite(br.x[r]))
            continue
        assert not st.completed
        assert st.time == pytest.approx(row * 1e-3, abs=1e-12)
        j = int(np.argmax(np.abs(exact[row]) > 0.5))
        assert st.signal == ("phi", "phi_dot")[j]
        assert st.value == pytest.approx(exact[row][j], rel=1e-9)
        assert st.limit == 0.5 and st.group == "x" and st.axis == "pitch"
        assert abs(st.value) > 0.5
        plant_rows = np.rint(rows_t / 1e-3).astype(int)
        kept = plant_rows <= row
        assert np.all(np.isfinite(br.x[r][kept]))
        assert np.all(np.isnan(br.x[r][~kept])) and np.all(np.isnan(br.u[r][~kept]))
        assert br.x[r][kept] == pytest.approx(exact[plant_rows[kept]], rel=1e-9, abs=1e-15)
        if every == 1:
            assert br.x[r][row] == pytest.approx(exact[row], rel=1e-9)   # the offending row
            assert np.isnan(br.x[r][row + 1]).all()
        assert np.all(np.isnan(br.final_state[r]))
        # the error a single run raises is the same
        with pytest.raises(DivergenceError) as err:
            simulate(loop, x0=[1e-3, 0.0], p=[k], reference=0.0, limits={"x": 0.5},
                     duration=2.0, engine="sx")
        assert err.value.time == st.time and err.value.signal == st.signal
        with pytest.raises(DivergenceError):
            br.trajectory(r)
    assert [s.completed for s in br.status] == [False, True, False, True]
    assert set(br.diverged) == {0, 2}
    assert list(br.completed) == [False, True, False, True]
    assert br.trajectory(1).x == pytest.approx(br.x[1])
    assert np.all(np.isfinite(br.final_state[1]))


def test_metric_errors_name_the_argument_and_the_record():
    t = np.linspace(5.0, 7.0, 21)                 # a record that does not start at 0
    v = t ** 2
    with pytest.raises(ValueError) as err:
        final_value(t, v, window=2.1)
    assert str(err.value) == "window: longer than the record (2.0 s), got 2.1"
    assert final_value(t, v, window=2.0) == pytest.approx(_trapz(t, v) / 2.0)
    with pytest.raises(ValueError) as err:
        final_value(t, v, window=0.05)
    assert str(err.value) == ("window, t[-1]: window [6.95, 7.0] holds 1 sample(s), need at "
                              "least 2 (t spans [5.0, 7.0])")
    with pytest.raises(ValueError) as err:
        peak_abs(t, v, t0=5.01, t1=5.05)
    assert str(err.value) == ("t0, t1: window [5.01, 5.05] holds 0 sample(s), need at least 2 "
                              "(t spans [5.0, 7.0])")
    for call, msg in (
            (lambda: final_value(t, [1.0] * 20 + [math.nan]), "v: must be finite"),
            (lambda: recovery_time(t, [math.nan] * 21, t0=5.0, threshold=1.0),
             "e: must be finite"),
            (lambda: rms(t, [math.nan] * 21), "e: must be finite"),
            (lambda: step_response_metrics(t, [math.nan] * 21, t_step=5.0, y_initial=0.0,
                                           y_final=1.0), "y: must be finite"),
            (lambda: step_response_metrics(t, v, t_step=5, y_initial=0, y_final="a"),
             "y_final: expected a real number"),
            (lambda: step_response_metrics(t, v, t_step=5, y_initial="a", y_final=1),
             "y_initial: expected a real number"),
            (lambda: step_response_metrics(t, v, t_step=5, y_initial=0, y_final=1, band="x"),
             "band: expected a real number"),
            (lambda: step_response_metrics(t, v, t_step="q", y_initial=0, y_final=1),
             "t_step: expected a real number"),
            (lambda: step_response_metrics(t, v, t_step=5, t_end="q", y_initial=0, y_final=1),
             "t_end: expected a real number"),
            (lambda: recovery_time(t, v, t0=5.0, threshold="x"), "threshold: expected a real"),
            (lambda: final_value(t, v, window="x"), "window: expected a real number"),
            (lambda: peak_abs(t, v, t0="a"), "t0: expected a real number"),
            (lambda: peak_abs(t, v, t1="b"), "t1: expected a real number"),
            (lambda: peak_abs([0.0, 1.0, math.inf], [1.0, 2.0, 3.0]), "t: must be finite"),
            (lambda: final_value(t, v[:3]), "v: expected shape (21,)")):
        with pytest.raises((TypeError, ValueError)) as err:
            call()
        assert str(err.value).startswith(msg), (msg, str(err.value))


def test_batch_result_metadata_and_trajectories_equal_single_runs():
    """Every field of a run of the batch is the one sim.engine.simulate gives for that run;
    the arrays are read-only; per-run sequences are kept per run."""
    loop = _loop()
    n, T = 3, 0.2
    N = round(T / 1e-3)
    ks = np.array([[-0.5], [-1.0], [-2.0]])
    x0 = np.array([[1e-3, 0.0], [2e-3, 0.1], [0.0, -0.1]])
    ref = np.zeros((n, N + 1, 1))
    ref[1, N // 2:, 0] = 0.3
    dist = np.zeros((n, N + 1, 1))
    dist[2, :, 0] = 0.01
    br = simulate_batch(loop, duration=T, x0=x0, p=ks, reference=ref, disturbance=dist,
                        engine="sx")
    assert br.n_runs == n and br.record_every == 1 and br.t.size == N + 1
    assert br.engine == "sx" and 1 <= br.threads <= n
    for arr in (br.t, br.x, br.u, br.log, br.u_cmd, br.final_state, br.parameters,
                br.reference, br.disturbance):
        assert not arr.flags.writeable
    assert br.final_state.shape == (n, loop.n_state)
    for i in range(n):
        one = simulate(loop, x0=x0[i], p=ks[i], reference=ref[i], disturbance=dist[i],
                       duration=T, engine="sx")
        tr = br.trajectory(i)
        for name in ("t", "x", "u", "log", "reference", "disturbance", "u_cmd", "parameters"):
            assert np.array_equal(getattr(tr, name), getattr(one, name)), name
        for name in ("state_names", "input_names", "log_names", "reference_names",
                     "disturbance_names", "plant_name", "controller_name", "plant_dt",
                     "control_dt", "command_names", "parameter_names"):
            assert getattr(tr, name) == getattr(one, name), name
            if hasattr(br, name):
                assert getattr(br, name) == getattr(one, name), name
    assert br.trajectory(-1).x[5] == pytest.approx(br.x[n - 1][5])
    # run indices are checked on both ends
    br.trajectory(-n)
    for bad in (n, -n - 1):
        with pytest.raises(IndexError, match=rf"i: run index out of range 0\.\.{n - 1}, got"):
            br.trajectory(bad)
    for bad in (True, 1.0):
        with pytest.raises(TypeError, match="i: expected a run index"):
            br.trajectory(bad)
    # a single run runs on one thread; threads are capped by the runs
    assert simulate_batch(loop, duration=T, x0=x0[0], p=ks[0], reference=0.0).threads == 1
    assert simulate_batch(loop, duration=T, x0=x0, p=ks, reference=0.0, threads=8).threads == n
    assert simulate_batch(loop, duration=T, x0=x0, p=ks, reference=0.0, threads=1).threads == 1
    thin = simulate_batch(loop, duration=T, x0=x0, p=ks, reference=ref, disturbance=dist,
                          record_every=7,
                          engine="sx")
    rows = np.rint(thin.t / 1e-3).astype(int)
    assert rows[-1] == N and np.all(np.diff(rows[:-1]) == 7)
    assert np.array_equal(thin.reference[1], ref[1][rows])
    assert np.array_equal(thin.x, br.x[:, rows])


@pytest.mark.xfail(strict=True, reason="BatchResult.final_state is the state at the end of the "
                   "last (padded) chunk, not at t = N plant_dt as documented (issue 18 report)")
def test_batch_final_state_is_the_state_at_the_end_of_the_horizon():
    loop = _loop()                      # no controller, actuator or sensor state: s = x
    assert loop.n_state == 2
    br = simulate_batch(loop, duration=0.2, x0=[[1e-3, 0.0]], p=[[-0.5]], reference=0.0,
                        engine="sx")
    assert br.final_state[0] == pytest.approx(br.x[0][-1], rel=1e-9)


def test_batch_argument_errors_name_the_argument():
    loop = _loop()
    N = 200
    cases = [
        (dict(x0=[[0.0, 0.0]] * 3, p=[[1.0]] * 2), "n_runs: per-run arguments disagree"),
        (dict(x0=[0.0, 0.0], reference=np.zeros((2, N, 1))),
         "reference[0]: reference[0] must have shape (201, 1)"),
        (dict(x0=[0.0, 0.0], record_every="x"), "record_every"),
        (dict(x0=[0.0, 0.0], threads="x"), "threads"),
        (dict(x0=np.zeros((2, 2, 2))), "x0: expected a vector or one row per run"),
        (dict(x0=[0.0, 0.0], reference=np.zeros((1, 1, 1, 1))),
         "reference: expected (N+1, width)"),
        (dict(x0=[["a", "b"]]), "x0: expected numbers"),
    ]
    for kw, msg in cases:
        with pytest.raises((TypeError, ValueError)) as err:
            simulate_batch(loop, duration=0.2, engine="sx", **{"reference": 0.0, **kw})
        assert str(err.value).startswith(msg), (msg, str(err.value))
    with pytest.raises(TypeError, match="loop: expected a ClosedLoop"):
        simulate_batch(object(), duration=0.2, x0=[0.0, 0.0])
    # the error of a diverged run keeps its group
    br = simulate_batch(loop, duration=2.0, x0=[1e-3, 0.0], p=[[0.8]], reference=0.0,
                        limits={"x": 0.5}, engine="sx")
    err = br.status[0].error()
    assert err.group == "x" and err.limit == 0.5 and err.axis == "pitch"
    assert br.status[0].message == str(err)
