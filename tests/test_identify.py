"""``design.identify`` and ``hover-design identify``: system identification from logs.

Oracle: logs generated independently with SciPy (``scipy.signal.lsim`` of
``b / (s^2 + a1 s + a0)`` with the input held between samples and delayed by tau = 0.06 s =
30 samples at 500 Hz, an exact discretization), then measurement noise and 8192 counts/rev
encoder quantization.  Step and maximum-length PRBS (``scipy.signal.max_len_seq``) inputs, both
model structures.  The numbers the tests compare against are the ones the logs were made
with, never an output of the code under test.
"""

from __future__ import annotations

import json
import math
import tomllib

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy import signal

from design import identify as ID
from design.cli import build_parser, main
from design.parameters import ConfigError, load_parameters

FS = 500.0
DT = 1.0 / FS
TAU = 0.06
Q = 2.0 * math.pi / 8192            # one encoder count (rad)

# the model structures and their true per-unit-inertia parameters (b, a1, a0)
TRUTH = {"double-integrator": (18.1, 0.0, 0.0), "pendulum": (20.0, 0.8, 25.0)}


def make_log(b, a1, a0, *, kind="prbs", duration=8.0, amp=None, tau=TAU, seed=0,
             noise=1.5e-4, pre=0.5, fs=FS):
    """Times, held input, quantized noisy angle (rad) and the true angle of the model."""
    rng = np.random.default_rng(seed)
    n = int(round(duration * fs)) + 1
    t = np.arange(n) / fs
    if amp is None:
        amp = 0.02 if a0 == 0 else 0.2
    if kind == "step":
        u = np.where(t >= pre, amp, 0.0)
    else:
        bits = signal.max_len_seq(7, state=np.array([1, 0, 1, 1, 0, 1, 1]))[0]
        hold = int(round(0.06 * fs))
        u = np.tile(np.repeat(2.0 * bits - 1.0, hold), 4)[:n] * amp
        u = np.concatenate([np.zeros(int(round(pre * fs))), u])[:n]
    m = int(round(tau * fs))
    u_delayed = np.concatenate([np.zeros(m), u[:n - m]])
    _, y, _ = signal.lsim(signal.lti([b], [1.0, a1, a0]), u_delayed, t, interp=False)
    y_meas = np.round((y + noise * rng.standard_normal(n)) / Q) * Q
    return t, u, y_meas, y


def write_csv(path, t, u, y, *, angle="counts", names=("time", "input", "angle")):
    scale = {"counts": 1.0 / Q, "rad": 1.0, "deg": 180.0 / math.pi}[angle]
    with open(path, "w", encoding="utf-8") as fh:
        fh.write(",".join(names) + "\n")
        for row in zip(t, u, y * scale):
            fh.write("%.6f,%.9g,%.12g\n" % row)
    return path


def run(capsys, *argv):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def _assert_recovers(ident, truth, *, rel=0.03):
    b, a1, a0 = truth
    for key, true in (("input_gain", b), ("damping", a1), ("stiffness", a0)):
        est = ident.estimates[key]
        lo, hi = est.ci95
        assert lo <= true <= hi, f"{key}: truth {true} outside the 95 % interval {est.ci95}"
        assert est.value == pytest.approx(true, rel=rel, abs=1e-12), key
        assert lo <= est.value <= hi
    tau = ident.dead_time_s
    assert abs(tau.value - TAU) <= DT, f"dead time {tau.value} not within one sample of {TAU}"
    assert tau.ci95[0] <= TAU <= tau.ci95[1], f"dead time interval {tau.ci95} misses {TAU}"


