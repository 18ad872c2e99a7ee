"""Where the prism is relative to the table: its mesh vertices, the table top, the clearance
of its lowest vertex (what "lifted" and "dropped" mean for a prism that may be tilted)."""

from __future__ import annotations

import mujoco
import numpy as np

from primpc_drake.core.quaternions import rotate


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
    vertices = model.mesh_vert[start : start + count].astype(float)
    return np.asarray(g.pos, dtype=float) + rotate(np.asarray(g.quat, dtype=float), vertices)


def table_top_z(model: mujoco.MjModel, geom: str = "table") -> float:
    """Height (m) of the top face of the (axis-aligned box) table geom."""
    return float(model.geom(geom).pos[2] + model.geom(geom).size[2])
