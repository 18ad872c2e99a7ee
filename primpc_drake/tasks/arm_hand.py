"""Arm + hand reach-grasp-transport (paper eq. l_arm-hand).

Running cost per simulated step:

    w_world_pos ||p - p_tgt||^2 + w_world_rot ||e_W||^2
      + w_ee_pos ||p_rel - p_rel_des||^2 + w_ee_rot ||e_EE||^2

* World term: p the object position, p_tgt = p_0 + (target_dx_m, target_dy_m,
  target_dz_m) (default: 20 cm sideways, 10 cm up); e_W the rotation error to the start
  orientation (the prism should arrive upright).
* Wrist term: the object pose in the palm (wrist) body frame -- sensors ``wrist_pos`` /
  ``wrist_quat`` -- ``p_rel = R_palm^T (p - p_palm)``,
  ``q_rel = q_palm^-1 q``, against a desired grasp configuration: the designed
  fingertip grasp of the hand scene (``arm_hand_task_scene.designed_grasp_in_palm``).
  Far from the object it pulls the hand to it (reach); at the object it asks for that
  grasp; once held it is satisfied and the world term moves the hand (transport).
  Nothing in the cost or the action space sequences these stages.
* Orientation errors are rotation angles (rad). With ``symmetric_orientation`` (default)
  each is the smallest over the prism's 12 symmetries (6 turns of 60 deg about its
  axis, each optionally flipped end over end): a hexagonal prism turned by 60 deg *is*
  the same pose, and insisting on one of the 12 would make the hand twist for nothing.
  Off, the error is to the one desired orientation -- the symmetric copy nearest the
  start is picked once, so the default target is never a gratuitous half turn.

The paper gives no weights; ours (10 / 0.5 for position / rotation, both terms) make
one centimetre of position error cost as much as ~2.6 deg of rotation error, and give
the two terms equal say.

Constraint (``floor_constraint``): the object touching the floor (it fell off the
table) rejects the rollout.

Action space: ``ArmHandSpace`` -- each knot is the hand latent (the grasp primitive +
residual over the 16 hand actuators, as in the grasp task) plus a desired palm
position (m) and orientation (rotation vector about the home palm orientation, rad;
slerped between knots). The twin moves the palm through the mocap weld
(``models.arm_hand_task_scene`` documents how plant and twin treat the arm); the 7
Panda ctrl entries are held at the home posture by :class:`ActuatorSubsetSpace` (their
actuators have no gain). The paper uses N = 500 samples here (``NUM_SAMPLES``).
"""

from __future__ import annotations

import dataclasses
import math

import mujoco
import numpy as np

from primpc_drake.models.arm_hand_task_scene import designed_grasp_in_palm
from primpc_drake.models.grasp_scene import OPEN_POSTURE
from primpc_drake.models.hand_scene import HAND_PREFIX
from primpc_drake.planning.action_space import CTRL, ActionSpace, ArmHandSpace, actuator_ctrl_range
from primpc_drake.planning.spline import Interpolation
from primpc_drake.planning.validation import frozen_copy
from primpc_drake.tasks.base import Task
from primpc_drake.tasks.grasp import GraspOptions, check_space_options, grasp_hand_space
from primpc_drake.tasks.grasp_metrics import object_vertices_body, rotate, table_top_z
from primpc_drake.tasks.orientation import quat_conj, quat_mul
from primpc_drake.tasks.sensors import read, sensor_slice

NUM_SAMPLES = 500  # paper Sec. III-E: more candidates for the larger latent


def prism_symmetries() -> np.ndarray:
    """(12, 4) body-frame rotations mapping the hexagonal prism onto itself."""
    out = []
    for flip in (np.array([1.0, 0.0, 0.0, 0.0]), np.array([0.0, 1.0, 0.0, 0.0])):  # identity, 180 deg about x
        for k in range(6):
            half = math.radians(60.0 * k) / 2
            out.append(quat_mul(np.array([math.cos(half), 0.0, 0.0, math.sin(half)]), flip))
    return np.array(out)