# --------------------------------------------------------------------------- the estimator
@pytest.mark.parametrize("model", list(TRUTH))
@pytest.mark.parametrize("kind", ["step", "prbs"])
def test_identify_recovers_every_parameter_inside_its_interval(model, kind):
    truth = TRUTH[model]
    duration = 3.0 if (model, kind) == ("double-integrator", "step") else 8.0
    t, u, y, y_true = make_log(*truth, kind=kind, duration=duration, seed=3)
    ident = ID.identify(t, u, y, model=model, axis="pitch")
    _assert_recovers(ident, truth)
    if model == "double-integrator":
        assert ident.damping == ID.Estimate(0.0, (0.0, 0.0))
        assert ident.stiffness == ID.Estimate(0.0, (0.0, 0.0))
    # the simulated (not one-step) angle follows the measurement to within the quantization
    assert ident.fit.rms_residual < 2.0 * Q
    assert float(np.sqrt(np.mean((ident.y_fit - y_true) ** 2))) < 2.0 * Q
    ss = np.sum((y - y.mean()) ** 2)
    assert ident.fit.r2 == pytest.approx(1.0 - np.sum((y - ident.y_fit) ** 2) / ss, rel=1e-12)
    assert ident.fit.r2 > 0.999
    assert ident.n_samples == t.size and ident.dt == pytest.approx(DT)


def test_simulate_matches_scipy_including_a_fractional_delay():
    t, u, y, _ = make_log(*TRUTH["pendulum"], duration=3.0, seed=1)
    ident = ID.identify(t, u, y, model="pendulum")
    b, a1, a0 = (ident.estimates[k].value for k in ("input_gain", "damping", "stiffness"))
    tau = ident.dead_time_s.value
    u_op, y_op = ident.operating_point
    # oracle: lsim on a grid 200 times finer, the held input exact there, the delay rounded
    # to 1e-5 s
    fine = 200
    tf = np.arange((t.size - 1) * fine + 1) * (DT / fine)
    uf = np.repeat(u - u_op, fine)[:tf.size]
    m = int(round(tau / (DT / fine)))
    uf = np.concatenate([np.zeros(m), uf[:tf.size - m]])
    _, yf, _ = signal.lsim(signal.lti([b], [1.0, a1, a0]), uf, tf, interp=False)
    sim = ident.simulate(t, u)
    assert abs(tau / DT - round(tau / DT)) > 1e-4        # a fractional delay is exercised
    np.testing.assert_allclose(sim, y_op + yf[::fine], atol=2e-3 * np.ptp(yf))
    # the fitted trace is the simulation from the fitted initial state
    np.testing.assert_allclose(ident.simulate(t, u, initial=ident.initial_state), ident.y_fit,
                               rtol=0, atol=1e-12)


def test_operating_point_is_removed():
    b, a1, a0 = TRUTH["pendulum"]
    t, u, y, _ = make_log(b, a1, a0, kind="step", duration=6.0, seed=5)
    base = ID.identify(t, u, y, model="pendulum")
    u_op = 0.3                                  # a trim input and the rest angle it holds
    shifted = ID.identify(t, u + u_op, y + b * u_op / a0, model="pendulum")
    for key in ("input_gain", "damping", "stiffness", "dead_time_s"):
        assert shifted.estimates[key].value == pytest.approx(base.estimates[key].value,
                                                             rel=1e-6), key
    assert shifted.operating_point[0] == pytest.approx(u_op)
    assert shifted.operating_point[1] == pytest.approx(b * u_op / a0, abs=Q)


def test_pendulum_model_on_a_double_integrator_keeps_the_constraints():
    b = TRUTH["double-integrator"][0]
    t, u, y, _ = make_log(b, 0.0, 0.0, duration=6.0, seed=2)
    ident = ID.identify(t, u, y, model="pendulum")
    assert ident.input_gain.value == pytest.approx(b, rel=0.02)
    for key in ("input_gain", "damping", "stiffness"):
        est = ident.estimates[key]
        assert est.value >= 0.0 and est.ci95[0] >= 0.0, key
    # physically zero damping and stiffness: tiny next to the pendulum's
    assert ident.damping.value < 0.05 and ident.stiffness.value < 0.05


@settings(max_examples=5, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.too_slow])
@given(b=st.floats(5.0, 60.0), a1=st.floats(0.1, 4.0), wn=st.floats(1.5, 12.0))
def test_random_pendulums_are_recovered(b, a1, wn):
    a0 = wn * wn
    amp = 0.25 * a0 / b * 0.5                   # about 7 deg of static deflection
    t, u, y, _ = make_log(b, a1, a0, amp=amp, duration=8.0, seed=7)
    ident = ID.identify(t, u, y, model="pendulum")
    for key, true in (("input_gain", b), ("damping", a1), ("stiffness", a0)):
        est = ident.estimates[key]
        assert est.value == pytest.approx(true, rel=0.05), key
        assert est.ci95[0] <= est.value <= est.ci95[1]
    assert abs(ident.dead_time_s.value - TAU) <= DT


