""""Did you mean" for mistyped names, and the argument parser both commands use.

:func:`did_you_mean` gives the hint appended to an "unknown ..." message (the closest known
name by :func:`difflib.get_close_matches`); :class:`Parser` is an
:class:`argparse.ArgumentParser` whose errors are one line on stderr with that hint for an
invalid choice (``hover-sim run: error: argument --plant: invalid choice 'rigg' (did you mean 'rig'?;
choose from 'nonlinear', 'linear', 'rig')``) and exit status 2, without the usage block.
"""

from __future__ import annotations

import argparse
import difflib
import re

__all__ = ["Parser", "did_you_mean", "unknown_name"]

_INVALID = re.compile(r"argument (?P<arg>[^:]+): invalid choice: (?P<val>'.*?'|\S+) "
                      r"\(choose from (?P<choices>.*)\)$")


def did_you_mean(value: str, known) -> str:
    """``" (did you mean 'x'?)"`` for the closest of ``known`` to ``value``, else ``""``."""
    close = difflib.get_close_matches(str(value), [str(k) for k in known], n=1)
    return f" (did you mean {close[0]!r}?)" if close else ""


def unknown_name(what: str, value: str, known) -> str:
    """``"unknown <what> 'v' (did you mean 'x'?); known: a, b"``: the message body."""
    known = [str(k) for k in known]
    return f"unknown {what} {value!r}{did_you_mean(value, known)}; known: {', '.join(known)}"


def _choices(text: str) -> list[str]:
    return [c.strip().strip("'\"") for c in text.split(",") if c.strip()]


class Parser(argparse.ArgumentParser):
    """An argument parser whose errors are one line with a "did you mean" hint, exit 2."""

    def error(self, message: str):  # noqa: D102 - argparse's hook
        m = _INVALID.search(message)
        if m:
            val = m.group("val").strip("'\"")
            close = difflib.get_close_matches(val, _choices(m.group("choices")), n=1)
            hint = f"did you mean {close[0]!r}?; " if close else ""
            message = (f"argument {m.group('arg')}: invalid choice {val!r} "
                       f"({hint}choose from {m.group('choices')})")
        self.exit(2, f"{self.prog}: error: {' '.join(message.split())}\n")
