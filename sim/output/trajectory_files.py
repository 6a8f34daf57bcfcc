"""Trajectory files of a scenario run: ``<stem>.npz`` (SI units, versioned, compressed) and,
on request, ``<stem>.csv``.

:func:`write_trajectories` writes them; :func:`read_trajectory` reads the ``.npz`` back into a
:class:`sim.output.results.SimResult` with the same arrays, names, true values and metadata.

NPZ layout, schema version :data:`TRAJECTORY_SCHEMA_VERSION`
-------------------------------------------------------------
* ``schema_version`` (int), ``scenario``, ``plant``, ``params_source`` (str),
  ``dt_plant``, ``dt_control`` (s), ``row_stride`` (plant steps between stored rows);
* ``t, x, y, y_m, u_c, u, d, e, sample_mask``: the arrays of :class:`~sim.output.results.SimResult`
  (rad, rad/s, N m), at most ``npz_rate_hz`` rows per second, the last sample always kept;
* ``u_cmd``: only when the commanded input differs from the applied one ``u``;
* ``estimate_names`` (str array) and ``est_<name>`` (N, 3) per estimate, in order;
* ``true_value_names`` (str array) and ``true_<name>`` (3,) per true value.

The CSV (no version; for spreadsheets) holds ``t_s`` then ``<axis>_<signal>_<unit>`` columns,
angles in degrees and torques in N m, decimated to ``csv_rate_hz``.
"""

from __future__ import annotations

import math
import os
import zipfile
from pathlib import Path

import numpy as np

from sim.engine.signals import decimated_rows, row_stride
from sim.output.results import AXES, SimResult, distinct_u_cmd

__all__ = [
    "TRAJECTORY_SCHEMA_VERSION",
    "NPZ_RATE_HZ",
    "write_trajectories",
    "read_trajectory",
]

#: Version of the ``.npz`` layout (files written before versioning have no ``schema_version``).
TRAJECTORY_SCHEMA_VERSION = 1
#: Default row rate of the saved ``.npz`` trajectories (Hz); ``None`` = every plant step.  The
#: figures and metrics are computed from the in-memory result, never from these files; 100 Hz
#: (the CSV's rate) resolves the closed loops (time constants of 1-5 s) and keeps every 0.5 s
#: STR sample, at about 1 MB per 60 s scenario (``full_rate``: every plant step, 2 kHz).
NPZ_RATE_HZ = 100.0

_DEG = 180.0 / math.pi
_ARRAYS = ("t", "x", "y", "y_m", "u_c", "u", "d", "e", "sample_mask")
_META = ("scenario", "plant", "params_source", "dt_plant", "dt_control", "row_stride")


def _check_rate(name: str, rate, allow_none: bool):
    if rate is None and allow_none:
        return
    if isinstance(rate, bool) or not isinstance(rate, (int, float)) or not rate > 0 \
            or not math.isfinite(rate):
        raise ValueError(f"{name}: expected a positive rate in Hz"
                         f"{' or None' if allow_none else ''}, got {rate!r}")


def write_trajectories(result, out_dir, *, stem: str = "trajectory",
                       csv_rate_hz: float = 100.0,
                       npz_rate_hz: float | None = NPZ_RATE_HZ,
                       csv: bool = False) -> tuple[Path, Path | None]:
    """Write ``<stem>.npz`` (SI units, compressed) and, with ``csv``, ``<stem>.csv`` (degrees,
    N m) of one result.

    The NPZ (``np.savez_compressed``) keeps at most ``npz_rate_hz`` rows per second (default
    :data:`NPZ_RATE_HZ`, 0.5-1.5 MB per 60 s scenario); ``npz_rate_hz=None`` keeps every plant
    step.  The last sample is always kept.

    Parameters
    ----------
    result : SimResult
        A :class:`sim.output.results.SimResult`.
    out_dir : str or os.PathLike
        Output directory (created).
    stem : str
        File name without extension (default ``'trajectory'``).
    csv_rate_hz : float
        Largest CSV row rate (Hz).
    npz_rate_hz : float or None
        Largest NPZ row rate (Hz, default :data:`NPZ_RATE_HZ`); None = every plant step.
    csv : bool
        Also write the CSV (default False).

    Returns
    -------
    tuple of (Path, Path or None)
        The ``.npz`` path and the ``.csv`` path (None when ``csv`` is false).

    Raises
    ------
    ValueError
        When ``stem`` is empty or holds a path separator, or a rate is not positive.

    Notes
    -----
    NPZ layout in the module docstring (:data:`TRAJECTORY_SCHEMA_VERSION`); read it back with
    :func:`read_trajectory`.  CSV columns: ``t_s`` then ``<axis>_<signal>_<unit>``; the
    ``<axis>_u_cmd_nm`` columns (``u_cmd_<i>`` when there are not three commands) only when the
    commanded input differs from ``u``.  Axes in the order pitch, roll, yaw; ``e = y - y_m``.
    """
    if not isinstance(stem, str) or not stem or os.sep in stem or "/" in stem:
        raise ValueError(f"stem: expected a file name without directory, got {stem!r}")
    _check_rate("csv_rate_hz", csv_rate_hz, allow_none=False)
    _check_rate("npz_rate_hz", npz_rate_hz, allow_none=True)
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    t = np.asarray(result.t)
    dt = float(result.dt_plant)
    keep = decimated_rows(t.size, dt, npz_rate_hz)
    arrays = {k: np.asarray(getattr(result, k))[keep] for k in _ARRAYS}
    arrays["sample_mask"] = arrays["sample_mask"].astype(bool)
    with_cmd = distinct_u_cmd(result)
    if with_cmd:
        arrays["u_cmd"] = np.asarray(result.u_cmd)[keep]
    est_names = [str(k) for k in result.estimates]
    true_names = [str(k) for k in result.true_values]
    for k, v in result.estimates.items():
        arrays[f"est_{k}"] = np.asarray(v)[keep]
    for k, v in result.true_values.items():
        arrays[f"true_{k}"] = np.asarray(v, dtype=float)
    meta = {"schema_version": np.int64(TRAJECTORY_SCHEMA_VERSION),
            "scenario": str(result.scenario), "plant": str(result.plant),
            "params_source": str(getattr(result, "params_source", "")),
            "dt_plant": dt, "dt_control": float(result.dt_control),
            "row_stride": np.int64(row_stride(dt, npz_rate_hz)),
            "estimate_names": np.array(est_names, dtype=str),
            "true_value_names": np.array(true_names, dtype=str)}
    npz = out_dir / f"{stem}.npz"
    np.savez_compressed(npz, **arrays, **{k: np.asarray(v) for k, v in meta.items()})
    if not csv:
        return npz, None

    rows = decimated_rows(t.size, dt, csv_rate_hz)
    cols, names = [t[rows]], ["t_s"]
    for key, scale, unit in (("y", _DEG, "deg"), ("y_m", _DEG, "deg"), ("u_c", _DEG, "deg"),
                             ("e", _DEG, "deg"), ("u", 1.0, "nm"), ("d", 1.0, "nm")):
        a = np.asarray(getattr(result, key))
        for j, ax in enumerate(AXES):
            cols.append(a[rows, j] * scale)
            names.append(f"{ax}_{key}_{unit}")
    if with_cmd:
        a = np.asarray(result.u_cmd)
        for j in range(a.shape[1]):
            cols.append(a[rows, j])
            names.append(f"{AXES[j]}_u_cmd_nm" if a.shape[1] == len(AXES) else f"u_cmd_{j}")
    x = np.asarray(result.x)
    for j, ax in enumerate(AXES):
        cols.append(x[rows, 2 * j + 1] * _DEG)
        names.append(f"{ax}_rate_degps")
    for k, v in result.estimates.items():
        a = np.asarray(v)
        for j, ax in enumerate(AXES):
            cols.append(a[rows, j])
            names.append(f"{ax}_{k}")
    cols.append(np.asarray(result.sample_mask, dtype=float)[rows])
    names.append("sample")
    csv_path = out_dir / f"{stem}.csv"
    np.savetxt(csv_path, np.column_stack(cols), delimiter=",", header=",".join(names),
               comments="", fmt="%.10g")
    return npz, csv_path


