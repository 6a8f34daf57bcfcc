"""Quanser's baseline: LQR on the voltage-driven rig model (beyond the paper).

The model is :func:`generated.rig.voltage_model` (Eq. 6 driven by the four motor voltages
through the mixing ``tau = M V``, linearized at hover, ``x' = A x + B dV``, ``dV = V - V_bias
1``), on the ``[lqr]`` design inertias and the ``[rig]`` motor constants; with
``model_stiffness = true`` the rig's restoring stiffness and damping enter ``A``.  Quanser's
shipped controller uses the state order ``[yaw, pitch, roll, yaw', pitch', roll']`` with
``Q = diag(500, 350, 350, 0, 20, 20)`` and ``R = 0.01 I_4``: the ``[lqr]`` defaults.

``K = R^-1 B^T X`` with ``X`` the stabilizing solution of the continuous algebraic Riccati
equation ``A^T X + X A - X B R^-1 B^T X + Q = 0`` (:func:`care`: the stable invariant subspace
of the Hamiltonian, refined by Newton-Kleinman steps, in NumPy so that ``hover-design gains``
starts without importing python-control or SciPy; the tests compare it with
``scipy.linalg.solve_continuous_are`` and ``control.lqr``; ``u = -K x``) is the 4 x 6 voltage gain,
``dV = -K (x - x_ref)``, ``x_ref = (u_c, 0)`` per axis.  Its torque form ``K_tau = M K``
(:func:`generated.lqr.torque_gain`) is block diagonal (the torque-space problem decouples: the
rows of ``M`` are orthogonal and ``R = r I``), so each axis runs the law ``tau = -k1 (angle -
u_c) - k2 rate`` and on the rig the allocation applies exactly ``V = V_bias 1 + dV``
(:func:`derive.rig.lqr_torque_gain`).  Sign convention: ``u = -K x`` as in python-control
and Quanser's documentation.
"""

from __future__ import annotations

from dataclasses import dataclass

from design.designs._base import AxisDesign, Design, informational, number, structural
from design.schema import AXES, TRIPLE_INERTIA, boolean, positive, real, vector
from generated import lqr as _glqr
from generated import rig as _grig

__all__ = ["SECTION", "Params", "LQRDesign", "QUANSER_STATE_ORDER", "INPUT_ORDER", "design",
           "true_values", "control_period", "matrices", "care"]

#: Quanser's state order for Q and the printed K.
QUANSER_STATE_ORDER = ("yaw", "pitch", "roll", "yaw_rate", "pitch_rate", "roll_rate")
#: Voltage (input) order of K's rows.
INPUT_ORDER = ("V_F", "V_B", "V_R", "V_L")
# Quanser's order -> index in the state of Eq. 7 (phi, phi', theta, theta', psi, psi').
_TO_EQ7 = (4, 0, 2, 5, 1, 3)

#: Parameter section ``[lqr]``.
SECTION = {
    "q": vector(6, real(ge=0, le=1e9)),
    "r": positive(1e-9, 1e9),
    "design_inertia": TRIPLE_INERTIA,
    "model_stiffness": boolean,
}


@dataclass(frozen=True)
class Params:
    """``[lqr]``: Q diagonal in Quanser's state order, R = r I_4, design inertias, model."""

    q: tuple[float, ...]
    r: float
    design_inertia: tuple[float, float, float]
    model_stiffness: bool


@dataclass(frozen=True)
class LQRDesign(AxisDesign):
    """LQR design of one axis (torque form ``tau = -k1 (angle - u_c) - k2 rate``).

    Attributes
    ----------
    q_angle, q_rate, r, inertia : float
        The axis' Q entries, R's diagonal and design inertia (informational).
    voltage_gain : tuple of 4 (k_angle, k_rate) pairs
        The columns of the voltage gain K on this axis' angle and rate, rows F, B, R, L (V/rad,
        V s/rad; informational: the rig's allocation reproduces them).
    poles : tuple of 2 floats pairs
        Closed-loop poles of the axis on the design model, ``(re, im)`` (informational).
    K : tuple of 2 floats
        ``(k1, k2)`` torque gains (N m/rad, N m s/rad; run-time parameters).
    N : float
        Set-point gain ``= k1`` (run-time parameter).
    dt : float
        Control period (s): ``1 / simulation.rate_hz``.
    """

    q_angle: float = informational()
    q_rate: float = informational()
    r: float = informational()
    inertia: float = informational()
    voltage_gain: tuple = informational()
    poles: tuple = informational()
    K: tuple = number()
    N: float = number()
    dt: float = structural()


