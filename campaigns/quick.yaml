# Every condition of the paper's Sec. III, with short trials and two seeds (three for
# grasping and reorientation, whose trials are cheap; one arm-hand trial): a smoke test of
# the whole pipeline and a first look at the trends, not the paper's statistics (for
# those, campaigns/paper.yaml). Run and report:
#
#   primpc campaign run campaigns/quick.yaml            # -> runs/campaigns/quick/
#   primpc campaign report runs/campaigns/quick
#
# Budget, from the measured cost (~0.45 s wall per planner update at N = 350 on 2
# threads, one update per 38 ms simulated: ~24 CPU-s per simulated s, scaled with N):
# `primpc campaign run campaigns/quick.yaml --dry-run` prints ~127 min on 2 cores (the
# previous version, 88 min, took 79 min on a 2-core Intel Xeon). The plant-mismatch and
# robust-rollout rows here are short looks at what campaigns/robustness.yaml (5 x 30 s per
# world) and robust_rollouts.yaml measure.
# Conditions that the paper evaluates over attempts (they never complete a turn) get 6 s,
# those evaluated over 3-minute trials get 12 s: one or two full turns at the rotation
# defaults (~65 deg/s), too few for speeds and success ratios (those need paper.yaml).
#
name: quick
description: >-
  Every condition of the paper (Sec. III) with 2 trials each (3 for grasping and
  reorientation, 1 for arm-hand), 6-12 s of simulated time per rotation trial: checks the
  pipeline end to end; not enough turns for the paper's statistics.
seed: 0
trials: 2
duration_s: 12.0
placement_radius_m: 0.0125   # placements within a 2.5 cm disc of the nominal one (paper: 2-3 cm)
threads_per_trial: 1         # 2 cores -> 2 trials at once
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
  logging: {plots: true, replay: false}   # replay.html is ~1 MB per simulated second

