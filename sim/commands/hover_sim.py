"""``hover-sim``: simulate the paper's scenarios, measure them and reproduce Section V.

Commands
--------
``run SCENARIO [--config F] [--duration S] [--plant nonlinear|linear] [--out DIR] [--no-figures]
[--full-rate] [--csv]``
    Simulate one scenario; print its metrics as JSON on stdout
    (``{"schema_version": 2, "scenarios": {SCENARIO: {axis: {metric: value}}}, ...}``;
    ``"inf"`` = not settled, ``"nan"`` = not measurable, see :mod:`sim.output.results`) and
    write the paper's figures, ``trajectory.npz`` and ``metrics.json`` in DIR (default
    ``out/runs/<SCENARIO>``, so that a run never overwrites the figures of a ``paper`` run in
    ``out/<SCENARIO>``).
``paper [--config F] [--out DIR] [--no-figures] [--quiet] [--full-rate] [--csv]``
    Run every scenario, write ``metrics.json``, ``claims.json``, ``report.md``, the figures and
    trajectories in DIR (default ``out``); one progress line per scenario on stderr.
``list``
    The scenario ids with their descriptions.
``robustness CONTROLLER|all [--gain-scale LO:HI:N] [--delay LO:HI:M] [--duration S]
[--scenario ID] [--threads T] [--out DIR] [--format text|json] [--no-figures] [--quiet]``
    Stable / tracks (:mod:`sim.output.verdict`) of a controller on the rig over input-gain scale x
    dead time (:mod:`sim.studies.robustness`); ``robustness.json`` and ``robustness.png`` per
    controller in DIR (default ``out/robustness/<CONTROLLER>``), ``comparison.png`` for
    ``all``.
``validate LOG [--config F] [--axis AX ...|all] [--columns ROLE=NAME,...] [--angle-units deg|rad]
[--horizon S] [--format text|json] [--plot FILE.png]``
    Replay a unit's logged voltages through the rig of the parameter file and score the
    predicted angles per axis (R^2, NRMSE fit %, RMS error; with ``--horizon`` the
    S-second-ahead prediction re-started at every sample): :mod:`sim.studies.validate`
    (:mod:`sim.studies.unit_logs` reads the log, :mod:`sim.output.validation` prints and plots).
``montecarlo SCENARIO --n N [--seed S] [--workers W] [--executor process|dask]
[--scheduler ADDRESS] [--out DIR] [--duration S] [--plant P] [--format text|json] [--quiet]
[--no-figures]``
    N runs with inertias, disturbance, noise and initial estimates drawn from
    ``[montecarlo]`` (:mod:`sim.studies.montecarlo`); percentiles of every metric per axis,
    failures and throughput on stdout and in ``summary.json`` (default ``out/montecarlo/<SCENARIO>``),
    box plots in ``boxplots.png``; a progress bar on stderr when it is a terminal.

Trajectories: ``trajectory.npz`` is compressed and decimated to
:data:`sim.output.trajectory_files.NPZ_RATE_HZ` rows per second (``--full-rate``: every plant
step); ``--csv`` also writes ``trajectory.csv``.  ``--out`` is checked before anything is simulated
(a file, not writable, cannot be created: one line, exit 2); each scenario's files are moved
into place only when complete, and a diverged scenario leaves none (see :mod:`sim.studies.paper`).

Every command takes ``--engine compiled|sx|auto`` (default ``auto``; see
:func:`sim.engine.simulate` and :mod:`sim.engine.compiled`).

Exit codes: 0 success; 1 internal error (one line naming the exception type; ``HOVER_DEBUG=1``
re-raises it for a traceback); 2 bad usage or bad configuration (one line per problem on
stderr, never a traceback; for ``paper``: some scenario could not be run on these values,
the others are written and the report says which failed); 3 a simulation diverged (one line:
time, signal, axis).
``import sim`` and ``hover-sim --help`` load neither SymPy nor CasADi.
A run that completes but is not stable (:mod:`sim.output.verdict`: an axis lost or not
tracking) still exits 0 (or 3 if another scenario diverged) and prints one line on stderr
(``hover-sim: mrac_dr: not stable: lost pitch at t = 30.02 s (RMS 114 > 3 deg)``).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Sequence

from design.suggest import unknown_name
from design._cli import EXIT_USAGE
from design.suggest import Parser
from design.registry import PLANT_KINDS as _REGISTRY_PLANTS
from sim.engine.compiled import ENGINES  # stdlib only: --help stays free of CasADi

__all__ = ["SCENARIO_IDS", "PLANTS", "EXIT_USAGE", "EXIT_DIVERGED", "build_parser", "main",
           "main_entry"]

def _paper_scenarios() -> tuple[str, ...]:
    from design.parameters import load_parameters

    return load_parameters().scenario_names


#: The paper set's scenario ids (read from its parameter file, no CasADi: ``--help`` stays
#: fast); a ``--config`` file may add its own, checked after loading.
SCENARIO_IDS = _paper_scenarios()
#: Plant kinds (the registry's).
PLANTS = _REGISTRY_PLANTS
EXIT_DIVERGED = 3


def _duration(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number of seconds, got {text!r}") from None
    if not (v > 0 and v < float("inf")):
        raise argparse.ArgumentTypeError(f"must be a finite number > 0, got {text!r}")
    return v


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``hover-sim`` (one sub-parser per command)."""
    parser = Parser(
        prog="hover-sim",
        description="Simulate the adaptive controllers of the Quanser 3 DOF Hover and reproduce "
                    "Section V of the paper (figures, metrics, claim-by-claim report).",
        epilog="Exit codes: 0 ok, 1 internal error, 2 bad usage/configuration, 3 simulation "
               "diverged.")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)

    def add_config(sp):
        sp.add_argument("--config", metavar="FILE",
                        help="parameter set (TOML) overlaid on the paper's; default: the paper's")
        sp.add_argument("--set", metavar="KEY=VALUE", action="append", dest="overrides",
                        help="override one parameter, e.g. --set istr.design=nocancel (repeatable)")
        sp.add_argument("--engine", choices=ENGINES, default="auto",
                        help="simulation engine: 'compiled' (C, built once per loop structure "
                             "and cached; 6-8x faster than sx), 'sx' (CasADi's virtual machine) "
                             "or 'auto' (compiled for long runs when a C compiler exists; "
                             "default)")

    def add_files(sp):
        sp.add_argument("--full-rate", action="store_true",
                        help="store every plant step in trajectory.npz (default: compressed, "
                             "decimated to 100 Hz)")
        sp.add_argument("--csv", action="store_true",
                        help="also write trajectory.csv (degrees, N m; 100 Hz)")

    p = sub.add_parser("run", help="simulate one scenario, print its metrics as JSON",
                       description="Simulate one scenario; metrics JSON on stdout, figures, "
                                   "metrics.json and trajectory.npz (.csv with --csv) in "
                                   "--out (default out/runs/<SCENARIO>).")
    p.add_argument("scenario", metavar="SCENARIO",
                   help="a scenario id of the parameter set: " + ", ".join(SCENARIO_IDS)
                        + " (or one of your --config file's [scenario.<id>] tables, or a "
                          "registered plant's scenario: 'hover-sim list')")
    add_config(p)
    p.add_argument("--duration", type=_duration, metavar="S",
                   help="simulated time in s (default: simulation.duration_s of the config)")
    p.add_argument("--plant", choices=PLANTS, help="plant model (default: the scenario's)")
    p.add_argument("--out", metavar="DIR",
                   help="output directory (default: out/runs/<SCENARIO>, apart from the "
                        "figures of 'hover-sim paper' in out/<SCENARIO>)")
    p.add_argument("--no-figures", action="store_true", help="do not draw the figures")
    add_files(p)

    p = sub.add_parser("paper", help="run every scenario and write the reproduction report",
                       description="Run every scenario; write metrics.json, claims.json, "
                                   "report.md, figures and trajectories in --out.")
    add_config(p)
    p.add_argument("--out", metavar="DIR",
                   help="output directory (default: out; with --plant: out/<PLANT>)")
    p.add_argument("--plant", choices=PLANTS,
                   help="run every scenario on this plant (rig: also Quanser's lqr, and the "
                        "report adds a rig section); default: each scenario's own")
    p.add_argument("--no-figures", action="store_true", help="do not draw the figures")
    p.add_argument("--quiet", action="store_true", help="no progress lines")
    add_files(p)

    p = sub.add_parser("montecarlo", help="N runs with drawn inertias, disturbance, noise and "
                                          "initial estimates; percentiles and failures",
                       description="Monte Carlo runs of one scenario: the draws of "
                                   "[montecarlo], simulated in batches on worker processes or "
                                   "a Dask cluster; summary.json and box plots in --out.")
    p.add_argument("scenario", metavar="SCENARIO", help="a scenario id of the parameter set")
    add_config(p)
    p.add_argument("--n", required=True, metavar="N", help="number of runs (>= 1)")
    p.add_argument("--seed", metavar="S",
                   help="seed of the draws (default: simulation.seed); the same seed gives the "
                        "same summary whatever the workers and executor")
    p.add_argument("--workers", default="1", metavar="W",
                   help="worker processes (default 1: inline); with --executor dask, the "
                        "LocalCluster's")
    p.add_argument("--executor", default="process", metavar="process|dask",
                   help="'process' (a process pool, default) or 'dask' (dask.distributed: "
                        "--scheduler, or a LocalCluster of --workers processes)")
    p.add_argument("--scheduler", metavar="ADDRESS",
                   help="an existing Dask scheduler, e.g. tcp://host:8786 (with --executor dask)")
    p.add_argument("--duration", type=_duration, metavar="S",
                   help="simulated time of every run in s (default: the scenario's)")
    p.add_argument("--plant", choices=PLANTS, help="plant model (default: the scenario's)")
    p.add_argument("--out", metavar="DIR", help="output directory (default: "
                                                "out/montecarlo/<SCENARIO>)")
    p.add_argument("--format", choices=("text", "json"), default="text",
                   help="stdout: a text summary (default) or summary.json")
    p.add_argument("--no-figures", action="store_true", help="do not draw boxplots.png")
    p.add_argument("--quiet", action="store_true", help="no progress bar")

    p = sub.add_parser("robustness", help="stable / tracks on the rig over input-gain scale x "
                                          "dead time, per controller (a heat map)",
                       description="Run a controller's scenario on the rig over a grid of "
                                   "input-gain scales x dead times (batched: one loop per dead "
                                   "time); robustness.json and robustness.png per controller "
                                   "in --out, comparison.png for 'all'.")
    p.add_argument("controller", metavar="CONTROLLER",
                   help="a controller of the registry, or 'all' (the five laws and the LQR)")
    add_config(p)
    p.add_argument("--gain-scale", metavar="LO:HI:N",
                   help="the unit's input-gain scales ([rig] unit_gain_scale, unknown to the "
                        "controller side; default 0.3:1.5:5)")
    p.add_argument("--delay", metavar="LO:HI:M",
                   help="dead times in s (default 0:0.12:4)")
    p.add_argument("--duration", type=_duration, metavar="S",
                   help="simulated time of every cell in s (default 40: two periods)")
    p.add_argument("--scenario", metavar="ID",
                   help="the scenario to run (default: the controller's first)")
    p.add_argument("--threads", type=int, default=2, metavar="T",
                   help="threads per batch (default 2)")
    p.add_argument("--out", metavar="DIR", help="output directory (default: out/robustness)")
    p.add_argument("--format", choices=("text", "json"), default="text",
                   help="stdout: a text grid per controller (default) or the JSON")
    p.add_argument("--no-figures", action="store_true", help="do not draw the PNGs")
    p.add_argument("--quiet", action="store_true", help="no progress lines")

    p = sub.add_parser("validate", help="replay a unit's logged voltages through the rig model "
                                        "of --config and score the predicted angles",
                       description="Replay a unit's log (CSV: time, encoder angles, the four "
                                   "motor voltages) through the rig of the parameter file (the "
                                   "plant of --plant rig: clip, delay, lag, quantization) from "
                                   "the logged initial state; per axis R^2, the NRMSE fit % "
                                   "(MATLAB compare) and the RMS error, and with --horizon the "
                                   "S-second-ahead prediction re-started at every sample.")
    p.add_argument("log", metavar="LOG", help="the log (CSV with a header row; .gz too)")
    add_config(p)
    p.add_argument("--axis", action="append", metavar="AX",
                   help="pitch, roll, yaw or all (repeatable; default: every axis the log has)")
    p.add_argument("--columns", metavar="ROLE=NAME,...",
                   help="the log's column names, roles time, pitch, roll, yaw, front, back, "
                        "right, left (default: [rig.channels] of --config, else time, pitch, "
                        "roll, yaw, V_F, V_B, V_R, V_L)")
    p.add_argument("--angle-units", choices=("deg", "rad"),
                   help="unit of the angle columns (default: [rig.channels] angle_units, "
                        "else rad)")
    p.add_argument("--horizon", type=_duration, metavar="S",
                   help="also score the S-second-ahead prediction re-started from the logged "
                        "state at every sample (how an integrating axis such as yaw is judged)")
    p.add_argument("--format", choices=("text", "json"), default="text",
                   help="stdout: text (default) or JSON {\"axes\": {axis: {\"r2\", "
                        "\"fit_pct\", \"rms_deg\", ...}}}")
    p.add_argument("--plot", metavar="FILE.png",
                   help="draw measured against replayed angle and the residual per axis")

    p = sub.add_parser("list", help="list the scenarios",
                       description="List the scenario ids, controllers, plants, descriptions.")
    add_config(p)
    return parser


