"""Progress lines (sim.output.progress): aligned columns, the rate and ETA they state."""

from __future__ import annotations

import math

from sim.output.progress import Rate, format_seconds, progress_line


def test_columns_align_from_first_to_last_line():
    names = ["proportional", "istr_linear", "proportional_robust", "x"]
    lines = [progress_line(k, 10, elapsed=0.7 * k, label=n, label_width=20,
                           detail="nonlinear  sim  0.13 s", unit="scenarios")
             for k, n in zip((1, 2, 9, 10), names)]
    for word in ("nonlinear", "%", "scenarios/s", "elapsed", "ETA"):
        assert len({ln.index(word) for ln in lines}) == 1, word
    assert lines[0].split()[1] == "proportional"         # the name is the second field


def test_rate_and_eta_are_the_arithmetic_of_the_work_done():
    line = progress_line(4, 10, elapsed=2.0, label="a")
    assert "2.00 runs/s" in line and "40 %" in line
    assert line.endswith("ETA   3.0 s")                   # 6 left at 2 per second
    assert progress_line(10, 10, elapsed=5.0).endswith("ETA   0.0 s")
    assert progress_line(0, 10, elapsed=0.0).endswith("ETA     ? s")


def test_format_seconds_has_one_width():
    texts = [format_seconds(s) for s in (0.0, 9.99, 99.4, 125.0, 3599.0, math.nan)]
    assert texts[3] == " 2:05 m" and texts[-1] == "    ? s"
    assert len({len(t) for t in texts}) == 1


def test_rate_object():
    r = Rate(total=4, t0=0.0)
    assert r.eta(4) == 0.0 and math.isnan(Rate(total=4).eta(0))
