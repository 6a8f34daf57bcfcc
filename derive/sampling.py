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
for order <= 3). Conjugate complex eigenvalues are rewritten with ``exp``, ``cos``, ``sin``
when every symbol is real.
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


def _residue_inverse_laplace(N: sp.Matrix, roots: dict, lc: sp.Expr, tau: sp.Expr) -> sp.Matrix:
    """``L^-1{N(z)/p(z)}(tau)`` for a polynomial matrix ``N``, ``p = lc prod (z - r)^m``.

    Sum over the roots ``r`` (multiplicity ``m``) of
    ``1/(m-1)! d^{m-1}/dz^{m-1} [N(z) e^{z tau} (z - r)^m / p(z)]`` at ``z = r``.
    """
    out = sp.zeros(*N.shape)
    for r, m in roots.items():
        other = lc
        for r2, m2 in roots.items():
            if r2 != r:
                other *= (_z - r2) ** m2
        G = N * (sp.exp(_z * tau) / other)
        if m > 1:
            G = G.diff(_z, m - 1) / sp.factorial(m - 1)
        out += G.subs(_z, r)
    return out


def _zoh_raw(A: sp.Matrix, B: sp.Matrix, h: sp.Expr):
    """Phi and Gamma in exponential form, the eigenvalues and whether a real form is safe."""
    n = A.rows
    M = _z * sp.eye(n) - A
    char = sp.Poly(M.det(method="berkowitz"), _z)
    adj = M.adjugate(method="berkowitz")
    roots, algebraic = _eigenvalues(char)
    lc = char.LC()
    Phi = _residue_inverse_laplace(adj, roots, lc, h)
    with_zero = dict(roots)
    with_zero[sp.S.Zero] = with_zero.get(sp.S.Zero, 0) + 1
    Gamma = _residue_inverse_laplace(adj * B, with_zero, lc, h)
    real_ok = not algebraic and all(_explicit_complex(r) for r in roots)
    return Phi, Gamma, roots, real_ok, algebraic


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
        ``Phi = [[1, h], [0, 1]]``, ``Gamma = [h^2/(2I), h/I]``.

    Raises
    ------
    SpecificationError
        ``h`` numeric and not > 0.
    ShapeError
        ``A`` not square or ``B`` with a different number of rows.
    DeriveError
        The eigenvalues of ``A`` cannot be found in closed form.
    """
    A = check_matrix("A", A, square=True)
    B = check_matrix("B", B, rows=A.rows)
    h = check_positive("h", h)
    Phi, Gamma, _, real_ok, algebraic = _zoh_raw(A, B, h)

    def tidy(e):
        return _finish(e, real_ok, algebraic)

    return ZOHDiscretization(A=A, B=B, h=h, Phi=Phi.applyfunc(tidy), Gamma=Gamma.applyfunc(tidy))


def _strip_leading_zeros(coeffs: list) -> list:
    while len(coeffs) > 1 and coeffs[0] == 0:
        coeffs = coeffs[1:]
    return coeffs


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
        ``b0 = b1 = 0.125/I`` for ``h = 0.5`` (Eq. 21).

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
    Phi, Gamma, roots, real_ok, algebraic = _zoh_raw(A, B, h)
    # Denominator straight from the sampled eigenvalues: exact and free of products of
    # trigonometric terms that would need trigsimp.
    den_expr = sp.Integer(1)
    for r, m in roots.items():
        den_expr *= (q - sp.exp(r * h)) ** m
    den_raw = sp.Poly(sp.expand(den_expr), q).all_coeffs()  # [1, c1, ..., cn]
    # adj(q I - Phi) = sum_k q^(n-1-k) M_k with M_0 = I, M_k = Phi M_(k-1) + c_k I
    # (Faddeev-LeVerrier, using the characteristic coefficients c_k of Phi), so the
    # numerator coefficients are C M_k Gamma without expanding a polynomial in q.
    num_raw = [D[0, 0] * den_raw[0]]
    M_k = sp.eye(n)
    for k in range(n):
        if k > 0:
            M_k = Phi * M_k + den_raw[k] * sp.eye(n)
        num_raw.append((C * M_k * Gamma)[0, 0] + D[0, 0] * den_raw[k + 1])
    den = [_finish(c, real_ok, algebraic) for c in den_raw]
    num = _strip_leading_zeros([_finish(c, real_ok, algebraic) for c in num_raw])
    numerator = tuple(num)
    denominator = tuple(den)
    expr = sp.Add(*[c * q**k for c, k in zip(num, range(len(num) - 1, -1, -1))]) / sp.Add(
        *[c * q**k for c, k in zip(den, range(len(den) - 1, -1, -1))]
    )
    return PulseTransferFunction(numerator=numerator, denominator=denominator, expr=expr, h=h)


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
        ``1/(I s^2)``: ``h^2/(2I) (q + 1)/(q - 1)^2`` (Eq. 20).

    Raises
    ------
    CausalityError
        Improper transfer function (``deg num > deg den``), message names ``num``.
    SpecificationError
        ``h`` not > 0, or ``den`` constant.
    """
    h = check_positive("h", h)
    A, B, C, D = controllable_canonical_form(num, den, var=var)
    return pulse_transfer_function(A, B, C, D, h=h)
