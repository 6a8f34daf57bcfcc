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
    from sim.controllers import CONTROLLER_KINDS

    assert CONTROLLER_KINDS == names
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
    from sim.studies.paper import FIGURES
    assert set(FIGURES) == set(PARAMS.scenario_names)


def _loop_and_run(design, inertia, *, fresh):
    from sim.engine import signals
    from sim.controllers import build_controller, initial_state
    from sim.engine import build_closed_loop, simulate
    from sim.plants import make_plant

    if fresh:
        loop = build_closed_loop(make_plant("nonlinear", inertia), build_controller(design),
                                 plant_dt=design.axes[0].dt)
        p = None                          # the loop's own defaults (baked-in values)
    else:
        loop = _SHARED.setdefault("loop", build_closed_loop(
            make_plant("nonlinear", (1.0, 1.0, 1.0)), build_controller(design_for(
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


def test_measurements_are_picked_by_name():
    from sim.controllers import controller_spec

    assert controller_spec("mrac_of", PARAMS).controller.measurement_names == ("phi", "theta",
                                                                               "psi")
    assert controller_spec("mrac_fsf", PARAMS).controller.measurement_names[:2] == ("phi",
                                                                                     "phi_dot")


def test_one_definition_of_the_axes():
    """design.schema.AXES is the runtime definition; derive (SymPy, upstream) has its own."""
    from derive.symbols import AXES as derive_axes
    from sim import engine, plants

    assert AXES == derive_axes == engine.AXES
    assert plants.nonlinear_plant((1, 1, 1)).input_axes == AXES
