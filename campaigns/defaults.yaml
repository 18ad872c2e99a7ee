# Which residual floors should the rotation default have? The paper's 1.0 / 0.1 rad
# (tuned for its plain knot on hardware) against 0.3 / 0.03 rad (15 revolutions in 60 s
# at 40 mm in two earlier seeds, docs/log/2026-12-15-rotation-gait-phase.md), decided at the sizes the default
# was not tuned on (35 / 45 mm) and on new seeds, realistic sensing, 30 s, N = 350.
#
#   primpc campaign run campaigns/defaults.yaml --out results/defaults --workers 1
#   primpc campaign report results/defaults
name: defaults
description: >-
  Residual floors 1.0 / 0.1 rad (the paper's) vs 0.3 / 0.03 rad at 35 and 45 mm, 30 s,
  realistic sensing, seeds 3000-3001.
seed: 3000
trials: 2
duration_s: 30.0
placement_radius_m: 0.0125
threads_per_trial: 1
base:
  controller:
    planner: {num_samples: 350}
  plant:
    sensors:
      encoder_period_s: 0.003
      encoder_latency_s: 0.002
      encoder_noise_rad: 0.002
      encoder_dropout_probability: 0.002
      mocap_period_s: 0.008333
      mocap_latency_s: 0.008
      mocap_position_noise_m: 0.0003
      mocap_orientation_noise_rad: 0.005
      mocap_dropout_probability: 0.05
  logging: {plots: false, replay: false}

conditions:
  - {name: floors1.0_35mm, label: "floors 1.0 / 0.1, 35 mm", object_af_m: 0.035,
     task_options: {residual_explore_rad: 1.0, residual_refine_rad: 0.1}}
  - {name: floors0.3_35mm, label: "floors 0.3 / 0.03, 35 mm", object_af_m: 0.035,
     task_options: {residual_explore_rad: 0.3, residual_refine_rad: 0.03}}
  - {name: floors1.0_45mm, label: "floors 1.0 / 0.1, 45 mm", object_af_m: 0.045,
     task_options: {residual_explore_rad: 1.0, residual_refine_rad: 0.1}}
  - {name: floors0.3_45mm, label: "floors 0.3 / 0.03, 45 mm", object_af_m: 0.045,
     task_options: {residual_explore_rad: 0.3, residual_refine_rad: 0.03}}

experiments:
  - name: floors_35mm
    kind: object_size
    title: "Residual floors at 35 mm"
    reference: floors1.0_35mm
    conditions: [floors1.0_35mm, floors0.3_35mm]
  - name: floors_45mm
    kind: object_size
    title: "Residual floors at 45 mm"
    reference: floors1.0_45mm
    conditions: [floors1.0_45mm, floors0.3_45mm]
