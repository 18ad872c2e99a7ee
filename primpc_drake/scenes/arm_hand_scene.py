"""The arm-hand scene: Allegro hand on a Franka Panda flange, the prism on a table.

The hand is attached to menagerie's ``panda_nohand`` ``attachment`` body by a fixed
transform: palm normal along the flange z axis, the palm's back on the flange
(``flange_offset_m`` along z). The prism stands upright on a table in front of the
robot; the arm starts at menagerie's ``home`` posture with the hand open, well away
from the object (keyframe ``home``).

For the planner twin a mocap body ``ee_target`` is welded to the palm (equality
``ee_weld``, inactive unless ``ee_weld_active``): the arm-hand action space moves the
end effector by moving the mocap body, and the arm's joints follow through the weld.
"""

from __future__ import annotations

import dataclasses
import math

import mujoco
import numpy as np

from primpc_drake.core.allegro_hand import FINGERS, HAND_PREFIX, TIP_OFFSETS_M
from primpc_drake.scenes.actuation import PdGains, apply_position_gains
from primpc_drake.scenes.hand_scene import _INTEGRATORS, _set_options
from primpc_drake.scenes.hex_prism import add_prism_body
from primpc_drake.scenes.menagerie import ALLEGRO, PANDA, load_spec
from primpc_drake.scenes.scene_checks import (
    PANDA_REACH_M,
    TABLE_TOP_Z_M,
    check_number,
    check_scene_ranges,
    check_vector,
)

ARM_PREFIX = "arm/"
_TABLE_HALF_M = (0.2, 0.3)  # the table top's half-size in x and y
PANDA_HOME_RAD = (0.0, 0.0, 0.0, -1.57079, 0.0, 1.57079, -0.7853)


@dataclasses.dataclass(frozen=True)
class ArmHandSceneConfig:
    """Parameters of the arm-hand scene. Lengths in m, mass in kg, time in s."""

    object_af_m: float = 0.040
    object_length_m: float = 0.080
    object_mass_kg: float = 0.050
    object_friction: float = 1.0
    table_center_m: tuple[float, float] = (0.55, 0.0)
    table_top_z_m: float = 0.20
    object_xy_m: tuple[float, float] = (0.55, 0.10)
    flange_offset_m: float = 0.030
    timestep_s: float = 0.002
    integrator: str = "implicitfast"
    gains: PdGains = dataclasses.field(default_factory=PdGains)
    ee_weld_active: bool = False

    def __post_init__(self) -> None:
        owner = "ArmHandSceneConfig"
        check_scene_ranges(owner, self)
        check_number(f"{owner}.table_top_z_m", self.table_top_z_m, *TABLE_TOP_Z_M, "m")
        check_number(f"{owner}.flange_offset_m", self.flange_offset_m, 0.0, 0.1, "m")  # an adapter plate, not a pole
        table = check_vector(f"{owner}.table_center_m", self.table_center_m, 2)
        xy = check_vector(f"{owner}.object_xy_m", self.object_xy_m, 2)
        if np.any(np.abs(xy - table) > np.asarray(_TABLE_HALF_M[:2]) - self.object_af_m / 2):
            raise ValueError(
                f"{owner}.object_xy_m must put the prism on the table (centre {list(table)}, "
                f"half-size {list(_TABLE_HALF_M[:2])} m), got {self.object_xy_m!r}"
            )
        if math.hypot(*xy) > PANDA_REACH_M:
            raise ValueError(
                f"{owner}.object_xy_m must lie within the Panda's reach ({PANDA_REACH_M} m from its base), "
                f"got {self.object_xy_m!r}"
            )
        if not isinstance(self.ee_weld_active, bool):
            raise ValueError(f"{owner}.ee_weld_active must be true or false, got {self.ee_weld_active!r}")
        if self.integrator not in _INTEGRATORS:
            raise ValueError(
                f"ArmHandSceneConfig.integrator must be one of {sorted(_INTEGRATORS)}, got {self.integrator!r}"
            )