def _load(args):
    from design.parameters import load_parameters

    return load_parameters(args.config, overrides=args.overrides)


def _cmd_run(args) -> int:
    from sim.output.staging import check_out_dir, staged_output
    from sim.studies.paper import RESULT_FILES, metrics_to_json, run_one

    from design.parameters import ConfigError

    params = _load(args)
    if args.scenario not in params.scenario_names:
        from design.registry import plant_scenarios

        if args.scenario in plant_scenarios():
            return _run_plant_scenario(args)
        known = (*params.scenario_names, *plant_scenarios())
        raise ConfigError([f"SCENARIO: {unknown_name('scenario', args.scenario, known)}"])
    out = check_out_dir(Path(args.out) if args.out else Path("out") / "runs" / args.scenario)
    with staged_output(out, what=f"run {args.scenario}", stale=RESULT_FILES) as stage:
        outcome, _ = run_one(args.scenario, params, out=stage, duration=args.duration,
                             plant=args.plant, figures=not args.no_figures,
                             full_rate=args.full_rate, csv=args.csv, write_metrics=True,
                             engine=args.engine)
        written = sorted(p.name for p in stage.iterdir()) if stage.is_dir() else []
    # stdout carries the metrics JSON: the files written are named on stderr
    if written:
        print("hover-sim: wrote " + ", ".join(str(out / n) for n in written), file=sys.stderr)
    if outcome.diverged:
        print(f"hover-sim: {args.scenario}: {outcome.diverged}", file=sys.stderr)
        return EXIT_DIVERGED
    from sim.output.verdict import verdicts_json

    text = metrics_to_json({args.scenario: outcome.metrics}, diverged={},
                           verdicts=verdicts_json([outcome.verdict]))
    sys.stdout.write(text)
    if not outcome.verdict.stable:
        print(f"hover-sim: {args.scenario}: not stable: {outcome.verdict.text[4:]}",
              file=sys.stderr)
    return 0


