"""The ``primpc`` command line: one module per command group, wired in ``main``. Nothing
outside this package imports it."""

from primpc_drake.cli.main import main

__all__ = ["main"]
