"""Seeded fuzz of the parameter-file handling of both CLIs (hardening).

``hover-design gains --config F`` and ``hover-sim run mrac_fsf --config F`` must answer every
parameter file, and every ``--set`` override, with either exit 0 (the file is valid) or exit 2
and one short line per problem on stderr, each starting with the program's prefix and naming a
key or the file: never a traceback, never an internal error (exit 1). ``hover-sim`` may also
exit 3 (documented: a simulation diverged), with one line naming the scenario.

The files are mutations of the shipped ``design/params/paper.toml``, drawn from
``numpy.random.default_rng([SEED, index])`` so that each case depends only on its seed and
index: the test id shows both (``seed=20240611-case=17/300``), a failure message also what the
case did (``...-key-mrac_fsf.q+1``), and ``_case(20240611, 17, scope="all")`` rebuilds it
(``scope="mrac_fsf"`` for the simulator's cases):

* ``key``: one to four keys set to a wrong type (string, bool, list, table, date, a list of the
  wrong length, nested lists), an extreme number (0, -0.0, negative, 1e-300, 1e300, inf, nan,
  integers beyond 64 bits), just outside or just inside a bound, or a value the schema accepts
  but that is physically extreme; delivered in the file, by ``--set`` or both (the ``--set``
  winning). The keys are walked from the schema (``design.parameters._SCHEMA`` and
  ``SCENARIO_SCHEMA``, every controller's keys also as a scenario's ``design`` override), and
  the first cases visit every key once (:func:`test_the_cases_cover_every_schema_key`);
* ``extreme``: every key of one section or scenario at once at an accepted, extreme value;
* ``doc``: unknown keys and sections, sections or scenarios that are not tables, new scenarios
  without ``controller``, bad scenario ids, bad ``design`` / ``disturbance`` tables;
* ``text``: broken TOML syntax (truncation, inserted or deleted characters, duplicate lines and
  headers), deep nesting, a byte-order mark, non-UTF-8 bytes, NUL, an empty file;
* ``set``: malformed or conflicting ``--set`` items.

The default runs are :data:`N_DESIGN` design-CLI and :data:`N_SIM` simulator cases (the
simulator's keys restricted to the sections its ``mrac_fsf`` run reads and that scenario's
table); ``-m slow`` adds
:data:`N_SLOW` more of each. :data:`REGRESSIONS` replays files that once failed.
"""

from __future__ import annotations

import contextlib
import copy
import datetime as _dt
import io
import json
import math
import re
import tomllib
from dataclasses import dataclass

import numpy as np
import pytest

from sim.commands import hover_design as dcli
from design import parameters as dp
from design.parameters import ConfigError, load_parameters, paper_parameters_path
from sim.commands import hover_sim as scli

#: Seed of every case (shown in the test ids).
SEED = 20240611
#: Cases of the default runs (design CLI, simulator CLI) and of the slow run (each).
N_DESIGN, N_SIM, N_SLOW = 300, 100, 500

PAPER_TEXT = paper_parameters_path().read_text(encoding="utf-8")
PAPER = tomllib.loads(PAPER_TEXT)


# ------------------------------------------------------------------------------ schema walk
@dataclass(frozen=True)
class Leaf:
    """One key of the schema: its path in the file and its validator (None: ``figures``)."""

    path: tuple[str, ...]
    rule: object

    @property
    def name(self) -> str:
        return ".".join(self.path)


def _walk(prefix: tuple, schema: dict, out: list) -> None:
    for key, rule in schema.items():
        if isinstance(rule, dict):
            _walk(prefix + (key,), rule, out)
        else:
            out.append(Leaf(prefix + (key,), rule))


def schema_leaves(scope: str = "all") -> tuple[Leaf, ...]:
    """Every key of the schema, walked from it.

    ``scope="all"``: every section key; every scenario key (on ``[scenario.mrac_dr]``, which
    has a disturbance) and every controller key as the ``design`` override of a scenario of
    that controller. ``scope="mrac_fsf"``: the keys a run of scenario ``mrac_fsf`` reads.
    """
    names = ("plant", "reference", "simulation", "rig", "mrac_fsf")
    sections = dp._SCHEMA if scope == "all" else {k: dp._SCHEMA[k] for k in names}
    out: list[Leaf] = []
    _walk((), sections, out)
    params = load_parameters()
    if scope == "all":
        home = "mrac_dr"
        overrides = {c: params.scenario_of(c)[0] for c in dp.CONTROLLER_NAMES}
    else:
        home, overrides = "mrac_fsf", {"mrac_fsf": "mrac_fsf"}
    for key, (rule, _required) in dp.SCENARIO_SCHEMA.items():
        if key == "design":
            for controller, sid in overrides.items():
                _walk(("scenario", sid, "design"), dp._SCHEMA[controller], out)
        elif isinstance(rule, dict):
            _walk(("scenario", home, key), rule, out)
        else:
            out.append(Leaf(("scenario", home, key), rule))
    return tuple(out)


