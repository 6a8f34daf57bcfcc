"""Tests of sim.output.trajectory_files: the versioned ``.npz`` round-trips through read_trajectory, the
CSV keeps its columns, and files of another (or no) schema version are refused by name."""

from __future__ import annotations

import numpy as np
import pytest

from sim.output import trajectory_files as TF
from sim.output.results import SimResult

AXES = ("pitch", "roll", "yaw")


def _result(n=201, *, dt=0.005, M=2, u_cmd=False, seed=1):
    rng = np.random.default_rng(seed)
    t = np.arange(n) * dt
    x = rng.normal(size=(n, 6))
    y = x[:, [0, 2, 4]]
    y_m = rng.normal(size=(n, 3))
    u = rng.normal(size=(n, 3))
    return SimResult(
        scenario="mrac_dr", plant="nonlinear", t=t, x=x, y=y, y_m=y_m,
        u_c=rng.normal(size=(n, 3)), u=u, d=rng.normal(size=(n, 3)), e=y - y_m,
        estimates={"inertia_hat": rng.normal(size=(n, 3)), "d_hat": rng.normal(size=(n, 3)),
                   "theta1": rng.normal(size=(n, 3))},
        true_values={"inertia_hat": (0.0552, 0.0552, 0.1104), "d_hat": (1.0, 0.0, 0.0)},
        sample_mask=np.arange(n) % M == 0, dt_plant=dt, dt_control=M * dt,
        params_source="paper.toml with simulation.duration_s = 1.0",
        u_cmd=u + 0.25 if u_cmd else None)


_FIELDS = ("t", "x", "y", "y_m", "u_c", "u", "d", "e", "sample_mask", "u_cmd")
_META = ("scenario", "plant", "dt_plant", "dt_control", "params_source")


def _assert_same(a: SimResult, b: SimResult, rows=slice(None)):
    for k in _FIELDS:
        np.testing.assert_array_equal(getattr(b, k), np.asarray(getattr(a, k))[rows], err_msg=k)
    assert b.sample_mask.dtype == bool
    assert list(b.estimates) == list(a.estimates)
    for k in a.estimates:
        np.testing.assert_array_equal(b.estimates[k], a.estimates[k][rows], err_msg=k)
    assert b.true_values == a.true_values and list(b.true_values) == list(a.true_values)
    for k in _META:
        assert getattr(b, k) == getattr(a, k), k
        assert type(getattr(b, k)) is type(getattr(a, k)), k


@pytest.mark.parametrize("u_cmd", [False, True])
def test_write_then_read_round_trips_every_array_name_and_value(tmp_path, u_cmd):
    r = _result(u_cmd=u_cmd)
    npz, csv = TF.write_trajectories(r, tmp_path / "out", npz_rate_hz=None, csv=True)
    assert npz == tmp_path / "out" / "trajectory.npz" and csv.suffix == ".csv"
    back = TF.read_trajectory(npz)
    assert isinstance(back, SimResult)
    _assert_same(r, back)
    with np.load(npz) as data:
        assert int(data["schema_version"]) == TF.TRAJECTORY_SCHEMA_VERSION
        assert ("u_cmd" in data.files) == u_cmd        # stored only when it differs from u
        assert int(data["row_stride"]) == 1
    assert (back.u_cmd is back.u) == (not u_cmd)


def test_decimated_file_reads_back_the_decimated_rows(tmp_path):
    r = _result(n=205, dt=0.0005)                      # 2 kHz, written at the default 100 Hz
    assert TF.NPZ_RATE_HZ == 100.0
    npz, csv = TF.write_trajectories(r, tmp_path, stem="run")
    assert csv is None and not (tmp_path / "run.csv").exists()     # no CSV by default
    rows = np.unique(np.concatenate([np.arange(0, 205, 20), [204]]))  # the last one kept
    back = TF.read_trajectory(npz)
    _assert_same(r, back, rows)
    with np.load(npz) as data:
        assert int(data["row_stride"]) == 20


def test_npz_is_compressed(tmp_path):
    import zipfile

    npz, _ = TF.write_trajectories(_result(n=2001, dt=0.0005), tmp_path, npz_rate_hz=None)

    with zipfile.ZipFile(npz) as z:
        assert {i.compress_type for i in z.infolist()} == {zipfile.ZIP_DEFLATED}
    assert TF.read_trajectory(npz).x.shape == (2001, 6)


