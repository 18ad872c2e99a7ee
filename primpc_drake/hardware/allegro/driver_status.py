"""Status, statistics and the fault exception the driver reports to its user (the diagram)."""

from __future__ import annotations

import collections
import dataclasses
import enum
from collections.abc import Mapping

import numpy as np


class DriverState(enum.Enum):
    STOPPED = "stopped"  # not started, or stopped
    OK = "ok"  # tracking fresh targets
    HOLDING = "holding"  # holding the measured position (no target yet, or targets stale)
    FAULTED = "faulted"  # latched: zero torque and SYSTEM_OFF were sent; restart to clear


@dataclasses.dataclass(frozen=True)
class DriverStatus:
    state: DriverState
    message: str = ""
    since_s: float = 0.0  # driver-clock time the state was entered

    @property
    def ok(self) -> bool:
        return self.state is DriverState.OK

    @property
    def faulted(self) -> bool:
        return self.state is DriverState.FAULTED


class AllegroHandFault(RuntimeError):
    """Raised by ``AllegroHandDriver.check()`` once the driver has faulted."""


def percentile_summary(values) -> dict:
    """``{"p50", "p99", "max", "samples"}`` of the finite ``values`` (None each when there
    are none): how the drivers, the emulator and the run reports state a timing."""
    values = np.asarray(values, dtype=float)
    values = values[np.isfinite(values)]
    if values.size == 0:
        return {"p50": None, "p99": None, "max": None, "samples": 0}
    return {
        "p50": float(np.percentile(values, 50)),
        "p99": float(np.percentile(values, 99)),
        "max": float(values.max()),
        "samples": int(values.size),
    }


@dataclasses.dataclass(frozen=True)
class JitterStats:
    """|period - nominal| over the last window of periods (s)."""

    p50_s: float = float("nan")
    p99_s: float = float("nan")
    max_s: float = float("nan")
    mean_period_s: float = float("nan")
    samples: int = 0
    over_3ms: int = 0  # periods off by more than 3 ms: tells one stall from a slow loop


class JitterTracker:
    """Keeps the last ``window`` periods between events of one stream."""

    def __init__(self, nominal_period_s: float, window: int):
        self.nominal_period_s = nominal_period_s
        self._periods: collections.deque[float] = collections.deque(maxlen=window)
        self._last_s: float | None = None

    def mark(self, now_s: float) -> None:
        if self._last_s is not None:
            self._periods.append(now_s - self._last_s)
        self._last_s = now_s

    def stats(self) -> JitterStats:
        if not self._periods:
            return JitterStats()
        periods = np.fromiter(self._periods, dtype=float)
        jitter = np.abs(periods - self.nominal_period_s)
        return JitterStats(
            p50_s=float(np.percentile(jitter, 50)),
            p99_s=float(np.percentile(jitter, 99)),
            max_s=float(jitter.max()),
            mean_period_s=float(periods.mean()),
            samples=int(periods.size),
            over_3ms=int(np.count_nonzero(jitter > 0.003)),
        )


@dataclasses.dataclass(frozen=True)
class DriverStats:
    frames_sent: int
    frames_received: int
    malformed_frames: int  # wrong DLC, unknown id, undecodable: counted and ignored
    malformed_by_reason: Mapping[str, int]
    other_hand_frames: int  # well-formed frames for another hand id on the same bus
    control_cycles: int  # PD steps (one per position set)
    incomplete_cycles: int  # PD steps run with a finger's frame missing (dropped frame)
    targets_accepted: int
    targets_rejected: int  # non-finite, out-of-order time stamp: never used
    targets_clamped: int  # accepted after clipping into the joint limits
    nonfinite_torques: int  # entries replaced by 0 before the bus (also faults)
    send_errors: int  # sends that still failed after the retry window (these fault)
    last_rejection: str  # why the most recent rejected target was rejected ("" if none)
    command_period_jitter: JitterStats  # between torque-command batches sent to the hand
    target_period_jitter: JitterStats  # between set_position_targets calls
    send_retries: int = 0  # frames that failed once and went out on a retry (transient errors)
    # Longest gap between one finger's position frames by the bus's receive stamps (0 on a
    # bus without stamps): how long the hand was silent, whatever this process was doing.
    position_arrival_gap_max_s: float = 0.0
