"""The scenario-level cross-checks of a parameter file, each on both sides of its boundary.

Each check of :func:`design.parameters._cross_checks` that relates a scenario to the rest of
the file (its duration against its controller's period, ``beside``, a design override's
cut-off against the Nyquist frequency, the plant step dividing the control period) and the
controller sections' own checks applied to their ``on_rig`` tables and to a scenario's
``design`` table: the exact message (key path, bound, value) just beyond the boundary, and no
problem at it.  The bounds are computed here from the shipped file, not copied.
"""

from __future__ import annotations

import copy
import math

import pytest

from design.parameters import ConfigError, load_parameters, parameters_from_dict

P = load_parameters()
DT = 1.0 / P.simulation.rate_hz                 # the full-state MRAC's control period
NYQ = P.simulation.rate_hz / 2.0


def _problems(data) -> list[str]:
    try:
        parameters_from_dict(data)
    except ConfigError as exc:
        return list(exc.problems)
    return []


def _fmt(v):
    from design.schema import fmt

    return fmt(v)


def test_scenario_duration_against_its_control_period():
    below = math.nextafter(DT, 0.0)
    assert _problems({"scenario": {"mrac_fsf": {"duration_s": below}}}) == [
        f"scenario.mrac_fsf.duration_s: must be >= one mrac_fsf control period {_fmt(DT)} s, "
        f"got {_fmt(below)}"]
    assert _problems({"scenario": {"mrac_fsf": {"duration_s": DT}}}) == []
    h = P.istr.h_s                                   # the STR's period is its own h_s
    assert _problems({"scenario": {"istr_linear": {"duration_s": 0.9 * h}}}) == [
        f"scenario.istr_linear.duration_s: must be >= one istr control period {_fmt(h)} s, "
        f"got {_fmt(0.9 * h)}"]
    assert _problems({"scenario": {"istr_linear": {"duration_s": h}}}) == []


def test_beside_names_another_scenario():
    others = [n for n in P.scenario_names if n != "mrac_fsf"]
    want = (f"scenario.mrac_fsf.beside: must be another scenario's id (one of "
            f"{', '.join(others)}), got ")
    assert _problems({"scenario": {"mrac_fsf": {"beside": "mrac_fsf"}}}) == [want + "'mrac_fsf'"]
    assert _problems({"scenario": {"mrac_fsf": {"beside": "nosuch"}}}) == [want + "'nosuch'"]
    assert _problems({"scenario": {"mrac_fsf": {"beside": "mrac_of"}}}) == []


def test_design_override_cutoff_below_nyquist():
    assert _problems({"scenario": {"mrac_dr": {"design": {"cutoff_hz": NYQ}}}}) == [
        f"scenario.mrac_dr.design.cutoff_hz: must be below the Nyquist frequency "
        f"simulation.rate_hz / 2 = {_fmt(NYQ)} Hz, got {_fmt(NYQ)}"]
    just = math.nextafter(NYQ, 0.0)
    assert _problems({"scenario": {"mrac_dr": {"design": {"cutoff_hz": just}}}}) == []


def test_plant_step_must_divide_the_control_period():
    # mrac_fsf's period is DT: DT / 3 divides it, 0.4 DT does not
    assert _problems({"scenario": {"mrac_fsf": {"plant_dt_s": DT / 4}}}) == []
    bad = 0.4 * DT
    assert _problems({"scenario": {"mrac_fsf": {"plant_dt_s": bad}}}) == [
        f"scenario.mrac_fsf.plant_dt_s: must divide the mrac_fsf control period {_fmt(DT)} s "
        f"into a whole number of steps, got {_fmt(bad)}"]
    # a step longer than the period (ratio below 1) is refused too
    assert _problems({"scenario": {"mrac_fsf": {"plant_dt_s": 2 * DT}}}) == [
        f"scenario.mrac_fsf.plant_dt_s: must divide the mrac_fsf control period {_fmt(DT)} s "
        f"into a whole number of steps, got {_fmt(2 * DT)}"]


