"""Tasks the ``primpc sim`` command and the simulation diagram can run, by name.

An entry says how to build the scene (one builder for plant and twin, called with each
one's timestep) and how to make the task and its action space on the twin model. The
Drake side never special-cases a task: everything task-specific reaches the closed
loop through these objects.

Register a task::

    register_task(TaskEntry(
        name="rotation",
        build_scene=lambda scene, timestep_s: ...,   # -> MjModel with the keyframe
        keyframe="grasp",
        make=lambda twin_model, options: (task, action_space),
        description="...",
    ))

``options`` is the ``task_options`` mapping of the simulation config (YAML), passed
through unchanged; a factory should reject keys it does not know, naming them
(:func:`options_into` does that for a frozen dataclass).
"""

from __future__ import annotations

import dataclasses
import math
import typing
from collections.abc import Callable, Mapping

import mujoco
import numpy as np

from primpc_drake.core.typed_values import convert_value
from primpc_drake.planning.action_space import ActionSpace
from primpc_drake.tasks.base import Task


@dataclasses.dataclass(frozen=True)
class SceneConfig:
    """What the scene builders take besides the timestep: the prism (m, kg) and its
    placement ``object_offset_m`` (centre in the palm mount frame, m; campaigns vary it
    per trial) and the hand's joint stiffness. Defaults equal ``HandSceneConfig``'s."""

    object_af_m: float = 0.040
    object_length_m: float = 0.080
    object_mass_kg: float = 0.050
    object_offset_m: tuple[float, float, float] = (0.010, -0.010, 0.070)
    finger_kp_nm_per_rad: float = 3.0  # hand position-actuator stiffness (models.actuation)

    def __post_init__(self) -> None:
        for name in ("object_af_m", "object_length_m", "object_mass_kg", "finger_kp_nm_per_rad"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int | float) or not value > 0:
                raise ValueError(f"SceneConfig.{name} must be a number > 0, got {value!r}")
        offset = tuple(self.object_offset_m) if isinstance(self.object_offset_m, tuple | list) else ()
        if len(offset) != 3 or not all(isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)
                                       for v in offset):
            raise ValueError(f"SceneConfig.object_offset_m must be 3 finite numbers (m), got {self.object_offset_m!r}")
        object.__setattr__(self, "object_offset_m", tuple(float(v) for v in offset))


SceneBuilder = Callable[[SceneConfig, float], mujoco.MjModel]
TaskFactory = Callable[[mujoco.MjModel, Mapping[str, object]], tuple[Task, ActionSpace]]
# (time_s (T,), plant qpos (T, nq), plant model, options) -> JSON-able dict
TaskMetrics = Callable[[np.ndarray, np.ndarray, mujoco.MjModel, Mapping[str, object]], dict]
# (twin model, keyframe) -> (ncontrol,) the command the first plan holds
InitialCommand = Callable[[mujoco.MjModel, str], np.ndarray]


@dataclasses.dataclass(frozen=True)
class TaskEntry:
    """One runnable task.

    Attributes:
      name: the ``primpc sim <task>`` name.
      build_scene: ``(scene, timestep_s) -> MjModel`` holding keyframe ``keyframe``.
      keyframe: initial state of plant and twin (its ctrl = the initial command).
      make: ``(twin_model, options) -> (task, action_space)``.
      description: one line for ``--help``.
      metrics: optional task metrics of a run from the logged plant trajectory, added
        to ``metrics.json`` as ``task_metrics``.
      initial_command: optional ``(twin_model, keyframe) -> (ncontrol,)``: the command
        the first plan holds, in the action space's control layout. None: the
        keyframe's ctrl (``diagrams.controller.initial_command``, which appends the
        keyframe's mocap pose when the action space carries mocap controls).
      options: the task's options dataclass, so ``task_options`` can be checked
        (:func:`check_task_options`) before any model is built. None: the factory
        alone validates them.
    """

    name: str
    build_scene: SceneBuilder
    keyframe: str
    make: TaskFactory
    description: str = ""
    metrics: TaskMetrics | None = None
    initial_command: InitialCommand | None = None
    options: type | None = None


_REGISTRY: dict[str, TaskEntry] = {}


