"""``python -m sim``: the ``hover-sim`` command line (see :mod:`sim.cli`)."""

from sim.cli import main_entry

if __name__ == "__main__":
    main_entry()
