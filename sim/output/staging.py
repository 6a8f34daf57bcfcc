"""Output folders that are complete or untouched: check first, stage, then move into place.

Every command that writes a folder (``hover-sim paper``, ``run``, ``montecarlo``,
``hover-design tune --out``...) checks the path before any long computation
(:func:`check_out_dir`: nothing is created), writes everything into a staging folder beside
the target (``.<name>.partial-XXXX``) and, only when all of it is written, moves each entry
into the target (:func:`staged_output`), replacing the entries of the same name that an
earlier run left (entries it does not write are left alone).  A failure or an interrupt
(Ctrl-C, SIGTERM) removes the staging folder and every folder the command created, so the
target is either the last complete output or the new complete one, never a mix, never empty.
The interrupt line of :func:`design._cli.console_entry` says what was finished and where.
"""

from __future__ import annotations

import contextlib
import os
import shutil
import tempfile
from pathlib import Path

from design._cli import note_interrupt, raise_if_interrupted

__all__ = ["check_out_dir", "staged_output"]


def _nearest_existing(path: Path) -> Path:
    anc = path.absolute()
    while not anc.exists() and anc != anc.parent:
        anc = anc.parent
    return anc


def check_out_dir(path) -> Path:
    """Check that ``path`` can hold a command's output, creating nothing.

    Parameters
    ----------
    path : str or os.PathLike
        The output folder (it may not exist yet; its parents are created on commit).

    Returns
    -------
    Path
        ``path``.

    Raises
    ------
    design.parameters.ConfigError
        One line naming the path: it is a file, an ancestor is a file, or the folder (or its
        nearest existing ancestor) is not writable.
    """
    from design.parameters import ConfigError

    out = Path(path)
    if out.exists() and not out.is_dir():
        raise ConfigError([f"--out: {out}: exists and is not a directory"])
    anc = _nearest_existing(out)
    if not anc.is_dir():
        raise ConfigError([f"--out: {out}: cannot be created ({anc} is not a directory)"])
    if not os.access(anc, os.W_OK | os.X_OK):
        raise ConfigError([f"--out: {out}: {anc} is not writable"])
    try:  # os.access is not the whole truth (root, read-only mounts, ACLs)
        probe = Path(tempfile.mkdtemp(prefix=".hover-write-check-", dir=anc))
        probe.rmdir()
    except OSError as exc:
        raise ConfigError([f"--out: {out}: {anc} is not writable "
                           f"({exc.strerror or exc})"]) from None
    return out


def _make_parents(folder: Path) -> list[Path]:
    """Create ``folder``'s missing ancestors; returns them, deepest first."""
    made = []
    p = folder.absolute()
    while not p.exists():
        made.append(p)
        p = p.parent
    for d in reversed(made):
        d.mkdir()
    return made


@contextlib.contextmanager
def staged_output(final, *, what: str = "output", stale=()):
    """Stage a folder's new content beside it and move it into place when complete.

    Parameters
    ----------
    final : str or os.PathLike
        The target folder.
    what : str, keyword-only
        What is being written, for the interrupt line (e.g. ``"the paper run"``).
    stale : sequence of str, keyword-only
        Glob patterns (relative to ``final``) of what an earlier run of the same command
        wrote: the matches that this run does not write are removed on commit (so a folder
        never mixes two runs' results; other entries are left alone).

    Yields
    ------
    Path
        The staging folder to write into (same file system as ``final``).

    Notes
    -----
    On success each entry of the staging folder replaces the entry of the same name in
    ``final`` (created if needed); on any exception, ``KeyboardInterrupt`` and SIGTERM
    included, the staging folder and the folders this call created are removed and
    ``final`` is as it was.
    """
    final = Path(final)
    real = final.absolute()
    made = _make_parents(real.parent)
    stage = Path(tempfile.mkdtemp(prefix=f".{real.name or 'out'}.partial-", dir=real.parent))
    try:
        yield stage
        raise_if_interrupted()          # never commit a run that was interrupted
    except BaseException as exc:
        done = sorted(p.name for p in stage.iterdir()) if stage.is_dir() else []
        shutil.rmtree(stage, ignore_errors=True)
        for d in made:
            with contextlib.suppress(OSError):
                d.rmdir()
        if isinstance(exc, KeyboardInterrupt):
            state = "left as it was" if real.exists() else "not created"
            note_interrupt(f"{what} stopped with {len(done)} finished "
                           f"entr{'y' if len(done) == 1 else 'ies'} (removed); {final} "
                           f"{state}")
        raise
    stage.mkdir(exist_ok=True)      # a writer may have removed it (left empty)
    new = {p.name for p in stage.iterdir()}
    if not new and not real.exists():   # nothing written: create no empty folder
        shutil.rmtree(stage, ignore_errors=True)
        for d in made:
            with contextlib.suppress(OSError):
                d.rmdir()
        return
    trash = Path(tempfile.mkdtemp(prefix=f".{real.name or 'out'}.old-", dir=real.parent))
    try:
        real.mkdir(exist_ok=True)
        for pat in stale:
            for old in real.glob(pat):
                if old.name not in new and old.parent == real:
                    old.rename(trash / old.name)
        for entry in sorted(stage.iterdir()):
            target = real / entry.name
            if target.is_dir() and not target.is_symlink():
                target.rename(trash / entry.name)
            elif target.exists() or target.is_symlink():
                target.rename(trash / entry.name)
            entry.rename(target)
    finally:
        shutil.rmtree(trash, ignore_errors=True)
        shutil.rmtree(stage, ignore_errors=True)
