"""The named ``chosen_function`` of the interpretation rows: the reading this project uses,
with the parameter keys and their current values.  Each is ``f(params) -> str``."""

from __future__ import annotations

from design.errata._helpers import _disturbance_text, _list, _proportional_plant_inertia

__all__ = ["reference", "proportional", "istr", "istr_design", "mrac_fsf", "mrac_of",
           "mrac_dr"]


def reference(params) -> str:
    """I1: the square wave, its phase, the axes driven and the run length."""
    r, sim = params.reference, params.simulation
    start = f"+{r.amplitude_deg:g} deg" if r.start_high else f"-{r.amplitude_deg:g} deg"
    return (f"reference.amplitude_deg = {r.amplitude_deg:g}, reference.period_s = "
            f"{r.period_s:g}, reference.start_high = {str(r.start_high).lower()} ({start} "
            f"from t = 0), on pitch, roll and yaw at once, for simulation.duration_s = "
            f"{sim.duration_s:g} s.")


def proportional(params) -> str:
    """I2: the specifications and inertias of the proportional gains, and the plant's."""
    p = params.proportional
    return (f"Gains from proportional.po_pct = {p.po_pct:g} %, proportional.ts_s = "
            f"{p.ts_s:g} s on proportional.design_inertia = {_list(p.design_inertia)} (the "
            "authors' script, which reproduces the printed gains), applied to a plant with "
            f"the inertias {_list(_proportional_plant_inertia(params))}; N gives unity "
            "static gain on the design plant.")


def istr(params) -> str:
    """I3: the STR settings the paper does not give."""
    p = params.istr
    theta0 = "; ".join(_list(row) for row in p.theta0)
    return (f"istr.h_s = {p.h_s:g} s, istr.omega = {p.omega:g}, istr.zeta = {p.zeta:g}; "
            f"istr.forgetting = {p.forgetting:g}, P(0) = istr.p0 I = {p.p0:g} I, "
            f"istr.theta0 = {theta0} (pitch; roll; yaw: the authors' files); the plant is "
            "integrated with a fine step between the samples, so the intersample ripple "
            "of E5 is visible.")


def istr_design(params) -> str:
    """I4: cancelling or keeping the process zero."""
    p = params.istr
    return f"istr.design = '{p.design}'" + (" (the paper's design)." if p.design == "cancel"
                                            else ".")


def mrac_fsf(params) -> str:
    """I5: how Psi handles the unknown 1/I, and Table II as used."""
    p = params.mrac_fsf
    return (f"mrac_fsf.psi = '{p.psi}'"
            + (": Psi uses the current estimate I_hat = theta1 / bm0. " if p.psi == "estimate"
               else ": 1/I is dropped from Psi (absorbed into Gamma). ")
            + f"Table II as printed: mrac_fsf.initial_inertia = {_list(p.initial_inertia)}, "
            f"po_pct = {p.po_pct:g} %, ts_s = {p.ts_s:g} s, Gamma = mrac_fsf.gamma I = "
            f"{_list(p.gamma)} I, theta(0) = I(0) [bm0, am2, am1].")


def mrac_of(params) -> str:
    """I6: the printed equations or the authors' wiring."""
    p = params.mrac_of
    return f"mrac_of.wiring = '{p.wiring}'" + (" (Eq. 53-57 as printed)." if p.wiring == "paper"
                                               else " (the authors' Simulink).")


def mrac_dr(params) -> str:
    """I7: the reading of gamma_d, the filter and the disturbance."""
    p = params.mrac_dr
    return (f"mrac_dr.form = '{p.form}' (d_hat' = gamma_d . [e1, e2] for 'vector'), "
            f"mrac_dr.gamma_d = {'; '.join(_list(g) for g in p.gamma_d)}, built on the "
            "full-state MRAC with u_d = u - d_hat (Eq. 59); a first-order low-pass at "
            f"mrac_dr.cutoff_hz = {p.cutoff_hz:g} Hz on the applied input; "
            f"{_disturbance_text(params)}.")
