"""A unit's per-axis rig numbers, its sign and channel maps, and ``hover-sim validate`` (issue 19).

Oracles: an independent simulator written here (the per-axis pendulum integrated exactly by the
matrix exponential between the input's switching instants, with its own dead time, damping and
encoder; not the project's CasADi plant), NumPy's own computation of R^2 and the NRMSE fit, the
datasheet formulas ``l K_f / J``, ``K_t / J``, ``k / J`` and ``c / J`` written out by hand.
"""

from __future__ import annotations

import csv
import json
import math

import numpy as np
import pytest
import scipy.linalg

from design.parameters import ConfigError, load_parameters, parameters_from_dict
from design.rig_model import rig_model
from sim.output.validation import render_validation, validation_json
from sim.studies.unit_logs import ValidationLog, read_log
from sim.studies.validate import fit_metrics, validate

PARAMS = load_parameters()
RIG = PARAMS.rig
J = PARAMS.plant.inertia
DT = 0.01                      # the log's interval (100 Hz)
LAB = {"time": "t_s", "pitch": "p_meas", "roll": "r_meas", "yaw": "y_meas",
       "front": "F_u", "back": "B_u", "right": "R_u", "left": "L_u"}
LAB_COLUMNS = ",".join(f"{k}={v}" for k, v in LAB.items())

#: The replay's plant step 2 ms (5 sub-steps per 10 ms row) keeps these tests fast; the dead
#: times below are whole multiples of it.
FAST = {"rate_hz": 500.0}

# the "true" unit of the independent simulator: its own gain, stiffness, damping, trim, delay
TRUE = {"b": 0.42 * RIG.arm_m * RIG.kf_n_per_v / J[0], "k": 3.6, "c": 0.12, "a": 0.05,
        "tau": 0.07}


