"""The hand scene: Allegro right hand palm-down above a table, holding a hexagonal prism.

Built with ``mujoco.MjSpec`` from the menagerie hand (never an edited copy of its XML).
World frame: z up, table top at ``table_top_z_m``. The palm frame is mounted at
``hand_pos_m`` with ``hand_quat_wxyz``; the default (180 deg about x) turns the palm to
face the table, fingers along +x, so a held object hangs under the palm and a drop
lands on the table.

Names the rest of the package relies on (see ``SceneNames``): body ``object`` on a free
joint (qpos[0:7] = position m, quaternion wxyz; qvel[0:6]), then the hand joints and actuators prefixed
``hand/``; sensors ``object_pos``, ``object_quat``, ``{ff,mf,rf,th}_tip_pos`` and the
contact counters ``object_table_contact`` / ``object_palm_contact`` (> 0 = touching).
"""

from __future__ import annotations

import dataclasses
import functools

import mujoco
import numpy as np

from primpc_drake.core.allegro_hand import FINGERS, HAND_PREFIX, TIP_OFFSETS_M
from primpc_drake.scenes.actuation import PdGains, apply_position_gains
from primpc_drake.scenes.hex_prism import add_prism_body
from primpc_drake.scenes.menagerie import ALLEGRO, load_spec
from primpc_drake.scenes.scene_checks import check_number, check_scene_ranges, check_vector


@dataclasses.dataclass(frozen=True)
class HandSceneConfig:
    """Parameters of the hand scene. Lengths in m, mass in kg, time in s."""

    object_af_m: float = 0.040  # across-flats size of the hexagonal prism
    object_length_m: float = 0.080
    object_mass_kg: float = 0.050
    object_friction: float = 1.0  # sliding coefficient; the object's geom has priority
    # Object centre in the palm mount frame (x along fingers, z out of the palm face). The
    # rotation gait's fingertips reach every face within 1 mm for y in [-5, 5] mm; here the
    # ring finger falls 0.6-3.8 mm short, yet placements about y = 0 stalled more often,
    # not less (docs/log/2026-12-22-placement-and-hold-point.md).
    object_offset_m: tuple[float, float, float] = (0.010, -0.010, 0.070)
    hand_pos_m: tuple[float, float, float] = (0.0, 0.0, 0.16)
    hand_quat_wxyz: tuple[float, float, float, float] = (0.0, 1.0, 0.0, 0.0)
    table_top_z_m: float = 0.0
    timestep_s: float = 0.002
    integrator: str = "implicitfast"
    gains: PdGains = dataclasses.field(default_factory=PdGains)

    def __post_init__(self) -> None:
        check_scene_ranges("HandSceneConfig", self)
        for name, size in (("hand_pos_m", 3), ("hand_quat_wxyz", 4)):
            check_vector(f"HandSceneConfig.{name}", getattr(self, name), size)
        # The table is a 0.5 m square slab (build_hand_spec): the hand mounts above it, within reach.
        check_number("HandSceneConfig.table_top_z_m", self.table_top_z_m, -1.0, 1.0, "m")
        if not 0.0 < self.hand_pos_m[2] - self.table_top_z_m <= 1.0:
            raise ValueError(
                f"HandSceneConfig.hand_pos_m must put the palm mount 0-1 m above the table top "
                f"({self.table_top_z_m} m), got {self.hand_pos_m!r}"
            )
        if np.linalg.norm(self.hand_quat_wxyz) < 1e-9:
            raise ValueError("HandSceneConfig.hand_quat_wxyz must be a nonzero quaternion")
        if self.integrator not in _INTEGRATORS:
            raise ValueError(
                f"HandSceneConfig.integrator must be one of {sorted(_INTEGRATORS)}, got {self.integrator!r}"
            )

    def object_start_pose(self) -> tuple[np.ndarray, np.ndarray]:
        """World position (m) and wxyz quaternion of the object, axis along the palm normal."""
        quat = np.asarray(self.hand_quat_wxyz, float) / np.linalg.norm(self.hand_quat_wxyz)
        pos = np.asarray(self.hand_pos_m) + mount_to_world_rotation(self) @ np.asarray(self.object_offset_m)
        return pos, quat


_INTEGRATORS = {
    "euler": mujoco.mjtIntegrator.mjINT_EULER,
    "implicitfast": mujoco.mjtIntegrator.mjINT_IMPLICITFAST,
    "implicit": mujoco.mjtIntegrator.mjINT_IMPLICIT,
    "rk4": mujoco.mjtIntegrator.mjINT_RK4,
}


def build_hand_spec(config: HandSceneConfig) -> mujoco.MjSpec:
    """MjSpec of the scene, without keyframes (see ``grasp.hand_scene_with_grasp``)."""
    spec = mujoco.MjSpec()
    spec.modelname = "allegro_hex_prism"
    _set_options(spec, config.timestep_s, config.integrator)
    spec.compiler.autolimits = True

    table_half = 0.25, 0.25, 0.02
    spec.worldbody.add_geom(
        name="table",
        type=mujoco.mjtGeom.mjGEOM_BOX,
        size=table_half,
        pos=(0.0, 0.0, config.table_top_z_m - table_half[2]),
        rgba=(0.55, 0.45, 0.35, 1),
    )
    spec.worldbody.add_light(pos=(0, 0, 1.5), dir=(0, 0, -1))

    # The object goes first so its free joint is qpos[0:7] / qvel[0:6] in every scene.
    pos, quat = config.object_start_pose()
    add_prism_body(
        spec, pos, quat, config.object_af_m, config.object_length_m, config.object_mass_kg, config.object_friction
    )

    hand = load_spec(*ALLEGRO)
    mount = spec.worldbody.add_frame(pos=config.hand_pos_m, quat=config.hand_quat_wxyz)
    mount.attach_body(hand.body("palm"), HAND_PREFIX, "")
    changed = apply_position_gains(spec, config.gains, prefix=HAND_PREFIX)
    if changed != 16:
        raise RuntimeError(f"expected 16 Allegro actuators, set gains on {changed}")
    for finger in FINGERS:
        tip = spec.body(f"{HAND_PREFIX}{finger}_tip")
        tip.add_site(name=f"{finger}_tip", pos=(0, 0, TIP_OFFSETS_M[finger]), size=(0.004, 0, 0))

    _add_sensors(spec)
    return spec


