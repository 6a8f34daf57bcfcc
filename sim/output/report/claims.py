"""The paper's claims (Sections V and VI) as a table: :data:`CLAIMS`, :data:`OBSERVATIONS`
and the supplementary scenarios they use.

Each :class:`~sim.output.report.verdicts.Claim` quotes (or closely paraphrases) one statement
of the paper, names the figure it rests on, and carries its measurement and verdict rule
(:mod:`.rules`).  When the verdict is not ``'reproduced'`` the claim's ``reason`` says why: an
erratum of the paper (an ``E`` id of ``hover-design errata``), an interpretation choice of the
model (an ``I`` id), or ``interpretation`` (our reading of a vague statement, explained in
place); ``hover-design errata --format markdown`` explains every id.
"""

from __future__ import annotations

from dataclasses import dataclass

from sim.output.report.rules import (PE_SHARE, _measure, _per_axis, _rule_12deg,
                                     _rule_accurate_d,
                                     _rule_converged, _rule_drop_and_back, _rule_eps_negligible,
                                     _rule_eps_tiny, _rule_error_pm_step, _rule_error_to_zero,
                                     _rule_first_half_fluct, _rule_frozen,
                                     _rule_inertia_unchanged, _rule_istr_tracking_no_convergence,
                                     _rule_jump_08, _rule_leq_4s, _rule_mrac_tracking,
                                     _rule_no_ringing, _rule_no_tracking_nonlinear,
                                     _rule_not_converged, _rule_not_settled_in_half,
                                     _rule_overshoot_20deg, _rule_overshoot_all,
                                     _rule_pe_dependent, _rule_perfect_before_after,
                                     _rule_pitch_to_zero_yaw_fluct, _rule_recovery_4s,
                                     _rule_requirements_missed, _rule_richer, _rule_same_as,
                                     _rule_shrinking, _rule_similar_and_settles, _rule_slow_wrong,
                                     _rule_start_bad_end_good, _rule_symmetry,
                                     _rule_underdamped_more, _rule_yaw_dhat_zero,
                                     _rule_yaw_unaffected, _rule_yaw_zero_but_unlike_model,
                                     _scen_axes, _tracking, _with_step)
from sim.output.report.verdicts import (CLOSE, CONVERGED, Claim, FAIR_TRACKING, FROZEN,
                                        GOOD_TRACKING, Observation, UNCHANGED, VISIBLE_PO,
                                        ZERO_ERROR)

__all__ = ["Supplementary", "SUPPLEMENTARY_SCENARIOS", "CLAIMS", "OBSERVATIONS"]


@dataclass(frozen=True)
class Supplementary:
    """A supplementary scenario (``supplementary = true`` in its ``[scenario.<id>]`` table).

    Attributes
    ----------
    base : str
        The controller it runs.
    overrides : dict
        ``{section: {key: value}}``: the record's design overrides.
    plant : str or None
        Its plant kind.
    figures : bool
        Whether ``hover-sim paper`` draws its figures.
    purpose : str
        What it checks (shown in the report).
    """

    base: str
    overrides: dict
    plant: str | None = None
    figures: bool = True
    purpose: str = ""

    def describe(self) -> str:
        """One line: the controller with its overrides (and its plant, when set).

        Returns
        -------
        str
            E.g. ``"mrac_of with mrac_of.wiring = 'authors'"``.
        """
        parts = [f"{s}.{k} = {v!r}" for s, kv in self.overrides.items() for k, v in kv.items()]
        if self.plant:
            parts.append(f"{self.plant} plant")
        return f"{self.base} with " + ", ".join(parts)


def _supplementary() -> dict[str, Supplementary]:
    from design.parameters import load_parameters

    out = {}
    for name, rec in load_parameters().scenarios:
        if rec.supplementary:
            over = {rec.controller: dict(rec.design)} if rec.design else {}
            out[name] = Supplementary(rec.controller, over,
                                      plant=rec.plant if rec.plant != "nonlinear" else None,
                                      figures=rec.plot, purpose=rec.purpose)
    return out


#: The paper set's supplementary scenarios (from its ``[scenario.<id>]`` tables).
SUPPLEMENTARY_SCENARIOS: dict[str, Supplementary] = _supplementary()


# --------------------------------------------------------------------------------------------
# the table
# --------------------------------------------------------------------------------------------

_AX3 = ("pitch", "roll", "yaw")
_PY = ("pitch", "yaw")
_MRAC = ("mrac_fsf", "mrac_of", "mrac_dr")

