"""report.md: the metrics per scenario, the judged claims, the observations and the figures."""

from __future__ import annotations

import math
import os
from pathlib import Path
from typing import Mapping, Sequence

from design.schema import AXES
from sim.output.report.claims import OBSERVATIONS
from sim.output.report.verdicts import (NOT_MEASURABLE, REPRODUCED, VERDICTS, Assessment,
                                        _Metrics)

__all__ = ["format_value", "render_report", "rig_section", "not_reproduced",
           "not_reproduced_section"]

# --------------------------------------------------------------------------------------------
# report.md
# --------------------------------------------------------------------------------------------

def format_value(v) -> str:
    """Compact display of a metric value (nan -> 'n/a', inf -> 'not settled').

    Parameters
    ----------
    v : float or None
        The value (None -> 'n/a'; ``-inf`` -> '-inf').

    Returns
    -------
    str
        ``'0'`` for zero, 3 significant digits below 1e-3 or from 1e4, one decimal from 100,
        else 4 significant digits.
    """
    if v is None:
        return "n/a"
    v = float(v)
    if math.isnan(v):
        return "n/a"
    if math.isinf(v):
        return "not settled" if v > 0 else "-inf"
    if v == 0:
        return "0"
    a = abs(v)
    if a >= 1e4 or a < 1e-3:
        return f"{v:.3g}"
    if a >= 100:
        return f"{v:.1f}"
    return f"{v:.4g}"


def _md(text: str) -> str:
    return str(text).replace("|", "\\|").replace("\n", " ")


def _measured_text(a: Assessment) -> str:
    parts = [f"{k} = {format_value(v)}" for k, v in a.measured.items()]
    unit = f" ({a.claim.unit})" if a.claim.unit else ""
    return "; ".join(parts) + unit


def _rel(path, base: Path) -> str:
    try:
        return Path(os.path.relpath(Path(path), base)).as_posix()
    except ValueError:
        return Path(path).as_posix()


def _claim_dict(a) -> dict:
    """An :class:`Assessment` or a ``claims.json`` entry as the dict of ``claims.json``."""
    return a.to_dict() if isinstance(a, Assessment) else dict(a)


def not_reproduced(claims) -> tuple[dict, ...]:
    """The claims whose verdict is anything but ``'reproduced'``, in table order.

    Parameters
    ----------
    claims : sequence of Assessment or of dict
        The judged claims, or the ``"claims"`` list of ``claims.json``.

    Returns
    -------
    tuple of dict
        The ``claims.json`` entries (``id``, ``verdict``, ``figure``, ``paper``, ``reason``...)
        of every claim that is partly reproduced, not reproduced or not measurable.
    """
    return tuple(d for d in map(_claim_dict, claims) if d["verdict"] != REPRODUCED)


def not_reproduced_section(claims) -> str:
    """The "What is not reproduced" section of report.md (markdown), from the verdicts.

    One list per verdict other than ``'reproduced'`` (in the order of :data:`VERDICTS`, then
    ``'not measurable'``): claim id, figure, the paper's words and the reason.

    Parameters
    ----------
    claims : sequence of Assessment or of dict
        As :func:`not_reproduced`.

    Returns
    -------
    str
        Markdown, ending with a newline.
    """
    rows = not_reproduced(claims)
    total = len(list(claims))
    lines = ["## What is not reproduced", "",
             f"{len(rows)} of {total} claims have a verdict other than *reproduced* (the "
             f"verdicts of `claims.json`):", ""]
    for verdict in (*[v for v in VERDICTS if v != REPRODUCED], NOT_MEASURABLE):
        group = [d for d in rows if d["verdict"] == verdict]
        if not group:
            continue
        lines += [f"**{verdict}** ({len(group)}): " + ", ".join(d["id"] for d in group), ""]
        for d in group:
            why = f" -- {_md(d['reason'])}" if d.get("reason") else ""
            lines.append(f"- {d['id']} ({_md(d.get('figure', ''))}): "
                         f"\"{_md(d.get('paper', ''))}\"{why}")
        lines.append("")
    return "\n".join(lines).rstrip() + "\n"