# ------------------------------------------------------------------------------ TOML writer
_BARE = re.compile(r"^[A-Za-z0-9_-]+$")


def _key(k: str) -> str:
    return k if _BARE.match(k) else json.dumps(k, ensure_ascii=False)


def toml_value(v) -> str:
    """``v`` as a TOML value (inf/nan as TOML ``inf``/``nan``; tables inline)."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(v, str):
        return json.dumps(v, ensure_ascii=False).replace("\x7f", "\\u007f")
    if isinstance(v, (_dt.date, _dt.time)):
        return v.isoformat()
    if isinstance(v, list):
        return "[" + ", ".join(toml_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{ " + ", ".join(f"{_key(k)} = {toml_value(x)}" for k, x in v.items()) + " }"
    raise TypeError(type(v).__name__)


def toml_dumps(doc: dict) -> str:
    """A nested dict as a TOML document (a ``[header]`` per table, values inline)."""
    lines: list[str] = []

    def table(path: tuple, d: dict) -> None:
        if path:
            lines.append("[" + ".".join(_key(k) for k in path) + "]")
        for k, v in d.items():
            if not isinstance(v, dict):
                lines.append(f"{_key(k)} = {toml_value(v)}")
        for k, v in d.items():
            if isinstance(v, dict):
                table(path + (k,), v)

    table((), doc)
    return "\n".join(lines) + "\n"


# ------------------------------------------------------------------------------ values
_WRONG_TYPES = (
    ("str", "x"), ("empty-str", ""), ("bool", True), ("list", [1.0, 2.0]), ("empty-list", []),
    ("table", {"a": 1.0}), ("empty-table", {}), ("nested-list", [[1.0]]),
    ("date", _dt.date(1979, 5, 27)),
    ("datetime", _dt.datetime(1979, 5, 27, 7, 32, tzinfo=_dt.timezone.utc)),
    ("time", _dt.time(7, 32)),
)
_EXTREMES = (0, 0.0, -0.0, -1, -1.0, 1e-300, 5e-324, -1e-300, 1e300, -1e300,
             1.7976931348623157e308, math.inf, -math.inf, math.nan, 2**63 - 1, -2**63,
             10**30, -10**30, 1, 0.5)
_BAD_STRINGS = ("", "x", "\u00e9", "a" * 3000, "line\nbreak", "nul\u0000", " ")


def _pick(rng, seq):
    return seq[int(rng.integers(len(seq)))]


def _range(rule) -> tuple[float, float, bool, bool]:
    b = getattr(rule, "bounds", {})
    lo, lo_strict = (b["ge"], False) if "ge" in b else (b.get("gt", -1e6), "gt" in b)
    hi, hi_strict = (b["le"], False) if "le" in b else (b.get("lt", 1e6), "lt" in b)
    return float(lo), float(hi), lo_strict, hi_strict


def valid_number(rng, rule):
    """A number the validator accepts, biased to its bounds (physically extreme)."""
    lo, hi, lo_s, hi_s = _range(rule)
    if getattr(rule, "kind", "") == "integer":
        return int(_pick(rng, (lo, min(hi, 2**63 - 1), int(rng.integers(0, 1000)))))
    lo_in = math.nextafter(lo, math.inf) if lo_s else lo
    hi_in = math.nextafter(hi, -math.inf) if hi_s else hi
    r = rng.random()
    if r < 0.3:
        return lo_in
    if r < 0.6:
        return hi_in
    if lo_in > 0:               # log-uniform over a positive range
        return float(math.exp(rng.uniform(math.log(lo_in), math.log(hi_in))))
    return float(rng.uniform(lo_in, hi_in))


def invalid_number(rng, rule):
    """An extreme or just-out-of-range number."""
    lo, hi, lo_s, hi_s = _range(rule)
    r = rng.random()
    if r < 0.6:
        return _pick(rng, _EXTREMES)
    if r < 0.8:
        return lo if lo_s else math.nextafter(lo, -math.inf) if lo != 0 else -1e-9
    return hi if hi_s else math.nextafter(hi, math.inf)


def mutate_value(rng, rule, current, *, valid: bool):
    """``(label, value)``: a replacement for a value checked by ``rule``."""
    kind = getattr(rule, "kind", "figures" if rule is None else "?")
    if not valid and rng.random() < 0.25:
        label, v = _pick(rng, _WRONG_TYPES)
        return f"type-{label}", copy.deepcopy(v)
    if kind in ("real", "integer"):
        if valid:
            return "valid-extreme", valid_number(rng, rule)
        if kind == "integer" and rng.random() < 0.3:
            return "float-for-int", _pick(rng, (1.0, 0.5, -0.0))
        return "extreme", invalid_number(rng, rule)
    if kind == "vector":
        n, item = rule.length, rule.item
        cur = list(current) if isinstance(current, list) and len(current) == n else \
            [mutate_value(rng, item, None, valid=True)[1] for _ in range(n)]
        if valid:
            return "valid-vector", [mutate_value(rng, item, c, valid=True)[1] for c in cur]
        r = rng.random()
        if r < 0.25:
            m = _pick(rng, (0, n - 1, n + 1, 2 * n))
            return f"length-{m}", [1.0] * m
        if r < 0.35:
            return "nested-deeper", [cur]
        if r < 0.45:
            return "scalar-for-list", 1.0
        i = int(rng.integers(n))
        out = copy.deepcopy(cur)
        label, out[i] = mutate_value(rng, item, cur[i], valid=False)
        if rng.random() < 0.3:     # every element bad at once
            out = [mutate_value(rng, item, c, valid=False)[1] for c in cur]
            label = "all-" + label
        return f"item{i}-{label}", out
    if kind == "spd2":
        if valid:
            a = float(math.exp(rng.uniform(math.log(1e-3), math.log(1e6))))
            d = float(math.exp(rng.uniform(math.log(1e-3), math.log(1e6))))
            b = float(rng.uniform(-1, 1) * math.sqrt(a * d) * 0.999)
            return "valid-spd", [[a, b], [b, d]]
        return "matrix", _pick(rng, (
            [[1.0, 0.5], [0.0, 1.0]], [[0.0, 0.0], [0.0, 0.0]], [[1.0, 1.0], [1.0, 1.0]],
            [[-1.0, 0.0], [0.0, 1.0]], [[1e300, 0.0], [0.0, 1e300]], [[1e-300, 0.0], [0.0, 1e-300]],
            [[1.0, 0.0], [0.0]], [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]], [[math.nan, 0], [0, 1]],
            [1.0, 0.0, 0.0, 1.0], [[[1.0]]]))
    if kind == "choice":
        if valid:
            return "valid-choice", _pick(rng, rule.options)
        opt = _pick(rng, rule.options)
        return "bad-choice", _pick(rng, _BAD_STRINGS + (opt.upper(), opt + " ", opt + "\u0000"))
    if kind == "sign":
        return ("valid-sign", _pick(rng, (1, -1))) if valid \
            else ("bad-sign", _pick(rng, (0, 2, -2, 0.5, "1", 1e300)))
    if kind == "text":
        return ("valid-text", _pick(rng, ("", "\u00e9t\u00e9", "x" * 2000, "tab\there"))) if valid \
            else ("bad-text", _pick(rng, ("x" * 2001, 1.0, ["a"], {"a": "b"})))
    if kind == "boolean":
        return ("valid-bool", bool(rng.integers(2))) if valid \
            else ("bad-bool", _pick(rng, (0, 1, "true", "false", "yes", [True])))
    if kind == "figures":
        return ("valid-figures", [int(x) for x in rng.integers(0, 1000, size=int(rng.integers(0, 6)))]) \
            if valid else ("bad-figures", _pick(rng, ([-1], [1000], [1.5], ["4"], [True], 4,
                                                      [[4]], [2**70])))
    raise AssertionError(f"no mutation for validator kind {kind!r}")


# ------------------------------------------------------------------------------ cases
@dataclass(frozen=True)
class Case:
    """One fuzz case: the file's bytes, the ``--set`` items, what was done (for the id)."""

    seed: int
    index: int
    total: int
    kind: str
    what: str
    content: bytes
    overrides: tuple[str, ...] = ()
    mutations: int = 1
    leaves: tuple[str, ...] = ()    # the schema keys it mutated

    @property
    def id(self) -> str:
        what = re.sub(r"[^A-Za-z0-9_.\-\[\]]+", "_", self.what)[:60]
        return f"seed={self.seed}-case={self.index}/{self.total}-{self.kind}-{what}"

    @property
    def line_cap(self) -> int:
        """At most this many error lines: a few per mutated key (a 3 x 4 list: 12)."""
        return 4 + 12 * self.mutations


