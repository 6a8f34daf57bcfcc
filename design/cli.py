"""``hover-design``: derive, tabulate, check and emit the controllers of the 3 DOF Hover.

This module is the design layer's part of the command: the parser of every subcommand and the
handlers of those that need no simulator.  ``tune`` and ``generate --c`` need the simulator;
their handlers live in the command layer, :mod:`sim.commands.hover_design`, which is what the
``hover-design`` script and ``python -m design`` run.  Nothing here imports ``sim``.

Commands
--------
``derive [--latex]``
    Every derived result, labelled with the paper's equation number.
``gains [--config F] [--variant V] [--axis A] [--format table|json|latex] [--tables]``
    The numeric designs (:mod:`design.designs`: every number each law uses) per variant and
    axis; ``--tables`` the symbolic gain tables (:mod:`design.gains`).
``polynomials [--config F] [--variant istr|mrac_of]``
    R, S, T, A_m, B_m and H as polynomials in q (STR) or s (output-feedback MRAC).
``errata [--config F] [--format table|json|markdown]``
    Each discrepancy of the paper (ids E1..., checks C1...), computed live from ``derive``, and
    each interpretation choice (I1...); ``markdown`` explains each.
``robust [--config F] [--set K=V] [--axis A] [--format text|json] [--plot FILE.png] [--plant rig]``
    Robust proportional gains by LMIs (:mod:`design.robust`): per axis the gains, the region
    guaranteed for every inertia of ``[robust]``'s interval, the worst case over it and the
    solver status; ``--plot`` draws the closed-loop poles over the interval with the region;
    ``--plant rig`` takes the input bounds from ``[rig]``.  Requirements that cannot be met
    exit 2 naming the requirement and the closest feasible value.
``generate [--check [--full]] [--out DIR]``
    Write ``generated/`` (or, with ``--check``, exit 1 naming the stale files and why: the
    recorded inputs fingerprint is compared first, without deriving; the regenerated text
    when the fingerprints match, or always with ``--full``).
``generate --c DIR [--config F] [--set K=V]``
    Write the C99 code of every controller for deployment
    (:mod:`sim.export.ccode`): per variant ``hover_<v>.c``, ``hover_<v>.h`` and
    ``README_<v>.txt`` into ``DIR``.  (Served by the command layer.)
``identify LOG --axis A [--model double-integrator|pendulum]
[--columns time=..,angle=..,input=.. | time=..,angle=..,front=..,back=..,right=..,left=..]
[--input-units V|Nm] [--angle-units deg|rad|counts] [--angle-sign 1|-1] [--counts-per-rev N]
[--max-delay S] [--horizon S] [--no-heldout] [--into FILE.toml] [--format text|json]
[--plot FILE.png] [--snippet FILE.toml]``
    Identify one axis from a logged step or PRBS experiment (:mod:`design.identify`): input
    gain b, damping a1 = c/J, stiffness a0 = k/J, acceleration bias and dead time tau of
    ``theta'' = b u(t - tau) - a1 theta' - a0 theta + d`` (the four motor voltages are mixed
    into the axis' differential voltage), by output-error refinement of a state-variable-filter
    least squares, with 95 % intervals, a held-out check and a TOML snippet; ``--into`` creates
    or merges the axis' ``[rig]`` numbers into a parameter file (docs/identify.md).  A bad log
    exits 2 with one line.
``tune VARIANT [--scenario S] [--cost ise|itae] [--effort-weight RHO] [--inertias N]
[--bounds LO:HI] [--duration S] [--plant P] [--max-iterations N] [--seed S] [--format text|json]
[--snippet FILE.toml] [--plot FILE.png]``
    Adaptation gains (Gamma, gamma1/gamma2, gamma_d, the RLS forgetting factor) tuned through
    the simulated closed loop by CasADi's NLP solver with exact gradients
    (:mod:`sim.studies.tune`): cost and metrics before and after on training and held-out
    runs, and a parameter-file snippet.  (Served by the command layer:
    :mod:`sim.commands.hover_design`.)

Exit codes: 0 success, 1 check failed or internal error (one line naming the exception type;
``HOVER_DEBUG=1`` re-raises it for a traceback), 2 bad usage or bad configuration (one line
per problem on stderr, never a traceback).
"""

from __future__ import annotations

import argparse
import sys
from typing import Callable, Mapping, Sequence

