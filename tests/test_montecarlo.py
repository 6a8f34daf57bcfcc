"""Monte Carlo engine (sim.studies.montecarlo, ``hover-sim montecarlo``; issue 11 items 2-3).

Oracles: the documented draw order re-implemented here on ``numpy.random.default_rng`` (the
lognormal through SciPy's normal quantile), every draw re-run one by one through
``sim.studies.scenarios.run_scenario`` on a parameter set built here from the draw (``--set``-style
overrides through the public loader, the SX engine), ``numpy.percentile`` of those runs'
metrics, and the divergence ``run_scenario`` raises for the same draw.  The summaries of the
inline, process-pool and Dask executors must compare equal (less their timings).
"""

from __future__ import annotations

import json
import math
import socket

import numpy as np
import pytest

from design.parameters import ConfigError, load_parameters, parameters_from_dict
from sim.commands import montecarlo as mc_command
from sim.output import montecarlo_files
from sim.studies import draws
from sim.studies import montecarlo as mc
from sim.commands.hover_sim import main
from sim.engine import DivergenceError
from sim.studies.scenarios import run_scenario

PARAMS = load_parameters()
DURATION = 3.0


def _oracle_draws(seed, n, nominal, spread, dist_torque, scale, t_range, noise_range,
                  est_spread, distribution="uniform"):
    """The module docstring's draw order, written out independently."""
    from scipy.stats import norm

    rng = np.random.default_rng(seed)
    rows = []
    for _ in range(n):
        u = rng.random(9)
        s = int(rng.integers(0, 2 ** 63))
        if distribution == "uniform":
            f_i = 1 + np.asarray(spread) * (2 * u[0:3] - 1)
            f_e = 1 + est_spread * (2 * u[6:9] - 1)
        else:
            f_i = np.exp(np.asarray(spread) * norm.ppf(u[0:3]))
            f_e = np.exp(est_spread * norm.ppf(u[6:9]))
        rows.append({"inertia": np.asarray(nominal) * f_i,
                     "torque": None if dist_torque is None else
                     dist_torque * (scale[0] + (scale[1] - scale[0]) * u[3]),
                     "time": t_range[0] + (t_range[1] - t_range[0]) * u[4],
                     "noise": noise_range[0] + (noise_range[1] - noise_range[0]) * u[5],
                     "seed": s, "estimate": f_e})
    return rows


@pytest.mark.parametrize("distribution", ["uniform", "lognormal"])
def test_draws_follow_the_documented_order(distribution):
    params = load_parameters(overrides=[f"montecarlo.distribution={distribution}"])
    m = params.montecarlo
    rec = params.scenario("mrac_dr")
    want = _oracle_draws(7, 12, params.plant.inertia, m.inertia_rel_spread,
                         rec.disturbance.torque_nm, m.disturbance_scale, m.disturbance_time_s,
                         m.noise_std_deg, m.initial_estimate_rel_spread, distribution)
    d = draws.draw_runs(params, "mrac_dr", 12, seed=7)
    assert d.estimate_key == "mrac_fsf.initial_inertia"
    for i, w in enumerate(want):
        np.testing.assert_allclose(d.inertia[i], w["inertia"], rtol=1e-12)
        assert d.disturbance_torque_nm[i] == pytest.approx(w["torque"], rel=1e-12)
        assert d.disturbance_time_s[i] == pytest.approx(w["time"], rel=1e-12)
        assert d.noise_std_deg[i] == pytest.approx(w["noise"], rel=1e-12, abs=1e-15)
        assert int(d.noise_seed[i]) == w["seed"]
        np.testing.assert_allclose(d.estimate_factor[i], w["estimate"], rtol=1e-9)
    # run i's draws do not depend on N; another seed draws other values
    short = draws.draw_runs(params, "mrac_dr", 5, seed=7)
    np.testing.assert_array_equal(short.inertia, d.inertia[:5])
    np.testing.assert_array_equal(short.noise_seed, d.noise_seed[:5])
    other = draws.draw_runs(params, "mrac_dr", 12, seed=8)
    assert not np.any(other.inertia == d.inertia)
    again = draws.draw_runs(params, "mrac_dr", 12, seed=7)
    assert again.to_dict() == d.to_dict()