def _get(doc, path):
    node = doc
    for k in path:
        if not isinstance(node, dict) or k not in node:
            return None
        node = node[k]
    return node


def _set(doc, path, value):
    node = doc
    for k in path[:-1]:
        if not isinstance(node.get(k), dict):
            node[k] = {}
        node = node[k]
    node[path[-1]] = value


def _set_item(path, value) -> str:
    return ".".join(path) + "=" + toml_value(value)


_NAMES = ("nosuch", "gama", "Plant", "plant ", "\u00e9l\u00e8ve", "a:b", "a\nb", "", "x" * 300,
          "inertia", "scenario_", "1abc")


def _key_case(rng, leaves, first: Leaf | None):
    """1-4 key mutations, in the file and/or by ``--set``."""
    doc = copy.deepcopy(PAPER)
    n = int(_pick(rng, (1, 1, 1, 2, 3, 4) if first is not None else (1, 2, 3, 4)))
    chosen = [first] if first is not None else []
    while len(chosen) < n:
        chosen.append(_pick(rng, leaves))
    sets, labels, valid_all = [], [], True
    for leaf in chosen:
        valid = rng.random() < 0.35
        valid_all &= valid
        label, value = mutate_value(rng, leaf.rule, _get(doc, leaf.path), valid=valid)
        labels.append(f"{leaf.name}={label}")
        how = rng.random()
        if how < 0.65:
            _set(doc, leaf.path, value)
        elif how < 0.85:
            sets.append(_set_item(leaf.path, value))
        else:               # in the file and, differently, by --set (the --set wins)
            _set(doc, leaf.path, value)
            other = _get(PAPER, leaf.path)
            if other is None:
                other = mutate_value(rng, leaf.rule, None, valid=True)[1]
            sets.append(_set_item(leaf.path, other))
            if rng.random() < 0.5:        # the same key twice by --set: the last wins
                sets.insert(0, _set_item(leaf.path, value))
    what = chosen[0].name + ("" if n == 1 else f"+{n - 1}")
    return ("key", what + ("-valid" if valid_all else ""), toml_dumps(doc).encode(), tuple(sets),
            n, tuple(leaf.name for leaf in chosen))


