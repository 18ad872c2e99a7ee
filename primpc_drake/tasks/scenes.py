"""The scenes tasks run in, each built for plant and twin alike from one :class:`SceneConfig`
and the model's timestep: the palm-down hand holding the prism, the open hand above the
standing prism, and the Panda + Allegro with the prism on a table."""

import dataclasses
import math

import mujoco

from primpc_drake.core.config_checks import Config
from primpc_drake.scenes.hand_scene import HandSceneConfig
from primpc_drake.scenes.scene_checks import FINGER_KP_NM_PER_RAD, check_number, check_scene_ranges


@dataclasses.dataclass
class SceneConfig(Config):
    """What the scene builders take besides the timestep: the prism (m, kg) and its
    placement ``object_offset_m`` (centre in the palm mount frame, m; campaigns vary it
    per trial) and the hand's joint stiffness. Defaults equal ``HandSceneConfig``'s."""

    object_af_m: float = 0.040
    object_length_m: float = 0.080
    object_mass_kg: float = 0.050
    object_offset_m: list[float] = dataclasses.field(default_factory=lambda: list(HandSceneConfig.object_offset_m))
    finger_kp_nm_per_rad: float = 3.0  # hand position-actuator stiffness (scenes.actuation)

    def check(self) -> None:
        check_number("SceneConfig.finger_kp_nm_per_rad", self.finger_kp_nm_per_rad, *FINGER_KP_NM_PER_RAD, "N m/rad")
        offset = list(self.object_offset_m) if isinstance(self.object_offset_m, tuple | list) else []
        if len(offset) != 3 or not all(
            isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v) for v in offset
        ):
            raise ValueError(f"SceneConfig.object_offset_m must be 3 finite numbers (m), got {self.object_offset_m!r}")
        self.object_offset_m = [float(v) for v in offset]
        check_scene_ranges("SceneConfig", self)


def hand_scene(scene: SceneConfig, timestep_s: float) -> mujoco.MjModel:
    """The palm-down hand scene with the ``grasp`` keyframe."""
    from primpc_drake.scenes.actuation import PdGains
    from primpc_drake.scenes.grasp import hand_scene_with_grasp
    from primpc_drake.scenes.hand_scene import HandSceneConfig

    return hand_scene_with_grasp(
        HandSceneConfig(
            object_af_m=scene.object_af_m,
            object_length_m=scene.object_length_m,
            object_mass_kg=scene.object_mass_kg,
            object_offset_m=tuple(scene.object_offset_m),
            timestep_s=timestep_s,
            gains=PdGains(kp_nm_per_rad=scene.finger_kp_nm_per_rad),
        )
    )


def _gains(scene: SceneConfig):
    from primpc_drake.scenes.actuation import PdGains

    return PdGains(kp_nm_per_rad=scene.finger_kp_nm_per_rad)


def _unused_offset(scene: SceneConfig, axes: tuple[int, ...], why: str) -> None:
    """Refuse an ``object_offset_m`` a scene would ignore on ``axes`` (its default there is fine)."""
    offset = getattr(scene, "object_offset_m", HandSceneConfig.object_offset_m)
    if any(abs(float(offset[i]) - HandSceneConfig.object_offset_m[i]) > 1e-12 for i in axes):
        names = "/".join("xyz"[i] for i in axes)
        default = [HandSceneConfig.object_offset_m[i] for i in axes]
        raise ValueError(
            f"SceneConfig.object_offset_m: {why}, so its {names} must stay at the default {default}, got {offset!r}"
        )


def _object_xy(scene: SceneConfig) -> tuple[float, float]:
    _unused_offset(scene, (2,), "the grasp scene stands the prism on the table below the hand")
    offset = getattr(scene, "object_offset_m", HandSceneConfig.object_offset_m)
    return float(offset[0]), float(offset[1])


def grasp_scene(scene: SceneConfig, timestep_s: float) -> mujoco.MjModel:
    """The open hand above the standing prism, keyframe ``open``."""
    from primpc_drake.scenes.grasp_scene import GraspSceneConfig, build_grasp_scene

    return build_grasp_scene(
        GraspSceneConfig(
            object_af_m=scene.object_af_m,
            object_length_m=scene.object_length_m,
            object_mass_kg=scene.object_mass_kg,
            object_xy_in_mount_m=_object_xy(scene),
            timestep_s=timestep_s,
            gains=_gains(scene),
        )
    )


def arm_hand_base_config(scene: SceneConfig, timestep_s: float):
    """The ``ArmHandSceneConfig`` of ``scene`` (plant and twin alike)."""
    from primpc_drake.scenes.arm_hand_scene import ArmHandSceneConfig

    _unused_offset(scene, (0, 1, 2), "the arm-hand scene places the prism on its table (ArmHandSceneConfig)")
    return ArmHandSceneConfig(
        object_af_m=scene.object_af_m,
        object_length_m=scene.object_length_m,
        object_mass_kg=scene.object_mass_kg,
        timestep_s=timestep_s,
        gains=_gains(scene),
    )


def arm_hand_scene(scene: SceneConfig, timestep_s: float) -> mujoco.MjModel:
    """The Panda + Allegro scene with the mocap weld active, keyframe ``home``."""
    from primpc_drake.scenes.arm_hand_task_scene import ArmHandTaskSceneConfig, build_arm_hand_task_scene

    return build_arm_hand_task_scene(ArmHandTaskSceneConfig(arm_hand_base_config(scene, timestep_s)))
