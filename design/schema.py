"""Validators of the parameter-file schema (SymPy- and NumPy-free).

A validator is a callable ``check(path, value, problems) -> converted value or None``: it appends
one line ``'<key.path>: <what is wrong>'`` to ``problems`` for each problem it finds and returns
``None`` then.  A schema is a dict ``key -> validator | nested schema``.  Controller modules of
:mod:`design.designs` declare their parameter section with these validators; the loader
:mod:`design.parameters` composes the sections named by :mod:`design.registry`.

Every numeric validator carries its bounds as attributes (``check.bounds = {'gt': 0, ...}``) so
that tests and documentation can enumerate them.
"""

from __future__ import annotations

import math
from typing import Any, Callable

__all__ = [
    "AXES",
    "Validator",
    "real",
    "integer",
    "boolean",
    "choice",
    "text",
    "vector",
    "spd2",
    "axis_name",
    "fmt",
    "POS",
    "NONNEG",
    "PO",
    "TRIPLE_POS",
    "positive",
    "INERTIA",
    "TRIPLE_INERTIA",
    "SETTLING_S",
    "GAIN",
    "TRIPLE_GAIN",
    "optional",
    "is_optional",
    "scalar_or_vector",
    "sign",
]

#: Axis names, in the order of every per-axis list: pitch (phi, I_x), roll (theta, I_y),
#: yaw (psi, I_z).  The one definition of the axes for design/ and sim/.
AXES = ("pitch", "roll", "yaw")

Validator = Callable[[str, Any, list], Any]


def fmt(value) -> str:
    """A number as the user would write it (``10`` rather than ``10.0``)."""
    if isinstance(value, float) and value.is_integer():
        return repr(int(value)) if abs(value) < 1e15 else repr(value)
    return repr(value)


def real(*, gt=None, ge=None, lt=None, le=None, open_interval=None) -> Validator:
    """A finite real number, optionally bounded (``gt`` > , ``ge`` >=, ``lt`` <, ``le`` <=).

    ``open_interval=(lo, hi)`` is ``gt=lo, lt=hi`` with one message ``must be in (lo, hi)``.
    """
    def check(path, value, problems):
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            problems.append(f"{path}: expected a number, got {type(value).__name__} {value!r}")
            return None
        try:
            v = float(value)
        except OverflowError:
            problems.append(f"{path}: must be finite, got {value!r}")
            return None
        if not math.isfinite(v):
            problems.append(f"{path}: must be finite, got {value!r}")
            return None
        if open_interval is not None:
            lo, hi = open_interval
            if not lo < v < hi:
                problems.append(f"{path}: must be in ({fmt(lo)}, {fmt(hi)}), got {fmt(value)}")
                return None
        if gt is not None and not v > gt:
            problems.append(f"{path}: must be > {fmt(gt)}, got {fmt(value)}")
            return None
        if ge is not None and not v >= ge:
            problems.append(f"{path}: must be >= {fmt(ge)}, got {fmt(value)}")
            return None
        if lt is not None and not v < lt:
            problems.append(f"{path}: must be < {fmt(lt)}, got {fmt(value)}")
            return None
        if le is not None and not v <= le:
            problems.append(f"{path}: must be <= {fmt(le)}, got {fmt(value)}")
            return None
        return v

    bounds = {"gt": gt, "ge": ge, "lt": lt, "le": le}
    if open_interval is not None:
        bounds.update(gt=open_interval[0], lt=open_interval[1])
    check.kind = "real"
    check.bounds = {k: v for k, v in bounds.items() if v is not None}
    return check


def integer(*, ge=None, le=None) -> Validator:
    """An integer (not a bool), optionally ``>= ge`` and ``<= le``."""
    def check(path, value, problems):
        if isinstance(value, bool) or not isinstance(value, int):
            problems.append(f"{path}: expected an integer, got {type(value).__name__} {value!r}")
            return None
        if ge is not None and value < ge:
            problems.append(f"{path}: must be >= {ge}, got {value}")
            return None
        if le is not None and value > le:
            problems.append(f"{path}: must be <= {le}, got {value}")
            return None
        return value

    check.kind = "integer"
    check.bounds = {k: v for k, v in (("ge", ge), ("le", le)) if v is not None}
    return check


def boolean(path, value, problems):
    """``true`` or ``false``."""
    if not isinstance(value, bool):
        problems.append(f"{path}: expected true or false, got {value!r}")
        return None
    return value


boolean.kind = "boolean"


def choice(*options: str) -> Validator:
    """One of the given strings."""
    def check(path, value, problems):
        if not isinstance(value, str) or value not in options:
            opts = ", ".join(repr(o) for o in options)
            problems.append(f"{path}: must be one of {opts}, got {value!r}")
            return None
        return value

    check.kind = "choice"
    check.options = options
    return check


def text(*, max_length: int = 2000) -> Validator:
    """A string of at most ``max_length`` characters."""
    def check(path, value, problems):
        if not isinstance(value, str):
            problems.append(f"{path}: expected a string, got {type(value).__name__}")
            return None
        if len(value) > max_length:
            problems.append(f"{path}: at most {max_length} characters, got {len(value)}")
            return None
        return value

    check.kind = "text"
    return check


