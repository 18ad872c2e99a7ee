"""One set of checks per scene concept (scenes.scene_checks), used by every scene and path."""

from __future__ import annotations

import dataclasses
import os
import subprocess
import sys

import pytest

from primpc_drake.config.simulation import PlantConfig, SimulationConfig
from primpc_drake.scenes.actuation import PdGains
from primpc_drake.scenes.arm_hand_scene import ArmHandSceneConfig
from primpc_drake.scenes.grasp_scene import GraspSceneConfig
from primpc_drake.scenes.hand_scene import HandSceneConfig
from primpc_drake.scenes.scene_checks import SCENE_RANGES
from primpc_drake.systems.mujoco_plant import PlantSensorsConfig
from primpc_drake.tasks.scenes import SceneConfig, arm_hand_base_config

SCENES = [HandSceneConfig, GraspSceneConfig, ArmHandSceneConfig, SceneConfig]


def _fields(cls) -> set[str]:
    return {f.name for f in dataclasses.fields(cls)}


@pytest.mark.parametrize(
    "cls, name",
    [(cls, name) for cls in SCENES for name in sorted(SCENE_RANGES) if name in _fields(cls)],
    ids=lambda v: getattr(v, "__name__", v),
)
def test_every_scene_refuses_the_same_values_outside_the_shared_ranges(cls, name):
    low, high = SCENE_RANGES[name]
    for value in (low / 2, high * 2, float("nan"), True):
        with pytest.raises(ValueError, match=f"{cls.__name__}.{name}"):
            cls(**{name: value})
    cls(**{name: low})  # the bounds themselves are in range


def test_a_1_km_prism_and_a_1e9_s_timestep_are_refused_by_the_arm_hand_scene_as_by_the_hand_scene():
    for cls in (HandSceneConfig, ArmHandSceneConfig):
        with pytest.raises(ValueError, match="object_af_m"):
            cls(object_af_m=1000.0)
        with pytest.raises(ValueError, match="timestep_s"):
            cls(timestep_s=1e-9)


@pytest.mark.parametrize(
    "kwargs, says",
    [
        ({"object_xy_m": (0.55, 2.0)}, "on the table"),
        ({"object_xy_m": (0.9, 0.0), "table_center_m": (0.9, 0.0)}, "reach"),
        ({"table_top_z_m": 5.0}, "table_top_z_m"),
        ({"flange_offset_m": 1.0}, "flange_offset_m"),
        ({"ee_weld_active": "yes"}, "ee_weld_active"),
    ],
)
def test_the_arm_hand_scene_refuses_a_prism_off_its_table_or_out_of_the_arms_reach(kwargs, says):
    with pytest.raises(ValueError, match=says):
        ArmHandSceneConfig(**kwargs)


@pytest.mark.parametrize(
    "kwargs, says",
    [
        ({"object_xy_in_mount_m": (0.5, 0.0)}, "object_xy_in_mount_m"),
        ({"hand_height_m": 2.0}, "hand_height_m"),
        ({"hand_height_m": 0.05}, "hand_height_m"),
        ({"settle_s": 1e6}, "settle_s"),
        ({"open_posture_rad": (10.0,) * 16}, "open_posture_rad"),
    ],
)
def test_the_grasp_scene_refuses_a_start_out_of_the_hands_reach(kwargs, says):
    with pytest.raises(ValueError, match=says):
        GraspSceneConfig(**kwargs)


def test_the_hand_scene_refuses_a_prism_out_of_reach_and_a_mount_below_the_table():
    with pytest.raises(ValueError, match="object_offset_m"):
        HandSceneConfig(object_offset_m=(0.31, 0.0, 0.07))
    with pytest.raises(ValueError, match="hand_pos_m"):
        HandSceneConfig(hand_pos_m=(0.0, 0.0, -0.1))


@pytest.mark.parametrize("kp", [1e9, 1e-9])
def test_finger_stiffness_has_one_bound_for_the_yaml_scene_and_the_gains(kp):
    with pytest.raises(ValueError, match="SceneConfig.finger_kp_nm_per_rad"):
        SceneConfig(finger_kp_nm_per_rad=kp)
    with pytest.raises(ValueError, match="PdGains.kp_nm_per_rad"):
        PdGains(kp_nm_per_rad=kp)


def test_the_arm_hand_scene_honours_the_finger_stiffness_and_refuses_a_placement_it_would_ignore():
    assert arm_hand_base_config(SceneConfig(finger_kp_nm_per_rad=5.0), 0.002).gains.kp_nm_per_rad == 5.0
    with pytest.raises(ValueError, match="SceneConfig.object_offset_m"):
        arm_hand_base_config(SceneConfig(object_offset_m=[0.0, 0.0, 0.05]), 0.002)


def test_the_grasp_scene_refuses_a_depth_it_would_ignore():
    from primpc_drake.tasks.scenes import grasp_scene

    with pytest.raises(ValueError, match="SceneConfig.object_offset_m.*z"):
        grasp_scene(SceneConfig(object_offset_m=[0.01, -0.01, 0.2]), 0.002)


def test_an_arm_hand_plant_timestep_the_impedance_plant_would_ignore_is_refused():
    from primpc_drake.diagrams.simulation import plant_scene_model
    from primpc_drake.tasks.registry import get_task

    config = SimulationConfig(task="arm-hand", plant=PlantConfig(timestep_s=0.004))
    with pytest.raises(ValueError, match="plant.timestep_s.*arm_impedance.period_s"):
        plant_scene_model(get_task("arm-hand"), config)


@pytest.mark.parametrize(
    "name, value",
    [
        ("encoder_noise_rad", 1e9),
        ("mocap_position_noise_m", 1.0),
        ("mocap_orientation_noise_rad", 4.0),
        ("mocap_latency_s", 1e9),
        ("encoder_latency_s", 10.0),
        ("mocap_dropout_probability", 1.0),
        ("encoder_noise_rad", -1.0),
    ],
)
def test_sensor_models_beyond_what_measures_anything_are_refused(name, value):
    with pytest.raises(ValueError, match=f"PlantSensorsConfig.{name}"):
        PlantSensorsConfig(**{name: value})


@pytest.mark.parametrize("name, value", [("friction_scale", 1e9), ("mass_scale", 1e9), ("mass_scale", 1e-9)])
def test_a_mismatch_factor_that_describes_no_object_is_refused(name, value):
    from primpc_drake.scenes.grasp import hand_scene_with_grasp
    from primpc_drake.scenes.perturb import perturb_object

    model = hand_scene_with_grasp(HandSceneConfig())
    with pytest.raises(ValueError, match=name):
        perturb_object(model, **{name: value})


@pytest.mark.parametrize("backend", ["no-such-backend", "qtagg"])
def test_pngs_are_written_whatever_mplbackend_says(tmp_path, backend):
    script = (
        "import sys; from primpc_drake.core.headless_plots import pyplot; plt = pyplot(); "
        "fig = plt.figure(); fig.savefig(sys.argv[1]); print(plt.get_backend())"
    )
    env = {**os.environ, "MPLBACKEND": backend}
    png = tmp_path / "figure.png"
    result = subprocess.run([sys.executable, "-c", script, str(png)], env=env, capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip().lower() == "agg" and result.stderr == ""
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