# --------------------------------------------------------------------------- the command
def test_cli_json_schema_and_values(tmp_path, capsys):
    truth = TRUTH["pendulum"]
    t, u, y, _ = make_log(*truth, seed=4)
    log = write_csv(tmp_path / "log.csv", t, u, y)
    code, out, err = run(capsys, "identify", log, "--axis", "roll", "--model", "pendulum",
                         "--angle-units", "counts", "--format", "json")
    assert code == 0 and err == ""
    doc = json.loads(out)
    assert set(doc) == {"axis", "model", "structure", "criterion", "horizon_s", "estimates",
                        "fit", "heldout", "least_squares", "operating_point", "angle_sign",
                        "n_samples", "snippet", "written"}
    assert doc["axis"] == "roll" and doc["model"] == "pendulum" and doc["n_samples"] == t.size
    assert doc["criterion"] == "open-loop" and doc["written"] is None
    assert set(doc["estimates"]) == {"input_gain", "damping", "stiffness", "dead_time_s",
                                     "accel_bias"}
    # the held-out check: the last 30 % predicted open loop
    held = doc["heldout"]
    assert held["fit_fraction"] == 0.7 and held["r2"] > 0.999 and held["fit_pct"] > 95
    for key, true in zip(("input_gain", "damping", "stiffness", "dead_time_s"), truth + (TAU,)):
        item = doc["estimates"][key]
        assert set(item) == {"value", "ci95"} and len(item["ci95"]) == 2
        lo, hi = item["ci95"]
        assert lo <= true <= hi, key
        assert item["value"] == pytest.approx(true, rel=0.03)
    assert set(doc["fit"]) == {"rms_residual", "r2"}
    assert 0 < doc["fit"]["rms_residual"] < 2 * Q and doc["fit"]["r2"] > 0.999
    # the snippet is a parameter file: J = 1/b, k = a0 J, c = a1 J on the roll entries, the
    # shipped values on the others, one delay (6 significant digits)
    est = {k: v["value"] for k, v in doc["estimates"].items()}
    (tmp_path / "mine.toml").write_text(doc["snippet"], encoding="utf-8")
    mine, paper = load_parameters(tmp_path / "mine.toml"), load_parameters()
    J = 1.0 / est["input_gain"]
    assert mine.plant.inertia[1] == pytest.approx(J, rel=1e-5)
    assert mine.rig.stiffness_nm_per_rad[1] == pytest.approx(est["stiffness"] * J, rel=1e-5)
    assert mine.rig.damping_nms_per_rad[1] == pytest.approx(est["damping"] * J, rel=1e-5)
    assert mine.rig.delay_s == pytest.approx(est["dead_time_s"], rel=1e-5)
    b, a1, a0 = truth                            # the body the log was made with
    assert mine.plant.inertia[1] == pytest.approx(1.0 / b, rel=0.03)
    assert mine.rig.stiffness_nm_per_rad[1] == pytest.approx(a0 / b, rel=0.03)
    assert mine.rig.damping_nms_per_rad[1] == pytest.approx(a1 / b, rel=0.03)
    for j in (0, 2):
        assert mine.plant.inertia[j] == paper.plant.inertia[j]
        assert mine.rig.stiffness_nm_per_rad[j] == paper.rig.stiffness_nm_per_rad[j]
    # the API on the same file gives the same answer
    ident = ID.identify(*(lambda lg: (lg.t, lg.u, lg.y))(
        ID.read_log(log, axis="roll", angle_units="counts")), model="pendulum")
    assert ident.input_gain.value == pytest.approx(doc["estimates"]["input_gain"]["value"],
                                                   rel=1e-12)


