"""The command-line skeleton shared by ``hover-design`` and ``hover-sim``.

Parsing, dispatch and the mapping of user errors to one-line messages and exit codes live
here once: a :class:`~design.parameters.ConfigError` prints one line per problem, other
``ValueError``/``TypeError`` one line; both exit 2. Never a traceback for a user error.
"""

from __future__ import annotations

import argparse
import sys
from typing import Callable, Mapping, Sequence

__all__ = ["EXIT_USAGE", "run_cli", "console_entry"]

EXIT_USAGE = 2

#: An extra handler: function(exc) returning (message lines, exit code), or None when the
#: exception is not its kind (so a handler can import its exception type lazily).
Handler = Callable[[BaseException], "tuple[Sequence[str], int] | None"]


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
        kind); tried in order before the generic ``ValueError``/``TypeError`` handling.

    Returns
    -------
    int
        0 on success, the command's own code, 2 for bad usage or configuration, or the code a
        handler returns.
    """
    from design.parameters import ConfigError

    try:
        args = parser.parse_args(list(sys.argv[1:] if argv is None else argv))
    except SystemExit as exc:  # argparse: --help (0) or usage error (2)
        return int(exc.code or 0)
    try:
        return commands[args.command](args)
    except ConfigError as exc:
        for line in exc.problems:
            print(f"{prog}: {line}", file=sys.stderr)
        return EXIT_USAGE
    except Exception as exc:
        for handle in handlers:
            handled = handle(exc)
            if handled is not None:
                lines, code = handled
                for line in lines:
                    print(f"{prog}: {line}", file=sys.stderr)
                return code
        if isinstance(exc, (ValueError, TypeError)):
            print(f"{prog}: {exc}", file=sys.stderr)
            return EXIT_USAGE
        raise


def console_entry(main: Callable[[], int]) -> None:
    """Console-script wrapper: exit with ``main()``'s code; quiet on a closed pipe or Ctrl-C."""
    try:
        code = main()
    except BrokenPipeError:  # e.g. `hover-design derive | head`
        code = 0
    except KeyboardInterrupt:
        code = 130
    sys.exit(code)
