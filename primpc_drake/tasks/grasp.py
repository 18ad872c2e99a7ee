"""``grasp``: grasp the prism standing on the table and lift it (paper eq. l_grasp).

Running cost per simulated step:

    w_height (z - z_des)^2 + w_rot ||e_o||^2,   z_des = z_0 + lift_target_m

with z the object's height (m), z_0 its resting height at the start, and e_o the
rotation vector (rad) of q_0^-1 q (body frame). z_des 10 cm above the start is, like the
paper's "10 cm above the hand", an unreachable target that keeps pulling upwards. No
rollout constraint: the object starts on the table, so table contact is no drop here.
``w_height`` is 100, not the paper's 10: at 10 the few degrees of tilt from touching the
prism cost more than the first millimetres of lift, and the planner never lifts.

Scene: ``tasks.scenes.grasp_scene`` (open hand above the standing prism), keyframe
``open``. Action spaces (``GraspOptions.action_space``): ``primitive`` (the paper's
method, ``u = q_bar + Phi z + dq`` with the grasp primitive embedded over all 16
actuators: the glove-mapped flexion joints carry Phi, the abduction and thumb-base joints
get zero rows and the open posture as their mean; default primitive: the shipped
``data/grasp_primitive_sim.npz`` from scripted simulated closures, *not* the paper's
human NinaPro one -- pass ``primitive_file`` for one made with ``primpc primitives
extract --ninapro``); ``no_residual``; ``joint`` ("No primitive").

Metrics (paper Sec. III-C): success is the prism lifted at least ``success_lift_m``
(5 cm) off the table, measured as the *clearance* of its lowest vertex above the table
top, so a prism tipped onto its side is judged by how far it really is off the table.
``longest_lift_s`` tells a held lift from a flick (a prism thrown 5 cm up is back within
0.2-0.3 s); campaign reports count a lift held >= 0.5 s as *held*
(``campaigns.outcomes.GRASP_HELD_S``).
"""

from __future__ import annotations

import dataclasses
import math
import pathlib
from collections.abc import Mapping, Sequence

import mujoco
import numpy as np

from primpc_drake.core.config_checks import non_negative, positive, within
from primpc_drake.core.mujoco_model import actuator_ctrl_range
from primpc_drake.core.mujoco_sensors import read, sensor_slice
from primpc_drake.core.quaternions import quat_conj, quat_mul, quat_to_rotvec
from primpc_drake.core.time_series import checked_log, unique_times
from primpc_drake.planning.action_spaces import ActionSpace
from primpc_drake.planning.task import Task
from primpc_drake.primitives.io import load_primitive
from primpc_drake.primitives.primitive import Primitive
from primpc_drake.scenes.scene_checks import MAX_OFFSET_M
from primpc_drake.tasks.action_space_options import (
    HandSpaceOptions,
    check_primitive_file,
    make_hand_space,
)
from primpc_drake.tasks.prism_geometry import (
    object_vertices_body,
    prism_clearance,
    table_top_z,
)
from primpc_drake.tasks.scenes import grasp_scene
from primpc_drake.tasks.task_entry import TaskEntry, options_into

DEFAULT_GRASP_PRIMITIVE = pathlib.Path(__file__).resolve().parents[1] / "data" / "grasp_primitive_sim.npz"


@dataclasses.dataclass(frozen=True)
class GraspOptions(HandSpaceOptions):
    """Everything ``primpc sim grasp`` can be told (``task_options``); units in the names.
    The task reads it as its ``config``.

    Weights per step (1/m^2, 1/rad^2) and the lift target above the start (m). Residual
    (or joint) floors 0.3 / 0.03 rad rather than the paper's 1.0 / 0.1, which knock the
    standing prism over more often; coefficient floors as the paper's, 1.0 / 0.3 times
    each coefficient's range in the extraction data.
    """

    w_height: float = 100.0
    w_rot: float = 1.0
    lift_target_m: float = 0.10
    success_lift_m: float = 0.05  # metrics: lowest point of the prism this far above the table
    residual_explore_rad: float = 0.3
    residual_refine_rad: float = 0.03
    # HandSpaceOptions: action_space, primitive_file, floors; absorb_clamp off: a closed
    # grasp latches (tasks.action_space_options).

    def check(self) -> None:
        super().check()
        non_negative(self, "w_height", "w_rot")
        positive(self, "success_lift_m")
        for name in ("lift_target_m", "success_lift_m"):  # the fingers lift no higher than they reach
            within(self, name, 0.0, MAX_OFFSET_M, "m (the hand's reach)")

    def check_files(self) -> None:
        """The primitive file these options would load (``registry.check_task_options``)."""
        check_primitive_file(self, DEFAULT_GRASP_PRIMITIVE)


class GraspTask(Task):
    """Lift the object to ``z_0 + lift_target_m`` keeping its start orientation."""

    def __init__(self, model: mujoco.MjModel, config: GraspOptions, start_qpos: np.ndarray) -> None:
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


def load_grasp_primitive(path: str | pathlib.Path = "") -> Primitive:
    """The grasp primitive at ``path`` (empty: the shipped simulated one)."""
    return load_primitive(path or DEFAULT_GRASP_PRIMITIVE)


