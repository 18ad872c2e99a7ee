"""Campaign files: conditions x trials of closed-loop ``primpc sim`` runs, in YAML.

A campaign declares *conditions* (one closed-loop setting each: task, task options,
rollout budget N, object size, twin mismatch) and *experiments* (which conditions one
paper table/figure compares, and against which reference, usually "Ours"). A condition
shared by several experiments (Ours at N = 350 appears in the budget, ablation, size
and mismatch experiments) is run once. Example::

    name: quick
    trials: 2                 # per condition, unless the condition says otherwise
    duration_s: 12.0          # simulated seconds per trial
    placement_radius_m: 0.0125
    base:                     # a SimulationConfig (config/simulation.py), shared by all trials
      logging: {replay: false}
    conditions:
      - {name: ours_n350, label: Ours, task: rotation, num_samples: 350}
      - {name: no_constraint, label: No constraint, task_options: {drop_constraint: false}}
    experiments:
      - {name: ablation, kind: rotation_ablation, reference: ours_n350,
         conditions: [ours_n350, no_constraint]}

Trial k of every condition uses seed ``seed + k`` and the same initial placement (common
random numbers: conditions differ by the condition, not by luck of the draw).
"""

import dataclasses
import math
import os
import re

from primpc_drake.config.simulation import (
    SimulationConfig,
    TwinEnsembleConfig,
    check_task_name,
    check_task_options_values,
    config_from_yaml,
)
from primpc_drake.core.config_checks import Config, required
from primpc_drake.core.paths import read_text_file

# Which table columns, tests and figure an experiment gets (see report.py / figures.py).
EXPERIMENT_KINDS = (
    "rotation_budget",
    "rotation_ablation",
    "object_size",
    "model_mismatch",
    "grasp",
    "reorientation",
    "arm_hand",
)
_NAME = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.-]*$")  # used as a folder name


_RESERVED = {"report"}  # a campaign folder's own subfolders


def _check_name(owner: str, value: object) -> None:
    if not isinstance(value, str) or not _NAME.match(value):
        raise ValueError(f"{owner} must be a folder-safe name (letters, digits, '_', '.', '-'), got {value!r}")
    if value in _RESERVED:
        raise ValueError(f"{owner} {value!r} is reserved (the campaign folder's own {value}/); pick another")


def _positive_or_none(owner: str, value: object) -> None:
    if value is not None and not (
        isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value) and value > 0
    ):
        raise ValueError(f"{owner} must be a number > 0 (or left out), got {value!r}")


@dataclasses.dataclass
class ConditionConfig(Config):
    """One closed-loop setting. Fields left out (None) keep the campaign's ``base``.

    Attributes:
      name: folder of its trials, and how experiments refer to it.
      label: shown in tables and figures (default: ``name``).
      group: series it belongs to in figures, e.g. "Ours" / "No primitive" (default: label).
      task: a registered task name (``primpc sim --help``); checked, with its merged
        ``task_options`` and the primitive files they name, when the campaign loads.
      task_options: merged over ``base.task_options`` (e.g. ``action_space: joint``).
      num_samples: rollouts per planner update N.
      object_af_m: prism across-flats size, m (the primitive stays the 40 mm one).
      twin_friction_scale / twin_mass_scale: model mismatch, multiplies the planner
        twin's object friction / mass (the plant is unchanged); the friction multiplies
        the twin's own (the base's, or the task's belief, ``TaskEntry.twin_friction_scale``).
      plant_friction_scale / plant_mass_scale: model mismatch the other way round,
        multiplies the simulated robot's object friction / mass (the twin is unchanged):
        the world is not what the planner believes.
      twin_ensemble: robust rollouts for this condition (``TwinConfig.ensemble``);
        None keeps the base's.
      trials / duration_s: override the campaign's trial count / simulated seconds.
      vary_placement: draw each trial's object placement (False for scenes whose start
        does not come from ``scene.object_offset_m``, e.g. grasping from the table).
      paper: what the paper reports for this condition (free text, e.g.
        "100% (86/86), 18.8 deg/s"); the report shows it beside our numbers.
    """

    name: str = required("")
    label: str = ""
    group: str = ""
    task: str = "rotation"
    task_options: dict[str, float | bool | str] = dataclasses.field(default_factory=dict)
    num_samples: int | None = None
    object_af_m: float | None = None
    twin_friction_scale: float = 1.0
    twin_mass_scale: float = 1.0
    plant_friction_scale: float = 1.0
    plant_mass_scale: float = 1.0
    twin_ensemble: TwinEnsembleConfig | None = None
    trials: int | None = None
    duration_s: float | None = None
    vary_placement: bool = True
    paper: str = ""

    def check(self) -> None:
        _check_name("ConditionConfig.name", self.name)
        if not isinstance(self.paper, str):
            raise ValueError(f"ConditionConfig.paper must be text, got {self.paper!r}")
        check_task_name(self, "task")
        check_task_options_values(self)
        if self.num_samples is not None and (
            isinstance(self.num_samples, bool)
            or not isinstance(self.num_samples, int)
            or not 2 <= self.num_samples <= 100_000
        ):
            raise ValueError(
                f"ConditionConfig.num_samples must be an integer >= 2 and <= 100000, got {self.num_samples!r}"
            )
        if self.trials is not None and (
            isinstance(self.trials, bool) or not isinstance(self.trials, int) or not 1 <= self.trials <= 10_000
        ):
            raise ValueError(f"ConditionConfig.trials must be an integer >= 1 and <= 10000, got {self.trials!r}")
        for name in ("object_af_m", "duration_s"):
            _positive_or_none(f"ConditionConfig.{name}", getattr(self, name))
        for name in ("twin_friction_scale", "twin_mass_scale", "plant_friction_scale", "plant_mass_scale"):
            _positive_or_none(f"ConditionConfig.{name}", getattr(self, name))

    @property
    def display(self) -> str:
        return self.label or self.name

    @property
    def series(self) -> str:
        return self.group or self.display


