"""The paper's discrepancies and our interpretation choices, with stable ids (``hover-design errata``).

Every :class:`Erratum` sets a value *printed* in the paper (quoted in :data:`PRINTED`, the only
place where the paper's numbers appear in the code) against a value *derived* with
:mod:`derive` under the paper's stated assumptions, and -- where one exists -- the assumption
that *reproduces* the printed value, also computed. ``agrees`` tells whether the printed
claim holds (numbers compared at the precision they are printed with).

Every :class:`Interpretation` names a point the paper leaves open (what it says, what is left
open), the reading this project uses by default (read from the parameter set) and the keys that
select the alternatives.

Ids are stable (the report of ``hover-sim paper``, the README and the docstrings cite them):

``E1`` ... ``E12``
    Discrepancies in the paper. A letter suffix (``E2a``, ``E2b``, ...) marks the separate
    checks of one discrepancy; ``E2`` cites them all.
``C1`` ... ``C10``
    Checks of printed equations that hold (they would become discrepancies if they did not).
``I1`` ... ``I9``
    Interpretation choices.

Inputs: the paper's stated specifications that the parameter set deliberately overrides (e.g.
Section IV-A's PO 20 %, which ``paper.toml`` replaces by the authors' 10 % to reproduce the
figures, I2) come from :data:`PRINTED`; everything the parameter set holds (Tables I-IV, the STR
settings, the reproducing assumptions of E2, E3, E9, E10) comes from ``params``, so
``--config`` changes the computed side. ``--format markdown`` explains each entry: what the
paper prints, what follows, what we chose.
"""

from __future__ import annotations

import json
import math
import textwrap
from dataclasses import dataclass, fields
from functools import lru_cache
from typing import Any

from design.parameters import AXES, ParameterSet

__all__ = ["PRINTED", "STATED", "ERRATUM_IDS", "INTERPRETATION_IDS", "Erratum",
           "Interpretation", "compute_errata", "compute_interpretations", "render_errata"]

# ============================================================================ printed data
#: Values and formulas AS PRINTED in the paper (Daoud, Haddad, Khalife, "Adaptive Control of
#: the Quanser 3DOF Hover"), each with the equation/table it is quoted from. This is data to
#: compare against, never used as a result. Formulas are SymPy-parsable strings in the
#: paper's own notation (``I`` = the axis inertia, ``q`` shift operator).
PRINTED: dict[str, dict[str, Any]] = {
    "po_formula": {"where": "Eq. 11", "value": "exp(zeta*pi/sqrt(1 - zeta**2))"},
    "specs_iv_a": {"where": "Section IV-A", "value": {"po_pct": 20.0, "ts_s": 1.0}},
    "poles": {"where": "Eq. 12", "value": (-4.0, 7.8079)},
    "K_pitch": {"where": "Eq. 14", "value": (2.527, 0.442)},
    "K_roll": {"where": "Eq. 16", "value": (2.527, 0.442)},
    "K_yaw": {"where": "Eq. 18", "value": (5.036, 0.88)},
    "table_I": {"where": "Table I", "value": (0.0552, 0.0552, 0.1104)},
    "va_inertia": {"where": "Section V-A", "value": (0.0235, 0.0494, 0.6121)},
    "va_claim": {"where": "Section V-A", "value": "there is an overshoot for all responses"},
    "eq6": {"where": "Eq. 6", "value": (
        "(I_y - I_z)/I_x*theta_dot*psi_dot + tau_x/I_x + tau_wx/I_x",
        "(I_z - I_x)/I_y*phi_dot*psi_dot + tau_y/I_y + tau_wy/I_y",
        "(I_x - I_y)/I_z*phi_dot*theta_dot + tau_z/I_z + tau_wz/I_z",
    )},
    "eq20": {"where": "Eq. 20", "value": "(h**2/(2*I)*q + h**2/(2*I))/(q**2 - 2*q + 1)"},
    "eq21": {"where": "Eq. 21", "value": {"h": 0.5, "b0_times_I": 0.125, "b1_times_I": 0.125,
                                          "a1": -2.0, "a2": 1.0}},
    "eq23": {"where": "Eq. 23", "value": {"omega": 1.0, "zeta": 0.7, "bm0": 0.1761,
                                          "am1": -1.3205, "am2": 0.4966}},
    "deg_A0": {"where": "Eq. 24-29, MDPP step 2", "value": {"formula": "deg A - deg B - 1", "deg": 0}},
    "eq25": {"where": "Eq. 25", "value": "A*R + B*S = A0*Am"},
    "eq27": {"where": "Eq. 26-27", "value": {
        "R": "q + b1/b0", "S": "(am1 - a1)/b0*q + (am2 - a2)/b0", "T": "bm0/b0*q",
        "Bm_prime": "bm0/b0*q", "R_nominal": "q + 1"}},
    "eq61": {"where": "Eq. 61", "value": "[y(t-1), y(t-2), u(t-1), u(t-2)]"},
    "eq62": {"where": "Eq. 62", "value": "epsilon = y(t) - beta(t)^T theta(t-1)^T"},
    "fig15": {"where": "Section V-B, Fig. 15", "value": 1e-13},
    "eq30": {"where": "Eq. 30", "value": "[phi_dot, phi_ddot]"},
    "eq33": {"where": "Eq. 33", "value": "u = M u_c - L x, M = theta_1, L = (theta_2 theta_3)^T"},
    "eq36": {"where": "Eq. 36", "value": ("I*bm0", "I*am2", "I*am1")},
    "eq37": {"where": "Eq. 37", "value": "A_m e + [[0, 0], [-theta~2/I, -theta~3/I]] x + [0, theta~1/I] u"},
    "eq39": {"where": "Eq. 39", "value": (("0", "0", "0"), ("u_c/I", "-x1/I", "-x2/I"))},
    "eq42": {"where": "Eq. 42", "value": "-1/2 e^T Q e + theta~^T (Gamma^-1 theta~' + Psi^T P e)"},
    "eq50": {"where": "Eq. 50", "value": {
        "r1": "2*zeta*wn + a0", "s0": "(2*zeta*wn*a0 + wn**2)/b0", "s1": "a0*wn**2/b0",
        "t0": "wn**2/b0", "t1": "a0*wn**2/b0"}},
    "eq53": {"where": "Eq. 53-54", "value": "eta = -(1/P1 u + phi^T theta), phi = (1/P)[u, s y, y, -s u_c, -u_c]"},
    "eq54_r1p": {"where": "Eq. 54", "value": "theta = [r1', s0, s1, t0, t1] (r1' not defined)"},
    "eq58": {"where": "Eq. 58", "value": "d_hat' = +gamma_d e, gamma_d > 0 (scalar)"},
    "table_IV_gamma_d": {"where": "Table IV", "value": (5.0, 5.0)},
}


# ============================================================================ result type
@dataclass(frozen=True)
class Erratum:
    """One discrepancy (or check) of the paper, computed live.

    Attributes
    ----------
    id : str
        Stable id: ``"E1"`` ... for discrepancies (``"E2a"``, ``"E2b"``: checks of one
        discrepancy), ``"C1"`` ... for checks of printed equations that hold.
    kind : str
        ``"erratum"`` (an ``E`` id) or ``"check"`` (a ``C`` id); fixed per id, while
        ``agrees`` is computed.
    title : str
        One line naming the discrepancy or check.
    where : str
        Equation, table or section, e.g. ``"Eq. 11"``.
    summary : str
        One or two sentences with the computed numbers.
    printed : object
        The value as printed in the paper (from :data:`PRINTED`), JSON-able.
    derived : object
        The value derived with the stated assumptions, JSON-able.
    reproduced_by : dict or None
        ``{"assumption": str, "value": ...}``: what reproduces the printed value (computed),
        or None.
    agrees : bool
        True when the printed value/claim holds at its printed precision.
    choice : str
        What this project uses, naming the parameter keys (their current values) where the
        parameter set decides.
    """

    id: str
    kind: str
    title: str
    where: str
    summary: str
    printed: Any
    derived: Any
    reproduced_by: Any
    agrees: bool
    choice: str

    def to_dict(self) -> dict[str, Any]:
        """JSON-able dict of the fields."""
        return {f.name: _plain(getattr(self, f.name)) for f in fields(self)}


@dataclass(frozen=True)
class Interpretation:
    """A point the paper leaves open, and the reading this project uses.

    Attributes
    ----------
    id : str
        Stable id ``"I1"`` ...
    title : str
        One line naming the choice.
    where : str
        Section, table or equation concerned.
    paper : str
        What the paper says (quoted or closely paraphrased from :data:`STATED`).
    open : str
        What it leaves open, or what follows from an erratum.
    chosen : str
        The default reading, with the parameter keys and their current values.
    alternatives : str
        The other readings and how to select them.
    keys : tuple of str
        Parameter keys that select the reading (``section.key``).
    kind : str
        Always ``"interpretation"`` (so that a JSON list of errata and interpretations can
        be told apart item by item).
    """

    id: str
    title: str
    where: str
    paper: str
    open: str
    chosen: str
    alternatives: str
    keys: tuple
    kind: str = "interpretation"

    def to_dict(self) -> dict[str, Any]:
        """JSON-able dict of the fields."""
        return {f.name: _plain(getattr(self, f.name)) for f in fields(self)}


