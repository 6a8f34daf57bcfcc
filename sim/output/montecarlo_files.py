"""The files and text of a Monte Carlo study: ``summary.json``, ``boxplots.png`` and the
terminal summary."""

from __future__ import annotations

import json
import math
import os
from pathlib import Path
from typing import Mapping

import numpy as np

__all__ = ["FIGURE_METRICS", "METRIC_LABELS", "summary_json", "summary_text", "write_results"]

#: Metrics drawn in the box plots and printed in the text summary (those present).
FIGURE_METRICS = ("rms_error_deg", "max_abs_error_deg", "overshoot_pct", "settling_time_s",
                  "max_abs_input_nm", "inertia_rel_error_final",
                  "peak_error_after_disturbance_deg", "recovery_time_s")

#: Title and y label (with its unit) of each box plot (definitions: :mod:`sim.output.evaluate`).
METRIC_LABELS = {
    "rms_error_deg": ("RMS tracking error e = y - y_m (tracking window)", "RMS e (deg)"),
    "max_abs_error_deg": ("largest tracking error |e| over the run", "max |e| (deg)"),
    "overshoot_pct": ("overshoot on the reference switch", "overshoot (%)"),
    "settling_time_s": ("2 % settling time after the switch", "settling time (s)"),
    "max_abs_input_nm": ("largest control torque |u|", "max |u| (N m)"),
    "inertia_rel_error_final": ("final inertia estimate error (I_hat - I) / I",
                                "relative error (1)"),
    "peak_error_after_disturbance_deg": ("peak |e| after the disturbance step",
                                         "peak |e| (deg)"),
    "recovery_time_s": ("recovery into the 0.2 deg band after the step", "recovery time (s)"),
}


def summary_json(summary: Mapping) -> str:
    """The ``summary.json`` text (non-finite floats as the strings of
    :data:`sim.output.results.NON_FINITE`)."""
    from sim.output.results import encode_metrics

    return json.dumps(encode_metrics(dict(summary)), indent=2, allow_nan=False) + "\n"


def write_results(result, out, *, figures: bool = True) -> tuple[Path, ...]:
    """Write ``summary.json`` (and ``boxplots.png``) of a
    :class:`~sim.studies.montecarlo.MonteCarloResult` into ``out``; returns the paths."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    path = out / "summary.json"
    tmp = out / ".summary.json.tmp"
    tmp.write_text(summary_json(result.summary))
    os.replace(tmp, path)
    paths = [path]
    if figures:
        fig = _boxplots(result)
        if fig is not None:
            from sim.output.figures import save_figure

            paths.append(save_figure(fig, out / "boxplots.png"))
    return tuple(paths)


def _boxplots(result):
    done = [m for m in result.metrics if m is not None]
    if not done:
        return None
    axes = ("pitch", "roll", "yaw")
    keys = [k for k in FIGURE_METRICS if any(k in m[a] for m in done for a in axes)]
    data = {k: [np.array([m[a].get(k, math.nan) for m in done]) for a in axes] for k in keys}
    keys = [k for k in keys if any(np.isfinite(v).any() for v in data[k])]
    if not keys:
        return None
    from matplotlib.figure import Figure  # lazy

    cols = 2
    rows = -(-len(keys) // cols)
    fig = Figure(figsize=(9.0, 1.0 + 2.6 * rows), layout="constrained")
    grid = fig.subplots(rows, cols, squeeze=False)
    for ax, k in zip(grid.ravel(), keys):
        vals = [v[np.isfinite(v)] for v in data[k]]
        ax.boxplot(vals, whis=(5, 95))
        ax.set_xticks([1, 2, 3], [f"{a}\n(n={v.size})" for a, v in zip(axes, vals)])
        title, ylabel = METRIC_LABELS.get(k, (k, k))
        ax.set_title(title, fontsize=10)
        ax.set_ylabel(ylabel)
        ax.grid(True, alpha=0.3)
    for ax in grid.ravel()[len(keys):]:
        ax.set_visible(False)
    s = result.summary
    fig.suptitle(f"Monte Carlo: {s['scenario']}, {s['n_runs']} runs (seed {s['seed']}), "
                 f"{s['completed']} completed; whiskers 5-95 %, finite values only")
    return fig


def _num(v) -> str:
    return "nan" if math.isnan(v) else ("inf" if math.isinf(v) else f"{v:.4g}")


def summary_text(summary: Mapping) -> str:
    """A few lines for the terminal: failures, the main metrics' percentiles, throughput."""
    s, f, th = summary, summary["failures"], summary["throughput"]
    lines = [f"{s['scenario']}: {s['n_runs']} runs (seed {s['seed']}, {s['plant']} plant, "
             f"{s['duration_s']:g} s, {s['engine']} engine): {s['completed']} completed, "
             f"{f['diverged_count']} diverged, {f['requirement_missed_count']} missed a "
             f"requirement (rms error <= {f['requirements']['max_rms_error_deg']:g} deg"
             f"{', settled' if f['requirements']['require_settled'] else ''})"]
    for d in f["diverged"][:5]:
        lines.append(f"  run {d['run']}: {d['message']}")
    if f["diverged_count"] > 5:
        lines.append(f"  ... {f['diverged_count'] - 5} more in summary.json")
    qs = [f"p{q:g}" for q in s["percentiles"]]
    lines.append(f"{'metric':<34}{'axis':<7}" + "".join(f"{q:>11}" for q in qs))
    for k in FIGURE_METRICS:
        for a in ("pitch", "roll", "yaw"):
            st = s["metrics"][a].get(k)
            if st is None or st["n"] == 0:
                continue
            lines.append(f"{k:<34}{a:<7}" + "".join(f"{_num(st[q]):>11}" for q in qs))
    lines.append(f"throughput: {s['n_runs']} runs in {th['wall_time_s']:.1f} s "
                 f"({th['runs_per_s']:.2f} runs/s), {th['where']}, {th['tasks']} tasks of "
                 f"<= {th['runs_per_task']} runs")
    return "\n".join(lines) + "\n"