# ------------------------------------------------------------------------ independent oracle
def _prbs_volts(n, *, seed, axis="pitch", hold=7, amp=1.2, v_op=6.0):
    """Per-motor voltages around ``v_op``: a PRBS differential on one axis (held ``hold``
    samples), the other motors at the operating point."""
    rng = np.random.default_rng(seed)
    lv = np.repeat(rng.choice([-1.0, 1.0], size=n // hold + 1), hold)[:n]
    V = np.full((n, 4), v_op)
    if axis == "pitch":
        V[:, 0] += amp * lv
        V[:, 1] -= amp * lv
    elif axis == "roll":
        V[:, 2] += amp * lv
        V[:, 3] -= amp * lv
    return V


def _pendulum_log(volts, *, b, k, c, a, tau, dt=DT, noise_deg=0.01, seed=0,
                  counts=8192, axis="pitch"):
    """Encoder angles (rad) of ``theta'' = b u(t - tau) - k theta - c theta' + a`` with ``u``
    the axis' differential voltage held between samples; exact integration (matrix
    exponential of the augmented system) between the instants where the delayed input
    switches, then white noise and the encoder's rounding to 2 pi / counts."""
    row = {"pitch": (1, -1, 0, 0), "roll": (0, 0, 1, -1)}[axis]
    u = volts @ np.asarray(row, float)
    n = u.size
    A = np.array([[0.0, 1.0], [-k, -c]])
    Bu = np.array([0.0, b])
    Ba = np.array([0.0, a])

    def propagator(h):
        """``x(h) = Phi x + G_u u + G_a`` for constant ``u`` over ``h`` (augmented expm)."""
        M = np.zeros((4, 4))
        M[:2, :2], M[:2, 2], M[:2, 3] = A, Bu, Ba
        E = scipy.linalg.expm(M * h)
        return E[:2, :2], E[:2, 2], E[:2, 3]

    cache = {}

    def flow(x, h, uu):
        if h not in cache:
            cache[h] = propagator(h)
        Phi, Gu, Ga = cache[h]
        return Phi @ x + Gu * uu + Ga

    q, r = divmod(tau, dt)           # the delayed input switches r after each sample
    q = int(round(q)) if abs(r - dt) > 1e-12 else int(round(q)) + 1
    r = tau - q * dt
    x = np.zeros(2)
    out = np.empty(n)
    for i in range(n):
        out[i] = x[0]
        before = u[i - q - 1] if i - q - 1 >= 0 else u[0]
        after = u[i - q] if i - q >= 0 else u[0]
        x = flow(x, r, before) if r > 1e-15 else x
        x = flow(x, dt - r, after)
    rng = np.random.default_rng(seed)
    lsb = 2 * math.pi / counts
    noisy = out + math.radians(noise_deg) * rng.standard_normal(n)
    return np.round(noisy / lsb) * lsb


def _write_log(path, volts, angles, *, names=None, deg=True, sign=(1, 1, 1)):
    names = names or LAB
    scale = 180.0 / math.pi if deg else 1.0
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow([names[r] for r in ("time", "pitch", "roll", "yaw", "front", "back",
                                       "right", "left")])
        for i in range(volts.shape[0]):
            w.writerow([f"{i * DT:.6f}", *(f"{sign[j] * angles[i, j] * scale:.9g}"
                                           for j in range(3)),
                        *(f"{v:.6g}" for v in volts[i])])
    return path


def _unit_params(**rig):
    """The pitch of the true unit in a parameter file (roll and yaw as the datasheet's)."""
    m = rig_model(PARAMS)
    keys = {"input_gain": [TRUE["b"], m.input_gain[1], m.input_gain[2]],
            "stiffness_per_inertia": [TRUE["k"], m.stiffness_per_inertia[1], 0.0],
            "damping_per_inertia": [TRUE["c"], m.damping_per_inertia[1],
                                    m.damping_per_inertia[2]],
            "accel_bias": [TRUE["a"], 0.0, 0.0],
            "delay_s": [TRUE["tau"], RIG.delay_s, RIG.delay_s]}
    keys.update(rig)
    return parameters_from_dict({"rig": keys, "simulation": FAST}, source="unit.toml")


@pytest.fixture(scope="module")
def pitch_log(tmp_path_factory):
    n = 3000                                     # 30 s at 100 Hz
    volts = _prbs_volts(n, seed=4)
    y = _pendulum_log(volts, b=TRUE["b"], k=TRUE["k"], c=TRUE["c"], a=TRUE["a"],
                      tau=TRUE["tau"])
    angles = np.column_stack([y, np.zeros(n), np.zeros(n)])
    folder = tmp_path_factory.mktemp("logs")
    plain = _write_log(folder / "pitch.csv", volts, angles)
    flipped = _write_log(folder / "pitch_flipped.csv", volts, angles, sign=(-1, 1, 1))
    return {"volts": volts, "y": y, "plain": plain, "flipped": flipped, "folder": folder}


def _run_cli(argv, capsys):
    from sim.commands.hover_sim import main

    code = main(argv)
    out, err = capsys.readouterr()
    return code, out, err


# ------------------------------------------------------------------------ per-axis numbers
def test_per_axis_defaults_are_the_datasheet_numbers():
    m = rig_model(PARAMS)
    lkf = RIG.arm_m * RIG.kf_n_per_v
    assert m.input_gain == pytest.approx([lkf / J[0], lkf / J[1], RIG.kt_nm_per_v / J[2]],
                                         rel=1e-15)
    assert m.stiffness_per_inertia == pytest.approx(
        [k / j for k, j in zip(RIG.stiffness_nm_per_rad, J)], rel=1e-15)
    assert m.damping_per_inertia == pytest.approx(
        [c / j for c, j in zip(RIG.damping_nms_per_rad, J)], rel=1e-15)
    assert m.accel_bias == (0.0, 0.0, 0.0) and m.angle_sign == (1, 1, 1)
    assert m.delay_s == (RIG.delay_s,) * 3 and m.motor_lag_s == (RIG.motor_lag_s,) * 3
    # the torque-level numbers of absent keys are the datasheet's own, bit for bit
    assert m.torque_gain == (lkf, lkf, RIG.kt_nm_per_v)
    assert m.stiffness_nm_per_rad == RIG.stiffness_nm_per_rad and not m.given


def test_explicit_datasheet_numbers_give_the_same_rig_run_to_1e12():
    """A file that writes today's derived numbers out per axis runs the same rig."""
    from sim.plants.rig import rig_parameter_values
    from sim.studies.scenarios import run_scenario

    m = rig_model(PARAMS)
    explicit = parameters_from_dict({"rig": {
        **{k: list(v) for k, v in m.to_dict().items()}}}, source="explicit.toml")
    assert rig_model(explicit).given == frozenset(m.to_dict())
    a = rig_parameter_values(RIG, J, reference_inertia=J)
    b = rig_parameter_values(explicit.rig, J, reference_inertia=J)
    np.testing.assert_allclose(b, a, rtol=1e-12, atol=0)
    ra = run_scenario("proportional", PARAMS, plant="rig", duration=2.0, engine="sx")
    rb = run_scenario("proportional", explicit, plant="rig", duration=2.0, engine="sx")
    np.testing.assert_allclose(rb.x, ra.x, rtol=0, atol=1e-12)
    np.testing.assert_allclose(rb.voltages, ra.voltages, rtol=0, atol=1e-9)


def test_angle_sign_is_undone_on_the_controller_side():
    """Flipped encoders (the unit's sign) with the sign map give the same closed loop."""
    from sim.studies.scenarios import run_scenario

    flipped = parameters_from_dict({"rig": {"angle_sign": [-1, -1, -1]}})
    ra = run_scenario("proportional", PARAMS, plant="rig", duration=2.0, engine="sx")
    rb = run_scenario("proportional", flipped, plant="rig", duration=2.0, engine="sx")
    np.testing.assert_allclose(rb.x, ra.x, rtol=0, atol=1e-9)


def test_identified_gain_scales_the_torque_and_the_allocation_inverts_it():
    from sim.plants.rig import rig_actuator, rig_parameter_values

    unit = _unit_params()
    p = rig_parameter_values(unit.rig, J, reference_inertia=J)
    act = rig_actuator(delay=0, v_bias=unit.rig.v_bias)
    tau = np.array([0.01, -0.004, 0.002])
    volts = np.asarray(act.step(tau, np.zeros(0), p)[0]).ravel()
    um = rig_model(unit)
    # the unit's torque per volt: J b on pitch, the datasheet's on roll and yaw
    got = [um.torque_gain[0] * (volts[0] - volts[1]), um.torque_gain[1] * (volts[2] - volts[3]),
           um.torque_gain[2] * (volts[2] + volts[3] - volts[0] - volts[1])]
    assert got == pytest.approx(tau, rel=1e-12)
    assert um.torque_gain[0] == pytest.approx(J[0] * TRUE["b"], rel=1e-15)


def test_per_axis_delay_delays_each_axis_on_its_own():
    """A pitch impulse arrives after the pitch delay, a roll impulse after the roll delay."""
    import casadi as ca

    from sim.plants.rig import rig_parameter_values, rig_voltage_actuator

    delays = (3, 7, 5)
    act = rig_voltage_actuator(delay=delays, v_bias=6.0)
    p = rig_parameter_values(RIG, J)
    n = 12
    V = np.full((n, 4), 6.0)
    V[0] = [7.0, 5.0, 6.5, 5.5]                  # pitch +2 V, roll +1 V at step 0
    xa = ca.DM(act.xa0)
    out = []
    for k in range(n):
        u, xa = act.step(V[k], xa, p)
        out.append(np.asarray(u).ravel())
    out = np.array(out)
    pitch, roll = out[:, 0] - out[:, 1], out[:, 2] - out[:, 3]
    yaw = out[:, 2] + out[:, 3] - out[:, 0] - out[:, 1]
    np.testing.assert_allclose(pitch, np.where(np.arange(n) == 3, 2.0, 0.0), atol=1e-12)
    np.testing.assert_allclose(roll, np.where(np.arange(n) == 7, 1.0, 0.0), atol=1e-12)
    np.testing.assert_allclose(yaw, 0.0, atol=1e-12)


def test_schema_of_the_per_axis_keys():
    with pytest.raises(ConfigError) as exc:
        parameters_from_dict({"rig": {"input_gian": [1, 1, 1], "angle_sign": [1, 0, 1],
                                      "delay_s": [0.1, 0.2], "damping_per_inertia": [-1, 0, 0],
                                      "channels": {"fornt": "F", "angle_units": "grad"}}})
    lines = exc.value.problems
    assert "rig.input_gian: unknown key (did you mean 'input_gain'?)" in lines
    assert "rig.angle_sign[1]: must be 1 or -1, got 0" in lines
    assert "rig.delay_s: expected 3 values, got 2" in lines
    assert "rig.damping_per_inertia[0]: must be >= 0, got -1" in lines
    assert "rig.channels.fornt: unknown key (did you mean 'front'?)" in lines
    assert "rig.channels.angle_units: must be one of 'deg', 'rad', got 'grad'" in lines
    assert len(lines) == 6
    ok = parameters_from_dict({"rig": {"delay_s": [0.07, 0.06, 0.05],
                                       "channels": {"front": "F_u"}}})
    assert ok.rig.delay_s == (0.07, 0.06, 0.05) and ok.rig.channels.front == "F_u"
    assert "input_gain" not in PARAMS.to_dict()["rig"]          # absent keys stay absent


# ------------------------------------------------------------------------ validate
def test_metrics_are_numpys_r2_and_fit():
    rng = np.random.default_rng(2)
    y = np.cumsum(rng.standard_normal(500)) * 1e-2
    yhat = y + 3e-3 * rng.standard_normal(500)
    m = fit_metrics(y, yhat)
    sse, sst = np.sum((y - yhat) ** 2), np.sum((y - y.mean()) ** 2)
    assert m["r2"] == pytest.approx(1 - sse / sst, rel=1e-12)
    assert m["fit_pct"] == pytest.approx(100 * (1 - np.sqrt(sse) / np.sqrt(sst)), rel=1e-12)
    assert m["rms_deg"] == pytest.approx(np.degrees(np.sqrt(np.mean((y - yhat) ** 2))))


def test_independent_log_scores_near_one_with_the_true_numbers(pitch_log, capsys, tmp_path):
    unit = tmp_path / "unit.toml"
    m = rig_model(PARAMS)
    unit.write_text(
        "[rig]\n"
        f"input_gain = [{TRUE['b']!r}, {m.input_gain[1]!r}, {m.input_gain[2]!r}]\n"
        f"stiffness_per_inertia = [{TRUE['k']!r}, 4.0, 0.0]\n"
        f"damping_per_inertia = [{TRUE['c']!r}, 0.4, 0.09]\n"
        f"accel_bias = [{TRUE['a']!r}, 0.0, 0.0]\n"
        f"delay_s = [{TRUE['tau']!r}, 0.06, 0.06]\n"
        "[simulation]\nrate_hz = 500.0\n")
    code, out, err = _run_cli(["validate", str(pitch_log["plain"]), "--config", str(unit),
                               "--axis", "pitch", "--columns", LAB_COLUMNS, "--angle-units",
                               "deg", "--format", "json"], capsys)
    assert code == 0, err
    got = json.loads(out)["axes"]["pitch"]
    assert got["r2"] > 0.995 and got["fit_pct"] > 93.0, got
    # the score is R^2 of the replay against the log, computed directly
    log = read_log(pitch_log["plain"], axes=("pitch",), columns=LAB, angle_units="deg")
    v = validate(log, load_parameters(unit), axes=("pitch",))
    r = v.axes["pitch"]
    y, yhat = log.angles["pitch"], r.replayed
    assert np.max(np.abs(y - pitch_log["y"])) < 1e-8          # read back: degrees -> rad
    assert r.r2 == pytest.approx(1 - np.sum((y - yhat) ** 2) / np.sum((y - y.mean()) ** 2))
    assert r.r2 == pytest.approx(got["r2"], rel=1e-12)
    # wrong numbers (the datasheet's: 2.4x the gain, another damping, no trim) score clearly lower
    code, out, _ = _run_cli(["validate", str(pitch_log["plain"]), "--axis", "pitch",
                             "--columns", LAB_COLUMNS, "--angle-units", "deg", "--format",
                             "json", "--set", "simulation.rate_hz=500"], capsys)
    wrong = json.loads(out)["axes"]["pitch"]
    assert code == 0 and wrong["r2"] < 0.8 < got["r2"] - 0.15, wrong
    # a wrong dead time alone is visible too
    off = validate(log, _unit_params(delay_s=[0.0, 0.06, 0.06]), axes=("pitch",))
    assert off.axes["pitch"].r2 < r.r2 - 0.01


def test_sign_and_channel_maps(pitch_log, tmp_path):
    """A flipped encoder with angle_sign = -1 scores as the plain log; [rig.channels] names
    the columns as --columns does; a wrong sign or swapped motors fail."""
    unit = _unit_params()
    plain = validate(read_log(pitch_log["plain"], axes=("pitch",), columns=LAB,
                              angle_units="deg"), unit, axes=("pitch",))
    flipped_unit = _unit_params(angle_sign=[-1, 1, 1])
    log = read_log(pitch_log["flipped"], axes=("pitch",), columns=LAB, angle_units="deg",
                   angle_sign=rig_model(flipped_unit).angle_sign)
    flipped = validate(log, flipped_unit, axes=("pitch",))
    assert flipped.axes["pitch"].r2 == pytest.approx(plain.axes["pitch"].r2, abs=1e-9)
    assert plain.axes["pitch"].r2 > 0.99
    wrong = validate(read_log(pitch_log["flipped"], axes=("pitch",), columns=LAB,
                              angle_units="deg"), unit, axes=("pitch",))
    assert wrong.axes["pitch"].r2 < 0
    # [rig.channels] of the file instead of --columns
    chan = parameters_from_dict({"rig": {**_raw_unit(), "channels": {**LAB,
                                                                     "angle_units": "deg"}},
                                 "simulation": FAST})
    log = read_log(pitch_log["plain"], axes=("pitch",), channels=chan.rig.channels)
    assert validate(log, chan, axes=("pitch",)).axes["pitch"].r2 == pytest.approx(
        plain.axes["pitch"].r2, abs=1e-12)
    swapped = dict(LAB, front=LAB["back"], back=LAB["front"])
    log = read_log(pitch_log["plain"], axes=("pitch",), columns=swapped, angle_units="deg")
    assert validate(log, unit, axes=("pitch",)).axes["pitch"].r2 < 0


def _raw_unit():
    m = rig_model(PARAMS)
    return {"input_gain": [TRUE["b"], m.input_gain[1], m.input_gain[2]],
            "stiffness_per_inertia": [TRUE["k"], 4.0, 0.0],
            "damping_per_inertia": [TRUE["c"], 0.4, 0.09], "accel_bias": [TRUE["a"], 0, 0],
            "delay_s": [TRUE["tau"], 0.06, 0.06]}


def test_horizon_prediction_judges_an_integrator():
    """Yaw (no restoring moment): a model trim off by 0.01 rad/s^2 makes the open-loop
    replay drift (R^2 below zero), the 0.5-s-ahead prediction re-started at every sample
    stays meaningful."""
    n = 1500
    rng = np.random.default_rng(7)
    lv = np.repeat(rng.choice([-1.0, 1.0], size=n // 10 + 1), 10)[:n]
    V = np.full((n, 4), 6.0)
    V[:, 2:] += 0.8 * lv[:, None]
    V[:, :2] -= 0.8 * lv[:, None]
    bz, cz, trim = 0.8 * RIG.kt_nm_per_v / J[2], 0.3, 0.0
    M = np.zeros((4, 4))
    M[:2, :2] = [[0.0, 1.0], [0.0, -cz]]
    M[1, 2], M[1, 3] = bz, trim
    E = scipy.linalg.expm(M * DT)
    u = V @ np.array([-1.0, -1.0, 1.0, 1.0])
    q = int(round(0.06 / DT))
    x, ys = np.zeros(2), []
    for i in range(n):
        ys.append(x[0])
        x = E[:2, :2] @ x + E[:2, 2] * (u[i - q] if i >= q else u[0]) + E[:2, 3]
    y = np.array(ys)
    log = ValidationLog(t=np.arange(n) * DT, volts=V,
                        angles={"yaw": y, "pitch": 0 * y, "roll": 0 * y}, dt=DT, source="yaw")
    m = rig_model(PARAMS)
    model = parameters_from_dict({"simulation": FAST, "rig": {
        "input_gain": [m.input_gain[0], m.input_gain[1], bz],
        "damping_per_inertia": [m.damping_per_inertia[0], m.damping_per_inertia[1], cz],
        "accel_bias": [0.0, 0.0, trim + 0.01]}})
    v = validate(log, model, axes=("yaw",), horizon_s=0.5)
    r = v.axes["yaw"]
    assert r.horizon_s == pytest.approx(0.5) and r.horizon_starts == n - 50
    assert r.r2 < 0.0 and r.r2_horizon > 0.95, r
    text = render_validation(v)
    assert "0.5 s ahead" in text and "yaw" in text
    data = validation_json(v)["axes"]["yaw"]
    assert set(data) >= {"r2", "fit_pct", "rms_deg", "r2_horizon", "fit_pct_horizon",
                         "horizon_s"}


def test_validate_plot(pitch_log, tmp_path, capsys):
    out = tmp_path / "v.png"
    code, stdout, err = _run_cli(["validate", str(pitch_log["plain"]), "--axis", "all",
                                  "--columns", LAB_COLUMNS, "--angle-units", "deg",
                                  "--plot", str(out)], capsys)
    # roll and yaw never move in this log: one line, exit 2
    assert code == 2 and err.count("\n") == 1 and "roll angle is constant" in err
    code, stdout, err = _run_cli(["validate", str(pitch_log["plain"]), "--axis", "pitch",
                                  "--columns", LAB_COLUMNS, "--angle-units", "deg",
                                  "--horizon", "0.5", "--plot", str(out), "--set",
                                  "simulation.rate_hz=500"], capsys)
    assert code == 0 and out.stat().st_size > 10_000 and "0.5 s ahead" in stdout


# ------------------------------------------------------------------------ bad logs
def _bad(tmp_path, name, rows, header=None):
    path = tmp_path / name
    header = header or ["t_s", "p_meas", "r_meas", "y_meas", "F_u", "B_u", "R_u", "L_u"]
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(header)
        w.writerows(rows)
    return path


def _rows(n=200, dt=DT):
    rng = np.random.default_rng(0)
    return [[i * dt, float(rng.normal()), 0.0, 0.0, 6 + (i // 7) % 2, 6 - (i // 7) % 2, 6, 6]
            for i in range(n)]


def _case_nan(rows):
    rows[17][1] = "nan"
    return rows


def _case_decreasing(rows):
    rows[30][0] = rows[28][0]
    return rows


def _case_uneven(rows):
    rows[40][0] += 0.004
    return rows


def _case_text(rows):
    rows[9][4] = "six"
    return rows


def _case_constant(rows):
    return [r[:4] + [6.0, 6.0, 6.0, 6.0] for r in rows]


@pytest.mark.parametrize("case, rows, header, want", [
    ("missing", _rows(), ["t_s", "p_meas", "F_u", "B_u", "R_u"], "no left column 'L_u'"),
    ("nan", _case_nan(_rows()), None, "column 'p_meas': not finite (nan) at line 19"),
    ("non-monotone", _case_decreasing(_rows()), None, "time not strictly increasing"),
    ("non-uniform", _case_uneven(_rows()), None, "non-uniform sampling"),
    ("text", _case_text(_rows()), None, "column 'F_u': not a number ('six') at line 11"),
    ("short", _rows(20), None, "20 sample(s); at least 50 needed"),
    ("constant", _case_constant(_rows()), None, "the voltages are constant"),
    ("empty", [], None, "0 sample(s)"),
])
def test_bad_logs_one_line_exit_2(tmp_path, capsys, case, rows, header, want):
    path = _bad(tmp_path, f"{case}.csv", rows, header)
    code, out, err = _run_cli(["validate", str(path), "--axis", "pitch", "--columns",
                               LAB_COLUMNS], capsys)
    assert code == 2 and out == "", (code, out, err)
    assert err.count("\n") == 1 and want in err, err


def test_bad_options_one_line_exit_2(pitch_log, tmp_path, capsys):
    base = ["validate", str(pitch_log["plain"]), "--columns", LAB_COLUMNS]
    for extra, want in ((["--axis", "pich"], "--axis: expected one of pitch, roll, yaw or all"),
                        (["--axis", "pitch", "--horizon", "20"], "at most half of it"),
                        (["--axis", "pitch", "--columns", "fornt=F_u"], "did you mean 'front'"),
                        (["--axis", "pitch", "--columns", "front"], "expected ROLE=NAME"),
                        (["--axis", "pitch", "--plot", str(tmp_path)], "is a directory")):
        code, out, err = _run_cli(base + extra, capsys)
        assert code == 2 and err.count("\n") == 1 and want in err, (extra, err)
    code, out, err = _run_cli(["validate", str(tmp_path / "none.csv")], capsys)
    assert code == 2 and "no such file" in err


def test_long_logs_are_bounded(tmp_path, monkeypatch, capsys):
    """More rows than MAX_ROWS: one line; more plant steps than the budget: fewer sub-steps
    per row (the replay finishes, in bounded work, and says its plant step)."""
    import sim.studies.unit_logs as sl
    import sim.studies.validate as sv

    path = _bad(tmp_path, "long.csv", _rows(400))
    monkeypatch.setattr(sl, "MAX_ROWS", 300)
    code, out, err = _run_cli(["validate", str(path), "--axis", "pitch", "--columns",
                               LAB_COLUMNS], capsys)
    assert code == 2 and "more than 300 rows" in err and err.count("\n") == 1
    monkeypatch.setattr(sl, "MAX_ROWS", 10_000)
    monkeypatch.setattr(sv, "PLANT_STEP_BUDGET", 400 * 4)
    monkeypatch.setattr(sv, "HORIZON_STEP_BUDGET", 2000)
    code, out, err = _run_cli(["validate", str(path), "--axis", "pitch", "--columns",
                               LAB_COLUMNS, "--horizon", "0.2", "--format", "json"], capsys)
    assert code == 0, err
    data = json.loads(out)
    assert data["plant_dt_s"] == pytest.approx(DT / 4)
    assert data["axes"]["pitch"]["start_stride"] > 1


@pytest.mark.slow
def test_a_million_rows_finish_in_bounded_time(tmp_path):
    """A million-row log (about 3 h at 100 Hz) replays with fewer sub-steps, well within the
    budgets."""
    import sim.studies.unit_logs as sl
    import sim.studies.validate as sv

    n = 1_000_000
    t = np.arange(n) * DT
    lv = (np.arange(n) // 7) % 2
    data = np.column_stack([t, np.zeros(n), np.zeros(n), np.zeros(n), 6 + lv, 6 - lv,
                            np.full(n, 6.0), np.full(n, 6.0)])
    path = tmp_path / "million.csv"
    np.savetxt(path, data, delimiter=",", fmt="%.6g",
               header="time,pitch,roll,yaw,V_F,V_B,V_R,V_L", comments="")
    log = sl.read_log(path, axes=())
    log = sl.ValidationLog(t=log.t, volts=log.volts,
                           angles={"pitch": 1e-3 * np.sin(t)}, dt=log.dt, source="m")
    v = sv.validate(log, PARAMS, axes=("pitch",))
    assert v.plant_dt_s == pytest.approx(DT / (sv.PLANT_STEP_BUDGET // n))


def test_per_axis_motor_lag_lags_each_axis_on_its_own():
    """Lags [0.03, 0, 0.05]: the roll angle is the unlagged rig's, the pitch angle the one of
    a rig lagged by 0.03 s on every motor."""
    from sim.studies.validate import replay

    n = 120
    V = np.full((n, 4), 6.0)
    V[10:, 0], V[10:, 1] = 7.0, 5.0              # pitch step
    V[30:, 2], V[30:, 3] = 6.5, 5.5              # roll step
    base = {"counts_per_rev": 0, "delay_s": 0.0}

    def run(lag):
        return replay(parameters_from_dict({"rig": {**base, "motor_lag_s": lag},
                                            "simulation": FAST}), V, DT)

    mixed, none, uniform = run([0.03, 0.0, 0.05]), run(0.0), run(0.03)
    assert np.max(np.abs(mixed[:, 1] - none[:, 1])) < 1e-12
    assert np.max(np.abs(mixed[:, 0] - uniform[:, 0])) < 1e-12
    assert np.max(np.abs(mixed[:, 0] - none[:, 0])) > 1e-4     # the pitch lag shows


def test_sample_script_writes_a_lab_log_set(tmp_path):
    """The sample's script: gzip CSVs in the lab's names and signs, which validate scores
    near 1 against the unit it was made with (and not with the roll sign left unflipped)."""
    from sim.studies import sample_logs

    files = sample_logs.write_sample(tmp_path, seconds=8.0, check_seconds=8.0)
    assert {f.name for f in files} >= {"pitch.csv.gz", "roll_check.csv.gz", "true_unit.toml"}
    truth = load_parameters(tmp_path / "true_unit.toml")
    assert rig_model(truth).angle_sign == (1, -1, 1)
    fast = parameters_from_dict({"rig": sample_logs.TRUE_UNIT, "simulation": FAST})
    log = read_log(tmp_path / "roll.csv.gz", axes=("roll",), channels=truth.rig.channels,
                   angle_sign=(1, -1, 1))
    assert log.dt == pytest.approx(0.01) and abs(np.mean(log.volts) - 6.0) < 0.5
    assert validate(log, fast, axes=("roll",)).axes["roll"].r2 > 0.99
    unflipped = read_log(tmp_path / "roll.csv.gz", axes=("roll",), channels=truth.rig.channels)
    assert validate(unflipped, fast, axes=("roll",)).axes["roll"].r2 < 0


def test_c_export_carries_the_units_gains_and_sign_map():
    """generate --c on an identified unit: the allocation's gain scale is J b / (l K_f) and
    the header's sign map is the file's angle_sign."""
    from sim.export.ccode import RIG_NAMES, c_export

    unit = _unit_params(angle_sign=[1, -1, 1])
    ex = c_export("proportional", unit)
    scale = dict(zip(RIG_NAMES, ex.rig_default))["gain_scale[0]"]
    assert scale == pytest.approx(J[0] * TRUE["b"] / (RIG.arm_m * RIG.kf_n_per_v), rel=1e-12)
    assert "static const int hover_proportional_angle_sign[3] = {1, -1, 1};" in ex.header
    assert "angle_sign = [+1, -1, +1]" in ex.usage


def test_several_axes_at_once(tmp_path, capsys):
    """--axis given twice scores both axes of one log (pitch and roll excited together)."""
    from sim.studies.validate import replay

    n = 1500
    V = _prbs_volts(n, seed=1)
    V[:, 2:] = _prbs_volts(n, seed=2, axis="roll")[:, 2:]
    fast = parameters_from_dict({"simulation": FAST})
    angles = replay(fast, V, DT)
    path = _write_log(tmp_path / "both.csv", V, angles)
    code, out, err = _run_cli(["validate", str(path), "--axis", "pitch", "--axis", "roll",
                               "--columns", LAB_COLUMNS, "--angle-units", "deg", "--format",
                               "json", "--set", "simulation.rate_hz=500"], capsys)
    assert code == 0, err
    got = json.loads(out)["axes"]
    assert set(got) == {"pitch", "roll"} and min(v["r2"] for v in got.values()) > 0.999


@pytest.mark.parametrize("key, lo, lo_strict, hi", [
    ("input_gain", 0.0, True, 1e4), ("stiffness_per_inertia", 0.0, False, 1e5),
    ("damping_per_inertia", 0.0, False, 1e4), ("accel_bias", -1e4, False, 1e4)])
def test_per_axis_key_ranges(key, lo, lo_strict, hi):
    """Each entry of the optional per-axis keys at its bounds (the pinned ranges of
    test_pin_schema, which only walks the keys the shipped file has)."""
    def problems(value):
        try:
            parameters_from_dict({"rig": {key: [1.0, value, 1.0]}})
        except ConfigError as exc:
            return [p for p in exc.problems if p.startswith(f"rig.{key}[1]")]
        return []

    assert bool(problems(lo)) == lo_strict
    assert problems(lo - 1e-9 * max(1.0, abs(lo)))
    assert not problems(hi) and problems(hi * (1 + 1e-9))
    assert problems(math.nan) and problems(math.inf)


def test_the_rig_has_the_identified_accelerations():
    """On the rig plant (no delay, no encoder rounding) a held pitch voltage difference u gives
    angle'' = b u - (k/J) angle - (c/J) rate + a with the file's per-inertia numbers: the
    closed form of that second-order system, independent of the datasheet's K_f and J."""
    from sim.studies.validate import replay

    b, k, c, a, u = 0.2, 3.0, 0.3, 0.05, 2.0
    unit = parameters_from_dict({"simulation": FAST, "rig": {
        "counts_per_rev": 0, "delay_s": 0.0, "input_gain": [b, 0.4, 0.03],
        "stiffness_per_inertia": [k, 4.0, 0.0], "damping_per_inertia": [c, 0.4, 0.09],
        "accel_bias": [a, 0.0, 0.0]}, "plant": {"inertia": [0.09, 0.05, 0.2]}})
    n = 200
    V = np.full((n, 4), 6.0)
    V[:, 0], V[:, 1] = 6.0 + u / 2, 6.0 - u / 2
    got = replay(unit, V, DT)[:, 0]
    A = np.array([[0.0, 1.0], [-k, -c]])
    t = np.arange(n) * DT
    steady = (b * u + a) / k
    want = [steady - (scipy.linalg.expm(A * tk) @ np.array([steady, 0.0]))[0] for tk in t]
    np.testing.assert_allclose(got, want, atol=1e-9)