def _model(params):
    import numpy as np

    rig, p = params.rig, params.lqr
    k = rig.stiffness_nm_per_rad if p.model_stiffness else (0.0, 0.0, 0.0)
    c = rig.damping_nms_per_rad if p.model_stiffness else (0.0, 0.0, 0.0)
    A, B = _grig.voltage_model(p.design_inertia, rig.kf_n_per_v, rig.kt_nm_per_v, rig.arm_m,
                               k, c)
    return np.array(A, dtype=float), np.array(B, dtype=float)


def care(A, B, Q, R, *, refinements: int = 2):
    """Stabilizing solution ``X`` of ``A^T X + X A - X B R^-1 B^T X + Q = 0``.

    The columns of the Hamiltonian ``[[A, -G], [-Q, -A^T]]`` (``G = B R^-1 B^T``) that belong
    to its ``n`` eigenvalues with negative real part span ``[I; X]``; ``Newton-Kleinman``
    steps (each a Lyapunov equation ``A_k^T X + X A_k = -(Q + X_k G X_k)``, ``A_k = A - G
    X_k``, solved through its Kronecker form) then take ``X`` to round-off.

    Parameters
    ----------
    A, B, Q, R : array_like
        ``n x n``, ``n x m``, ``n x n`` (symmetric, positive semidefinite) and ``m x m``
        (symmetric, positive definite).
    refinements : int, keyword-only
        Newton-Kleinman steps after the eigenvector solution.

    Returns
    -------
    numpy.ndarray
        ``X`` (``n x n``, symmetric): ``A - G X`` is Hurwitz.

    Raises
    ------
    ValueError
        Wrong shapes, or no stabilizing solution (the Hamiltonian has eigenvalues on the
        imaginary axis: ``(A, B)`` not stabilizable or ``(Q, A)`` with an unobservable mode on
        it).
    """
    import numpy as np

    A, B, Q, R = (np.atleast_2d(np.asarray(M, dtype=float)) for M in (A, B, Q, R))
    n, m = B.shape
    if A.shape != (n, n) or Q.shape != (n, n) or R.shape != (m, m):
        raise ValueError(f"care: expected A {n}x{n}, B {n}x{m}, Q {n}x{n}, R {m}x{m}, got "
                         f"A {A.shape}, B {B.shape}, Q {Q.shape}, R {R.shape}")
    G = B @ np.linalg.solve(R, B.T)
    H = np.block([[A, -G], [-Q, -A.T]])
    w, V = np.linalg.eig(H)
    scale = max(1.0, float(np.max(np.abs(w))))
    stable = w.real < -1e-10 * scale
    if int(stable.sum()) != n:
        raise ValueError("care: no stabilizing solution (the Hamiltonian has eigenvalues on "
                         "the imaginary axis: (A, B) is not stabilizable or Q leaves a mode "
                         "on it unobservable)")
    U = V[:, stable]
    if np.linalg.cond(U[:n]) > 1e12:
        raise ValueError("care: no stabilizing solution (the stable subspace of the "
                         "Hamiltonian is not a graph: (A, B) is not stabilizable)")
    X = np.real(np.linalg.solve(U[:n].T, U[n:].T).T)
    X = 0.5 * (X + X.T)
    eye = np.eye(n)
    for _ in range(refinements):
        Ak = A - G @ X
        L = np.kron(eye, Ak.T) + np.kron(Ak.T, eye)     # vec(Ak^T X + X Ak), column-major
        rhs = -(Q + X @ G @ X)
        X = np.linalg.solve(L, rhs.reshape(-1, order="F")).reshape(n, n, order="F")
        X = 0.5 * (X + X.T)
    if np.max(np.linalg.eigvals(A - G @ X).real) >= 0 or not np.all(np.isfinite(X)):
        raise ValueError("care: no stabilizing solution (A - B R^-1 B^T X is not Hurwitz)")
    return X


