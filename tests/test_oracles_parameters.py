"""Each boundary of each parameter check on both sides: the validators of design.schema (at
their bounds and one float step beyond, computed with math.nextafter) and the cross-checks of
design.parameters between keys (a voltage bound equal to the bias, equal inertia bounds, a
duration of exactly one control period, a cutoff at the Nyquist frequency, ...).

Oracles: the stated rule of each check (``>``, ``>=``, ``<``, ``<=``) applied by the test to
the value, and the loader's one-line problems naming the key.
"""

from __future__ import annotations

import math

import pytest

from design import schema as sc
from design.parameters import ConfigError, load_parameters

PARAMS = load_parameters()


def _problems(check, value):
    out = []
    got = check("k", value, out)
    return got, out


def _up(x):
    return math.nextafter(x, math.inf)


def _down(x):
    return math.nextafter(x, -math.inf)


@pytest.mark.parametrize("kw", [dict(gt=0.5), dict(ge=0.5), dict(lt=0.5), dict(le=0.5),
                                dict(gt=-2.0, lt=3.0), dict(ge=0.0, le=0.0)])
def test_real_bounds_on_both_sides(kw):
    check = sc.real(**kw)
    assert check.bounds == kw and check.kind == "real"
    rules = {"gt": lambda v, b: v > b, "ge": lambda v, b: v >= b,
             "lt": lambda v, b: v < b, "le": lambda v, b: v <= b}
    for b in kw.values():
        for v in (b, _up(b), _down(b)):
            ok = all(rules[k](v, bb) for k, bb in kw.items())
            got, probs = _problems(check, v)
            assert (got == v and not probs) if ok else (got is None and len(probs) == 1), (kw, v)
    for op, sym in (("gt", ">"), ("ge", ">="), ("lt", "<"), ("le", "<=")):
        if op in kw and len(kw) == 1:
            bad = kw[op] + (-1.0 if op in ("gt", "ge") else 1.0)
            assert _problems(check, bad)[1] == [f"k: must be {sym} 0.5, got {sc.fmt(bad)}"]


def test_open_interval_and_positive():
    check = sc.real(open_interval=(0, 100))
    assert check.bounds == {"gt": 0, "lt": 100}
    for v, ok in ((0.0, False), (_up(0.0), True), (100.0, False), (_down(100.0), True)):
        got, probs = _problems(check, v)
        assert (got == v) if ok else (probs == [f"k: must be in (0, 100), got {sc.fmt(v)}"])
    pos = sc.positive(1e-3, 10.0)
    assert pos.bounds == {"gt": 0, "ge": 1e-3, "le": 10.0}
    assert _problems(pos, -1.0)[1] == ["k: must be > 0, got -1"]
    assert _problems(pos, 1e-3)[0] == 1e-3 and _problems(pos, _down(1e-3))[0] is None
    assert _problems(pos, 10.0)[0] == 10.0 and _problems(pos, _up(10.0))[0] is None


def test_real_rejects_what_is_not_a_finite_number():
    check = sc.real()
    for bad, msg in ((True, "expected a number"), ("1", "expected a number"),
                     (math.inf, "must be finite"), (math.nan, "must be finite"),
                     (10 ** 400, "must be finite")):
        got, probs = _problems(check, bad)
        assert got is None and len(probs) == 1 and msg in probs[0]
    assert _problems(check, 3)[0] == 3.0 and isinstance(_problems(check, 3)[0], float)


def test_integer_bounds_on_both_sides():
    check = sc.integer(ge=2, le=5)
    assert check.bounds == {"ge": 2, "le": 5}
    for v, ok in ((1, False), (2, True), (5, True), (6, False)):
        got, probs = _problems(check, v)
        assert (got == v and not probs) if ok else (got is None and len(probs) == 1)
    assert _problems(check, 1)[1] == ["k: must be >= 2, got 1"]
    assert _problems(check, 6)[1] == ["k: must be <= 5, got 6"]
    for bad in (True, 2.0, "3"):
        assert "expected an integer" in _problems(check, bad)[1][0]
    assert sc.integer().bounds == {}


