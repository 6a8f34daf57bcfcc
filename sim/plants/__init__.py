"""The plants room: what the controller acts on, each with its actuator and sensor.

``body``  the rigid body of the paper (Eq. 6) and its linearization (Eq. 10) in torques, and
          :func:`plant_setup`, the one way to build a plant of any kind of
          :data:`design.registry.PLANT_KINDS`
``rig``   the voltage-driven Quanser rig: motor mixing, amplifier limits, motor lag, delay,
          encoders

The public names of ``body`` are re-exported here (loaded on first access).
"""

from __future__ import annotations

import importlib

_EXPORTS = ("STATE_NAMES", "INPUT_NAMES", "DISTURBANCE_NAMES", "PLANT_KINDS", "PARAMETER_NAMES",
            "nonlinear_plant", "linear_plant", "PlantSetup", "plant_setup")

__all__ = list(_EXPORTS)


def __getattr__(name: str):
    if name in _EXPORTS:
        value = getattr(importlib.import_module(f"{__name__}.body"), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__():
    return sorted(set(globals()) | set(__all__))
