"""`hover-design identify`: an independent simulator's logs, `--into` merging, bad logs.

The oracle simulator is written here (SciPy's ``solve_ivp`` between the input's switching
times, not the project's discretization): ``theta'' = b u(t - tau) - (c/J) theta' - (k/J)
theta + a`` with ``u`` the axis' differential voltage of four logged motor voltages around
6 V, a dead time that is not a whole number of samples, a trim (the front motor rests
0.1 V above the back one) and an acceleration bias ``a``.
"""

from __future__ import annotations

import json
import math
import tomllib

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from design.cli import main
from design.identify import identify, read_log
from design.parameters import load_parameters
from design.rig_model import rig_model

FS = 200.0
LSB = 2 * math.pi / 8192
# per axis: b (rad/s^2 per V), k/J (1/s^2), c/J (1/s), a (rad/s^2), tau (s: 8.74 samples ...)
UNIT = {"pitch": (0.8, 9.0, 0.6, 0.05, 0.0437),
        "roll": (0.6, 6.0, 0.9, -0.03, 0.0612),
        "yaw": (0.05, 0.0, 0.15, 0.0, 0.0301)}
MIX = {"pitch": (1, -1, 0, 0), "roll": (0, 0, 1, -1), "yaw": (-1, -1, 1, 1)}
COLUMNS = "time=t_s,angle=enc,front=F_u,back=B_u,right=R_u,left=L_u"


