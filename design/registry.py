"""The one registry of controllers and plants; every other list is derived from it.

A :class:`ControllerEntry` names a controller and locates its parts.  Each part is a dotted
path (``"pkg.module"`` or ``"pkg.module:attribute"``) or the object itself; by default they
follow the naming convention of the package, for a controller named ``c``:

* ``derive``   -- :mod:`derive.c`, its symbolic derivation (pure SymPy);
* ``design``   -- :mod:`design.designs.c`, its parameter section and numeric design
  (SymPy-free: ``SECTION`` schema, ``Params`` dataclass, the per-axis design dataclass,
  ``design()``, ``true_values()``, ``control_period()``; optionally ``DEFAULTS``, the section's
  values when a parameter file has none, and ``SCENARIO``, its default scenario record);
* ``generated`` -- the module name ``generated.c``, emitted arithmetic written by
  ``hover-design generate`` (file ``c.py`` of the generated directory);
* ``codegen``  -- ``design.codegen.specs.c:spec``, the builder of that module's codegen spec;
* ``law``      -- :mod:`sim.controllers.c`, the control law (the simulator's side, with its
  ``FIGURES`` catalogue).

CLI choices, parameter-schema sections, gain-table variants, scenarios, figure catalogue,
codegen specs and the package indexes are read from here, so a controller is added by one
:func:`register` call (one entry in :data:`BUILTIN_CONTROLLERS` for the package's own, or
:func:`registered` in a test).

A :class:`PlantEntry` names a plant and the module that builds it (dotted path).  The hover's
plants (``hover=True``: the three axes of Eq. 7-9, run by the controllers above) are the
``--plant`` choices (:data:`PLANT_KINDS`); the others are small user-defined plants (the
field's benchmark problems, :mod:`sim.studies.benchmarks`), each one file whose module gives
``plant(**parameters)`` (a python-control system), ``DEFAULTS`` (its parameters) and
``SCENARIOS`` (its scenario records, run by ``hover-sim run``; :mod:`sim.studies.plant_scenarios`).
A plant is added by :func:`register_plant` (:func:`registered` in a test).
This module imports nothing heavy (no SymPy, NumPy or CasADi).
"""

from __future__ import annotations

import contextlib
import importlib
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, Callable, Iterator

__all__ = [
    "ControllerEntry",
    "RegistryError",
    "BUILTIN_CONTROLLERS",
    "CONTROLLERS",
    "CONTROLLER_NAMES",
    "PAPER_CONTROLLER_NAMES",
    "PLANT_KINDS",
    "PlantEntry",
    "BUILTIN_PLANTS",
    "plants",
    "plant_names",
    "hover_plant_names",
    "plant_entry",
    "register_plant",
    "unregister_plant",
    "plant_module",
    "plant_defaults",
    "plant_scenarios",
    "controllers",
    "controller_names",
    "paper_controller_names",
    "controller_entry",
    "register",
    "unregister",
    "registered",
    "generation",
    "resolve",
    "derive_module",
    "design_module",
    "generated_module",
    "codegen_spec",
    "law_module",
    "section_defaults",
    "default_scenario",
    "figures",
]


class RegistryError(ValueError):
    """A controller entry is invalid, a name is taken or unknown, or a part cannot be found."""


_MISSING = object()


def resolve(ref) -> Any:
    """The object a part reference names.

    Parameters
    ----------
    ref : str or object
        ``"pkg.module"`` (the module), ``"pkg.module:attr"`` (an attribute of it, dotted
        attributes allowed) or any other object (returned as is).

    Raises
    ------
    RegistryError
        The module cannot be imported or has no such attribute.
    """
    if not isinstance(ref, str):
        return ref
    module_name, _, attr = ref.partition(":")
    try:
        obj = importlib.import_module(module_name)
    except ImportError as exc:
        raise RegistryError(f"{ref}: cannot import module {module_name!r} ({exc})") from exc
    for part in filter(None, attr.split(".")):
        value = getattr(obj, part, _MISSING)
        if value is _MISSING:
            raise RegistryError(f"{ref}: module {module_name!r} has no attribute {attr!r}")
        obj = value
    return obj


