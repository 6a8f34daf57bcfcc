"""Parameter-set loader: the shipped file, overlays, and one message per kind of mistake."""

import math
import subprocess
import sys

import pytest

from design.parameters import (
    ConfigError,
    load_parameters,
    paper_parameters_path,
    parameters_from_dict,
)


def test_paper_set_matches_tables():
    p = load_parameters()
    # Table I
    assert p.plant.inertia == (0.0552, 0.0552, 0.1104)
    # Table II / III initial inertia guesses and rates
    assert p.mrac_fsf.initial_inertia == (0.04, 0.04, 0.8)
    assert p.mrac_fsf.gamma == (5.0, 5.0, 10.0)
    assert p.mrac_of.a0 == (4.0, 4.0, 1.0)
    assert p.mrac_of.gamma1 == p.mrac_of.gamma2 == (10.0, 10.0, 10.0)
    assert p.simulation.rate_hz == 2000.0
    # Table IV
    assert p.mrac_dr.cutoff_hz == 45.0
    assert p.mrac_dr.gamma_d == ((5.0, 5.0),) * 3
    dist = p.scenario("mrac_dr").disturbance
    assert dist.torque_nm == 1.0 and dist.time_s == 30.0
    assert p.source == "paper.toml"


def test_loader_imports_no_sympy_or_numpy():
    code = (
        "import sys; from design.parameters import load_parameters; load_parameters();"
        "print('sympy' in sys.modules, 'numpy' in sys.modules)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.split() == ["False", "False"]


def test_overlay_keeps_other_values(tmp_path):
    f = tmp_path / "mine.toml"
    f.write_text("[plant]\ninertia = [0.06, 0.06, 0.12]\n[proportional]\npo_pct = 20.0\n")
    p = load_parameters(f)
    assert p.plant.inertia == (0.06, 0.06, 0.12)
    assert p.proportional.po_pct == 20.0
    assert p.proportional.ts_s == load_parameters().proportional.ts_s
    assert p.source == str(f)


def test_copy_of_shipped_file_loads_identically(tmp_path):
    f = tmp_path / "copy.toml"
    f.write_text(paper_parameters_path().read_text())
    a, b = load_parameters(f), load_parameters()
    assert a.to_dict() == b.to_dict()


BAD = [
    ({"plant": {"inertia": [-0.05, 0.05, 0.1]}}, "plant.inertia[0]: must be > 0, got -0.05"),
    ({"proportional": {"po_pcnt": 10}}, "proportional.po_pcnt: unknown key (did you mean 'po_pct'?)"),
    ({"proportional": {"po_pct": 120}}, "proportional.po_pct: must be in (0, 100), got 120"),
    ({"proportional": {"po_pct": 0}}, "proportional.po_pct: must be in (0, 100), got 0"),
    ({"mrac_fsf": {"gamma": [5, 5, -1]}}, "mrac_fsf.gamma[2]: must be > 0, got -1"),
    ({"mrac_fsf": {"gamma": [5, 5]}}, "mrac_fsf.gamma: expected 3 values, got 2"),
    ({"mrac_fsf": {"gamma": "five"}}, "mrac_fsf.gamma: expected a list of 3 values, got str"),
    ({"mrac_fsf": {"q": [[1, 2], [0, 1]]}}, "mrac_fsf.q: must be symmetric"),
    ({"mrac_fsf": {"q": [[1, 2], [2, 1]]}}, "mrac_fsf.q: must be positive definite"),
    ({"mrac_fsf": {"psi": "true"}}, "mrac_fsf.psi: must be one of 'estimate', 'absorbed', got 'true'"),
    ({"istr": {"forgetting": 1.5}}, "istr.forgetting: must be <= 1, got 1.5"),
    ({"istr": {"forgetting": 0}}, "istr.forgetting: must be > 0, got 0"),
    ({"istr": {"h_s": -0.5}}, "istr.h_s: must be > 0, got -0.5"),
    ({"istr": {"zeta": 1.2}}, "istr.zeta: must be in (0, 1), got 1.2"),
    ({"istr": {"theta0": [[1, 2, 3, 4]] * 2}}, "istr.theta0: expected 3 values, got 2"),
    ({"istr": {"p0": True}}, "istr.p0: expected a number, got bool True"),
    ({"reference": {"start_high": 1}}, "reference.start_high: expected true or false, got 1"),
    ({"scenario": {"mrac_dr": {"disturbance": {"axis": "pich"}}}},
     "scenario.mrac_dr.disturbance.axis: must be one of"),
    ({"mrac_dr": {"gamma_d": [[5, 5], [5, 5], [5, 0]]}}, "mrac_dr.gamma_d[2][1]: must be > 0, got 0"),
    ({"simulation": {"seed": 1.5}}, "simulation.seed: expected an integer"),
    ({"scenario": {"istr_linear": {"plant_dt_s": 0.3}}},
     "scenario.istr_linear.plant_dt_s: must divide the istr control period 0.5 s"),
    ({"mrac_of": {"wiring": "simulink"}}, "mrac_of.wiring: must be one of 'paper', 'authors'"),
    ({"typo_section": {}}, "typo_section: unknown key"),
    ({"plant": 3}, "plant: expected a table, got int"),
]


@pytest.mark.parametrize("data, message", BAD, ids=[m.split(":")[0] for _, m in BAD])
def test_each_mistake_has_its_message(data, message):
    with pytest.raises(ConfigError) as info:
        parameters_from_dict(data)
    assert isinstance(info.value, ValueError)
    assert any(line.startswith(message) for line in info.value.problems), info.value.problems


def test_all_problems_reported_at_once():
    data = {
        "plant": {"inertia": [-0.05, 0.05, 0.1]},
        "proportional": {"po_pcnt": 10, "po_pct": 120},
    }
    with pytest.raises(ConfigError) as info:
        parameters_from_dict(data)
    assert len(info.value.problems) == 3


def test_not_overlay_requires_every_key():
    with pytest.raises(ConfigError) as info:
        parameters_from_dict({"plant": {"inertia": [1, 1, 1]}}, overlay=False)
    assert "reference: missing" in info.value.problems


def test_file_errors(tmp_path):
    with pytest.raises(ConfigError, match="config: file not found"):
        load_parameters(tmp_path / "nope.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text("[plant\ninertia = 1")
    with pytest.raises(ConfigError, match="config: not valid TOML"):
        load_parameters(bad)
    with pytest.raises(TypeError, match="path"):
        load_parameters(42)


def test_values_are_finite_floats():
    p = load_parameters()
    for v in p.plant.inertia + p.mrac_fsf.initial_inertia:
        assert isinstance(v, float) and math.isfinite(v)


def test_overrides_apply_and_validate(tmp_path):
    from design.parameters import parse_overrides

    assert parse_overrides(["istr.design=nocancel", "plant.inertia=[0.06, 0.06, 0.12]",
                            "reference.start_high=false"]) == {
        "istr": {"design": "nocancel"},
        "plant": {"inertia": [0.06, 0.06, 0.12]},
        "reference": {"start_high": False},
    }
    p = load_parameters(overrides=["istr.design=nocancel", "mrac_fsf.gamma=[1, 2, 3]"])
    assert p.istr.design == "nocancel" and p.mrac_fsf.gamma == (1.0, 2.0, 3.0)
    assert p.source == "paper.toml --set istr.design=nocancel --set mrac_fsf.gamma=[1, 2, 3]"
    f = tmp_path / "mine.toml"
    f.write_text("[istr]\nh_s = 0.25\n")
    q = load_parameters(f, overrides=["istr.omega=2"])
    assert (q.istr.h_s, q.istr.omega) == (0.25, 2.0)
    with pytest.raises(ConfigError) as info:
        load_parameters(overrides=["istr.desgn=cancel", "plant.inertia=[-1, 1, 1]"])
    assert sorted(info.value.problems) == [
        "istr.desgn: unknown key (did you mean 'design'?)",
        "plant.inertia[0]: must be > 0, got -1",
    ]
    with pytest.raises(ConfigError, match="expected KEY=VALUE"):
        load_parameters(overrides=["nonsense"])


def test_cli_set_option(capsys):
    from design.cli import main

    assert main(["gains", "--variant", "istr", "--axis", "pitch", "--format", "json",
                 "--set", "istr.design=nocancel"]) == 0
    import json

    doc = json.loads(capsys.readouterr().out)
    assert doc["source"] == "paper.toml --set istr.design=nocancel"
    entry = doc["designs"]["istr"]["pitch"]
    assert entry["design"] == "nocancel"
    assert main(["gains", "--tables", "--variant", "istr", "--axis", "pitch", "--format", "json",
                 "--set", "istr.design=nocancel"]) == 0
    entry = json.loads(capsys.readouterr().out)["istr"]["pitch"]
    assert entry["design"] == "nocancel"
    assert main(["gains", "--set", "proportional.po_pct=120"]) == 2
    assert "proportional.po_pct: must be in (0, 100), got 120" in capsys.readouterr().err


# --------------------------------------------------------------------------- ranges (issue 8)
EXTREME = [
    ({"proportional": {"ts_s": 1e-300}}, "proportional.ts_s: must be >= 0.01, got 1e-300"),
    ({"proportional": {"ts_s": 1e300}}, "proportional.ts_s: must be <= 1000, got 1e+300"),
    ({"proportional": {"design_inertia": [1e20, 0.05, 0.1]}},
     "proportional.design_inertia[0]: must be <= 1000, got 1e+20"),
    ({"scenario": {"proportional": {"plant_inertia": [1e-12, 0.05, 0.1]}}},
     "scenario.proportional.plant_inertia[0]: must be >= 1e-06, got 1e-12"),
    ({"istr": {"h_s": 1e300}}, "istr.h_s: must be <= 100, got 1e+300"),
    ({"istr": {"h_s": 1e-300}}, "istr.h_s: must be >= 0.0001, got 1e-300"),
    ({"mrac_fsf": {"ts_s": 1e300}}, "mrac_fsf.ts_s: must be <= 1000, got 1e+300"),
    ({"mrac_fsf": {"gamma": [5, 5, 1e13]}}, "mrac_fsf.gamma[2]: must be <= 1000000000000, got 10000000000000"),
    ({"mrac_fsf": {"q": [[1e300, 0], [0, 1]]}}, "mrac_fsf.q[0][0]: must be <= 1000000, got 1e+300"),
    ({"simulation": {"rate_hz": 1e300}}, "simulation.rate_hz: must be <= 100000, got 1e+300"),
    ({"simulation": {"rate_hz": 0.5}}, "simulation.rate_hz: must be >= 1, got 0.5"),
    ({"simulation": {"duration_s": 1e9}}, "simulation.duration_s: must be <= 100000, got 1000000000"),
    ({"reference": {"amplitude_deg": 100}}, "reference.amplitude_deg: must be <= 90, got 100"),
    ({"reference": {"amplitude_deg": -100}}, "reference.amplitude_deg: must be >= -90, got -100"),
    ({"mrac_dr": {"cutoff_hz": 1500}},
     "mrac_dr.cutoff_hz: must be below the Nyquist frequency simulation.rate_hz / 2 = 1000 Hz"),
    ({"scenario": {"mrac_dr": {"design": {"cutoff_hz": 1000}}}},
     "scenario.mrac_dr.design.cutoff_hz: must be below the Nyquist frequency"),
    ({"reference": {"period_s": 0.001}},
     "reference.period_s: must be >= 4 control periods (4 x istr.h_s = 2 s), got 0.001"),
]


@pytest.mark.parametrize("data, message", EXTREME, ids=[m.split(":")[0] for _, m in EXTREME])
def test_extreme_values_are_refused_naming_the_key(data, message):
    with pytest.raises(ConfigError) as info:
        parameters_from_dict(data)
    assert any(line.startswith(message) for line in info.value.problems), info.value.problems


def _real_leaves(schema, path=""):
    for key, rule in schema.items():
        where = f"{path}.{key}" if path else key
        if isinstance(rule, dict):
            yield from _real_leaves(rule, where)
            continue
        while getattr(rule, "kind", None) == "vector":
            rule = rule.item
        if getattr(rule, "kind", None) == "spd2":
            rule = rule.entry
        if getattr(rule, "kind", None) == "real":
            yield where, rule


def test_every_number_has_a_finite_range():
    from design.parameters import _DISTURBANCE, _SCHEMA, SCENARIO_SCHEMA

    leaves = list(_real_leaves(_SCHEMA)) + list(_real_leaves(_DISTURBANCE, "disturbance"))
    leaves += [(k, r) for k, (r, _) in SCENARIO_SCHEMA.items() if getattr(r, "kind", "") == "real"]
    assert len(leaves) > 30
    for where, rule in leaves:
        b = rule.bounds
        assert {"gt", "ge"} & b.keys() and {"lt", "le"} & b.keys(), (where, b)
        lo, hi = max(b.get("gt", -math.inf), b.get("ge", -math.inf)), min(
            b.get("lt", math.inf), b.get("le", math.inf))
        assert -1e12 <= lo < hi <= 1e12, (where, b)
        # the bounds are the validator's: the ends are accepted (closed) or refused (open)
        for end, closed in ((lo, "ge" in b and b["ge"] == lo), (hi, "le" in b and b["le"] == hi)):
            problems = []
            got = rule(where, end, problems)
            assert (got is not None) == closed, (where, end, problems)
