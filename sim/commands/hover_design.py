"""``hover-design`` as a whole: the design subcommands of :mod:`design.cli` plus those that
need the simulator.

:mod:`design.cli` holds the parser of every subcommand (names, options, help) and the handlers
of those the design layer serves alone (``derive``, ``gains``, ``polynomials``, ``errata``,
``robust``, ``identify``, ``generate``).  This module adds the two that need ``sim``:

``tune VARIANT ...``
    adaptation gains tuned through the simulated closed loop (:mod:`sim.studies.tune`);
``generate --c DIR [--config F] [--set K=V]``
    the C99 code of every controller (:mod:`sim.export.ccode`).

It is what the ``hover-design`` script (``sim.commands.hover_design:main_entry``) and
``python -m design`` run; the exit codes are those of :mod:`design.cli`.
"""

from __future__ import annotations

import sys
from typing import Sequence

from design import cli as _design_cli

__all__ = ["COMMANDS", "main", "main_entry"]


def _load(args):
    from design.parameters import load_parameters

    return load_parameters(args.config, overrides=args.overrides)


def _cmd_generate(args) -> int:
    """``generate``: with ``--c DIR`` the C export, else :mod:`design.cli`'s handler."""
    if args.c_dir is None:
        return _design_cli.COMMANDS["generate"](args)
    from design.parameters import ConfigError

    if args.out is not None or args.full:
        raise ConfigError([f"{'--out' if args.out is not None else '--full'}: applies to "
                           f"generated/, not to --c DIR"])
    from sim.export.ccode import write_c

    for path in write_c(args.c_dir, _load(args)):
        print(f"wrote {path}")
    return 0


def _cmd_tune(args) -> int:
    """``tune``: the adaptation gains through the simulated loop
    (:func:`sim.studies.tune.tune`)."""
    import math
    from pathlib import Path

    from design.parameters import ConfigError

    try:
        lo, hi = (float(x) for x in str(args.bounds).split(":"))
    except ValueError:
        raise ConfigError([f"--bounds: expected LO:HI (factors, e.g. 0.1:10), got "
                           f"{args.bounds!r}"]) from None
    if args.duration is not None and not (math.isfinite(args.duration) and args.duration > 0):
        raise ConfigError([f"--duration: must be a finite number of seconds > 0, got "
                           f"{args.duration!r}"])
    if args.max_iterations < 1:
        raise ConfigError([f"--max-iterations: must be >= 1, got {args.max_iterations}"])
    for target in (args.snippet, args.plot):
        if target and not Path(target).absolute().parent.is_dir():
            raise ConfigError([f"{target}: its folder does not exist"])
    params = _load(args)
    from sim.studies.tune import plot_tune, render_tune, tune

    result = tune(args.variant, params, scenario=args.scenario, cost=args.cost,
                  effort_weight=args.effort_weight, inertias=args.inertias, bounds=(lo, hi),
                  duration=args.duration, plant=args.plant, seed=args.seed,
                  max_iterations=args.max_iterations,
                  heldout=not args.no_heldout,
                  progress=lambda line: print(line, file=sys.stderr, flush=True))
    print(render_tune(result, fmt=args.format))
    if args.snippet:
        Path(args.snippet).write_text(result.snippet, encoding="utf-8")
    if args.plot:
        plot_tune(result, params, args.plot)
    from design._cli import say_wrote

    say_wrote(args.snippet, args.plot, json_stdout=args.format == "json")
    return 0


#: The handlers this layer adds to :data:`design.cli.COMMANDS`.
COMMANDS = {"generate": _cmd_generate, "tune": _cmd_tune}


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``hover-design`` with ``argv`` (default ``sys.argv[1:]``); return the exit code."""
    return _design_cli.main(argv, commands=COMMANDS)


def main_entry() -> None:
    """Console-script entry point of ``hover-design``."""
    from design._cli import console_entry

    console_entry(main, prog="hover-design")
