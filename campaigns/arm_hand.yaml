# Issue 19: arm-hand reach-grasp-transport at the paper's protocol (Sec. III-E): 10 trials,
# N = 500, on a plant Panda with joint-level dynamics under the Franka's Cartesian
# impedance law (PlantConfig.arm: impedance, the default) while the twin keeps the welded
# palm (its target shaped by the law's speed and acceleration limits), realistic sensing.
# Success as the paper counts it (the prism within 3 cm of its target) and as the issue
# does (then held to the end: never back on the table or on the floor); in the same report,
# grasp and lift at the paper's protocol, Ours against No primitive (10 trials each).
# Seeds 130-139: none of them was used to choose a setting (docs/log/2026-12-22-arm-hand-defaults.md lists the
# seeds that were; 100-109 ran the variant before the drop constraint,
# results/arm_hand_without_drop_constraint in git history at 6b88709, 110-119 the one before the height term and the
# contact fingertip term, results/arm_hand_without_height_term in git history at 6b88709, 120-129 the one with the
# drop rule as a hard constraint, results/arm_hand_hard_drop_constraint in git history at 6b88709).
# Run and report:
#
#   tools/run_campaign_committing.sh campaigns/arm_hand.yaml results/arm_hand --workers 2
#   primpc campaign report results/arm_hand
#
# Budget: measured 77-96 s wall per simulated s at N = 500 on 1 thread (a shared 2-core
# AMD EPYC, docs/log/2026-12-22-arm-hand-defaults.md), so an 8 s trial is 10-13 min and the campaign 2-2.2 h on
# one worker, half that with --workers 2 on two cores; `--dry-run` prints less because
# its rate comes from the N = 350 hand tasks. The 20 grasp trials (4 s, N = 350) add
# about 1.2 trial-hours (results/grasp_floors).
name: arm_hand
description: >-
  Arm-hand reach-grasp-transport at N = 500 on seeds 130-139, with the Franka's
  Cartesian impedance law in the plant and realistic sensing; the fingertip term
  (w_tips 30) pulling each tip to its contact of the designed grasp, a height weight
  (w_world_height 90), a 2 cm end-effector refine floor, the law-shaped twin palm, hand
  floors 0.3 / 0.03 rad, palm noise correlated over the knots and the drop cost (a
  carried prism set back on the table is charged per rollout step); and grasp and lift,
  Ours against No primitive, on the same seeds.
seed: 130
trials: 10
duration_s: 8.0
placement_radius_m: 0.0125
threads_per_trial: 1
base:
  controller:
    planner: {num_samples: 500}
  plant:
    arm: impedance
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
  # Each setting with its measurement in docs/log/2026-12-22-arm-hand-defaults.md: the fingertip term, a 2 cm
  # end-effector refine floor, the twin's palm shaped as the plant's law shapes its
  # desired pose, the grasp task's hand floors, palm noise correlated over the knots
  # (rho 0.8), the drop rule (without it the planner set the carried prism down to grasp
  # it again in 4 of 13 trials on seeds 100-109) as a cost, w_drop 10 per rollout step
  # (as a hard constraint, 3 of 10 holds on seeds 120-129 were lost right after updates
  # in which every candidate violated it: CEM then keeps its mean and widens its spread,
  # and the widened palm noise flung the prism), and the height weight
  # with the fingertips pulled to the designed contacts (without them 6 of 10 trials on
  # seeds 110-119 never lifted the prism: a lift in an imperfect grasp tilts it, which
  # the paper's weights price above the lift, and open fingers resting on the prism cost
  # as little as a grasp).
  # Held at the target in 10 of 10 here, these are now the task's defaults
  # (ArmHandOptions; tests/test_task_arm_hand.py keeps the two equal), stated in full so
  # the campaign reruns as it ran.
  - {name: arm_hand_ours, label: "Ours (w_tips 30 to contacts, w_world_height 90, shaped twin, drop cost)",
     group: Ours, task: arm-hand, num_samples: 500, vary_placement: false,
     task_options: {w_tips: 30.0, tips_to_contacts: true, w_world_height: 90.0, ee_pos_refine_m: 0.02,
                    twin_follows_law: true, residual_explore_rad: 0.3, residual_refine_rad: 0.03,
                    ee_knot_correlation: 0.8, w_drop: 10.0},
     paper: "8/10 (9/10 grasped)"}
  # Grasp and lift (5 cm) at the defaults of results/grasp_floors: w_height 100 (the
  # paper's 10 prices the tilt of an imperfect lift above the lift, results/grasp) and
  # the residual floors 0.3 / 0.03 rad; the grasp primitive is the shipped scripted one.
  - {name: grasp_ours, label: "Grasp: Ours (primitive, w_height 100)", group: Ours, task: grasp,
     num_samples: 350, duration_s: 4.0, vary_placement: false,
     task_options: {action_space: primitive, w_height: 100.0, residual_explore_rad: 0.3, residual_refine_rad: 0.03},
     paper: "9/10"}
  - {name: grasp_noprim, label: "Grasp: No primitive (joint space, w_height 100)", group: No primitive, task: grasp,
     num_samples: 350, duration_s: 4.0, vary_placement: false,
     task_options: {action_space: joint, w_height: 100.0, residual_explore_rad: 0.3, residual_refine_rad: 0.03},
     paper: "0/10"}

experiments:
  - name: arm_hand
    kind: arm_hand
    title: "Arm-hand reach-grasp-transport (joint-level Panda, Cartesian impedance, realistic sensing)"
    conditions: [arm_hand_ours]
  - name: grasp
    kind: grasp
    title: "Grasp and lift: Ours vs No primitive (realistic sensing)"
    reference: grasp_ours
    conditions: [grasp_ours, grasp_noprim]