def rotation_angle(quat: np.ndarray) -> np.ndarray:
    """Angle (rad, in [0, pi]) of each unit quaternion (..., 4)."""
    q = np.asarray(quat, dtype=float)
    return 2.0 * np.arctan2(np.linalg.norm(q[..., 1:], axis=-1), np.abs(q[..., 0]))


def orientation_error(q_des: np.ndarray, q: np.ndarray, symmetries: np.ndarray | None) -> np.ndarray:
    """Angle (rad) of ``q_des^-1 q``, or its minimum over ``q S_k`` for symmetries S_k (K, 4)."""
    error = quat_mul(quat_conj(q_des), q)
    if symmetries is None:
        return rotation_angle(error)
    return rotation_angle(quat_mul(error[..., None, :], symmetries)).min(axis=-1)


@dataclasses.dataclass(frozen=True)
class ArmHandConfig:
    """Per-step weights (1/m^2, 1/rad^2), the target offset (m) and switches."""

    w_world_pos: float = 10.0
    w_world_rot: float = 0.5
    w_ee_pos: float = 10.0
    w_ee_rot: float = 0.5
    target_dx_m: float = 0.0
    target_dy_m: float = -0.20
    target_dz_m: float = 0.10
    symmetric_orientation: bool = True
    floor_constraint: bool = True

    def __post_init__(self) -> None:
        for name in ("w_world_pos", "w_world_rot", "w_ee_pos", "w_ee_rot"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int | float) or not (math.isfinite(value) and value >= 0):
                raise ValueError(f"ArmHandConfig.{name} must be a finite number >= 0, got {value!r}")
        for name in ("target_dx_m", "target_dy_m", "target_dz_m"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
                raise ValueError(f"ArmHandConfig.{name} must be a finite number, got {value!r}")

    @property
    def target_offset_m(self) -> np.ndarray:
        return np.array([self.target_dx_m, self.target_dy_m, self.target_dz_m])


class ArmHandTask(Task):
    """Bring the object to ``p_0 + target offset`` by whatever reaching and grasping it takes.

    ``grasp_in_palm``: (position (3,) m, quaternion (4,)) of the desired object pose in
    the palm frame.
    """

    def __init__(self, model: mujoco.MjModel, config: ArmHandConfig, start_qpos: np.ndarray,
                 grasp_in_palm: tuple[np.ndarray, np.ndarray]) -> None:
        self.config = config
        self._pos = sensor_slice(model, "object_pos")
        self._quat = sensor_slice(model, "object_quat")
        # The palm body frame (the weld's), not the base scene's inertial-frame palm sensors.
        self._palm_pos = sensor_slice(model, "wrist_pos")
        self._palm_quat = sensor_slice(model, "wrist_quat")
        self.violating_contacts = (sensor_slice(model, "object_floor_contact"),) if config.floor_constraint else ()
        start = np.asarray(start_qpos, dtype=float)
        self.p0 = start[0:3].copy()
        self.q0 = start[3:7] / np.linalg.norm(start[3:7])
        self.target_pos = self.p0 + config.target_offset_m
        self.symmetries = prism_symmetries()
        rel_pos, rel_quat = (np.asarray(a, dtype=float) for a in grasp_in_palm)
        if rel_pos.shape != (3,) or rel_quat.shape != (4,) or not np.linalg.norm(rel_quat) > 0:
            raise ValueError(f"grasp_in_palm must be (position (3,), nonzero quaternion (4,)), got {rel_pos}, {rel_quat}")
        self.grasp_pos = rel_pos
        self.grasp_quat = rel_quat / np.linalg.norm(rel_quat)
        self._rotation_symmetries = self.symmetries if config.symmetric_orientation else None
        self._start_palm: tuple[np.ndarray, np.ndarray] | None = None

    def canonicalise_grasp(self, palm_quat: np.ndarray) -> None:
        """Pick, among the symmetric copies of the desired grasp orientation, the one nearest
        the start's relative orientation (matters only without ``symmetric_orientation``)."""
        rel = quat_mul(quat_conj(np.asarray(palm_quat, dtype=float)), self.q0)
        copies = quat_mul(self.grasp_quat, self.symmetries)  # q_des S_k: the same physical grasp
        self.grasp_quat = copies[int(np.argmin(orientation_error(copies, rel, None)))]

    def error_terms(self, sensordata: np.ndarray) -> dict[str, np.ndarray]:
        """(N, T) squared error terms: world position / rotation, wrist position / rotation."""
        pos, quat = read(sensordata, self._pos), read(sensordata, self._quat)
        palm_pos, palm_quat = read(sensordata, self._palm_pos), read(sensordata, self._palm_quat)
        rel_pos = rotate(quat_conj(palm_quat), pos - palm_pos)
        rel_quat = quat_mul(quat_conj(palm_quat), quat)
        sym = self._rotation_symmetries
        return {
            "world_pos": np.sum((pos - self.target_pos) ** 2, axis=-1),
            "world_rot": orientation_error(self.q0, quat, sym) ** 2,
            "ee_pos": np.sum((rel_pos - self.grasp_pos) ** 2, axis=-1),
            "ee_rot": orientation_error(self.grasp_quat, rel_quat, sym) ** 2,
        }

    def stage_costs(self, sensordata: np.ndarray) -> np.ndarray:
        c = self.config
        e = self.error_terms(sensordata)
        return (c.w_world_pos * e["world_pos"] + c.w_world_rot * e["world_rot"]
                + c.w_ee_pos * e["ee_pos"] + c.w_ee_rot * e["ee_rot"])

    def running_cost(self, state: np.ndarray, sensordata: np.ndarray, control: np.ndarray) -> np.ndarray:
        return self.stage_costs(sensordata).sum(axis=-1)


@dataclasses.dataclass(frozen=True, eq=False)
class ActuatorSubsetSpace(ActionSpace):
    """An inner ctrl-only space driving actuators ``indices`` of ``nu``; the others hold ``fill``.

    Here: the hand space over the 16 Allegro actuators of the 23-actuator arm-hand
    model, the Panda's (gainless) actuators held at their home values.
    """

    inner: ActionSpace
    indices: tuple[int, ...]
    fill: np.ndarray
    ctrl_low: np.ndarray
    ctrl_high: np.ndarray
    latent_low: np.ndarray = dataclasses.field(init=False)
    latent_high: np.ndarray = dataclasses.field(init=False)

    def __post_init__(self) -> None:
        owner = "ActuatorSubsetSpace"
        if not isinstance(self.inner, ActionSpace) or self.inner.control_spec != CTRL:
            raise ValueError(f"{owner}.inner must be an ActionSpace over actuator ctrl only")
        low, high = np.asarray(self.ctrl_low, dtype=float), np.asarray(self.ctrl_high, dtype=float)
        fill = np.asarray(self.fill, dtype=float)
        if low.ndim != 1 or low.shape != high.shape or fill.shape != low.shape:
            raise ValueError(f"{owner}: ctrl_low, ctrl_high, fill must be (nu,) alike, got {low.shape}, {high.shape}, {fill.shape}")
        indices = tuple(int(i) for i in self.indices)
        if len(indices) != self.inner.ncontrol or len(set(indices)) != len(indices) or not all(0 <= i < low.size for i in indices):
            raise ValueError(f"{owner}.indices must be {self.inner.ncontrol} distinct actuator indices < {low.size}, got {indices}")
        if not np.all((low <= fill) & (fill <= high)):
            raise ValueError(f"{owner}.fill must lie within ctrl_low..ctrl_high")
        for name, value in (("indices", indices), ("fill", frozen_copy(fill)), ("ctrl_low", frozen_copy(low)),
                            ("ctrl_high", frozen_copy(high)), ("latent_low", self.inner.latent_low),
                            ("latent_high", self.inner.latent_high)):
            object.__setattr__(self, name, value)

    @property
    def dim(self) -> int:
        return self.inner.dim

    @property
    def ncontrol(self) -> int:
        return self.fill.size

    def decode(self, latent: np.ndarray) -> np.ndarray:
        inner = self.inner.decode(latent)
        out = np.broadcast_to(self.fill, inner.shape[:-1] + (self.fill.size,)).copy()
        out[..., list(self.indices)] = inner
        return out

    def floors(self) -> tuple[np.ndarray, np.ndarray]:
        return self.inner.floors()

    def project(self, latent: np.ndarray) -> np.ndarray:
        return self.inner.project(latent)

    def continue_latent(self, latent: np.ndarray, elapsed_s: np.ndarray) -> np.ndarray:
        return self.inner.continue_latent(latent, elapsed_s)

    def latent_from_control(self, control: np.ndarray) -> np.ndarray:
        u = np.asarray(control, dtype=float)
        if u.shape != (self.ncontrol,):
            raise ValueError(f"control must have shape ({self.ncontrol},), got {u.shape}")
        return self.inner.latent_from_control(u[list(self.indices)])

    def interpolate(self, knots: np.ndarray, knot_times_s: np.ndarray, query_times_s: np.ndarray,
                    kind: Interpolation | str) -> np.ndarray:
        return self.inner.interpolate(knots, knot_times_s, query_times_s, kind)


@dataclasses.dataclass(frozen=True)
class ArmHandOptions:
    """Everything ``primpc sim arm-hand`` can be told (``task_options``); units in the names.

    Hand floors as the grasp task's (paper); end-effector floors our choice (the paper
    lists none): position 5 cm / 5 mm, rotation 0.3 / 0.03 rad. The palm position is
    boxed to ``workspace_*`` (m, world) -- z from ``workspace_above_table_m`` above the
    table top, so the palm cannot be sampled into the table.
    """

    w_world_pos: float = ArmHandConfig.w_world_pos
    w_world_rot: float = ArmHandConfig.w_world_rot
    w_ee_pos: float = ArmHandConfig.w_ee_pos
    w_ee_rot: float = ArmHandConfig.w_ee_rot
    target_dx_m: float = ArmHandConfig.target_dx_m
    target_dy_m: float = ArmHandConfig.target_dy_m
    target_dz_m: float = ArmHandConfig.target_dz_m
    symmetric_orientation: bool = True
    floor_constraint: bool = True
    success_radius_m: float = 0.03  # metrics: paper's 3 cm
    lift_m: float = 0.02  # metrics: clearance that counts as grasped and lifted
    action_space: str = "primitive"
    primitive_file: str = ""
    residual_explore_rad: float = 1.0
    residual_refine_rad: float = 0.1
    coef_explore_scale: float = 1.0
    coef_refine_scale: float = 0.3
    absorb_clamp: bool = False  # as the grasp's (tasks.space_options)
    ee_pos_explore_m: float = 0.05
    ee_pos_refine_m: float = 0.005
    ee_rot_explore_rad: float = 0.3
    ee_rot_refine_rad: float = 0.03
    workspace_x_min_m: float = 0.25
    workspace_x_max_m: float = 0.85
    workspace_y_min_m: float = -0.40
    workspace_y_max_m: float = 0.40
    workspace_above_table_m: float = 0.05
    workspace_top_m: float = 0.80

    def __post_init__(self) -> None:
        check_space_options("ArmHandOptions", self)
        self.task_config()  # validates the cost fields, naming ArmHandConfig's
        for name in ("success_radius_m", "lift_m", "ee_pos_explore_m", "ee_pos_refine_m", "ee_rot_explore_rad",
                     "ee_rot_refine_rad", "workspace_above_table_m", "workspace_top_m"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int | float) or not (math.isfinite(value) and value > 0):
                raise ValueError(f"ArmHandOptions.{name} must be a finite number > 0, got {value!r}")
        for axis in ("x", "y"):
            low, high = getattr(self, f"workspace_{axis}_min_m"), getattr(self, f"workspace_{axis}_max_m")
            if not all(isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v) for v in (low, high)) \
                    or not low < high:
                raise ValueError(f"ArmHandOptions.workspace_{axis}_min_m must be < workspace_{axis}_max_m "
                                 f"(finite numbers), got {low!r}, {high!r}")

    def task_config(self) -> ArmHandConfig:
        return ArmHandConfig(
            w_world_pos=self.w_world_pos, w_world_rot=self.w_world_rot, w_ee_pos=self.w_ee_pos,
            w_ee_rot=self.w_ee_rot, target_dx_m=self.target_dx_m, target_dy_m=self.target_dy_m,
            target_dz_m=self.target_dz_m, symmetric_orientation=self.symmetric_orientation,
            floor_constraint=self.floor_constraint)

    def check_files(self) -> None:
        """The primitive file these options would load (``registry.check_task_options``)."""
        self.hand_options().check_files()

    def hand_options(self) -> GraspOptions:
        return GraspOptions(action_space=self.action_space, primitive_file=self.primitive_file,
                            residual_explore_rad=self.residual_explore_rad, residual_refine_rad=self.residual_refine_rad,
                            coef_explore_scale=self.coef_explore_scale, coef_refine_scale=self.coef_refine_scale,
                            absorb_clamp=self.absorb_clamp)


