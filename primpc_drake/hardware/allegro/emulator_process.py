"""``primpc driver emulator``: the emulated hand as its own process on a CAN bus that
crosses processes (python-can's ``udp_multicast``), so the driver under test is the very
process a real hand gets, and its timing is not the emulator's.

Faults are scheduled from the command line as ``KIND@TIME`` (``emulator_faults.FAULT_KINDS``;
TIME in s after the driver started the position stream, i.e. after its SET_PERIOD).
At exit the process writes (``--json``) what a fault-table measurement needs: the
injection times and the times the applied torque dropped to zero, on the host's
monotonic clock (the driver process on the same computer reports its fault time on the
same clock), and what reached the bus (PWM limit violations must be 0).
"""

import contextlib
import dataclasses
import math
import threading
import time

from primpc_drake.core.config_checks import Config
from primpc_drake.hardware.allegro.config import CanBusConfig
from primpc_drake.hardware.allegro.driver_status import percentile_summary
from primpc_drake.hardware.allegro.emulator_faults import FAULT_KINDS

# Default cross-process bus of the emulated rig: IPv4 multicast on this host.
EMULATOR_GROUP = "239.74.163.2"
EMULATOR_PORT = 43113
EMULATOR_READY = "allegro emulator: ready"  # printed once the fake hand listens


def emulator_bus(port: int = EMULATOR_PORT, group: str = EMULATOR_GROUP) -> CanBusConfig:
    """The ``udp_multicast`` bus the emulator and the driver share (hop limit 1: one host)."""
    return CanBusConfig(
        interface="udp_multicast", channel=group, extra_kwargs={"port": port, "fd": False, "hop_limit": 1}
    )


def parse_fault(text: str) -> tuple[str, float]:
    """``"KIND@TIME"`` -> (kind, time s); a one-line error naming ``--fault`` otherwise."""
    kind, at, time_text = text.partition("@")
    try:
        time_s = float(time_text)
    except ValueError:
        time_s = math.nan
    if not at or kind not in FAULT_KINDS or not (math.isfinite(time_s) and time_s >= 0):
        raise ValueError(
            f"--fault {text!r}: expected KIND@TIME with TIME >= 0 s and KIND one of {', '.join(FAULT_KINDS)}"
        )
    return kind, time_s


@dataclasses.dataclass
class EmulatorProcessConfig(Config):
    """``bus``: where the fake hand listens; ``faults``: ``KIND@TIME`` strings;
    ``duration_s``: 0 runs until stopped; ``encoder_noise_counts``: see the emulator."""

    bus: CanBusConfig = dataclasses.field(default_factory=emulator_bus)
    faults: list[str] = dataclasses.field(default_factory=list)
    duration_s: float = 0.0
    encoder_noise_counts: int = 1
    rt_priority: int = 0

    def check(self) -> None:
        for text in self.faults:
            parse_fault(text)
        if not (isinstance(self.duration_s, int | float) and math.isfinite(self.duration_s) and self.duration_s >= 0):
            raise ValueError(
                f"EmulatorProcessConfig.duration_s must be >= 0 (0: until stopped), got {self.duration_s!r}"
            )
        if not (isinstance(self.encoder_noise_counts, int) and 0 <= self.encoder_noise_counts <= 100):
            raise ValueError(
                f"EmulatorProcessConfig.encoder_noise_counts must be 0..100, got {self.encoder_noise_counts!r}"
            )
        if not (isinstance(self.rt_priority, int) and 0 <= self.rt_priority <= 99):
            raise ValueError(f"EmulatorProcessConfig.rt_priority must be 0..99, got {self.rt_priority!r}")


@contextlib.contextmanager
def claimed_bus(config: EmulatorProcessConfig):
    """Hold the emulated bus for this process (``can_buses.claim_emulated_bus``): a second
    emulator on the same port fails here, before it starts, instead of answering beside
    the first. Buses that do not cross processes need no claim."""
    claim = None
    if config.bus.interface == "udp_multicast":
        from primpc_drake.hardware.transport.can_buses import claim_emulated_bus

        claim = claim_emulated_bus(config.bus.channel, int(config.bus.extra_kwargs.get("port", EMULATOR_PORT)))
    try:
        yield
    finally:
        if claim is not None:
            claim.close()


def run_emulator_process(config: EmulatorProcessConfig, stop: threading.Event, on_ready=None) -> dict:
    """Run the emulated hand until ``stop`` or ``duration_s``; inject the scheduled faults.
    Call it inside :func:`claimed_bus`."""
    from primpc_drake.hardware.allegro.emulator import AllegroHandEmulator, EmulatorConfig
    from primpc_drake.hardware.allegro.lcm_driver import no_gc_pauses, set_realtime_priority

    scheduling = set_realtime_priority(config.rt_priority)
    schedule = sorted((parse_fault(text) for text in config.faults), key=lambda item: item[1])
    emulator = AllegroHandEmulator(
        EmulatorConfig(bus=config.bus, encoder_noise_counts=config.encoder_noise_counts, log_length=1000)
    )
    started_s = time.monotonic()
    end_s = started_s + config.duration_s if config.duration_s > 0 else math.inf
    stream_start_s = math.nan
    try:
        with no_gc_pauses():
            emulator.start()
            if on_ready is not None:
                on_ready(emulator)
            while not stop.is_set() and time.monotonic() < end_s:
                now = time.monotonic()
                if math.isnan(stream_start_s) and emulator.streaming:
                    stream_start_s = now
                while schedule and math.isfinite(stream_start_s) and now - stream_start_s >= schedule[0][1]:
                    kind, _ = schedule.pop(0)
                    emulator.inject(kind)
                stop.wait(0.0005 if schedule else 0.02)
    finally:
        emulator.close()
    return {
        "scheduling": scheduling,
        "bus": f"{config.bus.interface}:{config.bus.channel}",
        "stream_start_s": stream_start_s,
        "injected": [{"kind": kind, "time_s": t} for kind, t in emulator.injected],
        "torque_off_s": list(emulator.torque_off_s),
        "servo_on_at_exit": emulator.servo_on,
        "torque_applied_at_exit": emulator.torque_applied,
        "ticks": emulator.ticks,
        "tick_lateness_s": percentile_summary(emulator.tick_lateness_s),
        "stream_gap_max_s": emulator.stream_gap_max_s,
        "position_frames_sent": emulator.position_frames_sent,
        "torque_frames_received": emulator.torque_frames_received,
        "pwm_limit_violations": emulator.pwm_limit_violations,
        "malformed_received": emulator.malformed_received,
    }
