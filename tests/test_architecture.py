"""The seam from parameters to simulation (issue 7): numeric designs, registry, run-time p.

Oracles: the SymPy gain tables of design.gains (an independent path through derive/ and exact
substitution), separately built CasADi loops, and the parameter-set route to the same design.
"""

from __future__ import annotations

import importlib
import subprocess
import sys

import numpy as np
import pytest

from design import registry
from design.designs import design_all, design_for
from design.parameters import load_parameters, parameters_from_dict
from design.schema import AXES

PARAMS = load_parameters()


def _rel(a, b):
    a, b = np.asarray(a, float), np.asarray(b, float)
    return float(np.max(np.abs(a - b) / np.maximum(np.abs(b), 1e-300))) if a.size else 0.0


def _compare_to_tables(params):
    from design.gains import design_all as tables_all

    tables, designs = tables_all(params), design_all(params)
    checks = []
    for ax in AXES:
        t, d = tables.proportional[ax], designs["proportional"][ax]
        checks += [("proportional.K", d.K, t.K), ("proportional.N", d.N, t.N),
                   ("proportional.zeta", d.zeta, t.zeta), ("proportional.wn", d.wn, t.wn)]
        t, d = tables.istr[ax], designs["istr"][ax]
        bm = tuple(t.Bm) if len(t.Bm) == 2 else (t.Bm[0], 0.0)
        checks += [("istr.am", (d.am1, d.am2), t.Am[1:]), ("istr.bm0", d.bm0, t.bm0),
                   ("istr.Bm", (d.c0, d.c1), bm), ("istr.theta0", d.theta0, t.theta0)]
        t, d = tables.mrac_fsf[ax], designs["mrac_fsf"][ax]
        checks += [("mrac_fsf.model", (d.bm0, d.am1, d.am2), (t.bm0, t.am1, t.am2)),
                   ("mrac_fsf.P", d.P, t.P), ("mrac_fsf.Gamma", np.diag(np.array(t.Gamma)),
                                              d.Gamma),
                   ("mrac_fsf.theta0", d.theta0, t.theta0)]
        t, d = tables.mrac_of[ax], designs["mrac_of"][ax]
        checks += [("mrac_of.theta0", d.theta0, t.theta0), ("mrac_of.b0", d.b0_initial,
                                                             t.b0_initial),
                   ("mrac_of.gains", (d.gamma1, d.gamma2, d.a0), (t.gamma1, t.gamma2, t.a0))]
        t, d = tables.mrac_dr[ax], designs["mrac_dr"][ax]
        checks += [("mrac_dr.alpha", d.alpha, t.alpha), ("mrac_dr.gamma_d", d.gamma_d,
                                                         t.gamma_d),
                   ("mrac_dr.base.P", d.base.P, t.base.P)]
    for name, got, want in checks:
        assert _rel(got, want) < 1e-12, f"{name}: numeric design {got} != SymPy table {want}"


def test_numeric_designs_equal_the_sympy_tables_for_the_paper_set():
    _compare_to_tables(PARAMS)


@pytest.mark.parametrize("seed", [1, 2])
def test_numeric_designs_equal_the_sympy_tables_for_random_valid_sets(seed):
    rng = np.random.default_rng(seed)
    inertia = list(rng.uniform(0.02, 0.3, 3))
    q12 = float(rng.uniform(-0.2, 0.2))
    data = {
        "plant": {"inertia": inertia},
        "proportional": {"po_pct": float(rng.uniform(2, 40)), "ts_s": float(rng.uniform(0.3, 4)),
                         "design_inertia": list(rng.uniform(0.02, 0.3, 3))},
        "istr": {"h_s": float(rng.integers(5, 100)) / 100, "omega": float(rng.uniform(0.3, 3)),
                 "zeta": float(rng.uniform(0.3, 0.9)),
                 "design": ["cancel", "nocancel"][seed % 2]},
        "mrac_fsf": {"po_pct": float(rng.uniform(5, 40)), "ts_s": float(rng.uniform(1, 8)),
                     "q": [[1.0 + rng.uniform(0, 2), q12], [q12, 1.0 + rng.uniform(0, 2)]],
                     "gamma": list(rng.uniform(1, 20, 3)),
                     "initial_inertia": list(rng.uniform(0.02, 0.9, 3))},
        "mrac_of": {"po_pct": float(rng.uniform(5, 40)), "ts_s": float(rng.uniform(1, 8)),
                    "a0": list(rng.uniform(0.5, 6, 3)),
                    "initial_inertia": list(rng.uniform(0.02, 0.9, 3))},
        "mrac_dr": {"cutoff_hz": float(rng.uniform(5, 100)),
                    "gamma_d": [list(rng.uniform(0.5, 10, 2)) for _ in range(3)]},
    }
    _compare_to_tables(parameters_from_dict(data))


