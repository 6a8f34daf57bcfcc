"""Shared SymPy symbols of hover-adaptive (one place, so that every module agrees).

Sign and naming conventions (paper, Eq. 7-9): ``phi`` is pitch (inertia ``I_x``),
``theta`` is roll (``I_y``), ``psi`` is yaw (``I_z``); the state order is
``[phi, phi_dot, theta, theta_dot, psi, psi_dot]``; inputs are the torques
``tau_x, tau_y, tau_z`` (N m) and disturbances the wind torques
``tau_wx, tau_wy, tau_wz``; all positive about the same axes.
"""

from __future__ import annotations

import sympy as sp

__all__ = [
    "s", "q", "t", "h",
    "I_x", "I_y", "I_z", "INERTIAS",
    "phi", "phi_dot", "theta", "theta_dot", "psi", "psi_dot", "STATE",
    "tau_x", "tau_y", "tau_z", "INPUTS",
    "tau_wx", "tau_wy", "tau_wz", "DISTURBANCES",
    "AXES", "AXIS_INERTIA",
]

#: Laplace variable, forward-shift operator, time, sampling period.
s = sp.Symbol("s")
q = sp.Symbol("q")
t = sp.Symbol("t", real=True)
h = sp.Symbol("h", positive=True)

I_x, I_y, I_z = sp.symbols("I_x I_y I_z", positive=True)
INERTIAS = (I_x, I_y, I_z)

phi, phi_dot, theta, theta_dot, psi, psi_dot = sp.symbols(
    "phi phi_dot theta theta_dot psi psi_dot", real=True
)
STATE = (phi, phi_dot, theta, theta_dot, psi, psi_dot)

tau_x, tau_y, tau_z = sp.symbols("tau_x tau_y tau_z", real=True)
INPUTS = (tau_x, tau_y, tau_z)
tau_wx, tau_wy, tau_wz = sp.symbols("tau_wx tau_wy tau_wz", real=True)
DISTURBANCES = (tau_wx, tau_wy, tau_wz)

#: Axis names used throughout the code (paper: phi, theta, psi).
AXES = ("pitch", "roll", "yaw")
AXIS_INERTIA = {"pitch": I_x, "roll": I_y, "yaw": I_z}
