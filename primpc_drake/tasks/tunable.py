"""Which knobs of a running task a live GUI offers, and how a change is checked (Drake-free).

The knobs are N (``num_samples``), the task's cost weights (its options named ``w_*``)
and its CEM std floors (options with ``explore`` / ``refine`` in the name, e.g.
``residual_explore_rad``, ``coef_refine_scale``, ``sigma_explore_rad``) -- those of the
task's options dataclass (``TaskEntry.options``) that the running configuration uses: a
floor is offered only if changing it changes the action space's floors (no coefficient
floors in joint space, no phase floors without the gait phase).

A change is checked by building the task and its action space anew from the changed
options with the registry's own factory, so every rule a config file obeys holds
(explore > refine > 0, ...). What reaches the running planner is that build's options
(``task.config``, where the cost reads its weights) and its action space (the floors) --
never the new task object, because the running one holds reference state (the
unwrapped angle of the rotation task) that must carry on.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping

import mujoco
import numpy as np

from primpc_drake.planning.live_tuning import Retune

NUM_SAMPLES = "num_samples"
KINDS = ("samples", "weight", "floor")


@dataclasses.dataclass(frozen=True)
class Knob:
    """One slider: its option name, kind (:data:`KINDS`), start value and range."""

    name: str
    kind: str
    value: float
    low: float
    high: float
    step: float  # a power of ten

    def snap(self, value: float) -> float:
        """``value`` rounded to the slider's decimals (a slider reports 0.7000000000000001)."""
        return float(round(float(value), -math.floor(math.log10(self.step))))


def _nice_step(value: float) -> float:
    """A power of ten near 1 % of ``value`` (0.01 for 0)."""
    return 10.0 ** math.floor(math.log10(value / 100.0)) if value > 0 else 0.01


def _is_weight(name: str) -> bool:
    return name.startswith("w_")


def _is_floor(name: str) -> bool:
    return "explore" in name or "refine" in name


class TaskTuning:
    """The knobs of one running task (module docstring) and the check of a change.

    Args:
      entry: the task's ``TaskEntry`` (``make`` builds task and space; ``options`` the
        options dataclass, None: only N is offered).
      twin_model: the planner's model (what ``entry.make`` was called with).
      options: the run's ``task_options``.
      num_samples: the run's N.
      task, action_space: what ``entry.make`` returned for the run.
    """

    def __init__(
        self, entry, twin_model: mujoco.MjModel, options: Mapping[str, object], num_samples: int, task, action_space
    ) -> None:
        self._entry = entry
        self._model = twin_model
        self._options = dict(options)
        self._task = task
        self._config = getattr(task, "config", None)  # as built; the running task.config changes
        self._space = action_space
        n = int(num_samples)
        knobs = [Knob(NUM_SAMPLES, "samples", float(n), 2.0, float(max(4 * n, 64)), 1.0)]
        typed = self._typed(self._options)
        if typed is not None:
            config = self._config
            for field in dataclasses.fields(typed):
                value = getattr(typed, field.name)
                if isinstance(value, bool) or not isinstance(value, int | float):
                    continue
                value = float(value)
                if _is_weight(field.name) and config is not None and hasattr(config, field.name):
                    knobs.append(
                        Knob(field.name, "weight", value, 0.0, 10.0 * value if value > 0 else 1.0, _nice_step(value))
                    )
                elif _is_floor(field.name) and value > 0 and self._floor_matters(field.name, value):
                    step = _nice_step(value)
                    knobs.append(Knob(field.name, "floor", value, step, 5.0 * value, step))
        # N, then the cost weights, then the floors, each in field order.
        knobs[1:] = sorted(knobs[1:], key=lambda k: k.kind != "weight")
        self.knobs: tuple[Knob, ...] = tuple(knobs)
        self.initial_values: dict[str, float] = {k.name: k.value for k in self.knobs}

    def _typed(self, options: Mapping[str, object]):
        cls = getattr(self._entry, "options", None)
        if cls is None:
            return None
        from primpc_drake.tasks.task_entry import options_into

        return options_into(cls, options, f"task {self._entry.name!r}")

    def _floor_matters(self, name: str, value: float) -> bool:
        # Explore floors scaled up, refine floors down: the explore > refine rule holds.
        trial = value * (1.5 if "explore" in name else 0.5)
        try:
            _, space = self._entry.make(self._model, {**self._options, name: trial})
        except ValueError:
            return False
        return any(not np.array_equal(a, b) for a, b in zip(space.floors(), self._space.floors()))

    def task_options(self, values: Mapping[str, float]) -> dict[str, object]:
        """The run's ``task_options`` with every knob value that differs from its start."""
        options = dict(self._options)
        for knob in self.knobs:
            if knob.name != NUM_SAMPLES and knob.name in values and values[knob.name] != knob.value:
                options[knob.name] = float(values[knob.name])
        return options

    def prepare(self, values: Mapping[str, float]) -> Retune:
        """The :class:`Retune` for knob ``values`` (all knobs; missing ones keep their start
        value); ValueError, naming the option, if the task refuses them."""
        known = {k.name for k in self.knobs}
        unknown = sorted(set(values) - known)
        if unknown:
            raise ValueError(f"unknown knob(s) {unknown}; known: {sorted(known)}")
        full = {**self.initial_values, **{k: float(v) for k, v in values.items()}}
        n = full[NUM_SAMPLES]
        if not (math.isfinite(n) and n == int(n) and n >= 2):
            raise ValueError(f"num_samples must be an integer >= 2, got {n!r}")
        options = self.task_options(full)
        task_config, space = self._config, self._space
        if options != self._options:
            task, new_space = self._entry.make(self._model, options)
            task_config = getattr(task, "config", None)
            if any(not np.array_equal(a, b) for a, b in zip(new_space.floors(), self._space.floors())):
                space = new_space
        return Retune(values=full, num_samples=int(n), task_config=task_config, action_space=space)
