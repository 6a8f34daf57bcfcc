"""Figures with units, axis labels and readable legends (issue 22, item 3)."""

from __future__ import annotations

import re

import numpy as np
import pytest

matplotlib = pytest.importorskip("matplotlib")


def test_true_value_legend_names_the_true_quantity():
    from sim.output import figures as F

    t = np.linspace(0.0, 1.0, 11)
    fig = F.plot_estimates(t, estimates={"$\\hat I_x$": t, "$\\hat{d}$": 2 * t},
                           true_values={"$\\hat I_x$": 0.0552, "$\\hat{d}$": 1.0})
    labels = [h for ax in fig.axes for h in ax.get_legend_handles_labels()[1]]
    assert "true $I_x$ = 0.0552" in labels and "true $d$ = 1" in labels
    assert not any("hat" in lab and "true" in lab for lab in labels)


def test_crowded_legend_goes_beside_the_panel():
    from sim.output import figures as F

    t = np.linspace(0.0, 1.0, 11)
    est = {f"$\\hat a_{k}$": k * t for k in range(4)}
    fig = F.plot_estimates(t, estimates=est, true_values={k: 1.0 for k in est},
                           groups=[list(est)], ylabels=["a (1)"])
    legend = fig.axes[0].get_legend()
    assert legend is not None and legend._loc != 0          # not 'best': anchored outside
    assert legend.get_bbox_to_anchor().x0 > fig.axes[0].get_position().x1 * fig.bbox.width - 1


def test_voltage_bins_are_min_mean_max_of_each_bin():
    from sim.output.scenario_figures import _bins

    rng = np.random.default_rng(0)
    t = np.arange(1000) * 0.01
    v = rng.uniform(0, 24, 1000)
    tm, lo, mean, hi = _bins(t, v, 10)
    chunks = v.reshape(10, 100)
    np.testing.assert_allclose(lo, chunks.min(axis=1))
    np.testing.assert_allclose(hi, chunks.max(axis=1))
    np.testing.assert_allclose(mean, chunks.mean(axis=1))
    np.testing.assert_allclose(tm, t.reshape(10, 100)[:, [0, -1]].mean(axis=1))


def test_rig_voltage_figure_is_an_envelope_over_long_records(tmp_path):
    from sim.output import scenario_figures as SF

    t = np.arange(0, 120.0, 0.002)
    volts = np.column_stack([12 + 12 * np.sign(np.sin(2 * np.pi * 50 * t))] * 4)
    captured = {}
    from matplotlib.axes import Axes

    orig = Axes.fill_between

    def spy(self, *a, **k):
        captured.setdefault("fills", 0)
        captured["fills"] += 1
        return orig(self, *a, **k)

    Axes.fill_between = spy
    try:
        path = SF._voltage_figure(tmp_path / "v.png", t, volts, (0.0, 24.0), title="x")
    finally:
        Axes.fill_between = orig
    assert path.is_file() and captured["fills"] == 4          # one envelope per motor


def test_montecarlo_box_plots_have_titles_and_units():
    from sim.output.montecarlo_files import FIGURE_METRICS, METRIC_LABELS

    assert set(FIGURE_METRICS) <= set(METRIC_LABELS)
    for key in FIGURE_METRICS:
        title, ylabel = METRIC_LABELS[key]
        assert title != key and " " in title, title          # words, not the raw key
        assert re.search(r"\((deg|%|s|N m|1)\)$", ylabel), ylabel


def test_str_estimate_panels_carry_units(tmp_path):
    from design.parameters import load_parameters
    from sim.output.scenario_figures import scenario_figures
    from sim.studies.scenarios import run_scenario

    r = run_scenario("istr_linear", load_parameters(), duration=3.0)
    import matplotlib.figure

    seen = []
    orig = matplotlib.figure.Figure.savefig

    def spy(self, *a, **k):
        seen.append([ax.get_ylabel() for ax in self.axes])
        return orig(self, *a, **k)

    matplotlib.figure.Figure.savefig = spy
    try:
        paths = scenario_figures(r, tmp_path)
    finally:
        matplotlib.figure.Figure.savefig = orig
    idx = [p.name for p in paths].index("fig14_all_str_estimates.png")
    ylabels = seen[idx]
    assert len(ylabels) == 6
    assert sum("(1)" in y for y in ylabels) == 3 and sum("rad/(N m)" in y for y in ylabels) == 3
