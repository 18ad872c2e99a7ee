"""What a runnable task is (:class:`TaskEntry`: scene, factory, options class, metrics), the
base of a task's options (:class:`TaskOptions`) and how its ``task_options`` mapping
(YAML, ``--option``) becomes them (:func:`options_into`)."""

from __future__ import annotations

import dataclasses
import functools
import math
import typing
from collections.abc import Callable, Mapping

import mujoco
import numpy as np

from primpc_drake.core.config_checks import MAX_RUN_DURATION_S, Config, integer
from primpc_drake.core.typed_values import convert_value
from primpc_drake.planning.action_spaces import ActionSpace
from primpc_drake.planning.task import Task
from primpc_drake.tasks.scenes import SceneConfig

SceneBuilder = Callable[[SceneConfig, float], mujoco.MjModel]
# (twin model, the options object -- the task_options mapping when the entry names no options class)
TaskFactory = Callable[[mujoco.MjModel, object], tuple[Task, ActionSpace]]
# (time_s (T,), plant qpos (T, nq), plant model, options) -> JSON-able dict
TaskMetrics = Callable[[np.ndarray, np.ndarray, mujoco.MjModel, Mapping[str, object]], dict]
# task_metrics (metrics.json["task_metrics"]) -> a few words of what the run achieved
TaskSummary = Callable[[Mapping[str, object]], str]
# (twin model, keyframe) -> (ncontrol,) the command the first plan holds
InitialCommand = Callable[[mujoco.MjModel, str], np.ndarray]


@dataclasses.dataclass(frozen=True)
class TaskEntry:
    """One runnable task.

    Attributes:
      name: the ``primpc sim <task>`` name.
      build_scene: ``(scene, timestep_s) -> MjModel`` holding keyframe ``keyframe``.
      keyframe: initial state of plant and twin (its ctrl = the initial command).
      factory: ``(twin_model, options) -> (task, action_space)``; ``options`` is an
        instance of the ``options`` class (the raw mapping if there is none). Callers use
        :meth:`make`, which types the ``task_options`` mapping once.
      description: one line for ``--help``.
      metrics: optional task metrics of a run from the logged plant trajectory, added
        to ``metrics.json`` as ``task_metrics``.
      summary: optional ``task_metrics -> str``: what the run achieved in the task's own
        terms, for the line ``primpc sim`` ends with (a grasp's lift, a rotation's
        revolutions). None: the object's drift, twist and drop (``run.metrics.run_summary``).
      initial_command: optional ``(twin_model, keyframe) -> (ncontrol,)``: the command
        the first plan holds, in the action space's control layout. None: the
        keyframe's ctrl (``diagrams.controller.initial_command``, which appends the
        keyframe's mocap pose when the action space carries mocap controls).
      options: the task's options dataclass (a :class:`TaskOptions`), so ``task_options``
        can be checked (``registry.check_task_options``) before any model is built. None:
        the factory alone validates them.
      build_arm_plant: optional ``(scene, timestep_s) -> MjModel``: the *plant's* scene
        with a joint-level Panda (torque motors, no weld) for ``PlantConfig.arm ==
        "impedance"``; the plant then runs ``scenes.arm_hand_task_scene.panda_impedance``
        on it. None: plant and twin share ``build_scene``.
      twin_friction_scale: the object friction factor the planner's twin believes when
        ``TwinConfig.friction_scale`` is null (the default): a twin at the lowest friction
        a task must survive predicts the slips a nominal one misses
        (docs/log/2026-12-18-rotation-robustness.md).
    """

    name: str
    build_scene: SceneBuilder
    keyframe: str
    factory: TaskFactory
    description: str = ""
    metrics: TaskMetrics | None = None
    initial_command: InitialCommand | None = None
    options: type | None = None
    build_arm_plant: SceneBuilder | None = None
    twin_friction_scale: float = 1.0
    summary: TaskSummary | None = None

    def __post_init__(self) -> None:
        scale = self.twin_friction_scale
        if isinstance(scale, bool) or not isinstance(scale, int | float) or not (math.isfinite(scale) and scale > 0):
            raise ValueError(f"TaskEntry {self.name!r}: twin_friction_scale must be a finite number > 0, got {scale!r}")

    def twin_friction(self, friction_scale: float | None) -> float:
        """The friction factor this task's twin believes for ``TwinConfig.friction_scale``
        (null: the task's own, :attr:`twin_friction_scale`)."""
        return self.twin_friction_scale if friction_scale is None else float(friction_scale)

    def typed_options(self, options: Mapping[str, object]) -> object:
        """``options`` (a ``task_options`` mapping) as the options class, checked
        (:func:`options_into`); the mapping itself when the entry names no class."""
        if self.options is None:
            return options
        return options_into(self.options, options, f"task {self.name!r}")

    def make(self, twin_model: mujoco.MjModel, options: Mapping[str, object]) -> tuple[Task, ActionSpace]:
        """(task, action space) on ``twin_model`` from a ``task_options`` mapping."""
        return self.factory(twin_model, self.typed_options(options))


