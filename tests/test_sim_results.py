"""Tests of sim.output.results (engine run -> SimResult -> metrics, TimeResponseData, metrics.json) and of
the ``ax=`` form of the sim.output.figures helpers.

The claims are re-judged from the ``metrics.json`` of a 32 s paper run (no figures, no files):
at 32 s the disturbance recovery of ``mrac_dr`` has not happened (``recovery_time_s = inf``),
which the former ``null`` encoding turned into "not measurable" on re-reading.
"""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from sim.output import evaluate as ev
from sim.output import results as R
from sim.output.report import NOT_MEASURABLE, assess_all

ROOT = Path(__file__).resolve().parents[1]
AXES = ("pitch", "roll", "yaw")


# --------------------------------------------------------------------------------------------
# synthetic engine run
# --------------------------------------------------------------------------------------------

def _trajectory(n=41, *, M=4, u_cmd=False, seed=0):
    rng = np.random.default_rng(seed)
    t = np.arange(n) * 0.01
    names = [f"{a}.{s}" for s in ("y_m", "e", "inertia_hat", "d_hat") for a in AXES]
    names += ["pitch.only_one_axis"]
    traj = SimpleNamespace(
        t=t, x=rng.normal(size=(n, 6)), u=rng.normal(size=(n, 3)),
        log=rng.normal(size=(n, len(names))), log_names=tuple(names),
        reference=rng.normal(size=(n, 3)), disturbance=np.zeros((n, 3)),
        plant_dt=0.01, control_dt=0.01 * M)
    if u_cmd:
        traj.u_cmd = traj.u + 0.5
    return traj


def _result(**kw):
    traj = _trajectory(**kw)
    return traj, R.result_from_trajectory(
        traj, scenario="synthetic", plant="linear",
        true_values={"inertia_hat": (0.1, 0.2, 0.3), "not_logged": (1.0, 2.0, 3.0)},
        steps_per_period=4, params_source="test")


def test_result_from_trajectory_arranges_the_logs_per_axis():
    traj, r = _result()
    assert isinstance(r, R.SimResult)
    np.testing.assert_array_equal(r.y, traj.x[:, [0, 2, 4]])
    col = {n: j for j, n in enumerate(traj.log_names)}
    np.testing.assert_array_equal(r.y_m, traj.log[:, [col[f"{a}.y_m"] for a in AXES]])
    np.testing.assert_array_equal(r.e, r.y - r.y_m)          # recomputed, the 'e' log dropped
    assert list(r.estimates) == ["inertia_hat", "d_hat"]      # only logs on all three axes
    np.testing.assert_array_equal(r.estimates["d_hat"],
                                  traj.log[:, [col[f"{a}.d_hat"] for a in AXES]])
    assert r.true_values == {"inertia_hat": (0.1, 0.2, 0.3)}  # only logged names kept
    assert r.sample_mask.tolist() == [i % 4 == 0 for i in range(traj.t.size)]
    assert (r.dt_plant, r.dt_control, r.params_source) == (0.01, 0.04, "test")
    assert r.u_cmd is r.u and not R.distinct_u_cmd(r)


def test_result_from_trajectory_keeps_a_separate_commanded_input():
    traj, r = _result(u_cmd=True)
    np.testing.assert_array_equal(r.u_cmd, traj.u_cmd)
    np.testing.assert_array_equal(r.u, traj.u)
    assert R.distinct_u_cmd(r)


def test_result_from_trajectory_errors_name_the_argument():
    traj = _trajectory()
    kw = dict(scenario="s", plant="linear", true_values={}, params_source="x")
    with pytest.raises(TypeError, match=r"^steps_per_period"):
        R.result_from_trajectory(traj, steps_per_period=2.0, **kw)
    with pytest.raises(ValueError, match=r"^steps_per_period"):
        R.result_from_trajectory(traj, steps_per_period=0, **kw)
    with pytest.raises(TypeError, match=r"^true_values"):
        R.result_from_trajectory(traj, steps_per_period=1, **{**kw, "true_values": [1, 2]})
    renamed = tuple(n.replace("y_m", "ym") for n in traj.log_names)
    assert renamed != traj.log_names, "test setup: no 'y_m' log to rename"
    traj.log_names = renamed
    with pytest.raises(ValueError, match=r"^traj: no reference-model output"):
        R.result_from_trajectory(traj, steps_per_period=1, **kw)


