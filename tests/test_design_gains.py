"""design.gains: JSON contract and gains against independent numeric oracles.

Oracles: plain ``math`` for the specification formulas (Eq. 11-12, 22-23, 36, 50),
``control.place``/``control.acker`` for K, ``scipy.linalg.solve_continuous_lyapunov`` for P,
``control.sample_system(..., "zoh")`` for H(q), numpy polynomial arithmetic for the
Diophantine identity. None of them goes through ``derive``.
"""

from __future__ import annotations

import json
import math
import subprocess
import sys
import textwrap

import control
import numpy as np
import pytest
from scipy.linalg import solve_continuous_lyapunov

from design.gains import (
    VARIANTS,
    DesignTables,
    design_all,
    format_polynomial,
    render_gains,
    render_polynomials,
)
from design.parameters import AXES, load_parameters, parameters_from_dict

MIN_KEYS = {
    "proportional": {"po_pct", "ts_s", "inertia", "K", "N", "poles", "zeta", "wn"},
    "istr": {"h", "A", "B", "Am", "Bm", "R", "S", "T"},
    "mrac_fsf": {"Am", "Bm", "P", "Gamma", "theta0", "theta_ideal"},
    "mrac_of": {"a0", "r1", "s0", "s1", "t0", "t1", "gamma1", "gamma2"},
    "mrac_dr": {"gamma_d", "cutoff_hz", "d0"},
}


def srt(values):
    """Complex values in a canonical order (for comparing pole sets)."""
    return sorted(np.asarray(values, dtype=complex), key=lambda z: (round(z.real, 6), round(z.imag, 6)))


def spec(po_pct, ts_s):
    """zeta, wn from PO (%) and Ts with the 2 % rule (Eq. 11, minus sign restored)."""
    L = math.log(po_pct / 100)
    zeta = -L / math.sqrt(math.pi**2 + L**2)
    return zeta, 4 / (zeta * ts_s)


@pytest.fixture(scope="module")
def params():
    return load_parameters()


@pytest.fixture(scope="module")
def tables(params):
    return design_all(params)


@pytest.fixture(scope="module")
def doc(tables):
    return json.loads(render_gains(tables, fmt="json"))


# ----------------------------------------------------------------------------- JSON contract
def test_json_top_level_and_axes(doc):
    assert list(doc) == list(VARIANTS)
    for v in VARIANTS:
        assert list(doc[v]) == list(AXES)
        for a in AXES:
            missing = MIN_KEYS[v] - set(doc[v][a])
            assert not missing, (v, a, missing)


def test_json_shapes(doc):
    for a in AXES:
        p = doc["proportional"][a]
        assert len(p["K"]) == 2 and all(isinstance(k, float) for k in p["K"])
        assert len(p["poles"]) == 2 and all(len(pl) == 2 for pl in p["poles"])
        assert p["poles"][0][1] > 0 and p["poles"][1][1] == pytest.approx(-p["poles"][0][1])
        s = doc["istr"][a]
        assert len(s["A"]) == 3 and s["A"][0] == 1.0 and len(s["B"]) == 2
        assert len(s["Am"]) == 3 and len(s["R"]) == 2 and len(s["S"]) == 2 and len(s["T"]) == 2
        f = doc["mrac_fsf"][a]
        assert np.shape(f["Am"]) == (2, 2) and np.shape(f["Bm"]) == (2,)
        assert np.shape(f["P"]) == (2, 2) and np.shape(f["Gamma"]) == (3, 3)
        assert len(f["theta0"]) == 3 and len(f["theta_ideal"]) == 3
        assert len(doc["mrac_dr"][a]["gamma_d"]) == 2


