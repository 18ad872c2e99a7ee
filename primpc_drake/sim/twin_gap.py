"""How well a twin predicts the plant: logged closed-loop windows replayed through it.

For windows of ``window_s`` starting every ``every_s`` seconds of a run folder, the
plant's logged state at the window start is set into the twin, the commands the plant
received are replayed (the one in effect at each twin step), and the twin's object
motion is compared with the plant's: the error in the turn about the object's own axis
over the window (deg) and in its position at the window's end (m). This is the one
measure a cheaper twin must keep (a twin whose settings change what it predicts changes
what the planner finds); ``primpc bench twin RUN...`` prints it.
"""

from __future__ import annotations

import dataclasses
import math
import pathlib

import mujoco
import numpy as np

from primpc_drake.diagrams.config import TwinConfig, load_simulation_config
from primpc_drake.diagrams.simulation import scene_model
from primpc_drake.sim.run_folder import read_signals
from primpc_drake.systems.mujoco_plant import free_joint_addresses
from primpc_drake.tasks.registry import get_task
from primpc_drake.tasks.reorientation import unwrapped_heading


@dataclasses.dataclass(frozen=True)
class TwinGap:
    """Per window: |predicted - actual| object turn (deg) and end position (m)."""

    window_s: float
    twist_error_deg: np.ndarray
    position_error_m: np.ndarray
    actual_twist_deg: np.ndarray

    @property
    def windows(self) -> int:
        return int(self.twist_error_deg.size)

    def summary(self) -> dict[str, float]:
        """Median and 90th percentile of both errors (NaN without a window)."""

        def stat(values: np.ndarray, q: float) -> float:
            return float(np.percentile(values, q)) if values.size else math.nan

        return {
            "windows": self.windows,
            "twist_error_deg_median": stat(self.twist_error_deg, 50),
            "twist_error_deg_p90": stat(self.twist_error_deg, 90),
            "position_error_m_median": stat(self.position_error_m, 50),
            "position_error_m_p90": stat(self.position_error_m, 90),
        }


def twin_replay_gap(
    run_dir: str | pathlib.Path,
    twin: TwinConfig | None = None,
    *,
    window_s: float = 0.5,
    every_s: float = 0.25,
    start_s: float = 0.0,
) -> TwinGap:
    """The gap (module docstring) of the twin ``twin`` (default: the run's own) on the run
    folder ``run_dir``, built from the run's ``config.yaml`` as the simulation builds it."""
    run_dir = pathlib.Path(run_dir)
    if not (window_s > 0 and every_s > 0 and start_s >= 0):
        raise ValueError(f"window_s and every_s must be > 0 and start_s >= 0, got {window_s}, {every_s}, {start_s}")
    config = load_simulation_config(run_dir / "config.yaml")
    twin = config.twin if twin is None else twin
    entry = get_task(config.task)
    model = scene_model(entry, config, twin)
    _, space = entry.make(model, config.task_options)
    signals = read_signals(run_dir)
    times, states = signals["true_state"]
    command_times, commands = signals["command"]
    qadr, _ = free_joint_addresses(model, config.controller.estimator.object_joint)
    nq, nv = model.nq, model.nv
    if states.shape[1] != 1 + nq + nv or commands.shape[1] != space.ncontrol:
        raise ValueError(f"run folder {run_dir} was logged with another scene than its config.yaml builds")
    data = mujoco.MjData(model)
    mujoco_time = states[:, 0]  # a logged state's own time (MuJoCo runs up to a step ahead of Drake)
    twist, position, actual = [], [], []
    for start in np.arange(start_s, times[-1] - window_s + 1e-9, every_s):
        i0 = int(np.searchsorted(times, start))
        i1 = int(np.searchsorted(mujoco_time, mujoco_time[i0] + window_s - 1e-9))
        if i1 >= times.size:
            break
        steps = round((mujoco_time[i1] - mujoco_time[i0]) / model.opt.timestep)
        mujoco.mj_resetData(model, data)
        data.qpos[:], data.qvel[:], data.time = states[i0, 1 : 1 + nq], states[i0, 1 + nq :], mujoco_time[i0]
        quats = [data.qpos[qadr + 3 : qadr + 7].copy()]
        for _ in range(steps):
            # The plant applies, to a step starting at s, the command held since the last latch:
            # the log row after s (a row shows the value just before its time's updates).
            k = min(int(np.searchsorted(command_times, data.time + 1e-9, side="right")), len(command_times) - 1)
            mujoco.mj_setState(model, data, commands[k], space.control_spec)
            mujoco.mj_step(model, data)
            quats.append(data.qpos[qadr + 3 : qadr + 7].copy())  # every step: turns unwrap right
        turn_plant = math.degrees(float(unwrapped_heading(states[i0 : i1 + 1, 1 + qadr + 3 : 1 + qadr + 7])[-1]))
        turn_twin = math.degrees(float(unwrapped_heading(np.array(quats))[-1]))
        twist.append(abs(turn_twin - turn_plant))
        position.append(float(np.linalg.norm(data.qpos[qadr : qadr + 3] - states[i1, 1 + qadr : 1 + qadr + 3])))
        actual.append(turn_plant)
    return TwinGap(window_s, np.array(twist), np.array(position), np.array(actual))
