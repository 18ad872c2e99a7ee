# In-hand rotation where the paper says it works: three prism sizes, and a plant whose
# object is slipperier / grippier / lighter / heavier than the planner's twin believes,
# all with realistic sensing. The rotation defaults (its twin believes the prism's
# friction x0.5, TaskEntry.twin_friction_scale; the cost holds the prism at (10, -3) mm,
# RotationOptions.hold), N = 350, seeds 1000-1004 (no default
# was tuned on them). Run, resume and report:
#
#   tools/run_campaign_committing.sh campaigns/robustness.yaml results/robustness --workers 2
#   primpc campaign report results/robustness
#
# The same conditions against a nominal twin, and robust rollouts (4 twins), ran before
# that default (21 of 50 trials): results/robustness_nominal_twin in git history at 6b88709 (its own report); with
# placements around (10, 0) mm and a cycle per placement, tried and reverted (5 trials):
# results/robustness_centre_placement in git history at 6b88709; with the prism held where it was placed (the
# rotation option hold=start, the default before hold=point; 25 of 40 trials):
# results/robustness_hold_at_start in git history at 6b88709 (each with its own report; docs/log/2026-12-24-robustness-at-the-defaults.md).
#
# Rerunning the first command continues where it stopped (finished trials are kept by
# their config hash); each finished trial's trial.json / metrics.json are small and
# committed, its signals are not (.gitignore). Budget: `--dry-run` prints it.
#
# Sensing (base.plant.sensors, systems.mujoco_plant.REALISTIC_SENSING), an OptiTrack +
# Allegro v4 setup:
# - encoders at the hand's 333 Hz status rate, 2 ms from joint to estimator (CAN frame +
#   driver), noise std 0.002 rad (0.11 deg: the v4's 12-bit encoders quantise at
#   0.088 deg, plus electrical noise), 0.2 % of frames lost;
# - motion capture at 120 Hz, 8 ms from exposure to estimator (Motive's ~5 ms plus
#   NatNet over the network), noise std 0.3 mm and 0.005 rad (0.29 deg) per axis (a
#   4-marker body of ~4 cm on a 40 mm prism, partly occluded by the fingers), 5 % of
#   frames lost (fingers hiding markers).
name: robustness
description: >-
  In-hand rotation at 35 / 40 / 45 mm (60 s) and with the plant's object friction or
  mass x0.5 / x1.5, and both the slippery and the heavy one at once, against the twin
  the defaults plan with (30 s), realistic sensing, 5 trials each on seeds the defaults
  were not tuned on.
seed: 1000
trials: 5
duration_s: 60.0
placement_radius_m: 0.0125
threads_per_trial: 1
base:
  controller:
    planner: {num_samples: 350}
  plant:
    sensors:   # realistic sensing: systems.mujoco_plant.REALISTIC_SENSING (docs/results.md)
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
  # Listed hardest first: trials run index-major (trial k of every condition before
  # trial k+1), so a stopped campaign has measured the slippery worlds and 40 mm first.
  # -- the world differs from the twin (40 mm, 30 s): the slippery prism, and the slippery
  #    heavy one that halved the speed before (issue 18) --------------------------------
  - {name: plant_friction_x0.5, label: "plant friction x0.5", plant_friction_scale: 0.5, duration_s: 30.0,
     paper: "80.9-100% across mismatch rows (twin off by +-50%)"}
  - {name: plant_friction_x0.5_mass_x1.5, label: "plant friction x0.5, mass x1.5", plant_friction_scale: 0.5,
     plant_mass_scale: 1.5, duration_s: 30.0, paper: "-"}
  # -- sizes: each prism gets a gait cycle made for it (rotation option cycle_for_size) ----
  - {name: size_40mm, label: 40 mm, object_af_m: 0.040, paper: "100% (86/86), 18.78 deg/s, 0 drops"}
  # -- one factor at a time --------------------------------------------------------------
  - {name: plant_friction_x1.5, label: "plant friction x1.5", plant_friction_scale: 1.5, duration_s: 30.0,
     paper: "80.9-100% across mismatch rows"}
  - {name: plant_mass_x0.5, label: "plant mass x0.5", plant_mass_scale: 0.5, duration_s: 30.0,
     paper: "80.9-100% across mismatch rows"}
  - {name: plant_mass_x1.5, label: "plant mass x1.5", plant_mass_scale: 1.5, duration_s: 30.0,
     paper: "80.9-100% across mismatch rows"}
  - {name: size_35mm, label: 35 mm, object_af_m: 0.035, paper: "97.9% (93/95), 2 drops"}
  - {name: size_45mm, label: 45 mm, object_af_m: 0.045, paper: "98.4% (61/62), 13.17 deg/s, 1 drop"}

experiments:
  - name: object_size
    kind: object_size
    title: "Rotation across prism sizes (realistic sensing)"
    reference: size_40mm
    conditions: [size_35mm, size_40mm, size_45mm]
  - name: model_mismatch
    kind: model_mismatch
    title: "Rotation with the plant's object off by +-50 % against the default twin (realistic sensing)"
    reference: size_40mm
    conditions: [size_40mm, plant_friction_x0.5, plant_friction_x1.5, plant_mass_x0.5, plant_mass_x1.5,
                 plant_friction_x0.5_mass_x1.5]
