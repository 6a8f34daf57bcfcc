"""Argument validation shared by the ``sim`` modules (python-control style messages).

Errors are :class:`ArgumentError` (a :class:`ValueError`) and :class:`ArgumentTypeError` (a
:class:`TypeError`) and start with the argument name. They are the simulator's errors for bad
input: ``hover-sim`` reports them in one line with exit code 2, while any other exception is
an internal error (exit 1).
"""

from __future__ import annotations

import math
import numbers

__all__ = ["ArgumentError", "ArgumentTypeError", "real", "integer"]


class ArgumentError(ValueError):
    """An argument value is out of range or malformed; the message starts with its name."""


class ArgumentTypeError(TypeError):
    """An argument has the wrong type; the message starts with its name."""


def real(name: str, value, *, positive: bool = False, finite: bool = True) -> float:
    """``value`` as a float: ArgumentTypeError if not real, ArgumentError if out of range."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise ArgumentTypeError(f"{name}: expected a real number, got {type(value).__name__}")
    v = float(value)
    if math.isnan(v) or (finite and not math.isfinite(v)):
        raise ArgumentError(f"{name}: must be finite, got {value!r}")
    if positive and not v > 0:
        raise ArgumentError(f"{name}: must be > 0, got {value!r}")
    return v


def integer(name: str, value, *, minimum: int = 1) -> int:
    """``value`` as an int >= ``minimum``."""
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise ArgumentTypeError(f"{name}: expected an integer, got {type(value).__name__}")
    if value < minimum:
        raise ArgumentError(f"{name}: must be >= {minimum}, got {value!r}")
    return int(value)
