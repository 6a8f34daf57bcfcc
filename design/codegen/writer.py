"""Writing and checking the generated directory: atomic writes, staleness with reasons.

Staleness is decided from the headers first (missing, no header, body checksum wrong, inputs
fingerprint different), which needs no derivation; only when every header still matches is
the file regenerated and compared as text (this catches a generator change made without
bumping :data:`~design.codegen.base.GENERATOR_VERSION`).
"""

from __future__ import annotations

import functools
import hashlib
import os
import tempfile
from dataclasses import dataclass
from pathlib import Path

from design import registry
from design.codegen.base import _BODY_PREFIX, _INPUTS_PREFIX, GENERATED_DIR, HEADER_LINE
from design.codegen.fingerprint import _INIT, input_fingerprint
from design.codegen.render import render_init, render_module
from design.codegen.table import module_specs

__all__ = ["StaleFile", "generated_file_names", "generated_sources", "write_generated",
           "stale_files", "check_generated"]


def _render_all() -> tuple:
    return _render_all_for(registry.generation())


@functools.lru_cache(maxsize=1)
def _render_all_for(generation: int) -> tuple:
    specs = module_specs()
    files = [("__init__.py", render_init([specs[name]() for name in specs]))]
    for name, builder in specs.items():
        files.append((f"{name}.py", render_module(builder())))
    return tuple(files)


def generated_sources() -> dict[str, str]:
    """File name -> source for every file of ``generated/`` (including ``__init__.py``).

    Rendered once per process (the derivations do not change while it runs).

    Returns
    -------
    dict of str to str
        ``"__init__.py"`` first, then one ``"<module>.py"`` per :data:`MODULES` entry.
    """
    return dict(_render_all())


def _target(out) -> Path:
    return GENERATED_DIR if out is None else Path(out)


def _atomic_write(path: Path, text: str) -> None:
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(text.encode("utf-8"))
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def _is_generated_file(path: Path) -> bool:
    try:
        with open(path, encoding="utf-8") as fh:
            return fh.readline().rstrip("\n") == HEADER_LINE
    except (OSError, UnicodeDecodeError):
        return False


def generated_file_names() -> list[str]:
    """The file names :func:`write_generated` writes, known without deriving anything.

    Returns
    -------
    list of str
        ``"__init__.py"`` first, then ``"<module>.py"`` per :data:`MODULE_SPECS` entry.
    """
    return ["__init__.py"] + [f"{name}.py" for name in module_specs()]


def write_generated(*, out=None) -> list[Path]:
    """Write every generated file into ``out`` (default: the project's ``generated/``).

    Each file is written atomically (temporary file + rename). Extra ``.py`` files in ``out``
    that carry the generated header (modules no longer emitted) are removed.

    Parameters
    ----------
    out : str or Path, optional
        Target directory (created if missing); default the ``generated`` package.

    Returns
    -------
    list of Path
        The files written, in a fixed order.
    """
    target = _target(out)
    sources = generated_sources()  # derive everything before touching the disk
    target.mkdir(parents=True, exist_ok=True)
    written = []
    for filename, text in sources.items():
        path = target / filename
        _atomic_write(path, text)
        written.append(path)
    for path in sorted(target.glob("*.py")):
        if path.name not in sources and _is_generated_file(path):
            path.unlink()
    return written


@dataclass(frozen=True)
class StaleFile:
    """A file of the generated directory that is not what the generator would write.

    Attributes
    ----------
    name : str
        File name, e.g. ``"istr.py"``.
    reason : str
        Starts with one of ``"missing"``, ``"no generated header"``, ``"edited by hand"``,
        ``"inputs changed"``, ``"differs from the generator's output"``, ``"extra file"``.
    """

    name: str
    reason: str