def test_filtering(tables):
    d = json.loads(render_gains(tables, variant="istr", axis="yaw", fmt="json"))
    assert list(d) == ["istr"] and list(d["istr"]) == ["yaw"]
    d = json.loads(render_gains(tables, axis="roll", fmt="json"))
    assert list(d) == list(VARIANTS) and all(list(d[v]) == ["roll"] for v in VARIANTS)
    d = json.loads(render_gains(tables, variant="mrac_of", fmt="json"))
    assert list(d) == ["mrac_of"] and list(d["mrac_of"]) == list(AXES)
    with pytest.raises(ValueError, match=r"^variant:"):
        render_gains(tables, variant="pid")
    with pytest.raises(ValueError, match=r"^axis:"):
        render_gains(tables, axis="heave")
    with pytest.raises(ValueError, match=r"^fmt:"):
        render_gains(tables, fmt="xml")
    with pytest.raises(TypeError, match=r"^params:"):
        design_all({"plant": {}})


def test_text_and_latex(tables):
    text = render_gains(tables)
    for v in VARIANTS:
        assert text.count(f"{v}:") >= 1
    assert "2.5273" in text  # pitch K[0] at 5 significant digits
    assert "q^2 - 2 q + 1" in text
    one = render_gains(tables, variant="proportional", axis="yaw")
    assert "yaw" in one and "pitch" not in one.split("\n", 3)[3]
    latex = render_gains(tables, fmt="latex")
    assert latex.count(r"\begin{tabular}") == 5 and r"\begin{bmatrix}" in latex
    polys = render_polynomials(tables, axis="pitch")
    assert "R(q)   = q + 1" in polys and "R(s)   = s + 5.6" in polys
    assert "R(q)   = q + b1/b0" in polys
    assert "A_0(s) = s + 4" in render_polynomials(tables, variant="mrac_of")
    with pytest.raises(ValueError, match=r"^variant:"):
        render_polynomials(tables, variant="proportional")


def test_format_polynomial():
    assert format_polynomial((1.0, 1.0)) == "q + 1"
    assert format_polynomial((1.0, -2.0, 1.0), "s") == "s^2 - 2 s + 1"
    assert format_polynomial((0.0, 0.5)) == "0.5"
    assert format_polynomial((-1.0, 0.0, 0.25), latex=True) == "-q^{2} + 0.25"


# ----------------------------------------------------------------------------- proportional
def test_proportional_gains_match_place(tables, params):
    p = params.proportional
    zeta, wn = spec(p.po_pct, p.ts_s)
    poles = [complex(-zeta * wn, wn * math.sqrt(1 - zeta**2)),
             complex(-zeta * wn, -wn * math.sqrt(1 - zeta**2))]
    for i, a in enumerate(AXES):
        e = tables.proportional[a]
        I = p.design_inertia[i]
        A = np.array([[0.0, 1.0], [0.0, 0.0]])
        B = np.array([[0.0], [1.0 / I]])
        K_place = np.asarray(control.place(A, B, poles)).ravel()
        K_acker = np.asarray(control.acker(A, B, poles)).ravel()
        np.testing.assert_allclose(e.K, K_place, rtol=1e-9)
        np.testing.assert_allclose(e.K, K_acker, rtol=1e-9)
        assert e.zeta == pytest.approx(zeta, rel=1e-12) and e.wn == pytest.approx(wn, rel=1e-12)
        assert e.poles[0] == pytest.approx((poles[0].real, poles[0].imag), rel=1e-12)
        # design loop: poles as specified, unity DC gain (N)
        cl = e.closed_loop_tf(inertia=I)
        np.testing.assert_allclose(srt(cl.poles()), srt(poles),
                                   rtol=1e-9)
        assert float(np.real(cl.dcgain())) == pytest.approx(1.0, rel=1e-9)
        # scenario loop: the same gains on the mismatched plant (Section V-A)
        Ip = params.scenario("proportional").plant_inertia[i]
        eig = np.linalg.eigvals(A - np.array([[0.0], [1.0 / Ip]]) @ np.array([e.K]))
        got = np.array([complex(r, im) for r, im in e.plant_poles])
        np.testing.assert_allclose(srt(got), srt(eig), rtol=1e-9)
        np.testing.assert_allclose(srt(e.closed_loop_tf().poles()),
                                   srt(eig), rtol=1e-9)
        assert e.reference_tf().dcgain() == pytest.approx(1.0)
        assert np.allclose(e.plant_tf().poles(), 0.0)
    # the paper's printed gains (Eq. 14, 18) are right for PO 10 %, I = 0.0552 / 0.110
    assert tables.proportional["pitch"].K == pytest.approx((2.527, 0.442), abs=5e-4)
    assert tables.proportional["yaw"].K == pytest.approx((5.036, 0.88), abs=5e-4)


