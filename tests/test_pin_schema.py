"""Pins every validated range of the parameter file at both of its bounds (issue 13, item 3).

The ranges are written down here (:data:`PINNED_RANGES`, as declared in ``design/parameters.py``,
``design/schema.py`` and ``design/designs/*.py`` when this test was written) and checked through
the public loader :func:`design.parameters.parameters_from_dict`, for every numeric key of the
shipped parameter file ``paper.toml`` and every element of its lists:

* at each bound, just below and just above it (the step being 1e-6 of the bound, 1e-9 at a zero
  bound, 1 for integers), the value is accepted exactly when it lies in the pinned range: a
  strict bound (``>`` / ``<``) rejects the bound itself, a non-strict one (``>=`` / ``<=``)
  accepts it;
* a rejection must be a range problem on the key's own line (``plant.inertia[0]: must be > 0,
  got -0.05``) or on the list it belongs to; an acceptance leaves no range problem for the key
  (cross-checks with the other keys are tested on their own, at their bounds);
* every numeric key rejects nan, +-inf and booleans; the symmetric positive-definite matrix is
  tested at ``a = 0`` and ``det = 0``.

The keys are enumerated from the data (``paper.toml``) and from the schema data structures
(``design.parameters._SCHEMA`` and ``SCENARIO_SCHEMA``, whose validators carry their bounds),
so a new key, or a range declared differently from the pinned one, fails
:func:`test_every_numeric_key_is_pinned` / :func:`test_declared_ranges_are_the_pinned_ones`
until it is pinned here.
"""

from __future__ import annotations

import copy
import math
import re
import tomllib
from dataclasses import dataclass

import pytest

from design import registry
from design import parameters as dp
from design.parameters import ConfigError, paper_parameters_path, parameters_from_dict


@dataclass(frozen=True)
class Range:
    """Declared range of a number: bounds ``gt`` (>), ``ge`` (>=), ``lt`` (<), ``le`` (<=)."""

    gt: float | None = None
    ge: float | None = None
    lt: float | None = None
    le: float | None = None
    integer: bool = False

    def bounds(self) -> dict:
        return {k: getattr(self, k) for k in ("gt", "ge", "lt", "le")
                if getattr(self, k) is not None}

    def contains(self, x) -> bool:
        return ((self.gt is None or x > self.gt) and (self.ge is None or x >= self.ge)
                and (self.lt is None or x < self.lt) and (self.le is None or x <= self.le))


def _positive(lo, hi):
    """``design.schema.positive(lo, hi)``: > 0, checked first, then in [lo, hi]."""
    return Range(gt=0, ge=lo, le=hi)


INERTIA = _positive(1e-6, 1e3)        # kg m^2
SETTLING = _positive(0.01, 1000.0)    # s
GAIN = Range(gt=0, le=1e12)      # adaptation and RLS gains
PO = Range(gt=0, lt=100)              # percent overshoot, open interval
#: A symmetric positive-definite 2 x 2 matrix, entries in [-1e6, 1e6] (``design.schema.spd2``).
SPD = ("symmetric positive definite 2 x 2", Range(ge=-1e6, le=1e6))

#: Controller sections with the robust-adaptation keys (sigma, nu, dead zone, projection).
_ROBUST_SECTIONS = tuple(n for n in registry.CONTROLLER_NAMES
                         if "sigma" in registry.design_module(n).SECTION)

