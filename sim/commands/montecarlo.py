"""``hover-sim montecarlo SCENARIO``: the command of
:func:`sim.studies.montecarlo.run_montecarlo`."""

from __future__ import annotations

import sys
import time
from pathlib import Path

from design.parameters import ConfigError, load_parameters
from design.suggest import unknown_name
from sim.output.montecarlo_files import summary_json, summary_text, write_results
from sim.studies.montecarlo import CONNECT_TIMEOUT_S, EXECUTORS, _dask, run_montecarlo

__all__ = ["command"]


class _Progress:
    """A plain-text progress bar on stderr (only on a terminal)."""

    def __init__(self, label: str, stream=None):
        self.label, self.stream, self.t0 = label, stream or sys.stderr, time.perf_counter()

    def __call__(self, done: int, total: int) -> None:
        from sim.output.progress import format_seconds

        width = 30
        fill = int(width * done / total)
        el = time.perf_counter() - self.t0
        rate = done / el if el > 0 and done > 0 else 0.0
        eta = 0.0 if done >= total else ((total - done) / rate if rate > 0 else float("nan"))
        w = len(str(total))
        # one line, rewritten in place; every field of a fixed width
        self.stream.write(f"\r{self.label}: [{'#' * fill}{'.' * (width - fill)}] "
                          f"{done:>{w}d}/{total} runs {100.0 * done / total:3.0f} %  "
                          f"{rate:7.1f} runs/s  elapsed {format_seconds(el)}  "
                          f"ETA {format_seconds(eta)}")
        if done >= total:
            self.stream.write("\n")
        self.stream.flush()


def _cli_int(flag: str, text, *, minimum: int, maximum: int | None = None) -> int:
    try:
        v = int(str(text).strip())
    except ValueError:
        raise ConfigError([f"{flag}: expected an integer >= {minimum}, got {text!r}"]) from None
    if v < minimum or (maximum is not None and v > maximum):
        top = f" and <= {maximum}" if maximum is not None else ""
        raise ConfigError([f"{flag}: must be >= {minimum}{top}, got {v}"])
    return v


def command(args) -> int:
    """``hover-sim montecarlo`` (arguments of :func:`sim.commands.hover_sim.build_parser`);
    returns the exit code."""
    from sim.output.staging import check_out_dir, staged_output

    params = load_parameters(args.config, overrides=args.overrides)
    if args.scenario not in params.scenario_names:
        raise ConfigError([f"SCENARIO: "
                           f"{unknown_name('scenario', args.scenario, params.scenario_names)}"])
    n = _cli_int("--n", args.n, minimum=1, maximum=10_000_000)
    workers = _cli_int("--workers", args.workers, minimum=1, maximum=1024)
    seed = None if args.seed is None else _cli_int("--seed", args.seed, minimum=0,
                                                   maximum=2 ** 63 - 1)
    if args.executor not in EXECUTORS:
        raise ConfigError([f"--executor: must be one of {', '.join(EXECUTORS)}, got "
                           f"{args.executor!r}"])
    if args.scheduler is not None and args.executor != "dask":
        raise ConfigError(["--scheduler: needs --executor dask"])
    if args.executor == "dask":
        _dask()
    out = check_out_dir(Path(args.out) if args.out else
                        Path("out") / "montecarlo" / args.scenario)
    bar = _Progress(args.scenario) if not args.quiet and sys.stderr.isatty() else None
    with staged_output(out, what=f"montecarlo {args.scenario}",
                       stale=("summary.json", "boxplots.png")) as stage:
        result = run_montecarlo(args.scenario, params, n_runs=n, seed=seed, workers=workers,
                                executor=args.executor, scheduler=args.scheduler,
                                plant=args.plant, duration=args.duration, engine=args.engine,
                                progress=bar, connect_timeout_s=CONNECT_TIMEOUT_S)
        paths = [out / p.name for p in write_results(result, stage, figures=not args.no_figures)]
    from design._cli import say_wrote

    if args.format == "json":
        sys.stdout.write(summary_json(result.summary))
    else:
        sys.stdout.write(summary_text(result.summary))
    say_wrote(*paths, json_stdout=args.format == "json")
    return 0
