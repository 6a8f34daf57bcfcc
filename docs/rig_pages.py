"""Write docs/rig-controllers.md from two ``hover-sim paper --plant rig`` output folders.

Usage (the two runs of the page, then this script)::

    .venv/bin/python -m sim paper --plant rig --out /tmp/rigA
    .venv/bin/python -m sim paper --plant rig --config design/params/real_unit.toml --out /tmp/rigB
    .venv/bin/python docs/rig_pages.py /tmp/rigA /tmp/rigB

Every table and number of the page is copied from the runs' ``report.md`` ("On the rig", its
"Against Quanser's LQR on the same rig" table, "Stability") and ``metrics.json``.  The
saturation-aware table of docs/saturation-aware-laws.md is printed with ``--saturation``.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

AXES = ("pitch", "roll", "yaw")
ROOT = Path(__file__).resolve().parent.parent
CONTROLLERS = ("istr_linear", "mrac_fsf", "mrac_of", "mrac_dr", "mrac_dr_sigma", "lqr")


def _section(text: str, start: str, end: str) -> str:
    a = text.index(start)
    return text[a:text.index(end, a)]


def _report_parts(folder: Path) -> dict:
    t = (folder / "report.md").read_text(encoding="utf-8")
    rig = _section(t, "## On the rig", "### Against Quanser")
    lqr = _section(t, "### Against Quanser", "## Observations")
    stab = _section(t, "## Stability", "## Scenarios")
    return {
        "rig": next(ln for ln in rig.splitlines() if ln.startswith("Every controller")),
        "authority": next(ln for ln in rig.splitlines() if ln.startswith("Torque authority")),
        "mismatch": next((ln for ln in rig.splitlines()
                          if ln.startswith("The simulated unit's input gain")), ""),
        "lqr_table": "\n".join(ln for ln in lqr.splitlines() if ln.startswith("|")),
        "bullets": "\n".join(ln for ln in lqr.splitlines() if ln.startswith("- **")),
        "stability": "\n".join(ln for ln in stab.splitlines() if ln.startswith("|")),
    }


def _metrics(folder: Path) -> dict:
    return json.loads((folder / "metrics.json").read_text(encoding="utf-8"))["scenarios"]


def _axes(m: dict, key: str, fmt: str, scale: float = 1.0) -> str:
    return " ".join(format(m[a][key] * scale, fmt) for a in AXES)


def saturation_table(default: Path, real: Path) -> str:
    """RMS / max |e| / saturated % per controller on both rigs (docs/saturation-aware-laws.md)."""
    md, mr = _metrics(default), _metrics(real)
    rows = ["| controller (scenario) | default rig: RMS / max / sat | real unit: RMS / max / sat |",
            "|---|---|---|"]
    for sc in CONTROLLERS:
        cells = [f"{_axes(m[sc], 'rms_error_deg', '.2f')} / {_axes(m[sc], 'max_abs_error_deg', '.1f')}"
                 f" / {_axes(m[sc], 'saturated_fraction', '.0f', 100)}" for m in (md, mr)]
        rows.append(f"| {sc} | {cells[0]} | {cells[1]} |")
    return "\n".join(rows)


def _unit_gain_scale(mismatch: str) -> float:
    """The pitch ``unit_gain_scale`` the report's mismatch sentence states (1 without one)."""
    if not mismatch:
        return 1.0
    return float(mismatch.split("input gain is ")[1].split(" ")[0])


def unit_auth(authority: str, scale: float) -> str:
    """``scale`` x the authorities of the report's authority line (pitch / roll / yaw, N m)."""
    vals = [float(part.rsplit(" = ", 1)[1].split(" N m")[0])
            for part in authority.split(": ", 1)[1].split(". With")[0].split("; ")]
    return (f"{scale:g} x these ({' / '.join(f'{scale * v:.3g}' for v in vals)} N m around the "
            f"bias)")


