"""How often the planner's rollouts break the task's constraint, seen from a logged run:
at each of the given times, the twin's state from the run's estimate, a cold planner
(the run's task, action space and planner settings, warm-started at the logged command)
updated a few times, and the share of its rollouts the constraint stopped
(``PlannerStats.num_violated``, divergences included). With the constraint off the same rollouts run on, so this is
what the ``drop_constraint`` switch acts on (docs/log/2026-12-18-rotation-robustness.md).

    python docs/log/probes/constraint_activity.py RUN_FOLDER [--times-s 1,2,3,4,5] [--updates 3]
"""

import argparse
import dataclasses

from primpc_drake.config.simulation import load_simulation_config
from primpc_drake.planning.planner import SamplingPlanner
from primpc_drake.run.run_folder import load_run_twin, logged_twin_state


def constraint_activity(run: str, times_s: list[float], updates: int) -> list[str]:
    options = dict(load_simulation_config(f"{run}/config.yaml").task_options)
    if "drop_constraint" in options:
        options["drop_constraint"] = True  # count what the constraint would stop
    if "palm_constraint" in options:
        options["palm_constraint"] = False  # No-constraint runs keep it: count the table rule alone
    config, _, twin, task, space, signals = load_run_twin(run, options)
    planner_config = config.controller.planner.planner_config(config.seed)
    lines = [f"t (s) | rollouts stopped by the constraint, of {planner_config.num_samples}, per update"]
    with SamplingPlanner(twin, task, space, dataclasses.replace(planner_config, seed=config.seed)) as planner:
        for t in times_s:
            state, u = logged_twin_state(twin, signals, t)
            planner.reset(t, u)
            counts = []
            for k in range(updates):
                planner.update(t + 0.01 * k, state)
                counts.append(planner.last_stats.num_violated)
            lines.append(f"{t:.2f} | {counts}")
    return lines


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run", help="a run folder with signals.npz (reorientation, grasp, rotation)")
    parser.add_argument("--times-s", default="1,2,3,4,5")
    parser.add_argument("--updates", type=int, default=3)
    args = parser.parse_args()
    print("\n".join(constraint_activity(args.run, [float(v) for v in args.times_s.split(",")], args.updates)))