def test_sim_and_the_numeric_designs_load_no_sympy():
    code = ("import sys; from design.designs import design_all; from design.parameters import "
            "load_parameters; design_all(load_parameters()); import sim.studies.scenarios, "
            "sim.controllers, sim.studies.paper, sim.output.report; "
            "from sim.studies.scenarios import scenario_loop; scenario_loop('mrac_dr'); "
            "bad = [m for m in sys.modules if m.split('.')[0] == 'sympy']; "
            "print('SYMPY' if bad else 'CLEAN')")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout.strip()
    assert out == "CLEAN", "sim or design.designs imported SymPy"


def test_every_list_comes_from_the_registry():
    names = registry.CONTROLLER_NAMES
    from design import codegen
    from design.cli import build_parser
    from design.parameters import _SCHEMA

    assert set(names) <= set(_SCHEMA), "a controller has no parameter section"
    assert set(names) <= set(codegen.MODULE_SPECS), "a controller has no codegen spec"
    gains = build_parser()._subparsers._group_actions[0].choices["gains"]
    variant = next(a for a in gains._actions if a.dest == "variant")
    assert tuple(variant.choices) == names
    for name in names:
        law = registry.law_module(name)
        for attr in ("OPTIONS", "MEASUREMENTS", "FIGURES", "axis_law", "initial_state"):
            assert hasattr(law, attr), f"sim.controllers.{name} lacks {attr}"
        mod = registry.design_module(name)
        for attr in ("SECTION", "Params", "design", "true_values", "control_period"):
            assert hasattr(mod, attr), f"design.designs.{name} lacks {attr}"
        importlib.import_module(f"generated.{name}")
    from sim.output.scenario_figures import FIGURES
    assert set(FIGURES) == set(PARAMS.scenario_names)


def _loop_and_run(design, inertia, *, fresh):
    from sim.engine import signals
    from sim.controllers import build_controller, initial_state
    from sim.engine import build_closed_loop, simulate
    from sim.plants import nonlinear_plant

    if fresh:
        loop = build_closed_loop(nonlinear_plant(inertia), build_controller(design),
                                 plant_dt=design.axes[0].dt)
        p = None                          # the loop's own defaults (baked-in values)
    else:
        loop = _SHARED.setdefault("loop", build_closed_loop(
            nonlinear_plant((1.0, 1.0, 1.0)), build_controller(design_for(
                "mrac_fsf", PARAMS)), plant_dt=design.axes[0].dt))
        p = np.concatenate([inertia, design.vector()])
    t = np.arange(4001) * 5e-4
    ref = np.column_stack([signals.square_wave(t, amplitude=0.1, period=1.0)] * 3)
    return simulate(loop, x0=np.zeros(6), duration=2.0, reference=ref,
                    z0=initial_state(design, np.zeros(6)), p=p), loop


_SHARED: dict = {}


def test_one_built_loop_serves_runs_with_other_values_exactly():
    base = design_for("mrac_fsf", PARAMS)
    variants = [(base, (0.0552, 0.0552, 0.1104)),
                (base.replace(Gamma=(40.0, 40.0, 40.0)).replace(axis="yaw", theta0=(0.1, 0.2, 0.3)),
                 (0.07, 0.03, 0.2))]
    shared_loops = set()
    for design, inertia in variants:
        shared, loop = _loop_and_run(design, inertia, fresh=False)
        shared_loops.add(id(loop))
        alone, _ = _loop_and_run(design, inertia, fresh=True)
        for a, b, what in ((shared.x, alone.x, "x"), (shared.log, alone.log, "log")):
            assert np.max(np.abs(a - b)) <= 1e-12 * max(1.0, np.max(np.abs(b))), what
    assert len(shared_loops) == 1
    # and the two runs really differ
    r0, _ = _loop_and_run(*variants[0], fresh=False)
    r1, _ = _loop_and_run(*variants[1], fresh=False)
    assert np.max(np.abs(r0.x - r1.x)) > 1e-3


def test_a_changed_gain_is_simulated_like_the_same_gain_from_the_parameter_file():
    from sim.studies.scenarios import run_scenario

    d = design_for("mrac_fsf", PARAMS).replace(axis="pitch", Gamma=(20.0, 20.0, 20.0))
    via_design = run_scenario("mrac_fsf", design=d, duration=3.0)
    params = parameters_from_dict({"mrac_fsf": {"gamma": [20.0, 5.0, 10.0]}})
    via_file = run_scenario("mrac_fsf", params, duration=3.0)
    default = run_scenario("mrac_fsf", duration=3.0)
    assert np.max(np.abs(via_design.x - via_file.x)) <= 1e-12
    assert np.max(np.abs(via_design.estimates["theta1"][:, 0]
                         - default.estimates["theta1"][:, 0])) > 1e-4


