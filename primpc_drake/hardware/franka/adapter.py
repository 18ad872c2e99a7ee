"""Franka Panda behind one interface: joint targets or end-effector pose targets.

The adapter validates every target before the backend sees it: non-finite values are
rejected, joints are clipped into the Panda limits minus a margin, the end effector into
a workspace box, and a target farther than ``max_joint_step_rad`` / ``max_ee_step_m``
from the measured state is rejected (a planner glitch must not become a fast jump; the
backend's trajectory generator would execute it). A backend exception faults the
adapter (latched, motion stopped) with the error as the status message.

Joint limits: menagerie ``franka_emika_panda/panda_nohand.xml`` joint ranges (= Franka's
datasheet values).
"""

from __future__ import annotations

import dataclasses
import math
import threading

import numpy as np

from primpc_drake.core.quaternions import normalize_quat, quat_mul
from primpc_drake.hardware.allegro.driver_status import DriverState, DriverStatus
from primpc_drake.hardware.franka.arm_backend import PANDA_DOF, ArmBackend
from primpc_drake.hardware.transport.addresses import check_host
from primpc_drake.hardware.transport.clock import Clock, monotonic_clock

# Franka Emika Panda datasheet ("Robot and interface specifications"), joint position limits.
PANDA_LOWER_RAD = (-2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973)
PANDA_UPPER_RAD = (2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973)


@dataclasses.dataclass(frozen=True)
class FrankaConfig:
    mode: str = "ee"  # "ee" (pose targets) or "joint"
    fci_ip: str = "172.16.0.2"
    relative_dynamics_factor: float = 0.1  # franky velocity/acceleration/jerk scale
    joint_lower_rad: tuple[float, ...] = PANDA_LOWER_RAD
    joint_upper_rad: tuple[float, ...] = PANDA_UPPER_RAD
    joint_margin_rad: float = 0.05  # stay this far inside the hard limits
    max_joint_step_rad: float = 0.2  # reject targets farther than this from the measured q
    workspace_min_m: tuple[float, float, float] = (0.2, -0.6, 0.05)  # EE box, robot base frame
    workspace_max_m: tuple[float, float, float] = (0.8, 0.6, 0.8)
    max_ee_step_m: float = 0.1
    max_ee_step_rad: float = 0.5

    def __post_init__(self) -> None:
        if self.mode not in ("ee", "joint"):
            raise ValueError(f"FrankaConfig.mode must be 'ee' or 'joint', got {self.mode!r}")
        lower, upper = np.asarray(self.joint_lower_rad), np.asarray(self.joint_upper_rad)
        if (
            lower.shape != (PANDA_DOF,)
            or upper.shape != (PANDA_DOF,)
            or np.any(lower + 2 * self.joint_margin_rad >= upper)
        ):
            raise ValueError("FrankaConfig joint limits need 7 entries with lower + 2 margin < upper")
        if np.any(lower < np.asarray(PANDA_LOWER_RAD) - 1e-9) or np.any(upper > np.asarray(PANDA_UPPER_RAD) + 1e-9):
            raise ValueError(
                "FrankaConfig.joint_lower_rad / joint_upper_rad must lie within the Panda's joint range "
                f"(datasheet: {PANDA_LOWER_RAD} .. {PANDA_UPPER_RAD})"
            )
        if not (math.isfinite(self.joint_margin_rad) and self.joint_margin_rad >= 0):
            raise ValueError(f"FrankaConfig.joint_margin_rad must be finite and >= 0, got {self.joint_margin_rad!r}")
        check_host(self.fci_ip, "FrankaConfig.fci_ip")
        if np.any(np.asarray(self.workspace_min_m) >= np.asarray(self.workspace_max_m)):
            raise ValueError("FrankaConfig.workspace_min_m must be below workspace_max_m on every axis")
        for name in ("relative_dynamics_factor", "max_joint_step_rad", "max_ee_step_m", "max_ee_step_rad"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"FrankaConfig.{name} must be finite and > 0, got {value!r}")
        if not 0 < self.relative_dynamics_factor <= 1:
            raise ValueError("FrankaConfig.relative_dynamics_factor must be in (0, 1]")