def _plain(v):
    if isinstance(v, tuple):
        return [_plain(x) for x in v]
    if isinstance(v, list):
        return [_plain(x) for x in v]
    if isinstance(v, dict):
        return {str(k): _plain(x) for k, x in v.items()}
    if isinstance(v, float) and v == 0:
        return 0.0
    return v


# ============================================================================ helpers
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


# ============================================================================ the errata
def _e_po_formula(params):
    import sympy as sp
    from derive.specs import damping_from_overshoot, overshoot_from_damping

    po = _P("specs_iv_a")["po_pct"]
    zeta = damping_from_overshoot(_exact(po))
    z = sp.Symbol("zeta", positive=True)
    printed_formula = sp.sympify(_P("po_formula"), locals={"zeta": z})
    as_printed = _num(printed_formula.xreplace({z: zeta}))
    corrected = _num(overshoot_from_damping(zeta)) / 100
    return dict(
        where=_where("po_formula"),
        summary=(f"The overshoot formula lacks its minus sign. At the damping of a {po:g} % "
                 f"overshoot (zeta = {_num(zeta):.5g}) the printed formula gives PO = "
                 f"{as_printed:.5g} ({100 * as_printed:.4g} %, i.e. 1/PO), impossible for a "
                 f"fraction; exp(-zeta pi / sqrt(1 - zeta^2)) gives {corrected:.5g}."),
        printed=f"PO = {_P('po_formula')}",
        derived={"zeta": _r(_num(zeta)), "po_printed_formula": _r(as_printed), "po": _r(corrected)},
        reproduced_by=None,
        agrees=abs(as_printed - po / 100) < 1e-9,
    )


def _e_poles(params):
    from design.gains import _spec

    spec = _P("specs_iv_a")
    zeta, wn, poles = _spec(spec["po_pct"], spec["ts_s"])
    p = complex(poles[0])
    derived = (p.real, p.imag)
    return dict(
        where=_where("poles"),
        summary=(f"The stated poles follow from PO {spec['po_pct']:g} %, Ts {spec['ts_s']:g} s: "
                 f"zeta = {_num(zeta):.5g}, wn = {_num(wn):.5g} rad/s, "
                 f"poles {p.real:.5g} +/- j{p.imag:.5g}."),
        printed=list(_P("poles")), derived=_r(derived, 8), reproduced_by=None,
        agrees=_agree_printed(_P("poles"), derived),
    )


def _k_at(axis: str, po: float, ts: float, inertia: float):
    from design.gains import _proportional_symbolic, _spec, _axes

    Z, W, fbs = _proportional_symbolic()
    zeta, wn, _ = _spec(po, ts)
    ax = _axes()[axis]
    subs = {Z: zeta, W: wn, ax.inertia: _exact(inertia)}
    return tuple(_num(k, subs) for k in fbs[axis].K)


def _e_gains(params, axes: tuple[str, ...], key: str):
    spec = _P("specs_iv_a")
    p = params.proportional
    i = AXES.index(axes[0])
    I_table = params.plant.inertia[i]
    derived = _k_at(axes[0], spec["po_pct"], spec["ts_s"], I_table)
    repro = _k_at(axes[0], p.po_pct, p.ts_s, p.design_inertia[i])
    table_repro = _k_at(axes[0], p.po_pct, p.ts_s, I_table)
    printed = _P(key)
    ok = _agree_printed(printed, repro)
    names = "/".join(axes)
    extra = ""
    if p.design_inertia[i] != I_table:
        extra = (f" With PO {p.po_pct:g} % and the Table I inertia {I_table:g} the gain would be "
                 f"[{table_repro[0]:.4g}, {table_repro[1]:.4g}], so the printed values also use "
                 f"I = {p.design_inertia[i]:g}.")
    return dict(
        where=_where(key),
        summary=(f"{names}: the stated poles (PO {spec['po_pct']:g} %, Ts {spec['ts_s']:g} s) with "
                 f"I = {I_table:g} give K = I [wn^2, 2 zeta wn] = [{derived[0]:.4g}, {derived[1]:.4g}], "
                 f"not the printed [{printed[0]:g}, {printed[1]:g}]; PO {p.po_pct:g} %, "
                 f"Ts {p.ts_s:g} s on I = {p.design_inertia[i]:g} gives "
                 f"[{repro[0]:.4g}, {repro[1]:.4g}]" + (" (reproduces)." if ok else " (does not reproduce).")
                 + extra),
        printed=list(printed), derived=_r(derived),
        reproduced_by={"assumption": f"PO = {p.po_pct:g} %, Ts = {p.ts_s:g} s, I = {p.design_inertia[i]:g} "
                                     "(proportional.po_pct, proportional.design_inertia)",
                       "value": _r(repro)},
        agrees=_agree_printed(printed, derived),
    )


def _e_plant_inertia(params):
    import sympy as sp
    from design.gains import _axis_plant_matrices

    p = params.proportional
    table = params.plant.inertia
    printed = _P("va_inertia")
    zetas, pos = [], []
    for i, name in enumerate(AXES):
        K = _k_at(name, p.po_pct, p.ts_s, p.design_inertia[i])
        A, B, _ = _axis_plant_matrices(name, printed[i])
        closed = sp.Matrix(A) - sp.Matrix(B) * sp.Matrix([list(K)])
        x = sp.Dummy("x")
        c = [_num(v) for v in closed.charpoly(x).all_coeffs()]  # x^2 + c1 x + c0
        wn = math.sqrt(c[2])
        zeta = c[1] / (2 * wn)
        zetas.append(zeta)
        pos.append(_overshoot_pct(zeta))
    none = [AXES[i] for i, v in enumerate(pos) if v == 0.0]
    small = [AXES[i] for i, v in enumerate(pos) if 0.0 < v < 1.0]
    notes = ([f"fails for {', '.join(none)}"] if none else []) + (
        [f"holds only marginally for {', '.join(small)}"] if small else [])
    claim = (f"so the claim '{_P('va_claim')}' " + " and ".join(notes) + "."
             if notes else f"consistent with the claim '{_P('va_claim')}'.")
    return dict(
        where=_where("va_inertia"),
        summary=(f"Section V-A simulates plants with the 'wrong' inertias {_fmt(list(printed))}, not "
                 f"Table I's {_fmt(list(table))}; with the gains of PO {p.po_pct:g} %, Ts {p.ts_s:g} s "
                 f"designed on {_fmt(list(p.design_inertia))} the loops have zeta = "
                 f"{_fmt(_r(zetas, 3))} and PO = {_fmt(_r(pos, 3))} % (pitch, roll, yaw), " + claim),
        printed=list(printed),
        derived={"table_I": list(table), "design_inertia": list(p.design_inertia),
                 "closed_loop_zeta": _r(zetas), "closed_loop_po_pct": _r(pos)},
        reproduced_by={"assumption": "design on proportional.design_inertia, plant with "
                                     "the proportional scenario's plant inertias (authors' "
                                     "script)",
                       "value": list(_proportional_plant_inertia(params))},
        agrees=_agree_printed(printed, table),
    )


def _e_eq6(params):
    import sympy as sp
    from derive import symbols as S
    from derive.rigid_body import rigid_body_model

    model = rigid_body_model()
    names = {str(x): x for x in (*S.INERTIAS, *S.STATE, *S.INPUTS, *S.DISTURBANCES)}
    printed = [sp.sympify(e, locals=names) for e in _P("eq6")]
    residual = [sp.simplify(a - b) for a, b in zip(model.accelerations, printed)]
    ok = all(r == 0 for r in residual)
    return dict(
        where=_where("eq6"),
        summary=("Euler's equation for a diagonal inertia (Eq. 1-2) gives the accelerations "
                 "printed in Eq. 5-6 (residual " + ("zero" if ok else "nonzero") + ")."),
        printed=list(_P("eq6")), derived=[str(a) for a in model.accelerations],
        reproduced_by=None, agrees=ok,
    )


