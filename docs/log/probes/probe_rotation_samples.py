"""What the rotation planner's samples do, from a logged state of a ``primpc sim rotation`` run.

    python docs/log/probes/probe_rotation_samples.py RUN_DIR TIME_S [--seconds 1.5] [--option key=value ...]

Restarts the planner of the run's own ``config.yaml`` (scene, plant and twin, task
options with ``--option`` on top, planner settings on one thread, seed) from the plant
state logged at ``TIME_S`` and runs a short closed loop without Drake: the plant stepped
with the plan, one update per ``mpc.update_period_s`` applied ``mpc.latency_s`` later,
as in ``primpc sim``. Every update it
records which sample group's rollouts stay feasible (explore / refine floors), which
group the elites come from, and the turn (deg over the horizon) of the executed mean,
of the best-cost rollout and of the most-turning feasible rollout; every 8th update it
prints the best three and the five most-turning rollouts with their cost terms, the
object's distance from its start (mm) and tilt (deg) at the end of the horizon.
"""

from __future__ import annotations

import argparse
import dataclasses
import warnings

import mujoco
import numpy as np

from primpc_drake.config.simulation import load_simulation_config
from primpc_drake.core.typed_values import parse_key_values as _parse_options
from primpc_drake.diagrams.simulation import scene_model
from primpc_drake.planning.optimizers.base import sample_groups
from primpc_drake.planning.planner import SamplingPlanner
from primpc_drake.run.run_folder import read_signals
from primpc_drake.tasks.registry import get_task


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run_dir")
    parser.add_argument("time_s", type=float)
    parser.add_argument("--seconds", type=float, default=1.5)
    parser.add_argument("--option", action="append", default=[], help="rotation task option key=value")
    args = parser.parse_args(argv)
    warnings.filterwarnings("ignore", message="Attach conflict")
    config = load_simulation_config(f"{args.run_dir}/config.yaml")
    if config.task != "rotation":
        raise ValueError(f"{args.run_dir} is a {config.task!r} run; the probe reads the rotation task's terms")
    signals = read_signals(args.run_dir)
    times, states = signals["true_state"]
    command_times, commands = signals["command"]
    i0 = int(np.searchsorted(times, args.time_s))
    command0 = commands[int(np.searchsorted(command_times, args.time_s))]
    entry = get_task(config.task)
    plant, twin = scene_model(entry, config, config.plant), scene_model(entry, config, config.twin)
    task, space = entry.make(twin, {**dict(config.task_options), **_parse_options(args.option)})
    for x in states[: i0 + 1]:
        task.observe_quat(x[4:8])  # the unwrapped angle, as the run's estimator had it
    planner_config = dataclasses.replace(config.controller.planner, nthread=1).planner_config(config.seed)
    explore_rows, refine_rows = sample_groups(planner_config.num_samples, planner_config.optimizer.explore_fraction)
    planner = SamplingPlanner(twin, task, space, planner_config)
    latency_s, period_s = config.controller.mpc.latency_s, config.controller.mpc.update_period_s
    plant_data, twin_data = mujoco.MjData(plant), mujoco.MjData(twin)
    nq = plant.nq
    plant_data.qpos[:], plant_data.qvel[:] = states[i0, 1 : 1 + nq], states[i0, 1 + nq :]
    mujoco.mj_forward(plant, plant_data)
    planner.reset(0.0, command0)
    pending, active, next_update, rows = [], None, 0.0, []
    state = np.empty(mujoco.mj_stateSize(twin, mujoco.mjtState.mjSTATE_FULLPHYSICS))
    print("  t (s)  group   row    turn    cost    w_pos   w_par  w_perp  drift  tilt")
    while plant_data.time < args.seconds:
        if plant_data.time >= next_update - 1e-9:
            twin_data.qpos[:], twin_data.qvel[:], twin_data.time = plant_data.qpos, plant_data.qvel, plant_data.time
            mujoco.mj_getState(twin, twin_data, state, mujoco.mjtState.mjSTATE_FULLPHYSICS)
            pending.append((plant_data.time + latency_s, planner.update(plant_data.time, state)))
            rows.append(_inspect(task, planner, explore_rows, refine_rows, plant_data.time, len(rows) % 8 == 7))
            next_update += period_s
        while pending and pending[0][0] <= plant_data.time:
            active = pending.pop(0)[1]
        plant_data.ctrl[:] = command0 if active is None else active.command(plant_data.time)
        mujoco.mj_step(plant, plant_data)
        if plant_data.sensor("object_table_contact").data[0] > 0:
            print(f"dropped at {plant_data.time:.2f} s")
            break
    table = np.array(rows)
    print(
        "means over updates: feasible explore / refine rollouts, elites from explore, turn of the mean / "
        "best-cost / most-turning feasible rollout (deg):",
        np.round(np.nanmean(table, axis=0), 2).tolist(),
    )
    return 0


def _inspect(task, planner, explore_rows, refine_rows, now_s, show):
    result, controls = planner.last_result, planner.last_controls
    feasible = ~result.violated
    cost = np.where(feasible, task.running_cost(result.state, result.sensordata, controls), np.inf)
    order = np.argsort(cost, kind="stable")[: planner.config.optimizer.num_elites]
    pos, psi, e_perp = task.object_track(result.sensordata)
    turn = np.degrees(psi[:, -1] - task.psi_measured)
    turn[~feasible] = np.nan
    if show:
        terms = [term.sum(axis=-1) for term in task.cost_terms(result.sensordata)]
        drift = np.linalg.norm(pos[:, -1] - task.p0, axis=-1) * 1e3
        tilt = np.degrees(np.linalg.norm(e_perp[:, -1], axis=-1))
        turning = np.argsort(np.where(feasible, -turn, np.inf))[:5]
        for group, picks in (("best", order[:3]), ("turning", turning)):
            for i in picks:
                print(
                    f"  {now_s:5.2f}  {group:7s} {i:3d} {turn[i]:7.1f} {cost[i]:7.0f} {terms[0][i]:7.0f} "
                    f"{terms[1][i]:7.0f} {terms[2][i]:7.0f} {drift[i]:5.1f} {tilt[i]:5.1f}"
                )
    from_explore = np.mean((order >= explore_rows.start) & (order < explore_rows.stop))
    return [
        feasible[explore_rows].mean(),
        feasible[refine_rows].mean(),
        from_explore,
        turn[0],
        turn[order[0]],
        np.nanmax(turn) if feasible.any() else np.nan,
    ]


if __name__ == "__main__":
    raise SystemExit(main())
