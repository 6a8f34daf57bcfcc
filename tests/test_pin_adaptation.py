"""Pins the direction of every adaptive law in closed loop (issue 13, item 5).

In the paper runs the estimates move slowly (the output-feedback b0_hat by 7e-5 in 60 s), so a
law with the wrong sign can go unnoticed.  Here each law runs in its scenario for a few seconds
(on the nonlinear plant; the STR and the output-feedback MRAC on the linear one), with
adaptation gains and a reference switching fast enough to excite it, from initial estimates
that are wrong on purpose, and the estimate must end much closer to the true value than it
started (error ratio below :data:`TOWARD`).  With the sign of a law flipped (in generated/ or
in sim/controllers.py) the ratio is above 1 or the loop diverges; this was checked by hand
when the test was written.

* full-state MRAC (Eq. 43): the inertia estimate theta1 / bm0, from above and from below;
* output-feedback MRAC (Eq. 56-57): b0_hat from below (the paper's case, I(0) > I), and the
  Lyapunov function of the parameter errors ``b0 |theta - theta*|^2 / gamma2 +
  (b0_hat - b0)^2 / gamma1``, which the gradient laws make non-increasing (its derivative is
  ``-eps^2``).  From above, b0_hat is driven mostly by the theta errors (the cross term of
  ``eps = b0 phi^T theta~ + b0~ eta``) and need not approach b0 in a short run;
* MRAC with disturbance rejection (Eq. 58): d_hat from above and from below a 1 N m step;
* indirect STR (Eq. 60-62): the RLS estimates [a1, a2, b0, b1] from both sides.
"""

from __future__ import annotations

import numpy as np
import pytest

from design.parameters import AXES, parameters_from_dict
from sim.engine import DivergenceError
from sim.studies.scenarios import run_scenario

#: An estimate "moves toward the true value": its final error is below this fraction of the
#: initial one.
TOWARD = 0.6
#: A reference that switches every second (period 2 s, the shortest the paper's STR sampling
#: h = 0.5 s allows) excites the MRAC laws within a few seconds.
FAST = {"reference": {"period_s": 2.0}}


def _run(name: str, overrides: dict, duration: float, law: str, plant: str | None = None):
    params = parameters_from_dict({**FAST, **overrides})
    try:
        return run_scenario(name, params, duration=duration, plant=plant)
    except DivergenceError as exc:   # what a flipped law usually does
        pytest.fail(f"{law}: the closed loop diverged ({exc}); does the law adapt in the "
                    f"wrong direction?")


def _toward(law: str, name: str, est0, est1, true):
    est0, est1, true = (np.asarray(v, dtype=float) for v in (est0, est1, true))
    ratio = np.abs(est1 - true) / np.abs(est0 - true)
    bad = [f"{law}: {a} {name} {e0:.5g} -> {e1:.5g} (true {tv:.5g}): error ratio {q:.3g} "
           f"(>= {TOWARD}: it does not move toward the true value)"
           for a, e0, e1, tv, q in zip(AXES, est0, est1, true, ratio) if not q < TOWARD]
    assert not bad, "\n".join(bad)


@pytest.mark.parametrize("initial", [[0.09, 0.03, 0.2], [0.03, 0.09, 0.06]],
                         ids=["above-below-above", "below-above-below"])
def test_mrac_fsf_inertia_estimates_move_toward_the_true_inertias(initial):
    r = _run("mrac_fsf", {"mrac_fsf": {"gamma": [20.0] * 3, "initial_inertia": initial}}, 4.0,
             "full-state MRAC theta' = -Gamma Psi^T P e (Eq. 43)")
    est = r.estimates["inertia_hat"]
    np.testing.assert_allclose(est[0], initial, rtol=1e-12)
    _toward("full-state MRAC (Eq. 43)", "inertia estimate", est[0], est[-1],
            r.true_values["inertia_hat"])


# b0_hat(0) = 1/I(0) = 5, 5, 1.25 against b0 = 1/I = 18.1, 18.1, 9.06; gamma1 is 1e4 times the
# paper's (10), gamma2 100 times, so that b0_hat moves by several units in 3 s
OF = {"mrac_of": {"gamma1": [1e5] * 3, "gamma2": [1e3] * 3, "initial_inertia": [0.2, 0.2, 0.8]},
      "reference": {"period_s": 4.0}}


