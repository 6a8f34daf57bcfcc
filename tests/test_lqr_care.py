"""The NumPy Riccati solver behind the LQR design (design.designs.lqr.care) against SciPy.

``hover-design gains`` must start without python-control or SciPy, so the LQR gain comes
from :func:`design.designs.lqr.care`; these tests hold it to ``scipy.linalg.solve_continuous_are``
and to ``control.lqr`` on the rig model, check the residual of the Riccati equation and that
the closed loop ``A - B K`` is Hurwitz, and that a system with no stabilizing solution is
refused with a ValueError.
"""

import numpy as np
import pytest
import scipy.linalg as sl

from design.designs import lqr as L
from design.parameters import load_parameters


def _random_problem(rng):
    n, m = int(rng.integers(1, 7)), int(rng.integers(1, 4))
    A = rng.normal(size=(n, n))
    B = rng.normal(size=(n, m))
    C = rng.normal(size=(n, n))
    Q = C @ C.T + 1e-2 * np.eye(n)
    R = np.diag(rng.uniform(0.05, 10.0, size=m))
    return A, B, Q, R


@pytest.mark.parametrize("seed", range(40))
def test_care_matches_scipy_on_random_problems(seed):
    A, B, Q, R = _random_problem(np.random.default_rng(seed))
    X = L.care(A, B, Q, R)
    Xs = sl.solve_continuous_are(A, B, Q, R)
    assert np.allclose(X, X.T, atol=0)
    assert np.max(np.abs(X - Xs)) <= 1e-7 * max(1.0, np.max(np.abs(Xs)))
    G = B @ np.linalg.solve(R, B.T)
    residual = A.T @ X + X @ A - X @ G @ X + Q
    assert np.max(np.abs(residual)) <= 1e-8 * max(1.0, np.max(np.abs(Q)), np.max(np.abs(X)))
    assert np.max(np.linalg.eigvals(A - G @ X).real) < 0


def test_rig_gain_equals_control_lqr():
    import control

    p = load_parameters()
    K, A, B, Q = L._solve(p)
    Kc, _, _ = control.lqr(A, B, Q, p.lqr.r * np.eye(4))
    assert np.max(np.abs(K - np.asarray(Kc))) <= 1e-9 * np.max(np.abs(K))
    # the design's reported poles are those of A - B K on each axis block
    d = L.design(p)
    Acl = A - B @ K
    for i, axis in enumerate(d.axes):
        blk = Acl[2 * i:2 * i + 2, 2 * i:2 * i + 2]
        want = sorted(np.linalg.eigvals(blk), key=lambda z: (z.real, z.imag))
        got = sorted((complex(re, im) for re, im in axis.poles), key=lambda z: (z.real, z.imag))
        assert np.allclose(got, want, rtol=1e-12, atol=1e-12)
        assert max(z.real for z in got) < 0


def test_care_refuses_an_unstabilizable_pair():
    A = np.array([[1.0, 0.0], [0.0, -1.0]])
    B = np.array([[0.0], [1.0]])      # the unstable mode is not reachable
    with pytest.raises(ValueError, match="no stabilizing solution"):
        L.care(A, B, np.eye(2), np.eye(1))


def test_care_refuses_wrong_shapes():
    with pytest.raises(ValueError, match="expected A 2x2"):
        L.care(np.eye(3), np.ones((2, 1)), np.eye(2), np.eye(1))
