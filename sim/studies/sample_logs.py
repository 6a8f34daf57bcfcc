"""A synthetic log set of a unit that is not the datasheet's: the sample of ``docs/rig-identification.md``.

``python -m sim.studies.sample_logs [--out docs/sample]`` writes, per axis, what a lab's
real-time target would log in an open-loop PRBS experiment on that axis (the other motors at
the operating point): ``<axis>.csv.gz`` (150 s, for ``hover-design identify``) and
``<axis>_check.csv.gz`` (60 s, another PRBS: held-out data for ``hover-sim validate``), plus
``true_unit.toml`` (the numbers the logs were made with, to compare the identified ones to).

The logs are made by the project's own rig (:func:`sim.studies.validate.replay`: the
amplifier's clip, the transport delay line, the voltage-driven body at 2 kHz, the encoders) on
the parameter set :func:`unit_parameters`, whose per-axis numbers differ from the datasheet's
as published lab units do: input gains about 0.42 times the nominal ``l K_f / J`` and
``K_t / J_z``, pitch damping well below the assumed one, a 70 ms dead time, a 20 ms motor lag
(which the identification's model lacks), a trim, and the roll encoder counting the other way
(``angle_sign = [1, -1, 1]``).  The target runs at 500 Hz
and the log is decimated to 100 Hz (the PRBS switches on the 100 Hz grid, so the logged
voltages are what was held); the angles get white noise before the encoder's rounding to 8192
counts per revolution.  Like a lab's logs, the columns have the lab's names and order
(``t_s, F_u, R_u, B_u, L_u, p_meas, r_meas, y_meas``), the angles are in degrees with the
unit's signs and the voltages are absolute, around 6 V per motor.
"""

from __future__ import annotations

import argparse
import gzip
import io
import math
import sys
from pathlib import Path

import numpy as np

from design.schema import AXES

__all__ = ["TRUE_UNIT", "LAB_COLUMNS", "unit_parameters", "experiment", "write_sample", "main"]

#: The unit's ``[rig]`` keys (pitch, roll, yaw): what identification should find.
TRUE_UNIT = {
    "input_gain": [0.178, 0.191, 0.0137],         # ~0.42x, 0.45x, 0.42x the datasheet's
    "stiffness_per_inertia": [3.4, 3.9, 0.0],
    "damping_per_inertia": [0.15, 0.35, 0.12],     # pitch: well below the datasheet's 0.40
    "accel_bias": [0.03, -0.02, 0.0],
    "delay_s": 0.07,
    "motor_lag_s": 0.02,                           # not in identify's model: a small mismatch
    "angle_sign": [1, -1, 1],
}
#: The lab's column names, in the log's order.
LAB_COLUMNS = {"time": "t_s", "front": "F_u", "right": "R_u", "back": "B_u", "left": "L_u",
               "pitch": "p_meas", "roll": "r_meas", "yaw": "y_meas"}
#: Operating point (V per motor), PRBS amplitude per motor (V) and clock (s) per axis.
V_OPERATING = 6.0
_AMPLITUDE = {"pitch": 1.6, "roll": 1.5, "yaw": 1.0}
_CLOCK_S = {"pitch": 0.25, "roll": 0.25, "yaw": 0.5}
_TARGET_HZ, _LOG_HZ = 500.0, 100.0
_NOISE_DEG = 0.01
_SEEDS = {"pitch": 11, "roll": 12, "yaw": 13}


def unit_parameters():
    """The unit's parameter set: the paper's with :data:`TRUE_UNIT` in ``[rig]``."""
    from design.parameters import parameters_from_dict

    return parameters_from_dict({"rig": dict(TRUE_UNIT)}, source="true_unit.toml")


