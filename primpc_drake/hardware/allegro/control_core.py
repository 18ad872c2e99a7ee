"""The driver's logic without threads or I/O: frames in, frames out, time passed in.

``AllegroHandDriver`` wraps one of these with a bus and a thread; tests drive it with a
``ManualClock`` so every safety rule is checked deterministically.

Per position cycle (all four finger frames received, ~every 3 ms) the core runs the PD
once on the latest positions and queues one torque batch; ``update(now)`` then checks
the watchdogs and returns what to send. Rules (``SafetyConfig``):

* target NaN/inf or with an out-of-order time stamp -> rejected, never used; outside the
  joint limits -> clipped into them;
* no fresh target for ``command_timeout_periods`` periods (default 2 x 3 ms) -> hold the
  position measured when the hold began (state HOLDING);
* any finger silent > ``position_timeout_s`` (10 ms), no complete position set within
  ``startup_timeout_s`` of start, a bus error (error frame or adapter exception; a send
  is retried for ``send_retry_s`` first, so one full TX buffer is not a fault), a
  fault bit in a HAND_INFO answer (polled every ``info_request_period_s``), no HAND_INFO
  answer for ``info_timeout_s``, a finger's frames bit-identical for ``frozen_encoder_s``
  while its torque is on (frozen encoders), a non-finite torque or an unsupported hand
  version -> FAULTED (latched): zero torque for every finger, then SYSTEM_OFF, sent once;
  no torque afterwards. ``status().message`` says why, and ``fault_kind`` names the rule.
  Where the bus itself may be down, the message says the hand may still be energised
  and how to make it safe (:data:`ENERGISED_HINT`).
* commands: position targets (``set_targets``, the PD tracks them), or a torque command
  (``set_command(None, tau)``, PD off) or position + feed-forward torque; torques are
  clamped to the limits like the PD's, and stale commands hold position either way.
* malformed frames (wrong DLC, unknown id, extended id, unexpected RTR) are counted by
  reason and ignored.
"""

from __future__ import annotations

import collections
import math

import can
import numpy as np

from primpc_drake.hardware.allegro.config import AllegroDriverConfig
from primpc_drake.hardware.allegro.driver_status import DriverState, DriverStats, DriverStatus, JitterTracker
from primpc_drake.hardware.allegro.joint_pd import JointPd
from primpc_drake.hardware.allegro.limits import PWM_LIMIT, clamp_to_joint_limits
from primpc_drake.hardware.allegro.protocol import (
    FINGER_NAMES,
    JOINTS_PER_FINGER,
    NUM_FINGERS,
    NUM_JOINTS,
    TORQUE_TO_PWM_V4,
    FrameError,
    HandInfo,
    Req,
    decode_finger_pose,
    decode_hand_info,
    decode_imu,
    decode_serial,
    decode_temperature,
    encode_request,
    encode_set_period,
    encode_system_off,
    encode_system_on,
    split_wire_id,
)
from primpc_drake.hardware.allegro.torque_gate import torque_frames, torque_to_pwm, zero_torque_frames

_ALL_FINGERS = (1 << NUM_FINGERS) - 1
# Timeouts compare clock differences; this absorbs float accumulation so "> 2 periods"
# does not fire at exactly 2 periods of a simulated clock.
_EPS_S = 1e-6
ENERGISED_HINT = (
    "the hand may still be energised (servo on, holding its last torque): the zero-torque and "
    "SYSTEM_OFF frames may not have reached it. Make it safe: switch off the hand's 12 V supply "
    "(or press its e-stop), then check the CAN adapter, cable and termination before restarting"
)


