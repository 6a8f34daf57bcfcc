"""One codegen spec per generated module: ``design/codegen/specs/<name>.py`` defines ``spec()``
(cached), the :class:`~design.codegen.base.ModuleSpec` of ``generated/<name>.py``.

A controller's spec is found through the registry (:func:`design.registry.codegen_spec`), the
support modules' through :mod:`design.codegen.table`.
"""
