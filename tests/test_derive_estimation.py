"""Tests of derive.estimation (paper Eq. 60-62, erratum E6) against a plain numpy RLS."""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp

from derive._checks import DeriveError
from derive.estimation import RLSUpdate, regressor, rls_update

INERTIA = 0.0552
TRUE_THETA = np.array([-2.0, 1.0, 0.125 / INERTIA, 0.125 / INERTIA])  # Eq. 21


@pytest.fixture(scope="module")
def update() -> RLSUpdate:
    return rls_update()


@pytest.fixture(scope="module")
def step(update):
    """Lambdified symbolic update: (theta, P, phi, y, lam) -> (theta_next, P_next)."""
    args = [list(update.theta), list(update.P_entries), list(update.phi), update.y, update.lam]
    f = sp.lambdify(args, [update.theta_next, update.P_next, update.epsilon], "numpy")
    iu = np.triu_indices(4)

    def run(theta, P, phi, y, lam):
        th, Pn, eps = f(list(theta), list(P[iu]), list(phi), y, lam)
        return np.asarray(th, float).ravel(), np.asarray(Pn, float), float(eps)

    return run


def numpy_rls(theta, P, phi, y, lam):
    """Plain RLS with forgetting (Åström & Wittenmark Eq. 2.21), written independently."""
    eps = y - phi @ theta
    K = P @ phi / (lam + phi @ P @ phi)
    theta = theta + K * eps
    P = (np.eye(len(theta)) - np.outer(K, phi)) @ P / lam
    return theta, P, eps


def double_integrator_data(n_steps, seed=7):
    """y(t) = -a1 y(t-1) - a2 y(t-2) + b0 u(t-1) + b1 u(t-2) with a rich random input."""
    rng = np.random.default_rng(seed)
    u = rng.normal(size=n_steps)
    y = np.zeros(n_steps)
    a1, a2, b0, b1 = TRUE_THETA
    for k in range(2, n_steps):
        y[k] = -a1 * y[k - 1] - a2 * y[k - 2] + b0 * u[k - 1] + b1 * u[k - 2]
    return u, y


def run_rls(step, u, y, *, signless=False, lam=0.95):
    theta = np.array([-1.5, 0.5, 2.0, 2.0])  # authors' theta0 (interpretation I3)
    P = 100.0 * np.eye(4)
    for k in range(2, len(y)):
        phi = np.array([-y[k - 1], -y[k - 2], u[k - 1], u[k - 2]])
        if signless:  # Eq. 61 as printed
            phi = np.array([y[k - 1], y[k - 2], u[k - 1], u[k - 2]])
        theta, P, _ = step(theta, P, phi, y[k], lam)
    return theta, P


def test_regressor_restores_minus_signs():
    y1, y2, u1, u2 = sp.symbols("y1 y2 u1 u2")
    a1, a2, b0, b1 = sp.symbols("a1 a2 b0 b1")
    phi = regressor(y1, y2, u1, u2)
    assert phi.shape == (4, 1)
    assert list(phi) == [-y1, -y2, u1, u2]
    # y(t) = phi^T [a1, a2, b0, b1] is the ARX form of Eq. 21
    model = -a1 * y1 - a2 * y2 + b0 * u1 + b1 * u2
    assert sp.expand((phi.T * sp.Matrix([a1, a2, b0, b1]))[0, 0] - model) == 0
    assert list(regressor(1, 2, 3, 4)) == [-1, -2, 3, 4]


def test_regressor_bad_input():
    with pytest.raises(TypeError) as info:
        regressor("a", 1, 2, 3)
    assert str(info.value).startswith("y1:")
    with pytest.raises(TypeError) as info:
        regressor(1, 1, 2, [3])
    assert str(info.value).startswith("u2:")


def test_symbols_and_structure(update):
    assert isinstance(update, RLSUpdate)
    assert [p.name for p in update.P_entries] == [
        "p00", "p01", "p02", "p03", "p11", "p12", "p13", "p22", "p23", "p33"]
    assert update.theta.shape == (4, 1) and update.phi.shape == (4, 1)
    assert update.gain.shape == (4, 1) and update.theta_next.shape == (4, 1)
    assert update.P_next.shape == (4, 4)
    assert update.P == update.P.T
    assert set(update.P.free_symbols) == set(update.P_entries)
    # P_next symmetric (structurally: the same expression on both sides)
    assert update.P_next == update.P_next.T
    # Eq. 62
    assert sp.expand(update.epsilon - (update.y - (update.phi.T * update.theta)[0, 0])) == 0


