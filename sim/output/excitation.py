"""Excitation of an adaptive law's regressor: the windowed information matrix and where PE holds.

A regressor ``phi(t)`` (``n`` signals: the adaptive law's ``regressor1..n`` logs, e.g. the
full-state MRAC's ``omega = [u_c, -x1, -x2]`` of Eq. 39) is *persistently exciting* (PE) at
level ``alpha`` over windows of length ``T`` when

    R(t) = (1 / T) int_{t - T}^{t} phi phi^T dtau  >=  alpha I     for every t

(Narendra & Annaswamy 1989, Sec. 6.2; Ioannou & Sun 1996, Def. 4.3.1).  The parameter errors of
the gradient laws (Eq. 43, 56-57) and of RLS converge exponentially under PE and need not
converge without it.  :func:`windowed_information` computes ``lambda_min(R(t))`` at every sample
with a full window (vectorized: the outer products' cumulative sums, differenced ``T`` apart, and
one batched ``eigvalsh``); :func:`excitation_metrics` reduces it to numbers.

The level is relative to the regressor's size: ``alpha = PE_LEVEL_REL * lambda_max(R_run)``
with ``R_run`` the information matrix of the whole run, so it does not depend on units.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["PE_LEVEL_REL", "MAX_WINDOWS", "EXCITATION_KEYS", "windowed_information", "excitation_metrics",
           "regressor_names"]

#: PE level relative to the whole run's largest eigenvalue of the information matrix.
PE_LEVEL_REL = 1e-2

#: The metric keys of :func:`excitation_metrics`.
EXCITATION_KEYS = ("excitation_window_s", "excitation_min_eig", "excitation_max_eig",
                   "excitation_final_eig", "excitation_run_min_eig", "excitation_run_max_eig",
                   "pe_level", "pe_fraction", "pe_interval_start_s", "pe_interval_end_s")


def regressor_names(estimates) -> tuple[str, ...]:
    """The ``regressor<k>`` logs of an estimates dict, in ``k`` order (empty: no regressor)."""
    names = [k for k in estimates if k.startswith("regressor") and k[9:].isdigit()]
    return tuple(sorted(names, key=lambda k: int(k[9:])))


def _cumulative(t, phi):
    """Cumulative sums (N, m) of the ``m = n (n + 1) / 2`` distinct products ``phi_i phi_j dt``
    (left Riemann sum, a zero first row) and the index pairs ``(iu, ju)``."""
    iu, ju = np.triu_indices(phi.shape[1])
    prod = phi[:-1, iu] * phi[:-1, ju] * np.diff(t)[:, None]
    C = np.empty((t.size, iu.size))
    C[0] = 0.0
    np.cumsum(prod, axis=0, out=C[1:])
    return C, iu, ju


def _window_sums(t, cum, ends, window_s):
    """``R`` (len(ends), n, n) over ``[t_end - T, t_end]`` at the indices ``ends`` from
    :func:`_cumulative`'s sums, differenced ``T`` apart; a window starts at the first sample
    with ``t >= t_end - T``."""
    C, iu, ju = cum
    n = int(ju.max()) + 1
    start = np.searchsorted(t, t[ends] - window_s * (1 - 1e-12), side="left")
    V = (C[ends] - C[start]) / window_s
    R = np.empty((ends.size, n, n))
    R[:, iu, ju] = V
    R[:, ju, iu] = V
    return R


def windowed_information(t, phi, window_s: float, *, stride: int = 1, _cum=None):
    """``lambda_min`` and ``lambda_max`` of ``R(t)`` at every ``stride``-th sample with a full
    window (the last one always included).

    Parameters
    ----------
    t : array_like (N,)
        Sample times (s), increasing; the integral is the left Riemann sum ``sum phi_k phi_k^T
        (t_{k+1} - t_k)`` (the regressor held over each sample interval).
    phi : array_like (N, n)
        Regressor samples.
    window_s : float
        Window length ``T`` (s), > 0.
    stride : int, keyword-only
        Evaluate every ``stride``-th window end (default every sample); the integral itself
        always uses every sample.

    Returns
    -------
    t_end : ndarray (M,)
        Window end times.
    lam_min, lam_max : ndarray (M,)
        Extreme eigenvalues of ``R`` over ``[t_end - T, t_end]``.

    Raises
    ------
    ValueError
        Shapes that do not match, or ``window_s`` not > 0.
    """
    t = np.asarray(t, dtype=float)
    phi = np.asarray(phi, dtype=float)
    if phi.ndim == 1:
        phi = phi[:, None]
    if t.ndim != 1 or phi.shape[0] != t.size or t.size < 2:
        raise ValueError(f"phi: expected shape ({t.size}, n) matching t, got {phi.shape}")
    if not (isinstance(window_s, (int, float)) and window_s > 0 and math.isfinite(window_s)):
        raise ValueError(f"window_s: must be a finite number > 0, got {window_s!r}")
    full = t - t[0] >= window_s * (1 - 1e-9)
    ends = np.nonzero(full)[0]
    if ends.size == 0:
        return t[:0], np.zeros(0), np.zeros(0)
    if int(stride) > 1:
        last = ends[-1]
        ends = ends[::int(stride)]
        if ends[-1] != last:
            ends = np.append(ends, last)
    R = _window_sums(t, _cumulative(t, phi) if _cum is None else _cum, ends, window_s)
    lam = np.linalg.eigvalsh(R)
    return t[ends], lam[:, 0], lam[:, -1]


def _longest_run(flags: np.ndarray):
    """``(i0, i1)`` inclusive of the longest run of True in ``flags``, or None."""
    if not flags.any():
        return None
    padded = np.concatenate([[False], flags, [False]]).astype(np.int8)
    d = np.diff(padded)
    starts, stops = np.nonzero(d == 1)[0], np.nonzero(d == -1)[0] - 1
    k = int(np.argmax(stops - starts))
    return int(starts[k]), int(stops[k])


#: Window ends evaluated per run by :func:`excitation_metrics` (a stride over the samples: the
#: eigenvalues of 120 000 windows of a 60 s run at 2 kHz cost 0.2 s; 2 000 resolve the PE
#: interval to 1/2000 of the run).
MAX_WINDOWS = 2000


def excitation_metrics(t, phi, *, window_s: float, level_rel: float = PE_LEVEL_REL,
                       max_windows: int | None = MAX_WINDOWS) -> dict[str, float]:
    """Excitation of a regressor over a run (keys :data:`EXCITATION_KEYS`).

    Parameters
    ----------
    t, phi, window_s
        As :func:`windowed_information`.
    level_rel : float
        PE level relative to ``lambda_max(R_run)``.
    max_windows : int or None, keyword-only
        At most about this many window ends are evaluated (every ``ceil(M / max_windows)``-th
        of the ``M`` full windows, the last always); None evaluates every sample.

    Returns
    -------
    dict
        ``excitation_window_s`` (``T``); ``excitation_min_eig`` / ``excitation_max_eig``: the
        least / largest ``lambda_min(R(t))`` over the run's full windows (the first is the PE
        level the whole run achieves); ``excitation_final_eig``: that of the last window;
        ``excitation_run_min_eig`` / ``excitation_run_max_eig``: the eigenvalues of ``R_run``
        (the whole run's mean ``phi phi^T``); ``pe_level``: ``alpha``; ``pe_fraction``: the
        fraction of full windows with ``lambda_min >= alpha``; ``pe_interval_start_s`` /
        ``pe_interval_end_s``: the longest interval of window ends over which PE holds at
        ``alpha`` (nan when it never holds).  All nan when the run is shorter than ``T``.
    """
    out = {k: math.nan for k in EXCITATION_KEYS}
    out["excitation_window_s"] = float(window_s)
    t = np.asarray(t, dtype=float)
    phi = np.asarray(phi, dtype=float)
    if phi.ndim == 1:
        phi = phi[:, None]
    n_full = int(np.count_nonzero(t - t[0] >= window_s * (1 - 1e-9)))
    stride = 1 if max_windows is None else max(1, -(-n_full // int(max_windows)))
    cum = _cumulative(t, phi) if t.size >= 2 else None
    t_end, lo, _ = windowed_information(t, phi, window_s, stride=stride, _cum=cum)
    if t_end.size == 0:
        return out
    span = t[-1] - t[0]
    lam_run = np.linalg.eigvalsh(_window_sums(t, cum, np.array([t.size - 1]), span))[0]
    run_lo, run_hi = lam_run[:1], lam_run[-1:]
    alpha = level_rel * float(run_hi[-1])
    ok = lo >= alpha
    out.update(excitation_min_eig=float(lo.min()), excitation_max_eig=float(lo.max()),
               excitation_final_eig=float(lo[-1]), excitation_run_min_eig=float(run_lo[-1]),
               excitation_run_max_eig=float(run_hi[-1]), pe_level=alpha,
               pe_fraction=float(ok.mean()))
    run = _longest_run(ok)
    if run is not None:
        out["pe_interval_start_s"] = float(t_end[run[0]])
        out["pe_interval_end_s"] = float(t_end[run[1]])
    return out
