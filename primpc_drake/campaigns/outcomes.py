"""One row per trial: what the statistics and the report need from a trial's folder.

A row comes from ``trial.json`` (how the trial ended) and the run's ``metrics.json``
(generic metrics + the task's ``task_metrics``). Task metrics read, by task:

* ``rotation`` (``tasks/rotation.py``): ``attempts``, ``successes``,
  ``turn_speeds_deg_s``, ``drops``, ``max_rotation_per_attempt_deg``,
  ``accumulated_rotation_deg``.
* ``grasp`` (``tasks/grasp.py``) / ``arm-hand`` (``tasks/arm_hand.py``):
  ``success`` (bool: lifted >= 5 cm / within 3 cm of the target); arm-hand also
  ``lifted`` (grasped and lifted; ``grasped`` is read too) and ``completed`` (at the
  target and held there, never back on the table, to the end). For grasp, ``grasped`` is
  a *held* lift: ``longest_lift_s`` >= :data:`GRASP_HELD_S` -- the paper's criterion
  also counts a prism flicked 5 cm up that falls back (0.2-0.3 s of flight).
* ``reorientation`` (``tasks/reorientation.py``): ``completed`` (bool: the whole
  heading sequence without a drop), ``active_duration_s`` (until the drop or the end),
  ``heading_rmse_transitions_deg``, ``mean_hold_error_deg`` (shorter aliases
  ``heading_rmse_deg`` / ``hold_error_deg`` are read too) and, if a task logs one, a
  trace ``heading_time_s`` / ``heading_desired_deg`` / ``heading_measured_deg``.

A key the task does not provide is None here and "n/a" in the report, except where the
generic metrics give the same thing: drops fall back to ``object.dropped``, the active
duration to the drop time or the simulated time, completion to "ran to the end without
a drop" (the paper: every non-completed trial ends in a drop). Not for the tasks in
``STARTS_ON_TABLE``: their object touches the table at the start, so ``object.dropped``
says nothing; a drop there is the task's ``dropped_after_lift`` (arm-hand), else n/a.
"""

from __future__ import annotations

import dataclasses
import json
import math
import pathlib

from primpc_drake.campaigns.trial_exec import TRIAL_RECORD, file_sha256
from primpc_drake.core.folders import MARKER_FILE, read_marker

HEADING_TRACE_KEYS = ("heading_time_s", "heading_desired_deg", "heading_measured_deg")
# A grasp lift held this long (the planner's horizon) is no throw: staying 5 cm up for
# 0.5 s ballistically needs a throw to ~36 cm.
GRASP_HELD_S = 0.5


@dataclasses.dataclass(frozen=True)
class TrialRow:
    """Outcomes of one trial (None: not available). Units in the names."""

    condition: str
    index: int
    status: str  # completed | failed | error | not_run | interrupted | pending | skipped (failure: why)
    task: str = ""
    seed: int | None = None
    num_samples: int | None = None
    failure: str | None = None
    simulated_s: float | None = None
    wall_s: float | None = None
    mean_update_s: float | None = None
    drops: int | None = None
    drop_time_s: float | None = None
    attempts: int | None = None
    successes: int | None = None
    turn_speeds_deg_s: tuple[float, ...] = ()
    max_rotation_per_attempt_deg: tuple[float, ...] = ()
    accumulated_rotation_deg: float | None = None
    success: bool | None = None
    grasped: bool | None = None
    completed: bool | None = None
    active_duration_s: float | None = None
    heading_rmse_deg: float | None = None
    hold_error_deg: float | None = None
    arm_stopped_s: float | None = None  # a joint past the Franka's speed limit: a real one stops there
    arm_speed_checked: bool = False  # the trial logged its arm's joint speeds

    @property
    def ok(self) -> bool:
        """The trial ran to its end and has outcomes."""
        return self.status == "completed"

    @property
    def success_ratio(self) -> float | None:
        """Successful turns / attempts of this trial (None without an attempt)."""
        if self.attempts is None or self.successes is None or self.attempts == 0:
            return None
        return self.successes / self.attempts

    @property
    def median_turn_speed_deg_s(self) -> float | None:
        if not self.turn_speeds_deg_s:
            return None
        speeds = sorted(self.turn_speeds_deg_s)
        mid = len(speeds) // 2
        return speeds[mid] if len(speeds) % 2 else 0.5 * (speeds[mid - 1] + speeds[mid])


