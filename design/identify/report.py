"""Presenting an identification: text table, JSON, a parameter-file snippet, a figure."""

from __future__ import annotations

import json
import math
import os
from pathlib import Path

import numpy as np

from design.identify.results import ESTIMATES as _ESTIMATES
from design.identify.results import Identification
from design.schema import AXES

__all__ = ["render_snippet", "identification_json", "render_identification",
           "plot_identification"]

_UNITS = {"input_gain": "rad/s^2 per {u}", "damping": "1/s", "stiffness": "1/s^2",
          "dead_time_s": "s", "accel_bias": "rad/s^2"}
_SYMBOLS = {"input_gain": "b = g/J", "damping": "a1 = c/J", "stiffness": "a0 = k/J",
            "dead_time_s": "tau", "accel_bias": "a"}
_UNIT_TEXT = {"Nm": "N m", "V": "V"}


def _g(x: float, digits: int = 5) -> str:
    return f"{x:.{digits}g}"


def _toml(x: float, digits: int = 6) -> str:
    """A TOML float with ``digits`` significant digits (``nan`` as TOML writes it)."""
    if not math.isfinite(x):
        return "nan" if math.isnan(x) else ("inf" if x > 0 else "-inf")
    return repr(float(f"{x:.{digits}g}"))


def render_snippet(ident: Identification, *, source: str | None = None) -> str:
    """A TOML snippet of the identified numbers to paste into a parameter file.

    Every number is explained in a comment.  With the input in N m (``J = 1 / b``) the
    snippet holds ``[plant] inertia`` and the ``[rig]`` keys ``stiffness_nm_per_rad``
    (``k = a0 J``), ``damping_nms_per_rad`` (``c = a1 J``; pendulum model only) and
    ``delay_s`` (``tau``, one dead time for all axes); the per-axis lists carry the shipped
    parameter set's values for the other two axes (edit them if you identified those too).
    With the input in volts only ``[rig] delay_s`` can be pasted (``b = g / J`` does not
    separate ``g`` from ``J``); the gain, damping and stiffness stay comments.  Keys the file
    does not set keep the paper's values.

    Parameters
    ----------
    ident : Identification
    source : str, optional
        The log's name, quoted in the header comment.

    Returns
    -------
    str
        TOML text that :func:`design.parameters.load_parameters` accepts.
    """
    from design.parameters import load_parameters

    axis = ident.axis if ident.axis in AXES else None
    unit = _UNIT_TEXT[ident.input_units]
    e = ident.estimates
    b, a1, a0, tau = (e[k] for k in _ESTIMATES[:4])
    fixed = ident.model == "double-integrator"
    no_k = ident.structure == "damped-integrator"

    def ci(est, fn=lambda v: v):
        lo, hi = sorted((fn(est.ci95[0]), fn(est.ci95[1])))
        return f"95 %: {_g(lo)} to {_g(hi)}"

    lines = [f"# hover-design identify: {axis or 'one'} axis"
             + (f" from {source}" if source else "")
             + f" ({ident.model} model, {ident.n_samples} samples at {_g(1.0 / ident.dt)} Hz)",
             "# model: theta'' = b u(t - tau) - a1 theta' - a0 theta + a, per unit inertia J:",
             f"#   b   = g/J = {_g(b.value)} rad/s^2 per {unit} ({ci(b)}): input gain",
             f"#   a1  = c/J = {_g(a1.value)} 1/s"
             + (" (fixed: double integrator)" if fixed else f" ({ci(a1)}): damping"),
             f"#   a0  = k/J = {_g(a0.value)} 1/s^2"
             + (" (fixed: double integrator)" if fixed
                else " (fixed: no restoring moment on yaw)" if no_k
                else f" ({ci(a0)}): stiffness"),
             f"#   tau = {_g(tau.value)} s ({ci(tau)}): dead time",
             f"# fit of the simulated angle: RMS residual {_g(ident.fit.rms_residual, 4)} rad, "
             f"R^2 {ident.fit.r2:.6f}"]
    torque = ident.input_units == "Nm" and b.value > 0
    if axis is None:
        lines.append("# (no axis named: nothing to paste)")
        return "\n".join(lines) + "\n"
    j = AXES.index(axis)
    paper = load_parameters()

    def entries(values, value, what):
        items = [_toml(v) for v in values]
        items[j] = _toml(value)
        others = ", ".join(a for a in AXES if a != axis)
        return f"[{', '.join(items)}]   # {axis}: {what}; {others}: the shipped values"

    if torque:
        J = 1.0 / b.value
        inv = (lambda v: 1.0 / v if v > 0 else float("inf"))
        what = f"J = 1/b (kg m^2, {ci(b, inv)})"
        lines += ["", "[plant]", f"inertia = {entries(paper.plant.inertia, J, what)}"]
    lines += ["", "[rig]"]
    if torque and not fixed:
        lines += [f"stiffness_nm_per_rad = "
                  f"{entries(paper.rig.stiffness_nm_per_rad, a0.value * J, 'k = a0 J (N m/rad)')}",
                  f"damping_nms_per_rad = "
                  f"{entries(paper.rig.damping_nms_per_rad, a1.value * J, 'c = a1 J (N m s/rad)')}"]
    elif torque:
        lines.append("# stiffness and damping: not estimated by the double-integrator model "
                     "(use --model pendulum)")
    else:
        from design.identify.into import _line, rig_keys

        lines.append(f"# the input is in {unit} of the {axis} axis' differential voltage: "
                     f"b = g/J does not separate g from J, so the per-axis [rig] numbers per "
                     f"unit inertia ({', '.join(a for a in AXES if a != axis)}: the shipped "
                     f"values; `--into FILE` merges them into a file)")
        lines += [_line(k, v) for k, v in rig_keys(ident, paper).items()]
        return "\n".join(lines) + "\n"
    lines.append(f"delay_s = {_toml(tau.value)}   # tau (s): one dead time for all three axes")
    return "\n".join(lines) + "\n"


