"""Bad-input catalogue of the scenes, sensors, mismatch factors and task metrics options:
each is refused through the real ``primpc`` entry point with one line naming the field,
and leaves the folder as it was (``test_bad_inputs``'s check)."""

from __future__ import annotations

import pathlib

import pytest
from test_bad_inputs import FILES, assert_clean_failure, bad, bad_files, run_bad, tree  # noqa: F401

FILES_SCENES = {
    "scene_tiny_prism.yaml": "scene: {object_af_m: 0.001}\n",
    "scene_long_prism.yaml": "scene: {object_length_m: 1.0}\n",
    "scene_heavy_prism.yaml": "scene: {object_mass_kg: 1000}\n",
    "scene_out_of_reach.yaml": "scene: {object_offset_m: [0.0, 0.0, 0.31]}\n",
    "scene_kp_huge.yaml": "scene: {finger_kp_nm_per_rad: 1.0e+9}\n",
    "scene_kp_tiny.yaml": "scene: {finger_kp_nm_per_rad: 1.0e-9}\n",
    "scene_offset_bools.yaml": "scene: {object_offset_m: [true, false, true]}\n",
    "scene_offset_two.yaml": "scene: {object_offset_m: [0.01, 0.02]}\n",
    "sensor_noise_huge.yaml": "plant: {sensors: {encoder_noise_rad: 1.0e+9}}\n",
    "sensor_mocap_noise.yaml": "plant: {sensors: {mocap_position_noise_m: 0.5}}\n",
    "sensor_orientation_noise.yaml": "plant: {sensors: {mocap_orientation_noise_rad: 10}}\n",
    "sensor_noise_negative.yaml": "plant: {sensors: {mocap_position_noise_m: -1}}\n",
    "sensor_dropout_over_one.yaml": "plant: {sensors: {mocap_dropout_probability: 1.5}}\n",
    "sensor_dropout_one.yaml": "plant: {sensors: {encoder_dropout_probability: 1.0}}\n",
    "sensor_latency_huge.yaml": "plant: {sensors: {mocap_latency_s: 1.0e+9}}\n",
    "plant_friction_huge.yaml": "plant: {friction_scale: 1.0e+9}\n",
    "plant_mass_huge.yaml": "plant: {mass_scale: 1.0e+9}\n",
    "twin_mass_tiny.yaml": "twin: {mass_scale: 1.0e-9}\n",
    "ensemble_friction_huge.yaml": "twin: {ensemble: {num_twins: 2, friction_scale_range: [1.0e+9, 1.0e+10]}}\n",
    "arm_plant_timestep.yaml": "plant: {timestep_s: 0.004}\n",
    "arm_offset.yaml": "scene: {object_offset_m: [0.1, 0.1, 0.1]}\n",
    "grasp_depth.yaml": "scene: {object_offset_m: [0.01, -0.01, 0.2]}\n",
    "grasp_long_prism.yaml": "scene: {object_length_m: 0.3}\n",
}

PRIMITIVE = str(pathlib.Path(__file__).resolve().parents[1] / "primpc_drake" / "data" / "grasp_primitive_sim.npz")
S = "--seconds 0.05 --samples 8 --no-plots --no-replay --quiet"