def test_design_replace_validates():
    d = design_for("mrac_fsf", PARAMS)
    with pytest.raises(ValueError, match="no field"):
        d.replace(gama=(1, 1, 1))
    with pytest.raises(ValueError, match="axis"):
        d.replace(axis="pich", Gamma=(1, 1, 1))
    with pytest.raises(ValueError, match="non-finite"):
        d.replace(Gamma=(float("nan"), 1.0, 1.0))
    with pytest.raises(ValueError, match="^theta0: expected the shape"):
        d.replace(theta0=(1.0, 2.0))


def test_measurements_are_picked_by_name():
    from sim.controllers import build_controller

    assert build_controller(design_for("mrac_of", PARAMS)).measurement_names == ("phi", "theta",
                                                                                 "psi")
    assert build_controller(design_for("mrac_fsf", PARAMS)).measurement_names[:2] == ("phi",
                                                                                       "phi_dot")


def test_one_definition_of_the_axes():
    """design.schema.AXES is the runtime definition; derive (SymPy, upstream) has its own."""
    from derive.symbols import AXES as derive_axes
    from sim import engine, plants

    assert AXES == derive_axes == engine.AXES
    assert plants.nonlinear_plant((1, 1, 1)).input_axes == AXES


# --------------------------------------------------------------------------------------------
# the direction of every import (issue 17 item 2)
# --------------------------------------------------------------------------------------------
import ast  # noqa: E402
from pathlib import Path  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
PROJECT = ("derive", "design", "generated", "sim")
#: ``python -m`` launchers: files of the command layer that Python requires inside a package
#: (nothing imports them).
LAUNCHERS = ("design.__main__", "sim.__main__")
#: The rooms of ``sim`` in layer order: a room may import the rooms before it, never after
#: nor a sibling of its level (``sim._checks`` and ``sim``'s lazy ``__init__`` are shared by
#: all).
SIM_ROOMS = ("sim.engine", ("sim.plants", "sim.controllers"), "sim.output", "sim.export",
             "sim.studies", "sim.commands")