def read_trajectory(path) -> SimResult:
    """Read a ``.npz`` written by :func:`write_trajectories` back into a :class:`SimResult`.

    Parameters
    ----------
    path : str or os.PathLike
        The ``<stem>.npz`` file.

    Returns
    -------
    sim.output.results.SimResult
        The stored arrays (as decimated when written: ``row_stride`` plant steps between rows,
        the last sample always kept), estimates and true values in their stored order, and
        the metadata; ``u_cmd`` is ``u`` when the file holds none.

    Raises
    ------
    FileNotFoundError
        When the file does not exist.
    ValueError
        When the file is not an ``.npz`` archive, was written with another (or without a)
        ``schema_version`` than :data:`TRAJECTORY_SCHEMA_VERSION`, or lacks a key of the
        layout (messages name the file and, for versions, both versions).
    """
    p = Path(os.fspath(path))
    if not p.exists():
        raise FileNotFoundError(f"{p}: no such trajectory file")
    try:
        data = np.load(p, allow_pickle=False)
    except (ValueError, OSError, zipfile.BadZipFile) as exc:
        raise ValueError(f"{p}: not a trajectory .npz file ({exc})") from None
    if not isinstance(data, np.lib.npyio.NpzFile):
        raise ValueError(f"{p}: not a trajectory .npz file (a single array)")
    with data:
        files = set(data.files)
        if "schema_version" not in files:
            raise ValueError(f"{p}: no schema_version (written before trajectory files were "
                             f"versioned); this reader reads trajectory schema version "
                             f"{TRAJECTORY_SCHEMA_VERSION}")
        version = data["schema_version"]
        try:
            version = int(version)
        except (TypeError, ValueError):
            version = version.tolist()
        if version != TRAJECTORY_SCHEMA_VERSION:
            raise ValueError(f"{p}: trajectory schema version {version!r}; this reader reads "
                             f"version {TRAJECTORY_SCHEMA_VERSION}")
        needed = set(_ARRAYS) | set(_META) | {"estimate_names", "true_value_names"}
        est_names = [str(n) for n in data["estimate_names"]] \
            if "estimate_names" in files else []
        true_names = [str(n) for n in data["true_value_names"]] \
            if "true_value_names" in files else []
        needed |= {f"est_{n}" for n in est_names} | {f"true_{n}" for n in true_names}
        missing = sorted(needed - files)
        if missing:
            raise ValueError(f"{p}: trajectory schema version {version} but missing "
                             f"key(s) {', '.join(missing)}")
        arrays = {k: np.asarray(data[k]) for k in _ARRAYS}
        arrays["sample_mask"] = arrays["sample_mask"].astype(bool)
        u_cmd = np.asarray(data["u_cmd"]) if "u_cmd" in files else None
        return SimResult(
            scenario=str(data["scenario"]), plant=str(data["plant"]), **arrays,
            estimates={n: np.asarray(data[f"est_{n}"]) for n in est_names},
            true_values={n: tuple(float(v) for v in data[f"true_{n}"]) for n in true_names},
            dt_plant=float(data["dt_plant"]), dt_control=float(data["dt_control"]),
            params_source=str(data["params_source"]), u_cmd=u_cmd)
