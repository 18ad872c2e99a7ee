"""Campaign YAML: typed loading with named errors, trial expansion, the shipped campaigns."""

from __future__ import annotations

import dataclasses
import math
import pathlib

import numpy as np
import pytest

from primpc_drake.campaigns.trials import estimate_campaign, placement_offset, plan_trials, run_order, trial_config
from primpc_drake.config.campaign import (
    CampaignConfig,
    ConditionConfig,
    ExperimentConfig,
    campaign_from_mapping,
    campaign_from_text,
    load_campaign,
)
from primpc_drake.systems.mujoco_plant import PERFECT_SENSING, REALISTIC_SENSING
from primpc_drake.tasks.registry import resolved_task_options
from primpc_drake.tasks.rotation import RotationOptions

CAMPAIGNS = pathlib.Path(__file__).resolve().parents[1] / "campaigns"
PAPER_CONDITIONS = {
    "ours_n100",
    "ours_n350",
    "ours_n600",
    "noprim_n100",
    "noprim_n350",
    "noprim_n600",
    "noprim_sigma0.5",
    "noprim_sigma1.5",
    "no_residual",
    "no_constraint",
    "size_35mm",
    "size_45mm",
    "twin_friction_x0.5",
    "twin_friction_x1.5",
    "twin_mass_x0.5",
    "twin_mass_x1.5",
    "grasp_ours",
    "grasp_noprim",
    "reorient_constraint",
    "reorient_no_constraint",
    "arm_hand",
}


def small(**overrides) -> dict:
    document = {
        "name": "t",
        "trials": 3,
        "duration_s": 0.5,
        "conditions": [
            {"name": "ours", "num_samples": 8},
            {
                "name": "mismatch",
                "num_samples": 4,
                "twin_friction_scale": 0.5,
                "object_af_m": 0.035,
                "task_options": {"action_space": "joint", "residual_explore_rad": 0.5},
            },
        ],
        "base": {"controller": {"planner": {"num_samples": 16, "optimizer": {"num_elites": 6}}}},
    }
    document.update(overrides)
    return document


@pytest.mark.parametrize(
    "document, message",
    [
        (small(trails=3), r"unknown field\(s\) \['trails'\]"),
        (small(duration_s="long"), "duration_s: expected float"),
        (small(conditions=[{"name": "a", "num_sampels": 3}]), r"conditions\[0\]: unknown field\(s\) \['num_sampels'\]"),
        (small(conditions=[{"name": "a", "num_samples": 1}]), "ConditionConfig.num_samples must be an integer >= 2"),
        (small(conditions=[{"name": "a b"}]), "folder-safe"),
        (small(conditions=[{"label": "x"}]), r"conditions\[0\].name: required"),
        (small(conditions=[{"name": "a"}, {"name": "a"}]), "duplicate names"),
        (small(conditions=[{"name": "a", "twin_mass_scale": 0}]), "twin_mass_scale must be a number > 0"),
        (small(base={"controller": {"mpc": {"latency_s": "x"}}}), "base.controller.mpc.latency_s: expected float"),
        (small(base={"plant": {"friction_scle": 1}}), r"base.plant: unknown field\(s\) \['friction_scle'\]"),
        (
            small(experiments=[{"name": "e", "kind": "rotation_budget", "conditions": ["nope"]}]),
            r"names unknown condition\(s\) \['nope'\]",
        ),
        (small(experiments=[{"name": "e", "kind": "budget", "conditions": ["ours"]}]), "kind must be one of"),
        (
            small(experiments=[{"name": "e", "kind": "grasp", "conditions": ["ours"], "reference": "mismatch"}]),
            "reference 'mismatch'",
        ),
        (small(placement_radius_m=0.1), "placement_radius_m must be in"),
    ],
)
def test_bad_campaigns_fail_naming_the_field(document, message):
    with pytest.raises(ValueError, match=message):
        campaign_from_mapping(document, "c.yaml")