def test_scenarios_reexports_the_one_simresult():
    from sim.studies import scenarios

    assert scenarios.SimResult is R.SimResult
    assert "SimResult" in scenarios.__all__


# --------------------------------------------------------------------------------------------
# metrics: only the families that apply
# --------------------------------------------------------------------------------------------

_CORE = ("reference", "step_response", "tracking", "input")
FAMILIES = {
    "proportional": _CORE,
    "istr_linear": _CORE + ("intersample", "inertia", "str_parameters", "estimation_error",
                            "excitation"),
    "istr_nonlinear": _CORE + ("intersample", "inertia", "str_parameters", "estimation_error",
                               "excitation"),
    "mrac_fsf": _CORE + ("inertia", "excitation"),
    "mrac_of": _CORE + ("inertia", "estimation_error", "excitation"),
    "mrac_dr": _CORE + ("inertia", "disturbance", "disturbance_estimate",
                        "inertia_at_disturbance", "excitation"),
}


def test_metric_families_partition_the_metric_names():
    keys = [k for f in ev.METRIC_FAMILIES.values() for k in f]
    assert sorted(keys) == sorted(ev.METRIC_NAMES) and len(keys) == len(set(keys))


@pytest.mark.parametrize("name", list(FAMILIES))
def test_metrics_hold_only_the_families_of_the_scenario(name):
    from sim.studies.scenarios import run_scenario

    r = run_scenario(name, duration=1.0)
    assert ev.metric_families(r) == FAMILIES[name]
    m = r.metrics()
    keep = [k for k in ev.METRIC_NAMES if any(k in ev.METRIC_FAMILIES[f] for f in FAMILIES[name])]
    full = ev.scenario_metrics(r)
    for axis in AXES:
        assert list(m[axis]) == keep
        for k in keep:
            assert m[axis][k] == pytest.approx(full[axis][k], nan_ok=True)
        # what is left out is nan for every axis (not applicable), never a measured value
        assert all(math.isnan(full[axis][k]) for k in set(ev.METRIC_NAMES) - set(keep))


def test_metrics_rejects_a_non_bool_applicable_only():
    _, r = _result()
    with pytest.raises(TypeError, match=r"^applicable_only"):
        ev.scenario_metrics(r, applicable_only=1)


# --------------------------------------------------------------------------------------------
# to_timeresponse
# --------------------------------------------------------------------------------------------

