"""Text, JSON and LaTeX forms of the numeric designs (``hover-design gains``; SymPy-free).

JSON contract, ``schema_version`` 2::

    {"schema_version": 2, "source": "<parameter set>",
     "designs": {"<variant>": {"<axis>": {"<field>": value, ...}}}}

plus, for variants whose design module has ``matrices(design)`` (the LQR), ``"matrices":
{"<variant>": {"K": [[...]], ...}}`` (the LQR's 4 x 6 voltage gain, rows F, B, R, L, columns in
Quanser's state order), where every field of the per-axis design dataclass
(:mod:`design.designs`) appears: numbers,
lists for vectors, nested lists for matrices, strings for structural choices; the
disturbance-rejection design nests its full-state ``base``.  (Version 1, the symbolic tables
with polynomials, is ``hover-design gains --tables``.)
"""

from __future__ import annotations

import json

from design.designs._base import AxisDesign, Design
from design.schema import AXES

__all__ = ["DESIGN_SCHEMA_VERSION", "designs_to_dict", "render_designs"]

#: Version of the JSON form of the numeric designs.
DESIGN_SCHEMA_VERSION = 2


def _select(designs: dict, variant, axis):
    if variant is not None and variant not in designs:
        raise ValueError(f"variant: must be one of {', '.join(designs)}, got {variant!r}")
    if axis is not None and axis not in AXES:
        raise ValueError(f"axis: must be one of {', '.join(AXES)}, got {axis!r}")
    return ([variant] if variant else list(designs)), ([axis] if axis else list(AXES))


def designs_to_dict(designs: dict[str, Design], *, variant: str | None = None,
                    axis: str | None = None) -> dict:
    """The JSON document (``schema_version`` 2) of ``{variant: Design}``."""
    variants, axes = _select(designs, variant, axis)
    source = next(iter(designs.values())).source if designs else ""
    doc = {"schema_version": DESIGN_SCHEMA_VERSION, "source": source,
           "designs": {v: {a: designs[v][a].to_dict() for a in axes} for v in variants}}
    mats = {v: m for v in variants if (m := _matrices(designs[v])) is not None}
    if mats:
        doc["matrices"] = mats
    return doc


def _matrices(d: Design):
    """The variant's whole-controller matrices (``matrices(design)`` of its design module, e.g.
    the LQR's 4 x 6 voltage gain ``K``), or None."""
    from design.registry import CONTROLLER_NAMES, design_module

    if d.controller not in CONTROLLER_NAMES:
        return None
    fn = getattr(design_module(d.controller), "matrices", None)
    return None if fn is None else fn(d)


def _g(x) -> str:
    if isinstance(x, float):
        return f"{x:.5g}"
    return str(x)


def _text(value) -> str:
    if isinstance(value, tuple):
        if value and isinstance(value[0], tuple):
            return "[" + "; ".join(", ".join(_g(v) for v in row) for row in value) + "]"
        return "[" + ", ".join(_g(v) for v in value) + "]"
    return _g(value)


def _rows(d: AxisDesign, prefix: str = "") -> list[tuple[str, str]]:
    out = []
    for key, value in d.to_dict().items():
        if key == "axis":
            continue
        v = getattr(d, key)
        if isinstance(v, AxisDesign):
            out += _rows(v, prefix=f"{prefix}{key}.")
        else:
            out.append((prefix + key, _text(v)))
    return out


def render_designs(designs: dict[str, Design], *, variant: str | None = None,
                   axis: str | None = None, fmt: str = "table") -> str:
    """Numeric designs as a text table (fields x axes), JSON or a LaTeX tabular.

    Parameters
    ----------
    designs : dict of str -> Design
    variant, axis : str, optional
        Restrict to one controller / axis.
    fmt : {'table', 'json', 'latex'}

    Raises
    ------
    ValueError
        Unknown variant, axis or format.
    """
    if fmt not in ("table", "json", "latex"):
        raise ValueError(f"fmt: must be 'table', 'json' or 'latex', got {fmt!r}")
    if fmt == "json":
        return json.dumps(designs_to_dict(designs, variant=variant, axis=axis), indent=2)
    variants, axes = _select(designs, variant, axis)
    blocks = []
    for v in variants:
        cols = {a: dict(_rows(designs[v][a])) for a in axes}
        keys = list(cols[axes[0]])
        if fmt == "latex":
            head = " & ".join(["quantity"] + axes)
            def esc(text):
                return text.replace("_", "\\_")

            body = " \\\\\n".join(
                " & ".join(["\\texttt{" + esc(k) + "}"] + [esc(cols[a][k]) for a in axes])
                for k in keys)
            blocks.append(f"% {v}\n\\begin{{tabular}}{{l{'l' * len(axes)}}}\n{head} \\\\\n"
                          f"\\hline\n{body}\n\\end{{tabular}}")
            continue
        width = [max(len("quantity"), *(len(k) for k in keys))]
        width += [max(len(a), *(len(cols[a][k]) for k in keys)) for a in axes]
        line = "  ".join(f"{{:<{w}}}" for w in width)
        rows = [line.format("quantity", *axes).rstrip(),
                line.format(*("-" * w for w in width)).rstrip()]
        rows += [line.format(k, *(cols[a][k] for a in axes)).rstrip() for k in keys]
        mats = _matrices(designs[v])
        for key, value in (mats or {}).items():
            if isinstance(value, list) and value and isinstance(value[0], list):
                rows.append(f"{key} ({mats.get('input_order') and 'rows ' + ', '.join(mats['input_order'])}; "
                            f"columns {', '.join(mats.get('state_order', []))}):")
                rows += ["  " + "  ".join(f"{x:10.4f}" for x in row) for row in value]
            elif key == "law":
                rows.append(f"law: {value}")
        blocks.append(f"{v}\n" + "\n".join(rows))
    return "\n\n".join(blocks)
