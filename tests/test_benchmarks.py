"""The field's benchmark problems (sim.studies.benchmarks): each plant one file, run by the engine
through sim.export.pycontrol.  The literature numbers are computed from the stated plants."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("control")

from sim.studies.benchmarks import astrom_wittenmark as aw  # noqa: E402
from sim.studies.benchmarks import rohrs  # noqa: E402
from sim.studies.benchmarks.siso_mrac import SisoMRAC  # noqa: E402
from sim.engine import DivergenceError  # noqa: E402


def _ideal(a, b, am, bm):
    """Perfect model following of b/(s+a) by bm/(s+am) with u = theta1 uc - theta2 y."""
    return bm / b, (am - a) / b


@pytest.mark.parametrize("rule", ["lyapunov", "mit"])
def test_astrom_wittenmark_first_order_mrac_recovers_the_ideal_gains(rule):
    ideal = _ideal(aw.A, aw.B, aw.AM, aw.BM)                    # (4, 2) for the book's plant
    tr = aw.run(SisoMRAC(am=aw.AM, bm=aw.BM, gamma=1.0, theta0=(0.0, 0.0), rule=rule, dt=0.01),
                duration=400.0)
    th = tr.log[:, [tr.log_names.index("theta1"), tr.log_names.index("theta2")]]
    assert th[-1] == pytest.approx(ideal, rel=0.05)
    # and the estimates approach them: the error shrinks from the first to the last 100 s
    err = np.abs(th - np.array(ideal)).max(axis=1)
    assert err[-1] < 0.2 * err[10000]


def test_astrom_wittenmark_lyapunov_rule_decreases_v():
    """V = e^2/2 + b |theta~|^2 / (2 gamma) is non-increasing along the Lyapunov rule."""
    g = 1.0
    tr = aw.run(SisoMRAC(am=aw.AM, bm=aw.BM, gamma=g, theta0=(0.0, 0.0), dt=0.001),
                duration=20.0)
    ideal = np.array(_ideal(aw.A, aw.B, aw.AM, aw.BM))
    th = tr.log[:, [tr.log_names.index("theta1"), tr.log_names.index("theta2")]]
    e = tr.log[:, tr.log_names.index("e")]
    V = e ** 2 / 2 + aw.B * ((th - ideal) ** 2).sum(axis=1) / (2 * g)
    assert np.all(np.diff(V) <= 1e-6 * V[0])


def test_rohrs_counterexample_unstable_and_sigma_bounded():
    w = rohrs.phase_crossover()                 # the plant's -180 deg frequency (16.1 rad/s)
    import control

    G = complex(np.squeeze(control.evalfr(rohrs.plant(), 1j * w)))
    assert abs(np.angle(G)) == pytest.approx(np.pi, abs=1e-9)
    assert w == pytest.approx(16.1, abs=0.01)   # the published reference frequency

    def ref(t):
        return 0.3 + 1.85 * np.sin(w * t)

    plain = SisoMRAC(am=rohrs.AM, bm=rohrs.BM, gamma=rohrs.GAMMA, theta0=rohrs.THETA0, dt=0.005)
    with pytest.raises(DivergenceError):
        aw.run(plain, duration=60.0, plant_sys=rohrs.plant(), reference=ref)
    robust = SisoMRAC(am=rohrs.AM, bm=rohrs.BM, gamma=rohrs.GAMMA, theta0=rohrs.THETA0,
                      sigma=0.3, dt=0.005)
    tr = aw.run(robust, duration=60.0, plant_sys=rohrs.plant(), reference=ref)
    y = np.abs(tr.x).max(axis=1)
    assert y.max() < 1.0 and y[-2000:].max() <= 1.05 * y[2000:4000].max()   # bounded
    # a constant reference (no excitation at the crossover) keeps even the plain law stable
    tr = aw.run(plain, duration=60.0, plant_sys=rohrs.plant(), reference=lambda t: 2.0 + 0 * t)
    assert np.abs(tr.x).max() < 1.0


def test_wing_rock_concurrent_learning_recovers_the_weights_without_pe():
    from sim.studies.benchmarks import wing_rock as wr
    from sim.output.excitation import excitation_metrics

    def ref(t):   # two pulses, then nothing: the regressor is not persistently exciting
        return np.where((t >= 5) & (t < 10), 1.0, 0.0) + np.where((t >= 15) & (t < 20), -1.0, 0.0)

    w_true = np.array(wr.W_TRUE)
    cl = wr.run(wr.WingRockCL(), duration=40.0, reference=ref)
    plain = wr.run(wr.WingRockCL(learn=False), duration=40.0, reference=ref)
    assert np.abs(cl.log[-1, :6] - w_true).max() < 0.01 * np.abs(w_true).max()
    assert np.abs(plain.log[-1, :6] - w_true).max() > 0.1      # Lyapunov law alone: not
    # no PE: over the last 15 s the regressor Phi(x) is nearly constant (x -> 0)
    late = cl.t >= 25.0
    Phi = np.stack(wr.phi(cl.x[late, 0], cl.x[late, 1]), axis=1)
    m = excitation_metrics(cl.t[late], Phi, window_s=5.0)
    assert m["excitation_max_eig"] < 1e-6 * m["excitation_run_max_eig"]