def test_trial_configs_apply_the_condition_over_the_base():
    campaign = campaign_from_mapping(small())
    mismatch = campaign.condition("mismatch")
    config = trial_config(campaign, mismatch, 2)
    assert config.task == "rotation" and config.seed == 2 and config.duration_s == 0.5
    planner = config.controller.planner
    assert planner.num_samples == 4 and planner.nthread == campaign.threads_per_trial
    assert min(planner.optimizer.num_elites, planner.num_samples) == 4  # CEM uses at most N elites
    # The condition's twin friction multiplies the rotation twin's own belief (x0.5), stated.
    assert config.twin.friction_scale == 0.25 and config.twin.mass_scale == 1.0 and config.plant.friction_scale == 1.0
    stated = campaign_from_mapping(small(base={"twin": {"friction_scale": 1.0}}))
    assert trial_config(stated, stated.condition("mismatch"), 2).twin.friction_scale == 0.5
    assert trial_config(stated, stated.condition("ours"), 2).twin.friction_scale == 1.0
    assert config.scene.object_af_m == 0.035
    # Every rotation option is recorded, the condition's over the defaults: a changed
    # default changes the trial's config (and hash), and config.yaml says what ran.
    defaults = resolved_task_options("rotation", {})
    assert config.task_options == {**defaults, "action_space": "joint", "residual_explore_rad": 0.5}
    assert defaults["residual_explore_rad"] == 1.0 and len(defaults) == len(dataclasses.fields(RotationOptions))
    assert trial_config(campaign, campaign.condition("ours"), 0).controller.planner.optimizer.num_elites == 6


def test_trials_run_index_major_so_a_stopped_campaign_samples_every_condition():
    campaign = campaign_from_mapping(small())
    plan = plan_trials(campaign)
    names = [c.name for c in campaign.conditions]
    order = [(s.index, s.condition) for s in run_order(plan)]
    assert order == [(i, name) for i in range(campaign.trials) for name in names]
    assert sorted(order) == sorted((s.index, s.condition) for s in plan)  # nothing lost or repeated


def test_a_plant_mismatch_condition_changes_the_simulated_world_and_not_the_twin():
    campaign = campaign_from_mapping(
        small(conditions=[{"name": "slippery_heavy", "plant_friction_scale": 0.5, "plant_mass_scale": 1.5}])
    )
    config = trial_config(campaign, campaign.condition("slippery_heavy"), 0)
    assert (config.plant.friction_scale, config.plant.mass_scale) == (0.5, 1.5)
    assert (config.twin.friction_scale, config.twin.mass_scale) == (0.5, 1.0)  # the rotation twin's own
    with pytest.raises(ValueError, match="plant_mass_scale must be a number > 0"):
        campaign_from_mapping(small(conditions=[{"name": "a", "plant_mass_scale": 0}]))


def test_placements_vary_within_the_disc_and_pair_trials_across_conditions():
    campaign = campaign_from_mapping(small(trials=40, placement_radius_m=0.0125))
    nominal = np.array(campaign.base.scene.object_offset_m)
    offsets = np.array([placement_offset(campaign, k) for k in range(40)])
    radial = np.linalg.norm(offsets[:, :2] - nominal[:2], axis=1)
    assert np.all(radial <= 0.0125 + 1e-6) and radial.max() > 0.009  # spread of ~2.5 cm across trials
    assert np.allclose(offsets[:, 2], nominal[2])  # in the palm plane only
    specs = plan_trials(campaign)
    by_trial = {}
    for spec in specs:
        by_trial.setdefault(spec.index, set()).add((spec.seed, spec.object_offset_m))
    assert all(len(v) == 1 for v in by_trial.values())  # same seed and placement in every condition
    assert len({s.config_hash for s in specs}) == len(specs)
    fixed = campaign_from_mapping(small(conditions=[{"name": "g", "vary_placement": False}]))
    assert {s.object_offset_m for s in plan_trials(fixed)} == {tuple(nominal)}


def test_scene_default_placement_is_the_hand_scene_default():
    from primpc_drake.scenes.hand_scene import HandSceneConfig
    from primpc_drake.tasks.scenes import SceneConfig

    assert tuple(SceneConfig().object_offset_m) == HandSceneConfig().object_offset_m
    with pytest.raises(ValueError, match="SceneConfig.object_offset_m"):
        SceneConfig(object_offset_m=(0.0, 0.0))


