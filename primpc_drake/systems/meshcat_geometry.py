"""MuJoCo geoms drawn in Drake's Meshcat, posed from ``qpos`` (the replay and the live view).

Drake's parser rejects the menagerie STL meshes, so the scene is drawn straight from the
compiled ``MjModel``: boxes, spheres, capsules, cylinders, ellipsoids and planes as
Meshcat shapes, and mesh geoms as triangle meshes from ``mesh_vert`` / ``mesh_face``
(the compiled, re-centred vertices, so the geom's own pose places them). Only the visual
groups 0-2 are drawn (menagerie puts collision geoms in group 3). Each body is one
Meshcat path ``<root>/body<i>`` whose pose comes from ``mj_kinematics``.
"""

from __future__ import annotations

import mujoco
import numpy as np

VISUAL_GROUPS = (0, 1, 2)


def rigid_transform(pos: np.ndarray, quat_wxyz: np.ndarray):
    """Drake ``RigidTransform`` of a MuJoCo position and (unnormalised) wxyz quaternion."""
    from pydrake.common.eigen_geometry import Quaternion
    from pydrake.math import RigidTransform

    q = np.asarray(quat_wxyz, dtype=float)
    return RigidTransform(Quaternion(q / np.linalg.norm(q)), np.asarray(pos, dtype=float))


def geom_rgba(model: mujoco.MjModel, geom: int, alpha: float | None = None):
    """The geom's material colour (else its own), with ``alpha`` if given."""
    from pydrake.geometry import Rgba

    mat = int(model.geom_matid[geom])
    rgba = [float(c) for c in (model.mat_rgba[mat] if mat >= 0 else model.geom_rgba[geom])]
    if alpha is not None:
        rgba[3] = float(alpha)
    return Rgba(*rgba)


def draw_geom(meshcat, path: str, model: mujoco.MjModel, geom: int, alpha: float | None = None) -> bool:
    """Set the geom's shape at ``path``; False for a type that is not drawn."""
    from pydrake.geometry import Box, Capsule, Cylinder, Ellipsoid, Sphere

    kind = int(model.geom_type[geom])
    size = model.geom_size[geom]
    rgba = geom_rgba(model, geom, alpha)
    g = mujoco.mjtGeom
    if kind == int(g.mjGEOM_BOX):
        meshcat.SetObject(path, Box(*(2 * size)), rgba)
    elif kind == int(g.mjGEOM_SPHERE):
        meshcat.SetObject(path, Sphere(size[0]), rgba)
    elif kind == int(g.mjGEOM_CAPSULE):
        meshcat.SetObject(path, Capsule(size[0], 2 * size[1]), rgba)
    elif kind == int(g.mjGEOM_CYLINDER):
        meshcat.SetObject(path, Cylinder(size[0], 2 * size[1]), rgba)
    elif kind == int(g.mjGEOM_ELLIPSOID):
        meshcat.SetObject(path, Ellipsoid(*size), rgba)
    elif kind == int(g.mjGEOM_PLANE):
        # An infinite plane (size 0) is drawn as a 2 m square.
        sx = size[0] if size[0] > 0 else 1.0
        sy = size[1] if size[1] > 0 else 1.0
        meshcat.SetObject(path, Box(2 * sx, 2 * sy, 1e-3), rgba)
    elif kind == int(g.mjGEOM_MESH):
        mesh = int(model.geom_dataid[geom])
        v0, nv = int(model.mesh_vertadr[mesh]), int(model.mesh_vertnum[mesh])
        f0, nf = int(model.mesh_faceadr[mesh]), int(model.mesh_facenum[mesh])
        vertices = np.asfortranarray(model.mesh_vert[v0 : v0 + nv].T, dtype=np.float64)
        faces = np.asfortranarray(model.mesh_face[f0 : f0 + nf].T, dtype=np.int32)
        meshcat.SetTriangleMesh(path, vertices, faces, rgba)
    else:
        return False
    return True


def draw_bodies(
    meshcat, root: str, model: mujoco.MjModel, bodies: set[int] | None = None, alpha: float | None = None
) -> list[int]:
    """Draw the visual geoms of ``bodies`` (all when None) under ``root``, each at its
    pose in its body; returns the sorted ids of the bodies that got a geom."""
    drawn = set()
    for geom in range(model.ngeom):
        if int(model.geom_group[geom]) not in VISUAL_GROUPS:
            continue
        body = int(model.geom_bodyid[geom])
        if bodies is not None and body not in bodies:
            continue
        path = f"{root}/body{body}/geom{geom}"
        if draw_geom(meshcat, path, model, geom, alpha):
            meshcat.SetTransform(path, rigid_transform(model.geom_pos[geom], model.geom_quat[geom]))
            drawn.add(body)
    return sorted(drawn)


def pose_bodies(meshcat, root: str, data: mujoco.MjData, bodies: list[int], time_in_recording: float | None = None):
    """Set each body's world pose (``data.xpos`` / ``xquat``, after ``mj_kinematics``)."""
    for body in bodies:
        transform = rigid_transform(data.xpos[body], data.xquat[body])
        if time_in_recording is None:
            meshcat.SetTransform(f"{root}/body{body}", transform)
        else:
            meshcat.SetTransform(f"{root}/body{body}", transform, time_in_recording=time_in_recording)
