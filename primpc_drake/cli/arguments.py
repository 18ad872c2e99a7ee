"""The argument parser of every ``primpc`` command: a usage error is one line.

argparse's own ``error`` prints the whole usage block before the message; a user who
mistyped one option then reads ten lines to find it. Here the line names the command,
the argument and how to see the usage.
"""

from __future__ import annotations

import argparse
import sys


class OneLineArgumentParser(argparse.ArgumentParser):
    """``argparse.ArgumentParser`` whose errors are ``PROG: error: MESSAGE (see PROG --help)``.
    Sub-command parsers made by ``add_subparsers().add_parser`` are of the same class."""

    def error(self, message: str):  # noqa: D102 -- argparse's hook
        text = " ".join(message.split())
        self.exit(2, f"{self.prog}: error: {text} (see {self.prog} --help)\n")

    def exit(self, status: int = 0, message: str | None = None):  # noqa: D102
        if message:
            sys.stderr.write(message)
        raise SystemExit(status)


def bounded_int(low: int, high: int):
    """An argparse ``type``: an integer in [low, high], else a one-line usage error."""

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None
        if not low <= value <= high:
            raise argparse.ArgumentTypeError(f"{value} is not in [{low}, {high}]")
        return value

    parse.__name__ = "integer"
    return parse


def bounded_float(low: float, high: float):
    """An argparse ``type``: a finite number in [low, high], else a one-line usage error."""

    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
        if not low <= value <= high:  # NaN fails too
            raise argparse.ArgumentTypeError(f"{text} is not in [{low:g}, {high:g}]")
        return value

    parse.__name__ = "number"
    return parse
