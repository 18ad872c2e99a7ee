"""Clocks the driver and emulator read time from (seconds, monotonic).

The real driver uses ``time.monotonic``; tests and lock-step co-simulation inject a
``ManualClock`` so watchdog rules are checked exactly, whatever the host's load.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable

Clock = Callable[[], float]
monotonic_clock: Clock = time.monotonic


class ManualClock:
    """A clock that only moves when told to (thread-safe)."""

    def __init__(self, start_s: float = 0.0):
        self._now_s = float(start_s)
        self._lock = threading.Lock()

    def __call__(self) -> float:
        with self._lock:
            return self._now_s

    def advance(self, dt_s: float) -> float:
        if not dt_s >= 0:
            raise ValueError(f"ManualClock.advance needs dt_s >= 0, got {dt_s!r}")
        with self._lock:
            self._now_s += dt_s
            return self._now_s
