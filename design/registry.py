"""The one registry of controllers and plant kinds; every other list is derived from it.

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
:func:`registered` in a test).  This module imports nothing heavy (no SymPy, NumPy or CasADi).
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

#: Plant kinds the simulator builds (:mod:`sim.plants`): Eq. 6, its linearization Eq. 10 and
#: the voltage-driven rig (:mod:`sim.rig`: amplifier limits, delay, encoders).
PLANT_KINDS: tuple[str, ...] = ("nonlinear", "linear", "rig")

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
def registered(entry: ControllerEntry):
    """Context manager: ``entry`` is registered inside the block and removed on exit.

    Example
    -------
    >>> with registered(ControllerEntry("pd", "PD", design="tests.pd:design")):  # doctest: +SKIP
    ...     design_for("pd", params)
    """
    register(entry)
    try:
        yield entry
    finally:
        if entry in _entries:
            _entries.remove(entry)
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
