"""Specifications (Eq. 11-12) and reference models (Eq. 22-23, 32, 46).

Oracles: the paper's numbers where they are right (poles -4 +/- j7.8079, Eq. 23), exact
identities (Eq. 11 round trip) and python-control (``step_info``, ``sample_system``).
"""

import math

import control
import numpy as np
import pytest
import sympy as sp

from derive._checks import SpecificationError
from derive.linearize import transfer_function
from derive.specs import (
    ContinuousReferenceModel,
    DiscreteReferenceModel,
    SecondOrderSpec,
    continuous_reference_model,
    damping_from_overshoot,
    discrete_reference_model,
    natural_frequency_from_settling,
    overshoot_from_damping,
    second_order_from_specs,
)
from derive.symbols import q, s


def f(expr):
    return float(sp.N(expr, 30))


# --------------------------------------------------------------------------- Eq. 11-12
def test_paper_poles_po20_ts1():
    spec = second_order_from_specs(20, 1)
    assert isinstance(spec, SecondOrderSpec)
    p_plus, p_minus = spec.poles
    assert round(f(sp.re(p_plus)), 4) == -4.0 and round(f(sp.im(p_plus)), 4) == 7.8079
    assert round(f(sp.re(p_minus)), 4) == -4.0 and round(f(sp.im(p_minus)), 4) == -7.8079
    # exact: real part -4/Ts, imaginary part wn sqrt(1 - zeta^2) = 4 pi / (Ts ln 5)
    assert sp.simplify(p_plus - (-4 + 4 * sp.pi * sp.I / sp.log(5))) == 0
    assert sp.simplify(spec.zeta * spec.wn - 4) == 0
    assert round(f(spec.zeta), 4) == 0.4559 and round(f(spec.wn), 4) == 8.7729


def test_characteristic_has_the_poles():
    for po, ts in [(20, 1), (10, 1), (20, 5), (sp.Rational(5, 2), sp.Rational(3, 10))]:
        spec = second_order_from_specs(po, ts)
        residual = sp.expand((s - spec.poles[0]) * (s - spec.poles[1]) - spec.characteristic)
        assert sp.simplify(residual) == 0
        assert sp.simplify(spec.characteristic - (s**2 + 2 * spec.zeta * spec.wn * s + spec.wn**2)) == 0
        assert f(sp.im(spec.poles[0])) > 0 > f(sp.im(spec.poles[1]))


def test_eq11_round_trip_exact():
    for po in (1, 5, 10, 20, 50, 99, sp.Rational(25, 2)):
        zeta = damping_from_overshoot(po)
        assert 0 < f(zeta) < 1
        assert sp.simplify(overshoot_from_damping(zeta) - po) == 0
    po = sp.Symbol("po", positive=True)
    assert sp.simplify(overshoot_from_damping(damping_from_overshoot(po)) - po) == 0


def test_eq11_printed_formula_lacks_minus_sign():
    """Erratum E1: Eq. 11 as printed, PO = exp(+zeta pi/sqrt(1-zeta^2)), gives > 100 %."""
    zeta = damping_from_overshoot(20)
    printed = 100 * sp.exp(zeta * sp.pi / sp.sqrt(1 - zeta**2))
    assert f(printed) > 100
    assert sp.simplify(printed - 500) == 0  # 100 / 0.2: the reciprocal of the true ratio
    assert sp.simplify(overshoot_from_damping(zeta) - 20) == 0


def test_known_damping_values():
    # classical values: zeta = 1/sqrt(2) -> PO = 100 e^-pi = 4.32 %; zeta = 0.5 -> 16.3 %
    assert abs(f(overshoot_from_damping(1 / sp.sqrt(2))) - 100 * math.exp(-math.pi)) < 1e-10
    assert abs(f(overshoot_from_damping(sp.Rational(1, 2))) - 16.3033534822) < 1e-9
    assert abs(f(damping_from_overshoot(10)) - 0.5911550337988976) < 1e-12


def test_natural_frequency_from_settling():
    zeta = damping_from_overshoot(20)
    assert sp.simplify(natural_frequency_from_settling(zeta, 1) * zeta - 4) == 0
    z, T = sp.symbols("zeta T", positive=True)
    assert natural_frequency_from_settling(z, T) == 4 / (z * T)