conditions:
  # -- in-hand rotation: rollout budget -------------------------------------------------
  - {name: ours_n100, label: "Ours, N=100", group: Ours, num_samples: 100, paper: "46.2% (6/13)"}
  - {name: ours_n350, label: Ours, group: Ours, num_samples: 350, paper: "100% (86/86), 18.78 deg/s, 0 drops, 37.7 ms"}
  - {name: ours_n600, label: "Ours, N=600", group: Ours, num_samples: 600, paper: "85.3% (64/75), 51.6 ms"}
  - {name: noprim_n100, label: "No primitive, N=100", group: No primitive, num_samples: 100, duration_s: 6.0,
     task_options: {action_space: joint, residual_explore_rad: 1.0, residual_refine_rad: 0.1}, paper: "0 turns, max 120-150 deg"}
  - {name: noprim_n350, label: "No primitive (sigma 1.0)", group: No primitive, num_samples: 350, duration_s: 6.0,
     task_options: {action_space: joint, residual_explore_rad: 1.0, residual_refine_rad: 0.1}, paper: "0/10, max 120-150 deg"}
  - {name: noprim_n600, label: "No primitive, N=600", group: No primitive, num_samples: 600, duration_s: 6.0,
     task_options: {action_space: joint, residual_explore_rad: 1.0, residual_refine_rad: 0.1}, paper: "0 turns, max 120-150 deg"}
  # -- ablations (refine = 0.1 x explore for the No primitive sweep) ---------------------
  - {name: noprim_sigma0.5, label: "No primitive (sigma 0.5)", group: No primitive, duration_s: 6.0,
     task_options: {action_space: joint, residual_explore_rad: 0.5, residual_refine_rad: 0.05}, paper: "0/10"}
  - {name: noprim_sigma1.5, label: "No primitive (sigma 1.5)", group: No primitive, duration_s: 6.0,
     task_options: {action_space: joint, residual_explore_rad: 1.5, residual_refine_rad: 0.15}, paper: "0/10"}
  - {name: no_residual, label: No residual, duration_s: 6.0, task_options: {action_space: no_residual}, paper: "0/10, 163.7 +- 123.8 deg, 9/10 kept"}
  # No constraint: the object-table (drop) constraint off; the task's palm-support rule stays.
  - {name: no_constraint, label: No constraint, task_options: {drop_constraint: false}, paper: "57.1% (72/126), 20.42 deg/s"}
  # -- object sizes: the 40 mm primitive's basis, a gait cycle made for the prism ---------
  - {name: size_35mm, label: 35 mm, object_af_m: 0.035, paper: "97.9% (93/95), 2 drops"}
  - {name: size_45mm, label: 45 mm, object_af_m: 0.045, paper: "98.4% (61/62), 13.17 deg/s, 1 drop"}
  # -- model mismatch, the paper's way: the planner twin's object off, the plant unchanged.
  #    The rotation twin already believes the prism's friction x0.5 (its default,
  #    TaskEntry.twin_friction_scale): a twin friction factor multiplies that belief. ------
  - {name: twin_friction_x0.5, label: "twin friction x0.5 (0.25 of the plant's)", twin_friction_scale: 0.5, paper: "13.03 deg/s (80.9-100% across mismatch rows)"}
  - {name: twin_friction_x1.5, label: "twin friction x1.5 (0.75 of the plant's)", twin_friction_scale: 1.5, paper: "80.9-100% across mismatch rows"}
  - {name: twin_mass_x0.5, label: "twin mass x0.5", twin_mass_scale: 0.5, paper: "18 drops in 30 min"}
  - {name: twin_mass_x1.5, label: "twin mass x1.5", twin_mass_scale: 1.5, paper: "80.9-100% across mismatch rows"}
  # -- model mismatch, issue 18's way: the plant's object off, the twin at its defaults;
  #    and robust rollouts (4 randomised twins, CVaR of the worst half) in the hardest one --
  - {name: plant_friction_x0.5, label: "plant friction x0.5", plant_friction_scale: 0.5, paper: "80.9-100% across mismatch rows (twin off by +-50%)"}
  - {name: plant_friction_x1.5, label: "plant friction x1.5", plant_friction_scale: 1.5, paper: "80.9-100% across mismatch rows"}
  - {name: plant_mass_x0.5, label: "plant mass x0.5", plant_mass_scale: 0.5, paper: "80.9-100% across mismatch rows"}
  - {name: plant_mass_x1.5, label: "plant mass x1.5", plant_mass_scale: 1.5, paper: "80.9-100% across mismatch rows"}
  - {name: plant_friction_x0.5_mass_x1.5, label: "plant friction x0.5, mass x1.5", plant_friction_scale: 0.5,
     plant_mass_scale: 1.5}
  - {name: plant_friction_x0.5_mass_x1.5_ensemble, label: "plant friction x0.5, mass x1.5, 4 twins (CVaR 0.5)",
     plant_friction_scale: 0.5, plant_mass_scale: 1.5, num_samples: 348,   # 87 candidates in each twin
     twin_ensemble: {num_twins: 4, risk: cvar, cvar_fraction: 0.5}}
  # -- grasping from the table: same open-hand start every trial ---------------------------
  # With the paper's weights (w_height 10, w_rot 1) the planner never lifts in our twin (a
  # tilt costs more than a small lift gains); w_height 100 lifts (10-s probe: 6.8 cm at 3 s).
  # Both arms of the comparison use the same cost; the paper-weight run is kept as a row.
  - {name: grasp_ours, label: "Ours (w_height 100)", group: Ours, task: grasp, trials: 3, duration_s: 4.0,
     vary_placement: false, task_options: {action_space: primitive, w_height: 100.0}, paper: "9/10"}
  - {name: grasp_noprim, label: "No primitive (w_height 100)", group: No primitive, task: grasp, trials: 3,
     duration_s: 4.0, vary_placement: false, task_options: {action_space: joint, w_height: 100.0}, paper: "0/10"}
  - {name: grasp_ours_paper_w, label: "Ours (paper weights 10 / 1)", group: Ours, task: grasp, trials: 3,
     duration_s: 4.0, vary_placement: false,
     task_options: {action_space: primitive, w_height: 10.0, w_rot: 1.0, residual_explore_rad: 1.0, residual_refine_rad: 0.1}}
  # -- reorientation (the task samples in joint space, as in the paper) ---------------------
  # A one-cycle, 20 deg sequence at the paper's 6 deg/s (3.5 s sweep, 1 s hold each way:
  # 9 s, run 9.5 s) so that a short trial can complete it; paper.yaml runs the full 60 deg x 2 cycles.
  - {name: reorient_constraint, label: With constraint, task: reorientation, trials: 3, duration_s: 9.5,
     task_options: {drop_constraint: true, amplitude_deg: 20.0, sweep_s: 3.5, hold_s: 1.0, cycles: 1}, paper: "8/10 complete, RMSE 7.87 deg, hold 1.88 deg"}
  - {name: reorient_no_constraint, label: Without constraint, task: reorientation, trials: 3, duration_s: 9.5,
     task_options: {drop_constraint: false, amplitude_deg: 20.0, sweep_s: 3.5, hold_s: 1.0, cycles: 1}, paper: "3/10 complete, RMSE 8.26 deg, hold 1.72 deg"}
  # The twin perfect, the constraint has nothing to prevent; with the plant's prism
  # slipperier and heavier than the twin's, a plan the twin thinks safe can drop it.
  - {name: reorient_mismatch_constraint, label: "With constraint, plant friction x0.5, mass x1.5", task: reorientation,
     trials: 2, duration_s: 9.5, plant_friction_scale: 0.5, plant_mass_scale: 1.5,
     task_options: {drop_constraint: true, amplitude_deg: 20.0, sweep_s: 3.5, hold_s: 1.0, cycles: 1}}
  - {name: reorient_mismatch_no_constraint, label: "Without constraint, plant friction x0.5, mass x1.5", task: reorientation,
     trials: 2, duration_s: 9.5, plant_friction_scale: 0.5, plant_mass_scale: 1.5,
     task_options: {drop_constraint: false, amplitude_deg: 20.0, sweep_s: 3.5, hold_s: 1.0, cycles: 1}}
  # -- arm-hand reach-grasp-transport, N = 500: one smoke trial (~10 CPU-min); measured in arm_hand.yaml
  - {name: arm_hand, label: Arm-hand, task: arm-hand, trials: 1, num_samples: 500, duration_s: 6.0, vary_placement: false, paper: "8/10 (9/10 grasped)"}

