"""Typed results of the identification: estimates with intervals, fit figures, held-out check."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Mapping

import numpy as np

from design.identify.linear import simulate
from design.identify.logs import check_time, vector
from design.parameters import ConfigError

__all__ = ["MODELS", "ESTIMATES", "Estimate", "Fit", "HeldOut", "Identification", "fit_figures"]

#: Model structures: ``double-integrator`` (``a0 = a1 = 0``, Eq. 10/44) and ``pendulum``
#: (``a0 = k/J``, ``a1 = c/J``; on yaw, which has no restoring moment, ``a0 = 0``).
MODELS = ("double-integrator", "pendulum")
#: The estimates, in display order.
ESTIMATES = ("input_gain", "damping", "stiffness", "dead_time_s", "accel_bias")


@dataclass(frozen=True)
class Estimate:
    """One identified number: ``value`` and its 95 % interval ``ci95 = (lo, hi)``."""

    value: float
    ci95: tuple[float, float]

    def to_dict(self) -> dict:
        return {"value": self.value, "ci95": [self.ci95[0], self.ci95[1]]}


@dataclass(frozen=True)
class Fit:
    """Quality of the simulated angle: ``rms_residual`` (rad) and ``r2`` (dimensionless)."""

    rms_residual: float
    r2: float


@dataclass(frozen=True)
class HeldOut:
    """The prediction of the part of the log the fit did not see.

    Attributes
    ----------
    fit_fraction : float
        The share of the log fitted (its first part; 0.7).
    criterion : str
        ``'open-loop'``: the model run on from the fitted start over the whole log, judged on
        the rest; ``'k-step-ahead'``: each ``horizon_s`` segment of the rest restarted from
        the state fitted over its first tenth, judged on the remaining samples.
    horizon_s : float or None
    r2 : float
        ``1 - sum e^2 / sum (y - mean y)^2`` over the judged samples.
    fit_pct : float
        NRMSE fit percentage, ``100 (1 - |e| / |y - mean y|)`` (MATLAB's ``compare``).
    rms_deg : float
        RMS prediction error (deg).
    n_samples : int
        Samples judged.
    """

    fit_fraction: float
    criterion: str
    horizon_s: float | None
    r2: float
    fit_pct: float
    rms_deg: float
    n_samples: int

    def to_dict(self) -> dict:
        return {"fit_fraction": self.fit_fraction, "criterion": self.criterion,
                "horizon_s": self.horizon_s, "r2": self.r2, "fit_pct": self.fit_pct,
                "rms_deg": self.rms_deg, "n_samples": self.n_samples}


def fit_figures(y: np.ndarray, y_hat: np.ndarray) -> tuple[float, float, float]:
    """``(R^2, NRMSE fit %, RMS error in rad)`` of a prediction ``y_hat`` of ``y``."""
    e = y - y_hat
    ss_tot = float(np.sum((y - y.mean()) ** 2))
    ss = float(e @ e)
    r2 = 1.0 - ss / ss_tot if ss_tot > 0 else float("nan")
    fit = 100.0 * (1.0 - math.sqrt(ss / ss_tot)) if ss_tot > 0 else float("nan")
    return r2, fit, math.sqrt(ss / max(e.size, 1))


@dataclass(frozen=True, eq=False)
class Identification:
    """The identified model of one axis (see the module docstring for the method).

    Attributes
    ----------
    model : str
        ``'double-integrator'`` or ``'pendulum'``.
    estimates : mapping
        ``input_gain`` (b, rad/s^2 per input unit), ``damping`` (a1, 1/s), ``stiffness``
        (a0, 1/s^2), ``dead_time_s`` (tau, s), ``accel_bias`` (rad/s^2, see
        :attr:`accel_bias`): each an :class:`Estimate` (a number fixed by the structure is
        exactly 0 with interval ``(0, 0)``).
    fit : Fit
        RMS residual (rad) and R^2 of the simulated angle (for the ``k-step-ahead``
        criterion: of the segments' predictions).
    n_samples : int
    dt : float
        Sampling interval (s).
    input_units : str
    axis : str or None
    operating_point : tuple of 2 floats
        ``(u_op, y_op)``: input (its unit) and angle (rad) removed before fitting (the means
        over the samples before the input first moves, or the first sample).
    bias : float
        Fitted constant acceleration ``d`` (rad/s^2) of the deviation model: the operating
        point need not be an equilibrium (an unknown trim input, a gravity torque).
        ``trim_input = u_op - d / b`` holds the angle ``y_op`` at rest.
    initial_state : tuple of 2 floats
        Fitted deviation angle (rad) and rate (rad/s) at the first sample.
    filter_bandwidth : float
        The SVF constant lambda used (rad/s).
    n_eff : float
        Effective number of independent residuals (autocorrelation-corrected).
    t, u, y, y_fit : ndarray (N,)
        The data as fitted (s, input unit, rad; absolute values) and the simulated angle.
    structure : str
        The fitted structure: ``double-integrator``, ``damped-integrator`` (the pendulum
        model on yaw: no restoring moment, ``a0 = 0``) or ``pendulum``.
    criterion : str
        ``'open-loop'`` (the output error of one simulation of the whole log) or
        ``'k-step-ahead'`` (segments of ``horizon_s``, each from its own fitted state).
    horizon_s : float or None
    heldout : HeldOut or None
        The check on the part of the log the fit did not see.
    least_squares : mapping
        The state-variable-filter least-squares start: ``b, a1, a0, bias, tau``.
    angle_sign : int
        The sign applied to the logged angle.
    profile : tuple of (tau, rss) pairs
        The output-error profile over the dead time.
    """

    model: str
    estimates: Mapping[str, Estimate]
    fit: Fit
    n_samples: int
    dt: float
    input_units: str
    axis: str | None
    operating_point: tuple[float, float]
    bias: float
    initial_state: tuple[float, float]
    filter_bandwidth: float
    n_eff: float
    t: np.ndarray
    u: np.ndarray
    y: np.ndarray
    y_fit: np.ndarray
    structure: str = "pendulum"
    criterion: str = "open-loop"
    horizon_s: float | None = None
    heldout: "HeldOut | None" = None
    least_squares: Mapping[str, float] = field(default_factory=dict)
    angle_sign: int = 1
    profile: tuple = ()

    @property
    def accel_bias(self) -> Estimate:
        """The constant acceleration of the *absolute* model ``theta'' = b u(t - tau) -
        a1 theta' - a0 theta + accel_bias`` (rad/s^2; ``u`` the absolute input, ``theta``
        the angle from the encoder's zero): ``bias - b u_op + a0 y_op``."""
        return self.estimates["accel_bias"]

    @property
    def input_gain(self) -> Estimate:
        return self.estimates["input_gain"]

    @property
    def damping(self) -> Estimate:
        return self.estimates["damping"]

    @property
    def stiffness(self) -> Estimate:
        return self.estimates["stiffness"]

    @property
    def dead_time_s(self) -> Estimate:
        return self.estimates["dead_time_s"]

    @property
    def trim_input(self) -> float:
        """The input that holds the angle ``y_op`` at rest, ``u_op - bias / b`` (its unit;
        NaN when ``b = 0``)."""
        b = self.input_gain.value
        return self.operating_point[0] - self.bias / b if b > 0 else float("nan")

    def simulate(self, t, u, *, initial=(0.0, 0.0)) -> np.ndarray:
        """The model's angle for the input ``u`` held between the uniform times ``t``.

        Parameters
        ----------
        t : array_like (N,)
            Uniformly spaced times (s).
        u : array_like (N,)
            Absolute input (``input_units``), held from each sample to the next and equal to
            ``u[0]`` before ``t[0]``.
        initial : pair of floats
            Deviation angle (rad) and rate (rad/s) at ``t[0]`` (default: at rest at the
            operating point).

        Returns
        -------
        ndarray (N,)
            Absolute angle (rad): ``y_op`` plus the deviation of ``theta'' = -a1 theta' -
            a0 theta + b (u(t - tau) - u_op) + bias``, exactly discretized (zero-order hold,
            fractional dead time included).

        Raises
        ------
        ConfigError
            When ``t`` and ``u`` are not finite 1-D arrays of one length, or ``t`` is not
            strictly increasing and uniform.
        """
        t = vector("t", t)
        u = vector("u", u)
        if u.size != t.size:
            raise ConfigError([f"u: expected {t.size} samples like t, got {u.size}"])
        dt = check_time("t", t, first_row=0)
        u_op, y_op = self.operating_point
        return y_op + simulate(self.input_gain.value, self.damping.value, self.stiffness.value,
                               self.dead_time_s.value, dt, u - u_op,
                               (float(initial[0]), float(initial[1])), bias=self.bias,
                               before=float(u[0]) - u_op)


