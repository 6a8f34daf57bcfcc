"""Second-order performance specifications and reference models (Eq. 11-12, 22-23, 32, 46).

Conventions: overshoot ``po_pct`` is in percent, ``PO = 100 exp(-zeta pi / sqrt(1 - zeta^2))``
(Eq. 11 printed without the minus sign, erratum E1); the settling time uses the 2 %
envelope rule ``Ts = 4/(zeta wn)`` (Eq. 11), an approximation of the true 2 % settling time.
Continuous polynomials are in ``s``, discrete ones in the forward-shift operator ``q``.
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

from ._checks import check_open_interval, check_positive
from .symbols import q, s

__all__ = [
    "damping_from_overshoot",
    "overshoot_from_damping",
    "natural_frequency_from_settling",
    "poles_from_damping",
    "SecondOrderSpec",
    "second_order_from_specs",
    "ContinuousReferenceModel",
    "continuous_reference_model",
    "DiscreteReferenceModel",
    "discrete_reference_model",
]


def _damped_factor(zeta: sp.Expr) -> sp.Expr:
    """``sqrt(1 - zeta^2)`` with the radicand put over a common denominator.

    For ``zeta`` from :func:`damping_from_overshoot` this collapses to
    ``pi / sqrt(pi^2 + ln(PO/100)^2)`` without calling ``simplify``.
    """
    return sp.sqrt(sp.together(1 - zeta**2))


def damping_from_overshoot(po_pct) -> sp.Expr:
    """Damping ratio giving a percent overshoot ``po_pct`` (inverse of Eq. 11, first line).

    Parameters
    ----------
    po_pct : number or sympy.Expr
        Percent overshoot of the step response; numeric values must be in (0, 100).

    Returns
    -------
    sympy.Expr
        ``zeta = -ln(PO/100) / sqrt(pi^2 + ln(PO/100)^2)``, the inverse of
        ``PO = 100 exp(-zeta pi / sqrt(1 - zeta^2))`` (Eq. 11 with its minus sign restored).

    Raises
    ------
    SpecificationError
        ``po_pct`` numeric and outside (0, 100).
    """
    po = check_open_interval("po_pct", po_pct, 0, 100)
    L = sp.log(po / 100)
    return -L / sp.sqrt(sp.pi**2 + L**2)


def overshoot_from_damping(zeta) -> sp.Expr:
    """Percent overshoot of ``wn^2/(s^2 + 2 zeta wn s + wn^2)``: Eq. 11 (minus sign restored).

    Parameters
    ----------
    zeta : number or sympy.Expr
        Damping ratio; numeric values must be in (0, 1) (underdamped; for zeta >= 1 there is
        no overshoot and the formula does not apply).

    Returns
    -------
    sympy.Expr
        ``100 exp(-zeta pi / sqrt(1 - zeta^2))`` in percent.

    Raises
    ------
    SpecificationError
        ``zeta`` numeric and outside (0, 1).
    """
    zeta = check_open_interval("zeta", zeta, 0, 1)
    return 100 * sp.exp(-zeta * sp.pi / _damped_factor(zeta))


def natural_frequency_from_settling(zeta, ts_s) -> sp.Expr:
    """Natural frequency from the 2 % settling-time rule ``Ts = 4/(zeta wn)`` (Eq. 11).

    Parameters
    ----------
    zeta : number or sympy.Expr
        Damping ratio, numeric in (0, 1) (the envelope rule is for underdamped responses).
    ts_s : number or sympy.Expr
        Settling time in seconds, numeric > 0.

    Returns
    -------
    sympy.Expr
        ``wn = 4 / (zeta Ts)`` in rad/s. The rule takes the time at which the envelope
        ``exp(-zeta wn t)`` reaches about 2 % (``e^-4 = 1.8 %``); the true 2 % settling time
        of the step response differs from it by up to a few tens of percent.

    Raises
    ------
    SpecificationError
        ``zeta`` outside (0, 1) or ``ts_s`` not > 0 (numeric values).
    """
    zeta = check_open_interval("zeta", zeta, 0, 1)
    ts = check_positive("ts_s", ts_s)
    return 4 / (zeta * ts)


def _poles(zeta: sp.Expr, wn: sp.Expr) -> tuple:
    sigma = zeta * wn
    omega_d = wn * _damped_factor(zeta)
    return (-sigma + sp.I * omega_d, -sigma - sp.I * omega_d)


def poles_from_damping(zeta, wn) -> tuple:
    """Poles of ``s^2 + 2 zeta wn s + wn^2`` for an underdamped pair (Eq. 12).

    Parameters
    ----------
    zeta : number or sympy.Expr
        Damping ratio; numeric values must be in (0, 1) (complex-conjugate poles).
    wn : number or sympy.Expr
        Natural frequency (rad/s); numeric values must be > 0.

    Returns
    -------
    tuple of two sympy.Expr
        ``(-zeta wn + j wn sqrt(1 - zeta^2), -zeta wn - j wn sqrt(1 - zeta^2))``: the pole
        with the positive imaginary part first.  For ``zeta = 0.5``, ``wn = 2``:
        ``-1 +/- j sqrt(3)``.

    Raises
    ------
    SpecificationError
        ``zeta`` numeric and outside (0, 1), or ``wn`` numeric and not > 0.
    """
    zeta = check_open_interval("zeta", zeta, 0, 1)
    wn = check_positive("wn", wn)
    return _poles(zeta, wn)


@dataclass(frozen=True)
class SecondOrderSpec:
    """A second-order closed loop from PO and Ts (Eq. 11-12).

    Attributes
    ----------
    po_pct, ts_s : sympy.Expr
        The specification (percent, seconds).
    zeta, wn : sympy.Expr
        Damping ratio and natural frequency (rad/s).
    poles : tuple of two sympy.Expr
        ``-zeta wn + j wn sqrt(1 - zeta^2)`` then ``-zeta wn - j wn sqrt(1 - zeta^2)`` (Eq. 12,
        :func:`poles_from_damping`).
    characteristic : sympy.Expr
        ``s^2 + 2 zeta wn s + wn^2``.
    """

    po_pct: sp.Expr
    ts_s: sp.Expr
    zeta: sp.Expr
    wn: sp.Expr
    poles: tuple
    characteristic: sp.Expr


def second_order_from_specs(po_pct, ts_s) -> SecondOrderSpec:
    """Damping, natural frequency and poles from PO and Ts (Eq. 11-12).

    Parameters
    ----------
    po_pct : number or sympy.Expr
        Percent overshoot, numeric in (0, 100).
    ts_s : number or sympy.Expr
        2 % settling time (s), numeric > 0.

    Returns
    -------
    SecondOrderSpec
        For PO = 20 %, Ts = 1 s the poles are ``-4 +/- j 4 pi / ln 5 = -4 +/- j 7.8079``
        (Eq. 12).

    Raises
    ------
    SpecificationError
        ``po_pct`` outside (0, 100) or ``ts_s`` not > 0.
    """
    po = check_open_interval("po_pct", po_pct, 0, 100)
    ts = check_positive("ts_s", ts_s)
    zeta = damping_from_overshoot(po)
    wn = 4 / (zeta * ts)
    poles = _poles(zeta, wn)  # Eq. 12 (poles_from_damping without re-validating)
    characteristic = s**2 + 2 * zeta * wn * s + wn**2
    return SecondOrderSpec(
        po_pct=po, ts_s=ts, zeta=zeta, wn=wn, poles=poles, characteristic=characteristic
    )


@dataclass(frozen=True)
class ContinuousReferenceModel:
    """Continuous reference model ``Gm(s) = bm0/(s^2 + am1 s + am2)`` (Eq. 32, 46).

    Attributes
    ----------
    zeta, wn : sympy.Expr
    bm0, am1, am2 : sympy.Expr
        ``wn^2``, ``2 zeta wn``, ``wn^2`` (unity static gain).
    Am : sympy.Matrix
        2x2 companion matrix ``[[0, 1], [-am2, -am1]]`` (Eq. 32).
    Bm : sympy.Matrix
        2x1 ``[0, bm0]`` (Eq. 32).
    transfer_function : sympy.Expr
        ``wn^2 / (s^2 + 2 zeta wn s + wn^2)`` (Eq. 46).
    """

    zeta: sp.Expr
    wn: sp.Expr
    bm0: sp.Expr
    am1: sp.Expr
    am2: sp.Expr
    Am: sp.Matrix
    Bm: sp.Matrix
    transfer_function: sp.Expr


def continuous_reference_model(zeta, wn) -> ContinuousReferenceModel:
    """Build the continuous second-order reference model of Eq. 32 / Eq. 46.

    Parameters
    ----------
    zeta : number or sympy.Expr
        Damping ratio, numeric > 0 (stable model; zeta >= 1 allowed).
    wn : number or sympy.Expr
        Natural frequency (rad/s), numeric > 0.

    Returns
    -------
    ContinuousReferenceModel

    Raises
    ------
    SpecificationError
        ``zeta`` or ``wn`` numeric and not > 0.
    """
    zeta = check_positive("zeta", zeta)
    wn = check_positive("wn", wn)
    bm0 = wn**2
    am1 = 2 * zeta * wn
    am2 = wn**2
    Am = sp.Matrix([[0, 1], [-am2, -am1]])
    Bm = sp.Matrix([0, bm0])
    return ContinuousReferenceModel(
        zeta=zeta,
        wn=wn,
        bm0=bm0,
        am1=am1,
        am2=am2,
        Am=Am,
        Bm=Bm,
        transfer_function=bm0 / (s**2 + am1 * s + am2),
    )


@dataclass(frozen=True)
class DiscreteReferenceModel:
    """Discrete reference model ``Gm(q) = bm0 q / (q^2 + am1 q + am2)`` (Eq. 22-23).

    Attributes
    ----------
    omega, zeta, h : sympy.Expr
        Natural frequency (rad/s), damping ratio and sampling period (s).
    am1, am2 : sympy.Expr
        ``-2 exp(-zeta omega h) cos(omega h sqrt(1 - zeta^2))`` and ``exp(-2 zeta omega h)``:
        the poles are ``z = exp(s_i h)`` for the roots ``s_i`` of
        ``s^2 + 2 zeta omega s + omega^2``.
    bm0 : sympy.Expr
        ``1 + am1 + am2`` (unity static gain, ``Gm(1) = 1``).
    Am, Bm : sympy.Expr
        ``q^2 + am1 q + am2`` and ``bm0 q``.
    transfer_function : sympy.Expr
        ``Bm / Am``. For omega = 1, zeta = 0.7, h = 0.5 it is
        ``0.1761 q / (q^2 - 1.3205 q + 0.4966)`` (Eq. 23).
    """

    omega: sp.Expr
    zeta: sp.Expr
    h: sp.Expr
    am1: sp.Expr
    am2: sp.Expr
    bm0: sp.Expr
    Am: sp.Expr
    Bm: sp.Expr
    transfer_function: sp.Expr


def discrete_reference_model(omega, zeta, h) -> DiscreteReferenceModel:
    """Sampled-pole second-order reference model with unity static gain (Eq. 22-23).

    Parameters
    ----------
    omega : number or sympy.Expr
        Natural frequency (rad/s), numeric > 0.
    zeta : number or sympy.Expr
        Damping ratio, numeric in (0, 1) (complex continuous poles).
    h : number or sympy.Expr
        Sampling period (s), numeric > 0.

    Returns
    -------
    DiscreteReferenceModel

    Raises
    ------
    SpecificationError
        A numeric argument outside its domain.
    """
    omega = check_positive("omega", omega)
    zeta = check_open_interval("zeta", zeta, 0, 1)
    h = check_positive("h", h)
    wd_h = omega * h * sp.sqrt(1 - zeta**2)
    # With symbols, cos's automatic evaluation only asks (at great cost: the sign of 1 - zeta^2
    # by real-root isolation) whether the argument is real, and cannot simplify anything.
    am1 = -2 * sp.exp(-zeta * omega * h) * sp.cos(wd_h, evaluate=wd_h.is_number)
    am2 = sp.exp(-2 * zeta * omega * h)
    bm0 = 1 + am1 + am2
    Am = q**2 + am1 * q + am2
    Bm = bm0 * q
    return DiscreteReferenceModel(
        omega=omega,
        zeta=zeta,
        h=h,
        am1=am1,
        am2=am2,
        bm0=bm0,
        Am=Am,
        Bm=Bm,
        transfer_function=Bm / Am,
    )