def build_hand_model(config: HandSceneConfig) -> mujoco.MjModel:
    """Compiled scene without the grasp keyframe (fast; no simulation)."""
    return build_hand_spec(config).compile()


def object_offset_in_mount_m(model: mujoco.MjModel, config: HandSceneConfig | None = None) -> tuple[float, ...]:
    """Where ``model``'s prism was placed: its centre in the palm mount frame (m, rounded
    to 1 um), for a hand mounted at ``config``'s pose (default: ``HandSceneConfig()``'s).
    ValueError if the model's palm is not where that mount puts it."""
    config = config or HandSceneConfig()
    palm = model.body(f"{HAND_PREFIX}palm")
    expected_pos, expected_quat = _mounted_palm_pose(tuple(config.hand_pos_m), tuple(config.hand_quat_wxyz))
    if not (np.allclose(palm.pos, expected_pos, atol=1e-9) and np.allclose(palm.quat, expected_quat, atol=1e-9)):
        raise ValueError(
            f"the model's palm is at {palm.pos.tolist()} (quat {palm.quat.tolist()}), not where "
            f"HandSceneConfig mounts it ({list(expected_pos)}, quat {list(expected_quat)})"
        )
    return tuple(round(float(v), 6) for v in world_to_mount_m(model.body("object").pos, config))


def world_to_mount_m(points_m: np.ndarray, config: HandSceneConfig | None = None) -> np.ndarray:
    """World points (..., 3) in the palm mount frame of ``config`` (default ``HandSceneConfig()``), m."""
    config = config or HandSceneConfig()
    return (np.asarray(points_m, float) - np.asarray(config.hand_pos_m)) @ mount_to_world_rotation(config)


def mount_to_world_rotation(config: HandSceneConfig | None = None) -> np.ndarray:
    """3x3 rotation from the palm mount frame of ``config`` (default ``HandSceneConfig()``) to the world."""
    config = config or HandSceneConfig()
    rot = np.zeros(9)
    mujoco.mju_quat2Mat(rot, np.asarray(config.hand_quat_wxyz, float) / np.linalg.norm(config.hand_quat_wxyz))
    return rot.reshape(3, 3)


@functools.lru_cache(maxsize=4)
def _mounted_palm_pose(hand_pos_m: tuple, hand_quat_wxyz: tuple) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """The palm body's compiled pose for a hand mounted there (one model compile per mount)."""
    palm = build_hand_model(HandSceneConfig(hand_pos_m=hand_pos_m, hand_quat_wxyz=hand_quat_wxyz)).body(
        f"{HAND_PREFIX}palm"
    )
    return tuple(map(float, palm.pos)), tuple(map(float, palm.quat))


def _set_options(spec: mujoco.MjSpec, timestep_s: float, integrator: str) -> None:
    # Elliptic cones with a high impratio, as menagerie's Allegro asks for: fingertip
    # grasps slip under pyramidal cones at the timesteps we plan with.
    spec.option.timestep = timestep_s
    spec.option.integrator = _INTEGRATORS[integrator]
    spec.option.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
    spec.option.impratio = 10.0


def _add_sensors(spec: mujoco.MjSpec) -> None:
    # XBODY = the body frame (the free joint's pose); BODY would be the inertial frame.
    xbody = mujoco.mjtObj.mjOBJ_XBODY
    body = mujoco.mjtObj.mjOBJ_BODY
    geom = mujoco.mjtObj.mjOBJ_GEOM
    spec.add_sensor(name="object_pos", type=mujoco.mjtSensor.mjSENS_FRAMEPOS, objtype=xbody, objname="object")
    spec.add_sensor(name="object_quat", type=mujoco.mjtSensor.mjSENS_FRAMEQUAT, objtype=xbody, objname="object")
    for finger in FINGERS:
        spec.add_sensor(
            name=f"{finger}_tip_pos",
            type=mujoco.mjtSensor.mjSENS_FRAMEPOS,
            objtype=mujoco.mjtObj.mjOBJ_SITE,
            objname=f"{finger}_tip",
        )
    # "found" data, no reduction, up to 1 contact: the sensor reads how many object-table
    # (object-palm) contacts exist, which is what the drop constraint needs per step.
    for name, other in (("object_table_contact", "table"), ("object_palm_contact", f"{HAND_PREFIX}palm")):
        spec.add_sensor(
            name=name,
            type=mujoco.mjtSensor.mjSENS_CONTACT,
            objtype=geom,
            objname="object",
            reftype=body if other.endswith("palm") else geom,
            refname=other,
            intprm=[1, 0, 1],
        )
