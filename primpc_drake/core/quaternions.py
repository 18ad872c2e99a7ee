"""Unit quaternions in MuJoCo's (w, x, y, z) order, vectorised over leading axes: products,
the rotation-vector maps, the twist about body z, vector rotation, matrices.

Rotation vectors ("axis-angle") are ``angle * unit_axis`` with the angle in rad. Every
layer uses these (costs, action spaces, the trajectory source, the pose sources), so
they import nothing but numpy.
"""

from __future__ import annotations

import numpy as np


def quat_mul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton product ``a * b`` (apply b, then a), (..., 4)."""
    aw, ax, ay, az = np.moveaxis(np.asarray(a, dtype=np.float64), -1, 0)
    bw, bx, by, bz = np.moveaxis(np.asarray(b, dtype=np.float64), -1, 0)
    return np.stack(
        (
            aw * bw - ax * bx - ay * by - az * bz,
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
        ),
        axis=-1,
    )


def quat_conj(q: np.ndarray) -> np.ndarray:
    """Conjugate (the inverse of a unit quaternion), (..., 4)."""
    return np.asarray(q, dtype=np.float64) * np.array([1.0, -1.0, -1.0, -1.0])


def quat_from_rotvec(rotvec: np.ndarray) -> np.ndarray:
    """Exponential map: rotation vector (..., 3) in rad -> unit quaternion (..., 4), w >= 0
    for angles <= pi."""
    r = np.asarray(rotvec, dtype=np.float64)
    angle = np.linalg.norm(r, axis=-1, keepdims=True)
    half = 0.5 * angle
    # sin(angle/2)/angle -> 1/2 - angle^2/48 as angle -> 0; the series avoids 0/0.
    small = angle < 1e-8
    scale = np.where(small, 0.5 - angle**2 / 48.0, np.sin(half) / np.where(small, 1.0, angle))
    return np.concatenate((np.cos(half), scale * r), axis=-1)


def rotvec_from_quat(quat: np.ndarray) -> np.ndarray:
    """Logarithmic map: quaternion (..., 4) -> rotation vector (..., 3), angle in [0, pi].

    q and -q give the same rotation vector (the sign is canonicalised to w >= 0).
    """
    q = np.asarray(quat, dtype=np.float64)
    q = q / np.linalg.norm(q, axis=-1, keepdims=True)
    q = np.where(q[..., :1] < 0.0, -q, q)
    w, v = q[..., :1], q[..., 1:]
    s = np.linalg.norm(v, axis=-1, keepdims=True)
    # angle/s = 2 atan2(s, w)/s -> 2/w as s -> 0 (w -> 1).
    small = s < 1e-8
    scale = np.where(small, 2.0 / np.maximum(w, 1e-300), 2.0 * np.arctan2(s, w) / np.where(small, 1.0, s))
    return scale * v


def quat_to_rotvec(q: np.ndarray) -> np.ndarray:
    """Rotation vector (rad * axis) of each quaternion, taking the short way round."""
    q = np.where(q[..., :1] < 0.0, -q, q)
    v = q[..., 1:]
    norm = np.linalg.norm(v, axis=-1, keepdims=True)
    angle = 2.0 * np.arctan2(norm, q[..., :1])
    # angle / norm -> 2 as norm -> 0 (small-angle limit), avoiding 0/0.
    scale = np.where(norm > 1e-12, angle / np.maximum(norm, 1e-12), 2.0)
    return v * scale


def twist_swing_z(q_rel: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Split a body-frame relative rotation into twist about body z and the rest.

    Returns the twist angle in (-pi, pi] (rad) and the swing's rotation vector (..., 2):
    the x, y components of the rotation left after removing the twist
    (q_rel = swing * twist). The swing has no z component by construction.
    """
    w, z = q_rel[..., 0], q_rel[..., 3]
    twist_angle = 2.0 * np.arctan2(z, w)
    twist_angle = (twist_angle + np.pi) % (2.0 * np.pi) - np.pi
    half = 0.5 * twist_angle
    twist = np.stack([np.cos(half), np.zeros_like(half), np.zeros_like(half), np.sin(half)], axis=-1)
    swing = quat_mul(q_rel, quat_conj(twist))
    return twist_angle, quat_to_rotvec(swing)[..., :2]


def rotate(quat: np.ndarray, vectors: np.ndarray) -> np.ndarray:
    """Rotate ``vectors`` (..., 3) by unit quaternions ``quat`` (..., 4, wxyz), broadcasting."""
    q = np.asarray(quat, dtype=float)
    w, u = q[..., :1], q[..., 1:]
    v = np.asarray(vectors, dtype=float)
    t = 2.0 * np.cross(u, v)
    return v + w * t + np.cross(u, t)


def normalize_quat(quat_wxyz: np.ndarray) -> np.ndarray:
    """Unit quaternion with w >= 0 (one representative of +-q); raises on zero or non-finite."""
    q = np.asarray(quat_wxyz, dtype=float).reshape(4)
    norm = float(np.linalg.norm(q))
    if not np.isfinite(norm) or norm < 1e-9:
        raise ValueError(f"not a usable quaternion: {quat_wxyz!r}")
    q = q / norm
    return -q if q[0] < 0 else q


def quat_to_matrix(quat_wxyz: np.ndarray) -> np.ndarray:
    w, x, y, z = normalize_quat(quat_wxyz)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


def heading_rad(q0: np.ndarray, quat: np.ndarray) -> np.ndarray:
    """Wrapped heading (rad): twist of ``quat`` (..., 4) about body z relative to ``q0``."""
    return twist_swing_z(quat_mul(quat_conj(np.asarray(q0, dtype=float)), np.asarray(quat, dtype=float)))[0]


def unwrapped_heading(quat: np.ndarray) -> np.ndarray:
    """(T,) heading (rad) about body z relative to the first orientation, unwrapped."""
    quat = np.asarray(quat, dtype=float)
    quat = quat / np.linalg.norm(quat, axis=-1, keepdims=True)
    return np.unwrap(heading_rad(quat[0], quat))
