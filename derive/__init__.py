"""Symbolic core of hover-adaptive: every model, design and adaptation law, derived with SymPy.

Pure SymPy: importing :mod:`derive` (or any submodule) never loads NumPy or CasADi.
Submodules (one topic each; ``__all__`` lists the modules present) are loaded on first
attribute access:

``rigid_body``  Euler's equation and the nonlinear model (Eq. 1-6)
``linearize``   hover linearization, decoupled axes, transfer functions (Eq. 10-17, 44)
``specs``       PO/Ts <-> zeta, wn, poles; reference models (Eq. 11-12, 22-23, 32, 46)
``sampling``    exact zero-order-hold discretization and pulse transfer functions (Eq. 20-21)
``placement``   state-feedback pole placement (Eq. 13-19)
``diophantine`` Diophantine solver, minimum-degree pole placement, output-feedback RST (Eq. 24-29, 47-50)
``estimation``  recursive least squares for the indirect STR (Eq. 60-62)
``mrac``        full-state MRAC, error equation, Lyapunov design (Eq. 30-43)
``mrac_output`` output-feedback MRAC with augmented error (Eq. 44-57)
``disturbance`` disturbance estimation and rejection, input low-pass (Eq. 58-59)
``rig``         motor voltages, mixing and allocation, the voltage-driven rig model
``robust_adaptation`` sigma/e-modification, dead zone, projection, RLS trace bound and resetting
``catalog``     every result labelled with its equation number (``hover-design derive``)
"""

from __future__ import annotations

import importlib
import pkgutil

#: The submodules present in the package (public names, sorted): a new ``derive/<name>.py``
#: is listed with no edit here.
__all__ = sorted(m.name for m in pkgutil.iter_modules(__path__) if not m.name.startswith("_"))


def __getattr__(name: str):
    if name in __all__:
        return importlib.import_module(f"{__name__}.{name}")
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