def _run_plant_scenario(args) -> int:
    """``hover-sim run`` of a user-defined plant's scenario (:mod:`sim.studies.plant_scenarios`):
    metrics JSON on stdout, ``metrics.json``, ``trajectory.npz`` and a figure in ``--out``."""
    from design.parameters import ConfigError
    from sim.output.staging import check_out_dir, staged_output
    from sim.studies.paper import RESULT_FILES
    from sim.studies.plant_scenarios import metrics_json, run_plant_scenario, write_plant_run

    if args.plant is not None:
        raise ConfigError([f"--plant: scenario {args.scenario} runs on its own plant (a "
                           "user-defined plant's scenario); leave --plant out"])
    out = check_out_dir(Path(args.out) if args.out else Path("out") / "runs" / args.scenario)
    with staged_output(out, what=f"run {args.scenario}", stale=RESULT_FILES) as stage:
        run = run_plant_scenario(args.scenario, duration=args.duration, engine=args.engine)
        written = write_plant_run(run, stage, figures=not args.no_figures)
    print("hover-sim: wrote " + ", ".join(str(out / p.name) for p in written), file=sys.stderr)
    if run.diverged:
        print(f"hover-sim: {args.scenario}: {run.diverged}", file=sys.stderr)
        return EXIT_DIVERGED
    sys.stdout.write(metrics_json(run))
    return 0