def test_to_timeresponse_labels_and_arrays():
    import control

    _, r = _result(u_cmd=True)
    resp = r.to_timeresponse()
    assert isinstance(resp, control.TimeResponseData)
    np.testing.assert_array_equal(resp.time, r.t)
    # every label carries its unit (SI, as stored)
    assert resp.output_labels == ["pitch (rad)", "roll (rad)", "yaw (rad)", "pitch.y_m (rad)",
                                  "roll.y_m (rad)", "yaw.y_m (rad)"]
    np.testing.assert_array_equal(resp.outputs, np.vstack([r.y.T, r.y_m.T]))
    assert resp.input_labels == [f"{a}.{k} ({unit})" for k, unit in (
        ("u", "N m"), ("u_c", "rad"), ("d", "N m"), ("u_cmd", "N m")) for a in AXES]
    np.testing.assert_array_equal(resp.inputs, np.vstack([r.u.T, r.u_c.T, r.d.T, r.u_cmd.T]))
    assert resp.state_labels == (
        ["pitch.angle (rad)", "pitch.rate (rad/s)", "roll.angle (rad)", "roll.rate (rad/s)",
         "yaw.angle (rad)", "yaw.rate (rad/s)"]
        + [f"{a}.{k} ({unit})" for k, unit in (("inertia_hat", "kg m^2"), ("d_hat", "N m"))
           for a in AXES])
    assert resp.params["units"]["pitch.rate"] == "rad/s"
    assert resp.params["units"]["yaw.inertia_hat"] == "kg m^2"
    np.testing.assert_array_equal(resp.states, np.vstack(
        [r.x.T, r.estimates["inertia_hat"].T, r.estimates["d_hat"].T]))
    assert resp.params["pitch.inertia_hat"] == 0.1 and resp.params["yaw.inertia_hat"] == 0.3
    assert resp.params["dt_control"] == 0.04 and resp.sysname == "synthetic"
    # a signal by its label
    np.testing.assert_array_equal(resp.outputs[resp.output_labels.index("roll.y_m (rad)")],
                                  r.y_m[:, 1])
    np.testing.assert_array_equal(resp.states[resp.state_labels.index("yaw.d_hat (N m)")],
                                  r.estimates["d_hat"][:, 2])
    assert resp.ninputs == 12 and resp.noutputs == 6 and resp.nstates == 12


def test_to_timeresponse_omits_u_cmd_when_it_is_u():
    _, r = _result()
    resp = r.to_timeresponse()
    assert resp.input_labels == [f"{a}.{k} ({unit})" for k, unit in (
        ("u", "N m"), ("u_c", "rad"), ("d", "N m")) for a in AXES]
    # the engine's u_cmd equals u element by element without an actuator: still omitted
    traj = _trajectory()
    traj.u_cmd = traj.u.copy()
    r2 = R.result_from_trajectory(traj, scenario="s", plant="linear", true_values={},
                                  steps_per_period=1, params_source="x")
    assert r2.to_timeresponse().ninputs == 9 and not R.distinct_u_cmd(r2)


def test_to_timeresponse_labels_other_command_widths_by_index():
    traj = _trajectory()
    traj.u_cmd = np.ones((traj.t.size, 4))          # e.g. four motor commands
    r = R.result_from_trajectory(traj, scenario="s", plant="linear", true_values={},
                                 steps_per_period=1, params_source="x")
    resp = r.to_timeresponse()
    assert resp.input_labels[-4:] == ["u_cmd[0]", "u_cmd[1]", "u_cmd[2]", "u_cmd[3]"]
    np.testing.assert_array_equal(resp.inputs[-4:], r.u_cmd.T)


# --------------------------------------------------------------------------------------------
# metrics.json encoding
# --------------------------------------------------------------------------------------------

def _synthetic():
    return {"s": {"pitch": {"a": 1.5, "b": math.inf, "c": math.nan, "d": -math.inf,
                            "e": np.float64(2.0), "f": 0.0}},
            "t": {"yaw": {"a": -3.25e-17}}}


def _same(a, b):
    assert a.keys() == b.keys()
    for k in a:
        if isinstance(a[k], dict):
            _same(a[k], b[k])
        else:
            assert type(b[k]) is float
            assert (math.isnan(a[k]) and math.isnan(b[k])) or a[k] == b[k], (k, a[k], b[k])


def test_metrics_json_encodes_non_finite_values_distinctly_and_reads_them_back(tmp_path):
    text = R.metrics_to_json(_synthetic(), diverged={"x": "diverged at t = 1 s"})
    doc = json.loads(text)
    assert "null" not in text and "NaN" not in text and "Infinity" not in text
    assert doc["schema_version"] == R.METRICS_SCHEMA_VERSION
    assert doc["non_finite"] == dict(R.NON_FINITE)
    assert doc["scenarios"]["s"]["pitch"] == {"a": 1.5, "b": "inf", "c": "nan", "d": "-inf",
                                              "e": 2.0, "f": 0.0}
    p = tmp_path / "metrics.json"
    p.write_text(text)
    back = R.read_metrics(p)
    _same(_synthetic(), back["scenarios"])
    assert back["diverged"] == {"x": "diverged at t = 1 s"}
    assert R.decode_metrics(R.encode_metrics(_synthetic())).keys() == _synthetic().keys()


