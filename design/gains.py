"""Gain tables of every controller variant and axis, from a parameter set (``hover-design gains``).

Every number here is a ``derive`` result with the parameter set's values substituted: each
variant is derived *once* symbolically (inertia, specifications and reference-model
coefficients as symbols; cached per process with :func:`functools.lru_cache`), then the
numbers of each axis are substituted (decimal inputs as exact rationals, PO/Ts-derived values
as 20-digit floats) and evaluated (``evalf``, then ``float``). Nothing is re-derived by hand.

Variants (paper sections) and where their numbers come from:

``proportional`` (IV-A, Eq. 11-19)
    :func:`derive.specs.second_order_from_specs` and :func:`derive.placement.axis_state_feedback`
    on the decoupled axes of :func:`derive.linearize.decouple`; gains on the *design* inertia,
    the scenario plant on ``scenario.proportional.plant_inertia`` (errata E2, E3; I2).
``istr`` (IV-B, Eq. 20-29)
    :func:`derive.sampling.pulse_transfer_function` (ZOH), :func:`derive.specs.discrete_reference_model`
    and :func:`derive.diophantine.minimum_degree_pole_placement` at the nominal (Table I)
    inertia; R, S, T also as formulas of the current estimates ``a1, a2, b0, b1``.
``mrac_fsf`` (IV-C, Eq. 30-43)
    :func:`derive.specs.continuous_reference_model` and :func:`derive.mrac.mrac_full_state`
    with the parameter set's ``Q``: ideal parameters (Eq. 36) and the Lyapunov ``P`` (Eq. 41,
    :func:`derive.mrac.lyapunov_closed_form`).
``mrac_of`` (IV-D, Eq. 44-57)
    :func:`derive.diophantine.continuous_output_feedback_design` (Eq. 48-50) at the nominal
    inertia (``b0 = 1/I``) and at the initial guess (``theta0``); filter ``P = A0 Am`` (Eq. 51).
``mrac_dr`` (IV-E, Eq. 58-59)
    :func:`derive.disturbance.input_lowpass` and :func:`derive.disturbance.disturbance_rejection`.

Sign conventions: state feedback ``u = N u_c - K x``; RST ``R u = T u_c - S y``; polynomials
are coefficient lists in *descending* powers; poles are ``(real, imag)`` pairs.

Each axis entry builds python-control objects on request (``plant_ss()``, ``plant_tf()``,
``reference_tf()``, ``closed_loop_tf()``); python-control is imported inside those methods
only, so ``hover-design gains`` stays fast.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field, fields
from functools import lru_cache
from typing import Any

from design.parameters import AXES, DisturbanceStep, ParameterSet
from design.registry import PAPER_CONTROLLER_NAMES

__all__ = [
    "VARIANTS",
    "ProportionalGains",
    "ISTRGains",
    "MRACFullStateGains",
    "MRACOutputGains",
    "MRACDisturbanceGains",
    "DesignTables",
    "design_all",
    "render_gains",
    "render_polynomials",
    "format_polynomial",
]

#: Controller variants, in the paper's order (top-level keys of the JSON output): the registry's
#: paper controllers (Quanser's LQR has no symbolic table).
VARIANTS = PAPER_CONTROLLER_NAMES


# ============================================================================ field metadata
# ``kind`` tells the renderers how to show a field: scalar, vector, matrix, poles, poly,
# text, mapping; ``var`` names the polynomial variable; ``hidden`` keeps it out of tables.
def _f(kind: str = "scalar", *, var: str | None = None, hidden: bool = False, json: bool = True):
    return field(metadata={"kind": kind, "var": var, "hidden": hidden, "json": json})


def _jsonable(value):
    if isinstance(value, tuple):
        return [_jsonable(v) for v in value]
    if isinstance(value, dict):
        return {str(k): _jsonable(v) for k, v in value.items()}
    return value


class _Entry:
    """Shared behaviour of the per-axis entries (JSON form)."""

    def to_dict(self) -> dict[str, Any]:
        """Plain JSON-able dict: polynomials and vectors as lists, matrices as nested lists."""
        return {
            f.name: _jsonable(getattr(self, f.name))
            for f in fields(self)  # type: ignore[arg-type]
            if f.metadata.get("json", True)
        }


class _AxisPlant:
    """Shared behaviour of the continuous-time entries: the axis plant ``1/(I s^2)``.

    ``_PLANT_INERTIA`` names the field holding the default inertia of :meth:`plant_ss` and
    :meth:`plant_tf` (the scenario plant's for ``ProportionalGains``, the true/nominal one for
    the MRAC entries).
    """

    _PLANT_INERTIA = "inertia"

    def _plant_matrices(self, inertia: float | None):
        inertia = getattr(self, self._PLANT_INERTIA) if inertia is None else inertia
        return _axis_plant_matrices(self.axis, inertia)  # type: ignore[attr-defined]

    def plant_ss(self, *, inertia: float | None = None):
        """Continuous plant ``x' = A x + B u``, ``y = C x`` (Eq. 13/15/17, 31), ``control.ss``.

        ``x = [angle, rate]``, ``u`` the axis torque. ``inertia`` defaults to the entry's plant
        inertia (``plant_inertia`` for :class:`ProportionalGains`, ``inertia`` otherwise).
        """
        import control

        A, B, C = self._plant_matrices(inertia)
        return control.ss(A, B, C, [[0.0]])

    def plant_tf(self, *, inertia: float | None = None):
        """``G(s) = b0 / s^2 = 1/(I s^2)`` (Eq. 44-45) as ``control.TransferFunction``.

        ``inertia`` has the default of :meth:`plant_ss`.
        """
        return _ss2tf(self.plant_ss(inertia=inertia))


# ============================================================================ entries
@dataclass(frozen=True)
class ProportionalGains(_Entry, _AxisPlant):
    """Proportional (state-feedback) controller of one axis (Section IV-A, Eq. 11-19).

    ``u = N u_c - K x`` with ``x = [angle, rate]``. ``K`` places the poles of the *design*
    plant (``inertia``) at ``-zeta wn +/- j wn sqrt(1 - zeta^2)`` (Eq. 12) for ``po_pct`` and
    ``ts_s`` (Eq. 11, minus sign restored); the scenario plant of Section V-A has
    ``plant_inertia`` (erratum E3). ``N`` gives unity static gain on the design plant.
    """

    axis: str = _f("text")
    po_pct: float = _f()
    ts_s: float = _f()
    inertia: float = _f()
    plant_inertia: float = _f()
    zeta: float = _f()
    wn: float = _f()
    poles: tuple = _f("poles")
    K: tuple = _f("vector")
    N: float = _f()
    plant_poles: tuple = _f("poles")
    A: tuple = _f("matrix", hidden=True)
    B: tuple = _f("vector", hidden=True)
    C: tuple = _f("vector", hidden=True)
    inputs: dict = _f("mapping", hidden=True)

    _PLANT_INERTIA = "plant_inertia"

    def reference_tf(self):
        """The specified closed loop ``wn^2 / (s^2 + 2 zeta wn s + wn^2)`` (Eq. 11-12)."""
        import control

        return control.tf([self.wn**2], [1.0, 2.0 * self.zeta * self.wn, self.wn**2])

    def closed_loop_tf(self, *, inertia: float | None = None):
        """``u_c -> angle`` with ``u = N u_c - K x`` on a plant of ``inertia``.

        Default: the scenario plant (``plant_inertia``, Section V-A); pass
        ``inertia=self.inertia`` for the design loop, whose poles are ``poles``.
        """
        return _state_feedback_tf(*self._plant_matrices(inertia), K=self.K, N=self.N)


@dataclass(frozen=True)
class ISTRGains(_Entry):
    """Indirect self-tuning regulator of one axis at the nominal inertia (Section IV-B).

    Process ``H(q) = B/A`` (Eq. 20-21, ZOH with period ``h``), model ``Bm/Am`` (Eq. 22-23),
    controller ``R u = T u_c - S y`` (Eq. 24) from minimum-degree pole placement
    (``design`` "cancel": the paper's, B+ = B/b0; "nocancel": B+ = 1, A0 = q - observer_pole,
    Bm = beta B). ``R, S, T`` are also given as formulas of the current estimates
    ``a1, a2, b0, b1`` (``formulas``), which is what the STR evaluates at each sample.
    ``theta_true`` = ``[a1, a2, b0, b1]`` of the nominal plant; ``theta0`` the RLS start.
    """

    axis: str = _f("text")
    design: str = _f("text")
    h: float = _f()
    inertia: float = _f()
    omega: float = _f()
    zeta: float = _f()
    observer_pole: float = _f()
    A: tuple = _f("poly", var="q")
    B: tuple = _f("poly", var="q")
    Am: tuple = _f("poly", var="q")
    Bm: tuple = _f("poly", var="q")
    A0: tuple = _f("poly", var="q")
    Bplus: tuple = _f("poly", var="q")
    Bminus: tuple = _f("poly", var="q")
    R: tuple = _f("poly", var="q")
    S: tuple = _f("poly", var="q")
    T: tuple = _f("poly", var="q")
    r1: float = _f()
    s0: float = _f()
    s1: float = _f()
    t0: float = _f()
    t1: float = _f()
    am1: float = _f()
    am2: float = _f()
    bm0: float = _f()
    theta_true: tuple = _f("vector")
    theta0: tuple = _f("vector")
    forgetting: float = _f()
    p0: float = _f()
    formulas: dict = _f("mapping", hidden=True)
    Phi: tuple = _f("matrix", hidden=True)
    Gamma: tuple = _f("vector", hidden=True)
    C: tuple = _f("vector", hidden=True)
    inputs: dict = _f("mapping", hidden=True)

    def plant_ss(self):
        """Sampled plant ``x(k+1) = Phi x(k) + Gamma u(k)`` (exact ZOH), ``dt = h``."""
        import control

        return control.ss(self.Phi, [[g] for g in self.Gamma], [list(self.C)], [[0.0]], self.h)

    def plant_tf(self):
        """Pulse transfer function ``H(q) = B(q)/A(q)`` (Eq. 20-21), ``dt = h``."""
        import control

        return control.tf(list(self.B), list(self.A), self.h)

    def reference_tf(self):
        """Desired closed loop ``Bm(q)/Am(q)`` (Eq. 22-23), ``dt = h``."""
        import control

        return control.tf(list(self.Bm), list(self.Am), self.h)

    def closed_loop_tf(self):
        """``u_c -> y``: ``B T / (A R + B S)`` without cancelling (its poles include ``B+``'s
        roots: ``q = -1`` for the cancelling design)."""
        return _rst_loop_tf(self.B, self.T, A=self.A, B=self.B, R=self.R, S=self.S, dt=self.h)

    def control_tf(self):
        """``u_c -> u``: ``A T / (A R + B S)`` (shows the controller pole of ``R``)."""
        return _rst_loop_tf(self.A, self.T, A=self.A, B=self.B, R=self.R, S=self.S, dt=self.h)


@dataclass(frozen=True)
class MRACFullStateGains(_Entry, _AxisPlant):
    """Full-state MRAC of one axis (Section IV-C, Table II; Eq. 32, 36, 41, 43).

    Reference model ``xm' = Am xm + Bm u_c`` from ``po_pct``, ``ts_s``; ``P`` solves
    ``Am^T P + P Am = -Q``; ``Gamma = gamma I3``; ``theta0 = I0 [bm0, am2, am1]`` at the
    initial inertia guess, ``theta_ideal`` the same at the true inertia (Eq. 36).
    """

    axis: str = _f("text")
    po_pct: float = _f()
    ts_s: float = _f()
    zeta: float = _f()
    wn: float = _f()
    bm0: float = _f()
    am1: float = _f()
    am2: float = _f()
    Am: tuple = _f("matrix")
    Bm: tuple = _f("vector")
    Q: tuple = _f("matrix")
    P: tuple = _f("matrix")
    gamma: float = _f()
    Gamma: tuple = _f("matrix")
    psi: str = _f("text")
    inertia: float = _f()
    initial_inertia: float = _f()
    theta0: tuple = _f("vector")
    theta_ideal: tuple = _f("vector")
    A: tuple = _f("matrix", hidden=True)
    B: tuple = _f("vector", hidden=True)
    C: tuple = _f("vector", hidden=True)
    inputs: dict = _f("mapping", hidden=True)

    def reference_tf(self):
        """``bm0 / (s^2 + am1 s + am2)`` from the state-space model of Eq. 32."""
        import control

        return _ss2tf(control.ss(self.Am, [[b] for b in self.Bm], [[1.0, 0.0]], [[0.0]]))

    def closed_loop_tf(self, *, theta=None):
        """``u_c -> x1`` with ``u = theta1 u_c - theta2 x1 - theta3 x2`` (Eq. 33-35).

        ``theta`` defaults to ``theta_ideal`` (then it equals :meth:`reference_tf`); pass
        ``self.theta0`` for the loop at the start of adaptation.
        """
        import numpy as np

        th = np.asarray(self.theta_ideal if theta is None else theta, dtype=float)
        return _state_feedback_tf(self.A, self.B, self.C, K=th[1:], N=th[0])


@dataclass(frozen=True)
class MRACOutputGains(_Entry, _AxisPlant):
    """Output-feedback MRAC of one axis (Section IV-D, Table III; Eq. 44-57).

    Ideal RST controller (Eq. 48-50) at the nominal inertia (``b0 = 1/I``):
    ``R = s + r1``, ``S = s0 s + s1``, ``T = t0 s + t1 = t0 A0``; ``theta = [r1', s0, s1, t0,
    t1]`` with ``r1' = r1 - a0`` (Eq. 54); ``theta0`` is the same at the initial inertia.
    Filters ``1/P`` with ``P = A0 Am`` (Eq. 51). ``b0_initial = 1/I0`` is the plant gain at
    the initial inertia guess. ``wiring`` "authors" scales the regressor by ``wn^2`` (erratum
    E9; see :mod:`derive.mrac_output`); the ideal RST parameters do not depend on it.
    """

    axis: str = _f("text")
    wiring: str = _f("text")
    po_pct: float = _f()
    ts_s: float = _f()
    zeta: float = _f()
    wn: float = _f()
    inertia: float = _f()
    initial_inertia: float = _f()
    b0: float = _f()
    a0: float = _f()
    r1: float = _f()
    r1_prime: float = _f()
    s0: float = _f()
    s1: float = _f()
    t0: float = _f()
    t1: float = _f()
    theta_ideal: tuple = _f("vector")
    theta0: tuple = _f("vector")
    b0_initial: float = _f()
    gamma1: float = _f()
    gamma2: float = _f()
    A: tuple = _f("poly", var="s")
    Am: tuple = _f("poly", var="s")
    Bm: tuple = _f("poly", var="s")
    A0: tuple = _f("poly", var="s")
    R: tuple = _f("poly", var="s")
    S: tuple = _f("poly", var="s")
    T: tuple = _f("poly", var="s")
    P: tuple = _f("poly", var="s")
    inputs: dict = _f("mapping", hidden=True)

    def reference_tf(self):
        """``Gm(s) = Bm / Am = wn^2 / (s^2 + 2 zeta wn s + wn^2)`` (Eq. 46)."""
        import control

        return control.tf(list(self.Bm), list(self.Am))

    def closed_loop_tf(self, *, inertia: float | None = None):
        """``u_c -> y``: ``b T / (A R + b S)`` for a plant ``b / s^2``, ``b = 1/inertia``
        (default nominal: then the poles are the roots of ``A0 Am`` and ``A0`` cancels)."""
        b = self.b0 if inertia is None else 1.0 / inertia
        return _rst_loop_tf((b,), self.T, A=self.A, B=(b,), R=self.R, S=self.S)


@dataclass(frozen=True)
class MRACDisturbanceGains(_Entry):
    """MRAC with disturbance rejection of one axis (Section IV-E, Table IV; Eq. 58-59).

    Built on the full-state MRAC (``base``). ``u_d = u - d_hat`` (Eq. 59) with ``d_hat' =``
    ``law`` (Eq. 58, ``form`` "vector": ``gamma_d . e``, erratum E10; "btpe":
    ``gamma_d[0] B^T P e``); the applied input passes a first-order low-pass of ``cutoff_hz``
    discretized by ZOH at the control period ``h``: ``uf+ = alpha uf + (1 - alpha) u``.
    The disturbance torque step (``disturbance_nm`` from ``disturbance_time_s``) is nonzero
    only on ``disturbance_axis``.
    """

    axis: str = _f("text")
    form: str = _f("text")
    gamma_d: tuple = _f("vector")
    d0: float = _f()
    law: str = _f("text")
    cutoff_hz: float = _f()
    h: float = _f()
    alpha: float = _f()
    disturbance_axis: str = _f("text")
    disturbance_nm: float = _f()
    disturbance_time_s: float = _f()
    base: MRACFullStateGains = _f("hidden", hidden=True, json=False)
    inputs: dict = _f("mapping", hidden=True)

    def plant_ss(self, *, inertia: float | None = None):
        """Plant of Eq. 31 (as :meth:`MRACFullStateGains.plant_ss`)."""
        return self.base.plant_ss(inertia=inertia)

    def plant_tf(self, *, inertia: float | None = None):
        """``1/(I s^2)``."""
        return self.base.plant_tf(inertia=inertia)

    def reference_tf(self):
        """The full-state MRAC reference model."""
        return self.base.reference_tf()

    def closed_loop_tf(self, *, theta=None):
        """The full-state MRAC loop with ``theta`` (default ideal), no disturbance."""
        return self.base.closed_loop_tf(theta=theta)

    def lowpass_tf(self):
        """Discrete input filter ``(1 - alpha) / (q - alpha)``, ``dt = h``."""
        import control

        return control.tf([1.0 - self.alpha], [1.0, -self.alpha], self.h)


_ENTRY_TYPES = {
    "proportional": ProportionalGains,
    "istr": ISTRGains,
    "mrac_fsf": MRACFullStateGains,
    "mrac_of": MRACOutputGains,
    "mrac_dr": MRACDisturbanceGains,
}


@dataclass(frozen=True)
class DesignTables:
    """All gain tables: each field maps an axis name (``pitch``, ``roll``, ``yaw``) to its entry."""

    proportional: dict
    istr: dict
    mrac_fsf: dict
    mrac_of: dict
    mrac_dr: dict
    source: str = "paper.toml"

    def to_dict(self, *, variant: str | None = None, axis: str | None = None) -> dict:
        """JSON form: ``{variant: {axis: entry.to_dict()}}`` (optionally filtered)."""
        variants, axes = _selection(variant, axis)
        return {v: {a: getattr(self, v)[a].to_dict() for a in axes} for v in variants}


# ============================================================================ numeric helpers
def _ss2tf(sys):
    """SISO ``control.ss2tf`` with round-off coefficients (|c| < 1e-12 max|c|) removed."""
    import warnings

    import control
    import numpy as np

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        tf = control.ss2tf(sys)
    num = np.asarray(tf.num[0][0], dtype=float)
    den = np.asarray(tf.den[0][0], dtype=float)
    num = np.where(np.abs(num) < 1e-12 * np.abs(num).max(), 0.0, num)
    num = np.trim_zeros(num, "f")
    return control.tf(list(num) if num.size else [0.0], list(den), sys.dt)


def _state_feedback_tf(A, B, C, *, K, N):
    """``u_c -> y`` of ``x' = A x + B u``, ``y = C x`` with ``u = N u_c - K x`` (Eq. 19, 33-35).

    ``A`` nested rows, ``B`` a column (nested or flat), ``C`` and ``K`` rows (nested or flat).
    """
    import control
    import numpy as np

    A = np.asarray(A, dtype=float)
    B = np.asarray(B, dtype=float).reshape(-1, 1)
    C = np.asarray(C, dtype=float).reshape(1, -1)
    K = np.asarray(K, dtype=float).reshape(1, -1)
    return _ss2tf(control.ss(A - B @ K, B * N, C, [[0.0]]))


def _rst_loop_tf(num_factor, T, *, A, B, R, S, dt=None):
    """``num_factor T / (A R + B S)`` of the loop ``A y = B u``, ``R u = T u_c - S y`` (Eq. 24, 47).

    ``num_factor = B`` gives ``u_c -> y``, ``A`` gives ``u_c -> u``; polynomials are descending
    coefficient sequences; ``dt`` the sampling period (None: continuous time).
    """
    import control
    import numpy as np

    num = np.polymul(num_factor, T)
    den = np.polyadd(np.polymul(A, R), np.polymul(B, S))
    return control.tf(list(num), list(den), *(() if dt is None else (dt,)))


def _exact(value):
    """A parameter value as an exact SymPy number (a decimal float becomes its rational)."""
    import sympy as sp

    if isinstance(value, bool):
        raise TypeError("value: expected a number, got bool")
    if isinstance(value, int):
        return sp.Integer(value)
    if isinstance(value, float):
        return sp.Rational(repr(value))
    return sp.sympify(value)


def _exact_subs(subs: dict) -> dict:
    """``subs`` with its Python numbers made exact (:func:`_exact`); SymPy values kept."""
    return {k: _exact(v) if isinstance(v, (int, float)) else v for k, v in subs.items()}


def _num(expr, subs=None) -> float:
    """Substitute ``subs`` (symbol -> number) into a derive result and evaluate to a float."""
    import sympy as sp

    e = sp.sympify(expr)
    if subs:
        e = e.xreplace(_exact_subs(subs))
    if e.is_Rational:  # exact rational: no evalf needed
        r = float(e)
        return 0.0 if r == 0 else r
    if e.free_symbols:
        raise RuntimeError(f"internal: unresolved symbols {sorted(map(str, e.free_symbols))} in {e}")
    v = complex(sp.N(e, 20))
    if abs(v.imag) > 1e-12 * max(1.0, abs(v.real)):
        raise RuntimeError(f"internal: complex value {v} for {expr}")
    r = float(v.real)
    return 0.0 if r == 0 else r


@lru_cache(maxsize=256)
def _symbolic_coeffs(expr, var) -> tuple:
    """Descending coefficients of ``expr`` as a polynomial in ``var`` (symbolic, cached).

    The derive results are polynomials whose coefficients are symbolic; extracting them once
    and substituting numbers into each coefficient is much cheaper than building a ``Poly``
    of every substituted (numeric, often transcendental) expression.
    """
    import sympy as sp

    return tuple(sp.Poly(sp.expand(expr), var).all_coeffs())


def _coeffs(expr, var, subs=None, *, length: int | None = None) -> tuple:
    """Descending coefficients of a polynomial ``expr`` in ``var`` after substitution.

    Leading coefficients that vanish at the substituted values are dropped (the degree of the
    substituted polynomial), then ``length`` pads with leading zeros.
    """
    import sympy as sp

    e = sp.sympify(expr)
    try:
        cs = [_num(c, subs) for c in _symbolic_coeffs(e, var)]
    except sp.PolynomialError:  # polynomial only after substitution: substitute first
        if subs:
            e = e.xreplace(_exact_subs(subs))
        cs = [_num(c) for c in sp.Poly(sp.expand(e), var).all_coeffs()]
    while len(cs) > 1 and cs[0] == 0.0:
        cs = cs[1:]
    if length is not None:
        if len(cs) > length:
            raise RuntimeError(f"internal: {expr} has degree above {length - 1}")
        cs = [0.0] * (length - len(cs)) + cs
    return tuple(cs)


def _matrix(mat, subs=None) -> tuple:
    return tuple(tuple(_num(mat[i, j], subs) for j in range(mat.cols)) for i in range(mat.rows))


def _column(mat, subs=None) -> tuple:
    return tuple(_num(v, subs) for v in mat)


def _plant_fields(A, B, C) -> dict:
    """``A`` (rows), ``B`` and ``C`` (flat) of :func:`_axis_plant_matrices` as entry fields."""
    return {"A": tuple(map(tuple, A)), "B": tuple(r[0] for r in B), "C": tuple(C[0])}


def _pole_pairs(values) -> tuple:
    out = []
    for p in values:
        z = complex(p)
        out.append((0.0 if z.real == 0 else float(z.real), 0.0 if z.imag == 0 else float(z.imag)))
    return tuple(out)


def _numeric_roots(coeffs) -> tuple:
    """Roots of a numeric polynomial (descending coefficients), as (re, im) pairs."""
    import sympy as sp

    x = sp.Dummy("x")
    poly = sp.Poly([_exact(c) for c in coeffs], x)
    roots = sorted((complex(r) for r in poly.nroots(n=15)), key=lambda z: (round(z.real, 12), -z.imag))
    return _pole_pairs(roots)


def _selection(variant, axis):
    if variant is not None and variant not in VARIANTS:
        raise ValueError(f"variant: must be one of {', '.join(VARIANTS)}, got {variant!r}")
    if axis is not None and axis not in AXES:
        raise ValueError(f"axis: must be one of {', '.join(AXES)}, got {axis!r}")
    return (VARIANTS if variant is None else (variant,)), (AXES if axis is None else (axis,))


# ============================================================================ symbolic (cached)
@lru_cache(maxsize=1)
def _axes():
    """The decoupled axis models of the hover (Eq. 10, 13, 15, 17)."""
    from derive.linearize import decouple, linearize
    from derive.rigid_body import rigid_body_model

    return decouple(linearize(rigid_body_model()))


@lru_cache(maxsize=64)
def _axis_plant_matrices(axis: str, inertia: float):
    """Numeric ``(A, B, C)`` of an axis (Eq. 13/15/17) at ``inertia``, as nested tuples."""
    ax = _axes()[axis]
    subs = {ax.inertia: inertia}
    return _matrix(ax.A, subs), _matrix(ax.B, subs), _matrix(ax.C, subs)


@lru_cache(maxsize=1)
def _spec_symbols():
    """``second_order_from_specs`` with symbolic PO and Ts (Eq. 11-12)."""
    import sympy as sp
    from derive.specs import second_order_from_specs

    PO, TS = sp.symbols("PO T_s", positive=True)
    return PO, TS, second_order_from_specs(PO, TS)


@lru_cache(maxsize=16)
def _spec(po_pct: float, ts_s: float):
    """``(zeta, wn, poles)`` for numeric PO, Ts, evaluated to 20-digit SymPy Floats (cached)."""
    import sympy as sp

    PO, TS, spec = _spec_symbols()
    subs = {PO: _exact(po_pct), TS: _exact(ts_s)}

    def ev(e):
        return sp.N(e.xreplace(subs), 20)

    return ev(spec.zeta), ev(spec.wn), tuple(ev(p) for p in spec.poles)


@lru_cache(maxsize=1)
def _proportional_symbolic():
    import sympy as sp
    from derive.placement import axis_state_feedback

    Z, W = sp.symbols("zeta omega_n", positive=True)
    return Z, W, {name: axis_state_feedback(ax, zeta=Z, wn=W) for name, ax in _axes().items()}


@lru_cache(maxsize=1)
def _sampled_plant():
    """ZOH pulse transfer function and ``(Phi, Gamma)`` of an axis, symbolic in ``I`` and ``h``.

    The three axes of Eq. 13/15/17 differ only in their inertia, so the pitch model is sampled
    once with its inertia replaced by a generic symbol ``I`` (substituted per axis).
    """
    import sympy as sp
    from derive.sampling import pulse_transfer_function, zoh
    from derive.symbols import h

    ax = _axes()["pitch"]
    I = sp.Symbol("I", positive=True)
    B = ax.B.xreplace({ax.inertia: I})
    return I, h, pulse_transfer_function(ax.A, B, ax.C, h=h), zoh(ax.A, B, h)


@lru_cache(maxsize=1)
def _discrete_reference_symbolic():
    import sympy as sp
    from derive.specs import discrete_reference_model
    from derive.symbols import h

    OM, ZE = sp.symbols("omega zeta", positive=True)
    return OM, ZE, discrete_reference_model(OM, ZE, h)


@lru_cache(maxsize=2)
def _istr_symbolic(design: str):
    """MDPP of ``(b0 q + b1)/(q^2 + a1 q + a2)`` with symbolic estimates and model."""
    import sympy as sp
    from derive.diophantine import minimum_degree_pole_placement
    from derive.symbols import q

    a1, a2, b0, b1 = sp.symbols("a1 a2 b0 b1", real=True)
    am1, am2, bm0, ao = sp.symbols("a_m1 a_m2 b_m0 a_o", real=True)
    A = q**2 + a1 * q + a2
    B = b0 * q + b1
    Am = q**2 + am1 * q + am2
    if design == "cancel":
        d = minimum_degree_pole_placement(A, B, Am, bm0 * q, var=q, cancel="all")
    elif design == "nocancel":
        d = minimum_degree_pole_placement(A, B, Am, None, var=q, cancel="none", A0=q - ao)
    else:
        raise ValueError(f"design: must be 'cancel' or 'nocancel', got {design!r}")
    return (a1, a2, b0, b1, am1, am2, bm0, ao), d


@lru_cache(maxsize=4)
def _mrac_fsf_symbolic(Q: tuple = ((1, 0), (0, 1))):
    """Full-state MRAC with symbolic inertia and reference model for a given ``Q`` (Eq. 32-43).

    ``Q`` (the parameter set's Lyapunov weight, exact) enters the derivation as numbers: the
    Lyapunov solution ``P`` of Eq. 41 is then a closed form in ``a_m1, a_m2`` only.
    """
    import sympy as sp
    from derive.mrac import mrac_full_state
    from derive.specs import continuous_reference_model

    Z, W, I = sp.symbols("zeta omega_n I", positive=True)
    ref = continuous_reference_model(Z, W)
    Qm = sp.Matrix([[_exact(v) for v in row] for row in Q])
    m = mrac_full_state(inertia=I, Q=Qm)
    return (Z, W, I), ref, m


@lru_cache(maxsize=1)
def _mrac_of_symbolic():
    """Output-feedback RST design (Eq. 48-50) with symbolic b0, zeta, wn, a0."""
    import sympy as sp
    from derive.diophantine import continuous_output_feedback_design

    Z, W, B0, A0 = sp.symbols("zeta omega_n b_0 a_0", positive=True)
    design = continuous_output_feedback_design(b0=B0, zeta=Z, wn=W, a0=A0)
    return (Z, W, B0, A0), design


@lru_cache(maxsize=2)
def _mrac_dr_symbolic(form: str):
    import sympy as sp
    from derive.disturbance import disturbance_rejection, input_lowpass

    FC, HH = sp.symbols("f_c h_c", positive=True)
    I_hat = sp.Symbol("I_hat", positive=True)  # the inertia the "btpe" law uses (estimate)
    return (FC, HH), input_lowpass(cutoff_hz=FC, h=HH), disturbance_rejection(form=form, inertia=I_hat)


# ============================================================================ per-variant design
def _inputs(section: str, params: ParameterSet, index: int, *, per_axis=(), shared=(),
            plant_inertia: bool = False) -> dict:
    """The parameter-set values an entry came from, keyed by their TOML key path.

    ``plant_inertia`` puts ``plant.inertia[index]`` first (the entry uses the true inertia).
    """
    sec = getattr(params, section)
    out = {}
    if plant_inertia:
        out[f"plant.inertia[{index}]"] = params.plant.inertia[index]
    for key in per_axis:
        out[f"{section}.{key}[{index}]"] = _jsonable(getattr(sec, key)[index])
    for key in shared:
        out[f"{section}.{key}"] = _jsonable(getattr(sec, key))
    return out


def _proportional(params: ParameterSet) -> dict:
    import sympy as sp

    p = params.proportional
    scen, rec = params.scenario_of("proportional")
    plant_inertia = (rec.plant_inertia if rec is not None and rec.plant_inertia
                     else params.plant.inertia)
    key = f"scenario.{scen}.plant_inertia" if rec is not None and rec.plant_inertia \
        else "plant.inertia"
    Z, W, fbs = _proportional_symbolic()
    zeta_e, wn_e, poles_e = _spec(p.po_pct, p.ts_s)
    out = {}
    for i, name in enumerate(AXES):
        fb = fbs[name]
        ax = _axes()[name]
        subs = {Z: zeta_e, W: wn_e, ax.inertia: _exact(p.design_inertia[i])}
        K = tuple(_num(k, subs) for k in fb.K)
        N = _num(fb.N, subs)
        A, B, C = _axis_plant_matrices(name, plant_inertia[i])
        # scenario loop: design gains on the plant_inertia plant, poles of A - B K
        closed = sp.Matrix(A) - sp.Matrix(B) * sp.Matrix([list(K)])
        x = sp.Dummy("x")
        out[name] = ProportionalGains(
            axis=name, po_pct=p.po_pct, ts_s=p.ts_s, inertia=p.design_inertia[i],
            plant_inertia=plant_inertia[i], zeta=_num(zeta_e), wn=_num(wn_e),
            poles=tuple((_num(sp.re(pl)), _num(sp.im(pl))) for pl in poles_e),
            K=K, N=N, plant_poles=_numeric_roots(closed.charpoly(x).all_coeffs()),
            **_plant_fields(A, B, C),
            inputs={**_inputs("proportional", params, i, per_axis=("design_inertia",),
                              shared=("po_pct", "ts_s")),
                    f"{key}[{i}]": plant_inertia[i]},
        )
    return out


def _formula(expr, var, subs) -> str:
    """A polynomial in ``var`` with symbolic coefficients, ``subs`` put into each coefficient."""
    import sympy as sp

    poly = sp.Poly(sp.expand(sp.sympify(expr)), var)
    n = poly.degree()
    terms = []
    for k, c in enumerate(poly.all_coeffs()):
        c = sp.together(c.xreplace(subs))
        if c == 0:
            continue
        p = n - k
        cs = str(c)
        if p == 0:
            terms.append(cs)
            continue
        power = str(var) if p == 1 else f"{var}**{p}"
        if c == 1:
            terms.append(power)
        elif c.is_Atom or c.is_Pow or (c.is_Mul and not c.could_extract_minus_sign()):
            terms.append(f"{cs}*{power}")
        else:
            terms.append(f"({cs})*{power}")
    return " + ".join(terms).replace("+ -", "- ") if terms else "0"


def _istr(params: ParameterSet) -> dict:
    import sympy as sp
    from derive.symbols import q

    p = params.istr
    Isym, hsym, ptf, disc = _sampled_plant()
    OM, ZE, dref = _discrete_reference_symbolic()
    (a1, a2, b0, b1, am1, am2, bm0, ao), d = _istr_symbolic(p.design)
    ref_subs = {OM: _exact(p.omega), ZE: _exact(p.zeta), hsym: _exact(p.h_s)}
    ref_vals = {am1: dref.am1.xreplace(ref_subs), am2: dref.am2.xreplace(ref_subs),
                bm0: dref.bm0.xreplace(ref_subs), ao: _exact(p.observer_pole)}
    # formulas of the current estimates: reference model and observer numeric, a1..b1 symbolic
    ref_floats = {k: sp.Float(_num(v), 6) for k, v in ref_vals.items()}
    formulas = {key: _formula(getattr(d, key), q, ref_floats)
                for key in ("R", "S", "T", "A0", "Bm", "Bplus", "Bminus")}
    out = {}
    for i, name in enumerate(AXES):
        ax = _axes()[name]
        plant_subs = {Isym: _exact(params.plant.inertia[i]), hsym: _exact(p.h_s)}
        num = [c.xreplace(plant_subs) for c in ptf.numerator]
        den = [c.xreplace(plant_subs) for c in ptf.denominator]
        if len(num) != 2 or len(den) != 3:
            raise RuntimeError(f"internal: unexpected pulse transfer function {ptf.expr}")
        est = {a1: den[1], a2: den[2], b0: num[0], b1: num[1]}
        subs = {**ref_vals, **est}
        R = _coeffs(d.R, q, subs, length=2)
        S = _coeffs(d.S, q, subs, length=2)
        T = _coeffs(d.T, q, subs, length=2)
        out[name] = ISTRGains(
            axis=name, design=p.design, h=p.h_s, inertia=params.plant.inertia[i],
            omega=p.omega, zeta=p.zeta, observer_pole=p.observer_pole,
            A=tuple(_num(c) for c in den), B=tuple(_num(c) for c in num),
            Am=_coeffs(d.Am, q, subs), Bm=_coeffs(d.Bm, q, subs, length=2),
            A0=_coeffs(d.A0, q, subs), Bplus=_coeffs(d.Bplus, q, subs),
            Bminus=_coeffs(d.Bminus, q, subs),
            R=R, S=S, T=T, r1=R[1] / R[0], s0=S[0] / R[0], s1=S[1] / R[0],
            t0=T[0] / R[0], t1=T[1] / R[0],
            am1=_num(ref_vals[am1]), am2=_num(ref_vals[am2]), bm0=_num(ref_vals[bm0]),
            theta_true=tuple(_num(est[k]) for k in (a1, a2, b0, b1)),
            theta0=tuple(p.theta0[i]), forgetting=p.forgetting, p0=p.p0,
            formulas=formulas,
            Phi=_matrix(disc.Phi, plant_subs), Gamma=_column(disc.Gamma, plant_subs),
            C=tuple(_num(c) for c in ax.C),
            inputs=_inputs("istr", params, i, per_axis=("theta0",),
                           shared=("h_s", "omega", "zeta", "design", "observer_pole",
                                   "forgetting", "p0"), plant_inertia=True),
        )
    return out


def _mrac_fsf(params: ParameterSet) -> dict:
    p = params.mrac_fsf
    (Z, W, I), ref, m = _mrac_fsf_symbolic(tuple(map(tuple, p.q)))
    zeta_e, wn_e, _ = _spec(p.po_pct, p.ts_s)
    zw = {Z: zeta_e, W: wn_e}
    model = {m.bm0: ref.bm0.xreplace(zw), m.am1: ref.am1.xreplace(zw), m.am2: ref.am2.xreplace(zw)}
    out = {}
    for i, name in enumerate(AXES):
        A, B, C = _axis_plant_matrices(name, params.plant.inertia[i])
        g = p.gamma[i]
        out[name] = MRACFullStateGains(
            axis=name, po_pct=p.po_pct, ts_s=p.ts_s, zeta=_num(zeta_e), wn=_num(wn_e),
            bm0=_num(ref.bm0, zw), am1=_num(ref.am1, zw), am2=_num(ref.am2, zw),
            Am=_matrix(ref.Am, zw), Bm=_column(ref.Bm, zw), Q=tuple(map(tuple, p.q)),
            P=_matrix(m.P, model), gamma=g,
            Gamma=tuple(tuple(g if r == c else 0.0 for c in range(3)) for r in range(3)),
            psi=p.psi, inertia=params.plant.inertia[i], initial_inertia=p.initial_inertia[i],
            theta0=_column(m.theta_ideal, {**model, I: _exact(p.initial_inertia[i])}),
            theta_ideal=_column(m.theta_ideal, {**model, I: _exact(params.plant.inertia[i])}),
            **_plant_fields(A, B, C),
            inputs=_inputs("mrac_fsf", params, i, per_axis=("initial_inertia", "gamma"),
                           shared=("po_pct", "ts_s", "q", "psi"), plant_inertia=True),
        )
    return out


def _mrac_of(params: ParameterSet) -> dict:
    import sympy as sp
    from derive.symbols import s

    p = params.mrac_of
    (Z, W, B0, A0s), d = _mrac_of_symbolic()
    zeta_e, wn_e, _ = _spec(p.po_pct, p.ts_s)
    out = {}
    for i, name in enumerate(AXES):
        ax = _axes()[name]
        b0_nom = (ax.b0).xreplace({ax.inertia: _exact(params.plant.inertia[i])})
        b0_init = (ax.b0).xreplace({ax.inertia: _exact(p.initial_inertia[i])})
        base = {Z: zeta_e, W: wn_e, A0s: _exact(p.a0[i])}
        nom = {**base, B0: b0_nom}
        ini = {**base, B0: b0_init}
        theta = [d.r1_prime, d.s0, d.s1, d.t0, d.t1]
        Am = _coeffs(d.Am, s, nom)
        out[name] = MRACOutputGains(
            axis=name, wiring=p.wiring, po_pct=p.po_pct, ts_s=p.ts_s,
            zeta=_num(zeta_e), wn=_num(wn_e), inertia=params.plant.inertia[i],
            initial_inertia=p.initial_inertia[i], b0=_num(b0_nom), a0=p.a0[i],
            r1=_num(d.r1, nom), r1_prime=_num(d.r1_prime, nom), s0=_num(d.s0, nom),
            s1=_num(d.s1, nom), t0=_num(d.t0, nom), t1=_num(d.t1, nom),
            theta_ideal=tuple(_num(t, nom) for t in theta),
            theta0=tuple(_num(t, ini) for t in theta),
            b0_initial=_num(b0_init),
            gamma1=p.gamma1[i], gamma2=p.gamma2[i],
            A=_coeffs(sp.cancel(ax.b0 / ax.transfer_function), s),  # G = b0 B / A, B = 1 (Eq. 44-45)
            Am=Am, Bm=(Am[-1],), A0=_coeffs(d.A0, s, nom), R=_coeffs(d.R, s, nom),
            S=_coeffs(d.S, s, nom, length=2), T=_coeffs(d.T, s, nom, length=2),
            P=_coeffs(d.A0 * d.Am, s, nom),  # filter polynomial P = A0 Am (Eq. 51)
            inputs=_inputs("mrac_of", params, i, per_axis=("initial_inertia", "a0", "gamma1", "gamma2"),
                           shared=("po_pct", "ts_s", "wiring"), plant_inertia=True),
        )
    return out


def _mrac_dr(params: ParameterSet, fsf: dict) -> dict:
    import sympy as sp

    p = params.mrac_dr
    (FC, HH), lp, dist = _mrac_dr_symbolic(p.form)
    hc = 1.0 / params.simulation.rate_hz
    lsubs = {FC: _exact(p.cutoff_hz), HH: sp.Integer(1) / _exact(params.simulation.rate_hz)}
    alpha = _num(lp.alpha, lsubs)
    out = {}
    for i, name in enumerate(AXES):
        gd = p.gamma_d[i]
        if p.form == "vector":
            law_subs = dict(zip(list(dist.gamma_d), [_exact(g) for g in gd]))
        else:
            base = fsf[name]
            law_subs = {dist.gamma_d: _exact(gd[0])}
            law_subs.update({s_: _exact(v) for s_, v in zip(
                (dist.P[0, 1], dist.P[1, 1], dist.P[0, 0]), (base.P[0][1], base.P[1][1], base.P[0][0]))})
        law = sp.sympify(dist.d_hat_dot).xreplace(law_subs)
        law = str(law if p.form == "vector" else sp.N(law, 6))
        scen, rec = params.scenario_of("mrac_dr")
        step = rec.disturbance if rec is not None and rec.disturbance is not None else \
            DisturbanceStep(axis=name, torque_nm=0.0, time_s=0.0)
        out[name] = MRACDisturbanceGains(
            axis=name, form=p.form, gamma_d=tuple(gd), d0=p.d0[i], law=law,
            cutoff_hz=p.cutoff_hz, h=hc, alpha=alpha, disturbance_axis=step.axis,
            disturbance_nm=step.torque_nm if step.axis == name else 0.0,
            disturbance_time_s=step.time_s, base=fsf[name],
            inputs={
                "simulation.rate_hz": params.simulation.rate_hz,
                **_inputs("mrac_dr", params, i, per_axis=("d0", "gamma_d"), shared=("cutoff_hz", "form")),
                f"scenario.{scen}.disturbance.axis": step.axis,
                f"scenario.{scen}.disturbance.torque_nm": step.torque_nm,
                f"scenario.{scen}.disturbance.time_s": step.time_s,
            },
        )
    return out


def design_all(params: ParameterSet) -> DesignTables:
    """Design every controller variant for every axis from a validated parameter set.

    Parameters
    ----------
    params : ParameterSet
        From :func:`design.parameters.load_parameters`.

    Returns
    -------
    DesignTables
        ``proportional``, ``istr``, ``mrac_fsf``, ``mrac_of``, ``mrac_dr``: dicts axis -> entry.
        Cached per parameter set (entries are immutable).

    Raises
    ------
    TypeError
        ``params`` is not a ParameterSet.
    """
    if not isinstance(params, ParameterSet):
        raise TypeError(f"params: expected a ParameterSet, got {type(params).__name__}")
    return _design_all(params)


@lru_cache(maxsize=8)
def _design_all(params: ParameterSet) -> DesignTables:
    fsf = _mrac_fsf(params)
    return DesignTables(
        proportional=_proportional(params),
        istr=_istr(params),
        mrac_fsf=fsf,
        mrac_of=_mrac_of(params),
        mrac_dr=_mrac_dr(params, fsf),
        source=params.source,
    )


# ============================================================================ rendering
def _g(x) -> str:
    """A number with 5 significant digits (integers without a decimal point)."""
    if isinstance(x, int):  # includes bool
        return str(x)
    s = f"{float(x):.5g}"
    return "0" if s in ("-0", "0") else s


def format_polynomial(coeffs, var: str = "q", *, latex: bool = False) -> str:
    """Descending coefficients as a readable polynomial, e.g. ``(1, 1) -> "q + 1"``.

    Parameters
    ----------
    coeffs : sequence of float
        Coefficients in *descending* powers of ``var`` (the entries' convention).
    var : str, optional
        Name of the variable (``"q"`` for the STR, ``"s"`` for the MRAC).
    latex : bool, optional
        Powers as ``q^{2}`` instead of ``q^2``.

    Returns
    -------
    str
        Zero terms omitted, 5 significant digits, unit coefficients dropped; ``"0"`` for the
        zero polynomial.
    """
    cs = [float(c) for c in coeffs]
    n = len(cs) - 1
    terms = []
    for k, c in enumerate(cs):
        p = n - k
        if c == 0:
            continue
        mag = abs(c)
        if p == 0:
            body = _g(mag)
        else:
            power = var if p == 1 else (f"{var}^{{{p}}}" if latex else f"{var}^{p}")
            body = power if _g(mag) == "1" else (f"{_g(mag)} {power}")
        terms.append(("-" if c < 0 else "+", body))
    if not terms:
        return "0"
    first_sign, first = terms[0]
    out = ("-" if first_sign == "-" else "") + first
    for sign, body in terms[1:]:
        out += f" {sign} {body}"
    return out


def _pole_texts(poles) -> list[str]:
    """``(real, imag)`` pairs as ``"re"`` or ``"re +/- |im|j"`` strings."""
    return [_g(re_) if im_ == 0 else f"{_g(re_)} {'+' if im_ > 0 else '-'} {_g(abs(im_))}j"
            for re_, im_ in poles]


def _text_value(value, kind: str, var: str | None) -> str:
    if kind == "poly":
        return format_polynomial(value, var or "q")
    if kind == "poles":
        return ", ".join(_pole_texts(value))
    if kind == "vector":
        return "[" + ", ".join(_g(v) for v in value) + "]"
    if kind == "matrix":
        return "[" + ", ".join("[" + ", ".join(_g(v) for v in row) + "]" for row in value) + "]"
    if kind == "text":
        return str(value)
    return _g(value)


_LATEX_NAMES = {
    "po_pct": r"PO (\%)", "ts_s": r"$T_s$ (s)", "inertia": r"$I$", "plant_inertia": r"$I_{\mathrm{plant}}$",
    "zeta": r"$\zeta$", "wn": r"$\omega_n$", "poles": "poles", "K": r"$K$", "N": r"$N$",
    "plant_poles": r"poles (plant)", "h": r"$h$ (s)", "omega": r"$\omega$", "observer_pole": r"$a_o$",
    "A": r"$A$", "B": r"$B$", "Am": r"$A_m$", "Bm": r"$B_m$", "A0": r"$A_0$", "Bplus": r"$B^+$",
    "Bminus": r"$B^-$", "R": r"$R$", "S": r"$S$", "T": r"$T$", "r1": r"$r_1$", "s0": r"$s_0$",
    "s1": r"$s_1$", "t0": r"$t_0$", "t1": r"$t_1$", "am1": r"$a_{m1}$", "am2": r"$a_{m2}$",
    "bm0": r"$b_{m0}$", "theta_true": r"$\theta_{\mathrm{true}}$", "theta0": r"$\theta(0)$",
    "forgetting": r"$\lambda$", "p0": r"$p_0$", "Q": r"$Q$", "P": r"$P$", "gamma": r"$\gamma$",
    "Gamma": r"$\Gamma$", "psi": r"$\Psi$ uses", "initial_inertia": r"$I_0$",
    "theta_ideal": r"$\theta^0$", "b0": r"$b_0$", "a0": r"$a_0$", "r1_prime": r"$r_1'$",
    "b0_initial": r"$b_0(I_0)$", "gamma1": r"$\gamma_1$",
    "gamma2": r"$\gamma_2$", "gamma_d": r"$\gamma_d$", "d0": r"$\hat d(0)$", "law": r"$\dot{\hat d}$",
    "cutoff_hz": r"$f_c$ (Hz)", "alpha": r"$\alpha$", "disturbance_axis": "disturbance axis",
    "disturbance_nm": r"$d$ (N m)", "disturbance_time_s": r"$t_d$ (s)", "design": "design",
    "wiring": "wiring", "form": "form",
}


def _latex_escape(text: str) -> str:
    for a, b in (("\\", r"\textbackslash{}"), ("_", r"\_"), ("%", r"\%"), ("&", r"\&"), ("#", r"\#")):
        text = text.replace(a, b)
    return text


def _latex_value(value, kind: str, var: str | None) -> str:
    if kind == "poly":
        return "$" + format_polynomial(value, var or "q", latex=True) + "$"
    if kind == "poles":
        return "$" + ",\\ ".join(_pole_texts(value)) + "$"
    if kind == "vector":
        return r"$\begin{bmatrix} " + " & ".join(_g(v) for v in value) + r" \end{bmatrix}$"
    if kind == "matrix":
        rows = r" \\ ".join(" & ".join(_g(v) for v in row) for row in value)
        return r"$\begin{bmatrix} " + rows + r" \end{bmatrix}$"
    if kind == "text":
        return r"\texttt{" + _latex_escape(str(value)) + "}"
    return f"${_g(value)}$"


_TITLES = {
    "proportional": "Proportional state feedback (Section IV-A, Eq. 11-19)",
    "istr": "Indirect self-tuning regulator at the nominal inertia (Section IV-B, Eq. 20-29)",
    "mrac_fsf": "MRAC, full state feedback (Section IV-C, Table II, Eq. 32-43)",
    "mrac_of": "MRAC, output feedback (Section IV-D, Table III, Eq. 44-57)",
    "mrac_dr": "MRAC with disturbance rejection (Section IV-E, Table IV, Eq. 58-59)",
}


def _check_tables(tables) -> None:
    if not isinstance(tables, DesignTables):
        raise TypeError(f"tables: expected DesignTables, got {type(tables).__name__}")


def _visible_fields(cls):
    return [f for f in fields(cls) if not f.metadata.get("hidden") and f.name != "axis"]


def render_gains(tables: DesignTables, *, variant: str | None = None, axis: str | None = None,
                 fmt: str = "table") -> str:
    """Render gain tables as an aligned text table, JSON or LaTeX.

    Parameters
    ----------
    tables : DesignTables
        From :func:`design_all`.
    variant : str, optional
        Only this variant (one of :data:`VARIANTS`).
    axis : str, optional
        Only this axis (``pitch``, ``roll``, ``yaw``).
    fmt : {"table", "json", "latex"}
        ``json``: top-level keys are the variants, each holding the axes; polynomials as
        descending coefficient lists, matrices as nested lists, poles as ``[real, imag]``.

    Returns
    -------
    str

    Raises
    ------
    ValueError
        Unknown ``variant``, ``axis`` or ``fmt`` (the message names the argument).
    """
    _check_tables(tables)
    if fmt not in ("table", "json", "latex"):
        raise ValueError(f"fmt: must be one of 'table', 'json', 'latex', got {fmt!r}")
    variants, axes = _selection(variant, axis)
    if fmt == "json":
        return json.dumps(tables.to_dict(variant=variant, axis=axis), indent=2)
    blocks = []
    for v in variants:
        cls = _ENTRY_TYPES[v]
        entries = [getattr(tables, v)[a] for a in axes]
        rows = []
        for f in _visible_fields(cls):
            kind, var = f.metadata["kind"], f.metadata["var"]
            if fmt == "table":
                rows.append([f.name] + [_text_value(getattr(e, f.name), kind, var) for e in entries])
            else:
                rows.append([_LATEX_NAMES.get(f.name, r"\texttt{" + _latex_escape(f.name) + "}")]
                            + [_latex_value(getattr(e, f.name), kind, var) for e in entries])
        if fmt == "table":
            header = ["quantity", *axes]
            widths = [max(len(r[c]) for r in [header, *rows]) for c in range(len(header))]
            lines = [f"{v}: {_TITLES[v]}"]
            lines.append("  ".join(h.ljust(w) for h, w in zip(header, widths)).rstrip())
            lines.append("  ".join("-" * w for w in widths))
            for r in rows:
                lines.append("  ".join(c.ljust(w) for c, w in zip(r, widths)).rstrip())
            blocks.append("\n".join(lines))
        else:
            lines = [f"% {v}: {_TITLES[v]}", r"\begin{table}[h]", r"\centering",
                     r"\caption{" + _latex_escape(_TITLES[v]) + "}",
                     r"\begin{tabular}{l" + "c" * len(axes) + "}", r"\hline",
                     "quantity & " + " & ".join(axes) + r" \\", r"\hline"]
            lines += [" & ".join(r) + r" \\" for r in rows]
            lines += [r"\hline", r"\end{tabular}", r"\end{table}"]
            blocks.append("\n".join(lines))
    head = f"source: {tables.source}\n\n" if fmt == "table" else f"% source: {_latex_escape(tables.source)}\n"
    return head + "\n\n".join(blocks)


def render_polynomials(tables: DesignTables, *, variant: str | None = None,
                       axis: str | None = None) -> str:
    """R, S, T, A_m, B_m, A_0 and H as polynomials in ``q`` (istr) or ``s`` (mrac_of).

    Parameters
    ----------
    tables : DesignTables
    variant : {"istr", "mrac_of"}, optional
        Default both.
    axis : str, optional
        Only this axis.

    Returns
    -------
    str
        Lines such as ``R(q) = q + 1``; for the STR also the formulas of the estimates.
    """
    _check_tables(tables)
    if variant is not None and variant not in ("istr", "mrac_of"):
        raise ValueError(f"variant: must be 'istr' or 'mrac_of', got {variant!r}")
    _, axes = _selection(None, axis)
    variants = ("istr", "mrac_of") if variant is None else (variant,)
    lines: list[str] = []
    for v in variants:
        for a in axes:
            e = getattr(tables, v)[a]
            if v == "istr":
                x = "q"
                lines.append(f"istr {a}: design {e.design}, h = {_g(e.h)} s, I = {_g(e.inertia)} kg m^2 "
                             f"(Eq. 20-29)")
                H = f"({format_polynomial(e.B, x)}) / ({format_polynomial(e.A, x)})"
                polys = [("H", H), ("A", format_polynomial(e.A, x)), ("B", format_polynomial(e.B, x)),
                         ("A_m", format_polynomial(e.Am, x)), ("B_m", format_polynomial(e.Bm, x)),
                         ("A_0", format_polynomial(e.A0, x)), ("R", format_polynomial(e.R, x)),
                         ("S", format_polynomial(e.S, x)), ("T", format_polynomial(e.T, x))]
            else:
                x = "s"
                lines.append(f"mrac_of {a}: a0 = {_g(e.a0)}, zeta = {_g(e.zeta)}, wn = {_g(e.wn)} rad/s, "
                             f"b0 = 1/I = {_g(e.b0)} (Eq. 44-50)")
                H = f"{_g(e.b0)} / ({format_polynomial(e.A, x)})"
                polys = [("H", H), ("A", format_polynomial(e.A, x)), ("A_m", format_polynomial(e.Am, x)),
                         ("B_m", format_polynomial(e.Bm, x)), ("A_0", format_polynomial(e.A0, x)),
                         ("R", format_polynomial(e.R, x)), ("S", format_polynomial(e.S, x)),
                         ("T", format_polynomial(e.T, x)), ("P", format_polynomial(e.P, x))]
            width = max(len(n) for n, _ in polys) + len(x) + 2
            for n, text in polys:
                lines.append(f"  {(n + '(' + x + ')').ljust(width)} = {text}")
            if v == "istr":
                lines.append("  as formulas of the current estimates a1, a2, b0, b1:")
                for key in ("R", "S", "T"):
                    lines.append(f"  {(key + '(' + x + ')').ljust(width)} = {e.formulas[key]}")
            lines.append("")
    return "\n".join(lines).rstrip() + "\n" if lines else ""