def test_cli_text_plot_and_snippet_files(tmp_path, capsys):
    truth = TRUTH["double-integrator"]
    t, u, y, _ = make_log(*truth, kind="step", duration=3.0, seed=6)
    log = write_csv(tmp_path / "step.csv", t, u, y, angle="deg",
                    names=("t_s", "pitch_u_nm", "pitch_y_deg"))
    png, toml = tmp_path / "fit.png", tmp_path / "pitch.toml"
    code, out, err = run(capsys, "identify", log, "--axis", "pitch", "--columns",
                         "time=t_s,input=pitch_u_nm,angle=pitch_y_deg", "--angle-units", "deg",
                         "--plot", png, "--snippet", toml)
    assert code == 0 and err == ""
    for word in ("input_gain", "damping", "stiffness", "dead_time_s", "rad/s^2 per N m",
                 "95 % interval", "R^2", "RMS residual", "fixed by the model",
                 "parameter-file snippet", "[plant]", f"wrote {png}", f"wrote {toml}"):
        assert word in out, word
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    rec = tomllib.loads(toml.read_text(encoding="utf-8"))
    assert set(rec) == {"plant", "rig"} and set(rec["rig"]) == {"delay_s"}
    assert "not estimated by the double-integrator model" in toml.read_text(encoding="utf-8")
    mine, paper = load_parameters(toml), load_parameters()
    assert mine.plant.inertia[0] == pytest.approx(1.0 / truth[0], rel=0.03)
    assert mine.plant.inertia[1:] == paper.plant.inertia[1:]
    assert abs(mine.rig.delay_s - TAU) <= DT
    assert mine.rig.stiffness_nm_per_rad == paper.rig.stiffness_nm_per_rad


def test_angle_and_input_units_give_consistent_answers(tmp_path, capsys):
    truth = TRUTH["pendulum"]
    t, u, y, _ = make_log(*truth, duration=5.0, seed=8)
    docs = {}
    for unit in ("counts", "rad", "deg"):
        log = write_csv(tmp_path / f"{unit}.csv", t, u, y, angle=unit)
        code, out, err = run(capsys, "identify", log, "--axis", "pitch", "--model", "pendulum",
                             "--angle-units", unit, "--format", "json")
        assert code == 0, err
        docs[unit] = json.loads(out)["estimates"]
    for unit in ("rad", "deg"):
        for key in docs["counts"]:
            assert docs[unit][key]["value"] == pytest.approx(docs["counts"][key]["value"],
                                                             rel=1e-6), (unit, key)
    # a 1024 counts/rev encoder: the counts are 8 times coarser numbers of the same angle
    log = write_csv(tmp_path / "coarse.csv", t, u, y / 8.0, angle="counts")
    code, out, _ = run(capsys, "identify", log, "--axis", "pitch", "--model", "pendulum",
                       "--angle-units", "counts", "--counts-per-rev", "1024", "--format", "json")
    assert code == 0
    coarse = json.loads(out)["estimates"]
    assert coarse["input_gain"]["value"] == pytest.approx(docs["counts"]["input_gain"]["value"],
                                                          rel=1e-6)
    # volts: the same numbers, the gain per volt; an input in half-volts doubles the gain
    log = write_csv(tmp_path / "volts.csv", t, 2.0 * u, y, angle="rad")
    code, out, _ = run(capsys, "identify", log, "--axis", "pitch", "--model", "pendulum",
                       "--angle-units", "rad", "--input-units", "V", "--format", "json")
    assert code == 0
    volts = json.loads(out)
    assert volts["estimates"]["input_gain"]["value"] == pytest.approx(
        docs["rad"]["input_gain"]["value"] / 2.0, rel=1e-6)
    assert volts["estimates"]["stiffness"]["value"] == pytest.approx(
        docs["rad"]["stiffness"]["value"], rel=1e-6)
    assert "rad/s^2 per V" in volts["snippet"] and "[plant]" not in volts["snippet"]
    # volts: the per-axis [rig] numbers, pitch identified, roll and yaw the shipped values
    rig = tomllib.loads(volts["snippet"])["rig"]
    est = {k: v["value"] for k, v in volts["estimates"].items()}
    assert rig["input_gain"][0] == pytest.approx(est["input_gain"], rel=1e-6)
    assert rig["stiffness_per_inertia"][0] == pytest.approx(est["stiffness"], rel=1e-6)
    assert rig["damping_per_inertia"][0] == pytest.approx(est["damping"], rel=1e-6)
    assert rig["delay_s"][0] == pytest.approx(est["dead_time_s"], rel=1e-6)
    assert rig["accel_bias"][0] == pytest.approx(est["accel_bias"], rel=1e-6, abs=1e-12)
    from design.rig_model import rig_model
    shipped = rig_model(load_parameters()).to_dict()
    for key in rig:
        assert rig[key][1:] == pytest.approx(list(shipped[key][1:]), rel=1e-7), key