def _cmd_paper(args) -> int:
    from sim.output.staging import check_out_dir, staged_output
    from sim.studies.paper import PAPER_FILES, run_paper

    params = _load(args)
    out = check_out_dir(args.out or (Path("out") / args.plant if args.plant else "out"))

    def progress(line):
        print(line, file=sys.stderr, flush=True)

    ran = [n for n, rec in params.scenarios]        # folders an earlier paper run may have left
    with staged_output(out, what="the paper run", stale=(*PAPER_FILES, *ran)) as stage:
        result = run_paper(params, out=stage, progress=None if args.quiet else progress,
                           figures=not args.no_figures, full_rate=args.full_rate, csv=args.csv,
                           plant=args.plant, engine=args.engine)
        written = sorted(p.relative_to(stage) for p in stage.rglob("*") if p.is_file())
    for name, msg in result.diverged.items():
        print(f"hover-sim: {name}: {msg}", file=sys.stderr)
    for name, msg in result.failed.items():
        print(f"hover-sim: {name}: not run: {msg}", file=sys.stderr)
    for o in result.outcomes:
        if o.verdict.bounded and not o.verdict.stable:
            print(f"hover-sim: {o.name}: not stable: {o.verdict.text[4:]}", file=sys.stderr)
    folders = sorted({p.parts[0] for p in written if len(p.parts) > 1})
    print(f"wrote {out / 'report.md'}, {out / 'metrics.json'}, {out / 'claims.json'} and "
          f"{len(written) - 3} files in {len(folders)} scenario folders under {out} "
          f"({result.timings['total_s']:.1f} s):")
    for folder in folders:      # every file named, one line per scenario folder
        names = [p.name for p in written if len(p.parts) > 1 and p.parts[0] == folder]
        print(f"  {out / folder}/: " + ", ".join(names))
    if result.failed:
        return EXIT_USAGE
    return EXIT_DIVERGED if result.diverged else 0


