"""Damped least-squares position IK of one site over a chosen set of hinge joints."""

from __future__ import annotations

import mujoco
import numpy as np


def site_position_ik(
    model: mujoco.MjModel,
    data: mujoco.MjData,
    site: str,
    target_m: np.ndarray,
    joint_ids: np.ndarray,
    iterations: int = 200,
    damping: float = 1e-4,
    tolerance_m: float = 1e-5,
) -> np.ndarray:
    """Joint values (len(joint_ids),) in rad bringing ``site`` to ``target_m``.

    Starts from ``data.qpos``; other joints stay where ``data`` has them. Joint limits
    clamp every step, so an unreachable target returns the closest limited posture;
    callers check the residual. ``data`` is left at the returned posture.
    """
    site_id = model.site(site).id
    joint_ids = np.asarray(joint_ids, dtype=int)
    qpos_idx = model.jnt_qposadr[joint_ids]
    dof_idx = model.jnt_dofadr[joint_ids]
    lo, hi = model.jnt_range[joint_ids].T
    jac = np.zeros((3, model.nv))
    q = data.qpos[qpos_idx].copy()
    for _ in range(iterations):
        data.qpos[qpos_idx] = q
        mujoco.mj_kinematics(model, data)
        mujoco.mj_comPos(model, data)
        error = np.asarray(target_m) - data.site_xpos[site_id]
        if np.linalg.norm(error) < tolerance_m:
            break
        mujoco.mj_jacSite(model, data, jac, None, site_id)
        j = jac[:, dof_idx]
        q = np.clip(q + j.T @ np.linalg.solve(j @ j.T + damping * np.eye(3), error), lo, hi)
    data.qpos[qpos_idx] = q
    mujoco.mj_kinematics(model, data)
    return q