def test_what_is_drawn_depends_on_the_scenario():
    fsf = draws.draw_runs(PARAMS, "mrac_fsf", 3, seed=0)
    assert fsf.disturbance_torque_nm is None and fsf.disturbance_time_s is None
    assert fsf.estimate_key == "mrac_fsf.initial_inertia"
    prop = draws.draw_runs(PARAMS, "proportional", 3, seed=0)
    assert prop.estimate_key is None and prop.estimate_factor is None
    # the proportional scenario's mismatched plant is the nominal one the spread is around
    lo = np.array(PARAMS.scenario("proportional").plant_inertia) * 0.7
    hi = np.array(PARAMS.scenario("proportional").plant_inertia) * 1.3
    assert np.all((prop.inertia >= lo) & (prop.inertia <= hi))
    str_ = draws.draw_runs(PARAMS, "istr_linear", 2, seed=0)
    run = draws.run_parameters(PARAMS, "istr_linear", str_, 1)
    theta = np.array(dict(run.scenario("istr_linear").design)["theta0"])
    base = np.array(PARAMS.istr.theta0)
    f = str_.estimate_factor[1]
    np.testing.assert_allclose(theta[:, :2], base[:, :2], rtol=0)
    np.testing.assert_allclose(theta[:, 2:], base[:, 2:] / f[:, None], rtol=1e-15)
    # a run's set is what the loader makes of the same values
    dr = draws.draw_runs(PARAMS, "mrac_dr", 2, seed=4)
    run = draws.run_parameters(PARAMS, "mrac_dr", dr, 1)
    assert parameters_from_dict(run.to_dict(), source=run.source, overlay=False) == run
    rec = run.scenario("mrac_dr")
    assert rec.plant_inertia == tuple(dr.inertia[1]) and rec.noise_std_deg == dr.noise_std_deg[1]
    assert (rec.disturbance.axis, rec.disturbance.torque_nm, rec.disturbance.time_s) == \
        ("pitch", dr.disturbance_torque_nm[1], dr.disturbance_time_s[1])
    assert run.mrac_fsf.initial_inertia == tuple(
        b * f for b, f in zip(PARAMS.mrac_fsf.initial_inertia, dr.estimate_factor[1]))
    assert run.simulation.seed == int(dr.noise_seed[1])
    assert run.scenario_names == ("mrac_dr",)


def _draw_params(summary, i, scenario, extra=None):
    """Run ``i`` of a summary's draws as a parameter set built through the public loader from
    the shipped file, with that one scenario (a section the draw changes, e.g. [mrac_fsf]'s
    initial inertia for mrac_dr, is not judged against the other scenarios)."""
    import tomllib

    from design.parameters import paper_parameters_path

    d = summary["draws"]
    data = tomllib.loads(paper_parameters_path().read_text())
    scen = data["scenario"][scenario]
    data["scenario"] = {scenario: scen}
    scen.update(plant_inertia=d["inertia_kgm2"][i], noise_std_deg=d["noise_std_deg"][i])
    data["simulation"]["seed"] = d["noise_seed"][i]
    if d["disturbance_torque_nm"] is not None:
        rec = PARAMS.scenario(scenario).disturbance
        scen["disturbance"] = {"axis": rec.axis, "torque_nm": d["disturbance_torque_nm"][i],
                               "time_s": d["disturbance_time_s"][i]}
    if d["initial_estimate_key"] is not None:
        section, key = d["initial_estimate_key"].split(".")
        base = getattr(PARAMS.controller(section), key)
        data[section][key] = [b * f for b, f in zip(base, d["initial_estimate_factor"][i])]
    for k, v in (extra or {}).items():
        data.setdefault(k, {}).update(v)
    return parameters_from_dict(data, source="oracle", overlay=False)


