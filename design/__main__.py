"""``python -m design``: the ``hover-design`` command line.

A launcher, not a module of the design layer (nothing imports it): it runs the command layer's
:mod:`sim.commands.hover_design`, which serves every subcommand, ``tune`` and ``generate --c``
included.  ``tests/test_architecture.py`` counts the ``__main__`` launchers in the command layer.
"""

from sim.commands.hover_design import main_entry

main_entry()
