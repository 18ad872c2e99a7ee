"""From a campaign to its trials: each one's SimulationConfig, placement, seed and cost.

Everything here is a pure function of the campaign, so the runner, the Ray backend and
the report agree on what trial ``(condition, k)`` is, and a trial folder whose stored
config hash no longer matches is known to be stale (the campaign file was edited).
"""

from __future__ import annotations

import dataclasses
import hashlib
import math

import numpy as np

from primpc_drake.config.campaign import CampaignConfig, ConditionConfig
from primpc_drake.config.simulation import SimulationConfig, config_to_yaml

# Cost model, from ``primpc bench planner`` on a 2-core EPYC:
# one planner update at N = 350 takes ~0.45 s wall on 2 threads, i.e. ~0.9 core-s, and
# rollouts dominate, so the cost scales with N. Updates come every update_period_s of
# simulated time (38 ms). The plant, estimator and logging add a little per simulated
# second; each trial pays a fixed start-up (process, imports, grasp search, plots).
CORE_S_PER_ROLLOUT_UPDATE = 0.9 / 350
PLANT_CORE_S_PER_SIM_S = 0.5
TRIAL_OVERHEAD_CORE_S = 8.0
# Rollout cost of a task's update relative to the hand scene's, per rollout. Arm-hand:
# results/arm_hand's report has 3.0 s per update at N = 500 against 0.71 s at N = 350 for
# its grasp trials (one thread each, beside other runs), ~3 x per rollout; bare twin step
# times understate it. Unknown tasks count as the hand.
TASK_COST_FACTOR = {"arm-hand": 2.5}


@dataclasses.dataclass(frozen=True)
class TrialSpec:
    """One trial, everything a worker needs (picklable; the config travels as YAML).

    ``folder`` is relative to the campaign's output folder; ``config_hash`` identifies
    the exact SimulationConfig so a resumed campaign reruns trials whose config changed.
    """

    campaign: str
    condition: str
    index: int
    seed: int
    task: str
    object_offset_m: tuple[float, float, float]
    duration_s: float
    num_samples: int
    config_yaml: str
    config_hash: str
    estimated_core_s: float

    @property
    def folder(self) -> str:
        return f"{self.condition}/trial_{self.index:03d}"

    def as_dict(self) -> dict:
        data = dataclasses.asdict(self)
        data["object_offset_m"] = list(self.object_offset_m)
        del data["config_yaml"]
        return data


def placement_offset(campaign: CampaignConfig, index: int) -> tuple[float, float, float]:
    """Prism centre (palm mount frame, m) of trial ``index``: uniform on a disc of
    ``placement_radius_m`` in the palm plane (x, y) around the base placement."""
    nominal = np.asarray(campaign.base.scene.object_offset_m, dtype=float)
    # Seeded by (campaign seed, trial index) only: the same draw in every condition.
    rng = np.random.default_rng(np.random.SeedSequence([campaign.seed, index, 0x5EED]))
    radius = campaign.placement_radius_m * math.sqrt(rng.uniform())
    angle = rng.uniform(0.0, 2.0 * math.pi)
    offset = nominal + np.array([radius * math.cos(angle), radius * math.sin(angle), 0.0])
    return tuple(float(round(v, 6)) for v in offset)


def _twin_friction(task: str, friction_scale: float | None) -> float:
    """The twin's friction factor for ``task`` (``TaskEntry.twin_friction``), stated in the
    trial's config so a changed task default changes its hash; 1 for a task not
    registered here (the runner reports it as not run)."""
    from primpc_drake.tasks.registry import get_task, task_names

    if task not in task_names():
        return 1.0 if friction_scale is None else float(friction_scale)
    return get_task(task).twin_friction(friction_scale)


def _resolved_options(task: str, options: dict) -> dict:
    """All of the task's options (``registry.resolved_task_options``); a task not
    registered here keeps the options as given (the runner reports it as not run)."""
    from primpc_drake.tasks.registry import resolved_task_options, task_names

    if task not in task_names():
        return options
    # SimulationConfig.task_options holds float | bool | str; an int option (e.g. cycles)
    # goes in as its whole float, which the task's options class takes back as the int.
    return {
        key: float(value) if isinstance(value, int) and not isinstance(value, bool) else value
        for key, value in resolved_task_options(task, options).items()
    }


