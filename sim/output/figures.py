"""Plot helpers for the Section V figures (Fig. 4-28 of the paper): into your Axes or a PNG.

Every helper draws one panel per axis (top to bottom, shared time range), with grid, legend
and units, and returns the matplotlib ``Figure``:

* ``plot_tracking(t, u_c=..., y=..., ax=ax)`` draws into ``ax`` (one ``Axes`` per panel: an
  ``Axes`` or a sequence / array of them) and returns its figure; nothing is saved and the
  figure is not otherwise touched (the title goes on the top panel);
* ``plot_tracking(t, u_c=..., y=...)`` without ``ax`` makes a new figure (not saved);
* ``plot_tracking(path, t, u_c=..., y=...)`` (the original form, kept) draws a new figure and
  writes it as a PNG with :func:`save_figure`, returning the path.

Matplotlib is imported lazily inside each function and used through the object-oriented API
(``matplotlib.figure.Figure`` rendered by the Agg canvas): no pyplot state, no GUI backend, safe
in tests and headless runs.  Angles are passed in radians and drawn in degrees (the paper's
units); torques in N m.

Signal arrays are ``(n,)`` for one panel or ``(n, k)`` for ``k`` panels, with
``len(axis_labels) == k``; a title carries the paper's figure number, e.g.
``'Fig. 16 — MRAC full state: pitch and yaw'``.
"""

from __future__ import annotations

import math
import os
from pathlib import Path
from typing import Mapping, Sequence

import numpy as np

__all__ = ["plot_tracking", "plot_error", "plot_input", "plot_estimates", "plot_lines",
           "save_figure"]

_DPI = 120
_PANEL_HEIGHT = 2.4
_WIDTH = 8.0
_DEFAULT_LABELS = ("Pitch", "Roll", "Yaw")


# --------------------------------------------------------------------------------------------
# figure, axes, PNG
# --------------------------------------------------------------------------------------------

def save_figure(fig, path) -> Path:
    """Write ``fig`` as a PNG (parent directories created); the PNG wrapper of every helper.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The figure (e.g. returned by a plot helper).
    path : str or os.PathLike
        Output file, ending in ``.png``.

    Returns
    -------
    Path
        The written file.

    Raises
    ------
    TypeError
        When ``path`` is not a str or path-like object, or ``fig`` has no ``savefig``.
    ValueError
        When ``path`` does not end in ``.png``.
    """
    if not isinstance(path, (str, os.PathLike)):
        raise TypeError(f"path: expected a str or os.PathLike, got {type(path).__name__}")
    if not callable(getattr(fig, "savefig", None)):
        raise TypeError(f"fig: expected a matplotlib Figure, got {type(fig).__name__}")
    p = Path(os.fspath(path))
    if p.suffix.lower() != ".png":
        raise ValueError(f"path: expected a .png file name, got {str(p)!r}")
    p.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(p, dpi=_DPI)
    return p


def _call_form(fn: str, args: tuple):
    """``(path or None, t)`` from the positional arguments ``(t,)`` or ``(path, t)``."""
    if len(args) == 1:
        return None, args[0]
    if len(args) == 2:
        path, t = args
        if not isinstance(path, (str, os.PathLike)):
            raise TypeError(f"path: expected a str or os.PathLike as first of two positional "
                            f"arguments ({fn}(path, t, ...)), got {type(path).__name__}")
        return path, t
    raise TypeError(f"{fn}: expected positional arguments (t) or (path, t), got {len(args)}")


def _root(fig):
    from matplotlib.figure import SubFigure  # lazy

    return fig.figure if isinstance(fig, SubFigure) else fig   # .figure: the root figure


def _target_axes(ax, n_panels: int, path):
    """``(figure, axes, user_axes)``: the given Axes (checked), or a new figure's."""
    if ax is None:
        from matplotlib.figure import Figure  # lazy: `import sim` never loads matplotlib

        fig = Figure(figsize=(_WIDTH, 1.2 + _PANEL_HEIGHT * n_panels), layout="constrained")
        axes = fig.subplots(n_panels, 1, sharex=True, squeeze=False)[:, 0]
        return fig, list(axes), False
    if path is not None:
        raise ValueError("ax: give either path (write a new PNG) or ax (draw into your Axes, "
                         "nothing saved), not both")
    from matplotlib.axes import Axes  # lazy

    axes = [ax] if isinstance(ax, Axes) else list(np.ravel(np.asarray(ax, dtype=object))) \
        if isinstance(ax, (Sequence, np.ndarray)) and not isinstance(ax, str) else None
    if axes is None or not all(isinstance(a, Axes) for a in axes):
        raise TypeError(f"ax: expected a matplotlib Axes or a sequence of Axes, got "
                        f"{type(ax).__name__}")
    if len(axes) != n_panels:
        raise ValueError(f"ax: expected {n_panels} Axes (one per panel), got {len(axes)}")
    roots = {id(_root(a.figure)) for a in axes}
    if len(roots) != 1:
        raise ValueError("ax: every Axes must belong to the same figure")
    return _root(axes[0].figure), axes, True


