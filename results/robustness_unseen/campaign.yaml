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
  logging: {period_s: 0.01, plots: false, replay: false, replay_fps: 30.0}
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
  group: ''
  label: 37.5 mm
  name: size_37.5mm
  num_samples: null
  object_af_m: 0.0375
  paper: ''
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
  label: 36 mm, plant friction x0.5, mass x1.5
  name: size_36mm_friction_x0.5_mass_x1.5
  num_samples: null
  object_af_m: 0.036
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
  label: 42.5 mm, plant friction x1.5
  name: size_42.5mm_friction_x1.5
  num_samples: null
  object_af_m: 0.0425
  paper: ''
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
  label: plant friction x1.5, mass x0.5
  name: plant_friction_x1.5_mass_x0.5
  num_samples: null
  object_af_m: null
  paper: ''
  plant_friction_scale: 1.5
  plant_mass_scale: 0.5
  task: rotation
  task_options: {}
  trials: null
  twin_ensemble: null
  twin_friction_scale: 1.0
  twin_mass_scale: 1.0
  vary_placement: true
description: In-hand rotation at the defaults at 37.5 mm, at 36 / 42.5 mm with the
  plant's object off the twin, and with a grippy light prism, realistic sensing, 30
  s, 2 trials each on seeds nothing was tuned on.
duration_s: 30.0
experiments:
- conditions: [size_37.5mm, size_36mm_friction_x0.5_mass_x1.5, size_42.5mm_friction_x1.5,
    plant_friction_x1.5_mass_x0.5]
  kind: model_mismatch
  name: unseen
  pooled: []
  reference: size_37.5mm
  title: Rotation in worlds no default was tuned on (realistic sensing, 30 s)
name: robustness_unseen
placement_radius_m: 0.0125
seed: 6000
threads_per_trial: 1
trials: 2