def vector(n: int, item: Validator) -> Validator:
    """A list of exactly ``n`` values, each checked by ``item`` (returned as a tuple)."""
    def check(path, value, problems):
        if not isinstance(value, list):
            problems.append(f"{path}: expected a list of {n} values, got {type(value).__name__}")
            return None
        if len(value) != n:
            problems.append(f"{path}: expected {n} values, got {len(value)}")
            return None
        out = [item(f"{path}[{i}]", v, problems) for i, v in enumerate(value)]
        return None if any(o is None for o in out) else tuple(out)

    check.kind = "vector"
    check.length = n
    check.item = item
    return check


def spd2(path, value, problems):
    """A symmetric positive-definite 2 x 2 matrix ``[[a, b], [b, d]]``, entries in [-1e6, 1e6]."""
    mat = vector(2, vector(2, spd2.entry))(path, value, problems)
    if mat is None:
        return None
    (a, b), (c, d) = mat
    if b != c:
        problems.append(f"{path}: must be symmetric, got {[list(r) for r in mat]}")
        return None
    if not (a > 0 and a * d - b * c > 0):
        problems.append(f"{path}: must be positive definite, got {[list(r) for r in mat]}")
        return None
    return mat


spd2.kind = "spd2"
#: The validator of each entry (its ``bounds`` are the entries' range).
spd2.entry = real(ge=-1e6, le=1e6)


def axis_name(path, value, problems):
    """``'pitch'``, ``'roll'`` or ``'yaw'``."""
    return choice(*AXES)(path, value, problems)


axis_name.kind = "choice"
axis_name.options = AXES

#: A positive number.
POS = real(gt=0)
#: A non-negative number.
NONNEG = real(ge=0)
#: A percent overshoot, in (0, 100).
PO = real(open_interval=(0, 100))
#: Three positive numbers (pitch, roll, yaw).
TRIPLE_POS = vector(3, POS)


def positive(lo: float, hi: float) -> Validator:
    """A positive number in ``[lo, hi]``.

    ``gt=0`` is checked first, so a non-positive value still reads ``must be > 0, got -1``; a
    positive value outside the range reads ``must be >= lo`` or ``must be <= hi``.
    """
    return real(gt=0, ge=lo, le=hi)


# Physically sensible ranges (issue 8): wide enough for any hover-like rig, narrow enough that
# no design or simulation number overflows, underflows to zero or needs an absurd allocation.
#: A moment of inertia (kg m^2): 1e-6 (a few grams at a centimetre) to 1e3.
INERTIA = positive(1e-6, 1e3)
#: Three inertias (pitch, roll, yaw).
TRIPLE_INERTIA = vector(3, INERTIA)
#: A settling time (s), 0.01 to 1000.
SETTLING_S = positive(0.01, 1000.0)
#: An adaptation or RLS gain, in (0, 1e6].
GAIN = real(gt=0, le=1e12)
#: Three gains (pitch, roll, yaw).
TRIPLE_GAIN = vector(3, GAIN)


def optional(rule: Validator) -> Validator:
    """``rule`` for a key that may be absent (the loader then leaves the field at its default).

    The returned validator behaves as ``rule`` and carries its attributes (``kind``,
    ``bounds``, ``item``, ``length``, ``options``) plus ``optional = True``.  A table whose keys
    are all optional is itself optional.
    """
    def check(path, value, problems):
        return rule(path, value, problems)

    for attr in ("kind", "bounds", "item", "length", "options", "entry", "per_axis"):
        if hasattr(rule, attr):
            setattr(check, attr, getattr(rule, attr))
    check.optional = True
    check.__doc__ = rule.__doc__
    return check


def is_optional(rule) -> bool:
    """Whether a key checked by ``rule`` (a validator or a nested schema dict) may be absent."""
    if isinstance(rule, dict):
        return all(is_optional(r) for r in rule.values())
    return bool(getattr(rule, "optional", False))


def scalar_or_vector(n: int, item: Validator) -> Validator:
    """One number for every axis, or a list of ``n`` (one per axis), each checked by ``item``.

    Returns the float, or a tuple of ``n`` floats.  The validator's ``kind`` and ``bounds`` are
    those of ``item`` (so the range reads as the scalar's); ``per_axis = n``.
    """
    vec = vector(n, item)

    def check(path, value, problems):
        if isinstance(value, list):
            return vec(path, value, problems)
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            problems.append(f"{path}: expected a number or a list of {n} numbers [pitch, roll, "
                            f"yaw], got {type(value).__name__} {value!r}")
            return None
        return item(path, value, problems)

    for attr in ("kind", "bounds"):
        if hasattr(item, attr):
            setattr(check, attr, getattr(item, attr))
    check.per_axis = n
    return check


def sign(path, value, problems):
    """``1`` or ``-1`` (an integer; ``1.0`` and ``-1.0`` are accepted as well)."""
    if isinstance(value, bool) or not isinstance(value, (int, float)) or value not in (1, -1):
        problems.append(f"{path}: must be 1 or -1, got {value!r}")
        return None
    return int(value)


sign.kind = "sign"
sign.options = (1, -1)