def test_paper_metrics_to_json_is_the_results_encoder():
    from sim.studies import paper

    assert paper.metrics_to_json is R.metrics_to_json


def test_read_metrics_rejects_old_or_foreign_files(tmp_path):
    old = tmp_path / "old.json"
    old.write_text(json.dumps({"scenarios": {"s": {"pitch": {"a": None}}}, "diverged": {}}))
    with pytest.raises(ValueError, match=r"old\.json: no schema_version .* version 2"):
        R.read_metrics(old)
    other = tmp_path / "other.json"
    other.write_text(json.dumps({"schema_version": 7, "scenarios": {}}))
    with pytest.raises(ValueError, match=r"other\.json: schema_version 7; .* version 2"):
        R.read_metrics(other)
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps({"schema_version": 2, "scenarios": {"s": {"pitch": {"a": None}}}}))
    with pytest.raises(ValueError, match=r"bad\.json: scenarios\.s\.pitch\.a: null"):
        R.read_metrics(bad)
    word = tmp_path / "word.json"
    word.write_text(json.dumps({"schema_version": 2, "scenarios": {"s": {"pitch": {"a": "x"}}}}))
    with pytest.raises(ValueError, match=r"word\.json: scenarios\.s\.pitch\.a: expected a number"):
        R.read_metrics(word)
    junk = tmp_path / "junk.json"
    junk.write_text("{not json")
    with pytest.raises(ValueError, match=r"junk\.json: not a JSON file"):
        R.read_metrics(junk)
    with pytest.raises(ValueError, match=r"^extra: reserved"):
        R.metrics_to_json({}, extra={"scenarios": 1})
    with pytest.raises(TypeError, match=r"^metrics"):
        R.metrics_to_json([1, 2])


def _values_equal(a: dict, b: dict) -> bool:
    return a.keys() == b.keys() and all(
        (isinstance(x, float) and isinstance(y, float) and math.isnan(x) and math.isnan(y))
        or x == y for x, y in ((a[k], b[k]) for k in a))


def test_claims_rejudged_from_metrics_json_get_the_verdicts_of_the_run(tmp_path):
    from design.parameters import load_parameters
    from sim.studies.paper import run_paper, variant_parameters

    params = variant_parameters(load_parameters(), {"simulation": {"duration_s": 32.0}})
    run = run_paper(params, out=tmp_path, progress=None, figures=False, trajectories=False,
                    workers=0)
    text = run.metrics_path.read_text()
    assert '"inf"' in text and "null" not in text
    doc = R.read_metrics(run.metrics_path)
    assert set(doc["scenarios"]) == set(run.metrics)
    for name, axes in run.metrics.items():
        for axis, values in axes.items():
            assert _values_equal(values, doc["scenarios"][name][axis]), (name, axis)
    again = assess_all(doc["scenarios"])
    assert [a.claim.id for a in again] == [a.claim.id for a in run.assessments]
    for a, b in zip(run.assessments, again):
        assert a.verdict == b.verdict, a.claim.id
        assert _values_equal(a.measured, b.measured), a.claim.id
    claims = {c["id"]: c["verdict"] for c in json.loads(run.claims_path.read_text())["claims"]}
    assert claims == {a.claim.id: a.verdict for a in again}
    # the case that motivated the encoding: recovery never happened within the run (inf),
    # a judged claim; read as nan (the former null) it would be "not measurable"
    by_id = {a.claim.id: a for a in again}
    assert by_id["V-E.3"].measured["pitch"] == math.inf
    assert by_id["V-E.3"].verdict != NOT_MEASURABLE
    as_null = {s: {ax: {k: math.nan if math.isinf(v) else v for k, v in m.items()}
                   for ax, m in axes.items()} for s, axes in doc["scenarios"].items()}
    assert {a.claim.id: a.verdict for a in assess_all(as_null)}["V-E.3"] == NOT_MEASURABLE


