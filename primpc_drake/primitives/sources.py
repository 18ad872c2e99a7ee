"""Where example joint trajectories come from: files, policies in the MuJoCo scene, the gait."""

from __future__ import annotations

import pathlib
from collections.abc import Callable

import mujoco
import numpy as np

from primpc_drake.core.paths import read_text_file


def load_trajectory_file(path: str | pathlib.Path, num_joints: int) -> np.ndarray:
    """A (T, num_joints) trajectory in rad from ``.npy`` or ``.csv`` (one row per sample).

    CSV files may start with a header line naming the joints; it is skipped. Every
    problem (missing, not a NumPy file, truncated, not numbers, ragged rows, not UTF-8,
    wrong shape, NaN) is a ValueError naming the file.
    """
    path = pathlib.Path(path)
    if not path.is_file():
        raise ValueError(
            f"trajectory file {path} does not exist" if not path.exists() else f"trajectory file {path} is not a file"
        )
    if path.suffix == ".npy":
        with open(path, "rb") as f:
            magic = f.read(6)
        if magic != b"\x93NUMPY":  # numpy would blame "pickled data" for any foreign bytes
            raise ValueError(f"trajectory file {path} is not a .npy file (no NumPy header)")
        try:
            data = np.load(path, allow_pickle=False)
        except (OSError, ValueError, EOFError) as exc:
            raise ValueError(f"trajectory file {path} is not a readable .npy array ({exc})") from None
        if not (np.issubdtype(data.dtype, np.number) or data.dtype == np.bool_) or np.iscomplexobj(data):
            raise ValueError(
                f"trajectory file {path}: expected numbers (joint angles in rad), got an array of dtype {data.dtype}"
            )
    elif path.suffix == ".csv":
        text = read_text_file(path, "trajectory file")
        lines = [line for line in text.splitlines() if line.strip()]
        skip = 1 if lines and not _is_numeric_row(lines[0]) else 0
        if len(lines) <= skip:
            raise ValueError(f"trajectory file {path} holds no rows of joint angles")
        try:
            data = np.loadtxt(lines[skip:], delimiter=",", ndmin=2)
        except ValueError as exc:
            raise ValueError(f"trajectory file {path}: not a table of numbers ({exc})") from None
    else:
        raise ValueError(f"trajectory file {path}: expected .npy or .csv, got {path.suffix!r}")
    data = np.asarray(data, dtype=float)
    if data.ndim != 2 or data.shape[1] != num_joints or data.shape[0] < 1:
        raise ValueError(f"trajectory file {path}: expected shape (T, {num_joints}), got {data.shape}")
    if not np.all(np.isfinite(data)):
        raise ValueError(f"trajectory file {path} contains NaN or inf")
    return data


def _is_numeric_row(line: str) -> bool:
    try:
        [float(x) for x in line.strip().split(",") if x.strip()]
    except ValueError:
        return False
    return True


def policy_rollout(
    model: mujoco.MjModel,
    policy: Callable[[mujoco.MjData], np.ndarray],
    duration_s: float,
    control_period_s: float = 0.01,
    keyframe: str | None = "grasp",
) -> np.ndarray:
    """Joint targets (T, nu) a policy (MjData -> targets) commands in the scene.

    The policy is queried every ``control_period_s`` with the simulated state; its
    targets are clamped to the actuator ranges and held in between (zero-order hold), as
    a robot controller would see them.
    """
    if duration_s <= 0 or control_period_s <= 0:
        raise ValueError(f"duration_s and control_period_s must be > 0, got {duration_s}, {control_period_s}")
    data = mujoco.MjData(model)
    if keyframe is not None:
        mujoco.mj_resetDataKeyframe(model, data, model.key(keyframe).id)
    mujoco.mj_forward(model, data)
    substeps = max(1, round(control_period_s / model.opt.timestep))
    lo, hi = model.actuator_ctrlrange.T
    targets = []
    for _ in range(round(duration_s / control_period_s)):
        u = np.asarray(policy(data), dtype=float)
        if u.shape != (model.nu,) or not np.all(np.isfinite(u)):
            raise ValueError(f"policy must return {model.nu} finite joint targets, got {u!r}")
        data.ctrl[:] = np.clip(u, lo, hi)
        targets.append(data.ctrl.copy())
        for _ in range(substeps):
            mujoco.mj_step(model, data)
    return np.array(targets)
