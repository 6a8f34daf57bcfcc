"""C code for deployment: one self-contained C99 source and header per controller variant.

:func:`c_export` turns the controller step of a variant (:func:`sim.controllers.build_controller`:
the discrete laws of Section IV at the rates of Section V, ``(z, meas, ref, p) -> (z_next, u,
log)``) into C with CasADi's :class:`casadi.CodeGenerator`, plus a thin hand-written API
generated as text; :func:`write_c` writes, per variant ``<v>`` of
:data:`design.registry.CONTROLLER_NAMES`:

``hover_<v>.c``
    CasADi's code of three functions, ``hover_<v>_casadi_step`` (the controller step),
    ``hover_<v>_casadi_init`` (the initial controller state, when there is one) and
    ``hover_<v>_casadi_allocate`` (the rig's torque-to-voltage allocation), followed by the
    API wrappers.  Every internal CasADi symbol is ``static`` and prefixed ``hover_<v>_``, every
    exported one starts with ``hover_<v>_``: the files of all variants link into one program.
``hover_<v>.h``
    The API, the sizes and named indices as macros, ``hover_<v>_p_default`` (the design's
    numbers), ``hover_<v>_rig_default`` (the ``[rig]`` allocation numbers) and CasADi's own
    declarations of the generated functions.
``README_<v>.txt``
    How to run it at a fixed rate on the rig (:func:`usage_text`).

The API (sizes ``HOVER_<V>_NZ``, ``_NMEAS``, ``_NREF``, ``_NU``, ``_NP``, ``_NLOG``)::

    int hover_<v>_step(const double *z, const double *meas, const double *ref,
                       const double *p, double *z_next, double *u, double *logs);
    int hover_<v>_init(const double *x0, const double *p, double *z);          /* NZ > 0 */
    int hover_<v>_allocate(const double *tau, const double *rig, double *volts);

Units and signs are the simulator's: angles (rad) and rates (rad/s) of the hover state of
Eq. 7, ``x0 = [phi, phi_dot, theta, theta_dot, psi, psi_dot]`` (pitch phi about x, roll theta
about y, yaw psi about z); the reference ``ref = u_c`` per axis (rad); ``u`` the torques
``[tau_x, tau_y, tau_z]`` (N m) of Eq. 6; ``volts = V_bias + M^+ tau`` (minimum-norm
allocation of :mod:`generated.rig`, ``tau = M V``) clipped to ``[v_min, v_max]`` (V), the
simulator's rig actuator (:func:`sim.plants.rig.rig_actuator`) without its transport delay.

Every run-time number of the design (:meth:`design.designs.Design.vector`, named by
:meth:`~design.designs.Design.parameter_names`) is the input ``p``, so retuning is editing the
``p`` array, not regenerating; regeneration is needed only for a structural change (the
control period, a law's structural choice such as ``istr.design`` or ``mrac_fsf.psi``).

The output is deterministic (no timestamps, no paths): the same parameter set gives the same
bytes.  It compiles with ``cc -std=c99 -Wall -Wextra -Werror`` (:data:`C_FLAGS`).  CasADi's own
code does not pass ``-Wextra`` as printed (its functions leave the ``iw``, ``w`` and ``mem``
arguments unused); the exporter wraps that part alone in
``#pragma GCC diagnostic ignored "-Wunused-parameter"`` (GCC and Clang; other compilers
skip the block), the hand-written wrapper needs no such exception.
"""

from __future__ import annotations

import math
import re
import tempfile
from dataclasses import dataclass
from pathlib import Path
from types import MappingProxyType
from typing import Mapping

import casadi as ca
import numpy as np

from design.designs import Design, design_for
from design.parameters import ParameterSet, load_parameters
from design.registry import CONTROLLER_NAMES, controller_entry, law_module
from design.schema import AXES
from sim.controllers import MEASUREMENT_NAMES, build_controller
from sim.controllers._base import control_period

__all__ = [
    "C_FLAGS",
    "STATE_NAMES",
    "TORQUE_NAMES",
    "VOLTAGE_NAMES",
    "RIG_NAMES",
    "CExport",
    "macro_name",
    "c_export",
    "usage_text",
    "write_c",
]

#: The compile contract of the emitted sources (tests/test_ccode.py compiles with these).
C_FLAGS = ("-std=c99", "-Wall", "-Wextra", "-Werror")

