"""``primpc driver allegro``: the Allegro hand's CAN driver as its own process, speaking LCM.

Drake's convention for hardware (``examples/allegro_hand``, drake-iiwa-driver,
drake-franka-driver): the driver is a separate process, the controller talks to it over
LCM, so planner stalls in the controller (its GIL, its cores) never stall the 333 Hz
loop or the watchdogs. Messages are Drake's own ``lcmt_allegro_command`` (in) and
``lcmt_allegro_status`` (out); no pydrake here beyond those message classes.

* ``ALLEGRO_COMMAND`` (``lcmt_allegro_command``): ``num_joints = 16, num_torques = 0`` =
  position mode (the host-side PD tracks ``joint_position``); ``num_joints = 0,
  num_torques = 16`` = torque mode (PD off, ``joint_torque`` N m, clamped to the limits);
  both 16 = PD + feed-forward torque. Anything else is counted as rejected and ignored.
  ``utime`` must not go backwards (the driver rejects out-of-order commands).
* ``ALLEGRO_STATUS`` (``lcmt_allegro_status``), once per position set from the hand:
  ``utime`` = host monotonic clock (us) at the set's arrival (the controller on the
  same computer maps it to its own time), measured positions, the PD's filtered
  velocities, the position it tracks (measured positions while holding in torque mode)
  and the torques last sent (from the PWM actually on the bus).

The loop is one thread: receive CAN (up to ``recv_poll_s``), run the driver core (PD,
watchdogs, safety rules: ``allegro.control_core``), handle waiting LCM commands,
publish a status per new position set. A fault (or SIGINT/SIGTERM, or ``duration_s``)
ends it: zero torque, SYSTEM_OFF, stop streaming; the process exits 1 on a fault, 0
otherwise, after writing ``--json``.
"""

import contextlib
import ctypes
import dataclasses
import gc
import math
import os
import signal
import sys
import threading
import time

import can
import numpy as np

from primpc_drake.core import config_checks as checks
from primpc_drake.core.config_checks import Config
from primpc_drake.hardware.allegro.config import AllegroDriverConfig
from primpc_drake.hardware.allegro.driver import AllegroHandDriver
from primpc_drake.hardware.allegro.driver_status import DriverState, percentile_summary
from primpc_drake.hardware.allegro.protocol import NUM_JOINTS, TORQUE_TO_PWM_V4
from primpc_drake.hardware.transport.clock import Clock, monotonic_clock
from primpc_drake.hardware.transport.lcm_udp import DEFAULT_LCM_URL, LcmUdp, check_lcm_url

ALLEGRO_COMMAND_CHANNEL = "ALLEGRO_COMMAND"
ALLEGRO_STATUS_CHANNEL = "ALLEGRO_STATUS"
# LCM datagrams handled per loop turn (~0.5 ms): a command flood cannot starve the CAN side.
_MAX_DATAGRAMS_PER_LOOP = 8
_MCL_CURRENT, _MCL_FUTURE = 1, 2


@dataclasses.dataclass
class AllegroLcmDriverConfig(Config):
    """The driver process: the CAN driver's own config plus its LCM side.

    ``duration_s`` 0 runs until stopped; ``rt_priority`` > 0 asks for SCHED_FIFO at that
    priority (needs root or CAP_SYS_NICE; refused with a warning otherwise)."""

    driver: AllegroDriverConfig = dataclasses.field(default_factory=AllegroDriverConfig)
    lcm_url: str = DEFAULT_LCM_URL
    command_channel: str = ALLEGRO_COMMAND_CHANNEL
    status_channel: str = ALLEGRO_STATUS_CHANNEL
    duration_s: float = 0.0
    rt_priority: int = 0

    def check(self) -> None:
        check_lcm_url(self)
        checks.non_empty_text(self, "command_channel", "status_channel")
        if self.command_channel == self.status_channel:
            raise ValueError("AllegroLcmDriverConfig.status_channel must differ from command_channel")
        if not (isinstance(self.duration_s, int | float) and math.isfinite(self.duration_s) and self.duration_s >= 0):
            raise ValueError(
                f"AllegroLcmDriverConfig.duration_s must be >= 0 (0: until stopped), got {self.duration_s!r}"
            )
        if not (isinstance(self.rt_priority, int) and 0 <= self.rt_priority <= 99):
            raise ValueError(f"AllegroLcmDriverConfig.rt_priority must be 0..99, got {self.rt_priority!r}")


