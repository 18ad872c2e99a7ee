"""Grasp and lift the prism from the table (paper eq. l_grasp).

Running cost per simulated step:

    w_height (z - z_des)^2 + w_rot ||e_o||^2,   z_des = z_0 + lift_target_m

with z the object's height (m), z_0 its resting height at the start, and e_o the
rotation vector (rad) of q_0^-1 q, the orientation error relative to the start
orientation (body frame). Paper weights 10 and 1; the issue puts z_des 10 cm above the
start (the paper: "10 cm above the hand" -- with the hand fixed and the palm 11 cm above
the resting prism's centre, both are unreachable targets that keep pulling upwards, and
the first is independent of the hand mount). No rollout constraint: the object starts
on the table, so table contact cannot mean a drop here.

The defaults are the paper's weights, but with them our twin's planner never lifts: a few
degrees of tilt from touching the prism cost more than the first millimetres of lift
gain, so the elites are the samples that leave it alone (4 s, N = 350: no motion).
``w_height`` 100 lifts (``primpc sim grasp --seconds 4 --option w_height=100``: 6.8 cm at
3.0 s, seed 0; 1000 lifted at 0.44 s with a 111 deg tumble); the campaigns use 100.

Scene: ``models.grasp_scene`` (open hand above the standing prism), keyframe ``open``.

Action spaces (``GraspOptions.action_space``):

* ``primitive`` (the paper's method): ``u = q_bar + Phi z + dq`` with the grasp
  primitive embedded over all 16 actuators -- the glove-mapped flexion joints carry
  Phi, the abduction and thumb-base joints get zero rows (so they move only through
  the residual) and the open posture as their mean. Default primitive: the shipped
  ``data/grasp_primitive_sim.npz`` from scripted simulated closures
  (``scripts/make_grasp_primitive.py``), *not* the paper's human NinaPro primitive;
  pass ``primitive_file`` to use one made with ``primpc primitives extract --ninapro``.
* ``no_residual``: the primitive alone (abduction/thumb base then stay at the open
  posture).
* ``joint``: the paper's "No primitive" baseline, joint-space knots with the residual
  floors as std floors.
"""

from __future__ import annotations

import dataclasses
import math
import pathlib
from collections.abc import Sequence

import mujoco
import numpy as np

from primpc_drake.planning.action_space import ActionSpace, JointSpace, PrimitiveResidualSpace, actuator_ctrl_range
from primpc_drake.primitives.io import load_primitive
from primpc_drake.primitives.primitive import Primitive
from primpc_drake.tasks.base import Task
from primpc_drake.tasks.orientation import quat_conj, quat_mul, quat_to_rotvec
from primpc_drake.tasks.sensors import read, sensor_slice
from primpc_drake.tasks.space_options import (  # noqa: F401 (ACTION_SPACES re-exported)
    ACTION_SPACES,
    check_primitive_file,
    check_space_options,
)

DEFAULT_GRASP_PRIMITIVE = pathlib.Path(__file__).resolve().parents[1] / "data" / "grasp_primitive_sim.npz"


def _check_weights(owner: str, obj: object, names: Sequence[str]) -> None:
    for name in names:
        value = getattr(obj, name)
        if isinstance(value, bool) or not isinstance(value, int | float) or not (math.isfinite(value) and value >= 0):
            raise ValueError(f"{owner}.{name} must be a finite number >= 0, got {value!r}")


@dataclasses.dataclass(frozen=True)
class GraspConfig:
    """Per-step weights (1/m^2, 1/rad^2) and the lift target above the start (m)."""

    w_height: float = 10.0
    w_rot: float = 1.0
    lift_target_m: float = 0.10

    def __post_init__(self) -> None:
        _check_weights("GraspConfig", self, ("w_height", "w_rot", "lift_target_m"))


