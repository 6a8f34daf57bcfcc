"""The paper's figures of one scenario result (Figs. 4-28), as PNG files.

:data:`FIGURES` is the catalogue, derived from the data (:func:`figure_catalogue`: each
scenario's controller module declares its figures, ``sim.controllers.<c>.FIGURES``, the
scenario record numbers them); :func:`scenario_figures` draws one result's figures with the
plot helpers of :mod:`sim.output.figures` (matplotlib loaded only when a plot is drawn).
"""

from __future__ import annotations

from pathlib import Path
from typing import Sequence

import numpy as np

from design.schema import AXES

__all__ = ["FIGURES", "figure_catalogue", "scenario_figures", "MAX_PLOT_POINTS", "VOLTAGE_BINS"]

_LABEL = {"pitch": "Pitch $\\phi$", "roll": "Roll $\\theta$", "yaw": "Yaw $\\psi$"}
_INERTIA = {"pitch": "$\\hat I_x$", "roll": "$\\hat I_y$", "yaw": "$\\hat I_z$"}
#: Largest number of points per plotted line (min/max envelope decimation keeps every extreme).
MAX_PLOT_POINTS = 4000

def figure_catalogue(params=None) -> dict[str, tuple[str, list]]:
    """``(catalogue, copies)``: scenario id -> (title, [(figure number or None, kind, axes)]),
    and the ids whose figures repeat a paper figure drawn by an earlier scenario ("As Fig.").

    Derived from the data: each scenario's controller module declares its figures
    (:func:`design.registry.figures`: by default ``sim.controllers.<c>.FIGURES``, kind and
    axes), the scenario record numbers them
    (``figures``: the paper's figure numbers, 0 = not in the paper).  Kinds: tracking, error,
    input, inertia, str_estimates, eps, dhat.
    """
    from design.parameters import load_parameters
    from design.registry import controller_entry, figures

    params = load_parameters() if params is None else params
    out, seen = {}, set()
    for name, rec in params.scenarios:
        kinds = figures(rec.controller)
        nums = list(rec.figures) + [0] * (len(kinds) - len(rec.figures))
        specs = [(n or None, kind, axes) for n, (kind, axes) in zip(nums, kinds)]
        title = controller_entry(rec.controller).title
        if rec.plant != "nonlinear":
            title += f", {rec.plant} plant"
        if rec.design:
            title += ", " + ", ".join(f"{k} = {v!r}" for k, v in rec.design)
        copy = any(n in seen for n, _, _ in specs if n)
        seen.update(n for n, _, _ in specs if n)
        out[name] = (title + (" (as the paper's figures)" if copy else ""), specs, copy)
    return {k: (v[0], v[1]) for k, v in out.items()}, {k for k, v in out.items() if v[2]}


_CATALOGUE, _AS_FIGURE = figure_catalogue()


def _default_plants() -> dict[str, str]:
    from design.parameters import load_parameters

    return {name: rec.plant for name, rec in load_parameters().scenarios}


#: The paper set's plant per scenario (the title of a run on another plant says so).
_DEFAULT_PLANT = _default_plants()
#: Scenario id -> (title, figure list) mirroring the paper's Figs. 4-28 (paper scenarios).
FIGURES: dict[str, tuple[str, list]] = _CATALOGUE
_KIND_TEXT = {"tracking": "reference u_c, model y_m and output y",
              "error": "tracking error", "input": "control input u",
              "inertia": "inertia estimate and true value",
              "str_estimates": "parameter estimates and true values",
              "eps": "estimation error (Eq. 62)", "dhat": "disturbance estimate and true d"}


