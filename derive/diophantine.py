"""Diophantine equation and minimum-degree pole placement (paper Eq. 24-29, 47-50).

Polynomials are SymPy expressions in one variable ``var`` (the forward-shift
operator ``q`` for the sampled self-tuning regulator of Section IV-B, the Laplace
variable ``s`` for the output-feedback MRAC of Section IV-D).  Coefficients may be
numbers or SymPy symbols/expressions; results are exact SymPy expressions.  Float
coefficients are read as the decimals they print as (``0.3 = 3/10``), the design is done
exactly and its coefficients are rounded back to floats, so a common factor or a remainder
that is exact in the data is exact in the design; with float data, roots of ``A`` and ``B``
that agree to a relative ``NEAR_ROOT_RTOL`` (split by round-off) also raise
:class:`CoprimeError`.

Conventions (Åström & Wittenmark, *Adaptive Control*, 2nd ed., Sec. 3.2-3.3):
the process is ``A y = B u``, the controller ``R u = T u_c - S y`` (Eq. 24/47) and
the closed loop from ``u_c`` to ``y`` is ``B T / (A R + B S)``.  ``B = B+ B-`` with
``B+`` monic (the cancelled process zeros).  The design solves the
degree-consistent Diophantine equation ``A R' + B- S = A0 Am`` and sets
``R = R' B+`` and ``T = A0 Bm'`` with ``Bm = B- Bm'``, so that the real closed-loop
identity is ``A R + B S = B+ A0 Am``.  The paper prints Eq. 25 as
``A R + B S = A0 Am``, which is degree-inconsistent once ``R = R' B+``
(design note 4); :attr:`PolePlacementDesign.eq25_residual` exposes that residual.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import sympy as sp

from derive._checks import (
    CausalityError,
    CompatibilityError,
    CoprimeError,
    DegreeError,
    DeriveError,
    check_nonnegative_int,
    check_number_or_symbol,
    check_polynomial,
    check_positive,
    float_fields,
    float_result,
    rationalize_floats,
    SpecificationError,
)
from derive.symbols import q, s

__all__ = [
    "solve_diophantine",
    "PolePlacementDesign",
    "minimum_degree_pole_placement",
    "OutputFeedbackDesign",
    "continuous_output_feedback_design",
]

_CANCEL_CHOICES = ("all", "none", "stable")


# --------------------------------------------------------------------------- helpers
def _clean(c: sp.Expr) -> sp.Expr:
    """Exact normal form of one coefficient (rational functions, radicals)."""
    c = sp.sympify(c)
    if c.is_Rational or c.is_Float:
        return c
    if c.is_number:
        if c.has(sp.Float):
            return sp.expand(c)
        return sp.expand(sp.radsimp(sp.expand(c)))
    return sp.cancel(sp.together(c))


def _degree(expr: sp.Expr, var: sp.Symbol) -> int:
    """Degree in ``var``; ``-1`` for the zero polynomial (leading symbols assumed nonzero)."""
    expr = sp.expand(expr)
    if expr == 0:
        return -1
    return sp.Poly(expr, var).degree()


def _coeffs_ascending(expr: sp.Expr, var: sp.Symbol, n: int) -> list[sp.Expr]:
    """Coefficients of ``var**0 .. var**(n-1)`` (zero-padded)."""
    expr = sp.expand(expr)
    if expr == 0:
        return [sp.Integer(0)] * n
    poly = sp.Poly(expr, var)
    out = [sp.Integer(0)] * n
    for (k,), c in poly.terms():
        out[k] = c
    return out


def _from_coeffs(coeffs, var: sp.Symbol) -> sp.Expr:
    """``sum(c_k var**k)`` with cleaned coefficients ``coeffs`` (ascending powers)."""
    return sp.Add(*[_clean(c) * var**k for k, c in enumerate(coeffs)])


def _normal(expr: sp.Expr, var: sp.Symbol) -> sp.Expr:
    """Polynomial ``expr`` collected in powers of ``var`` with cleaned coefficients."""
    d = _degree(expr, var)
    if d < 0:
        return sp.Integer(0)
    return _from_coeffs(_coeffs_ascending(expr, var, d + 1), var)


def _checked_degrees(A: sp.Expr, B: sp.Expr, C: sp.Expr, c_name: str, var: sp.Symbol):
    """Degrees of the process ``A``, ``B`` and of ``C`` (``Ac`` or ``Am``), checked.

    DegreeError when ``A`` is constant or ``B``/``C`` is the zero polynomial.
    """
    dA, dB, dC = _degree(A, var), _degree(B, var), _degree(C, var)
    if dA < 1:
        raise DegreeError(f"A: must have degree >= 1 in {var}, got {A}")
    if dB < 0:
        raise DegreeError("B: must be a nonzero polynomial")
    if dC < 0:
        raise DegreeError(f"{c_name}: must be a nonzero polynomial")
    return dA, dB, dC


def _leading_coeff(expr: sp.Expr, var: sp.Symbol) -> sp.Expr:
    return sp.Poly(sp.expand(expr), var).LC()


def _is_zero(expr: sp.Expr) -> bool:
    """Whether ``expr`` is identically zero (cheap exact tests first, ``simplify`` last).

    ``expand`` then ``cancel`` decide every rational function: a numerator that is a nonzero
    polynomial with rational coefficients in independent symbols is not identically zero.
    Anything else (radicals, functions, floats, algebraic coefficients) falls back to
    ``simplify``, as before.
    """
    expr = sp.expand(expr)
    if expr == 0:
        return True
    if expr.is_Rational:
        return False
    num = sp.fraction(sp.cancel(sp.together(expr)))[0]
    if num == 0:
        return True
    gens = sorted(num.free_symbols, key=sp.default_sort_key)
    if gens:
        try:
            poly = sp.Poly(num, *gens)
        except sp.PolynomialError:
            poly = None
        if poly is not None and (poly.domain.is_ZZ or poly.domain.is_QQ) and not poly.is_zero:
            return False
    return sp.simplify(expr) == 0


def _common_factor(A: sp.Expr, B: sp.Expr, var: sp.Symbol):
    """Nonconstant gcd of A and B in ``var`` (None when coprime or undecidable)."""
    try:
        pa, pb = sp.Poly(A, var), sp.Poly(B, var)
        if pa.domain.is_RR or pa.domain.is_CC or pb.domain.is_RR or pb.domain.is_CC:
            return None  # float coefficients: no exact gcd; the solve detects singularity
        g = sp.gcd(pa, pb)
    except (sp.PolynomialError, NotImplementedError):  # pragma: no cover - exotic domains
        return None
    if g.degree() > 0:
        return g.monic().as_expr()
    return None


#: Relative distance below which a root of A and a root of B count as common (float data).
NEAR_ROOT_RTOL = 1e-9


def _numeric_roots(poly: sp.Poly) -> list:
    """Roots (30 digits) of a polynomial with rational coefficients, each distinct root once."""
    from mpmath.libmp.libhyper import NoConvergence  # SymPy's dependency: its error class

    roots = []
    for factor, _ in poly.sqf_list()[1]:
        if factor.degree() > 0:
            try:  # square-free: simple roots, on which nroots converges
                roots.extend(factor.nroots(n=30, maxsteps=500))
            except NoConvergence:  # pragma: no cover
                roots.extend(r.evalf(30) for r in factor.all_roots())
    return roots


def _check_near_common_root(A: sp.Expr, B: sp.Expr, var: sp.Symbol, names=("A", "B")) -> None:
    """CoprimeError when float data put a root of ``A`` and one of ``B`` within rounding.

    Float coefficients are read as exact decimals, so a common factor that is exact in the
    decimals is found exactly; this catches the one that float round-off has split (e.g.
    coefficients computed from roots). Roots ``a`` of A and ``b`` of B with
    ``|a - b| <= NEAR_ROOT_RTOL max(1, |a|, |b|)`` count as common: a solution would then be
    of the order of ``1 / |a - b|``, numbers that carry no digit of the data.
    """
    try:
        pa, pb = sp.Poly(A, var), sp.Poly(B, var)
    except sp.PolynomialError:  # pragma: no cover - checked polynomials
        return
    if not all(p.domain.is_QQ or p.domain.is_ZZ for p in (pa, pb)):
        return  # symbolic coefficients: only the exact gcd applies
    if pa.degree() < 1 or pb.degree() < 1:
        return
    tol = sp.Float(NEAR_ROOT_RTOL, 30)
    for ra in _numeric_roots(pa):
        for rb in _numeric_roots(pb):
            if sp.Abs(ra - rb) <= tol * sp.Max(1, sp.Abs(ra), sp.Abs(rb)):
                raise CoprimeError(
                    f"{names[0]}, {names[1]}: must be coprime, {names[0]} has a root at "
                    f"{var} = {sp.N(ra, 12)} and {names[1]} one at {sp.N(rb, 12)} (equal to "
                    f"a relative {NEAR_ROOT_RTOL:g}): a common factor up to float round-off"
                )


def _ratio(num: sp.Expr, den: sp.Expr, var: sp.Symbol) -> sp.Expr:
    """``num / den`` with common factors cancelled and a monic denominator in ``var``."""
    frac = sp.cancel(sp.expand(num) / sp.expand(den), var, extension=True)
    n, d = sp.fraction(frac)
    lc = _leading_coeff(d, var)
    return _normal(n / lc, var) / _normal(d / lc, var)


def _divides(divisor: sp.Expr, dividend: sp.Expr, var: sp.Symbol):
    """Return the exact quotient ``dividend / divisor`` or None when the remainder is nonzero."""
    quo, rem = sp.div(sp.expand(dividend), sp.expand(divisor), var)
    if _is_zero(rem):
        return _normal(quo, var)
    return None


# --------------------------------------------------------------------------- Diophantine
def solve_diophantine(A, B, Ac, *, var=q, deg_R=None, deg_S=None) -> tuple[sp.Expr, sp.Expr]:
    """Solve ``A R + B S = Ac`` for polynomials ``R`` and ``S`` (paper Eq. 25, 49).

    The coefficients of ``R`` and ``S`` are the unknowns of the Sylvester linear
    system obtained by equating the coefficients of every power of ``var``.

    Parameters
    ----------
    A, B, Ac : polynomial expressions in ``var`` (numbers, symbols or sympy.Poly)
        ``A`` must have degree >= 1 and be coprime with ``B``.
    var : sympy.Symbol, optional
        Polynomial variable (default ``q``; use ``s`` for continuous designs).
    deg_R, deg_S : int, optional
        Degree bounds of the unknowns.  Defaults give the minimum-degree solution
        (Åström & Wittenmark Sec. 3.2): ``deg S = deg A - 1`` and
        ``deg R = deg Ac - deg A``.

    Returns
    -------
    R, S : sympy.Expr
        Polynomials in ``var`` (coefficients collected and simplified). Float coefficients
        in the data give float coefficients: the exact solution for the decimals the
        floats print as, rounded to their precision.

    Raises
    ------
    TypeError
        An argument is not a polynomial in ``var`` or a degree is not an int.
    CoprimeError
        ``A, B: must be coprime ...`` when they share a nonconstant factor (then
        the system is singular, or unsolvable when the factor does not divide Ac); with
        float data also when a root of ``A`` and one of ``B`` agree to a relative
        ``NEAR_ROOT_RTOL`` (a common factor split by round-off).
    DegreeError
        Impossible degrees; the message names ``deg_R``, ``deg_S``, ``Ac`` or ``A``.
    """
    A = check_polynomial("A", A, var)
    B = check_polynomial("B", B, var)
    Ac = check_polynomial("Ac", Ac, var)
    (A, B, Ac), digits = rationalize_floats(A, B, Ac)
    dA, dB, dAc = _checked_degrees(A, B, Ac, "Ac", var)
    user_R, user_S = deg_R is not None, deg_S is not None
    dS = dA - 1 if deg_S is None else check_nonnegative_int("deg_S", deg_S)
    if deg_R is None:
        dR = dAc - dA
        if dR < 0:
            raise DegreeError(
                f"Ac: degree {dAc} is smaller than deg A = {dA}; A R + B S = Ac needs "
                f"deg Ac >= deg A (or pass deg_R)"
            )
    else:
        dR = check_nonnegative_int("deg_R", deg_R)

    g = _common_factor(A, B, var)
    if g is not None:
        divides = _divides(g, Ac, var) is not None
        shown = g if digits is None else float_result(g, digits)
        raise CoprimeError(
            f"A, B: must be coprime, common factor {shown} "
            + ("divides Ac, so the solution is not unique (singular Sylvester system)"
               if divides else "does not divide Ac, so A R + B S = Ac has no solution")
        )
    if digits is not None:
        _check_near_common_root(A, B, var)

    n_eq = max(dA + dR, dB + dS, dAc) + 1
    a = _coeffs_ascending(A, var, n_eq)
    b = _coeffs_ascending(B, var, n_eq)
    rhs = sp.Matrix(_coeffs_ascending(Ac, var, n_eq))
    r_unknowns = sp.symbols(f"_r0:{dR + 1}", cls=sp.Dummy)
    s_unknowns = sp.symbols(f"_s0:{dS + 1}", cls=sp.Dummy)
    M = sp.zeros(n_eq, dR + dS + 2)
    for k in range(n_eq):
        for i in range(dR + 1):
            if 0 <= k - i <= dA:
                M[k, i] = a[k - i]
        for j in range(dS + 1):
            if 0 <= k - j <= dB:
                M[k, dR + 1 + j] = b[k - j]
    unknowns = list(r_unknowns) + list(s_unknowns)
    solution = sp.linsolve((M, rhs), unknowns)

    if solution == sp.S.EmptySet or not solution:
        name = "deg_S" if (user_S and dS < dA - 1) else ("deg_R" if user_R else "Ac")
        need_R = max(dAc, dA + dB - 1) - dA
        raise DegreeError(
            f"{name}: A R + B S = Ac has no solution with deg R <= {dR} and deg S <= {dS} "
            f"(deg A = {dA}, deg B = {dB}, deg Ac = {dAc}); the minimum-degree solution "
            f"has deg S = {dA - 1} and needs deg R >= {need_R}"
        )
    values = next(iter(solution))
    free = set(unknowns) & set().union(*[sp.sympify(v).free_symbols for v in values])
    if free:
        if dS >= dA:
            raise DegreeError(
                f"deg_S: deg S <= {dS} is not below deg A = {dA}, so the solution is not "
                f"unique ({len(free)} free coefficient(s)); use deg_S <= {dA - 1}"
            )
        raise CoprimeError(  # pragma: no cover - float coefficients near a common factor
            "A, B: must be coprime, the Sylvester system is singular"
        )
    R = _from_coeffs(values[: dR + 1], var)
    S = _from_coeffs(values[dR + 1:], var)
    if digits is not None:
        return float_result(R, digits), float_result(S, digits)
    return R, S


# --------------------------------------------------------------------------- factorization
def _abs_minus_one(root) -> sp.Expr:
    return sp.N(sp.Abs(root) - 1, 50)


def _strictly_inside(root) -> bool:
    """|root| < 1 strictly (roots on the unit circle count as outside)."""
    return bool(_abs_minus_one(root) < -sp.Float("1e-30", 50))


def _split_stable(B: sp.Expr, var: sp.Symbol) -> tuple[sp.Expr, sp.Expr]:
    """Factor numeric ``B = B+ B-`` with B+ monic holding the zeros strictly inside |var| < 1."""
    poly = sp.Poly(B, var)
    lc = poly.LC()
    inside_parts: list[sp.Expr] = []
    outside_parts: list[sp.Expr] = []
    if poly.domain.is_ZZ or poly.domain.is_QQ:
        _, factors = sp.factor_list(poly)
        for f, mult in factors:
            f_monic = f.monic()
            roots = f_monic.all_roots()
            inside = [r for r in roots if _strictly_inside(r)]
            if len(inside) == len(roots):
                inside_parts.append(f_monic.as_expr() ** mult)
            elif not inside:
                outside_parts.append(f_monic.as_expr() ** mult)
            else:
                outside = [r for r in roots if not _strictly_inside(r)]
                inside_parts.append(sp.Mul(*[var - r for r in inside]) ** mult)
                outside_parts.append(sp.Mul(*[var - r for r in outside]) ** mult)
    else:
        if poly.domain.is_RR or poly.domain.is_CC:
            roots = poly.nroots(n=30)
        else:
            root_map = sp.roots(poly)
            if sum(root_map.values()) != poly.degree():
                raise DeriveError(
                    f"B: cannot factor {B} exactly to find its stable zeros; pass Bplus"
                )
            roots = [r for r, m in root_map.items() for _ in range(m)]
        for r in roots:
            (inside_parts if _strictly_inside(r) else outside_parts).append(var - r)
    Bplus = _normal(sp.Mul(*inside_parts), var)
    Bminus = _normal(lc * sp.Mul(*outside_parts), var)
    return Bplus, Bminus


def _factor_B(B, var, cancel, Bplus):
    """Return (Bplus, Bminus, cancel_label)."""
    if Bplus is not None:
        Bplus = check_polynomial("Bplus", Bplus, var)
        if _degree(Bplus, var) < 0:
            raise CompatibilityError("Bplus: must be a nonzero polynomial")
        Bplus = _normal(Bplus / _leading_coeff(Bplus, var), var)
        Bminus = _divides(Bplus, B, var)
        if Bminus is None:
            raise CompatibilityError(f"Bplus: must divide B = {B}, got {Bplus}")
        return Bplus, Bminus, "explicit"
    if cancel == "all":
        lc = _leading_coeff(B, var)
        return _normal(B / lc, var), _clean(lc), "all"
    if cancel == "none":
        return sp.Integer(1), _normal(B, var), "none"
    # cancel == "stable"
    if (B.free_symbols - {var}) or _degree(B, var) == 0:
        return sp.Integer(1), _normal(B, var), "stable"
    Bp, Bm_ = _split_stable(B, var)
    return Bp, Bm_, "stable"


def _hidden_mode_error(g: sp.Expr) -> CoprimeError:
    return CoprimeError(
        f"A, B: must be coprime, common factor {g} (a cancelled common factor "
        f"would be a hidden closed-loop mode)"
    )


# --------------------------------------------------------------------------- pole placement
@dataclass(frozen=True)
class PolePlacementDesign:
    """Result of :func:`minimum_degree_pole_placement` (paper Eq. 24-29).

    Controller ``R u = T u_c - S y`` (Eq. 24).  ``B = Bplus * Bminus``,
    ``Bm = Bminus * Bm_prime``, ``A R_prime + Bminus S = A0 Am`` (degree-consistent
    Eq. 25), ``R = R_prime * Bplus``, ``T = A0 * Bm_prime``.

    Attributes
    ----------
    A, B, Am, Bm, A0, Bplus, Bminus, Bm_prime, R_prime, R, S, T : sympy.Expr
        Polynomials in ``var``.
    closed_loop : sympy.Expr
        ``B T / (A R + B S)`` with common factors cancelled (equals ``Bm / Am``).
    cancel : str
        ``"all"``, ``"none"``, ``"stable"`` or ``"explicit"`` (Bplus given).
    var : sympy.Symbol
    degrees : dict
        Degrees of ``A, B, Am, Bm, A0, Bplus, Bminus, R, S, T`` (keys as named).
    Ac : sympy.Expr
        The real closed-loop characteristic polynomial ``Bplus A0 Am`` (expanded);
        ``A R + B S - Ac`` expands to zero.
    """

    A: sp.Expr
    B: sp.Expr
    Am: sp.Expr
    Bm: sp.Expr
    A0: sp.Expr
    Bplus: sp.Expr
    Bminus: sp.Expr
    Bm_prime: sp.Expr
    R_prime: sp.Expr
    R: sp.Expr
    S: sp.Expr
    T: sp.Expr
    closed_loop: sp.Expr
    cancel: str
    var: sp.Symbol
    degrees: dict = field(default_factory=dict)
    Ac: sp.Expr = sp.Integer(0)

    @property
    def characteristic(self) -> sp.Expr:
        """``A R + B S`` expanded (the controller's actual closed-loop polynomial)."""
        return sp.expand(self.A * self.R + self.B * self.S)

    @property
    def eq25_residual(self) -> sp.Expr:
        """``A R + B S - A0 Am`` of Eq. 25 *as printed*; nonzero whenever deg Bplus > 0."""
        return sp.expand(self.A * self.R + self.B * self.S - self.A0 * self.Am)


def minimum_degree_pole_placement(
    A, B, Am, Bm=None, *, var=q, cancel="all", Bplus=None, A0=None, continuous=None
) -> PolePlacementDesign:
    """Minimum-degree pole placement (Åström & Wittenmark Algorithm 3.1; paper Eq. 24-29).

    Process ``A y = B u`` (Eq. 21), reference model ``Bm / Am`` (Eq. 22), controller
    ``R u = T u_c - S y`` (Eq. 24).

    1. Factor ``B = B+ B-`` with ``B+`` monic (the cancelled zeros).
    2. Check compatibility: ``deg Am - deg Bm >= deg A - deg B`` and ``Bm = B- Bm'``.
    3. Observer ``A0`` of degree ``max(0, 2 deg A - deg Am - deg B+ - 1)``.
    4. Solve ``A R' + B- S = A0 Am`` with ``deg S < deg A`` (the degree-consistent
       Eq. 25, design note 4); ``R = R' B+`` (step 8), ``T = A0 Bm'`` (step 5).
    5. Check causality: ``deg S <= deg R`` and ``deg T <= deg R``.

    Parameters
    ----------
    A, B : polynomials in ``var``
        Process denominator and numerator (coprime, ``deg B <= deg A``).
    Am : polynomial
        Desired closed-loop (model) poles.
    Bm : polynomial or None
        Model numerator.  ``None`` chooses unity static gain,
        ``Bm = beta B- var**k`` with ``k = deg Am - (deg A - deg B) - deg B-`` and
        ``beta = Am(1) / B-(1)`` (paper step 4: ``Bm' = Am(1) q**(n - d0) / b0``);
        for a continuous design ``k = 0`` and ``beta = Am(0) / B-(0)``.
    var : sympy.Symbol
        ``q`` (default) or ``s``.
    cancel : {"all", "none", "stable"}
        ``"all"`` (paper): ``B- = lc(B)``, every process zero is cancelled; for the
        sampled double integrator this cancels ``q = -1`` and puts the controller pole
        ``R = q + 1`` on the unit circle (design note 5).  ``"none"``: ``B+ = 1``.
        ``"stable"``: cancel only zeros strictly inside the unit circle (numeric B;
        a symbolic B is treated as ``"none"``; roots of ``|z| = 1`` are kept).
    Bplus : polynomial, optional
        Explicit cancelled factor (must divide B; normalized monic); overrides
        ``cancel`` and the result's ``cancel`` is ``"explicit"``.
    A0 : polynomial, optional
        Observer polynomial; default ``var**deg_A0``.  A user ``A0`` may have a
        higher degree than the minimum (Å&W Sec. 3.3), never lower.
    continuous : bool, optional
        Only affects the default ``Bm``; default ``var == s``.

    Returns
    -------
    PolePlacementDesign

    Raises
    ------
    TypeError
        Non-polynomial input (message names the argument).
    CoprimeError
        ``A, B`` share a factor.
    CompatibilityError
        Pole excess of the model too small, ``Bm`` not divisible by ``B-``, bad ``Bplus``.
    CausalityError
        Improper process, ``A0`` of too low degree, or a noncausal ``R, S, T``.
    """
    if not isinstance(var, sp.Symbol):
        raise TypeError(f"var: expected a SymPy Symbol, got {type(var).__name__}")
    if not isinstance(cancel, str):
        raise TypeError(f"cancel: expected one of {_CANCEL_CHOICES}, got {type(cancel).__name__}")
    if cancel not in _CANCEL_CHOICES:
        raise DeriveError(f"cancel: must be one of {_CANCEL_CHOICES}, got {cancel!r}")
    exact, digits = rationalize_floats(A, B, Am, Bm, Bplus, A0)
    if digits is not None:
        # Float data: solve exactly for the decimals the floats print as, round at the end.
        A_x = _normal(check_polynomial("A", exact[0], var), var)
        B_x = _normal(check_polynomial("B", exact[1], var), var)
        g = _common_factor(A_x, B_x, var)
        if g is not None:
            raise _hidden_mode_error(float_result(g, digits))
        _check_near_common_root(A_x, B_x, var)
        design = minimum_degree_pole_placement(
            *exact[:4], var=var, cancel=cancel, Bplus=exact[4], A0=exact[5],
            continuous=continuous,
        )
        return float_fields(design, digits)
    A = _normal(check_polynomial("A", A, var), var)
    B = _normal(check_polynomial("B", B, var), var)
    Am = _normal(check_polynomial("Am", Am, var), var)
    if Bm is not None:
        Bm = _normal(check_polynomial("Bm", Bm, var), var)
    if continuous is None:
        continuous = var == s
    dA, dB, dAm = _checked_degrees(A, B, Am, "Am", var)
    if dB > dA:
        raise CausalityError(
            f"B: deg B = {dB} exceeds deg A = {dA}; the process B/A must be proper"
        )
    g = _common_factor(A, B, var)
    if g is not None:
        raise _hidden_mode_error(g)

    Bplus, Bminus, label = _factor_B(B, var, cancel, Bplus)
    dBp, dBmi = _degree(Bplus, var), _degree(Bminus, var)
    d0 = dA - dB

    if Bm is None:
        at = sp.Integer(0) if continuous else sp.Integer(1)
        Bminus_at = _clean(Bminus.subs(var, at))
        if _is_zero(Bminus_at):
            raise CompatibilityError(
                f"B: the uncancelled zeros B- = {Bminus} vanish at {var} = {at}, "
                f"unity static gain is impossible; pass Bm"
            )
        beta = _clean(Am.subs(var, at) / Bminus_at)
        k = 0 if continuous else max(0, dAm - d0 - dBmi)
        Bm = _normal(beta * Bminus * var**k, var)
    dBm = _degree(Bm, var)
    if dBm < 0:
        raise CompatibilityError("Bm: must be a nonzero polynomial")
    if dAm - dBm < d0:
        raise CompatibilityError(
            f"Am, Bm: pole excess deg Am - deg Bm = {dAm - dBm} is smaller than the "
            f"process pole excess {d0}"
        )
    Bm_prime = _divides(Bminus, Bm, var)
    if Bm_prime is None:
        raise CompatibilityError(
            f"Bm: must contain the uncancelled process zeros B- = {Bminus} "
            f"(Bm = B- Bm'), got Bm = {Bm}"
        )

    dA0_min = max(0, 2 * dA - dAm - dBp - 1)
    if A0 is None:
        A0 = var**dA0_min
    else:
        A0 = _normal(check_polynomial("A0", A0, var), var)
        dA0 = _degree(A0, var)
        if dA0 < 0:
            raise CausalityError("A0: must be a nonzero polynomial")
        if dA0 < dA0_min:
            raise CausalityError(
                f"A0: deg A0 = {dA0} is below 2 deg A - deg Am - deg B+ - 1 = {dA0_min}; "
                f"the controller would not be causal (deg S = {dA - 1} > deg R)"
            )

    R_prime, S = solve_diophantine(A, Bminus, sp.expand(A0 * Am), var=var)
    R = _normal(R_prime * Bplus, var)
    T = _normal(A0 * Bm_prime, var)
    dR, dS, dT = _degree(R, var), _degree(S, var), _degree(T, var)
    if dS > dR:
        raise CausalityError(f"S: deg S = {dS} exceeds deg R = {dR}; the controller is not causal")
    if dT > dR:
        raise CausalityError(f"T: deg T = {dT} exceeds deg R = {dR}; the controller is not causal")

    Ac = _normal(Bplus * A0 * Am, var)
    closed_loop = _ratio(B * T, A * R + B * S, var)
    degrees = {
        "A": dA, "B": dB, "Am": dAm, "Bm": dBm, "A0": _degree(A0, var),
        "Bplus": dBp, "Bminus": dBmi, "R": dR, "S": dS, "T": dT,
    }
    return PolePlacementDesign(
        A=A, B=B, Am=Am, Bm=Bm, A0=A0, Bplus=Bplus, Bminus=Bminus, Bm_prime=Bm_prime,
        R_prime=R_prime, R=R, S=S, T=T, closed_loop=closed_loop, cancel=label, var=var,
        degrees=degrees, Ac=Ac,
    )


# --------------------------------------------------------------------------- Eq. 47-50
@dataclass(frozen=True)
class OutputFeedbackDesign:
    """Continuous pole placement for the output-feedback MRAC (paper Eq. 44-50, 54).

    Process ``G = b0 B / A`` with ``A = s**2``, ``B = 1`` (Eq. 44-45); controller
    ``R u = T u_c - S y`` (Eq. 47) with ``A0 = s + a0``, ``S = s0 s + s1``,
    ``R = R1 = s + r1``, ``T = t0 A0 = t0 s + t1`` (Eq. 48) from
    ``A R1 + b0 S = A0 Am`` (Eq. 49).

    Attributes
    ----------
    b0, a0, zeta, wn : sympy.Expr
        Inputs.
    r1, s0, s1, t0, t1 : sympy.Expr
        Eq. 50.
    r1_prime : sympy.Expr
        ``r1 - a0``: the first entry of theta in Eq. 54, because
        ``u = -theta^T (P1 phi)`` realizes ``(A0 + r1') u = T u_c - S y``.
    A0, R, S, T : sympy.Expr
        Polynomials in ``s``.
    Am : sympy.Expr
        ``s**2 + 2 zeta wn s + wn**2`` (Eq. 46).
    closed_loop : sympy.Expr
        ``b0 T / (A R + b0 S)``; equals ``wn**2 / Am`` (Eq. 46).
    """

    b0: sp.Expr
    a0: sp.Expr
    zeta: sp.Expr
    wn: sp.Expr
    r1: sp.Expr
    s0: sp.Expr
    s1: sp.Expr
    t0: sp.Expr
    t1: sp.Expr
    r1_prime: sp.Expr
    A0: sp.Expr
    R: sp.Expr
    S: sp.Expr
    T: sp.Expr
    Am: sp.Expr = sp.Integer(0)
    closed_loop: sp.Expr = sp.Integer(0)


def continuous_output_feedback_design(*, b0, zeta, wn, a0) -> OutputFeedbackDesign:
    """Solve Eq. 49, ``A R1 + b0 S = A0 Am``, and return the Eq. 50 coefficients.

    Parameters
    ----------
    b0 : number or sympy.Expr
        High-frequency gain ``1/I`` (Eq. 45); nonzero when numeric.
    zeta, wn : number or sympy.Expr
        Reference-model damping and natural frequency (Eq. 46); > 0 when numeric.
    a0 : number or sympy.Expr
        Observer pole, ``A0 = s + a0`` (Eq. 48); > 0 when numeric.

    Returns
    -------
    OutputFeedbackDesign
        ``r1 = 2 zeta wn + a0``, ``s0 = (2 zeta wn a0 + wn**2)/b0``,
        ``s1 = a0 wn**2 / b0``, ``t0 = wn**2 / b0``, ``t1 = a0 wn**2 / b0`` (Eq. 50),
        where ``t0`` gives the closed loop ``b0 T / (A R1 + b0 S) = wn**2 / Am``.

    Raises
    ------
    SpecificationError
        ``b0`` numeric and zero, or ``zeta``, ``wn``, ``a0`` numeric and not > 0.
    TypeError
        A non-numeric, non-SymPy argument (message names it).
    """
    b0 = check_number_or_symbol("b0", b0)
    if b0.is_number and b0 == 0:
        raise SpecificationError(f"b0: must be nonzero, got {b0}")
    zeta = check_positive("zeta", zeta)
    wn = check_positive("wn", wn)
    a0 = check_positive("a0", a0)
    exact, digits = rationalize_floats(b0, zeta, wn, a0)
    if digits is not None:
        b0_x, zeta_x, wn_x, a0_x = exact
        design = continuous_output_feedback_design(b0=b0_x, zeta=zeta_x, wn=wn_x, a0=a0_x)
        return float_fields(design, digits)
    A = s**2
    A0 = s + a0
    Am = _normal(s**2 + 2 * zeta * wn * s + wn**2, s)
    R1, S = solve_diophantine(A, b0, sp.expand(A0 * Am), var=s)
    r1 = _clean(sp.Poly(R1, s).coeff_monomial(1))
    s0 = _clean(sp.Poly(S, s).coeff_monomial(s))
    s1 = _clean(sp.Poly(S, s).coeff_monomial(1))
    # T = t0 A0; closed loop b0 t0 A0 / (A0 Am) = b0 t0 / Am must equal wn**2 / Am (Eq. 46).
    Bm = Am.subs(s, 0)
    t0 = _clean(Bm / b0)
    t1 = _clean(t0 * a0)
    T = _normal(t0 * A0, s)
    closed_loop = _ratio(b0 * T, A * R1 + b0 * S, s)
    return OutputFeedbackDesign(
        b0=b0, a0=a0, zeta=zeta, wn=wn, r1=r1, s0=s0, s1=s1, t0=t0, t1=t1,
        r1_prime=_clean(r1 - a0), A0=A0, R=R1, S=S, T=T, Am=Am, closed_loop=closed_loop,
    )
