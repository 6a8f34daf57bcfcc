"""Which module specs exist, in the order of the ``generated`` package listing.

The package's support modules that belong to no single controller (the plant models, the rig,
the design-time specs; the robust adaptation laws several controllers share) are listed here;
every controller's spec is found through the registry (:func:`design.registry.codegen_spec`,
by default ``design.codegen.specs.<name>:spec``), so a registered controller's module is
generated with no edit here.  Order: :data:`SUPPORT_FIRST`, the controllers in registry order,
:data:`SUPPORT_LAST`.
"""

from __future__ import annotations

from collections.abc import Mapping

from design import registry

__all__ = ["SUPPORT_FIRST", "SUPPORT_LAST", "MODULE_SPECS", "MODULES", "module_specs"]

#: Support modules listed before the controllers: ``name -> builder reference``.
SUPPORT_FIRST = {
    "plant": "design.codegen.specs.plant:spec",
    "rig": "design.codegen.specs.rig:spec",
    "specs": "design.codegen.specs.specs:spec",
}

#: Support modules listed after the controllers.
SUPPORT_LAST = {
    "robust_adaptation": "design.codegen.specs.robust_adaptation:spec",
    "saturation": "design.codegen.specs.saturation:spec",
}


def module_specs() -> dict:
    """Module name -> ModuleSpec builder (cached), in the order of the package listing."""
    out = {name: registry.resolve(ref) for name, ref in SUPPORT_FIRST.items()}
    for entry in registry.controllers():
        out[entry.spec_name] = registry.resolve(entry.ref("codegen"))
    out.update({name: registry.resolve(ref) for name, ref in SUPPORT_LAST.items()})
    return out


class _LiveSpecs(Mapping):
    """:func:`module_specs` as a mapping read at every use (follows the registry)."""

    def __getitem__(self, name):
        return module_specs()[name]

    def __iter__(self):
        return iter(module_specs())

    def __len__(self):
        return len(module_specs())

    def __contains__(self, name):
        return name in module_specs()

    def __repr__(self):
        return f"MODULE_SPECS({list(module_specs())})"


class _LiveBuilders(Mapping):
    """Module name -> builder returning that module's source text (follows the registry)."""

    def __getitem__(self, name):
        builder = module_specs()[name]

        def build() -> str:
            from design.codegen.render import render_module

            return render_module(builder())

        build.__name__ = f"build_{name}"
        build.__doc__ = f"Source of ``generated/{name}.py``."
        return build

    def __iter__(self):
        return iter(module_specs())

    def __len__(self):
        return len(module_specs())

    def __contains__(self, name):
        return name in module_specs()


#: Module name -> ModuleSpec builder (cached), in the order of the package listing.
MODULE_SPECS = _LiveSpecs()

#: Module name -> builder returning the module's source text.
MODULES = _LiveBuilders()