def _e_eq20_21(params):
    import sympy as sp
    from derive.symbols import q
    from design.gains import _sampled_plant

    I, h, ptf, _ = _sampled_plant()
    printed = sp.sympify(_P("eq20"), locals={"I": I, "h": h, "q": q})
    ok20 = sp.simplify(printed - ptf.expr) == 0
    v = _P("eq21")
    subs = {h: _exact(v["h"])}
    derived = {"b0_times_I": _num(ptf.numerator[0] * I, subs), "b1_times_I": _num(ptf.numerator[1] * I, subs),
               "a1": _num(ptf.denominator[1], subs), "a2": _num(ptf.denominator[2], subs)}
    printed21 = [v[k] for k in derived]
    ok21 = _agree_printed(printed21, list(derived.values()))
    return dict(
        where="Eq. 20-21",
        summary=(f"The ZOH pulse transfer function of 1/(I s^2) is {ptf.expr} (Eq. 20 "
                 + ("agrees" if ok20 else "differs") + f"); for h = {v['h']:g} s: b0 = b1 = "
                 f"{derived['b0_times_I']:.5g}/I, a1 = {derived['a1']:g}, a2 = {derived['a2']:g} "
                 "(Eq. 21 " + ("agrees" if ok21 else "differs") + ")."),
        printed={"H": _P("eq20"), **{k: v[k] for k in derived}},
        derived={"H": str(ptf.expr), **{k: _r(x) for k, x in derived.items()}},
        reproduced_by=None, agrees=bool(ok20 and ok21),
    )


def _e_eq23(params):
    from design.gains import _discrete_reference_symbolic
    from derive.symbols import h

    v = _P("eq23")
    OM, ZE, dref = _discrete_reference_symbolic()
    subs = {OM: _exact(v["omega"]), ZE: _exact(v["zeta"]), h: _exact(_P("eq21")["h"])}
    derived = [_num(dref.bm0, subs), _num(dref.am1, subs), _num(dref.am2, subs)]
    printed = [v["bm0"], v["am1"], v["am2"]]
    return dict(
        where=_where("eq23"),
        summary=(f"Sampling the poles of s^2 + 2 zeta omega s + omega^2 (omega = {v['omega']:g}, "
                 f"zeta = {v['zeta']:g}, h = {_P('eq21')['h']:g} s) with unity static gain gives "
                 f"{derived[0]:.4f} q / (q^2 {derived[1]:+.4f} q {derived[2]:+.4f})."),
        printed=printed, derived=_r(derived), reproduced_by=None,
        agrees=_agree_printed(printed, derived),
    )


def _istr_cancel():
    from design.gains import _istr_symbolic

    return _istr_symbolic("cancel")


def _nominal_istr_subs(params, axis_index: int):
    """Estimates and reference model at the nominal pitch plant of the parameter set."""
    from design.gains import _discrete_reference_symbolic, _sampled_plant

    (a1, a2, b0, b1, am1, am2, bm0, ao), d = _istr_cancel()
    I, h, ptf, _ = _sampled_plant()
    p = params.istr
    psubs = {I: _exact(params.plant.inertia[axis_index]), h: _exact(p.h_s)}
    OM, ZE, dref = _discrete_reference_symbolic()
    rsubs = {OM: _exact(p.omega), ZE: _exact(p.zeta), h: _exact(p.h_s)}
    return {a1: ptf.denominator[1].xreplace(psubs), a2: ptf.denominator[2].xreplace(psubs),
            b0: ptf.numerator[0].xreplace(psubs), b1: ptf.numerator[1].xreplace(psubs),
            am1: dref.am1.xreplace(rsubs), am2: dref.am2.xreplace(rsubs),
            bm0: dref.bm0.xreplace(rsubs), ao: _exact(p.observer_pole)}


def _e_deg_A0(params):
    from design.gains import _istr_symbolic

    _, d = _istr_cancel()
    _, dn = _istr_symbolic("nocancel")
    deg = d.degrees
    printed = _P("deg_A0")
    formula = deg["A"] - deg["B"] - 1
    aw = 2 * deg["A"] - deg["Am"] - deg["Bplus"] - 1
    nd = dn.degrees
    return dict(
        where=_where("deg_A0"),
        summary=(f"MDPP gives deg A0 = 2 deg A - deg Am - deg B+ - 1 = {aw} (Astrom & Wittenmark); "
                 f"the printed deg A - deg B - 1 = {formula} is that formula specialised to "
                 f"deg Am = deg A and B+ = B/b0, so it holds for the paper's design (the "
                 f"non-cancelling design needs deg A0 = {nd['A0']})."),
        printed=printed, derived={"deg_A0": deg["A0"], "deg_A0_nocancel": nd["A0"]},
        reproduced_by=None, agrees=printed["deg"] == deg["A0"],
    )


def _e_eq25(params):
    import sympy as sp
    from derive.symbols import q

    syms, d = _istr_cancel()
    residual = sp.factor(d.eq25_residual)
    consistent = sp.expand(d.A * d.R_prime + d.Bminus * d.S - d.A0 * d.Am)
    subs = _nominal_istr_subs(params, 0)
    from design.gains import _coeffs

    nominal = _coeffs(d.eq25_residual, q, subs)
    return dict(
        where=_where("eq25"),
        summary=(f"With R = R' B+ the printed A R + B S = A0 Am leaves the residual {residual} "
                 f"(degree {sp.degree(sp.expand(d.eq25_residual), q)}; at the nominal pitch plant "
                 f"its coefficients are {_fmt(_r(nominal, 5))}); the degree-consistent "
                 "A R' + B- S = A0 Am, which gives Eq. 26, has residual "
                 f"{consistent}."),
        printed=_P("eq25"), derived={"residual": str(residual), "residual_nominal_pitch": _r(nominal)},
        reproduced_by={"assumption": "A R' + B- S = A0 Am (R = R' B+)", "value": str(consistent)},
        agrees=sp.expand(d.eq25_residual) == 0,
    )


def _e_eq26_27(params):
    import sympy as sp
    from derive.symbols import q

    (a1, a2, b0, b1, am1, am2, bm0, ao), d = _istr_cancel()
    loc = {"a1": a1, "a2": a2, "b0": b0, "b1": b1, "am1": am1, "am2": am2, "bm0": bm0, "q": q}
    v = _P("eq27")
    checks = _printed_matches(v, ("R", "S", "T", "Bm_prime"), d, loc)
    subs = _nominal_istr_subs(params, 0)
    R_nom = sp.expand(d.R.xreplace(subs))
    checks["R_nominal"] = sp.expand(R_nom - sp.sympify(v["R_nominal"], locals=loc)) == 0
    ok = all(checks.values())
    return dict(
        where=_where("eq27"),
        summary=("The cancelling minimum-degree design gives R = " + str(d.R) + ", S = " + str(d.S)
                 + ", T = " + str(d.T) + ": Eq. 26-27 (and steps 4-8) "
                 + ("agree" if ok else "differ: " + ", ".join(k for k, c in checks.items() if not c))
                 + f"; at the nominal plant R = {R_nom}."),
        printed=dict(v), derived={"R": str(d.R), "S": str(d.S), "T": str(d.T),
                                  "Bm_prime": str(d.Bm_prime), "R_nominal": str(R_nom)},
        reproduced_by=None, agrees=ok,
    )


def _e_unit_circle(params):
    import sympy as sp
    from derive.symbols import q
    from design.gains import _istr_symbolic, _coeffs, format_polynomial

    _, d = _istr_cancel()
    subs = _nominal_istr_subs(params, 0)
    R = _coeffs(d.R, q, subs)
    roots = _roots(R)
    mag = max(abs(r) for r in roots)
    # u_c -> u = A T / (A R + B S); step response's (-1)^k component from the residue at the root
    A, T = d.A.xreplace(subs), d.T.xreplace(subs)
    char = (d.A * d.R + d.B * d.S).xreplace(subs)
    root = sp.nsimplify(roots[0].real) if abs(roots[0].imag) < 1e-12 else None
    amplitude = None
    if root is not None:
        U = sp.cancel(A * T / char * q / (q - 1))  # unit step of u_c
        amplitude = abs(_num(sp.limit((q - root) * U / q, q, root)))  # coefficient of root**k
    _, dn = _istr_symbolic("nocancel")
    Rn = _coeffs(dn.R, q, subs)
    mag_n = max(abs(r) for r in _roots(Rn))
    return dict(
        where="Eq. 27 (step 8)",
        summary=(f"The cancelling design's R(q) = q + b1/b0 has its root at {_fmt(_r([roots[0].real]))[1:-1]} "
                 f"(|root| = {mag:.5g}): a controller pole on the unit circle, so u contains an undamped "
                 f"(-1)^k component (amplitude {amplitude:.4g} N m per rad of a u_c step for the nominal "
                 "pitch plant) that the output samples do not show, while the continuous output "
                 "ripples between samples. The non-cancelling design (A0 = "
                 f"{format_polynomial(_coeffs(dn.A0, q, subs), 'q')}) has |root of R| = {mag_n:.4g}."
                 if amplitude is not None else
                 f"R has |root| = {mag:.5g}."),
        printed=_P("eq27")["R_nominal"],
        derived={"R": list(R), "root": [_r(roots[0].real), _r(roots[0].imag)], "abs_root": _r(mag),
                 "u_alternating_amplitude_per_rad": _r(amplitude) if amplitude is not None else None,
                 "nocancel_R": _r(list(Rn)), "nocancel_abs_root": _r(mag_n)},
        reproduced_by=None, agrees=mag < 1 - 1e-12,
    )