#: Key pattern ([*] = every list index; scenario.* = every [scenario.<id>] table) -> range.
PINNED_RANGES: dict[str, Range | str] = {
    "plant.inertia[*]": INERTIA,
    "reference.amplitude_deg": Range(ge=-90, le=90),
    "reference.period_s": _positive(1e-3, 1e5),
    "simulation.duration_s": Range(gt=0, le=1e5),
    "simulation.rate_hz": _positive(1.0, 1e5),
    "simulation.initial_state_deg[*]": Range(ge=-1e4, le=1e4),
    "simulation.noise_std_deg": Range(ge=0, le=90),
    "simulation.seed": Range(ge=0, le=2**63 - 1, integer=True),
    "simulation.max_angle_deg": _positive(1e-6, 1e6),
    "simulation.max_torque_nm": Range(gt=0, le=1e8),
    "proportional.po_pct": PO,
    "proportional.ts_s": SETTLING,
    "proportional.design_inertia[*]": INERTIA,
    "istr.h_s": _positive(1e-4, 100.0),
    "istr.omega": _positive(1e-3, 1e4),
    "istr.zeta": Range(gt=0, lt=1),
    "istr.observer_pole": Range(gt=-1, lt=1),
    "istr.forgetting": Range(gt=0, le=1),
    "istr.p0": GAIN,
    "istr.theta0[*][*]": Range(ge=-1e6, le=1e6),
    "istr.trace_max": GAIN,
    "istr.trace_min": GAIN,
    "mrac_fsf.initial_inertia[*]": INERTIA,
    "mrac_fsf.po_pct": PO,
    "mrac_fsf.ts_s": SETTLING,
    "mrac_fsf.q[*][*]": SPD,
    "mrac_fsf.gamma[*]": GAIN,
    "mrac_of.initial_inertia[*]": INERTIA,
    "mrac_of.po_pct": PO,
    "mrac_of.ts_s": SETTLING,
    "mrac_of.a0[*]": _positive(1e-3, 1e4),
    "mrac_of.gamma1[*]": GAIN,
    "mrac_of.gamma2[*]": GAIN,
    "mrac_dr.cutoff_hz": _positive(1e-3, 5e4),
    "mrac_dr.d0[*]": Range(ge=-1e3, le=1e3),
    "mrac_dr.gamma_d[*][*]": GAIN,
    "mrac_cl.stack_size": Range(ge=3, le=64, integer=True),
    "mrac_cl.half_window": Range(ge=1, le=50, integer=True),
    "mrac_cl.record_period_s": _positive(1e-3, 10.0),
    "mrac_cl.kc[*]": GAIN,
    "mrac_cl.novelty": Range(ge=0, le=10),
    "mrac_cl.phi_floor": Range(ge=0, le=1e6),
    "mrac_cl.torque_limit[*]": GAIN,
    "mrac_cl.input_delay_s": Range(ge=0, le=10.0),
    # saturation protections (derive/saturation.py) and the rig's defaults ([<c>.on_rig])
    "istr.info_threshold": Range(ge=0, le=1e6),
    "istr.inertia_min[*]": INERTIA,
    "istr.inertia_max[*]": INERTIA,
    "mrac_dr.d_max_nm[*]": Range(ge=0, le=1e3),
    "mrac_dr.on_rig.gamma_d[*][*]": GAIN,
    "mrac_of.on_rig.gamma2[*]": GAIN,
    **{f"{sec}.on_rig.inertia_max[*]": INERTIA for sec in ("mrac_fsf", "mrac_of", "mrac_dr")},
    # robust adaptation (derive/robust_adaptation.py), the same keys in each controller
    # section that declares them (the MRAC sections, read from the registry)
    **{f"{sec}.{key}": rng for sec in _ROBUST_SECTIONS for key, rng in (
        ("sigma[*]", Range(ge=0, le=1e6)), ("nu[*]", Range(ge=0, le=1e6)),
        ("deadzone_deg[*]", Range(ge=0, le=90)), ("inertia_min[*]", INERTIA),
        ("inertia_max[*]", INERTIA))},
    "rig.kf_n_per_v": _positive(1e-4, 10.0),
    "rig.kt_nm_per_v": _positive(1e-6, 1.0),
    "rig.arm_m": _positive(1e-3, 10.0),
    "rig.v_min": Range(ge=-100, le=100),
    "rig.v_max": Range(gt=0, le=1000),
    "rig.v_bias": Range(ge=-100, le=100),
    "rig.delay_s": Range(ge=0, le=1.0),
    "rig.motor_lag_s": Range(ge=0, le=10.0),
    "rig.stiffness_nm_per_rad[*]": Range(ge=0, le=1e3),
    "rig.damping_nms_per_rad[*]": Range(ge=0, le=1e3),
    "rig.counts_per_rev": Range(ge=0, le=2**31, integer=True),
    "rig.rate_filter_hz": _positive(1e-2, 1e5),
    # the optional per-axis keys of issue 19 (absent from paper.toml: pinned by declaration)
    "rig.input_gain[*]": _positive(1e-6, 1e4),
    "rig.stiffness_per_inertia[*]": Range(ge=0, le=1e5),
    "rig.damping_per_inertia[*]": Range(ge=0, le=1e4),
    "rig.accel_bias[*]": Range(ge=-1e4, le=1e4),
    "rig.unit_gain_scale[*]": Range(gt=0.01, le=100.0),
    "rig.channels.v_operating": Range(ge=-100, le=100),
    "lqr.q[*]": Range(ge=0, le=1e9),
    "lqr.r": _positive(1e-9, 1e9),
    "lqr.design_inertia[*]": INERTIA,
    "robust.inertia_min[*]": INERTIA,
    "robust.inertia_max[*]": INERTIA,
    "robust.po_pct": PO,
    "robust.ts_s": SETTLING,
    "robust.max_wn": Range(ge=0, le=1e5),
    "robust.max_torque_nm[*]": Range(ge=0, le=1e4),
    "robust.step_deg": Range(ge=0, le=180),
    "montecarlo.inertia_rel_spread[*]": Range(ge=0, le=0.9),
    "montecarlo.disturbance_scale[*]": Range(ge=0, le=10),
    "montecarlo.disturbance_time_s[*]": Range(ge=0, le=1e5),
    "montecarlo.noise_std_deg[*]": Range(ge=0, le=90),
    "montecarlo.initial_estimate_rel_spread": Range(ge=0, le=0.9),
    "montecarlo.max_rms_error_deg": Range(ge=0, le=1e4),
    "montecarlo.runs_per_task": Range(ge=1, le=10000, integer=True),
    "scenario.*.plant_inertia[*]": INERTIA,
    "scenario.*.plant_dt_s": _positive(1e-5, 100.0),
    "scenario.*.disturbance.torque_nm": Range(ge=-1e3, le=1e3),
    "scenario.*.disturbance.time_s": Range(ge=0, le=1e5),
    "scenario.*.disturbance.fraction_of_authority": Range(ge=0, le=100),
    "scenario.*.noise_std_deg": Range(ge=0, le=90),
    "scenario.*.duration_s": Range(gt=0, le=1e5),
    "scenario.*.figures[*]": Range(ge=0, le=999, integer=True),
    "scenario.*.design.torque_limit[*]": GAIN,
    "scenario.*.design.input_delay_s": Range(ge=0, le=10.0),
    "scenario.*.design.half_window": Range(ge=1, le=50, integer=True),
    "scenario.*.design.record_period_s": _positive(1e-3, 10.0),
}


