"""A robustness map: where a controller stays stable on the rig over input gain x dead time.

:func:`robustness_map` runs one controller's scenario on the rig (``--plant rig``) over a grid
of **input-gain scales** ``s`` (``[rig] unit_gain_scale = [s, s, s]``: the simulated motors give
``s`` times the torque per volt of the file's model, a mismatch nobody identified; issue 20's real
unit has ``s = 0.4``) and **dead times** (``rig.delay_s``), and judges every cell with the one
rule of :mod:`sim.output.verdict` (bounded and tracking: last-period RMS <= 3 deg on every axis).
The controller's design is the one of the nominal parameter set, in every cell: the controller
does not know the cell's numbers.  Each cell's ``s`` and dead time replace the nominal file's
(they are the unit's absolute mismatch, not a factor on the file's ``unit_gain_scale``).

What the gain scale does: only the plant's torque is multiplied by ``s``
(:func:`sim.plants.rig.rig_plant`); the allocation, the applied-torque estimate the laws see,
the designs and the torque authority the disturbance step is sized by keep the file's model
(:mod:`design.authority`).  So the controller sees a torque gain ``s`` it has to learn or
tolerate, the unit's true authority is ``s`` times the model's, and a disturbance step sized
from the model is ``1 / s`` times as large a share of what the unit can give.

How it runs: the gain is a run-time parameter of the rig loop (``rig.unit_gain_scale[i]``,
the last entries of :data:`sim.plants.rig.PARAMETER_NAMES`), so one built loop serves a whole
row of gain scales, simulated side by side by :func:`sim.engine.batch.simulate_batch`; the dead
time is the length of the actuator's delay line (structural), so there is one loop per delay
value (cached and compiled once per structure by :mod:`sim.studies.scenarios`).

Outputs (:func:`write_map`): ``robustness.json`` (grid, per cell: stable, bounded, per-axis
tracks / last-period RMS / lost at / saturated share, the verdict text) and
``robustness.png`` (a heat map: green stable, amber bounded but not tracking, red diverged;
each cell labelled with its worst-axis RMS).  :func:`comparison_figure` draws the maps of
several controllers side by side.  Units: s, deg, fractions.
"""

from __future__ import annotations

import dataclasses
import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Sequence

import numpy as np

from design.schema import AXES

__all__ = [
    "DEFAULT_GAIN_SCALES",
    "DEFAULT_DELAYS_S",
    "DEFAULT_DURATION_S",
    "RobustnessMap",
    "parse_grid",
    "controller_scenario",
    "robustness_map",
    "write_map",
    "comparison_figure",
    "map_text",
    "command",
]

#: Default grid: input-gain scales 0.3..1.5 and dead times 0..120 ms (issue 20, item 5).
DEFAULT_GAIN_SCALES = (0.3, 0.6, 0.9, 1.2, 1.5)
DEFAULT_DELAYS_S = (0.0, 0.04, 0.08, 0.12)
#: Default simulated time (s): two reference periods (the verdict's window is the last one).
DEFAULT_DURATION_S = 40.0

#: Cell classes of the heat map.
DIVERGED, NOT_TRACKING, STABLE = 0, 1, 2


def parse_grid(text: str, *, name: str) -> tuple[float, ...]:
    """``'LO:HI:N'`` (N evenly spaced values, ends included) or ``'V1,V2,...'``.

    Raises ValueError naming ``name`` (the option) and what was expected.
    """
    what = f"{name}: expected LO:HI:N (N >= 1 values from LO to HI) or a list V1,V2,..."
    try:
        if ":" in text:
            lo, hi, n = text.split(":")
            n = int(n)
            if n < 1 or n > 50:
                raise ValueError
            vals = np.linspace(float(lo), float(hi), n) if n > 1 else np.array([float(lo)])
        else:
            vals = np.array([float(v) for v in text.split(",")])
    except ValueError:
        raise ValueError(f"{what} (at most 50), got {text!r}") from None
    if vals.size == 0 or not np.all(np.isfinite(vals)):
        raise ValueError(f"{what}, got {text!r}")
    return tuple(float(v) for v in vals)


def controller_scenario(controller: str, params) -> str:
    """The first scenario of ``params`` that runs ``controller`` (not supplementary if one
    exists)."""
    names = [n for n, r in params.scenarios if r.controller == controller]
    main = [n for n in names if not params.scenario(n).supplementary]
    if not names:
        from design.registry import CONTROLLER_NAMES

        raise ValueError(f"controller: no scenario runs {controller!r}; controllers: "
                         f"{', '.join(CONTROLLER_NAMES)}")
    return (main or names)[0]


