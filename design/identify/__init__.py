"""System identification of one Hover axis from a logged step or PRBS experiment.

``hover-design identify`` fits, for one axis, the second-order model

.. math::

    J \\ddot\\theta + c \\dot\\theta + k \\theta = g\\, u(t - \\tau)

written per unit inertia as ``theta'' = -a1 theta' - a0 theta + b u(t - tau)`` with

* ``b = g / J``: ``input_gain``, rad/s^2 per input unit (per N m when the input is a torque,
  so that ``J = 1 / b``: the hover model Eq. 10/44, ``I theta'' = tau``, has ``b = 1 / I``);
* ``a1 = c / J``: ``damping``, 1/s;
* ``a0 = k / J``: ``stiffness``, 1/s^2 (a pendulum-like restoring torque);
* ``tau``: ``dead_time_s``, s.

The ``"double-integrator"`` model is the paper's decoupled axis (Eq. 10, 44): ``a0 = a1 = 0``;
the ``"pendulum"`` model fits all three.  Angles are in radians, the input in its own unit
(volts or N m, never converted), times in seconds.  Signs: a positive input accelerates the
angle positively (``b >= 0``), damping and stiffness oppose the motion (``a1, a0 >= 0``).

Operating point: ``theta`` and ``u`` are deviations from ``(y_op, u_op)``, the means over the
samples before the input first moves by 5 % of its range (the first sample when it moves at
once).  That point need not be an equilibrium (a closed-loop log starts with the input already
moving; an unknown trim input or gravity torque holds the rest angle), so the fitted deviation
model carries a constant acceleration ``d`` (``Identification.bias``), and
``trim_input = u_op - d / b`` is the input that holds ``y_op`` at rest.  Before the first
sample the input is taken as ``u_op`` (the log starts at rest or at its first value).

Start: a state-variable filter (SVF) least squares, not differentiation
---------------------------------------------------------
Encoder angles are quantized (8192 counts/rev: 7.7e-4 rad, 0.044 deg) and noisy, so the
acceleration is never formed by differencing.  Both sides of the model are passed through the
same filter ``F(s) = 1 / (s + lambda)^3``: with ``x1 = F theta``, ``x2 = s F theta``,
``x3 = s^2 F theta`` (the three states of one filter, so no derivative of data is taken),

    x3(t) = b [F u](t - tau) - a1 x2(t) - a0 x1(t) + d g3(t) + theta(0) g1(t) + c g2(t),

where ``g1 = L^-1{s F}``, ``g2 = L^-1{F}`` carry the initial conditions (the filter starts at
rest at the first sample), ``c = theta'(0) + a1 theta(0)`` and ``g3 = L^-1{F / s}`` the
constant ``d``. This is linear in ``(b, a1, a0, d, theta(0), c)``. Pure double integration of
the model (``theta(t) - theta(0) - theta'(0) t = -a1 int theta - a0 int int theta + b int int
u``) is the same regression with ``lambda = 0``: it needs no filter constant, but its equation
error is the *integrated* noise and any small modelling error (an input offset, friction)
accumulates as ``t^2`` over the whole record, so long PRBS logs are dominated by their end and
the residuals are non-stationary, which leaves no honest confidence interval. The filter
forgets at the rate ``lambda``: the equation error is the measurement noise band-passed by
``s^2 F`` (stationary, correlated over about ``3 / lambda``), the noise above ``lambda`` is
attenuated as ``lambda / omega``, and the regressors ``x1, x2`` are low-passed, so their noise
(the errors-in-variables bias of equation-error least squares) is small for ``lambda`` a few
times the plant bandwidth. The default ``lambda`` is ``2 pi * 2 Hz``, raised to twice the
fitted natural frequency ``sqrt(a0)`` when that is higher (one refit). The filter is
discretized exactly: the input is held between samples (zero-order hold, as a digital
controller applies it) and the angle is taken linear between samples (first-order hold).

Estimation
----------
* For a fixed ``tau`` the parameters solve a constrained least-squares problem (``b, a1, a0 >=
  0``), solved with cvxpy on the ``QR``-reduced problem (the unconstrained solution is used as
  is when it is already feasible: then it *is* the constrained optimum).
* ``tau`` minimizes the residual sum of squares: a grid over every whole sample in
  ``[0, max_delay]`` (every k-th sample when there are more than 400), then a golden-section
  search between the neighbours of the best grid point.
  Fractional delays are exact: the filter state of the held input is propagated over the
  fraction of a sample.
* 95 % intervals of ``b, a1, a0``: ``theta_hat +- t_{0.975} sqrt(diag C)`` with the
  least-squares covariance corrected for autocorrelated residuals by the Newey-West
  (Bartlett-kernel) sandwich, ``C = (X^T X)^-1 S (X^T X)^-1``, ``S`` the kernel-weighted sum of
  the lagged products of ``x_t r_t`` up to ``L`` lags, ``L`` twice the lag where the residual
  autocorrelation first falls below 0.05.  With white residuals this is ``sigma^2 (X^T X)^-1``.
  Assumptions: the model structure is right, the residuals are stationary with a finite
  correlation time, the regressors are (nearly) noise-free, the input is known exactly, and the
  intervals are conditional on the estimated ``tau`` (their correlation with ``tau`` is
  ignored).  The lower bound of a constrained parameter is clipped at 0.
* 95 % interval of ``tau``: the profile of the residual, ``{tau : RSS(tau) <= RSS_min (1 +
  F_{1,nu} / nu)}`` (the F-test of one extra parameter), ``nu = n_eff - p`` with the effective
  sample size ``n_eff = N / sum_l w_l rho_l`` from the same autocorrelations ``rho_l``.
  Student-t and F quantiles use the Cornish-Fisher expansion of the normal one (no SciPy).

Fit quality is the *simulated* angle (the model run from the fitted initial state on the
logged input with the fitted delay, exactly discretized), not the one-step prediction:
``rms_residual`` (rad) and ``R^2 = 1 - sum (y - y_sim)^2 / sum (y - mean y)^2``.

Logs
----
:func:`read_log` reads a CSV with a header row (columns ``time, input, angle`` unless
``columns`` names others) or a trajectory ``.npz`` of ``hover-sim`` (read with NumPy only:
keys ``t``, ``y`` (N, 3) angles in rad and ``u`` (N, 3) applied torques in N m, columns
pitch, roll, yaw; ``columns`` may pick e.g. ``input='u_cmd'``, the commanded torque, when the
file holds one; the disturbance ``d`` is not part of the input).  Every problem of a log (a
missing file or column, non-finite values, time not strictly increasing, non-uniform sampling
beyond :data:`SAMPLING_TOLERANCE`: such logs are refused, not resampled, too few samples, no
excitation) raises :class:`design.parameters.ConfigError` with one line.

Modules (one idea each): :mod:`~design.identify.logs` (reading and mapping a log: columns,
the four motor voltages mixed into the axis input, units, angle sign),
:mod:`~design.identify.least_squares` (this SVF least squares, the start),
:mod:`~design.identify.output_error` (the output-error refinement with CasADi + IPOPT),
:mod:`~design.identify.intervals` (quantiles, Newey-West), :mod:`~design.identify.estimate`
(:func:`identify`: the steps, the dead time's profile, the held-out check),
:mod:`~design.identify.results` (typed results), :mod:`~design.identify.report` (text, JSON,
snippet, plot) and :mod:`~design.identify.into` (writing the numbers into a parameter file).

Output-error refinement (the reported estimates)
------------------------------------------------
The least squares above minimizes an equation error; the reported numbers minimize the error
of the *simulated angle* (output error), started from it: see :mod:`design.identify.estimate`
for the dead time's profile, the intervals of the refined fit (Newey-West on its Jacobian,
the dead time's column included) and the held-out check, and
:mod:`design.identify.output_error` for the exact sensitivities.  Yaw has no restoring moment:
its pendulum model fixes ``a0 = 0`` and it is fitted and judged by the ``k``-step-ahead
prediction (segments of ``horizon`` seconds, default 2 s).

The package imports NumPy at load time; CasADi (the refinement), cvxpy (only when a
constraint binds) and matplotlib (``--plot``) lazily.  It imports neither SymPy nor
:mod:`sim`.
"""

