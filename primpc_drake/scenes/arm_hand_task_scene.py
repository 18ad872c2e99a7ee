"""The arm-hand reach-grasp-transport scene, as plant and twin both use it.

Built on ``arm_hand_scene.build_arm_hand_spec`` with these changes (why, in order):

* **Twin: the arm is an ideal Cartesian impedance controller.** The paper commands the
  Franka with a desired end-effector pose (eq. 7) that its Cartesian impedance
  controller tracks. The planner twin models that controller by the mocap body
  ``ee_target`` welded to the palm (``ee_weld`` active): the arm's links follow the palm
  through the weld; the Panda's joint actuators keep their ranges but get zero gains (no
  force), so they only tell the encoders which joints to report (the twin needs the
  arm's measured joint angles, or every rollout would start with the weld yanking the
  arm from its keyframe posture); and the arm links get gravity compensation
  (``gravcomp`` 1) so the weld does not sag under them. Cheap, and what the planner
  needs; what it costs in prediction is measured in docs/log/2026-12-18-arm-hand.md.
* **Plant (``joint_level_arm``): the arm is a Panda.** No weld; the seven actuators are
  joint-torque motors (gain 1, ctrl and force range the Franka's 87 / 12 Nm), the links
  carry their own weight (``gravcomp`` 0), and ``scenes.cartesian_impedance`` -- the
  Franka's law, through :func:`panda_impedance` -- computes the torques from the
  commanded mocap pose every 1 ms step (``systems.mujoco_plant``). Everything else
  (qpos layout, hand, keyframe, mocap body as a target marker) is the twin's.
* **The weld's relative pose is the identity** (anchor 0, relpose 0 / 1 0 0 0): the
  mocap pose *is* the desired palm pose (the base scene sets the weld's relative pose to
  the identity).
* **The prism is turned 90 deg about z** (``object_yaw_deg``), so a pair of its flats
  faces the direction the fingers point at ``home`` (-y); the grasp then needs no
  wrist yaw, only the reach.
* Sensors ``wrist_pos`` / ``wrist_quat`` (from the base scene): the palm *body* frame
  (``mjOBJ_XBODY``), the frame the weld drives and the wrist frame of the task cost. And
  ``object_table_contact`` (object vs table, like the hand scene's) for metrics.
* Keyframe ``home``: the base scene's arm posture, the hand in the grasp task's open
  posture (``grasp_scene.OPEN_POSTURE``: fingers extended, thumb in opposition), and the
  mocap pose at the palm (``key_mpos``/``key_mquat``, and the body default too), so the
  weld starts satisfied.

Control vector of the arm-hand action space: ``[ctrl (23: arm 7 ignored, hand 16),
mocap_pos (3), mocap_quat (4)]``; :func:`initial_command` gives the keyframe's.
"""

from __future__ import annotations

import dataclasses
import math

import mujoco
import numpy as np

from primpc_drake.core.allegro_hand import FINGERS, HAND_PREFIX, TIP_RADIUS_M
from primpc_drake.scenes.arm_hand_scene import ARM_PREFIX, PANDA_HOME_RAD, ArmHandSceneConfig, build_arm_hand_spec
from primpc_drake.scenes.cartesian_impedance import (
    PANDA_TORQUE_LIMITS_NM,
    CartesianImpedance,
    CartesianImpedanceConfig,
)
from primpc_drake.scenes.grasp import contact_normal
from primpc_drake.scenes.grasp_scene import OPEN_POSTURE
from primpc_drake.scenes.hand_scene import HandSceneConfig, build_hand_model


@dataclasses.dataclass(frozen=True)
class ArmHandTaskSceneConfig:
    """The base scene plus the prism's yaw (deg) about the world z axis."""

    scene: ArmHandSceneConfig = dataclasses.field(default_factory=ArmHandSceneConfig)
    object_yaw_deg: float = 90.0
    joint_level_arm: bool = False
    ee_weld_timeconst_s: float = 0.02

    def __post_init__(self) -> None:
        if not isinstance(self.scene, ArmHandSceneConfig):
            raise ValueError(
                f"ArmHandTaskSceneConfig.scene must be an ArmHandSceneConfig, got {type(self.scene).__name__}"
            )
        if isinstance(self.object_yaw_deg, bool) or not math.isfinite(self.object_yaw_deg):
            raise ValueError(f"ArmHandTaskSceneConfig.object_yaw_deg must be finite, got {self.object_yaw_deg!r}")
        if (
            isinstance(self.ee_weld_timeconst_s, bool)
            or not isinstance(self.ee_weld_timeconst_s, int | float)
            or not (math.isfinite(self.ee_weld_timeconst_s) and self.ee_weld_timeconst_s > 0)
        ):
            value = self.ee_weld_timeconst_s
            raise ValueError(f"ArmHandTaskSceneConfig.ee_weld_timeconst_s must be a finite number > 0, got {value!r}")
        if not isinstance(self.joint_level_arm, bool):
            raise ValueError(f"ArmHandTaskSceneConfig.joint_level_arm must be a bool, got {self.joint_level_arm!r}")


def _yaw_quat(deg: float) -> np.ndarray:
    half = math.radians(deg) / 2
    return np.array([math.cos(half), 0.0, 0.0, math.sin(half)])


