"""A fake Allegro Hand v4 on a python-can bus (normally the ``virtual`` interface).

It answers the frames the real hand answers (see ``allegro.protocol``): SYSTEM_ON/OFF,
SET_TORQUE (PWM / 1200 -> N m on the MuJoCo motors while the servo is on), SET_PERIOD
(starts/stops the position stream), CONFIG (logged), and the RTR requests HAND_INFO,
SERIAL, FINGER_POSE, IMU and TEMPERATURE. Each position period it steps the physics by
that period and streams four FINGER_POSE frames.

Two ways to run it:

* lock-step: ``tick()`` = handle received frames, step one period, stream; tests call it
  between ``driver.poll()`` calls with a shared ``ManualClock``;
* real time: ``start()`` runs ``tick`` on a 3 ms deadline schedule in a thread, for
  threaded tests and the emulator process (``emulator_process``). Simulated time
  advances by exactly one period per tick, whatever the host's jitter.

Fault injection: ``drop_position_frames``, ``silence``, ``set_fault_bits``,
``send_garbage`` (wrong DLC, unknown id, extended id), ``inject_bus_error`` (error
frame), ``freeze_encoders`` (frames keep coming, values stuck), ``bus_off`` (the bus
dies: nothing in, nothing out, the hand keeps its last torque with the servo on);
:data:`FAULT_KINDS` / :meth:`inject` name them all for ``--fault KIND@TIME``. Streamed
positions carry ``encoder_noise_counts`` of uniform dither, as a real encoder's ADC
does (the frozen-encoder rule relies on it; RTR answers are noise-free). Each time the
applied torque drops to zero (servo off or all-zero PWM) the time is appended to
``torque_off_s`` (fault-table measurements). Everything received is logged
(``received``) and every torque frame is checked
against the hardware PWM limits (``pwm_limit_violations``), so tests can assert what
reached the bus.
"""

from __future__ import annotations

import collections
import dataclasses
import math
import threading
import time

import can
import mujoco
import numpy as np

from primpc_drake.hardware.allegro.config import CanBusConfig
from primpc_drake.hardware.allegro.emulator_faults import FAULT_KINDS
from primpc_drake.hardware.allegro.emulator_model import (
    EmulatorModelConfig,
    actuated_qpos_indices,
    build_emulator_model,
    default_initial_q_rad,
)
from primpc_drake.hardware.allegro.limits import PWM_LIMIT
from primpc_drake.hardware.allegro.protocol import (
    JOINTS_PER_FINGER,
    NUM_FINGERS,
    NUM_JOINTS,
    RAD_PER_COUNT,
    TORQUE_TO_PWM_V4,
    Cmd,
    FrameError,
    HandInfo,
    Req,
    StatusBit,
    decode_set_period,
    decode_set_torque,
    encode_finger_pose,
    encode_hand_info,
    encode_imu,
    encode_serial,
    encode_temperature,
    split_wire_id,
    wire_id,
)
from primpc_drake.hardware.transport.clock import Clock, monotonic_clock

DEFAULT_PERIOD_S = 0.003


@dataclasses.dataclass(frozen=True)
class EmulatorConfig:
    bus: CanBusConfig = dataclasses.field(
        default_factory=lambda: CanBusConfig(interface="virtual", channel="allegro-emulator")
    )
    model: EmulatorModelConfig = dataclasses.field(default_factory=EmulatorModelConfig)
    initial_q_rad: tuple[float, ...] | None = None  # None: zero pose clipped into the limits
    hardware_version: int = 0x0400  # high byte 4 = v4 (AllegroHandDrv.cpp reads data[1])
    firmware_version: int = 0x0001
    is_left: bool = False
    temperature_c: int = 30
    serial_bytes: bytes = b"EMU00001"
    log_length: int = 100_000  # received frames kept for inspection
    seed: int = 0  # random frame drops, encoder noise
    encoder_noise_counts: int = 1  # uniform dither of streamed positions, +-counts (0: exact)