@dataclass(frozen=True)
class RobustnessMap:
    """The verdicts of one controller over gain scale x dead time.

    Attributes
    ----------
    controller, scenario : str
    gain_scales : tuple of float
        Columns.
    delays_s : tuple of float
        Rows.
    duration_s : float
    cells : tuple of tuple of dict
        ``cells[i][j]`` for delay ``i`` and gain ``j``: ``{'stable', 'bounded', 'text',
        'axes': {axis: {'tracks', 'rms_error_deg', 'lost_at_s', 'saturated_fraction'}}}``
        (JSON-ready; ``"nan"`` = not measurable).
    """

    controller: str
    scenario: str
    gain_scales: tuple
    delays_s: tuple
    duration_s: float
    cells: tuple

    def classes(self) -> np.ndarray:
        """``(n_delay, n_gain)`` of :data:`STABLE`, :data:`NOT_TRACKING`, :data:`DIVERGED`."""
        return np.array([[STABLE if c["stable"] else NOT_TRACKING if c["bounded"] else DIVERGED
                          for c in row] for row in self.cells])

    def worst_rms(self) -> np.ndarray:
        """Largest per-axis last-period RMS (deg) of each cell (nan when diverged)."""
        def worst(c):
            v = [a["rms_error_deg"] for a in c["axes"].values()
                 if isinstance(a["rms_error_deg"], float)]
            return max(v) if v else math.nan
        return np.array([[worst(c) for c in row] for row in self.cells])

    def to_dict(self) -> dict:
        from sim.output.verdict import TRACKING_BOUND_DEG

        return {"schema_version": 1, "controller": self.controller, "scenario": self.scenario,
                "plant": "rig", "duration_s": self.duration_s,
                "tracking_bound_deg": TRACKING_BOUND_DEG,
                "gain_scales": list(self.gain_scales), "delays_s": list(self.delays_s),
                "cells": [[dict(c, gain_scale=g, delay_s=d) for g, c in zip(self.gain_scales,
                                                                            row)]
                          for d, row in zip(self.delays_s, self.cells)]}


def _cell(name, status, metrics) -> dict:
    from sim.output.verdict import scenario_verdict

    v = scenario_verdict(name, metrics, diverged=None if status.completed else status.message)
    d = v.to_dict()
    for a in AXES:
        if a in d["axes"]:
            sat = (metrics or {}).get(a, {}).get("saturated_fraction", math.nan)
            d["axes"][a]["saturated_fraction"] = "nan" if not math.isfinite(sat) else float(sat)
    return d


def robustness_map(controller: str, params=None, *, gain_scales: Sequence[float] =
                   DEFAULT_GAIN_SCALES, delays_s: Sequence[float] = DEFAULT_DELAYS_S,
                   duration: float = DEFAULT_DURATION_S, scenario: str | None = None,
                   engine: str = "auto", threads: int | None = 1, progress=None
                   ) -> RobustnessMap:
    """Run the map of ``controller`` (see the module docstring).

    Parameters
    ----------
    controller : str
        A registered controller (:data:`design.registry.CONTROLLER_NAMES`).
    params : design.parameters.ParameterSet, optional
        The nominal set (default the paper's): its ``[rig]`` is the model the controller knows,
        its design is used in every cell.
    gain_scales, delays_s : sequence of float, keyword-only
        The unit's input-gain scales (``[rig] unit_gain_scale``, each in (0.01, 100]) and dead
        times (s, in [0, 1]); both replace the nominal file's.
    duration : float, keyword-only
        Simulated time per cell (s).
    scenario : str, keyword-only
        Default :func:`controller_scenario`.
    engine : str, keyword-only
        :func:`sim.engine.simulate`'s engine.
    threads : int, keyword-only
        Threads of each batch (1: serial).
    progress : callable, optional
        Called with ``(done_rows, n_rows)``.

    Returns
    -------
    RobustnessMap
    """
    from design.parameters import load_parameters
    from sim.engine import signals
    from sim.engine.batch import simulate_batch
    from sim.studies.scenarios import _cached_loop, scenario_inputs, scenario_setup

    params = load_parameters() if params is None else params
    name = scenario or controller_scenario(controller, params)
    if params.scenario(name).controller != controller:
        raise ValueError(f"scenario: {name!r} runs {params.scenario(name).controller!r}, not "
                         f"{controller!r}")
    gains = tuple(float(g) for g in gain_scales)
    delays = tuple(float(d) for d in delays_s)
    if not gains or min(gains) <= 0.01 or max(gains) > 100:
        raise ValueError(f"gain_scales: expected values in (0.01, 100] (the unit's gain over "
                         f"the model), got {gains!r}")
    if not delays or min(delays) < 0:
        raise ValueError(f"delays_s: expected values >= 0 (s), got {delays!r}")
    nominal = scenario_setup(name, params, plant="rig", duration=duration)
    rig0 = params.rig
    rows = []
    for i, d in enumerate(delays):
        runs = []
        for g in gains:
            rig = dataclasses.replace(rig0, unit_gain_scale=(g, g, g), delay_s=d)
            runs.append(scenario_setup(name, dataclasses.replace(params, rig=rig), plant="rig",
                                       design=nominal.design, duration=duration))
        loop = _cached_loop(runs[0])
        if any(_cached_loop(r) is not loop for r in runs):  # pragma: no cover
            raise RuntimeError("robustness: a gain scale changed the loop's structure")
        n = signals.step_count(runs[0].duration, loop.plant_dt)
        t = np.arange(n + 1) * loop.plant_dt
        ins = [scenario_inputs(name, r.params, t, n_noise=loop.n_noise, plant="rig")
               for r in runs]
        states = [r.initial_states() for r in runs]
        noise = ins[0]["noise"]
        batch = simulate_batch(
            loop, duration=runs[0].duration, x0=np.array([s["x0"] for s in states]),
            reference=ins[0]["reference"],
            disturbance=np.array([x["disturbance"] for x in ins]), noise=noise,
            z0=np.array([s["z0"] for s in states]),
            xs0=None if states[0]["xs0"] is None else np.array([s["xs0"] for s in states]),
            p=np.array([r.p for r in runs]), limits=ins[0]["limits"], engine=engine,
            threads=threads)
        row = []
        for j, r in enumerate(runs):
            st = batch.status[j]
            m = r.result(batch.trajectory(j), loop).metrics() if st.completed else None
            row.append(_cell(name, st, m))
        rows.append(tuple(row))
        if progress is not None:
            progress(i + 1, len(delays))
    return RobustnessMap(controller, name, gains, delays, float(nominal.duration), tuple(rows))