def _time(t) -> np.ndarray:
    tt = np.asarray(t, dtype=float)
    if tt.ndim != 1 or tt.size < 2:
        raise ValueError(f"t: expected a 1-D array of at least 2 times, got shape {tt.shape}")
    return tt


def _panels(name: str, y, n: int, k: int | None) -> np.ndarray:
    """``y`` as (n, k) float array; k inferred when None."""
    if y is None:
        return None
    a = np.asarray(y, dtype=float)
    if a.ndim == 1:
        a = a[:, None]
    if a.ndim != 2 or a.shape[0] != n or (k is not None and a.shape[1] != k):
        want = f"({n},)" + (f" or ({n}, {k})" if k is not None else " or (n, k)")
        raise ValueError(f"{name}: expected shape {want}, got {np.shape(y)}")
    return a


def _labels(axis_labels, k: int) -> tuple[str, ...]:
    if axis_labels is None:
        if k == len(_DEFAULT_LABELS):
            return _DEFAULT_LABELS
        raise ValueError(f"axis_labels: required for {k} panel(s) (default only for the three "
                         f"axes pitch, roll, yaw)")
    if isinstance(axis_labels, str):
        axis_labels = (axis_labels,)
    labels = tuple(axis_labels)
    if len(labels) != k:
        raise ValueError(f"axis_labels: expected {k} labels (one per panel), got {len(labels)}")
    return labels


def _check_title(title):
    if title is not None and not isinstance(title, str):
        raise TypeError(f"title: expected str, got {type(title).__name__}")


def _finish(fig, axes, t, title, ylabels, user_axes: bool, path):
    for ax, ylabel in zip(axes, ylabels):
        ax.set_ylabel(ylabel)
        ax.grid(True, alpha=0.4)
        entries = len(ax.get_legend_handles_labels()[1])
        if entries > 4:   # a crowded legend goes beside the panel, not over the data
            ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize="small",
                      borderaxespad=0.0, frameon=False)
        elif entries:
            ax.legend(loc="best", fontsize="small")
        ax.set_xlim(t[0], t[-1])
    axes[-1].set_xlabel("Time (s)")
    if title:
        import textwrap

        # long titles (supplementary runs, plant notes) wrap instead of running off the page
        title = "\n".join(textwrap.wrap(title, width=95)) or title
        if user_axes:
            axes[0].set_title(title)
        else:
            fig.suptitle(title)
    return save_figure(fig, path) if path is not None else fig


# --------------------------------------------------------------------------------------------
# helpers
# --------------------------------------------------------------------------------------------