CLAIMS: tuple[Claim, ...] = (
    # ---------------------------------------------------------------- V-A proportional
    Claim("V-A.1", "V-A", "proportional", "Figs. 4-6",
          "the response is not ideal since there is an overshoot for all responses",
          f"overshoot of y on the 10 deg switch > {VISIBLE_PO} % on every axis: reproduced; "
          "> 0 on every axis but barely visible on some: partly; none on an axis: not",
          _per_axis("proportional", "overshoot_pct"), _rule_overshoot_all,
          "E2, E3 (I2): each loop's damping follows from gains designed for PO 10 % on the "
          "nominal inertias applied to the 'wrong' plant inertias 0.0235/0.0494/0.6121 (and "
          "from the gyroscopic coupling of Eq. 6, large with these inertias); an over-damped "
          "axis shows no overshoot", "%"),
    Claim("V-A.2", "V-A", "proportional", "Figs. 7-9",
          "the error is oscillating between 10 and -10 due to the overshoot present",
          "max e within 10 % of +A and min e within 10 % of -A on every axis (e = y - u_c "
          "jumps by the full step A at every edge, whatever the overshoot)",
          _with_step("proportional", _measure(
              *[(f"{a}.{k}", "proportional", a, f"{k}_error_deg")
                for a in _AX3 for k in ("max", "min")])),
          _rule_error_pm_step,
          "interpretation: the +-10 deg peaks are the reference edges (e = y - u_c), not the "
          "overshoot", "deg"),
    Claim("V-A.3", "V-A", "proportional", "Figs. 10-12",
          "the inputs to the decoupled plants ... there is no ringing in the signal",
          "direction reversals of u (> 5 % of its jump) after the switch: <= 1 on every axis "
          "(the braking of a double integrator): reproduced; >= 3 (ringing) on some axes but "
          "not all: partly; ringing or a return lobe (2) everywhere: not",

          _per_axis("proportional", "input_reversals"), _rule_no_ringing,
          "E3: on the mismatched plant a lightly damped loop (yaw: I_z = 0.6121 vs "
          "0.110 designed) rings, and u = N u_c - K x rings with it", "reversals"),
    Claim("V-A.4", "V-A", "proportional", "Figs. 4-6",
          "the performance of the proportional controller does not meet the requirements "
          "(PO <= 20 %, Ts = 1 s of Section IV-A)",
          "some axis with overshoot > 20 % or 2 % settling time > 1.05 s",
          _measure(*[(f"{a}.{k}", "proportional", a, key) for a in _AX3
                     for k, key in (("po", "overshoot_pct"), ("ts", "settling_time_s"))]),
          _rule_requirements_missed,
          "E3: with the plant inertias the gains were designed on, the loops would "
          "meet the specification", ""),
    # ---------------------------------------------------------------- V-B ISTR
    Claim("V-B.1", "V-B", "istr_linear", "Fig. 13",
          "the pitch, roll, and yaw are tracking the reference model almost perfectly",
          f"RMS of e = y - y_m at the sampling instants over the last period <= "
          f"{GOOD_TRACKING:.0%} of A on every axis (<= {FAIR_TRACKING:.0%}: partly)",
          _with_step("istr_linear", _per_axis("istr_linear", "rms_error_deg")),
          lambda v: _tracking([v[a] for a in _AX3], v["A"]),
          "E5: the q = -1 cancellation hides an alternating input and intersample "
          "ripple; RLS transients (E7) perturb the first periods", "deg"),
    Claim("V-B.2", "V-B", "istr_linear", "Fig. 14",
          "the parameter estimates of the pitch, roll, and yaw don't converge to their true "
          "values",
          f"largest relative error of [a1, a2, b0, b1] at the end > {CONVERGED:.0%} on every "
          "axis (on some: partly)",
          _per_axis("istr_linear", "parameter_rel_error_final"), _rule_not_converged,
          "E7: the frozen estimates come from the authors' Simulink algebraic loop; "
          "a correct RLS on the sampled double integrator (an exact ARX model) updates and "
          "approaches the true values",
          ""),
    Claim("V-B.3", "V-B", "istr_linear", "Fig. 14",
          "the parameters are not updated with time",
          f"largest |theta_i(T) - theta_i(0)| <= {FROZEN:g} on every axis",
          _per_axis("istr_linear", "parameter_change_max"), _rule_frozen,
          "E7: the authors' plant output is built from the current estimates "
          "(algebraic loop forcing eps = 0); a correct RLS updates", ""),
    Claim("V-B.4", "V-B", "istr_linear", "Fig. 15",
          "the magnitude of the pitch estimation error is in the order 10^-13",
          "largest |eps| (Eq. 62) of the pitch at the samples of the last period < 1e-11: "
          "reproduced; < 1e-6: partly",
          _per_axis("istr_linear", "estimation_error_max_late", ("pitch",)), _rule_eps_tiny,
          "E7: in the authors' model eps is zero by construction; with a correct "
          "RLS on the real plant eps reflects the remaining parameter error and shrinks only "
          "as the estimates converge", ""),
    Claim("V-B.5", "V-B", "istr_nonlinear", "text",
          "the ISTR models are also tested on the non-linear models ... no command signal "
          "tracking was achievable",
          f"RMS of e at the samples > {FAIR_TRACKING:.0%} of A on some axis: reproduced; "
          f"> {FAIR_TRACKING / 2:.0%}: partly; all axes track (<= {FAIR_TRACKING / 2:.0%}): "
          "not reproduced (a divergence would make it not measurable here; see the run log)",
          _with_step("istr_nonlinear", _per_axis("istr_nonlinear", "rms_error_deg")),
          _rule_no_tracking_nonlinear,
          "interpretation: the only nonlinearity of Eq. 6 is the gyroscopic coupling, small "
          "at +-5 deg; nothing in the model of Section III keeps the decoupled STR from "
          "tracking", "deg"),
    # ---------------------------------------------------------------- V-C MRAC FSF
    Claim("V-C.0", "V-C", "mrac_fsf", "Figs. 16-19",
          "there exists a symmetry between the pitch and the roll, giving the same behavior "
          "and results",
          f"roll RMS error within {CLOSE:.0%} and final inertia estimate within "
          f"{CONVERGED:.0%} of the pitch's (one of them: partly)",
          _measure(("pitch.rms", "mrac_fsf", "pitch", "rms_error_deg"),
                   ("roll.rms", "mrac_fsf", "roll", "rms_error_deg"),
                   ("pitch.I", "mrac_fsf", "pitch", "inertia_estimate_final"),
                   ("roll.I", "mrac_fsf", "roll", "inertia_estimate_final")),
          _rule_symmetry,
          "interpretation: the nonlinear coupling terms of Eq. 6 differ between pitch "
          "((I_y - I_z)/I_x) and roll ((I_z - I_x)/I_y)", ""),
    Claim("V-C.1", "V-C", "mrac_fsf", "Fig. 16",
          "the pitch starts with a non-perfect model following, but ends up tracking the "
          "reference model almost perfectly",
          f"pitch RMS of e over the last period <= {GOOD_TRACKING:.0%} of A and the first "
          "period's RMS > 2x the last's",
          _with_step("mrac_fsf", _measure(
              ("first", "mrac_fsf", "pitch", "rms_error_first_period_deg"),
              ("last", "mrac_fsf", "pitch", "rms_error_deg"))),
          _rule_start_bad_end_good, "interpretation", "deg"),
    Claim("V-C.2", "V-C", "mrac_fsf", "Fig. 16",
          "the yaw, however, is stable and settles to a zero error, but doesn't perform like "
          "the reference model",
          f"yaw |e| over the last second <= {ZERO_ERROR:.0%} of A and its RMS over the last "
          f"period > {GOOD_TRACKING:.0%} of A",
          _with_step("mrac_fsf", _measure(
              ("final", "mrac_fsf", "yaw", "final_abs_error_deg"),
              ("rms", "mrac_fsf", "yaw", "rms_error_deg"))),
          _rule_yaw_zero_but_unlike_model,
          "interpretation: with I_z(0) = 0.8 (7x the true 0.1104) the yaw estimate's error "
          "sets how far y departs from y_m", "deg"),
    Claim("V-C.3", "V-C", "mrac_fsf", "Fig. 17",
          "the output tracking error e -> 0 for the pitch, but keeps fluctuating for the yaw "
          "with a narrower and smaller error margin",
          f"pitch peak |e| in the last half period <= {GOOD_TRACKING:.0%} of A; yaw peaks "
          "shrink (last/first < 1) but stay above the pitch's",
          _with_step("mrac_fsf", _measure(
              ("pitch.last_peak", "mrac_fsf", "pitch", "error_peak_last_deg"),
              ("yaw.last_peak", "mrac_fsf", "yaw", "error_peak_last_deg"),
              ("yaw.peak_ratio", "mrac_fsf", "yaw", "error_peak_ratio"))),
          _rule_pitch_to_zero_yaw_fluct, "interpretation", "deg"),
    Claim("V-C.4", "V-C", "mrac_fsf", "Fig. 18",
          "the control input for the pitch shows variability and richness in the signal, "
          "while the yaw is a simple signal",
          "more direction reversals of u after the switch on pitch than on yaw "
          "(interpretation of 'richness')",
          _measure(("pitch", "mrac_fsf", "pitch", "input_reversals"),
                   ("yaw", "mrac_fsf", "yaw", "input_reversals")),
          _rule_richer("pitch", "yaw"),
          "interpretation: 'richness' is not defined in the paper; the reversal count is a "
          "proxy", "reversals"),
    Claim("V-C.5", "V-C", "mrac_fsf", "Fig. 19",
          "the parameter estimate of I_x converges to its real value as t -> infinity",
          f"|I_x_hat(T) - I_x| / I_x <= {CONVERGED:.0%} (<= {4 * CONVERGED:.0%} and closer "
          "than at t = 0: partly)",
          _measure(("rel_err", "mrac_fsf", "pitch", "inertia_rel_error_final"),
                   ("final", "mrac_fsf", "pitch", "inertia_estimate_final"),
                   ("initial", "mrac_fsf", "pitch", "inertia_estimate_initial"),
                   ("true", "mrac_fsf", "pitch", "inertia_true")),
          _rule_converged,
          "interpretation: the convergence rate depends on Gamma, on the Psi variant (E8c, "
          "I5) and on the excitation of 60 s of square wave", ""),
    Claim("V-C.6", "V-C", "mrac_fsf", "Fig. 19",
          "[the yaw estimate] converge[s] slowly to a wrong final value, as expected from the "
          "PE conditions",
          f"|I_z_hat(T) - I_z| / I_z > {CONVERGED:.0%} and the estimate moved by <= 1 % of I_z "
          "over the last period (still moving: partly)",
          _measure(("rel_err", "mrac_fsf", "yaw", "inertia_rel_error_final"),
                   ("drift", "mrac_fsf", "yaw", "inertia_estimate_drift_last_period")),
          _rule_slow_wrong,
          "interpretation: with a square-wave reference the yaw estimate may still converge "
          "to the true value, only slowly", ""),
    # ---------------------------------------------------------------- V-D MRAC OF
    Claim("V-D.1", "V-D", "mrac_of", "Fig. 20",
          "the pitch angle has a similar behavior to the reference model, and attempts to "
          "settle to the desired angle during the 10 s",
          f"pitch RMS of e over the last period <= {FAIR_TRACKING:.0%} of A and y settles "
          "(2 %) within the half period",
          _with_step("mrac_of", _measure(("rms", "mrac_of", "pitch", "rms_error_deg"),
                                         ("settled", "mrac_of", "pitch", "settled"))),
          _rule_similar_and_settles,
          "E9: the regressor wiring (Eq. 53 vs the authors' wn^2 factor) changes the "
          "adaptation", "deg"),
    Claim("V-D.2", "V-D", "mrac_of", "Fig. 20",
          "the yaw angle exhibits a second order underdamped response, but with more "
          "oscillations and less damping than the reference model",
          "yaw overshoot > model overshoot and more output reversals than the model's on the "
          "switch",
          _measure(("po", "mrac_of", "yaw", "overshoot_pct"),
                   ("model_po", "mrac_of", "yaw", "model_overshoot_pct"),
                   ("rev", "mrac_of", "yaw", "output_reversals"),
                   ("model_rev", "mrac_of", "yaw", "model_reversals")),
          _rule_underdamped_more,
          "E9 (I6) / interpretation: the yaw behaviour depends on the wiring and on "
          "a0 = 1 (Table III)", "%, reversals"),
    Claim("V-D.3", "V-D", "mrac_of", "Fig. 21",
          "the error between the actual and the reference outputs fluctuates and doesn't "
          "settle completely to 0 during the half-period",
          f"|e| over the last second > {ZERO_ERROR:.0%} of A on pitch and yaw",
          _with_step("mrac_of", _measure(
              ("pitch.final", "mrac_of", "pitch", "final_abs_error_deg"),
              ("yaw.final", "mrac_of", "yaw", "final_abs_error_deg"))),
          _rule_not_settled_in_half, "E9 (I6) / interpretation", "deg"),
    Claim("V-D.4", "V-D", "mrac_of", "Fig. 21",
          "a shrinking error between both outputs y and y_m at each half-period of u_c",
          "peak |e| of every full half period <= the previous one on pitch and yaw "
          "(only overall, last < first: partly)",
          _measure(("pitch.decreasing", "mrac_of", "pitch", "error_peaks_decreasing"),
                   ("yaw.decreasing", "mrac_of", "yaw", "error_peaks_decreasing"),
                   ("pitch.ratio", "mrac_of", "pitch", "error_peak_ratio"),
                   ("yaw.ratio", "mrac_of", "yaw", "error_peak_ratio")),
          _rule_shrinking, "E9 (I6) / interpretation", ""),
    Claim("V-D.5", "V-D", "mrac_of", "Fig. 22",
          "both control inputs show a slightly rich signal with that of the yaw being a "
          "greater candidate at satisfying the PE conditions",
          "more direction reversals of u after the switch on yaw than on pitch "
          "(interpretation of 'richness')",
          _measure(("pitch", "mrac_of", "pitch", "input_reversals"),
                   ("yaw", "mrac_of", "yaw", "input_reversals")),
          _rule_richer("yaw", "pitch"),
          "interpretation: 'richness' is not defined in the paper; the reversal count is a "
          "proxy", "reversals"),
    Claim("V-D.6", "V-D", "mrac_of", "Fig. 23",
          "no change in the parameter estimates of the moments of inertia, and no convergence "
          "to their true values",
          f"|I_hat(T) - I_hat(0)| / I_hat(0) <= {UNCHANGED:.0%} and relative error > "
          f"{CONVERGED:.0%} on pitch and yaw (Eq. 53 wiring)",
          _measure(*[(f"{a}.{k}", "mrac_of", a, key) for a in _PY
                     for k, key in (("change", "inertia_estimate_change"),
                                    ("rel_err", "inertia_rel_error_final"))]),
          _rule_inertia_unchanged,
          "E9: the paper's Eq. 53-57 adapt b0_hat; compare V-D.6a with the authors' "
          "wiring", ""),
    Claim("V-D.6a", "V-D", "mrac_of_authors", "Fig. 23",
          "no change in the parameter estimates of the moments of inertia, and no convergence "
          "to their true values [checked with the authors' wiring]",
          "as V-D.6, on the supplementary run with mrac_of.wiring = 'authors' (E9)",
          _measure(*[(f"{a}.{k}", "mrac_of_authors", a, key) for a in _PY
                     for k, key in (("change", "inertia_estimate_change"),
                                    ("rel_err", "inertia_rel_error_final"))]),
          _rule_inertia_unchanged, "E9", ""),
    # ---------------------------------------------------------------- V-E MRAC DR
    Claim("V-E.1", "V-E", "mrac_dr", "Fig. 24",
          "[the disturbance] does not take effect on the yaw angle",
          "yaw peak |e| in the half period after t_d within 10 % (or 0.05 deg) of the same "
          "phase one period earlier",
          _measure(("after", "mrac_dr", "yaw", "peak_error_after_disturbance_deg"),
                   ("before", "mrac_dr", "yaw", "peak_error_same_phase_before_deg")),
          _rule_yaw_unaffected,
          "interpretation: the pitch disturbance reaches yaw only through the gyroscopic "
          "coupling of Eq. 6", "deg"),
    Claim("V-E.2", "V-E", "mrac_dr", "Fig. 24",
          "both the pitch and yaw controllers exhibit perfect model reference tracking before "
          "and after the injection of the disturbance",
          f"RMS of e on the half period before t_d and over the last period <= "
          f"{GOOD_TRACKING:.0%} of A on pitch and yaw",
          _with_step("mrac_dr", _measure(*[(f"{a}.{k}", "mrac_dr", a, key) for a in _PY
                                           for k, key in (("before", "rms_error_before_disturbance_deg"),
                                                          ("after", "rms_error_deg"))])),
          _rule_perfect_before_after,
          "interpretation: the pitch inertia estimate reacts to the step (see V-E.11, O.5) "
          "and the yaw estimate stays far from its true value (see V-C.2)", "deg"),
    Claim("V-E.3", "V-E", "mrac_dr", "Figs. 24-25",
          "the result is a 4s duration to recover back from the disturbance",
          f"pitch time from t_d until |e| stays below 0.2 deg within {CLOSE:.0%} of 4 s "
          "(factor 2: partly)",
          _per_axis("mrac_dr", "recovery_time_s", ("pitch",)), _rule_recovery_4s,
          "E10: the recovery speed depends on the reading of gamma_d = [5 5] "
          "(vector form d_hat' = gamma_d . e vs B^T P e) and on the 0.2 deg band", "s"),
    Claim("V-E.4", "V-E", "mrac_dr+mrac_fsf", "Fig. 24",
          "fluctuations of y around the reference y_m can be seen in the first half-period "
          "... due to the initial attempt of the adaptation law to estimate the disturbance",
          "pitch RMS of e on the first half period > 1.2x that of the MRAC without the "
          "disturbance estimator (only > 2x its own undisturbed half period: partly)",
          _measure(("dr", "mrac_dr", "pitch", "rms_error_first_half_deg"),
                   ("fsf", "mrac_fsf", "pitch", "rms_error_first_half_deg"),
                   ("dr_before", "mrac_dr", "pitch", "rms_error_before_disturbance_deg")),
          _rule_first_half_fluct, "E10 (I7) / interpretation", "deg"),
    Claim("V-E.5", "V-E", "mrac_dr", "Fig. 25",
          "the disturbance is followed by an initial error between y and y_m of 12 deg "
          "followed by a convergence to 0 in 4s",
          f"pitch peak |e| after t_d within {CLOSE:.0%} of 12 deg (factor 2: partly)",
          _per_axis("mrac_dr", "peak_error_after_disturbance_deg", ("pitch",)), _rule_12deg,
          "E10: the peak depends on how fast d_hat integrates (gamma_d reading) "
          "and on the input low-pass", "deg"),
    Claim("V-E.6", "V-E", "mrac_dr+mrac_fsf", "Fig. 25",
          "the yaw angle error e being almost the same as for the previous MRAC controllers",
          "yaw RMS of e (first and last period) within 10 % (or 0.01 deg) of the full-state "
          "MRAC's",
          _measure(("first.dr", "mrac_dr", "yaw", "rms_error_first_period_deg"),
                   ("first.fsf", "mrac_fsf", "yaw", "rms_error_first_period_deg"),
                   ("last.dr", "mrac_dr", "yaw", "rms_error_deg"),
                   ("last.fsf", "mrac_fsf", "yaw", "rms_error_deg")),
          _rule_same_as(0.10, 0.01),
          "interpretation: the yaw disturbance estimator (gamma_d = [5 5]) acts on the yaw "
          "error too", "deg"),
    Claim("V-E.7", "V-E", "mrac_dr", "Fig. 26",
          "an accurate disturbance estimation initially when d = 0 N.m and later when "
          "d = 1 N.m",
          f"|d_hat - d| <= {CONVERGED:.0%} of |d| just before t_d and at the end (one of "
          "them: partly)",
          _measure(("d_before", "mrac_dr", "pitch", "disturbance_true_before"),
                   ("dhat_before", "mrac_dr", "pitch", "disturbance_estimate_before"),
                   ("d_final", "mrac_dr", "pitch", "disturbance_true_final"),
                   ("dhat_final", "mrac_dr", "pitch", "disturbance_estimate_final")),
          _rule_accurate_d,
          "E10: d_hat also absorbs the model-following error of the adapting "
          "inertia estimate", "N m"),
    Claim("V-E.8", "V-E", "mrac_dr", "Fig. 26",
          "[yaw] d_hat is proportional to the error e, exhibiting a similar pattern and "
          "shrinking to 0 as t -> infinity",
          "|yaw d_hat(T)| <= 0.01 N m (<= 0.1: partly)",
          _per_axis("mrac_dr", "disturbance_estimate_final", ("yaw",)), _rule_yaw_dhat_zero,
          "E10 (I7) / interpretation: d_hat integrates e (Eq. 58), it is not "
          "proportional to it", "N m"),
    Claim("V-E.9", "V-E", "mrac_dr+mrac_fsf", "Fig. 27",
          "the control input of the yaw angle ... is the same as for previous MRAC "
          "controllers",
          "yaw max |u| within 10 % (or 0.001 N m) of the full-state MRAC's",
          _measure(("yaw.dr", "mrac_dr", "yaw", "max_abs_input_nm"),
                   ("yaw.fsf", "mrac_fsf", "yaw", "max_abs_input_nm")),
          _rule_same_as(0.10, 0.001), "interpretation", "N m"),
    Claim("V-E.10", "V-E", "mrac_dr", "Fig. 27",
          "the pitch control input u exhibits ... a sharp jump to 0.8 N.m at T = 30s",
          f"largest |u| of the pitch in the first second after t_d within {CLOSE:.0%} of "
          "0.8 N m (factor 2: partly); the sign is shown",
          _per_axis("mrac_dr", "input_after_disturbance_nm", ("pitch",)), _rule_jump_08,
          "interpretation: to cancel +1 N m the applied torque must tend to -1 N m; the "
          "transient peak depends on the low-pass and on gamma_d (E10)", "N m"),
    Claim("V-E.11", "V-E", "mrac_dr", "Fig. 28",
          "[the pitch estimate] suddenly drops with the injection of d, and attempts to "
          "converge back afterwards to its previous estimated value",
          "I_x_hat drops by > 5 % in the half period after t_d and ends within 10 % of "
          "its value at t_d (drop only: partly)",
          _measure(("drop_pct", "mrac_dr", "pitch", "inertia_estimate_drop_pct"),
                   ("at_d", "mrac_dr", "pitch", "inertia_estimate_at_disturbance"),
                   ("final", "mrac_dr", "pitch", "inertia_estimate_final")),
          _rule_drop_and_back,
          "interpretation / E8c, E10 (I5, I7): how theta reacts to the step depends on the Psi "
          "variant and on the d_hat law; O.5 shows what the estimate does here", ""),
    Claim("V-E.12", "V-E", "mrac_dr+mrac_fsf", "Fig. 28",
          "a similar behavior of the yaw parameter estimate as for other MRAC controllers",
          "yaw I_z_hat(T) within 5 % (or 1e-4) of the full-state MRAC's",
          _measure(("yaw.dr", "mrac_dr", "yaw", "inertia_estimate_final"),
                   ("yaw.fsf", "mrac_fsf", "yaw", "inertia_estimate_final")),
          _rule_same_as(0.05, 1e-4), "interpretation", "kg m^2"),
    # ---------------------------------------------------------------- VI conclusion
    Claim("VI.1", "VI", "proportional", "Figs. 4-9",
          "the proportional controller exhibited an overshoot in its response with an "
          "oscillating error in a 20 degree range",
          "overshoot > 0 on every axis and max e - min e within 10 % of 2A",
          _with_step("proportional", _measure(
              *[(f"{a}.po", "proportional", a, "overshoot_pct") for a in _AX3],
              *[(f"{a}.range", "proportional", a, "error_range_deg") for a in _AX3])),
          _rule_overshoot_20deg, "see V-A.1, V-A.2", "%, deg"),
    Claim("VI.2", "VI", "istr_linear", "Figs. 13-14",
          "the ISTR controller provided signal tracking without guarantying parameter "
          "convergence to their true values",
          f"RMS of e at the samples <= {GOOD_TRACKING:.0%} of A on every axis and some axis' "
          f"parameters off by > {CONVERGED:.0%} (tracking only: partly)",
          _with_step("istr_linear", _measure(
              *[(f"{a}.rms", "istr_linear", a, "rms_error_deg") for a in _AX3],
              *[(f"{a}.param_err", "istr_linear", a, "parameter_rel_error_final")
                for a in _AX3])),
          _rule_istr_tracking_no_convergence, "E7 (see V-B.2)", ""),
    Claim("VI.3", "VI", "istr_linear", "Fig. 15",
          "the built-in integrator in the quadcopter's model ... limits the updating of the "
          "parameters by rendering the estimation error negligible",
          "pitch |eps| < 1e-6 over the whole run (only after the transients: partly)",
          _measure(("pitch.all", "istr_linear", "pitch", "estimation_error_max"),
                   ("pitch.late", "istr_linear", "pitch", "estimation_error_max_late")),
          _rule_eps_negligible, "E7", ""),
    Claim("VI.4", "VI", "mrac_fsf+mrac_of", "Figs. 16, 20",
          "two MRAC Full State and Output Feedback controllers ... showed a good performance "
          "in tracking the reference model for all the degrees of freedom",
          f"RMS of e over the last period <= {GOOD_TRACKING:.0%} of A on every axis of both "
          f"(<= {FAIR_TRACKING:.0%}: partly)",
          _with_step("mrac_fsf", _scen_axes(("mrac_fsf", "mrac_of"), _AX3, "rms_error_deg")),
          _rule_mrac_tracking, "see V-C.2, V-D.2 (E9)", "deg"),
    Claim("VI.5", "VI", "+".join(_MRAC), "Figs. 17, 21, 25",
          "Error convergence to zero was always met",
          f"|e| over the last second <= {ZERO_ERROR:.0%} of A on every axis of the three MRAC "
          "scenarios (at least half: partly)",
          _with_step("mrac_fsf", _scen_axes(_MRAC, _AX3, "final_abs_error_deg")),
          _rule_error_to_zero, "see V-D.3 (E9)", "deg"),
    Claim("VI.6", "VI", "+".join(_MRAC), "Figs. 19, 23, 28",
          "parameter convergence was not guaranteed and depended on the PE conditions of the "
          "control input u",
          f"among the MRAC inertia estimates (pitch, yaw) some converge (<= {CONVERGED:.0%}) "
          "and some do not, and the measured PE of each estimate's regressor (PE at 1 % of "
          f"its run's largest eigenvalue over >= {PE_SHARE:.0%} of one-period windows) tells "
          "which: reproduced; convergence differs but PE does not tell which, or none "
          "converges: partly; all converge: not",
          _measure(*[(f"{s}.{a}.{lab}", s, a, key) for s in _MRAC for a in _PY
                     for lab, key in (("err", "inertia_rel_error_final"),
                                      ("pe", "pe_fraction"))]),
          _rule_pe_dependent,
          "PE measured on the logged regressor (sim.output.excitation): the windowed "
          "information matrix's minimum eigenvalue against 1 % of the run's largest", ""),
    Claim("VI.7", "VI", "mrac_dr", "Figs. 24-25",
          "a modified MRAC with disturbance estimation and rejection ... proved to overcome "
          "wind disturbances effectively in a duration <= 4s",
          "pitch recovery time (|e| < 0.2 deg for good) <= 4 s (<= 8 s: partly)",
          _per_axis("mrac_dr", "recovery_time_s", ("pitch",)), _rule_leq_4s,
          "E10 (see V-E.3)", "s"),
)


