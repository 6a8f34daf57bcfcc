"""Generic PNG plot helpers for the Section V figures (Fig. 4-28 of the paper).

Matplotlib is imported lazily inside each function and used through the object-oriented API
(``matplotlib.figure.Figure`` rendered by the Agg canvas): no pyplot state, no GUI backend, safe
in tests and headless runs.  Angles are passed in radians and drawn in degrees (the paper's
units); torques in N m.  Each helper draws one panel per axis (top to bottom, shared time axis),
with grid, legend and units, saves a PNG (parent directories created) and returns its path.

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

__all__ = ["plot_tracking", "plot_error", "plot_input", "plot_estimates"]

_DPI = 120
_PANEL_HEIGHT = 2.4
_WIDTH = 8.0


def _figure(n_panels: int):
    from matplotlib.figure import Figure  # lazy: `import sim` never loads matplotlib

    fig = Figure(figsize=(_WIDTH, 1.2 + _PANEL_HEIGHT * n_panels), layout="constrained")
    axes = fig.subplots(n_panels, 1, sharex=True, squeeze=False)[:, 0]
    return fig, list(axes)


def _save(fig, path) -> Path:
    p = Path(os.fspath(path))
    if p.suffix.lower() != ".png":
        raise ValueError(f"path: expected a .png file name, got {str(p)!r}")
    p.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(p, dpi=_DPI)
    return p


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
    if isinstance(axis_labels, str):
        axis_labels = (axis_labels,)
    labels = tuple(axis_labels)
    if len(labels) != k:
        raise ValueError(f"axis_labels: expected {k} labels (one per panel), got {len(labels)}")
    return labels


def _finish(fig, axes, t, title: str, ylabel_fn):
    if not isinstance(title, str):
        raise TypeError(f"title: expected str, got {type(title).__name__}")
    for ax, ylabel in zip(axes, ylabel_fn):
        ax.set_ylabel(ylabel)
        ax.grid(True, alpha=0.4)
        ax.legend(loc="best", fontsize="small")
        ax.set_xlim(t[0], t[-1])
    axes[-1].set_xlabel("Time (s)")
    fig.suptitle(title)


def plot_tracking(path, t, *, u_c, y, y_m=None, title: str, axis_labels: Sequence[str],
                  degrees: bool = True) -> Path:
    """Reference command ``u_c``, output ``y`` and (optionally) model output ``y_m`` per axis.

    Reference command ``u_c``, actual output ``y`` and (optionally) reference-model output
    ``y_m``, one panel per axis (Fig. 4-6, 13, 16, 20, 24).

    Parameters
    ----------
    path : str or os.PathLike
        Output PNG file (parent directories created).
    t : array_like (n,)
        Times (s).
    u_c, y : array_like (n,) or (n, k)
        Command and output per axis, in radians (``k`` panels).
    y_m : array_like (n,) or (n, k), optional
        Reference-model output, in radians; not drawn when None.
    title : str
        Figure title, with the paper's figure number.
    axis_labels : sequence of str
        One label per panel (e.g. pitch, roll, yaw).
    degrees : bool
        Draw in degrees (default) or, with ``degrees=False``, in radians.

    Returns
    -------
    Path
        The written PNG.

    Raises
    ------
    TypeError
        When ``title`` is not a str.
    ValueError
        When ``t`` is not a 1-D array of at least 2 times, a signal has the wrong shape, the
        number of ``axis_labels`` is not the number of panels, or ``path`` is not a ``.png``
        file name.

    Notes
    -----
    Inputs in radians, drawn in degrees unless ``degrees=False``.
    """
    tt = _time(t)
    Y = _panels("y", y, tt.size, None)
    k = Y.shape[1]
    U = _panels("u_c", u_c, tt.size, k)
    Ym = _panels("y_m", y_m, tt.size, k)
    labels = _labels(axis_labels, k)
    scale = 180.0 / math.pi if degrees else 1.0
    unit = "deg" if degrees else "rad"
    fig, axes = _figure(k)
    for j, ax in enumerate(axes):
        ax.plot(tt, scale * U[:, j], color="0.35", ls="--", lw=1.2, label="$u_c$ (command)")
        if Ym is not None:
            ax.plot(tt, scale * Ym[:, j], color="tab:orange", lw=1.4, label="$y_m$ (model)")
        ax.plot(tt, scale * Y[:, j], color="tab:blue", lw=1.2, label="$y$ (output)")
    _finish(fig, axes, tt, title, (f"{lab} ({unit})" for lab in labels))
    return _save(fig, path)


def plot_error(path, t, *, e, title: str, axis_labels: Sequence[str], degrees: bool = True,
               label: str = "$e = y - y_m$") -> Path:
    """Tracking error per axis (Fig. 7-9, 17, 21, 25).  Radians in, degrees drawn.

    Parameters
    ----------
    path : str or os.PathLike
        Output PNG file (parent directories created).
    t : array_like (n,)
        Times (s).
    e : array_like (n,) or (n, k)
        Error per axis, in radians (``k`` panels).
    title : str
        Figure title, with the paper's figure number.
    axis_labels : sequence of str
        One label per panel.
    degrees : bool
        Draw in degrees (default) or in radians.
    label : str
        Legend label of the error line (default ``'$e = y - y_m$'``).

    Returns
    -------
    Path
        The written PNG.

    Raises
    ------
    TypeError
        When ``title`` is not a str.
    ValueError
        When ``t`` is not a 1-D array of at least 2 times, a signal has the wrong shape, the
        number of ``axis_labels`` is not the number of panels, or ``path`` is not a ``.png``
        file name.

    Notes
    -----
    Sign convention ``e = y - y_m`` (output minus reference-model output).
    """
    tt = _time(t)
    E = _panels("e", e, tt.size, None)
    k = E.shape[1]
    labels = _labels(axis_labels, k)
    scale = 180.0 / math.pi if degrees else 1.0
    unit = "deg" if degrees else "rad"
    fig, axes = _figure(k)
    for j, ax in enumerate(axes):
        ax.axhline(0.0, color="0.5", lw=0.8)
        ax.plot(tt, scale * E[:, j], color="tab:red", lw=1.2, label=label)
    _finish(fig, axes, tt, title, (f"{lab} error ({unit})" for lab in labels))
    return _save(fig, path)


def plot_input(path, t, *, u, title: str, axis_labels: Sequence[str], steps: bool = True,
               label: str = "$u$") -> Path:
    """Control torque per axis in N m (Fig. 10-12, 18, 22, 27).

    Drawn as a zero-order hold (``steps-post``: ``u[i]`` holds on ``[t_i, t_{i+1})``) unless
    ``steps=False``.

    Parameters
    ----------
    path : str or os.PathLike
        Output PNG file (parent directories created).
    t : array_like (n,)
        Times (s).
    u : array_like (n,) or (n, k)
        Torque per axis (N m, ``k`` panels).
    title : str
        Figure title, with the paper's figure number.
    axis_labels : sequence of str
        One label per panel.
    steps : bool
        Draw as a zero-order hold (default) or as a polyline.
    label : str
        Legend label (default ``'$u$'``).

    Returns
    -------
    Path
        The written PNG.

    Raises
    ------
    TypeError
        When ``title`` is not a str.
    ValueError
        When ``t`` is not a 1-D array of at least 2 times, a signal has the wrong shape, the
        number of ``axis_labels`` is not the number of panels, or ``path`` is not a ``.png``
        file name.
    """
    tt = _time(t)
    U = _panels("u", u, tt.size, None)
    k = U.shape[1]
    labels = _labels(axis_labels, k)
    fig, axes = _figure(k)
    for j, ax in enumerate(axes):
        ax.plot(tt, U[:, j], color="tab:green", lw=1.2, label=label,
                drawstyle="steps-post" if steps else "default")
    _finish(fig, axes, tt, title, (f"{lab} torque (N m)" for lab in labels))
    return _save(fig, path)


def plot_estimates(path, t, *, estimates: Mapping[str, object],
                   true_values: Mapping[str, float], title: str,
                   groups: Sequence[Sequence[str]] | None = None,
                   ylabels: Sequence[str] | None = None) -> Path:
    """Parameter estimates (solid) against their true values (dashed, same colour).

    Fig. 14, 19, 23, 26, 28.

    Parameters
    ----------
    path : str or os.PathLike
        Output PNG file (parent directories created).
    t : array_like (n,)
        Times (s).
    estimates : dict label -> array (n,)
        Estimated signals, e.g. ``{'$\\hat I_x$': I_hat_pitch, '$\\hat I_z$': I_hat_yaw}``.
    true_values : dict label -> float
        True value for some labels (a subset of ``estimates``), drawn as a horizontal line.
    title : str
        Figure title, with the paper's figure number.
    groups : sequence of label sequences, optional
        Labels sharing a panel, top to bottom (default: one panel per estimate).
    ylabels : sequence of str, optional
        One y-axis label (with unit) per panel (default: the labels of the panel).

    Returns
    -------
    Path
        The written PNG.

    Raises
    ------
    TypeError
        When ``estimates`` is not a non-empty mapping, ``true_values`` is not a mapping, or
        ``title`` is not a str.
    ValueError
        When ``t`` is not a 1-D array of at least 2 times, an estimate does not have the shape
        of ``t``, a label of ``true_values`` or ``groups`` is not a label of ``estimates``, the
        number of ``ylabels`` is not the number of panels, or ``path`` is not a ``.png`` file
        name.

    Notes
    -----
    Values are drawn as given (no unit conversion), e.g. inertias in kg m^2.
    """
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
    fig, axes = _figure(len(groups))
    from matplotlib import rcParams  # lazy

    colors = rcParams["axes.prop_cycle"].by_key()["color"]
    for ax, g in zip(axes, groups):
        for c, lab in enumerate(g):
            col = colors[c % len(colors)]
            ax.plot(tt, series[lab], color=col, lw=1.4, label=f"{lab} (estimate)")
            if lab in true_values:
                ax.axhline(float(true_values[lab]), color=col, ls="--", lw=1.1,
                           label=f"{lab} true = {float(true_values[lab]):.4g}")
    names = ylabels if ylabels is not None else [", ".join(g) for g in groups]
    _finish(fig, axes, tt, title, names)
    return _save(fig, path)
