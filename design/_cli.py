"""The command-line skeleton shared by ``hover-design`` and ``hover-sim``.

Parsing, dispatch and the mapping of exceptions to one-line messages and exit codes live here
once. Only the project's own errors for bad input exit :data:`EXIT_USAGE` (2):

* :class:`~design.parameters.ConfigError` (a parameter file or ``--set``): one line per
  problem;
* :class:`~derive._checks.DeriveError` (a value outside a derivation's domain, e.g. a
  specification from the parameter set);
* the exception types a program adds through ``handlers`` (``hover-sim``: the simulator's
  argument errors, a divergence);
* :class:`OSError` naming a file (an unreadable ``--config``, an unwritable ``--out``).

Anything else is a bug of the project, not bad usage: it prints one line saying so, with the
exception type, and exits :data:`EXIT_INTERNAL` (1); with the environment variable
``HOVER_DEBUG=1`` (:data:`DEBUG_ENV`) it is re-raised instead, for the traceback. A closed
pipe (``hover-sim list | head -1``) ends quietly.  Ctrl-C (SIGINT) and SIGTERM stop a command
with one line, ``<prog>: interrupted (SIGINT): <what was finished, where it is>``, and exit
130 / 143 (:func:`console_entry`; the notes come from :func:`note_interrupt`, e.g. an output
folder being staged), never a traceback.
"""

from __future__ import annotations

import argparse
import os
import sys
from typing import Callable, Mapping, Sequence

__all__ = ["EXIT_USAGE", "EXIT_INTERNAL", "EXIT_SIGINT", "EXIT_SIGTERM", "DEBUG_ENV", "Handler",
           "Terminated", "run_cli", "console_entry", "internal_error_line", "note_interrupt",
           "ignore_interrupts", "kill_pool", "raise_if_interrupted", "say_wrote"]

#: Exit code of bad usage or bad input (argparse, parameter files, user paths).
EXIT_USAGE = 2

#: Exit code of an internal error (an unexpected exception: a bug of the project).
EXIT_INTERNAL = 1

#: Exit codes of a command stopped by SIGINT (Ctrl-C) and SIGTERM (128 + the signal number).
EXIT_SIGINT, EXIT_SIGTERM = 130, 143

_INTERRUPT_LOG: list[str] = []


class Terminated(KeyboardInterrupt):
    """Raised in the main thread on SIGTERM (a ``KeyboardInterrupt``, so the same clean-ups
    run as for Ctrl-C)."""


def note_interrupt(text: str) -> None:
    """Add what an interrupted command finished (one clause) to its interrupt line."""
    _INTERRUPT_LOG.append(" ".join(str(text).split()))


def ignore_interrupts() -> None:
    """Worker-process initializer: leave SIGINT and SIGTERM to the parent, which kills its
    workers when it is interrupted (no worker tracebacks, no broken pool on Ctrl-C)."""
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_IGN)


def kill_pool(pool) -> None:
    """Stop a :class:`concurrent.futures.ProcessPoolExecutor` now: cancel what is queued and
    kill its worker processes (they ignore SIGINT/SIGTERM: :func:`ignore_interrupts`)."""
    procs = list((getattr(pool, "_processes", None) or {}).values())
    pool.shutdown(wait=False, cancel_futures=True)
    for proc in procs:
        try:
            proc.kill()
            proc.join(timeout=5)
        except (OSError, ValueError, AttributeError):  # pragma: no cover - already gone
            pass


_RECEIVED: list[int] = []


def _on_signal(signum, frame):  # pragma: no cover - exercised in a child process
    """Record the signal and raise; :func:`raise_if_interrupted` raises again at the next safe
    point if the first exception was swallowed (e.g. raised inside a finalizer)."""
    import signal

    _RECEIVED.append(signum)
    raise Terminated() if signum == signal.SIGTERM else KeyboardInterrupt()


def raise_if_interrupted() -> None:
    """Raise the interrupt again if a SIGINT/SIGTERM was received (call at safe points: between
    scenarios, before an output folder is committed)."""
    import signal

    if _RECEIVED:
        raise Terminated() if _RECEIVED[-1] == signal.SIGTERM else KeyboardInterrupt()

#: Environment variable: set to anything but "" or "0" to get the traceback of an internal
#: error instead of the one-line message.
DEBUG_ENV = "HOVER_DEBUG"

#: An extra handler: function(exc) returning (message lines, exit code), or None when the
#: exception is not its kind (so a handler can import its exception type lazily).
Handler = Callable[[BaseException], "tuple[Sequence[str], int] | None"]


def _debug() -> bool:
    return os.environ.get(DEBUG_ENV, "").strip() not in ("", "0")


def _one_line(text: str) -> str:
    return " ".join(str(text).split())


def _type_name(exc: BaseException) -> str:
    cls = type(exc)
    module = cls.__module__
    if module in ("builtins", "__main__"):
        return cls.__qualname__
    return f"{module}.{cls.__qualname__}"


def internal_error_line(exc: BaseException) -> str:
    """The one-line message of an unexpected exception (without the program prefix).

    Parameters
    ----------
    exc : BaseException

    Returns
    -------
    str
        ``"internal error (TYPE: message); ..."`` naming :data:`DEBUG_ENV`.
    """
    message = _one_line(exc)
    what = f"{_type_name(exc)}: {message}" if message else _type_name(exc)
    return (f"internal error ({what}); this is a bug, not bad usage: please report it "
            f"(set {DEBUG_ENV}=1 for a traceback)")


def _derive_error(exc: BaseException) -> bool:
    # derive is imported only by the commands that derive something: when it was never
    # loaded, the exception cannot be one of its errors (and hover-sim stays SymPy-free).
    checks = sys.modules.get("derive._checks")
    return checks is not None and isinstance(exc, checks.DeriveError)


