"""``nudge``: slide the held prism ``distance_m`` along the palm and keep it there -- a whole
task in one file (``docs/adding_a_task.md`` walks through it).

Running cost per simulated step: ``w_pos ||p - p_goal||^2 + w_rot ||e||^2`` with p the
prism position (m), p_goal its start position moved ``distance_m`` along world y, and e
the rotation vector (rad) of its orientation error to the start. Constraint: the prism
touching the table is a drop. Action space: joint-space knots around the grasp.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping

import mujoco
import numpy as np

from primpc_drake.core.config_checks import increasing, non_negative, positive, within
from primpc_drake.core.mujoco_model import actuator_ctrl_range
from primpc_drake.core.mujoco_sensors import read, sensor_slice
from primpc_drake.core.quaternions import quat_conj, quat_mul, quat_to_rotvec
from primpc_drake.planning.action_spaces import JointSpace
from primpc_drake.planning.task import Task
from primpc_drake.tasks.scenes import hand_scene
from primpc_drake.tasks.task_entry import TaskEntry, TaskOptions, options_into


@dataclasses.dataclass(frozen=True)
class NudgeOptions(TaskOptions):
    """What ``--option`` can set, read by the task as its ``config``; every field is checked
    by type when it is built, ranges here."""

    distance_m: float = 0.01
    w_pos: float = 1000.0
    w_rot: float = 5.0
    sigma_explore_rad: float = 0.3
    sigma_refine_rad: float = 0.03

    def check(self) -> None:
        super().check()
        within(self, "distance_m", -0.03, 0.03, "m")
        non_negative(self, "w_pos", "w_rot")
        positive(self, "sigma_refine_rad")
        increasing(self, "sigma_refine_rad", "sigma_explore_rad")


class NudgeTask(Task):
    """Vectorised over rollouts: every array is (N, T, ...)."""

    def __init__(self, model: mujoco.MjModel, options: NudgeOptions, start_qpos: np.ndarray) -> None:
        self.config = options  # what the cost reads; a live retune replaces it
        self._pos = sensor_slice(model, "object_pos")
        self._quat = sensor_slice(model, "object_quat")
        self.violating_contacts = (sensor_slice(model, "object_table_contact"),)  # a drop
        self.goal = np.asarray(start_qpos[0:3], dtype=float) + np.array([0.0, options.distance_m, 0.0])
        self.q0 = np.asarray(start_qpos[3:7], dtype=float)

    def running_cost(self, state: np.ndarray, sensordata: np.ndarray, control: np.ndarray) -> np.ndarray:
        pos, quat = read(sensordata, self._pos), read(sensordata, self._quat)
        error = quat_to_rotvec(quat_mul(quat_conj(self.q0), quat))
        per_step = self.config.w_pos * np.sum((pos - self.goal) ** 2, axis=-1) + self.config.w_rot * np.sum(
            error**2, axis=-1
        )
        return per_step.sum(axis=-1)


def make(model: mujoco.MjModel, opts: NudgeOptions) -> tuple[NudgeTask, JointSpace]:
    low, high = actuator_ctrl_range(model)
    space = JointSpace(low, high, sigma_explore=opts.sigma_explore_rad, sigma_refine=opts.sigma_refine_rad)
    return NudgeTask(model, opts, model.key("grasp").qpos), space


def metrics(time_s: np.ndarray, qpos: np.ndarray, model: mujoco.MjModel, options: Mapping[str, object]) -> dict:
    """How far the prism got along y (m), and its distance to the goal at the end (m)."""
    opts = options_into(NudgeOptions, options, "task 'nudge'")
    moved = float(qpos[-1, 1] - qpos[0, 1])
    return {"moved_y_m": moved, "final_error_m": float(math.hypot(moved - opts.distance_m, qpos[-1, 0] - qpos[0, 0]))}


TASK = TaskEntry(
    "nudge",
    hand_scene,
    "grasp",
    make,
    "slide the held prism along the palm (example task)",
    metrics=metrics,
    options=NudgeOptions,
)