def _plot_indices(n: int, arrays: Sequence[np.ndarray], max_points: int = MAX_PLOT_POINTS):
    """Sample indices that keep every bucket's min and max of every array (and the ends)."""
    if n <= max_points:
        return slice(None)
    n_buckets = max(1, max_points // (2 * max(1, len(arrays))))
    size = -(-n // n_buckets)
    m = n // size * size
    keep = [np.arange(0, n, size), np.array([n - 1])]
    for a in arrays:
        a = np.asarray(a, dtype=float)
        if a.ndim == 1:
            a = a[:, None]
        for col in a.T:
            body = col[:m].reshape(-1, size)
            base = np.arange(body.shape[0]) * size
            keep += [base + np.argmin(body, axis=1), base + np.argmax(body, axis=1)]
            if m < n:
                tail = col[m:]
                keep += [np.array([m + int(np.argmin(tail)), m + int(np.argmax(tail))])]
    return np.unique(np.concatenate(keep))


def _title(scenario: str, num, kind: str, axes, note: str = "", *, model: bool = True) -> str:
    ctrl = FIGURES.get(scenario, (scenario, None))[0] + note
    if num is None:
        fig = "Supplement (not in the paper)"
    else:
        fig = f"As Fig. {num}" if scenario in _AS_FIGURE else f"Fig. {num}"
    where = ", ".join(axes) if len(axes) < 3 else "pitch, roll, yaw"
    what = _KIND_TEXT[kind]
    if kind == "tracking" and not model:
        what = "reference u_c and output y"
    return f"{fig} — {ctrl}: {what} ({where})"


def _fname(num, kind: str, axes) -> str:
    tag = "all" if len(axes) == 3 else "_".join(axes)
    prefix = f"fig{num:02d}" if num is not None else "supp"
    return f"{prefix}_{tag}_{kind}.png"


def _plot_lines(path: Path, t, panels, *, title: str, ylabels, logy=None) -> Path:
    """PNG of free-form panels (:func:`sim.output.figures.plot_lines`): ``panels`` is a list of
    lists of ``(label, t, array, style_dict)``."""
    from sim.output import figures as F

    return F.plot_lines(path, t, panels=panels, title=title, ylabels=ylabels, logy=logy)


#: The estimate each figure kind draws (a scenario whose controller differs from the one its
#: figure list was written for skips the figures its controller has no estimate for).
_FIGURE_NEEDS = {"inertia": "inertia_hat", "str_estimates": "a1", "eps": "eps", "dhat": "d_hat"}


def scenario_figures(result, out_dir: Path, *, name: str | None = None) -> tuple[Path, ...]:
    """Draw the paper's figures of one scenario into ``out_dir`` (PNG); returns the paths.

    ``name`` selects the figure list of :data:`FIGURES` (default ``result.scenario``).  Each
    title carries the paper's figure number.  Long records are decimated for drawing with a
    min/max envelope per bucket, so no extreme is lost.

    Parameters
    ----------
    result : SimResult
        A :class:`sim.studies.scenarios.SimResult` (radians, N m inside).
    out_dir : Path
        Directory of the PNG files (created).
    name : str, optional
        Figure-list id (a :data:`FIGURES` key, e.g. a supplementary variant); default
        ``result.scenario``.

    Returns
    -------
    tuple of Path
        The written PNG files, in :data:`FIGURES` order.

    Notes
    -----
    Angles are drawn in degrees, torques in N m; panels top to bottom in the order pitch,
    roll, yaw.  The error figures show ``e = y - y_m`` (proportional scenario:
    ``e = y - u_c``), at the sampling instants only for the STR; the STR estimation error
    is the ``eps`` of Eq. 62.
    """
    from sim.output import figures as F

    name = name or result.scenario
    specs = FIGURES.get(name, FIGURES.get(result.scenario, (name, [])))[1]
    out_dir = Path(out_dir)
    t_full = np.asarray(result.t)
    ix = {j: i for i, j in enumerate(AXES)}
    sampled = float(result.dt_control) > float(result.dt_plant) * (1 + 1e-9)
    mask = np.asarray(result.sample_mask, dtype=bool)
    est = result.estimates
    true = result.true_values
    default_plant = _DEFAULT_PLANT.get(result.scenario, result.plant)
    note = f" [{result.plant} plant]" if result.plant != default_plant else ""
    # a loop without a reference model (y_m = u_c: proportional, LQR) draws no model line
    show_model = not np.array_equal(np.asarray(result.y_m), np.asarray(result.u_c))
    paths = []
    for num, kind, axes in specs:
        need = _FIGURE_NEEDS.get(kind)
        if need is not None and need not in est:
            continue        # the scenario's controller was swapped: it has no such estimate
        cols = [ix[a] for a in axes]
        labels = [_LABEL[a] for a in axes]
        path = out_dir / _fname(num, kind, axes)
        title = _title(name, num, kind, axes, note, model=show_model)
        if kind == "tracking":
            y, uc, ym = (np.asarray(a)[:, cols] for a in (result.y, result.u_c, result.y_m))
            sel = _plot_indices(t_full.size, [y, uc, ym])
            paths.append(F.plot_tracking(path, t_full[sel], u_c=uc[sel], y=y[sel],
                                         y_m=ym[sel] if show_model else None, title=title,
                                         axis_labels=labels))
        elif kind == "error":
            if sampled:   # the STR error is defined at the sampling instants only
                tt, e = t_full[mask], np.asarray(result.e)[mask][:, cols]
            else:
                tt, e = t_full, np.asarray(result.e)[:, cols]
            sel = _plot_indices(tt.size, [e])
            lab = "$e = y - y_m$" if show_model else "$e = y - u_c$"
            paths.append(F.plot_error(path, tt[sel], e=e[sel], title=title, axis_labels=labels,
                                      label=lab))
        elif kind == "input":
            u = np.asarray(result.u)[:, cols]
            sel = _plot_indices(t_full.size, [u])
            paths.append(F.plot_input(path, t_full[sel], u=u[sel], title=title,
                                      axis_labels=labels))
        elif kind == "inertia":
            ih = np.asarray(est["inertia_hat"])
            sel = _plot_indices(t_full.size, [ih[:, cols]])
            series = {_INERTIA[a]: ih[sel, ix[a]] for a in axes}
            tv = {_INERTIA[a]: float(true["inertia_hat"][ix[a]]) for a in axes
                  if "inertia_hat" in true}
            paths.append(F.plot_estimates(path, t_full[sel], estimates=series, true_values=tv,
                                          title=title,
                                          ylabels=[f"{_INERTIA[a]} (kg m$^2$)" for a in axes]))
        elif kind == "str_estimates":
            # A(q) = q^2 + a1 q + a2 (dimensionless) and B(q) = b0 q + b1 (rad per N m, the
            # pulse transfer function from the torque to the angle): one panel each per axis
            tt = t_full[mask] if sampled else t_full
            series, tv, groups, ylabels = {}, {}, [], []
            for a in axes:
                for keys, unit in ((("a1", "a2"), "(1)"), (("b0", "b1"), "(rad/(N m))")):
                    g = []
                    for k in keys:
                        lab = f"$\\hat {k[0]}_{k[1]}$, {a}"
                        arr = np.asarray(est[k])[:, ix[a]]
                        series[lab] = arr[mask] if sampled else arr
                        if k in true:
                            tv[lab] = float(true[k][ix[a]])
                        g.append(lab)
                    groups.append(g)
                    ylabels.append(f"{_LABEL[a]}: {keys[0][0]}$_i$ {unit}")
            paths.append(F.plot_estimates(path, tt, estimates=series, true_values=tv,
                                          title=title, groups=groups, ylabels=ylabels))
        elif kind == "eps":
            eps = np.asarray(est["eps"])[:, cols[0]]
            tt, ee = (t_full[mask], eps[mask]) if sampled else (t_full, eps)
            nz = np.abs(ee) > 0   # exact zeros (e.g. the first sample) cannot be drawn on a log axis
            panels = [[("$\\epsilon$ (rad)", tt, ee, {"color": "tab:red", "marker": ".", "ms": 3,
                                                       "lw": 0.8})],
                      [("$|\\epsilon|$ (rad, zeros omitted)", tt[nz], np.abs(ee[nz]),
                        {"color": "tab:purple", "marker": ".", "ms": 3, "lw": 0.8})]]
            paths.append(_plot_lines(path, tt, panels, title=title,
                                     ylabels=[f"{labels[0]} $\\epsilon$ (rad)",
                                              "$|\\epsilon|$ (rad, log scale)"],
                                     logy=[False, True]))
        elif kind == "dhat":
            dh = np.asarray(est["d_hat"])[:, cols]
            d = np.asarray(result.d)[:, cols]
            sel = _plot_indices(t_full.size, [dh, d])
            ts_ = t_full[sel]
            panels = [[("$\\hat d$ (estimate)", ts_, dh[sel, k], {"color": "tab:blue", "lw": 1.4}),
                       ("$d$ (true)", ts_, d[sel, k], {"color": "tab:blue", "ls": "--",
                                                      "lw": 1.1, "drawstyle": "steps-post"})]
                      for k in range(len(cols))]
            paths.append(_plot_lines(path, t_full[sel], panels, title=title,
                                     ylabels=[f"{lab} (N m)" for lab in labels]))
        else:  # pragma: no cover - table error
            raise RuntimeError(f"unknown figure kind {kind!r}")
    volts = getattr(result, "voltages", None)
    if volts is not None:   # the rig: the four motor voltages against the amplifier limits
        paths.append(_voltage_figure(out_dir / "rig_voltages.png", t_full, np.asarray(volts),
                                     result.voltage_limits, title=f"{name}: motor voltages "
                                     f"(amplifier output){note}"))
    return tuple(paths)


#: Time bins of the rig voltage figure: beyond this many samples each motor is drawn as the
#: envelope (min to max) and the mean of each bin.
VOLTAGE_BINS = 600


def _bins(t, v, n_bins: int):
    """``(t_mid, lo, mean, hi)`` per bin of ``n_bins`` equal-count bins of a 1-D signal."""
    n = t.size
    edges = np.linspace(0, n, n_bins + 1).astype(int)
    starts = edges[:-1]
    lo = np.minimum.reduceat(v, starts)
    hi = np.maximum.reduceat(v, starts)
    mean = np.add.reduceat(v, starts) / np.diff(edges)
    t_mid = 0.5 * (t[starts] + t[edges[1:] - 1])
    return t_mid, lo, mean, hi


def _voltage_figure(path: Path, t, volts, limits, *, title: str) -> Path:
    """One panel per motor (front, back, right, left) of the applied voltage against the
    amplifier limits.

    Over minutes of data a chattering voltage would fill its panel; beyond
    :data:`VOLTAGE_BINS` samples each panel shows the envelope (min to max of each time bin,
    shaded) and the bin mean (line), so the level and the spread stay readable."""
    from matplotlib.figure import Figure

    from sim.output.figures import save_figure

    lo_v, hi_v = limits
    t = np.asarray(t, dtype=float)
    volts = np.asarray(volts, dtype=float)
    names = ("front $V_F$", "back $V_B$", "right $V_R$", "left $V_L$")
    colors = ("tab:blue", "tab:orange", "tab:green", "tab:red")
    fig = Figure(figsize=(8.0, 1.2 + 1.7 * len(names)), layout="constrained")
    axes = fig.subplots(len(names), 1, sharex=True, squeeze=False)[:, 0]
    binned = t.size > 2 * VOLTAGE_BINS
    for k, (ax, name, col) in enumerate(zip(axes, names, colors)):
        if binned:
            tm, lo, mean, hi = _bins(t, volts[:, k], VOLTAGE_BINS)
            ax.fill_between(tm, lo, hi, color=col, alpha=0.3, lw=0,
                            label="min to max per %.3g s" % ((t[-1] - t[0]) / VOLTAGE_BINS))
            ax.plot(tm, mean, color=col, lw=1.0, label="mean")
        else:
            ax.plot(t, volts[:, k], color=col, lw=0.9, drawstyle="steps-post", label="voltage")
        for v in (lo_v, hi_v):
            ax.axhline(v, color="0.4", ls=":", lw=1.0)
        ax.set_ylabel(f"{name} (V)")
        ax.set_ylim(lo_v - 0.05 * (hi_v - lo_v), hi_v + 0.05 * (hi_v - lo_v))
        ax.grid(True, alpha=0.4)
        ax.set_xlim(t[0], t[-1])
    axes[0].legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize="small",
                   frameon=False, title=f"limits {lo_v:g} / {hi_v:g} V (dotted)",
                   title_fontsize="small")
    axes[-1].set_xlabel("Time (s)")
    fig.suptitle(title)
    return save_figure(fig, path)