@dataclass(frozen=True)
class ControllerEntry:
    """One controller variant, and where its parts are.

    Attributes
    ----------
    name : str
        Identifier: parameter section, scenario controller name, CLI choice.
    title : str
        Human-readable title (tables, figures, reports).
    paper : str
        Where the paper treats it (sections, equations, tables).
    in_paper : bool
        One of the paper's controllers (it then has symbolic gain tables in
        :mod:`design.gains`, claims in the report and runs in ``hover-sim paper``).
    derive, design, law, codegen, defaults, scenario, figures : str or object or None
        The parts (see the module docstring): a dotted path ``"module"`` /
        ``"module:attr"`` or the object; None means the convention's default
        (``derive.<name>``, ``design.designs.<name>``, ``sim.controllers.<name>``,
        ``design.codegen.specs.<name>:spec``, the design module's ``DEFAULTS`` and
        ``SCENARIO`` when it has them, the law module's ``FIGURES``).
    generated : str or None
        Dotted module name of the emitted arithmetic; None means ``generated.<name>``.  Its
        last component is the file name ``hover-design generate`` writes.
    """

    name: str
    title: str
    paper: str = ""
    in_paper: bool = True
    derive: Any = None
    design: Any = None
    generated: str | None = None
    law: Any = None
    codegen: Any = None
    defaults: Any = None
    scenario: Any = None
    figures: Any = None

    def __post_init__(self):
        if not isinstance(self.name, str) or not self.name.isidentifier():
            raise RegistryError(f"name: expected a Python identifier, got {self.name!r}")
        if self.generated is not None and not (
                isinstance(self.generated, str)
                and all(p.isidentifier() for p in self.generated.split("."))):
            raise RegistryError(f"{self.name}.generated: expected a dotted module name, got "
                                f"{self.generated!r}")

    # ------------------------------------------------------------------ references
    def ref(self, part: str):
        """The reference of ``part`` (the default path when the entry leaves it None)."""
        value = getattr(self, part)
        if value is not None:
            return value
        n = self.name
        return {"derive": f"derive.{n}", "design": f"design.designs.{n}",
                "generated": f"generated.{n}", "law": f"sim.controllers.{n}",
                "codegen": f"design.codegen.specs.{n}:spec"}.get(part)

    @property
    def generated_name(self) -> str:
        """Dotted module name of the emitted arithmetic."""
        return self.ref("generated")

    @property
    def generated_file(self) -> str:
        """File name of the emitted module in the generated directory, e.g. ``"istr.py"``."""
        return self.generated_name.rsplit(".", 1)[-1] + ".py"

    @property
    def spec_name(self) -> str:
        """Name of the codegen module spec (the generated file's stem)."""
        return self.generated_name.rsplit(".", 1)[-1]


#: The five controllers of the paper, in its order, then concurrent learning and Quanser's LQR.
BUILTIN_CONTROLLERS: tuple[ControllerEntry, ...] = (
    ControllerEntry("proportional", "Proportional state feedback", "Sec. IV-A, V-A; Eq. 11-19",
                    derive="derive.placement"),
    ControllerEntry("istr", "Indirect self-tuning regulator", "Sec. IV-B, V-B; Eq. 20-29, 60-62",
                    derive="derive.diophantine"),
    ControllerEntry("mrac_fsf", "MRAC, full state feedback",
                    "Sec. IV-C, V-C; Eq. 30-43; Table II", derive="derive.mrac"),
    ControllerEntry("mrac_of", "MRAC, output feedback (augmented error)",
                    "Sec. IV-D, V-D; Eq. 44-57; Table III", derive="derive.mrac_output"),
    ControllerEntry("mrac_dr", "MRAC with disturbance rejection",
                    "Sec. IV-E, V-E; Eq. 58-59; Table IV", derive="derive.disturbance"),
    ControllerEntry("mrac_cl", "MRAC with concurrent learning (history stack)",
                    "beyond the paper: Eq. 43 plus recorded data (Chowdhary & Johnson 2011)",
                    in_paper=False, derive="derive.mrac_cl"),
    ControllerEntry("lqr", "LQR on the voltage model (Quanser's baseline)",
                    "beyond the paper: Quanser's shipped controller on the rig model",
                    in_paper=False, derive="derive.rig"),
)

_entries: list[ControllerEntry] = list(BUILTIN_CONTROLLERS)
_generation = [0]


