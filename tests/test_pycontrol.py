"""python-control both ways (sim.export.pycontrol): the same loop closed by control.interconnect
and by the engine, compared with the engine's scenario run.

The plant is the linearized hover (Eq. 10), three double integrators: the engine's RK4 step is
exact on it (A^2 = 0) and so is python-control's zero-order-hold c2d, so the three runs agree
to rounding.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

control = pytest.importorskip("control")

from design.designs import design_for  # noqa: E402
from design.parameters import load_parameters  # noqa: E402
from sim.controllers import build_controller, initial_state  # noqa: E402
from sim.export.pycontrol import (controller_iosys, hover_linear_statespace,  # noqa: E402
                                  plant_from_control)

PARAMS = load_parameters()
DURATION = 0.25


def _reference(t):
    A = math.radians(PARAMS.reference.amplitude_deg)
    return np.tile(np.where(np.floor(t / (PARAMS.reference.period_s / 2)) % 2 == 0, A, -A)[:, None],
                   (1, 3))


@pytest.mark.parametrize("variant", ["mrac_fsf", "proportional"])
def test_same_loop_both_ways_and_the_engine(variant):
    from sim.engine import build_closed_loop, simulate
    from sim.studies.scenarios import run_scenario

    design = design_for(variant, PARAMS)
    ctrl = build_controller(design)
    dt = ctrl.dt
    K = round(DURATION / dt)
    t = np.arange(K + 1) * dt
    ref = _reference(t)
    inertia = PARAMS.plant.inertia
    x0 = np.zeros(6)
    z0 = initial_state(design, x0)

    # 1. python-control: the controller as a discrete NonlinearIOSystem, the plant sampled at
    #    its period (ZOH), closed by interconnect (signals matched by name)
    csys = controller_iosys(ctrl)
    assert csys.dt == dt and csys.ninputs == 9 and csys.noutputs == 3
    plant_d = control.c2d(hover_linear_statespace(inertia), dt, name="hover_d")
    loop = control.interconnect(
        [plant_d, csys], inplist=[f"{a}_u_c" for a in ("pitch", "roll", "yaw")],
        outlist=["phi", "phi_dot", "theta", "theta_dot", "psi", "psi_dot",
                 "tau_x", "tau_y", "tau_z"], dt=dt)
    resp = control.input_output_response(loop, T=t[:K], U=ref[:K].T,
                                         X0=np.concatenate([x0, z0]))
    x_pc, u_pc = resp.outputs[:6].T, resp.outputs[6:].T

    # 2. the engine with the python-control plant (traced into CasADi)
    plant, sensor = plant_from_control(hover_linear_statespace(inertia))
    cl = build_closed_loop(plant, ctrl, plant_dt=dt, sensor=sensor)
    tr = simulate(cl, x0=x0, duration=DURATION, reference=ref, z0=z0, engine="sx")

    # 3. the engine's own scenario run (linear plant of sim.plants)
    scen = {"mrac_fsf": "mrac_fsf", "proportional": "proportional_linear"}[variant]
    r = run_scenario(scen, PARAMS.with_scenario(scen, plant_inertia=None), duration=DURATION,
                     plant="linear", engine="sx")

    np.testing.assert_allclose(tr.x[:K], x_pc, rtol=0, atol=1e-9)
    np.testing.assert_allclose(tr.u[:K], u_pc, rtol=0, atol=1e-9)
    np.testing.assert_allclose(r.x[:K], x_pc, rtol=0, atol=1e-9)
    np.testing.assert_allclose(r.u[:K], u_pc, rtol=0, atol=1e-9)
    assert np.max(np.abs(u_pc)) > 1e-3          # the loop did something


def test_untraceable_nonlinear_system_is_a_clear_error():
    def upd(t, x, u, params):
        return np.array([np.tanh(x[0]) if x[0] > 0 else u[0]])   # a branch on a value

    sys = control.NonlinearIOSystem(upd, lambda t, x, u, params: x, inputs=1, outputs=1,
                                    states=1, name="branchy")
    with pytest.raises(TypeError, match="cannot be traced with CasADi"):
        plant_from_control(sys)
    with pytest.raises(ValueError, match="continuous"):
        plant_from_control(control.c2d(hover_linear_statespace((1, 1, 1)), 0.01))


def test_traceable_nonlinear_system_runs_in_the_engine():
    """A pendulum written with arithmetic only: traced, integrated, compared with SciPy."""
    from scipy.integrate import solve_ivp

    from sim.engine import Controller, build_closed_loop, simulate

    def upd(t, x, u, params):
        return [x[1], -4.0 * x[0] - 0.3 * x[1] + u[0]]

    sys = control.NonlinearIOSystem(upd, lambda t, x, u, params: [x[0]], inputs=["f"],
                                    outputs=["q"], states=["q", "qd"], name="osc")
    plant, sensor = plant_from_control(sys)
    import casadi as ca

    z, m, r, p = ca.SX.sym("z", 0), ca.SX.sym("m", 1), ca.SX.sym("r", 1), ca.SX.sym("p", 0)
    ctrl = Controller(name="zero", step=ca.Function("s", [z, m, r, p],
                                                      [ca.SX(0, 1), ca.SX(0.5), ca.SX(0, 1)]),
                      z0=np.zeros(0), dt=0.01, state_names=(), log_names=(),
                      measurement_names=("q",), reference_names=("r",))
    tr = simulate(build_closed_loop(plant, ctrl, plant_dt=0.01, sensor=sensor),
                  x0=[0.1, 0.0], duration=2.0, reference=np.zeros((201, 1)), engine="sx")
    ref = solve_ivp(lambda t, x: upd(t, x, [0.5], None), (0, 2.0), [0.1, 0.0],
                    t_eval=tr.t, rtol=1e-11, atol=1e-12)
    np.testing.assert_allclose(tr.x, ref.y.T, atol=1e-7)


def test_every_registry_controller_is_a_discrete_iosystem():
    from design.registry import CONTROLLER_NAMES

    rng = np.random.default_rng(0)
    for name in CONTROLLER_NAMES:
        design = design_for(name, PARAMS)
        ctrl = build_controller(design)
        sys = controller_iosys(ctrl)
        assert sys.dt == ctrl.dt and sys.nstates == ctrl.z0.size, name
        assert sys.input_labels[:len(ctrl.measurement_names)] == [
            n.replace(".", "_") for n in ctrl.measurement_names]
        z = initial_state(design, np.zeros(6))
        u = np.concatenate([rng.normal(scale=0.05, size=len(ctrl.measurement_names)),
                            np.full(len(ctrl.reference_names), 0.087)])
        meas, ref = u[:len(ctrl.measurement_names)], u[len(ctrl.measurement_names):]
        z_next, u_out, _ = ctrl.step(z, meas, ref, ctrl.p0)
        np.testing.assert_array_equal(sys.dynamics(0.0, z, u), np.asarray(z_next).ravel())
        np.testing.assert_array_equal(sys.output(0.0, z, u), np.asarray(u_out).ravel())
