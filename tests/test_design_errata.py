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

from design.errata import (
    ERRATUM_IDS,
    INTERPRETATION_IDS,
    PRINTED,
    STATED,
    Erratum,
    Interpretation,
    compute_errata,
    compute_interpretations,
    render_errata,
)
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


def find(errata, where, id_="any"):
    hits = [e for e in errata if e.where == where and (id_ == "any" or e.id == id_)]
    assert len(hits) == 1, (where, id_, [(e.id, e.where) for e in errata])
    return hits[0]


#: The stable ids (the report, README and docstrings cite them): never renumber.
STABLE_IDS = ("E1", "E2a", "E2b", "E2c", "E3", "E4", "E5", "E6", "E7", "E8a", "E8b", "E8c",
              "E9", "E10", "E11", "E12", "C1", "C2", "C3", "C4", "C5", "C6", "C7", "C8", "C9",
              "C10")


def test_structure(errata):
    assert all(isinstance(e, Erratum) for e in errata)
    assert tuple(e.id for e in errata) == ERRATUM_IDS == STABLE_IDS
    for e in errata:
        assert e.kind == ("erratum" if e.id.startswith("E") else "check")
        assert e.title and e.choice
        if e.kind == "check":
            assert e.agrees is True, e.id  # a check that fails is a new discrepancy
    for e in errata:
        json.dumps(e.to_dict())
        assert e.summary and e.where
        assert isinstance(e.agrees, bool)
        assert e.reproduced_by is None or set(e.reproduced_by) == {"assumption", "value"}
    for key, entry in PRINTED.items():
        assert set(entry) == {"where", "value"}, key


def test_render(errata, params):
    choices = compute_interpretations(params)
    doc = json.loads(render_errata(errata + choices, fmt="json"))
    assert len(doc) == len(errata) + len(choices)
    assert set(doc[0]) == {"id", "kind", "title", "where", "summary", "printed", "derived",
                           "reproduced_by", "agrees", "choice"}
    assert set(doc[-1]) == {"id", "kind", "title", "where", "paper", "open", "chosen",
                            "alternatives", "keys"}
    assert [d["id"] for d in doc] == list(ERRATUM_IDS + INTERPRETATION_IDS)
    assert {d["kind"] for d in doc} == {"erratum", "check", "interpretation"}
    text = render_errata(errata + choices)
    assert text.count("DISAGREES") == sum(not e.agrees for e in errata)
    assert "E1 " in text and "reproduced by:" in text and "I9 " in text
    with pytest.raises(ValueError, match=r"^fmt:"):
        render_errata(errata, fmt="xml")
    with pytest.raises(TypeError, match=r"^params:"):
        compute_errata({})
    with pytest.raises(TypeError, match=r"^params:"):
        compute_interpretations({})
    with pytest.raises(TypeError, match=r"^errata:"):
        render_errata([{"id": "E1"}])


def test_interpretations(params):
    choices = compute_interpretations(params)
    assert all(isinstance(i, Interpretation) for i in choices)
    assert tuple(i.id for i in choices) == INTERPRETATION_IDS == tuple(f"I{k}" for k in range(1, 10))
    for i in choices:
        assert i.kind == "interpretation" and i.title and i.paper and i.open and i.chosen
        assert i.alternatives
        json.dumps(i.to_dict())
        for key in i.keys:  # every key named exists in the parameter set and is quoted
            section, name = key.split(".")
            assert hasattr(getattr(params, section), name), key
            assert key in i.chosen or key in i.alternatives, (i.id, key)
    by_id = {i.id: i for i in choices}
    assert "istr.design = 'cancel'" in by_id["I4"].chosen
    assert "mrac_fsf.psi = 'estimate'" in by_id["I5"].chosen
    assert "mrac_of.wiring = 'paper'" in by_id["I6"].chosen
    assert "mrac_dr.form = 'vector'" in by_id["I7"].chosen
    assert "1 N m on the pitch torque at t = 30 s" in by_id["I7"].chosen
    assert "[0.0235, 0.0494, 0.6121]" in by_id["I2"].chosen
    for key, entry in STATED.items():
        assert set(entry) == {"where", "value"}, key
    # The chosen side follows the parameter set.
    other = parameters_from_dict({"istr": {"design": "nocancel"}, "mrac_of": {"wiring": "authors"}})
    by_id = {i.id: i for i in compute_interpretations(other)}
    assert "istr.design = 'nocancel'" in by_id["I4"].chosen
    assert "mrac_of.wiring = 'authors'" in by_id["I6"].chosen