@pytest.mark.parametrize("name", ["quick", "paper"])
def test_shipped_campaigns_declare_every_paper_condition(name):
    campaign = load_campaign(CAMPAIGNS / f"{name}.yaml")
    # quick.yaml adds rows beyond the paper's conditions: grasping with the paper's weights,
    # reorientation against a plant whose prism is off (so the constraint has work), and
    # rotation in worlds off the twin (issue 18's targets), one with robust rollouts.
    plant = {f"plant_{p}" for p in ("friction_x0.5", "friction_x1.5", "mass_x0.5", "mass_x1.5")}
    plant |= {"plant_friction_x0.5_mass_x1.5", "plant_friction_x0.5_mass_x1.5_ensemble"}
    extra = (
        {"grasp_ours_paper_w", "reorient_mismatch_constraint", "reorient_mismatch_no_constraint"} | plant
        if name == "quick"
        else set()
    )
    assert {c.name for c in campaign.conditions} == PAPER_CONDITIONS | extra
    assert {e.kind for e in campaign.experiments} == {
        "rotation_budget",
        "rotation_ablation",
        "object_size",
        "model_mismatch",
        "grasp",
        "reorientation",
        "arm_hand",
    }
    c = campaign.condition
    assert c("noprim_sigma0.5").task_options == {
        "action_space": "joint",
        "residual_explore_rad": 0.5,
        "residual_refine_rad": 0.05,
    }
    for sigma in ("0.5", "1.5"):
        options = c(f"noprim_sigma{sigma}").task_options
        assert math.isclose(options["residual_refine_rad"], 0.1 * options["residual_explore_rad"])
    assert c("no_residual").task_options["action_space"] == "no_residual"
    assert c("no_constraint").task_options == {"drop_constraint": False}
    assert (c("size_35mm").object_af_m, c("size_45mm").object_af_m) == (0.035, 0.045)
    assert c("twin_mass_x0.5").twin_mass_scale == 0.5 and c("twin_friction_x1.5").twin_friction_scale == 1.5
    if name == "quick":
        hard = c("plant_friction_x0.5_mass_x1.5_ensemble")
        assert (hard.plant_friction_scale, hard.plant_mass_scale, hard.twin_friction_scale) == (0.5, 1.5, 1.0)
        assert hard.num_samples % hard.twin_ensemble.num_twins == 0
    assert [c(f"ours_n{n}").num_samples for n in (100, 350, 600)] == [100, 350, 600]
    assert c("arm_hand").num_samples == 500
    assert {c(n).task for n in ("grasp_ours", "reorient_constraint", "arm_hand")} == {
        "grasp",
        "reorientation",
        "arm-hand",
    }


def test_quick_campaign_fits_in_130_minutes_on_two_cores_and_paper_follows_the_protocol():
    quick = load_campaign(CAMPAIGNS / "quick.yaml")
    estimate = estimate_campaign(plan_trials(quick))
    assert estimate.wall_s(cores=2) < 130 * 60
    paper = load_campaign(CAMPAIGNS / "paper.yaml")
    for name in ("ours_n350", "no_constraint", "size_45mm", "twin_mass_x0.5"):
        condition = paper.condition(name)
        assert paper.trials_of(condition) == 10 and paper.duration_of(condition) == 180.0
    assert paper.trials_of(paper.condition("grasp_ours")) == 10


def test_campaign_configs_are_plain_dataclasses_that_round_trip_through_drakes_yaml():
    from pydrake.common.yaml import yaml_dump_typed

    campaign = CampaignConfig(
        name="x",
        conditions=[ConditionConfig(name="a", task_options={"w_pos": 2.0})],
        experiments=[ExperimentConfig(name="e", kind="rotation_budget", conditions=["a"])],
    )
    assert campaign_from_text(yaml_dump_typed(campaign), "x.yaml") == campaign


@pytest.mark.parametrize("path", sorted(CAMPAIGNS.glob("*.yaml")), ids=lambda p: p.stem)
def test_every_shipped_campaign_loads_and_plans_one_distinct_trial_per_condition_and_index(path):
    # Loading checks each condition's task options with the task's own options class
    # (CampaignConfig.check), so no shipped trial fails on one; planning builds every config.
    campaign = load_campaign(path)
    specs = plan_trials(campaign)
    assert len(specs) == sum(campaign.trials_of(c) for c in campaign.conditions)
    assert len({s.config_hash for s in specs}) == len(specs)
    # The campaigns spell the sensor models out: each copy is one of the two named levels.
    assert campaign.base.plant.sensors in (PERFECT_SENSING, REALISTIC_SENSING)
