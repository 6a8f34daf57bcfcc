"""The one registry of controllers and plant kinds; every other list is derived from it.

A controller named ``c`` in :data:`CONTROLLERS` has, by convention:

* a parameter section ``[c]`` and a numeric design in :mod:`design.designs.c` (SymPy-free:
  ``SECTION`` schema, ``Params`` dataclass, the per-axis design dataclass and ``design()``);
* emitted arithmetic in :mod:`generated.c` (its codegen spec in :mod:`design.codegen`);
* a control law in :mod:`sim.controllers.c` (the simulator's side).

CLI choices, parameter-schema sections, gain-table variants, figure catalogue and codegen
specs are read from here.  This module imports nothing heavy (no SymPy, NumPy or CasADi).
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass

__all__ = [
    "ControllerEntry",
    "CONTROLLERS",
    "CONTROLLER_NAMES",
    "PAPER_CONTROLLER_NAMES",
    "PLANT_KINDS",
    "controller_entry",
    "design_module",
    "law_module",
]


@dataclass(frozen=True)
class ControllerEntry:
    """One controller variant.

    Attributes
    ----------
    name : str
        Identifier: parameter section, design module, generated module and law module name.
    title : str
        Human-readable title (tables, figures, reports).
    paper : str
        Where the paper treats it (sections, equations, tables).
    in_paper : bool
        One of the paper's controllers (it then has symbolic gain tables in
        :mod:`design.gains`, claims in the report and runs in ``hover-sim paper``).
    """

    name: str
    title: str
    paper: str
    in_paper: bool = True


#: The five controllers of the paper, in its order, then concurrent learning and Quanser's LQR.
CONTROLLERS: tuple[ControllerEntry, ...] = (
    ControllerEntry("proportional", "Proportional state feedback", "Sec. IV-A, V-A; Eq. 11-19"),
    ControllerEntry("istr", "Indirect self-tuning regulator", "Sec. IV-B, V-B; Eq. 20-29, 60-62"),
    ControllerEntry("mrac_fsf", "MRAC, full state feedback",
                    "Sec. IV-C, V-C; Eq. 30-43; Table II"),
    ControllerEntry("mrac_of", "MRAC, output feedback (augmented error)",
                    "Sec. IV-D, V-D; Eq. 44-57; Table III"),
    ControllerEntry("mrac_dr", "MRAC with disturbance rejection",
                    "Sec. IV-E, V-E; Eq. 58-59; Table IV"),
    ControllerEntry("mrac_cl", "MRAC with concurrent learning (history stack)",
                    "beyond the paper: Eq. 43 plus recorded data (Chowdhary & Johnson 2011)",
                    in_paper=False),
    ControllerEntry("lqr", "LQR on the voltage model (Quanser's baseline)",
                    "beyond the paper: Quanser's shipped controller on the rig model",
                    in_paper=False),
)

#: Controller names, in registry order.
CONTROLLER_NAMES: tuple[str, ...] = tuple(c.name for c in CONTROLLERS)

#: The paper's controllers (symbolic gain tables, claims), in registry order.
PAPER_CONTROLLER_NAMES: tuple[str, ...] = tuple(c.name for c in CONTROLLERS if c.in_paper)

#: Plant kinds the simulator builds (:mod:`sim.plants`): Eq. 6, its linearization Eq. 10 and
#: the voltage-driven rig (:mod:`sim.rig`: amplifier limits, delay, encoders).
PLANT_KINDS: tuple[str, ...] = ("nonlinear", "linear", "rig")


def controller_entry(name: str) -> ControllerEntry:
    """The registry entry of controller ``name``.

    Raises
    ------
    ValueError
        ``name`` is not a registered controller.
    """
    for c in CONTROLLERS:
        if c.name == name:
            return c
    raise ValueError(f"controller: must be one of {', '.join(map(repr, CONTROLLER_NAMES))}, "
                     f"got {name!r}")


def design_module(name: str):
    """The numeric-design module :mod:`design.designs.<name>` (SymPy-free)."""
    return importlib.import_module(f"design.designs.{controller_entry(name).name}")


def law_module(name: str):
    """The simulator's control-law module :mod:`sim.controllers.<name>` (imports CasADi)."""
    return importlib.import_module(f"sim.controllers.{controller_entry(name).name}")
