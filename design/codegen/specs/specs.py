"""Codegen spec of ``generated/specs.py``: design-time specification helpers (Eq. 11-12, 22-23,
input low-pass).

``spec()`` builds the :class:`~design.codegen.base.ModuleSpec` (cached); its source text and
the derive modules it imports are the file's input fingerprint.
"""

from __future__ import annotations

import sympy as sp

from design.codegen.base import CodegenError, FunctionSpec, ModuleSpec
from design.codegen.specs._common import _cached, _sym

__all__ = ["spec"]


@_cached
def _specs_spec() -> ModuleSpec:
    from derive.disturbance import input_lowpass
    from derive.specs import discrete_reference_model, poles_from_damping, second_order_from_specs

    po, ts = _sym("po_pct", positive=True), _sym("ts_s", positive=True)
    so = second_order_from_specs(po, ts)

    zeta, wn = _sym("zeta", positive=True), _sym("wn", positive=True)
    poles = poles_from_damping(zeta, wn)  # Eq. 12: re + j im, re - j im
    re_part = sp.expand((poles[0] + poles[1]) / 2)
    im_part = sp.expand((poles[0] - poles[1]) / (2 * sp.I))
    if re_part.has(sp.I) or im_part.has(sp.I):
        raise CodegenError(f"poles: cannot split {poles} into real and imaginary parts")

    omega, zd, hh = _sym("omega", positive=True), _sym("zeta", positive=True), _sym(
        "h", positive=True)
    dm = discrete_reference_model(omega, zd, hh)

    fc, hl = _sym("cutoff_hz", positive=True), _sym("h", positive=True)
    lp = input_lowpass(cutoff_hz=fc, h=hl)

    funcs = (
        FunctionSpec(
            "second_order", (("po_pct", po, "Percent overshoot, in (0, 100)."),
                             ("ts_s", ts, "2 % settling time (s), > 0.")),
            [so.zeta, so.wn],
            doc="Damping ratio and natural frequency from overshoot and settling time (Eq. 11)."
                "\n\nEq. 11 with its minus sign restored: PO = 100 exp(-zeta pi / sqrt(1 - "
                "zeta^2)), and Ts = 4 / (zeta wn).",
            returns="(zeta, wn): damping ratio and natural frequency (rad/s).",
            derived_from=("derive.specs.second_order_from_specs",),
            domain={"po_pct": (1.0, 60.0), "ts_s": (0.5, 6.0)},
        ),
        FunctionSpec(
            "poles", (("zeta", zeta, "Damping ratio, in (0, 1)."),
                      ("wn", wn, "Natural frequency (rad/s), > 0.")),
            [re_part, im_part],
            doc="Closed-loop poles re +/- j im of s^2 + 2 zeta wn s + wn^2 (Eq. 12).",
            returns="(re, im) with re = -zeta wn and im = wn sqrt(1 - zeta^2).",
            derived_from=("derive.specs.poles_from_damping",),
            domain={"zeta": (0.1, 0.95), "wn": (0.5, 10.0)},
        ),
        FunctionSpec(
            "discrete_model", (("omega", omega, "Natural frequency (rad/s), > 0."),
                               ("zeta", zd, "Damping ratio, in (0, 1)."),
                               ("h", hh, "Sampling period (s), > 0.")),
            [dm.am1, dm.am2, dm.bm0],
            doc="Discrete reference model Bm/Am = bm0 q / (q^2 + am1 q + am2) (Eq. 22-23).\n\n"
                "Poles exp(s_i h) of the sampled s^2 + 2 zeta omega s + omega^2; bm0 gives unity "
                "static gain.",
            returns="(am1, am2, bm0).",
            derived_from=("derive.specs.discrete_reference_model",),
            domain={"omega": (0.2, 3.0), "zeta": (0.1, 0.95), "h": (0.05, 1.0)},
        ),
        FunctionSpec(
            "lowpass_alpha", (("cutoff_hz", fc, "Cut-off frequency (Hz), > 0."),
                              ("h", hl, "Sampling period (s), > 0.")),
            lp.alpha,
            doc="Pole alpha = exp(-2 pi fc h) of the ZOH-sampled low-pass wc/(s + wc) "
                "(Section V-E).",
            returns="alpha, so that uf_next = alpha uf + (1 - alpha) u.",
            derived_from=("derive.disturbance.input_lowpass",),
            domain={"cutoff_hz": (1.0, 100.0), "h": (1e-4, 1e-2)},
        ),
    )
    return ModuleSpec(
        "specs",
        "Design-time specification helpers (floats only, uses math): Eq. 11-12, 22-23 and the "
        "input low-pass pole.",
        funcs, allow_math=True,
    )


#: The builder of this module spec (found through the registry or :mod:`design.codegen.table`).
spec = _specs_spec