def _pattern(path: str) -> str:
    path = re.sub(r"\[\d+\]", "[*]", path)
    return re.sub(r"^scenario\.[^.\[]+\.", "scenario.*.", path)


def _paper_data() -> dict:
    with open(paper_parameters_path(), "rb") as fh:
        return tomllib.load(fh)


PAPER = _paper_data()


def _numeric_leaves(node, path=""):
    """``(path, value)`` of every number of the parameter data (list elements one by one)."""
    if isinstance(node, dict):
        for k, v in node.items():
            yield from _numeric_leaves(v, f"{path}.{k}" if path else k)
    elif isinstance(node, list):
        for i, v in enumerate(node):
            yield from _numeric_leaves(v, f"{path}[{i}]")
    elif isinstance(node, (int, float)) and not isinstance(node, bool):
        yield path, node


LEAVES = dict(_numeric_leaves(PAPER))


def _tokens(path: str):
    out = []
    for part in path.split("."):
        name, *idx = re.split(r"\[", part)
        out.append(name)
        out.extend(int(i.rstrip("]")) for i in idx)
    return out


def _with(path: str, value) -> dict:
    """The paper's parameter data with the key ``path`` (``istr.theta0[1][2]``) set to ``value``."""
    data = copy.deepcopy(PAPER)
    node, toks = data, _tokens(path)
    for t in toks[:-1]:
        node = node[t]
    node[toks[-1]] = value
    return data