def test_vector_choice_text_boolean():
    vec = sc.vector(3, sc.real(ge=0))
    assert _problems(vec, [0, 1, 2])[0] == (0.0, 1.0, 2.0)
    assert _problems(vec, [0, 1])[1] == ["k: expected 3 values, got 2"]
    assert _problems(vec, [0, 1, 2, 3])[1] == ["k: expected 3 values, got 4"]
    assert _problems(vec, (0, 1, 2))[1] == ["k: expected a list of 3 values, got tuple"]
    got, probs = _problems(vec, [0, -1, -2])
    assert got is None and probs == ["k[1]: must be >= 0, got -1", "k[2]: must be >= 0, got -2"]
    ch = sc.choice("a", "b")
    assert _problems(ch, "b")[0] == "b" and ch.options == ("a", "b")
    assert _problems(ch, "c")[1] == ["k: must be one of 'a', 'b', got 'c'"]
    txt = sc.text(max_length=3)
    assert _problems(txt, "abc")[0] == "abc"
    assert _problems(txt, "abcd")[1] == ["k: at most 3 characters, got 4"]
    assert _problems(txt, 3)[1] == ["k: expected a string, got int"]
    assert _problems(sc.boolean, False)[0] is False and _problems(sc.boolean, 0)[0] is None
    assert _problems(sc.axis_name, "yaw")[0] == "yaw" and _problems(sc.axis_name, "x")[0] is None


def test_spd2_on_both_sides_of_symmetry_and_definiteness():
    assert _problems(sc.spd2, [[2.0, 1.0], [1.0, 1.0]])[0] == ((2.0, 1.0), (1.0, 1.0))
    # det = 0 is rejected, det just above 0 accepted
    assert _problems(sc.spd2, [[1.0, 1.0], [1.0, 1.0]])[0] is None
    assert _problems(sc.spd2, [[1.0, 1.0], [1.0, _up(1.0)]])[0] is not None
    assert "positive definite" in _problems(sc.spd2, [[0.0, 0.0], [0.0, 1.0]])[1][0]
    assert "positive definite" in _problems(sc.spd2, [[-1.0, 0.0], [0.0, -1.0]])[1][0]
    assert "symmetric" in _problems(sc.spd2, [[2.0, 1.0], [_up(1.0), 2.0]])[1][0]
    assert _problems(sc.spd2, [[1e6, 0.0], [0.0, 1e6]])[0] is not None
    assert "must be <= 1000000" in _problems(sc.spd2, [[_up(1e6), 0.0], [0.0, 1.0]])[1][0]


def test_fmt_writes_numbers_as_a_user_would():
    assert sc.fmt(10.0) == "10" and sc.fmt(-3.0) == "-3" and sc.fmt(0.5) == "0.5"
    assert sc.fmt(1e15) == "1000000000000000.0" and sc.fmt(5) == "5"
    assert sc.fmt(1e14) == "100000000000000"


# ----------------------------------------------------------------------------- cross-checks
def _load(*items):
    return load_parameters(overrides=list(items))


def _rejects(key, *items):
    with pytest.raises(ConfigError) as err:
        _load(*items)
    assert any(p.startswith(key + ":") for p in err.value.problems), err.value.problems
    return err.value.problems


@pytest.mark.parametrize("bias", [0.0, 24.0, 12.0])
def test_voltage_bias_equal_to_a_bound_is_accepted(bias):
    p = _load("rig.v_min=0.0", "rig.v_max=24.0", f"rig.v_bias={bias}")
    assert p.rig.v_bias == bias


def test_voltage_bias_outside_the_bounds_and_empty_box_are_rejected():
    _rejects("rig.v_bias", "rig.v_min=0.0", "rig.v_max=24.0", f"rig.v_bias={_up(24.0)!r}")
    _rejects("rig.v_bias", "rig.v_min=1.0", "rig.v_max=24.0", f"rig.v_bias={_down(1.0)!r}")
    probs = _rejects("rig.v_max", "rig.v_min=5.0", "rig.v_max=5.0", "rig.v_bias=5.0")
    assert probs == ["rig.v_max: must be > rig.v_min = 5, got 5"]
    _load("rig.v_min=5.0", f"rig.v_max={_up(5.0)!r}", "rig.v_bias=5.0")
    msg = _rejects("rig.v_bias", "rig.v_min=1.0", "rig.v_max=24.0", "rig.v_bias=30.0")
    assert msg == ["rig.v_bias: must lie in [rig.v_min, rig.v_max] = [1, 24], got 30"]


def test_robust_inertia_interval_may_be_a_point_not_reversed():
    p = _load("robust.inertia_min=[0.05, 0.05, 0.1]", "robust.inertia_max=[0.05, 0.05, 0.1]")
    assert p.robust.inertia_min == p.robust.inertia_max
    probs = _rejects("robust.inertia_min[2]", "robust.inertia_min=[0.05, 0.05, 0.1]",
                     "robust.inertia_max=[0.05, 0.05, 0.0999]")
    assert probs == ["robust.inertia_min[2]: must be <= robust.inertia_max[2] = 0.0999 (yaw), "
                     "got 0.1"]


@pytest.mark.parametrize("key", ["disturbance_scale", "disturbance_time_s", "noise_std_deg"])
def test_montecarlo_ranges_low_equal_high_accepted_reversed_rejected(key):
    assert getattr(_load(f"montecarlo.{key}=[2.0, 2.0]").montecarlo, key) == (2.0, 2.0)
    probs = _rejects(f"montecarlo.{key}", f"montecarlo.{key}=[2.0, {_down(2.0)!r}]")
    assert "low end does not exceed its high end" in probs[0]


