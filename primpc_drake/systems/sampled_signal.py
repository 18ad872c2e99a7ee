"""Timestamped sensor samples kept in a Drake discrete-state vector.

A sensor (encoders, mocap) takes a sample at each tick of its own clock; the sample
becomes readable ``latency`` seconds later. The plant records samples before they are
due, so the buffer is a small ring of rows ``[capture_time_s, visible_time_s, values...]``
preceded by one header entry (the next row to overwrite). Reading at time ``t`` returns
the row with the newest capture time among those visible at ``t``; before any sample is
visible the capture time reads NaN ("no sample yet").

Why a ring of fixed size in the discrete state rather than a Python deque: the state is
then part of the Context (copyable, deterministic), and writing a row costs one slice
assignment. The capacity (see :func:`ring_capacity`) covers every sample that can still
be pending or be the newest visible one, so overwriting the oldest row never loses a
sample a reader could still get.
"""

from __future__ import annotations

import math

import numpy as np

_NAN = float("nan")


def ring_capacity(latency_s: float, period_s: float, lookahead_s: float) -> int:
    """Rows needed when samples are written up to ``lookahead_s`` before capture and
    read ``latency_s`` after it, one every ``period_s``: all of them plus the visible one."""
    return int(math.ceil((latency_s + lookahead_s) / period_s)) + 2


class SampleRing:
    """Layout of one ring buffer of ``capacity`` rows of ``width`` values."""

    def __init__(self, width: int, capacity: int) -> None:
        self.width = int(width)
        self.capacity = int(capacity)
        self.row = 2 + self.width
        self.size = 1 + self.capacity * self.row

    def empty(self) -> np.ndarray:
        buffer = np.full(self.size, _NAN)
        buffer[0] = 0.0
        return buffer

    def push(self, buffer: np.ndarray, capture_time_s: float, visible_time_s: float, values: np.ndarray) -> None:
        """Write one sample over the oldest row (in place)."""
        slot = int(buffer[0])
        start = 1 + slot * self.row
        buffer[start] = capture_time_s
        buffer[start + 1] = visible_time_s
        buffer[start + 2 : start + self.row] = values
        slot += 1
        buffer[0] = 0.0 if slot == self.capacity else slot

    def read(self, buffer: np.ndarray, time_s: float, out: np.ndarray) -> None:
        """``out[0]`` = capture time (NaN if none), ``out[1:]`` = values of the newest
        sample visible at ``time_s``."""
        # Scalar loop over a handful of rows: cheaper than vectorised numpy at this size.
        # Rows are written in capture order, so walk back from the newest.
        row, capacity = self.row, self.capacity
        limit = time_s + 1e-9
        slot = int(buffer[0])
        for i in range(1, capacity + 1):
            base = 1 + ((slot - i) % capacity) * row
            if buffer[base + 1] <= limit:  # NaN (never written) compares False
                out[0] = buffer[base]
                out[1:] = buffer[base + 2 : base + row]
                return
        out[0] = _NAN
        out[1:] = 0.0