def generation() -> int:
    """A counter bumped by every :func:`register` / :func:`unregister` (for caches)."""
    return _generation[0]


def controllers() -> tuple[ControllerEntry, ...]:
    """The registered entries, in registry order (the package's, then added ones)."""
    return tuple(_entries)


def controller_names() -> tuple[str, ...]:
    """Registered controller names, in registry order."""
    return tuple(c.name for c in _entries)


def paper_controller_names() -> tuple[str, ...]:
    """The paper's controllers (symbolic gain tables, claims), in registry order."""
    return tuple(c.name for c in _entries if c.in_paper)


class _Live(Sequence):
    """A read-only tuple-like view that reads the registry at every use."""

    def __init__(self, read: Callable[[], tuple], doc: str):
        self._read = read
        self.__doc__ = doc

    def __getitem__(self, i):
        return self._read()[i]

    def __len__(self):
        return len(self._read())

    def __iter__(self) -> Iterator:
        return iter(self._read())

    def __contains__(self, item) -> bool:
        return item in self._read()

    def __eq__(self, other) -> bool:
        if isinstance(other, _Live):
            other = tuple(other)
        return self._read() == (tuple(other) if isinstance(other, (list, tuple)) else other)

    def __hash__(self):
        return hash(self._read())

    def __add__(self, other):
        return self._read() + tuple(other)

    def __radd__(self, other):
        return tuple(other) + self._read()

    def __repr__(self) -> str:
        return repr(self._read())


#: Registered controllers (a live view of :func:`controllers`).
CONTROLLERS = _Live(controllers, "Registered controller entries, in registry order.")
#: Controller names, in registry order (a live view of :func:`controller_names`).
CONTROLLER_NAMES = _Live(controller_names, "Registered controller names, in registry order.")
#: The paper's controllers, in registry order (a live view of :func:`paper_controller_names`).
PAPER_CONTROLLER_NAMES = _Live(paper_controller_names,
                               "The paper's controller names, in registry order.")

@dataclass(frozen=True)
class PlantEntry:
    """One plant, and the module that builds it.

    Attributes
    ----------
    name : str
        Identifier: a scenario's ``plant``, a ``--plant`` choice (hover plants).
    title : str
        Human-readable title.
    module : str or object
        The module that builds it, as a dotted path (``"pkg.module"``) or the module itself.
        A user plant's module gives ``plant(**parameters)`` (a continuous python-control
        ``StateSpace`` or ``NonlinearIOSystem``, run through
        :func:`sim.export.pycontrol.plant_from_control`), optionally ``DEFAULTS`` (its
        parameters) and ``SCENARIOS`` (``{id: record}``, see
        :mod:`sim.studies.plant_scenarios`).  The hover plants' modules are
        :mod:`sim.plants.body` and :mod:`sim.plants.rig` (built by
        :func:`sim.plants.plant_setup`).
    defaults : dict or str or None
        Default parameters (a dict or a dotted path to one); None: the module's ``DEFAULTS``
        (none: ``{}``).
    hover : bool
        A plant of the hover's three axes (state Eq. 7, torques Eq. 8, wind Eq. 9): the
        registry's controllers run on it and it is a ``--plant`` choice.
    source : str
        Where the plant comes from (paper equation, literature reference).
    """

    name: str
    title: str
    module: Any
    defaults: Any = None
    hover: bool = False
    source: str = ""

    def __post_init__(self):
        if not isinstance(self.name, str) or not self.name.isidentifier():
            raise RegistryError(f"name: expected a Python identifier, got {self.name!r}")


#: The hover's plants (Eq. 6, its linearization Eq. 10, the voltage-driven rig), then the
#: field's benchmark problems, each a small user-defined plant in one file.
BUILTIN_PLANTS: tuple[PlantEntry, ...] = (
    PlantEntry("nonlinear", "Nonlinear hover dynamics", "sim.plants.body", hover=True,
               source="Eq. 6 (gyroscopic coupling)"),
    PlantEntry("linear", "Hover linearization", "sim.plants.body", hover=True,
               source="Eq. 10 (three double integrators)"),
    PlantEntry("rig", "Voltage-driven rig model", "sim.plants.rig", hover=True,
               source="beyond the paper: motors, amplifier limits, delay, encoders"),
    PlantEntry("astrom_wittenmark", "First-order plant b/(s + a)",
               "sim.studies.benchmarks.astrom_wittenmark",
               source="Astrom & Wittenmark, Adaptive Control, Examples 5.2 and 5.7"),
    PlantEntry("rohrs", "Rohrs' plant with unmodelled dynamics", "sim.studies.benchmarks.rohrs",
               source="Rohrs, Valavani, Athans & Stein 1985"),
    PlantEntry("wing_rock", "Wing-rock roll dynamics", "sim.studies.benchmarks.wing_rock",
               source="Monahemi & Krstic 1996; Chowdhary & Johnson 2011"),
)