@pytest.mark.parametrize("where, data", [
    ("mrac_fsf.on_rig", {"mrac_fsf": {"on_rig": {"inertia_min": [0.3, 0.01, 0.01],
                                                  "inertia_max": [0.3, 0.3, 1.0]}}}),
    ("scenario.mrac_fsf.design", {"scenario": {"mrac_fsf": {"design": {
        "inertia_min": [0.3, 0.01, 0.01], "inertia_max": [0.3, 0.3, 1.0]}}}}),
])
def test_section_checks_apply_to_on_rig_and_scenario_tables(where, data):
    got = _problems(data)
    assert got == [f"{where}.inertia_min[0]: must be < {where}.inertia_max[0] = 0.3 (pitch), "
                   f"got 0.3"], got
    ok = copy.deepcopy(data)
    table = ok["mrac_fsf"]["on_rig"] if "mrac_fsf" in ok else ok["scenario"]["mrac_fsf"]["design"]
    table["inertia_min"] = [math.nextafter(0.3, 0.0), 0.01, 0.01]
    assert _problems(ok) == []


def test_reference_period_spans_four_control_periods_of_the_longest():
    h = P.istr.h_s
    short = 4 * h * 0.99
    got = _problems({"reference": {"period_s": short}})
    assert any(line.startswith("reference.period_s: must be >= 4 control periods (4 x ")
               and line.endswith(f"= {_fmt(4 * h)} s), got {_fmt(short)}") for line in got), got
    assert not any(line.startswith("reference.period_s")
                   for line in _problems({"reference": {"period_s": 4 * h}}))


def test_the_longest_period_is_named_in_the_reference_message():
    # a scenario's design override of h_s makes it the longest period: its key path is named
    got = _problems({"scenario": {"istr_linear": {"design": {"h_s": 2.0}}},
                     "reference": {"period_s": 7.0}})
    assert got == ["reference.period_s: must be >= 4 control periods (4 x "
                   "scenario.istr_linear.design.h_s = 8 s), got 7"], got
    # the section's own h_s when no scenario overrides it
    h = P.istr.h_s
    got = _problems({"reference": {"period_s": 3.9 * h}})
    assert got == [f"reference.period_s: must be >= 4 control periods (4 x istr.h_s = "
                   f"{_fmt(4 * h)} s), got {_fmt(3.9 * h)}"], got


def test_montecarlo_ranges_and_the_sections_own_checks():
    got = _problems({"montecarlo": {"noise_std_deg": [0.2, 0.1]}})
    assert got == ["montecarlo.noise_std_deg: a range [low, high] whose low end does not exceed "
                   "its high end, got [0.2, 0.1]"], got
    assert _problems({"montecarlo": {"noise_std_deg": [0.1, 0.1]}}) == []
    got = _problems({"mrac_fsf": {"inertia_min": [0.3, 0.01, 0.01],
                                  "inertia_max": [0.3, 0.3, 1.0]}})
    # the section itself first, then the tables built on it (its on_rig table keeps the bound)
    assert got[0] == ("mrac_fsf.inertia_min[0]: must be < mrac_fsf.inertia_max[0] = 0.3 "
                      "(pitch), got 0.3"), got
    assert ("mrac_fsf.on_rig.inertia_min[0]: must be < mrac_fsf.on_rig.inertia_max[0] = 0.3 "
            "(pitch), got 0.3") in got
    got = _problems({"mrac_dr": {"cutoff_hz": NYQ}})
    assert got == [f"mrac_dr.cutoff_hz: must be below the Nyquist frequency simulation.rate_hz "
                   f"/ 2 = {_fmt(NYQ)} Hz, got {_fmt(NYQ)}"], got


def test_the_longest_period_wins_over_a_later_shorter_override():
    # istr_linear's override shortens its period; istr_nonlinear keeps istr.h_s, the longest
    h = P.istr.h_s
    got = _problems({"scenario": {"istr_linear": {"design": {"h_s": h / 2}}},
                     "reference": {"period_s": 3.9 * h}})
    assert got == [f"reference.period_s: must be >= 4 control periods (4 x istr.h_s = "
                   f"{_fmt(4 * h)} s), got {_fmt(3.9 * h)}"], got