def identification_json(ident: Identification, *, source: str | None = None) -> dict:
    """``{"axis", "model", "structure", "criterion", "horizon_s", "estimates": {name:
    {"value", "ci95"}}, "fit": {"rms_residual", "r2"}, "heldout": {"fit_fraction",
    "criterion", "horizon_s", "r2", "fit_pct", "rms_deg", "n_samples"} or null,
    "least_squares": {"b", "a1", "a0", "bias", "tau"}, "operating_point": {"input",
    "angle_rad"}, "angle_sign", "n_samples", "snippet"}`` (SI units: rad, s; input_gain per
    input unit; ``accel_bias`` of the absolute model, rad/s^2)."""
    return {"axis": ident.axis, "model": ident.model, "structure": ident.structure,
            "criterion": ident.criterion, "horizon_s": ident.horizon_s,
            "estimates": {k: ident.estimates[k].to_dict() for k in _ESTIMATES},
            "fit": {"rms_residual": ident.fit.rms_residual, "r2": ident.fit.r2},
            "heldout": ident.heldout.to_dict() if ident.heldout is not None else None,
            "least_squares": dict(ident.least_squares),
            "operating_point": {"input": ident.operating_point[0],
                                "angle_rad": ident.operating_point[1]},
            "angle_sign": ident.angle_sign,
            "n_samples": ident.n_samples,
            "snippet": render_snippet(ident, source=source)}