@pytest.mark.parametrize("scenario", ["mrac_fsf", "mrac_dr"])
def test_percentiles_are_those_of_the_runs_one_by_one(scenario):
    # mrac_dr: 12 s, so that the reference's first edge (10 s) gives the disturbance window
    extra = {"montecarlo": {"disturbance_time_s": [2.0, 4.0]}} if scenario == "mrac_dr" else {}
    params = parameters_from_dict(extra, source="test") if extra else PARAMS
    duration = 12.0 if scenario == "mrac_dr" else DURATION
    res = mc.run_montecarlo(scenario, params, n_runs=5, seed=3, duration=duration)
    s = res.summary
    assert s["n_runs"] == 5 and s["completed"] == 5 and s["seed"] == 3
    per_run = []
    for i in range(5):
        r = run_scenario(scenario, _draw_params(s, i, scenario, extra), duration=duration,
                         engine="sx")
        if scenario == "mrac_dr":
            t_d = r.t[np.flatnonzero(np.abs(r.d[:, 0]) > 0)[0]]
            assert t_d == pytest.approx(s["draws"]["disturbance_time_s"][i], abs=r.dt_plant)
        per_run.append(r.metrics())
    keys = ["rms_error_deg", "max_abs_error_deg", "max_abs_input_nm", "inertia_rel_error_final",
            "inertia_estimate_initial"]
    if scenario == "mrac_dr":
        keys += ["peak_error_after_disturbance_deg", "disturbance_estimate_final"]
    for axis in ("pitch", "roll", "yaw"):
        for k in keys:
            vals = np.array([m[axis][k] for m in per_run])
            assert np.all(np.isfinite(vals)), (axis, k)
            want = np.percentile(vals, mc.PERCENTILES)
            got = [s["metrics"][axis][k][f"p{q}"] for q in mc.PERCENTILES]
            np.testing.assert_allclose(got, want, rtol=1e-9, atol=1e-12, err_msg=f"{axis} {k}")
            assert s["metrics"][axis][k]["n"] == 5
        for i in range(5):   # the runs' own metrics, key by key
            for k, v in per_run[i][axis].items():
                got = res.metrics[i][axis][k]
                assert got == pytest.approx(v, rel=1e-9, abs=1e-12, nan_ok=True), (i, axis, k)


def test_percentiles_with_not_measurable_and_not_settled_values():
    got = mc.percentiles([1.0, math.nan, 3.0, 2.0, math.inf, math.inf])
    want = np.percentile([1.0, 2.0, 3.0, 1e300, 1e300], mc.PERCENTILES)
    assert got["n"] == 5 and got["n_nan"] == 1 and got["n_inf"] == 2
    for q, w in zip(mc.PERCENTILES, want):      # inf sorts above every number
        assert (got[f"p{q}"] == w) if w < 1e299 else got[f"p{q}"] == math.inf, (q, got)
    assert got["p25"] == 2.0        # at a sample next to inf: that sample, not nan
    empty = mc.percentiles([math.nan, math.nan])
    assert empty["n"] == 0 and all(math.isnan(empty[f"p{q}"]) for q in mc.PERCENTILES)