def _solve(params):
    """``(K (4 x 6, Eq. 7 state order), A, B, Q)``: ``K = R^-1 B^T X`` (:func:`care`)."""
    import numpy as np

    A, B = _model(params)
    Q = np.zeros((6, 6))
    for i_q, i_x in enumerate(_TO_EQ7):
        Q[i_x, i_x] = params.lqr.q[i_q]
    R = params.lqr.r * np.eye(4)
    X = care(A, B, Q, R)
    K = np.linalg.solve(R, B.T @ X)
    K[np.abs(K) < 1e-9 * np.max(np.abs(K))] = 0.0   # round-off of exactly-zero entries
    return K, A, B, Q


def design(params) -> Design:
    """The LQR gains of ``params.lqr`` on the rig model (see the module docstring).

    Raises
    ------
    ValueError
        The torque form is not block diagonal (cannot happen for diagonal Q and R = r I; a
        guard on the decoupling the per-axis law relies on).
    """
    import numpy as np

    K, A, B, Q = _solve(params)
    rig = params.rig
    Kt = np.array(_glqr.torque_gain(tuple(K.reshape(-1)), rig.kf_n_per_v, rig.kt_nm_per_v,
                                    rig.arm_m), dtype=float)
    scale = max(1.0, float(np.max(np.abs(Kt))))
    axes = []
    for i, axis in enumerate(AXES):
        cols = [2 * i, 2 * i + 1]
        off = np.delete(Kt[i], cols)
        if np.max(np.abs(off), initial=0.0) > 1e-8 * scale:
            raise ValueError(f"lqr: the torque gain couples axis {axis} to other axes "
                             f"({off.tolist()}); the per-axis law needs diagonal Q")
        k1, k2 = float(Kt[i, cols[0]]), float(Kt[i, cols[1]])
        Acl = A[np.ix_(cols, cols)] - (B @ K)[np.ix_(cols, cols)]
        poles = tuple((float(z.real), float(z.imag)) for z in np.linalg.eigvals(Acl))
        axes.append(LQRDesign(
            axis=axis, q_angle=float(Q[cols[0], cols[0]]), q_rate=float(Q[cols[1], cols[1]]),
            r=params.lqr.r, inertia=params.lqr.design_inertia[i],
            voltage_gain=tuple((float(K[m, cols[0]]), float(K[m, cols[1]])) for m in range(4)),
            poles=poles, K=(k1, k2), N=k1, dt=1.0 / params.simulation.rate_hz))
    return Design("lqr", tuple(axes), params.source)


def matrices(design: Design) -> dict:
    """The 4 x 6 voltage gain ``K`` in Quanser's state order (JSON key ``K``), with the orders.

    Rebuilt from the axes' ``voltage_gain`` columns: ``K[m][j]`` multiplies state
    :data:`QUANSER_STATE_ORDER` ``[j]`` in the voltage of motor :data:`INPUT_ORDER` ``[m]``.
    """
    eq7 = [[0.0] * 6 for _ in range(4)]
    for i, a in enumerate(design.axes):
        for m, (ka, kr) in enumerate(a.voltage_gain):
            eq7[m][2 * i], eq7[m][2 * i + 1] = ka, kr
    K = [[eq7[m][j] for j in _TO_EQ7] for m in range(4)]
    return {"K": K, "state_order": list(QUANSER_STATE_ORDER), "input_order": list(INPUT_ORDER),
            "law": "dV = -K (x - x_ref), V = V_bias + dV"}


def true_values(design: Design, inertia) -> dict:
    """The gains themselves (no adaptation)."""
    return {"k1": tuple(a.K[0] for a in design.axes), "k2": tuple(a.K[1] for a in design.axes)}


def control_period(section, simulation) -> float:
    """Control period (s): ``1 / simulation.rate_hz``."""
    return 1.0 / simulation.rate_hz
