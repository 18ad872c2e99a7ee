"""Thread-safe Allegro Hand v4 driver over any python-can bus (no Drake in here).

Usage (what the driver process, ``allegro.lcm_driver``, calls)::

    driver = AllegroHandDriver(AllegroDriverConfig(bus=CanBusConfig("pcan", "PCAN_USBBUS1")))
    driver.start()                      # startup sequence, then a 333 Hz loop thread
    driver.set_position_targets(q, t)   # (16,) rad, any thread, ~333 Hz
    q, stamp = driver.latest_positions()
    driver.check()                      # raises AllegroHandFault with the reason once faulted
    driver.stop()                       # zero torque, SYSTEM_OFF, stop streaming

The loop is driven by the hand's own 3 ms position stream: each complete set of four
finger frames runs the PD once and sends four torque frames (as ``AllegroNode::
updateController`` does). All decisions live in ``AllegroControlCore``; this class adds
the bus, the thread and a lock. ``start(threaded=False)`` + ``poll()`` runs the same loop
body by hand (lock-step tests and co-simulation with a ``ManualClock``).
"""

from __future__ import annotations

import threading
import time

import can
import numpy as np

from primpc_drake.hardware.allegro.config import AllegroDriverConfig
from primpc_drake.hardware.allegro.control_core import AllegroControlCore
from primpc_drake.hardware.allegro.driver_status import AllegroHandFault, DriverState, DriverStats, DriverStatus
from primpc_drake.hardware.allegro.protocol import HandInfo
from primpc_drake.hardware.transport.clock import Clock, monotonic_clock

_MAX_FRAMES_PER_POLL = 256  # bounds one loop iteration under a frame flood


