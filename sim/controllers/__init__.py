"""The controllers room: one module per controller of :data:`design.registry.CONTROLLERS`.

A controller ``c`` is ``sim.controllers.c`` (its discrete law on the numeric design
:mod:`design.designs.c`, see the protocol in :mod:`sim.controllers._base`):
``axis_law(d, **options)``, ``initial_state(d, angle, rate)``, ``OPTIONS``, ``MEASUREMENTS``
and ``FIGURES``.  The list of controllers is the registry's; nothing here names one.

There is one way to build a controller: :func:`build_controller` on a design
(``build_controller(design_for(name, params))``; change numbers or choices with
``design.replace(...)`` or the parameter set), and :func:`initial_state` gives its state for a
plant state.  Measurements are picked by name from the plant-side sensor
(:data:`MEASUREMENT_NAMES`: per axis the angle ``phi``/``theta``/``psi`` and, for the
state-feedback laws, the rate); the reference is ``u_c`` (rad) and the output the torques
``[tau_x, tau_y, tau_z]`` (N m).
"""

from __future__ import annotations

from sim.controllers._base import (MEASUREMENT_NAMES, AxisLaw, AxisStep, build_controller,
                                   initial_state, sampled_step)

__all__ = ["AxisLaw", "AxisStep", "MEASUREMENT_NAMES", "build_controller", "initial_state",
           "sampled_step"]
