"""Numeric designs (SymPy-free): every number a control law needs, per controller and axis.

One module per registered controller (:data:`design.registry.CONTROLLERS`); each declares its
parameter section (``SECTION``, ``Params``), its per-axis design dataclass and
``design(params) -> Design``, computed through the emitted arithmetic of :mod:`generated`.
The symbolic gain tables of :mod:`design.gains` are these numbers' oracle in the tests.
"""

from __future__ import annotations

from design.designs._base import AxisDesign, Design
from design.registry import CONTROLLER_NAMES, design_module

__all__ = ["AxisDesign", "Design", "design_for", "design_all"]


def design_for(controller: str, params) -> Design:
    """The numeric :class:`Design` of ``controller`` for a parameter set.

    Parameters
    ----------
    controller : str
        A registered controller name (:data:`design.registry.CONTROLLER_NAMES`).
    params : design.parameters.ParameterSet

    Raises
    ------
    ValueError
        Unknown controller.
    design.parameters.ConfigError
        The arithmetic of the design fails on these values (overflow, division by zero, a
        non-finite design number): the message names the section, its values and the failure.
    """
    from design.parameters import ConfigError, ParameterSet

    if not isinstance(params, ParameterSet):
        raise TypeError(f"params: expected a design.parameters.ParameterSet, got "
                        f"{type(params).__name__}")
    module = design_module(controller)
    try:
        return module.design(params)
    except ConfigError:
        raise
    except (ArithmeticError, ValueError) as exc:
        section = params.controller(controller)
        keys = ", ".join(f"{controller}.{k} = {getattr(section, k)!r}" for k in module.SECTION)
        raise ConfigError([f"{controller}: the design cannot be computed from {keys} "
                           f"(simulation.rate_hz = {params.simulation.rate_hz!r}): "
                           f"{' '.join(str(exc).split()) or type(exc).__name__}"],
                          source=params.source) from exc


def design_all(params) -> dict[str, Design]:
    """``{controller: Design}`` for every registered controller."""
    return {name: design_for(name, params) for name in CONTROLLER_NAMES}
