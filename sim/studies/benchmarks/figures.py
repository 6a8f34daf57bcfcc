"""``python -m sim.studies.benchmarks.figures [--out DIR]``: one PNG per benchmark problem."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

__all__ = ["main"]


def main(argv=None) -> int:
    """Draw ``benchmark_astrom_wittenmark.png``, ``benchmark_rohrs.png``,
    ``benchmark_wing_rock.png`` into ``--out``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from sim.studies.benchmarks import astrom_wittenmark as aw
    from sim.studies.benchmarks import rohrs
    from sim.studies.benchmarks import wing_rock as wr
    from sim.studies.benchmarks.siso_mrac import SisoMRAC
    from sim.engine import DivergenceError

    ap = argparse.ArgumentParser(prog="python -m sim.studies.benchmarks.figures")
    ap.add_argument("--out", default="out/benchmarks")
    out = Path(ap.parse_args(argv).out)
    out.mkdir(parents=True, exist_ok=True)

    fig, ax = plt.subplots(figsize=(6.4, 3.0))
    for rule, ls in (("lyapunov", "-"), ("mit", "--")):
        tr = aw.run(SisoMRAC(am=aw.AM, bm=aw.BM, gamma=1.0, theta0=(0.0, 0.0), rule=rule),
                    duration=400.0)
        for k, name in enumerate(("theta1", "theta2")):
            ax.plot(tr.t, tr.log[:, tr.log_names.index(name)], ls, color=f"C{k}",
                    label=f"{name} ({rule})")
    ax.axhline(aw.BM / aw.B, color="k", lw=0.6)
    ax.axhline((aw.AM - aw.A) / aw.B, color="k", lw=0.6)
    ax.set_xlabel("t (s)")
    ax.set_title("Astrom & Wittenmark: first-order MRAC, ideal gains bm/b and (am-a)/b (black)",
                 fontsize=8)
    ax.legend(fontsize=7, ncol=2)
    fig.tight_layout()
    fig.savefig(out / "benchmark_astrom_wittenmark.png", dpi=80)
    plt.close(fig)

    w = rohrs.phase_crossover()

    def ref(t):
        return 0.3 + 1.85 * np.sin(w * t)

    fig, ax = plt.subplots(figsize=(6.4, 3.0))
    for sigma, label in ((0.0, "plain law"), (0.3, "sigma-modification 0.3")):
        d = SisoMRAC(am=rohrs.AM, bm=rohrs.BM, gamma=rohrs.GAMMA, theta0=rohrs.THETA0,
                     sigma=sigma, dt=0.005)
        T = 60.0
        try:
            tr = aw.run(d, duration=T, plant_sys=rohrs.plant(), reference=ref)
        except DivergenceError as exc:
            T = float(exc.time) - 0.5
            tr = aw.run(d, duration=round(T / 0.005) * 0.005, plant_sys=rohrs.plant(),
                        reference=ref)
            label += f" (diverges at {exc.time:.1f} s)"
        ax.plot(tr.t, tr.log[:, tr.log_names.index("theta2")], label=f"theta2, {label}")
    ax.set_xlabel("t (s)")
    ax.set_title(f"Rohrs: r = 0.3 + 1.85 sin({w:.1f} t), the plant's -180 deg frequency",
                 fontsize=8)
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(out / "benchmark_rohrs.png", dpi=80)
    plt.close(fig)

    def pulses(t):
        return np.where((t >= 5) & (t < 10), 1.0, 0.0) + np.where((t >= 15) & (t < 20), -1.0, 0.0)

    fig, axs = plt.subplots(1, 2, figsize=(6.4, 3.0), sharey=True)
    for a, learn in zip(axs, (False, True)):
        tr = wr.run(wr.WingRockCL(learn=learn), duration=40.0, reference=pulses)
        for i in range(6):
            a.plot(tr.t, tr.log[:, i], color=f"C{i}")
            a.axhline(wr.W_TRUE[i], color=f"C{i}", ls=":", lw=0.8)
        a.set_title("concurrent learning" if learn else "Lyapunov law alone", fontsize=8)
        a.set_xlabel("t (s)")
    axs[0].set_ylabel("W estimates (dotted: true)")
    fig.suptitle("Wing rock: two pulses of r, then none (no PE)", fontsize=8)
    fig.tight_layout()
    fig.savefig(out / "benchmark_wing_rock.png", dpi=80)
    plt.close(fig)
    for p in sorted(out.glob("benchmark_*.png")):
        print(p)
    return 0


if __name__ == "__main__":
    sys.exit(main())