def plot_tracking(*args, u_c, y, y_m=None, title: str | None = None,
                  axis_labels: Sequence[str] | None = None, degrees: bool = True, ax=None):
    """Reference command ``u_c``, output ``y`` and (optionally) model output ``y_m`` per axis.

    One panel per axis (Fig. 4-6, 13, 16, 20, 24).

    Parameters
    ----------
    t : array_like (n,)
        Times (s), the only positional argument; or ``(path, t)``: the original form, which
        draws a new figure and writes it as the PNG ``path`` (parent directories created).
    u_c, y : array_like (n,) or (n, k)
        Command and output per axis, in radians (``k`` panels).
    y_m : array_like (n,) or (n, k), optional
        Reference-model output, in radians; not drawn when None.
    title : str, optional
        Figure title, with the paper's figure number (on the top panel when ``ax`` is given).
    axis_labels : sequence of str, optional
        One label per panel (default for three panels: Pitch, Roll, Yaw).
    degrees : bool
        Draw in degrees (default) or, with ``degrees=False``, in radians.
    ax : matplotlib Axes or sequence of Axes, optional
        Draw into these (one per panel) and save nothing.

    Returns
    -------
    matplotlib.figure.Figure or Path
        The figure drawn into (the root figure of ``ax``, or a new one); the written PNG's
        path in the ``(path, t)`` form.

    Raises
    ------
    TypeError
        When ``title`` is not a str, ``ax`` is not an Axes or a sequence of Axes, or the
        positional arguments are neither ``(t)`` nor ``(path, t)``.
    ValueError
        When ``t`` is not a 1-D array of at least 2 times, a signal has the wrong shape, the
        number of ``axis_labels`` or of ``ax`` is not the number of panels, both ``path`` and
        ``ax`` are given, or ``path`` is not a ``.png`` file name.

    Notes
    -----
    Inputs in radians, drawn in degrees unless ``degrees=False``.
    """
    path, t = _call_form("plot_tracking", args)
    _check_title(title)
    tt = _time(t)
    Y = _panels("y", y, tt.size, None)
    k = Y.shape[1]
    U = _panels("u_c", u_c, tt.size, k)
    Ym = _panels("y_m", y_m, tt.size, k)
    labels = _labels(axis_labels, k)
    scale = 180.0 / math.pi if degrees else 1.0
    unit = "deg" if degrees else "rad"
    fig, axes, user = _target_axes(ax, k, path)
    for j, a in enumerate(axes):
        a.plot(tt, scale * U[:, j], color="0.35", ls="--", lw=1.2, label="$u_c$ (command)")
        if Ym is not None:
            a.plot(tt, scale * Ym[:, j], color="tab:orange", lw=1.4, label="$y_m$ (model)")
        a.plot(tt, scale * Y[:, j], color="tab:blue", lw=1.2, label="$y$ (output)")
    return _finish(fig, axes, tt, title, [f"{lab} ({unit})" for lab in labels], user, path)


def plot_error(*args, e, title: str | None = None, axis_labels: Sequence[str] | None = None,
               degrees: bool = True, label: str = "$e = y - y_m$", ax=None):
    """Tracking error per axis (Fig. 7-9, 17, 21, 25).  Radians in, degrees drawn.

    Parameters
    ----------
    t : array_like (n,)
        Times (s), the only positional argument; or ``(path, t)`` to write a PNG.
    e : array_like (n,) or (n, k)
        Error per axis, in radians (``k`` panels).
    title : str, optional
        Figure title, with the paper's figure number.
    axis_labels : sequence of str, optional
        One label per panel (default for three panels: Pitch, Roll, Yaw).
    degrees : bool
        Draw in degrees (default) or in radians.
    label : str
        Legend label of the error line (default ``'$e = y - y_m$'``).
    ax : matplotlib Axes or sequence of Axes, optional
        Draw into these (one per panel) and save nothing.

    Returns
    -------
    matplotlib.figure.Figure or Path
        The figure drawn into; the written PNG's path in the ``(path, t)`` form.

    Raises
    ------
    TypeError
        When ``title`` is not a str, ``ax`` is not an Axes or a sequence of Axes, or the
        positional arguments are neither ``(t)`` nor ``(path, t)``.
    ValueError
        When ``t`` is not a 1-D array of at least 2 times, a signal has the wrong shape, the
        number of ``axis_labels`` or of ``ax`` is not the number of panels, both ``path`` and
        ``ax`` are given, or ``path`` is not a ``.png`` file name.

    Notes
    -----
    Sign convention ``e = y - y_m`` (output minus reference-model output).
    """
    path, t = _call_form("plot_error", args)
    _check_title(title)
    tt = _time(t)
    E = _panels("e", e, tt.size, None)
    k = E.shape[1]
    labels = _labels(axis_labels, k)
    scale = 180.0 / math.pi if degrees else 1.0
    unit = "deg" if degrees else "rad"
    fig, axes, user = _target_axes(ax, k, path)
    for j, a in enumerate(axes):
        a.axhline(0.0, color="0.5", lw=0.8)
        a.plot(tt, scale * E[:, j], color="tab:red", lw=1.2, label=label)
    return _finish(fig, axes, tt, title, [f"{lab} error ({unit})" for lab in labels], user,
                   path)