def _number(value) -> float | None:
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        return None
    return float(value)


def _integer(value) -> int | None:
    number = _number(value)
    return None if number is None else int(number)


def _mapping(value) -> dict:
    return value if isinstance(value, dict) else {}


def _flag(value) -> bool | None:
    return value if isinstance(value, bool) else None


def _numbers(value) -> tuple[float, ...]:
    if not isinstance(value, list | tuple):
        return ()
    return tuple(v for v in (_number(x) for x in value) if v is not None)


def _first(task: dict, *keys: str) -> float | None:
    for key in keys:
        if key in task:
            return _number(task[key])
    return None


STARTS_ON_TABLE = ("grasp", "arm-hand")


def trial_row(record: dict, metrics: dict | None) -> TrialRow:
    """The row of one trial from its ``trial.json`` record and ``metrics.json`` (or None)."""
    failure = record.get("failure") or None
    base = dict(
        condition=str(record["condition"]),
        index=int(record["index"]),
        status=str(record["status"]) if record.get("status") in TRIAL_STATUSES else "error",
        task=str(record.get("task", "")),
        seed=_integer(record.get("seed")),
        num_samples=_integer(record.get("num_samples")),
        failure=str(failure.get("message")) if isinstance(failure, dict) else None,
        wall_s=_number(record.get("wall_s")),
    )
    if metrics is None or base["status"] != "completed":
        return TrialRow(**base)
    task, obj, planner = (_mapping(metrics.get(key)) for key in ("task_metrics", "object", "planner"))
    simulated = _number(metrics.get("simulated_s"))
    dropped = _flag(obj.get("dropped"))
    drops = _integer(task.get("drops"))
    if drops is None and "dropped_after_lift" in task:
        drops = int(bool(task["dropped_after_lift"]))
    elif drops is None and dropped is not None and base["task"] not in STARTS_ON_TABLE:
        drops = int(dropped)
    drop_time = _number(task.get("drop_time_s")) if "drop_time_s" in task else _number(obj.get("drop_time_s"))
    active = _number(task.get("active_duration_s"))
    if active is None:
        active = drop_time if drop_time is not None else simulated
    completed = _flag(task.get("completed"))
    rmse = _first(task, "heading_rmse_transitions_deg", "heading_rmse_deg")
    hold = _first(task, "mean_hold_error_deg", "hold_error_deg")
    grasped = _flag(task.get("grasped")) if "grasped" in task else _flag(task.get("lifted"))
    if base["task"] == "grasp" and "longest_lift_s" in task:
        longest = _number(task.get("longest_lift_s"))
        grasped = None if longest is None else longest >= GRASP_HELD_S - 1e-9
    if completed is None and drops is not None and base["task"] not in STARTS_ON_TABLE:
        completed = drops == 0
    success = _flag(task.get("success"))
    arm = metrics.get("arm") if isinstance(metrics.get("arm"), dict) else None
    stopped = _number(arm.get("speed_limit_exceeded_s")) if arm else None
    if stopped is not None:
        # A real Franka's reflex ends the run there: what came before it counts, and a
        # run that did not reach its end is not "held to the end".
        reached = _number(task.get("success_time_s"))
        success = bool(success) and reached is not None and reached < stopped if success is not None else None
        completed = False if completed is not None else None
    return TrialRow(
        **base,
        simulated_s=simulated,
        mean_update_s=_number(planner.get("mean_compute_wall_s")),
        drops=drops,
        drop_time_s=drop_time,
        attempts=_integer(task.get("attempts")),
        successes=_integer(task.get("successes")),
        turn_speeds_deg_s=_numbers(task.get("turn_speeds_deg_s")),
        max_rotation_per_attempt_deg=_numbers(task.get("max_rotation_per_attempt_deg")),
        accumulated_rotation_deg=_number(task.get("accumulated_rotation_deg")),
        success=success,
        grasped=grasped,
        completed=completed,
        active_duration_s=active,
        heading_rmse_deg=rmse,
        hold_error_deg=hold,
        arm_stopped_s=stopped,
        arm_speed_checked=arm is not None,
    )


# What trial_exec writes; anything else in a record is reported as an error, not dropped.
TRIAL_STATUSES = ("completed", "failed", "error", "not_run", "interrupted")


