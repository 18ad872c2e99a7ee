# Where should the rotation cost hold the prism? At the start (the paper's p0: wherever
# it was placed) or at a point in the hand where all four fingers gait (task option
# hold=point, (10, -3) mm in the palm mount frame: inside the band where every fingertip
# reaches the gait, docs/log/2026-12-24-robustness-at-the-defaults.md, and ~7 mm to +y of where the cycle was made, where
# the ring finger presses into the prism instead of meeting the middle finger). Paired
# by seed (the same placement, sensor noise and planner seed in both arms); 20 s, the
# hardest world of campaigns/robustness.yaml (plant friction x1.5) and the two other
# sizes, realistic sensing as there, seeds 5000+ (no default was tuned on them).
#
#   tools/run_campaign_committing.sh campaigns/hold_point.yaml results/hold_point --workers 2
#   primpc campaign report results/hold_point
name: hold_point
description: >-
  Rotation with the prism held where it was placed against held at (10, -3) mm in the
  palm mount frame: plant friction x1.5 (40 mm), 35 mm and 45 mm, 20 s, realistic sensing,
  paired by seed.
seed: 5000
trials: 3
duration_s: 20.0
placement_radius_m: 0.0125
threads_per_trial: 1
base:
  controller:
    planner: {num_samples: 350}
  plant:
    sensors:   # realistic sensing, as campaigns/robustness.yaml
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
  - {name: grippy_start, label: "plant friction x1.5, held at the start", group: start, plant_friction_scale: 1.5,
     task_options: {hold: start}}
  - {name: grippy_point, label: "plant friction x1.5, held at (10, -3) mm", group: point, plant_friction_scale: 1.5,
     task_options: {hold: point, hold_x_m: 0.010, hold_y_m: -0.003}}
  - {name: size_35mm_start, label: "35 mm, held at the start", group: start, object_af_m: 0.035,
     task_options: {hold: start}}
  - {name: size_35mm_point, label: "35 mm, held at (10, -3) mm", group: point, object_af_m: 0.035,
     task_options: {hold: point, hold_x_m: 0.010, hold_y_m: -0.003}}
  - {name: size_45mm_start, label: "45 mm, held at the start", group: start, object_af_m: 0.045,
     task_options: {hold: start}}
  - {name: size_45mm_point, label: "45 mm, held at (10, -3) mm", group: point, object_af_m: 0.045,
     task_options: {hold: point, hold_x_m: 0.010, hold_y_m: -0.003}}

experiments:
  - name: hold_grippy
    kind: model_mismatch
    title: "Plant friction x1.5: held at the start vs at (10, -3) mm (20 s)"
    reference: grippy_start
    conditions: [grippy_start, grippy_point]
  - name: hold_sizes
    kind: object_size
    title: "35 / 45 mm: held at the start vs at (10, -3) mm (20 s)"
    reference: size_35mm_start
    conditions: [size_35mm_start, size_35mm_point, size_45mm_start, size_45mm_point]