def _extreme_case(rng, leaves):
    """Every key of one section (or scenario table) at once at a value the schema accepts,
    biased to its bounds: the physically extreme corner."""
    doc = copy.deepcopy(PAPER)
    prefix = _pick(rng, sorted({leaf.path[:-1] if leaf.path[0] != "scenario" else leaf.path[:2]
                                for leaf in leaves}))
    chosen = [leaf for leaf in leaves if leaf.path[:len(prefix)] == prefix]
    for leaf in chosen:
        _set(doc, leaf.path, mutate_value(rng, leaf.rule, _get(doc, leaf.path), valid=True)[1])
    return ("extreme", ".".join(prefix), toml_dumps(doc).encode(), (), len(chosen),
            tuple(leaf.name for leaf in chosen))


def _doc_case(rng):
    doc = copy.deepcopy(PAPER)
    sections = [k for k in doc if k != "scenario"]
    scen = list(doc["scenario"])
    controllers = list(dp.CONTROLLER_NAMES)
    r = int(rng.integers(12))
    if r == 0:
        sec, name = _pick(rng, sections), _pick(rng, _NAMES)
        doc[sec][name], what = 1.0, f"unknown-key-{sec}"
    elif r == 1:
        name = _pick(rng, _NAMES[:2] + ("hover", "Scenario", "params"))
        doc[name], what = _pick(rng, ({"a": 1}, 5, [1, 2], {})), "unknown-section"
    elif r == 2:
        sec = _pick(rng, sections + ["scenario"])
        doc[sec], what = _pick(rng, (5, "x", [1.0], True, [{"a": 1}])), f"not-a-table-{sec}"
    elif r == 3:
        keys = {k: v for k, v in doc["scenario"][_pick(rng, scen)].items() if k != "controller"}
        doc["scenario"]["fuzz_new"], what = keys, "scenario-missing-controller"
    elif r == 4:
        doc["scenario"]["fuzz_new"], what = {"controller": _pick(rng, controllers)}, \
            "scenario-controller-only"
    elif r == 5:
        sid = _pick(rng, ("1abc", "a-b", "", "\u00e9", "a b", "_x", "a.b", "x" * 300, "a\nb"))
        doc["scenario"][sid] = {"controller": "mrac_fsf"}
        what = "bad-scenario-id"
    elif r == 6:
        doc["scenario"][_pick(rng, scen)], what = _pick(rng, (5, "x", [1], [{"a": 1}])), \
            "scenario-not-a-table"
    elif r == 7:
        sid = _pick(rng, scen)
        doc["scenario"][sid][_pick(rng, _NAMES)], what = 1, "scenario-unknown-key"
    elif r == 8:
        sid = _pick(rng, scen)
        other = _pick(rng, controllers)
        key = _pick(rng, list(dp._SCHEMA[other]))
        doc["scenario"][sid]["design"] = _pick(rng, (5, [1], {key: PAPER[other][key]},
                                                     {"nosuch": 1}, {}))
        what = "scenario-design-table"
    elif r == 9:
        sid = _pick(rng, scen)
        doc["scenario"][sid]["disturbance"] = _pick(rng, (
            {"axis": "pitch"}, {"torque_nm": 1.0, "time_s": 1.0},
            {"axis": "pitch", "torque_nm": 1.0, "time_s": 1.0, "extra": 1}, {}, 5,
            {"axis": "yaw", "torque_nm": 1e3, "time_s": 0.0}))
        what = "scenario-disturbance-table"
    elif r == 10:       # several scenarios at once, some valid
        for i in range(int(rng.integers(2, 6))):
            doc["scenario"][f"fuzz_{i}"] = {"controller": _pick(rng, controllers + ["nosuch"]),
                                           "plant": _pick(rng, ("linear", "nonlinear", "x"))}
        what = "many-scenarios"
    else:
        doc["scenario"]["fuzz_new"] = {"controller": "mrac_fsf", "controllers": "mrac_fsf"}
        what = "scenario-typo-key"
    return "doc", what, toml_dumps(doc).encode(), (), 2, ()