# ----------------------------------------------------------------------------- ISTR
def test_istr_plant_and_reference(tables, params):
    p = params.istr
    for i, a in enumerate(AXES):
        e = tables.istr[a]
        I = params.plant.inertia[i]
        Hd = control.sample_system(control.tf([1.0], [I, 0.0, 0.0]), p.h_s, method="zoh")
        num = np.asarray(Hd.num[0][0], dtype=float)
        den = np.asarray(Hd.den[0][0], dtype=float)
        num, den = num / den[0], den / den[0]
        np.testing.assert_allclose(e.A, den, atol=1e-12)
        np.testing.assert_allclose(e.B, np.trim_zeros(num, "f"), rtol=1e-9)
        assert e.B[0] == pytest.approx(0.125 / I)  # Eq. 21
        am1 = -2 * math.exp(-p.zeta * p.omega * p.h_s) * math.cos(p.omega * p.h_s * math.sqrt(1 - p.zeta**2))
        am2 = math.exp(-2 * p.zeta * p.omega * p.h_s)
        np.testing.assert_allclose(e.Am, [1.0, am1, am2], rtol=1e-12)
        assert e.bm0 == pytest.approx(1 + am1 + am2, rel=1e-12)
        np.testing.assert_allclose(e.Bm, [1 + am1 + am2, 0.0], atol=1e-15)
        np.testing.assert_allclose(e.theta_true, [den[1], den[2], num[-2], num[-1]], rtol=1e-9)
        # python-control objects
        assert e.plant_tf().dt == p.h_s
        np.testing.assert_allclose(e.plant_ss().poles(), [1.0, 1.0], atol=1e-6)
        np.testing.assert_allclose(np.sort(e.plant_tf().zeros().real), [-1.0], atol=1e-9)
        assert float(np.real(e.reference_tf().dcgain())) == pytest.approx(1.0)


def _diophantine_checks(e):
    A, B, R, S, T = (np.asarray(x) for x in (e.A, e.B, e.R, e.S, e.T))
    Ac = np.polyadd(np.polymul(A, R), np.polymul(B, S))
    expected = np.polymul(np.polymul(e.Bplus, e.A0), e.Am)
    np.testing.assert_allclose(Ac, expected, atol=1e-12)
    # closed loop B T / (A R + B S) equals Bm / Am: B T Am == Bm (A R + B S)
    lhs = np.polymul(np.polymul(B, T), e.Am)
    rhs = np.polymul(e.Bm, Ac)
    np.testing.assert_allclose(np.trim_zeros(lhs, "f"), np.trim_zeros(rhs, "f"), atol=1e-12)
    assert float(np.real(e.closed_loop_tf().dcgain())) == pytest.approx(1.0, rel=1e-9)
    assert (e.r1, e.s0, e.s1, e.t0, e.t1) == pytest.approx((R[1], S[0], S[1], T[0], T[1]))