def _prbs(n: int, clock: int, rng) -> np.ndarray:
    """A random binary signal of ``n`` samples, +-1, switching only on multiples of ``clock``
    samples (each level drawn fair)."""
    levels = rng.choice([-1.0, 1.0], size=n // clock + 1)
    return np.repeat(levels, clock)[:n]


def experiment(axis: str, seconds: float, *, seed: int) -> dict:
    """One open-loop PRBS experiment on ``axis`` at the target's 500 Hz, decimated to 100 Hz.

    Returns
    -------
    dict
        ``t`` (s), ``volts`` (N, 4: F, B, R, L, absolute V), ``angles`` (N, 3: pitch, roll,
        yaw in rad with the unit's signs, as its encoders count).
    """
    params = unit_parameters()
    from design.rig_model import rig_model
    from sim.studies.validate import replay

    rng = np.random.default_rng(seed)
    dt = 1.0 / _TARGET_HZ
    step = int(round(_TARGET_HZ / _LOG_HZ))
    n = int(round(seconds * _TARGET_HZ))
    clock = int(round(_CLOCK_S[axis] * _TARGET_HZ))
    s = _AMPLITUDE[axis] * _prbs(n, clock, rng)
    V = np.full((n, 4), V_OPERATING)
    if axis == "pitch":
        V[:, 0] += s
        V[:, 1] -= s
    elif axis == "roll":
        V[:, 2] += s
        V[:, 3] -= s
    else:
        V[:, 2:] += s[:, None]
        V[:, :2] -= s[:, None]
    sign = np.asarray(rig_model(params).angle_sign, float)
    noise = math.radians(_NOISE_DEG) * rng.standard_normal((n, 3))
    ours = replay(params, V, dt, noise_rad=noise)
    lab = ours * sign
    return {"t": np.arange(0, n, step) * dt, "volts": V[::step], "angles": lab[::step]}


def _fmt(x: float, digits: int) -> str:
    """``x`` with at most ``digits`` decimals, trailing zeros dropped (``-0`` as ``0``)."""
    text = f"{x:.{digits}f}".rstrip("0").rstrip(".")
    return "0" if text in ("-0", "") else text


def _csv_text(data: dict) -> str:
    cols = {"time": [f"{t:.2f}" for t in data["t"]]}
    for j, m in enumerate(("front", "back", "right", "left")):
        cols[m] = [_fmt(v, 3) for v in data["volts"][:, j]]
    for j, a in enumerate(AXES):
        cols[a] = [_fmt(math.degrees(v), 4) for v in data["angles"][:, j]]
    order = list(LAB_COLUMNS)
    buf = io.StringIO()
    buf.write(",".join(LAB_COLUMNS[r] for r in order) + "\n")
    for i in range(len(cols["time"])):
        buf.write(",".join(cols[r][i] for r in order) + "\n")
    return buf.getvalue()


def _write_gz(path: Path, text: str) -> None:
    with open(path, "wb") as raw:
        with gzip.GzipFile(filename="", mode="wb", fileobj=raw, mtime=0, compresslevel=9) as gz:
            gz.write(text.encode("utf-8"))


def _toml(value) -> str:
    if isinstance(value, list):
        return "[" + ", ".join(_toml(v) for v in value) + "]"
    return repr(value)


def write_sample(out, *, seconds: float = 150.0, check_seconds: float = 60.0) -> list[Path]:
    """Write the sample into the folder ``out`` (created); return the files written."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    written = []
    for axis in AXES:
        for suffix, secs, seed in (("", seconds, _SEEDS[axis]),
                                   ("_check", check_seconds, 100 + _SEEDS[axis])):
            path = out / f"{axis}{suffix}.csv.gz"
            _write_gz(path, _csv_text(experiment(axis, secs, seed=seed)))
            written.append(path)
    truth = out / "true_unit.toml"
    lines = ["# The numbers the sample logs were made with (sim/studies/sample_logs.py); what",
             "# `hover-design identify` should find. Not an input of the walk-through.",
             "[rig]"]
    lines += [f"{k} = {_toml(v)}" for k, v in TRUE_UNIT.items()]
    lines += ["", "[rig.channels]"]
    lines += [f'{role} = "{name}"' for role, name in LAB_COLUMNS.items()]
    lines += ['angle_units = "deg"', f"v_operating = {V_OPERATING!r}", ""]
    truth.write_text("\n".join(lines), encoding="utf-8")
    written.append(truth)
    return written


def main(argv=None) -> int:
    """``python -m sim.studies.sample_logs [--out DIR]``."""
    parser = argparse.ArgumentParser(prog="python -m sim.studies.sample_logs",
                                     description="Write the sample log set of "
                                                 "docs/rig-identification.md.")
    parser.add_argument("--out", default="docs/sample", metavar="DIR",
                        help="folder (default docs/sample)")
    args = parser.parse_args(argv)
    try:
        files = write_sample(args.out)
    except OSError as exc:
        print(f"sample_logs: cannot write {args.out} ({exc.strerror or exc})", file=sys.stderr)
        return 2
    for f in files:
        print(f"wrote {f} ({f.stat().st_size // 1024} KB)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