def _true_arx(params, axis_index: int = 0):
    """``y(t)`` of the nominal sampled plant from ``A(q) y = B(q) u`` (Eq. 20-21)."""
    import sympy as sp
    from design.gains import _sampled_plant

    I, h, ptf, _ = _sampled_plant()
    subs = {I: _exact(params.plant.inertia[axis_index]), h: _exact(params.istr.h_s)}
    den = [c.xreplace(subs) for c in ptf.denominator]
    num = [c.xreplace(subs) for c in ptf.numerator]
    y1, y2, u1, u2 = sp.symbols("y1 y2 u1 u2", real=True)
    y = -den[1] * y1 - den[2] * y2 + num[0] * u1 + num[1] * u2
    return (y1, y2, u1, u2), y, [den[1], den[2], num[0], num[1]]


def _e_regressor(params):
    import sympy as sp
    from derive.estimation import regressor

    (y1, y2, u1, u2), y, theta = _true_arx(params)
    a1, a2, b0, b1 = sp.symbols("a1 a2 b0 b1")
    generic = -a1 * y1 - a2 * y2 + b0 * u1 + b1 * u2
    printed_beta = sp.Matrix([y1, y2, u1, u2])
    th_sym = sp.Matrix([a1, a2, b0, b1])
    res_generic = sp.expand(generic - (printed_beta.T * th_sym)[0, 0])
    res_nominal = sp.expand(y - (printed_beta.T * sp.Matrix(theta))[0, 0])
    corrected = sp.expand(y - (regressor(y1, y2, u1, u2).T * sp.Matrix(theta))[0, 0])
    flipped = sp.Matrix([-theta[0], -theta[1], theta[2], theta[3]])
    res_flipped = sp.expand(y - (printed_beta.T * flipped)[0, 0])
    return dict(
        where=_where("eq61"),
        summary=(f"On the true model y(t) = -a1 y(t-1) - a2 y(t-2) + b0 u(t-1) + b1 u(t-2), the "
                 f"printed regressor leaves y - beta^T theta = {res_generic} (nominal pitch: "
                 f"{res_nominal}); [-y(t-1), -y(t-2), u(t-1), u(t-2)] leaves {corrected}. "
                 "With the printed regressor RLS would fit [-a1, -a2, b0, b1] instead "
                 f"(residual {res_flipped})."),
        printed=_P("eq61"),
        derived={"regressor": "[-y(t-1), -y(t-2), u(t-1), u(t-2)]",
                 "printed_residual": str(res_generic), "printed_residual_nominal": str(res_nominal),
                 "corrected_residual": str(corrected)},
        reproduced_by={"assumption": "printed regressor with theta = [-a1, -a2, b0, b1]",
                       "value": str(res_flipped)},
        agrees=res_generic == 0,
    )


def _e_rls_frozen(params):
    import sympy as sp
    from derive.estimation import regressor, rls_update

    p = params.istr
    (y1s, y2s, u1s, u2s), yexpr, theta_true = _true_arx(params)
    # data: nominal pitch plant from rest, u(k) = 1 N m for k >= 0; y(0) = 0
    ys = [sp.Integer(0)]
    u = lambda k: sp.Integer(1) if k >= 0 else sp.Integer(0)  # noqa: E731
    for k in range(1, 3):
        ys.append(yexpr.xreplace({y1s: ys[k - 1], y2s: ys[k - 2] if k >= 2 else 0,
                                  u1s: u(k - 1), u2s: u(k - 2)}))
    phi = regressor(ys[1], ys[0], u(1), u(0))
    rls = rls_update(n=4)
    theta0 = [_exact(v) for v in p.theta0[0]]
    base = {**dict(zip(rls.theta, theta0)), **dict(zip(rls.phi, phi)), rls.lam: _exact(p.forgetting)}
    upper = [(r, c) for r in range(4) for c in range(r, 4)]  # P_entries order (row-major)
    for (i, j), sym in zip(upper, rls.P_entries):
        base[sym] = _exact(p.p0) if i == j else sp.Integer(0)
    true_subs = {**base, rls.y: ys[2]}
    eps = _num(rls.epsilon, true_subs)
    step = [_num(rls.theta_next[i] - rls.theta[i], true_subs) for i in range(4)]
    loop_y = (phi.T * sp.Matrix(theta0))[0, 0]  # authors' Simulink: "plant" output from the estimates
    loop_subs = {**base, rls.y: loop_y}
    eps_loop = _num(rls.epsilon, loop_subs)
    step_loop = [_num(rls.theta_next[i] - rls.theta[i], loop_subs) for i in range(4)]
    norm = math.sqrt(sum(s_ * s_ for s_ in step))
    return dict(
        where=_where("fig15"),
        summary=(f"On the real (nominal pitch) plant, one RLS step (lambda = {p.forgetting:g}, "
                 f"P0 = {p.p0:g} I, theta0 = {list(p.theta0[0])}, data of a 1 N m torque step from "
                 f"rest) has prediction error {eps:.4g} and moves theta by {norm:.4g}: a correct RLS "
                 "updates. An error of order 1e-13 with frozen estimates is reproduced only when the "
                 "'plant' output is computed from the current estimates (the authors' algebraic "
                 f"loop): error {eps_loop:g}, step {max(abs(v) for v in step_loop):g}."),
        printed=_P("fig15"),
        derived={"epsilon": _r(eps), "theta_step": _r(step), "theta_step_norm": _r(norm)},
        reproduced_by={"assumption": "y(t) = beta(t)^T theta_hat(t-1) (output built from the estimates)",
                       "value": {"epsilon": _r(eps_loop), "theta_step": _r(step_loop)}},
        agrees=abs(eps) < 1e-9,
    )


def _e_eq62(params):
    import sympy as sp

    beta = sp.MatrixSymbol("beta", 4, 1)
    theta = sp.MatrixSymbol("theta", 4, 1)
    try:
        _ = beta.T * theta.T  # as printed: raises ShapeError (1x4 times 1x4)
        printed_ok = True
    except sp.matrices.exceptions.ShapeError:
        printed_ok = False
    shape = (beta.T * theta).shape
    return dict(
        where=_where("eq62"),
        summary=("beta^T theta^T multiplies a 1x4 by a 1x4 and is undefined; the prediction error is "
                 f"y(t) - beta(t)^T theta(t-1) (shape {shape})."),
        printed=_P("eq62"), derived="epsilon = y(t) - beta(t)^T theta(t-1)",
        reproduced_by=None, agrees=printed_ok,
    )


def _e_eq30(params):
    import sympy as sp
    from design.gains import _axes

    ax = _axes()["pitch"]
    tau = sp.Symbol("tau_x", real=True)
    phi_ddot, phi_dddot = sp.symbols("phi_ddot phi_dddot", real=True)
    accel = {phi_ddot: (ax.B * tau)[1]}  # the model: phi'' = tau/I (Eq. 13)
    x_printed = sp.Matrix([ax.rate, phi_ddot])
    literal = (x_printed - (ax.A * x_printed + ax.B * tau)).xreplace(accel).applyfunc(sp.simplify)
    x = sp.Matrix([ax.angle, ax.rate])
    xdot = sp.Matrix([ax.rate, phi_ddot])
    derived = (xdot - (ax.A * x + ax.B * tau)).xreplace(accel).applyfunc(sp.simplify)
    return dict(
        where=_where("eq30"),
        summary=(f"With x = {list(x_printed)} as printed, Eq. 30 leaves the residual "
                 f"{list(literal)} on the model phi'' = tau_x/I_x; with x = {list(x)} (as Eq. 31 "
                 f"and Eq. 13) the residual is {list(derived)}."),
        printed=_P("eq30"), derived=str(list(x)),
        reproduced_by=None, agrees=all(v == 0 for v in literal),
    )


@lru_cache(maxsize=1)
def _mrac():
    """Full-state MRAC with every parameter symbolic (inertia, model, Q, Gamma)."""
    import sympy as sp
    from derive.mrac import mrac_full_state

    q11, q12, q22 = sp.symbols("q11 q12 q22", real=True)
    return mrac_full_state(inertia=sp.Symbol("I", positive=True),
                           Q=sp.Matrix([[q11, q12], [q12, q22]]))


def _e_eq33(params):
    import sympy as sp

    m = _mrac()
    L = (-sp.Matrix([m.u]).jacobian(m.x)).applyfunc(sp.simplify)
    M = sp.diff(m.u, m.uc)
    return dict(
        where="Eq. 33",
        summary=(f"u = M u_c - L x needs L as a row: -du/dx = {L.tolist()[0]} (1x2), M = du/du_c = {M}; "
                 "the printed L = (theta2 theta3)^T is a column, for which L x is undefined."),
        printed=_P("eq33"), derived={"M": str(M), "L": [str(v) for v in L]},
        reproduced_by=None, agrees=False,
    )


