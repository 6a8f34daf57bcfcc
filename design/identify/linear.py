"""Exact discretization and simulation of the axis model (NumPy only).

``theta'' = -a1 theta' - a0 theta + b u(t - tau) + d`` with the input held between samples
(zero-order hold, as a digital controller applies it) and a fractional dead time
``tau = (m + f) dt``: on ``[t_k, t_k + f dt)`` the delayed input is ``u[k - m - 1]``, then
``u[k - m]``, so each sample interval is two exact zero-order-hold steps.
"""

from __future__ import annotations

import functools
import math

import numpy as np

__all__ = ["expm", "zoh", "foh", "recur", "simulate", "split_delay", "delayed_input"]


def expm(M: np.ndarray) -> np.ndarray:
    """Matrix exponential of a small matrix (scaling and squaring, Taylor degree 18)."""
    norm = float(np.max(np.sum(np.abs(M), axis=1))) if M.size else 0.0
    s = max(0, int(math.ceil(math.log2(norm))) + 1) if norm > 0.5 else 0
    A = M / (2.0 ** s)
    E = np.eye(M.shape[0])
    term = np.eye(M.shape[0])
    for k in range(1, 19):
        term = term @ A / k
        E = E + term
    for _ in range(s):
        E = E @ E
    return E


def zoh(A: np.ndarray, B: np.ndarray, h: float):
    """``(Phi, Gamma)`` of ``x' = A x + B u`` over ``h`` with ``u`` held."""
    n = A.shape[0]
    M = np.zeros((n + 1, n + 1))
    M[:n, :n], M[:n, n] = A * h, B * h
    E = expm(M)
    return E[:n, :n], E[:n, n]


def foh(A: np.ndarray, B: np.ndarray, h: float):
    """``(Phi, G0, G1)``: ``x+ = Phi x + G0 v_k + G1 (v_{k+1} - v_k)``, ``v`` linear in between."""
    n = A.shape[0]
    M = np.zeros((n + 2, n + 2))
    M[:n, :n], M[:n, n], M[n, n + 1] = A * h, B * h, 1.0
    E = expm(M)
    return E[:n, :n], E[:n, n], E[:n, n + 1]


@functools.lru_cache(maxsize=16)
def _recurrence(n: int, steps: int):
    """CasADi's ``mapaccum`` of ``x+ = Phi x + w`` (``Phi`` a parameter): the loop runs in
    CasADi's virtual machine, not in Python."""
    import casadi as ca

    x = ca.SX.sym("x", n)
    w = ca.SX.sym("w", n)
    phi = ca.SX.sym("phi", n, n)
    step = ca.Function("recur_step", [x, w, phi], [phi @ x + w])
    return step.mapaccum("recur", steps)


def recur(Phi: np.ndarray, W: np.ndarray, x0=None) -> np.ndarray:
    """Rows ``x_k`` of ``x_{k+1} = Phi x_k + W_k`` from ``x_0`` (zeros), k = 0..len(W)."""
    n = Phi.shape[0]
    steps = W.shape[0]
    out = np.empty((steps + 1, n))
    out[0] = 0.0 if x0 is None else np.asarray(x0, dtype=float)
    if steps:
        X = _recurrence(n, steps)(out[0], np.asarray(W, dtype=float).T, np.asarray(Phi))
        out[1:] = np.asarray(X, dtype=float).T
    return out


def split_delay(tau: float, dt: float) -> tuple[int, float]:
    """``tau = (m + f) dt`` with ``m`` whole samples and the fraction ``0 <= f < 1``."""
    m = int(math.floor(tau / dt + 1e-9))
    f = tau / dt - m
    if f < 1e-9:
        f = 0.0
    return m, f


def simulate(b, a1, a0, tau, dt, u_dev, initial, *, bias=0.0, before=0.0) -> np.ndarray:
    """Deviation angle of ``theta'' = -a1 theta' - a0 theta + b u(t - tau) + bias``, exactly
    (``u`` held between samples and equal to ``before`` before the first one)."""
    A = np.array([[0.0, 1.0], [-a0, -a1]])
    B = np.array([0.0, b])
    m, f = split_delay(tau, dt)
    v_prev, v_now = delayed_input(u_dev, m, before=before)
    if f == 0.0:
        Phi, G = zoh(A, B, dt)
        W = np.outer(v_now, G)
    else:
        # on [t_k, t_k + f dt) the delayed input is u[k-m-1], then u[k-m]
        P1, G1 = zoh(A, B, f * dt)
        P2, G2 = zoh(A, B, (1.0 - f) * dt)
        Phi = P2 @ P1
        W = np.outer(v_prev, P2 @ G1) + np.outer(v_now, G2)
    if bias:
        W = W + bias * zoh(A, np.array([0.0, 1.0]), dt)[1]
    return recur(Phi, W, x0=initial)[:, 0]




def delayed_input(u_dev: np.ndarray, m: int, *, before: float = 0.0):
    """``(v_prev, v_now)`` (N - 1 each): ``u[k - m - 1]`` and ``u[k - m]`` of the sample
    interval ``[t_k, t_{k+1})`` (``before`` ahead of the first sample)."""
    n = u_dev.size
    pad = np.concatenate([np.full(m + 1, float(before)), u_dev])
    k = np.arange(n - 1)
    return pad[k], pad[k + 1]