def set_realtime_priority(priority: int) -> str:
    """SCHED_FIFO at ``priority`` for this process (and the threads it starts later) plus
    locked memory (no page-fault stalls); returns what happened (for the log)."""
    if priority <= 0:
        return "normal scheduling"
    try:
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(priority))
    except (PermissionError, OSError, AttributeError) as exc:
        return f"SCHED_FIFO {priority} refused ({exc}); normal scheduling"
    # The loop thread waits for the GIL whenever another thread of this process (LCM or
    # CAN receive) holds it; Python's default 5 ms switch interval is half the watchdog.
    sys.setswitchinterval(0.0002)
    try:
        libc = ctypes.CDLL("libc.so.6", use_errno=True)
        locked = libc.mlockall(_MCL_CURRENT | _MCL_FUTURE) == 0
    except OSError:
        locked = False
    pinned = ""
    cpu = os.environ.get("PRIMPC_RT_CPU", "")
    if cpu.isdigit():
        try:
            os.sched_setaffinity(0, {int(cpu)})
            pinned = f", pinned to CPU {cpu}"
        except OSError:
            pass
    return f"SCHED_FIFO priority {priority}" + (", memory locked" if locked else "") + pinned


@contextlib.contextmanager
def no_gc_pauses():
    """The loop runs with the cyclic garbage collector off (its full passes stall tens of ms);
    what exists at entry is frozen out of it. The loops make no cyclic garbage per period."""
    gc.collect()
    gc.freeze()
    was_enabled = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if was_enabled:
            gc.enable()
        gc.unfreeze()


def decode_allegro_command(msg) -> tuple[np.ndarray | None, np.ndarray | None, str]:
    """(positions or None, torques or None, "" or why the message is refused)."""
    nq, nt = int(msg.num_joints), int(msg.num_torques)
    if (nq, nt) not in ((NUM_JOINTS, 0), (0, NUM_JOINTS), (NUM_JOINTS, NUM_JOINTS)):
        return None, None, f"num_joints={nq}, num_torques={nt}: expected 16/0 (position), 0/16 (torque) or 16/16"
    q = np.asarray(msg.joint_position, dtype=float) if nq else None
    tau = np.asarray(msg.joint_torque, dtype=float) if nt else None
    return q, tau, ""


