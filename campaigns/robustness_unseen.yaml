# In-hand rotation at the defaults in worlds that neither issue 18 nor any tuning used:
# prism sizes between the campaign's three, and sizes and plant mismatches combined.
# The same defaults and sensing as campaigns/robustness.yaml, 30 s each, seeds 6000-6001
# (no default was tuned on them; trial k of every condition is placed alike). The bar is
# the robustness campaign's 30 s one: >= 1 revolution without a drop. Run and report:
#
#   tools/run_campaign_committing.sh campaigns/robustness_unseen.yaml results/robustness_unseen --workers 2
#   primpc campaign report results/robustness_unseen
name: robustness_unseen
description: >-
  In-hand rotation at the defaults at 37.5 mm, at 36 / 42.5 mm with the plant's object
  off the twin, and with a grippy light prism, realistic sensing, 30 s, 2 trials each on
  seeds nothing was tuned on.
seed: 6000
trials: 2
duration_s: 30.0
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
  - {name: size_37.5mm, label: 37.5 mm, object_af_m: 0.0375}
  - {name: size_36mm_friction_x0.5_mass_x1.5, label: "36 mm, plant friction x0.5, mass x1.5",
     object_af_m: 0.036, plant_friction_scale: 0.5, plant_mass_scale: 1.5}
  - {name: size_42.5mm_friction_x1.5, label: "42.5 mm, plant friction x1.5", object_af_m: 0.0425,
     plant_friction_scale: 1.5}
  - {name: plant_friction_x1.5_mass_x0.5, label: "plant friction x1.5, mass x0.5", plant_friction_scale: 1.5,
     plant_mass_scale: 0.5}

experiments:
  - name: unseen
    kind: model_mismatch
    title: "Rotation in worlds no default was tuned on (realistic sensing, 30 s)"
    reference: size_37.5mm
    conditions: [size_37.5mm, size_36mm_friction_x0.5_mass_x1.5, size_42.5mm_friction_x1.5,
                 plant_friction_x1.5_mass_x0.5]