def plot_input(*args, u, title: str | None = None, axis_labels: Sequence[str] | None = None,
               steps: bool = True, label: str = "$u$", ax=None):
    """Control torque per axis in N m (Fig. 10-12, 18, 22, 27).

    Drawn as a zero-order hold (``steps-post``: ``u[i]`` holds on ``[t_i, t_{i+1})``) unless
    ``steps=False``.

    Parameters
    ----------
    t : array_like (n,)
        Times (s), the only positional argument; or ``(path, t)`` to write a PNG.
    u : array_like (n,) or (n, k)
        Torque per axis (N m, ``k`` panels).
    title : str, optional
        Figure title, with the paper's figure number.
    axis_labels : sequence of str, optional
        One label per panel (default for three panels: Pitch, Roll, Yaw).
    steps : bool
        Draw as a zero-order hold (default) or as a polyline.
    label : str
        Legend label (default ``'$u$'``).
    ax : matplotlib Axes or sequence of Axes, optional
        Draw into these (one per panel) and save nothing.

    Returns
    -------
    matplotlib.figure.Figure or Path
        The figure drawn into; the written PNG's path in the ``(path, t)`` form.

    Raises
    ------
    TypeError
        When ``title`` is not a str, ``ax`` is not an Axes or a sequence of Axes, or the
        positional arguments are neither ``(t)`` nor ``(path, t)``.
    ValueError
        When ``t`` is not a 1-D array of at least 2 times, a signal has the wrong shape, the
        number of ``axis_labels`` or of ``ax`` is not the number of panels, both ``path`` and
        ``ax`` are given, or ``path`` is not a ``.png`` file name.
    """
    path, t = _call_form("plot_input", args)
    _check_title(title)
    tt = _time(t)
    U = _panels("u", u, tt.size, None)
    k = U.shape[1]
    labels = _labels(axis_labels, k)
    fig, axes, user = _target_axes(ax, k, path)
    for j, a in enumerate(axes):
        a.plot(tt, U[:, j], color="tab:green", lw=1.2, label=label,
               drawstyle="steps-post" if steps else "default")
    return _finish(fig, axes, tt, title, [f"{lab} torque (N m)" for lab in labels], user, path)


def plot_estimates(*args, estimates: Mapping[str, object], true_values: Mapping[str, float],
                   title: str | None = None, groups: Sequence[Sequence[str]] | None = None,
                   ylabels: Sequence[str] | None = None, ax=None):
    """Parameter estimates (solid) against their true values (dashed, same colour).

    Fig. 14, 19, 23, 26, 28.

    Parameters
    ----------
    t : array_like (n,)
        Times (s), the only positional argument; or ``(path, t)`` to write a PNG.
    estimates : dict label -> array (n,)
        Estimated signals, e.g. ``{'$\\hat I_x$': I_hat_pitch, '$\\hat I_z$': I_hat_yaw}``.
    true_values : dict label -> float
        True value for some labels (a subset of ``estimates``), drawn as a horizontal line.
    title : str, optional
        Figure title, with the paper's figure number.
    groups : sequence of label sequences, optional
        Labels sharing a panel, top to bottom (default: one panel per estimate).
    ylabels : sequence of str, optional
        One y-axis label (with unit) per panel (default: the labels of the panel).
    ax : matplotlib Axes or sequence of Axes, optional
        Draw into these (one per panel) and save nothing.

    Returns
    -------
    matplotlib.figure.Figure or Path
        The figure drawn into; the written PNG's path in the ``(path, t)`` form.

    Raises
    ------
    TypeError
        When ``estimates`` is not a non-empty mapping, ``true_values`` is not a mapping,
        ``title`` is not a str, ``ax`` is not an Axes or a sequence of Axes, or the positional
        arguments are neither ``(t)`` nor ``(path, t)``.
    ValueError
        When ``t`` is not a 1-D array of at least 2 times, an estimate does not have the shape
        of ``t``, a label of ``true_values`` or ``groups`` is not a label of ``estimates``, the
        number of ``ylabels`` or of ``ax`` is not the number of panels, both ``path`` and
        ``ax`` are given, or ``path`` is not a ``.png`` file name.

    Notes
    -----
    Values are drawn as given (no unit conversion), e.g. inertias in kg m^2.
    """
    path, t = _call_form("plot_estimates", args)
    _check_title(title)
    tt = _time(t)
    if not isinstance(estimates, Mapping) or not estimates:
        raise TypeError("estimates: expected a non-empty dict label -> array")
    if not isinstance(true_values, Mapping):
        raise TypeError("true_values: expected a dict label -> float")
    series = {}
    for lab, arr in estimates.items():
        a = np.asarray(arr, dtype=float)
        if a.shape != tt.shape:
            raise ValueError(f"estimates: {lab!r} must have shape {tt.shape}, got {a.shape}")
        series[lab] = a
    for lab in true_values:
        if lab not in series:
            raise ValueError(f"true_values: {lab!r} is not a label of estimates")
    if groups is None:
        groups = [[lab] for lab in series]
    else:
        groups = [list(g) for g in groups]
        for g in groups:
            for lab in g:
                if lab not in series:
                    raise ValueError(f"groups: {lab!r} is not a label of estimates")
    if ylabels is not None and len(ylabels) != len(groups):
        raise ValueError(f"ylabels: expected {len(groups)} labels, got {len(ylabels)}")
    fig, axes, user = _target_axes(ax, len(groups), path)
    from matplotlib import rcParams  # lazy

    colors = rcParams["axes.prop_cycle"].by_key()["color"]
    for a, g in zip(axes, groups):
        for c, lab in enumerate(g):
            col = colors[c % len(colors)]
            a.plot(tt, series[lab], color=col, lw=1.4, label=f"{lab} (estimate)")
            if lab in true_values:
                a.axhline(float(true_values[lab]), color=col, ls="--", lw=1.1,
                          label=f"true {_true_label(lab)} = {float(true_values[lab]):.4g}")
    names = ylabels if ylabels is not None else [", ".join(g) for g in groups]
    return _finish(fig, axes, tt, title, names, user, path)