class AllegroControlCore:
    """Synchronous driver state machine (not thread-safe; the driver holds a lock)."""

    def __init__(self, config: AllegroDriverConfig):
        self.config = config
        self.hand_id = config.bus.hand_id
        safety = config.safety
        self._lower = np.asarray(safety.joint_lower_rad, dtype=float)
        self._upper = np.asarray(safety.joint_upper_rad, dtype=float)
        self._torque_limit = np.asarray(config.gains.torque_limit_nm, dtype=float)
        self._pd = JointPd(
            config.gains.kp_nm_per_rad,
            config.gains.kd_nms_per_rad,
            self._torque_limit,
            safety.control_period_s,
            config.gains.velocity_cutoff_hz,
        )

        self._q = np.zeros(NUM_JOINTS)
        self._q_stamp_s = math.nan
        self._finger_rx_s = np.full(NUM_FINGERS, -math.inf)
        self._seen_mask = 0  # fingers heard from at least once
        self._cycle_mask = 0  # fingers heard from in the current cycle
        self._pending_torque: np.ndarray | None = None

        self._target: np.ndarray | None = None
        self._target_time_s = -math.inf  # caller's time stamp of the last accepted target
        self._target_rx_s = -math.inf  # our clock when it arrived
        self._hold_q: np.ndarray | None = None
        self._ff_torque = np.zeros(NUM_JOINTS)  # feed-forward torque of the last command (N m)
        self._torque_only = False  # the last command was a torque command (PD off)
        self._finger_q_prev = np.full((NUM_FINGERS, JOINTS_PER_FINGER), math.nan)
        self._finger_changed_s = np.full(NUM_FINGERS, math.nan)  # last time a finger's values changed
        self._finger_torque_on = np.zeros(NUM_FINGERS, dtype=bool)  # last batch: |torque| >= frozen_torque_min_nm
        # The oldest HAND_INFO request still unanswered (nan: none). The info watchdog counts
        # from it, not from the last answer: a driver that was itself held off sent no
        # requests meanwhile, and a hand cannot be late answering a question never asked.
        self._info_asked_s = math.nan
        # Each finger's last position frame by the bus's receive stamp (the kernel's, on
        # SocketCAN and UDP), and the longest gap between two: the hand's silence as the bus
        # saw it, free of this process's scheduling (the watchdog uses read times).
        self._finger_arrival_s = np.full(NUM_FINGERS, math.nan)
        self._arrival_gap_max_s = 0.0
        self.fault_kind = ""  # which rule faulted ("" while not faulted)
        self.fault_time_s = math.nan

        self._state = DriverState.STOPPED
        self._message = "not started"
        self._since_s = 0.0
        self._fault_frames_pending = False
        self._started_s = math.nan
        self._next_info_s = math.inf

        self.hand_info: HandInfo | None = None
        self.serial: str | None = None
        self.temperatures_c = np.full(NUM_JOINTS, math.nan)
        self.imu_raw: tuple[int, int, int] | None = None
        self.last_pwm = np.zeros(NUM_JOINTS, dtype=np.int16)

        self._frames_sent = 0
        self._frames_received = 0
        self._malformed: collections.Counter[str] = collections.Counter()
        self._other_hand = 0
        self._cycles = 0
        self._incomplete = 0
        self._accepted = 0
        self._rejected = 0
        self._clamped = 0
        self._nonfinite_torques = 0
        self._send_errors = 0
        self._send_retries = 0  # frames that failed once and went out on a retry (transient)
        self.last_rejection = ""
        self._command_jitter = JitterTracker(safety.control_period_s, config.jitter_window)
        # Position set complete -> its torque batch out: the driver's own share of the latency.
        self._reaction_s: collections.deque[float] = collections.deque(maxlen=config.jitter_window)
        self._cycle_done_s = math.nan
        self._target_jitter = JitterTracker(safety.control_period_s, config.jitter_window)

    # ------------------------------------------------------------------ lifecycle

    def startup_frames(self) -> list[can.Message]:
        """Servo off, request info, request serial, set period {3, 0, 0}, servo on (AllegroHandDrv::init).

        Wonik's ROS 2 SDK starts differently (servo on, info, period {3, 0, 500}); we keep
        the ROS 1 order, which powers the servos only after streaming is configured.
        """
        return [
            encode_system_off(self.hand_id),
            encode_request(Req.HAND_INFO, hand_id=self.hand_id),
            encode_request(Req.SERIAL, hand_id=self.hand_id),
            encode_set_period(self.config.position_period_ms, 0, 0, hand_id=self.hand_id),
            encode_system_on(self.hand_id),
        ]

    def shutdown_frames(self) -> list[can.Message]:
        """Zero torque, servo off, stop streaming (the ROS 1 destructor sends set_period(0))."""
        return zero_torque_frames(self.hand_id) + [
            encode_system_off(self.hand_id),
            encode_set_period(0, 0, 0, hand_id=self.hand_id),
        ]

    def begin(self, now_s: float) -> None:
        self._started_s = now_s
        self._info_asked_s = now_s  # the startup sequence requested one
        self._next_info_s = now_s + self.config.safety.info_request_period_s
        self._set_state(DriverState.HOLDING, "waiting for position frames from the hand", now_s)

    def mark_stopped(self, now_s: float) -> None:
        reason = f" (was faulted: {self._message})" if self._state is DriverState.FAULTED else ""
        self._set_state(DriverState.STOPPED, "stopped" + reason, now_s)
        self._pending_torque = None

    # ------------------------------------------------------------------ inputs

    def handle_frame(self, msg: can.Message, now_s: float) -> None:
        """Decode one received frame. Never raises for bad input: counts it instead."""
        self._frames_received += 1
        if msg.is_error_frame:
            self.fault(
                f"CAN bus error: error frame received (id 0x{msg.arbitration_id:x}, data {bytes(msg.data).hex()}); "
                + ENERGISED_HINT,
                now_s,
                kind="bus_error",
            )
            return
        if msg.is_extended_id:
            self._malformed["extended_id"] += 1
            return
        if msg.is_fd:
            self._malformed["fd_frame"] += 1  # the hand speaks classic CAN only
            return
        if msg.is_remote_frame:
            self._malformed["unexpected_remote"] += 1  # the hand only answers, never asks
            return
        message_id, hand_id = split_wire_id(msg.arbitration_id)
        if hand_id != self.hand_id:
            self._other_hand += 1
            return
        try:
            if Req.FINGER_POSE <= message_id < Req.FINGER_POSE + NUM_FINGERS:
                finger, q = decode_finger_pose(msg)
                self._note_arrival(finger, msg.timestamp)
                self._on_finger_pose(finger, q, now_s)
            elif message_id == Req.HAND_INFO:
                self._on_hand_info(decode_hand_info(msg), now_s)
            elif message_id == Req.SERIAL:
                self.serial = decode_serial(msg)
            elif Req.TEMPERATURE <= message_id < Req.TEMPERATURE + NUM_FINGERS:
                finger, temps = decode_temperature(msg)
                self.temperatures_c[finger * JOINTS_PER_FINGER : (finger + 1) * JOINTS_PER_FINGER] = temps
            elif message_id == Req.IMU:
                self.imu_raw = decode_imu(msg)
            else:
                self._malformed["unknown_id"] += 1
        except FrameError:
            self._malformed["wrong_dlc"] += 1

    def handle_bus_error(self, description: str, now_s: float) -> None:
        self.fault(f"CAN bus error: {description}; {ENERGISED_HINT}", now_s, kind="bus_error")

    def note_sent(self, count: int) -> None:
        self._frames_sent += count

    def note_send_retry(self) -> None:
        self._send_retries += 1

    def note_send_error(self, description: str, now_s: float) -> None:
        self._send_errors += 1
        self.handle_bus_error(f"send failed: {description}", now_s)

    def set_command(self, q_rad: np.ndarray | None, torque_nm: np.ndarray | None, time_s: float, now_s: float) -> bool:
        """A position target, a torque command (``q_rad`` None: PD off) or both (PD + feed-forward).

        Same rules as :meth:`set_targets` (non-finite or out-of-order -> rejected, positions
        clipped into the limits); torques are clamped at the bus like the PD's."""
        if q_rad is None and torque_nm is None:
            raise ValueError("set_command needs positions, torques or both")
        tau = np.zeros(NUM_JOINTS) if torque_nm is None else np.asarray(torque_nm, dtype=float)
        if tau.shape != (NUM_JOINTS,):
            raise ValueError(f"torque command must have shape ({NUM_JOINTS},), got {tau.shape}")
        if self._state is DriverState.FAULTED:
            return False
        if not np.all(np.isfinite(tau)):
            self._reject(
                f"non-finite torque command at time {time_s!r}: joints {np.flatnonzero(~np.isfinite(tau)).tolist()}"
            )
            return False
        if q_rad is None:
            if not math.isfinite(time_s) or time_s < self._target_time_s:
                self._reject(f"out-of-order or non-finite torque command time {time_s!r}")
                return False
            self._accepted += 1
            self._target_time_s = time_s
            self._target_rx_s = now_s
            self._target_jitter.mark(now_s)
            self._torque_only = True
            self._ff_torque = tau
            return True
        if not self.set_targets(q_rad, time_s, now_s):
            return False
        self._ff_torque = tau
        return True

    def set_targets(self, q_rad: np.ndarray, time_s: float, now_s: float) -> bool:
        """Accept a 16-joint position target; False if it was rejected or the driver faulted."""
        q = np.asarray(q_rad, dtype=float)
        if q.shape != (NUM_JOINTS,):
            raise ValueError(f"position targets must have shape ({NUM_JOINTS},), got {q.shape}")
        if self._state is DriverState.FAULTED:
            return False
        if not (np.all(np.isfinite(q)) and math.isfinite(time_s)):
            self._reject(f"non-finite target at time {time_s!r}: joints {np.flatnonzero(~np.isfinite(q)).tolist()}")
            return False
        if time_s < self._target_time_s:
            self._reject(f"out-of-order target: time {time_s} before the last accepted {self._target_time_s}")
            return False
        clipped, changed = clamp_to_joint_limits(q, self._lower, self._upper)
        self._clamped += int(changed)
        self._accepted += 1
        self._torque_only = False
        self._ff_torque = np.zeros(NUM_JOINTS)
        self._target = clipped
        self._target_time_s = time_s
        self._target_rx_s = now_s
        self._target_jitter.mark(now_s)
        return True

    def _reject(self, why: str) -> None:
        self._rejected += 1
        self.last_rejection = why

    # ------------------------------------------------------------------ output

    def update(self, now_s: float) -> list[can.Message]:
        """Watchdogs, then whatever is due: fault frames, a torque batch, an info request."""
        if self._state is DriverState.STOPPED:
            return []
        if self._state is not DriverState.FAULTED:
            self._check_watchdogs(now_s)
        if self._state is DriverState.FAULTED:
            if not self._fault_frames_pending:
                return []
            self._fault_frames_pending = False
            self.last_pwm[:] = 0
            return zero_torque_frames(self.hand_id) + [encode_system_off(self.hand_id)]
        out: list[can.Message] = []
        if self._pending_torque is not None:
            pwm, nonfinite = torque_to_pwm(self._pending_torque, self._torque_limit, PWM_LIMIT)
            self._pending_torque = None
            self._nonfinite_torques += nonfinite
            out.extend(torque_frames(pwm, self.hand_id))
            self.last_pwm = pwm
            self._command_jitter.mark(now_s)
            self._reaction_s.append(now_s - self._cycle_done_s)
            threshold_pwm = self.config.safety.frozen_torque_min_nm * TORQUE_TO_PWM_V4
            on = np.abs(pwm.astype(float)).reshape(NUM_FINGERS, JOINTS_PER_FINGER).max(axis=1) >= threshold_pwm
            self._finger_torque_on = on
        if now_s >= self._next_info_s:
            out.append(encode_request(Req.HAND_INFO, hand_id=self.hand_id))
            if math.isnan(self._info_asked_s):
                self._info_asked_s = now_s
            self._next_info_s = now_s + self.config.safety.info_request_period_s
        return out

    def fault(self, message: str, now_s: float, kind: str = "other") -> None:
        """Latch FAULTED; the first cause is kept (later ones are consequences)."""
        if self._state is DriverState.FAULTED:
            return
        was_running = self._state is not DriverState.STOPPED
        self.fault_kind = kind
        self.fault_time_s = now_s
        self._set_state(DriverState.FAULTED, message, now_s)
        self._pending_torque = None
        self._fault_frames_pending = was_running

    # ------------------------------------------------------------------ internals

    def _set_state(self, state: DriverState, message: str, now_s: float) -> None:
        if state is not self._state:
            self._since_s = now_s
        self._state = state
        self._message = message

    def _check_watchdogs(self, now_s: float) -> None:
        safety = self.config.safety
        if self._seen_mask != _ALL_FINGERS:
            if now_s - self._started_s > safety.startup_timeout_s + _EPS_S:
                missing = [FINGER_NAMES[f] for f in range(NUM_FINGERS) if not self._seen_mask >> f & 1]
                self.fault(
                    f"no position frames from the hand ({', '.join(missing)}) within "
                    f"{safety.startup_timeout_s * 1e3:.0f} ms of start: check power, cable and CAN id",
                    now_s,
                    kind="startup",
                )
            return
        silent_s = now_s - self._finger_rx_s
        worst = int(np.argmax(silent_s))
        if silent_s[worst] > safety.position_timeout_s + _EPS_S:
            self.fault(
                f"no position frames from the {FINGER_NAMES[worst]} finger for {silent_s[worst] * 1e3:.2f} ms "
                f"(limit {safety.position_timeout_s * 1e3:.1f} ms); if the bus is down, {ENERGISED_HINT}",
                now_s,
                kind="position_timeout",
            )
            return
        if safety.info_timeout_s > 0 and now_s - self._info_asked_s > safety.info_timeout_s + _EPS_S:
            self.fault(
                f"no HAND_INFO answer for {(now_s - self._info_asked_s) * 1e3:.1f} ms after a request (limit "
                f"{safety.info_timeout_s * 1e3:.0f} ms): the hand's fault bits cannot be seen",
                now_s,
                kind="info_timeout",
            )
            return
        if safety.frozen_encoder_s > 0:
            # Up to the newest frame (a silent finger is the position watchdog's business), and
            # only a finger whose motors push now: unchanged values under torque mean no motion seen.
            frozen_for_s = np.where(self._finger_torque_on, self._finger_rx_s - self._finger_changed_s, -math.inf)
            finger = int(np.argmax(frozen_for_s))
            if frozen_for_s[finger] > safety.frozen_encoder_s + _EPS_S:
                self.fault(
                    f"frozen encoders: the {FINGER_NAMES[finger]} finger's positions have not changed by a "
                    f"single count for {frozen_for_s[finger] * 1e3:.1f} ms while its motors push "
                    f"(limit {safety.frozen_encoder_s * 1e3:.0f} ms): its readings cannot be trusted",
                    now_s,
                    kind="frozen_encoder",
                )

    def _on_finger_pose(self, finger: int, q: np.ndarray, now_s: float) -> None:
        bit = 1 << finger
        if self._cycle_mask & bit:
            # A finger repeats before the set completed: a frame was lost. Run the cycle on
            # what we have rather than stalling the loop on one dropped frame.
            self._complete_cycle(now_s, incomplete=True)
        self._q[finger * JOINTS_PER_FINGER : (finger + 1) * JOINTS_PER_FINGER] = q
        if not np.array_equal(q, self._finger_q_prev[finger]):
            self._finger_changed_s[finger] = now_s
            self._finger_q_prev[finger] = q
        self._finger_rx_s[finger] = now_s
        self._q_stamp_s = now_s
        self._seen_mask |= bit
        self._cycle_mask |= bit
        if self._cycle_mask == _ALL_FINGERS:
            self._complete_cycle(now_s, incomplete=False)

    def _note_arrival(self, finger: int, stamp_s: float) -> None:
        if stamp_s <= 0:  # a bus that does not stamp (python-can's default 0)
            return
        last_s = self._finger_arrival_s[finger]
        if math.isfinite(last_s):
            self._arrival_gap_max_s = max(self._arrival_gap_max_s, stamp_s - last_s)
        self._finger_arrival_s[finger] = stamp_s

    def close_arrival_gaps(self, bus_now_s: float) -> None:
        """Count the silences still open at ``bus_now_s`` (the bus stamps' clock) in the
        longest arrival gap: at a position-watchdog fault the frame that ends it never comes."""
        if np.any(np.isfinite(self._finger_arrival_s)):
            self._arrival_gap_max_s = max(self._arrival_gap_max_s, float(np.nanmax(bus_now_s - self._finger_arrival_s)))

    def _on_hand_info(self, info: HandInfo, now_s: float) -> None:
        self.hand_info = info
        self._info_asked_s = math.nan
        if info.faults:
            self.fault(
                f"hand reports a fault in its info frame: {info.fault_text()} (status 0x{int(info.status):02x})",
                now_s,
                kind="fault_bit",
            )
            return
        required = self.config.safety.require_hand_version
        if required is not None and info.hand_version != required:
            self.fault(
                f"unsupported hand version {info.hand_version} (hardware 0x{info.hardware_version:04x}); this "
                f"driver's PWM scaling is for v{required}",
                now_s,
                kind="hand_version",
            )

    def _complete_cycle(self, now_s: float, incomplete: bool) -> None:
        self._cycle_mask = 0
        if self._seen_mask != _ALL_FINGERS:
            return  # never act on joints we have not measured yet
        self._cycles += 1
        self._incomplete += int(incomplete)
        self._pd.update_velocity(self._q)
        if self._state in (DriverState.FAULTED, DriverState.STOPPED):
            return
        target = self._select_target(now_s)
        if target is None:  # a fresh torque command: PD off
            tau = np.clip(self._ff_torque, -self._torque_limit, self._torque_limit)
        elif self._state is DriverState.OK:  # fresh position target (+ feed-forward)
            tau = np.clip(self._pd.torque(target, self._q) + self._ff_torque, -self._torque_limit, self._torque_limit)
        else:
            tau = self._pd.torque(target, self._q)
        if not np.all(np.isfinite(tau)):
            self._nonfinite_torques += int(np.count_nonzero(~np.isfinite(tau)))
            self.fault("non-finite torque computed (PD state corrupted): zero torque sent", now_s, kind="nonfinite")
            return
        self._pending_torque = tau
        self._cycle_done_s = now_s

    def _select_target(self, now_s: float) -> np.ndarray | None:
        """The position the PD tracks; None for a fresh torque command (PD off)."""
        if self._torque_only and now_s - self._target_rx_s <= self.config.safety.command_timeout_s + _EPS_S:
            self._hold_q = None
            self._set_state(DriverState.OK, "applying torque commands", now_s)
            return None
        if self._target is None and not self._torque_only:
            if self._hold_q is None:
                self._hold_q = np.clip(self._q, self._lower, self._upper)
            self._set_state(DriverState.HOLDING, "holding position: no target received yet", now_s)
            return self._hold_q
        age_s = now_s - self._target_rx_s
        timeout_s = self.config.safety.command_timeout_s
        if age_s > timeout_s + _EPS_S:
            if self._hold_q is None or self._state is not DriverState.HOLDING:
                self._hold_q = np.clip(self._q, self._lower, self._upper)
            self._set_state(
                DriverState.HOLDING,
                f"holding position: no fresh target for {age_s * 1e3:.1f} ms (limit {timeout_s * 1e3:.1f} ms)",
                now_s,
            )
            return self._hold_q
        self._hold_q = None
        self._set_state(DriverState.OK, "tracking targets", now_s)
        return self._target

    # ------------------------------------------------------------------ reporting

    def status(self) -> DriverStatus:
        return DriverStatus(self._state, self._message, self._since_s)

    @property
    def control_cycles(self) -> int:
        return self._cycles

    def reaction_latency_s(self) -> np.ndarray:
        """For each torque batch: its send time minus the arrival of the position set it answers."""
        return np.fromiter(self._reaction_s, dtype=float)

    def latest_positions(self) -> tuple[np.ndarray, float]:
        """Joint angles (rad, driver order) and the clock time of the newest frame; NaN before any."""
        if self._seen_mask != _ALL_FINGERS:
            return np.full(NUM_JOINTS, math.nan), math.nan
        return self._q.copy(), self._q_stamp_s

    def latest_velocities(self) -> np.ndarray:
        return self._pd.velocity.copy()

    def active_target(self) -> np.ndarray | None:
        """The position the PD tracks now: the held position while HOLDING, else the target."""
        if self._state is DriverState.HOLDING and self._hold_q is not None:
            return self._hold_q.copy()
        if self._state is DriverState.OK and self._target is not None:
            return self._target.copy()
        return None

    def stats(self) -> DriverStats:
        return DriverStats(
            frames_sent=self._frames_sent,
            frames_received=self._frames_received,
            malformed_frames=sum(self._malformed.values()),
            malformed_by_reason=dict(self._malformed),
            other_hand_frames=self._other_hand,
            control_cycles=self._cycles,
            incomplete_cycles=self._incomplete,
            targets_accepted=self._accepted,
            targets_rejected=self._rejected,
            targets_clamped=self._clamped,
            nonfinite_torques=self._nonfinite_torques,
            send_errors=self._send_errors,
            send_retries=self._send_retries,
            last_rejection=self.last_rejection,
            command_period_jitter=self._command_jitter.stats(),
            target_period_jitter=self._target_jitter.stats(),
            position_arrival_gap_max_s=self._arrival_gap_max_s,
        )