def _split_header(text: str):
    """(inputs digest, body digest, body) of a generated file's text; digests None if absent."""
    lines = text.split("\n")
    k = 0
    while k < len(lines) and lines[k].startswith("#"):
        k += 1
    header, body = lines[:k], "\n".join(lines[k:])
    inputs = next((ln[len(_INPUTS_PREFIX):] for ln in header if ln.startswith(_INPUTS_PREFIX)),
                  None)
    digest = next((ln[len(_BODY_PREFIX):] for ln in header if ln.startswith(_BODY_PREFIX)), None)
    return inputs, digest, body


def _cheap_reason(filename: str, raw: bytes) -> str | None:
    """Why ``raw`` is stale as far as the header tells, or None when it looks current."""
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError:
        return "edited by hand (not UTF-8)"
    if not text.startswith(HEADER_LINE + "\n"):
        return "no generated header"
    inputs, digest, body = _split_header(text)
    if inputs is None or digest is None:
        return "no generated header (no inputs-sha256/body-sha256 lines: older generator)"
    if hashlib.sha256(body.encode("utf-8")).hexdigest() != digest:
        return "edited by hand (body-sha256 differs from the body)"
    name = filename[:-3]
    if inputs != input_fingerprint(_INIT if name == _INIT else name).sha256:
        return ("inputs changed (derive sources, module spec, generator or SymPy version; "
                "inputs-sha256 differs)")
    return None


def stale_files(*, out=None, compare: str = "auto") -> list[StaleFile]:
    """Stale files of ``out`` with the reason, found from the headers when possible.

    Each expected file is checked first by its header alone: missing, no header, body checksum
    wrong (edited by hand) or inputs fingerprint different from :func:`input_fingerprint`
    (stale: inputs changed) -- none of which needs a derivation. Files that pass are then
    regenerated and compared as text, depending on ``compare``.

    Parameters
    ----------
    out : str or Path, optional
        Directory to check; default the ``generated`` package.
    compare : {"auto", "always", "never"}, optional
        When to regenerate and compare the text of files whose header looks current: "auto"
        (default) only when the headers found nothing stale, "always" in every case, "never"
        not at all.

    Returns
    -------
    list of StaleFile
        Sorted by name; empty when up to date. Extra ``.py`` files in ``out`` are listed too.

    Raises
    ------
    ValueError
        ``compare`` is not one of the three modes.
    """
    if compare not in ("auto", "always", "never"):
        raise ValueError(f"compare: must be 'auto', 'always' or 'never', got {compare!r}")
    target = _target(out)
    names = generated_file_names()
    stale, current = [], {}
    for filename in names:
        try:
            raw = (target / filename).read_bytes()
        except FileNotFoundError:
            stale.append(StaleFile(filename, "missing"))
            continue
        except OSError as exc:
            stale.append(StaleFile(filename, f"missing (cannot read: {exc.strerror or exc})"))
            continue
        reason = _cheap_reason(filename, raw)
        if reason is None:
            current[filename] = raw
        else:
            stale.append(StaleFile(filename, reason))
    if target.is_dir():
        for path in sorted(target.glob("*.py")):
            if path.name not in names:
                stale.append(StaleFile(path.name, "extra file (not written by the generator)"))
    if current and (compare == "always" or (compare == "auto" and not stale)):
        sources = generated_sources()
        for filename, raw in current.items():
            if raw != sources[filename].encode("utf-8"):
                stale.append(StaleFile(
                    filename, "differs from the generator's output (a generator change without "
                              "a GENERATOR_VERSION bump?)"))
    return sorted(stale, key=lambda f: f.name)


def check_generated(*, out=None) -> list[str]:
    """Names of the files of ``out`` that differ from what :func:`write_generated` would write.

    A file is reported when it is missing, when its header shows it stale (see
    :func:`stale_files`), when its bytes differ (stale or hand-edited), or when it is an extra
    ``.py`` file in ``out``. Always compares the text of every file. An empty list means up
    to date.

    Parameters
    ----------
    out : str or Path, optional
        Directory to compare; default the ``generated`` package.

    Returns
    -------
    list of str
        File names, sorted.
    """
    return [f.name for f in stale_files(out=out, compare="always")]
