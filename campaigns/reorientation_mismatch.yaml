# Does the rollout drop constraint prevent drops when the twin is wrong? Heading
# reorientation (joint-space sampling, as in the paper) with the plant's prism slipperier
# and heavier than the twin believes (friction x0.5, mass x1.5: the hardest pair of the
# paper's +-50 % and of campaigns/robustness.yaml), with and without the constraint,
# realistic sensing. With a perfect twin the constraint has nothing to prevent
# (results/quick_before_gait_phase in git history at 6b88709: 3/3 vs 3/3).
# - mild_*: one 30 deg cycle at the paper's 6 deg/s (5 s sweeps, 1.5 s holds: 13 s). One
#   trial each: bit-identical runs (no rollout the constraint rejects ever mattered), so
#   more trials of it measure nothing.
# - fast60_*: the paper's 60 deg at twice its rate (5 s sweeps, 12 deg/s), one cycle:
#   13 s, run 13.5 s. Bit-identical again with and without: one trial each.
# - stress60_*: the same sequence with the plant's prism beyond the paper's range,
#   friction x0.3 and mass x2 against the nominal twin, so that plans the twin thinks
#   safe can drop it; 5 trials per arm on seeds 400-404, placements within a 2.5 cm
#   disc. Without the constraint first, so that a stopped campaign shows whether drops
#   happen.
# The paper's 60 deg x 2 cycles at 6 deg/s (52 s per trial) does not fit 2 cores.
#
#   tools/run_campaign_committing.sh campaigns/reorientation_mismatch.yaml results/reorientation_mismatch --workers 1
#   primpc campaign report results/reorientation_mismatch
name: reorientation_mismatch
description: >-
  Reorientation (one cycle, 30 or 60 deg) with and without the rollout drop constraint, plant
  friction x0.5 and mass x1.5 (and x0.3 / x2 beyond the paper's range) against a nominal
  twin, realistic sensing.
seed: 400
trials: 5
duration_s: 13.5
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
  - {name: mismatch_constraint, label: "With constraint, 30 deg at 6 deg/s", task: reorientation, trials: 1,
     plant_friction_scale: 0.5, plant_mass_scale: 1.5,
     task_options: {drop_constraint: true, amplitude_deg: 30.0, sweep_s: 5.0, hold_s: 1.5, cycles: 1},
     paper: "8/10 complete (hardware)"}
  - {name: mismatch_no_constraint, label: "Without constraint, 30 deg at 6 deg/s", task: reorientation, trials: 1,
     plant_friction_scale: 0.5, plant_mass_scale: 1.5,
     task_options: {drop_constraint: false, amplitude_deg: 30.0, sweep_s: 5.0, hold_s: 1.5, cycles: 1},
     paper: "3/10 complete (hardware)"}
  - {name: fast60_no_constraint, label: "Without constraint, 60 deg at 12 deg/s", task: reorientation, trials: 1,
     plant_friction_scale: 0.5, plant_mass_scale: 1.5,
     task_options: {drop_constraint: false, amplitude_deg: 60.0, sweep_s: 5.0, hold_s: 1.5, cycles: 1},
     paper: "3/10 complete (hardware, 6 deg/s)"}
  - {name: fast60_constraint, label: "With constraint, 60 deg at 12 deg/s", task: reorientation, trials: 1,
     plant_friction_scale: 0.5, plant_mass_scale: 1.5,
     task_options: {drop_constraint: true, amplitude_deg: 60.0, sweep_s: 5.0, hold_s: 1.5, cycles: 1},
     paper: "8/10 complete (hardware, 6 deg/s)"}
  - {name: stress60_no_constraint, label: "Without constraint, 60 deg at 12 deg/s, friction x0.3, mass x2",
     task: reorientation, plant_friction_scale: 0.3, plant_mass_scale: 2.0,
     task_options: {drop_constraint: false, amplitude_deg: 60.0, sweep_s: 5.0, hold_s: 1.5, cycles: 1}}
  - {name: stress60_constraint, label: "With constraint, 60 deg at 12 deg/s, friction x0.3, mass x2",
     task: reorientation, plant_friction_scale: 0.3, plant_mass_scale: 2.0,
     task_options: {drop_constraint: true, amplitude_deg: 60.0, sweep_s: 5.0, hold_s: 1.5, cycles: 1}}
  # Robust rollouts (planning.ensemble): N spread over 4 randomised twins, mean risk; a
  # rollout that drops in any twin is infeasible, so a slip the nominal twin misses can count.
  - {name: stress60_ensemble_constraint, label: "With constraint, 4 twins, 60 deg at 12 deg/s, friction x0.3, mass x2",
     task: reorientation, plant_friction_scale: 0.3, plant_mass_scale: 2.0, twin_ensemble: {num_twins: 4, risk: mean},
     task_options: {drop_constraint: true, amplitude_deg: 60.0, sweep_s: 5.0, hold_s: 1.5, cycles: 1}}

experiments:
  - name: reorientation_mild
    kind: reorientation
    title: "Reorientation with a wrong twin, 30 deg at 6 deg/s: with and without the rollout constraint"
    reference: mismatch_constraint
    conditions: [mismatch_constraint, mismatch_no_constraint]
  - name: reorientation_fast60
    kind: reorientation
    title: "Reorientation with a wrong twin, 60 deg at 12 deg/s: with and without the rollout constraint"
    reference: fast60_constraint
    conditions: [fast60_constraint, fast60_no_constraint]
  - name: reorientation_stress60
    kind: reorientation
    title: "Reorientation beyond the paper's mismatch (friction x0.3, mass x2), 60 deg at 12 deg/s"
    reference: stress60_constraint
    conditions: [stress60_constraint, stress60_no_constraint, stress60_ensemble_constraint]