#: A range problem of a key (``must be > 0, got -1``, ``must be in (0, 100), got 120``,
#: ``must be finite``, ``expected a number``), as opposed to a cross-check between keys.
RANGE_MESSAGE = re.compile(r": (must be (>=|<=|>|<) \S+, got |must be in \(|must be finite|"
                           r"expected )")


def _owners(path: str):
    """The key and the lists it is an element of (a list may report for its elements)."""
    out = [path]
    while re.search(r"\[\d+\]$", out[-1]):
        out.append(re.sub(r"\[\d+\]$", "", out[-1]))
    return out


def _problems(path: str, value, *, ranges_only=True) -> list[str]:
    """Problem lines of the key ``path`` when it is set to ``value`` (all else paper values).

    Lines of the key, of the lists it belongs to and of its own elements.  ``ranges_only``:
    only range problems (:data:`RANGE_MESSAGE`), not the cross-checks that a value at the edge
    of its range may trip with the paper's other values.
    """
    try:
        parameters_from_dict(_with(path, value), source="test", overlay=False)
    except ConfigError as exc:
        owners = tuple(f"{o}:" for o in _owners(path)) + (f"{path}[",)
        return [p for p in exc.problems if p.startswith(owners)
                and (not ranges_only or RANGE_MESSAGE.search(p))]
    return []


def _bound_cases(r: Range):
    """``(label, value, accepted)`` at, just below and just above every bound of ``r``."""
    cases = []
    for name, b in r.bounds().items():
        step = 1 if r.integer else (abs(b) * 1e-6 if b else 1e-9)
        for label, x in (("at", b), ("just below", b - step), ("just above", b + step)):
            cases.append((f"{label} {name} {b!r}", x, r.contains(x)))
    return cases


def _ranged_leaves():
    out = []
    for path in LEAVES:
        r = PINNED_RANGES.get(_pattern(path))
        if isinstance(r, Range):
            out.append((path, r))
    return out


RANGED = _ranged_leaves()


def test_every_numeric_key_is_pinned():
    """Every number of the parameter file has a pinned range."""
    missing = sorted({_pattern(p) for p in LEAVES} - set(PINNED_RANGES))
    assert not missing, f"numeric keys without a pinned range (add them to PINNED_RANGES): " \
                        f"{missing}"
    assert len(RANGED) >= 50, len(RANGED)
    # every bound has a value inside the range next to it (no empty or inverted range)
    for pattern, r in PINNED_RANGES.items():
        if isinstance(r, Range):
            assert any(ok for _, _, ok in _bound_cases(r)), pattern


@pytest.mark.parametrize("path, rng", RANGED, ids=[p for p, _ in RANGED])
def test_range_bounds(path, rng):
    bad = []
    for label, value, accepted in _bound_cases(rng):
        got = _problems(path, value)
        if accepted and got:
            bad.append(f"{path} = {value!r} ({label}): rejected, expected accepted: {got}")
        if not accepted and not got:
            bad.append(f"{path} = {value!r} ({label}): accepted, expected rejected (declared "
                       f"range {rng.bounds()})")
    assert not bad, "\n".join(bad)


NUMERIC = sorted(LEAVES)


@pytest.mark.parametrize("path", NUMERIC)
def test_non_numbers_and_non_finite_values_are_rejected(path):
    """nan and +-inf are not finite (not merely out of range), a boolean is not a number."""
    r = PINNED_RANGES[_pattern(path)]
    integer = isinstance(r, Range) and r.integer
    bad = []
    for v in (math.nan, math.inf, -math.inf, True):
        want = "expected" if integer or v is True else "must be finite"
        got = _problems(path, v)
        if not any(want in line for line in got):
            bad.append(f"{path} = {v!r}: {got or 'accepted'}, expected a line with {want!r}")
    assert not bad, "\n".join(bad)


