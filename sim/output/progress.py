"""Progress lines of long runs (paper, montecarlo, tune): one line each, aligned columns,
a rate and an ETA (by hand: no tqdm).

:func:`progress_line` formats one line; :class:`Rate` keeps the start time and gives the rate
and the estimated time left from the work done so far.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

__all__ = ["Rate", "progress_line", "format_seconds"]


def format_seconds(seconds: float) -> str:
    """A duration in a fixed width of 7 characters.

    Parameters
    ----------
    seconds : float
        Not finite or negative -> ``'    ? s'``.

    Returns
    -------
    str
        ``' 12.3 s'`` below 100 s, ``' 4:05 m'`` (minutes:seconds) from there.
    """
    if not math.isfinite(seconds) or seconds < 0:
        return "    ? s"
    if seconds < 100:
        return f"{seconds:5.1f} s"
    m, s = divmod(int(round(seconds)), 60)
    return f"{m:2d}:{s:02d} m"


@dataclass
class Rate:
    """Rate and ETA of ``total`` units of work from the elapsed time (started at creation).

    Attributes
    ----------
    total : int
        Units of work (scenarios, runs, evaluations).
    t0 : float
        :func:`time.perf_counter` at the start.
    """

    total: int
    t0: float = field(default_factory=time.perf_counter)

    def elapsed(self) -> float:
        """Seconds since the start."""
        return time.perf_counter() - self.t0

    def rate(self, done: int) -> float:
        """Units per second so far (0 before the first unit)."""
        el = self.elapsed()
        return done / el if done > 0 and el > 0 else 0.0

    def eta(self, done: int) -> float:
        """Estimated seconds left at the rate so far (nan before the first unit, 0 at the end)."""
        if done >= self.total:
            return 0.0
        r = self.rate(done)
        return (self.total - done) / r if r > 0 else math.nan


def progress_line(done: int, total: int, *, elapsed: float, label: str = "",
                  detail: str = "", unit: str = "runs", label_width: int = 0) -> str:
    """One progress line, its columns aligned from the first line to the last.

    ``[done/total] label  detail   pct %   rate unit/s   elapsed   ETA``: the counter is
    padded to the width of ``total``, the label to ``label_width``, numbers to fixed widths.

    Parameters
    ----------
    done, total : int
        Units finished and in all.
    elapsed : float
        Seconds since the start.
    label, detail : str
        The unit just finished (e.g. a scenario name) and what it took.
    unit : str
        Name of the unit for the rate (``'runs'`` -> ``'runs/s'``).
    label_width : int
        Width the label is padded to (the longest label of the run).

    Returns
    -------
    str
        E.g. ``'[3/10]  istr_nonlinear  nonlinear sim 0.68 s ...  30 %   1.8 scenarios/s
        elapsed   1.7 s  ETA   3.9 s'``.
    """
    w = len(str(total))
    counter = f"{f'[{done}/{total}]':<{2 * w + 3}}"    # '[1/10] ', '[10/10]': one width
    rate = done / elapsed if done > 0 and elapsed > 0 else 0.0
    eta = 0.0 if done >= total else ((total - done) / rate if rate > 0 else math.nan)
    pct = 100.0 * done / total if total else 100.0
    head = f"{counter} {label:<{label_width}}" if label or label_width else counter
    body = f"  {detail}" if detail else ""
    return (f"{head}{body}  {pct:3.0f} %  {rate:6.2f} {unit}/s  elapsed "
            f"{format_seconds(elapsed)}  ETA {format_seconds(eta)}")