#: Order of ``x0`` of ``hover_<v>_init``: the hover state of Eq. 7 (rad, rad/s).
STATE_NAMES = ("phi", "phi_dot", "theta", "theta_dot", "psi", "psi_dot")

#: Order of ``u``: the torques of Eq. 6 (N m) on pitch, roll, yaw.
TORQUE_NAMES = ("tau_x", "tau_y", "tau_z")

#: Order of ``volts`` of ``hover_<v>_allocate``: motors front, back, right, left (V).
VOLTAGE_NAMES = ("V_F", "V_B", "V_R", "V_L")

#: Order of the ``rig`` input of ``hover_<v>_allocate``: ``[rig]`` keys, then the gain scale
#: per axis of an identified unit (:mod:`sim.plants.rig`: its torque per volt over the datasheet's;
#: 1 without ``[rig] input_gain``).
RIG_NAMES = ("v_bias", "kf_n_per_v", "kt_nm_per_v", "arm_m", "v_min", "v_max",
             "gain_scale[0]", "gain_scale[1]", "gain_scale[2]")

_QUANTITY = {"angle": "angle (rad)", "rate": "rate (rad/s)"}


@dataclass(frozen=True)
class CExport:
    """The C code of one controller variant (see the module docstring).

    Attributes
    ----------
    variant : str
        Registry name.
    prefix : str
        ``'hover_<variant>'``: every exported symbol starts with it; macros with its upper case.
    source, header, usage : str
        Text of ``hover_<v>.c``, ``hover_<v>.h`` and ``README_<v>.txt``.
    dt : float
        Control period (s): the step is called every ``dt`` seconds.
    state_names, measurement_names, reference_names, log_names, parameter_names : tuple of str
        Entries of ``z``, ``meas``, ``ref``, ``logs`` and ``p`` in order (the simulator's
        names, e.g. ``'pitch.Gamma[0]'``).
    p_default : tuple of float
        The design's numbers (``hover_<v>_p_default``).
    rig_default : tuple of float
        The ``[rig]`` allocation numbers (:data:`RIG_NAMES` order).
    has_init : bool
        Whether ``hover_<v>_init`` exists (the controller has a state).
    """

    variant: str
    prefix: str
    source: str
    header: str
    usage: str
    dt: float
    state_names: tuple[str, ...]
    measurement_names: tuple[str, ...]
    reference_names: tuple[str, ...]
    log_names: tuple[str, ...]
    parameter_names: tuple[str, ...]
    p_default: tuple[float, ...]
    rig_default: tuple[float, ...]
    has_init: bool

    @property
    def files(self) -> Mapping[str, str]:
        """File name -> text."""
        return MappingProxyType({f"{self.prefix}.c": self.source,
                                 f"{self.prefix}.h": self.header,
                                 f"README_{self.variant}.txt": self.usage})


def macro_name(name: str) -> str:
    """Upper-case C identifier part of a signal or parameter name.

    Every run of characters other than letters and digits becomes one ``_``, leading and
    trailing ones are dropped: ``'pitch.Gamma[0]'`` -> ``'PITCH_GAMMA_0'``,
    ``'pitch.base.P[0][1]'`` -> ``'PITCH_BASE_P_0_1'``, ``'phi_dot'`` -> ``'PHI_DOT'``.
    """
    if not isinstance(name, str):
        raise TypeError(f"name: expected str, got {type(name).__name__}")
    out = re.sub(r"[^0-9A-Za-z]+", "_", name).strip("_").upper()
    if not out:
        raise ValueError(f"name: has no letter or digit, got {name!r}")
    return out


def _macros(group: str, names) -> list[str]:
    out = [macro_name(n) for n in names]
    if len(set(out)) != len(out):
        dup = sorted({m for m in out if out.count(m) > 1})
        raise ValueError(f"{group}: names collide as C macros {dup}")
    return out


def _c_double(value: float) -> str:
    """A C double literal that reads back as exactly ``value`` (shortest round trip)."""
    v = float(value)
    if not math.isfinite(v):
        raise ValueError(f"value: expected a finite number, got {v!r}")
    text = repr(v)
    return text if any(c in text for c in ".en") else text + ".0"


def _renamed(fn: ca.Function, name: str) -> ca.Function:
    """``fn`` (an SX function) rebuilt under ``name`` (its exported C symbol)."""
    args = fn.sx_in()
    return ca.Function(name, args, fn.call(args), fn.name_in(), fn.name_out())


