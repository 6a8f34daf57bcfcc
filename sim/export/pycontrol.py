"""python-control both ways: a controller as a ``control.NonlinearIOSystem``, a python-control
system as the engine's plant.

* :func:`controller_iosys`: any controller of the registry (an engine
  :class:`~sim.engine.Controller`, e.g. :func:`sim.controllers.build_controller` of a design)
  as a discrete ``NonlinearIOSystem`` at its control period, with named inputs (its
  measurements, then its references), outputs (the torques) and states; ``control.interconnect``
  closes it around a python-control plant of the same time base (python-control does not mix
  time bases: sample the plant at the control period, e.g. ``control.c2d``).
* :func:`plant_from_control`: a continuous python-control ``StateSpace`` or
  ``NonlinearIOSystem`` as an engine :class:`~sim.engine.Plant` with a :class:`~sim.engine.Sensor`
  giving its outputs, so :func:`sim.engine.build_closed_loop` and :func:`sim.engine.simulate`
  run it.  A ``NonlinearIOSystem`` is traced with CasADi symbols; one whose functions cannot
  be (NumPy-only calls, branches on values) raises a ``TypeError`` saying so.

Signal names: python-control addresses signals as ``'system.signal'``, so the dots of the
simulator's names (``'pitch.u_c'``, ``'pitch.theta1'``) become underscores (:func:`pc_name`).
python-control is imported inside the functions.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from sim.engine import Controller, Plant, Sensor

__all__ = ["pc_name", "controller_iosys", "plant_from_control", "hover_linear_statespace"]


def pc_name(name: str) -> str:
    """A simulator signal name as a python-control signal name (``'.'`` -> ``'_'``)."""
    return name.replace(".", "_")


def controller_iosys(controller: Controller, *, p=None, name: str | None = None,
                     output_names=("tau_x", "tau_y", "tau_z")):
    """The controller as a discrete ``control.NonlinearIOSystem`` (one step per period).

    Parameters
    ----------
    controller : sim.engine.Controller
        ``z_next, u = step(z, meas, ref, p)``.
    p : array_like, optional
        Its run-time parameters (default ``controller.p0``: the design's numbers).
    name : str, optional
        System name (default the controller's).
    output_names : sequence of str
        Names of its outputs (the plant's inputs; the hover's torques by default).

    Returns
    -------
    control.NonlinearIOSystem
        ``dt = controller.dt``; inputs ``measurement_names + reference_names``, outputs
        ``output_names``, states ``state_names`` (:func:`pc_name` of each); ``x0`` =
        ``controller.z0``.
    """
    import control

    if not isinstance(controller, Controller):
        raise TypeError(f"controller: expected a sim.engine.Controller, got "
                        f"{type(controller).__name__}")
    pv = np.asarray(controller.p0 if p is None else p, dtype=float).reshape(-1)
    nm = len(controller.measurement_names)
    step = controller.step

    def split(u):
        u = np.asarray(u, dtype=float).reshape(-1)
        return u[:nm], u[nm:]

    def updfcn(t, x, u, params=None):
        meas, ref = split(u)
        return np.asarray(step(x, meas, ref, pv)[0]).reshape(-1)

    def outfcn(t, x, u, params=None):
        meas, ref = split(u)
        return np.asarray(step(x, meas, ref, pv)[1]).reshape(-1)

    nu = int(step.size1_out(1))
    if len(output_names) != nu:
        raise ValueError(f"output_names: expected {nu} names, got {len(output_names)}")
    return control.NonlinearIOSystem(
        updfcn, outfcn, name=name or controller.name, dt=controller.dt,
        inputs=[pc_name(n) for n in controller.measurement_names + controller.reference_names],
        outputs=[pc_name(n) for n in output_names],
        states=[pc_name(n) for n in controller.state_names])


def hover_linear_statespace(inertia, *, name: str = "hover"):
    """The linearized hover (Eq. 10: three decoupled double integrators) as a continuous
    ``control.StateSpace`` with the simulator's state, input and output names (``y = x``)."""
    import control

    A = np.zeros((6, 6))
    B = np.zeros((6, 3))
    for i, I in enumerate(inertia):
        A[2 * i, 2 * i + 1] = 1.0
        B[2 * i + 1, i] = 1.0 / float(I)
    states = ["phi", "phi_dot", "theta", "theta_dot", "psi", "psi_dot"]
    return control.ss(A, B, np.eye(6), np.zeros((6, 3)), name=name, states=states,
                      inputs=["tau_x", "tau_y", "tau_z"], outputs=states)


def plant_from_control(sys, *, name: str | None = None) -> tuple[Plant, Sensor]:
    """A continuous python-control system as an engine plant and the sensor of its outputs.

    Parameters
    ----------
    sys : control.StateSpace or control.NonlinearIOSystem
        Continuous time (``dt = 0``).  Its state, input and output names become the plant's
        (outputs are what controllers select by name).

    Returns
    -------
    (Plant, Sensor)
        ``x' = A x + B u`` (or ``updfcn``), no disturbance or parameters; the sensor gives
        ``y = C x`` (or ``outfcn(x)``) plus the measurement noise.

    Raises
    ------
    TypeError
        ``sys`` is not a python-control system, or its functions cannot be traced with CasADi
        symbols.
    ValueError
        A discrete-time system, or an output that depends on the input (a feedthrough ``D``:
        the engine samples its sensor before the controller acts).
    """
    import control

    if not isinstance(sys, control.InputOutputSystem):
        raise TypeError(f"sys: expected a control.StateSpace or control.NonlinearIOSystem, got "
                        f"{type(sys).__name__}")
    if sys.dt not in (0, None):
        raise ValueError(f"sys: the engine integrates continuous plants; got dt = {sys.dt} "
                         "(use a continuous system, e.g. control.d2c)")
    nx, nu, ny = sys.nstates, sys.ninputs, sys.noutputs
    x = ca.SX.sym("x", nx)
    u = ca.SX.sym("u", nu)
    if isinstance(sys, control.StateSpace):
        if np.any(np.asarray(sys.D) != 0):
            raise ValueError("sys: D must be zero (an output with feedthrough cannot be sampled "
                             "before the controller acts)")
        xdot = ca.DM(np.asarray(sys.A, float)) @ x + ca.DM(np.asarray(sys.B, float)) @ u
        y = ca.DM(np.asarray(sys.C, float)) @ x
    else:
        xs, us = ca.vertsplit(x) if nx else [], ca.vertsplit(u) if nu else []
        try:
            xdot = ca.vertcat(*[ca.SX(v) for v in np.asarray(
                sys.updfcn(0.0, xs, us, sys.params), dtype=object).reshape(-1)])
            y = ca.vertcat(*[ca.SX(v) for v in np.asarray(
                sys.outfcn(0.0, xs, us, sys.params), dtype=object).reshape(-1)])
        except Exception as exc:  # noqa: BLE001 - any failure of tracing is reported as such
            raise TypeError(f"sys: {sys.name}'s update/output functions cannot be traced with "
                            f"CasADi symbols ({type(exc).__name__}: {exc}); write them with "
                            "arithmetic (no NumPy-only calls, no branches on values)") from None
        if ca.depends_on(y, u):
            raise ValueError("sys: the output must not depend on the input (feedthrough)")
    state_names = tuple(sys.state_labels)
    plant = Plant(name=name or sys.name,
                  rhs=ca.Function("rhs", [x, u, ca.SX(0, 1), ca.SX(0, 1)], [xdot]),
                  state_names=state_names, input_names=tuple(sys.input_labels))
    noise = ca.SX.sym("v", ny)
    sensor = Sensor(name=f"{plant.name}_outputs",
                    measure=ca.Function("measure", [x, noise], [y + noise]),
                    measurement_names=tuple(sys.output_labels))
    return plant, sensor