class GraspTask(Task):
    """Lift the object to ``z_0 + lift_target_m`` keeping its start orientation."""

    def __init__(self, model: mujoco.MjModel, config: GraspConfig, start_qpos: np.ndarray) -> None:
        self.config = config
        self._pos = sensor_slice(model, "object_pos")
        self._quat = sensor_slice(model, "object_quat")
        start = np.asarray(start_qpos, dtype=float)
        self.p0 = start[0:3].copy()
        self.q0 = start[3:7] / np.linalg.norm(start[3:7])
        self.z_des = float(self.p0[2] + config.lift_target_m)

    def stage_costs(self, sensordata: np.ndarray) -> np.ndarray:
        """Running cost of every step, (N, T)."""
        c = self.config
        z = read(sensordata, self._pos)[..., 2]
        error = quat_to_rotvec(quat_mul(quat_conj(self.q0), read(sensordata, self._quat)))
        return c.w_height * (z - self.z_des) ** 2 + c.w_rot * np.sum(error**2, axis=-1)

    def running_cost(self, state: np.ndarray, sensordata: np.ndarray, control: np.ndarray) -> np.ndarray:
        return self.stage_costs(sensordata).sum(axis=-1)


@dataclasses.dataclass(frozen=True)
class GraspOptions:
    """Everything ``primpc sim grasp`` can be told (``task_options``); units in the names.

    Floors as the paper's: residual (or joint) 1.0 / 0.1 rad, primitive coefficients
    1.0 / 0.3 times each coefficient's range in the extraction data.
    """

    w_height: float = GraspConfig.w_height
    w_rot: float = GraspConfig.w_rot
    lift_target_m: float = GraspConfig.lift_target_m
    success_lift_m: float = 0.05  # metrics: lowest point of the prism this far above the table
    action_space: str = "primitive"
    primitive_file: str = ""
    residual_explore_rad: float = 1.0
    residual_refine_rad: float = 0.1
    coef_explore_scale: float = 1.0
    coef_refine_scale: float = 0.3
    absorb_clamp: bool = False  # off: a closed grasp latches (tasks.space_options)

    def __post_init__(self) -> None:
        check_space_options("GraspOptions", self)
        _check_weights("GraspOptions", self, ("w_height", "w_rot", "lift_target_m", "success_lift_m"))
        if not self.success_lift_m > 0:
            raise ValueError(f"GraspOptions.success_lift_m must be > 0, got {self.success_lift_m!r}")

    def task_config(self) -> GraspConfig:
        return GraspConfig(w_height=self.w_height, w_rot=self.w_rot, lift_target_m=self.lift_target_m)

    def check_files(self) -> None:
        """The primitive file these options would load (``registry.check_task_options``)."""
        check_primitive_file(self, DEFAULT_GRASP_PRIMITIVE)


def load_grasp_primitive(path: str | pathlib.Path = "") -> Primitive:
    """The grasp primitive at ``path`` (empty: the shipped simulated one)."""
    return load_primitive(path or DEFAULT_GRASP_PRIMITIVE)


def grasp_hand_space(joint_names: Sequence[str], ctrl_low: np.ndarray, ctrl_high: np.ndarray,
                     q_fill: np.ndarray, options: GraspOptions) -> ActionSpace:
    """The hand action space of ``options`` over the actuators ``joint_names``.

    ``q_fill`` (n,): the mean command of joints the primitive does not span (the open
    posture). A primitive over a joint that is not among ``joint_names`` is refused.
    """
    floors = (options.residual_explore_rad, options.residual_refine_rad)
    if options.action_space == "joint":
        return JointSpace(ctrl_low, ctrl_high, sigma_explore=floors[0], sigma_refine=floors[1])
    primitive = load_grasp_primitive(options.primitive_file)
    try:
        embedded = primitive.embedded(tuple(joint_names), np.asarray(q_fill, dtype=float))
    except ValueError as exc:
        raise ValueError(f"grasp primitive {options.primitive_file or DEFAULT_GRASP_PRIMITIVE}: {exc}") from None
    return PrimitiveResidualSpace(embedded, ctrl_low, ctrl_high, residual=options.action_space == "primitive",
                                  residual_floors=floors,
                                  coef_floor_scale=(options.coef_explore_scale, options.coef_refine_scale),
                                  absorb_clamp=options.absorb_clamp)


def make_grasp(model: mujoco.MjModel, options: GraspOptions = GraspOptions(),
               keyframe: str = "open") -> tuple[GraspTask, ActionSpace]:
    """(GraspTask, action space) on the twin ``model`` of the grasp scene."""
    key = model.key(keyframe)
    task = GraspTask(model, options.task_config(), key.qpos.copy())
    low, high = actuator_ctrl_range(model)
    names = tuple(model.actuator(i).name for i in range(model.nu))
    return task, grasp_hand_space(names, low, high, np.clip(key.ctrl, low, high), options)
