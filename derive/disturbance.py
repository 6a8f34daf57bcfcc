"""Disturbance estimation for MRAC (paper Eq. 58-59) and the input low-pass filter (Sec. V-E).

Sign convention: the (wind) disturbance torque ``d`` adds to the control input of an axis,
``I x2' = u_d + d``.  The controller applies ``u_d = u - d_hat`` (Eq. 59), so the plant sees
``u + (d - d_hat)``: when ``d_hat -> d`` it sees the MRAC input ``u``.

Adaptation law (Eq. 58, printed ``d_hat' = +gamma_d e`` with a scalar gain although Table IV
gives ``gamma_d = [5 5]``):

* ``form="vector"`` (default, erratum E10): ``d_hat' = gamma_d^T e`` with ``e = [e1, e2]``
  (position and rate errors, ``e = x - xm``) and ``gamma_d`` a 2-vector;
* ``form="btpe"``: ``d_hat' = gamma_d B^T P e`` with ``B = [0, 1/I]^T`` and the Lyapunov
  ``P`` of the full-state MRAC (Eq. 41).  This is the law for which the Lyapunov function
  ``V + (d_hat - d)^2 / (2 gamma_d)`` has no disturbance cross term in its derivative along
  ``e' = Am e + Psi theta~ + B (d - d_hat)``.

Both give ``d_hat`` increasing for a positive error (the plant runs ahead of the model, as a
positive disturbance torque makes it), since ``gamma_d > 0`` and ``P12, P22 > 0``.

Low-pass filter: ``wc / (s + wc)`` with ``wc = 2 pi fc``, discretized exactly (zero-order hold,
:func:`derive.sampling.zoh`): ``uf(k+1) = alpha uf(k) + (1 - alpha) u(k)``, ``alpha = exp(-wc h)``.
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

from derive._checks import DeriveError, ShapeError, check_matrix, check_positive
from derive.sampling import zoh
from derive.symbols import I_x, q, s

__all__ = [
    "DisturbanceRejection",
    "disturbance_rejection",
    "LowPassFilter",
    "input_lowpass",
]

_FORMS = ("vector", "btpe")


@dataclass(frozen=True)
class DisturbanceRejection:
    """Disturbance estimator of one axis (Eq. 58-59).  Fields are a contract (SPEC).

    Attributes
    ----------
    e : sympy.Matrix
        2x1 error symbols ``[e_1, e_2]`` (``e = x - xm``).
    d_hat : Symbol
        Disturbance estimate.
    u : Symbol
        MRAC control input (Eq. 33).
    gamma_d : sympy.Matrix or Expr
        2x1 gains (``"vector"``) or a scalar gain (``"btpe"``).
    form : str
        ``"vector"`` or ``"btpe"``.
    d_hat_dot : Expr
        Eq. 58: ``gamma_d^T e`` or ``gamma_d B^T P e``.
    u_d : Expr
        Eq. 59: ``u - d_hat``.

    Added fields (beyond the SPEC)
    ------------------------------
    inertia : Expr
        Axis inertia in ``B``.
    B : sympy.Matrix
        ``[0, 1/I]^T``: where the disturbance enters (the input channel).
    P : sympy.Matrix or None
        Symmetric ``[[p11, p12], [p12, p22]]`` (or the given ``P``) for ``"btpe"``; None for
        ``"vector"``.
    d : Symbol
        True disturbance torque.
    plant_input : Expr
        Torque seen by the plant, ``u_d + d``.
    input_error : Expr
        ``plant_input - u`` expanded, i.e. ``d - d_hat`` (0 when ``d_hat = d``).
    lyapunov_cross_term : Expr or None
        ``"btpe"`` only: derivative of ``1/2 e^T P e + (d_hat - d)^2 / (2 gamma_d)`` due to the
        disturbance, ``e^T P B (d - d_hat) + (d_hat - d) d_hat' / gamma_d``, expanded: 0.
    """

    e: sp.Matrix
    d_hat: sp.Symbol
    u: sp.Symbol
    gamma_d: object
    form: str
    d_hat_dot: sp.Expr
    u_d: sp.Expr
    # --- added (not in SPEC) ---
    inertia: sp.Expr
    B: sp.Matrix
    P: object
    d: sp.Symbol
    plant_input: sp.Expr
    input_error: sp.Expr
    lyapunov_cross_term: object


def disturbance_rejection(*, form="vector", inertia=I_x, gamma_d=None,
                          P=None) -> DisturbanceRejection:
    """Build the disturbance estimator and compensated input (Eq. 58-59).

    Parameters
    ----------
    form : {"vector", "btpe"}
        Adaptation law, see the module docstring (erratum E10; default ``"vector"``).
    inertia : Expr or number, default ``I_x``
        Axis inertia (> 0), used in ``B = [0, 1/I]^T``.
    gamma_d : optional
        ``"vector"``: 2 gains (default symbols ``gamma_d1, gamma_d2``; Table IV: ``[5, 5]``);
        ``"btpe"``: one gain (default symbol ``gamma_d``).  Numeric gains must be > 0.
    P : 2x2 matrix-like, optional
        ``"btpe"`` only: Lyapunov matrix (default symbols ``p11, p12, p22``).

    Returns
    -------
    DisturbanceRejection
        Sign convention: ``u_d = u - d_hat`` (Eq. 59), so ``d_hat`` estimates the disturbance
        torque that *adds* to the plant input.

    Raises
    ------
    DeriveError
        Unknown ``form``; ``P`` given with ``form="vector"``; ``gamma_d`` of the wrong length
        or kind; ``P`` not symmetric.
    SpecificationError
        A numeric ``inertia`` or gain that is not > 0.
    ShapeError
        ``P`` not 2x2.
    TypeError
        A non-numeric, non-SymPy argument (message names it).
    """
    if not isinstance(form, str) or form not in _FORMS:
        raise DeriveError(f"form: must be one of {_FORMS}, got {form!r}")
    inertia = check_positive("inertia", inertia)
    e = sp.Matrix(sp.symbols("e_1 e_2", real=True))
    d_hat, u, d = sp.symbols("d_hat u d", real=True)
    B = sp.Matrix([0, 1 / inertia])

    if form == "vector":
        if P is not None:
            raise DeriveError("P: only used with form='btpe'")
        if gamma_d is None:
            gd = sp.Matrix(sp.symbols("gamma_d1 gamma_d2", positive=True))
        else:
            try:
                items = list(gamma_d)
            except TypeError:
                raise DeriveError(
                    f"gamma_d: must be a sequence of 2 gains for form='vector', got {gamma_d!r}"
                ) from None
            if len(items) != 2:
                raise DeriveError(f"gamma_d: must have 2 entries, got {len(items)}")
            gd = sp.Matrix([check_positive("gamma_d", g_) for g_ in items])
        d_hat_dot = (gd.T * e)[0, 0]
        Pm = None
        cross = None
    else:
        if gamma_d is None:
            gd = sp.Symbol("gamma_d", positive=True)
        else:
            if isinstance(gamma_d, (list, tuple, sp.MatrixBase)):
                raise DeriveError(f"gamma_d: must be a scalar for form='btpe', got {gamma_d!r}")
            gd = check_positive("gamma_d", gamma_d)
        if P is None:
            p11, p12, p22 = sp.symbols("p11 p12 p22", real=True)
            Pm = sp.Matrix([[p11, p12], [p12, p22]])
        else:
            Pm = check_matrix("P", P, square=True)
            if Pm.shape != (2, 2):
                raise ShapeError(f"P: must be a 2x2 matrix, got shape {Pm.shape}")
            if any(sp.expand(v) != 0 for v in (Pm - Pm.T)):
                raise DeriveError(f"P: must be symmetric, got {Pm.tolist()}")
        d_hat_dot = sp.expand(gd * (B.T * Pm * e)[0, 0])
        cross = sp.expand((e.T * Pm * B)[0, 0] * (d - d_hat) + (d_hat - d) * d_hat_dot / gd)

    u_d = u - d_hat
    plant_input = u_d + d
    return DisturbanceRejection(
        e=e, d_hat=d_hat, u=u, gamma_d=gd, form=form, d_hat_dot=d_hat_dot, u_d=u_d,
        inertia=inertia, B=B, P=Pm, d=d, plant_input=plant_input,
        input_error=sp.expand(plant_input - u), lyapunov_cross_term=cross,
    )


@dataclass(frozen=True)
class LowPassFilter:
    """First-order input low-pass filter and its exact ZOH discretization (Section V-E).

    Attributes
    ----------
    cutoff_hz : Expr
        Cut-off frequency ``fc`` in Hz (Table IV: 45 Hz).
    wc : Expr
        ``2 pi fc`` in rad/s.
    h : Expr
        Sampling period in s.
    transfer_function : Expr
        ``wc / (s + wc)`` (unity static gain).
    alpha : Expr
        ``exp(-wc h)``, the ZOH pole (``Phi`` of :func:`derive.sampling.zoh`).
    update : Expr
        ``uf_next = alpha uf + (1 - alpha) u`` (the right-hand side, in ``uf`` and ``u``).

    Added fields (beyond the SPEC)
    ------------------------------
    uf, u : Symbol
        Filter state (filtered input) and raw input.
    discretization : ZOHDiscretization
        The ``zoh`` result for ``x' = -wc x + wc u``.
    pulse_transfer_function : Expr
        ``(1 - alpha) / (q - alpha)``.
    """

    cutoff_hz: sp.Expr
    wc: sp.Expr
    h: sp.Expr
    transfer_function: sp.Expr
    alpha: sp.Expr
    update: sp.Expr
    # --- added (not in SPEC) ---
    uf: sp.Symbol
    u: sp.Symbol
    discretization: object
    pulse_transfer_function: sp.Expr


def input_lowpass(*, cutoff_hz, h) -> LowPassFilter:
    """First-order low-pass ``wc/(s + wc)`` on the applied input, discretized by ZOH (Section V-E).

    Parameters
    ----------
    cutoff_hz : Expr or number
        Cut-off frequency in Hz (> 0).
    h : Expr or number
        Sampling period in s (> 0).

    Returns
    -------
    LowPassFilter

    Raises
    ------
    SpecificationError
        A numeric ``cutoff_hz`` or ``h`` that is not > 0.
    TypeError
        A non-numeric, non-SymPy argument.
    """
    fc = check_positive("cutoff_hz", cutoff_hz)
    hh = check_positive("h", h)
    wc = 2 * sp.pi * fc
    disc = zoh(sp.Matrix([[-wc]]), sp.Matrix([[wc]]), hh)
    alpha = sp.exp(-wc * hh)
    phi_, gamma_ = disc.Phi[0, 0], disc.Gamma[0, 0]
    if sp.simplify(phi_ - alpha) != 0 or sp.simplify(gamma_ - (1 - alpha)) != 0:
        raise DeriveError(  # pragma: no cover - guards the zoh contract
            f"h: ZOH of wc/(s+wc) gave Phi={phi_}, Gamma={gamma_}, expected exp(-wc h)"
        )
    uf, u = sp.symbols("u_f u", real=True)
    return LowPassFilter(
        cutoff_hz=fc, wc=wc, h=hh, transfer_function=wc / (s + wc), alpha=alpha,
        update=alpha * uf + (1 - alpha) * u, uf=uf, u=u, discretization=disc,
        pulse_transfer_function=(1 - alpha) / (q - alpha),
    )