def render_identification(ident: Identification, *, fmt: str = "text",
                          source: str | None = None) -> str:
    """The identification as text (estimates, intervals, units, fit, snippet) or JSON."""
    if fmt == "json":
        return json.dumps(identification_json(ident, source=source), indent=2)
    if fmt != "text":
        raise ValueError(f"fmt: expected 'text' or 'json', got {fmt!r}")
    unit = _UNIT_TEXT[ident.input_units]
    head = (f"{ident.axis or 'axis'}: {ident.model} model, {ident.n_samples} samples at "
            f"{_g(1.0 / ident.dt)} Hz" + (f" from {source}" if source else ""))
    rows = [("quantity", "symbol", "value", "95 % interval", "unit")]
    for key in _ESTIMATES:
        est = ident.estimates[key]
        fixed = key in ("damping", "stiffness") and est.ci95 == (0.0, 0.0) \
            and est.value == 0.0
        rows.append((key, _SYMBOLS[key], _g(est.value),
                     "0 (fixed by the model)" if fixed
                     else f"[{_g(est.ci95[0])}, {_g(est.ci95[1])}]",
                     _UNITS[key].format(u=unit)))
    widths = [max(len(r[i]) for r in rows) for i in range(5)]
    table = ["  ".join(c.ljust(w) for c, w in zip(r, widths)).rstrip() for r in rows]
    u_op, y_op = ident.operating_point
    crit = ("output error of the open-loop simulation" if ident.criterion == "open-loop"
            else f"{_g(ident.horizon_s or 0.0, 3)} s-ahead prediction error (segments, each "
                 f"from its own fitted state)")
    ls = ident.least_squares
    lines = [head,
             "model: theta'' = b u(t - tau) - a1 theta' - a0 theta + a (absolute input and angle; "
             "the fit removes the operating point)"
             + (" (yaw: no restoring moment, a0 = 0)" if ident.structure == "damped-integrator"
                else ""),
             f"fit: {crit}, from the state-variable-filter least squares (b {_g(ls['b'], 4)}, "
             f"a1 {_g(ls['a1'], 4)}, a0 {_g(ls['a0'], 4)}, tau {_g(ls['tau'], 4)} s)",
             ""] + table + [
        "",
        f"fit ({'simulated angle' if ident.criterion == 'open-loop' else 'predictions'}): "
        f"RMS residual {_g(ident.fit.rms_residual, 4)} rad "
        f"({_g(math.degrees(ident.fit.rms_residual), 4)} deg), R^2 {ident.fit.r2:.6f}",
        f"operating point: input {_g(u_op)} {unit}, angle {_g(math.degrees(y_op))} deg, "
        f"bias of the deviations d {_g(ident.bias, 4)} rad/s^2 (trim input "
        f"{_g(ident.trim_input, 4)} {unit})",
        f"SVF lambda {_g(ident.filter_bandwidth, 4)} rad/s, "
        f"effective samples {ident.n_eff:.0f} of {ident.n_samples}"]
    h = ident.heldout
    if h is not None:
        what = ("open loop" if h.criterion == "open-loop"
                else f"{_g(h.horizon_s or 0.0, 3)} s ahead")
        figures = (f"R^2 {h.r2:.4f}, fit {h.fit_pct:.1f} % (NRMSE)" if math.isfinite(h.r2)
                   else "R^2 undefined (the angle is constant there)")
        lines.append(f"held out (fit on the first {h.fit_fraction:.0%}, predict the rest, "
                     f"{what}): {figures}, RMS {_g(h.rms_deg, 3)} deg over {h.n_samples} "
                     f"samples")
    if ident.input_units == "Nm" and ident.input_gain.value > 0:
        lines.append(f"inertia J = 1/b = {_g(1.0 / ident.input_gain.value)} kg m^2")
    lines += ["", "parameter-file snippet:", render_snippet(ident, source=source).rstrip()]
    return "\n".join(lines)


def plot_identification(ident: Identification, path) -> Path:
    """Write a figure of the measured and the fitted (simulated) angle, and the input.

    Parameters
    ----------
    ident : Identification
    path : str or os.PathLike
        Image file (its suffix picks the format, e.g. ``.png``).

    Returns
    -------
    Path
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    path = Path(os.fspath(path))
    fig, (ax1, ax2) = plt.subplots(2, 1, sharex=True, figsize=(8, 5.5),
                                   gridspec_kw={"height_ratios": [3, 1]})
    t = ident.t - ident.t[0]
    ax1.plot(t, np.degrees(ident.y), lw=1.0, label="measured")
    what = ("simulated" if ident.criterion == "open-loop"
            else f"{_g(ident.horizon_s or 0.0, 3)} s-ahead predictions")
    ax1.plot(t, np.degrees(ident.y_fit), lw=1.0, ls="--",
             label=f"fitted, {what} ({ident.structure}, R$^2$ = {ident.fit.r2:.4f})")
    ax1.set_ylabel(f"{ident.axis or 'angle'} (deg)")
    ax1.legend(loc="best")
    ax1.grid(True, alpha=0.3)
    ax2.step(t, ident.u, where="post", lw=1.0, color="C2")
    ax2.set_ylabel(f"input ({_UNIT_TEXT[ident.input_units]})")
    ax2.set_xlabel("time (s)")
    ax2.grid(True, alpha=0.3)
    b, tau = ident.input_gain.value, ident.dead_time_s.value
    per = _UNIT_TEXT[ident.input_units]
    ax1.set_title(f"b = {_g(b, 4)} rad/s$^2$ per {per}, a1 = {_g(ident.damping.value, 4)} 1/s, "
                  f"a0 = {_g(ident.stiffness.value, 4)} 1/s$^2$, tau = {_g(tau, 3)} s",
                  fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
