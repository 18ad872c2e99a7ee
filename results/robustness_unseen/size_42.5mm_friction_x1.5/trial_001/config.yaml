task: rotation
duration_s: 30.0
seed: 6001
scene:
  object_af_m: 0.0425
  object_length_m: 0.08
  object_mass_kg: 0.05
  object_offset_m: [-0.000678, -0.010034, 0.07]
  finger_kp_nm_per_rad: 3.0
task_options:
  absorb_clamp: !!bool 'true'
  action_space: !!str 'primitive'
  coef_explore_scale: 0.1
  coef_refine_scale: 0.03
  correction_decay_s: 0.2
  cycle_for_size: !!bool 'true'
  direction: 1.0
  drop_constraint: !!bool 'true'
  gait_phase: !!bool 'true'
  hold: !!str 'point'
  hold_x_m: 0.01
  hold_y_m: -0.003
  palm_constraint: !!bool 'true'
  phase_explore_rad: 0.1
  phase_rate_scale: 1.0
  phase_refine_rad: 0.02
  primitive_file: !!str ''
  residual_explore_rad: 1.0
  residual_refine_rad: 0.1
  w_par: 1.0
  w_perp: 100.0
  w_pos: 100000.0
twin:
  timestep_s: 0.01
  friction_scale: 0.5
  mass_scale: 1.0
  solver_iterations: 0
  collisions: all
  cone: elliptic
  impratio: 5.0
  ls_iterations: 0
  ccd_iterations: 0
  solver_tolerance: 0.001
  integrator: euler
  ensemble:
    num_twins: 0
    friction_scale_range: [0.5, 1.5]
    mass_scale_range: [0.5, 1.5]
    object_af_spread_m: 0.0
    risk: mean
    cvar_fraction: 0.25
    seed: 0
controller:
  estimator:
    period_s: 0.01
    offset_s: 0.001
    velocity_filter_tau_s: 0.005
    max_encoder_age_s: 0.05
    max_mocap_age_s: 0.1
    object_joint: object_free
  mpc:
    timing: simulated
    update_period_s: 0.038
    latency_s: 0.038
    offset_s: 0.002
    poll_period_s: 0.003
    hold_duration_s: 1000000.0
  planner:
    horizon_s: 0.5
    num_knots: 6
    interpolation: cubic
    num_samples: 350
    iterations: 1
    optimizer:
      num_elites: 10
      explore_fraction: 0.5
      mean_smoothing: 0.0
    failure_cost: 1000000.0
    nthread: 1
    chunk_steps: 0
  source:
    period_s: 0.003
    ee_max_speed_m_s: 1.7
    ee_max_angular_speed_rad_s: 2.5
plant:
  timestep_s: 0.002
  friction_scale: 1.5
  mass_scale: 1.0
  solver_iterations: 0
  sensors:
    encoder_period_s: 0.003
    mocap_period_s: 0.008333
    encoder_latency_s: 0.002
    mocap_latency_s: 0.008
    encoder_noise_rad: 0.002
    mocap_position_noise_m: 0.0003
    mocap_orientation_noise_rad: 0.005
    encoder_dropout_probability: 0.002
    mocap_dropout_probability: 0.05
  arm: impedance
  arm_impedance:
    translational_stiffness_n_m: 2000.0
    rotational_stiffness_nm_rad: 100.0
    translational_damping_ratio: 1.0
    rotational_damping_ratio: 0.25
    nullspace_stiffness_nm_rad: 5.0
    nullspace_posture_rad: [0.0, 0.0, 0.0, -1.57079, 0.0, 1.57079, -0.7853]
    max_speed_m_s: 0.5
    max_angular_speed_rad_s: 1.5
    max_acceleration_m_s2: 10.0
    max_angular_acceleration_rad_s2: 20.0
    torque_limits_nm: [87.0, 87.0, 87.0, 87.0, 12.0, 12.0, 12.0]
    torque_rate_limit_nm_s: 1000.0
    joint_velocity_limits_rad_s: [2.175, 2.175, 2.175, 2.175, 2.61, 2.61, 2.61]
    max_position_error_m: 0.05
    max_rotation_error_rad: 0.5
    velocity_feedforward: true
    velocity_guard_fraction: 0.8
    velocity_guard_gain_nm_s_rad: 50.0
    period_s: 0.001
logging:
  period_s: 0.01
  plots: false
  replay: false
  replay_fps: 30.0
