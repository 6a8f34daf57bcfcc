"""Validation helpers and error types shared by the ``derive`` modules.

Every error raised on bad user input subclasses :class:`ValueError` or
:class:`TypeError` and names the offending argument and what was expected,
in the style of python-control.
"""

from __future__ import annotations

import operator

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
    "ShapeError",
    "check_matrix",
    "check_polynomial",
    "check_nonnegative_int",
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


class ShapeError(DeriveError):
    """A matrix argument has the wrong shape (e.g. a non-SISO system where SISO is required)."""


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


def check_matrix(name: str, value, *, rows=None, cols=None, square=False) -> sp.Matrix:
    """Return ``value`` as an immutable-safe copy of a SymPy ``Matrix`` with the expected shape.

    ``value`` may be a SymPy matrix, a nested sequence or any object that ``sp.Matrix``
    accepts (a scalar becomes a 1x1 matrix). ``rows``/``cols`` fix a dimension, ``square``
    requires ``rows == cols``. Raises :class:`TypeError` when ``value`` is not matrix-like and
    :class:`ShapeError` on a shape mismatch, both naming ``name``.
    """
    if isinstance(value, (bool, str)):
        raise TypeError(f"{name}: expected a matrix, got {type(value).__name__}")
    try:
        if isinstance(value, sp.MatrixBase):
            mat = sp.Matrix(value)
        elif isinstance(value, (int, float, sp.Expr)):
            mat = sp.Matrix([[value]])
        else:
            mat = sp.Matrix(value)
    except (TypeError, ValueError, sp.SympifyError) as exc:
        raise TypeError(f"{name}: expected a matrix, got {type(value).__name__}") from exc
    if square and mat.rows != mat.cols:
        raise ShapeError(f"{name}: must be square, got shape {mat.shape}")
    if rows is not None and mat.rows != rows:
        raise ShapeError(f"{name}: must have {rows} row(s), got shape {mat.shape}")
    if cols is not None and mat.cols != cols:
        raise ShapeError(f"{name}: must have {cols} column(s), got shape {mat.shape}")
    for entry in mat:
        if not isinstance(entry, sp.Expr):
            raise TypeError(f"{name}: entries must be scalar expressions, got {entry!r}")
    return mat


def check_polynomial(name: str, value, var: sp.Symbol) -> sp.Expr:
    """Return ``value`` as an expanded SymPy polynomial expression in ``var``.

    ``value`` may be a number, a SymPy expression or a :class:`sympy.Poly`; other
    symbols are allowed in the coefficients. A rational expression is accepted only
    when it cancels to a polynomial. Raises :class:`TypeError` naming ``name`` when
    ``value`` is not a polynomial in ``var`` (e.g. ``1/q`` or ``sin(q)``).
    """
    if not isinstance(var, sp.Symbol):
        raise TypeError(f"var: expected a SymPy Symbol, got {type(var).__name__}")
    if isinstance(value, sp.Poly):
        if value.gens != (var,):
            value = value.as_expr()
        else:
            return value.as_expr()
    if isinstance(value, bool):
        raise TypeError(f"{name}: expected a polynomial in {var}, got bool")
    try:
        expr = sp.sympify(value, strict=True)
    except (sp.SympifyError, TypeError) as exc:
        raise TypeError(
            f"{name}: expected a polynomial in {var}, got {type(value).__name__}"
        ) from exc
    if not isinstance(expr, sp.Expr):
        raise TypeError(f"{name}: expected a polynomial in {var}, got {type(expr).__name__}")
    if expr.is_polynomial(var) is not True:
        cancelled = sp.cancel(sp.together(expr))
        if cancelled.is_polynomial(var) is not True:
            raise TypeError(f"{name}: expected a polynomial in {var}, got {value}")
        expr = cancelled
    return sp.expand(expr)


def check_nonnegative_int(name: str, value, *, error=DegreeError) -> int:
    """Return ``value`` as an ``int`` >= 0; TypeError for non-integers, ``error`` if negative."""
    if isinstance(value, bool):
        raise TypeError(f"{name}: expected a non-negative int, got bool")
    try:
        value = operator.index(value)
    except TypeError as exc:
        raise TypeError(
            f"{name}: expected a non-negative int, got {type(value).__name__}"
        ) from exc
    if value < 0:
        raise error(f"{name}: must be >= 0, got {value}")
    return value