def _module_name(path: Path, root: Path) -> str:
    parts = list(path.relative_to(root).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def module_imports(path: Path, module: str) -> list[tuple[str, int]]:
    """``(imported module, line)`` of every import of one file: ``import``/``from`` statements
    anywhere (inside functions too), relative ones resolved against ``module``, each imported
    name also as a possible submodule (``from sim import commands`` -> ``sim.commands``), and
    ``importlib.import_module``/``__import__`` calls with a literal name.  (Names computed at
    run time, e.g. the registry's lookup of a controller's modules, are data, not imports.)"""
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    package = module if path.name == "__init__.py" else module.rpartition(".")[0]
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out += [(alias.name, node.lineno) for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[:len(base) - node.level + 1]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module
            out.append((target, node.lineno))
            out += [(f"{target}.{alias.name}", node.lineno) for alias in node.names
                    if alias.name != "*"]
        elif isinstance(node, ast.Call) and node.args and isinstance(node.args[0], ast.Constant) \
                and isinstance(node.args[0].value, str):
            func = node.func
            name = func.attr if isinstance(func, ast.Attribute) else getattr(func, "id", "")
            if name in ("import_module", "__import__"):
                out.append((node.args[0].value, node.lineno))
    return out


def _within(name: str, prefix: str) -> bool:
    return name == prefix or name.startswith(prefix + ".")


def _room(name: str) -> tuple[int, str] | None:
    """``(level, room)`` of a module of ``sim`` (None: shared or not in ``sim``)."""
    for level, rooms in enumerate(SIM_ROOMS):
        for room in (rooms,) if isinstance(rooms, str) else rooms:
            if _within(name, room):
                return level, room
    return None


def import_violation(importer: str, imported: str) -> str | None:
    """Why ``importer`` may not import ``imported`` (None: it may)."""
    top = imported.split(".")[0]
    if importer in LAUNCHERS or _within(importer, "sim.commands"):
        return None                                   # the command layer: everything below
    if _within(importer, "derive"):
        if top in PROJECT and top != "derive" or top not in PROJECT and top not in (
                "sympy", "mpmath") and top not in sys.stdlib_module_names:
            return "derive imports only derive, the standard library, SymPy and mpmath"
        return None
    if _within(importer, "generated"):
        if top in PROJECT and top != "generated":
            return "generated imports nothing of the project beyond generated"
        return None
    if _within(importer, "design"):
        if top == "sim":
            return "design never imports sim (the command layer serves what needs both)"
        return None
    if _within(importer, "sim"):
        if top in ("sympy", "derive"):
            return "sim never imports SymPy (nor derive, which is SymPy)"
        mine, theirs = _room(importer), _room(imported)
        if theirs is None or mine == theirs:
            return None
        if mine is None or theirs[0] >= mine[0]:
            return (f"{mine[1] if mine else importer} may not import {theirs[1]} (sim's rooms, "
                    f"in layer order: {SIM_ROOMS})")
    return None


def import_violations(root: Path) -> list[str]:
    """Every import of the packages under ``root`` that runs against the layers."""
    found = {}
    for pkg in PROJECT:
        for path in sorted((root / pkg).rglob("*.py")):
            module = _module_name(path, root)
            for imported, line in module_imports(path, module):
                why = import_violation(module, imported)
                where = f"{path.relative_to(root)}:{line}"
                if why and where not in found:       # one line per import statement
                    found[where] = f"{where}: {module} imports {imported}: {why}"
    return list(found.values())


def test_every_import_points_down_the_layers():
    """derive -> design -> generated -> sim -> commands, and inside sim engine -> plants and
    controllers -> output -> export -> studies -> commands: no import runs against them."""
    assert import_violations(ROOT) == []


@pytest.mark.parametrize("where, text, expect", [
    ("design/bad.py", "def f():\n    from sim.studies import tune\n", "design never imports sim"),
    ("design/bad.py", "import importlib\nX = importlib.import_module('sim.engine')\n",
     "design never imports sim"),
    ("derive/bad.py", "import numpy\n", "derive imports only"),
    ("derive/bad.py", "from design import schema\n", "derive imports only"),
    ("generated/bad.py", "def f():\n    import design.schema\n", "generated imports nothing"),
    ("sim/engine/bad.py", "def f():\n    from ..output import results\n",
     "sim.engine may not import sim.output"),
    ("sim/engine/bad.py", "from sim import studies\n", "sim.engine may not import sim.studies"),
    ("sim/output/bad.py", "from sim.studies.scenarios import run_scenario\n",
     "sim.output may not import sim.studies"),
    ("sim/studies/bad.py", "from sim.commands import hover_sim\n",
     "sim.studies may not import sim.commands"),
    ("sim/controllers/bad.py", "import sympy\n", "sim never imports SymPy"),
    ("sim/controllers/bad.py", "from sim.plants import plant_setup\n",
     "sim.controllers may not import sim.plants"),
    ("sim/bad.py", "from sim.commands.hover_sim import main\n", "may not import sim.commands"),
])
def test_the_import_checker_catches_an_added_import(tmp_path, where, text, expect):
    """The checker on a synthetic package tree: one wrong import (lazy, relative or by name)
    is reported; the same tree without it is clean."""
    for pkg in ("derive", "design", "generated", "sim", "sim/engine", "sim/output",
                "sim/studies", "sim/controllers", "sim/plants", "sim/commands"):
        (tmp_path / pkg).mkdir(parents=True, exist_ok=True)
        (tmp_path / pkg / "__init__.py").write_text("")
    (tmp_path / "sim" / "studies" / "ok.py").write_text(
        "from sim.engine import simulate\nfrom ..output import results\n"
        "from design.schema import AXES\n")
    (tmp_path / "sim" / "commands" / "ok.py").write_text("from sim.studies import paper\n")
    assert import_violations(tmp_path) == []
    (tmp_path / where).write_text(text)
    found = import_violations(tmp_path)
    assert len(found) == 1 and expect in found[0], found


@pytest.mark.parametrize("name", registry.CONTROLLER_NAMES)
def test_per_controller_study_data_lives_in_the_law_module(name):
    """tune's TUNABLE and Monte Carlo's INITIAL_ESTIMATE come from the controller's own
    module: each names a field of its design and a key of the parameter file, and a factor
    of 1 leaves the estimate as it is (the identity of ``value * f**power``)."""
    law = registry.law_module(name)
    design = design_for(name, PARAMS)
    for field_name, how in getattr(law, "TUNABLE", {}).items():
        assert hasattr(design.axes[0], field_name), f"{name}.TUNABLE: no design field"
        section, key = how.key.split(".")
        assert hasattr(PARAMS.controller(section), key), f"{name}.TUNABLE: no {how.key}"
    estimate = getattr(law, "INITIAL_ESTIMATE", None)
    if estimate is not None:
        section, key = estimate.key.split(".")
        base = getattr(PARAMS.controller(section), key)
        assert estimate.perturbed(base, (1.0, 1.0, 1.0)) == tuple(
            tuple(map(float, v)) if isinstance(v, (tuple, list)) else float(v) for v in base)
        doubled = estimate.perturbed(base, (2.0, 2.0, 2.0))
        assert doubled != estimate.perturbed(base, (1.0, 1.0, 1.0))