# --------------------------------------------------------------------------------------------
# figures: ax=
# --------------------------------------------------------------------------------------------

@pytest.fixture
def signals():
    t = np.linspace(0.0, 20.0, 401)
    uc = np.radians(5) * np.sign(np.sin(np.pi * t / 10 + 1e-9))
    y = np.column_stack([uc * (1 - np.exp(-t)), 0.5 * uc, 0.2 * uc])
    return t, np.column_stack([uc, uc, uc]), y


def _axes(n):
    from matplotlib.figure import Figure

    fig = Figure()
    return fig, list(fig.subplots(n, 1, squeeze=False)[:, 0])


def test_plot_helpers_draw_into_user_axes_and_save_nothing(signals, tmp_path, monkeypatch):
    from sim.output import figures as F

    monkeypatch.chdir(tmp_path)
    t, uc, y = signals
    fig, axes = _axes(3)
    out = F.plot_tracking(t, u_c=uc, y=y, y_m=0.9 * y, title="Fig. 16", ax=axes)
    assert out is fig
    for j, ax in enumerate(axes):
        lines = ax.get_lines()
        assert [ln.get_label() for ln in lines] == ["$u_c$ (command)", "$y_m$ (model)",
                                                    "$y$ (output)"]
        np.testing.assert_allclose(lines[2].get_ydata(), np.degrees(y[:, j]))
        assert ax.get_ylabel() == f"{('Pitch', 'Roll', 'Yaw')[j]} (deg)"
    assert axes[0].get_title() == "Fig. 16" and fig.get_suptitle() == ""
    fig1, (ax1,) = _axes(1)
    assert F.plot_error(t, e=y[:, 0], axis_labels=("Pitch",), ax=ax1) is fig1
    np.testing.assert_allclose(ax1.get_lines()[-1].get_ydata(), np.degrees(y[:, 0]))
    fig2, axes2 = _axes(2)
    assert F.plot_input(t, u=y[:, :2], axis_labels=("Pitch", "Yaw"), ax=np.array(axes2)) is fig2
    assert axes2[1].get_ylabel() == "Yaw torque (N m)"
    fig3, axes3 = _axes(2)
    assert F.plot_estimates(t, estimates={"a": t, "b": 2 * t}, true_values={"a": 1.0},
                            ax=axes3) is fig3
    assert len(axes3[0].get_lines()) == 2 and len(axes3[1].get_lines()) == 1
    fig4, axes4 = _axes(2)
    panels = [[("x", t, t, {"color": "tab:red"})], [("|x|", t[1:], t[1:], {})]]
    assert F.plot_lines(t, panels=panels, ylabels=["x", "|x|"], logy=[False, True],
                        ax=axes4) is fig4
    assert axes4[1].get_yscale() == "log"
    assert not list(tmp_path.iterdir())                  # nothing written anywhere


def test_plot_into_a_subfigure_returns_the_root_figure(signals):
    from matplotlib.figure import Figure

    from sim.output import figures as F

    t, uc, y = signals
    fig = Figure()
    left, _ = fig.subfigures(1, 2)
    axes = left.subplots(3, 1)
    assert F.plot_tracking(t, u_c=uc, y=y, ax=axes) is fig


def test_plot_without_ax_or_path_returns_a_new_figure_and_path_form_writes_png(signals,
                                                                               tmp_path):
    from matplotlib.figure import Figure

    from sim.output import figures as F

    t, uc, y = signals
    fig = F.plot_tracking(t, u_c=uc, y=y, title="T")
    assert isinstance(fig, Figure) and len(fig.axes) == 3 and fig.get_suptitle() == "T"
    p = F.plot_tracking(tmp_path / "a.png", t, u_c=uc, y=y, title="T",
                        axis_labels=("P", "R", "Y"))
    assert p == tmp_path / "a.png" and p.read_bytes()[:4] == b"\x89PNG"
    assert F.save_figure(fig, tmp_path / "b.png").stat().st_size > 10_000