def test_diverging_draws_are_failures_with_time_and_signal():
    """A torque bound between the draws' peak inputs: some runs diverge, each exactly where
    run_scenario stops on the same draw; the others are summarised alone."""
    extra = {"simulation": {"max_torque_nm": 0.2}}
    params = parameters_from_dict(extra, source="test")
    res = mc.run_montecarlo("mrac_fsf", params, n_runs=8, seed=0, duration=DURATION)
    s, f = res.summary, res.summary["failures"]
    diverged = {d["run"]: d for d in f["diverged"]}
    assert 0 < len(diverged) < 8, "the bound should split the draws"
    for i in range(8):
        p = _draw_params(s, i, "mrac_fsf", extra)
        if i in diverged:
            with pytest.raises(DivergenceError) as err:
                run_scenario("mrac_fsf", p, duration=DURATION, engine="sx")
            e, d = err.value, diverged[i]
            assert (d["signal"], d["axis"], d["limit"]) == (e.signal, e.axis, e.limit)
            assert d["time_s"] == pytest.approx(e.time, abs=1e-9)
            assert d["value"] == pytest.approx(e.value, rel=1e-9)
            assert res.metrics[i] is None and not res.status[i].completed
        else:
            run_scenario("mrac_fsf", p, duration=DURATION, engine="sx")   # completes
    assert s["completed"] == 8 - len(diverged) == s["metrics"]["pitch"]["rms_error_deg"]["n"]
    assert f["diverged_count"] == len(diverged) and f["count"] >= len(diverged)


def test_requirements_missed_are_counted_per_run():
    params = load_parameters(overrides=["montecarlo.max_rms_error_deg=0.1",
                                        "montecarlo.require_settled=true"])
    res = mc.run_montecarlo("mrac_fsf", params, n_runs=4, seed=1, duration=DURATION)
    f = res.summary["failures"]
    want = {(i, a) for i, m in enumerate(res.metrics) for a in m
            if m[a]["rms_error_deg"] > 0.1}
    got = {(x["run"], x["axis"]) for x in f["requirement_missed"] if x["metric"] == "rms_error_deg"}
    assert got == want and want        # the yaw error of the paper's I0 = 0.8 is ~0.9 deg
    # a 3 s run has no switch to settle after: 'settled' is not measurable, not judged
    assert not [x for x in f["requirement_missed"] if x["metric"] == "settled"]
    assert f["requirement_missed_count"] == len({i for i, _ in want})


def _json(summary):
    return json.loads(montecarlo_files.summary_json(mc.comparable_summary(summary)))


def test_summary_is_the_same_whatever_the_workers_and_executor():
    """--workers 1 (inline) == --workers 2 (process pool) == Dask on a LocalCluster(n_workers=2,
    processes=True): as a Client object, and by its scheduler's address."""
    distributed = pytest.importorskip("dask.distributed")
    params = load_parameters(overrides=["montecarlo.runs_per_task=3"])
    kw = dict(n_runs=10, seed=5, duration=DURATION)
    inline = mc.run_montecarlo("mrac_fsf", params, workers=1, **kw)
    pool = mc.run_montecarlo("mrac_fsf", params, workers=2, **kw)
    assert inline.summary["throughput"]["where"] == "inline"
    assert pool.summary["throughput"]["tasks"] == 4
    want = _json(inline.summary)
    assert _json(pool.summary) == want
    with distributed.LocalCluster(n_workers=2, processes=True, threads_per_worker=1,
                                  dashboard_address=None) as cluster, \
            distributed.Client(cluster) as client:
        by_client = mc.run_montecarlo("mrac_fsf", params, executor=client, **kw)
        by_address = mc.run_montecarlo("mrac_fsf", params, executor="dask",
                                       scheduler=cluster.scheduler_address, **kw)
    assert _json(by_client.summary) == want
    assert _json(by_address.summary) == want
    assert by_address.summary["throughput"]["where"] == cluster.scheduler_address
    # and the summary is not trivially equal: another seed gives other percentiles
    other = mc.run_montecarlo("mrac_fsf", params, workers=1, n_runs=10, seed=6,
                              duration=DURATION)
    assert _json(other.summary)["metrics"] != want["metrics"]