def test_specs_vs_control_step_info():
    """Overshoot of wn^2/(s^2 + 2 zeta wn s + wn^2) from control.step_info equals PO.

    The settling rule Ts = 4/(zeta wn) (Eq. 11) is the time at which the envelope
    exp(-zeta wn t) is e^-4 = 1.8 %; the true 2 % settling time of the step response is
    shorter or longer depending on where the last oscillation leaves the band (it jumps
    with zeta and is ~0.7 Ts for PO 2 %), so it is only compared loosely (25 %) for PO in
    [5, 60] %.
    """
    rng = np.random.default_rng(0)
    cases = [(20.0, 1.0), (10.0, 1.0), (20.0, 5.0)] + [
        (float(rng.uniform(5, 60)), float(rng.uniform(0.2, 5))) for _ in range(5)
    ]
    for po, ts in cases:
        spec = second_order_from_specs(sp.Rational(str(round(po, 6))), sp.Rational(str(round(ts, 6))))
        zeta, wn = f(spec.zeta), f(spec.wn)
        sys_c = control.tf([wn**2], [1, 2 * zeta * wn, wn**2])
        T = np.linspace(0, 4 * ts, 8001)
        info = control.step_info(sys_c, T=T, SettlingTimeThreshold=0.02)
        assert abs(info["Overshoot"] - round(po, 6)) < 0.1
        assert abs(info["SettlingTime"] - ts) < 0.25 * ts
        np.testing.assert_allclose(
            sorted(np.roots([1, 2 * zeta * wn, wn**2]), key=np.imag)[::-1],
            [complex(sp.N(p)) for p in spec.poles],
            rtol=1e-12,
        )


# --------------------------------------------------------------------------- reference models
def test_continuous_reference_model_eq32_eq46():
    z, w = sp.symbols("zeta omega_n", positive=True)
    ref = continuous_reference_model(z, w)
    assert isinstance(ref, ContinuousReferenceModel)
    assert (ref.bm0, ref.am1, ref.am2) == (w**2, 2 * z * w, w**2)
    assert ref.Am == sp.Matrix([[0, 1], [-w**2, -2 * z * w]])
    assert ref.Bm == sp.Matrix([0, w**2])
    # Eq. 46 from the state space of Eq. 32 (independent: C (sI - Am)^-1 Bm)
    G = transfer_function(ref.Am, ref.Bm, sp.Matrix([[1, 0]]))
    assert sp.simplify(G - ref.transfer_function) == 0
    assert sp.simplify(ref.transfer_function - w**2 / (s**2 + 2 * z * w * s + w**2)) == 0
    assert ref.transfer_function.subs(s, 0) == 1


def test_continuous_reference_model_table2_vs_control():
    spec = second_order_from_specs(20, 5)  # Table II: PO 20 %, Ts 5 s
    ref = continuous_reference_model(spec.zeta, spec.wn)
    sys_c = control.ss(np.array(ref.Am.evalf(), dtype=float), np.array(ref.Bm.evalf(), dtype=float),
                       [[1, 0]], 0)
    assert abs(control.dcgain(sys_c) - 1) < 1e-12
    info = control.step_info(sys_c, T=np.linspace(0, 30, 60001))
    assert abs(info["Overshoot"] - 20) < 0.1


def test_discrete_reference_model_eq23():
    ref = discrete_reference_model(1, sp.Rational(7, 10), sp.Rational(1, 2))
    assert isinstance(ref, DiscreteReferenceModel)
    assert round(f(ref.bm0), 4) == 0.1761
    assert round(f(ref.am1), 4) == -1.3205
    assert round(f(ref.am2), 4) == 0.4966
    assert sp.simplify(ref.transfer_function.subs(q, 1) - 1) == 0  # unity static gain
    assert sp.expand(ref.Am - (q**2 + ref.am1 * q + ref.am2)) == 0
    assert sp.expand(ref.Bm - ref.bm0 * q) == 0


def test_discrete_reference_model_poles_vs_control():
    """Denominator = denominator of control.sample_system of the continuous model (ZOH maps
    poles s_i to exp(s_i h)); random parameters with a fixed seed."""
    rng = np.random.default_rng(0)
    cases = [(1.0, 0.7, 0.5)] + [
        (rng.uniform(0.2, 5), rng.uniform(0.1, 0.95), rng.uniform(0.01, 1.0)) for _ in range(5)
    ]
    for omega, zeta, hv in cases:
        ref = discrete_reference_model(sp.Float(omega, 30), sp.Float(zeta, 30), sp.Float(hv, 30))
        sysd = control.sample_system(control.tf([omega**2], [1, 2 * zeta * omega, omega**2]), hv, method="zoh")
        den = sysd.den[0][0] / sysd.den[0][0][0]
        np.testing.assert_allclose([1, f(ref.am1), f(ref.am2)], den, rtol=1e-10, atol=1e-12)
        poles = np.roots([1, f(ref.am1), f(ref.am2)])
        cont = np.roots([1, 2 * zeta * omega, omega**2])
        np.testing.assert_allclose(sorted(poles, key=np.imag), sorted(np.exp(cont * hv), key=np.imag),
                                   rtol=1e-10)
        np.testing.assert_allclose(f(ref.bm0), 1 + f(ref.am1) + f(ref.am2), rtol=1e-12)