def _true_label(label: str) -> str:
    """The true quantity of an estimate's label: ``'$\\hat I_x$'`` -> ``'$I_x$'`` (so that a
    legend reads "true I_x", not "Î_x true")."""
    import re

    return re.sub(r"\\hat\s*(\{[^}]*\}|\\?[A-Za-z]+)", lambda m: m.group(1).strip("{}"),
                  str(label))


def plot_lines(*args, panels: Sequence[Sequence[tuple]], ylabels: Sequence[str],
               title: str | None = None, logy: Sequence[bool] | None = None, ax=None):
    """Free-form panels of lines (the estimation-error and disturbance figures, Fig. 15, 26).

    Parameters
    ----------
    t : array_like (n,)
        Time range of the panels (s; the x limits), the only positional argument; or
        ``(path, t)`` to write a PNG.
    panels : sequence of sequences of (label, t, values, style)
        Per panel, top to bottom, its lines: legend label, times, values and a dict of
        matplotlib line properties (e.g. ``{'color': 'tab:red', 'ls': '--'}``).
    ylabels : sequence of str
        One y-axis label per panel.
    title : str, optional
        Figure title.
    logy : sequence of bool, optional
        Per panel, whether its y axis is logarithmic (default all linear).
    ax : matplotlib Axes or sequence of Axes, optional
        Draw into these (one per panel) and save nothing.

    Returns
    -------
    matplotlib.figure.Figure or Path
        The figure drawn into; the written PNG's path in the ``(path, t)`` form.

    Raises
    ------
    TypeError
        When ``title`` is not a str, ``ax`` is not an Axes or a sequence of Axes, a line is
        not a ``(label, t, values, style)`` tuple, or the positional arguments are neither
        ``(t)`` nor ``(path, t)``.
    ValueError
        When ``t`` is not a 1-D array of at least 2 times, ``panels`` is empty, the number of
        ``ylabels``, ``logy`` or ``ax`` is not the number of panels, both ``path`` and ``ax``
        are given, or ``path`` is not a ``.png`` file name.

    Notes
    -----
    Values are drawn as given (no unit conversion).
    """
    path, t = _call_form("plot_lines", args)
    _check_title(title)
    tt = _time(t)
    panels = [list(p) for p in panels]
    if not panels:
        raise ValueError("panels: expected at least one panel")
    for p in panels:
        for line in p:
            if not (isinstance(line, tuple) and len(line) == 4 and isinstance(line[3], Mapping)):
                raise TypeError("panels: each line must be a (label, t, values, style dict) "
                                "tuple")
    if len(ylabels) != len(panels):
        raise ValueError(f"ylabels: expected {len(panels)} labels, got {len(ylabels)}")
    if logy is not None and len(logy) != len(panels):
        raise ValueError(f"logy: expected {len(panels)} flags, got {len(logy)}")
    fig, axes, user = _target_axes(ax, len(panels), path)
    for i, (a, lines) in enumerate(zip(axes, panels)):
        for label, tl, arr, style in lines:
            a.plot(tl, arr, label=label, **style)
        if logy and logy[i]:
            a.set_yscale("log")
    return _finish(fig, axes, tt, title, list(ylabels), user, path)
