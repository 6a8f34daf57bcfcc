"""What ``hover-sim validate`` prints and draws (:mod:`sim.studies.validate`'s results)."""

from __future__ import annotations

import math
from pathlib import Path

__all__ = ["validation_json", "render_validation", "plot_validation"]


def _num(x):
    if x is None:
        return None
    x = float(x)
    return x if math.isfinite(x) else ("nan" if math.isnan(x) else ("inf" if x > 0 else "-inf"))


def validation_json(v) -> dict:
    """``{"schema_version": 1, "log", "config", "dt_s", "duration_s", "plant_dt_s", "axes":
    {axis: {"r2", "fit_pct", "rms_deg", "n"[, "horizon_s", "r2_horizon", "fit_pct_horizon",
    "rms_deg_horizon", "horizon_starts", "start_stride"]}}}`` (non-finite numbers as strings)."""
    return {"schema_version": 1, "log": v.source, "config": v.config, "dt_s": v.dt,
            "duration_s": v.duration_s, "plant_dt_s": v.plant_dt_s,
            "axes": {a: {k: (_num(x) if not isinstance(x, int) else x)
                         for k, x in r.to_dict().items()} for a, r in v.axes.items()}}


def render_validation(v, *, fmt: str = "text") -> str:
    """Text (one block per axis) or JSON (:func:`validation_json`) of a
    :class:`sim.studies.validate.Validation`."""
    if fmt == "json":
        import json

        return json.dumps(validation_json(v), indent=2, allow_nan=False) + "\n"
    lines = [f"validation of {v.source} against {v.config}: {v.duration_s:g} s at "
             f"{1.0 / v.dt:g} Hz, replayed with plant step {v.plant_dt_s * 1e3:g} ms"]
    for a, r in v.axes.items():
        lines.append(f"  {a:<5} open-loop replay: R^2 {r.r2:.4f}, fit {r.fit_pct:.2f} %, "
                     f"RMS error {r.rms_deg:.3g} deg")
        if r.horizon_s is not None:
            every = ("every sample" if r.start_stride == 1 else
                     f"every {r.start_stride} samples")
            lines.append(f"        {r.horizon_s:g} s ahead ({r.horizon_starts} starts, {every}):"
                         f" R^2 {r.r2_horizon:.4f}, fit {r.fit_pct_horizon:.2f} %, RMS error "
                         f"{r.rms_deg_horizon:.3g} deg")
    return "\n".join(lines) + "\n"


def plot_validation(v, path) -> Path:
    """Measured against replayed angle and the residual per axis (two rows each), in
    degrees over the log's time; long logs are drawn as min/max envelopes per pixel column."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    path = Path(path)
    axes = list(v.axes.values())
    fig, grid = plt.subplots(2 * len(axes), 1, figsize=(13, 3.2 * len(axes) + 0.6),
                             sharex=True, squeeze=False,
                             gridspec_kw={"height_ratios": [2, 1] * len(axes)})
    t = v.t - v.t[0]
    for j, r in enumerate(axes):
        top, bottom = grid[2 * j, 0], grid[2 * j + 1, 0]
        deg = 180.0 / math.pi
        if r.horizon_predicted is not None:
            _envelope(top, r.horizon_t - v.t[0], r.horizon_predicted * deg, color="tab:blue",
                      label=f"{r.horizon_s:g} s ahead", lw=0.6, alpha=0.6)
        _envelope(top, t, r.replayed * deg, color="tab:orange", label="replayed", lw=0.8)
        _envelope(top, t, r.measured * deg, color="0.15", label="measured", lw=0.6)
        title = f"{r.axis}: R^2 {r.r2:.3f}, fit {r.fit_pct:.1f} %, RMS {r.rms_deg:.3g} deg"
        if r.horizon_s is not None:
            title += f"; {r.horizon_s:g} s ahead R^2 {r.r2_horizon:.3f}"
        top.set_title(title, fontsize=10)
        top.set_ylabel("angle (deg)")
        top.legend(loc="upper right", fontsize=8, ncol=3)
        top.grid(alpha=0.3)
        _envelope(bottom, t, (r.measured - r.replayed) * deg, color="tab:red", lw=0.6)
        bottom.axhline(0.0, color="0.5", lw=0.5)
        bottom.set_ylabel("residual (deg)")
        bottom.grid(alpha=0.3)
    grid[-1, 0].set_xlabel("time (s)")
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _envelope(ax, t, y, *, columns: int = 3000, **kw):
    """``y`` over ``t``; beyond ``columns`` points, the min/max per column (readable over
    minutes of data)."""
    n = y.size
    if n <= 2 * columns:
        ax.plot(t, y, **kw)
        return
    k = n // columns
    m = k * columns
    lo = y[:m].reshape(columns, k).min(axis=1)
    hi = y[:m].reshape(columns, k).max(axis=1)
    tc = t[:m].reshape(columns, k).mean(axis=1)
    label = kw.pop("label", None)
    ax.fill_between(tc, lo, hi, color=kw.get("color"), alpha=kw.get("alpha", 0.6), lw=0,
                    label=label)
