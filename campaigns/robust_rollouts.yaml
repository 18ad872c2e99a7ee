# Do robust rollouts close the model-mismatch gap? The hard case of issue 18: the plant's
# prism slipperier (friction x0.5) and heavier (mass x1.5) than the nominal twin, 40 mm,
# realistic sensing (as campaigns/robustness.yaml), 20 s, N = 350 rollouts in every arm.
#
#   primpc campaign run campaigns/robust_rollouts.yaml --out results/robust_rollouts --workers 1
#   primpc campaign report results/robust_rollouts
name: robust_rollouts
description: >-
  Plant friction x0.5 and mass x1.5 against the twin: one nominal twin vs the same N = 350
  rollouts spread over 4 twins (friction and mass factors drawn in [0.5, 1.5]), scored by
  the mean and by CVaR of the worst half; the nominal world as reference.
seed: 2000
trials: 2
duration_s: 20.0
placement_radius_m: 0.0125
threads_per_trial: 2
base:
  controller:
    planner: {num_samples: 348}   # divisible by 4 twins: 87 candidates each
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
  - {name: nominal_world, label: "nominal world, one twin"}
  - {name: mismatch_one_twin, label: "mismatch, one twin", plant_friction_scale: 0.5, plant_mass_scale: 1.5}
  - {name: mismatch_ensemble_mean, label: "mismatch, 4 twins (mean)", plant_friction_scale: 0.5, plant_mass_scale: 1.5,
     twin_ensemble: {num_twins: 4, risk: mean}}
  - {name: mismatch_ensemble_cvar, label: "mismatch, 4 twins (CVaR 0.5)", plant_friction_scale: 0.5, plant_mass_scale: 1.5,
     twin_ensemble: {num_twins: 4, risk: cvar, cvar_fraction: 0.5}}

experiments:
  - name: robust_rollouts
    kind: model_mismatch
    title: "Robust rollouts against a slipperier, heavier prism"
    reference: mismatch_one_twin
    conditions: [nominal_world, mismatch_one_twin, mismatch_ensemble_mean, mismatch_ensemble_cvar]