def test_trajectory_npz_of_the_simulator_is_read(tmp_path):
    from sim.output.results import SimResult
    from sim.output.trajectory_files import write_trajectories

    truth = TRUTH["pendulum"]
    t, u1, y1, _ = make_log(*truth, duration=5.0, seed=9)
    n = t.size
    zeros = np.zeros((n, 3))
    y = np.column_stack([0.5 * y1, y1, -y1])       # the roll column is the log
    u = np.column_stack([0.5 * u1, u1, -u1])
    x = np.zeros((n, 6))
    x[:, [0, 2, 4]] = y
    result = SimResult(scenario="ident", plant="linear", t=t, x=x, y=y, y_m=zeros, u_c=zeros,
                       u=u, d=zeros, e=y, estimates={}, true_values={},
                       sample_mask=np.ones(n, bool), dt_plant=DT, dt_control=DT,
                       params_source="test")
    npz, _ = write_trajectories(result, tmp_path, npz_rate_hz=None)
    log = ID.read_log(npz, axis="roll")
    np.testing.assert_array_equal(log.y, y1)
    np.testing.assert_array_equal(log.u, u1)
    assert log.columns == {"time": "t", "input": "u", "angle": "y"}
    ident = ID.identify(log.t, log.u, log.y, model="pendulum", axis="roll")
    _assert_recovers(ident, truth)
    with pytest.raises(ConfigError, match=r"no input key 'u_cmd' \(keys present: .*\bu\b"):
        ID.read_log(npz, axis="roll", columns={"input": "u_cmd"})
    with pytest.raises(ConfigError, match="holds angles in rad"):
        ID.read_log(npz, axis="roll", angle_units="deg")


# --------------------------------------------------------------------------- bad logs
def _good():
    t, u, y, _ = make_log(*TRUTH["double-integrator"], kind="step", duration=1.0)
    return [t.copy(), u.copy(), np.round(y / Q)]


def _lines(rows):
    return "time,input,angle\n" + "".join(f"{float(a)!r},{float(b)!r},{float(c)!r}\n"
                                          for a, b, c in zip(*rows))


def _case(name):
    t, u, c = _good()
    if name == "nan":
        c[40] = np.nan
    elif name == "inf":
        u[7] = np.inf
    elif name == "decreasing":
        t[30] = t[28]
    elif name == "repeated":
        t[30] = t[29]
    elif name == "short":
        t, u, c = t[:20], u[:20], c[:20]
    elif name == "constant-input":
        u[:] = 0.25
    elif name == "constant-angle":
        c[:] = 3.0
    elif name == "nonuniform":
        t[100:] += 0.3 * DT
    return _lines((t, u, c))


BAD = [
    ("nan", r"column 'angle': not finite \(nan\) at line 42"),
    ("inf", r"column 'input': not finite \(inf\) at line 9"),
    ("decreasing", r"column 'time': not strictly increasing \(decreasing.*at line 32"),
    ("repeated", r"column 'time': not strictly increasing \(repeated.*at line 32"),
    ("short", r"20 samples; at least 50 needed"),
    ("constant-input", r"column 'input': constant .*nothing excites the plant"),
    ("constant-angle", r"column 'angle': constant .*never moves"),
    ("nonuniform", r"non-uniform sampling .*resample the log"),
]


