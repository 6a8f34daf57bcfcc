"""Helpers shared by the codegen module specs: cached plant models, polynomial coefficients,
residual checks (a reconstruction must agree with its derive field)."""

from __future__ import annotations

import functools

import sympy as sp

from design.codegen.base import CodegenError

__all__ = ["_cached", "_plant_models", "_sym", "_coeffs_desc", "_is_zero", "_verify"]


def _cached(fn):
    return functools.lru_cache(maxsize=None)(fn)


@_cached
def _plant_models():
    from derive.linearize import decouple, linearize
    from derive.rigid_body import rigid_body_model

    model = rigid_body_model()
    linear = linearize(model)
    axes = decouple(linear)
    return model, linear, axes


def _sym(name, **assumptions):
    return sp.Symbol(name, **assumptions)


def _coeffs_desc(expr, var, degree):
    """Descending coefficients of a polynomial of exactly ``degree`` (zero-padded)."""
    poly = sp.Poly(sp.expand(expr), var)
    coeffs = poly.all_coeffs()
    if len(coeffs) - 1 > degree:
        raise CodegenError(f"{expr}: degree {len(coeffs) - 1} exceeds the expected {degree}")
    return [sp.S.Zero] * (degree + 1 - len(coeffs)) + coeffs


def _is_zero(expr) -> bool:
    expr = sp.expand(expr)
    return expr == 0 or sp.cancel(expr) == 0


def _verify(name, residuals):
    """Every residual must simplify to 0 (reconstructions must agree with derive fields)."""
    for k, r in enumerate(residuals):
        if not _is_zero(r):
            raise CodegenError(f"{name}: reconstruction disagrees with derive (residual {k}: {r})")
