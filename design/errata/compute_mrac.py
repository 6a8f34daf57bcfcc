"""Computations of the MRAC errata: state vector, error equation, Psi, Lyapunov, output-feedback
wiring, disturbance gain (E8-E11, C6-C10).

Each public function ``f(params, **arguments) -> dict`` is a named computation of the errata
table (``design/errata/errata.toml``): it derives the value live with :mod:`derive` and
returns the fields ``summary``, ``printed``, ``derived``, ``reproduced_by`` and ``agrees`` of
an :class:`~design.errata.types.Erratum`.
"""

from __future__ import annotations

from functools import lru_cache

from design.errata._helpers import (_P, _exact, _fmt, _num, _printed_matches, _r, _roots)
from design.parameters import AXES

__all__ = [
    "eq30",
    "eq33",
    "eq36",
    "eq37",
    "eq39",
    "eq42",
    "eq50",
    "r1_prime",
    "wiring",
    "gamma_d",
    "tables",
]


def eq30(params):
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


def eq33(params):
    import sympy as sp

    m = _mrac()
    L = (-sp.Matrix([m.u]).jacobian(m.x)).applyfunc(sp.simplify)
    M = sp.diff(m.u, m.uc)
    return dict(
        summary=(f"u = M u_c - L x needs L as a row: -du/dx = {L.tolist()[0]} (1x2), M = du/du_c = {M}; "
                 "the printed L = (theta2 theta3)^T is a column, for which L x is undefined."),
        printed=_P("eq33"), derived={"M": str(M), "L": [str(v) for v in L]},
        reproduced_by=None, agrees=False,
    )


def eq36(params):
    import sympy as sp

    m = _mrac()
    loc = {"I": m.inertia, "bm0": m.bm0, "am1": m.am1, "am2": m.am2}
    printed = [sp.sympify(e, locals=loc) for e in _P("eq36")]
    ok = all(sp.simplify(a - b) == 0 for a, b in zip(printed, m.theta_ideal))
    return dict(
        summary=("Solving A_c(theta) = A_m, B_c(theta) = B_m gives theta0 = "
                 f"[{', '.join(str(v) for v in m.theta_ideal)}] (Eq. 36 " + ("agrees" if ok else "differs") + ")."),
        printed=list(_P("eq36")), derived=[str(v) for v in m.theta_ideal],
        reproduced_by=None, agrees=ok,
    )


def eq37(params):
    import sympy as sp

    m = _mrac()
    res = [str(sp.factor(v)) for v in m.eq37_printed_residual]
    ok_res = [str(v) for v in m.error_equation_residual]
    return dict(
        summary=(f"Eq. 37's last term multiplies u; the closed loop minus the printed third line is "
                 f"[{', '.join(res)}] (nonzero whenever theta1 != theta1^0 and u != u_c); with u_c "
                 f"the residual is [{', '.join(ok_res)}]."),
        printed=_P("eq37"), derived={"printed_residual": res, "with_u_c_residual": ok_res},
        reproduced_by={"assumption": "last term times u_c (Eq. 37 line 2, Eq. 38-39)", "value": ok_res},
        agrees=all(v == 0 for v in m.eq37_printed_residual),
    )


def eq39(params):
    import sympy as sp

    m = _mrac()
    x1, x2 = m.x
    loc = {"u_c": m.uc, "x1": x1, "x2": x2, "I": m.inertia}
    printed = sp.Matrix([[sp.sympify(e, locals=loc) for e in row] for row in _P("eq39")])
    ok = (printed - m.Psi).applyfunc(sp.simplify) == sp.zeros(2, 3)
    unknown = sorted(str(s_) for s_ in m.Psi.free_symbols if s_ == m.inertia)
    return dict(
        summary=(f"Psi = d(e')/d(theta) = {m.Psi.tolist()} (Eq. 39 " + ("agrees" if ok else "differs")
                 + f"), but it contains the unknown 1/{unknown[0] if unknown else 'I'}: Eq. 43 is "
                 f"implementable only with an estimate (parameter set: mrac_fsf.psi = "
                 f"'{params.mrac_fsf.psi}')."),
        printed=[list(r) for r in _P("eq39")], derived={"Psi": str(m.Psi.tolist()), "unknown": unknown},
        reproduced_by=None, agrees=bool(ok),
    )


def eq42(params):
    m = _mrac()
    ok = m.Vdot_residual == 0 and m.Vdot_closed_residual == 0
    return dict(
        summary=("Differentiating V (Eq. 40) along e' = A_m e + Psi theta~ gives Eq. 42 (residual "
                 f"{m.Vdot_residual}); with Eq. 43, V' = -1/2 e^T Q e (residual {m.Vdot_closed_residual})."),
        printed=_P("eq42"),
        derived={"Vdot_residual": str(m.Vdot_residual), "Vdot_closed": str(m.Vdot_closed)},
        reproduced_by=None, agrees=bool(ok),
    )


def eq50(params):
    from design.gains import _mrac_of_symbolic

    (Z, W, B0, A0), d = _mrac_of_symbolic()
    loc = {"zeta": Z, "wn": W, "b0": B0, "a0": A0}
    v = _P("eq50")
    checks = _printed_matches(v, v, d, loc)
    ok = all(checks.values())
    return dict(
        summary=("A R1 + b0 S = A0 Am (Eq. 49) with T = t0 A0 gives " + ", ".join(
            f"{k} = {getattr(d, k)}" for k in v) + (": Eq. 50 agrees." if ok else ": Eq. 50 differs.")),
        printed=dict(v), derived={k: str(getattr(d, k)) for k in v}, reproduced_by=None, agrees=ok,
    )


def r1_prime(params):
    from design.gains import _mrac_of_symbolic, _spec

    (Z, W, B0, A0), d = _mrac_of_symbolic()
    p = params.mrac_of
    zeta, wn, _ = _spec(p.po_pct, p.ts_s)
    val = _num(d.r1_prime, {Z: zeta, W: wn, A0: _exact(p.a0[0])})
    return dict(
        summary=("Eq. 54 uses r1' without defining it; u = -theta^T (P1 phi) realizes R u = T u_c - S y "
                 f"only with r1' = r1 - a0 = {d.r1_prime} ({val:.5g} for Table III's specs)."),
        printed=_P("eq54_r1p"), derived={"r1_prime": str(d.r1_prime), "value": _r(val)},
        reproduced_by=None, agrees=True,
    )


def wiring(params):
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


def gamma_d(params):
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


def tables(params):
    from design.gains import _spec

    a, b = params.mrac_fsf, params.mrac_of
    za, wa, _ = _spec(a.po_pct, a.ts_s)
    zb, wb, _ = _spec(b.po_pct, b.ts_s)
    same = (a.initial_inertia == b.initial_inertia and abs(_num(za) - _num(zb)) < 1e-12
            and abs(_num(wa) - _num(wb)) < 1e-12)
    return dict(
        summary=(f"Tables II and III share the initial inertias {list(a.initial_inertia)} and the "
                 f"reference model (zeta = {_num(za):.5g}, wn = {_num(wa):.5g} rad/s from PO "
                 f"{a.po_pct:g} %, Ts {a.ts_s:g} s)" + ("." if same else "; the parameter set differs.")
                 + f" Table III's a0 differs per axis: {list(b.a0)}."),
        printed={"table_II": {"po_pct": a.po_pct, "ts_s": a.ts_s}, "table_III": {"po_pct": b.po_pct, "ts_s": b.ts_s}},
        derived={"zeta": _r(_num(za)), "wn": _r(_num(wa))}, reproduced_by=None, agrees=bool(same),
    )