def oracle_log(axis, *, duration=12.0, seed=0, noise=1.5e-4, amp=None, hold=0.3):
    """Times, motor voltages (N, 4) and the quantized noisy angle (rad) of ``axis``."""
    b, k, c, a, tau = UNIT[axis]
    rng = np.random.default_rng(seed)
    n = int(round(duration * FS)) + 1
    t = np.arange(n) / FS
    if amp is None:
        amp = 0.5 if axis != "yaw" else 1.0          # V of the differential voltage
    per = int(round(hold * FS))
    levels = rng.choice([-amp, amp], size=n // per + 2)
    levels[:2] = 0.0                                  # a rest first
    du = np.repeat(levels, per)[:n]
    trim = np.array([0.1, 0.0, 0.0, 0.0])            # front motor 0.1 V above the others
    mix = np.asarray(MIX[axis], float)
    volts = 6.0 + trim[None, :] + np.outer(du, mix) / float(mix @ mix)
    u = volts @ mix                                   # the differential voltage
    u0 = float(u[0])
    # equilibrium of the rest input (yaw: at rest, angle 0.2 rad)
    x = np.array([(b * u0 + a) / k if k > 0 else 0.2, 0.0])
    if k == 0:
        a = -b * u0                                    # yaw at rest stays at rest
    switches = [0.0] + [float(t[i]) + tau for i in range(1, n) if u[i] != u[i - 1]] + [t[-1]]
    y = np.empty(n)
    y[0] = x[0]
    for lo, hi in zip(switches[:-1], switches[1:]):
        if hi <= lo:
            continue
        i_in = int(np.searchsorted(t, lo - tau + 1e-12, side="right")) - 1
        ui = u[max(i_in, 0)] if lo - tau >= 0 else u0
        inside = (t > lo) & (t <= hi)
        sol = solve_ivp(lambda _t, s: [s[1], b * ui - k * s[0] - c * s[1] + a], (lo, hi), x,
                        t_eval=t[inside] if inside.any() else None, rtol=1e-11, atol=1e-13,
                        method="DOP853")
        if inside.any():
            y[inside] = sol.y[0]
        x = np.array(solve_ivp(lambda _t, s: [s[1], b * ui - k * s[0] - c * s[1] + a],
                               (lo, hi), x, rtol=1e-11, atol=1e-13, method="DOP853").y[:, -1])
    meas = np.floor((y + rng.normal(0.0, noise, n)) / LSB + 0.5) * LSB
    return t, volts, meas, a


def write(path, t, volts, angle_rad, *, sign=1):
    rows = np.column_stack([t, sign * np.degrees(angle_rad), volts])
    np.savetxt(path, rows, delimiter=",", header="t_s,enc,F_u,B_u,R_u,L_u", comments="",
               fmt="%.10g")
    return path


def run(capsys, *argv):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


@pytest.fixture(scope="module")
def logs(tmp_path_factory):
    folder = tmp_path_factory.mktemp("logs")
    out = {}
    for axis in UNIT:
        t, volts, y, a = oracle_log(axis, seed=list(UNIT).index(axis))
        out[axis] = (write(folder / f"{axis}.csv", t, volts, y), a)
    return out


@pytest.mark.parametrize("axis", ["pitch", "roll"])
def test_an_independent_simulators_numbers_are_inside_the_intervals(logs, axis):
    path, a = logs[axis]
    log = read_log(path, axis=axis, angle_units="deg",
                   columns=dict(item.split("=") for item in COLUMNS.split(",")))
    ident = identify(log.t, log.u, log.y, model="pendulum", axis=axis, input_units="V")
    b, k, c, _, tau = UNIT[axis]
    want = {"input_gain": b, "stiffness": k, "damping": c, "dead_time_s": tau, "accel_bias": a}
    # five 95 % intervals of one log: at most one may miss, and then by less than half its width
    misses = []
    for key, value in want.items():
        est = ident.estimates[key]
        lo, hi = est.ci95
        if not lo <= value <= hi:
            misses.append(key)
            assert abs(value - est.value) < 1.5 * max(est.value - lo, hi - est.value), \
                (key, value, est)
    assert len(misses) <= 1, misses
    assert abs(tau * FS - round(tau * FS)) > 0.2          # a fractional delay is exercised
    assert ident.input_gain.value == pytest.approx(b, rel=0.03)
    assert ident.heldout.r2 > 0.99 and ident.heldout.criterion == "open-loop"


def test_three_axes_build_one_file_and_a_rerun_replaces_one(logs, tmp_path, capsys):
    into = tmp_path / "unit.toml"
    into.write_text("# my unit\n[proportional]\npo_pct = 12.0\n\n[rig]\nv_bias = 6.0\n"
                    "delay_s = 0.05   # the old scalar\n", encoding="utf-8")
    docs = {}
    for axis in ("pitch", "roll", "yaw"):
        fmt = ("--format", "json") if axis != "roll" else ()
        code, out, err = run(capsys, "identify", logs[axis][0], "--axis", axis, "--model",
                             "pendulum", "--columns", COLUMNS, "--angle-units", "deg",
                             "--into", into, "--no-heldout", *fmt)
        assert code == 0, err
        if fmt:       # JSON on stdout, the line on stderr
            docs[axis] = json.loads(out)["estimates"]
            assert f"wrote the {axis} numbers in {into}" in err
        else:         # text: the line on stdout; the estimates from the API
            assert f"wrote the {axis} numbers in {into}" in out
            log = read_log(logs[axis][0], axis=axis, angle_units="deg",
                           columns=dict(item.split("=") for item in COLUMNS.split(",")))
            ident = identify(log.t, log.u, log.y, model="pendulum", axis=axis,
                             input_units="V", heldout=False)
            docs[axis] = {k: e.to_dict() for k, e in ident.estimates.items()}
    params = load_parameters(into)
    model = rig_model(params)
    assert params.proportional.po_pct == 12.0 and params.rig.v_bias == 6.0
    for j, axis in enumerate(("pitch", "roll", "yaw")):
        e = docs[axis]
        assert model.input_gain[j] == pytest.approx(e["input_gain"]["value"], rel=1e-7)
        assert model.stiffness_per_inertia[j] == pytest.approx(e["stiffness"]["value"],
                                                               rel=1e-7, abs=1e-12)
        assert model.damping_per_inertia[j] == pytest.approx(e["damping"]["value"], rel=1e-7)
        assert model.delay_s[j] == pytest.approx(e["dead_time_s"]["value"], rel=1e-7)
        assert model.accel_bias[j] == pytest.approx(e["accel_bias"]["value"], rel=1e-6,
                                                    abs=1e-9)
        # and the unit's own numbers
        assert model.input_gain[j] == pytest.approx(UNIT[axis][0], rel=0.05)
    assert model.stiffness_per_inertia[2] == 0.0
    # the logs' channel names: validate reads the unit's logs without --columns
    ch = params.rig.channels
    assert (ch.time, ch.pitch, ch.roll, ch.yaw) == ("t_s", "enc", "enc", "enc")
    assert (ch.front, ch.back, ch.right, ch.left) == ("F_u", "B_u", "R_u", "L_u")
    assert ch.angle_units == "deg" and ch.v_operating == pytest.approx(6.025)
    text = into.read_text(encoding="utf-8")
    assert text.count("# identify: pitch") == 1 and "# my unit" in text
    assert len(tomllib.loads(text)["rig"]["input_gain"]) == 3
    # a second run on pitch, from a log with the sign flipped: replaces pitch, says so
    t, volts, y, _ = oracle_log("pitch", seed=11)
    flipped = write(tmp_path / "pitch2.csv", t, volts, y, sign=-1)
    code, out, err = run(capsys, "identify", flipped, "--axis", "pitch", "--model", "pendulum",
                         "--columns", COLUMNS, "--angle-units", "deg", "--angle-sign", "-1",
                         "--into", into, "--format", "json", "--no-heldout")
    assert code == 0, err
    doc = json.loads(out)
    assert doc["written"]["replaced"] is True and "replaced the pitch numbers" in err
    again = rig_model(load_parameters(into))
    assert again.angle_sign == (-1, 1, 1)
    assert again.input_gain[0] == pytest.approx(doc["estimates"]["input_gain"]["value"],
                                                rel=1e-7)
    assert again.input_gain[1:] == model.input_gain[1:]
    assert again.delay_s[1:] == model.delay_s[1:]
    assert into.read_text(encoding="utf-8").count("# identify: pitch") == 1
    assert not list(tmp_path.glob(".unit.toml.*"))            # no temporary file left


def test_into_creates_a_file_with_the_datasheet_values_for_the_other_axes(logs, tmp_path,
                                                                          capsys, monkeypatch):
    into = tmp_path / "new.toml"
    cwd = tmp_path / "cwd"
    cwd.mkdir()
    monkeypatch.chdir(cwd)
    code, out, err = run(capsys, "identify", logs["roll"][0], "--axis", "roll", "--model",
                         "pendulum", "--columns", COLUMNS, "--angle-units", "deg", "--into",
                         into, "--no-heldout", "--format", "json")
    assert code == 0, err
    assert list(cwd.iterdir()) == []        # nothing left in the working folder (the JIT's)
    written = json.loads(out)["written"]
    assert written["replaced"] is False and set(written["keys"]) == {
        "input_gain", "stiffness_per_inertia", "damping_per_inertia", "accel_bias", "delay_s",
        "angle_sign"}
    mine, paper = rig_model(load_parameters(into)), rig_model(load_parameters())
    for key in ("input_gain", "stiffness_per_inertia", "damping_per_inertia", "delay_s"):
        got, ref = getattr(mine, key), getattr(paper, key)
        assert got[0] == pytest.approx(ref[0], rel=1e-7) and got[2] == pytest.approx(
            ref[2], rel=1e-7), key
        assert got[1] == pytest.approx(written["keys"][key], rel=1e-7)


def test_yaw_is_judged_by_its_k_step_ahead_prediction(logs):
    path, _ = logs["yaw"]
    log = read_log(path, axis="yaw", angle_units="deg",
                   columns=dict(item.split("=") for item in COLUMNS.split(",")))
    ident = identify(log.t, log.u, log.y, model="pendulum", axis="yaw", input_units="V")
    b, _, c, _, tau = UNIT["yaw"]
    assert ident.structure == "damped-integrator" and ident.criterion == "k-step-ahead"
    for key, value in (("input_gain", b), ("damping", c), ("dead_time_s", tau)):
        est = ident.estimates[key]
        assert est.ci95[0] <= value <= est.ci95[1], (key, value, est)
    held = ident.heldout
    assert held.criterion == "k-step-ahead" and held.horizon_s == pytest.approx(2.0)
    assert held.r2 > 0.95 and held.n_samples > 0


def _bad(tmp_path, name, rows, header="t_s,enc,F_u,B_u,R_u,L_u"):
    path = tmp_path / name
    np.savetxt(path, rows, delimiter=",", header=header, comments="", fmt="%.10g")
    return path


def test_bad_logs_give_one_line_and_exit_2(logs, tmp_path, capsys):
    t, volts, y, _ = oracle_log("pitch", duration=3.0, seed=5)
    good = np.column_stack([t, np.degrees(y), volts])
    nan = good.copy()
    nan[40, 3] = np.nan
    back = good.copy()
    back[30, 0] = back[29, 0] - 1e-3
    gap = good.copy()
    gap[100:, 0] += 0.5 / FS
    collective = good.copy()
    collective[:, 2:] = 6.0 + 0.5 * np.sin(t)[:, None]       # all four motors together
    constant = good.copy()
    constant[:, 1] = 1.25
    cases = [
        (_bad(tmp_path, "missing.csv", good[:, :5], "t_s,enc,F_u,B_u,R_u"),
         r"no left column 'L_u' \(columns present: t_s, enc, F_u, B_u, R_u\)"),
        (_bad(tmp_path, "nan.csv", nan), r"column 'B_u': not finite \(nan\) at line 42"),
        (_bad(tmp_path, "back.csv", back), r"not strictly increasing \(decreasing"),
        (_bad(tmp_path, "gap.csv", gap), r"non-uniform sampling .* at line 102"),
        (_bad(tmp_path, "short.csv", good[:20]), r"20 samples; at least 50 needed"),
        (_bad(tmp_path, "collective.csv", collective),
         r"the pitch input \(V_F - V_B .*\): constant .*nothing excites"),
        (_bad(tmp_path, "still.csv", constant), r"column 'enc': constant .*never moves"),
    ]
    for path, expect in cases:
        code, out, err = run(capsys, "identify", path, "--axis", "pitch", "--model",
                             "pendulum", "--columns", COLUMNS, "--angle-units", "deg")
        assert code == 2 and len(err.strip().splitlines()) == 1, (path.name, err)
        assert "Traceback" not in err
        import re
        assert re.search(expect, err), (path.name, err)
    # option errors: half the motors, both forms, a bad sign, --into a missing folder
    for argv, expect in [
        (("--columns", "time=t_s,angle=enc,front=F_u,back=B_u"),
         r"need all of front, back, right, left"),
        (("--columns", COLUMNS + ",input=F_u"), r"either input= or the four motor columns"),
        (("--columns", COLUMNS, "--input-units", "Nm"), r"motor columns are voltages"),
        (("--columns", COLUMNS, "--into", tmp_path / "no" / "x.toml"), r"--into: no such dir"),
        (("--columns", COLUMNS, "--horizon", "0.01"), r"--horizon: expected 10 samples"),
    ]:
        code, out, err = run(capsys, "identify", _bad(tmp_path, "ok.csv", good), "--axis",
                             "pitch", "--angle-units", "deg", *argv)
        assert code == 2 and len(err.strip().splitlines()) == 1, (argv, err)
        import re
        assert re.search(expect, err), (argv, err)
    code, _, err = run(capsys, "identify", _bad(tmp_path, "ok.csv", good), "--axis", "pitch",
                       "--angle-sign", "2", "--columns", COLUMNS)
    assert code == 2 and "--angle-sign" in err
    # the single input column form: a constant input
    flat = np.column_stack([t, np.full(t.size, 0.3), y])
    code, _, err = run(capsys, "identify", _bad(tmp_path, "flat.csv", flat, "time,input,angle"),
                       "--axis", "roll")
    assert code == 2 and len(err.strip().splitlines()) == 1
    assert "column 'input': constant (0.3): nothing excites the plant" in err


def test_a_bad_into_file_is_refused_and_left_alone(logs, tmp_path, capsys):
    into = tmp_path / "broken.toml"
    into.write_text("[rig\nv_bias = ", encoding="utf-8")
    code, out, err = run(capsys, "identify", logs["pitch"][0], "--axis", "pitch", "--columns",
                         COLUMNS, "--angle-units", "deg", "--into", into, "--no-heldout")
    assert code == 2 and "is not a TOML parameter file" in err
    assert into.read_text(encoding="utf-8") == "[rig\nv_bias = "
    typo = tmp_path / "typo.toml"
    typo.write_text("[rig]\nv_bais = 6.0\n", encoding="utf-8")
    code, out, err = run(capsys, "identify", logs["pitch"][0], "--axis", "pitch", "--columns",
                         COLUMNS, "--angle-units", "deg", "--into", typo, "--no-heldout")
    assert code == 2 and "v_bais" in err and len(err.strip().splitlines()) == 1


def test_a_million_rows_are_refused_quickly(tmp_path, capsys):
    n = 1_000_000
    t = np.arange(n) / 500.0
    with open(tmp_path / "huge.csv", "w", encoding="utf-8") as fh:
        fh.write("time,input,angle\n")
        block = 100_000
        for i in range(0, n, block):
            tt = t[i:i + block]
            np.savetxt(fh, np.column_stack([tt, np.sign(np.sin(tt)), np.sin(tt)]),
                       delimiter=",", fmt="%.6f")
    code, out, err = run(capsys, "identify", tmp_path / "huge.csv", "--axis", "pitch")
    assert code == 2 and "more than 200000 samples" in err and len(err.strip().splitlines()) == 1