def _init_function(design: Design, name: str) -> ca.Function:
    """``(x0[6], p[np]) -> z0[nz]``: each law module's ``initial_state`` on the symbolic design.

    The same arithmetic as :func:`sim.controllers.initial_state`, with the design's numbers
    as the run-time input ``p`` (so retuned initial estimates need no regeneration either).
    """
    module = law_module(design.controller)
    names = design.parameter_names()
    p = ca.SX.sym("p", len(names))
    lookup = {n: p[j] for j, n in enumerate(names)}
    x0 = ca.SX.sym("x0", len(STATE_NAMES))
    z0 = []
    for i, a in enumerate(design.axes):
        sym = a.symbolic(lambda n, ax=a.axis: lookup[f"{ax}.{n}"])
        z0 += list(module.initial_state(sym, x0[2 * i], x0[2 * i + 1]))
    z = ca.vertcat(*[ca.SX(v) if isinstance(v, (int, float)) else v for v in z0])
    return ca.Function(name, [x0, p], [ca.densify(z)], ["x0", "p"], ["z"])


def _allocate_function(name: str) -> ca.Function:
    """``(tau[3], rig[6]) -> volts[4]``: the simulator's rig actuator without delay."""
    from sim.plants.rig import PARAMETER_NAMES, rig_actuator

    tau = ca.SX.sym("tau", 3)
    rig = ca.SX.sym("rig", len(RIG_NAMES))
    slot = {f"rig.{n}": rig[j] for j, n in enumerate(RIG_NAMES)}
    full = ca.vertcat(*[slot.get(n, ca.SX(0)) for n in PARAMETER_NAMES])
    slot_fn = rig_actuator(delay=0)
    volts, _ = slot_fn.step(tau, ca.SX.zeros(slot_fn.na), full)
    return ca.Function(name, [tau, rig], [ca.densify(volts)], ["tau", "rig"], ["volts"])


def _rig_values(params: ParameterSet) -> tuple[float, ...]:
    from sim.plants.rig import PARAMETER_NAMES, rig_parameter_values

    values = dict(zip(PARAMETER_NAMES, rig_parameter_values(
        params.rig, params.plant.inertia, reference_inertia=params.plant.inertia)))
    return tuple(float(values[f"rig.{n}"]) for n in RIG_NAMES)


def _angle_sign(params: ParameterSet) -> tuple[int, int, int]:
    from design.rig_model import rig_model

    return rig_model(params).angle_sign


def _casadi_code(prefix: str, functions) -> tuple[str, str]:
    """CasADi's ``(.c, .h)`` text of ``functions`` (code generator named ``prefix``)."""
    cg = ca.CodeGenerator(prefix, {"with_header": True, "casadi_real": "double",
                                   "casadi_int": "int", "verbose": False})
    for fn in functions:
        cg.add(fn)
    with tempfile.TemporaryDirectory(prefix="hover-ccode-") as tmp:
        cg.generate(tmp + "/")
        body = Path(tmp, f"{prefix}.c").read_text(encoding="utf-8")
        head = Path(tmp, f"{prefix}.h").read_text(encoding="utf-8")
    return body, head


def _work(fn: ca.Function) -> dict:
    return {"ARG": fn.sz_arg(), "RES": fn.sz_res(), "IW": fn.sz_iw(), "W": fn.sz_w()}


def _wrapper(name: str, casadi_name: str, fn: ca.Function, args: list[str], outs: list[str],
             *, copy: tuple[str, str] | None = None) -> str:
    """C of ``int name(args..., outs...)`` calling the CasADi function with stack work space.

    ``copy = (arg, size macro)``: read that input into a local copy first, so that an output
    may alias it (``z_next == z``).
    """
    wk = _work(fn)
    params = ", ".join([f"const double *{a}" for a in args] + [f"double *{o}" for o in outs])
    lines = [f"int {name}({params})", "{"]
    lines.append(f"  const casadi_real *arg[{max(wk['ARG'], 1)}];")
    lines.append(f"  casadi_real *res[{max(wk['RES'], 1)}];")
    lines.append(f"  casadi_int iw[{max(wk['IW'], 1)}];")
    lines.append(f"  casadi_real w[{max(wk['W'], 1)}];")
    inputs = list(args)
    if copy is not None:
        var, size = copy
        lines.append(f"  double {var}_in[{size}];")
        lines.append("  int i;")
        lines.append(f"  for (i = 0; i < {size}; ++i) {var}_in[i] = {var}[i];")
        inputs = [f"{a}_in" if a == var else a for a in args]
    for j, a in enumerate(inputs):
        lines.append(f"  arg[{j}] = {a};")
    for j, o in enumerate(outs):
        lines.append(f"  res[{j}] = {o};")
    lines.append(f"  return {casadi_name}(arg, res, iw, w, 0);")
    lines.append("}")
    return "\n".join(lines) + "\n"


