"""``python -m design``: the ``hover-design`` command line."""

from design.cli import main_entry

main_entry()