class TaskOptions(Config):
    """Base of a task's options: one frozen dataclass, what ``--option key=value`` and a
    YAML ``task_options`` can set, read by the task itself (its ``config``).

    At construction every field must hold its annotation's type -- ``bool`` true or false,
    ``int`` an integer, ``float`` a finite number, ``str`` text, ``X | None`` also null --
    and a subclass's ``check()`` adds its ranges with the ``core.config_checks`` helpers
    after ``super().check()``. Errors name ``Class.field``. Options are built from
    mappings (:func:`options_into`), never by the YAML loader, so they check at once.
    """

    def __post_init__(self) -> None:
        self.check()

    def check(self) -> None:
        for name, hint in _field_types(type(self)).items():
            _check_type(self, name, hint)


@functools.cache
def _field_types(cls: type) -> dict[str, object]:
    hints = typing.get_type_hints(cls)
    return {f.name: hints[f.name] for f in dataclasses.fields(cls) if f.init}


def _check_type(owner: object, name: str, hint: object) -> None:
    value = getattr(owner, name)
    args = typing.get_args(hint)
    if type(None) in args:
        if value is None:
            return
        rest = [a for a in args if a is not type(None)]
        hint = rest[0] if len(rest) == 1 else None
    label = f"{type(owner).__name__}.{name}"
    if hint is bool and not isinstance(value, bool):
        raise ValueError(f"{label} must be true or false, got {value!r}")
    if hint is int:
        if isinstance(value, float) and not value.is_integer():  # integer() would fail on inf
            raise ValueError(f"{label} must be an integer, got {value!r}")
        integer(owner, name)
    if hint is float and (isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value)):
        raise ValueError(f"{label} must be a finite number, got {value!r}")
    if hint is str and not isinstance(value, str):
        raise ValueError(f"{label} must be text, got {value!r}")


MIN_MAGNITUDE, MAX_MAGNITUDE = 1e-9, 1e9
# Options carry their unit in their name (``lift_m``, ``sigma_explore_rad``, ``hold_s``);
# beyond these magnitudes no option of that unit means anything: every length of these
# tasks lies within 1 m (the Panda reaches 0.855 m, the hand 0.3 m: scenes.scene_checks),
# an angle or angle spread past a full turn repeats itself, no task time outlasts the
# longest run (core.config_checks.MAX_RUN_DURATION_S), and a factor on a default past
# 100x leaves the range it scales.
UNIT_BOUNDS = {"_m": 1.0, "_rad": 2 * math.pi, "_deg": 360.0, "_s": MAX_RUN_DURATION_S, "_scale": 100.0}


def options_into(cls: type, options: Mapping[str, object], owner: str):
    """``cls(**options)`` for an options dataclass, every value checked against its field's
    annotation first (``core.typed_values``: bool, int, finite float, str, ``X | None``),
    so ``w_pos=abc``, ``w_pos=nan`` or ``drop_constraint=maybe`` fail naming the option
    and the value. YAML/CLI scalars are coerced where nothing is lost: a whole float for
    an int field (``cycles: 2.0``), an int or a numeric string for a float field. Ranges
    are the class's own (``TaskOptions.check``); its errors get ``owner`` in front."""
    if not isinstance(options, Mapping):
        raise ValueError(f"{owner}: task options must be a mapping of option: value, got {options!r}")
    known = {f.name for f in dataclasses.fields(cls) if f.init}
    unknown = sorted(str(k) for k in set(options) - known)
    if unknown:
        raise ValueError(f"{owner}: unknown task option(s) {unknown}; known: {sorted(known)}")
    hints = typing.get_type_hints(cls)
    coerced = {}
    for key, value in dict(options).items():
        hint = hints.get(key)
        if hint is int and isinstance(value, float) and math.isfinite(value) and not value.is_integer():
            raise ValueError(f"{owner}.{key} must be an integer, got {value!r}")
        try:
            coerced[key] = convert_value(value, hint, f"{owner}.{key}")
        except ValueError:
            raise ValueError(f"{owner}.{key} must be {_option_kind(hint, value)}, got {value!r}") from None
        number = coerced[key]
        if isinstance(number, float) and number != 0.0 and not MIN_MAGNITUDE <= abs(number) <= MAX_MAGNITUDE:
            # No weight, floor, length or time of these tasks lies out there; such values only
            # overflow a cost or underflow a step.
            raise ValueError(f"{owner}.{key} = {value!r} is outside +-[{MIN_MAGNITUDE:g}, {MAX_MAGNITUDE:g}]")
        unit = next((u for u in UNIT_BOUNDS if str(key).endswith(u)), None)
        if unit is not None and isinstance(number, int | float) and abs(number) > UNIT_BOUNDS[unit]:
            raise ValueError(f"{owner}.{key} = {value!r} is outside +-{UNIT_BOUNDS[unit]:g} (a {unit[1:]} option)")
    try:
        return cls(**coerced)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{owner}: {exc}") from None


def _option_kind(hint: object, value: object) -> str:
    """What an option of annotation ``hint`` must be, in words, for the error message."""
    kinds = {bool: "true or false", int: "an integer", float: "a number", str: "text"}
    args = [a for a in typing.get_args(hint) if a is not type(None)] or [hint]
    words = " or ".join(kinds.get(a, getattr(a, "__name__", str(a))) for a in args)
    if float in args and isinstance(value, float) and not math.isfinite(value):
        words = "finite"
    return words + (" (or null)" if type(None) in typing.get_args(hint) else "")
