"""What a MuJoCo model allows its actuators: the one place command limits are read."""

from __future__ import annotations

import mujoco
import numpy as np


def actuator_limits(model: mujoco.MjModel) -> tuple[np.ndarray, np.ndarray]:
    """(low, high) ctrl of every actuator, (-inf, inf) where it is not ctrl-limited."""
    low, high = model.actuator_ctrlrange.T.copy()
    limited = model.actuator_ctrllimited.astype(bool)
    return np.where(limited, low, -np.inf), np.where(limited, high, np.inf)


def actuator_ctrl_range(model: mujoco.MjModel) -> tuple[np.ndarray, np.ndarray]:
    """(low, high) ctrl ranges of all actuators; every actuator must be ctrl-limited, since
    an action space that samples commands must be able to clamp them."""
    low, high = actuator_limits(model)
    unlimited = [
        mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_ACTUATOR, i) or str(i)
        for i in range(model.nu)
        if not np.isfinite(low[i]) or not np.isfinite(high[i]) or not low[i] < high[i]
    ]
    if unlimited:
        raise ValueError(f"actuators {unlimited} have no ctrl range; commands could not be clamped")
    return low, high
