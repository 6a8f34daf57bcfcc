"""Computations of the state-feedback and model errata: PO formula, poles, gains, Section V-A
plant, Euler, ZOH, reference model (E1-E3, C1-C3).

Each public function ``f(params, **arguments) -> dict`` is a named computation of the errata
table (``design/errata/errata.toml``): it derives the value live with :mod:`derive` and
returns the fields ``summary``, ``printed``, ``derived``, ``reproduced_by`` and ``agrees`` of
an :class:`~design.errata.types.Erratum`.
"""

from __future__ import annotations

import math

from design.errata._helpers import (_P, _agree_printed, _exact, _fmt, _num, _overshoot_pct,
                                    _proportional_plant_inertia, _r)
from design.parameters import AXES

__all__ = [
    "po_formula",
    "poles",
    "gains",
    "plant_inertia",
    "eq6",
    "eq20_21",
    "eq23",
]


def po_formula(params):
    import sympy as sp
    from derive.specs import damping_from_overshoot, overshoot_from_damping

    po = _P("specs_iv_a")["po_pct"]
    zeta = damping_from_overshoot(_exact(po))
    z = sp.Symbol("zeta", positive=True)
    printed_formula = sp.sympify(_P("po_formula"), locals={"zeta": z})
    as_printed = _num(printed_formula.xreplace({z: zeta}))
    corrected = _num(overshoot_from_damping(zeta)) / 100
    return dict(
        summary=(f"The overshoot formula lacks its minus sign. At the damping of a {po:g} % "
                 f"overshoot (zeta = {_num(zeta):.5g}) the printed formula gives PO = "
                 f"{as_printed:.5g} ({100 * as_printed:.4g} %, i.e. 1/PO), impossible for a "
                 f"fraction; exp(-zeta pi / sqrt(1 - zeta^2)) gives {corrected:.5g}."),
        printed=f"PO = {_P('po_formula')}",
        derived={"zeta": _r(_num(zeta)), "po_printed_formula": _r(as_printed), "po": _r(corrected)},
        reproduced_by=None,
        agrees=abs(as_printed - po / 100) < 1e-9,
    )


def poles(params):
    from design.gains import _spec

    spec = _P("specs_iv_a")
    zeta, wn, poles = _spec(spec["po_pct"], spec["ts_s"])
    p = complex(poles[0])
    derived = (p.real, p.imag)
    return dict(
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


def gains(params, axes: tuple[str, ...], key: str):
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


def plant_inertia(params):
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


def eq6(params):
    import sympy as sp
    from derive import symbols as S
    from derive.rigid_body import rigid_body_model

    model = rigid_body_model()
    names = {str(x): x for x in (*S.INERTIAS, *S.STATE, *S.INPUTS, *S.DISTURBANCES)}
    printed = [sp.sympify(e, locals=names) for e in _P("eq6")]
    residual = [sp.simplify(a - b) for a, b in zip(model.accelerations, printed)]
    ok = all(r == 0 for r in residual)
    return dict(
        summary=("Euler's equation for a diagonal inertia (Eq. 1-2) gives the accelerations "
                 "printed in Eq. 5-6 (residual " + ("zero" if ok else "nonzero") + ")."),
        printed=list(_P("eq6")), derived=[str(a) for a in model.accelerations],
        reproduced_by=None, agrees=ok,
    )


def eq20_21(params):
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
        summary=(f"The ZOH pulse transfer function of 1/(I s^2) is {ptf.expr} (Eq. 20 "
                 + ("agrees" if ok20 else "differs") + f"); for h = {v['h']:g} s: b0 = b1 = "
                 f"{derived['b0_times_I']:.5g}/I, a1 = {derived['a1']:g}, a2 = {derived['a2']:g} "
                 "(Eq. 21 " + ("agrees" if ok21 else "differs") + ")."),
        printed={"H": _P("eq20"), **{k: v[k] for k in derived}},
        derived={"H": str(ptf.expr), **{k: _r(x) for k, x in derived.items()}},
        reproduced_by=None, agrees=bool(ok20 and ok21),
    )


def eq23(params):
    from design.gains import _discrete_reference_symbolic
    from derive.symbols import h

    v = _P("eq23")
    OM, ZE, dref = _discrete_reference_symbolic()
    subs = {OM: _exact(v["omega"]), ZE: _exact(v["zeta"]), h: _exact(_P("eq21")["h"])}
    derived = [_num(dref.bm0, subs), _num(dref.am1, subs), _num(dref.am2, subs)]
    printed = [v["bm0"], v["am1"], v["am2"]]
    return dict(
        summary=(f"Sampling the poles of s^2 + 2 zeta omega s + omega^2 (omega = {v['omega']:g}, "
                 f"zeta = {v['zeta']:g}, h = {_P('eq21')['h']:g} s) with unity static gain gives "
                 f"{derived[0]:.4f} q / (q^2 {derived[1]:+.4f} q {derived[2]:+.4f})."),
        printed=printed, derived=_r(derived), reproduced_by=None,
        agrees=_agree_printed(printed, derived),
    )
