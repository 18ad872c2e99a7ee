"""How much the arm-hand plan's palm knots move from one update to the next, seen from
one logged state (docs/log/2026-12-18-arm-hand.md): a planner with the run's settings, reset at the
logged command, updated ``--updates`` times from the same measured state while its clock
advances one update period each time; per update, the sampling std of each knot's palm
position and how far each knot's mean moved (cm). A plan whose knots move further than
their std between updates is made rough by the warm start's shift, not by the sampler.

    python docs/log/probes/arm_plan_jitter.py RUN_FOLDER --time-s 2.0 [--updates 12] [--period-s 0.04]
        [--option KEY=VALUE ...]   # a task option replacing the run's (e.g. ee_knot_correlation=0.8)
"""

import argparse
import dataclasses
import pathlib

import numpy as np

from primpc_drake.config.simulation import load_simulation_config
from primpc_drake.core.typed_values import parse_key_values
from primpc_drake.planning.planner import SamplingPlanner, shift_plan
from primpc_drake.run.run_folder import load_run_twin, logged_twin_state


def plan_jitter(run: str, time_s: float, updates: int, period_s: float, options: dict | None = None) -> list[str]:
    config = load_simulation_config(pathlib.Path(run) / "config.yaml")
    config, _, twin, task, space, signals = load_run_twin(run, {**config.task_options, **(options or {})})
    if config.task != "arm-hand":
        raise SystemExit(f"{run}: a {config.task!r} run, not arm-hand")
    state, u = logged_twin_state(twin, signals, time_s)
    pos = slice(space.hand.dim, space.hand.dim + 3)
    planner_config = config.controller.planner.planner_config(config.seed)
    lines = ["update | palm-position std per knot (cm) | knot means moved by the shift | by the refit (cm)"]
    cm = lambda a, b: np.round(np.linalg.norm(a - b, axis=-1) * 100, 1).tolist()  # noqa: E731
    with SamplingPlanner(twin, task, space, dataclasses.replace(planner_config, seed=config.seed)) as planner:
        planner.reset(time_s, u)
        previous = None
        for k in range(updates):
            now = time_s + period_s * k
            warm = shift_plan(planner.plan, now, planner_config.horizon_s, planner_config.num_knots).knots[:, pos]
            planner.update(now, state)
            snapshot = planner.snapshot()
            mean, std = snapshot.mean[:, pos], snapshot.std[:, pos]
            spread = np.round(np.linalg.norm(std, axis=-1) / np.sqrt(3) * 100, 1).tolist()
            shift = "-" if previous is None else cm(warm, previous)
            lines.append(f"{k} | {spread} | {shift} | {cm(mean, warm)}")
            previous = mean.copy()
    return lines


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run", help="an arm-hand run folder with signals.npz")
    parser.add_argument("--time-s", type=float, required=True)
    parser.add_argument("--updates", type=int, default=12)
    parser.add_argument("--period-s", type=float, default=0.04, help="plan time between updates (default 0.04 s)")
    parser.add_argument("--option", action="append", default=[], metavar="KEY=VALUE", help="task option (repeatable)")
    args = parser.parse_args()
    print(
        "\n".join(
            plan_jitter(args.run, args.time_s, args.updates, args.period_s, parse_key_values(args.option, "--option"))
        )
    )