_COLOURS = ("#d7301f", "#fdae61", "#1a9850")     # diverged, bounded not tracking, stable


def _draw(ax, rmap: RobustnessMap, *, labels: bool = True):
    from matplotlib.colors import ListedColormap

    cls = rmap.classes()
    ax.imshow(cls, cmap=ListedColormap(_COLOURS), vmin=-0.5, vmax=2.5, origin="lower",
              aspect="auto")
    ax.set_xticks(range(len(rmap.gain_scales)), [f"{g:.2g}" for g in rmap.gain_scales])
    ax.set_yticks(range(len(rmap.delays_s)), [f"{d * 1e3:.0f}" for d in rmap.delays_s])
    ax.set_xlabel("unit's input-gain scale (unknown)")
    ax.set_ylabel("dead time (ms)")
    if labels:
        worst = rmap.worst_rms()
        for i in range(cls.shape[0]):
            for j in range(cls.shape[1]):
                w = worst[i, j]
                txt = "div." if cls[i, j] == DIVERGED else f"{w:.2g}" if w < 100 else f"{w:.0f}"
                ax.text(j, i, txt, ha="center", va="center", fontsize=7)
    ax.set_title(f"{rmap.controller} ({rmap.scenario})", fontsize=9)


def _legend(fig):
    from matplotlib.patches import Patch

    from sim.output.verdict import TRACKING_BOUND_DEG

    fig.legend(handles=[Patch(color=_COLOURS[2], label=f"stable (RMS <= {TRACKING_BOUND_DEG:g}"
                                                         f" deg every axis)"),
                        Patch(color=_COLOURS[1], label="bounded, not tracking"),
                        Patch(color=_COLOURS[0], label="diverged")],
               loc="lower center", ncol=3, fontsize=8, frameon=False)


def _replace_into(path: Path, write) -> Path:
    """``write(tmp)`` a sibling temporary file, then rename it to ``path`` (never half a file)."""
    import os

    tmp = path.with_name(f".{path.stem}.tmp{path.suffix}")
    try:
        write(tmp)
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)
    return path


def write_map(rmap: RobustnessMap, out, *, figure: bool = True) -> tuple[Path, ...]:
    """Write ``robustness.json`` (and ``robustness.png``) in directory ``out``; the paths.
    Each file is written to a temporary sibling and renamed into place."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    text = json.dumps(rmap.to_dict(), indent=2, allow_nan=False) + "\n"
    paths = [_replace_into(out / "robustness.json", lambda p: p.write_text(text))]
    if figure:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, ax = plt.subplots(figsize=(5.2, 3.8))
        _draw(ax, rmap)
        ax.set_title(f"{rmap.controller} on the rig ({rmap.duration_s:g} s): cell = worst-axis "
                     f"last-period RMS (deg)", fontsize=9)
        fig.subplots_adjust(bottom=0.25)
        _legend(fig)
        paths.append(_replace_into(out / "robustness.png", lambda p: fig.savefig(p, dpi=90)))
        plt.close(fig)
    return tuple(paths)


def comparison_figure(maps: Sequence[RobustnessMap], path) -> Path:
    """One PNG with the maps of ``maps`` side by side (e.g. the five laws and the LQR)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    n = len(maps)
    cols = min(3, n)
    rows = math.ceil(n / cols)
    fig, axes = plt.subplots(rows, cols, figsize=(3.6 * cols, 2.9 * rows + 0.6), squeeze=False)
    for ax, m in zip(axes.ravel(), maps):
        _draw(ax, m)
    for ax in axes.ravel()[n:]:
        ax.axis("off")
    d = maps[0].duration_s if maps else 0
    fig.suptitle(f"Stable on the rig over the unit's input-gain scale x dead time ({d:g} s per "
                 f"cell; cell = worst-axis last-period RMS, deg)", fontsize=10)
    fig.tight_layout(rect=(0, 0.06, 1, 0.95))
    _legend(fig)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    _replace_into(path, lambda p: fig.savefig(p, dpi=80))
    plt.close(fig)
    return path


