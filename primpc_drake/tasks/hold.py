"""Hold the prism where the grasp keyframe put it: the simplest closed-loop task.

Running cost per simulated step (from the rollouts' sensordata):

    w_pos ||p - p0||^2 + w_rot ||e||^2

with p the object position (m), p0 its start position, and e the rotation vector (rad)
of q0^-1 q, the orientation error relative to the start orientation q0 (body frame).
Constraint: any object-table contact is a drop. Action space: joint commands around
the hold targets (``JointSpace``) with narrower std floors than the rotation task's,
since holding needs small corrections, not exploration.
"""

from __future__ import annotations

import dataclasses

import mujoco
import numpy as np

from primpc_drake.core.config_checks import increasing, non_negative, positive
from primpc_drake.core.mujoco_model import actuator_ctrl_range
from primpc_drake.core.mujoco_sensors import read, sensor_slice
from primpc_drake.core.quaternions import quat_conj, quat_mul, quat_to_rotvec
from primpc_drake.planning.action_spaces import JointSpace
from primpc_drake.planning.task import Task
from primpc_drake.tasks.scenes import hand_scene
from primpc_drake.tasks.task_entry import TaskEntry, TaskOptions


@dataclasses.dataclass(frozen=True)
class HoldOptions(TaskOptions):
    """Weights per step (1/m^2, 1/rad^2) and the joint-space std floors (rad)."""

    w_pos: float = 200.0
    w_rot: float = 5.0
    sigma_explore_rad: float = 0.3
    sigma_refine_rad: float = 0.03
    drop_constraint: bool = True

    def check(self) -> None:
        super().check()
        non_negative(self, "w_pos", "w_rot")
        positive(self, "sigma_refine_rad")
        increasing(self, "sigma_refine_rad", "sigma_explore_rad")


class HoldTask(Task):
    """Keep the object at its start pose without dropping it."""

    def __init__(self, model: mujoco.MjModel, config: HoldOptions, start_qpos: np.ndarray) -> None:
        self.config = config
        self._pos = sensor_slice(model, "object_pos")
        self._quat = sensor_slice(model, "object_quat")
        self.violating_contacts = (sensor_slice(model, "object_table_contact"),) if config.drop_constraint else ()
        self.p0 = np.array(start_qpos[0:3], dtype=float)
        self.q0 = np.array(start_qpos[3:7], dtype=float) / np.linalg.norm(start_qpos[3:7])

    def stage_costs(self, sensordata: np.ndarray) -> np.ndarray:
        """Running cost of every step, (N, T)."""
        c = self.config
        pos = read(sensordata, self._pos)
        error = quat_to_rotvec(quat_mul(quat_conj(self.q0), read(sensordata, self._quat)))
        return c.w_pos * np.sum((pos - self.p0) ** 2, axis=-1) + c.w_rot * np.sum(error**2, axis=-1)

    def running_cost(self, state: np.ndarray, sensordata: np.ndarray, control: np.ndarray) -> np.ndarray:
        return self.stage_costs(sensordata).sum(axis=-1)


def make_hold_task(
    model: mujoco.MjModel, config: HoldOptions = HoldOptions(), keyframe: str = "grasp"
) -> tuple[HoldTask, JointSpace]:
    """The hold task on ``model``'s keyframe pose and its joint action space."""
    start_qpos = model.key(keyframe).qpos
    low, high = actuator_ctrl_range(model)
    space = JointSpace(low, high, sigma_explore=config.sigma_explore_rad, sigma_refine=config.sigma_refine_rad)
    return HoldTask(model, config, start_qpos), space


TASK = TaskEntry(
    "hold",
    hand_scene,
    "grasp",
    make_hold_task,
    "keep the prism at its grasp pose (joint-space CEM, drop constraint)",
    options=HoldOptions,
)