def _e_eq36(params):
    import sympy as sp

    m = _mrac()
    loc = {"I": m.inertia, "bm0": m.bm0, "am1": m.am1, "am2": m.am2}
    printed = [sp.sympify(e, locals=loc) for e in _P("eq36")]
    ok = all(sp.simplify(a - b) == 0 for a, b in zip(printed, m.theta_ideal))
    return dict(
        where=_where("eq36"),
        summary=("Solving A_c(theta) = A_m, B_c(theta) = B_m gives theta0 = "
                 f"[{', '.join(str(v) for v in m.theta_ideal)}] (Eq. 36 " + ("agrees" if ok else "differs") + ")."),
        printed=list(_P("eq36")), derived=[str(v) for v in m.theta_ideal],
        reproduced_by=None, agrees=ok,
    )


def _e_eq37(params):
    import sympy as sp

    m = _mrac()
    res = [str(sp.factor(v)) for v in m.eq37_printed_residual]
    ok_res = [str(v) for v in m.error_equation_residual]
    return dict(
        where=_where("eq37"),
        summary=(f"Eq. 37's last term multiplies u; the closed loop minus the printed third line is "
                 f"[{', '.join(res)}] (nonzero whenever theta1 != theta1^0 and u != u_c); with u_c "
                 f"the residual is [{', '.join(ok_res)}]."),
        printed=_P("eq37"), derived={"printed_residual": res, "with_u_c_residual": ok_res},
        reproduced_by={"assumption": "last term times u_c (Eq. 37 line 2, Eq. 38-39)", "value": ok_res},
        agrees=all(v == 0 for v in m.eq37_printed_residual),
    )


def _e_eq39(params):
    import sympy as sp

    m = _mrac()
    x1, x2 = m.x
    loc = {"u_c": m.uc, "x1": x1, "x2": x2, "I": m.inertia}
    printed = sp.Matrix([[sp.sympify(e, locals=loc) for e in row] for row in _P("eq39")])
    ok = (printed - m.Psi).applyfunc(sp.simplify) == sp.zeros(2, 3)
    unknown = sorted(str(s_) for s_ in m.Psi.free_symbols if s_ == m.inertia)
    return dict(
        where=_where("eq39"),
        summary=(f"Psi = d(e')/d(theta) = {m.Psi.tolist()} (Eq. 39 " + ("agrees" if ok else "differs")
                 + f"), but it contains the unknown 1/{unknown[0] if unknown else 'I'}: Eq. 43 is "
                 f"implementable only with an estimate (parameter set: mrac_fsf.psi = "
                 f"'{params.mrac_fsf.psi}')."),
        printed=[list(r) for r in _P("eq39")], derived={"Psi": str(m.Psi.tolist()), "unknown": unknown},
        reproduced_by=None, agrees=bool(ok),
    )


def _e_eq42(params):
    m = _mrac()
    ok = m.Vdot_residual == 0 and m.Vdot_closed_residual == 0
    return dict(
        where=_where("eq42"),
        summary=("Differentiating V (Eq. 40) along e' = A_m e + Psi theta~ gives Eq. 42 (residual "
                 f"{m.Vdot_residual}); with Eq. 43, V' = -1/2 e^T Q e (residual {m.Vdot_closed_residual})."),
        printed=_P("eq42"),
        derived={"Vdot_residual": str(m.Vdot_residual), "Vdot_closed": str(m.Vdot_closed)},
        reproduced_by=None, agrees=bool(ok),
    )


def _e_eq50(params):
    from design.gains import _mrac_of_symbolic

    (Z, W, B0, A0), d = _mrac_of_symbolic()
    loc = {"zeta": Z, "wn": W, "b0": B0, "a0": A0}
    v = _P("eq50")
    checks = _printed_matches(v, v, d, loc)
    ok = all(checks.values())
    return dict(
        where=_where("eq50"),
        summary=("A R1 + b0 S = A0 Am (Eq. 49) with T = t0 A0 gives " + ", ".join(
            f"{k} = {getattr(d, k)}" for k in v) + (": Eq. 50 agrees." if ok else ": Eq. 50 differs.")),
        printed=dict(v), derived={k: str(getattr(d, k)) for k in v}, reproduced_by=None, agrees=ok,
    )


def _e_r1_prime(params):
    from design.gains import _mrac_of_symbolic, _spec

    (Z, W, B0, A0), d = _mrac_of_symbolic()
    p = params.mrac_of
    zeta, wn, _ = _spec(p.po_pct, p.ts_s)
    val = _num(d.r1_prime, {Z: zeta, W: wn, A0: _exact(p.a0[0])})
    return dict(
        where=_where("eq54_r1p"),
        summary=("Eq. 54 uses r1' without defining it; u = -theta^T (P1 phi) realizes R u = T u_c - S y "
                 f"only with r1' = r1 - a0 = {d.r1_prime} ({val:.5g} for Table III's specs)."),
        printed=_P("eq54_r1p"), derived={"r1_prime": str(d.r1_prime), "value": _r(val)},
        reproduced_by=None, agrees=True,
    )


def _e_wiring(params):
    from design.gains import _spec
    from derive.mrac_output import mrac_output_feedback

    p = params.mrac_of
    zeta, wn, _ = _spec(p.po_pct, p.ts_s)
    mo = mrac_output_feedback(wiring="authors")
    base = {mo.zeta: zeta, mo.wn: wn}
    gain = _num(mo.regressor_gain, base)
    limits = []
    for i in range(3):
        b0 = _exact(1) / _exact(params.plant.inertia[i])
        limits.append(1.0 / _num(mo.b0_hat_ideal, {**base, mo.b0: b0}))
    return dict(
        where=_where("eq53"),
        summary=(f"The authors' Simulink scales phi and (1/P1) u by wn^2 = {gain:.5g} (PO {p.po_pct:g} %, "
                 f"Ts {p.ts_s:g} s). The augmented error then vanishes for b0_hat = b0/wn^2, so the "
                 f"plotted 1/b0_hat tends to wn^2 I = {_fmt(_r(limits, 4))} instead of "
                 f"I = {list(params.plant.inertia)} (pitch, roll, yaw): the inertia estimates cannot "
                 "converge to their true values."),
        printed=_P("eq53"),
        derived={"regressor_gain": _r(gain), "inverse_b0_hat_limit": _r(limits)},
        reproduced_by={"assumption": "authors' wiring (mrac_of.wiring = 'authors')",
                       "value": {"regressor_gain": _r(gain)}},
        agrees=abs(gain - 1) < 1e-12,
    )


def _e_gamma_d(params):
    import sympy as sp
    from derive.disturbance import disturbance_rejection
    from design.gains import _mrac_fsf_symbolic, _spec

    p = params.mrac_dr
    fsf = params.mrac_fsf
    (Z, W, I), ref, m = _mrac_fsf_symbolic(tuple(map(tuple, fsf.q)))
    zeta, wn, _ = _spec(fsf.po_pct, fsf.ts_s)
    zw = {Z: zeta, W: wn}
    model = {m.am1: ref.am1.xreplace(zw), m.am2: ref.am2.xreplace(zw)}
    Pn = m.P.xreplace(model)
    Am = ref.Am.xreplace(zw)
    worst, directions, laws = [], [], []
    for i in range(len(AXES)):
        dist = disturbance_rejection(form="vector", inertia=_exact(params.plant.inertia[i]),
                                     gamma_d=[_exact(g) for g in p.gamma_d[i]])
        laws.append(str(dist.d_hat_dot))
        g = sp.Matrix(dist.gamma_d)
        # frozen-theta error loop: e' = Am e + B (d - d_hat), (d - d_hat)' = -gamma_d . e
        M = sp.Matrix.vstack(sp.Matrix.hstack(Am, dist.B), sp.Matrix.hstack(-g.T, sp.zeros(1, 1)))
        x = sp.Dummy("x")
        roots = _roots([_num(c) for c in M.charpoly(x).all_coeffs()])
        worst.append(max(r.real for r in roots))
        btpe = (dist.B.T * Pn)  # B^T P: the Lyapunov-consistent direction (form "btpe")
        directions.append([_num(btpe[0, 0]), _num(btpe[0, 1])])
    printed = _P("table_IV_gamma_d")
    return dict(
        where="Eq. 58, Table IV",
        summary=(f"Table IV's gamma_d = {_fmt(list(printed))} is a vector while Eq. 58 is a scalar law; read "
                 f"as d_hat' = gamma_d . e = {laws[0]}, the frozen-parameter error loop has its "
                 f"slowest pole at Re = {_fmt(_r(worst, 4))} (pitch, roll, yaw; stable). The "
                 "Lyapunov-consistent law gamma_d B^T P e weighs [e1, e2] by "
                 f"{_fmt([_r(d_, 4) for d_ in directions])} per unit gamma_d."),
        printed={"eq58": _P("eq58"), "table_IV": list(printed)},
        derived={"law": laws, "slowest_pole_real": _r(worst), "btpe_direction": [_r(d_) for d_ in directions]},
        reproduced_by={"assumption": f"mrac_dr.form = '{p.form}' (I7)", "value": laws[0]},
        agrees=False,
    )