@dataclasses.dataclass
class ExperimentConfig(Config):
    """One table (and figure) of the report.

    Attributes:
      name: section anchor and figure file name.
      kind: one of ``EXPERIMENT_KINDS``: picks the columns, tests and figure.
      title: section heading (default: ``name``).
      reference: the condition p-values compare against ("" for none).
      conditions: the rows, in order.
      pooled: conditions also shown pooled into one row (the paper pools the four
        ablations that never complete a turn).
    """

    name: str = required("")
    kind: str = required("")
    conditions: list[str] = required(default_factory=list)
    title: str = ""
    reference: str = ""
    pooled: list[str] = dataclasses.field(default_factory=list)

    def check(self) -> None:
        _check_name("ExperimentConfig.name", self.name)
        if self.kind not in EXPERIMENT_KINDS:
            raise ValueError(f"ExperimentConfig.kind must be one of {EXPERIMENT_KINDS}, got {self.kind!r}")
        if not self.conditions:
            raise ValueError(f"ExperimentConfig.conditions of {self.name!r} must name at least one condition")
        if self.reference and self.reference not in self.conditions:
            raise ValueError(
                f"ExperimentConfig.reference {self.reference!r} of {self.name!r} must be one of its "
                f"conditions {list(self.conditions)}"
            )
        stray = sorted(set(self.pooled) - set(self.conditions))
        if stray:
            raise ValueError(f"ExperimentConfig.pooled of {self.name!r}: {stray} are not among its conditions")


