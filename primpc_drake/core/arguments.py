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