def _cmd_list(args) -> int:
    params = _load(args)
    for name, rec in params.scenarios:
        tag = " (supplementary)" if rec.supplementary else ""
        print(f"{name:<20} {rec.controller:<13} {rec.plant:<9} {rec.description}{tag}")
    from design.registry import plant_scenarios
    from sim.studies.plant_scenarios import plant_scenario

    for name in plant_scenarios():     # the user-defined plants' scenarios (their files)
        if name in params.scenario_names:
            continue
        rec = plant_scenario(name)
        print(f"{name:<20} {rec.law_name:<13} {rec.plant:<9} {rec.description} (benchmark)")
    return 0


def _cmd_montecarlo(args) -> int:
    from sim.commands.montecarlo import command

    return command(args)


def _cmd_validate(args) -> int:
    """Read the log in the unit's names and signs, replay it, print the scores, plot."""
    from design.parameters import ConfigError
    from design.rig_model import rig_model
    from design.schema import AXES
    from sim.output.validation import plot_validation, render_validation
    from sim.studies.unit_logs import parse_columns, read_log
    from sim.studies.validate import default_axes, validate

    params = _load(args)
    asked = list(AXES) if "all" in (args.axis or []) else list(dict.fromkeys(args.axis or []))
    for a in asked:
        if a not in AXES:
            raise ConfigError([f"--axis: expected one of {', '.join(AXES)} or all, got {a!r}"])
    columns = parse_columns(args.columns)
    if args.plot and Path(args.plot).is_dir():
        raise ConfigError([f"--plot: {args.plot} is a directory; expected a .png file name"])
    log = read_log(args.log, axes=tuple(asked), columns=columns, channels=params.rig.channels,
                   angle_units=args.angle_units, angle_sign=rig_model(params).angle_sign)
    axes = tuple(asked) or default_axes(log)
    if not axes:
        raise ConfigError([f"{log.source}: no excited axis with an angle column (pitch, roll, "
                           f"yaw); name the columns with --columns or [rig.channels]"])
    result = validate(log, params, axes=axes, horizon_s=args.horizon)
    sys.stdout.write(render_validation(result, fmt=args.format))
    if args.plot:
        try:
            written = plot_validation(result, Path(args.plot))
        except OSError as exc:
            raise ConfigError([f"--plot: cannot write {args.plot} ({exc.strerror or exc})"]) \
                from None
        print(f"wrote {written}", file=sys.stderr if args.format == "json" else sys.stdout)
    return 0