@dataclasses.dataclass
class CampaignConfig(Config):
    """Conditions x trials, plus the experiments the report builds from them.

    Attributes:
      name: the campaign's name (default output folder ``runs/campaigns/<name>``).
      description: free text for the report.
      seed: trial k runs with seed ``seed + k`` in every condition.
      trials: trials per condition (a condition may override).
      duration_s: simulated seconds per trial (a condition may override).
      placement_radius_m: each trial's prism centre is drawn uniformly from a disc of
        this radius in the palm plane around ``base.scene.object_offset_m``, so
        placements vary by up to twice this (paper: ~2-3 cm). Trial-indexed and seeded:
        trial k is placed the same in every condition.
      threads_per_trial: planner rollout threads of each trial; the local pool runs
        ``cores // threads_per_trial`` trials at once, Ray reserves this many CPUs each.
      base: the ``SimulationConfig`` every trial starts from.
      conditions / experiments: see :class:`ConditionConfig` / :class:`ExperimentConfig`.
    """

    name: str = required("")
    conditions: list[ConditionConfig] = required(default_factory=list)
    description: str = ""
    seed: int = 0
    trials: int = 10
    duration_s: float = 180.0
    placement_radius_m: float = 0.0125
    threads_per_trial: int = 1
    base: SimulationConfig = dataclasses.field(default_factory=SimulationConfig)
    experiments: list[ExperimentConfig] = dataclasses.field(default_factory=list)

    def check(self) -> None:
        _check_name("CampaignConfig.name", self.name)
        for name, low, high in (("seed", 0, None), ("trials", 1, 10_000), ("threads_per_trial", 1, 256)):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < low or (high and value > high):
                raise ValueError(
                    f"CampaignConfig.{name} must be an integer >= {low}"
                    + (f" and <= {high}" if high else "")
                    + f", got {value!r}"
                )
        _positive_or_none("CampaignConfig.duration_s", self.duration_s)
        if not (isinstance(self.placement_radius_m, int | float) and 0.0 <= self.placement_radius_m <= 0.03):
            raise ValueError(
                f"CampaignConfig.placement_radius_m must be in [0, 0.03] m, got {self.placement_radius_m!r}"
            )
        if not self.conditions:
            raise ValueError("CampaignConfig.conditions must list at least one condition")
        names = [c.name for c in self.conditions]
        duplicates = sorted({n for n in names if names.count(n) > 1})
        if duplicates:
            raise ValueError(f"CampaignConfig.conditions: duplicate names {duplicates}")
        experiments = [e.name for e in self.experiments]
        if len(set(experiments)) != len(experiments):
            raise ValueError(f"CampaignConfig.experiments: duplicate names in {experiments}")
        from primpc_drake.tasks.registry import check_task_options

        for condition in self.conditions:  # the scene a condition changes: checked as the trials will build it
            if condition.object_af_m is not None:
                try:
                    dataclasses.replace(self.base.scene, object_af_m=condition.object_af_m)
                except ValueError as exc:
                    raise ValueError(f"CampaignConfig.conditions[{condition.name}]: {exc}") from None
        for condition in self.conditions:  # before anything runs, so no trial fails on its input
            try:
                typed = check_task_options(
                    condition.task, {**dict(self.base.task_options), **dict(condition.task_options)}
                )
            except ValueError as exc:
                raise ValueError(f"CampaignConfig.conditions[{condition.name}]: {exc}") from None
            for key, value in condition.task_options.items():  # YAML 1.1 reads 1e-3 as text
                if isinstance(value, str) and isinstance(getattr(typed, key, None), float):
                    condition.task_options[key] = getattr(typed, key)
        for experiment in self.experiments:
            missing = [c for c in experiment.conditions if c not in names]
            if missing:
                raise ValueError(
                    f"CampaignConfig.experiments[{experiment.name}] names unknown condition(s) {missing}; "
                    f"conditions: {names}"
                )

    def condition(self, name: str) -> ConditionConfig:
        for condition in self.conditions:
            if condition.name == name:
                return condition
        raise KeyError(f"no condition {name!r} in campaign {self.name!r}")

    def trials_of(self, condition: ConditionConfig) -> int:
        return condition.trials or self.trials

    def duration_of(self, condition: ConditionConfig) -> float:
        return condition.duration_s or self.duration_s


def campaign_from_mapping(document: object, source: str = "campaign") -> CampaignConfig:
    """:class:`CampaignConfig` from parsed YAML (a mapping, tags as ``_tag`` keys)."""
    from pydrake.common.yaml import yaml_dump

    if not isinstance(document, dict):
        raise ValueError(f"{source}: expected a mapping of CampaignConfig fields, got {document!r}")
    return campaign_from_text(yaml_dump(document), source)


def load_campaign(filename: str | os.PathLike) -> CampaignConfig:
    """Read and validate a campaign YAML file."""
    text = read_text_file(filename, "campaign file")
    return campaign_from_text(text, str(filename))


def campaign_from_text(text: str, source: str) -> CampaignConfig:
    """:class:`CampaignConfig` from YAML text, loaded and checked as ``--config`` files are
    (keys given twice refused, an optimizer's ``!MppiConfig`` tag read)."""
    return config_from_yaml(data=text, schema=CampaignConfig, source=source)
