"""Computations of the self-tuning regulator errata: Diophantine design, zero cancellation,
regressor, RLS (E4-E7, E12, C4-C5).

Each public function ``f(params, **arguments) -> dict`` is a named computation of the errata
table (``design/errata/errata.toml``): it derives the value live with :mod:`derive` and
returns the fields ``summary``, ``printed``, ``derived``, ``reproduced_by`` and ``agrees`` of
an :class:`~design.errata.types.Erratum`.
"""

from __future__ import annotations

import math

from design.errata._helpers import (_P, _exact, _fmt, _num, _printed_matches, _r, _roots)

__all__ = [
    "deg_A0",
    "eq25",
    "eq26_27",
    "unit_circle",
    "regressor",
    "rls_frozen",
    "eq62",
]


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


def deg_A0(params):
    from design.gains import _istr_symbolic

    _, d = _istr_cancel()
    _, dn = _istr_symbolic("nocancel")
    deg = d.degrees
    printed = _P("deg_A0")
    formula = deg["A"] - deg["B"] - 1
    aw = 2 * deg["A"] - deg["Am"] - deg["Bplus"] - 1
    nd = dn.degrees
    return dict(
        summary=(f"MDPP gives deg A0 = 2 deg A - deg Am - deg B+ - 1 = {aw} (Astrom & Wittenmark); "
                 f"the printed deg A - deg B - 1 = {formula} is that formula specialised to "
                 f"deg Am = deg A and B+ = B/b0, so it holds for the paper's design (the "
                 f"non-cancelling design needs deg A0 = {nd['A0']})."),
        printed=printed, derived={"deg_A0": deg["A0"], "deg_A0_nocancel": nd["A0"]},
        reproduced_by=None, agrees=printed["deg"] == deg["A0"],
    )


def eq25(params):
    import sympy as sp
    from derive.symbols import q

    syms, d = _istr_cancel()
    residual = sp.factor(d.eq25_residual)
    consistent = sp.expand(d.A * d.R_prime + d.Bminus * d.S - d.A0 * d.Am)
    subs = _nominal_istr_subs(params, 0)
    from design.gains import _coeffs

    nominal = _coeffs(d.eq25_residual, q, subs)
    return dict(
        summary=(f"With R = R' B+ the printed A R + B S = A0 Am leaves the residual {residual} "
                 f"(degree {sp.degree(sp.expand(d.eq25_residual), q)}; at the nominal pitch plant "
                 f"its coefficients are {_fmt(_r(nominal, 5))}); the degree-consistent "
                 "A R' + B- S = A0 Am, which gives Eq. 26, has residual "
                 f"{consistent}."),
        printed=_P("eq25"), derived={"residual": str(residual), "residual_nominal_pitch": _r(nominal)},
        reproduced_by={"assumption": "A R' + B- S = A0 Am (R = R' B+)", "value": str(consistent)},
        agrees=sp.expand(d.eq25_residual) == 0,
    )


def eq26_27(params):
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
        summary=("The cancelling minimum-degree design gives R = " + str(d.R) + ", S = " + str(d.S)
                 + ", T = " + str(d.T) + ": Eq. 26-27 (and steps 4-8) "
                 + ("agree" if ok else "differ: " + ", ".join(k for k, c in checks.items() if not c))
                 + f"; at the nominal plant R = {R_nom}."),
        printed=dict(v), derived={"R": str(d.R), "S": str(d.S), "T": str(d.T),
                                  "Bm_prime": str(d.Bm_prime), "R_nominal": str(R_nom)},
        reproduced_by=None, agrees=ok,
    )


def unit_circle(params):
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


def regressor(params):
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


def rls_frozen(params):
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


def eq62(params):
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
        summary=("beta^T theta^T multiplies a 1x4 by a 1x4 and is undefined; the prediction error is "
                 f"y(t) - beta(t)^T theta(t-1) (shape {shape})."),
        printed=_P("eq62"), derived="epsilon = y(t) - beta(t)^T theta(t-1)",
        reproduced_by=None, agrees=printed_ok,
    )
