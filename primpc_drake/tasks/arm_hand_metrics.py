"""Arm-hand metrics from a run's log (pure functions of time and the object's pose).

Paper Sec. III-E: a trial succeeds if the object reaches within 3 cm of the desired
position; separately it counts trials that establish a grasp and ones that drop the
object in transport. Here, over the samples before the object reaches the floor (it
fell off the table; the trial cannot recover):

* *success*: the object centre comes within ``success_radius_m`` of the target;
* *lifted*: its lowest point rises ``lift_m`` above the table top (a grasp that lifted
  it: pushing it along the table never does);
* *dropped after lift* (the paper's "grasped and lifted but dropped during
  transport"): lifted, never successful, and later back on the table (clearance
  <= ``contact_m``) or on the floor.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping

import mujoco
import numpy as np


@dataclasses.dataclass(frozen=True)
class ArmHandMetrics:
    success: bool
    success_time_s: float | None
    min_distance_m: float
    final_distance_m: float
    lifted: bool
    lift_time_s: float | None
    dropped_after_lift: bool
    floor_time_s: float | None

    def as_dict(self) -> dict:
        return dataclasses.asdict(self)


def arm_hand_metrics(time_s: np.ndarray, object_pos: np.ndarray, target_pos: np.ndarray, clearance_m: np.ndarray,
                     on_floor: np.ndarray, success_radius_m: float = 0.03, lift_m: float = 0.02,
                     contact_m: float = 0.002) -> ArmHandMetrics:
    """Metrics of one trial from samples of time (s), object position (T, 3), the target
    (3,), clearance above the table (T,) and floor-contact flags (T,).

    ``contact_m``: a clearance at or below it counts as resting on the table again.
    """
    t = np.asarray(time_s, dtype=float)
    pos = np.asarray(object_pos, dtype=float)
    clearance = np.asarray(clearance_m, dtype=float)
    floor = np.asarray(on_floor, dtype=bool)
    target = np.asarray(target_pos, dtype=float)
    if not (t.ndim == clearance.ndim == floor.ndim == 1 and pos.shape == (t.size, 3) and t.size == clearance.size == floor.size):
        raise ValueError(f"need time (T,), object_pos (T, 3), clearance (T,), on_floor (T,); got {t.shape}, {pos.shape}, "
                         f"{clearance.shape}, {floor.shape}")
    if target.shape != (3,):
        raise ValueError(f"target_pos must be (3,), got {target.shape}")
    if t.size == 0:
        raise ValueError("time_s: empty log")
    if not (np.all(np.isfinite(t)) and np.all(np.isfinite(pos)) and np.all(np.isfinite(clearance))):
        raise ValueError("time_s / object_pos / clearance_m contain NaN or inf")
    if np.any(np.diff(t) <= 0):
        raise ValueError("time_s must be strictly increasing")
    for name, value in (("success_radius_m", success_radius_m), ("lift_m", lift_m)):
        if not (math.isfinite(value) and value > 0):
            raise ValueError(f"{name} must be finite and > 0, got {value!r}")
    # Samples before the first floor contact (at least one, so a log starting there still has numbers).
    end = max(1, int(np.argmax(floor))) if floor.any() else t.size
    distance = np.linalg.norm(pos[:end] - target, axis=1)
    reached = np.flatnonzero(distance <= success_radius_m)
    lifted = np.flatnonzero(clearance[:end] >= lift_m)
    success = bool(reached.size)
    dropped = False
    if lifted.size and not success:
        # Back on the table (or on the floor) after the first lift.
        after = np.arange(end) > lifted[0]
        dropped = bool(np.any(after & (clearance[:end] <= contact_m))) or bool(floor.any())
    return ArmHandMetrics(
        success=success,
        success_time_s=float(t[reached[0]]) if success else None,
        min_distance_m=float(distance.min()),
        final_distance_m=float(distance[-1]),
        lifted=bool(lifted.size),
        lift_time_s=float(t[lifted[0]]) if lifted.size else None,
        dropped_after_lift=dropped,
        floor_time_s=float(t[int(np.argmax(floor))]) if floor.any() else None,
    )


def arm_hand_run_metrics(time_s: np.ndarray, qpos: np.ndarray, model: mujoco.MjModel,
                         options: Mapping[str, object]) -> dict:
    """Registry adapter: metrics of a run from the plant's logged qpos (object at qpos[0:7])."""
    from primpc_drake.tasks.arm_hand import ArmHandOptions
    from primpc_drake.tasks.registry import options_into
    from primpc_drake.tasks.grasp_metrics import object_vertices_body, prism_clearance, table_top_z, unique_times
    from primpc_drake.tasks.sensors import contact_flags

    opts = options_into(ArmHandOptions, options, "task 'arm-hand'")
    time_s, qpos = unique_times(time_s, qpos)
    target = qpos[0, 0:3] + opts.task_config().target_offset_m
    clearance = prism_clearance(qpos[:, 0:3], qpos[:, 3:7], object_vertices_body(model), table_top_z(model))
    floor = contact_flags(model, qpos, "object_floor_contact")["object_floor_contact"]
    metrics = arm_hand_metrics(time_s, qpos[:, 0:3], target, clearance, floor, opts.success_radius_m, opts.lift_m)
    return {**metrics.as_dict(), "target_pos_m": target.tolist()}