def _strip_banner(text: str) -> str:
    """CasADi's text without its leading comment (quoted once in our own banner)."""
    if text.startswith("/*"):
        end = text.find("*/")
        if end >= 0:
            return text[end + 2:].lstrip("\n")
    return text


_CASADI_NOTE = ("CasADi {version} code generation (its generated content is not "
                "copyrighted,\n * its template code is MIT-0)")


def c_export(variant: str, params: ParameterSet | None = None, *,
             design: Design | None = None) -> CExport:
    """The C code of controller ``variant`` for a parameter set.

    Parameters
    ----------
    variant : str
        One of :data:`design.registry.CONTROLLER_NAMES`.
    params : ParameterSet, optional
        Default: the paper's set (``design/params/paper.toml``).  Gives the design
        (:func:`design.designs.design_for`) unless ``design`` is given, and the ``[rig]``
        numbers of the allocation.
    design : design.designs.Design, keyword-only, optional
        A numeric design of ``variant`` to export instead (its numbers become the defaults).

    Returns
    -------
    CExport

    Raises
    ------
    ValueError
        ``variant`` unknown; names that collide as C macros.
    TypeError
        ``params`` or ``design`` of the wrong type.
    """
    if not isinstance(variant, str) or variant not in CONTROLLER_NAMES:
        raise ValueError(f"variant: must be one of {', '.join(map(repr, CONTROLLER_NAMES))}, "
                         f"got {variant!r}")
    if params is None:
        params = load_parameters()
    elif not isinstance(params, ParameterSet):
        raise TypeError(f"params: expected a design.parameters.ParameterSet, got "
                        f"{type(params).__name__}")
    if design is None:
        design = design_for(variant, params)
    elif not isinstance(design, Design) or design.controller != variant:
        raise TypeError(f"design: expected a design.designs.Design of {variant!r}, got "
                        f"{getattr(design, 'controller', type(design).__name__)!r}")
    reads = getattr(law_module(variant), "reads_applied", None)
    if reads is not None and reads(design.axes[0]):
        raise ValueError(f"design: the C export takes the measured angles and rates only; the "
                         f"{variant} saturation protection also reads the applied torques "
                         f"('{design.axes[0].saturation}'): export it with saturation = "
                         f"'none'")
    prefix = f"hover_{variant}"
    up = prefix.upper()
    ctrl = build_controller(design)
    step = _renamed(ctrl.step, f"{prefix}_casadi_step")
    has_init = ctrl.nz > 0
    init = _init_function(design, f"{prefix}_casadi_init") if has_init else None
    alloc = _allocate_function(f"{prefix}_casadi_allocate")
    body, casadi_head = _casadi_code(prefix, [f for f in (step, init, alloc) if f is not None])
    dt = control_period(design)
    p_default = tuple(float(v) for v in design.vector())
    rig_default = _rig_values(params)
    entry = controller_entry(variant)
    names = {
        "Z": ctrl.state_names, "MEAS": ctrl.measurement_names, "REF": AXES, "U": TORQUE_NAMES,
        "LOG": ctrl.log_names, "P": ctrl.parameter_names, "X0": STATE_NAMES,
        "V": tuple(n.split("_", 1)[1] for n in VOLTAGE_NAMES), "RIG": RIG_NAMES,
    }
    if not has_init:
        names["X0"] = ()
    macros = {group: _macros(f"{group.lower()} names", items) for group, items in names.items()}
    version = ca.__version__
    banner = (f"{prefix}: {entry.title}\n * ({entry.paper}) for the Quanser 3 DOF Hover, C99.\n"
              f" * Generated by `hover-design generate --c DIR` (sim/export/ccode.py) from "
              f"{params.source}\n"
              f" * with {_CASADI_NOTE.format(version=version)}.\n"
              f" * Do not edit: regenerate.  Retune by passing another p (start from "
              f"{prefix}_p_default);\n"
              f" * the control period {_c_double(dt)} s and the law's structure are built in.")
    header = _header(prefix, up, banner, dt, ctrl, names, macros, p_default, rig_default,
                     has_init, _strip_banner(casadi_head), angle_sign=_angle_sign(params))
    source = _source(prefix, up, banner, body, step, init, alloc)
    usage = usage_text(variant, params, design=design)
    return CExport(variant=variant, prefix=prefix, source=source, header=header, usage=usage,
                   dt=dt, state_names=ctrl.state_names,
                   measurement_names=ctrl.measurement_names, reference_names=AXES,
                   log_names=ctrl.log_names, parameter_names=ctrl.parameter_names,
                   p_default=p_default, rig_default=rig_default, has_init=has_init)