def test_markdown_explains_every_item(errata, params):
    choices = compute_interpretations(params)
    md = render_errata(errata + choices, fmt="markdown")
    assert md.startswith("# Errata and interpretation choices\n")
    headings = [line for line in md.splitlines() if line.startswith("### ")]
    assert [h.split()[1] for h in headings] == list(ERRATUM_IDS + INTERPRETATION_IDS)
    sections = md.split("\n### ")[1:]
    for section, item in zip(sections, errata + choices):
        if isinstance(item, Erratum):
            for label in ("**The paper prints:**", "**What follows:**", "**What we chose:**"):
                assert label in section, (item.id, label)
            assert ("**What reproduces the printed value:**" in section) == (
                item.reproduced_by is not None), item.id
        else:
            for label in ("**The paper says:**", "**What it leaves open:**",
                          "**What we chose:**", "**Alternatives:**"):
                assert label in section, (item.id, label)


def test_ids_cited_in_the_project_exist():
    """Every erratum/interpretation id the project's text cites is one `errata` shows."""
    import re
    from pathlib import Path

    root = Path(__file__).resolve().parent.parent
    known = set(ERRATUM_IDS) | set(INTERPRETATION_IDS) | {
        i[:-1] for i in ERRATUM_IDS if i[-1].isalpha()}  # "E2" cites E2a-E2c
    files = [root / "README.md", *sorted((root / "docs").glob("*.md")),
             *sorted((root / "sim" / "output" / "report").glob("*.py")),
             root / "sim" / "engine" / "signals.py",
             *sorted((root / "derive").glob("*.py")), *sorted((root / "design").glob("*.py")),
             *sorted((root / "generated").glob("*.py"))]
    unknown = {}
    for path in files:
        text = path.read_text(encoding="utf-8")
        for m in re.finditer(r"(?<![\w.])([EIC][1-9]\d?[a-c]?)(?!\w)", text):
            if m.group(1) == "C99":      # the C standard of the emitted code, not a check id
                continue
            if m.group(1) not in known:
                unknown.setdefault(m.group(1), path.name)
    assert not unknown, unknown
    # The reproduction page lists every discrepancy and every interpretation choice.
    page = (root / "docs" / "reproduction.md").read_text(encoding="utf-8")
    for id_ in {i.rstrip("abc") for i in ERRATUM_IDS if i.startswith("E")} | set(INTERPRETATION_IDS):
        assert re.search(rf"^\| {id_}\b", page, flags=re.M), id_


def test_e1_overshoot_sign(errata):
    e = find(errata, "Eq. 11", "E1")
    zeta, _ = spec(20, 1)
    assert e.derived["zeta"] == pytest.approx(zeta, rel=1e-5)
    printed_formula = math.exp(zeta * math.pi / math.sqrt(1 - zeta**2))
    assert e.derived["po_printed_formula"] == pytest.approx(printed_formula, rel=1e-5)
    assert printed_formula == pytest.approx(5.0)  # 1 / 0.2: above 1, impossible
    assert e.derived["po"] == pytest.approx(0.2, rel=1e-6)
    assert e.agrees is False


def test_e2_poles_agree(errata):
    e = find(errata, "Eq. 12", "E2a")
    zeta, wn = spec(20, 1)
    assert e.derived == pytest.approx([-zeta * wn, wn * math.sqrt(1 - zeta**2)], rel=1e-7)
    assert e.derived[1] == pytest.approx(4 * math.pi / math.log(5), rel=1e-7)
    assert e.agrees is True


def test_e3_pitch_roll_gains(errata):
    e = find(errata, "Eq. 14", "E2b")
    zeta, wn = spec(20, 1)
    oracle = [0.0552 * wn**2, 0.0552 * 2 * zeta * wn]
    assert e.derived == pytest.approx(oracle, rel=1e-5)
    assert e.derived == pytest.approx([4.2484, 0.4416], abs=1e-4)
    z10, w10 = spec(10, 1)
    assert e.reproduced_by["value"] == pytest.approx([0.0552 * w10**2, 0.0552 * 2 * z10 * w10], rel=1e-5)
    assert e.printed == [2.527, 0.442] and e.agrees is False
    assert "(reproduces)" in e.summary


def test_e4_yaw_gains(errata):
    e = find(errata, "Eq. 18", "E2c")
    zeta, wn = spec(20, 1)
    assert e.derived == pytest.approx([0.1104 * wn**2, 0.1104 * 2 * zeta * wn], rel=1e-5)
    z10, w10 = spec(10, 1)
    assert e.reproduced_by["value"] == pytest.approx([0.110 * w10**2, 0.110 * 2 * z10 * w10], rel=1e-5)
    assert round(e.reproduced_by["value"][0], 3) == 5.036
    assert f"{0.1104 * w10**2:.4g}" in e.summary  # Table I's inertia would not reproduce 5.036
    assert e.agrees is False


