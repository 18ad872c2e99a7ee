# Does the rollout drop constraint prevent drops when the twin is wrong? Heading
# reorientation (joint-space sampling, as in the paper) with the plant's prism slipperier
# and heavier than the twin believes (friction x0.5, mass x1.5: the hardest pair of
# campaigns/robustness.yaml), with and without the constraint, realistic sensing.
# With a perfect twin the constraint has nothing to prevent (results/quick: 3/3 vs 3/3).
# One 30 deg cycle at the paper's 6 deg/s (5 s sweep, 1.5 s hold each way: 13 s, run
# 13.5 s) instead of the paper's 60 deg x 2 cycles (52 s), to fit 2 cores; 5 trials per
# arm on seeds 400-404, placements within a 2.5 cm disc. Run, resume and report:
#
#   scripts/run_campaign_committing.sh campaigns/reorientation_mismatch.yaml results/reorientation_mismatch --workers 1
#   primpc campaign report results/reorientation_mismatch
name: reorientation_mismatch
description: >-
  Reorientation (30 deg, one cycle) with and without the rollout drop constraint, plant
  friction x0.5 and mass x1.5 against a nominal twin, realistic sensing, 5 trials each.
seed: 400
trials: 5
duration_s: 13.5
placement_radius_m: 0.0125
threads_per_trial: 1
base:
  controller:
    planner: {num_samples: 350}
  plant:
    sensors:   # realistic sensing: systems.mujoco_plant.REALISTIC_SENSING (docs/robustness.md)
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
  - {name: mismatch_constraint, label: "With constraint, plant friction x0.5, mass x1.5", task: reorientation,
     plant_friction_scale: 0.5, plant_mass_scale: 1.5,
     task_options: {drop_constraint: true, amplitude_deg: 30.0, sweep_s: 5.0, hold_s: 1.5, cycles: 1},
     paper: "8/10 complete (hardware)"}
  - {name: mismatch_no_constraint, label: "Without constraint, plant friction x0.5, mass x1.5", task: reorientation,
     plant_friction_scale: 0.5, plant_mass_scale: 1.5,
     task_options: {drop_constraint: false, amplitude_deg: 30.0, sweep_s: 5.0, hold_s: 1.5, cycles: 1},
     paper: "3/10 complete (hardware)"}

experiments:
  - name: reorientation
    kind: reorientation
    title: "Reorientation with a wrong twin: with and without the rollout constraint (realistic sensing)"
    reference: mismatch_constraint
    conditions: [mismatch_constraint, mismatch_no_constraint]