_DESCRIBE = {"Z": "controller state z[] (read by step, written to z_next[])",
             "MEAS": "measurements meas[]", "REF": "reference ref[]: commanded angle u_c (rad)",
             "U": "output u[]: torques (N m)", "LOG": "log entries logs[]",
             "P": "run-time parameters p[] (the design's numbers)",
             "X0": "plant state x0[] of init (Eq. 7 order; rad, rad/s)",
             "V": "motor voltages volts[] of allocate (V)",
             "RIG": "rig[] of allocate ([rig] keys)"}


def _measurement_comment(name: str) -> str:
    for axis, kinds in MEASUREMENT_NAMES.items():
        for kind, sensor_name in kinds.items():
            if sensor_name == name:
                return f"{axis} {_QUANTITY[kind]}"
    return name


def _header(prefix, up, banner, dt, ctrl, names, macros, p_default, rig_default, has_init,
            casadi_head, angle_sign=(1, 1, 1)) -> str:
    sizes = {"NZ": ctrl.nz, "NMEAS": ctrl.nm, "NREF": ctrl.nr, "NU": ctrl.nu,
             "NP": ctrl.np, "NLOG": ctrl.nl, "NX0": len(STATE_NAMES),
             "NV": len(VOLTAGE_NAMES), "NRIG": len(RIG_NAMES)}
    out = [f"/* {banner}\n */", f"#ifndef {up}_H", f"#define {up}_H", "",
           "#ifdef __cplusplus", 'extern "C" {', "#endif", "",
           f"/* control period (s): call {prefix}_step every {up}_DT seconds, "
           f"{1.0 / dt:.6g} Hz */",
           f"#define {up}_DT {_c_double(dt)}", "", "/* sizes */"]
    out += [f"#define {up}_{k} {v}" for k, v in sizes.items()]
    for group in ("MEAS", "REF", "U", "Z", "LOG", "P", "X0", "V", "RIG"):
        if not names[group]:
            continue
        out += ["", f"/* {_DESCRIBE[group]} */"]
        for j, (n, m) in enumerate(zip(names[group], macros[group], strict=True)):
            note = n
            if group == "MEAS":
                note = f"{n}: {_measurement_comment(n)}"
            elif group == "P":
                note = f"{n} = {_c_double(p_default[j])}"
            elif group == "RIG":
                note = f"rig.{n} = {_c_double(rig_default[j])}"
            elif group == "V":
                note = f"V_{n}"
            out.append(f"#define {up}_{group}_{m} {j}  /* {note} */")
    out += ["", f"/* The parameter set's numbers; copy them into your own p[] to retune. */",
            f"static const double {prefix}_p_default[{up}_NP] = {{"]
    out += [f"  {_c_double(v)}{',' if j + 1 < len(p_default) else ''}  /* {n} */"
            for j, (v, n) in enumerate(zip(p_default, names["P"], strict=True))]
    out += ["};", "",
            "/* [rig] angle_sign: this unit's encoder angle (pitch, roll, yaw) is sign * ours; "
            "multiply",
            " * each encoder angle (and its rate) by its sign before meas[] (sign * sign = 1). */",
            f"static const int {prefix}_angle_sign[3] = {{{', '.join(str(v) for v in angle_sign)}}};",
            "", f"/* The [rig] allocation numbers ({', '.join(RIG_NAMES)}). */",
            f"static const double {prefix}_rig_default[{up}_NRIG] = {{"]
    out += [f"  {_c_double(v)}{',' if j + 1 < len(rig_default) else ''}  /* {n} */"
            for j, (v, n) in enumerate(zip(rig_default, RIG_NAMES, strict=True))]
    z_doc = ("z[NZ] the state, z_next[NZ] the next state (z_next may be z itself)"
             if ctrl.nz else "z and z_next are unused (NZ = 0: pass NULL)")
    out += ["};", "",
            f"/* One control period: {z_doc};",
            " * meas[NMEAS], ref[NREF] (rad), p[NP]; u[NU] the torques (N m) to apply now and "
            "hold;",
            " * logs[NLOG] the logged signals (NULL: not computed).  Returns 0. */",
            f"int {prefix}_step(const double *z, const double *meas, const double *ref, "
            f"const double *p,",
            f"{' ' * (len(prefix) + 10)}double *z_next, double *u, double *logs);"]
    if has_init:
        out += ["",
                f"/* Initial controller state z[NZ] for the plant state x0[NX0] at the start "
                f"(Eq. 7 order:",
                " * phi, phi_dot, theta, theta_dot, psi, psi_dot; rad, rad/s) and p[NP].  "
                "Returns 0. */",
                f"int {prefix}_init(const double *x0, const double *p, double *z);"]
    out += ["",
            "/* Rig allocation: volts[NV] = V_bias + M^+ tau[3] (minimum norm, motors F, B, R, "
            "L),",
            " * clipped to [v_min, v_max]; rig[NRIG] as rig_default.  Returns 0. */",
            f"int {prefix}_allocate(const double *tau, const double *rig, double *volts);",
            "", "/* ---- CasADi's own interface of the generated functions (advanced use) ---- */",
            casadi_head.rstrip("\n"), "",
            "#ifdef __cplusplus", '}  /* extern "C" */', "#endif", "",
            f"#endif  /* {up}_H */", ""]
    return "\n".join(out)