from __future__ import annotations

from design.identify.estimate import (DEFAULT_MAX_DELAY, DEFAULT_YAW_HORIZON, HELDOUT_FRACTION,
                                      identify)
from design.identify.into import IntoResult, rig_keys, write_into
from design.identify.least_squares import DEFAULT_FILTER
from design.identify.logs import (ANGLE_UNITS, COUNTS_PER_REV, INPUT_UNITS, MAX_SAMPLES,
                                  MIN_SAMPLES, SAMPLING_TOLERANCE, Log, axis_input, read_log)
from design.identify.report import (identification_json, plot_identification,
                                    render_identification, render_snippet)
from design.identify.results import MODELS, Estimate, Fit, HeldOut, Identification

__all__ = [
    "MODELS",
    "INPUT_UNITS",
    "ANGLE_UNITS",
    "COUNTS_PER_REV",
    "MIN_SAMPLES",
    "MAX_SAMPLES",
    "SAMPLING_TOLERANCE",
    "DEFAULT_MAX_DELAY",
    "DEFAULT_FILTER",
    "DEFAULT_YAW_HORIZON",
    "HELDOUT_FRACTION",
    "Estimate",
    "Fit",
    "HeldOut",
    "Log",
    "Identification",
    "IntoResult",
    "read_log",
    "axis_input",
    "identify",
    "rig_keys",
    "write_into",
    "render_identification",
    "identification_json",
    "render_snippet",
    "plot_identification",
]