def _e_tables(params):
    from design.gains import _spec

    a, b = params.mrac_fsf, params.mrac_of
    za, wa, _ = _spec(a.po_pct, a.ts_s)
    zb, wb, _ = _spec(b.po_pct, b.ts_s)
    same = (a.initial_inertia == b.initial_inertia and abs(_num(za) - _num(zb)) < 1e-12
            and abs(_num(wa) - _num(wb)) < 1e-12)
    return dict(
        where="Tables II-III",
        summary=(f"Tables II and III share the initial inertias {list(a.initial_inertia)} and the "
                 f"reference model (zeta = {_num(za):.5g}, wn = {_num(wa):.5g} rad/s from PO "
                 f"{a.po_pct:g} %, Ts {a.ts_s:g} s)" + ("." if same else "; the parameter set differs.")
                 + f" Table III's a0 differs per axis: {list(b.a0)}."),
        printed={"table_II": {"po_pct": a.po_pct, "ts_s": a.ts_s}, "table_III": {"po_pct": b.po_pct, "ts_s": b.ts_s}},
        derived={"zeta": _r(_num(za)), "wn": _r(_num(wa))}, reproduced_by=None, agrees=bool(same),
    )


# ============================================================================ parameter access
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


# ============================================================================ the registry
def _choice_printed_holds(params, e) -> str:
    return ("The printed result holds and is used as derived." if e["agrees"] else
            "The derived result is used (the printed one does not hold for this parameter set).")


def _c_gains(params, e) -> str:
    p = params.proportional
    return (f"The proportional controller uses proportional.po_pct = {p.po_pct:g} %, "
            f"proportional.ts_s = {p.ts_s:g} s on proportional.design_inertia = "
            f"{_list(p.design_inertia)}, the authors' values, which reproduce the printed gains; "
            "po_pct = 20 gives the stated poles instead (I2).")


#: (id, kind, title, builder, choice) in display order; ``choice(params, fields) -> str``.
_ENTRIES = (
    ("E1", "erratum", "Eq. 11: the overshoot formula lacks its minus sign", _e_po_formula,
     lambda p, e: "derive.specs and generated/specs.py use PO = 100 exp(-zeta pi / "
                  "sqrt(1 - zeta^2)) everywhere (not a parameter)."),
    ("E2a", "erratum", "Eq. 12: the stated poles follow from the stated PO 20 %, Ts 1 s",
     _e_poles, lambda p, e: "Eq. 12 is derived as stated (hover-design derive); the gains of "
                            "E2b/E2c come from other specifications."),
    ("E2b", "erratum", "Eq. 14, 16: the printed pitch/roll gains follow from PO 10 %, not the "
                       "stated 20 %", lambda p: _e_gains(p, ("pitch", "roll"), "K_pitch"),
     _c_gains),
    ("E2c", "erratum", "Eq. 18: the printed yaw gain follows from PO 10 % and I_z = 0.110",
     lambda p: _e_gains(p, ("yaw",), "K_yaw"), _c_gains),
    ("E3", "erratum", "Section V-A: the plant is simulated with 'wrong' inertias, not Table I's",
     _e_plant_inertia,
     lambda p, e: (f"The proportional scenario designs on proportional.design_inertia = "
                   f"{_list(p.proportional.design_inertia)} and simulates plant inertias "
                   f"{_list(_proportional_plant_inertia(p))}, as the authors' script (I2).")),
    ("E4", "erratum", "Eq. 25: A R + B S = A0 Am cannot hold with R = R' B+", _e_eq25,
     lambda p, e: "derive.diophantine solves the degree-consistent A R' + B- S = A0 Am "
                  "(R = R' B+), which gives Eq. 26."),
    ("E5", "erratum", "Eq. 27: cancelling the zero at q = -1 puts a controller pole on the unit "
                      "circle", _e_unit_circle,
     lambda p, e: (f"istr.design = '{p.istr.design}' (the paper's cancelling design by "
                   "default); 'nocancel' keeps the process zero, with A0 = q - "
                   "istr.observer_pole (I4).")),
    ("E6", "erratum", "Eq. 61: the regressor lacks the minus signs of y(t-1), y(t-2)",
     _e_regressor,
     lambda p, e: "derive.estimation.regressor and generated/istr.py use [-y(t-1), -y(t-2), "
                  "u(t-1), u(t-2)], so theta = [a1, a2, b0, b1] as in Eq. 60."),
    ("E7", "erratum", "Section V-B, Fig. 15: the frozen estimates come from an algebraic loop",
     _e_rls_frozen,
     lambda p, e: "The STR scenarios feed the RLS with the plant's output (a correct RLS, which "
                  "updates); the authors' loop that builds the output from the estimates is not "
                  "reproduced."),
    ("E8a", "erratum", "Eq. 30: the MRAC state vector is mislabelled", _e_eq30,
     lambda p, e: "x = [phi, phi_dot], as in Eq. 31 and Eq. 13."),
    ("E8b", "erratum", "Eq. 37: the last term multiplies u_c, not u", _e_eq37,
     lambda p, e: "The error equation uses u_c (Eq. 38-39), for which the residual is zero."),
    ("E8c", "erratum", "Eq. 39: Psi contains the unknown 1/I", _e_eq39,
     lambda p, e: f"mrac_fsf.psi = '{p.mrac_fsf.psi}' (I5)."),
    ("E9", "erratum", "Eq. 53-54: the authors' wiring scales the regressor by wn^2", _e_wiring,
     lambda p, e: (f"mrac_of.wiring = '{p.mrac_of.wiring}' (Eq. 53 as printed by default); the "
                   "authors' wiring is the supplementary scenario mrac_of_authors (I6).")),
    ("E10", "erratum", "Eq. 58, Table IV: a vector gamma_d for a scalar law", _e_gamma_d,
     lambda p, e: (f"mrac_dr.form = '{p.mrac_dr.form}': 'vector' is d_hat' = gamma_d . e, "
                   "'btpe' is gamma_d[0] B^T P e (I7).")),
    ("E11", "erratum", "Eq. 33: L x needs L as a row", _e_eq33,
     lambda p, e: "u = theta1 u_c - theta2 x1 - theta3 x2 (L = [theta2, theta3] as a row)."),
    ("E12", "erratum", "Eq. 62: beta^T theta^T is undefined", _e_eq62,
     lambda p, e: "epsilon = y(t) - beta(t)^T theta(t-1) (derive.estimation.rls_update)."),
    ("C1", "check", "Eq. 5-6: Euler's equations for a diagonal inertia", _e_eq6,
     _choice_printed_holds),
    ("C2", "check", "Eq. 20-21: ZOH pulse transfer function of 1/(I s^2)", _e_eq20_21,
     _choice_printed_holds),
    ("C3", "check", "Eq. 23: the discrete reference model", _e_eq23, _choice_printed_holds),
    ("C4", "check", "Eq. 24-29: deg A0 of the minimum-degree design", _e_deg_A0,
     _choice_printed_holds),
    ("C5", "check", "Eq. 26-27: R, S, T of the cancelling design", _e_eq26_27,
     _choice_printed_holds),
    ("C6", "check", "Eq. 36: ideal MRAC parameters", _e_eq36, _choice_printed_holds),
    ("C7", "check", "Eq. 42: derivative of the Lyapunov function", _e_eq42,
     _choice_printed_holds),
    ("C8", "check", "Eq. 50: the output-feedback RST design", _e_eq50, _choice_printed_holds),
    ("C9", "check", "Eq. 54: r1' is r1 - a0", _e_r1_prime,
     lambda p, e: "theta = [r1', s0, s1, t0, t1] with r1' = r1 - a0 (derive.mrac_output)."),
    ("C10", "check", "Tables II-III: shared initial inertias and reference model", _e_tables,
     _choice_printed_holds),
)

#: The ids of :func:`compute_errata`, in display order (E discrepancies, then C checks).
ERRATUM_IDS: tuple[str, ...] = tuple(entry[0] for entry in _ENTRIES)


