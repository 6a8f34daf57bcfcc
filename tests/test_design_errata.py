"""design.errata: each erratum's printed/derived/reproduced values against independent oracles.

Oracles are plain math / numpy / scipy computations written here from the textbook formulas,
not calls into ``derive``.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from scipy.linalg import solve_continuous_lyapunov

from design.errata import PRINTED, Erratum, compute_errata, render_errata
from design.parameters import load_parameters, parameters_from_dict


def spec(po_pct, ts_s):
    L = math.log(po_pct / 100)
    zeta = -L / math.sqrt(math.pi**2 + L**2)
    return zeta, 4 / (zeta * ts_s)


def po_of(zeta):
    return 100 * math.exp(-zeta * math.pi / math.sqrt(1 - zeta**2)) if zeta < 1 else 0.0


@pytest.fixture(scope="module")
def params():
    return load_parameters()


@pytest.fixture(scope="module")
def errata(params):
    return compute_errata(params)


def find(errata, where, notes_item="any"):
    hits = [e for e in errata if e.where == where and (notes_item == "any" or e.notes_item == notes_item)]
    assert len(hits) == 1, (where, [e.where for e in errata])
    return hits[0]


def test_structure(errata):
    assert all(isinstance(e, Erratum) for e in errata)
    assert [e.id for e in errata] == [f"E{k}" for k in range(1, len(errata) + 1)]
    assert set(range(1, 11)) <= {e.notes_item for e in errata}
    for e in errata:
        json.dumps(e.to_dict())
        assert e.summary and e.where
        assert isinstance(e.agrees, bool)
        assert e.reproduced_by is None or set(e.reproduced_by) == {"assumption", "value"}
    for key, entry in PRINTED.items():
        assert set(entry) == {"where", "value"}, key


def test_render(errata):
    doc = json.loads(render_errata(errata, fmt="json"))
    assert len(doc) == len(errata)
    assert set(doc[0]) == {"id", "notes_item", "where", "summary", "printed", "derived",
                           "reproduced_by", "agrees"}
    text = render_errata(errata)
    assert text.count("DISAGREES") == sum(not e.agrees for e in errata)
    assert "E1 " in text and "reproduced by:" in text
    with pytest.raises(ValueError, match=r"^fmt:"):
        render_errata(errata, fmt="xml")
    with pytest.raises(TypeError, match=r"^params:"):
        compute_errata({})


def test_e1_overshoot_sign(errata):
    e = find(errata, "Eq. 11", 1)
    zeta, _ = spec(20, 1)
    assert e.derived["zeta"] == pytest.approx(zeta, rel=1e-5)
    printed_formula = math.exp(zeta * math.pi / math.sqrt(1 - zeta**2))
    assert e.derived["po_printed_formula"] == pytest.approx(printed_formula, rel=1e-5)
    assert printed_formula == pytest.approx(5.0)  # 1 / 0.2: above 1, impossible
    assert e.derived["po"] == pytest.approx(0.2, rel=1e-6)
    assert e.agrees is False


def test_e2_poles_agree(errata):
    e = find(errata, "Eq. 12", 2)
    zeta, wn = spec(20, 1)
    assert e.derived == pytest.approx([-zeta * wn, wn * math.sqrt(1 - zeta**2)], rel=1e-7)
    assert e.derived[1] == pytest.approx(4 * math.pi / math.log(5), rel=1e-7)
    assert e.agrees is True


def test_e3_pitch_roll_gains(errata):
    e = find(errata, "Eq. 14", 2)
    zeta, wn = spec(20, 1)
    oracle = [0.0552 * wn**2, 0.0552 * 2 * zeta * wn]
    assert e.derived == pytest.approx(oracle, rel=1e-5)
    assert e.derived == pytest.approx([4.2484, 0.4416], abs=1e-4)
    z10, w10 = spec(10, 1)
    assert e.reproduced_by["value"] == pytest.approx([0.0552 * w10**2, 0.0552 * 2 * z10 * w10], rel=1e-5)
    assert e.printed == [2.527, 0.442] and e.agrees is False
    assert "(reproduces)" in e.summary


def test_e4_yaw_gains(errata):
    e = find(errata, "Eq. 18", 2)
    zeta, wn = spec(20, 1)
    assert e.derived == pytest.approx([0.1104 * wn**2, 0.1104 * 2 * zeta * wn], rel=1e-5)
    z10, w10 = spec(10, 1)
    assert e.reproduced_by["value"] == pytest.approx([0.110 * w10**2, 0.110 * 2 * z10 * w10], rel=1e-5)
    assert round(e.reproduced_by["value"][0], 3) == 5.036
    assert f"{0.1104 * w10**2:.4g}" in e.summary  # Table I's inertia would not reproduce 5.036
    assert e.agrees is False


def test_e5_plant_inertias(errata, params):
    e = find(errata, "Section V-A", 3)
    z10, w10 = spec(10, 1)
    design = (0.0552, 0.0552, 0.110)
    plant = (0.0235, 0.0494, 0.6121)
    zetas = []
    for Id, Ip in zip(design, plant):
        k1, k2 = Id * w10**2, Id * 2 * z10 * w10
        wn = math.sqrt(k1 / Ip)
        zetas.append(k2 / Ip / (2 * wn))
    assert e.derived["closed_loop_zeta"] == pytest.approx(zetas, rel=1e-4)
    assert e.derived["closed_loop_po_pct"] == pytest.approx([po_of(z) for z in zetas], rel=1e-4)
    assert e.derived["table_I"] == [0.0552, 0.0552, 0.1104]
    assert e.printed == list(plant) and e.agrees is False


def test_e6_eq25_residual(errata, params):
    e = find(errata, "Eq. 25", 4)
    p = params.istr
    am1 = -2 * math.exp(-p.zeta * p.omega * p.h_s) * math.cos(p.omega * p.h_s * math.sqrt(1 - p.zeta**2))
    am2 = math.exp(-2 * p.zeta * p.omega * p.h_s)
    # R = q + 1, S from Eq. 26 at the nominal pitch plant: A R + B S - Am = (B+ - 1) Am = q Am
    b0 = b1 = p.h_s**2 / (2 * 0.0552)
    A, R = [1, -2, 1], [1, b1 / b0]
    S = [(am1 + 2) / b0, (am2 - 1) / b0]
    res = np.polysub(np.polyadd(np.polymul(A, R), np.polymul([b0, b1], S)), [1, am1, am2])
    assert e.derived["residual_nominal_pitch"] == pytest.approx(list(res), abs=1e-5)
    assert e.derived["residual_nominal_pitch"] == pytest.approx([1, am1, am2, 0], abs=1e-5)
    assert e.reproduced_by["value"] == "0" and e.agrees is False


def test_e7_unit_circle(errata, params):
    e = find(errata, "Eq. 27 (step 8)", 5)
    assert e.derived["abs_root"] == 1.0 and e.derived["root"] == [-1.0, 0.0]
    p = params.istr
    am1 = -2 * math.exp(-p.zeta * p.omega * p.h_s) * math.cos(p.omega * p.h_s * math.sqrt(1 - p.zeta**2))
    am2 = math.exp(-2 * p.zeta * p.omega * p.h_s)
    bm0 = 1 + am1 + am2
    b0 = p.h_s**2 / (2 * 0.0552)
    t0 = bm0 / b0
    # u/u_c = A T / (B+ Am): residue of the u_c-step response at q = -1 -> (-1)^k amplitude
    amplitude = abs((-1 - 1) * t0 * (-1) / (1 - am1 + am2))
    assert e.derived["u_alternating_amplitude_per_rad"] == pytest.approx(amplitude, rel=1e-5)
    assert e.derived["nocancel_abs_root"] < 1
    assert e.agrees is False


def test_e8_regressor(errata):
    import sympy as sp

    e = find(errata, "Eq. 61", 6)
    a1, a2, y1, y2 = sp.symbols("a1 a2 y1 y2")
    assert sp.simplify(sp.sympify(e.derived["printed_residual"]) - (-2 * a1 * y1 - 2 * a2 * y2)) == 0
    assert sp.sympify(e.derived["printed_residual_nominal"]) == 4 * y1 - 2 * y2  # a1 = -2, a2 = 1
    assert e.derived["corrected_residual"] == "0" and e.agrees is False


def test_e9_rls_updates(errata, params):
    e = find(errata, "Section V-B, Fig. 15", 7)
    p = params.istr
    b0 = b1 = p.h_s**2 / (2 * 0.0552)
    y = [0.0, b0]  # unit torque step from rest: y(1) = b0
    y.append(2 * y[1] - y[0] + b0 + b1)  # y(t) = 2 y(t-1) - y(t-2) + b0 u(t-1) + b1 u(t-2)
    phi = np.array([-y[1], -y[0], 1.0, 1.0])
    theta0 = np.array(p.theta0[0])
    P = p.p0 * np.eye(4)
    eps = y[2] - phi @ theta0
    K = P @ phi / (p.forgetting + phi @ P @ phi)
    assert e.derived["epsilon"] == pytest.approx(eps, rel=1e-5)
    assert e.derived["theta_step"] == pytest.approx(list(K * eps), rel=1e-5, abs=1e-12)
    assert e.reproduced_by["value"]["epsilon"] == 0.0
    assert e.reproduced_by["value"]["theta_step"] == [0.0, 0.0, 0.0, 0.0]
    assert e.printed == 1e-13 and e.agrees is False


def test_e10_to_e12_mrac_notation(errata):
    assert find(errata, "Eq. 30", 8).agrees is False
    e37 = find(errata, "Eq. 37", 8)
    assert e37.derived["with_u_c_residual"] == ["0", "0"] and e37.derived["printed_residual"][1] != "0"
    assert e37.agrees is False
    e39 = find(errata, "Eq. 39", 8)
    assert e39.agrees is True and e39.derived["unknown"] == ["I"]
    assert find(errata, "Eq. 33").agrees is False
    assert find(errata, "Eq. 62").agrees is False


def test_e13_authors_wiring(errata, params):
    e = find(errata, "Eq. 53-54", 9)
    _, wn = spec(20, 5)
    assert e.derived["regressor_gain"] == pytest.approx(wn**2, rel=1e-5)
    assert e.derived["inverse_b0_hat_limit"] == pytest.approx([I * wn**2 for I in params.plant.inertia], rel=1e-5)
    assert e.agrees is False


def test_e14_gamma_d(errata, params):
    e = find(errata, "Eq. 58, Table IV", 10)
    zeta, wn = spec(20, 5)
    Am = np.array([[0.0, 1.0], [-wn**2, -2 * zeta * wn]])
    P = solve_continuous_lyapunov(Am.T, -np.eye(2))
    worst, direction = [], []
    for I in params.plant.inertia:
        M = np.array([[0, 1, 0], [-wn**2, -2 * zeta * wn, 1 / I], [-5.0, -5.0, 0]])
        worst.append(np.linalg.eigvals(M).real.max())
        direction.append([P[0, 1] / I, P[1, 1] / I])
    assert e.derived["slowest_pole_real"] == pytest.approx(worst, rel=1e-4)
    assert all(w < 0 for w in e.derived["slowest_pole_real"])
    np.testing.assert_allclose(e.derived["btpe_direction"], direction, rtol=1e-4)
    assert e.agrees is False


def test_checks_that_agree(errata):
    for where in ("Eq. 6", "Eq. 20-21", "Eq. 23", "Eq. 24-29, MDPP step 2", "Eq. 26-27", "Eq. 36",
                  "Eq. 42", "Eq. 50", "Tables II-III"):
        assert find(errata, where).agrees is True, where
    e = find(errata, "Eq. 20-21")
    assert e.derived["b0_times_I"] == pytest.approx(0.5**2 / 2)
    e = find(errata, "Eq. 23")
    am2 = math.exp(-0.7)
    am1 = -2 * math.exp(-0.35) * math.cos(0.5 * math.sqrt(1 - 0.49))
    assert e.derived == pytest.approx([1 + am1 + am2, am1, am2], rel=1e-5)
    assert find(errata, "Eq. 54").derived["value"] == pytest.approx(2 * spec(20, 5)[0] * spec(20, 5)[1], rel=1e-6)


def test_errata_follow_the_config():
    e = find(compute_errata(parameters_from_dict({"proportional": {"po_pct": 15.0}})), "Eq. 14", 2)
    z, w = spec(15, 1)
    assert e.reproduced_by["value"] == pytest.approx([0.0552 * w**2, 0.0552 * 2 * z * w], rel=1e-5)
    assert "(does not reproduce)" in e.summary