# --------------------------------------------------------------------------------------------
# cross-checks between keys (ranges that depend on another key)
# --------------------------------------------------------------------------------------------

H = PAPER["istr"]["h_s"]                         # 0.5 s: the longest control period
DT = 1.0 / PAPER["simulation"]["rate_hz"]        # 0.5 ms
NYQUIST = PAPER["simulation"]["rate_hz"] / 2     # 1000 Hz
PLANT_DT = sorted(p for p in LEAVES if _pattern(p) == "scenario.*.plant_dt_s"
                  and PAPER["scenario"][p.split(".")[1]]["controller"] == "istr")

CROSS = [
    # key, value, accepted, what
    ("simulation.duration_s", DT, True, "duration = one control period"),
    ("simulation.duration_s", DT * (1 - 1e-6), False, "duration below one control period"),
    ("reference.period_s", 4 * H, True, "period = 4 x istr.h_s"),
    ("reference.period_s", 4 * H * (1 - 1e-6), False, "period below 4 x istr.h_s"),
    ("mrac_dr.cutoff_hz", NYQUIST * (1 - 1e-6), True, "low-pass below the Nyquist frequency"),
    ("mrac_dr.cutoff_hz", NYQUIST, False, "low-pass at the Nyquist frequency"),
    ("mrac_fsf.inertia_min[0]", PAPER["mrac_fsf"]["inertia_max"][0] * (1 - 1e-6), True,
     "inertia_min below inertia_max"),
    ("mrac_fsf.inertia_min[0]", PAPER["mrac_fsf"]["inertia_max"][0], False,
     "inertia_min = inertia_max"),
    ("istr.trace_min", PAPER["istr"]["trace_max"], False, "trace_min = trace_max"),
    ("istr.trace_min", PAPER["istr"]["trace_max"] * (1 - 1e-6), True, "trace_min < trace_max"),
    ("mrac_dr.inertia_min[2]", PAPER["mrac_dr"]["inertia_max"][2] * (1 + 1e-6), False,
     "inertia_min above inertia_max"),
] + [c for p in PLANT_DT for c in (
    (p, H / 4, True, "plant step dividing h into 4"),
    (p, H, True, "plant step = h"),
    (p, H / 4 * (1 + 1e-6), False, "plant step not dividing h"),
    (p, 2 * H, False, "plant step longer than h"),
)]


@pytest.mark.parametrize("path, value, accepted, what", CROSS,
                         ids=[f"{c[0]}:{c[3]}" for c in CROSS])
def test_cross_check_bounds(path, value, accepted, what):
    assert PLANT_DT, "no STR scenario with a plant step in paper.toml"
    got = _problems(path, value, ranges_only=False)
    if accepted:
        assert not got, f"{path} = {value!r} ({what}): rejected, expected accepted: {got}"
    else:
        assert got, f"{path} = {value!r} ({what}): accepted, expected rejected"


SPD_KEYS = sorted({re.sub(r"(\[\d+\])+$", "", p) for p in NUMERIC
                   if PINNED_RANGES.get(_pattern(p)) == SPD})

#: (matrix, accepted): a > 0 and det > 0 (both strict), symmetric, entries <= 1e6 (entries
#: >= -1e6 cannot be reached on a positive-definite matrix with entries <= 1e6).
SPD_CASES = [
    ([[1.0, 0.0], [0.0, 1.0]], True),
    ([[1e-9, 0.0], [0.0, 1.0]], True),                 # a just inside
    ([[0.0, 0.0], [0.0, 1.0]], False),                 # a at its bound
    ([[-1e-9, 0.0], [0.0, 1.0]], False),               # a just outside
    ([[1.0, 0.0], [0.0, 1e-9]], True),                 # det just inside
    ([[1.0, 0.0], [0.0, 0.0]], False),                 # det at its bound: singular
    ([[1.0, 0.0], [0.0, -1e-9]], False),               # det just outside
    ([[1.0, 1.0], [1.0, 1.0 + 1e-9]], True),           # det 1e-9 with off-diagonal terms
    ([[1.0, 1.0], [1.0, 1.0]], False),                 # singular with off-diagonal terms
    ([[1.0, 1.0], [1.0, 1.0 - 1e-9]], False),
    ([[-1.0, 0.0], [0.0, -1.0]], False),               # det > 0 but negative definite
    ([[1.0, 0.1], [0.0, 1.0]], False),                 # not symmetric
    ([[1.0, 0.1], [0.1 + 1e-12, 1.0]], False),
    ([[1e6, 0.0], [0.0, 1.0]], True),                  # entries at their bound 1e6
    ([[1.0, 0.0], [0.0, 1e6]], True),
    ([[1e6 * (1 + 1e-6), 0.0], [0.0, 1.0]], False),    # and just above it
    ([[1.0, 0.0], [0.0, 1e6 * (1 + 1e-6)]], False),
]