CATALOGUE_SCENES = [
    # -- primpc scene show: the arm-hand scene checks what the hand scene checks ------------
    bad("scene-arm-hand-timestep-tiny", "scene show --scene arm-hand --timestep-ms 1e-6", "timestep_s"),
    bad("scene-arm-hand-timestep-huge", "scene show --scene arm-hand --timestep-ms 1e3", "timestep_s"),
    bad("scene-arm-hand-1-km-prism", "scene show --scene arm-hand --size-mm 1e6", "object_af_m"),
    bad("scene-arm-hand-3-mm-prism", "scene show --scene arm-hand --size-mm 3", "object_af_m"),
    bad("scene-hand-1-m-prism", "scene show --size-mm 1000", "object_af_m"),
    bad("scene-hand-timestep-tiny", "scene show --timestep-ms 1e-6", "timestep_s"),
    # -- primpc sim / diagram: scene sizes, reach and stiffness -------------------------------
    bad("sim-scene-tiny-prism", f"sim hold --config {{d}}/scene_tiny_prism.yaml {S}", "object_af_m"),
    bad("sim-scene-long-prism", f"sim hold --config {{d}}/scene_long_prism.yaml {S}", "object_length_m"),
    bad("sim-scene-heavy-prism", f"sim rotation --config {{d}}/scene_heavy_prism.yaml {S}", "object_mass_kg"),
    bad("sim-scene-out-of-reach", f"sim hold --config {{d}}/scene_out_of_reach.yaml {S}", "object_offset_m"),
    bad("sim-scene-kp-huge", f"sim hold --config {{d}}/scene_kp_huge.yaml {S}", "finger_kp_nm_per_rad"),
    bad("sim-scene-kp-tiny", f"sim grasp --config {{d}}/scene_kp_tiny.yaml {S}", "finger_kp_nm_per_rad"),
    bad("sim-scene-offset-bools", f"sim hold --config {{d}}/scene_offset_bools.yaml {S}", "object_offset_m"),
    bad("sim-scene-offset-two", f"sim hold --config {{d}}/scene_offset_two.yaml {S}", "object_offset_m"),
    bad("diagram-scene-long-prism", "diagram --out {d}/d.dot --config {d}/scene_long_prism.yaml", "object_length_m"),
    # -- scenes that would ignore a value refuse it -------------------------------------------
    bad("sim-arm-hand-ignored-timestep", f"sim arm-hand --config {{d}}/arm_plant_timestep.yaml {S}", "timestep_s"),
    bad("sim-arm-hand-ignored-offset", f"sim arm-hand --config {{d}}/arm_offset.yaml {S}", "object_offset_m"),
    bad("sim-grasp-ignored-depth", f"sim grasp --config {{d}}/grasp_depth.yaml {S}", "object_offset_m"),
    bad("sim-grasp-prism-taller-than-hand", f"sim grasp --config {{d}}/grasp_long_prism.yaml {S}", "hand_height_m"),
    # -- sensor models --------------------------------------------------------------------
    bad("sim-encoder-noise-huge", f"sim hold --config {{d}}/sensor_noise_huge.yaml {S}", "encoder_noise_rad"),
    bad("sim-mocap-noise-huge", f"sim hold --config {{d}}/sensor_mocap_noise.yaml {S}", "mocap_position_noise_m"),
    bad(
        "sim-mocap-orientation-noise",
        f"sim hold --config {{d}}/sensor_orientation_noise.yaml {S}",
        "mocap_orientation_noise_rad",
    ),
    bad("sim-noise-negative", f"sim hold --config {{d}}/sensor_noise_negative.yaml {S}", "mocap_position_noise_m"),
    bad("sim-dropout-over-one", f"sim hold --config {{d}}/sensor_dropout_over_one.yaml {S}", "dropout_probability"),
    bad("sim-dropout-one", f"sim hold --config {{d}}/sensor_dropout_one.yaml {S}", "dropout_probability"),
    bad("sim-latency-huge", f"sim hold --config {{d}}/sensor_latency_huge.yaml {S}", "mocap_latency_s"),
    bad("diagram-noise-huge", "diagram --out {d}/n.dot --config {d}/sensor_noise_huge.yaml", "encoder_noise_rad"),
    # -- mismatch factors -----------------------------------------------------------------
    bad("sim-plant-friction-huge", f"sim hold --config {{d}}/plant_friction_huge.yaml {S}", "friction_scale"),
    bad("sim-plant-mass-huge", f"sim hold --config {{d}}/plant_mass_huge.yaml {S}", "mass_scale"),
    bad("sim-twin-mass-tiny", f"sim hold --config {{d}}/twin_mass_tiny.yaml {S}", "mass_scale"),
    bad("sim-ensemble-friction-huge", f"sim hold --config {{d}}/ensemble_friction_huge.yaml {S}", "friction_scale"),
    # -- primpc primitives show: the plot goes where it can be written -----------------------
    bad("primitives-show-png-as-text", f"primitives show {PRIMITIVE} --png {{d}}/plot.txt", "plot.txt", "cannot write"),
    bad("primitives-show-png-no-suffix", f"primitives show {PRIMITIVE} --png {{d}}/plot", "plot", "suffix"),
    bad("primitives-show-png-missing-dir", f"primitives show {PRIMITIVE} --png {{d}}/nodir/p.png", "nodir/p.png"),
    # -- task options that make a metric meaningless --------------------------------------
    bad("sim-grasp-lift-100-m", f"sim grasp --option success_lift_m=100 {S}", "success_lift_m"),
    bad("sim-grasp-lift-target-far", f"sim grasp --option lift_target_m=5 {S}", "lift_target_m"),
    bad("sim-arm-hand-radius-holds-start", f"sim arm-hand --option success_radius_m=1e8 {S}", "success_radius_m"),
    bad("sim-arm-hand-lift-50-m", f"sim arm-hand --option lift_m=50 {S}", "lift_m"),
    # -- task options past what their unit can mean (one bound per unit suffix) -----------
    bad("sim-hold-sigma-100-rad", f"sim hold --option sigma_explore_rad=100 {S}", "sigma_explore_rad", "rad"),
    bad("sim-rotation-phase-1e8-rad", f"sim rotation --option phase_explore_rad=1e8 {S}", "phase_explore_rad"),
    bad("sim-reorientation-sweep-1e8-s", f"sim reorientation --option sweep_s=1e8 {S}", "sweep_s"),
    bad("sim-reorientation-amplitude", f"sim reorientation --option amplitude_deg=1e5 {S}", "amplitude_deg", "deg"),
    bad("sim-arm-hand-target-1e8-m", f"sim arm-hand --option target_dx_m=-1e8 {S}", "target_dx_m"),
    bad("sim-arm-hand-workspace-1e8-m", f"sim arm-hand --option workspace_top_m=1e8 {S}", "workspace_top_m"),
    bad("sim-grasp-coef-scale-1e8", f"sim grasp --option coef_explore_scale=1e8 {S}", "coef_explore_scale"),
]


@pytest.fixture
def scene_files(bad_files):  # noqa: F811 -- the shared fixture, extended
    for name, contents in FILES_SCENES.items():
        (bad_files / name).write_text(contents)
    return bad_files


@pytest.mark.parametrize("case", CATALOGUE_SCENES, ids=lambda c: c.id)
def test_bad_scene_input_fails_cleanly_and_leaves_nothing(case, scene_files, capsys):
    argv = [a.replace("{d}", str(scene_files)) for a in case.argv]
    before = tree(scene_files)
    code, out, err = run_bad(argv, capsys)
    assert_clean_failure(code, out, err, [w.replace("{d}", str(scene_files)) for w in case.says])
    assert tree(scene_files) == before, "the failed command created or changed files"
