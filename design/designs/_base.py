"""Shared behaviour of the numeric designs: per-axis dataclasses, flattening to a vector.

A numeric design is what a control law needs, as plain floats: a frozen :class:`Design` holding
one per-axis dataclass (a subclass of :class:`AxisDesign`) for pitch, roll and yaw.  Fields
marked ``structural`` (strings such as the MRAC ``psi`` choice, or the STR period ``h``) fix
the shape of the simulated loop; every other number is a *run-time parameter*: the simulator
builds the loop once on symbols for them (:meth:`AxisDesign.symbolic`) and receives their
values (:meth:`Design.vector`) at every run, so a gain from any source can be simulated
without rebuilding.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields, replace
from typing import Any, Callable

from design.schema import AXES

__all__ = ["AxisDesign", "Design", "number", "structural", "informational"]


def number(**meta):
    """A run-time numeric field (float or nested tuples of floats)."""
    return field(metadata={"role": "number", **meta})


def structural(**meta):
    """A field that fixes the loop's structure (not a run-time parameter)."""
    return field(metadata={"role": "structural", **meta})


def informational(**meta):
    """A number shown in tables (specs, derived values) that the law does not read."""
    return field(metadata={"role": "info", **meta})


def _flatten(name: str, value, out: list) -> None:
    if isinstance(value, tuple):
        for i, v in enumerate(value):
            _flatten(f"{name}[{i}]", v, out)
    else:
        out.append((name, value))


def _rebuild(value, it):
    if isinstance(value, tuple):
        return tuple(_rebuild(v, it) for v in value)
    return next(it)


def _shape(value):
    """Nesting of tuples/lists (their lengths), ``()`` for a scalar or a nested design."""
    if isinstance(value, (tuple, list)):
        return (len(value),) + tuple(_shape(v) for v in value)
    return ()


def _plain(value):
    if isinstance(value, tuple):
        return [_plain(v) for v in value]
    if isinstance(value, AxisDesign):
        return value.to_dict()
    return value


@dataclass(frozen=True)
class AxisDesign:
    """Base class of the per-axis designs; ``axis`` is 'pitch', 'roll' or 'yaw'."""

    axis: str = structural()

    # ----------------------------------------------------------------------------- views
    def to_dict(self) -> dict[str, Any]:
        """Plain JSON-able dict (tuples as lists)."""
        return {f.name: _plain(getattr(self, f.name)) for f in fields(self)}

    def _number_fields(self):
        return [f for f in fields(self) if f.metadata.get("role") == "number"]

    def parameters(self) -> list[tuple[str, float]]:
        """Run-time parameters ``[(name, value), ...]``, tuples flattened (``'K[0]'``)."""
        out: list = []
        for f in self._number_fields():
            value = getattr(self, f.name)
            if isinstance(value, AxisDesign):
                out += [(f"{f.name}.{n}", v) for n, v in value.parameters()]
            else:
                _flatten(f.name, value, out)
        return out

    def structure(self) -> tuple:
        """The structural fields' values (with nested designs'); equal structure = same loop."""
        out = []
        for f in fields(self):
            value = getattr(self, f.name)
            if isinstance(value, AxisDesign):
                out.append(value.structure())
            elif f.metadata.get("role") == "structural" and f.name != "axis":
                out.append((f.name, value))
        return tuple(out)

    def symbolic(self, make: Callable[[str], Any]):
        """The same design with every run-time number replaced by ``make(name)``.

        The control laws of :mod:`sim.controllers` read a design's fields; built on the
        symbolic copy they become functions of the run-time parameters.
        """
        changes = {}
        for f in self._number_fields():
            value = getattr(self, f.name)
            if isinstance(value, AxisDesign):
                changes[f.name] = value.symbolic(lambda n, p=f.name: make(f"{p}.{n}"))
            else:
                flat: list = []
                _flatten(f.name, value, flat)
                it = iter([make(n) for n, _ in flat])
                changes[f.name] = _rebuild(value, it)
        return replace(self, **changes)

    def check_finite(self) -> None:
        """Raise ValueError naming the first non-finite run-time number."""
        for name, value in self.parameters():
            if not (isinstance(value, (int, float)) and math.isfinite(value)):
                raise ValueError(f"{self.axis}.{name}: the design gives a non-finite value "
                                 f"{value!r}")


@dataclass(frozen=True)
class Design:
    """Numeric design of one controller: ``axes`` = (pitch, roll, yaw) per-axis designs.

    Attributes
    ----------
    controller : str
        Registry name (:data:`design.registry.CONTROLLER_NAMES`).
    axes : tuple of AxisDesign
        One per axis, in the order of :data:`design.schema.AXES`.
    source : str
        Where the numbers came from (parameter-set source, or a note after :meth:`replace`).
    """

    controller: str
    axes: tuple
    source: str = ""

    def __post_init__(self):
        if len(self.axes) != len(AXES) or tuple(a.axis for a in self.axes) != AXES:
            raise ValueError(f"axes: expected one design per axis {AXES}, got "
                             f"{tuple(getattr(a, 'axis', a) for a in self.axes)}")
        for a in self.axes:
            a.check_finite()

    def __getitem__(self, axis: str) -> AxisDesign:
        if axis not in AXES:
            raise KeyError(f"axis: must be one of {AXES}, got {axis!r}")
        return self.axes[AXES.index(axis)]

    def replace(self, *, axis: str | None = None, **changes) -> "Design":
        """A copy with fields changed on one axis (``axis='pitch'``) or on all (``None``).

        Example: ``design.replace(axis='yaw', gamma=(20.0, 20.0, 20.0))``.

        Raises
        ------
        ValueError
            ``axis`` unknown, or a changed field does not exist, changes its shape or gives a
            non-finite value.
        """
        if axis is not None and axis not in AXES:
            raise ValueError(f"axis: must be one of {AXES} or None, got {axis!r}")
        names = {f.name for f in fields(self.axes[0])}
        bad = sorted(set(changes) - names)
        if bad:
            raise ValueError(f"changes: {self.controller} designs have no field(s) {bad}; "
                             f"fields: {sorted(names)}")
        old = self.axes[0]
        for key, value in changes.items():
            if _shape(value) != _shape(getattr(old, key)):
                raise ValueError(f"{key}: expected the shape of the design's value "
                                 f"{_plain(getattr(old, key))!r}, got {value!r}")
        new = tuple(replace(a, **changes) if axis in (None, a.axis) else a for a in self.axes)
        what = ", ".join(f"{k}" for k in changes)
        return Design(self.controller, new, f"{self.source} with {what} changed"
                      f"{'' if axis is None else ' on ' + axis}")

    def to_dict(self) -> dict[str, Any]:
        """``{axis: axis_design.to_dict()}``."""
        return {a.axis: a.to_dict() for a in self.axes}

    def structure(self) -> tuple:
        """Structural fields per axis (loops are cached and reused per structure)."""
        return (self.controller,) + tuple(a.structure() for a in self.axes)

    def parameter_names(self) -> tuple[str, ...]:
        """Names ``'<axis>.<field>[i]'`` of :meth:`vector`."""
        return tuple(f"{a.axis}.{n}" for a in self.axes for n, _ in a.parameters())

    def vector(self) -> tuple[float, ...]:
        """The run-time parameters of all axes, in :meth:`parameter_names` order."""
        return tuple(float(v) for a in self.axes for _, v in a.parameters())
