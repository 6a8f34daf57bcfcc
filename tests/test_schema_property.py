"""Property-based test (Hypothesis) over the parameter schema: bad input is a ConfigError.

Whatever value any key of any section (walked from the schema, so a new key is covered the
day it is added) or of a scenario table takes, :func:`design.parameters.parameters_from_dict`
either returns a parameter set or raises :class:`~design.parameters.ConfigError` whose every
problem is one line naming a key path; no other exception escapes.  Through the command line
(``hover-design gains --set KEY=VALUE``) the answer is exit 0, or exit 2 with one line per
problem, never a traceback.  The seeded fuzz of ``tests/test_fuzz_cli.py`` mutates whole
files; this test lets Hypothesis search (and shrink) single- and multi-key values.
"""

from __future__ import annotations

import contextlib
import io
import math

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from design import parameters as dp
from design.parameters import ConfigError, ParameterSet, parameters_from_dict


def _keys(schema, prefix=()):
    for key, val in schema.items():
        if isinstance(val, dict):
            yield from _keys(val, prefix + (key,))
        else:
            yield prefix + (key,)


KEYS = sorted(_keys(dp._SCHEMA))
SCENARIO_KEYS = sorted(k for k in dp.SCENARIO_SCHEMA if k not in ("design", "figures"))
SCENARIOS = ("mrac_fsf", "istr_linear", "lqr")

_scalars = st.one_of(
    st.integers(min_value=-(2 ** 70), max_value=2 ** 70),
    st.floats(allow_nan=True, allow_infinity=True),
    st.booleans(),
    st.text(max_size=12),
    st.sampled_from([0, -0.0, 1e-300, 1e300, -1, 0.5, 2, 3, "none", "rig", "pitch"]),
)
VALUES = st.recursive(_scalars, lambda inner: st.one_of(
    st.lists(inner, max_size=7), st.dictionaries(st.text(max_size=6), inner, max_size=3)),
    max_leaves=10)


def _nest(path, value):
    out = value
    for key in reversed(path):
        out = {key: out}
    return out


def _merge(a, b):
    out = dict(a)
    for k, v in b.items():
        out[k] = _merge(out[k], v) if isinstance(out.get(k), dict) and isinstance(v, dict) else v
    return out


def _check(data):
    try:
        got = parameters_from_dict(data)
    except ConfigError as e:
        assert e.problems, "a ConfigError names at least one problem"
        for line in e.problems:
            assert "\n" not in line and line.strip() and ":" in line, line
        return None
    assert isinstance(got, ParameterSet)
    return got


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(st.tuples(st.sampled_from(KEYS), VALUES), min_size=1, max_size=4))
def test_any_section_values_load_or_fail_cleanly(items):
    data: dict = {}
    for path, value in items:
        data = _merge(data, _nest(path, value))
    _check(data)


@settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.sampled_from(SCENARIOS), st.sampled_from(SCENARIO_KEYS), VALUES)
def test_any_scenario_value_loads_or_fails_cleanly(scenario, key, value):
    _check({"scenario": {scenario: {key: value}}})


def _toml_value(value) -> str | None:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        return "nan" if math.isnan(value) else ("inf" if value > 0 else "-inf") \
            if math.isinf(value) else repr(value)
    if isinstance(value, str):
        return '"' + value.replace("\\", "\\\\").replace('"', '\\"') + '"'
    return None


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.sampled_from(KEYS), _scalars)
def test_gains_set_answers_exit_0_or_one_line_per_problem(path, value):
    from sim.commands.hover_design import main

    text = _toml_value(value)
    if text is None or "\n" in text or "\x00" in text:
        return
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            code = main(["gains", "--variant", "proportional", "--set",
                         f"{'.'.join(path)}={text}"])
        except SystemExit as e:          # argparse
            code = e.code
    lines = err.getvalue().splitlines()
    assert code in (0, 2), (code, err.getvalue())
    assert "Traceback" not in err.getvalue()
    if code == 2:
        assert lines and all(line.startswith("hover-design") for line in lines), lines