def render_report(*, metrics: _Metrics, assessments: Sequence[Assessment],
                  header: Mapping[str, str], scenarios: Mapping[str, Mapping[str, object]],
                  figures: Mapping[str, Sequence[Path]] | None = None,
                  diverged: Mapping[str, str] | None = None,
                  failed: Mapping[str, str] | None = None,
                  out_dir: Path | None = None, metric_order: Sequence[str] | None = None,
                  sections: Sequence[str] = ()) -> str:
    """The markdown report.

    Parameters
    ----------
    metrics : dict
        ``{scenario: {axis: {metric: float}}}``.
    assessments : sequence of Assessment
        The judged claims.
    header : dict
        Label -> value lines of the header (parameter source, durations, rates ...).
    scenarios : dict
        Scenario id -> ``{'description': str, 'plant': str, 'figures': str}`` (display only).
    figures : dict, optional
        Scenario id -> PNG paths (linked relative to ``out_dir``).
    diverged : dict, optional
        Scenario id -> divergence message.
    failed : dict, optional
        Scenario id -> why it could not be run (design or set-up failure).
    out_dir : Path, optional
        Directory the report is written to (for relative links).
    metric_order : sequence of str, optional
        Row order of the metric tables (default: insertion order).
    sections : sequence of str, optional
        Further markdown sections, inserted after the claims (e.g. :func:`rig_section`).

    Returns
    -------
    str
        The markdown text, ending with a newline.

    Notes
    -----
    Values are shown as measured (:func:`format_value`): angles in degrees, torques in N m,
    times in s; one column per axis, in the order of the metrics (pitch, roll, yaw).
    """
    base = Path(out_dir) if out_dir is not None else Path(".")
    figures = figures or {}
    diverged = diverged or {}
    failed = failed or {}
    lines = ["# Adaptive control of the Quanser 3 DOF Hover: reproduction report", ""]
    lines += ["Claims of Sections V and VI of Daoud, Haddad and Khalife, measured on our "
              "simulations (`hover-sim paper`).", ""]
    for k, v in header.items():
        lines.append(f"- **{k}**: {v}")
    lines.append("")
    counts = {}
    for a in assessments:
        counts[a.verdict] = counts.get(a.verdict, 0) + 1
    summary = ", ".join(f"{counts[v]} {v}" for v in (*VERDICTS, NOT_MEASURABLE) if v in counts)
    lines += [f"**Verdicts**: {summary} (of {len(assessments)} claims).", ""]

    # claims table
    lines += ["## Claims", "",
              "Thresholds are fractions of the reference step A (10 deg); they are "
              "interpretations, fixed in `sim/output/report/verdicts.py`. Reasons cite the "
              "ids of `hover-design errata` (E: a discrepancy in the paper, I: an interpretation "
              "choice); `hover-design errata --format markdown` explains each.", "",
              "| id | scenario | figure | paper | measured | criterion | verdict | reason |",
              "|---|---|---|---|---|---|---|---|"]
    for a in assessments:
        c = a.claim
        lines.append(f"| {c.id} | {_md(c.scenario)} | {_md(c.figure)} | {_md(c.paper)} | "
                     f"{_md(_measured_text(a))} | {_md(c.criterion)} | **{a.verdict}** | "
                     f"{_md(a.reason)} |")
    lines.append("")
    lines += [not_reproduced_section(assessments).rstrip("\n"), ""]

    for section in sections:
        lines += [section.rstrip("\n"), ""]

    # observations
    lines += ["## Observations not stated in the paper", "",
              "| id | scenario | observation | measured |", "|---|---|---|---|"]
    for o in OBSERVATIONS:
        vals = o.measure(metrics)
        txt = "; ".join(f"{k} = {format_value(v)}" for k, v in vals.items())
        txt += f" ({o.unit})" if o.unit else ""
        lines.append(f"| {o.id} | {o.scenario} | {_md(o.text)} | {_md(txt)} |")
    lines.append("")

    # stability: one rule (sim.output.verdict) for every table
    from sim.output.verdict import TRACKING_BOUND_DEG, scenario_verdict

    verdicts = {name: scenario_verdict(name, metrics.get(name), diverged=diverged.get(name),
                                       failed=failed.get(name)) for name in scenarios}
    lines += ["## Stability", "",
              f"Stable means bounded *and* tracking: the run reached its end without "
              f"divergence and every axis' RMS tracking error `e = y - y_m` over the last "
              f"reference period is at most {TRACKING_BOUND_DEG:g} deg "
              f"(`sim.output.verdict.TRACKING_BOUND_DEG`, 30 % of the paper's 10 deg step). An axis "
              f"is *lost at t* when `|e|` stays above that bound from t to the end (at least "
              f"half a period). `metrics.json` holds the same verdicts (`verdicts`).", "",
              "| scenario | plant | stable |", "|---|---|---|"]
    for name, info in scenarios.items():
        lines.append(f"| {name} | {_md(str(info.get('plant', '')))} | "
                     f"{_md(_verdict_cell(verdicts[name]))} |")
    lines.append("")

    # scenarios
    lines += ["## Scenarios", ""]
    for name, info in scenarios.items():
        lines += [f"### {name}", ""]
        if info.get("description"):
            lines += [str(info["description"]), ""]
        meta = [f"plant: {info['plant']}" if info.get("plant") else "",
                f"paper figures: {info['figures']}" if info.get("figures") else "",
                f"simulation: {info['sim_seconds']:.2f} s" if info.get("sim_seconds") else ""]
        meta = [m for m in meta if m]
        if meta:
            lines += ["- " + "; ".join(meta), ""]
        lines += [f"**Stable**: {_verdict_cell(verdicts[name])}", ""]
        if name in diverged:
            lines += [f"**Diverged**: {diverged[name]} (no metrics, no figures).", ""]
            continue
        if name in failed:
            lines += [f"**Failed**: {failed[name]} (not run: no metrics, no figures).", ""]
            continue
        sm = metrics.get(name)
        if sm:
            axes = list(sm)
            keys = list(metric_order) if metric_order else list(next(iter(sm.values())))
            lines += ["| metric | " + " | ".join(axes) + " |",
                      "|---|" + "---|" * len(axes)]
            for k in keys:
                vals = [sm[a].get(k, math.nan) for a in axes]
                if all(v is None or (isinstance(v, float) and math.isnan(v)) for v in vals):
                    continue
                lines.append(f"| {k} | " + " | ".join(format_value(v) for v in vals) + " |")
            lines.append("")
        figs = figures.get(name, ())
        if figs:
            lines += ["Figures: " + ", ".join(f"[{Path(p).name}]({_rel(p, base)})"
                                               for p in figs), ""]
    return "\n".join(lines).rstrip() + "\n"