def build_arm_hand_task_scene(config: ArmHandTaskSceneConfig = ArmHandTaskSceneConfig()) -> mujoco.MjModel:
    """The compiled scene of the module docstring with keyframe ``home``."""
    joint_level = config.joint_level_arm
    spec = build_arm_hand_spec(dataclasses.replace(config.scene, ee_weld_active=not joint_level))
    arm_index = 0
    for actuator in spec.actuators:
        if actuator.name.startswith(ARM_PREFIX):
            actuator.biasprm[:3] = [0.0, 0.0, 0.0]
            if joint_level:  # a joint-torque motor: ctrl = torque (Nm), Franka's limits
                limit = PANDA_TORQUE_LIMITS_NM[arm_index]
                actuator.gainprm[0] = 1.0
                actuator.ctrlrange = [-limit, limit]
                actuator.forcerange = [-limit, limit]
            else:
                actuator.gainprm[0] = 0.0
            arm_index += 1
    for body in spec.bodies:
        if body.name.startswith(ARM_PREFIX):
            # Twin: the weld carries the arm, gravity compensated. Joint-level plant: the
            # impedance law adds the bias torques itself (gravity of links and hand).
            body.gravcomp = 0.0 if joint_level else 1.0
    spec.body("object").quat = _yaw_quat(config.object_yaw_deg)
    spec.equality("ee_weld").solref = [config.ee_weld_timeconst_s, 1.0]
    spec.add_sensor(
        name="object_table_contact",
        type=mujoco.mjtSensor.mjSENS_CONTACT,
        objtype=mujoco.mjtObj.mjOBJ_GEOM,
        objname="object",
        reftype=mujoco.mjtObj.mjOBJ_GEOM,
        refname="table",
        intprm=[1, 0, 1],
    )
    model = spec.compile()

    qpos, ctrl = model.qpos0.copy(), np.zeros(model.nu)
    for i, value in enumerate(PANDA_HOME_RAD):
        qpos[model.joint(f"{ARM_PREFIX}joint{i + 1}").qposadr[0]] = value
        ctrl[model.actuator(f"{ARM_PREFIX}actuator{i + 1}").id] = value
    hand = [i for i in range(model.nu) if model.actuator(i).name.startswith(HAND_PREFIX)]
    for i, value in zip(hand, OPEN_POSTURE, strict=True):
        ctrl[i] = np.clip(value, *model.actuator_ctrlrange[i])
        qpos[model.jnt_qposadr[model.actuator_trnid[i, 0]]] = ctrl[i]
    scratch = mujoco.MjData(model)
    scratch.qpos[:] = qpos
    mujoco.mj_kinematics(model, scratch)
    palm = scratch.body(f"{HAND_PREFIX}palm")
    target = spec.body("ee_target")
    target.pos, target.quat = palm.xpos.copy(), palm.xquat.copy()
    spec.add_key(
        name="home", qpos=qpos.tolist(), ctrl=ctrl.tolist(), mpos=palm.xpos.tolist(), mquat=palm.xquat.tolist()
    )
    return spec.compile()


def panda_impedance(model: mujoco.MjModel, config: CartesianImpedanceConfig) -> CartesianImpedance:
    """The Franka's Cartesian impedance law on a joint-level scene's Panda
    (``joint_level_arm``), tracking the palm body frame -- the frame the twin's weld and
    the controller's end-effector pose command use."""
    joints = [f"{ARM_PREFIX}joint{i + 1}" for i in range(7)]
    return CartesianImpedance(model, config, joints, f"{HAND_PREFIX}palm")


def initial_command(model: mujoco.MjModel, keyframe: str = "home") -> np.ndarray:
    """``[ctrl, mocap_pos, mocap_quat]`` of ``keyframe``: the arm-hand control vector to start from."""
    key = model.key(keyframe)
    return np.concatenate((key.ctrl, key.mpos[:3], key.mquat[:4]))


def designed_grasp_in_palm(object_af_m: float = 0.040, object_length_m: float = 0.080) -> tuple[np.ndarray, np.ndarray]:
    """Object pose (position m, quaternion wxyz) in the palm body frame for the designed
    fingertip grasp of the hand scene (``HandSceneConfig.object_start_pose``: where the
    grasp keyframe's contact layout places the prism), with the prism's frame flipped
    180 deg about its x axis (a symmetry of the prism) so that its z axis points *up*
    when the palm faces down, as for a prism standing on a table."""
    config = HandSceneConfig(object_af_m=object_af_m, object_length_m=object_length_m)
    model = build_hand_model(config)
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    palm = data.body(f"{HAND_PREFIX}palm")
    pos, quat = config.object_start_pose()
    rot = np.zeros(9)
    mujoco.mju_quat2Mat(rot, palm.xquat)
    rel_pos = rot.reshape(3, 3).T @ (pos - palm.xpos)
    palm_inv = np.zeros(4)
    mujoco.mju_negQuat(palm_inv, palm.xquat)
    rel_quat = np.zeros(4)
    mujoco.mju_mulQuat(rel_quat, palm_inv, np.asarray(quat, dtype=float))
    flipped = np.zeros(4)
    mujoco.mju_mulQuat(flipped, rel_quat, np.array([0.0, 1.0, 0.0, 0.0]))
    return rel_pos, flipped / np.linalg.norm(flipped)


def designed_contacts_in_object(object_af_m: float = 0.040) -> np.ndarray:
    """(4, 3) fingertip centres (m, ff / mf / rf / th) of the designed grasp in the object
    frame of :func:`designed_grasp_in_palm` (its z axis up): each tip touching its face
    (``scenes.grasp.contact_normal``) at the prism's mid-height, as the grasp
    procedure places them, thumb opposite the middle finger."""
    contacts = (object_af_m / 2 + TIP_RADIUS_M) * np.stack([contact_normal(f) for f in FINGERS])
    # The hand scene's object frame, then turned 180 deg about x (y and z change sign)
    # as designed_grasp_in_palm turns it.
    return contacts * [1.0, -1.0, -1.0]