def test_istr_cancel_design(tables):
    for a in AXES:
        e = tables.istr[a]
        assert e.design == "cancel"
        _diophantine_checks(e)
        assert e.R == (1.0, 1.0)  # R = q + b1/b0 = q + 1 at the nominal plant (Eq. 27)
        b0 = e.B[0]
        np.testing.assert_allclose(e.S, [(e.am1 - e.A[1]) / b0, (e.am2 - e.A[2]) / b0], rtol=1e-12)  # Eq. 26
        assert e.T == pytest.approx((e.bm0 / b0, 0.0))
        assert min(abs(e.closed_loop_tf().poles() + 1.0)) < 1e-6  # B+ = q + 1 is a closed-loop pole
        assert e.formulas["R"] == "q + b1/b0"


def test_istr_nocancel_design(params):
    p2 = parameters_from_dict({"istr": {"design": "nocancel", "observer_pole": 0.2}})
    t2 = design_all(p2)
    for a in AXES:
        e = t2.istr[a]
        assert e.design == "nocancel" and e.A0 == pytest.approx((1.0, -0.2))
        assert e.Bplus == (1.0,)
        _diophantine_checks(e)
        assert abs(np.roots(e.R)).max() < 1  # no controller pole on the unit circle
        beta = sum(e.Am) / sum(e.B)  # Bm = beta B with unity static gain
        np.testing.assert_allclose(e.Bm, beta * np.asarray(e.B), rtol=1e-12)


# ----------------------------------------------------------------------------- MRAC full state
def test_mrac_fsf(tables, params):
    m = params.mrac_fsf
    zeta, wn = spec(m.po_pct, m.ts_s)
    Am = np.array([[0.0, 1.0], [-wn**2, -2 * zeta * wn]])
    P = solve_continuous_lyapunov(Am.T, -np.array(m.q))
    for i, a in enumerate(AXES):
        e = tables.mrac_fsf[a]
        np.testing.assert_allclose(e.Am, Am, rtol=1e-12)
        np.testing.assert_allclose(e.Bm, [0.0, wn**2], rtol=1e-12)
        np.testing.assert_allclose(e.P, P, rtol=1e-10)
        np.testing.assert_allclose(e.Gamma, m.gamma[i] * np.eye(3))
        I, I0 = params.plant.inertia[i], m.initial_inertia[i]
        np.testing.assert_allclose(e.theta_ideal, I * np.array([wn**2, wn**2, 2 * zeta * wn]), rtol=1e-12)
        np.testing.assert_allclose(e.theta0, I0 * np.array([wn**2, wn**2, 2 * zeta * wn]), rtol=1e-12)
        ref = e.reference_tf()
        assert float(np.real(ref.dcgain())) == pytest.approx(1.0)
        np.testing.assert_allclose(srt(ref.poles()), srt(np.linalg.eigvals(Am)))
        cl = e.closed_loop_tf()  # ideal parameters: the closed loop is the reference model
        np.testing.assert_allclose(srt(cl.poles()), srt(np.linalg.eigvals(Am)), rtol=1e-9)
        assert float(np.real(cl.dcgain())) == pytest.approx(1.0, rel=1e-9)
        # initial parameters on the true plant: Ac = A - B L, B M with theta0
        Ac = np.array([[0.0, 1.0], [-e.theta0[1] / I, -e.theta0[2] / I]])
        np.testing.assert_allclose(srt(e.closed_loop_tf(theta=e.theta0).poles()),
                                   srt(np.linalg.eigvals(Ac)), rtol=1e-9)