_plants: list[PlantEntry] = list(BUILTIN_PLANTS)


def plants() -> tuple[PlantEntry, ...]:
    """The registered plant entries, in registry order."""
    return tuple(_plants)


def plant_names() -> tuple[str, ...]:
    """Every registered plant name, in registry order."""
    return tuple(p.name for p in _plants)


def hover_plant_names() -> tuple[str, ...]:
    """The hover's plant names (``hover=True``), in registry order: the ``--plant`` choices."""
    return tuple(p.name for p in _plants if p.hover)


#: Plant kinds the hover's scenarios run on (:mod:`sim.plants`): Eq. 6, its linearization
#: Eq. 10 and the voltage-driven rig (:mod:`sim.plants.rig`); a live view of
#: :func:`hover_plant_names`.
PLANT_KINDS = _Live(hover_plant_names, "The hover's plant kinds, in registry order.")


def plant_entry(name: str) -> PlantEntry:
    """The registry entry of plant ``name``.

    Raises
    ------
    RegistryError
        ``name`` is not a registered plant.
    """
    for p in _plants:
        if p.name == name:
            return p
    raise RegistryError(f"plant: must be one of {', '.join(map(repr, plant_names()))}, "
                        f"got {name!r}")


def register_plant(entry: PlantEntry) -> PlantEntry:
    """Add a plant to the registry (after the registered ones); returns ``entry``.

    Raises
    ------
    TypeError
        ``entry`` is not a PlantEntry.
    RegistryError
        Its name is taken.
    """
    if not isinstance(entry, PlantEntry):
        raise TypeError(f"entry: expected a PlantEntry, got {type(entry).__name__}")
    if entry.name in plant_names():
        raise RegistryError(f"{entry.name}: plant name already taken in the registry")
    _plants.append(entry)
    _generation[0] += 1
    return entry


def unregister_plant(name: str) -> PlantEntry:
    """Remove plant ``name`` and return its entry (:class:`RegistryError` if unknown)."""
    entry = plant_entry(name)
    _plants.remove(entry)
    _generation[0] += 1
    return entry


def plant_module(name: str):
    """The module that builds plant ``name``."""
    return resolve(plant_entry(name).module)


def plant_defaults(name: str) -> dict:
    """Default parameters of plant ``name``: the entry's ``defaults``, else its module's
    ``DEFAULTS``, else ``{}``."""
    entry = plant_entry(name)
    if entry.defaults is not None:
        return dict(resolve(entry.defaults))
    return dict(getattr(plant_module(name), "DEFAULTS", None) or {})


def plant_scenarios() -> dict[str, tuple[str, dict]]:
    """The scenarios of the user-defined plants: ``{id: (plant name, record)}``, in registry
    order (each module's ``SCENARIOS``; the hover's plants have theirs in the parameter file).

    Raises
    ------
    RegistryError
        Two plants give the same scenario id.
    """
    out: dict[str, tuple[str, dict]] = {}
    for p in _plants:
        if p.hover:
            continue
        for sid, record in (getattr(plant_module(p.name), "SCENARIOS", None) or {}).items():
            if sid in out:
                raise RegistryError(f"scenario {sid!r}: given by plants {out[sid][0]!r} and "
                                    f"{p.name!r}")
            out[sid] = (p.name, dict(record))
    return out

# Names a controller cannot take: the common sections of a parameter file.
_RESERVED = frozenset({"plant", "reference", "simulation", "rig", "robust", "montecarlo",
                       "scenario", "controller", "controllers", "scenarios", "source"})


