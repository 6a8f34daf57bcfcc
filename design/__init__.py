"""Design layer of hover-adaptive: parameter sets, gain tables, emitted code and the CLI.

Importing :mod:`design` is cheap: submodules load on first use, and only
:mod:`design.parameters` is needed by the simulator (it imports neither SymPy nor NumPy).
"""

from __future__ import annotations

import importlib

__all__ = ["parameters", "gains", "errata", "codegen", "derivations", "cli"]


def __getattr__(name: str):
    if name in __all__:
        return importlib.import_module(f"{__name__}.{name}")
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