def _cmd_robustness(args) -> int:
    from sim.studies.robustness import command

    return command(args)


_COMMANDS = {"run": _cmd_run, "paper": _cmd_paper, "list": _cmd_list,
             "montecarlo": _cmd_montecarlo, "robustness": _cmd_robustness,
             "validate": _cmd_validate}


def _divergence(exc):
    from sim.engine import DivergenceError  # imported only when something went wrong

    if not isinstance(exc, DivergenceError):
        return None
    from sim.studies.paper import _divergence_text

    return [f"simulation {_divergence_text(exc)}"], EXIT_DIVERGED


def _argument_error(exc):  # the simulator's errors for bad input (e.g. --duration)
    from sim._checks import ArgumentError, ArgumentTypeError

    if not isinstance(exc, (ArgumentError, ArgumentTypeError)):
        return None
    return [" ".join(str(exc).split())], EXIT_USAGE


def _compile_error(exc):  # --engine compiled asked for and the C compiler failed or is absent
    from sim.engine.compiled import CompileError

    if not isinstance(exc, CompileError):
        return None
    return [f"--engine compiled: {' '.join(str(exc).split())} (use --engine sx or auto)"], \
        EXIT_USAGE


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``hover-sim`` with ``argv`` (default ``sys.argv[1:]``); return the exit code.

    Bad usage or configuration, the simulator's argument errors and an unwritable ``--out``
    exit 2 with one line each; a divergence (normally caught per scenario in
    :mod:`sim.studies.paper`) exits 3; any other exception is an internal error (one line,
    exit 1; ``HOVER_DEBUG=1`` for the traceback).
    """
    from design._cli import run_cli

    return run_cli("hover-sim", build_parser(), _COMMANDS, argv,
                   handlers=(_divergence, _argument_error, _compile_error))


def main_entry() -> None:
    """Console-script entry point (``hover-sim``)."""
    from design._cli import console_entry

    console_entry(main, prog="hover-sim")
