"""What the grasp cost says about a lift that happened (docs/log/2026-12-18-grasp-and-lift.md, "Grasping
weights"): from a grasp run's plant log, the executed path's cost over the 0.5 s horizon
starting at each time, under the paper's weights (w_height 10, w_rot 1) and under
w_height 100, against leaving the prism at rest.

    python docs/log/probes/grasp_horizon_cost.py RUN_FOLDER [--every S]
"""

import argparse

import numpy as np

from primpc_drake.config.simulation import load_simulation_config
from primpc_drake.core.time_series import unique_times
from primpc_drake.diagrams.simulation import scene_model
from primpc_drake.tasks.grasp import GraspOptions, tilt_from_start
from primpc_drake.tasks.prism_geometry import object_vertices_body, prism_clearance, table_top_z
from primpc_drake.tasks.registry import get_task

HORIZON_S = 0.5
WEIGHTS = ((10.0, GraspOptions.w_rot), (100.0, GraspOptions.w_rot))  # the paper's, and the default


def main(run: str, every_s: float) -> None:
    config = load_simulation_config(f"{run}/config.yaml")
    if config.task != "grasp":
        raise SystemExit(f"{run}: a {config.task!r} run, not grasp")
    model = scene_model(get_task(config.task), config, config.twin)
    signals = np.load(f"{run}/signals.npz")
    t, x = unique_times(signals["true_state.time_s"], signals["true_state.data"])
    qpos = x[:, 1 : 1 + model.nq]  # the object's free joint first (qpos[0:7])
    clearance = prism_clearance(qpos[:, 0:3], qpos[:, 3:7], object_vertices_body(model), table_top_z(model))
    tilt = tilt_from_start(qpos[:, 3:7])
    gap = qpos[:, 2] - (qpos[0, 2] + GraspOptions.lift_target_m)
    steps = int(round(HORIZON_S / np.median(np.diff(t))))
    stride = max(1, int(round(every_s / np.median(np.diff(t)))))
    for w_height, w_rot in WEIGHTS:
        rest = w_height * GraspOptions.lift_target_m**2 * steps
        print(f"w_height {w_height:g}, w_rot {w_rot:g}: {HORIZON_S:g} s horizon cost of the path (at rest: {rest:.2f})")
        for k in range(0, len(t) - steps, stride):
            window = slice(k, k + steps)
            height = float(np.sum(w_height * gap[window] ** 2))
            turned = float(np.sum(w_rot * tilt[window] ** 2))
            total = height + turned
            print(
                f"  from {t[k]:4.2f} s (clearance {1e3 * clearance[k]:5.1f} mm, tilt {np.degrees(tilt[k]):5.1f} deg): "
                f"height {height:6.2f} + tilt {turned:6.2f} = {total:6.2f} ({total / rest:4.2f} x rest)"
            )


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run", help="a grasp run folder (primpc sim grasp / a campaign trial)")
    parser.add_argument("--every", type=float, default=0.13, help="seconds between horizon starts (default 0.13)")
    args = parser.parse_args()
    main(args.run, args.every)
