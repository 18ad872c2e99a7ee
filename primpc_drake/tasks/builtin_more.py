"""Registry entries for the grasp, reorientation and arm-hand tasks.

Call :func:`register_more_tasks` once (it is idempotent) to make ``primpc sim grasp``,
``primpc sim reorientation`` and ``primpc sim arm-hand`` known to ``tasks.registry``.

=============== ======================== ========= ==========================================
task            scene (plant and twin)   keyframe  action space
=============== ======================== ========= ==========================================
grasp           ``models.grasp_scene``   open      grasp primitive + residual (or joint)
reorientation   hand scene + grasp       grasp     joint space
arm-hand        ``arm_hand_task_scene``  home      ArmHandSpace: hand + palm pose (mocap)
=============== ======================== ========= ==========================================

Task options are the fields of ``GraspOptions``, ``ReorientationConfig`` and
``ArmHandOptions``. Closed-loop notes for the arm-hand entry: its control vector is
``[ctrl (23), mocap_pos (3), mocap_quat (4)]`` (``ArmHandSpace.control_spec``); the
simulation diagram carries all 30 (the plant applies the trailing 7 to its mocap body
``ee_target``, see ``MujocoPlant``), and the entry's ``initial_command`` hook makes the
first plan hold ``arm_hand_task_scene.initial_command(model, "home")`` rather than the
keyframe's ctrl alone; the paper samples N = 500 there (``arm_hand.NUM_SAMPLES``).
"""

from __future__ import annotations

from collections.abc import Mapping

import mujoco

from primpc_drake.tasks.arm_hand import ArmHandOptions
from primpc_drake.tasks.grasp import GraspOptions
from primpc_drake.tasks.registry import SceneConfig, TaskEntry, options_into, register_task
from primpc_drake.tasks.reorientation import ReorientationConfig


def _object_xy(scene: SceneConfig) -> tuple[float, float]:
    offset = getattr(scene, "object_offset_m", (0.010, -0.010, 0.070))
    return float(offset[0]), float(offset[1])


def grasp_scene(scene: SceneConfig, timestep_s: float) -> mujoco.MjModel:
    """The open hand above the standing prism, keyframe ``open``."""
    from primpc_drake.models.grasp_scene import GraspSceneConfig, build_grasp_scene

    return build_grasp_scene(GraspSceneConfig(
        object_af_m=scene.object_af_m, object_length_m=scene.object_length_m, object_mass_kg=scene.object_mass_kg,
        object_xy_in_mount_m=_object_xy(scene), timestep_s=timestep_s))


def arm_hand_task_scene(scene: SceneConfig, timestep_s: float) -> mujoco.MjModel:
    """The Panda + Allegro scene with the mocap weld active, keyframe ``home``."""
    from primpc_drake.models.arm_hand_scene import ArmHandSceneConfig
    from primpc_drake.models.arm_hand_task_scene import ArmHandTaskSceneConfig, build_arm_hand_task_scene

    return build_arm_hand_task_scene(ArmHandTaskSceneConfig(ArmHandSceneConfig(
        object_af_m=scene.object_af_m, object_length_m=scene.object_length_m, object_mass_kg=scene.object_mass_kg,
        timestep_s=timestep_s)))


def _hand_scene(scene: SceneConfig, timestep_s: float) -> mujoco.MjModel:
    from primpc_drake.tasks.registry import hand_scene

    return hand_scene(scene, timestep_s)


def _make_grasp(model: mujoco.MjModel, options: Mapping[str, object]):
    from primpc_drake.tasks.grasp import make_grasp

    return make_grasp(model, options_into(GraspOptions, options, "task 'grasp'"))


def _make_reorientation(model: mujoco.MjModel, options: Mapping[str, object]):
    from primpc_drake.tasks.reorientation import make_reorientation

    return make_reorientation(model, options_into(ReorientationConfig, options, "task 'reorientation'"))


def _make_arm_hand(model: mujoco.MjModel, options: Mapping[str, object]):
    from primpc_drake.tasks.arm_hand import make_arm_hand

    return make_arm_hand(model, options_into(ArmHandOptions, options, "task 'arm-hand'"))


def _arm_hand_initial_command(model: mujoco.MjModel, keyframe: str):
    from primpc_drake.models.arm_hand_task_scene import initial_command

    return initial_command(model, keyframe)


def _grasp_metrics(*args):
    from primpc_drake.tasks.grasp_metrics import grasp_run_metrics

    return grasp_run_metrics(*args)


def _reorientation_metrics(*args):
    from primpc_drake.tasks.reorientation_metrics import reorientation_run_metrics

    return reorientation_run_metrics(*args)


def _arm_hand_metrics(*args):
    from primpc_drake.tasks.arm_hand_metrics import arm_hand_run_metrics

    return arm_hand_run_metrics(*args)


MORE_TASKS = (
    TaskEntry("grasp", grasp_scene, "open", _make_grasp,
              "lift the prism off the table from an open hand (grasp primitive + residual; paper Sec. III-C)",
              _grasp_metrics, options=GraspOptions),
    TaskEntry("reorientation", _hand_scene, "grasp", _make_reorientation,
              "track a 60 deg back-and-forth heading profile (joint-space CEM, drop constraint; Sec. III-D)",
              _reorientation_metrics, options=ReorientationConfig),
    TaskEntry("arm-hand", arm_hand_task_scene, "home", _make_arm_hand,
              "reach, grasp and carry the prism with the Panda + Allegro (palm pose + hand knots; Sec. III-E)",
              _arm_hand_metrics, initial_command=_arm_hand_initial_command, options=ArmHandOptions),
)


def register_more_tasks(replace: bool = False) -> list[str]:
    """Register the three tasks (names already registered are kept unless ``replace``);
    returns their names. Safe to call from ``registry._register_builtin``: it only uses
    ``register_task``, never the lookups that trigger the built-in registration."""
    for entry in MORE_TASKS:
        try:
            register_task(entry, replace=replace)
        except ValueError:  # already registered, and not replacing
            pass
    return [entry.name for entry in MORE_TASKS]