def trial_config(campaign: CampaignConfig, condition: ConditionConfig, index: int) -> SimulationConfig:
    """The SimulationConfig of trial ``index`` of ``condition``."""
    base = campaign.base
    controller = base.controller
    planner = controller.planner
    n = condition.num_samples or planner.num_samples
    planner = dataclasses.replace(planner, num_samples=n, nthread=campaign.threads_per_trial)
    scene = base.scene
    scene = dataclasses.replace(
        scene,
        object_af_m=condition.object_af_m or scene.object_af_m,
        object_offset_m=placement_offset(campaign, index) if condition.vary_placement else scene.object_offset_m,
    )
    twin = dataclasses.replace(
        base.twin,
        friction_scale=_twin_friction(condition.task, base.twin.friction_scale) * condition.twin_friction_scale,
        mass_scale=base.twin.mass_scale * condition.twin_mass_scale,
        ensemble=base.twin.ensemble if condition.twin_ensemble is None else condition.twin_ensemble,
    )
    plant = dataclasses.replace(
        base.plant,
        friction_scale=base.plant.friction_scale * condition.plant_friction_scale,
        mass_scale=base.plant.mass_scale * condition.plant_mass_scale,
    )
    return dataclasses.replace(
        base,
        task=condition.task,
        plant=plant,
        duration_s=campaign.duration_of(condition),
        seed=campaign.seed + index,
        scene=scene,
        twin=twin,
        task_options=_resolved_options(condition.task, {**dict(base.task_options), **dict(condition.task_options)}),
        controller=dataclasses.replace(controller, planner=planner),
    )


def estimate_core_s(config: SimulationConfig) -> float:
    """Estimated CPU-seconds of one trial (see the cost model at the top of this file)."""
    mpc = config.controller.mpc
    planning = mpc.timing != "off"
    updates = config.duration_s / mpc.update_period_s if planning else 0.0
    factor = TASK_COST_FACTOR.get(config.task, 1.0)
    rollouts = updates * config.controller.planner.num_samples * config.controller.planner.iterations
    return (
        rollouts * CORE_S_PER_ROLLOUT_UPDATE * factor
        + config.duration_s * PLANT_CORE_S_PER_SIM_S
        + TRIAL_OVERHEAD_CORE_S
    )


def plan_trials(campaign: CampaignConfig) -> list[TrialSpec]:
    """Every trial of the campaign, condition by condition, trial index ascending."""
    specs = []
    for condition in campaign.conditions:
        for index in range(campaign.trials_of(condition)):
            config = trial_config(campaign, condition, index)
            text = config_to_yaml(config)
            specs.append(
                TrialSpec(
                    campaign=campaign.name,
                    condition=condition.name,
                    index=index,
                    seed=config.seed,
                    task=config.task,
                    object_offset_m=tuple(config.scene.object_offset_m),
                    duration_s=config.duration_s,
                    num_samples=config.controller.planner.num_samples,
                    config_yaml=text,
                    config_hash=hashlib.sha256(text.encode()).hexdigest()[:16],
                    estimated_core_s=estimate_core_s(config),
                )
            )
    return specs


def run_order(specs: list[TrialSpec]) -> list[TrialSpec]:
    """Trial 0 of every condition, then trial 1, ...: a campaign stopped midway (the end
    of a session) leaves every condition sampled alike, not the first conditions full."""
    return sorted(specs, key=lambda spec: spec.index)


@dataclasses.dataclass(frozen=True)
class CampaignEstimate:
    trials: int
    simulated_s: float
    core_s: float

    def wall_s(self, cores: int) -> float:
        """Wall time on ``cores`` cores, assuming the trials pack perfectly."""
        return self.core_s / max(1, cores)

    def describe(self, cores: int) -> str:
        return (
            f"{self.trials} trials, {self.simulated_s:.0f} simulated s, ~{self.core_s / 3600:.2f} CPU-h "
            f"(~{self.wall_s(cores) / 60:.0f} min on {cores} core(s))"
        )


def estimate_campaign(specs: list[TrialSpec]) -> CampaignEstimate:
    return CampaignEstimate(len(specs), sum(s.duration_s for s in specs), sum(s.estimated_core_s for s in specs))