def _verdict_cell(v) -> str:
    """A verdict for a table cell: ``yes`` or ``**no**: why`` (``**not run**: why``)."""
    text = v.text
    if text.startswith("no: "):
        return "**no**: " + text[4:]
    if text.startswith("not run: "):
        return "**not run**: " + text[9:]
    return text


def _mismatch_lines(rig) -> list[str]:
    """The paragraph on ``[rig] unit_gain_scale`` (none when the key is absent)."""
    scale = getattr(rig, "unit_gain_scale", None)
    if scale is None:
        return []
    return [f"The simulated unit's input gain is {' / '.join(f'{v:g}' for v in scale)} x the "
            f"model's (p/r/y; `[rig] unit_gain_scale`): a mismatch the controllers do not know. "
            f"The allocation, the applied-torque estimate, the designs and the torque authority "
            f"below use the model above; only the simulated motors differ.", ""]


def rig_section(params, outcomes) -> str:
    """The "On the rig" section of a ``hover-sim paper --plant rig`` report (markdown).

    Per scenario: the verdict of :mod:`sim.output.verdict` (bounded and tracking; where it diverged
    or which axis it lost), RMS tracking error and overshoot per axis, the share of samples
    with a motor of the axis at an amplifier limit and the largest voltage; then every
    controller against Quanser's LQR (scenario ``lqr``) on the same rig; then the torque
    authority per axis (:mod:`design.authority`) and each disturbance step as the rig runs it
    (a stated fraction of that authority, with the arithmetic).

    Parameters
    ----------
    params : design.parameters.ParameterSet
    outcomes : sequence of sim.studies.paper.ScenarioOutcome
    """
    from design.authority import AuthorityError, rig_disturbance, torque_authority

    from design.rig_model import rig_model

    rig = params.rig
    model = rig_model(params)
    auth = torque_authority(rig, model=model)

    def ms(values):
        vals = [f"{v * 1e3:g}" for v in values]
        return f"{vals[0]} ms" if len(set(vals)) == 1 else f"{' / '.join(vals)} ms (p/r/y)"

    if model.given:
        unit = (f"; identified per axis (p/r/y): input gain "
                f"{' / '.join(f'{b:.4g}' for b in model.input_gain)} rad/s^2/V, k/J "
                f"{' / '.join(f'{v:.4g}' for v in model.stiffness_per_inertia)} 1/s^2, c/J "
                f"{' / '.join(f'{v:.4g}' for v in model.damping_per_inertia)} 1/s, angle sign "
                f"{' / '.join(f'{v:+d}' for v in model.angle_sign)}")
        k_nm, c_nm = model.stiffness_nm_per_rad, model.damping_nms_per_rad
    else:
        unit, k_nm, c_nm = "", rig.stiffness_nm_per_rad, rig.damping_nms_per_rad
    lines = ["## On the rig", "",
             f"Every controller unchanged on the voltage-driven rig (`[rig]`: K_f = "
             f"{rig.kf_n_per_v:g} N/V, K_t = {rig.kt_nm_per_v:g} N m/V, l = {rig.arm_m:g} m, "
             f"amplifier [{rig.v_min:g}, {rig.v_max:g}] V, bias {rig.v_bias:g} V, delay "
             f"{ms(model.delay_s)}, motor lag {ms(model.motor_lag_s)}, stiffness "
             f"{[float(f'{v:.6g}') for v in k_nm] if model.given else list(k_nm)} N m/rad, "
             f"damping {[float(f'{v:.6g}') for v in c_nm] if model.given else list(c_nm)}"
             f" N m s/rad, {rig.counts_per_rev} counts/rev, rate filter "
             f"{rig.rate_filter_hz:g} Hz{unit}).", "",
             *_mismatch_lines(rig),
             "Torque authority per axis (the torque the allocation around the bias gives with "
             "no motor at an amplifier limit, the other axes at zero; `design/authority.py`): "
             + "; ".join(f"{a.axis} {a.arithmetic}" for a in auth)
             + ". With motors at their limits and the other axes re-balancing, at most "
             + " / ".join(f"{a.box_limit_nm:.3g}" for a in auth) + " N m (pitch / roll / yaw).",
             "",
             "| scenario | controller | stable | RMS error (deg) p/r/y | overshoot (%) p/r/y | "
             "oscillation at the end (deg pk-pk) p/r/y | saturated (% of samples) p/r/y | "
             "max voltage (V) |",
             "|---|---|---|---|---|---|---|---|"]

    def trio(m, key, scale=1.0):
        return " / ".join(format_value(m[a].get(key, float("nan")) * scale) for a in AXES)

    def ran(o):
        m = o.metrics or {}
        return not (o.failed or o.diverged) and m and \
            "saturated_fraction" in next(iter(m.values()))

    for o in outcomes:
        rec = params.scenario(o.name)
        cell = _md(_verdict_cell(o.verdict))
        if not ran(o):
            lines.append(f"| {o.name} | {rec.controller} | {cell} | - | - | - | - | - |")
            continue
        m = o.metrics
        vmax = max(m[a].get("max_voltage", float("nan")) for a in AXES)
        lines.append(f"| {o.name} | {rec.controller} | {cell} | {trio(m, 'rms_error_deg')} | "
                     f"{trio(m, 'overshoot_pct')} | {trio(m, 'oscillation_pkpk_deg')} | "
                     f"{trio(m, 'saturated_fraction', 100.0)} | "
                     f"{format_value(vmax)} |")
    lines.append("")
    lqr = next((o for o in outcomes if params.scenario(o.name).controller == "lqr" and ran(o)),
               None)
    if lqr is not None:
        ref = lqr.metrics
        lines += ["### Against Quanser's LQR on the same rig", "",
                  f"RMS tracking error over the last period and the share of samples with a "
                  f"motor at a limit, each controller beside Quanser's LQR (scenario "
                  f"`{lqr.name}`); \"/ LQR\" below 1 is better than the LQR on that axis.", "",
                  "| scenario | controller | stable | RMS error (deg) p/r/y | RMS / LQR's p/r/y | "
                  "saturated (%) p/r/y |", "|---|---|---|---|---|---|"]
        for o in outcomes:
            rec = params.scenario(o.name)
            if not ran(o):
                lines.append(f"| {o.name} | {rec.controller} | **no** (see above) | - | - | - |")
                continue
            m = o.metrics
            ratio = " / ".join(format_value(m[a]["rms_error_deg"] / ref[a]["rms_error_deg"])
                               if ref[a]["rms_error_deg"] > 0 else "-" for a in AXES)
            lines.append(f"| {o.name} | {rec.controller} | "
                         f"{'yes' if o.verdict.stable else '**no**'} | "
                         f"{trio(m, 'rms_error_deg')} | {ratio} | "
                         f"{trio(m, 'saturated_fraction', 100.0)} |")
        lines.append("")
    for name, rec in params.scenarios:
        if rec.disturbance is None or name not in {o.name for o in outcomes}:
            continue
        try:
            got = rig_disturbance(rig, rec.disturbance, key=f"scenario.{name}.disturbance",
                                  model=model)
        except AuthorityError as exc:
            lines.append(f"- **{name}**: not run: {_md(str(exc))}.")
            continue
        lines.append(f"- **{name}**: at t = {got.time_s:g} s {_md(got.text)}.")
    return "\n".join(lines) + "\n"
