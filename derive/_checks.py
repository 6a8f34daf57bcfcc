"""Validation helpers and error types shared by the ``derive`` modules.

Every error raised on bad user input subclasses :class:`ValueError` or
:class:`TypeError` and names the offending argument and what was expected,
in the style of python-control.
"""

from __future__ import annotations

import sympy as sp

__all__ = [
    "DeriveError",
    "SpecificationError",
    "DegreeError",
    "CoprimeError",
    "CausalityError",
    "CompatibilityError",
    "check_number_or_symbol",
    "check_positive",
    "check_open_interval",
]


class DeriveError(ValueError):
    """Base class of the value errors raised by ``derive``."""


class SpecificationError(DeriveError):
    """A performance specification (PO, Ts, h, ...) is outside its domain."""


class DegreeError(DeriveError):
    """Requested polynomial degrees make a design impossible."""


class CoprimeError(DeriveError):
    """Two polynomials that must be coprime share a factor."""


class CausalityError(DeriveError):
    """A controller polynomial triple (R, S, T) would not be causal."""


class CompatibilityError(DeriveError):
    """A reference model is incompatible with the process (pole excess, zeros)."""


def check_number_or_symbol(name: str, value) -> sp.Expr:
    """Return ``value`` as a SymPy expression or raise :class:`TypeError` naming ``name``."""
    if isinstance(value, bool):
        raise TypeError(f"{name}: expected a real number or SymPy expression, got bool")
    try:
        expr = sp.sympify(value, strict=True)
    except (sp.SympifyError, TypeError) as exc:  # pragma: no cover - message path
        raise TypeError(
            f"{name}: expected a real number or SymPy expression, got {type(value).__name__}"
        ) from exc
    if not isinstance(expr, sp.Expr):
        raise TypeError(f"{name}: expected a scalar expression, got {type(expr).__name__}")
    if expr.is_number and expr.is_real is False:
        raise SpecificationError(f"{name}: expected a real value, got {value!r}")
    return expr


def check_positive(name: str, value, *, error=SpecificationError) -> sp.Expr:
    """Sympify ``value``; when it is numeric it must be > 0, else raise ``error`` naming ``name``."""
    expr = check_number_or_symbol(name, value)
    if expr.is_number and not bool(expr > 0):
        raise error(f"{name}: must be > 0, got {value!r}")
    return expr


def check_open_interval(name: str, value, low, high, *, error=SpecificationError) -> sp.Expr:
    """Sympify ``value``; when numeric it must lie in the open interval (low, high)."""
    expr = check_number_or_symbol(name, value)
    if expr.is_number and not (bool(expr > low) and bool(expr < high)):
        raise error(f"{name}: must be in ({low}, {high}), got {value!r}")
    return expr