@pytest.mark.parametrize("key", SPD_KEYS)
def test_positive_definite_matrix_bounds(key):
    bad = []
    for mat, accepted in SPD_CASES:
        got = _problems(key, mat, ranges_only=False)
        if accepted and got:
            bad.append(f"{key} = {mat}: rejected, expected accepted: {got}")
        if not accepted and not got:
            bad.append(f"{key} = {mat}: accepted, expected rejected (must be symmetric "
                       "positive definite)")
    assert not bad, "\n".join(bad)


def test_a_matrix_key_is_found():
    assert "mrac_fsf.q" in SPD_KEYS, SPD_KEYS


# --------------------------------------------------------------------------------------------
# the schema data structure: declared ranges = pinned ranges
# --------------------------------------------------------------------------------------------

def _describe(fn):
    """``('vector', item) | ('real', bounds) | ('integer', bounds) | ('spd2',) | ('other',)``,
    from the attributes the validators of ``design.schema`` carry (``kind``, ``bounds``,
    ``item``); ``('unknown',)`` for a validator without them."""
    kind = getattr(fn, "kind", None)
    if kind == "vector":
        return ("vector", fn.item)
    if kind in ("real", "integer"):
        return (kind, dict(fn.bounds))
    if kind == "spd2":
        entry = getattr(fn, "entry", None)
        return ("spd2", None if entry is None else Range(**entry.bounds))
    return ("other",) if kind is not None else ("unknown",)


def _declared(schema, path=""):
    for key, rule in schema.items():
        where = f"{path}.{key}" if path else key
        if isinstance(rule, dict):
            yield from _declared(rule, where)
        else:
            yield from _declared_validator(rule, where)


def _declared_validator(fn, path):
    d = _describe(fn)
    if d[0] == "vector":
        yield from _declared_validator(d[1], path + "[*]")
    elif d[0] == "spd2":
        yield path + "[*][*]", (SPD[0], d[1])
    elif d[0] in ("real", "integer"):
        yield path, Range(**d[1], integer=d[0] == "integer")
    else:
        yield path, None


def test_declared_ranges_are_the_pinned_ones():
    schema = getattr(dp, "_SCHEMA", None)
    if not isinstance(schema, dict):
        pytest.skip("design.parameters has no schema data structure (_SCHEMA)")
    declared = dict(_declared(schema))
    scenario = {k: v[0] for k, v in getattr(dp, "SCENARIO_SCHEMA", {}).items()
                if v[0] is not None}   # (validator, required); None: checked by the loader
    declared.update({f"scenario.*.{p}": r for p, r in _declared(scenario)})
    numeric = {_pattern(p) for p in LEAVES}
    bad = []
    for pattern, rng in sorted(declared.items()):
        if rng is None:
            if pattern in numeric:
                bad.append(f"{pattern}: numeric key whose range cannot be read from its "
                           "validator")
            continue
        pinned = PINNED_RANGES.get(pattern)
        if pinned is None:
            bad.append(f"{pattern}: declared {rng}, not pinned in PINNED_RANGES")
        elif pinned != rng:
            bad.append(f"{pattern}: declared {rng}, pinned {pinned}")
    assert declared, "no validator found in the schema"
    assert not bad, "declared ranges differ from the pinned ones:\n" + "\n".join(bad)
