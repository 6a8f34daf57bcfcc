"""Concurrent learning against the paper's law: both runs on the same reference, per axis.

:func:`compare_concurrent` simulates the ``mrac_fsf`` scenario (Eq. 43, Table II) and the
``mrac_cl`` scenario (the same reference, duration, plant and Table II design, plus the
recorded points' term of :mod:`derive.mrac_cl`) and collects both inertia estimates, the truth
and the history stack's minimum singular value; :func:`plot_comparison` draws one figure per
axis.  ``python -m sim.studies.concurrent --out DIR`` writes the figures and prints the final
estimates.  :func:`comparison_from_results` builds the comparison from two runs already made
and :func:`report_section` writes the ``hover-sim paper`` report's section "Concurrent learning
(beyond the paper)" (the ``mrac_cl`` scenario runs there ``beside`` ``mrac_fsf``).
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from design.schema import AXES

__all__ = ["ConcurrentComparison", "compare_concurrent", "comparison_from_results",
           "plot_comparison", "report_section", "main"]


@dataclass(frozen=True)
class ConcurrentComparison:
    """Both laws' inertia estimates on one reference.

    Attributes
    ----------
    t : ndarray (N,)
        Time (s).
    inertia_fsf, inertia_cl : ndarray (N, 3)
        Inertia estimates ``theta1 / bm0`` of ``mrac_fsf`` and ``mrac_cl`` (kg m^2).
    sigma_min : ndarray (N, 3)
        Minimum singular value of ``mrac_cl``'s history stack.
    inertia_true : tuple of 3 floats
        The simulated plant's inertias.
    plant : str
        Plant kind.
    """

    t: np.ndarray
    inertia_fsf: np.ndarray
    inertia_cl: np.ndarray
    sigma_min: np.ndarray
    inertia_true: tuple
    plant: str

    def final_relative_errors(self) -> dict:
        """``{'mrac_fsf': (pitch, roll, yaw), 'mrac_cl': (...)}``: ``|I_hat(T) / I - 1|``."""
        true = np.asarray(self.inertia_true)
        return {name: tuple(float(v) for v in np.abs(est[-1] / true - 1.0))
                for name, est in (("mrac_fsf", self.inertia_fsf), ("mrac_cl", self.inertia_cl))}


def compare_concurrent(params=None, *, duration: float | None = None, plant: str | None = None,
                       scenarios: tuple[str, str] = ("mrac_fsf", "mrac_cl"),
                       engine: str = "auto") -> ConcurrentComparison:
    """Run the paper's law and concurrent learning on the same reference.

    Parameters
    ----------
    params : ParameterSet, optional
        Default: the paper's set.
    duration : float, optional
        Simulated time (s); default the scenarios' (the paper's 60 s).
    plant : str, optional
        Plant kind override (``'nonlinear'``, ``'linear'``, ``'rig'``).
    scenarios : (str, str)
        The paper-law and the concurrent-learning scenario ids.
    engine : str
        :func:`sim.engine.simulate`'s engine.

    Returns
    -------
    ConcurrentComparison
    """
    from sim.studies.scenarios import run_scenario

    fsf = run_scenario(scenarios[0], params, duration=duration, plant=plant, engine=engine)
    cl = run_scenario(scenarios[1], params, duration=duration, plant=plant, engine=engine)
    return comparison_from_results(fsf, cl, names=scenarios)


def comparison_from_results(fsf, cl, *, names: tuple[str, str] = ("mrac_fsf", "mrac_cl")
                            ) -> ConcurrentComparison:
    """The comparison of two :class:`sim.output.results.SimResult` (the paper's law, then
    concurrent learning; ``cl`` must log ``sigma_min``).

    Raises
    ------
    ValueError
        The runs do not share the reference and duration.
    """
    if fsf.t.shape != cl.t.shape or not np.allclose(fsf.u_c, cl.u_c):
        raise ValueError(f"scenarios: {names} must share the reference and duration")
    return ConcurrentComparison(t=cl.t, inertia_fsf=fsf.estimates["inertia_hat"],
                                inertia_cl=cl.estimates["inertia_hat"],
                                sigma_min=cl.estimates["sigma_min"],
                                inertia_true=tuple(cl.true_values["inertia_hat"]), plant=cl.plant)


def plot_comparison(cmp: ConcurrentComparison, out_dir, *, dpi: int = 80,
                    prefix: str = "concurrent") -> list[Path]:
    """One PNG per axis: both estimates and the truth (top), the stack's sigma_min (bottom).

    Returns
    -------
    list of Path
        ``<out_dir>/<prefix>_<axis>.png``.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    for i, axis in enumerate(AXES):
        fig, (a0, a1) = plt.subplots(2, 1, figsize=(6.4, 4.2), sharex=True,
                                     gridspec_kw={"height_ratios": [2, 1]})
        a0.plot(cmp.t, cmp.inertia_fsf[:, i], label="mrac_fsf (Eq. 43)")
        a0.plot(cmp.t, cmp.inertia_cl[:, i], label="mrac_cl (concurrent learning)")
        a0.axhline(cmp.inertia_true[i], color="k", ls="--", lw=0.8, label="true")
        a0.set_ylabel(f"I_{axis} estimate (kg m^2)")
        a0.set_yscale("log")
        a0.legend(fontsize=7)
        a0.set_title(f"{axis}: inertia estimates, same square-wave reference ({cmp.plant})",
                     fontsize=9)
        a1.plot(cmp.t, cmp.sigma_min[:, i], color="C2")
        a1.set_ylabel("stack sigma_min")
        a1.set_xlabel("t (s)")
        fig.tight_layout()
        path = out / f"{prefix}_{axis}.png"
        fig.savefig(path, dpi=dpi)
        plt.close(fig)
        paths.append(path)
    return paths


