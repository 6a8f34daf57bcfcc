"""The command layer: ``hover-sim`` and ``hover-design``, the top of derive -> design ->
generated -> sim -> commands.

``hover_sim``     the ``hover-sim`` command line (``python -m sim``)
``hover_design``  the ``hover-design`` command line (``python -m design``): the pure design
                  subcommands of :mod:`design.cli` plus those that need the simulator
                  (``tune``, ``generate --c``)

Nothing outside this package imports it (``tests/test_architecture.py`` checks it).
"""
