"""What a run did, from its logged signals: object trajectory, commands, planner timing.

All functions are pure functions of the signal arrays (and the plant model, to read
the object-table contact sensor offline with ``mj_forward`` on each logged ``qpos``),
so metrics can be recomputed from a run folder's ``signals.npz``.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import mujoco
import numpy as np

from primpc_drake.core.quaternions import quat_conj, quat_mul, twist_swing_z

if TYPE_CHECKING:
    from primpc_drake.scenes.cartesian_impedance import CartesianImpedance

# signal name -> (time_s (T,), data (T, n))
Signals = dict[str, tuple[np.ndarray, np.ndarray]]


def object_trajectory(model: mujoco.MjModel, qpos: np.ndarray, joint: str = "object_free") -> dict[str, np.ndarray]:
    """Per logged sample: object position (m), its error from the first sample (m), the
    unwrapped twist about the object's body z axis relative to the first sample (rad),
    the remaining tilt (rad), and the object-table contact count (0 if the model has no
    ``object_table_contact`` sensor)."""
    qpos = np.asarray(qpos, dtype=float)
    adr = int(model.joint(joint).qposadr[0])
    pos = qpos[:, adr : adr + 3]
    quat = qpos[:, adr + 3 : adr + 7]
    quat = quat / np.linalg.norm(quat, axis=1, keepdims=True)
    if qpos.shape[0] == 0:
        empty = np.zeros(0)
        return {"pos": pos, "pos_error": empty, "twist": empty, "tilt": empty, "table_contact": empty}
    twist_wrapped, swing = twist_swing_z(quat_mul(quat_conj(quat[0]), quat))
    contact = np.zeros(qpos.shape[0])
    try:
        sensor = model.sensor("object_table_contact")
    except KeyError:
        sensor = None
    if sensor is not None:
        data = mujoco.MjData(model)
        for i, q in enumerate(qpos):
            data.qpos[:] = q
            mujoco.mj_forward(model, data)
            contact[i] = data.sensordata[sensor.adr[0]]
    return {
        "pos": pos,
        "pos_error": np.linalg.norm(pos - pos[0], axis=1),
        "twist": np.unwrap(twist_wrapped),
        "tilt": np.linalg.norm(swing, axis=1),
        "table_contact": contact,
    }


# How far above its resting height an object that starts on the table must rise, out of
# contact, to count as having left it: fingers nudging or tipping a resting prism move it
# by millimetres and make its table contacts flicker, which is no lift and no drop.
LEFT_TABLE_M = 0.005


def drop_index(table_contact: np.ndarray, height_m: np.ndarray) -> int | None:
    """First sample at which the object is back on the table after having left it, or None.

    A drop is a table contact of an object that was off the table: one held at the first
    sample (no table contact there) is off it from the start, so its first contact is the
    drop; one resting on the table at the first sample (a grasp from the table) leaves it
    at the first sample out of contact and :data:`LEFT_TABLE_M` above its start height, so
    its start pose and the time before the lift are no drop."""
    contact = np.asarray(table_contact, dtype=float) > 0
    height = np.asarray(height_m, dtype=float)
    if contact.shape != height.shape or contact.ndim != 1:
        raise ValueError(f"table_contact and height_m must be (T,) alike, got {contact.shape} and {height.shape}")
    if contact.size == 0:
        return None
    if contact[0]:
        left = np.flatnonzero(~contact & (height - height[0] >= LEFT_TABLE_M))
        if left.size == 0:
            return None
        contact = contact.copy()
        contact[: left[0]] = False
    return int(np.argmax(contact)) if contact.any() else None


def plan_updates(plan_info: tuple[np.ndarray, np.ndarray]) -> dict[str, np.ndarray]:
    """One entry per published plan (index >= 1) seen in the ``plan_info`` log:
    index, state time, release time, compute wall time, best cost."""
    _, data = plan_info
    if data.size == 0:
        return {k: np.zeros(0) for k in ("index", "state_time_s", "release_time_s", "compute_wall_s", "best_cost")}
    index = data[:, 0]
    first = np.unique(index, return_index=True)[1]
    rows = data[np.sort(first)]
    rows = rows[rows[:, 0] >= 1]
    return {
        "index": rows[:, 0],
        "state_time_s": rows[:, 1],
        "release_time_s": rows[:, 2],
        "compute_wall_s": rows[:, 3],
        "best_cost": rows[:, 4],
    }


def _stat(values: np.ndarray, fn) -> float | None:
    values = np.asarray(values, dtype=float)
    values = values[np.isfinite(values)]
    return float(fn(values)) if values.size else None


def compute_metrics(
    signals: Signals,
    plant_model: mujoco.MjModel,
    ctrl_low: np.ndarray,
    ctrl_high: np.ndarray,
    object_joint: str = "object_free",
) -> dict:
    """The generic metrics of ``metrics.json`` (see the run folder's ``README.md``)."""
    out: dict = {}
    t_state, state = signals.get("true_state", (np.zeros(0), np.zeros((0, 1 + plant_model.nq + plant_model.nv))))
    nq = plant_model.nq
    qpos = state[:, 1 : 1 + nq]
    out["logged_samples"] = int(t_state.size)
    out["logged_until_s"] = float(t_state[-1]) if t_state.size else 0.0
    if t_state.size:
        obj = object_trajectory(plant_model, qpos, object_joint)
        drop = drop_index(obj["table_contact"], obj["pos"][:, 2])
        out["object"] = {
            "final_position_error_m": float(obj["pos_error"][-1]),
            "max_position_error_m": float(obj["pos_error"].max()),
            "final_twist_deg": float(np.degrees(obj["twist"][-1])),
            "max_abs_twist_deg": float(np.degrees(np.abs(obj["twist"]).max())),
            "final_tilt_deg": float(np.degrees(obj["tilt"][-1])),
            "max_tilt_deg": float(np.degrees(obj["tilt"].max())),
            "started_on_table": bool(obj["table_contact"][0] > 0),
            "dropped": drop is not None,
            "drop_time_s": float(t_state[drop]) if drop is not None else None,
        }

    t_cmd, cmd = signals.get("command", (np.zeros(0), np.zeros((0, len(ctrl_low)))))
    if t_cmd.size:
        finite = np.isfinite(cmd)
        low, high = np.asarray(ctrl_low), np.asarray(ctrl_high)
        margin = np.minimum(cmd - low, high - cmd)
        out["commands"] = {
            "samples": int(t_cmd.size),
            "all_finite": bool(finite.all()),
            "within_limits": bool(finite.all() and np.all(margin >= -1e-12)),
            "min_margin_to_limit_rad": float(np.nanmin(margin)),
            "max_step_change_rad": float(np.abs(np.diff(cmd, axis=0)).max()) if t_cmd.size > 1 else 0.0,
        }
    t_status, status = signals.get("source_status", (np.zeros(0), np.zeros((0, 3))))
    if t_status.size:
        out["source"] = {
            "holding_fraction": float(status[:, 0].mean()),
            "first_holding_time_s": float(t_status[np.argmax(status[:, 0] > 0.5)])
            if (status[:, 0] > 0.5).any()
            else None,
        }
    t_est, est = signals.get("estimate", (np.zeros(0), np.zeros((0, 1))))
    if t_est.size:
        out["estimator"] = {"valid_fraction": float(est[:, 0].mean())}
    if "plan_info" in signals:
        updates = plan_updates(signals["plan_info"])
        release = updates["release_time_s"]
        out["planner"] = {
            "plan_updates": int(updates["index"].size),
            "mean_compute_wall_s": _stat(updates["compute_wall_s"], np.mean),
            "max_compute_wall_s": _stat(updates["compute_wall_s"], np.max),
            "mean_release_interval_s": float(np.diff(release).mean()) if release.size > 1 else None,
            "mean_state_to_release_s": _stat(release - updates["state_time_s"], np.mean),
        }
    return out


def object_summary(obj: dict) -> str:
    """The generic metrics' ``object`` block in words: drift, twist and whether it dropped."""
    if not obj:
        return "no object samples logged"
    drop = obj.get("drop_time_s")
    dropped = f"dropped at {drop:.2f} s" if obj.get("dropped") and drop is not None else "no drop"
    return (
        f"object drift {1e3 * (obj.get('final_position_error_m') or 0.0):.1f} mm, "
        f"twist {obj.get('final_twist_deg') or 0.0:.1f} deg, {dropped}"
    )


def run_summary(metrics: dict, task_summary=None) -> str:
    """One line on how a run went: its status, time, planner updates, and what it achieved
    -- in the task's own terms (``task_summary``: ``TaskEntry.summary`` of the
    ``task_metrics``) where the task has them, else the object's drift and drop."""
    planner = metrics.get("planner") or {}
    head = (
        f"{metrics.get('status', '?')}: simulated {metrics.get('simulated_s') or 0.0:.3f} s in "
        f"{metrics.get('wall_s') or 0.0:.2f} s (real-time factor {metrics.get('real_time_factor') or 0:.3f}); "
        f"{planner.get('plan_updates', 0)} plan updates"
    )
    task = metrics.get("task_metrics")
    if task_summary is not None and isinstance(task, dict):
        try:
            return f"{head}; {task_summary(task)}"
        except (KeyError, TypeError, ValueError) as exc:  # a damaged record still gets its generic line
            return f"{head}; {object_summary(metrics.get('object') or {})} (task summary failed: {exc})"
    if task_summary is not None and "metrics" in (metrics.get("artifact_errors") or {}):
        return f"{head}; {object_summary(metrics.get('object') or {})} (task metrics failed: see metrics.json)"
    return f"{head}; {object_summary(metrics.get('object') or {})}"


def arm_speed_metrics(
    plant_model: mujoco.MjModel, time_s: np.ndarray, state: np.ndarray, arm: CartesianImpedance
) -> dict:
    """The joint speeds of the plant's impedance-controlled arm (``arm``: its
    ``scenes.cartesian_impedance.CartesianImpedance``) against the law's joint speed
    limits, from the logged true state (``[time, qpos, qvel]`` rows). A real Franka
    stops (a reflex) the moment a joint passes its limit, so ``speed_limit_exceeded_s``
    is where its run would have ended."""
    speed = np.abs(state[:, 1 + plant_model.nq :][:, arm.dofs])
    fraction = speed / np.asarray(arm.config.joint_velocity_limits_rad_s, dtype=float)
    over = fraction.max(axis=1) > 1.0
    first = int(np.argmax(over))
    joint = plant_model.joint(int(plant_model.dof_jntid[arm.dofs[int(np.argmax(fraction[first]))]])).name
    return {
        "max_joint_speed_fraction_of_limit": float(fraction.max()),
        "speed_limit_exceeded_s": float(time_s[first]) if over.any() else None,
        "speed_limit_joint": joint if over.any() else None,
        "samples_over_speed_limit": int(over.sum()),
    }


def json_safe(value):
    """Replace non-finite floats by None and numpy scalars by Python ones, recursively."""
    if isinstance(value, dict):
        return {str(k): json_safe(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [json_safe(v) for v in value]
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value