class AllegroLcmDriver:
    """The driver process's loop (module docstring). ``run()`` returns the exit report."""

    def __init__(
        self,
        config: AllegroLcmDriverConfig,
        bus: can.BusABC | None = None,
        clock: Clock = monotonic_clock,
        lcm: LcmUdp | None = None,
    ):
        from drake import lcmt_allegro_command

        self.config = config
        self._clock = clock
        self.driver = AllegroHandDriver(config.driver, bus=bus, clock=clock)
        self._lcm = lcm if lcm is not None else LcmUdp(config.lcm_url)
        self._owns_lcm = lcm is None
        self._command_type = lcmt_allegro_command
        self._stop = threading.Event()
        self.commands_received = 0
        self.commands_refused = 0
        self.refusals: dict[str, int] = {}  # by kind: undecodable, bad_size, driver (NaN, out of order, faulted)
        self.last_refusal = ""
        self.status_published = 0
        self._last_cycles = 0
        self._last_command_q = np.full(NUM_JOINTS, math.nan)

    def request_stop(self, *_: object) -> None:
        self._stop.set()

    def _on_command(self, _channel: str, payload: bytes) -> None:
        self.commands_received += 1
        try:
            msg = self._command_type.decode(payload)
        except (ValueError, OSError, EOFError) as exc:
            self._refuse("undecodable", f"undecodable lcmt_allegro_command: {exc}")
            return
        q, tau, why = decode_allegro_command(msg)
        if why:
            self._refuse("bad_size", why)
            return
        if not self.driver.set_command(q, tau, msg.utime * 1e-6):
            self._refuse("driver", self.driver.stats().last_rejection or "driver not accepting commands")
            return
        if q is not None:
            self._last_command_q = q

    def _refuse(self, kind: str, why: str) -> None:
        self.commands_refused += 1
        self.refusals[kind] = self.refusals.get(kind, 0) + 1
        self.last_refusal = why

    def _publish_status(self, q: np.ndarray, stamp_s: float) -> None:
        from drake import lcmt_allegro_status

        msg = lcmt_allegro_status()
        msg.utime = int(round(stamp_s * 1e6))
        msg.num_joints = NUM_JOINTS
        msg.joint_position_measured = [float(v) for v in q]
        msg.joint_velocity_estimated = [float(v) for v in self.driver.latest_velocities()]
        active = self.driver.active_target()
        msg.joint_position_commanded = [float(v) for v in (q if active is None else active)]
        msg.joint_torque_commanded = [float(v) / TORQUE_TO_PWM_V4 for v in self.driver.last_pwm]
        self._lcm.publish(self.config.status_channel, msg.encode())
        self.status_published += 1

    def run(self, on_started=None) -> dict:
        """Start the hand, loop until a fault, a stop request or ``duration_s``; stop the hand."""
        scheduling = set_realtime_priority(self.config.rt_priority)
        self._lcm.subscribe(self.config.command_channel, self._on_command)
        driver = self.driver
        started_s = time.monotonic()
        end_s = started_s + self.config.duration_s if self.config.duration_s > 0 else math.inf
        outcome = "stopped"
        try:
            driver.start(threaded=False)
            if on_started is not None:
                on_started(self)
            with no_gc_pauses():
                self._loop(end_s)
            outcome = "faulted" if driver.status().state is DriverState.FAULTED else "stopped"
        except Exception as exc:  # noqa: BLE001 - a bug must not leave torque on: stop() below
            outcome = "faulted"
            self.last_refusal = f"driver process crashed: {type(exc).__name__}: {exc}"
            raise
        finally:
            status = driver.status()
            fault = {
                "kind": driver.fault_kind,
                "time_s": driver.fault_time_s,
                "message": status.message if status.faulted else None,
            }
            driver.stop()
            if self._owns_lcm:
                self._lcm.close()
        return self.report(outcome, fault, scheduling, time.monotonic() - started_s)

    def _loop(self, end_s: float) -> None:
        driver = self.driver
        poll_s = self.config.driver.recv_poll_s
        while not self._stop.is_set():
            driver.poll(poll_s)
            self._lcm.handle(0.0, max_datagrams=_MAX_DATAGRAMS_PER_LOOP)
            cycles = driver.control_cycles
            if cycles != self._last_cycles:  # one status per position set
                self._last_cycles = cycles
                q, stamp = driver.latest_positions()
                self._publish_status(q, stamp)
            if driver.status().state is DriverState.FAULTED or time.monotonic() >= end_s:
                return

    def report(self, outcome: str, fault: dict, scheduling: str, wall_s: float) -> dict:
        stats = self.driver.stats()
        jitter = stats.command_period_jitter
        target = stats.target_period_jitter
        bus = self.config.driver.bus
        return {
            "outcome": outcome,
            "fault": fault,
            "wall_s": wall_s,
            "scheduling": scheduling,
            "pid": os.getpid(),
            "bus": f"{bus.interface}:{bus.channel}",
            "lcm_url": self.config.lcm_url,
            "position_timeout_s": self.config.driver.safety.position_timeout_s,
            "driver_config": dataclasses.asdict(self.config.driver),  # what this process ran with
            "position_arrival_gap_max_s": stats.position_arrival_gap_max_s,
            "command_period_jitter_s": {
                "p50": jitter.p50_s,
                "p99": jitter.p99_s,
                "max": jitter.max_s,
                "mean_period_s": jitter.mean_period_s,
                "samples": jitter.samples,
                "over_3ms": jitter.over_3ms,
            },
            "reaction_latency_s": percentile_summary(self.driver.reaction_latency_s()),
            "lcm_command_period_jitter_s": {
                "p50": target.p50_s,
                "p99": target.p99_s,
                "max": target.max_s,
                "mean_period_s": target.mean_period_s,
                "samples": target.samples,
            },
            "lcm": {
                "commands_received": self.commands_received,
                "commands_refused": self.commands_refused,
                "refusals": dict(self.refusals),
                "last_refusal": self.last_refusal,
                "status_published": self.status_published,
            },
            "can": {
                "control_cycles": stats.control_cycles,
                "incomplete_cycles": stats.incomplete_cycles,
                "frames_sent": stats.frames_sent,
                "frames_received": stats.frames_received,
                "malformed_frames": stats.malformed_frames,
                "send_errors": stats.send_errors,
                "send_retries": stats.send_retries,
                "targets_rejected": stats.targets_rejected,
                "targets_clamped": stats.targets_clamped,
            },
        }


def install_stop_signals(stop) -> None:
    """SIGINT and SIGTERM call ``stop`` (the loop then shuts the hand down cleanly)."""
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, stop)


def format_driver_report(report: dict) -> str:
    j = report["command_period_jitter_s"]
    ms = lambda v: "n/a" if v is None or not math.isfinite(v) else f"{v * 1e3:.3f} ms"  # noqa: E731
    lines = [
        f"allegro driver ({report['bus']}, {report['scheduling']}): {report['outcome']} after {report['wall_s']:.1f} s",
        f"  command period jitter (torque batches to the hand): p50 {ms(j['p50'])}, p99 {ms(j['p99'])}, "
        f"max {ms(j['max'])} over {j['samples']} periods (mean {ms(j['mean_period_s'])})",
        f"  reaction (position set in -> torque batch out): p50 {ms(report['reaction_latency_s']['p50'])}, "
        f"p99 {ms(report['reaction_latency_s']['p99'])}, max {ms(report['reaction_latency_s']['max'])}",
        f"  LCM: {report['lcm']['commands_received']} commands ({report['lcm']['commands_refused']} refused), "
        f"{report['lcm']['status_published']} status published; CAN: {report['can']['control_cycles']} PD cycles, "
        f"{report['can']['send_retries']} send retries, {report['can']['send_errors']} send errors",
    ]
    if report["fault"]["message"]:
        lines.append(f"  FAULT ({report['fault']['kind']}): {report['fault']['message']}")
    return "\n".join(lines)
