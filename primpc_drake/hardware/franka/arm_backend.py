"""What the Franka adapter needs from a robot library, and a fake one for tests.

``ArmBackend`` is the seam between ``FrankaAdapter`` (validation, limits, status) and a
concrete library (``franky_backend.FrankyBackend``). Units: rad, m, quaternions wxyz, in
the robot base frame.
"""

from __future__ import annotations

from typing import Protocol

import numpy as np

PANDA_DOF = 7


class ArmBackend(Protocol):
    def connect(self) -> None: ...

    def send_joint_target(self, q_rad: np.ndarray) -> None: ...

    def send_ee_target(self, pos_m: np.ndarray, quat_wxyz: np.ndarray) -> None: ...

    def read_joint_positions(self) -> np.ndarray: ...

    def read_ee_pose(self) -> tuple[np.ndarray, np.ndarray]: ...

    def stop_motion(self) -> None: ...

    def close(self) -> None: ...


class FakeArmBackend:
    """Records commands; the "robot" jumps to each target. ``fail_with`` raises on the next call."""

    def __init__(self, q0_rad: np.ndarray | None = None, ee_pos_m: np.ndarray | None = None):
        self.q_rad = (
            np.array([0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785]) if q0_rad is None else np.array(q0_rad, float)
        )
        self.ee_pos_m = np.array([0.307, 0.0, 0.487]) if ee_pos_m is None else np.array(ee_pos_m, float)
        self.ee_quat_wxyz = np.array([0.0, 1.0, 0.0, 0.0])
        self.connected = False
        self.stopped = False
        self.joint_targets: list[np.ndarray] = []
        self.ee_targets: list[tuple[np.ndarray, np.ndarray]] = []
        self.fail_with: Exception | None = None

    def _maybe_fail(self) -> None:
        if self.fail_with is not None:
            exc, self.fail_with = self.fail_with, None
            raise exc

    def connect(self) -> None:
        self._maybe_fail()
        self.connected = True

    def send_joint_target(self, q_rad: np.ndarray) -> None:
        self._maybe_fail()
        self.joint_targets.append(np.array(q_rad, float))
        self.q_rad = np.array(q_rad, float)

    def send_ee_target(self, pos_m: np.ndarray, quat_wxyz: np.ndarray) -> None:
        self._maybe_fail()
        self.ee_targets.append((np.array(pos_m, float), np.array(quat_wxyz, float)))
        self.ee_pos_m, self.ee_quat_wxyz = np.array(pos_m, float), np.array(quat_wxyz, float)

    def read_joint_positions(self) -> np.ndarray:
        self._maybe_fail()
        return self.q_rad.copy()

    def read_ee_pose(self) -> tuple[np.ndarray, np.ndarray]:
        self._maybe_fail()
        return self.ee_pos_m.copy(), self.ee_quat_wxyz.copy()

    def stop_motion(self) -> None:
        self.stopped = True

    def close(self) -> None:
        self.connected = False