from design._cli import say_wrote
from design.registry import CONTROLLER_NAMES as VARIANTS
from design.suggest import Parser
from design.registry import PLANT_KINDS
from design.parameters import AXES

__all__ = ["COMMANDS", "main", "build_parser"]


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``hover-design`` (one sub-parser per command)."""
    parser = Parser(
        prog="hover-design",
        description="Derive, design and emit adaptive controllers for the Quanser 3 DOF Hover.",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)

    p = sub.add_parser("derive", help="print every derived result, labelled with its equation number")
    p.add_argument("--latex", action="store_true", help="print LaTeX instead of text")

    def add_config(sp):
        sp.add_argument("--config", metavar="FILE", help="parameter set (TOML); default: the paper's")
        sp.add_argument("--set", metavar="KEY=VALUE", action="append", dest="overrides",
                        help="override one parameter, e.g. --set istr.design=nocancel (repeatable)")

    p = sub.add_parser("gains", help="numeric designs (every number each law uses) per variant "
                                     "and axis; --tables: the symbolic gain tables")
    add_config(p)
    p.add_argument("--variant", choices=VARIANTS, help="only this controller variant")
    p.add_argument("--axis", choices=AXES, help="only this axis")
    p.add_argument("--format", choices=("table", "json", "latex"), default="table")
    p.add_argument("--tables", action="store_true",
                   help="the SymPy gain tables (poles, polynomials, plant matrices; JSON v1) "
                        "instead of the numeric designs (JSON schema_version 2)")

    p = sub.add_parser("polynomials", help="controller and model polynomials (q for STR, s for MRAC OF)")
    add_config(p)
    p.add_argument("--variant", choices=("istr", "mrac_of"), help="only this variant")
    p.add_argument("--axis", choices=AXES, help="only this axis")

    p = sub.add_parser("errata", help="the paper's discrepancies (E, C ids) and our interpretation "
                                      "choices (I ids), computed live")
    add_config(p)
    p.add_argument("--format", choices=("table", "json", "markdown"), default="table",
                   help="markdown explains each item: what the paper prints, what follows, "
                        "what we chose")

    p = sub.add_parser("robust", help="robust proportional gains by LMIs: guaranteed PO and Ts "
                                      "for every inertia of an interval ([robust])")
    add_config(p)
    p.add_argument("--axis", choices=AXES, help="only this axis")
    p.add_argument("--format", choices=("text", "json"), default="text")
    p.add_argument("--plot", metavar="FILE.png",
                   help="draw the closed-loop poles over the inertia interval with the region")
    p.add_argument("--plant", choices=("rig",),
                   help="rig: the input bound |u| per axis from [rig] (pitch/roll l Kf "
                        "(v_max - v_bias), yaw 2 Kt (v_max - v_bias)) instead of "
                        "robust.max_torque_nm")

    p = sub.add_parser("generate", help="write generated/ from the derivations (--c DIR: "
                                        "the controllers as C99 code for deployment)")
    what = p.add_mutually_exclusive_group()
    what.add_argument("--check", action="store_true",
                      help="do not write; exit 1 naming each stale file and why (inputs "
                           "changed, edited by hand, ...), from the file headers when they "
                           "suffice")
    what.add_argument("--c", metavar="DIR", dest="c_dir",
                      help="write hover_<v>.c, hover_<v>.h and README_<v>.txt per controller "
                           "into DIR (C99, CasADi code of the controller step; the design's "
                           "numbers are the run-time input p)")
    add_config(p)
    p.add_argument("--full", action="store_true",
                   help="with --check: also regenerate and compare the text of every file")
    p.add_argument("--out", metavar="DIR", help="target directory (default: the generated package)")

    p = sub.add_parser("tune", help="tune the adaptation gains of an adaptive variant through "
                                    "the simulated closed loop (CasADi NLP, exact gradients)")
    p.add_argument("variant", metavar="VARIANT",
                   help="mrac_fsf (Gamma), mrac_of (gamma1, gamma2), mrac_dr (gamma_d) or istr "
                        "(forgetting factor)")
    add_config(p)
    p.add_argument("--scenario", metavar="S", help="training scenario (default: the variant's)")
    p.add_argument("--cost", choices=("ise", "itae"), default="ise",
                   help="tracking cost: int e^2 dt (ise) or int t |e| dt (itae)")
    p.add_argument("--effort-weight", type=float, default=0.0, metavar="RHO",
                   help="weight of int u^2 dt (default 0)")
    p.add_argument("--inertias", type=int, default=0, metavar="N",
                   help="robust tuning over N sampled inertia triples (default 0: the "
                        "scenario's plant)")
    p.add_argument("--bounds", default="0.1:10", metavar="LO:HI",
                   help="factors on the starting gains (default 0.1:10)")
    p.add_argument("--duration", type=float, metavar="S",
                   help="training horizon in s (default: the scenario's)")
    p.add_argument("--max-iterations", type=int, default=20, metavar="N",
                   help="IPOPT iterations (default 20)")
    p.add_argument("--plant", choices=PLANT_KINDS,
                   help="train on this plant kind (default: the scenario's; rig: voltages, "
                        "limits, delay, encoders)")
    p.add_argument("--seed", type=int, default=0, help="seed of the sampled inertias")
    p.add_argument("--no-heldout", action="store_true", help="skip the held-out runs")
    p.add_argument("--format", choices=("text", "json"), default="text")
    p.add_argument("--snippet", metavar="FILE", help="also write the tuned gains as TOML")
    p.add_argument("--plot", metavar="FILE.png",
                   help="tracking error with the paper's and the tuned gains (training run)")

    # choices as in design.identify (MODELS, INPUT_UNITS, ANGLE_UNITS; not imported here so
    # that building the parser loads no NumPy; a test checks they agree)
    p = sub.add_parser("identify", help="identify one axis (input gain, damping, stiffness, "
                                        "dead time) from a logged step or PRBS experiment")
    p.add_argument("log", metavar="LOG", help="CSV with a header row, or a hover-sim "
                                              "trajectory .npz")
    p.add_argument("--axis", choices=AXES, required=True)
    p.add_argument("--model", choices=("double-integrator", "pendulum"),
                   default="double-integrator",
                   help="double-integrator: a0 = a1 = 0 (Eq. 10/44); pendulum: fit both")
    p.add_argument("--columns", metavar="ROLE=NAME,...",
                   help="column names (CSV) or keys (.npz) of the roles time, angle and input, "
                        "or time, angle and the motor voltages front, back, right, left "
                        "(default time,input,angle; .npz: t,u,y)")
    p.add_argument("--input-units", choices=("V", "Nm"),
                   help="the input's unit; input_gain is per this unit (default V with the "
                        "motor columns, else Nm)")
    p.add_argument("--angle-units", choices=("deg", "rad", "counts"),
                   help="the angle's unit, converted to rad (default rad)")
    p.add_argument("--angle-sign", type=int, choices=(1, -1), default=1,
                   help="-1: the log's angle counts the other way than ours (default 1)")
    p.add_argument("--horizon", type=float, metavar="S",
                   help="fit and judge the S-second-ahead prediction (default: 2 s on yaw, "
                        "open loop on pitch and roll)")
    p.add_argument("--no-heldout", action="store_true",
                   help="skip the held-out check (fit on the first 70 %%, predict the rest)")
    p.add_argument("--into", metavar="FILE.toml",
                   help="create or update this parameter file with the axis' [rig] numbers")
    p.add_argument("--counts-per-rev", type=float, default=8192, metavar="N",
                   help="encoder counts per revolution for --angle-units counts (default 8192)")
    p.add_argument("--max-delay", type=float, default=0.2, metavar="S",
                   help="upper end of the dead-time search in s (default 0.2)")
    p.add_argument("--format", choices=("text", "json"), default="text")
    p.add_argument("--plot", metavar="FILE.png", help="write measured vs fitted angle")
    p.add_argument("--snippet", metavar="FILE.toml", help="write the TOML snippet")
    return parser


def _load(args):
    from design.parameters import load_parameters

    return load_parameters(args.config, overrides=args.overrides)


def _cmd_derive(args) -> int:
    from design.derivations import render_derivations

    print(render_derivations(latex=args.latex))
    return 0


def _cmd_gains(args) -> int:
    if args.tables:
        from design.gains import VARIANTS as TABLE_VARIANTS
        from design.gains import design_all, render_gains
        from design.parameters import ConfigError

        if args.variant is not None and args.variant not in TABLE_VARIANTS:
            raise ConfigError([f"--variant: the symbolic tables cover the paper's controllers "
                               f"({', '.join(TABLE_VARIANTS)}); {args.variant!r} has none "
                               f"(drop --tables for its numeric design)"])

        tables = design_all(_load(args))
        print(render_gains(tables, variant=args.variant, axis=args.axis, fmt=args.format))
        return 0
    from design.designs import design_all
    from design.designs.render import render_designs

    print(render_designs(design_all(_load(args)), variant=args.variant, axis=args.axis,
                         fmt=args.format))
    return 0


def _cmd_polynomials(args) -> int:
    from design.gains import design_all, render_polynomials

    tables = design_all(_load(args))
    print(render_polynomials(tables, variant=args.variant, axis=args.axis))
    return 0


def _cmd_errata(args) -> int:
    from design.errata import compute_errata, compute_interpretations, render_errata

    params = _load(args)
    items = compute_errata(params) + compute_interpretations(params)
    print(render_errata(items, fmt=args.format), end="" if args.format == "markdown" else "\n")
    return 0


def _cmd_robust(args) -> int:
    from design.parameters import ConfigError
    from design.robust import (RobustInfeasibleError, plot_robust, render_robust,
                               rig_torque_bounds, robust_gains)

    if args.plot and not args.plot.lower().endswith(".png"):
        raise ConfigError([f"--plot: expected a .png file, got {args.plot!r}"])
    _check_folder("--plot", args.plot, create=True)       # before the LMIs, not after
    params = _load(args)
    torque = None
    if args.plant == "rig":
        if not hasattr(params, "rig"):
            raise ConfigError(["--plant rig: the parameter set has no [rig] section"])
        from design.rig_model import rig_model

        torque = rig_torque_bounds(params.rig, model=rig_model(params))
    try:
        gains = robust_gains(params, axes=[args.axis] if args.axis else None,
                             max_torque_nm=torque, torque_source="[rig]")
    except RobustInfeasibleError as exc:
        raise ConfigError(exc.problems, source=params.source) from None
    source = params.source + (" with the [rig] torque bounds" if torque else "")
    print(render_robust(gains, source=source, fmt=args.format))
    if args.plot:
        plot_robust(gains, args.plot)
        if args.format == "text":
            print()
        say_wrote(args.plot, json_stdout=args.format == "json")
    return 0


def _check_folder(option: str, path, *, create: bool = False) -> None:
    """One line (exit 2) when an output file's folder does not exist (``create``: when it
    cannot be created: its nearest existing ancestor is not a writable folder)."""
    import os

    from design.parameters import ConfigError

    folder = os.path.dirname(os.path.abspath(path)) if path else None
    if not folder or os.path.isdir(folder):
        return
    if not create:
        raise ConfigError([f"{option}: no such directory {folder}"])
    anc = folder
    while not os.path.exists(anc) and os.path.dirname(anc) != anc:
        anc = os.path.dirname(anc)
    if not os.path.isdir(anc) or not os.access(anc, os.W_OK | os.X_OK):
        raise ConfigError([f"{option}: {folder} cannot be created ({anc} is not a writable "
                           f"directory)"])


def _cmd_generate(args) -> int:
    from design.parameters import ConfigError

    if args.c_dir is not None:  # served by the command layer (sim.commands.hover_design)
        raise ConfigError([_NEEDS_SIM.format(what="generate --c DIR")])
    if args.config is not None or args.overrides:
        raise ConfigError([f"{'--config' if args.config is not None else '--set'}: applies to "
                           f"--c DIR (generated/ does not depend on a parameter set)"])
    from design.codegen import stale_files, write_generated

    if args.check:
        # Headers first (no derivation); the text comparison runs when they show nothing stale
        # (or always, with --full).
        stale = stale_files(out=args.out, compare="always" if args.full else "auto")
        if stale:
            for item in stale:
                print(f"stale: {item.name}: {item.reason}", file=sys.stderr)
            print("generated/ is out of date: run `hover-design generate`", file=sys.stderr)
            return 1
        print("generated/ is up to date")
        return 0
    for path in write_generated(out=args.out):
        print(f"wrote {path}")
    return 0


# the column roles of design.identify.logs.ROLES (not imported: no NumPy to build the parser)
_ROLES = ("time", "input", "angle", "front", "back", "right", "left")


def _parse_columns(text):
    from design.parameters import ConfigError

    columns = {}
    for item in (text or "").split(","):
        role, eq, name = item.partition("=")
        role, name = role.strip(), name.strip()
        if not eq or role not in _ROLES or not name or role in columns:
            raise ConfigError([f"--columns: expected ROLE=NAME[,ROLE=NAME...] with each ROLE "
                               f"once of {', '.join(_ROLES)}, got {text!r}"])
        columns[role] = name
    return columns


def _cmd_identify(args) -> int:
    import json

    from design.identify import (identification_json, identify, plot_identification,
                                 read_log, render_identification, render_snippet, write_into)
    from design.identify.into import log_channels
    from design.parameters import ConfigError

    for option, path in (("--plot", args.plot), ("--snippet", args.snippet),
                         ("--into", args.into)):
        _check_folder(option, path)
    log = read_log(args.log, axis=args.axis,
                   columns=_parse_columns(args.columns) if args.columns is not None else None,
                   input_units=args.input_units, angle_units=args.angle_units or "rad",
                   counts_per_rev=args.counts_per_rev, angle_sign=args.angle_sign)
    try:
        ident = identify(log.t, log.u, log.y, model=args.model, max_delay=args.max_delay,
                         input_units=log.input_units, axis=log.axis, horizon=args.horizon,
                         heldout=not args.no_heldout, angle_sign=log.angle_sign)
    except ConfigError as exc:  # name the options, not the API's arguments
        raise ConfigError([line.replace("max_delay:", "--max-delay:", 1)
                           .replace("horizon:", "--horizon:", 1)
                           for line in exc.problems]) from None
    written = write_into(args.into, ident, source=args.log,
                         channels=log_channels(log, ident)) if args.into else None
    if args.format == "json":
        doc = identification_json(ident, source=args.log)
        doc["written"] = written.to_dict() if written is not None else None
        print(json.dumps(doc, indent=2))
    else:
        print(render_identification(ident, fmt="text", source=args.log))
    if args.plot:
        plot_identification(ident, args.plot)
    if args.snippet:
        with open(args.snippet, "w", encoding="utf-8") as fh:
            fh.write(render_snippet(ident, source=args.log))
    if written is not None:
        what = "replaced" if written.replaced else "wrote"
        line = (f"{what} the {written.axis} numbers in {written.file} ("
                + ", ".join(f"{k} {v:.6g}" for k, v in written.keys.items()) + ")")
        print(line, file=sys.stderr if args.format == "json" else sys.stdout)
    say_wrote(args.plot, args.snippet, json_stdout=args.format == "json")
    return 0


def _cmd_needs_simulator(args) -> int:
    from design.parameters import ConfigError

    raise ConfigError([_NEEDS_SIM.format(what=args.command)])


#: The message of a subcommand that needs the simulator when only the design layer serves.
_NEEDS_SIM = ("{what}: needs the simulator, served by the command layer: run `hover-design` "
              "or `python -m design` (sim.commands.hover_design), not design.cli")


#: The handlers of the subcommands the design layer serves itself.  ``tune`` and
#: ``generate --c`` need the simulator: the command layer (:mod:`sim.commands.hover_design`)
#: passes their handlers to :func:`main`; without them they exit 2 saying so.
COMMANDS = {
    "derive": _cmd_derive,
    "gains": _cmd_gains,
    "polynomials": _cmd_polynomials,
    "errata": _cmd_errata,
    "robust": _cmd_robust,
    "generate": _cmd_generate,
    "identify": _cmd_identify,
    "tune": _cmd_needs_simulator,
}


def main(argv: Sequence[str] | None = None, *,
         commands: Mapping[str, Callable] | None = None) -> int:
    """Run ``hover-design`` with ``argv`` (default ``sys.argv[1:]``); return the exit code.

    Parameters
    ----------
    argv : sequence of str or None
        Arguments (default ``sys.argv[1:]``).
    commands : mapping, optional
        Handlers added to (or replacing) :data:`COMMANDS`: the command layer passes those of
        ``tune`` and ``generate`` (with ``--c``), which need the simulator.

    Returns
    -------
    int
        The exit code (see the module docstring).
    """
    from design._cli import run_cli

    table = {**COMMANDS, **(commands or {})}
    return run_cli("hover-design", build_parser(), table, argv)
