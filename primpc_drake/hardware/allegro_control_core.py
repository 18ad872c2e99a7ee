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
  ``startup_timeout_s`` of start, a bus error (error frame or adapter exception), a
  fault bit in a HAND_INFO answer, a non-finite torque or an unsupported hand version ->
  FAULTED (latched): zero torque for every finger, then SYSTEM_OFF, sent once; no torque
  afterwards. ``status().message`` says why.
* malformed frames (wrong DLC, unknown id, extended id, unexpected RTR) are counted by
  reason and ignored.
"""

from __future__ import annotations

import collections
import math

import can
import numpy as np

from primpc_drake.hardware.allegro_config import AllegroDriverConfig
from primpc_drake.hardware.allegro_limits import PWM_LIMIT, clamp_to_joint_limits
from primpc_drake.hardware.allegro_protocol import (
    FINGER_NAMES,
    JOINTS_PER_FINGER,
    NUM_FINGERS,
    NUM_JOINTS,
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
from primpc_drake.hardware.driver_status import DriverState, DriverStats, DriverStatus, JitterTracker
from primpc_drake.hardware.joint_pd import JointPd
from primpc_drake.hardware.torque_gate import torque_frames, torque_to_pwm, zero_torque_frames

_ALL_FINGERS = (1 << NUM_FINGERS) - 1
# Timeouts compare clock differences; this absorbs float accumulation so "> 2 periods"
# does not fire at exactly 2 periods of a simulated clock.
_EPS_S = 1e-6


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
        self.last_rejection = ""
        self._command_jitter = JitterTracker(safety.control_period_s, config.jitter_window)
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
                f"CAN bus error: error frame received (id 0x{msg.arbitration_id:x}, data {bytes(msg.data).hex()})",
                now_s,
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
        self.fault(f"CAN bus error: {description}", now_s)

    def note_sent(self, count: int) -> None:
        self._frames_sent += count

    def note_send_error(self, description: str, now_s: float) -> None:
        self._send_errors += 1
        self.handle_bus_error(f"send failed: {description}", now_s)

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
        if now_s >= self._next_info_s:
            out.append(encode_request(Req.HAND_INFO, hand_id=self.hand_id))
            self._next_info_s = now_s + self.config.safety.info_request_period_s
        return out

    def fault(self, message: str, now_s: float) -> None:
        """Latch FAULTED; the first cause is kept (later ones are consequences)."""
        if self._state is DriverState.FAULTED:
            return
        was_running = self._state is not DriverState.STOPPED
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
                )
            return
        silent_s = now_s - self._finger_rx_s
        worst = int(np.argmax(silent_s))
        if silent_s[worst] > safety.position_timeout_s + _EPS_S:
            self.fault(
                f"no position frames from the {FINGER_NAMES[worst]} finger for {silent_s[worst] * 1e3:.2f} ms "
                f"(limit {safety.position_timeout_s * 1e3:.1f} ms)",
                now_s,
            )

    def _on_finger_pose(self, finger: int, q: np.ndarray, now_s: float) -> None:
        bit = 1 << finger
        if self._cycle_mask & bit:
            # A finger repeats before the set completed: a frame was lost. Run the cycle on
            # what we have rather than stalling the loop on one dropped frame.
            self._complete_cycle(now_s, incomplete=True)
        self._q[finger * JOINTS_PER_FINGER : (finger + 1) * JOINTS_PER_FINGER] = q
        self._finger_rx_s[finger] = now_s
        self._q_stamp_s = now_s
        self._seen_mask |= bit
        self._cycle_mask |= bit
        if self._cycle_mask == _ALL_FINGERS:
            self._complete_cycle(now_s, incomplete=False)

    def _on_hand_info(self, info: HandInfo, now_s: float) -> None:
        self.hand_info = info
        if info.faults:
            self.fault(
                f"hand reports a fault in its info frame: {info.fault_text()} (status 0x{int(info.status):02x})", now_s
            )
            return
        required = self.config.safety.require_hand_version
        if required is not None and info.hand_version != required:
            self.fault(
                f"unsupported hand version {info.hand_version} (hardware 0x{info.hardware_version:04x}); this "
                f"driver's PWM scaling is for v{required}",
                now_s,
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
        tau = self._pd.torque(target, self._q)
        if not np.all(np.isfinite(tau)):
            self._nonfinite_torques += int(np.count_nonzero(~np.isfinite(tau)))
            self.fault("non-finite torque computed (PD state corrupted): zero torque sent", now_s)
            return
        self._pending_torque = tau

    def _select_target(self, now_s: float) -> np.ndarray:
        if self._target is None:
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
            last_rejection=self.last_rejection,
            command_period_jitter=self._command_jitter.stats(),
            target_period_jitter=self._target_jitter.stats(),
        )
