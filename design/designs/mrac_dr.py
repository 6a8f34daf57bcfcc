"""MRAC with disturbance rejection (Section IV-E, Eq. 58-59; Table IV) on the full-state MRAC.

``u_d = u - d_hat`` (Eq. 59), ``d_hat'`` by Eq. 58 (``form = 'vector'``: ``gamma_d . [e1, e2]``,
our reading of Table IV's ``gamma_d = [5 5]``; ``'btpe'``: ``gamma_d[0] B^T P e``), and a
first-order low-pass of ``cutoff_hz`` on the applied input (Section V-E), ZOH-sampled at the
control period: ``uf+ = alpha uf + (1 - alpha) u_d``, ``alpha = exp(-2 pi fc dt)``.

The robust-adaptation keys (``robust``, ``sigma``, ``nu``, ``deadzone_deg``, ``inertia_min``,
``inertia_max``; :data:`design.designs.mrac_fsf.ROBUST_SECTION`) are this section's own: they
replace those of ``[mrac_fsf]`` in the full-state base, so the disturbance-rejection run can use
a robust law while ``mrac_fsf`` keeps the paper's.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

from design.designs import mrac_fsf as _fsf
from design.designs._base import AxisDesign, Design, informational, number, structural
from design.schema import AXES, GAIN, boolean, choice, positive, real, vector
from generated import specs as _gspecs

__all__ = ["SECTION", "Params", "MRACDisturbanceDesign", "FORMS", "design", "true_values",
           "cross_check", "control_period"]

#: Readings of Eq. 58.
FORMS = ("vector", "btpe")

#: Parameter section ``[mrac_dr]`` (the full-state part is ``[mrac_fsf]``).
SECTION = {
    "cutoff_hz": positive(1e-3, 5e4),      # and below the Nyquist rate_hz / 2 (cross-check)
    "d0": vector(3, real(ge=-1e3, le=1e3)),  # N m
    "form": choice(*FORMS),
    "gamma_d": vector(3, vector(2, GAIN)),
    **_fsf.ROBUST_SECTION,
    "saturation": choice(*_fsf.SATURATION_MODES),
    "project_gains": boolean,
    "d_max_nm": vector(3, real(ge=0, le=1e3)),   # N m; 0 = unbounded
}


@dataclass(frozen=True)
class Params(_fsf.RobustParams):
    """``[mrac_dr]`` (Table IV)."""

    cutoff_hz: float
    d0: tuple[float, float, float]
    form: str
    gamma_d: tuple[tuple[float, float], ...]
    saturation: str
    project_gains: bool
    d_max_nm: tuple[float, float, float]


@dataclass(frozen=True)
class MRACDisturbanceDesign(AxisDesign):
    """Disturbance-rejection design of one axis.

    Attributes
    ----------
    base : MRACFullStateDesign
        The full-state MRAC it is built on.
    form : {'vector', 'btpe'}
    gamma_d : tuple of 2 floats
        Eq. 58's gain (``'btpe'`` uses ``gamma_d[0]``).
    d0 : float
        ``d_hat(0)`` (N m).
    cutoff_hz : float
        Low-pass cut-off (informational; ``alpha`` is what the law uses).
    alpha : float
        ``exp(-2 pi cutoff_hz dt)``.
    d_bounds : tuple of 2 floats
        Projection bounds ``[-d_max, d_max]`` of ``d_hat`` (N m); ``d_max = 0``: unbounded
        (structural ``d_bounded``).
    d_bounded : bool
        Whether ``d_hat`` is projected.
    dt : float
        Control period (s).
    """

    base: _fsf.MRACFullStateDesign = number()
    form: str = structural()
    gamma_d: tuple = number()
    d0: float = number()
    cutoff_hz: float = informational()
    alpha: float = number()
    d_bounds: tuple = number()
    d_bounded: bool = structural()
    dt: float = structural()


def design(params) -> Design:
    """Table IV's design on every axis (on Table II's full-state design)."""
    dr = params.mrac_dr
    dt = 1.0 / params.simulation.rate_hz
    alpha = float(_gspecs.lowpass_alpha(dr.cutoff_hz, dt))
    axes = tuple(
        MRACDisturbanceDesign(axis=axis, base=_robust_base(params, dr, i), form=dr.form,
                              gamma_d=tuple(dr.gamma_d[i]), d0=dr.d0[i], cutoff_hz=dr.cutoff_hz,
                              alpha=alpha, d_bounds=(0.0 - dr.d_max_nm[i], dr.d_max_nm[i]),
                              d_bounded=dr.d_max_nm[i] > 0, dt=dt)
        for i, axis in enumerate(AXES))
    return Design("mrac_dr", axes, params.source)


def _robust_base(params, dr, i: int):
    """Table II's full-state design of axis ``i`` with this section's robust law and
    saturation protection."""
    base = _fsf.axis_design(params, i)
    return replace(base, **_fsf.robust_fields(dr, i, base.bm0),
                   **_fsf.saturation_fields(dr, i, base.am1, base.am2))


def cross_check(section, params, where: str, problems: list) -> None:
    """Cross-checks of ``[mrac_dr]``: the robust keys (:func:`mrac_fsf.check_robust`)."""
    _fsf.check_robust(section, where, problems)


def true_values(design: Design, inertia) -> dict:
    """As the full-state MRAC (the disturbance's true value is the scenario's)."""
    return _fsf.true_values(design, inertia)


def control_period(section, simulation) -> float:
    """Control period (s): ``1 / simulation.rate_hz`` (Tables II-IV: 2 kHz)."""
    return 1.0 / simulation.rate_hz
