"""Validation helpers and error types shared by the ``derive`` modules.

Every error raised on bad user input subclasses :class:`ValueError` or
:class:`TypeError` and names the offending argument and what was expected,
in the style of python-control.
"""

from __future__ import annotations

import dataclasses
import math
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
    "rationalize_floats",
    "float_result",
    "float_fields",
]


class DeriveError(ValueError):
    """Base class of the value errors raised by ``derive``.

    Notes
    -----
    Subclasses :class:`ValueError`; messages start with the offending argument name, in the
    style of python-control.
    """


class SpecificationError(DeriveError):
    """A performance specification (PO, Ts, h, ...) is outside its domain.

    Notes
    -----
    E.g. a percent overshoot or settling time (Eq. 11) or a sampling period ``h`` out of its
    domain, or a malformed characteristic polynomial.
    """


class DegreeError(DeriveError):
    """Requested polynomial degrees make a design impossible."""


class CoprimeError(DeriveError):
    """Two polynomials that must be coprime share a factor."""


class CausalityError(DeriveError):
    """A controller polynomial triple (R, S, T) would not be causal.

    Notes
    -----
    Also raised for an improper process or transfer function (numerator degree above the
    denominator's, e.g. ``deg B > deg A``) and for an observer polynomial ``A0`` of too low a
    degree in the pole-placement design of Section IV-B (``deg S > deg R``).
    """


class CompatibilityError(DeriveError):
    """A reference model is incompatible with the process (pole excess, zeros)."""


class ShapeError(DeriveError):
    """A matrix argument has the wrong shape (e.g. a non-SISO system where SISO is required)."""


def check_number_or_symbol(name: str, value) -> sp.Expr:
    """Return ``value`` as a SymPy expression or raise :class:`TypeError` naming ``name``.

    Parameters
    ----------
    name : str
        Argument name used in error messages.
    value : object
        A real number or a scalar SymPy expression (symbols allowed).

    Returns
    -------
    sympy.Expr
        ``sympify(value, strict=True)``.

    Raises
    ------
    TypeError
        When ``value`` is a bool, cannot be sympified or is not a scalar expression.
    SpecificationError
        When ``value`` is a number that is not real.
    """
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
    """Sympify ``value``; when it is numeric it must be > 0, else raise ``error`` naming ``name``.

    Parameters
    ----------
    name : str
        Argument name used in error messages.
    value : object
        A real number or a SymPy expression (a symbolic value is not checked).
    error : type, optional
        Exception class raised when the numeric value is not > 0 (default
        :class:`SpecificationError`).

    Returns
    -------
    sympy.Expr

    Raises
    ------
    TypeError, SpecificationError
        As :func:`check_number_or_symbol`.
    error
        When ``value`` is numeric and not > 0.
    """
    expr = check_number_or_symbol(name, value)
    if expr.is_number and not bool(expr > 0):
        raise error(f"{name}: must be > 0, got {value!r}")
    return expr


def check_open_interval(name: str, value, low, high, *, error=SpecificationError) -> sp.Expr:
    """Sympify ``value``; when numeric it must lie in the open interval (low, high).

    Parameters
    ----------
    name : str
        Argument name used in error messages.
    value : object
        A real number or a SymPy expression (a symbolic value is not checked).
    low, high : number
        Bounds of the open interval.
    error : type, optional
        Exception class raised when the numeric value is outside (default
        :class:`SpecificationError`).

    Returns
    -------
    sympy.Expr

    Raises
    ------
    TypeError, SpecificationError
        As :func:`check_number_or_symbol`.
    error
        When ``value`` is numeric and not in ``(low, high)``.
    """
    expr = check_number_or_symbol(name, value)
    if expr.is_number and not (bool(expr > low) and bool(expr < high)):
        raise error(f"{name}: must be in ({low}, {high}), got {value!r}")
    return expr


