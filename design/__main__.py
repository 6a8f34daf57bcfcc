"""``python -m design``: the ``hover-design`` command line.

A launcher, not a module of the design layer (nothing imports it): it hands over to the command
layer's :mod:`sim.commands.hover_design`, which serves every subcommand, ``tune`` and
``generate --c`` included (the same entry point as the ``hover-design`` script).
``tests/test_architecture.py`` counts the ``__main__`` launchers in the command layer.
"""

import importlib

importlib.import_module("sim.commands.hover_design").main_entry()
