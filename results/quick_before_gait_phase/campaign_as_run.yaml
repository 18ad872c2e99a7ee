name: quick
conditions:
- name: ours_n100
  label: Ours, N=100
  group: Ours
  task: rotation
  task_options: {}
  num_samples: 100
  object_af_m: null
  twin_friction_scale: 1.0
  twin_mass_scale: 1.0
  trials: null
  duration_s: null
  vary_placement: true
- name: ours_n350
  label: Ours
  group: Ours
  task: rotation
  task_options: {}
  num_samples: 350
  object_af_m: null
  twin_friction_scale: 1.0
  twin_mass_scale: 1.0
  trials: null
  duration_s: null
  vary_placement: true
- name: ours_n600
  label: Ours, N=600
  group: Ours
  task: rotation
  task_options: {}
  num_samples: 600
  object_af_m: null
  twin_friction_scale: 1.0
  twin_mass_scale: 1.0
  trials: null
  duration_s: null
  vary_placement: true
- name: noprim_n100
  label: No primitive, N=100
  group: No primitive
  task: rotation
  task_options:
    action_space: joint
    residual_explore_rad: 1.0
    residual_refine_rad: 0.1
  num_samples: 100
  object_af_m: null
  twin_friction_scale: 1.0
  twin_mass_scale: 1.0
  trials: null
  duration_s: 6.0
  vary_placement: true
- name: noprim_n350
  label: No primitive (sigma 1.0)
  group: No primitive
  task: rotation
  task_options:
    action_space: joint
    residual_explore_rad: 1.0
    residual_refine_rad: 0.1
  num_samples: 350
  object_af_m: null
  twin_friction_scale: 1.0
  twin_mass_scale: 1.0
  trials: null
  duration_s: 6.0
  vary_placement: true
- name: noprim_n600
  label: No primitive, N=600
  group: No primitive
  task: rotation
  task_options:
    action_space: joint
    residual_explore_rad: 1.0
    residual_refine_rad: 0.1
  num_samples: 600
  object_af_m: null
  twin_friction_scale: 1.0
  twin_mass_scale: 1.0
  trials: null
  duration_s: 6.0
  vary_placement: true
- name: noprim_sigma0.5
  label: No primitive (sigma 0.5)
  group: No primitive
  task: rotation
  task_options:
    action_space: joint
    residual_explore_rad: 0.5
    residual_refine_rad: 0.05
  num_samples: null
  object_af_m: null
  twin_friction_scale: 1.0
  twin_mass_scale: 1.0
  trials: null
  duration_s: 6.0
  vary_placement: true
- name: noprim_sigma1.5
  label: No primitive (sigma 1.5)
  group: No primitive
  task: rotation
  task_options:
    action_space: joint
    residual_explore_rad: 1.5
    residual_refine_rad: 0.15
  num_samples: null
  object_af_m: null
  twin_friction_scale: 1.0
  twin_mass_scale: 1.0
  trials: null
  duration_s: 6.0
  vary_placement: true
- name: no_residual
  label: No residual
  group: ''
  task: rotation
  task_options:
    action_space: no_residual
  num_samples: null
  object_af_m: null
  twin_friction_scale: 1.0
  twin_mass_scale: 1.0
  trials: null
  duration_s: 6.0
  vary_placement: true
- name: no_constraint
  label: No constraint
  group: ''
  task: rotation
  task_options:
    drop_constraint: false
  num_samples: null
  object_af_m: null
  twin_friction_scale: 1.0
  twin_mass_scale: 1.0
  trials: null
  duration_s: null
  vary_placement: true
- name: size_35mm
  label: 35 mm
  group: ''
  task: rotation
  task_options: {}
  num_samples: null
  object_af_m: 0.035
  twin_friction_scale: 1.0
  twin_mass_scale: 1.0
  trials: null
  duration_s: null
  vary_placement: true
- name: size_45mm
  label: 45 mm
  group: ''
  task: rotation
  task_options: {}
  num_samples: null
  object_af_m: 0.045
  twin_friction_scale: 1.0
  twin_mass_scale: 1.0
  trials: null
  duration_s: null
  vary_placement: true
- name: twin_friction_x0.5
  label: friction x0.5
  group: ''
  task: rotation
  task_options: {}
  num_samples: null
  object_af_m: null
  twin_friction_scale: 0.5
  twin_mass_scale: 1.0
  trials: null
  duration_s: null
  vary_placement: true
- name: twin_friction_x1.5
  label: friction x1.5
  group: ''
  task: rotation
  task_options: {}
  num_samples: null
  object_af_m: null
  twin_friction_scale: 1.5
  twin_mass_scale: 1.0
  trials: null
  duration_s: null
  vary_placement: true
- name: twin_mass_x0.5
  label: mass x0.5
  group: ''
  task: rotation
  task_options: {}
  num_samples: null
  object_af_m: null
  twin_friction_scale: 1.0
  twin_mass_scale: 0.5
  trials: null
  duration_s: null
  vary_placement: true
- name: twin_mass_x1.5
  label: mass x1.5
  group: ''
  task: rotation
  task_options: {}
  num_samples: null
  object_af_m: null
  twin_friction_scale: 1.0
  twin_mass_scale: 1.5
  trials: null
  duration_s: null
  vary_placement: true