@pytest.fixture(scope="module")
def of_run():
    # the linear plant: the error model behind Eq. 56-57 (and its Lyapunov function) holds
    # exactly there, without the gyroscopic coupling of Eq. 6
    return _run("mrac_of", OF, 3.0, "output-feedback MRAC b0_hat' = -gamma1 eta eps (Eq. 56)",
                plant="linear")


def test_mrac_of_b0_hat_moves_toward_the_true_gain(of_run):
    b0 = of_run.estimates["b0_hat"]
    np.testing.assert_allclose(b0[0], [5.0, 5.0, 1.25], rtol=1e-12)
    _toward("output-feedback MRAC b0_hat' = -gamma1 eta eps (Eq. 56)", "b0_hat", b0[0], b0[-1],
            of_run.true_values["b0_hat"])


def test_mrac_of_parameter_error_lyapunov_function_decreases(of_run):
    g1, g2 = OF["mrac_of"]["gamma1"], OF["mrac_of"]["gamma2"]
    bad = []
    for j, axis in enumerate(AXES):
        b0 = of_run.true_values["b0_hat"][j]
        th = np.column_stack([of_run.estimates[f"theta{k}"][:, j] for k in range(1, 6)])
        th_true = np.array([of_run.true_values[f"theta{k}"][j] for k in range(1, 6)])
        v = (b0 * np.sum((th - th_true) ** 2, axis=1) / g2[j]
             + (of_run.estimates["b0_hat"][:, j] - b0) ** 2 / g1[j])
        rise = float(np.max(np.diff(v)))
        if rise > 1e-9 * v[0] or not v[-1] < 0.99 * v[0]:
            bad.append(f"output-feedback MRAC (Eq. 56-57) {axis}: V = b0 |theta~|^2 / gamma2 + "
                       f"b0_hat~^2 / gamma1 goes {v[0]:.6g} -> {v[-1]:.6g}, largest rise "
                       f"{rise:.3g} (the gradient laws make V' = -eps^2 <= 0)")
    assert not bad, "\n".join(bad)


@pytest.mark.parametrize("d0", [[2.0, -1.0, 0.5], [-1.0, 1.0, -0.5]],
                         ids=["above-below-above", "below-above-below"])
def test_mrac_dr_disturbance_estimate_moves_toward_the_disturbance(d0):
    step = {"axis": "pitch", "torque_nm": 1.0, "time_s": 0.0}
    over = {"mrac_dr": {"d0": d0}, "scenario": {"mrac_dr": {"disturbance": step}}}
    r = _run("mrac_dr", over, 3.0, "MRAC-DR d_hat' = gamma_d . e (Eq. 58)")
    d_hat = r.estimates["d_hat"]
    np.testing.assert_allclose(d_hat[0], d0, rtol=1e-12)
    np.testing.assert_allclose(r.d[-1], [1.0, 0.0, 0.0])
    _toward("MRAC-DR d_hat' = gamma_d . e (Eq. 58)", "d_hat", d_hat[0], d_hat[-1], r.d[-1])


_RLS = ("a1", "a2", "b0", "b1")


@pytest.mark.parametrize("theta0", [None, [[-2.5, 1.5, 3.0, 3.0]] * 3],
                         ids=["paper-theta0", "other-side"])
def test_istr_rls_estimates_move_toward_the_true_parameters(theta0):
    # true [a1, a2, b0, b1] = [-2, 1, h^2/2I, h^2/2I]: the paper's theta(0) = [-1.5, 0.5, 2, 2]
    # (1, 1 for yaw) is off on every component, the other one from the other side
    over = {"istr": {"p0": 1e4, **({"theta0": theta0} if theta0 else {})},
            "reference": {"period_s": 5.0}}
    r = _run("istr_linear", over, 6.0, "STR RLS theta += K eps (Eq. 62)")
    est = np.stack([r.estimates[k] for k in _RLS], axis=-1)
    true = np.stack([np.asarray(r.true_values[k]) for k in _RLS], axis=-1)
    err0 = np.linalg.norm(est[0] - true, axis=-1)
    err1 = np.linalg.norm(est[-1] - true, axis=-1)
    ratio = err1 / err0
    bad = [f"STR RLS theta += K eps (Eq. 62) {a}: |theta - theta*| {e0:.4g} -> {e1:.4g}, "
           f"ratio {q:.3g} (>= {TOWARD}); theta(T) = {np.round(est[-1, j], 4).tolist()}, "
           f"true {np.round(true[j], 4).tolist()}"
           for j, (a, e0, e1, q) in enumerate(zip(AXES, err0, err1, ratio)) if not q < TOWARD]
    assert not bad, "\n".join(bad)
