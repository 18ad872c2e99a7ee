base:
  controller:
    estimator: {max_encoder_age_s: 0.05, max_mocap_age_s: 0.1, object_joint: object_free,
      offset_s: 0.001, period_s: 0.01, velocity_filter_tau_s: 0.005}
    mpc: {hold_duration_s: 1000000.0, latency_s: 0.038, offset_s: 0.002, poll_period_s: 0.003,
      timing: simulated, update_period_s: 0.038}
    planner:
      chunk_steps: 0
      failure_cost: 1000000.0
      horizon_s: 0.5
      interpolation: cubic
      iterations: 1
      nthread: 0
      num_knots: 6
      num_samples: 350
      optimizer: {explore_fraction: 0.5, mean_smoothing: 0.0, num_elites: 10}
    source: {ee_max_angular_speed_rad_s: 2.5, ee_max_speed_m_s: 1.7, period_s: 0.003}
  duration_s: 2.0
  logging: {period_s: 0.01, plots: true, replay: false, replay_fps: 30.0}
  plant:
    arm: impedance
    arm_impedance:
      joint_velocity_limits_rad_s: [2.175, 2.175, 2.175, 2.175, 2.61, 2.61, 2.61]
      max_acceleration_m_s2: 10.0
      max_angular_acceleration_rad_s2: 20.0
      max_angular_speed_rad_s: 1.5
      max_position_error_m: 0.05
      max_rotation_error_rad: 0.5
      max_speed_m_s: 0.5
      nullspace_posture_rad: [0.0, 0.0, 0.0, -1.57079, 0.0, 1.57079, -0.7853]
      nullspace_stiffness_nm_rad: 5.0
      period_s: 0.001
      rotational_damping_ratio: 0.25
      rotational_stiffness_nm_rad: 100.0
      torque_limits_nm: [87.0, 87.0, 87.0, 87.0, 12.0, 12.0, 12.0]
      torque_rate_limit_nm_s: 1000.0
      translational_damping_ratio: 1.0
      translational_stiffness_n_m: 2000.0
      velocity_feedforward: true
      velocity_guard_fraction: 0.8
      velocity_guard_gain_nm_s_rad: 50.0
    friction_scale: 1.0
    mass_scale: 1.0
    sensors: {encoder_dropout_probability: 0.002, encoder_latency_s: 0.002, encoder_noise_rad: 0.002,
      encoder_period_s: 0.003, mocap_dropout_probability: 0.05, mocap_latency_s: 0.008,
      mocap_orientation_noise_rad: 0.005, mocap_period_s: 0.008333, mocap_position_noise_m: 0.0003}
    solver_iterations: 0
    timestep_s: 0.002
  scene:
    finger_kp_nm_per_rad: 3.0
    object_af_m: 0.04
    object_length_m: 0.08
    object_mass_kg: 0.05
    object_offset_m: [0.01, -0.01, 0.07]
  seed: 0
  task: hold
  task_options: {}
  twin:
    ccd_iterations: 0
    collisions: all
    cone: elliptic
    ensemble:
      cvar_fraction: 0.25
      friction_scale_range: [0.5, 1.5]
      mass_scale_range: [0.5, 1.5]
      num_twins: 0
      object_af_spread_m: 0.0
      risk: mean
      seed: 0
    impratio: 5.0
    integrator: euler
    ls_iterations: 0
    mass_scale: 1.0
    solver_iterations: 0
    solver_tolerance: 0.001
    timestep_s: 0.01
conditions:
- duration_s: null
  group: Ours
  label: Ours, N=100
  name: ours_n100
  num_samples: 100
  object_af_m: null
  paper: 46.2% (6/13)
  plant_friction_scale: 1.0
  plant_mass_scale: 1.0
  task: rotation
  task_options: {}
  trials: null
  twin_ensemble: null
  twin_friction_scale: 1.0
  twin_mass_scale: 1.0
  vary_placement: true
- duration_s: null
  group: Ours
  label: Ours
  name: ours_n350
  num_samples: 350
  object_af_m: null
  paper: 100% (86/86), 18.78 deg/s, 0 drops, 37.7 ms
  plant_friction_scale: 1.0
  plant_mass_scale: 1.0
  task: rotation
  task_options: {}
  trials: null
  twin_ensemble: null
  twin_friction_scale: 1.0
  twin_mass_scale: 1.0
  vary_placement: true