@pytest.mark.parametrize("name,expect", BAD, ids=[b[0] for b in BAD])
def test_bad_logs_give_one_line_and_exit_2(tmp_path, capsys, name, expect):
    log = tmp_path / f"{name}.csv"
    log.write_text(_case(name), encoding="utf-8")
    code, out, err = run(capsys, "identify", log, "--axis", "pitch", "--angle-units", "counts")
    assert code == 2 and out == ""
    assert len(err.splitlines()) == 1 and "Traceback" not in err, err
    assert err.startswith("hover-design: ")
    import re
    assert re.search(expect, err), err
    # the API raises the same ConfigError (a ValueError)
    with pytest.raises(ValueError):
        ID.read_log(log, angle_units="counts")


def test_bad_files_options_and_columns_give_one_line(tmp_path, capsys):
    good = tmp_path / "good.csv"
    good.write_text(_lines(_good()), encoding="utf-8")
    other = tmp_path / "other.csv"
    other.write_text(_lines(_good()).replace("time,input,angle", "t_s,volts,enc"),
                     encoding="utf-8")
    text = tmp_path / "text.csv"
    text.write_text(_lines(_good()).replace("\n0.01,", "\n0.01x,", 1), encoding="utf-8")
    cases = [
        ((tmp_path / "nope.csv", "--axis", "yaw"), r"nope\.csv: no such file"),
        ((other, "--axis", "yaw"), r"no time column 'time', no input column 'input', no angle "
                                   r"column 'angle' \(columns present: t_s, volts, enc\)"),
        ((other, "--axis", "yaw", "--columns", "time=t_s,input=volts,angle=encoder"),
         r"no angle column 'encoder' \(columns present: t_s, volts, enc\)"),
        ((good, "--axis", "yaw", "--columns", "speed=t_s"), r"--columns: expected ROLE=NAME"),
        ((text, "--axis", "yaw"), r"column 'time': not a number \('0\.01x'\) at line 7"),
        ((good, "--axis", "yaw", "--max-delay", "-1"), r"--max-delay: expected a number >= 0"),
        ((good, "--axis", "yaw", "--counts-per-rev", "0", "--angle-units", "counts"),
         r"counts_per_rev: expected a positive number"),
        ((good, "--axis", "yaw", "--plot", tmp_path / "no" / "f.png"),
         r"--plot: no such directory"),
        ((tmp_path, "--axis", "yaw"), r"not a regular file"),
    ]
    import re
    for argv, expect in cases:
        code, out, err = run(capsys, "identify", *argv)
        assert code == 2 and len(err.splitlines()) == 1 and "Traceback" not in err, (argv, err)
        assert re.search(expect, err), (argv, err)
    code, _, err = run(capsys, "identify", good)                 # --axis is required
    assert code == 2 and "--axis" in err


def test_api_validation_names_the_argument():
    t, u, y, _ = make_log(*TRUTH["double-integrator"], kind="step", duration=1.0)
    with pytest.raises(ConfigError, match="^1 problem.*\nmodel: expected one of"):
        ID.identify(t, u, y, model="spring")
    with pytest.raises(ConfigError, match="max_delay: must be at most half the record"):
        ID.identify(t, u, y, max_delay=0.9)
    with pytest.raises(ConfigError, match="expected 501 samples like t"):
        ID.identify(t, u[:-1], y)
    with pytest.raises(ConfigError, match="filter_bandwidth"):
        ID.identify(t, u, y, filter_bandwidth=-1.0)


def test_cli_choices_are_the_modules():
    sub = build_parser()._subparsers._group_actions[0].choices["identify"]
    choices = {a.dest: tuple(a.choices) for a in sub._actions if a.choices}
    assert choices["model"] == ID.MODELS
    assert choices["input_units"] == ID.INPUT_UNITS
    assert choices["angle_units"] == ID.ANGLE_UNITS
    from design import cli
    from design.identify.logs import ROLES
    assert cli._ROLES == ROLES


def test_the_module_loads_no_sympy_sim_cvxpy_or_matplotlib():
    import subprocess
    import sys

    code = ("import sys, design.identify; "
            "print(sorted({m.split('.')[0] for m in sys.modules} & "
            "{'sympy', 'sim', 'cvxpy', 'matplotlib', 'scipy'}))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout.strip()
    assert out == "[]", f"design.identify imported {out} at load time"