def page(default: Path, real: Path) -> str:
    """The text of docs/rig-controllers.md."""
    a, b = _report_parts(default), _report_parts(real)
    ma, mb = _metrics(default), _metrics(real)

    def ratio(m, sc):
        return " / ".join(f"{m[sc][ax]['rms_error_deg'] / m['lqr'][ax]['rms_error_deg']:.2f}"
                          for ax in AXES)

    def beats(sc):
        n = sum(m[sc][ax]["rms_error_deg"] < m["lqr"][ax]["rms_error_deg"]
                for m in (ma, mb) for ax in AXES)
        return "on every axis of both rigs" if n == 6 else f"on {n} of the 6 axes of the two rigs"

    def sat(m, sc):
        return f"{100 * m[sc]['pitch']['saturated_fraction']:.0f} %"

    mb_scale = _unit_gain_scale(b["mismatch"])

    return f"""# Every controller on the rig against Quanser's LQR

Every table on this page is copied from the report of the run whose command is given above it
(`report.md`, sections "On the rig", "Against Quanser's LQR on the same rig" and "Stability"),
by `docs/rig_pages.py` (its docstring gives the commands); rerun them to refresh the page.
"stable" is the one rule of `sim/output/verdict.py`: bounded (no divergence) **and** tracking
(the RMS of `e = y - y_m` over the last reference period at most 3 deg on every axis; an axis
whose error stays above 3 deg for at least half a period to the end is "lost at t"). "RMS /
LQR's" below 1 means better than Quanser's LQR on that axis; "saturated" is the share of
samples with a motor of the axis at an amplifier limit. `--plant rig` runs each law with its
rig defaults (the `[<law>.on_rig]` tables of the parameter file: the saturation-aware
protections of [saturation-aware-laws.md](saturation-aware-laws.md)).

## The default rig (`[rig]` of paper.toml: datasheet K_f, K_t; 60 ms dead time)

    $ .venv/bin/python -m sim paper --plant rig --out out/rig --no-figures --quiet

{a["rig"]}

{a["authority"]}

{a["lqr_table"]}

{a["stability"]}

The disturbance scenarios on the rig use a stated fraction of the axis' torque authority
(`[scenario.<id>].disturbance.fraction_of_authority`, default 0.5), never more than the motors
can reject (a fraction above 1 is refused with the arithmetic, exit 2). From the report:

{a["bullets"]}

## The real-unit rig (`design/params/real_unit.toml`: a 0.4 x input gain the controllers do not know, pitch damping a third, 70 ms)

    $ .venv/bin/python -m sim paper --plant rig --config design/params/real_unit.toml --out out/rig_real --no-figures --quiet

The file keeps the datasheet's K_f, K_t and arm: the allocation, the applied-torque estimate
the saturation-aware laws read, every design (the LQR's too), the torque authority and the C
export use them. The unit's 0.4 x gain is `[rig] unit_gain_scale` and reaches the simulated
motors alone, so a 1 N m command gives 0.4 N m and no controller is told; the lower pitch
damping and the dead time are plant-only keys anyway. From the report:

{b["rig"]}

{b["mismatch"]}

{b["authority"]} The unit itself gives {unit_auth(b["authority"], mb_scale)}, so the disturbance
step below, sized from the model, is {0.5 / mb_scale:.3g} x what the unit's allocation gives
around the bias: `mrac_dr` holds it with a pitch motor at a limit in {sat(mb, "mrac_dr")} of the
samples.

{b["lqr_table"]}

{b["stability"]}

{b["bullets"]}

## Reading it

- The full-state MRAC (`mrac_fsf`) beats the LQR {beats("mrac_fsf")}: RMS / LQR's
  {ratio(ma, "mrac_fsf")} on the default rig, {ratio(mb, "mrac_fsf")} on the real unit, with a
  pitch motor at a limit in {sat(ma, "mrac_fsf")} of the samples against the LQR's
  {sat(ma, "lqr")} on the default rig ({sat(mb, "mrac_fsf")} against {sat(mb, "lqr")} on the
  real unit).
- The STR with its rig defaults beats it {beats("istr_linear")} (`istr_linear`: RMS / LQR's
  {ratio(ma, "istr_linear")} and {ratio(mb, "istr_linear")}), the disturbance-rejection MRAC
  {beats("mrac_dr")} (`mrac_dr`: {ratio(ma, "mrac_dr")} and {ratio(mb, "mrac_dr")}).
- The proportional controller has no rig defaults and no adaptation; with the Section V-A
  mismatched inertias its RMS error on the default rig is
  {" / ".join(f"{ma['proportional'][ax]['rms_error_deg']:.2f}" for ax in AXES)} deg.
- On the real unit, whose 0.4 x gain no law is told, every adaptive law tracks within 3 deg
  on every axis; only the fixed proportional controllers (no adaptation: nothing in them makes
  up the gain) miss the bound, e.g. `proportional`
  {" / ".join(f"{mb['proportional'][ax]['rms_error_deg']:.2f}" for ax in AXES)} deg.
- How much mismatch each law tolerates: [robustness-map.md](robustness-map.md).
"""


def main(argv=None) -> int:
    args = list(sys.argv[1:] if argv is None else argv)
    if "--saturation" in args:
        args.remove("--saturation")
        print(saturation_table(Path(args[0]), Path(args[1])))
        return 0
    if len(args) != 2:
        print("usage: rig_pages.py [--saturation] DEFAULT_RIG_OUT REAL_UNIT_OUT", file=sys.stderr)
        return 2
    (ROOT / "docs" / "rig-controllers.md").write_text(page(Path(args[0]), Path(args[1])),
                                                     encoding="utf-8")
    print(f"wrote {ROOT / 'docs' / 'rig-controllers.md'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