def test_metrics_of_the_read_result_equal_those_of_the_run(tmp_path):
    from sim.studies.scenarios import run_scenario

    r = run_scenario("istr_linear", duration=3.0)
    npz, _ = TF.write_trajectories(r, tmp_path, npz_rate_hz=None)
    back = TF.read_trajectory(npz)
    _assert_same(r, back)
    m, mb = r.metrics(), back.metrics()
    assert m.keys() == mb.keys()
    for axis in m:
        assert list(m[axis]) == list(mb[axis])
        for k, v in m[axis].items():
            assert mb[axis][k] == pytest.approx(v, nan_ok=True, rel=0, abs=0), (axis, k)


def test_csv_columns_are_unchanged_and_u_cmd_is_added_when_distinct(tmp_path):
    r = _result()
    _, csv = TF.write_trajectories(r, tmp_path / "a", csv=True)
    header = csv.read_text().splitlines()[0].split(",")
    expected = ["t_s"] + [f"{a}_{k}_{u}" for k, u in (("y", "deg"), ("y_m", "deg"),
                                                       ("u_c", "deg"), ("e", "deg"),
                                                       ("u", "nm"), ("d", "nm")) for a in AXES]
    expected += [f"{a}_rate_degps" for a in AXES]
    expected += [f"{a}_{k}" for k in r.estimates for a in AXES] + ["sample"]
    assert header == expected
    _, csv2 = TF.write_trajectories(_result(u_cmd=True), tmp_path / "b", csv=True)
    header2 = csv2.read_text().splitlines()[0].split(",")
    assert [h for h in header2 if "u_cmd" in h] == [f"{a}_u_cmd_nm" for a in AXES]


def test_paper_keeps_the_writer_importable():
    from sim.studies import paper

    assert paper.write_trajectories is TF.write_trajectories
    assert paper.NPZ_RATE_HZ == TF.NPZ_RATE_HZ


def _rewrite(src, dst, **changes):
    with np.load(src) as data:
        arrays = {k: data[k] for k in data.files}
    for k, v in changes.items():
        if v is None:
            arrays.pop(k)
        else:
            arrays[k] = np.asarray(v)
    np.savez(dst, **arrays)
    return dst


def test_other_or_missing_schema_version_is_refused_naming_file_and_versions(tmp_path):
    npz, _ = TF.write_trajectories(_result(), tmp_path)
    v = TF.TRAJECTORY_SCHEMA_VERSION
    newer = _rewrite(npz, tmp_path / "newer.npz", schema_version=v + 1)
    with pytest.raises(ValueError, match=rf"newer\.npz: trajectory schema version {v + 1}; "
                                         rf"this reader reads version {v}"):
        TF.read_trajectory(newer)
    old = _rewrite(npz, tmp_path / "old.npz", schema_version=None)
    with pytest.raises(ValueError, match=rf"old\.npz: no schema_version .* version {v}"):
        TF.read_trajectory(old)
    gap = _rewrite(npz, tmp_path / "gap.npz", est_d_hat=None)
    with pytest.raises(ValueError, match=r"gap\.npz: .* missing key\(s\) est_d_hat"):
        TF.read_trajectory(gap)
    text = tmp_path / "text.npz"
    text.write_text("not an archive")
    with pytest.raises(ValueError, match=r"text\.npz: not a trajectory \.npz file"):
        TF.read_trajectory(text)
    with pytest.raises(FileNotFoundError, match=r"missing\.npz"):
        TF.read_trajectory(tmp_path / "missing.npz")


def test_writer_options_are_checked_by_name(tmp_path):
    r = _result()
    with pytest.raises(ValueError, match=r"^stem"):
        TF.write_trajectories(r, tmp_path, stem="a/b")
    with pytest.raises(ValueError, match=r"^npz_rate_hz"):
        TF.write_trajectories(r, tmp_path, npz_rate_hz=0)
    with pytest.raises(ValueError, match=r"^csv_rate_hz"):
        TF.write_trajectories(r, tmp_path, csv_rate_hz=None)