# --------------------------------------------------------------------------- bad inputs
@pytest.mark.parametrize("po", [0, 100, 120, -5])
def test_bad_overshoot(po):
    with pytest.raises(SpecificationError, match="^po_pct: must be in \\(0, 100\\)"):
        damping_from_overshoot(po)
    with pytest.raises(SpecificationError, match="^po_pct"):
        second_order_from_specs(po, 1)
    assert issubclass(SpecificationError, ValueError)


@pytest.mark.parametrize("ts", [0, -1, sp.Rational(-1, 2)])
def test_bad_settling_time(ts):
    with pytest.raises(SpecificationError, match="^ts_s: must be > 0"):
        second_order_from_specs(20, ts)
    with pytest.raises(SpecificationError, match="^ts_s"):
        natural_frequency_from_settling(sp.Rational(1, 2), ts)


@pytest.mark.parametrize("zeta", [0, 1, sp.Rational(3, 2), -1])
def test_bad_damping(zeta):
    with pytest.raises(SpecificationError, match="^zeta"):
        overshoot_from_damping(zeta)
    with pytest.raises(SpecificationError, match="^zeta"):
        natural_frequency_from_settling(zeta, 1)
    with pytest.raises(SpecificationError, match="^zeta"):
        discrete_reference_model(1, zeta, sp.Rational(1, 2))


def test_bad_reference_model_arguments():
    for hv in (0, -sp.Rational(1, 2)):
        with pytest.raises(SpecificationError, match="^h: must be > 0"):
            discrete_reference_model(1, sp.Rational(7, 10), hv)
    with pytest.raises(SpecificationError, match="^omega"):
        discrete_reference_model(0, sp.Rational(7, 10), 1)
    with pytest.raises(SpecificationError, match="^wn"):
        continuous_reference_model(sp.Rational(1, 2), -1)
    with pytest.raises(SpecificationError, match="^zeta"):
        continuous_reference_model(0, 1)
    with pytest.raises(TypeError, match="^po_pct"):
        damping_from_overshoot("twenty")
    with pytest.raises(TypeError, match="^ts_s"):
        second_order_from_specs(20, True)


def test_symbolic_arguments_pass_through():
    po, T = sp.symbols("PO T_s", positive=True)
    spec = second_order_from_specs(po, T)
    assert spec.po_pct == po and spec.ts_s == T
    assert sp.simplify(spec.zeta * spec.wn - 4 / T) == 0
    w, z, hh = sp.symbols("omega zeta h", positive=True)
    ref = discrete_reference_model(w, z, hh)
    assert ref.am2 == sp.exp(-2 * z * w * hh)


# --------------------------------------------------------------------------- Eq. 12 helper
def test_poles_from_damping_symbolic_residual_and_order():
    from derive.specs import poles_from_damping

    zeta, wn = sp.symbols("zeta omega_n", positive=True)
    p_plus, p_minus = poles_from_damping(zeta, wn)
    residual = sp.expand((s - p_plus) * (s - p_minus) - (s**2 + 2 * zeta * wn * s + wn**2))
    assert residual == 0
    assert sp.expand(p_plus + p_minus + 2 * zeta * wn) == 0
    assert sp.expand((p_plus - p_minus) / (2 * sp.I) - wn * sp.sqrt(1 - zeta**2)) == 0
    # second_order_from_specs reports the same poles (Eq. 11 then Eq. 12)
    spec = second_order_from_specs(20, 1)
    assert poles_from_damping(spec.zeta, spec.wn) == spec.poles


@pytest.mark.parametrize("zeta, wn", [(0.1, 0.5), (0.4559, 8.7729), (0.7, 1.0), (0.95, 12.0)])
def test_poles_from_damping_vs_numpy_roots(zeta, wn):
    from derive.specs import poles_from_damping

    got = sorted((complex(p) for p in poles_from_damping(sp.Float(zeta), sp.Float(wn))),
                 key=lambda z: -z.imag)
    ref = sorted(np.roots([1.0, 2 * zeta * wn, wn**2]), key=lambda z: -z.imag)
    np.testing.assert_allclose(got, ref, rtol=1e-12)
    assert got[0].imag > 0


def test_poles_from_damping_exact_and_bad_inputs():
    from derive.specs import poles_from_damping

    assert poles_from_damping(sp.Rational(1, 2), 2) == (-1 + sp.sqrt(3) * sp.I,
                                                          -1 - sp.sqrt(3) * sp.I)
    with pytest.raises(SpecificationError, match=r"^zeta: must be in \(0, 1\)"):
        poles_from_damping(1, 2)
    with pytest.raises(SpecificationError, match=r"^wn: must be > 0"):
        poles_from_damping(0.5, 0)