OBSERVATIONS: tuple[Observation, ...] = (
    Observation("O.1", "istr_linear",
                "E5: cancelling the process zero at q = -1 (R = q + 1) leaves an "
                "undamped controller mode, the input alternates in sign from sample to sample "
                "(at most 1/h = 2 sign changes per second)",
                _per_axis("istr_linear", "input_sign_changes_per_s"), "per s"),
    Observation("O.2", "istr_linear",
                "E5: the continuous output ripples between the samples, invisible in "
                "the sampled error of Fig. 13 (max |y(t) - y(t_k)| in the settled half of the "
                "switch window)",
                _per_axis("istr_linear", "intersample_ripple_deg"), "deg"),
    Observation("O.3", "istr_linear",
                "E7: the estimation error eps (Eq. 62) of a correct RLS over the "
                "whole run (its largest value)",
                _per_axis("istr_linear", "estimation_error_max"), "rad"),
    Observation("O.4", "mrac_of",
                "Output-feedback MRAC: inertia estimate at the end (1/b0_hat) against the true "
                "value, paper wiring and authors' wiring (E9)",
                _measure(*[(f"{s}.{a}", s, a, "inertia_estimate_final")
                           for s in ("mrac_of", "mrac_of_authors") for a in ("pitch", "yaw")]),
                "kg m^2"),
    Observation("O.5", "mrac_dr",
                "MRAC with disturbance rejection: the pitch inertia estimate at the end of the "
                "run (20 s after the disturbance) against its true value, and the pitch "
                "tracking over the last period",
                _measure(("pitch.I_final", "mrac_dr", "pitch", "inertia_estimate_final"),
                         ("pitch.I_true", "mrac_dr", "pitch", "inertia_true"),
                         ("pitch.rms_last", "mrac_dr", "pitch", "rms_error_deg")), ""),
    Observation("O.6", "proportional+proportional_linear",
                "Proportional controller: overshoot on the 10 deg switch on the nonlinear plant "
                "(Figs. 4-6) and on the linearized plant; with the mismatched inertias the "
                "gyroscopic coupling factors of Eq. 6 (e.g. (I_y - I_z)/I_x for pitch) are "
                "large, and all axes switch at once",
                _measure(*[(f"{s}.{a}", s, a, "overshoot_pct")
                           for s in ("proportional", "proportional_linear")
                           for a in ("pitch", "roll", "yaw")]), "%"),
    Observation("O.7", "proportional+proportional_robust",
                "Proportional controller with the robust LMI gains of [robust] (design.robust: "
                "PO and Ts guaranteed for every inertia of an interval holding the design and "
                "the Section V-A inertias) against the nominal gains, on the same mismatched "
                "plant: overshoot (%) and 2 % settling time (s) on the 10 deg switch",
                _measure(*[(f"{s}.{a}.{k}", s, a, key)
                           for s in ("proportional", "proportional_robust")
                           for a in ("pitch", "roll", "yaw")
                           for k, key in (("PO", "overshoot_pct"), ("Ts", "settling_time_s"))]),
                ""),
)
