"""How well the planner's twin predicts the plant's rotation, from a ``primpc sim rotation`` run.

    python scripts/twin_replay_gap.py RUN_DIR [--window 0.5] [--every 0.25]

For windows starting every ``--every`` s (from 2 s on), sets the logged plant state into
the run's scene (its ``config.yaml``) built at 2 / 5 / 10 ms timesteps, replays the logged commands for ``--window``
s and compares the prism's turn with what the plant did (the 2 ms row reproduces the
plant itself; 10 ms is the default twin).
"""

from __future__ import annotations

import argparse
import math
import warnings

import mujoco
import numpy as np

from primpc_drake.diagrams.config import load_simulation_config
from primpc_drake.sim.run_folder import read_signals
from primpc_drake.tasks.registry import get_task
from primpc_drake.tasks.reorientation import unwrapped_heading


def turn_deg(quats: np.ndarray) -> float:
    """Unwrapped rotation (deg) about the body z axis from the first to the last quaternion."""
    return math.degrees(float(unwrapped_heading(quats)[-1]))


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run_dir")
    parser.add_argument("--window", type=float, default=0.5)
    parser.add_argument("--every", type=float, default=0.25)
    args = parser.parse_args(argv)
    warnings.filterwarnings("ignore", message="Attach conflict")
    config = load_simulation_config(f"{args.run_dir}/config.yaml")
    signals = read_signals(args.run_dir)
    times, states = signals["true_state"]
    command_times, commands = signals["command"]
    entry = get_task(config.task)
    models = {dt: entry.build_scene(config.scene, dt) for dt in (0.002, 0.005, 0.01)}
    nq = models[0.01].nq
    actual, predicted = [], {dt: [] for dt in models}
    for start in np.arange(2.0, times[-1] - args.window, args.every):
        i0, i1 = int(np.searchsorted(times, start)), int(np.searchsorted(times, start + args.window))
        actual.append(turn_deg(states[i0 : i1 + 1, 4:8]))
        for dt, model in models.items():
            data = mujoco.MjData(model)
            data.qpos[:], data.qvel[:], data.time = states[i0, 1 : 1 + nq], states[i0, 1 + nq :], times[i0]
            mujoco.mj_forward(model, data)
            quats = [data.qpos[3:7].copy()]
            for _ in range(round(args.window / dt)):
                data.ctrl[:] = commands[max(0, int(np.searchsorted(command_times, data.time, side="right")) - 1)]
                mujoco.mj_step(model, data)
                quats.append(data.qpos[3:7].copy())
            predicted[dt].append(turn_deg(np.array(quats)))
    actual = np.array(actual)
    print(f"{len(actual)} windows of {args.window} s; the plant turned {actual.mean():.1f} deg per window on average")
    for dt, values in predicted.items():
        error = np.abs(np.array(values) - actual)
        print(
            f"timestep {dt * 1e3:.0f} ms: median |error| {np.median(error):.1f} deg, 90th percentile "
            f"{np.percentile(error, 90):.1f}, correlation {np.corrcoef(values, actual)[0, 1]:.2f}"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
