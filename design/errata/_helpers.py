"""Shared arithmetic of the errata computations: printed values, precision, rounding, roots.

``_P(key)`` / ``_where(key)`` read the paper's printed values from the table
(:data:`design.errata.table.PRINTED`); numbers are compared at the precision they are
printed with (:func:`_agree_printed`).
"""

from __future__ import annotations

import math

from design.errata.table import PRINTED

__all__ = ["_P", "_where", "_decimals", "_agree_printed", "_r", "_fmt", "_num", "_exact",
           "_overshoot_pct", "_roots", "_printed_matches", "_proportional_plant_inertia",
           "_disturbance_text", "_list"]


def _P(key: str):
    return PRINTED[key]["value"]


def _where(key: str) -> str:
    return PRINTED[key]["where"]


def _decimals(x: float) -> int:
    text = repr(float(x))
    if "e" in text or "E" in text:
        mant, exp = text.lower().split("e")
        d = len(mant.split(".")[1]) if "." in mant else 0
        return max(0, d - int(exp))
    return len(text.split(".")[1].rstrip("0")) if "." in text else 0


def _agree_printed(printed, derived) -> bool:
    """Numbers agree when ``derived`` rounds to ``printed`` at the printed number of decimals."""
    if isinstance(printed, (tuple, list)):
        return len(printed) == len(derived) and all(_agree_printed(p, d) for p, d in zip(printed, derived))
    p, d = float(printed), float(derived)
    tol = 0.5 * 10.0 ** (-_decimals(p))
    return abs(d - p) <= tol * (1 + 1e-9) + 1e-12


def _r(x, digits: int = 6):
    """Round a float (or nested) for readable JSON, keeping ``digits`` significant digits."""
    if isinstance(x, (tuple, list)):
        return [_r(v, digits) for v in x]
    x = float(x)
    if x == 0 or not math.isfinite(x):
        return 0.0 if x == 0 else x
    return float(f"{x:.{digits}g}")


def _fmt(x) -> str:
    if isinstance(x, float):
        return f"{x:.5g}"
    if isinstance(x, (list, tuple)):
        return "[" + ", ".join(_fmt(v) for v in x) + "]"
    if isinstance(x, dict):
        return ", ".join(f"{k} = {_fmt(v)}" for k, v in x.items())
    return str(x)


def _num(expr, subs=None) -> float:
    from design.gains import _num as num

    return num(expr, subs)


def _exact(value):
    from design.gains import _exact as ex

    return ex(value)


def _overshoot_pct(zeta: float) -> float:
    """PO (%) of a second-order loop with damping ``zeta`` (derive.specs, Eq. 11 corrected)."""
    from derive.specs import overshoot_from_damping

    if zeta >= 1:
        return 0.0
    return _num(overshoot_from_damping(_exact(zeta)))


def _roots(coeffs) -> list[complex]:
    import sympy as sp

    x = sp.Dummy("x")
    return sorted((complex(r) for r in sp.Poly([_exact(c) for c in coeffs], x).nroots(n=15)),
                  key=lambda z: (z.real, -z.imag))


def _printed_matches(printed: dict, keys, result, loc: dict) -> dict[str, bool]:
    """``{key: printed formula == result.key}`` (SymPy strings parsed with ``loc``; simplify)."""
    import sympy as sp

    return {k: sp.simplify(sp.sympify(printed[k], locals=loc) - getattr(result, k)) == 0
            for k in keys}


def _proportional_plant_inertia(params) -> tuple:
    """Inertias of the plant the proportional scenario simulates (Section V-A, E3)."""
    _, rec = params.scenario_of("proportional")
    inertia = rec.plant_inertia if rec is not None else None
    return tuple(inertia) if inertia is not None else tuple(params.plant.inertia)


def _disturbance_text(params) -> str:
    """The Section V-E disturbance of the parameter set, e.g. ``1 N m on pitch at t = 30 s``."""
    _, rec = params.scenario_of("mrac_dr")
    d = rec.disturbance if rec is not None else None
    if d is None:
        return "no disturbance"
    return f"{d.torque_nm:g} N m on the {d.axis} torque at t = {d.time_s:g} s"


def _list(values) -> str:
    return "[" + ", ".join(f"{v:g}" for v in values) + "]"
