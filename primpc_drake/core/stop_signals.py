"""How a run is stopped: SIGINT and SIGTERM both mean "stop and write what you have".

A job a script starts in the background inherits SIGINT ignored, and a supervisor (a
shell's ``kill``, systemd, a cluster) stops a job with SIGTERM; both must end a run the way
Ctrl-C does, with its folder saying ``interrupted``. While that record is being written, a
second stop must not cut it in half: it is noted and the writing finishes.
Signals reach Python only in the main thread, so elsewhere these do nothing.
"""

from __future__ import annotations

import contextlib
import signal
import threading
from collections.abc import Iterator

STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)
received: list[int] = []  # the stop signals received since the last stop_signals_interrupt()


def _in_main_thread() -> bool:
    return threading.current_thread() is threading.main_thread()


def _raise_interrupt(signum, frame) -> None:
    received.append(signum)
    raise KeyboardInterrupt


def _note(signum, frame) -> None:
    received.append(signum)


@contextlib.contextmanager
def _handlers(handler) -> Iterator[None]:
    if not _in_main_thread():
        yield
        return
    previous = {sig: signal.getsignal(sig) for sig in STOP_SIGNALS}
    for sig in STOP_SIGNALS:
        signal.signal(sig, handler)
    try:
        yield
    finally:
        for sig, old in previous.items():
            signal.signal(sig, old if old is not None else signal.SIG_DFL)


@contextlib.contextmanager
def stop_signals_interrupt() -> Iterator[None]:
    """SIGINT and SIGTERM raise ``KeyboardInterrupt`` in the block, however the process was
    started; the previous handlers come back after it (``primpc`` also runs in-process,
    from tests and notebooks). ``received`` lists the signals that came."""
    received.clear()
    with _handlers(_raise_interrupt):
        yield


@contextlib.contextmanager
def stop_signals_deferred() -> Iterator[None]:
    """SIGINT and SIGTERM are noted in ``received``, not raised, in the block: for writing
    the record of a run that is ending anyway."""
    with _handlers(_note):
        yield
