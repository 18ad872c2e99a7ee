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
      num_samples: 500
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
  group: Ours
  label: Ours (w_tips 30 to contacts, w_world_height 90, shaped twin, drop cost)
  name: arm_hand_ours
  num_samples: 500
  object_af_m: null
  paper: 8/10 (9/10 grasped)
  plant_friction_scale: 1.0
  plant_mass_scale: 1.0
  task: arm-hand
  task_options: {ee_knot_correlation: 0.8, ee_pos_refine_m: 0.02, residual_explore_rad: 0.3,
    residual_refine_rad: 0.03, tips_to_contacts: true, twin_follows_law: true, w_drop: 10.0,
    w_tips: 30.0, w_world_height: 90.0}
  trials: null
  twin_ensemble: null
  twin_friction_scale: 1.0
  twin_mass_scale: 1.0
  vary_placement: false
- duration_s: 4.0
  group: Ours
  label: 'Grasp: Ours (primitive, w_height 100)'
  name: grasp_ours
  num_samples: 350
  object_af_m: null
  paper: 9/10
  plant_friction_scale: 1.0
  plant_mass_scale: 1.0
  task: grasp
  task_options: {action_space: primitive, residual_explore_rad: 0.3, residual_refine_rad: 0.03,
    w_height: 100.0}
  trials: null
  twin_ensemble: null
  twin_friction_scale: 1.0
  twin_mass_scale: 1.0
  vary_placement: false
- duration_s: 4.0
  group: No primitive
  label: 'Grasp: No primitive (joint space, w_height 100)'
  name: grasp_noprim
  num_samples: 350
  object_af_m: null
  paper: 0/10
  plant_friction_scale: 1.0
  plant_mass_scale: 1.0
  task: grasp
  task_options: {action_space: joint, residual_explore_rad: 0.3, residual_refine_rad: 0.03,
    w_height: 100.0}
  trials: null
  twin_ensemble: null
  twin_friction_scale: 1.0
  twin_mass_scale: 1.0
  vary_placement: false
description: Arm-hand reach-grasp-transport at N = 500 on seeds 130-139, with the
  Franka's Cartesian impedance law in the plant and realistic sensing; the fingertip
  term (w_tips 30) pulling each tip to its contact of the designed grasp, a height
  weight (w_world_height 90), a 2 cm end-effector refine floor, the law-shaped twin
  palm, hand floors 0.3 / 0.03 rad, palm noise correlated over the knots and the drop
  cost (a carried prism set back on the table is charged per rollout step); and grasp
  and lift, Ours against No primitive, on the same seeds.
duration_s: 8.0
experiments:
- conditions: [arm_hand_ours]
  kind: arm_hand
  name: arm_hand
  pooled: []
  reference: ''
  title: Arm-hand reach-grasp-transport (joint-level Panda, Cartesian impedance, realistic
    sensing)
- conditions: [grasp_ours, grasp_noprim]
  kind: grasp
  name: grasp
  pooled: []
  reference: grasp_ours
  title: 'Grasp and lift: Ours vs No primitive (realistic sensing)'
name: arm_hand
placement_radius_m: 0.0125
seed: 130
threads_per_trial: 1
trials: 10
