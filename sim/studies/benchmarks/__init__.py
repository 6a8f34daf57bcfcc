"""The field's benchmark problems of adaptive control, each a small user-defined plant.

``siso_mrac``            the first-order MRAC law (MIT rule, Lyapunov rule, sigma-modification)
``astrom_wittenmark``    Astrom & Wittenmark's first-order plant (Adaptive Control, Sec. 5.2)
``rohrs``                Rohrs et al.'s (1985) first-order plant with unmodelled dynamics
``wing_rock``            wing-rock roll dynamics with concurrent learning (Chowdhary & Johnson)
``figures``              ``python -m sim.studies.benchmarks.figures --out DIR``: one figure per problem

A plant is one file: a continuous python-control system, run by the engine through
:func:`sim.export.pycontrol.plant_from_control`, registered in the plant registry
(:data:`design.registry.BUILTIN_PLANTS`) with its ``DEFAULTS`` and ``SCENARIOS``, which
``hover-sim run <id>`` runs (:mod:`sim.studies.plant_scenarios`).
"""

__all__ = ["siso_mrac", "astrom_wittenmark", "rohrs", "wing_rock", "figures"]