def check_matrix(name: str, value, *, rows=None, cols=None, square=False) -> sp.Matrix:
    """Return ``value`` as an immutable-safe copy of a SymPy ``Matrix`` with the expected shape.

    ``value`` may be a SymPy matrix, a nested sequence or any object that ``sp.Matrix``
    accepts (a scalar becomes a 1x1 matrix). ``rows``/``cols`` fix a dimension, ``square``
    requires ``rows == cols``.

    Parameters
    ----------
    name : str
        Argument name used in error messages.
    value : object
        Matrix-like value.
    rows, cols : int, optional
        Required number of rows / columns.
    square : bool, optional
        Require a square matrix.

    Returns
    -------
    sympy.Matrix
        A new copy (the caller's matrix is never modified).

    Raises
    ------
    TypeError
        When ``value`` is not matrix-like (including a bool or str) or an entry is not a
        scalar expression, naming ``name``.
    ShapeError
        On a shape mismatch, naming ``name``.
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
    when it cancels to a polynomial.

    Parameters
    ----------
    name : str
        Argument name used in error messages.
    value : number, sympy.Expr or sympy.Poly
        The polynomial.
    var : sympy.Symbol
        The polynomial variable (e.g. the shift operator ``q``).

    Returns
    -------
    sympy.Expr
        The expanded expression.

    Raises
    ------
    TypeError
        When ``var`` is not a SymPy Symbol, or, naming ``name``, when ``value`` is not a
        polynomial in ``var`` (e.g. ``1/q`` or ``sin(q)``).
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
    """Return ``value`` as an ``int`` >= 0; TypeError for non-integers, ``error`` if negative.

    Parameters
    ----------
    name : str
        Argument name used in error messages.
    value : int-like
        Any object with ``__index__`` (not a bool).
    error : type, optional
        Exception class raised for a negative value (default :class:`DegreeError`).

    Returns
    -------
    int

    Raises
    ------
    TypeError
        When ``value`` is a bool or not an integer.
    error
        When ``value < 0``.
    """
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


# --------------------------------------------------------------------------- float inputs
def _float_to_rational(value: sp.Float) -> sp.Rational:
    """The rational a Float prints as (``0.3 -> 3/10``, ``1e-14 -> 1/10**14``).

    The decimal digits of the Float's own precision (15 for a Python float), so that data
    typed as decimals keeps its exact meaning and float round-off in the 16th-17th digit
    (``0.1 + 0.2``) is dropped. The relative change is below ``10**-precision``.
    """
    return sp.Rational(str(value))


def _digits(value: sp.Float) -> int:
    return max(15, sp.Float(value)._prec * 3 // 10)


def _rationalize(value, found: list):
    """``value`` with every float replaced (nested lists, tuples, matrices, Poly, expressions)."""
    if value is None or isinstance(value, (bool, int, str)):
        return value
    if isinstance(value, float):  # also numpy.float64
        if not math.isfinite(value):
            return value  # nan/inf: left to the caller's validation
        f = sp.Float(value)
        found.append(_digits(f))
        return _float_to_rational(f)
    if isinstance(value, (list, tuple)):
        items = [_rationalize(v, found) for v in value]
        return type(value)(items) if isinstance(value, tuple) else items
    if isinstance(value, sp.Poly):
        expr = value.as_expr()
        return _rationalize(expr, found) if expr.has(sp.Float) else value
    if isinstance(value, sp.MatrixBase):
        if not value.has(sp.Float):
            return value
        return value.applyfunc(lambda e: _rationalize(e, found))
    if isinstance(value, sp.Basic):
        floats = value.atoms(sp.Float)
        if not floats:
            return value
        found.extend(_digits(f) for f in floats)
        return value.xreplace({f: _float_to_rational(f) for f in floats})
    if hasattr(value, "tolist") and hasattr(value, "dtype"):  # numpy arrays and scalars
        if getattr(value.dtype, "kind", "") == "f":
            return _rationalize(value.tolist(), found)
        return value
    return value


def rationalize_floats(*values):
    """Replace every float in ``values`` by the rational it prints as.

    Parameters
    ----------
    *values : object
        Arguments of a public ``derive`` function: numbers, SymPy expressions, matrices,
        polynomials, nested sequences or NumPy arrays (anything else is passed through, so
        that the function's own validation reports it).

    Returns
    -------
    values : tuple
        The arguments with floats replaced by rationals (an argument without floats is
        returned unchanged, the same object).
    digits : int or None
        ``None`` when no argument holds a float (exact inputs: nothing was changed);
        otherwise the number of significant digits of the results (the largest precision of
        the floats, at least 15).

    Notes
    -----
    ``derive`` solves float problems exactly: the floats are read as the decimals they print
    as, the problem is solved in exact arithmetic, and :func:`float_result` rounds the exact
    answer back to floats. A repeated root or a common factor that is exact in the decimal
    data is then exact in the computation, instead of being split by round-off.
    """
    found: list = []
    out = tuple(_rationalize(v, found) for v in values)
    return out, (max(found) if found else None)


def float_result(value, digits: int):
    """The exact result ``value`` rounded to ``digits`` significant digits (Floats).

    Expressions, matrices, tuples and lists are converted elementwise; other objects (ints,
    symbols, strings) are returned unchanged. A numeric value whose imaginary part is
    round-off of an exactly real expression (conjugate ``CRootOf`` terms) is returned real.
    """
    if isinstance(value, sp.MatrixBase):
        return value.applyfunc(lambda e: float_result(e, digits))
    if isinstance(value, (list, tuple)):
        items = [float_result(v, digits) for v in value]
        return type(value)(items) if isinstance(value, tuple) else items
    if not isinstance(value, sp.Expr) or isinstance(value, sp.Symbol):
        return value
    out = value.evalf(digits)
    if out.is_number and out.has(sp.I):
        re, im = out.as_real_imag()
        if abs(im) <= sp.Float(10) ** (5 - digits) * abs(re):
            out = re
    return out


def float_fields(result, digits: int):
    """A frozen dataclass ``result`` with its expressions and matrices rounded to ``digits``.

    Symbols, strings, dicts and other fields are kept as they are.
    """
    changes = {}
    for f in dataclasses.fields(result):
        value = getattr(result, f.name)
        if isinstance(value, (sp.Expr, sp.MatrixBase, tuple)) and not isinstance(value, sp.Symbol):
            changes[f.name] = float_result(value, digits)
    return dataclasses.replace(result, **changes)