def _text_case(rng):
    return _text_mutation(rng) + ((), 1, ())


def _text_mutation(rng):
    text = PAPER_TEXT
    lines = text.splitlines(keepends=True)
    pos = int(rng.integers(len(text)))
    r = int(rng.integers(16))
    if r == 0:
        return "text", "truncated", text[:pos].encode()
    if r == 1:
        ch = _pick(rng, list("[]{}=\"',.#\\\n") + ["\r", "\t", "\u00e9"])
        return "text", f"insert-{ord(ch)}", (text[:pos] + ch + text[pos:]).encode()
    if r == 2:
        return "text", "delete-char", (text[:pos] + text[pos + 1:]).encode()
    if r == 3:
        i = int(rng.integers(len(lines)))
        return "text", "duplicate-line", "".join(lines[:i + 1] + lines[i:]).encode()
    if r == 4:
        header = _pick(rng, [ln for ln in lines if ln.startswith("[")])
        return "text", "duplicate-header", (text + "\n" + header + "x = 1\n").encode()
    if r == 5:
        extra = _pick(rng, ("plant.inertia = [1.0, 1.0, 1.0]\n", "[plant.inertia]\n",
                            "[[plant]]\n", "mrac_fsf = 1\n", "[scenario.mrac_fsf.design]\n"
                            "psi = 1\n", "[scenario]\nmrac_fsf = 2\n"))
        return "text", "conflicting-definition", (text + "\n" + extra).encode()
    if r == 6:
        depth = int(_pick(rng, (10, 100, 500, 998, 1000, 3000)))
        body = _pick(rng, ("[" * depth + "1.0" + "]" * depth,
                           "{ a = " * depth + "1" + " }" * depth))
        return "text", f"deep-nesting-{depth}", \
            (f"[plant]\ninertia = {body}\n").encode()
    if r == 7:
        depth = int(_pick(rng, (10, 200, 2000)))
        return "text", f"deep-keys-{depth}", \
            ("[" + ".".join(["a"] * depth) + "]\nb = 1\n").encode()
    if r == 8:
        return "text", "bom", b"\xef\xbb\xbf" + text.encode()
    if r == 9:
        bad = _pick(rng, (b"\xff", b"\xc3", b"\xed\xa0\x80", b"\xc0\xaf", b"\x80", b"\xfe\xff"))
        raw = text.encode()
        return "text", "non-utf8", raw[:pos] + bad + raw[pos:]
    if r == 10:
        return "text", "utf16", text.encode("utf-16")
    if r == 11:
        raw = text.encode()
        return "text", "nul-byte", raw[:pos] + b"\x00" + raw[pos:]
    if r == 12:
        return "text", "empty-ish", _pick(rng, (b"", b"  \n\t\n", b"# only a comment\n",
                                                 b"\n" * 1000, b"[plant]\n"))
    if r == 13:
        return "text", "newlines", _pick(rng, (text.replace("\n", "\r\n").encode(),
                                               text.replace("\n", "\r").encode()))
    if r == 14:
        return "text", "unterminated", _pick(rng, (b"[plant]\ninertia = [0.05, 0.05",
                                                   b"[istr]\ndesign = \"cancel\n",
                                                   b"[istr]\ndesign = '''cancel\n",
                                                   b"[mrac_fsf\n", b"= 1\n", b"a = \n"))
    return "text", "random-bytes", bytes(rng.integers(0, 256, size=int(rng.integers(1, 200)),
                                                      dtype=np.uint8))


