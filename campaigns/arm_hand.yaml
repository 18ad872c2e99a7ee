# Issue 19: arm-hand reach-grasp-transport at the paper's protocol (Sec. III-E): 10 trials,
# N = 500, the paper's success (the prism within 3 cm of its target, before any floor
# contact), on a plant Panda with joint-level dynamics under the Franka's Cartesian
# impedance law (PlantConfig.arm: impedance, the default) while the twin keeps the welded
# palm. Seeds 100-109: none of them was used to choose a setting (docs/arm_hand.md lists
# the seeds that were). Run and report:
#
#   primpc campaign run campaigns/arm_hand.yaml            # -> runs/campaigns/arm_hand/
#   primpc campaign report runs/campaigns/arm_hand
#
# Budget: measured 55-85 s wall per simulated s at N = 500 on 2 threads (a shared 2-core
# AMD EPYC, docs/arm_hand.md), so a 10 s trial is 9-14 min and the campaign (2 conditions
# x 10 trials) 3-5 h on such a machine; `--dry-run` prints ~36 min because its rate comes
# from the N = 350 hand tasks. 10 s: seed 0 reached the target at 5.9 s.
name: arm_hand
description: >-
  Arm-hand reach-grasp-transport, 10 trials at N = 500 on seeds 100-109, with the
  Franka's Cartesian impedance law in the plant; the fingertip term (w_tips 30) with a
  2 cm end-effector refine floor (the settings that carried the prism on seed 0)
  against the paper's two-term cost with the same floors.
seed: 100
trials: 10
duration_s: 10.0
placement_radius_m: 0.0125
threads_per_trial: 2
base:
  controller:
    planner: {num_samples: 500}
  plant: {arm: impedance}
  logging: {plots: true, replay: false}

conditions:
  - {name: arm_hand_tips, label: "Ours (w_tips 30, EE refine 2 cm)", group: Ours, task: arm-hand, num_samples: 500,
     vary_placement: false, task_options: {w_tips: 30.0, ee_pos_refine_m: 0.02}, paper: "8/10 (9/10 grasped)"}
  - {name: arm_hand_paper_cost, label: "Paper cost (w_tips 0)", group: Ours, task: arm-hand, num_samples: 500,
     vary_placement: false, task_options: {w_tips: 0.0, ee_pos_refine_m: 0.02}, paper: "8/10 (9/10 grasped)"}

experiments:
  - name: arm_hand
    kind: arm_hand
    title: "Arm-hand reach-grasp-transport (joint-level Panda, Cartesian impedance)"
    conditions: [arm_hand_tips, arm_hand_paper_cost]