def compute_errata(params: ParameterSet) -> tuple[Erratum, ...]:
    """Compute every erratum and check live from ``derive`` and the parameter set.

    Parameters
    ----------
    params : ParameterSet
        Supplies Tables I-IV, the STR settings and the reproducing assumptions.

    Returns
    -------
    tuple of Erratum
        In the order of :data:`ERRATUM_IDS`: discrepancies ``E1`` ... ``E12`` (letters for
        the checks of one discrepancy), then checks that hold, ``C1`` ... ``C10``.

    Raises
    ------
    TypeError
        ``params`` is not a ParameterSet.
    """
    if not isinstance(params, ParameterSet):
        raise TypeError(f"params: expected a ParameterSet, got {type(params).__name__}")
    return _compute_errata(params)


@lru_cache(maxsize=4)
def _compute_errata(params: ParameterSet) -> tuple[Erratum, ...]:
    out = []
    for id_, kind, title, build, choice in _ENTRIES:
        fields_ = build(params)
        out.append(Erratum(id=id_, kind=kind, title=title, choice=choice(params, fields_),
                           **fields_))
    return tuple(out)


# ============================================================================ interpretations
#: What the paper states about each interpretation choice (quoted or closely paraphrased).
STATED: dict[str, dict[str, str]] = {
    "reference": {"where": "Section V-C, V-D, V-E", "value":
                  "'a square wave of amplitude 5 deg, and a period of 20s' (Sections V-A and "
                  "V-B do not describe their command)"},
    "proportional": {"where": "Section IV-A, V-A", "value":
                     "PO 20 %, Ts 1 s give the poles of Eq. 12; the gains of Eq. 14-19 are "
                     "printed as numbers; Section V-A shows the loops on the plant"},
    "istr": {"where": "Section IV-B, V-B", "value":
             "h = 0.5 s, omega = 1, zeta = 0.7 (Eq. 21-23), RLS on the regressor of Eq. 61; "
             "no forgetting factor, P(0) or theta(0)"},
    "istr_design": {"where": "Eq. 24-29", "value":
                    "minimum-degree pole placement cancelling B+ = q + b1/b0 (R = q + 1 at the "
                    "nominal plant)"},
    "mrac_fsf": {"where": "Eq. 39-43, Table II", "value":
                 "theta' = -Gamma Psi^T P e with Psi holding 1/I; Table II: I(0) = 0.04, 0.04, "
                 "0.8 kg m^2, PO 20 %, Ts 5 s, Q = I, Gamma = 5 I (pitch, roll), 10 I (yaw)"},
    "mrac_of": {"where": "Eq. 51-57, Table III", "value":
                "phi = (1/P)[u, s y, y, -s u_c, -u_c], eta = -((1/P1) u + phi^T theta)"},
    "mrac_dr": {"where": "Eq. 58-59, Table IV, Section V-E", "value":
                "d_hat' = gamma_d e with Table IV gamma_d = [5 5]; a 45 Hz low-pass on the "
                "control input; a 1 N m step on the pitch input at T = 30 s"},
    "sampling": {"where": "Tables II-IV", "value":
                 "'Sampling frequency 2kHz' for the MRAC controllers, implemented in Simulink"},
    "plants": {"where": "Section V", "value":
               "V-B: the linearized model (and, last paragraph, the non-linear one); V-C: "
               "'the non-linear high-fidelity model'; V-A: not stated"},
}


def _stated(key: str) -> str:
    return STATED[key]["value"]


def _i_reference(params):
    r, sim = params.reference, params.simulation
    start = f"+{r.amplitude_deg:g} deg" if r.start_high else f"-{r.amplitude_deg:g} deg"
    return dict(
        title="The reference command of every scenario", where=STATED["reference"]["where"],
        paper=_stated("reference"),
        open="The phase (which level comes first), whether the three axes are driven at once, "
             "and the length of a run.",
        chosen=(f"reference.amplitude_deg = {r.amplitude_deg:g}, reference.period_s = "
                f"{r.period_s:g}, reference.start_high = {str(r.start_high).lower()} ({start} "
                f"from t = 0), on pitch, roll and yaw at once, for simulation.duration_s = "
                f"{sim.duration_s:g} s."),
        alternatives="reference.start_high = false starts low; hover-sim run --duration sets "
                     "the length of one run.",
        keys=("reference.amplitude_deg", "reference.period_s", "reference.start_high",
              "simulation.duration_s"),
    )


def _i_proportional(params):
    p = params.proportional
    return dict(
        title="Which specifications and inertias the proportional controller uses",
        where=STATED["proportional"]["where"], paper=_stated("proportional"),
        open="The printed gains do not follow from the stated specifications (E2), and "
             "Section V-A's plant does not have Table I's inertias (E3).",
        chosen=(f"Gains from proportional.po_pct = {p.po_pct:g} %, proportional.ts_s = "
                f"{p.ts_s:g} s on proportional.design_inertia = {_list(p.design_inertia)} (the "
                "authors' script, which reproduces the printed gains), applied to a plant with "
                f"the inertias {_list(_proportional_plant_inertia(params))}; N gives unity "
                "static gain on the design plant."),
        alternatives="proportional.po_pct = 20 for the stated poles; the Table I inertias "
                     "(plant.inertia) as design or plant inertias.",
        keys=("proportional.po_pct", "proportional.ts_s", "proportional.design_inertia"),
    )


def _i_istr(params):
    p = params.istr
    theta0 = "; ".join(_list(row) for row in p.theta0)
    return dict(
        title="STR settings the paper does not give", where=STATED["istr"]["where"],
        paper=_stated("istr"),
        open="The RLS forgetting factor, P(0) and theta(0), and how the plant evolves between "
             "the samples.",
        chosen=(f"istr.h_s = {p.h_s:g} s, istr.omega = {p.omega:g}, istr.zeta = {p.zeta:g}; "
                f"istr.forgetting = {p.forgetting:g}, P(0) = istr.p0 I = {p.p0:g} I, "
                f"istr.theta0 = {theta0} (pitch; roll; yaw: the authors' files); the plant is "
                "integrated with a fine step between the samples, so the intersample ripple "
                "of E5 is visible."),
        alternatives="Any forgetting factor in (0, 1], P(0) and theta(0) in the parameter set.",
        keys=("istr.h_s", "istr.omega", "istr.zeta", "istr.forgetting", "istr.p0",
              "istr.theta0"),
    )


def _i_istr_design(params):
    p = params.istr
    return dict(
        title="Cancelling or keeping the process zero in the STR design",
        where=STATED["istr_design"]["where"], paper=_stated("istr_design"),
        open="Cancelling the sampled double integrator's zero at q = -1 puts a controller pole "
             "on the unit circle (E5).",
        chosen=f"istr.design = '{p.design}'" + (" (the paper's design)." if p.design == "cancel"
                                                else "."),
        alternatives=("istr.design = 'nocancel' keeps the zero, with observer A0 = q - "
                      f"istr.observer_pole (now {p.observer_pole:g}); 'cancel' is the paper's."),
        keys=("istr.design", "istr.observer_pole"),
    )


def _i_mrac_fsf(params):
    p = params.mrac_fsf
    return dict(
        title="The unknown 1/I in the full-state MRAC regressor Psi",
        where=STATED["mrac_fsf"]["where"], paper=_stated("mrac_fsf"),
        open="Psi (Eq. 39) holds the unknown 1/I, so Eq. 43 cannot be implemented as printed "
             "(E8c).",
        chosen=(f"mrac_fsf.psi = '{p.psi}'"
                + (": Psi uses the current estimate I_hat = theta1 / bm0. " if p.psi == "estimate"
                   else ": 1/I is dropped from Psi (absorbed into Gamma). ")
                + f"Table II as printed: mrac_fsf.initial_inertia = {_list(p.initial_inertia)}, "
                f"po_pct = {p.po_pct:g} %, ts_s = {p.ts_s:g} s, Gamma = mrac_fsf.gamma I = "
                f"{_list(p.gamma)} I, theta(0) = I(0) [bm0, am2, am1]."),
        alternatives="mrac_fsf.psi = 'estimate' (I_hat = theta1 / bm0) or 'absorbed' (1/I "
                     "absorbed into Gamma).",
        keys=("mrac_fsf.psi", "mrac_fsf.initial_inertia", "mrac_fsf.gamma"),
    )


def _i_mrac_of(params):
    p = params.mrac_of
    return dict(
        title="Output-feedback MRAC: the printed equations or the authors' wiring",
        where=STATED["mrac_of"]["where"], paper=_stated("mrac_of"),
        open="The authors' Simulink scales phi and (1/P1) u by wn^2, so their inertia "
             "estimates cannot converge to the true values (E9).",
        chosen=f"mrac_of.wiring = '{p.wiring}'" + (" (Eq. 53-57 as printed)." if p.wiring == "paper"
                                                   else " (the authors' Simulink)."),
        alternatives="mrac_of.wiring = 'authors'; hover-sim paper also runs the supplementary "
                     "scenario mrac_of_authors with it.",
        keys=("mrac_of.wiring",),
    )