def _set_case(rng):
    path = ".".join(_pick(rng, [leaf.path for leaf in schema_leaves()]))
    items = _pick(rng, (
        ("noequals",), ("=1",), (".a=1",), ("plant.=1",), ("a..b=1",), ("plant=1",),
        ("plant=1", "plant.inertia=[1.0, 1.0, 1.0]"), ("plant.inertia=[1.0, 1.0, 1.0]", "plant=1"),
        (f"{path}=[1,",), (f"{path}=",), (f"{path}={{a = {{b = 1}}}}",),
        (f"{path}=99999999999999999999999999",), (f"{path}=nan", f"{path}=inf"),
        (f"{path}=1979-05-27",), (f"{path}=\"\"",), (f"{path}.deeper=1",),
        (f"nosuch.{path}=1",), ("scenario.fuzz.controller=mrac_fsf",),
        ("scenario.fuzz.plant=linear",), ("scenario=1",), (f"{path}=" + "[" * 2000,),
    ))
    return "set", items[0].split("=")[0] or "empty-key", b"", tuple(items), len(items), ()


def _case(seed: int, index: int, *, scope: str, total: int = 0) -> Case:
    """Case ``index`` of ``seed``: the first ``len(schema_leaves(scope))`` cases mutate each key
    in turn, the others draw their kind at random."""
    rng = np.random.default_rng([seed, index])
    leaves = _LEAVES[scope]
    if index < len(leaves):
        parts = _key_case(rng, leaves, leaves[index])
    else:
        r = rng.random()
        parts = (_key_case(rng, leaves, None) if r < 0.55 else _extreme_case(rng, leaves)
                 if r < 0.63 else _doc_case(rng) if r < 0.75
                 else _text_case(rng) if r < 0.92 else _set_case(rng))
    kind, what, content, sets, n, leaves_hit = parts
    return Case(seed, index, total, kind, what, content, sets, n, leaves_hit)


_LEAVES = {"all": schema_leaves("all"), "mrac_fsf": schema_leaves("mrac_fsf")}


def cases(seed: int, n: int, *, start: int = 0) -> list:
    """Parameters ``(seed, index, total)`` of cases ``start .. start + n - 1``, with ids showing
    them (the case is built in the test: collecting stays cheap)."""
    total = start + n
    return [pytest.param(seed, i, total, id=f"seed={seed}-case={i}/{total}")
            for i in range(start, start + n)]


# ------------------------------------------------------------------------------ the contract
_TOP = set(dp._SCHEMA) | {"scenario"}
_KEY_PATH = re.compile(r"^('[^']*'|[^\s.\[\]:']+)(\.('[^']*'|[^\s.\[\]']*)|\[\d+\])*$")


