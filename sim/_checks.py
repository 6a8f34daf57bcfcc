"""Argument validation shared by the ``sim`` modules (python-control style messages).

Errors subclass :class:`ValueError` / :class:`TypeError` and start with the argument name.
"""

from __future__ import annotations

import math
import numbers

__all__ = ["real", "integer"]


def real(name: str, value, *, positive: bool = False, finite: bool = True) -> float:
    """``value`` as a float; ``TypeError`` if not a real number, ``ValueError`` if out of range."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise TypeError(f"{name}: expected a real number, got {type(value).__name__}")
    v = float(value)
    if math.isnan(v) or (finite and not math.isfinite(v)):
        raise ValueError(f"{name}: must be finite, got {value!r}")
    if positive and not v > 0:
        raise ValueError(f"{name}: must be > 0, got {value!r}")
    return v


def integer(name: str, value, *, minimum: int = 1) -> int:
    """``value`` as an int >= ``minimum``."""
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise TypeError(f"{name}: expected an integer, got {type(value).__name__}")
    if value < minimum:
        raise ValueError(f"{name}: must be >= {minimum}, got {value!r}")
    return int(value)