- name: grasp_ours
  label: Ours (w_height 100)
  group: Ours
  task: grasp
  task_options:
    action_space: primitive
    w_height: 100.0
  num_samples: null
  object_af_m: null
  twin_friction_scale: 1.0
  twin_mass_scale: 1.0
  trials: 3
  duration_s: 4.0
  vary_placement: false
- name: grasp_noprim
  label: No primitive (w_height 100)
  group: No primitive
  task: grasp
  task_options:
    action_space: joint
    w_height: 100.0
  num_samples: null
  object_af_m: null
  twin_friction_scale: 1.0
  twin_mass_scale: 1.0
  trials: 3
  duration_s: 4.0
  vary_placement: false
- name: grasp_ours_paper_w
  label: Ours (paper weights 10 / 1)
  group: Ours
  task: grasp
  task_options:
    action_space: primitive
  num_samples: null
  object_af_m: null
  twin_friction_scale: 1.0
  twin_mass_scale: 1.0
  trials: 3
  duration_s: 4.0
  vary_placement: false
- name: reorient_constraint
  label: With constraint
  group: ''
  task: reorientation
  task_options:
    drop_constraint: true
    amplitude_deg: 20.0
    sweep_s: 3.5
    hold_s: 1.0
    cycles: 1.0
  num_samples: null
  object_af_m: null
  twin_friction_scale: 1.0
  twin_mass_scale: 1.0
  trials: 3
  duration_s: 9.5
  vary_placement: true
- name: reorient_no_constraint
  label: Without constraint
  group: ''
  task: reorientation
  task_options:
    drop_constraint: false
    amplitude_deg: 20.0
    sweep_s: 3.5
    hold_s: 1.0
    cycles: 1.0
  num_samples: null
  object_af_m: null
  twin_friction_scale: 1.0
  twin_mass_scale: 1.0
  trials: 3
  duration_s: 9.5
  vary_placement: true
- name: arm_hand
  label: Arm-hand
  group: ''
  task: arm-hand
  task_options: {}
  num_samples: 500
  object_af_m: null
  twin_friction_scale: 1.0
  twin_mass_scale: 1.0
  trials: 3
  duration_s: 6.0
  vary_placement: false
description: 'Every condition of the paper (Sec. III) with 2 trials each, 6-12 s of
  simulated time per rotation trial: checks the pipeline end to end; not enough turns
  for the paper''s statistics.'
seed: 0
trials: 2
duration_s: 12.0
placement_radius_m: 0.0125
threads_per_trial: 1
base:
  task: hold
  duration_s: 2.0
  seed: 0
  scene:
    object_af_m: 0.04
    object_length_m: 0.08
    object_mass_kg: 0.05
    object_offset_m:
    - 0.01
    - -0.01
    - 0.07
    finger_kp_nm_per_rad: 3.0
  task_options: {}
  plant:
    timestep_s: 0.002
    friction_scale: 1.0
    mass_scale: 1.0
    solver_iterations: 0
    sensors:
      encoder_period_s: 0.003
      mocap_period_s: 0.01
      encoder_latency_s: 0.0
      mocap_latency_s: 0.0
      encoder_noise_rad: 0.0
      mocap_position_noise_m: 0.0
      mocap_orientation_noise_rad: 0.0
      encoder_dropout_probability: 0.0
      mocap_dropout_probability: 0.0
  twin:
    timestep_s: 0.01
    friction_scale: 1.0
    mass_scale: 1.0
    solver_iterations: 0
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
      num_elites: 10
      iterations: 1
      failure_cost: 1000000.0
      nthread: 0
      chunk_steps: 0
    source:
      period_s: 0.003
  logging:
    period_s: 0.01
    plots: true
    replay: false
    replay_fps: 30.0
experiments:
- name: rollout_budget
  kind: rotation_budget
  conditions:
  - ours_n100
  - ours_n350
  - ours_n600
  - noprim_n100
  - noprim_n350
  - noprim_n600
  title: 'Rotation: effect of the rollout budget N'
  reference: ours_n350
  pooled: []
- name: ablation
  kind: rotation_ablation
  conditions:
  - ours_n350
  - no_constraint
  - noprim_sigma0.5
  - noprim_n350
  - noprim_sigma1.5
  - no_residual
  title: 'Rotation: component ablations'
  reference: ours_n350
  pooled:
  - noprim_sigma0.5
  - noprim_n350
  - noprim_sigma1.5
  - no_residual
- name: object_size
  kind: object_size
  conditions:
  - size_35mm
  - ours_n350
  - size_45mm
  title: 'Rotation: transfer across object sizes (40 mm primitive)'
  reference: ours_n350
  pooled: []
- name: model_mismatch
  kind: model_mismatch
  conditions:
  - ours_n350
  - twin_friction_x0.5
  - twin_friction_x1.5
  - twin_mass_x0.5
  - twin_mass_x1.5
  title: 'Rotation: model mismatch in the twin (+-50 %)'
  reference: ours_n350
  pooled: []
- name: grasp
  kind: grasp
  conditions:
  - grasp_ours
  - grasp_noprim
  - grasp_ours_paper_w
  title: 'Grasping: Ours vs No primitive'
  reference: grasp_ours
  pooled: []
- name: reorientation
  kind: reorientation
  conditions:
  - reorient_constraint
  - reorient_no_constraint
  title: 'Reorientation: with and without the rollout constraint'
  reference: reorient_constraint
  pooled: []
- name: arm_hand
  kind: arm_hand
  conditions:
  - arm_hand
  title: Arm-hand reach-grasp-transport
  reference: ''
  pooled: []