def report_section(cmp: ConcurrentComparison, *, names: tuple[str, str] = ("mrac_fsf", "mrac_cl"),
                   figures=(), base: Path | None = None) -> str:
    """The report's markdown section "Concurrent learning (beyond the paper)": per axis the
    true inertia, both laws' final estimates and relative errors, and the history stack's
    final minimum singular value; then the figures (linked relative to ``base``)."""
    import os

    err = cmp.final_relative_errors()
    lines = ["## Concurrent learning (beyond the paper)", "",
             f"The `{names[1]}` scenario (Eq. 43 plus the recorded points' term, "
             f"`derive/mrac_cl.py`) run beside `{names[0]}` with the same reference, duration, "
             f"plant ({cmp.plant}) and Table II design. Final inertia estimates "
             f"(t = {cmp.t[-1]:g} s) against the simulated plant's:", "",
             f"| axis | true (kg m^2) | `{names[0]}` | error | `{names[1]}` | error | "
             "stack sigma_min |", "|---|---|---|---|---|---|---|"]
    for i, axis in enumerate(AXES):
        lines.append(f"| {axis} | {cmp.inertia_true[i]:.4g} | {cmp.inertia_fsf[-1, i]:.4g} | "
                     f"{100 * err[names[0]][i]:.3g} % | {cmp.inertia_cl[-1, i]:.4g} | "
                     f"{100 * err[names[1]][i]:.3g} % | {cmp.sigma_min[-1, i]:.3g} |")
    lines.append("")
    worst = max(err[names[1]])
    lines += [f"Every axis of `{names[1]}` ends within {100 * worst:.3g} % of the truth; "
              f"`{names[0]}`'s worst axis is {100 * max(err[names[0]]):.3g} % off (its "
              "estimates converge only where the square wave excites them). sigma_min > 0 is "
              "the rank condition on the recorded stack that replaces persistent excitation.",
              ""]
    for path in figures:
        rel = Path(os.path.relpath(Path(path), base)).as_posix() if base is not None \
            else Path(path).as_posix()
        lines.append(f"![{Path(path).stem}]({rel})")
    return "\n".join(lines).rstrip("\n") + "\n"


def main(argv=None) -> int:
    """``python -m sim.studies.concurrent [--out DIR] [--plant P] [--cl-scenario S] [--prefix X]``."""
    ap = argparse.ArgumentParser(prog="python -m sim.studies.concurrent",
                                 description="mrac_fsf against mrac_cl on the same reference")
    ap.add_argument("--out", default="out/concurrent")
    from design.registry import PLANT_KINDS

    ap.add_argument("--plant", choices=tuple(PLANT_KINDS), default=None)
    ap.add_argument("--duration", type=float, default=None)
    ap.add_argument("--cl-scenario", default="mrac_cl",
                    help="the concurrent-learning scenario (e.g. mrac_cl_rig with --plant rig)")
    ap.add_argument("--prefix", default="concurrent")
    args = ap.parse_args(argv)
    cmp = compare_concurrent(duration=args.duration, plant=args.plant,
                             scenarios=("mrac_fsf", args.cl_scenario))
    paths = plot_comparison(cmp, args.out, prefix=args.prefix)
    err = cmp.final_relative_errors()
    for i, axis in enumerate(AXES):
        print(f"{axis}: true {cmp.inertia_true[i]:.4f}  mrac_fsf {cmp.inertia_fsf[-1, i]:.4f} "
              f"({100 * err['mrac_fsf'][i]:.1f} % off)  mrac_cl {cmp.inertia_cl[-1, i]:.4f} "
              f"({100 * err['mrac_cl'][i]:.2f} % off)  sigma_min {cmp.sigma_min[-1, i]:.3g}")
    for p in paths:
        print(p)
    return 0


if __name__ == "__main__":
    sys.exit(main())