def _names_key_or_file(line: str, case: Case, path: str) -> bool:
    """Whether an error line starts with the file (``config: ... PATH``), a ``--set`` item, a
    CLI argument, or a key path: one of the schema's sections, or any key it calls unknown."""
    if line.startswith("config: "):
        return line.endswith(path)
    if line.startswith(("--set ", "duration: ", "SCENARIO: ", "mrac_fsf: ")):
        return True
    head, _, message = line.partition(": ")
    if not _KEY_PATH.match(head):
        return False
    top = head.split(".", 1)[0].split("[", 1)[0]
    return top in _TOP or message.startswith("unknown key")


def run_cli(main, argv) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main(argv)
    return code, out.getvalue(), err.getvalue()


def check_contract(prog: str, code: int, out: str, err: str, case: Case, path: str) -> None:
    """The CLI contract on one run (see the module docstring)."""
    lines = err.splitlines()
    why = f"{case.id}: exit {code}\nstderr: {err[:2000]!r}\noverrides: {case.overrides!r}"
    assert "Traceback" not in err and "internal error" not in err, why
    allowed = {0, 2, 3} if prog == "hover-sim" else {0, 2}
    assert code in allowed, why
    if code == 0:
        load_parameters(path, overrides=list(case.overrides))   # raises if it is not valid
        assert out.strip(), why
        if prog == "hover-sim":
            assert "mrac_fsf" in json.loads(out)["scenarios"], why
        return
    try:
        load_parameters(path, overrides=list(case.overrides))
        loaded = True
    except ConfigError:
        loaded = False
    if code == 3:   # a divergence: only a valid parameter set gets that far
        assert loaded and len(lines) == 1 and lines[0].startswith(f"{prog}: mrac_fsf: "), why
        return
    assert lines, why
    assert len(lines) <= case.line_cap, why
    for line in lines:
        assert line.startswith(f"{prog}: "), why
        assert _names_key_or_file(line[len(prog) + 2:], case, path), (line, why)


def _write(tmp_path, case: Case) -> str:
    f = tmp_path / "params.toml"
    f.write_bytes(case.content)
    return str(f)


def _run_design(tmp_path, case: Case) -> None:
    f = _write(tmp_path, case)
    argv = ["gains", "--config", f] + [a for s in case.overrides for a in ("--set", s)]
    check_contract("hover-design", *run_cli(dcli.main, argv), case, f)


def _run_sim(tmp_path, case: Case) -> None:
    f = _write(tmp_path, case)
    argv = (["run", "mrac_fsf", "--config", f, "--duration", "0.01", "--no-figures",
             "--out", str(tmp_path / "out")]
            + [a for s in case.overrides for a in ("--set", s)])
    check_contract("hover-sim", *run_cli(scli.main, argv), case, f)


# ------------------------------------------------------------------------------ tests
def test_the_cases_cover_every_schema_key():
    for scope, n in (("all", N_DESIGN), ("mrac_fsf", N_SIM)):
        leaves = {leaf.name for leaf in _LEAVES[scope]}
        touched = {name for i in range(n) for name in _case(SEED, i, scope=scope).leaves}
        assert leaves <= touched, sorted(leaves - touched)
    # the walk reaches every key of the schema, every controller's keys as design overrides
    names = {leaf.name for leaf in _LEAVES["all"]}
    for section, keys in dp._SCHEMA.items():
        assert {f"{section}.{k}" for k in keys if not isinstance(keys[k], dict)} <= names
    for key in dp.SCENARIO_SCHEMA:
        assert any(n.startswith("scenario.") and n.split(".")[2] == key for n in names), key


def test_the_toml_writer_round_trips_the_paper_file():
    assert tomllib.loads(toml_dumps(PAPER)) == PAPER
    odd = {"a": [math.inf, -math.inf, -0.0, 1e-300, 10**30], "b": {"c d": "\u00e9\n"}}
    back = tomllib.loads(toml_dumps(odd))
    assert back["a"][:2] == [math.inf, -math.inf] and math.copysign(1, back["a"][2]) == -1
    assert back["a"][3:] == [1e-300, 10**30] and back["b"] == {"c d": "\u00e9\n"}