def test_expressions_are_compact(update):
    """The update is written with shared sub-expressions (P phi, lam + phi^T P phi)."""
    exprs = list(update.theta_next) + list(update.P_next)
    replacements, reduced = sp.cse(exprs)
    total = sum(sp.count_ops(r) for _, r in replacements) + sp.count_ops(reduced)
    assert total < 200
    assert sp.count_ops(update.theta_next) < 400


def test_symbolic_matches_matrix_formula_n2():
    u = rls_update(n=2)
    P, phi, lam = u.P, u.phi, u.lam
    K = P * phi / (lam + (phi.T * P * phi)[0, 0])
    assert sp.simplify(u.gain - K) == sp.zeros(2, 1)
    assert sp.simplify(u.theta_next - (u.theta + K * u.epsilon)) == sp.zeros(2, 1)
    assert sp.simplify(u.P_next - (sp.eye(2) - K * phi.T) * P / lam) == sp.zeros(2, 2)


def test_symbolic_update_equals_numpy_rls(step):
    rng = np.random.default_rng(3)
    for _ in range(20):
        theta = rng.normal(size=4)
        M = rng.normal(size=(4, 4))
        P = M @ M.T + 0.1 * np.eye(4)
        phi = rng.normal(size=4)
        y = float(rng.normal())
        lam = float(rng.uniform(0.9, 1.0))
        th_sym, P_sym, eps_sym = step(theta, P, phi, y, lam)
        th_ref, P_ref, eps_ref = numpy_rls(theta, P, phi, y, lam)
        np.testing.assert_allclose(th_sym, th_ref, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(P_sym, P_ref, rtol=1e-10, atol=1e-12)
        assert eps_sym == pytest.approx(eps_ref, rel=1e-12, abs=1e-12)
        np.testing.assert_allclose(P_sym, P_sym.T, rtol=0, atol=1e-12)


def test_rls_recovers_double_integrator_parameters(step):
    u, y = double_integrator_data(300)
    # the data obey y = regressor^T theta_true exactly
    for k in range(2, len(y)):
        phi = np.array([float(v) for v in regressor(y[k - 1], y[k - 2], u[k - 1], u[k - 2])])
        assert phi @ TRUE_THETA == pytest.approx(y[k], rel=1e-12, abs=1e-9)
        if k > 10:
            break
    theta, P = run_rls(step, u, y)
    np.testing.assert_allclose(theta, TRUE_THETA, rtol=0, atol=1e-6)
    np.testing.assert_allclose(P, P.T, rtol=1e-9, atol=1e-15)
    # same trajectory as the plain numpy RLS
    theta_np = np.array([-1.5, 0.5, 2.0, 2.0])
    P_np = 100.0 * np.eye(4)
    for k in range(2, len(y)):
        phi = np.array([-y[k - 1], -y[k - 2], u[k - 1], u[k - 2]])
        theta_np, P_np, _ = numpy_rls(theta_np, P_np, phi, y[k], 0.95)
    np.testing.assert_allclose(theta, theta_np, rtol=1e-8, atol=1e-9)


def test_erratum_signless_regressor_does_not_converge_to_true_values(step):
    """Erratum E6: Eq. 61 as printed makes RLS estimate [-a1, -a2, b0, b1]."""
    u, y = double_integrator_data(300)
    theta, _ = run_rls(step, u, y, signless=True)
    assert abs(theta[0] - TRUE_THETA[0]) > 1.0
    assert abs(theta[1] - TRUE_THETA[1]) > 1.0
    np.testing.assert_allclose(theta, [2.0, -1.0, TRUE_THETA[2], TRUE_THETA[3]], atol=1e-6)


def test_rls_update_bad_n():
    with pytest.raises(DeriveError) as info:
        rls_update(n=0)
    assert str(info.value).startswith("n:")
    with pytest.raises(TypeError) as info:
        rls_update(n=2.5)
    assert str(info.value).startswith("n:")
    with pytest.raises(TypeError):
        rls_update(n=True)


def test_rls_update_other_sizes():
    u = rls_update(n=2)
    assert [p.name for p in u.P_entries] == ["p00", "p01", "p11"]
    u11 = rls_update(n=11)
    assert len(u11.P_entries) == 66 and u11.P_entries[1].name == "p0_1"
