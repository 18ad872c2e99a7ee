"""``arm-hand``: reach, grasp and carry the prism with the Panda + Allegro (paper eq. l_arm-hand).

Running cost per simulated step:

    w_world_pos ||p - p_tgt||^2 + w_world_height (p_z - p_tgt,z)^2 + w_world_rot ||e_W||^2
      + w_ee_pos ||p_rel - p_rel_des||^2 + w_ee_rot ||e_EE||^2 + w_tips sum_f gap_f^2
      + w_drop [carried prism on the table]

The paper's cost is the world and wrist terms alone (:func:`paper_options`: the terms
marked "ours" at 0, the twin's palm at its plain weld); :class:`ArmHandOptions`, what
``primpc sim arm-hand`` runs, adds the ones that keep the prism held on its way to the
target (``campaigns/arm_hand.yaml`` states them in full).

* World term: p the object position, p_tgt = p_0 + (target_dx_m, target_dy_m,
  target_dz_m) (default: 20 cm sideways, 10 cm up); e_W the rotation error to the start
  orientation (the prism should arrive upright).
* Wrist term: the object pose in the palm frame (sensors ``wrist_pos`` / ``wrist_quat``)
  against the designed fingertip grasp (``arm_hand_task_scene.designed_grasp_in_palm``).
  Far from the object it pulls the hand to it (reach); at the object it asks for that
  grasp; once held it is satisfied and the world term moves the hand (transport).
  Nothing in the cost or the action space sequences these stages.
* Fingertip term (ours, ``w_tips``): gap_f the distance from fingertip f to the prism's
  surface (a cylinder of radius AF/2 and its length; 0 on or inside it). With the
  paper's terms alone closing the fingers changes no cost until the prism moves with the
  palm, so the hand hovers above the prism without touching it. ``tips_gate_m`` > 0
  scales it by exp(-||p_rel - p_rel_des||^2 / gate^2), so that it counts only as the
  palm nears its grasp pose: ungated, curling the fingers in the air above or beside the
  prism pays. ``tips_to_contacts`` measures each tip's distance to its contact of the
  designed grasp (``arm_hand_task_scene.designed_contacts_in_object``: side flats,
  mid-height, thumb opposite; the nearest copy under the prism's symmetries) instead: a
  tip resting on the prism's top touches the surface but holds nothing.
* Height term (ours, ``w_world_height``): an extra weight on the vertical part of the
  world position error. Lifting in a grasp that is not the designed one tilts the prism,
  and at the paper's weights the tilt terms outweigh the lift (as in the grasp task), so
  the planner keeps it on the table.
* Twin and constraint options (ours): ``twin_follows_law`` shapes each rollout's palm
  targets as the plant's impedance law shapes its desired pose (``Task.rollout_controls``),
  ``tip_limit_deg`` rejects rollouts that tip the standing prism past it,
  ``drop_constraint`` rejects rollouts that put a carried prism back on the table (the
  hand tasks' drop constraint, armed once it is lifted), ``w_drop`` charges each such
  rollout step instead (the same rule as a cost, so that a slip the twin predicts for
  every candidate still leaves them ranked).
* Orientation errors are rotation angles (rad); with ``symmetric_orientation`` each is
  the smallest over the prism's 12 symmetries, since a hexagonal prism turned by 60 deg
  *is* the same pose.

The paper gives no weights; ours (10 / 0.5 for position / rotation, both terms) make one
centimetre cost as much as ~2.6 deg. Constraint (``floor_constraint``): the object
touching the floor (it fell off the table) rejects the rollout. Action space:
``ArmHandSpace`` -- the hand latent (grasp primitive + residual, as in the grasp task)
plus a desired palm position (m) and orientation (rotation vector about the home palm
orientation, rad), whose sampling noise ``ee_knot_correlation`` may carry from knot to
knot (smooth palm paths); the twin moves the palm through the mocap weld, the 7 Panda
ctrl entries are held at home by ``ActuatorSubsetSpace``. The paper uses N = 500 here
(``NUM_SAMPLES``).

Metrics (paper Sec. III-E), over the samples before the object reaches the floor:
*success* (the object centre within ``success_radius_m`` of the target), *lifted* (its
lowest point ``lift_m`` above the table top), *dropped after lift* (lifted, never
successful, and later back on the table or on the floor), *completed* (successful and
never back on the table or the floor from then to the end of the run: at the target,
held, not dropped).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping

import mujoco
import numpy as np

from primpc_drake.core.allegro_hand import FINGERS, HAND_PREFIX
from primpc_drake.core.config_checks import increasing, non_negative, positive, probability
from primpc_drake.core.mujoco_model import actuator_ctrl_range
from primpc_drake.core.mujoco_sensors import any_contact, read, sensor_slice
from primpc_drake.core.quaternions import quat_conj, quat_mul, rotate
from primpc_drake.planning.action_spaces import ActuatorSubsetSpace, ArmHandSpace
from primpc_drake.planning.rollout import state_slices
from primpc_drake.planning.task import Task
from primpc_drake.scenes.arm_hand_task_scene import designed_contacts_in_object, designed_grasp_in_palm
from primpc_drake.scenes.cartesian_impedance import CartesianImpedanceConfig, follow_targets
from primpc_drake.scenes.grasp_scene import OPEN_POSTURE
from primpc_drake.scenes.scene_checks import PANDA_REACH_M
from primpc_drake.tasks.action_space_options import HandSpaceOptions, check_primitive_file
from primpc_drake.tasks.grasp import DEFAULT_GRASP_PRIMITIVE, grasp_hand_space
from primpc_drake.tasks.prism_geometry import object_vertices_body, prism_clearance, table_top_z
from primpc_drake.tasks.scenes import arm_hand_scene
from primpc_drake.tasks.task_entry import TaskEntry, options_into

# A prism whose lowest point is this close to the table top (m) rests on it.
RESTING_CLEARANCE_M = 0.002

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
class ArmHandOptions(HandSpaceOptions):
    """Everything ``primpc sim arm-hand`` can be told (``task_options``); units in the names.
    The task reads it as its ``config``.

    Weights per step (1/m^2, 1/rad^2), the target offset (m), switches, the metrics'
    thresholds and the action space: hand floors 0.3 / 0.03 rad (the grasp task's),
    end-effector floors of our choice (the paper lists none), position 5 cm / 2 cm and
    rotation 0.3 / 0.03 rad, and the palm position boxed to ``workspace_*`` (m, world) --
    z from ``workspace_above_table_m`` above the table top, so the palm cannot be sampled
    into the table.
    """

    w_world_pos: float = 10.0
    # Extra weight on the height part of the world error (0: the paper's single term):
    # lifting a prism in an imperfect grasp tilts it, and at the paper's weights the tilt
    # costs more than the lift gains, as in the grasp task.
    w_world_height: float = 90.0
    w_world_rot: float = 0.5
    w_ee_pos: float = 10.0
    w_ee_rot: float = 0.5
    w_tips: float = 30.0
    tips_gate_m: float = 0.0
    # The fingertip term pulls each tip to its contact of the designed grasp (side faces,
    # mid-height, thumb opposite) instead of onto any part of the surface: fingers resting
    # on the prism's top cost what a grasp costs, and cannot lift it.
    tips_to_contacts: bool = True
    target_dx_m: float = 0.0
    target_dy_m: float = -0.20
    target_dz_m: float = 0.10
    symmetric_orientation: bool = True
    floor_constraint: bool = True
    # The twin's palm follows its targets as the plant's arm law shapes them (its speed and
    # acceleration limits) rather than at once: the planner then predicts the arm's lag.
    twin_follows_law: bool = True
    # A rollout may not tip the standing prism past this (deg; 0: off): knocking it over
    # on the way in leaves nothing to grasp.
    tip_limit_deg: float = 0.0
    # Once the measured prism is carried, a rollout that puts it back on the table is a
    # drop: otherwise the planner may set the prism down to grasp it again, tilted in the hand.
    drop_constraint: bool = False
    # The same rule as a cost per rollout step (0: off): when the twin predicts that every
    # candidate lets the carried prism slip onto the table, the hard constraint leaves the
    # planner nothing to rank.
    w_drop: float = 10.0
    drop_armed_above_m: float = 0.02  # the measured prism's lowest point this high arms the drop rule
    success_radius_m: float = 0.03  # metrics: paper's 3 cm
    lift_m: float = 0.02  # metrics: clearance that counts as grasped and lifted
    residual_explore_rad: float = 0.3
    residual_refine_rad: float = 0.03
    # HandSpaceOptions: action_space, primitive_file, coefficient floors; absorb_clamp off as the grasp's.
    ee_pos_explore_m: float = 0.05
    ee_pos_refine_m: float = 0.02
    ee_rot_explore_rad: float = 0.3
    ee_rot_refine_rad: float = 0.03
    # How much the palm pose's sampling noise carries from knot to knot ([0, 1); 0: the
    # paper's independent knots). Correlated noise gives smooth candidates, so the elites'
    # mean stops jumping between knots where the cost barely separates palm positions.
    ee_knot_correlation: float = 0.8
    workspace_x_min_m: float = 0.25
    workspace_x_max_m: float = 0.85
    workspace_y_min_m: float = -0.40
    workspace_y_max_m: float = 0.40
    workspace_above_table_m: float = 0.05
    workspace_top_m: float = 0.80
    # The twin's palm weld time constant (s; 0: the scene's 0.02): how much lag the
    # planner predicts for the arm, which the plant's impedance-controlled Panda has.
    twin_weld_timeconst_s: float = 0.0

    def check(self) -> None:
        super().check()
        non_negative(
            self,
            *("w_world_pos", "w_world_height", "w_world_rot", "w_ee_pos", "w_ee_rot", "w_tips", "w_drop"),
            *("tips_gate_m", "tip_limit_deg", "twin_weld_timeconst_s"),
        )
        positive(
            self,
            *("drop_armed_above_m", "success_radius_m", "lift_m", "workspace_above_table_m", "workspace_top_m"),
            *("ee_pos_explore_m", "ee_pos_refine_m", "ee_rot_explore_rad", "ee_rot_refine_rad"),
        )
        probability(self, "ee_knot_correlation")
        increasing(self, "workspace_x_min_m", "workspace_x_max_m")
        increasing(self, "workspace_y_min_m", "workspace_y_max_m")
        # Metric thresholds that mean something: a radius around the target that holds the
        # start counts every run as a success; a lift beyond the Panda's reach never happens.
        distance = float(np.linalg.norm(self.target_offset_m))
        if self.success_radius_m >= distance:
            raise ValueError(
                f"ArmHandOptions.success_radius_m must be below the target's distance from the prism's start "
                f"({distance:.3f} m), got {self.success_radius_m!r}"
            )
        if self.lift_m > PANDA_REACH_M:
            raise ValueError(
                f"ArmHandOptions.lift_m must be <= {PANDA_REACH_M} m (the Panda's reach), got {self.lift_m!r}"
            )

    @property
    def target_offset_m(self) -> np.ndarray:
        return np.array([self.target_dx_m, self.target_dy_m, self.target_dz_m])

    def check_files(self) -> None:
        """The primitive file these options would load (``registry.check_task_options``)."""
        check_primitive_file(self, DEFAULT_GRASP_PRIMITIVE)


# The paper's cost: the world and wrist terms alone, the twin's palm at its plain weld.
PAPER_TERMS = {
    "w_world_height": 0.0,
    "w_tips": 0.0,
    "w_drop": 0.0,
    "tips_to_contacts": False,
    "twin_follows_law": False,
}


def paper_options(**changes: object) -> ArmHandOptions:
    """:class:`ArmHandOptions` with the paper's cost (:data:`PAPER_TERMS`), then ``changes``."""
    return ArmHandOptions(**{**PAPER_TERMS, **changes})


class ArmHandTask(Task):
    """Bring the object to ``p_0 + target offset`` by whatever reaching and grasping it takes.

    ``grasp_in_palm``: (position (3,) m, quaternion (4,)) of the desired object pose in
    the palm frame; ``contacts_in_object`` (4, 3) m: the fingertip centres of that grasp in
    the object frame (needed with ``tips_to_contacts``).
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        config: ArmHandOptions,
        start_qpos: np.ndarray,
        grasp_in_palm: tuple[np.ndarray, np.ndarray],
        contacts_in_object: np.ndarray | None = None,
    ) -> None:
        self.config = config
        self._pos = sensor_slice(model, "object_pos")
        self._quat = sensor_slice(model, "object_quat")
        # The palm body frame (the weld's), not the base scene's inertial-frame palm sensors.
        self._palm_pos = sensor_slice(model, "wrist_pos")
        self._palm_quat = sensor_slice(model, "wrist_quat")
        self.violating_contacts = (sensor_slice(model, "object_floor_contact"),) if config.floor_constraint else ()
        self._table_contact = sensor_slice(model, "object_table_contact")
        self._vertices = object_vertices_body(model)
        self._table_z = table_top_z(model)
        start = np.asarray(start_qpos, dtype=float)
        self.p0 = start[0:3].copy()
        self.q0 = start[3:7] / np.linalg.norm(start[3:7])
        self.target_pos = self.p0 + config.target_offset_m
        self.symmetries = prism_symmetries()
        rel_pos, rel_quat = (np.asarray(a, dtype=float) for a in grasp_in_palm)
        if rel_pos.shape != (3,) or rel_quat.shape != (4,) or not np.linalg.norm(rel_quat) > 0:
            raise ValueError(
                f"grasp_in_palm must be (position (3,), nonzero quaternion (4,)), got {rel_pos}, {rel_quat}"
            )
        self.grasp_pos = rel_pos
        self.grasp_quat = rel_quat / np.linalg.norm(rel_quat)
        self._rotation_symmetries = self.symmetries if config.symmetric_orientation else None
        self._tips = [sensor_slice(model, f"{finger}_tip_pos") for finger in FINGERS]
        af, length = prism_size_from_model(model)
        self.prism_radius_m, self.prism_half_length_m = af / 2, length / 2
        if config.tips_to_contacts:
            contacts = np.asarray(contacts_in_object if contacts_in_object is not None else [], dtype=float)
            if contacts.shape != (len(FINGERS), 3):
                raise ValueError(
                    f"tips_to_contacts needs contacts_in_object (4, 3) m (ff, mf, rf, th), got {contacts.shape}"
                )
            # Every copy of the layout under the prism's symmetries is the same grasp. Rotations
            # keep lengths, so sum_f |r_f - c_kf|^2 = sum_f |r_f|^2 + sum_f |c_f|^2 - 2 sum_f r_f . c_kf
            # and the nearest copy is the one with the largest dot product: (N, T, 12), not
            # (N, T, 12, 4, 3), per planner update.
            self._contacts = np.stack([rotate(s, contacts) for s in self.symmetries])  # (12, 4, 3)
            self._contacts_sq_m2 = float(np.sum(contacts**2))
        self._start_palm: tuple[np.ndarray, np.ndarray] | None = None
        # The twin's palm weld follows its mocap target at once; the plant's arm (its
        # impedance law, the Franka's controller) follows a rate-limited copy of it.
        self._model, self._data = model, mujoco.MjData(model)
        self._qpos = state_slices(model)["qpos"]
        self._palm = int(model.body(f"{HAND_PREFIX}palm").id)
        # The law's limits, integrated at the twin's own step (2 mm off the 1 ms law over a
        # horizon, at a sixth of the cost): built once, not on every rollout batch.
        self._law = dataclasses.replace(CartesianImpedanceConfig(), period_s=model.opt.timestep)
        self._tipped = False  # the measured prism already past tip_limit_deg (then not held to it)
        self._lifted = False  # the measured prism carried (then a rollout may not set it down)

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
        ee_pos = np.sum((rel_pos - self.grasp_pos) ** 2, axis=-1)
        tips = self.tip_gaps(sensordata, pos, quat)
        gate = self.config.tips_gate_m
        if gate > 0:  # the fingertips count only as the palm nears its grasp pose
            tips = tips * np.exp(-ee_pos / gate**2)
        return {
            "world_pos": np.sum((pos - self.target_pos) ** 2, axis=-1),
            "world_height": (pos[..., 2] - self.target_pos[2]) ** 2,
            "world_rot": orientation_error(self.q0, quat, sym) ** 2,
            "ee_pos": ee_pos,
            "ee_rot": orientation_error(self.grasp_quat, rel_quat, sym) ** 2,
            "tips": tips,
            # 1 where the carried prism touches the table (the drop, as a cost: ``w_drop``)
            "set_down": any_contact(sensordata, [self._table_contact]).astype(float)
            if self._lifted
            else np.zeros(np.shape(sensordata)[:-1]),
        }

    def tip_gaps(self, sensordata: np.ndarray, pos: np.ndarray, quat: np.ndarray) -> np.ndarray:
        """Sum over the four fingertips of the squared gap (m^2) between the tip and the
        prism, taken as a cylinder of radius AF/2 and its length: 0 for a tip on (or in)
        the surface. With ``tips_to_contacts``: between each tip and its contact point of
        the designed grasp (the nearest copy under the prism's symmetries), so that
        fingers resting on the prism's top face cost more than fingers around it."""
        inverse = quat_conj(quat)
        if self.config.tips_to_contacts:
            rel = np.stack([rotate(inverse, read(sensordata, tip) - pos) for tip in self._tips], axis=-2)
            nearest = np.einsum("...fd,kfd->...k", rel, self._contacts).max(axis=-1)
            return np.maximum(np.sum(rel**2, axis=(-2, -1)) + self._contacts_sq_m2 - 2.0 * nearest, 0.0)
        total = 0.0
        for tip in self._tips:
            rel = rotate(inverse, read(sensordata, tip) - pos)
            radial = np.maximum(np.linalg.norm(rel[..., :2], axis=-1) - self.prism_radius_m, 0.0)
            axial = np.maximum(np.abs(rel[..., 2]) - self.prism_half_length_m, 0.0)
            total = total + radial**2 + axial**2
        return total

    # -- tip constraint ----------------------------------------------------------------
    def tilt_rad(self, quat: np.ndarray) -> np.ndarray:
        """Angle (rad) between the prism's axis and the vertical, either end up, (...,)."""
        q = np.asarray(quat, dtype=float)
        axis_z = 1.0 - 2.0 * (q[..., 1] ** 2 + q[..., 2] ** 2)  # world z of the body z axis
        return np.arccos(np.clip(np.abs(axis_z), 0.0, 1.0))

    @property
    def has_constraint(self) -> bool:
        c = self.config
        return bool(self.violating_contacts) or c.tip_limit_deg > 0 or c.drop_constraint

    def constraint(self, state: np.ndarray, sensordata: np.ndarray) -> np.ndarray | None:
        """The floor contact; with ``tip_limit_deg``: a rollout may not tip the prism past
        it (knocking it over on the way in), unless it is measured past it already (or
        every rollout would fail); with ``drop_constraint``: once the measured prism is
        carried, a rollout in which it touches the table is a drop (setting it down to
        grasp it again included)."""
        carried = self.config.drop_constraint and self._lifted
        contacts = [*self.violating_contacts, self._table_contact] if carried else list(self.violating_contacts)
        violated = any_contact(sensordata, contacts) if contacts else None
        limit = self.config.tip_limit_deg
        if limit > 0 and not self._tipped:
            tipped = self.tilt_rad(read(sensordata, self._quat)) > math.radians(limit)
            violated = tipped if violated is None else violated | tipped
        return violated

    def update_reference(self, time_s: float, state: np.ndarray) -> None:
        """Arm / disarm the constraints from the measured prism: tipped past the limit; carried
        (lowest point ``drop_armed_above_m`` above the table) until measured resting on it
        again (within 2 mm: a real drop, after which it must be grasped again)."""
        c = self.config
        carry = c.drop_constraint or c.w_drop > 0
        if c.tip_limit_deg <= 0 and not carry:
            return
        qpos = np.asarray(state)[self._qpos]
        quat = qpos[3:7] / np.linalg.norm(qpos[3:7])
        if c.tip_limit_deg > 0:
            self._tipped = bool(self.tilt_rad(quat) > math.radians(c.tip_limit_deg))
        if carry:
            clearance = float(prism_clearance(qpos[None, 0:3], quat[None], self._vertices, self._table_z)[0])
            if clearance >= c.drop_armed_above_m:
                self._lifted = True
            elif clearance <= RESTING_CLEARANCE_M:
                self._lifted = False

    def reference_state(self) -> tuple[bool, bool]:
        """(tipped, carried): what the constraints were armed with at the last update."""
        return self._tipped, self._lifted

    def set_reference_state(self, state: tuple[bool, bool]) -> None:
        tipped, lifted = state
        self._tipped, self._lifted = bool(tipped), bool(lifted)

    def rollout_controls(self, controls: np.ndarray, state: np.ndarray) -> np.ndarray:
        """With ``twin_follows_law``: the palm targets (the controls' last 7 entries) as the
        plant's law makes them its desired pose (speed / acceleration limits, from the
        measured palm at rest), so the weld follows what the arm will do, not the command."""
        if not self.config.twin_follows_law:
            return controls
        self._data.qpos[:] = state[self._qpos]
        mujoco.mj_kinematics(self._model, self._data)
        start = self._data.xpos[self._palm], self._data.xquat[self._palm]
        pos, quat = follow_targets(controls[..., -7:-4], controls[..., -4:], *start, self._law.period_s, self._law)
        return np.concatenate((controls[..., :-7], pos, quat), axis=-1)

    def stage_costs(self, sensordata: np.ndarray) -> np.ndarray:
        c = self.config
        e = self.error_terms(sensordata)
        return (
            c.w_world_pos * e["world_pos"]
            + c.w_world_height * e["world_height"]
            + c.w_world_rot * e["world_rot"]
            + c.w_ee_pos * e["ee_pos"]
            + c.w_ee_rot * e["ee_rot"]
            + (c.w_tips * e["tips"] if c.w_tips else 0.0)
            + c.w_drop * e["set_down"]
        )

    def running_cost(self, state: np.ndarray, sensordata: np.ndarray, control: np.ndarray) -> np.ndarray:
        return self.stage_costs(sensordata).sum(axis=-1)


def prism_size_from_model(model: mujoco.MjModel) -> tuple[float, float]:
    """(across-flats, length) in m of the ``object`` prism mesh (flats normal to body x)."""
    vertices = object_vertices_body(model)
    extent = vertices.max(axis=0) - vertices.min(axis=0)
    return float(extent[0]), float(extent[2])


def make_arm_hand(
    model: mujoco.MjModel, options: ArmHandOptions = ArmHandOptions(), keyframe: str = "home"
) -> tuple[ArmHandTask, ArmHandSpace]:
    """(ArmHandTask, ArmHandSpace) on the twin ``model`` (``scenes.arm_hand_task_scene``).
    ``options.twin_weld_timeconst_s`` > 0 is set on ``model``'s palm weld (the twin's)."""
    key = model.key(keyframe)
    if model.nmocap != 1:
        raise ValueError(f"the arm-hand twin needs exactly one mocap body (ee_target), the model has {model.nmocap}")
    if options.twin_weld_timeconst_s > 0:
        model.eq_solref[model.equality("ee_weld").id] = [options.twin_weld_timeconst_s, 1.0]
    af, length = prism_size_from_model(model)
    task = ArmHandTask(
        model,
        options,
        key.qpos.copy(),
        designed_grasp_in_palm(af, length),
        designed_contacts_in_object(af),
    )
    task.canonicalise_grasp(key.mquat[0:4])
    low, high = actuator_ctrl_range(model)
    names = [model.actuator(i).name for i in range(model.nu)]
    hand = [i for i, n in enumerate(names) if n.startswith(HAND_PREFIX)]
    fill = np.clip(key.ctrl, low, high)
    hand_fill = np.clip(np.asarray(OPEN_POSTURE, dtype=float), low[hand], high[hand])
    hand_space = grasp_hand_space([names[i] for i in hand], low[hand], high[hand], hand_fill, options)
    subset = ActuatorSubsetSpace(hand_space, tuple(hand), fill, low, high)
    table = table_top_z(model)
    space = ArmHandSpace(
        subset,
        pos_low_m=np.array(
            [options.workspace_x_min_m, options.workspace_y_min_m, table + options.workspace_above_table_m]
        ),
        pos_high_m=np.array([options.workspace_x_max_m, options.workspace_y_max_m, options.workspace_top_m]),
        nominal_quat_wxyz=np.array(key.mquat[0:4]),
        pos_floors_m=(options.ee_pos_explore_m, options.ee_pos_refine_m),
        rot_floors_rad=(options.ee_rot_explore_rad, options.ee_rot_refine_rad),
        pose_knot_correlation=options.ee_knot_correlation,
    )
    return task, space


@dataclasses.dataclass(frozen=True)
class ArmHandMetrics:
    success: bool
    success_time_s: float | None
    min_distance_m: float
    final_distance_m: float
    lifted: bool
    lift_time_s: float | None
    dropped_after_lift: bool
    floor_time_s: float | None
    completed: bool

    def as_dict(self) -> dict:
        return dataclasses.asdict(self)


def arm_hand_metrics(
    time_s: np.ndarray,
    object_pos: np.ndarray,
    target_pos: np.ndarray,
    clearance_m: np.ndarray,
    on_floor: np.ndarray,
    success_radius_m: float = 0.03,
    lift_m: float = 0.02,
    contact_m: float = RESTING_CLEARANCE_M,
) -> ArmHandMetrics:
    """Metrics of one trial from samples of time (s), object position (T, 3), the target
    (3,), clearance above the table (T,) and floor-contact flags (T,).

    ``contact_m``: a clearance at or below it counts as resting on the table again.
    """
    t = np.asarray(time_s, dtype=float)
    pos = np.asarray(object_pos, dtype=float)
    clearance = np.asarray(clearance_m, dtype=float)
    floor = np.asarray(on_floor, dtype=bool)
    target = np.asarray(target_pos, dtype=float)
    if not (
        t.ndim == clearance.ndim == floor.ndim == 1
        and pos.shape == (t.size, 3)
        and t.size == clearance.size == floor.size
    ):
        raise ValueError(
            f"need time (T,), object_pos (T, 3), clearance (T,), on_floor (T,); got {t.shape}, {pos.shape}, "
            f"{clearance.shape}, {floor.shape}"
        )
    if target.shape != (3,):
        raise ValueError(f"target_pos must be (3,), got {target.shape}")
    if t.size == 0:
        raise ValueError("time_s: empty log")
    if not (np.all(np.isfinite(t)) and np.all(np.isfinite(pos)) and np.all(np.isfinite(clearance))):
        raise ValueError("time_s / object_pos / clearance_m contain NaN or inf")
    if np.any(np.diff(t) <= 0):
        raise ValueError("time_s must be strictly increasing")
    for name, value in (("success_radius_m", success_radius_m), ("lift_m", lift_m)):
        if not (math.isfinite(value) and value > 0):
            raise ValueError(f"{name} must be finite and > 0, got {value!r}")
    # Samples before the first floor contact (at least one, so a log starting there still has numbers).
    end = max(1, int(np.argmax(floor))) if floor.any() else t.size
    distance = np.linalg.norm(pos[:end] - target, axis=1)
    reached = np.flatnonzero(distance <= success_radius_m)
    lifted = np.flatnonzero(clearance[:end] >= lift_m)
    success = bool(reached.size)
    dropped = False
    if lifted.size and not success:
        # Back on the table (or on the floor) after the first lift.
        after = np.arange(end) > lifted[0]
        dropped = bool(np.any(after & (clearance[:end] <= contact_m))) or bool(floor.any())
    # Held from the first success to the end: never resting on the table again, never on
    # the floor (the log after a floor contact is not cut here: the prism fell).
    completed = success and not floor.any() and not bool(np.any(clearance[reached[0] :] <= contact_m))
    return ArmHandMetrics(
        success=success,
        success_time_s=float(t[reached[0]]) if success else None,
        min_distance_m=float(distance.min()),
        final_distance_m=float(distance[-1]),
        lifted=bool(lifted.size),
        lift_time_s=float(t[lifted[0]]) if lifted.size else None,
        dropped_after_lift=dropped,
        floor_time_s=float(t[int(np.argmax(floor))]) if floor.any() else None,
        completed=bool(completed),
    )


def arm_hand_run_metrics(
    time_s: np.ndarray, qpos: np.ndarray, model: mujoco.MjModel, options: Mapping[str, object]
) -> dict:
    """Registry adapter: metrics of a run from the plant's logged qpos (object at qpos[0:7])."""
    from primpc_drake.core.mujoco_sensors import contact_flags
    from primpc_drake.core.time_series import unique_times

    opts = options_into(ArmHandOptions, options, "task 'arm-hand'")
    time_s, qpos = unique_times(time_s, qpos)
    target = qpos[0, 0:3] + opts.target_offset_m
    clearance = prism_clearance(qpos[:, 0:3], qpos[:, 3:7], object_vertices_body(model), table_top_z(model))
    floor = contact_flags(model, qpos, "object_floor_contact")["object_floor_contact"]
    metrics = arm_hand_metrics(time_s, qpos[:, 0:3], target, clearance, floor, opts.success_radius_m, opts.lift_m)
    return {**metrics.as_dict(), "target_pos_m": target.tolist()}


def arm_hand_plant_scene(scene, timestep_s: float) -> mujoco.MjModel:
    """The plant's arm-hand scene: the twin's (``tasks.scenes.arm_hand_scene``) with a
    joint-level Panda (torque motors, no weld) for the Cartesian impedance law."""
    from primpc_drake.scenes.arm_hand_task_scene import ArmHandTaskSceneConfig, build_arm_hand_task_scene
    from primpc_drake.tasks.scenes import arm_hand_base_config

    return build_arm_hand_task_scene(
        ArmHandTaskSceneConfig(arm_hand_base_config(scene, timestep_s), joint_level_arm=True)
    )


def _initial_command(model: mujoco.MjModel, keyframe: str) -> np.ndarray:
    from primpc_drake.scenes.arm_hand_task_scene import initial_command

    return initial_command(model, keyframe)


def arm_hand_summary(task: Mapping[str, object]) -> str:
    """A reach-grasp-carry in words: at the target (and held there), lifted, dropped."""
    if task["success"]:
        reach = f"at the target at {task['success_time_s']:.2f} s" + (", held to the end" if task["completed"] else "")
    else:
        reach = f"not at the target (closest {1e3 * task['min_distance_m']:.0f} mm)"
    lifted = f"lifted at {task['lift_time_s']:.2f} s" if task["lifted"] else "not lifted"
    floor = task.get("floor_time_s")
    dropped = (
        f"on the floor at {floor:.2f} s"
        if floor is not None
        else "dropped after the lift"
        if task["dropped_after_lift"]
        else "no drop"
    )
    return f"{reach}; {lifted}, {dropped}"


# Its control vector is [ctrl (23), mocap_pos (3), mocap_quat (4)] (ArmHandSpace.control_spec):
# the simulation diagram carries all 30 and the plant applies the trailing 7 to its mocap
# body; the first plan holds the home command, mocap pose included.
TASK = TaskEntry(
    "arm-hand",
    arm_hand_scene,
    "home",
    make_arm_hand,
    "reach, grasp and carry the prism with the Panda + Allegro (palm pose + hand knots; Sec. III-E)",
    metrics=arm_hand_run_metrics,
    initial_command=_initial_command,
    options=ArmHandOptions,
    build_arm_plant=arm_hand_plant_scene,
    summary=arm_hand_summary,
)