def prism_size_from_model(model: mujoco.MjModel) -> tuple[float, float]:
    """(across-flats, length) in m of the ``object`` prism mesh (flats normal to body x)."""
    vertices = object_vertices_body(model)
    extent = vertices.max(axis=0) - vertices.min(axis=0)
    return float(extent[0]), float(extent[2])


def make_arm_hand(model: mujoco.MjModel, options: ArmHandOptions = ArmHandOptions(),
                  keyframe: str = "home") -> tuple[ArmHandTask, ArmHandSpace]:
    """(ArmHandTask, ArmHandSpace) on the twin ``model`` (``models.arm_hand_task_scene``)."""
    key = model.key(keyframe)
    if model.nmocap != 1:
        raise ValueError(f"the arm-hand twin needs exactly one mocap body (ee_target), the model has {model.nmocap}")
    task = ArmHandTask(model, options.task_config(), key.qpos.copy(), designed_grasp_in_palm(*prism_size_from_model(model)))
    task.canonicalise_grasp(key.mquat[0:4])
    low, high = actuator_ctrl_range(model)
    names = [model.actuator(i).name for i in range(model.nu)]
    hand = [i for i, n in enumerate(names) if n.startswith(HAND_PREFIX)]
    fill = np.clip(key.ctrl, low, high)
    hand_fill = np.clip(np.asarray(OPEN_POSTURE, dtype=float), low[hand], high[hand])
    hand_space = grasp_hand_space([names[i] for i in hand], low[hand], high[hand], hand_fill, options.hand_options())
    subset = ActuatorSubsetSpace(hand_space, tuple(hand), fill, low, high)
    table = table_top_z(model)
    space = ArmHandSpace(
        subset,
        pos_low_m=np.array([options.workspace_x_min_m, options.workspace_y_min_m,
                            table + options.workspace_above_table_m]),
        pos_high_m=np.array([options.workspace_x_max_m, options.workspace_y_max_m, options.workspace_top_m]),
        nominal_quat_wxyz=np.array(key.mquat[0:4]),
        pos_floors_m=(options.ee_pos_explore_m, options.ee_pos_refine_m),
        rot_floors_rad=(options.ee_rot_explore_rad, options.ee_rot_refine_rad),
    )
    return task, space