def grasp_hand_space(
    joint_names: Sequence[str],
    ctrl_low: np.ndarray,
    ctrl_high: np.ndarray,
    q_fill: np.ndarray,
    options: HandSpaceOptions,
) -> ActionSpace:
    """The hand action space of ``options`` (its ``HandSpaceOptions`` fields; the grasp
    primitive unless ``primitive_file``) over the actuators ``joint_names``.

    ``q_fill`` (n,): the mean command of joints the primitive does not span (the open
    posture). A primitive over a joint that is not among ``joint_names`` is refused.
    """

    def embedded() -> Primitive:
        try:
            return load_grasp_primitive(options.primitive_file).embedded(
                tuple(joint_names), np.asarray(q_fill, dtype=float)
            )
        except ValueError as exc:
            raise ValueError(f"grasp primitive {options.primitive_file or DEFAULT_GRASP_PRIMITIVE}: {exc}") from None

    return make_hand_space(options, ctrl_low, ctrl_high, embedded)


def make_grasp(
    model: mujoco.MjModel, options: GraspOptions = GraspOptions(), keyframe: str = "open"
) -> tuple[GraspTask, ActionSpace]:
    """(GraspTask, action space) on the twin ``model`` of the grasp scene."""
    key = model.key(keyframe)
    task = GraspTask(model, options, key.qpos.copy())
    low, high = actuator_ctrl_range(model)
    names = tuple(model.actuator(i).name for i in range(model.nu))
    return task, grasp_hand_space(names, low, high, np.clip(key.ctrl, low, high), options)


@dataclasses.dataclass(frozen=True)
class GraspMetrics:
    success: bool
    lift_time_s: float | None  # first time the success condition held (its start)
    max_clearance_m: float
    final_clearance_m: float
    longest_lift_s: float  # longest stretch with clearance >= success_lift_m
    max_tilt_deg: float  # largest orientation error from the start
    final_tilt_deg: float

    def as_dict(self) -> dict:
        return dataclasses.asdict(self)


def grasp_metrics(
    time_s: np.ndarray,
    clearance_m: np.ndarray,
    tilt_rad: np.ndarray | None = None,
    success_lift_m: float = 0.05,
    min_hold_s: float = 0.0,
) -> GraspMetrics:
    """Metrics of one trial from samples of time (s), clearance (m) and tilt (rad).

    A lift *stretch* runs from a sample with clearance >= ``success_lift_m`` to the
    last consecutive such sample; its duration is last - first sample time. Success: a
    stretch of at least ``min_hold_s``.
    """
    tilt = np.zeros(np.shape(time_s)) if tilt_rad is None else tilt_rad
    t, c, tilt = checked_log(time_s, clearance_m=clearance_m, tilt_rad=tilt)
    if not (math.isfinite(success_lift_m) and success_lift_m > 0 and math.isfinite(min_hold_s) and min_hold_s >= 0):
        raise ValueError(f"need success_lift_m > 0 and min_hold_s >= 0, got {success_lift_m!r}, {min_hold_s!r}")
    lifted = c >= success_lift_m
    edges = np.diff(np.concatenate(([0], lifted.astype(int), [0])))
    starts, stops = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1) - 1
    durations = t[stops] - t[starts]
    qualifying = np.flatnonzero(durations >= min_hold_s - 1e-12)
    return GraspMetrics(
        success=bool(qualifying.size),
        lift_time_s=float(t[starts[qualifying[0]]]) if qualifying.size else None,
        max_clearance_m=float(c.max()),
        final_clearance_m=float(c[-1]),
        longest_lift_s=float(durations.max()) if durations.size else 0.0,
        max_tilt_deg=float(np.degrees(tilt.max())),
        final_tilt_deg=float(np.degrees(tilt[-1])),
    )


def tilt_from_start(quat: np.ndarray) -> np.ndarray:
    """(T,) rotation angle (rad) of each orientation relative to the first one."""
    quat = np.asarray(quat, dtype=float)
    quat = quat / np.linalg.norm(quat, axis=-1, keepdims=True)
    return np.linalg.norm(quat_to_rotvec(quat_mul(quat_conj(quat[0]), quat)), axis=-1)


def grasp_run_metrics(
    time_s: np.ndarray, qpos: np.ndarray, model: mujoco.MjModel, options: Mapping[str, object]
) -> dict:
    """Registry adapter: grasp metrics of a run from the plant's logged qpos (object at qpos[0:7])."""

    opts = options_into(GraspOptions, options, "task 'grasp'")
    time_s, qpos = unique_times(time_s, qpos)
    clearance = prism_clearance(qpos[:, 0:3], qpos[:, 3:7], object_vertices_body(model), table_top_z(model))
    metrics = grasp_metrics(time_s, clearance, tilt_from_start(qpos[:, 3:7]), opts.success_lift_m).as_dict()
    metrics["height_gain_m"] = float(qpos[-1, 2] - qpos[0, 2])
    return metrics


def grasp_summary(task: Mapping[str, object]) -> str:
    """A grasp in words: lifted (and when), how long held up, the lift height."""
    lift = f"max clearance {round(1e3 * task['max_clearance_m'])} mm, final {round(1e3 * task['final_clearance_m'])} mm"
    if not task["success"]:
        return f"not lifted ({lift})"
    return f"lifted at {task['lift_time_s']:.2f} s, held up {task['longest_lift_s']:.2f} s ({lift})"


TASK = TaskEntry(
    "grasp",
    grasp_scene,
    "open",
    make_grasp,
    "lift the prism off the table from an open hand (grasp primitive + residual; paper Sec. III-C)",
    metrics=grasp_run_metrics,
    options=GraspOptions,
    summary=grasp_summary,
)