def test_plot_ax_errors_name_the_argument(signals, tmp_path):
    from sim.output import figures as F

    t, uc, y = signals
    _, axes = _axes(2)
    with pytest.raises(ValueError, match=r"^ax: expected 3 Axes"):
        F.plot_tracking(t, u_c=uc, y=y, ax=axes)
    with pytest.raises(ValueError, match=r"^ax: give either path"):
        F.plot_input(tmp_path / "x.png", t, u=y[:, :2], axis_labels=("P", "Y"), ax=axes)
    with pytest.raises(TypeError, match=r"^ax: expected a matplotlib Axes"):
        F.plot_error(t, e=y[:, 0], axis_labels=("P",), ax="axes")
    with pytest.raises(TypeError, match=r"^ax: expected a matplotlib Axes"):
        F.plot_error(t, e=y[:, 0], axis_labels=("P",), ax=[object()])
    with pytest.raises(ValueError, match=r"^ax: every Axes must belong to the same figure"):
        F.plot_input(t, u=y[:, :2], axis_labels=("P", "Y"), ax=[_axes(1)[1][0], _axes(1)[1][0]])
    with pytest.raises(ValueError, match=r"^axis_labels: required"):
        F.plot_error(t, e=y[:, :2], ax=axes)
    with pytest.raises(TypeError, match=r"^path"):
        F.plot_error(3, t, e=y[:, 0], axis_labels=("P",))
    with pytest.raises(TypeError, match=r"^plot_error: expected positional"):
        F.plot_error(e=y[:, 0], axis_labels=("P",))
    with pytest.raises(TypeError, match=r"^fig"):
        F.save_figure(object(), tmp_path / "x.png")


# --------------------------------------------------------------------------------------------
# hygiene
# --------------------------------------------------------------------------------------------

def test_results_layer_imports_neither_sympy_nor_casadi_nor_plotting():
    code = ("import sys, sim.output.results, sim.output.trajectory_files, sim.output.evaluate;"
            "bad = [m for m in ('sympy', 'casadi', 'matplotlib', 'control', 'derive', 'design')"
            " if m in sys.modules]; assert not bad, bad")
    res = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True,
                         timeout=120)
    assert res.returncode == 0, res.stderr


def test_sample_mask_of_a_decimated_record_is_the_full_records_at_the_kept_rows():
    """simulate(record_every=k) keeps rows 0, k, 2k, ...: the controller's sampling instants
    among them are those of the full record at the same times."""
    import math

    from sim.controllers import initial_state
    from sim.engine import simulate
    from sim.output.results import result_from_trajectory
    from sim.studies.scenarios import scenario_inputs, scenario_loop, scenario_setup

    from design.parameters import load_parameters

    params = load_parameters()
    run = scenario_setup("istr_linear", params, duration=3.0)
    loop, _ = scenario_loop("istr_linear", params)
    t = np.arange(3001) * loop.plant_dt
    inp = scenario_inputs("istr_linear", params, t)
    x0 = [0.0] * 6
    kw = dict(x0=x0, duration=3.0, reference=inp["reference"], z0=initial_state(run.design, x0),
              p=run.p)
    full = result_from_trajectory(simulate(loop, **kw), scenario="istr_linear", plant="linear",
                                  true_values={}, steps_per_period=loop.steps_per_period,
                                  params_source="test")
    dec = result_from_trajectory(simulate(loop, record_every=250, **kw), scenario="istr_linear",
                                 plant="linear", true_values={},
                                 steps_per_period=loop.steps_per_period, params_source="test")
    rows = np.rint(dec.t / loop.plant_dt).astype(int)
    np.testing.assert_array_equal(dec.sample_mask, full.sample_mask[rows])
    assert dec.sample_mask.sum() == math.floor(3.0 / 0.5) + 1