def _i_mrac_dr(params):
    p = params.mrac_dr
    return dict(
        title="Disturbance rejection: the reading of gamma_d, the filter and the disturbance",
        where=STATED["mrac_dr"]["where"], paper=_stated("mrac_dr"),
        open="Table IV's gamma_d is a vector for the scalar law of Eq. 58 (E10); the filter's "
             "order and where the step enters are not given.",
        chosen=(f"mrac_dr.form = '{p.form}' (d_hat' = gamma_d . [e1, e2] for 'vector'), "
                f"mrac_dr.gamma_d = {'; '.join(_list(g) for g in p.gamma_d)}, built on the "
                "full-state MRAC with u_d = u - d_hat (Eq. 59); a first-order low-pass at "
                f"mrac_dr.cutoff_hz = {p.cutoff_hz:g} Hz on the applied input; "
                f"{_disturbance_text(params)}."),
        alternatives="mrac_dr.form = 'btpe': d_hat' = gamma_d[0] B^T P e (the Lyapunov-"
                     "consistent direction).",
        keys=("mrac_dr.form", "mrac_dr.gamma_d", "mrac_dr.cutoff_hz"),
    )


def _i_sampling(params):
    return dict(
        title="How the continuous-time laws are sampled",
        where=STATED["sampling"]["where"], paper=_stated("sampling"),
        open="The discretization of the continuous-time control and adaptation laws and the "
             "plant solver.",
        chosen=(f"simulation.rate_hz = {params.simulation.rate_hz:g}: every continuous-time "
                "law (proportional, MRAC) is updated once per period with its input held "
                "between the samples (ZOH); the plant is integrated with a fixed-step RK4."),
        alternatives="Any simulation.rate_hz.",
        keys=("simulation.rate_hz",),
    )


def _i_plants(params):
    return dict(
        title="Which plant model each section's simulation uses",
        where=STATED["plants"]["where"], paper=_stated("plants"),
        open="Section V-A does not say whether the proportional loops ran on the linear or the "
             "nonlinear model.",
        chosen="The nonlinear model (Eq. 6) for proportional, istr_nonlinear and the MRAC "
               "scenarios, the linear one (Eq. 10) for istr_linear; hover-sim paper also runs "
               "the proportional loops on the linear model (supplementary scenario "
               "proportional_linear).",
        alternatives="hover-sim run SCENARIO --plant linear|nonlinear.",
        keys=(),
    )


_INTERPRETATIONS = (
    ("I1", _i_reference), ("I2", _i_proportional), ("I3", _i_istr), ("I4", _i_istr_design),
    ("I5", _i_mrac_fsf), ("I6", _i_mrac_of), ("I7", _i_mrac_dr), ("I8", _i_sampling),
    ("I9", _i_plants),
)

#: The ids of :func:`compute_interpretations`, in order.
INTERPRETATION_IDS: tuple[str, ...] = tuple(id_ for id_, _ in _INTERPRETATIONS)


def compute_interpretations(params: ParameterSet) -> tuple[Interpretation, ...]:
    """The interpretation choices, with the readings of the parameter set.

    Parameters
    ----------
    params : ParameterSet

    Returns
    -------
    tuple of Interpretation
        In the order of :data:`INTERPRETATION_IDS`.

    Raises
    ------
    TypeError
        ``params`` is not a ParameterSet.
    """
    if not isinstance(params, ParameterSet):
        raise TypeError(f"params: expected a ParameterSet, got {type(params).__name__}")
    return tuple(Interpretation(id=id_, **build(params)) for id_, build in _INTERPRETATIONS)


# ============================================================================ rendering
_FORMATS = ("table", "json", "markdown")


def _md_code(value) -> str:
    text = _fmt(value).replace("`", "'")
    return f"`{text}`"


def _render_markdown(errata, interpretations) -> str:
    lines = ["# Errata and interpretation choices", "",
             "Written by `hover-design errata --format markdown`: every number below is "
             "computed live from `derive` and the parameter set (it changes with "
             "`--config`). The ids are stable; the report of `hover-sim paper`, the README "
             "and the docstrings cite them.", "",
             "- **E** -- a discrepancy in the paper (a letter suffix marks one of several "
             "checks of the same discrepancy: E2 means E2a, E2b and E2c);",
             "- **C** -- a check of a printed equation that holds;",
             "- **I** -- an interpretation choice: a point the paper leaves open, our default "
             "reading and the parameter keys that select another.", ""]
    groups = (("Discrepancies in the paper", [e for e in errata if e.kind == "erratum"]),
              ("Checks of printed equations", [e for e in errata if e.kind != "erratum"]))
    for heading, items in groups:
        if not items:
            continue
        lines += [f"## {heading}", ""]
        for e in items:
            status = "the printed value holds" if e.agrees else "the printed value does not hold"
            lines += [f"### {e.id} \u2014 {e.title}", "",
                      f"*{e.where}; {status}.*", "",
                      f"- **The paper prints:** {_md_code(e.printed)}",
                      f"- **What follows:** {e.summary} Derived: {_md_code(e.derived)}"]
            if e.reproduced_by is not None:
                rb = e.reproduced_by
                lines.append(f"- **What reproduces the printed value:** {rb['assumption']} "
                             f"gives {_md_code(rb['value'])}")
            lines += [f"- **What we chose:** {e.choice}", ""]
    if interpretations:
        lines += ["## Interpretation choices", ""]
        for i in interpretations:
            keys = ", ".join(f"`{k}`" for k in i.keys) if i.keys else "none (scenario choice)"
            lines += [f"### {i.id} \u2014 {i.title}", "", f"*{i.where}; keys: {keys}.*", "",
                      f"- **The paper says:** {i.paper}",
                      f"- **What it leaves open:** {i.open}",
                      f"- **What we chose:** {i.chosen}",
                      f"- **Alternatives:** {i.alternatives}", ""]
    return "\n".join(lines).rstrip() + "\n"


def render_errata(errata, *, fmt: str = "table") -> str:
    """Render errata and interpretation choices as text blocks, a JSON list or markdown.

    Parameters
    ----------
    errata : sequence of Erratum and Interpretation
        E.g. ``compute_errata(p) + compute_interpretations(p)``; rendered in that order
        (interpretations after the errata).
    fmt : {"table", "json", "markdown"}
        ``"json"``: a list of the items' dicts, each with ``id`` and ``kind`` (``"erratum"``,
        ``"check"`` or ``"interpretation"``); ``"markdown"``: a document explaining each item
        (what the paper prints, what follows, what we chose).

    Returns
    -------
    str

    Raises
    ------
    ValueError
        Unknown ``fmt``.
    TypeError
        An item is neither an Erratum nor an Interpretation.
    """
    if fmt not in _FORMATS:
        raise ValueError(f"fmt: must be 'table', 'json' or 'markdown', got {fmt!r}")
    items = tuple(errata)
    for e in items:
        if not isinstance(e, (Erratum, Interpretation)):
            raise TypeError(f"errata: expected Erratum or Interpretation items, got "
                            f"{type(e).__name__}")
    found = [e for e in items if isinstance(e, Erratum)]
    choices = [e for e in items if isinstance(e, Interpretation)]
    if fmt == "json":
        return json.dumps([e.to_dict() for e in found + choices], indent=2)
    if fmt == "markdown":
        return _render_markdown(found, choices)
    blocks = []
    n_bad = sum(not e.agrees for e in found)
    blocks.append(f"{len(found)} checks, {n_bad} discrepancies (agrees = printed value holds)"
                  + (f"; {len(choices)} interpretation choices" if choices else ""))

    def wrap(label, text):
        return textwrap.wrap(f"{label}{text}", width=96, initial_indent="     ",
                             subsequent_indent="     " + " " * len(label))

    for e in found:
        head = f"{e.id:<4} {e.where:<28} {e.kind:<8} {'agrees' if e.agrees else 'DISAGREES'}"
        lines = [head, f"     {e.title}"]
        lines += textwrap.wrap(e.summary, width=96, initial_indent="     ",
                               subsequent_indent="     ")
        lines.append(f"     printed:       {_fmt(e.printed)}")
        lines.append(f"     derived:       {_fmt(e.derived)}")
        if e.reproduced_by is not None:
            rb = e.reproduced_by
            lines.append(f"     reproduced by: {rb['assumption']} -> {_fmt(rb['value'])}")
        lines += wrap("chosen:        ", e.choice)
        blocks.append("\n".join(lines))
    for i in choices:
        lines = [f"{i.id:<4} {i.where:<28} interpretation", f"     {i.title}"]
        lines += wrap("paper:         ", i.paper)
        lines += wrap("left open:     ", i.open)
        lines += wrap("chosen:        ", i.chosen)
        lines += wrap("alternatives:  ", i.alternatives)
        blocks.append("\n".join(lines))
    return "\n\n".join(blocks)
