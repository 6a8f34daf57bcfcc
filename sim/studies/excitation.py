"""Excitation figures: the windowed information matrix's minimum eigenvalue per adaptive law.

``python -m sim.studies.excitation [SCENARIO ...] [--out DIR]`` runs each scenario (default: the
adaptive scenarios of the paper run, ``mrac_fsf``, ``mrac_of``, ``mrac_dr``, ``istr_linear`` and
``mrac_cl``), draws ``lambda_min(R(t))`` per axis against the PE level
(:mod:`sim.output.excitation`) and prints the metrics.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np

from design.schema import AXES

__all__ = ["DEFAULT_SCENARIOS", "plot_excitation", "main"]

DEFAULT_SCENARIOS = ("mrac_fsf", "mrac_of", "mrac_dr", "istr_linear", "mrac_cl")


def plot_excitation(result, path, *, dpi: int = 80) -> Path:
    """One PNG: ``lambda_min(R(t))`` of each axis's regressor and its PE level (log scale).

    Parameters
    ----------
    result : SimResult
        A run of a controller that logs ``regressor1..n``.
    path : str or Path
        Output file.

    Raises
    ------
    ValueError
        The result has no regressor logs.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from sim.output.excitation import PE_LEVEL_REL, regressor_names, windowed_information

    names = regressor_names(result.estimates)
    if not names:
        raise ValueError(f"result: {result.scenario} logs no regressor (regressor1..n)")
    m = result.metrics()
    fig, ax = plt.subplots(figsize=(6.4, 3.2))
    mask = np.asarray(result.sample_mask, dtype=bool)
    for j, axis in enumerate(AXES):
        phi = np.stack([np.asarray(result.estimates[k])[:, j] for k in names], axis=1)
        window = m[axis]["excitation_window_s"]
        if not math.isfinite(window):
            continue
        t_end, lo, _ = windowed_information(result.t[mask], phi[mask], window)
        line, = ax.semilogy(t_end, np.maximum(lo, 1e-300), label=f"{axis} lambda_min(R)")
        ax.axhline(m[axis]["pe_level"], color=line.get_color(), ls=":", lw=0.8)
    ax.set_xlabel("window end t (s)")
    ax.set_ylabel(f"lambda_min, window {window:g} s")
    ax.set_title(f"{result.scenario}: excitation of the regressor ({len(names)} signals); "
                 f"dotted: PE level ({PE_LEVEL_REL:.0%} of the run's largest)", fontsize=8)
    ax.legend(fontsize=7)
    fig.tight_layout()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=dpi)
    plt.close(fig)
    return path


def main(argv=None) -> int:
    """Run the scenarios, write ``<out>/excitation_<scenario>.png``, print the PE metrics."""
    from sim.studies.scenarios import run_scenario

    ap = argparse.ArgumentParser(prog="python -m sim.studies.excitation")
    ap.add_argument("scenarios", nargs="*", default=list(DEFAULT_SCENARIOS))
    ap.add_argument("--out", default="out/excitation")
    args = ap.parse_args(argv)
    for name in args.scenarios:
        r = run_scenario(name)
        path = plot_excitation(r, Path(args.out) / f"excitation_{name}.png")
        m = r.metrics()
        for axis in AXES:
            a = m[axis]
            print(f"{name:12s} {axis:5s} lambda_min {a['excitation_min_eig']:.3g}.."
                  f"{a['excitation_max_eig']:.3g}  level {a['pe_level']:.3g}  "
                  f"PE share {a['pe_fraction']:.2f}  inertia error "
                  f"{a.get('inertia_rel_error_final', math.nan):+.3f}")
        print(path)
    return 0


if __name__ == "__main__":
    sys.exit(main())
