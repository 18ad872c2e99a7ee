"""The tasks ``primpc sim <task>`` and the diagrams can run, by name: a plain mapping.

Each task is one module holding its cost, constraints, typed options, factory, metrics
and its :class:`~primpc_drake.tasks.task_entry.TaskEntry` ``TASK``; adding one is that
file plus one line in :data:`TASKS`. Out of tree (``docs/adding_a_task.md``): call
:func:`register_task` from Python, list task files in ``PRIMPC_TASK_FILES``
(``os.pathsep``-separated; each defines ``TASK``) or publish ``TASK`` under the
``primpc_drake.tasks`` entry-point group, and ``primpc sim <name>`` knows it. The Drake
side never special-cases a task: everything task-specific reaches the closed loop
through the entry.
"""

from __future__ import annotations

import dataclasses
import importlib.metadata
import importlib.util
import os
import pathlib
import re
import sys
from collections.abc import Mapping

from primpc_drake.tasks import arm_hand, grasp, hold, reorientation, rotation
from primpc_drake.tasks.task_entry import TaskEntry

TASKS: dict[str, TaskEntry] = {
    entry.name: entry for entry in (hold.TASK, rotation.TASK, grasp.TASK, reorientation.TASK, arm_hand.TASK)
}
BUILT_IN = frozenset(TASKS)
_NAME = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.-]*$")


def register_task(entry: TaskEntry, replace: bool = False) -> None:
    """Make ``entry`` runnable by its name (``replace``: over an existing one)."""
    if not isinstance(entry, TaskEntry):
        raise ValueError(f"register_task needs a TaskEntry, got {type(entry).__name__}")
    if not isinstance(entry.name, str) or not _NAME.match(entry.name):
        raise ValueError(f"task name {entry.name!r} must be letters, digits, '_', '.' or '-' (it names run folders)")
    if entry.name in BUILT_IN and TASKS.get(entry.name) is not entry:
        raise ValueError(f"task {entry.name!r} is built in; give yours another name")
    if entry.name in TASKS and not replace:
        raise ValueError(f"task {entry.name!r} is already registered")
    TASKS[entry.name] = entry


def get_task(name: str) -> TaskEntry:
    try:
        return TASKS[name]
    except (KeyError, TypeError):
        raise ValueError(f"unknown task {name!r}; known tasks: {sorted(TASKS)}") from None


def task_names() -> list[str]:
    return sorted(TASKS)


def resolved_task_options(task: str, options: Mapping[str, object]) -> dict[str, object]:
    """Every option of ``task`` with its value: ``options`` over the options class's
    defaults (``options`` as given for a task without an options class). A campaign
    trial records these, so its config states what it ran with even after a default
    changes, and a changed default changes the trial's config hash (it is rerun)."""
    typed = check_task_options(task, options)
    if typed is None:
        return dict(options)
    return {f.name: getattr(typed, f.name) for f in dataclasses.fields(typed) if f.init}


def check_task_options(task: str, options: Mapping[str, object]) -> object:
    """Validate ``options`` for the registered ``task`` without building anything: the
    typed options (``task_entry.options_into``) and the files they name (an options class
    may define ``check_files()``). Returns the options object (None for a task registered
    without an ``options`` class, whose factory validates on its own)."""
    entry = get_task(task)
    if entry.options is None:
        if not isinstance(options, Mapping):
            raise ValueError(f"task {task!r}: task options must be a mapping, got {options!r}")
        return None
    typed = entry.typed_options(options)
    check_files = getattr(typed, "check_files", None)
    if callable(check_files):
        try:
            check_files()
        except ValueError as exc:
            raise ValueError(f"task {task!r}: {exc}") from None
    return typed


def load_task_file(path: str | os.PathLike) -> TaskEntry:
    """Import the Python file ``path`` and register the ``TaskEntry`` it names ``TASK``."""
    path = pathlib.Path(path)
    if not path.is_file():
        raise ValueError(f"task file {path} does not exist" if not path.exists() else f"task file {path} is not a file")
    if path.suffix != ".py":
        raise ValueError(f"task file {path} must be a Python file (.py)")
    spec = importlib.util.spec_from_file_location(f"primpc_task_{path.stem}", path)
    if spec is None or spec.loader is None:
        raise ValueError(f"task file {path} cannot be imported")
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # dataclasses (and pickling for campaign workers) look it up there
    try:
        spec.loader.exec_module(module)
    except BaseException as exc:  # noqa: BLE001 -- anything the user's file raises, even SystemExit, named
        del sys.modules[spec.name]
        raise ValueError(f"task file {path} failed to import: {type(exc).__name__}: {exc}") from None
    entry = getattr(module, "TASK", None)
    if not isinstance(entry, TaskEntry):
        raise ValueError(f"task file {path} defines no TASK = TaskEntry(...)")
    register_task(entry, replace=entry.name not in BUILT_IN)
    return entry


def _load_external_tasks() -> None:
    for path in filter(None, os.environ.get("PRIMPC_TASK_FILES", "").split(os.pathsep)):
        load_task_file(path)
    for point in importlib.metadata.entry_points(group="primpc_drake.tasks"):
        entry = point.load()
        if not isinstance(entry, TaskEntry):
            raise ValueError(f"entry point {point.name} = {point.value} is not a TaskEntry")
        register_task(entry, replace=entry.name not in BUILT_IN)


_load_external_tasks()
