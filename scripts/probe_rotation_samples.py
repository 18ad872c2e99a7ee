"""What the rotation planner's samples do, from a logged state of a ``primpc sim rotation`` run.

    python scripts/probe_rotation_samples.py RUN_DIR TIME_S [--seconds 1.5] [--option key=value ...]

Restarts the planner (defaults, N = 350, the run's seed) from the plant state logged at
``TIME_S`` and runs a short closed loop without Drake: the 2 ms plant stepped with the
plan, one update per 38 ms applied 38 ms later, as in ``primpc sim``. Every update it
records which sample group's rollouts stay feasible (explore / refine floors), which
group the elites come from, and the turn (deg over the horizon) of the executed mean,
of the best-cost rollout and of the most-turning feasible rollout; every 8th update it
prints the best three and the five most-turning rollouts with their cost terms, the
object's distance from its start (mm) and tilt (deg) at the end of the horizon.
"""

from __future__ import annotations

import argparse
import warnings

import mujoco
import numpy as np

from primpc_drake.models.grasp import hand_scene_with_grasp
from primpc_drake.models.hand_scene import HandSceneConfig
from primpc_drake.planning.cem import CemConfig, sample_groups
from primpc_drake.planning.planner import PlannerConfig, SamplingPlanner
from primpc_drake.sim.cli_commands import _parse_options
from primpc_drake.tasks.registry import options_into
from primpc_drake.tasks.rotation_entry import RotationOptions, make_rotation
from primpc_drake.tasks.sensors import read

LATENCY_S, PERIOD_S = 0.038, 0.038


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run_dir")
    parser.add_argument("time_s", type=float)
    parser.add_argument("--seconds", type=float, default=1.5)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--option", action="append", default=[], help="rotation task option key=value")
    args = parser.parse_args(argv)
    warnings.filterwarnings("ignore", message="Attach conflict")
    log = np.load(f"{args.run_dir}/signals.npz")
    times, states = log["true_state.time_s"], log["true_state.data"]
    i0 = int(np.searchsorted(times, args.time_s))
    command0 = log["command.data"][int(np.searchsorted(log["command.time_s"], args.time_s))]
    scene = HandSceneConfig(object_af_m=0.040)
    twin = hand_scene_with_grasp(HandSceneConfig(object_af_m=0.040, timestep_s=0.01))
    plant = hand_scene_with_grasp(scene)
    options = options_into(RotationOptions, _parse_options(args.option), "probe_rotation_samples")
    task, space = make_rotation(twin, options)
    for x in states[:i0 + 1]:
        task.observe_quat(x[4:8])  # the unwrapped angle, as the run's estimator had it
    cem_config = CemConfig()
    explore_rows, refine_rows = sample_groups(cem_config)
    planner = SamplingPlanner(twin, task, space, PlannerConfig(cem=cem_config, nthread=1, seed=args.seed))
    plant_data, twin_data = mujoco.MjData(plant), mujoco.MjData(twin)
    nq = plant.nq
    plant_data.qpos[:], plant_data.qvel[:] = states[i0, 1:1 + nq], states[i0, 1 + nq:]
    mujoco.mj_forward(plant, plant_data)
    planner.reset(0.0, command0)
    pending, active, next_update, rows = [], None, 0.0, []
    state = np.empty(mujoco.mj_stateSize(twin, mujoco.mjtState.mjSTATE_FULLPHYSICS))
    print("  t (s)  group   row    turn    cost    w_pos   w_par  w_perp  drift  tilt")
    while plant_data.time < args.seconds:
        if plant_data.time >= next_update - 1e-9:
            twin_data.qpos[:], twin_data.qvel[:], twin_data.time = plant_data.qpos, plant_data.qvel, plant_data.time
            mujoco.mj_getState(twin, twin_data, state, mujoco.mjtState.mjSTATE_FULLPHYSICS)
            pending.append((plant_data.time + LATENCY_S, planner.update(plant_data.time, state)))
            rows.append(_inspect(task, planner, explore_rows, refine_rows, plant_data.time, len(rows) % 8 == 7))
            next_update += PERIOD_S
        while pending and pending[0][0] <= plant_data.time:
            active = pending.pop(0)[1]
        plant_data.ctrl[:] = command0 if active is None else active.command(plant_data.time)
        mujoco.mj_step(plant, plant_data)
        if plant_data.sensor("object_table_contact").data[0] > 0:
            print(f"dropped at {plant_data.time:.2f} s")
            break
    table = np.array(rows)
    print("means over updates: feasible explore / refine rollouts, elites from explore, turn of the mean / "
          "best-cost / most-turning feasible rollout (deg):", np.round(np.nanmean(table, axis=0), 2).tolist())
    return 0


def _inspect(task, planner, explore_rows, refine_rows, now_s, show):
    result, controls = planner.last_result, planner.last_controls
    feasible = ~result.violated
    cost = np.where(feasible, task.running_cost(result.state, result.sensordata, controls), np.inf)
    order = np.argsort(cost, kind="stable")[:planner.config.cem.num_elites]
    psi, e_perp = task.rollout_angles(read(result.sensordata, task._quat))
    turn = np.degrees(psi[:, -1] - task.psi_measured)
    turn[~feasible] = np.nan
    if show:
        c = task.config
        pos = read(result.sensordata, task._pos)
        terms = (c.w_pos * ((pos - task.p0) ** 2).sum(-1).sum(-1), c.w_par * ((psi - task.psi_des) ** 2).sum(-1),
                 c.w_perp * (e_perp ** 2).sum(-1).sum(-1))
        drift = np.linalg.norm(pos[:, -1] - task.p0, axis=-1) * 1e3
        tilt = np.degrees(np.linalg.norm(e_perp[:, -1], axis=-1))
        turning = np.argsort(np.where(feasible, -turn, np.inf))[:5]
        for group, picks in (("best", order[:3]), ("turning", turning)):
            for i in picks:
                print(f"  {now_s:5.2f}  {group:7s} {i:3d} {turn[i]:7.1f} {cost[i]:7.0f} {terms[0][i]:7.0f} "
                      f"{terms[1][i]:7.0f} {terms[2][i]:7.0f} {drift[i]:5.1f} {tilt[i]:5.1f}")
    from_explore = np.mean((order >= explore_rows.start) & (order < explore_rows.stop))
    return [feasible[explore_rows].mean(), feasible[refine_rows].mean(), from_explore,
            turn[0], turn[order[0]], np.nanmax(turn) if feasible.any() else np.nan]


if __name__ == "__main__":
    raise SystemExit(main())