class AllegroHandDriver:
    """Allegro Hand v4 over CAN: host-side PD at the hand's 333 Hz, with safety latches."""

    def __init__(
        self, config: AllegroDriverConfig | None = None, bus: can.BusABC | None = None, clock: Clock = monotonic_clock
    ):
        self.config = config or AllegroDriverConfig()
        self._clock = clock
        self._bus = bus
        self._owns_bus = bus is None
        self._lock = threading.Lock()
        self._core = AllegroControlCore(self.config)
        self._thread: threading.Thread | None = None
        self._stop = threading.Event()
        self._started = False

    # ------------------------------------------------------------------ lifecycle

    def start(self, threaded: bool = True) -> None:
        """Open the bus (unless one was given), run the startup sequence, start the loop."""
        if self._started:
            raise RuntimeError("AllegroHandDriver.start: already started")
        if self._bus is None:
            self._bus = self.config.bus.open()
        self._flush_rx()
        for frame in self._core.startup_frames():
            try:
                self._bus.send(frame)
            except can.CanError as exc:
                with self._lock:
                    self._core.note_send_error(str(exc), self._clock())
                self._close_bus()
                raise AllegroHandFault(f"Allegro startup failed: {exc}") from exc
            with self._lock:
                self._core.note_sent(1)
            if self.config.startup_gap_s:
                time.sleep(self.config.startup_gap_s)
        with self._lock:
            self._core.begin(self._clock())
        self._started = True
        self._stop.clear()
        if threaded:
            self._thread = threading.Thread(target=self._run, name="allegro-driver", daemon=True)
            self._thread.start()

    def stop(self) -> None:
        """Stop the loop, then zero torque + SYSTEM_OFF + stop streaming (best effort)."""
        if not self._started:
            return
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=2.0)
            self._thread = None
        with self._lock:
            frames = self._core.shutdown_frames()
        self._send(frames, report_errors=False)
        with self._lock:
            self._core.mark_stopped(self._clock())
        self._close_bus()
        self._started = False

    def __enter__(self) -> AllegroHandDriver:
        self.start()
        return self

    def __exit__(self, *exc_info: object) -> None:
        self.stop()

    # ------------------------------------------------------------------ API for the diagram

    def set_position_targets(self, q_rad: np.ndarray, time_s: float) -> bool:
        """Queue a (16,) rad target stamped ``time_s``; False if rejected (NaN, out of order, faulted)."""
        with self._lock:
            return self._core.set_targets(q_rad, float(time_s), self._clock())

    def set_command(self, q_rad: np.ndarray | None, torque_nm: np.ndarray | None, time_s: float) -> bool:
        """Position target, torque command (``q_rad`` None) or both (PD + feed-forward torque)."""
        with self._lock:
            return self._core.set_command(q_rad, torque_nm, float(time_s), self._clock())

    @property
    def control_cycles(self) -> int:
        """PD cycles run so far (one per position set from the hand); cheap, unlike ``stats()``."""
        with self._lock:
            return self._core.control_cycles

    def reaction_latency_s(self) -> np.ndarray:
        """Per torque batch: send time - arrival of the position set it answers (s)."""
        with self._lock:
            return self._core.reaction_latency_s()

    @property
    def fault_kind(self) -> str:
        """Which rule faulted (``"position_timeout"``, ``"fault_bit"``, ...); "" while not faulted."""
        with self._lock:
            return self._core.fault_kind

    @property
    def fault_time_s(self) -> float:
        """Driver-clock time of the fault (NaN: none)."""
        with self._lock:
            return self._core.fault_time_s

    def latest_positions(self) -> tuple[np.ndarray, float]:
        """(q (16,) rad, driver-clock stamp s of the newest position frame); NaNs before any."""
        with self._lock:
            return self._core.latest_positions()

    def latest_velocities(self) -> np.ndarray:
        """Filtered joint velocities (rad/s) the PD uses."""
        with self._lock:
            return self._core.latest_velocities()

    def active_target(self) -> np.ndarray | None:
        """(16,) rad the PD tracks now (held position while HOLDING); None when stopped/faulted."""
        with self._lock:
            return self._core.active_target()

    def status(self) -> DriverStatus:
        with self._lock:
            return self._core.status()

    def stats(self) -> DriverStats:
        with self._lock:
            return self._core.stats()

    def check(self) -> None:
        """Raise ``AllegroHandFault`` (with the reason) if the driver has faulted."""
        status = self.status()
        if status.state is DriverState.FAULTED:
            raise AllegroHandFault(f"Allegro hand faulted: {status.message}")

    @property
    def hand_info(self) -> HandInfo | None:
        with self._lock:
            return self._core.hand_info

    @property
    def serial(self) -> str | None:
        with self._lock:
            return self._core.serial

    @property
    def last_pwm(self) -> np.ndarray:
        with self._lock:
            return self._core.last_pwm.copy()

    def wait_for_positions(self, timeout_s: float) -> bool:
        """Block until a complete position set arrived (threaded mode)."""
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            if np.isfinite(self.latest_positions()[1]):
                return True
            if self.status().state is DriverState.FAULTED:
                return False
            time.sleep(0.002)
        return False

    # ------------------------------------------------------------------ the loop

    def poll(self, block_s: float = 0.0) -> None:
        """One loop iteration: receive what is there (waiting up to ``block_s``), decide, send."""
        if not self._started:
            raise RuntimeError("AllegroHandDriver.poll: not started")
        received: list[tuple[can.Message, float]] = []
        msg = self._recv(block_s)
        while msg is not None:
            received.append((msg, self._clock()))
            msg = self._recv(0.0) if len(received) < _MAX_FRAMES_PER_POLL else None
        with self._lock:
            for frame, stamp_s in received:
                self._core.handle_frame(frame, stamp_s)
            kind = self._core.fault_kind
            frames = self._core.update(self._clock())
            if self._core.fault_kind == "position_timeout" and not kind:
                # python-can stamps received frames on the wall clock (the kernel's receive
                # time on SocketCAN and UDP): the silence that tripped the watchdog, as the bus saw it.
                self._core.close_arrival_gaps(time.time())
        self._send(frames)

    def _run(self) -> None:
        while not self._stop.is_set():
            try:
                self.poll(self.config.recv_poll_s)
            except Exception as exc:  # noqa: BLE001 - a bug must not leave torque on
                with self._lock:
                    self._core.fault(f"driver loop crashed: {type(exc).__name__}: {exc}", self._clock())
                    frames = self._core.update(self._clock())
                self._send(frames, report_errors=False)
                return

    def _recv(self, timeout_s: float) -> can.Message | None:
        try:
            return self._bus.recv(timeout=timeout_s)
        except (can.CanError, OSError) as exc:
            with self._lock:
                self._core.handle_bus_error(f"receive failed: {exc}", self._clock())
            # A dead adapter usually fails instantly; do not spin the CPU on it.
            time.sleep(self.config.recv_poll_s)
            return None

    def _send(self, frames: list[can.Message], report_errors: bool = True) -> None:
        sent = 0
        for frame in frames:
            error = self._send_one(frame)
            if error is None:
                sent += 1
                continue
            if report_errors:
                retry_ms = self.config.safety.send_retry_s * 1e3
                with self._lock:
                    self._core.note_send_error(
                        f"{error} (still failing after {retry_ms:g} ms of retries)", self._clock()
                    )
                    # Try the fault frames right away (they were just queued).
                    retry = self._core.update(self._clock())
                for safety_frame in retry:
                    if self._send_one(safety_frame) is not None:
                        break
                    sent += 1
            break
        with self._lock:
            self._core.note_sent(sent)

    def _send_one(self, frame: can.Message) -> str | None:
        """Send, retrying a failure for ``safety.send_retry_s`` (a full TX buffer clears in
        well under a period); None when sent, else the last error."""
        deadline_s = None
        while True:
            try:
                self._bus.send(frame)
            except (can.CanError, OSError) as exc:
                now_s = time.monotonic()
                if deadline_s is None:
                    deadline_s = now_s + self.config.safety.send_retry_s
                if now_s >= deadline_s:
                    return f"{type(exc).__name__}: {exc}"
                time.sleep(5e-5)
                continue
            if deadline_s is not None:
                with self._lock:
                    self._core.note_send_retry()
            return None

    def _flush_rx(self) -> None:
        # Like command_can_flush: drop whatever an earlier session left queued.
        for _ in range(1000):
            try:
                if self._bus.recv(timeout=0.0) is None:
                    return
            except can.CanError:
                return

    def _close_bus(self) -> None:
        if self._owns_bus and self._bus is not None:
            try:
                self._bus.shutdown()
            finally:
                self._bus = None