# ----------------------------------------------------------------------------- MRAC output feedback
def test_mrac_of_eq50(tables, params):
    m = params.mrac_of
    zeta, wn = spec(m.po_pct, m.ts_s)
    for i, a in enumerate(AXES):
        e = tables.mrac_of[a]
        a0 = m.a0[i]
        for b0, theta, tag in ((1 / params.plant.inertia[i], e.theta_ideal, "nominal"),
                               (1 / m.initial_inertia[i], e.theta0, "initial")):
            r1 = 2 * zeta * wn + a0
            s0 = (2 * zeta * wn * a0 + wn**2) / b0
            s1 = a0 * wn**2 / b0
            t0 = wn**2 / b0
            t1 = a0 * wn**2 / b0
            np.testing.assert_allclose(theta, [r1 - a0, s0, s1, t0, t1], rtol=1e-12, err_msg=tag)
            if tag == "nominal":
                assert (e.r1, e.s0, e.s1, e.t0, e.t1) == pytest.approx((r1, s0, s1, t0, t1), rel=1e-12)
                assert e.r1_prime == pytest.approx(r1 - a0)
        assert e.b0 == pytest.approx(1 / params.plant.inertia[i])
        np.testing.assert_allclose(e.P, np.polymul([1, a0], [1, 2 * zeta * wn, wn**2]), rtol=1e-12)
        # A R + b0 S = A0 Am (Eq. 49)
        np.testing.assert_allclose(np.polyadd(np.polymul(e.A, e.R), e.b0 * np.asarray(e.S)), e.P, rtol=1e-12)
        cl = e.closed_loop_tf()
        assert float(np.real(cl.dcgain())) == pytest.approx(1.0, rel=1e-9)
        np.testing.assert_allclose(srt(cl.poles()),
                                   srt(np.roots(e.P)), rtol=1e-8)
        np.testing.assert_allclose(e.plant_tf().poles(), [0.0, 0.0], atol=1e-9)
        assert e.gamma1 == m.gamma1[i] and e.gamma2 == m.gamma2[i]


# ----------------------------------------------------------------------------- MRAC disturbance
def test_mrac_dr(tables, params):
    d = params.mrac_dr
    step = params.scenario("mrac_dr").disturbance
    h = 1 / params.simulation.rate_hz
    for i, a in enumerate(AXES):
        e = tables.mrac_dr[a]
        assert e.alpha == pytest.approx(math.exp(-2 * math.pi * d.cutoff_hz * h), rel=1e-12)
        assert e.gamma_d == d.gamma_d[i] and e.d0 == d.d0[i]
        assert e.disturbance_nm == (step.torque_nm if a == step.axis else 0.0)
        assert e.disturbance_axis == step.axis and e.disturbance_time_s == step.time_s
        assert e.law == "5*e_1 + 5*e_2"
        lp = e.lowpass_tf()
        assert lp.dt == h and float(np.real(lp.dcgain())) == pytest.approx(1.0)
        assert e.inputs["mrac_dr.cutoff_hz"] == d.cutoff_hz


def test_inputs_recorded(tables, params):
    e = tables.proportional["yaw"]
    assert e.inputs == {"proportional.design_inertia[2]": params.proportional.design_inertia[2],
                        "scenario.proportional.plant_inertia[2]":
                            params.scenario("proportional").plant_inertia[2],
                        "proportional.po_pct": params.proportional.po_pct,
                        "proportional.ts_s": params.proportional.ts_s}
    assert tables.istr["roll"].inputs["istr.theta0[1]"] == list(params.istr.theta0[1])
    assert isinstance(tables, DesignTables) and tables.source == "paper.toml"


def test_config_changes_propagate():
    t = design_all(parameters_from_dict({"plant": {"inertia": [0.1, 0.2, 0.4]},
                                         "mrac_of": {"wiring": "authors"}}))
    assert t.istr["roll"].B[0] == pytest.approx(0.125 / 0.2)
    assert t.mrac_fsf["yaw"].theta_ideal[0] == pytest.approx(0.4 * t.mrac_fsf["yaw"].bm0)
    assert t.mrac_of["pitch"].wiring == "authors"


def test_gains_imports_stay_light():
    code = textwrap.dedent("""
        import sys
        from design.gains import design_all, render_gains
        from design.parameters import load_parameters
        render_gains(design_all(load_parameters()), fmt="json")
        print(sorted(m for m in ("control", "matplotlib", "cvxpy", "casadi", "scipy") if m in sys.modules))
    """)
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True,
                         cwd=__file__.rsplit("/tests/", 1)[0])
    assert out.stdout.strip() == "[]"