def test_a_case_is_reproducible_from_its_seed_and_index():
    a, b = _case(SEED, 123, scope="all"), _case(SEED, 123, scope="all")
    assert a == b and _case(SEED + 1, 123, scope="all") != a


@pytest.fixture(scope="module")
def work(tmp_path_factory):
    """One directory for every case of the module (a case writes ``params.toml`` and
    ``out/``; cheaper than a fresh ``tmp_path`` each)."""
    return tmp_path_factory.mktemp("fuzz")


@pytest.mark.parametrize("seed, index, total", cases(SEED, N_DESIGN))
def test_design_cli_on_fuzzed_parameters(work, seed, index, total):
    _run_design(work, _case(seed, index, scope="all", total=total))


@pytest.mark.parametrize("seed, index, total", cases(SEED, N_SIM))
def test_sim_cli_on_fuzzed_parameters(work, seed, index, total):
    _run_sim(work, _case(seed, index, scope="mrac_fsf", total=total))


@pytest.mark.slow
@pytest.mark.parametrize("seed, index, total", cases(SEED, N_SLOW, start=N_DESIGN))
def test_design_cli_on_fuzzed_parameters_slow(work, seed, index, total):
    _run_design(work, _case(seed, index, scope="all", total=total))


@pytest.mark.slow
@pytest.mark.parametrize("seed, index, total", cases(SEED, N_SLOW, start=N_SIM))
def test_sim_cli_on_fuzzed_parameters_slow(work, seed, index, total):
    _run_sim(work, _case(seed, index, scope="mrac_fsf", total=total))


#: Inputs that once broke a CLI (found by this fuzz; file, --set items, the line expected),
#: replayed on both.
REGRESSIONS = [
    # a new scenario without `controller`: TypeError building the record (exit 1)
    pytest.param(b'[scenario.fuzz]\nplant = "linear"\n', (), "scenario.fuzz.controller: missing",
                 id="scenario-without-controller"),
    pytest.param(b"", ("scenario.fuzz.plant=linear",), "scenario.fuzz.controller: missing",
                 id="scenario-without-controller-by-set"),
    # a disturbance table lacking keys: TypeError building the step (exit 1)
    pytest.param(b'[scenario.mrac_fsf]\ndisturbance = { axis = "pitch" }\n', (),
                 "scenario.mrac_fsf.disturbance.torque_nm: missing", id="partial-disturbance"),
    pytest.param(b"", ("scenario.mrac_fsf.disturbance.time_s=1.0",),
                 "scenario.mrac_fsf.disturbance.axis: missing", id="partial-disturbance-by-set"),
    # a --set value nested beyond the recursion limit: RecursionError (exit 1)
    pytest.param(b"", ("simulation.seed=" + "[" * 2000,), "--set simulation.seed: value nested",
                 id="deep-set-value"),
    # a key or scenario id with a newline broke the one-line-per-problem output
    pytest.param(b'[istr]\n"a\\nb" = 1\n', (), "istr.'a\\nb': unknown key", id="newline-in-key"),
    pytest.param(b'[scenario."a\\nb"]\ncontroller = "istr"\n', (), "scenario.'a\\nb': scenario ids",
                 id="newline-in-scenario-id"),
    # max_angle_deg = 5e-324 was accepted, but is 0 rad: the simulator's own argument error
    pytest.param(b"[simulation]\nmax_angle_deg = 5e-324\n", (),
                 "simulation.max_angle_deg: must be >= 1e-06", id="denormal-angle-limit"),
    # a TOML syntax error did not name the file
    pytest.param(b"[plant\n", (), "config: not valid TOML", id="toml-error-names-file"),
]


@pytest.mark.parametrize("content, overrides, expect", REGRESSIONS)
def test_regressions(tmp_path, content, overrides, expect):
    case = Case(0, 0, 0, "regression", "", content, tuple(overrides), 1)
    f = _write(tmp_path, case)
    sets = [a for s in overrides for a in ("--set", s)]
    for prog, main, argv in (
            ("hover-design", dcli.main, ["gains", "--config", f]),
            ("hover-sim", scli.main, ["run", "mrac_fsf", "--config", f, "--duration", "0.01",
                                      "--no-figures", "--out", str(tmp_path / "out")])):
        code, out, err = run_cli(main, argv + sets)
        check_contract(prog, code, out, err, case, f)
        assert code == 2 and f"{prog}: {expect}" in err, err