def map_text(rmap: RobustnessMap) -> str:
    """The map as a text table: rows dead times, columns gain scales; a cell ``ok 1.3`` (stable,
    worst-axis RMS in deg), ``no 3.5`` (bounded, not tracking) or ``div`` (diverged)."""
    cls, worst = rmap.classes(), rmap.worst_rms()

    def num(w):
        return f"{w:.2g}" if w < 100 else f"{w:.0f}"

    head = "delay \\ gain " + "".join(f"{g:>10.3g}" for g in rmap.gain_scales)
    lines = [f"{rmap.controller} ({rmap.scenario} on the rig, {rmap.duration_s:g} s): stable "
             f"cells {int((cls == STABLE).sum())} of {cls.size}", head]
    for i, d in enumerate(rmap.delays_s):
        cells = ["div" if c == DIVERGED else f"{'ok' if c == STABLE else 'no'} {num(w)}"
                 for c, w in zip(cls[i], worst[i])]
        lines.append(f"{d * 1e3:>8.0f} ms  " + "".join(f"{c:>10}" for c in cells))
    return "\n".join(lines)


def command(args) -> int:
    """``hover-sim robustness CONTROLLER|all`` (see :mod:`sim.cli`)."""
    import sys

    from design.parameters import ConfigError, load_parameters
    from design.registry import CONTROLLER_NAMES
    from sim.output.staging import check_out_dir, staged_output

    params = load_parameters(args.config, overrides=args.overrides)
    if args.controller != "all" and args.controller not in CONTROLLER_NAMES:
        raise ConfigError([f"CONTROLLER: unknown controller {args.controller!r}; known: "
                           f"{', '.join(CONTROLLER_NAMES)}, or all"])
    try:
        gains = parse_grid(args.gain_scale, name="--gain-scale") if args.gain_scale \
            else DEFAULT_GAIN_SCALES
        delays = parse_grid(args.delay, name="--delay") if args.delay else DEFAULT_DELAYS_S
    except ValueError as exc:
        raise ConfigError([str(exc)]) from None
    if min(gains) <= 0.01 or max(gains) > 100:
        raise ConfigError([f"--gain-scale: expected scales in (0.01, 100] (the unit's gain over "
                           f"the model), got {min(gains):g} .. {max(gains):g}"])
    if min(delays) < 0 or max(delays) > 1.0:
        raise ConfigError([f"--delay: expected dead times in [0, 1] s, got {delays}"])
    if args.scenario and args.controller == "all":
        raise ConfigError(["--scenario: give a CONTROLLER, not all"])
    names = CONTROLLER_NAMES if args.controller == "all" else (args.controller,)
    out = check_out_dir(Path(args.out) if args.out else Path("out") / "robustness")
    maps, written = [], []
    with staged_output(out, what="the robustness map",
                       stale=(*names, "comparison.png")) as stage:
        for c in names:
            def progress(i, n, c=c):
                if not args.quiet:
                    print(f"robustness {c}: {i}/{n} dead times", file=sys.stderr, flush=True)
            m = robustness_map(c, params, gain_scales=gains, delays_s=delays,
                               duration=args.duration or DEFAULT_DURATION_S,
                               scenario=args.scenario, engine=args.engine,
                               threads=args.threads, progress=progress)
            maps.append(m)
            written += [out / Path(p).relative_to(stage)
                        for p in write_map(m, stage / c, figure=not args.no_figures)]
            if args.format == "text":
                print(map_text(m))
        if len(maps) > 1 and not args.no_figures:
            comparison_figure(maps, stage / "comparison.png")
            written.append(out / "comparison.png")
    if args.format == "json":
        print(json.dumps({m.controller: m.to_dict() for m in maps}, indent=2, allow_nan=False))
    for p in written:
        print(f"wrote {p}", file=sys.stderr if args.format == "json" else sys.stdout)
    return 0