def _source(prefix, up, banner, body, step, init, alloc) -> str:
    parts = [f"/* {banner}\n */", f'#include "{prefix}.h"', "",
             "/* ---- CasADi's code (its functions leave iw, w and mem unused) ---- */",
             "#if defined(__GNUC__) || defined(__clang__)",
             "#pragma GCC diagnostic push",
             '#pragma GCC diagnostic ignored "-Wunused-parameter"',
             "#endif",
             body.rstrip("\n"),
             "#if defined(__GNUC__) || defined(__clang__)",
             "#pragma GCC diagnostic pop",
             "#endif", "", "/* ---- API ---- */"]
    copy = (("z", f"{up}_NZ") if step.numel_in(0) else None)
    parts.append(_wrapper(f"{prefix}_step", step.name(), step, ["z", "meas", "ref", "p"],
                          ["z_next", "u", "logs"], copy=copy))
    if init is not None:
        parts.append(_wrapper(f"{prefix}_init", init.name(), init, ["x0", "p"], ["z"]))
    parts.append(_wrapper(f"{prefix}_allocate", alloc.name(), alloc, ["tau", "rig"],
                          ["volts"]))
    return "\n".join(parts)


# --------------------------------------------------------------------------------------------
# usage note
# --------------------------------------------------------------------------------------------

def _allocation_matrix(rig: tuple[float, ...]) -> np.ndarray:
    """``M^+`` (4 x 3, V per N m) of the allocation, read off the generated formula."""
    from generated import rig as _grig

    v_bias, kf, kt, arm = rig[:4]
    scale = rig[6:9]
    cols = [np.array(_grig.allocate(tuple(np.eye(3)[j] / scale[j]), v_bias, kf, kt, arm))
            - v_bias for j in range(3)]
    return np.column_stack(cols)


def _example_gain(design: Design) -> str:
    """A gain's parameter name for the usage note (an adaptation gain or a feedback gain)."""
    names = design.parameter_names()
    for pattern in (r"\.Gamma\[0\]$", r"\.gamma_d\[0\]$", r"\.gamma2$", r"\.K\[0\]$",
                    r"\.forgetting$"):
        hit = next((n for n in names if re.search(pattern, n)), None)
        if hit is not None:
            return hit
    return names[0]


def _g(v: float) -> str:
    return f"{v:.6g}"