def build_arm_hand_spec(config: ArmHandSceneConfig) -> mujoco.MjSpec:
    spec = mujoco.MjSpec()
    spec.modelname = "panda_allegro_hex_prism"
    _set_options(spec, config.timestep_s, config.integrator)
    spec.compiler.autolimits = True
    spec.worldbody.add_geom(name="floor", type=mujoco.mjtGeom.mjGEOM_PLANE, size=(2, 2, 0.05))
    half = (*_TABLE_HALF_M[:2], config.table_top_z_m / 2)
    spec.worldbody.add_geom(
        name="table",
        type=mujoco.mjtGeom.mjGEOM_BOX,
        size=half,
        pos=(*config.table_center_m, half[2]),
        rgba=(0.55, 0.45, 0.35, 1),
    )
    spec.worldbody.add_light(pos=(0.5, 0, 2.0), dir=(0, 0, -1))

    add_prism_body(
        spec,
        (*config.object_xy_m, config.table_top_z_m + config.object_length_m / 2),
        (1, 0, 0, 0),
        config.object_af_m,
        config.object_length_m,
        config.object_mass_kg,
        config.object_friction,
    )

    arm = load_spec(*PANDA)
    arm_frame = spec.worldbody.add_frame()
    arm_frame.attach_body(arm.body("link0"), ARM_PREFIX, "")
    flange = spec.body(f"{ARM_PREFIX}attachment")
    hand_frame = flange.add_frame(pos=(0, 0, config.flange_offset_m))
    hand_frame.attach_body(load_spec(*ALLEGRO).body("palm"), HAND_PREFIX, "")
    if apply_position_gains(spec, config.gains, prefix=HAND_PREFIX) != 16:
        raise RuntimeError("expected 16 Allegro actuators")
    for finger in FINGERS:
        spec.body(f"{HAND_PREFIX}{finger}_tip").add_site(name=f"{finger}_tip", pos=(0, 0, TIP_OFFSETS_M[finger]))
    spec.body(f"{HAND_PREFIX}palm").add_site(name="palm_center", pos=(-0.0093 + 0.0204, 0, -0.0475))

    target = spec.worldbody.add_body(name="ee_target", mocap=True)
    target.add_geom(type=mujoco.mjtGeom.mjGEOM_SPHERE, size=(0.01, 0, 0), contype=0, conaffinity=0, rgba=(0, 1, 0, 0.3))
    weld = spec.add_equality(
        name="ee_weld",
        type=mujoco.mjtEq.mjEQ_WELD,
        objtype=mujoco.mjtObj.mjOBJ_BODY,
        name1="ee_target",
        name2=f"{HAND_PREFIX}palm",
        active=config.ee_weld_active,
    )
    # Explicit identity relative pose: the palm frame sits exactly on the mocap frame.
    # (Left unset, MuJoCo would take the offset the two bodies have at qpos0.)
    weld_data = np.zeros(len(weld.data))
    weld_data[6] = 1.0  # relpose quaternion w (after anchor (3) and relpose position (3))
    weld_data[10] = 1.0  # torquescale
    weld.data = weld_data

    geom = mujoco.mjtObj.mjOBJ_GEOM
    xobject = mujoco.mjtObj.mjOBJ_XBODY  # the object's body frame = its free joint pose
    spec.add_sensor(name="object_pos", type=mujoco.mjtSensor.mjSENS_FRAMEPOS, objtype=xobject, objname="object")
    spec.add_sensor(name="object_quat", type=mujoco.mjtSensor.mjSENS_FRAMEQUAT, objtype=xobject, objname="object")
    # XBODY: the palm *body* frame (mjOBJ_BODY would read its centre-of-mass frame, 4 cm
    # off and turned ~56 deg).
    xbody = mujoco.mjtObj.mjOBJ_XBODY
    spec.add_sensor(
        name="wrist_pos", type=mujoco.mjtSensor.mjSENS_FRAMEPOS, objtype=xbody, objname=f"{HAND_PREFIX}palm"
    )
    spec.add_sensor(
        name="wrist_quat", type=mujoco.mjtSensor.mjSENS_FRAMEQUAT, objtype=xbody, objname=f"{HAND_PREFIX}palm"
    )
    for finger in FINGERS:
        spec.add_sensor(
            name=f"{finger}_tip_pos",
            type=mujoco.mjtSensor.mjSENS_FRAMEPOS,
            objtype=mujoco.mjtObj.mjOBJ_SITE,
            objname=f"{finger}_tip",
        )
    spec.add_sensor(
        name="object_floor_contact",
        type=mujoco.mjtSensor.mjSENS_CONTACT,
        objtype=geom,
        objname="object",
        reftype=geom,
        refname="floor",
        intprm=[1, 0, 1],
    )
    return spec


def build_arm_hand_model(config: ArmHandSceneConfig = ArmHandSceneConfig()) -> mujoco.MjModel:
    """Compiled arm-hand scene with keyframe ``home`` (arm home, hand open, object at rest)."""
    spec = build_arm_hand_spec(config)
    model = spec.compile()
    qpos = model.qpos0.copy()
    ctrl = np.zeros(model.nu)
    for i, value in enumerate(PANDA_HOME_RAD):
        joint = model.joint(f"{ARM_PREFIX}joint{i + 1}")
        qpos[joint.qposadr[0]] = value
        ctrl[model.actuator(f"{ARM_PREFIX}actuator{i + 1}").id] = value
    for i in range(model.nu):
        if model.actuator(i).name.startswith(HAND_PREFIX):
            ctrl[i] = np.clip(0.0, *model.actuator_ctrlrange[i])
            qpos[model.jnt_qposadr[model.actuator_trnid[i, 0]]] = ctrl[i]
    spec.add_key(name="home", qpos=qpos.tolist(), ctrl=ctrl.tolist())
    return spec.compile()
