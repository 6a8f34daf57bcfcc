"""Exact zero-order-hold sampling and pulse transfer functions (paper Eq. 20-21).

With the input held constant over each period ``h`` (ZOH), ``x' = A x + B u`` becomes
``x(k+1) = Phi x(k) + Gamma u(k)`` with ``Phi = e^{A h}`` and
``Gamma = (int_0^h e^{A s} ds) B``. The pulse transfer function in the forward-shift
operator ``q`` is ``H(q) = C (q I - Phi)^-1 Gamma + D``.

The matrix exponential is computed exactly from the resolvent: ``e^{A t}`` is the inverse
Laplace transform of ``(z I - A)^-1 = adj(z I - A) / det(z I - A)``, i.e. the sum of the
residues of ``adj(z I - A) e^{z t} / det(z I - A)`` at the eigenvalues (with multiplicity,
so repeated poles such as the double integrator's are exact), and ``Gamma`` is the same with
one more pole at ``z = 0`` (``int_0^h e^{A s} ds = L^-1{(zI - A)^-1 / z}(h)``). This works
for symbolic entries whenever ``sympy.roots`` finds the eigenvalues in closed form (always
for order <= 3).

Conjugate eigenvalues ``a +/- I b`` of a real model (every symbol real) contribute twice the
real part of one residue, ``2 e^{a t} (X cos(b t) - Y sin(b t))``, with ``X + I Y`` computed in
real arithmetic (polynomials at ``a + I b`` are remainders modulo ``(z - a)^2 + b^2``): the
results hold no ``I`` and no ``cos^2 + sin^2``, also for an irrational ``b``. Their pulse
transfer function takes its numerator from the residues of ``G(s)/s`` instead of products of
``Phi`` and ``Gamma``.

Float data (any float entry, coefficient or ``h``) are read as the decimals they print as
(``0.3 = 3/10``), solved exactly and rounded back, so a repeated eigenvalue that is exact in
the data stays repeated (round-off would split it, and the residues of a split pole cancel
catastrophically). ``CRootOf`` eigenvalues are then evaluated at increasing precision until
two evaluations agree to the floats' digits.
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

from ._checks import (
    CausalityError,
    DeriveError,
    SpecificationError,
    check_matrix,
    check_number_or_symbol,
    check_positive,
    float_result,
    rationalize_floats,
)
from .symbols import q, s

__all__ = [
    "ZOHDiscretization",
    "zoh",
    "PulseTransferFunction",
    "pulse_transfer_function",
    "pulse_transfer_function_tf",
    "controllable_canonical_form",
]

_z = sp.Dummy("z")


@dataclass(frozen=True)
class ZOHDiscretization:
    """Exact ZOH sampling of ``x' = A x + B u`` with period ``h``.

    Attributes
    ----------
    A, B : sympy.Matrix
        The continuous-time model.
    h : sympy.Expr
        Sampling period (s).
    Phi : sympy.Matrix
        ``e^{A h}``.
    Gamma : sympy.Matrix
        ``(int_0^h e^{A s} ds) B``.
    """

    A: sp.Matrix
    B: sp.Matrix
    h: sp.Expr
    Phi: sp.Matrix
    Gamma: sp.Matrix


@dataclass(frozen=True)
class PulseTransferFunction:
    """Pulse transfer function ``H(q) = B(q)/A(q)`` of a ZOH-sampled SISO system.

    Attributes
    ----------
    numerator : tuple of sympy.Expr
        Coefficients of ``B(q)`` in descending powers of ``q`` (identically zero leading
        coefficients removed).
    denominator : tuple of sympy.Expr
        Coefficients of ``A(q) = det(q I - Phi)`` in descending powers, monic, length n + 1.
    expr : sympy.Expr
        ``B(q)/A(q)`` as a rational expression in ``q`` (no common factors cancelled).
    h : sympy.Expr
        Sampling period.
    """

    numerator: tuple
    denominator: tuple
    expr: sp.Expr
    h: sp.Expr


def _all_real(expr: sp.Expr) -> bool:
    return all(sym.is_real for sym in expr.free_symbols)


def _tidy(expr: sp.Expr, *, real: bool = True) -> sp.Expr:
    """Cheap normal form for exp-polynomial coefficients (no full ``simplify``).

    With ``real`` the complex exponentials of conjugate eigenvalues ``a +/- j b`` (explicit
    real and imaginary parts) are rewritten as ``exp(a h) cos(b h)``, ``exp(a h) sin(b h)``.
    """
    expr = sp.expand(sp.powsimp(sp.expand(expr), combine="exp"))
    if real and expr.has(sp.I) and _all_real(expr):
        expr = sp.expand(sp.expand_complex(expr))
        expr = sp.expand(sp.powsimp(expr, combine="exp"))
    return sp.factor_terms(expr)


def _finish(expr: sp.Expr, real_ok: bool, algebraic: dict) -> sp.Expr:
    """Tidy a coefficient; with ``CRootOf`` eigenvalues only substitute them (expanding
    expressions in algebraic numbers is slow and does not shorten them)."""
    if algebraic:
        return sp.factor_terms(expr).xreplace(algebraic)
    return _tidy(expr, real=real_ok)


def _explicit_complex(root: sp.Expr) -> bool:
    """True when ``root`` is ``a + I b`` with ``a``, ``b`` free of ``I`` and of ``RootOf``."""
    if root.has(sp.CRootOf):
        return False
    expanded = sp.expand(root)
    real_part = expanded.subs(sp.I, 0)
    imag_part = sp.expand((expanded - real_part) / sp.I)
    return not real_part.has(sp.I) and not imag_part.has(sp.I)


def _eigenvalues(char: sp.Poly):
    """Roots of the characteristic polynomial with multiplicities, in closed form.

    Returns ``(roots, algebraic)``: ``roots`` maps each root to its multiplicity and
    ``algebraic`` maps placeholder symbols to exact ``CRootOf`` numbers. Rational
    coefficients: factor over Q; linear and quadratic factors give rationals and square
    roots; the roots of an irreducible factor of degree >= 3 are kept as placeholder symbols
    during the derivation and replaced by ``CRootOf`` at the end (avoids Cardano's casus
    irreducibilis radicals and slow arithmetic on ``CRootOf``). Otherwise ``sympy.roots``.
    """
    algebraic: dict = {}
    if char.domain.is_QQ or char.domain.is_ZZ:
        roots: dict = {}
        _, factors = char.factor_list()
        for factor, mult in factors:
            if factor.degree() <= 2:
                found = sp.roots(factor, _z)
            else:
                found = {}
                for index in range(factor.degree()):
                    placeholder = sp.Dummy(f"lambda{index}")
                    algebraic[placeholder] = sp.CRootOf(factor.as_expr(), index)
                    found[placeholder] = 1
            for r, m in found.items():
                roots[r] = roots.get(r, 0) + m * mult
    else:
        roots = sp.roots(char, _z)
    if sum(roots.values()) != char.degree():
        raise DeriveError(
            "A: the eigenvalues have no closed form (sympy.roots failed); "
            "use a numeric discretization instead"
        )
    return roots, algebraic


def _split_complex(root: sp.Expr):
    """``(a, b)`` with ``root = a + I b`` and ``a``, ``b`` free of ``I``, else None."""
    if not _explicit_complex(root):
        return None
    expanded = sp.expand(root)
    a = expanded.subs(sp.I, 0)
    return a, sp.expand((expanded - a) / sp.I)


def _conjugate_pairs(roots: dict) -> list:
    """Conjugate pairs ``a +/- I b`` (``b`` nonzero, same multiplicity) among ``roots``.

    Returns a list of ``(r, r_bar, a, b, m)`` with ``r = a + I b`` (``b > 0`` when numeric).
    Only for a real system (the caller checks): then the residues at ``r_bar`` are the
    conjugates of those at ``r``.
    """
    pairs, used = [], set()
    for r, m in roots.items():
        if r in used:
            continue
        ab = _split_complex(r)
        if ab is None or ab[1].is_zero is not False:
            continue
        a, b = ab
        if a.has(sp.I) or b.has(sp.I) or not (a.is_real and b.is_real):
            continue
        conj = next(
            (k for k in roots if k not in used and k != r and sp.expand(k - (a - sp.I * b)) == 0),
            None,
        )
        if conj is None or roots[conj] != m:
            continue
        if b.is_negative:
            r, conj, b = conj, r, -b
        pairs.append((r, conj, a, b, m))
        used.update((r, conj))
    return pairs


def _quadratic(a: sp.Expr, b: sp.Expr, var: sp.Expr) -> sp.Expr:
    """``(var - a)^2 + b^2``, the real factor of the pair ``a +/- I b``."""
    return sp.expand(var**2 - 2 * a * var + a**2 + b**2)


def _simp(e: sp.Expr) -> sp.Expr:
    """Normal form of a real scalar built from the pair arithmetic (rationalized radicals)."""
    e = sp.expand(e)
    if e.is_number:
        return sp.expand(sp.radsimp(e))
    return sp.cancel(sp.together(e))


def _at_pair(P: sp.Expr, Q: sp.Expr, a: sp.Expr, b: sp.Expr):
    """``(Re, Im)`` of the real polynomial ``P(z)`` at ``z = a + I b``, a root of ``Q``."""
    P = sp.expand(P)
    if P == 0:
        return sp.S.Zero, sp.S.Zero
    rem = sp.expand(sp.rem(P, Q, _z))  # u z + v, since Q(a + I b) = 0
    u, v = rem.coeff(_z, 1), rem.coeff(_z, 0)
    return _simp(u * a + v), _simp(u * b)


def _cmul(x, y):
    return (x[0] * y[0] - x[1] * y[1], x[0] * y[1] + x[1] * y[0])


def _pair_taylor(N: sp.Matrix, other: sp.Expr, pair, order: int) -> list:
    """Taylor coefficients at ``r`` of ``N(z) (z - r)^m / p(z)`` in real and imaginary parts.

    ``p = Q^m other`` with ``Q = (z - r)(z - r_bar)`` and ``other`` a real polynomial not
    vanishing at ``r``. Returns ``[(X_j, Y_j)]`` for ``j < order``: the coefficient of
    ``eps^j`` of ``N(r + eps) / ((2 I b + eps)^m other(r + eps))`` is ``X_j + I Y_j``
    (matrices). Real arithmetic only: a polynomial at ``r`` is its remainder modulo ``Q``,
    so no ``I``, ``cos^2 + sin^2`` or unrationalized complex denominators appear.
    """
    _, _, a, b, m = pair
    Q = _quadratic(a, b, _z)
    other = sp.expand(other)
    # Taylor coefficients of N and other at r.
    n_coef, o_coef = [], []
    for k in range(order):
        Nk = N.applyfunc(lambda e: sp.diff(e, _z, k) / sp.factorial(k))
        parts = [_at_pair(e, Q, a, b) for e in Nk]
        n_coef.append((sp.Matrix(N.rows, N.cols, [p[0] for p in parts]),
                       sp.Matrix(N.rows, N.cols, [p[1] for p in parts])))
        o_coef.append(_at_pair(sp.diff(other, _z, k) / sp.factorial(k), Q, a, b))
    # 1 / other(r + eps) as a series: g_0 = 1/o_0, g_k = -g_0 sum_{i>=1} o_i g_{k-i}.
    x0, y0 = o_coef[0]
    d0 = _simp(x0**2 + y0**2)
    g = [(_simp(x0 / d0), _simp(-y0 / d0))]
    for k in range(1, order):
        acc = (sp.S.Zero, sp.S.Zero)
        for i in range(1, k + 1):
            t = _cmul(o_coef[i], g[k - i])
            acc = (acc[0] + t[0], acc[1] + t[1])
        t = _cmul(g[0], acc)
        g.append((_simp(-t[0]), _simp(-t[1])))
    # (2 I b + eps)^-m = sum_k binomial(-m, k) (2 I b)^(-m-k) eps^k.
    powers_of_minus_i = [(1, 0), (0, -1), (-1, 0), (0, 1)]  # I^-n for n mod 4
    t_coef = []
    for k in range(order):
        c = sp.binomial(-m, k) / (2 * b) ** (m + k)
        re, im = powers_of_minus_i[(m + k) % 4]
        t_coef.append((_simp(c * re), _simp(c * im)))
    scal = []
    for k in range(order):
        acc = (sp.S.Zero, sp.S.Zero)
        for i in range(k + 1):
            t = _cmul(g[i], t_coef[k - i])
            acc = (acc[0] + t[0], acc[1] + t[1])
        scal.append((_simp(acc[0]), _simp(acc[1])))
    out = []
    for j in range(order):
        X = sp.zeros(N.rows, N.cols)
        Y = sp.zeros(N.rows, N.cols)
        for i in range(j + 1):
            (NX, NY), (sx, sy) = n_coef[i], scal[j - i]
            X += NX * sx - NY * sy
            Y += NX * sy + NY * sx
        out.append((X.applyfunc(_simp), Y.applyfunc(_simp)))
    return out


def _other_factor(roots: dict, pairs: list, skip, var, lc):
    """``lc prod (var - r)^m`` over ``roots`` except ``skip``, pairs as real quadratics."""
    paired = {p[0]: p for p in pairs}
    partners = {p[1] for p in pairs}
    other = lc
    for r2, m2 in roots.items():
        if r2 in partners:
            continue
        if r2 in paired:
            if paired[r2] is not skip:
                pr = paired[r2]
                other *= _quadratic(pr[2], pr[3], var) ** pr[4]
        elif r2 != skip:
            other *= (var - r2) ** m2
    return other


def _residue_inverse_laplace(
    N: sp.Matrix, roots: dict, lc: sp.Expr, tau: sp.Expr, pairs: list = ()
) -> sp.Matrix:
    """``L^-1{N(z)/p(z)}(tau)`` for a polynomial matrix ``N``, ``p = lc prod (z - r)^m``.

    Sum over the roots ``r`` (multiplicity ``m``) of
    ``1/(m-1)! d^{m-1}/dz^{m-1} [N(z) e^{z tau} (z - r)^m / p(z)]`` at ``z = r``. A conjugate
    pair ``a +/- I b`` of ``pairs`` contributes twice the real part of its residue at
    ``a + I b``, ``2 e^{a tau} (X cos(b tau) - Y sin(b tau))``.
    """
    out = sp.zeros(*N.shape)
    in_pairs = {r for p in pairs for r in p[:2]}
    for r, m in roots.items():
        if r in in_pairs:
            continue
        if pairs:
            other = _other_factor(roots, pairs, r, _z, lc)
        else:
            other = lc
            for r2, m2 in roots.items():
                if r2 != r:
                    other *= (_z - r2) ** m2
        G = N * (sp.exp(_z * tau) / other)
        if m > 1:
            G = G.diff(_z, m - 1) / sp.factorial(m - 1)
        out += G.subs(_z, r)
    for pair in pairs:
        _, _, a, b, m = pair
        coef = _pair_taylor(N, _other_factor(roots, pairs, pair, _z, lc), pair, m)
        # residue = e^{r tau} sum_j c_j tau^(m-1-j) / (m-1-j)!
        X = sp.zeros(*N.shape)
        Y = sp.zeros(*N.shape)
        for j, (Xj, Yj) in enumerate(coef):
            w = tau ** (m - 1 - j) / sp.factorial(m - 1 - j)
            X += Xj * w
            Y += Yj * w
        out += 2 * sp.exp(a * tau) * (X * sp.cos(b * tau) - Y * sp.sin(b * tau))
    return out


def _real_system(*mats) -> bool:
    """Every symbol in the model is real (so conjugate eigenvalues give conjugate residues)."""
    return all(sym.is_real for M in mats for sym in sp.sympify(M).free_symbols)


def _spectrum(A: sp.Matrix, real: bool):
    """``det(zI - A)``, ``adj(zI - A)``, eigenvalues, placeholders and conjugate pairs."""
    n = A.rows
    M = _z * sp.eye(n) - A
    char = sp.Poly(M.det(method="berkowitz"), _z)
    adj = M.adjugate(method="berkowitz")
    roots, algebraic = _eigenvalues(char)
    pairs = _conjugate_pairs(roots) if real and not algebraic else []
    return char, adj, roots, algebraic, pairs


def _zoh_raw(A: sp.Matrix, B: sp.Matrix, h: sp.Expr):
    """Phi and Gamma in exponential form, the eigenvalues and whether a real form is safe."""
    char, adj, roots, algebraic, pairs = _spectrum(A, _real_system(A, B, h))
    lc = char.LC()
    Phi = _residue_inverse_laplace(adj, roots, lc, h, pairs)
    with_zero = dict(roots)
    with_zero[sp.S.Zero] = with_zero.get(sp.S.Zero, 0) + 1
    Gamma = _residue_inverse_laplace(adj * B, with_zero, lc, h, pairs)
    real_ok = not algebraic and all(_explicit_complex(r) for r in roots)
    return Phi, Gamma, roots, real_ok, algebraic


def _shift_polys(order: int, E: sp.Expr) -> list:
    """``P_k(q, E)`` with ``1/(q - E e^x) = sum_k P_k x^k / (q - E)^(k+1)``, ``k < order``.

    ``P_0 = 1``, ``P_k = E sum_{j=1..k} P_{k-j} (q - E)^(j-1) / j!`` (from
    ``(q - E - E (e^x - 1)) sum_k g_k x^k = 1``).
    """
    P = [sp.Integer(1)]
    for k in range(1, order):
        P.append(sp.expand(E * sp.Add(*[P[k - j] * (q - E) ** (j - 1) / sp.factorial(j)
                                        for j in range(1, k + 1)])))
    return P


def _q_coeffs(expr: sp.Expr) -> list:
    """Ascending coefficients of a polynomial in ``q`` (coefficients free of ``q``)."""
    return sp.Poly(sp.expand(expr), q).all_coeffs()[::-1]


def _conv(a: list, b: list) -> list:
    """Product of two polynomials given by ascending coefficients (no expansion inside)."""
    out = [sp.S.Zero] * (len(a) + len(b) - 1)
    for i, x in enumerate(a):
        for j, y in enumerate(b):
            out[i + j] += x * y
    return out


def _pulse_numerator_residues(Ntot: sp.Expr, roots: dict, lc: sp.Expr, h: sp.Expr, pairs: list,
                              n: int) -> list:
    """Coefficients (descending, length ``n + 1``) of the ZOH pulse-TF numerator ``B(q)``.

    From the residues of ``G(s)/s``: with ``G = Ntot / char`` and the step response
    ``L^-1{G/s}``, ``H(q) = (q - 1) sum_p Res_p [G(s) / (s (q - e^{s h}))]`` over the poles
    ``p`` of ``G/s`` (the eigenvalues and 0). Multiplied by
    ``(q - 1) A(q) = prod_p (q - e^{p h})^m`` this is the polynomial
    ``B(q) = sum_p prod_{p' != p} (q - e^{p' h})^{m'}
    sum_k f_{m-1-k} h^k P_k (q - e^{p h})^{m-1-k}`` with ``f_j`` the Taylor coefficients
    of ``G(s) (s - p)^m / s`` at ``p`` (:func:`_shift_polys`). A conjugate pair contributes twice the real part of the term
    of ``a + I b``, written with ``e^{a h}``, ``cos(k b h)``, ``sin(k b h)``. No products of
    the sampled matrices (so no ``cos^2 + sin^2`` to simplify), and each coefficient is a
    short sum over the poles (the ``f_j`` are not expanded into it).
    """
    poles = dict(roots)
    poles[sp.S.Zero] = poles.get(sp.S.Zero, 0) + 1
    paired = {p[0]: p for p in pairs}
    partners = {p[1] for p in pairs}
    N = sp.Matrix([[Ntot]])

    def sampled_other(skip) -> list:
        """prod over the poles except ``skip`` of the sampled factors, pairs real."""
        out = [sp.Integer(1)]
        for r2, m2 in poles.items():
            if r2 in partners:
                continue
            if r2 in paired:
                if paired[r2] is not skip:
                    _, _, a, b, m = paired[r2]
                    factor = _q_coeffs(q**2 - 2 * sp.exp(a * h) * sp.cos(b * h) * q
                                       + sp.exp(2 * a * h))
                    for _ in range(m):
                        out = _conv(out, factor)
            elif r2 != skip:
                for _ in range(m2):
                    out = _conv(out, [-sp.exp(r2 * h), sp.Integer(1)])
        return out

    total = [sp.S.Zero] * (n + 1)

    def accumulate(coeffs):
        for i, c in enumerate(coeffs):
            total[i] += c

    for p, m in poles.items():
        if p in paired or p in partners:
            continue
        other = _other_factor(poles, pairs, p, _z, lc)
        F = Ntot / other
        f = [sp.diff(F, _z, j).subs(_z, p) / sp.factorial(j) for j in range(m)]
        E = sp.exp(p * h)
        P = _shift_polys(m, E)
        local = [sp.S.Zero] * m
        for k in range(m):
            for i, c in enumerate(_q_coeffs(P[k] * (q - E) ** (m - 1 - k))):
                local[i] += f[m - 1 - k] * h**k * c
        accumulate(_conv(sampled_other(p), local))
    j_, w_ = sp.Dummy("j"), sp.Dummy("w")  # imaginary unit, e^{I b h}
    for pair in pairs:
        _, _, a, b, m = pair
        coef = _pair_taylor(N, _other_factor(poles, pairs, pair, _z, lc), pair, m)
        f = [X[0, 0] + j_ * Y[0, 0] for X, Y in coef]
        ea = sp.exp(a * h)
        E, E_bar = ea * w_, ea / w_
        P = _shift_polys(m, E)
        local = (q - E_bar) ** m * sp.Add(
            *[f[m - 1 - k] * h**k * P[k] * (q - E) ** (m - 1 - k) for k in range(m)]
        )
        poly = sp.Poly(sp.expand(local * w_**m), w_, j_)
        real = sp.Integer(0)
        for (kw, kj), c in poly.terms():
            k = kw - m  # power of e^{I b h}
            re_j, im_j = [(1, 0), (0, 1), (-1, 0), (0, -1)][kj % 4]  # I^kj
            real += c * (re_j * sp.cos(k * b * h) - im_j * sp.sin(k * b * h))
        accumulate(_conv(sampled_other(pair), [2 * c for c in _q_coeffs(real)]))
    return total[::-1]


def zoh(A, B, h) -> ZOHDiscretization:
    """Exact zero-order-hold discretization (used for Eq. 20).

    Parameters
    ----------
    A : matrix-like, n x n
    B : matrix-like, n x m
    h : number or sympy.Expr
        Sampling period, numeric > 0.

    Returns
    -------
    ZOHDiscretization
        For the double integrator ``A = [[0, 1], [0, 0]]``, ``B = [0, 1/I]``:
        ``Phi = [[1, h], [0, 1]]``, ``Gamma = [h^2/(2I), h/I]``. Float entries give
        float results: the exact answer for the decimals the floats print as (see
        :func:`derive._checks.rationalize_floats`), rounded to the floats' precision.

    Raises
    ------
    SpecificationError
        ``h`` numeric and not > 0.
    ShapeError
        ``A`` not square or ``B`` with a different number of rows.
    DeriveError
        The eigenvalues of ``A`` cannot be found in closed form (or, float data, are too
        close to evaluate the result to the floats' precision).
    """
    A = check_matrix("A", A, square=True)
    B = check_matrix("B", B, rows=A.rows)
    h = check_positive("h", h)
    (Ax, Bx, hx), digits = rationalize_floats(A, B, h)
    Phi, Gamma, _, real_ok, algebraic = _zoh_raw(Ax, Bx, hx)
    if digits is not None:
        Phi, Gamma = (sp.Matrix(M.rows, M.cols, _to_floats(list(M), real_ok, algebraic, digits))
                      for M in (Phi, Gamma))
        return ZOHDiscretization(A=A, B=B, h=h, Phi=Phi, Gamma=Gamma)

    def tidy(e):
        return _finish(e, real_ok, algebraic)

    return ZOHDiscretization(A=A, B=B, h=h, Phi=Phi.applyfunc(tidy), Gamma=Gamma.applyfunc(tidy))


#: Working precision (digits) from which an unresolved value counts as an exact zero, and
#: the largest one tried (float data with CRootOf eigenvalues).
_ZERO_PREC = 1000
_MAX_PREC = 2500


def _root_values(algebraic: dict, prec: int) -> dict:
    """Numeric values (``prec`` digits) for the ``CRootOf`` placeholders.

    The raw results are symmetric functions of the roots of each irreducible factor (a sum
    of residues over all of them), so the roots of a factor may be assigned to its
    placeholders in any order: ``nroots`` (simple roots, fast) replaces the exact but slow
    interval refinement of ``CRootOf.evalf`` at high precision, which remains the fallback.
    """
    from mpmath.libmp.libhyper import NoConvergence  # SymPy's dependency: its error class

    groups: dict = {}
    for placeholder, root in algebraic.items():
        groups.setdefault(root.poly, []).append(placeholder)
    values = {}
    for poly, placeholders in groups.items():
        placeholders.sort(key=lambda p: algebraic[p].index)
        try:
            found = poly.nroots(n=prec, maxsteps=500)
        except NoConvergence:  # pragma: no cover - nroots converges on simple roots
            found = [algebraic[p].evalf(prec) for p in placeholders]
        values.update(zip(placeholders, found))
    return values


def _at_precision(values: list, algebraic: dict, prec: int) -> list:
    """``values`` evaluated with about ``prec`` working digits (no adaptive precision beyond:
    the caller compares two precisions, which also catches cancellation)."""
    roots = _root_values(algebraic, prec) if algebraic else {}
    return [sp.sympify(v).xreplace(roots).evalf(prec, maxn=prec + 20) for v in values]


def _to_floats(values: list, real_ok: bool, algebraic: dict, digits: int) -> list:
    """Float values (``digits`` significant) of exact results.

    Symbolic results are tidied and their numbers rounded. Numeric results are evaluated
    (``CRootOf`` eigenvalues included) at ``p`` and ``2 p`` digits: the difference bounds the
    error of the first, so the second is returned once the first agrees to ``digits + 2``
    digits; ``p`` doubles otherwise (cancellation between the residues of clustered
    eigenvalues, or of a tiny ``h``), and a value still at its own error level at
    ``_ZERO_PREC`` digits is an exact zero.
    """
    out: list = [None] * len(values)
    numeric = []
    for i, v in enumerate(values):
        v = sp.sympify(v)
        if v.free_symbols - set(algebraic):
            out[i] = float_result(_finish(v, real_ok, algebraic), digits)
        else:
            numeric.append(i)
    prec = 2 * digits + 10
    while numeric:
        if prec > _MAX_PREC:
            raise DeriveError(
                "A: the eigenvalues are too close to evaluate the result to "
                f"{digits} digits; round the data or pass exact numbers"
            )
        lo = _at_precision([values[i] for i in numeric], algebraic, prec)
        hi = _at_precision([values[i] for i in numeric], algebraic, 2 * prec)
        pending = []
        for i, a, b in zip(numeric, lo, hi):
            err = abs(a - b)
            mag = abs(b)
            if err <= sp.Float(10, 2 * prec) ** -(digits + 2) * mag:
                re, im = b.as_real_imag()
                out[i] = sp.Float(re if abs(im) <= err + mag * sp.Float(10) ** -digits else b,
                                  digits)
            elif 2 * prec >= _ZERO_PREC and mag <= err * sp.Float(10, 2 * prec) ** (-(prec // 2)):
                # still at the level of its own error after 10^-prec_zero of the terms:
                # an exact zero (a nonzero value would have been resolved by now)
                out[i] = sp.Float(0, digits)
            else:
                pending.append(i)
        numeric = pending
        prec *= 2
    return out


def _strip_leading_zeros(coeffs: list) -> list:
    while len(coeffs) > 1 and coeffs[0] == 0:
        coeffs = coeffs[1:]
    return coeffs


def _ptf_raw(A: sp.Matrix, B: sp.Matrix, C: sp.Matrix, D: sp.Matrix, h: sp.Expr, *,
             residues: bool = False):
    """Raw numerator (length n + 1) and denominator coefficients, descending in ``q``.

    The numerator comes from the residues of ``G(s)/s`` when there are conjugate pairs or
    ``residues`` (float data, where only the value counts: its coefficients are short sums
    even with ``CRootOf`` eigenvalues), else from Faddeev-LeVerrier on ``Phi`` and ``Gamma``
    (the historical form of the exact results, kept unchanged).
    """
    n = A.rows
    char, adj, roots, algebraic, pairs = _spectrum(A, _real_system(A, B, C, D, h))
    real_ok = not algebraic and all(_explicit_complex(r) for r in roots)
    # Denominator straight from the sampled eigenvalues: exact and free of products of
    # trigonometric terms that would need trigsimp; conjugate pairs as real quadratics.
    paired = {p[0]: p for p in pairs}
    partners = {p[1] for p in pairs}
    den_expr = sp.Integer(1)
    for r, m in roots.items():
        if r in paired:
            _, _, a, b, _ = paired[r]
            den_expr *= (q**2 - 2 * sp.exp(a * h) * sp.cos(b * h) * q + sp.exp(2 * a * h)) ** m
        elif r not in partners:
            den_expr *= (q - sp.exp(r * h)) ** m
    den_raw = sp.Poly(sp.expand(den_expr), q).all_coeffs()  # [1, c1, ..., cn]
    if pairs or residues:
        # Residues of G(s)/s: no products of the sampled matrices (whose cos and sin of the
        # same angle would need cos^2 + sin^2 = 1), and faster.
        Ntot = sp.expand((C * adj * B)[0, 0] + D[0, 0] * char.as_expr())
        num_raw = _pulse_numerator_residues(Ntot, roots, char.LC(), h, pairs, n)
        num_raw[0] = D[0, 0]  # = H(q -> oo); the sum of residues only equals it
        return num_raw, den_raw, real_ok, algebraic
    lc = char.LC()
    Phi = _residue_inverse_laplace(adj, roots, lc, h)
    with_zero = dict(roots)
    with_zero[sp.S.Zero] = with_zero.get(sp.S.Zero, 0) + 1
    Gamma = _residue_inverse_laplace(adj * B, with_zero, lc, h)
    # adj(q I - Phi) = sum_k q^(n-1-k) M_k with M_0 = I, M_k = Phi M_(k-1) + c_k I
    # (Faddeev-LeVerrier, using the characteristic coefficients c_k of Phi), so the
    # numerator coefficients are C M_k Gamma without expanding a polynomial in q.
    num_raw = [D[0, 0] * den_raw[0]]
    M_k = sp.eye(n)
    for k in range(n):
        if k > 0:
            M_k = Phi * M_k + den_raw[k] * sp.eye(n)
        num_raw.append((C * M_k * Gamma)[0, 0] + D[0, 0] * den_raw[k + 1])
    return num_raw, den_raw, real_ok, algebraic


def _ptf(h, exact: tuple, digits) -> PulseTransferFunction:
    """Pulse transfer function of the exact model ``exact = (A, B, C, D, h)``; rounded to
    ``digits`` when not None (float data), with the user's ``h``."""
    num_raw, den_raw, real_ok, algebraic = _ptf_raw(*exact, residues=digits is not None)
    if digits is None:
        den = [_finish(c, real_ok, algebraic) for c in den_raw]
        num = _strip_leading_zeros([_finish(c, real_ok, algebraic) for c in num_raw])
    else:
        values = _to_floats(list(num_raw) + list(den_raw), real_ok, algebraic, digits)
        num = values[: len(num_raw)]
        while len(num) > 1 and num[0].is_zero:  # Float(0) == 0 is False in SymPy
            num = num[1:]
        den = values[len(num_raw):]
    numerator = tuple(num)
    denominator = tuple(den)
    expr = sp.Add(*[c * q**k for c, k in zip(num, range(len(num) - 1, -1, -1))]) / sp.Add(
        *[c * q**k for c, k in zip(den, range(len(den) - 1, -1, -1))]
    )
    return PulseTransferFunction(numerator=numerator, denominator=denominator, expr=expr, h=h)


def pulse_transfer_function(A, B, C, D=None, *, h) -> PulseTransferFunction:
    """Pulse transfer function of a ZOH-sampled SISO state-space model (Eq. 20-21).

    Parameters
    ----------
    A : matrix-like, n x n
    B : matrix-like, n x 1
    C : matrix-like, 1 x n
    D : scalar or 1x1 matrix-like, optional
        Feedthrough (default 0).
    h : number or sympy.Expr, keyword-only
        Sampling period, numeric > 0.

    Returns
    -------
    PulseTransferFunction
        ``H(q) = C (q I - Phi)^-1 Gamma + D`` with denominator
        ``det(q I - Phi) = prod (q - e^{lambda_i h})``. For an axis ``1/(I s^2)`` (Eq. 13):
        ``(h^2/(2I) q + h^2/(2I)) / (q^2 - 2 q + 1)`` (Eq. 20), i.e.
        ``b0 = b1 = 0.125/I`` for ``h = 0.5`` (Eq. 21). Float data give float coefficients,
        the exact answer for the decimals the floats print as, rounded.

    Raises
    ------
    ShapeError
        The model is not SISO (``B`` not n x 1, ``C`` not 1 x n, ``D`` not scalar).
    SpecificationError
        ``h`` numeric and not > 0.
    """
    A = check_matrix("A", A, square=True)
    n = A.rows
    B = check_matrix("B", B, rows=n, cols=1)
    C = check_matrix("C", C, rows=1, cols=n)
    D = sp.zeros(1, 1) if D is None else check_matrix("D", D, rows=1, cols=1)
    h = check_positive("h", h)
    exact, digits = rationalize_floats(A, B, C, D, h)
    return _ptf(h, exact, digits)


def _as_poly(name: str, value, var: sp.Symbol) -> sp.Poly:
    if isinstance(value, (list, tuple)):
        coeffs = [check_number_or_symbol(f"{name}[{i}]", c) for i, c in enumerate(value)]
        if not coeffs:
            raise SpecificationError(f"{name}: must have at least one coefficient")
        return sp.Poly(coeffs, var)
    expr = check_number_or_symbol(name, value)
    try:
        return sp.Poly(sp.expand(expr), var)
    except sp.PolynomialError as exc:
        raise TypeError(
            f"{name}: expected a polynomial in {var} or a coefficient sequence, got {expr}"
        ) from exc


def controllable_canonical_form(num, den, *, var=s):
    """Controllable canonical realization ``(A, B, C, D)`` of ``num(var)/den(var)``.

    Parameters
    ----------
    num, den : polynomial expression in ``var`` or sequence of coefficients (descending)
        A proper transfer function (``deg num <= deg den``, ``deg den >= 1``).
    var : sympy.Symbol, keyword-only
        Polynomial variable when ``num``/``den`` are expressions (default ``s``).

    Returns
    -------
    tuple of sympy.Matrix
        ``A`` companion (ones on the superdiagonal, last row ``[-a_n, ..., -a_1]`` of the monic
        denominator), ``B = [0, ..., 0, 1]^T``, ``C = [c_n, ..., c_1]`` for the strictly proper
        part ``c_1 var^{n-1} + ... + c_n``, and ``D`` (1x1) the direct term.

    Raises
    ------
    SpecificationError
        ``den`` is zero or constant.
    CausalityError
        ``deg num > deg den`` (improper).
    TypeError
        ``num``/``den`` is not a polynomial in ``var``.
    """
    if not isinstance(var, sp.Symbol):
        raise TypeError(f"var: expected a SymPy Symbol, got {type(var).__name__}")
    N = _as_poly("num", num, var)
    Dp = _as_poly("den", den, var)
    if Dp.is_zero or Dp.degree() < 1:
        raise SpecificationError(f"den: must be a polynomial of degree >= 1 in {var}, got {Dp.as_expr()}")
    if not N.is_zero and N.degree() > Dp.degree():
        raise CausalityError(
            f"num: improper transfer function, deg num = {N.degree()} > deg den = {Dp.degree()}"
        )
    n = Dp.degree()
    lc = Dp.LC()
    den_c = [sp.cancel(c / lc) for c in Dp.all_coeffs()]  # [1, a1, ..., an]
    num_c = [sp.cancel(c / lc) for c in N.all_coeffs()]
    num_c = [sp.S.Zero] * (n + 1 - len(num_c)) + num_c  # length n + 1
    d = num_c[0]
    rem = [sp.expand(num_c[i] - d * den_c[i]) for i in range(1, n + 1)]  # c1..cn
    A = sp.zeros(n, n)
    for i in range(n - 1):
        A[i, i + 1] = 1
    for j in range(n):
        A[n - 1, j] = -den_c[n - j]
    B = sp.zeros(n, 1)
    B[n - 1, 0] = 1
    C = sp.Matrix([[rem[n - 1 - j] for j in range(n)]])
    return A, B, C, sp.Matrix([[d]])


def pulse_transfer_function_tf(num, den, *, h, var=s) -> PulseTransferFunction:
    """Pulse transfer function of ``num(var)/den(var)`` preceded by a ZOH (Eq. 20).

    Parameters
    ----------
    num, den : polynomial expression in ``var`` or sequence of coefficients (descending)
        A proper continuous transfer function (``deg num <= deg den``).
    h : number or sympy.Expr, keyword-only
        Sampling period, numeric > 0.
    var : sympy.Symbol, keyword-only
        Laplace variable of ``num``/``den`` (default ``s``).

    Returns
    -------
    PulseTransferFunction
        Computed from the controllable canonical realization
        (:func:`controllable_canonical_form`) by :func:`pulse_transfer_function`. For
        ``1/(I s^2)``: ``h^2/(2I) (q + 1)/(q - 1)^2`` (Eq. 20). Float coefficients or ``h``
        give float coefficients: the exact answer for the decimals the floats print as
        (``[1.0, 2.0, 1.0]`` is exactly ``(s + 1)^2``), rounded.

    Raises
    ------
    CausalityError
        Improper transfer function (``deg num > deg den``), message names ``num``.
    SpecificationError
        ``h`` not > 0, or ``den`` constant.
    """
    h = check_positive("h", h)
    (num_x, den_x, h_x), digits = rationalize_floats(num, den, h)
    if digits is None:
        A, B, C, D = controllable_canonical_form(num, den, var=var)
        return pulse_transfer_function(A, B, C, D, h=h)
    A, B, C, D = controllable_canonical_form(num_x, den_x, var=var)
    return _ptf(h, (A, B, C, D, h_x), digits)