- duration_s: null
  group: Ours
  label: Ours, N=600
  name: ours_n600
  num_samples: 600
  object_af_m: null
  paper: 85.3% (64/75), 51.6 ms
  plant_friction_scale: 1.0
  plant_mass_scale: 1.0
  task: rotation
  task_options: {}
  trials: null
  twin_ensemble: null
  twin_friction_scale: 1.0
  twin_mass_scale: 1.0
  vary_placement: true
- duration_s: 6.0
  group: No primitive
  label: No primitive, N=100
  name: noprim_n100
  num_samples: 100
  object_af_m: null
  paper: 0 turns, max 120-150 deg
  plant_friction_scale: 1.0
  plant_mass_scale: 1.0
  task: rotation
  task_options: {action_space: joint, residual_explore_rad: 1.0, residual_refine_rad: 0.1}
  trials: null
  twin_ensemble: null
  twin_friction_scale: 1.0
  twin_mass_scale: 1.0
  vary_placement: true
- duration_s: 6.0
  group: No primitive
  label: No primitive (sigma 1.0)
  name: noprim_n350
  num_samples: 350
  object_af_m: null
  paper: 0/10, max 120-150 deg
  plant_friction_scale: 1.0
  plant_mass_scale: 1.0
  task: rotation
  task_options: {action_space: joint, residual_explore_rad: 1.0, residual_refine_rad: 0.1}
  trials: null
  twin_ensemble: null
  twin_friction_scale: 1.0
  twin_mass_scale: 1.0
  vary_placement: true
- duration_s: 6.0
  group: No primitive
  label: No primitive, N=600
  name: noprim_n600
  num_samples: 600
  object_af_m: null
  paper: 0 turns, max 120-150 deg
  plant_friction_scale: 1.0
  plant_mass_scale: 1.0
  task: rotation
  task_options: {action_space: joint, residual_explore_rad: 1.0, residual_refine_rad: 0.1}
  trials: null
  twin_ensemble: null
  twin_friction_scale: 1.0
  twin_mass_scale: 1.0
  vary_placement: true
- duration_s: 6.0
  group: No primitive
  label: No primitive (sigma 0.5)
  name: noprim_sigma0.5
  num_samples: null
  object_af_m: null
  paper: 0/10
  plant_friction_scale: 1.0
  plant_mass_scale: 1.0
  task: rotation
  task_options: {action_space: joint, residual_explore_rad: 0.5, residual_refine_rad: 0.05}
  trials: null
  twin_ensemble: null
  twin_friction_scale: 1.0
  twin_mass_scale: 1.0
  vary_placement: true
- duration_s: 6.0
  group: No primitive
  label: No primitive (sigma 1.5)
  name: noprim_sigma1.5
  num_samples: null
  object_af_m: null
  paper: 0/10
  plant_friction_scale: 1.0
  plant_mass_scale: 1.0
  task: rotation
  task_options: {action_space: joint, residual_explore_rad: 1.5, residual_refine_rad: 0.15}
  trials: null
  twin_ensemble: null
  twin_friction_scale: 1.0
  twin_mass_scale: 1.0
  vary_placement: true
- duration_s: 6.0
  group: ''
  label: No residual
  name: no_residual
  num_samples: null
  object_af_m: null
  paper: 0/10, 163.7 +- 123.8 deg, 9/10 kept
  plant_friction_scale: 1.0
  plant_mass_scale: 1.0
  task: rotation
  task_options: {action_space: no_residual}
  trials: null
  twin_ensemble: null
  twin_friction_scale: 1.0
  twin_mass_scale: 1.0
  vary_placement: true
- duration_s: null
  group: ''
  label: No constraint
  name: no_constraint
  num_samples: null
  object_af_m: null
  paper: 57.1% (72/126), 20.42 deg/s
  plant_friction_scale: 1.0
  plant_mass_scale: 1.0
  task: rotation
  task_options: {drop_constraint: false}
  trials: null
  twin_ensemble: null
  twin_friction_scale: 1.0
  twin_mass_scale: 1.0
  vary_placement: true