def register(entry: ControllerEntry) -> ControllerEntry:
    """Add a controller to the registry (after the registered ones).

    Parameters
    ----------
    entry : ControllerEntry

    Returns
    -------
    ControllerEntry
        ``entry``.

    Raises
    ------
    TypeError
        ``entry`` is not a ControllerEntry.
    RegistryError
        Its name is taken (by a controller or a common parameter section), or its generated
        module file collides with another's.
    """
    if not isinstance(entry, ControllerEntry):
        raise TypeError(f"entry: expected a ControllerEntry, got {type(entry).__name__}")
    if entry.name in controller_names() or entry.name in _RESERVED:
        raise RegistryError(f"{entry.name}: name already taken in the registry")
    if entry.generated_file in {c.generated_file for c in _entries}:
        raise RegistryError(f"{entry.name}: generated module file {entry.generated_file} is "
                            "another controller's")
    _entries.append(entry)
    _generation[0] += 1
    return entry


def unregister(name: str) -> ControllerEntry:
    """Remove controller ``name`` (added by :func:`register`) and return its entry.

    Raises
    ------
    RegistryError
        ``name`` is not registered.
    """
    entry = controller_entry(name)
    _entries.remove(entry)
    _generation[0] += 1
    return entry


@contextlib.contextmanager
def registered(entry: ControllerEntry | PlantEntry):
    """Context manager: ``entry`` (a controller or a plant) is registered inside the block and
    removed on exit.

    Example
    -------
    >>> with registered(ControllerEntry("pd", "PD", design="tests.pd:design")):  # doctest: +SKIP
    ...     design_for("pd", params)
    >>> with registered(PlantEntry("tank", "Tank", "tests.tank")):  # doctest: +SKIP
    ...     main(["run", "tank_step"])
    """
    store = _plants if isinstance(entry, PlantEntry) else _entries
    (register_plant if isinstance(entry, PlantEntry) else register)(entry)
    try:
        yield entry
    finally:
        if entry in store:
            store.remove(entry)
            _generation[0] += 1


def controller_entry(name: str) -> ControllerEntry:
    """The registry entry of controller ``name``.

    Raises
    ------
    ValueError
        ``name`` is not a registered controller (a :class:`RegistryError`).
    """
    for c in _entries:
        if c.name == name:
            return c
    raise RegistryError(f"controller: must be one of {', '.join(map(repr, controller_names()))}, "
                        f"got {name!r}")


def _part(name: str, part: str):
    return resolve(controller_entry(name).ref(part))


def derive_module(name: str):
    """The symbolic-derivation module of controller ``name`` (pure SymPy)."""
    return _part(name, "derive")


def design_module(name: str):
    """The numeric-design module of controller ``name`` (SymPy-free)."""
    return _part(name, "design")


def generated_module(name: str):
    """The emitted-arithmetic module of controller ``name`` (imports nothing)."""
    return resolve(controller_entry(name).generated_name)


def codegen_spec(name: str) -> Callable:
    """The builder of the codegen module spec of controller ``name`` (imports SymPy when
    called)."""
    return _part(name, "codegen")


def law_module(name: str):
    """The simulator's control-law module of controller ``name`` (imports CasADi)."""
    return _part(name, "law")


def section_defaults(name: str) -> dict | None:
    """Values of controller ``name``'s parameter section used when a file has none: the
    entry's ``defaults``, else its design module's ``DEFAULTS``, else None."""
    entry = controller_entry(name)
    if entry.defaults is not None:
        return dict(resolve(entry.defaults))
    value = getattr(design_module(name), "DEFAULTS", None)
    return None if value is None else dict(value)


def default_scenario(name: str) -> dict | None:
    """A ``[scenario.<name>]`` table for controller ``name`` used when a parameter file runs
    no scenario of it: the entry's ``scenario``, else its design module's ``SCENARIO``, else
    None."""
    entry = controller_entry(name)
    if entry.scenario is not None:
        return dict(resolve(entry.scenario))
    value = getattr(design_module(name), "SCENARIO", None)
    return None if value is None else dict(value)


def figures(name: str) -> tuple:
    """The figure catalogue ``((kind, axes), ...)`` of controller ``name``: the entry's
    ``figures``, else its law module's ``FIGURES``."""
    entry = controller_entry(name)
    if entry.figures is not None:
        return tuple(resolve(entry.figures))
    return tuple(law_module(name).FIGURES)