def test_duration_of_exactly_one_control_period_is_accepted():
    p = _load("simulation.rate_hz=1000.0", "simulation.duration_s=0.001",
              "reference.period_s=10.0")
    assert p.simulation.duration_s == 0.001
    _rejects("simulation.duration_s", "simulation.rate_hz=1000.0",
             "simulation.duration_s=0.00099", "reference.period_s=10.0")


def test_filter_cutoff_must_be_below_nyquist():
    nyq = PARAMS.simulation.rate_hz / 2
    _load(f"mrac_dr.cutoff_hz={_down(nyq)!r}")
    probs = _rejects("mrac_dr.cutoff_hz", f"mrac_dr.cutoff_hz={nyq!r}")
    assert any(f"Nyquist frequency simulation.rate_hz / 2 = {sc.fmt(nyq)} Hz" in p for p in probs)


def test_reference_period_of_four_control_periods_is_accepted():
    """The floor is 4 x the longest control period (the STR's h_s in the paper file)."""
    h = PARAMS.istr.h_s
    assert h > 1.0 / PARAMS.simulation.rate_hz
    assert _load(f"reference.period_s={4 * h!r}").reference.period_s == 4 * h
    probs = _rejects("reference.period_s", f"reference.period_s={_down(4 * h)!r}")
    assert probs[0].startswith(f"reference.period_s: must be >= 4 control periods (4 x istr.h_s"
                               f" = {sc.fmt(4 * h)} s)")
    # a shorter STR period: 4 of it is the floor
    p = _load("istr.h_s=0.001", "reference.period_s=0.004")
    assert p.reference.period_s == 0.004
    _rejects("reference.period_s", "istr.h_s=0.001", f"reference.period_s={_down(0.004)!r}")


def test_plant_step_must_divide_the_control_period():
    # the STR scenarios step their plant at 1 ms: h_s = 2 ms divides, 1.5 ms does not
    assert _load("istr.h_s=0.002", "reference.period_s=10.0").istr.h_s == 0.002
    probs = _rejects("scenario.istr_linear.plant_dt_s", "istr.h_s=0.0015",
                     "reference.period_s=10.0")
    assert "must divide the istr control period 0.0015 s into a whole number of steps, got 0.001" \
        in probs[0]


def test_optional_scalar_or_vector_and_sign_on_both_sides():
    base = sc.real(ge=0.5, le=2.0)
    opt = sc.optional(base)
    assert opt.optional is True and opt.kind == "real" and opt.bounds == base.bounds
    assert _problems(opt, 0.5)[0] == 0.5 and _problems(opt, _down(0.5))[0] is None
    assert sc.is_optional(opt) and not sc.is_optional(base)
    assert sc.is_optional({"a": opt, "b": sc.optional(sc.boolean)})
    assert not sc.is_optional({"a": opt, "b": sc.boolean})
    vec_opt = sc.optional(sc.vector(3, base))
    assert vec_opt.length == 3 and vec_opt.item is not None and vec_opt.kind == "vector"
    assert sc.optional(sc.choice("a", "b")).options == ("a", "b")
    assert sc.optional(sc.spd2).entry is sc.spd2.entry
    sv = sc.scalar_or_vector(3, base)
    assert sv.per_axis == 3 and sv.kind == "real" and sv.bounds == base.bounds
    assert sc.optional(sv).per_axis == 3
    assert _problems(sv, 2.0)[0] == 2.0 and _problems(sv, 1)[0] == 1.0
    assert _problems(sv, _up(2.0))[1] == [f"k: must be <= 2, got {_up(2.0)!r}"]
    assert _problems(sv, [0.5, 1.0, 2.0])[0] == (0.5, 1.0, 2.0)
    assert _problems(sv, [0.5, 1.0])[1] == ["k: expected 3 values, got 2"]
    assert _problems(sv, [0.5, 1.0, 3.0])[1] == ["k[2]: must be <= 2, got 3"]
    for bad in (True, "1", None):
        assert _problems(sv, bad)[1] == [f"k: expected a number or a list of 3 numbers [pitch, "
                                         f"roll, yaw], got {type(bad).__name__} {bad!r}"]
    for v, ok in ((1, 1), (-1, -1), (1.0, 1), (-1.0, -1)):
        got = _problems(sc.sign, v)[0]
        assert got == ok and isinstance(got, int)
    for bad in (0, 2, -2, 0.5, True, "1"):
        assert _problems(sc.sign, bad)[1] == [f"k: must be 1 or -1, got {bad!r}"]
    assert sc.sign.kind == "sign" and sc.sign.options == (1, -1)
