# Does the residual's exploration knock the standing prism over? Grasp and lift at
# w_height 100 (as campaigns/grasp.yaml), the paper's residual floors 1.0 / 0.1 rad against
# 0.3 / 0.03 rad, for Ours (primitive + residual) and No primitive (joint space, whose
# sampling std floors are the same two numbers), 10 trials each on seeds 300-309 (not
# those of grasp.yaml). In grasp.yaml's Ours trials the failures were knock-overs (tilt
# 31-143 deg, no lift). The 2 x 2 tells whether smaller floors help the primitive only
# or any sampler.
#
#   tools/run_campaign_committing.sh campaigns/grasp_floors.yaml results/grasp_floors --workers 1
#   primpc campaign report results/grasp_floors
name: grasp_floors
description: >-
  Grasp and lift at w_height 100: residual floors 1.0 / 0.1 (paper) vs 0.3 / 0.03 rad,
  Ours and No primitive, realistic sensing, 10 trials each.
seed: 300
trials: 10
duration_s: 4.0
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
  - {name: floors_1.0, label: "Ours, residual floors 1.0 / 0.1 (paper)", group: Ours, task: grasp, vary_placement: false,
     task_options: {action_space: primitive, w_height: 100.0, residual_explore_rad: 1.0, residual_refine_rad: 0.1}}
  - {name: floors_0.3, label: "Ours, residual floors 0.3 / 0.03", group: Ours, task: grasp, vary_placement: false,
     task_options: {action_space: primitive, w_height: 100.0, residual_explore_rad: 0.3, residual_refine_rad: 0.03}}
  - {name: noprim_floors_1.0, label: "No primitive, std floors 1.0 / 0.1", group: No primitive, task: grasp,
     vary_placement: false,
     task_options: {action_space: joint, w_height: 100.0, residual_explore_rad: 1.0, residual_refine_rad: 0.1}}
  - {name: noprim_floors_0.3, label: "No primitive, std floors 0.3 / 0.03", group: No primitive, task: grasp,
     vary_placement: false,
     task_options: {action_space: joint, w_height: 100.0, residual_explore_rad: 0.3, residual_refine_rad: 0.03}}

experiments:
  - name: grasp_defaults
    kind: grasp
    title: "Grasp and lift at the defaults (floors 0.3 / 0.03, w_height 100): Ours vs No primitive (realistic sensing)"
    reference: floors_0.3
    conditions: [floors_0.3, noprim_floors_0.3]
  - name: grasp_floors
    kind: grasp
    title: "Grasp and lift: residual floors (realistic sensing)"
    reference: floors_1.0
    conditions: [floors_1.0, floors_0.3, noprim_floors_1.0, noprim_floors_0.3]