def usage_text(variant: str, params: ParameterSet | None = None, *,
               design: Design | None = None) -> str:
    """The usage note ``README_<variant>.txt``: a fixed-rate loop on the rig, with the numbers.

    States the sample rate (the design's control period), the units, the measurements and
    their pipeline (encoder counts to rad; the rates as the simulator's filtered derivative,
    :func:`sim.plants.rig.rig_sensor`), the call order per sample and the allocation
    ``V = V_bias + M^+ tau`` with the ``[rig]`` numbers and the clip to ``[v_min, v_max]``.
    """
    if params is None:
        params = load_parameters()
    if design is None:
        design = design_for(variant, params)
    prefix = f"hover_{variant}"
    up = prefix.upper()
    entry = controller_entry(variant)
    module = law_module(variant)
    kinds = tuple(module.MEASUREMENTS)
    dt = control_period(design)
    ctrl_nz = sum(len(module.initial_state(a, 0.0, 0.0)) for a in design.axes)
    rig = params.rig
    rv = _rig_values(params)
    Mp = _allocation_matrix(rv)
    wc = 2 * math.pi * rig.rate_filter_hz
    a_f, b_f = 1.0 / (1.0 + wc * dt), wc / (1.0 + wc * dt)
    meas = [MEASUREMENT_NAMES[ax][k] for ax in AXES for k in kinds]
    lsb = (f"angle = counts * 2 pi / {rig.counts_per_rev:g} (rad, "
           f"{360.0 / rig.counts_per_rev:.4g} deg per count)" if rig.counts_per_rev else
           "angle in rad (no quantization: [rig].counts_per_rev = 0)")
    lines = [
        f"{prefix}: {entry.title} ({entry.paper})",
        f"C99 code generated by `hover-design generate --c DIR` (sim/export/ccode.py) from "
        f"{params.source}. Do not edit: regenerate.",
        "",
        "Files",
        f"  {prefix}.c, {prefix}.h: self-contained, C99, only libm. Build and link:",
        f"    cc -std=c99 -O2 -c {prefix}.c && cc ... {prefix}.o -lm",
        "",
        "Sample rate",
        f"  Call {prefix}_step once every {up}_DT = {_c_double(dt)} s ({1.0 / dt:.6g} Hz) at a "
        f"fixed rate:",
        "  the design's control period, built into the code (the continuous-time laws are",
        "  integrated over it). Another rate needs regeneration ([simulation].rate_hz, istr.h_s).",
        "",
        "Units",
        "  angles rad, rates rad/s, reference u_c rad per axis (pitch, roll, yaw),",
        "  output u = [tau_x, tau_y, tau_z] torques in N m (pitch, roll, yaw), voltages V.",
        "",
        "Inputs and outputs (named indices in the header: "
        f"{up}_MEAS_*, _REF_*, _U_*, _LOG_*, _P_*)",
        f"  meas[{up}_NMEAS] = [{', '.join(meas)}]",
        f"  ref[{up}_NREF]  = [u_c pitch, u_c roll, u_c yaw]",
        f"  p[{up}_NP]     = the design's numbers; {prefix}_p_default holds the parameter "
        f"set's.",
        f"                   Retune by copying it and changing entries, e.g. "
        f"p[{up}_P_{macro_name(_example_gain(design))}]:",
        "                   no regeneration.",
        f"  u[{up}_NU]     = torques to apply now and hold until the next sample",
        f"  logs[{up}_NLOG] = the simulator's logged signals (NULL to skip)",
        "",
        "Start-up",
    ]
    if ctrl_nz:
        lines += [f"  {prefix}_init(x0, p, z) with x0 = [phi, phi_dot, theta, theta_dot, psi, "
                  f"psi_dot]",
                  "  the plant state at the start (rad, rad/s; at rest: the first encoder "
                  "angles and zero rates).",
                  "  It sets the initial estimates from p and the states that start at the "
                  "plant's."]
    else:
        lines += ["  Nothing: the law has no controller state (NZ = 0; pass NULL for z and "
                  "z_next)."]
    lines += [
        "",
        "Measurements on the rig",
        f"  Encoders: {lsb}.",
    ]
    if "rate" in kinds:
        lines += [
            "  Rates: the filtered derivative of the encoder angles q (the simulator's rig "
            "sensor),",
            f"    backward Euler of w_c s / (s + w_c), w_c = 2 pi {rig.rate_filter_hz:g} Hz = "
            f"{_g(wc)} rad/s, T = {up}_DT:",
            "    r[k] = (r[k-1] + w_c (q[k] - q[k-1])) / (1 + w_c T)",
            f"         = {_g(a_f)} r[k-1] + {_g(b_f)} (q[k] - q[k-1]),  r[-1] = 0, "
            f"q[-1] = q[0].",
        ]
    else:
        lines += ["  Rates: not used by this law (it measures the angles only)."]
    lines += [
        "",
        "Voltages on the rig (motors front F, back B, right R, left L)",
        "  The torques are allocated to voltages V = V_bias + M^+ tau (minimum norm; tau = M V",
        "  with tau_x = l Kf (V_F - V_B), tau_y = l Kf (V_R - V_L), tau_z = Kt (V_R + V_L - V_F "
        "- V_B)),",
        f"  [rig]: V_bias = {rig.v_bias:g} V, Kf = {rig.kf_n_per_v:g} N/V, Kt = "
        f"{rig.kt_nm_per_v:g} N m/V, l = {rig.arm_m:g} m:",
    ]
    if any(v != 1.0 for v in rv[6:9]):
        lines[-1] = lines[-1][:-1] + ","
        lines.append(f"  the identified unit's torque per volt ([rig] input_gain x [plant] inertia)"
                     f" = {' / '.join(_g(v) for v in rv[6:9])} x the datasheet's (pitch / roll "
                     f"/ yaw):")
    for i, v in enumerate(VOLTAGE_NAMES):
        terms = " ".join(f"{'+' if c >= 0 else '-'} {_g(abs(c))} {t}"
                         for c, t in zip(Mp[i], TORQUE_NAMES) if c != 0)
        lines.append(f"    {v} = {rig.v_bias:g} {terms}")
    lines += [
        f"  then each clipped to [v_min, v_max] = [{rig.v_min:g}, {rig.v_max:g}] V.",
        f"  {prefix}_allocate(u, {prefix}_rig_default, volts) computes exactly this.",
        "",
        "Per sample, every DT seconds, in this order",
        f"  1. read the encoders (angles in rad) and convert to our signs: angle = sign * "
        f"encoder angle,",
        f"     sign = [rig] angle_sign = [{', '.join(f'{v:+d}' for v in _angle_sign(params))}] "
        f"(pitch, roll, yaw; {prefix}_angle_sign);",
        "  2. compute the filtered rates (formula above)" + ("" if "rate" in kinds else
                                                             ": not needed here") + ";",
        f"  3. {prefix}_step(z, meas, ref, p, z_next, u, logs);",
        f"  4. write the voltages: {prefix}_allocate(u, rig, volts), then to the amplifier;",
        "  5. copy z_next to z (or pass z as z_next: the step reads z before writing).",
        "",
        "Example",
        "  #include <string.h>",
        f"  #include \"{prefix}.h\"",
    ]
    z_decl = (f"  double z[{up}_NZ], z_next[{up}_NZ];" if ctrl_nz else
              "  double *z = 0, *z_next = 0;")
    lines += [
        f"  double p[{up}_NP], meas[{up}_NMEAS], ref[{up}_NREF], u[{up}_NU], volts[{up}_NV];",
        z_decl,
        f"  memcpy(p, {prefix}_p_default, sizeof p);   /* edit entries here to retune */",
    ]
    if ctrl_nz:
        lines.append(f"  {prefix}_init(x0, p, z);                  /* x0: first angles, zero rates */")
    lines += [
        "  for (;;) {                                  /* every DT seconds */",
        "      read_encoders_and_rates(meas);          /* yours: steps 1-2 */",
        "      read_reference(ref);                    /* yours */",
        f"      {prefix}_step(z, meas, ref, p, z_next, u, NULL);",
        f"      {prefix}_allocate(u, {prefix}_rig_default, volts);",
        "      write_voltages(volts);                  /* yours */",
    ]
    if ctrl_nz:
        lines.append("      memcpy(z, z_next, sizeof z);")
    lines += ["  }", ""]
    return "\n".join(lines)


def write_c(directory, params: ParameterSet | None = None, *,
            variants=None) -> tuple[Path, ...]:
    """Write ``hover_<v>.c``, ``hover_<v>.h`` and ``README_<v>.txt`` per variant into ``directory``.

    Parameters
    ----------
    directory : str or os.PathLike
        Created (with its parents) when missing.
    params : ParameterSet, optional
        Default: the paper's set.
    variants : sequence of str, optional
        Default: every variant of :data:`design.registry.CONTROLLER_NAMES`.

    Returns
    -------
    tuple of pathlib.Path
        The files written, per variant in registry order.

    Raises
    ------
    OSError
        The folder cannot be created or written (naming the path).
    """
    folder = Path(directory).expanduser()
    names = CONTROLLER_NAMES if variants is None else tuple(variants)
    exports = [c_export(v, params) for v in names]
    folder.mkdir(parents=True, exist_ok=True)
    written = []
    for ex in exports:
        for fname, text in ex.files.items():
            path = folder / fname
            path.write_text(text, encoding="utf-8", newline="\n")
            written.append(path)
    return tuple(written)
