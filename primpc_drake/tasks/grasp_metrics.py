"""Grasp metrics from a run's log (pure functions of time and the object's pose).

Success (paper Sec. III-C): the object is lifted at least 5 cm from the table. We
measure *clearance*, the height of the prism's lowest vertex above the table top, so a
prism tipped onto its side or held tilted is judged by how far it really is off the
table rather than by its centre. ``min_hold_s`` (default 0, the paper's criterion)
can additionally require the clearance to last, to tell a lift from a flick.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping

import mujoco
import numpy as np

from primpc_drake.tasks.orientation import quat_conj, quat_mul, quat_to_rotvec


def rotate(quat: np.ndarray, vectors: np.ndarray) -> np.ndarray:
    """Rotate ``vectors`` (..., 3) by unit quaternions ``quat`` (..., 4, wxyz), broadcasting."""
    q = np.asarray(quat, dtype=float)
    w, u = q[..., :1], q[..., 1:]
    v = np.asarray(vectors, dtype=float)
    t = 2.0 * np.cross(u, v)
    return v + w * t + np.cross(u, t)


def prism_clearance(pos: np.ndarray, quat: np.ndarray, vertices_body: np.ndarray, table_top_z_m: float) -> np.ndarray:
    """(T,) height (m) of the lowest vertex above the table, for poses (T, 3), (T, 4)."""
    pos = np.asarray(pos, dtype=float)
    quat = np.asarray(quat, dtype=float)
    quat = quat / np.linalg.norm(quat, axis=-1, keepdims=True)
    world = pos[:, None, :] + rotate(quat[:, None, :], np.asarray(vertices_body, dtype=float)[None])
    return world[..., 2].min(axis=-1) - table_top_z_m


def object_vertices_body(model: mujoco.MjModel, geom: str = "object") -> np.ndarray:
    """(V, 3) vertices of a mesh geom in its body's frame (MuJoCo re-centres mesh data)."""
    g = model.geom(geom)
    mesh = int(model.geom_dataid[g.id])
    if mesh < 0:
        raise ValueError(f"geom {geom!r} is not a mesh")
    start, count = int(model.mesh_vertadr[mesh]), int(model.mesh_vertnum[mesh])
    vertices = model.mesh_vert[start:start + count].astype(float)
    return np.asarray(g.pos, dtype=float) + rotate(np.asarray(g.quat, dtype=float), vertices)


def table_top_z(model: mujoco.MjModel, geom: str = "table") -> float:
    """Height (m) of the top face of the (axis-aligned box) table geom."""
    return float(model.geom(geom).pos[2] + model.geom(geom).size[2])


@dataclasses.dataclass(frozen=True)
class GraspMetrics:
    success: bool
    lift_time_s: float | None  # first time the success condition held (its start)
    max_clearance_m: float
    final_clearance_m: float
    longest_lift_s: float  # longest stretch with clearance >= success_lift_m
    max_tilt_deg: float  # largest orientation error from the start
    final_tilt_deg: float

    def as_dict(self) -> dict:
        return dataclasses.asdict(self)


def grasp_metrics(time_s: np.ndarray, clearance_m: np.ndarray, tilt_rad: np.ndarray | None = None,
                  success_lift_m: float = 0.05, min_hold_s: float = 0.0) -> GraspMetrics:
    """Metrics of one trial from samples of time (s), clearance (m) and tilt (rad).

    A lift *stretch* runs from a sample with clearance >= ``success_lift_m`` to the
    last consecutive such sample; its duration is last - first sample time. Success: a
    stretch of at least ``min_hold_s``.
    """
    t = np.asarray(time_s, dtype=float)
    c = np.asarray(clearance_m, dtype=float)
    tilt = np.zeros_like(t) if tilt_rad is None else np.asarray(tilt_rad, dtype=float)
    if not (t.ndim == c.ndim == tilt.ndim == 1 and t.size == c.size == tilt.size):
        raise ValueError(f"time_s, clearance_m, tilt_rad must be 1-D of one length, got {t.shape}, {c.shape}, {tilt.shape}")
    if t.size == 0:
        raise ValueError("time_s: empty log")
    if not (np.all(np.isfinite(t)) and np.all(np.isfinite(c)) and np.all(np.isfinite(tilt))):
        raise ValueError("time_s / clearance_m / tilt_rad contain NaN or inf")
    if np.any(np.diff(t) <= 0):
        raise ValueError("time_s must be strictly increasing")
    if not (math.isfinite(success_lift_m) and success_lift_m > 0 and math.isfinite(min_hold_s) and min_hold_s >= 0):
        raise ValueError(f"need success_lift_m > 0 and min_hold_s >= 0, got {success_lift_m!r}, {min_hold_s!r}")
    lifted = c >= success_lift_m
    edges = np.diff(np.concatenate(([0], lifted.astype(int), [0])))
    starts, stops = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1) - 1
    durations = t[stops] - t[starts]
    qualifying = np.flatnonzero(durations >= min_hold_s - 1e-12)
    return GraspMetrics(
        success=bool(qualifying.size),
        lift_time_s=float(t[starts[qualifying[0]]]) if qualifying.size else None,
        max_clearance_m=float(c.max()),
        final_clearance_m=float(c[-1]),
        longest_lift_s=float(durations.max()) if durations.size else 0.0,
        max_tilt_deg=float(np.degrees(tilt.max())),
        final_tilt_deg=float(np.degrees(tilt[-1])),
    )


def tilt_from_start(quat: np.ndarray) -> np.ndarray:
    """(T,) rotation angle (rad) of each orientation relative to the first one."""
    quat = np.asarray(quat, dtype=float)
    quat = quat / np.linalg.norm(quat, axis=-1, keepdims=True)
    return np.linalg.norm(quat_to_rotvec(quat_mul(quat_conj(quat[0]), quat)), axis=-1)


def unique_times(time_s: np.ndarray, *arrays: np.ndarray) -> tuple[np.ndarray, ...]:
    """Drop repeated sample times (a logger may write two rows at one instant), keeping the first."""
    time_s = np.asarray(time_s, dtype=float)
    keep = np.concatenate([[True], np.diff(time_s) > 0]) if time_s.size else np.zeros(0, dtype=bool)
    return (time_s[keep], *(np.asarray(a)[keep] for a in arrays))


def grasp_run_metrics(time_s: np.ndarray, qpos: np.ndarray, model: mujoco.MjModel,
                      options: Mapping[str, object]) -> dict:
    """Registry adapter: grasp metrics of a run from the plant's logged qpos (object at qpos[0:7])."""
    from primpc_drake.tasks.registry import options_into
    from primpc_drake.tasks.grasp import GraspOptions

    opts = options_into(GraspOptions, options, "task 'grasp'")
    time_s, qpos = unique_times(time_s, qpos)
    clearance = prism_clearance(qpos[:, 0:3], qpos[:, 3:7], object_vertices_body(model), table_top_z(model))
    metrics = grasp_metrics(time_s, clearance, tilt_from_start(qpos[:, 3:7]), opts.success_lift_m).as_dict()
    metrics["height_gain_m"] = float(qpos[-1, 2] - qpos[0, 2])
    return metrics