def _read_json(path: pathlib.Path) -> dict | None:
    """The JSON object in ``path``; None if it is missing, unreadable or not an object (a
    half-written or foreign file: the trial counts as not finished)."""
    try:
        value = json.loads(path.read_text())
    except (OSError, ValueError):
        return None
    return value if isinstance(value, dict) else None


def _pending_row(spec: dict, status: str = "pending", reason: str | None = None) -> TrialRow:
    return TrialRow(
        condition=spec["condition"],
        index=int(spec["index"]),
        status=status,
        task=str(spec.get("task", "")),
        seed=_integer(spec.get("seed")),
        num_samples=_integer(spec.get("num_samples")),
        failure=reason,
    )


# metrics.json keys that name the run; where a metrics.json states one, it is the record's
_RUN_IDENTITY = (("task", "task"), ("seed", "seed"), ("num_samples", "num_samples"), ("requested_s", "duration_s"))


def _skip_reason(folder: pathlib.Path, spec: dict, campaign: str | None) -> tuple[str | None, dict | None]:
    """(why the trial folder does not count as trial ``spec`` of ``campaign``, or None; its
    record). A folder without a record is a trial not finished yet (no reason)."""
    path = folder / TRIAL_RECORD
    if not path.exists():
        return None, None
    where = f"{spec['condition']}/trial_{int(spec['index']):03d}"
    try:
        marker = read_marker(folder)
    except ValueError:
        return f"its folder marker {MARKER_FILE} is damaged", None
    if marker is not None and (marker.get("kind") != "trial" or (campaign and marker.get("campaign") != campaign)):
        return f"the folder is marked as {marker.get('kind')} of campaign {marker.get('campaign')!r}", None
    record = _read_json(path)
    if record is None:
        return "trial.json is damaged (not a JSON object)", None
    if campaign is not None and "campaign" in record and record["campaign"] != campaign:
        return f"trial.json is of campaign {record['campaign']!r}", None
    if record.get("condition") != spec["condition"] or record.get("index") != spec["index"]:
        return f"trial.json is of trial {record.get('condition')!r} {record.get('index')!r}, not {where}", None
    if record.get("config_hash") != spec.get("config_hash"):
        return "trial.json ran another config than planned (campaign changed since; 'campaign run' reruns it)", None
    if record.get("status") not in TRIAL_STATUSES:
        return f"trial.json has no known status (got {record.get('status')!r})", None
    if record["status"] != "completed":
        return None, record
    metrics = _read_json(folder / "metrics.json")
    if metrics is None:
        return "metrics.json of the completed trial is missing or damaged", None
    digest = record.get("metrics_sha256")
    if digest is not None and file_sha256(folder / "metrics.json") != digest:
        return "metrics.json was changed after the trial ended (another run written into its folder?)", None
    for key, record_key in _RUN_IDENTITY:
        if key in metrics and record_key in record and metrics[key] != record[record_key]:
            return (
                f"metrics.json is of another run ({key} {metrics[key]!r}, the trial's is {record[record_key]!r})",
                None,
            )
    return None, record


def load_trial_rows(out_dir: str | pathlib.Path, plan: list[dict], campaign: str | None = None) -> list[TrialRow]:
    """A row for every planned trial of a campaign folder: ``pending`` if it has no record,
    ``skipped`` (``failure``: why) when its folder is not that trial of ``campaign`` as
    planned (another campaign's or config's record, a damaged file, metrics of another run)."""
    out = pathlib.Path(out_dir)
    rows = []
    for spec in plan:
        folder = out / spec["condition"] / f"trial_{int(spec['index']):03d}"
        reason, record = _skip_reason(folder, spec, campaign)
        if reason is not None:
            rows.append(_pending_row(spec, "skipped", reason))
        elif record is None:
            rows.append(_pending_row(spec))
        else:
            rows.append(trial_row(record, _read_json(folder / "metrics.json")))
    return rows


def heading_trace(out_dir: str | pathlib.Path, row: TrialRow) -> dict[str, list[float]] | None:
    """The reorientation heading trace of a trial, if its task logged one."""
    metrics = _read_json(pathlib.Path(out_dir) / row.condition / f"trial_{row.index:03d}" / "metrics.json") or {}
    task = _mapping(metrics.get("task_metrics"))
    if all(isinstance(task.get(k), list) and task.get(k) for k in HEADING_TRACE_KEYS):
        return {k: task[k] for k in HEADING_TRACE_KEYS}
    return None
