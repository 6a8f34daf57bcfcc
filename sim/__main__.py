"""``python -m sim``: the ``hover-sim`` command line (see :mod:`sim.commands.hover_sim`)."""

from sim.commands.hover_sim import main_entry

if __name__ == "__main__":
    main_entry()