- duration_s: null
  group: ''
  label: 35 mm
  name: size_35mm
  num_samples: null
  object_af_m: 0.035
  paper: 97.9% (93/95), 2 drops
  plant_friction_scale: 1.0
  plant_mass_scale: 1.0
  task: rotation
  task_options: {}
  trials: null
  twin_ensemble: null
  twin_friction_scale: 1.0
  twin_mass_scale: 1.0
  vary_placement: true
- duration_s: null
  group: ''
  label: 45 mm
  name: size_45mm
  num_samples: null
  object_af_m: 0.045
  paper: 98.4% (61/62), 13.17 deg/s, 1 drop
  plant_friction_scale: 1.0
  plant_mass_scale: 1.0
  task: rotation
  task_options: {}
  trials: null
  twin_ensemble: null
  twin_friction_scale: 1.0
  twin_mass_scale: 1.0
  vary_placement: true
- duration_s: null
  group: ''
  label: twin friction x0.5 (0.25 of the plant's)
  name: twin_friction_x0.5
  num_samples: null
  object_af_m: null
  paper: 13.03 deg/s (80.9-100% across mismatch rows)
  plant_friction_scale: 1.0
  plant_mass_scale: 1.0
  task: rotation
  task_options: {}
  trials: null
  twin_ensemble: null
  twin_friction_scale: 0.5
  twin_mass_scale: 1.0
  vary_placement: true
- duration_s: null
  group: ''
  label: twin friction x1.5 (0.75 of the plant's)
  name: twin_friction_x1.5
  num_samples: null
  object_af_m: null
  paper: 80.9-100% across mismatch rows
  plant_friction_scale: 1.0
  plant_mass_scale: 1.0
  task: rotation
  task_options: {}
  trials: null
  twin_ensemble: null
  twin_friction_scale: 1.5
  twin_mass_scale: 1.0
  vary_placement: true
- duration_s: null
  group: ''
  label: twin mass x0.5
  name: twin_mass_x0.5
  num_samples: null
  object_af_m: null
  paper: 18 drops in 30 min
  plant_friction_scale: 1.0
  plant_mass_scale: 1.0
  task: rotation
  task_options: {}
  trials: null
  twin_ensemble: null
  twin_friction_scale: 1.0
  twin_mass_scale: 0.5
  vary_placement: true
- duration_s: null
  group: ''
  label: twin mass x1.5
  name: twin_mass_x1.5
  num_samples: null
  object_af_m: null
  paper: 80.9-100% across mismatch rows
  plant_friction_scale: 1.0
  plant_mass_scale: 1.0
  task: rotation
  task_options: {}
  trials: null
  twin_ensemble: null
  twin_friction_scale: 1.0
  twin_mass_scale: 1.5
  vary_placement: true
- duration_s: null
  group: ''
  label: plant friction x0.5
  name: plant_friction_x0.5
  num_samples: null
  object_af_m: null
  paper: 80.9-100% across mismatch rows (twin off by +-50%)
  plant_friction_scale: 0.5
  plant_mass_scale: 1.0
  task: rotation
  task_options: {}
  trials: null
  twin_ensemble: null
  twin_friction_scale: 1.0
  twin_mass_scale: 1.0
  vary_placement: true
- duration_s: null
  group: ''
  label: plant friction x1.5
  name: plant_friction_x1.5
  num_samples: null
  object_af_m: null
  paper: 80.9-100% across mismatch rows
  plant_friction_scale: 1.5
  plant_mass_scale: 1.0
  task: rotation
  task_options: {}
  trials: null
  twin_ensemble: null
  twin_friction_scale: 1.0
  twin_mass_scale: 1.0
  vary_placement: true
- duration_s: null
  group: ''
  label: plant mass x0.5
  name: plant_mass_x0.5
  num_samples: null
  object_af_m: null
  paper: 80.9-100% across mismatch rows
  plant_friction_scale: 1.0
  plant_mass_scale: 0.5
  task: rotation
  task_options: {}
  trials: null
  twin_ensemble: null
  twin_friction_scale: 1.0
  twin_mass_scale: 1.0
  vary_placement: true
- duration_s: null
  group: ''
  label: plant mass x1.5
  name: plant_mass_x1.5
  num_samples: null
  object_af_m: null
  paper: 80.9-100% across mismatch rows
  plant_friction_scale: 1.0
  plant_mass_scale: 1.5
  task: rotation
  task_options: {}
  trials: null
  twin_ensemble: null
  twin_friction_scale: 1.0
  twin_mass_scale: 1.0
  vary_placement: true
- duration_s: null
  group: ''
  label: plant friction x0.5, mass x1.5
  name: plant_friction_x0.5_mass_x1.5
  num_samples: null
  object_af_m: null
  paper: ''
  plant_friction_scale: 0.5
  plant_mass_scale: 1.5
  task: rotation
  task_options: {}
  trials: null
  twin_ensemble: null
  twin_friction_scale: 1.0
  twin_mass_scale: 1.0
  vary_placement: true
- duration_s: null
  group: ''
  label: plant friction x0.5, mass x1.5, 4 twins (CVaR 0.5)
  name: plant_friction_x0.5_mass_x1.5_ensemble
  num_samples: 348
  object_af_m: null
  paper: ''
  plant_friction_scale: 0.5
  plant_mass_scale: 1.5
  task: rotation
  task_options: {}
  trials: null
  twin_ensemble:
    cvar_fraction: 0.5
    friction_scale_range: [0.5, 1.5]
    mass_scale_range: [0.5, 1.5]
    num_twins: 4
    object_af_spread_m: 0.0
    risk: cvar
    seed: 0
  twin_friction_scale: 1.0
  twin_mass_scale: 1.0
  vary_placement: true
- duration_s: 4.0
  group: Ours
  label: Ours (w_height 100)
  name: grasp_ours
  num_samples: null
  object_af_m: null
  paper: 9/10
  plant_friction_scale: 1.0
  plant_mass_scale: 1.0
  task: grasp
  task_options: {action_space: primitive, w_height: 100.0}
  trials: 3
  twin_ensemble: null
  twin_friction_scale: 1.0
  twin_mass_scale: 1.0
  vary_placement: false
- duration_s: 4.0
  group: No primitive
  label: No primitive (w_height 100)
  name: grasp_noprim
  num_samples: null
  object_af_m: null
  paper: 0/10
  plant_friction_scale: 1.0
  plant_mass_scale: 1.0
  task: grasp
  task_options: {action_space: joint, w_height: 100.0}
  trials: 3
  twin_ensemble: null
  twin_friction_scale: 1.0
  twin_mass_scale: 1.0
  vary_placement: false
- duration_s: 4.0
  group: Ours
  label: Ours (paper weights 10 / 1)
  name: grasp_ours_paper_w
  num_samples: null
  object_af_m: null
  paper: ''
  plant_friction_scale: 1.0
  plant_mass_scale: 1.0
  task: grasp
  task_options: {action_space: primitive, residual_explore_rad: 1.0, residual_refine_rad: 0.1,
    w_height: 10.0, w_rot: 1.0}
  trials: 3
  twin_ensemble: null
  twin_friction_scale: 1.0
  twin_mass_scale: 1.0
  vary_placement: false
- duration_s: 9.5
  group: ''
  label: With constraint
  name: reorient_constraint
  num_samples: null
  object_af_m: null
  paper: 8/10 complete, RMSE 7.87 deg, hold 1.88 deg
  plant_friction_scale: 1.0
  plant_mass_scale: 1.0
  task: reorientation
  task_options: {amplitude_deg: 20.0, cycles: 1.0, drop_constraint: true, hold_s: 1.0,
    sweep_s: 3.5}
  trials: 3
  twin_ensemble: null
  twin_friction_scale: 1.0
  twin_mass_scale: 1.0
  vary_placement: true
- duration_s: 9.5
  group: ''
  label: Without constraint
  name: reorient_no_constraint
  num_samples: null
  object_af_m: null
  paper: 3/10 complete, RMSE 8.26 deg, hold 1.72 deg
  plant_friction_scale: 1.0
  plant_mass_scale: 1.0
  task: reorientation
  task_options: {amplitude_deg: 20.0, cycles: 1.0, drop_constraint: false, hold_s: 1.0,
    sweep_s: 3.5}
  trials: 3
  twin_ensemble: null
  twin_friction_scale: 1.0
  twin_mass_scale: 1.0
  vary_placement: true
- duration_s: 9.5
  group: ''
  label: With constraint, plant friction x0.5, mass x1.5
  name: reorient_mismatch_constraint
  num_samples: null
  object_af_m: null
  paper: ''
  plant_friction_scale: 0.5
  plant_mass_scale: 1.5
  task: reorientation
  task_options: {amplitude_deg: 20.0, cycles: 1.0, drop_constraint: true, hold_s: 1.0,
    sweep_s: 3.5}
  trials: 2
  twin_ensemble: null
  twin_friction_scale: 1.0
  twin_mass_scale: 1.0
  vary_placement: true
- duration_s: 9.5
  group: ''
  label: Without constraint, plant friction x0.5, mass x1.5
  name: reorient_mismatch_no_constraint
  num_samples: null
  object_af_m: null
  paper: ''
  plant_friction_scale: 0.5
  plant_mass_scale: 1.5
  task: reorientation
  task_options: {amplitude_deg: 20.0, cycles: 1.0, drop_constraint: false, hold_s: 1.0,
    sweep_s: 3.5}
  trials: 2
  twin_ensemble: null
  twin_friction_scale: 1.0
  twin_mass_scale: 1.0
  vary_placement: true
- duration_s: 6.0
  group: ''
  label: Arm-hand
  name: arm_hand
  num_samples: 500
  object_af_m: null
  paper: 8/10 (9/10 grasped)
  plant_friction_scale: 1.0
  plant_mass_scale: 1.0
  task: arm-hand
  task_options: {}
  trials: 1
  twin_ensemble: null
  twin_friction_scale: 1.0
  twin_mass_scale: 1.0
  vary_placement: false
description: 'Every condition of the paper (Sec. III) with 2 trials each (3 for grasping
  and reorientation, 1 for arm-hand), 6-12 s of simulated time per rotation trial:
  checks the pipeline end to end; not enough turns for the paper''s statistics.'
duration_s: 12.0
experiments:
- conditions: [ours_n100, ours_n350, ours_n600, noprim_n100, noprim_n350, noprim_n600]
  kind: rotation_budget
  name: rollout_budget
  pooled: []
  reference: ours_n350
  title: 'Rotation: effect of the rollout budget N'
- conditions: [ours_n350, no_constraint, noprim_sigma0.5, noprim_n350, noprim_sigma1.5,
    no_residual]
  kind: rotation_ablation
  name: ablation
  pooled: [noprim_sigma0.5, noprim_n350, noprim_sigma1.5, no_residual]
  reference: ours_n350
  title: 'Rotation: component ablations'
- conditions: [size_35mm, ours_n350, size_45mm]
  kind: object_size
  name: object_size
  pooled: []
  reference: ours_n350
  title: 'Rotation: transfer across object sizes (40 mm primitive)'
- conditions: [ours_n350, twin_friction_x0.5, twin_friction_x1.5, twin_mass_x0.5,
    twin_mass_x1.5]
  kind: model_mismatch
  name: model_mismatch
  pooled: []
  reference: ours_n350
  title: 'Rotation: model mismatch in the twin (+-50 %)'
- conditions: [ours_n350, plant_friction_x0.5, plant_friction_x1.5, plant_mass_x0.5,
    plant_mass_x1.5, plant_friction_x0.5_mass_x1.5, plant_friction_x0.5_mass_x1.5_ensemble]
  kind: model_mismatch
  name: plant_mismatch
  pooled: []
  reference: ours_n350
  title: 'Rotation: the world off the twin (+-50 %), and robust rollouts'
- conditions: [grasp_ours, grasp_noprim, grasp_ours_paper_w]
  kind: grasp
  name: grasp
  pooled: []
  reference: grasp_ours
  title: 'Grasping: Ours vs No primitive'
- conditions: [reorient_constraint, reorient_no_constraint, reorient_mismatch_constraint,
    reorient_mismatch_no_constraint]
  kind: reorientation
  name: reorientation
  pooled: []
  reference: reorient_constraint
  title: 'Reorientation: with and without the rollout constraint'
- conditions: [arm_hand]
  kind: arm_hand
  name: arm_hand
  pooled: []
  reference: ''
  title: Arm-hand reach-grasp-transport
name: quick
placement_radius_m: 0.0125
seed: 0
threads_per_trial: 1
trials: 2