experiments:
  - name: rollout_budget
    kind: rotation_budget
    title: "Rotation: effect of the rollout budget N"
    reference: ours_n350
    conditions: [ours_n100, ours_n350, ours_n600, noprim_n100, noprim_n350, noprim_n600]
  - name: ablation
    kind: rotation_ablation
    title: "Rotation: component ablations"
    reference: ours_n350
    conditions: [ours_n350, no_constraint, noprim_sigma0.5, noprim_n350, noprim_sigma1.5, no_residual]
    pooled: [noprim_sigma0.5, noprim_n350, noprim_sigma1.5, no_residual]
  - name: object_size
    kind: object_size
    title: "Rotation: transfer across object sizes (40 mm primitive)"
    reference: ours_n350
    conditions: [size_35mm, ours_n350, size_45mm]
  - name: model_mismatch
    kind: model_mismatch
    title: "Rotation: model mismatch in the twin (+-50 %)"
    reference: ours_n350
    conditions: [ours_n350, twin_friction_x0.5, twin_friction_x1.5, twin_mass_x0.5, twin_mass_x1.5]
  - name: plant_mismatch
    kind: model_mismatch
    title: "Rotation: the world off the twin (+-50 %), and robust rollouts"
    reference: ours_n350
    conditions: [ours_n350, plant_friction_x0.5, plant_friction_x1.5, plant_mass_x0.5, plant_mass_x1.5,
                 plant_friction_x0.5_mass_x1.5, plant_friction_x0.5_mass_x1.5_ensemble]
  - name: grasp
    kind: grasp
    title: "Grasping: Ours vs No primitive"
    reference: grasp_ours
    conditions: [grasp_ours, grasp_noprim, grasp_ours_paper_w]
  - name: reorientation
    kind: reorientation
    title: "Reorientation: with and without the rollout constraint"
    reference: reorient_constraint
    conditions: [reorient_constraint, reorient_no_constraint, reorient_mismatch_constraint, reorient_mismatch_no_constraint]
  - name: arm_hand
    kind: arm_hand
    title: "Arm-hand reach-grasp-transport"
    conditions: [arm_hand]