@dataclasses.dataclass(frozen=True)
class ReceivedFrame:
    time_s: float
    message_id: int
    hand_id: int
    is_remote: bool
    data: bytes


class AllegroHandEmulator:
    """MuJoCo-backed stand-in for the hand, speaking the v4 CAN protocol."""

    def __init__(
        self, config: EmulatorConfig | None = None, bus: can.BusABC | None = None, clock: Clock = monotonic_clock
    ):
        self.config = config or EmulatorConfig()
        self.hand_id = self.config.bus.hand_id
        self._clock = clock
        self._bus = bus if bus is not None else self.config.bus.open()
        self._owns_bus = bus is None
        self.model = build_emulator_model(self.config.model)
        self.data = mujoco.MjData(self.model)
        self._qpos_index = actuated_qpos_indices(self.model)
        q0 = default_initial_q_rad() if self.config.initial_q_rad is None else np.asarray(self.config.initial_q_rad)
        self.data.qpos[self._qpos_index] = q0
        mujoco.mj_forward(self.model, self.data)

        self._lock = threading.RLock()
        self.servo_on = False
        self.period_ms = (0, 0, 0)  # {position, imu, temperature}
        self.pwm = np.zeros(NUM_JOINTS, dtype=np.int16)
        self.sim_time_s = 0.0
        self.ticks = 0
        self.received: collections.deque[ReceivedFrame] = collections.deque(maxlen=self.config.log_length)
        self.torque_frames_received = 0
        self.pwm_limit_violations = 0
        self.malformed_received = 0
        self.position_frames_sent = 0
        self.position_frames_dropped = 0

        self._rng = np.random.default_rng(self.config.seed)
        self._drop_count = 0
        self._drop_probability = 0.0
        self._drop_fingers: frozenset[int] = frozenset(range(NUM_FINGERS))
        self._drop_forever = False
        self._silent_ticks: int | None = 0  # None = silent until resume()
        self._fault_bits = StatusBit(0)
        self._temperature_ticks = 0
        self._frozen_q: np.ndarray | None = None
        self._bus_off = False
        self.torque_off_s: list[float] = []  # clock times the applied torque dropped to zero
        self.injected: list[tuple[str, float]] = []  # (kind, clock time) of each inject()
        # Real-time mode: how late each tick's stream went out after its deadline (s).
        self.tick_lateness_s: collections.deque[float] = collections.deque(maxlen=1 << 18)
        # The longest gap between two position streams, injected silences excluded: one
        # over the driver's watchdog is a real silence of this hand (its host stalled), so
        # the fault it causes is not spurious.
        self.stream_gap_max_s = 0.0
        self._last_stream_s = math.nan

        self._thread: threading.Thread | None = None
        self._stop = threading.Event()

    # ------------------------------------------------------------------ state

    @property
    def q_rad(self) -> np.ndarray:
        with self._lock:
            return self.data.qpos[self._qpos_index].copy()

    @property
    def applied_torque_nm(self) -> np.ndarray:
        with self._lock:
            return self.data.ctrl.copy()

    @property
    def streaming(self) -> bool:
        return self.period_ms[0] > 0

    def commands_received(self) -> list[tuple[int, bool]]:
        """(message id, is_remote) of every frame received, in order (startup-order checks)."""
        with self._lock:
            return [(f.message_id, f.is_remote) for f in self.received]

    # ------------------------------------------------------------------ fault injection

    def drop_position_frames(
        self, count: int = 0, probability: float = 0.0, fingers: tuple[int, ...] | None = None, forever: bool = False
    ) -> None:
        """Drop the next ``count`` position frames, or each with ``probability``, or all
        (``forever``), of the given fingers (default all)."""
        with self._lock:
            self._drop_count = int(count)
            self._drop_probability = float(probability)
            self._drop_fingers = frozenset(range(NUM_FINGERS) if fingers is None else fingers)
            self._drop_forever = bool(forever)

    def silence(self, ticks: int | None = None) -> None:
        """Send nothing at all (positions, answers) for ``ticks`` periods, or until resume()."""
        with self._lock:
            self._silent_ticks = ticks

    def resume(self) -> None:
        with self._lock:
            self._silent_ticks = 0

    def set_fault_bits(self, bits: StatusBit) -> None:
        """Status bits reported in HAND_INFO answers from now on (e.g. HIGH_TEMPERATURE_FAULT)."""
        with self._lock:
            self._fault_bits = StatusBit(bits) & ~StatusBit.SERVO_ON

    def clear_faults(self) -> None:
        with self._lock:
            self.drop_position_frames()
            self._silent_ticks = 0
            self._fault_bits = StatusBit(0)
            self._frozen_q = None
            self._bus_off = False

    def freeze_encoders(self) -> None:
        """Keep streaming position frames, every one with the values streamed last (no noise)."""
        with self._lock:
            self._frozen_q = self.data.qpos[self._qpos_index].copy()

    def bus_off(self) -> None:
        """The bus dies: nothing is received or sent any more; servo and PWM stay as they are."""
        with self._lock:
            self._bus_off = True

    def inject(self, kind: str) -> None:
        """Inject one of :data:`FAULT_KINDS` now (``--fault KIND@TIME``)."""
        if kind not in FAULT_KINDS:
            raise ValueError(f"unknown emulator fault {kind!r}; known: {', '.join(FAULT_KINDS)}")
        with self._lock:
            self.injected.append((kind, self._clock()))
            if kind == "drop_positions":
                self.drop_position_frames(fingers=(0,), forever=True)
            elif kind == "silence":
                self.silence(None)
            elif kind == "high_temperature":
                self.set_fault_bits(StatusBit.HIGH_TEMPERATURE_FAULT)
            elif kind == "internal_communication":
                self.set_fault_bits(StatusBit.INTERNAL_COMMUNICATION_FAULT)
            elif kind == "freeze_encoders":
                self.freeze_encoders()
            elif kind == "bus_error":
                self.inject_bus_error()
            elif kind == "bus_off":
                self.bus_off()
            else:
                for garbage in ("wrong_dlc", "unknown_id", "extended_id"):
                    self.send_garbage(garbage)

    @property
    def torque_applied(self) -> bool:
        """Servo on and some PWM nonzero: the motors push."""
        return bool(self.servo_on and np.any(self.pwm != 0))

    def send_garbage(self, kind: str) -> None:
        """One bad frame: 'wrong_dlc' (5-byte position frame), 'unknown_id', 'extended_id'."""
        if kind == "wrong_dlc":
            msg = can.Message(
                arbitration_id=wire_id(Req.FINGER_POSE, self.hand_id),
                is_extended_id=False,
                data=b"\x01\x02\x03\x04\x05",
            )
        elif kind == "unknown_id":
            msg = can.Message(arbitration_id=wire_id(0x7B, self.hand_id), is_extended_id=False, data=bytes(8))
        elif kind == "extended_id":
            msg = can.Message(arbitration_id=0x1ABCDE, is_extended_id=True, data=bytes(8))
        else:
            raise ValueError(f"unknown garbage kind {kind!r}")
        self._bus.send(msg)

    def send_raw(self, msg: can.Message) -> None:
        """Put any frame on the bus (another node, a hand with another id, ...)."""
        self._bus.send(msg)

    def inject_bus_error(self) -> None:
        """An error frame, as a bus-off / stuff-error would produce on a real adapter."""
        self._bus.send(can.Message(is_error_frame=True, arbitration_id=0x004, is_extended_id=False, data=bytes(8)))

    # ------------------------------------------------------------------ lock-step API

    def process_incoming(self) -> int:
        """Handle every frame waiting on the bus; returns how many."""
        handled = 0
        while True:
            msg = self._bus.recv(timeout=0.0)
            if msg is None:
                return handled
            self._handle(msg)
            handled += 1

    def _send(self, msg: can.Message) -> None:
        if not self._bus_off:
            self._bus.send(msg)

    def tick(self) -> None:
        """Handle received frames, step one position period, stream the positions."""
        with self._lock:
            self.process_incoming()
            period_s = self.period_ms[0] / 1000.0 if self.streaming else DEFAULT_PERIOD_S
            self._step_physics(period_s)
            self.ticks += 1
            silent = self._consume_silence()
            if self.streaming and not silent:
                self._stream_positions()
                now_s = self._clock()
                if math.isfinite(self._last_stream_s):
                    self.stream_gap_max_s = max(self.stream_gap_max_s, now_s - self._last_stream_s)
                self._last_stream_s = now_s
            else:
                self._last_stream_s = math.nan  # a commanded or injected silence is no stall
            if self.period_ms[2] > 0 and not silent:
                self._maybe_stream_temperature(period_s)

    # ------------------------------------------------------------------ real time

    def start(self) -> None:
        if self._thread is not None:
            return
        self._stop.clear()
        self._thread = threading.Thread(target=self._run, name="allegro-emulator", daemon=True)
        self._thread.start()

    def stop(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=2.0)
            self._thread = None

    def close(self) -> None:
        self.stop()
        if self._owns_bus:
            self._bus.shutdown()

    def __enter__(self) -> AllegroHandEmulator:
        return self

    def __exit__(self, *exc_info: object) -> None:
        self.close()

    def _run(self) -> None:
        next_s = time.monotonic()
        while not self._stop.is_set():
            period_s = self.period_ms[0] / 1000.0 if self.streaming else DEFAULT_PERIOD_S
            now = time.monotonic()
            if now >= next_s:
                self.tick()
                self.tick_lateness_s.append(time.monotonic() - next_s)
                next_s += period_s
                if now - next_s > 5 * period_s:
                    next_s = now + period_s  # far behind (host stalled): resync, do not burst
                continue
            # Wait for the next deadline, but wake on frames so answers are prompt.
            msg = self._bus.recv(timeout=min(next_s - now, 0.001))
            if msg is not None:
                with self._lock:
                    self._handle(msg)

    # ------------------------------------------------------------------ internals

    def _consume_silence(self) -> bool:
        if self._silent_ticks is None:
            return True
        if self._silent_ticks > 0:
            self._silent_ticks -= 1
            return True
        return False

    def _silent_now(self) -> bool:
        return self._silent_ticks is None or self._silent_ticks > 0

    def _step_physics(self, period_s: float) -> None:
        torque = self.pwm.astype(float) / TORQUE_TO_PWM_V4 if self.servo_on else np.zeros(NUM_JOINTS)
        self.data.ctrl[:] = torque
        substeps = max(1, int(round(period_s / self.model.opt.timestep)))
        for _ in range(substeps):
            mujoco.mj_step(self.model, self.data)
        self.sim_time_s += substeps * self.model.opt.timestep

    def _stream_positions(self) -> None:
        if self._frozen_q is not None:
            q = self._frozen_q
        else:
            q = self.data.qpos[self._qpos_index]
            noise = self.config.encoder_noise_counts
            if noise > 0:
                q = q + self._rng.integers(-noise, noise + 1, size=q.shape) * RAD_PER_COUNT
        for finger in range(NUM_FINGERS):
            if self._should_drop(finger):
                self.position_frames_dropped += 1
                continue
            self._send(
                encode_finger_pose(
                    finger, q[finger * JOINTS_PER_FINGER : (finger + 1) * JOINTS_PER_FINGER], self.hand_id
                )
            )
            self.position_frames_sent += 1

    def _should_drop(self, finger: int) -> bool:
        if finger not in self._drop_fingers:
            return False
        if self._drop_forever:
            return True
        if self._drop_count > 0:
            self._drop_count -= 1
            return True
        return self._drop_probability > 0 and self._rng.random() < self._drop_probability

    def _maybe_stream_temperature(self, period_s: float) -> None:
        self._temperature_ticks += 1
        if self._temperature_ticks * period_s * 1000.0 >= self.period_ms[2]:
            self._temperature_ticks = 0
            for finger in range(NUM_FINGERS):
                self._send(encode_temperature(finger, (self.config.temperature_c,) * 4, self.hand_id))

    def _handle(self, msg: can.Message) -> None:
        if self._bus_off:
            return  # a dead bus delivers nothing
        was_pushing = self.torque_applied
        self._handle_frame(msg)
        if was_pushing and not self.torque_applied:
            self.torque_off_s.append(self._clock())

    def _handle_frame(self, msg: can.Message) -> None:
        if msg.is_error_frame or msg.is_extended_id:
            self.malformed_received += 1
            return
        message_id, hand_id = split_wire_id(msg.arbitration_id)
        self.received.append(ReceivedFrame(self._clock(), message_id, hand_id, msg.is_remote_frame, bytes(msg.data)))
        if hand_id != self.hand_id:
            return
        try:
            if msg.is_remote_frame:
                self._answer(message_id)
            else:
                self._command(message_id, msg)
        except FrameError:
            self.malformed_received += 1

    def _command(self, message_id: int, msg: can.Message) -> None:
        if message_id == Cmd.SYSTEM_ON:
            self.servo_on = True
        elif message_id == Cmd.SYSTEM_OFF:
            self.servo_on = False
            self.pwm[:] = 0
        elif Cmd.SET_TORQUE <= message_id < Cmd.SET_TORQUE + NUM_FINGERS:
            finger, pwm = decode_set_torque(msg)
            self.torque_frames_received += 1
            limit = PWM_LIMIT[finger * JOINTS_PER_FINGER : (finger + 1) * JOINTS_PER_FINGER]
            if np.any(np.abs(pwm.astype(int)) > limit):
                self.pwm_limit_violations += 1
            self.pwm[finger * JOINTS_PER_FINGER : (finger + 1) * JOINTS_PER_FINGER] = pwm
        elif message_id == Cmd.SET_PERIOD:
            self.period_ms = decode_set_period(msg)
        elif message_id == Cmd.CONFIG:
            pass  # logged above; id changes are not emulated
        else:
            self.malformed_received += 1

    def _answer(self, message_id: int) -> None:
        if self._silent_now():
            return
        if message_id == Req.HAND_INFO:
            status = self._fault_bits | (StatusBit.SERVO_ON if self.servo_on else StatusBit(0))
            info = HandInfo(
                self.config.hardware_version,
                self.config.firmware_version,
                self.config.is_left,
                self.config.temperature_c,
                status,
            )
            self._send(encode_hand_info(info, self.hand_id))
        elif message_id == Req.SERIAL:
            self._send(encode_serial(self.config.serial_bytes, self.hand_id))
        elif Req.FINGER_POSE <= message_id < Req.FINGER_POSE + NUM_FINGERS:
            finger = message_id - Req.FINGER_POSE
            q = self.data.qpos[self._qpos_index][finger * JOINTS_PER_FINGER : (finger + 1) * JOINTS_PER_FINGER]
            self._send(encode_finger_pose(finger, q, self.hand_id))
        elif message_id == Req.IMU:
            self._send(encode_imu((0, 0, 0), self.hand_id))
        elif Req.TEMPERATURE <= message_id < Req.TEMPERATURE + NUM_FINGERS:
            self._send(encode_temperature(message_id - Req.TEMPERATURE, (self.config.temperature_c,) * 4, self.hand_id))
        else:
            self.malformed_received += 1
