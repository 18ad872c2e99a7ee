# Why does the slippery plant (object friction x0.5) drop the prism in the first 4 s of
# campaigns/robustness.yaml, and does a twin that believes the object slipperier than
# nominal keep it? A twin that knows the truth (x0.5) bounds what any twin choice can do.
# What planning at a lower friction costs is read in the nominal world (twin x0.7 and
# x0.5), in a grippier (x1.5) world, against a lighter / heavier prism and in grasp and
# lift; the 4-twin ensemble runs against the slippery and the nominal plant. Short runs
# (10 s: both robustness drops came before 4 s; grasp 4 s), 40 mm, realistic sensing as
# campaigns/robustness.yaml, seeds 4000+ (no default was tuned on them).
#
#   tools/run_campaign_committing.sh campaigns/twin_friction.yaml results/twin_friction --workers 2
#   primpc campaign report results/twin_friction --campaign campaigns/twin_friction.yaml
name: twin_friction
description: >-
  Plant object friction x0.5 against a twin at x1.0 (nominal), x0.7 (conservative) and x0.5
  (the truth); the nominal, a grippier (x1.5) and a lighter / heavier plant against the
  nominal and the lowest-friction (x0.5) twin, as is grasp and lift (4 s); the 4-twin
  ensemble; 10 s, realistic sensing.
seed: 4000
trials: 3
duration_s: 10.0
placement_radius_m: 0.0125
threads_per_trial: 1
base:
  controller:
    planner: {num_samples: 350}
  twin: {friction_scale: 1.0}   # the factors below are against the true friction, as run
  plant:
    sensors:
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
  - {name: slippery_twin_nominal, label: "plant friction x0.5, twin x1.0", plant_friction_scale: 0.5}
  - {name: slippery_twin_true, label: "plant friction x0.5, twin x0.5 (the truth)", plant_friction_scale: 0.5,
     twin_friction_scale: 0.5}
  - {name: slippery_twin_0.7, label: "plant friction x0.5, twin x0.7", plant_friction_scale: 0.5,
     twin_friction_scale: 0.7}
  - {name: nominal_twin_0.7, label: "nominal plant, twin x0.7", twin_friction_scale: 0.7}
  - {name: nominal_twin_nominal, label: "nominal plant, twin x1.0"}
  # -- planning with the range's lowest friction: what it costs where the world grips more -
  - {name: nominal_twin_0.5, label: "nominal plant, twin x0.5", twin_friction_scale: 0.5}
  - {name: grippy_twin_0.5, label: "plant friction x1.5, twin x0.5", plant_friction_scale: 1.5,
     twin_friction_scale: 0.5}
  - {name: grippy_twin_nominal, label: "plant friction x1.5, twin x1.0", plant_friction_scale: 1.5}
  # -- the lowest-friction twin against a plant whose prism is lighter / heavier ----------
  - {name: light_twin_nominal, label: "plant mass x0.5, twin x1.0", plant_mass_scale: 0.5}
  - {name: light_twin_0.5, label: "plant mass x0.5, twin friction x0.5", plant_mass_scale: 0.5,
     twin_friction_scale: 0.5}
  - {name: heavy_twin_nominal, label: "plant mass x1.5, twin x1.0", plant_mass_scale: 1.5}
  - {name: heavy_twin_0.5, label: "plant mass x1.5, twin friction x0.5", plant_mass_scale: 1.5,
     twin_friction_scale: 0.5}
  # -- the lowest-friction twin on another task: grasp and lift at its defaults, 4 s ------
  - {name: grasp_twin_nominal, label: "grasp and lift, twin x1.0", group: Ours, task: grasp, duration_s: 4.0,
     vary_placement: false}
  - {name: grasp_twin_0.5, label: "grasp and lift, twin friction x0.5", group: Ours, task: grasp, duration_s: 4.0,
     vary_placement: false, twin_friction_scale: 0.5}
  # -- robust rollouts as campaigns/robustness.yaml runs them (4 twins, mean risk) --------
  - {name: slippery_ensemble, label: "plant friction x0.5, 4 twins (mean)", plant_friction_scale: 0.5,
     twin_ensemble: {num_twins: 4, risk: mean}}
  - {name: nominal_ensemble, label: "nominal plant, 4 twins (mean)", twin_ensemble: {num_twins: 4, risk: mean}}

experiments:
  - name: twin_friction
    kind: model_mismatch
    title: "Slippery plant: which friction should the twin believe? (10 s, realistic sensing)"
    reference: slippery_twin_nominal
    conditions: [slippery_twin_nominal, slippery_twin_true, slippery_twin_0.7, slippery_ensemble]
  - name: conservative_twin_cost
    kind: model_mismatch
    title: "What a conservative twin costs in the nominal world (10 s)"
    reference: nominal_twin_nominal
    conditions: [nominal_twin_nominal, nominal_twin_0.7, nominal_twin_0.5, nominal_ensemble]
  - name: grippy_world
    kind: model_mismatch
    title: "A grippier plant (friction x1.5) against the nominal and the lowest-friction twin (10 s)"
    reference: grippy_twin_nominal
    conditions: [grippy_twin_nominal, grippy_twin_0.5]
  - name: mass_mismatch
    kind: model_mismatch
    title: "A lighter / heavier plant prism against the nominal and the lowest-friction twin (10 s)"
    reference: light_twin_nominal
    conditions: [light_twin_nominal, light_twin_0.5, heavy_twin_nominal, heavy_twin_0.5]
  - name: grasp
    kind: grasp
    title: "Grasp and lift at the defaults against the nominal and the lowest-friction twin (4 s)"
    reference: grasp_twin_nominal
    conditions: [grasp_twin_nominal, grasp_twin_0.5]