def register_task(entry: TaskEntry, replace: bool = False) -> None:
    if entry.name in _REGISTRY and not replace:
        raise ValueError(f"task {entry.name!r} is already registered")
    _REGISTRY[entry.name] = entry


def get_task(name: str) -> TaskEntry:
    _register_builtin()
    try:
        return _REGISTRY[name]
    except KeyError:
        raise ValueError(f"unknown task {name!r}; known tasks: {sorted(_REGISTRY)}") from None


def task_names() -> list[str]:
    _register_builtin()
    return sorted(_REGISTRY)


def options_into(cls: type, options: Mapping[str, object], owner: str):
    """``cls(**options)`` for an options dataclass, every value checked against its field's
    annotation first (``core.typed_values``: bool, int, finite float, str, ``X | None``),
    so ``w_pos=abc``, ``w_pos=nan`` or ``drop_constraint=maybe`` fail naming the option
    and the value. YAML/CLI scalars are coerced where nothing is lost: a whole float for
    an int field (``cycles: 2.0``), an int or a numeric string for a float field. Ranges
    are the dataclass's own ``__post_init__``; its errors get ``owner`` in front."""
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


def check_task_options(task: str, options: Mapping[str, object]) -> object:
    """Validate ``options`` for the registered ``task`` without building anything: the
    typed options (:func:`options_into`) and the files they name (an options class may
    define ``check_files()``). Returns the options object (None for a task registered
    without an ``options`` class, whose factory validates on its own)."""
    entry = get_task(task)
    if entry.options is None:
        if not isinstance(options, Mapping):
            raise ValueError(f"task {task!r}: task options must be a mapping, got {options!r}")
        return None
    typed = options_into(entry.options, options, f"task {task!r}")
    check_files = getattr(typed, "check_files", None)
    if callable(check_files):
        try:
            check_files()
        except ValueError as exc:
            raise ValueError(f"task {task!r}: {exc}") from None
    return typed


def hand_scene(scene: SceneConfig, timestep_s: float) -> mujoco.MjModel:
    """The palm-down hand scene with the ``grasp`` keyframe."""
    from primpc_drake.models.actuation import PdGains
    from primpc_drake.models.grasp import hand_scene_with_grasp
    from primpc_drake.models.hand_scene import HandSceneConfig

    return hand_scene_with_grasp(HandSceneConfig(
        object_af_m=scene.object_af_m, object_length_m=scene.object_length_m,
        object_mass_kg=scene.object_mass_kg, object_offset_m=scene.object_offset_m, timestep_s=timestep_s,
        gains=PdGains(kp_nm_per_rad=scene.finger_kp_nm_per_rad)))


def _make_hold(model: mujoco.MjModel, options: Mapping[str, object]):
    from primpc_drake.tasks.hold import HoldConfig, make_hold_task

    return make_hold_task(model, options_into(HoldConfig, options, "task 'hold'"))


def _make_rotation(model: mujoco.MjModel, options: Mapping[str, object]):
    from primpc_drake.tasks.rotation_entry import RotationOptions, make_rotation

    return make_rotation(model, options_into(RotationOptions, options, "task 'rotation'"))


def _rotation_metrics(time_s, qpos, model, options):
    from primpc_drake.tasks.rotation_entry import rotation_run_metrics

    return rotation_run_metrics(time_s, qpos, model, options)


_BUILTIN_DONE = False


def _register_builtin() -> None:
    global _BUILTIN_DONE
    if _BUILTIN_DONE:
        return
    _BUILTIN_DONE = True
    from primpc_drake.tasks.hold import HoldConfig
    from primpc_drake.tasks.rotation_entry import RotationOptions

    if "hold" not in _REGISTRY:
        register_task(TaskEntry("hold", hand_scene, "grasp", _make_hold,
                                "keep the prism at its grasp pose (joint-space CEM, drop constraint)",
                                options=HoldConfig))
    if "rotation" not in _REGISTRY:
        register_task(TaskEntry("rotation", hand_scene, "grasp", _make_rotation,
                                "turn the prism about its axis, palm down (primitive + residual CEM, drop constraint)",
                                metrics=_rotation_metrics, options=RotationOptions))
    from primpc_drake.tasks.builtin_more import register_more_tasks

    register_more_tasks()