def test_cli_writes_the_summary_and_figure(tmp_path, capsys):
    out = tmp_path / "mc"
    code = main(["montecarlo", "mrac_fsf", "--n", "4", "--duration", "2", "--out", str(out),
                 "--format", "json", "--seed", "2"])
    cap = capsys.readouterr()
    assert code == 0, cap.err
    # stderr is not a terminal: no progress bar; the files written are named there (stdout
    # carries the JSON)
    assert cap.err.splitlines() == [f"wrote {out / 'summary.json'}", f"wrote {out / 'boxplots.png'}"]
    on_disk = json.loads((out / "summary.json").read_text())
    assert json.loads(cap.out) == on_disk
    assert on_disk["n_runs"] == 4 and on_disk["seed"] == 2 and on_disk["duration_s"] == 2.0
    assert on_disk["distributions"]["inertia_rel_spread"] == [0.3, 0.3, 0.3]
    assert set(on_disk["throughput"]) >= {"wall_time_s", "runs_per_s"}
    assert (out / "boxplots.png").stat().st_size > 1000
    same = mc.run_montecarlo("mrac_fsf", PARAMS, n_runs=4, seed=2, duration=2.0)
    assert _json(same.summary) == mc.comparable_summary(on_disk)
    assert main(["montecarlo", "mrac_fsf", "--n", "2", "--duration", "2", "--out",
                 str(out), "--no-figures"]) == 0
    text = capsys.readouterr().out
    assert "2 runs (seed 0" in text and "rms_error_deg" in text and "runs/s" in text


def test_progress_bar_is_plain_text():
    import io

    buf = io.StringIO()
    bar = mc_command._Progress("mrac_fsf", stream=buf)
    bar(3, 8)
    bar(8, 8)
    text = buf.getvalue()
    assert "3/8 runs" in text and "8/8 runs" in text and text.endswith("\n")
    assert "\r" in text and "\x1b" not in text


def _free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.mark.parametrize("args, expect", [
    (["--n", "0"], "--n: must be >= 1"),
    (["--n", "abc"], "--n: expected an integer"),
    (["--n", "2", "--workers", "0"], "--workers: must be >= 1"),
    (["--n", "2", "--seed", "-1"], "--seed: must be >= 0"),
    (["--n", "2", "--executor", "threads"], "--executor: must be one of process, dask"),
    (["--n", "2", "--scheduler", "tcp://127.0.0.1:1"], "--scheduler: needs --executor dask"),
    (["--n", "2", "--set", "montecarlo.disturbance_scale=[2.0, 1.0]"],
     "montecarlo.disturbance_scale: a range [low, high] whose low end"),
    (["--n", "2", "--set", "montecarlo.inertia_rel_spread=[1.0, 0.3, 0.3]"],
     "montecarlo.inertia_rel_spread[0]: must be <= 0.9"),
    (["--n", "2", "--set", "montecarlo.distribution=normal"], "montecarlo.distribution: must be"),
])
def test_cli_bad_input_is_one_line_exit_2(args, expect, tmp_path, capsys):
    code = main(["montecarlo", "mrac_fsf", "--out", str(tmp_path), *args])
    err = capsys.readouterr().err
    assert code == 2, err
    assert err.count("\n") == 1 and expect in err and err.startswith("hover-sim: "), err


