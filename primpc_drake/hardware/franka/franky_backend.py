"""``ArmBackend`` on franky (``pip install 'primpc-drake[franka]'``, package franky-control).

franky is imported only when a ``FrankyBackend`` is created, so the core install and the
tests never need it. API used (franky README): ``Robot(fci_ip)``,
``relative_dynamics_factor``, ``recover_from_errors()``, ``move(motion,
asynchronous=True)`` (a new motion preempts the running one, Ruckig keeps it smooth),
``JointMotion(q)``, ``CartesianMotion(Affine(pos, quat_xyzw))``, ``JointStopMotion`` /
``CartesianStopMotion``, ``join_motion()`` (re-raises errors of asynchronous motions),
``current_joint_state.position``, ``current_cartesian_state.pose.end_effector_pose``.
"""

from __future__ import annotations

import numpy as np


def _import_franky():
    try:
        import franky  # noqa: PLC0415 - optional dependency
    except ImportError as exc:
        raise ImportError(
            "The Franka backend needs franky: pip install 'primpc-drake[franka]' "
            "(package franky-control, built for your libfranka / robot firmware)"
        ) from exc
    return franky


class FrankyBackend:
    def __init__(self, fci_ip: str, relative_dynamics_factor: float = 0.1):
        self._franky = _import_franky()
        self._fci_ip = fci_ip
        self._dynamics = relative_dynamics_factor
        self._robot = None
        self._mode: str | None = None  # franky cannot switch control mode mid-motion

    def connect(self) -> None:
        self._robot = self._franky.Robot(self._fci_ip)
        self._robot.recover_from_errors()
        self._robot.relative_dynamics_factor = self._dynamics

    def send_joint_target(self, q_rad: np.ndarray) -> None:
        self._switch_mode("joint")
        self._robot.move(self._franky.JointMotion([float(v) for v in q_rad]), asynchronous=True)

    def send_ee_target(self, pos_m: np.ndarray, quat_wxyz: np.ndarray) -> None:
        self._switch_mode("ee")
        w, x, y, z = (float(v) for v in quat_wxyz)
        affine = self._franky.Affine([float(v) for v in pos_m], [x, y, z, w])
        self._robot.move(self._franky.CartesianMotion(affine), asynchronous=True)

    def read_joint_positions(self) -> np.ndarray:
        return np.asarray(self._robot.current_joint_state.position, dtype=float)

    def read_ee_pose(self) -> tuple[np.ndarray, np.ndarray]:
        pose = self._robot.current_cartesian_state.pose.end_effector_pose
        x, y, z, w = (float(v) for v in pose.quaternion)
        return np.asarray(pose.translation, dtype=float), np.array([w, x, y, z])

    def stop_motion(self) -> None:
        if self._robot is None or self._mode is None:
            return
        stop = self._franky.JointStopMotion() if self._mode == "joint" else self._franky.CartesianStopMotion()
        self._robot.move(stop, asynchronous=False)
        self._robot.join_motion()
        self._mode = None

    def close(self) -> None:
        self._robot = None

    def _switch_mode(self, mode: str) -> None:
        if self._mode not in (None, mode):
            self.stop_motion()  # finish the other mode's motion before changing control mode
        self._mode = mode
