"""The command line's error path: one line ``stribeck: error: ...`` and exit status 2.

A user's mistake (a missing file, a column that is not there, ``--gain -1``)
is answered with one line that names the file, column or option, not a
traceback; ``--debug`` brings the traceback back. Numeric options are
checked as they are parsed, so a bad one fails before any file is read.
"""

from __future__ import annotations

import argparse
import math
import sys
from typing import Callable, NoReturn, Optional

__all__ = ["CliError", "ErrorExit", "Parser", "fail", "number", "integer", "one_line"]


class CliError(ValueError):
    """An anticipated error of the command line: its message is what the user sees."""


class ErrorExit(SystemExit):
    """``SystemExit(2)`` whose text is the line printed, so callers of ``main`` can read it back."""

    def __init__(self, line: str) -> None:
        super().__init__(2)
        self.line = line

    def __str__(self) -> str:
        return self.line


def one_line(message: object) -> str:
    """``message`` on one line: a parser's error may span several."""
    return " ".join(str(message).split())


def fail(message: object) -> NoReturn:
    """Print ``stribeck: error: message`` on stderr and exit with status 2."""
    line = f"stribeck: error: {one_line(message)}"
    print(line, file=sys.stderr)
    raise ErrorExit(line)


class Parser(argparse.ArgumentParser):
    """argparse with its usage errors on one line (the usage itself is in ``--help``)."""

    def error(self, message: str) -> NoReturn:
        fail(f"{message} (see {self.prog} --help)")


def number(option: str, *, low: float = 0.0, high: float = math.inf, low_open: bool = True,
           high_open: bool = False, unit: str = "") -> Callable[[str], float]:
    """An argparse ``type``: a finite float in the range, else an error naming ``option`` and the range."""
    left, right = "(" if low_open else "[", ")" if high_open or math.isinf(high) else "]"
    allowed = f"a finite number in {left}{low:g}, {high:g}{right}{' ' + unit if unit else ''}"

    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not a number: must be {allowed}") from None
        inside = (value > low if low_open else value >= low) and (value < high if high_open else value <= high)
        if not (math.isfinite(value) and inside):
            raise argparse.ArgumentTypeError(f"{text} is out of range: must be {allowed}")
        return value

    parse.__name__ = option  # argparse names the type in some messages
    return parse


def integer(option: str, *, low: int, high: Optional[int] = None) -> Callable[[str], int]:
    """An argparse ``type``: an integer >= ``low`` (and <= ``high``), else an error naming the range."""
    allowed = f"an integer >= {low}" + (f" and <= {high}" if high is not None else "")

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not an integer: must be {allowed}") from None
        if value < low or (high is not None and value > high):
            raise argparse.ArgumentTypeError(f"{text} is out of range: must be {allowed}")
        return value

    parse.__name__ = option
    return parse