def test_e5_plant_inertias(errata, params):
    e = find(errata, "Section V-A", "E3")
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
    e = find(errata, "Eq. 25", "E4")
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
    e = find(errata, "Eq. 27 (step 8)", "E5")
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

    e = find(errata, "Eq. 61", "E6")
    a1, a2, y1, y2 = sp.symbols("a1 a2 y1 y2")
    assert sp.simplify(sp.sympify(e.derived["printed_residual"]) - (-2 * a1 * y1 - 2 * a2 * y2)) == 0
    assert sp.sympify(e.derived["printed_residual_nominal"]) == 4 * y1 - 2 * y2  # a1 = -2, a2 = 1
    assert e.derived["corrected_residual"] == "0" and e.agrees is False


def test_e9_rls_updates(errata, params):
    e = find(errata, "Section V-B, Fig. 15", "E7")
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
    assert find(errata, "Eq. 30", "E8a").agrees is False
    e37 = find(errata, "Eq. 37", "E8b")
    assert e37.derived["with_u_c_residual"] == ["0", "0"] and e37.derived["printed_residual"][1] != "0"
    assert e37.agrees is False
    e39 = find(errata, "Eq. 39", "E8c")
    assert e39.agrees is True and e39.derived["unknown"] == ["I"]
    assert find(errata, "Eq. 33", "E11").agrees is False
    assert find(errata, "Eq. 62", "E12").agrees is False


def test_e13_authors_wiring(errata, params):
    e = find(errata, "Eq. 53-54", "E9")
    _, wn = spec(20, 5)
    assert e.derived["regressor_gain"] == pytest.approx(wn**2, rel=1e-5)
    assert e.derived["inverse_b0_hat_limit"] == pytest.approx([I * wn**2 for I in params.plant.inertia], rel=1e-5)
    assert e.agrees is False


def test_e14_gamma_d(errata, params):
    e = find(errata, "Eq. 58, Table IV", "E10")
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
    e = find(compute_errata(parameters_from_dict({"proportional": {"po_pct": 15.0}})), "Eq. 14", "E2b")
    z, w = spec(15, 1)
    assert e.reproduced_by["value"] == pytest.approx([0.0552 * w**2, 0.0552 * 2 * z * w], rel=1e-5)
    assert "(does not reproduce)" in e.summary


def test_the_table_is_data_and_every_row_names_a_live_computation():
    """errata.toml holds claims and names of computations, never a result; every name
    resolves, and the computed fields are what the erratum shows."""
    import importlib
    from importlib import resources

    from design.errata import table

    assert len({r.id for r in table.ERRATA}) == len(table.ERRATA)
    for row in table.ERRATA:
        assert row.claim in table.PRINTED or (row.claim == "" and row.where), row.id
        module, _, name = row.computation.rpartition(".")
        fn = getattr(importlib.import_module(f"design.errata.compute_{module}"), name)
        assert callable(fn), row.id
        assert bool(row.choice) != bool(row.choice_function), row.id
    raw = (resources.files("design.errata") / table.TABLE_FILE).read_text()
    for stored in ("agrees", "derived", "summary", "reproduced_by"):
        assert f"\n{stored} =" not in raw, f"the table stores a result field {stored!r}"


def test_a_new_erratum_is_a_row_plus_a_function(monkeypatch, params):
    """A row added to the table (here with a new computation) is computed and rendered."""
    import sys
    import types

    from design import errata as er
    from design.errata import table

    mod = types.ModuleType("design.errata.compute_extra")

    def ts_sum(params, *, key):          # new arithmetic: Table I's inertias summed
        total = sum(params.plant.inertia)
        printed = sum(table.PRINTED[key]["value"])
        return dict(summary=f"sum {total:.4g}", printed=printed, derived=total,
                    reproduced_by=None, agrees=abs(total - printed) < 1e-3)

    mod.ts_sum = ts_sum
    monkeypatch.setitem(sys.modules, "design.errata.compute_extra", mod)
    row = table.ErratumRow(id="E99", kind="erratum", title="test row", claim="table_I",
                           computation="extra.ts_sum", arguments={"key": "table_I"},
                           choice="plant.inertia = {p.plant.inertia[2]}")
    monkeypatch.setattr(er, "ERRATA", er.ERRATA + (row,))
    er._compute_errata.cache_clear()
    try:
        got = {e.id: e for e in er.compute_errata(params)}["E99"]
    finally:
        er._compute_errata.cache_clear()
    assert got.where == "Table I" and got.derived == pytest.approx(sum(params.plant.inertia))
    assert got.choice == f"plant.inertia = {params.plant.inertia[2]}"
    assert got.agrees == (abs(sum(params.plant.inertia) - 0.2208) < 1e-3)
