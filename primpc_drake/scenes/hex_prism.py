"""Geometry of the hexagonal prism the hand manipulates."""

from __future__ import annotations

import math

import mujoco
import numpy as np


def hex_prism_vertices(across_flats_m: float, length_m: float) -> np.ndarray:
    """Vertices (12, 3) in m of a hexagonal prism centred at the origin, axis along z.

    Across-flats size s gives circumradius s / sqrt(3); one pair of flats is normal to x,
    so a finger pushing along x meets a face rather than an edge.
    """
    check_positive("across_flats_m", across_flats_m)
    check_positive("length_m", length_m)
    radius = across_flats_m / math.sqrt(3.0)
    angles = np.deg2rad(30.0 + 60.0 * np.arange(6))
    ring = np.stack([radius * np.cos(angles), radius * np.sin(angles)], axis=1)
    top = np.hstack([ring, np.full((6, 1), length_m / 2)])
    bottom = np.hstack([ring, np.full((6, 1), -length_m / 2)])
    return np.vstack([top, bottom])


def check_positive(name: str, value: float) -> None:
    """Raise ValueError naming `name` unless it is a finite number > 0."""
    if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
        raise ValueError(f"{name} must be a finite number > 0, got {value!r}")


def add_prism_body(
    spec: mujoco.MjSpec, pos, quat, across_flats_m: float, length_m: float, mass_kg: float, friction: float
) -> mujoco.MjsBody:
    """Add body ``object`` on free joint ``object_free`` with the prism geom ``object``.

    The geom gets contact priority 1, so its own friction coefficient is the one MuJoCo
    uses against the fingertips (otherwise the max of the pair wins and a friction
    mismatch factor below 1 would do nothing).
    """
    body = spec.worldbody.add_body(name="object", pos=pos, quat=quat)
    body.add_freejoint(name="object_free")
    spec.add_mesh(name="hex_prism", uservert=hex_prism_vertices(across_flats_m, length_m).ravel().tolist())
    body.add_geom(
        name="object",
        type=mujoco.mjtGeom.mjGEOM_MESH,
        meshname="hex_prism",
        mass=mass_kg,
        friction=(friction, 0.005, 0.0001),
        condim=4,
        priority=1,
        rgba=(0.9, 0.5, 0.1, 1),
    )
    body.add_site(name="object_center")
    return body