def _os_error_line(exc: OSError) -> str | None:
    """``"PATH: reason"`` for an OSError naming a file, else None."""
    filename = getattr(exc, "filename", None)
    if filename is None:
        return None
    reason = exc.strerror or _one_line(exc)
    other = getattr(exc, "filename2", None)
    where = f"{os.fsdecode(filename)} -> {os.fsdecode(other)}" if other else os.fsdecode(filename)
    return f"{where}: {reason}"


def run_cli(prog: str, parser: argparse.ArgumentParser, commands: Mapping[str, Callable],
            argv: Sequence[str] | None, *,
            handlers: Sequence[Handler] = ()) -> int:
    """Parse ``argv``, run ``commands[args.command](args)`` and return its exit code.

    Parameters
    ----------
    prog : str
        Program name used as the prefix of every error line (``"hover-sim: ..."``).
    parser : argparse.ArgumentParser
        Parser with a ``command`` sub-command destination.
    commands : mapping
        Sub-command name -> handler taking the parsed arguments and returning an exit code.
    argv : sequence of str or None
        Arguments (default ``sys.argv[1:]``).
    handlers : sequence of callables, optional
        Each takes the exception and returns ``(lines, exit_code)`` or ``None`` (not its
        kind); tried in order after :class:`~design.parameters.ConfigError` and before the
        other project errors. A handler names the program's own error types; nothing else
        is mapped to bad usage.

    Returns
    -------
    int
        0 on success, the command's own code, :data:`EXIT_USAGE` (2) for bad usage or input,
        the code a handler returns, or :data:`EXIT_INTERNAL` (1) for an internal error.

    Raises
    ------
    BrokenPipeError
        Re-raised (the output's reader went away; :func:`console_entry` ends quietly).
    Exception
        An internal error, re-raised when :data:`DEBUG_ENV` is set.
    """
    from design.parameters import ConfigError

    try:
        args = parser.parse_args(list(sys.argv[1:] if argv is None else argv))
    except SystemExit as exc:  # argparse: --help (0) or usage error (2)
        return int(exc.code or 0)

    def say(lines, code):
        for line in lines:
            print(f"{prog}: {line}", file=sys.stderr)
        return code

    try:
        return commands[args.command](args)
    except ConfigError as exc:
        return say(exc.problems, EXIT_USAGE)
    except BrokenPipeError:
        raise
    except Exception as exc:
        for handle in handlers:
            handled = handle(exc)
            if handled is not None:
                return say(*handled)
        if _derive_error(exc):
            return say([_one_line(exc)], EXIT_USAGE)
        if isinstance(exc, OSError):
            line = _os_error_line(exc)
            if line is not None:
                return say([line], EXIT_USAGE)
        if _debug():
            raise
        return say([internal_error_line(exc)], EXIT_INTERNAL)


def _silence_stdout() -> None:
    """Point stdout at the null device so that the interpreter's final flush stays quiet."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        os.close(devnull)
    except (OSError, ValueError, AttributeError):  # pragma: no cover - no real stdout
        pass


def console_entry(main: Callable[[], int], *, prog: str | None = None) -> None:
    """Console-script wrapper: exit with ``main()``'s code; quiet on a closed pipe.

    SIGTERM is turned into :class:`Terminated` (a ``KeyboardInterrupt``) so that the clean-ups
    of an interrupted command run; either interrupt prints one line (``<prog>: interrupted
    (SIGINT): ...`` with the notes of :func:`note_interrupt`) and exits :data:`EXIT_SIGINT`
    (130) or :data:`EXIT_SIGTERM` (143).

    Parameters
    ----------
    main : callable
        Returns the exit code.
    prog : str, keyword-only, optional
        Program name of the interrupt line (default: the script's name).
    """
    import signal

    prog = prog or os.path.basename(sys.argv[0] or "hover")
    try:
        signal.signal(signal.SIGTERM, _on_signal)
        signal.signal(signal.SIGINT, _on_signal)
    except ValueError:  # pragma: no cover - not the main thread
        pass
    try:
        code = main()
        raise_if_interrupted()      # an interrupt swallowed on the way (see _on_signal)
        sys.stdout.flush()
    except BrokenPipeError:  # e.g. `hover-design derive | head`
        _silence_stdout()
        code = 0
    except KeyboardInterrupt as exc:
        term = isinstance(exc, Terminated)
        signal.signal(signal.SIGINT, signal.SIG_IGN)    # a second Ctrl-C: no traceback
        signal.signal(signal.SIGTERM, signal.SIG_IGN)
        notes = "; ".join(_INTERRUPT_LOG) or "nothing was written"
        try:
            print(f"{prog}: interrupted ({'SIGTERM' if term else 'SIGINT'}): {notes}",
                  file=sys.stderr, flush=True)
        except (OSError, ValueError):  # pragma: no cover - stderr gone
            pass
        code = EXIT_SIGTERM if term else EXIT_SIGINT
    sys.exit(code)


def say_wrote(*paths, json_stdout: bool = False) -> None:
    """Name every file a command wrote: ``wrote PATH`` on stdout, or on stderr when stdout
    carries JSON (``--format json``), so that the JSON stays parseable.

    Parameters
    ----------
    *paths : str or os.PathLike or None
        The files written (None entries, options not given, are skipped).
    json_stdout : bool
        Whether stdout carries a JSON document.
    """
    stream = sys.stderr if json_stdout else sys.stdout
    for path in paths:
        if path is not None and str(path):
            print(f"wrote {path}", file=stream, flush=True)
