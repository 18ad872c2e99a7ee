# Grasp and lift at the paper's protocol (Sec. III-C): the hand starts open above the
# 40 mm prism standing on the table, the same start every trial; success = the prism's
# lowest point lifted >= 5 cm off the table. 10 trials of Ours (grasp primitive +
# residual) against 10 of No primitive (joint-space sampling), exact Fisher test; plus
# Ours at the paper's weights (w_height 10, w_rot 1) to measure what the weights change.
# Realistic sensing, N = 350, seeds 200-209 (nothing was tuned on them). Run and report:
#
#   tools/run_campaign_committing.sh campaigns/grasp.yaml results/grasp --workers 1
#   primpc campaign report results/grasp
#
# The grasp primitive is the shipped data/grasp_primitive_sim.npz (scripted simulated
# closures of the Allegro, tasks/grasp.py), standing in for the paper's NinaPro one:
# NinaPro needs registration and is not on this machine (`primpc primitives extract
# --ninapro DIR` builds the paper's from the .mat files, primitives/ninapro.py).
name: grasp
description: >-
  Grasp and lift (5 cm) from the same open-hand start: Ours vs No primitive, 10 trials
  each at w_height 100, and Ours at the paper's weights 10 / 1; realistic sensing.
seed: 200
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
  - {name: grasp_ours, label: "Ours (w_height 100)", group: Ours, task: grasp, vary_placement: false,
     task_options: {action_space: primitive, w_height: 100.0, residual_explore_rad: 1.0, residual_refine_rad: 0.1},
     paper: "9/10"}
  - {name: grasp_noprim, label: "No primitive (w_height 100)", group: No primitive, task: grasp,
     vary_placement: false, task_options: {action_space: joint, w_height: 100.0, residual_explore_rad: 1.0, residual_refine_rad: 0.1},
     paper: "0/10"}
  - {name: grasp_ours_paper_w, label: "Ours (paper weights 10 / 1)", group: Ours, task: grasp, trials: 5,
     vary_placement: false, task_options: {action_space: primitive, w_height: 10.0, w_rot: 1.0, residual_explore_rad: 1.0,
     residual_refine_rad: 0.1}, paper: "9/10 (the paper's cost)"}

experiments:
  - name: grasp
    kind: grasp
    title: "Grasp and lift: Ours vs No primitive (realistic sensing)"
    reference: grasp_ours
    conditions: [grasp_ours, grasp_noprim, grasp_ours_paper_w]