def test_cli_unknown_scenario_dask_missing_and_unreachable_scheduler(tmp_path, capsys,
                                                                       monkeypatch):
    assert main(["montecarlo", "nope", "--n", "2", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "SCENARIO: unknown scenario 'nope'" in err
    pytest.importorskip("dask.distributed")
    monkeypatch.setattr(mc, "CONNECT_TIMEOUT_S", 1.0)
    address = f"tcp://127.0.0.1:{_free_port()}"
    assert main(["montecarlo", "mrac_fsf", "--n", "2", "--duration", "2", "--out", str(tmp_path),
                 "--executor", "dask", "--scheduler", address]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and f"--scheduler {address}: cannot reach" in err, err
    monkeypatch.setitem(__import__("sys").modules, "dask.distributed", None)
    assert main(["montecarlo", "mrac_fsf", "--n", "2", "--out", str(tmp_path),
                 "--executor", "dask"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "hover-adaptive[dist]" in err, err


def test_a_draw_the_loader_refuses_is_one_line_exit_2(tmp_path, capsys):
    """A disturbance scaled beyond its key's range (|torque| <= 1000 N m) is refused before
    anything runs, naming the run and the key."""
    args = ["montecarlo", "mrac_dr", "--n", "3", "--out", str(tmp_path), "--set",
            "scenario.mrac_dr.disturbance.torque_nm=500", "--set",
            "montecarlo.disturbance_scale=[5.0, 10.0]"]
    assert main(args) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1, err
    assert "montecarlo: run 0 of seed 0" in err and "disturbance.torque_nm" in err, err
    assert not (tmp_path / "summary.json").exists()


def test_python_api_argument_errors():
    from sim._checks import ArgumentError, ArgumentTypeError

    with pytest.raises(ArgumentError, match="^n_runs: must be >= 1"):
        mc.run_montecarlo("mrac_fsf", n_runs=0)
    with pytest.raises(ArgumentTypeError, match="^n_runs: expected an integer"):
        mc.run_montecarlo("mrac_fsf", n_runs=2.5)
    with pytest.raises(ArgumentError, match="^executor: must be one of"):
        mc.run_montecarlo("mrac_fsf", n_runs=2, executor="threads")
    with pytest.raises(ArgumentTypeError, match="^executor: expected"):
        mc.run_montecarlo("mrac_fsf", n_runs=2, executor=object())
    with pytest.raises(ValueError, match="unknown scenario"):
        mc.run_montecarlo("nope", n_runs=2)
    with pytest.raises(ConfigError):
        load_parameters(overrides=["montecarlo.noise_std_deg=[0.1, 0.0]"])


def test_a_task_returns_arrays_equal_to_the_runs_one_by_one():
    """A worker's block: metrics as one (run, axis, metric) array and the diverged runs'
    statuses, equal to the bit to run_scenario on each draw with the same engine (the
    compiled one when there is a compiler), and the summary built from them."""
    from sim.engine.compiled import find_compiler

    engine = "compiled" if find_compiler() else "sx"
    extra = {"simulation": {"max_torque_nm": 0.2}}         # some draws diverge
    params = parameters_from_dict(extra, source="test")
    d = draws.draw_runs(params, "mrac_fsf", 6, seed=0)
    task = mc._Task("mrac_fsf", params, d.block(1, 6), None, DURATION, engine, ())
    block = mc._run_block(task)
    assert block.first == 1 and block.metrics.shape == (5, 3, len(block.keys))
    assert block.metrics.dtype == np.float64 and block.cpu_seconds > 0
    summary = {"draws": d.to_dict()}
    n_diverged = 0
    for j in range(5):
        p = _draw_params(summary, 1 + j, "mrac_fsf", extra)
        try:
            want = run_scenario("mrac_fsf", p, duration=DURATION, engine=engine).metrics()
        except DivergenceError as err:
            n_diverged += 1
            assert not block.completed[j] and np.all(np.isnan(block.metrics[j]))
            st = block.status[1 + j]
            assert (st.time, st.signal, st.axis, st.value, st.limit) == \
                (err.time, err.signal, err.axis, err.value, err.limit)
            continue
        assert block.completed[j]
        for ia, axis in enumerate(("pitch", "roll", "yaw")):
            assert [k for k, here in zip(block.keys, block.present[j]) if here] == \
                list(want[axis])
            for k, v in want[axis].items():
                got = block.metrics[j, ia, block.keys.index(k)]
                assert got == v or (math.isnan(got) and math.isnan(v)), (j, axis, k)
    assert 0 < n_diverged < 5, "the bound should split the draws"
    rows = block.rows()
    assert [i for i, _, _ in rows] == list(range(1, 6))
    assert all((m is None) == (not st.completed) for _, st, m in rows)