class FrankaAdapter:
    def __init__(
        self, config: FrankaConfig | None = None, backend: ArmBackend | None = None, clock: Clock = monotonic_clock
    ):
        self.config = config or FrankaConfig()
        if backend is None:
            from primpc_drake.hardware.franka.franky_backend import FrankyBackend  # optional extra

            backend = FrankyBackend(self.config.fci_ip, self.config.relative_dynamics_factor)
        self._backend = backend
        self._clock = clock
        self._lock = threading.Lock()
        self._lower = np.asarray(self.config.joint_lower_rad) + self.config.joint_margin_rad
        self._upper = np.asarray(self.config.joint_upper_rad) - self.config.joint_margin_rad
        self._status = DriverStatus(DriverState.STOPPED, "not started")
        self._last_time_s = -math.inf
        self.targets_sent = 0
        self.targets_rejected = 0
        self.targets_clamped = 0
        self.last_rejection = ""

    def start(self) -> None:
        with self._lock:
            self._guard(self._backend.connect)
            if self._status.state is not DriverState.FAULTED:
                self._status = DriverStatus(DriverState.HOLDING, "connected, no target yet", self._clock())

    def stop(self) -> None:
        with self._lock:
            try:
                self._backend.stop_motion()
            finally:
                self._backend.close()
                if self._status.state is not DriverState.FAULTED:
                    self._status = DriverStatus(DriverState.STOPPED, "stopped", self._clock())

    def status(self) -> DriverStatus:
        with self._lock:
            return self._status

    def set_joint_targets(self, q_rad: np.ndarray, time_s: float) -> bool:
        q = np.asarray(q_rad, dtype=float)
        if q.shape != (PANDA_DOF,):
            raise ValueError(f"Panda joint targets must have shape ({PANDA_DOF},), got {q.shape}")
        with self._lock:
            if not self._accepting("joint", time_s, q):
                return False
            clipped = np.clip(q, self._lower, self._upper)
            measured = self._guard(self._backend.read_joint_positions)
            if measured is None:
                return False
            step = float(np.max(np.abs(clipped - measured)))
            if step > self.config.max_joint_step_rad:
                return self._reject(
                    f"joint target {step:.3f} rad from the measured position "
                    f"(limit {self.config.max_joint_step_rad} rad)"
                )
            self.targets_clamped += int(np.any(clipped != q))
            return self._send(lambda: self._backend.send_joint_target(clipped), time_s)

    def set_ee_target(self, pos_m: np.ndarray, quat_wxyz: np.ndarray, time_s: float) -> bool:
        pos = np.asarray(pos_m, dtype=float)
        quat = np.asarray(quat_wxyz, dtype=float)
        if pos.shape != (3,) or quat.shape != (4,):
            raise ValueError(f"EE target needs pos (3,) and quat (4,), got {pos.shape} and {quat.shape}")
        with self._lock:
            if not self._accepting("ee", time_s, np.concatenate([pos, quat])):
                return False
            try:
                quat = normalize_quat(quat)
            except ValueError as exc:
                return self._reject(str(exc))
            clipped = np.clip(pos, self.config.workspace_min_m, self.config.workspace_max_m)
            measured = self._guard(self._backend.read_ee_pose)
            if measured is None:
                return False
            step_m = float(np.linalg.norm(clipped - measured[0]))
            rel = quat_mul(quat, measured[1] * np.array([1, -1, -1, -1]))
            step_rad = 2.0 * math.acos(min(1.0, abs(float(rel[0]))))
            if step_m > self.config.max_ee_step_m or step_rad > self.config.max_ee_step_rad:
                return self._reject(
                    f"EE target {step_m:.3f} m / {step_rad:.3f} rad from the measured pose "
                    f"(limits {self.config.max_ee_step_m} m / {self.config.max_ee_step_rad} rad)"
                )
            self.targets_clamped += int(np.any(clipped != pos))
            return self._send(lambda: self._backend.send_ee_target(clipped, quat), time_s)

    def latest_joint_positions(self) -> tuple[np.ndarray, float] | None:
        with self._lock:
            q = self._guard(self._backend.read_joint_positions)
            return None if q is None else (np.asarray(q, float), self._clock())

    def latest_ee_pose(self) -> tuple[np.ndarray, np.ndarray, float] | None:
        with self._lock:
            pose = self._guard(self._backend.read_ee_pose)
            return None if pose is None else (pose[0], pose[1], self._clock())

    # ------------------------------------------------------------------ internals

    def _accepting(self, mode: str, time_s: float, values: np.ndarray) -> bool:
        if self._status.state in (DriverState.FAULTED, DriverState.STOPPED):
            return False
        if mode != self.config.mode:
            raise ValueError(f"adapter is configured for {self.config.mode!r} targets, got a {mode!r} target")
        if not (math.isfinite(time_s) and np.all(np.isfinite(values))):
            return self._reject("non-finite target")
        if time_s < self._last_time_s:
            return self._reject(f"out-of-order target time {time_s} < {self._last_time_s}")
        return True

    def _reject(self, why: str) -> bool:
        self.targets_rejected += 1
        self.last_rejection = why
        return False

    def _send(self, action, time_s: float) -> bool:
        if self._guard(action, want_result=False) is False:
            return False
        self._last_time_s = time_s
        self.targets_sent += 1
        self._status = DriverStatus(
            DriverState.OK,
            "tracking targets",
            self._status.since_s if self._status.state is DriverState.OK else self._clock(),
        )
        return True

    def _guard(self, action, want_result: bool = True):
        """Run a backend call; an exception faults the adapter and stops the motion."""
        try:
            result = action()
        except Exception as exc:  # noqa: BLE001 - any backend error means the arm is not under control
            self._status = DriverStatus(
                DriverState.FAULTED, f"Franka backend error: {type(exc).__name__}: {exc}", self._clock()
            )
            try:
                self._backend.stop_motion()
            except Exception:  # noqa: BLE001 - already faulted; keep the first error
                pass
            return None if want_result else False
        return result if want_result else True
