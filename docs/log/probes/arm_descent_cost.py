"""Would lowering the palm pay, in the planner's own eyes? From logged states of an
arm-hand run, roll the twin out 0.5 s holding the logged command, and again with the
commanded palm 3 / 5 / 7 cm lower (hand command unchanged, or with ``--hand-rad`` 16
joint targets, ``open`` for the grasp scene's open posture; ``--close`` adds coefficients
along the grasp primitive's first component, its closing direction), and print each term
of the task's cost summed over the horizon, the floor constraint and where the prism ends
up (docs/log/2026-12-18-arm-hand.md). Negative drops raise the palm: can this grasp lift the prism?
``--over-prism`` first moves the palm target to where the designed grasp puts it.

    python docs/log/probes/arm_descent_cost.py RUN [--times-s 2,3,4] [--drops-m 0,0.03,0.05,0.07]
        [--hand-rad open|Q1,..,Q16] [--close 0,0.5,1] [--option w_world_height=90 ...] [--over-prism]
"""

import argparse

import mujoco
import numpy as np
import yaml
from mujoco import rollout

from primpc_drake.core.quaternions import rotate
from primpc_drake.run.run_folder import load_run_twin
from primpc_drake.scenes.grasp_scene import OPEN_POSTURE
from primpc_drake.tasks.grasp import load_grasp_primitive


def descent_costs(
    run: str,
    times_s: list[float],
    drops_m: list[float],
    hand_rad=None,
    closes: tuple[float, ...] = (0.0,),
    options: dict | None = None,
    over_prism: bool = False,
    horizon_steps: int = 50,
) -> list[str]:
    config, entry, twin, task, space, signals = load_run_twin(run)
    if options:  # the run's task with some options replaced: how would another cost rank these?
        task, space = entry.make(twin, {**config.task_options, **options})
    (state_t, state), (command_t, command) = signals["true_state"], signals["command"]
    hand = [i for i in range(twin.nu) if twin.actuator(i).name.startswith("hand/")]
    names = tuple(twin.actuator(i).name for i in hand)
    closing = (
        load_grasp_primitive(config.task_options.get("primitive_file", ""))
        .embedded(names, np.asarray(OPEN_POSTURE, dtype=float))
        .basis[:, 0]
    )
    closing = closing if closing.sum() > 0 else -closing  # flexion positive: closing the hand
    low, high = twin.actuator_ctrlrange[hand].T
    variants = [(close, drop) for close in closes for drop in drops_m]
    data = mujoco.MjData(twin)
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    c = task.config
    weights = {
        "world_pos": c.w_world_pos,
        "world_height": c.w_world_height,
        "world_rot": c.w_world_rot,
        "ee_pos": c.w_ee_pos,
        "ee_rot": c.w_ee_rot,
        "tips": c.w_tips,
    }
    lines = [" | ".join(["t (s)", "closed", "palm down (cm)", "cost", *weights, "floor", "prism dz (mm)"])]
    for t in times_s:
        row = state[np.searchsorted(state_t, t)]
        u = command[min(np.searchsorted(command_t, t, side="right"), len(command_t) - 1)].copy()
        if hand_rad is not None:
            u[hand] = np.clip(np.asarray(hand_rad, dtype=float), low, high)
        mujoco.mj_resetData(twin, data)
        data.qpos[:], data.qvel[:] = row[1 : 1 + twin.nq], row[1 + twin.nq : 1 + twin.nq + twin.nv]
        if over_prism:  # the palm where the designed grasp puts it, at the commanded orientation
            u[-7:-4] = data.qpos[0:3] - rotate(u[-4:], task.grasp_pos)
        data.mocap_pos[0], data.mocap_quat[0] = u[-7:-4], u[-4:]
        mujoco.mj_forward(twin, data)
        x0 = np.empty(mujoco.mj_stateSize(twin, spec))
        mujoco.mj_getState(twin, data, x0, spec)
        controls = np.repeat(u[None, None, :], len(variants), axis=0).repeat(horizon_steps, axis=1)
        for i, (close, drop) in enumerate(variants):
            controls[i, :, -5] -= drop  # mocap z
            controls[i][:, hand] = np.clip(u[hand] + close * closing, low, high)
        states, sensordata = rollout.rollout(
            twin, data, np.repeat(x0[None], len(variants), axis=0), controls, control_spec=space.control_spec
        )
        terms = task.error_terms(sensordata)
        floor = task.constraint(states, sensordata) if task.has_constraint else None
        for i, (close, drop) in enumerate(variants):
            parts = {k: weights[k] * float(terms[k][i].sum()) for k in weights}
            dz_mm = 1e3 * (states[i, -1, 3] - x0[3])  # [time, qpos...]; qpos[2]: the prism's z
            violated = bool(floor[i].any()) if floor is not None else False
            lines.append(
                f"{t:.1f} | {close:g} | {100 * drop:.0f} | {sum(parts.values()):.2f} | "
                + " | ".join(f"{parts[k]:.2f}" for k in weights)
                + f" | {'violated' if violated else 'ok'} | {dz_mm:+.1f}"
            )
    return lines


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run", help="an arm-hand run folder with signals.npz")
    parser.add_argument("--times-s", default="2,3,4")
    parser.add_argument("--drops-m", default="0,0.03,0.05,0.07")
    parser.add_argument("--hand-rad", default=None, help="hand joint targets instead of the logged: open or 16 values")
    parser.add_argument("--close", default="0", help="coefficients added along the primitive's closing direction")
    parser.add_argument(
        "--over-prism", action="store_true", help="palm target at the designed grasp pose, then dropped"
    )
    parser.add_argument(
        "--option", action="append", default=[], metavar="KEY=VALUE", help="task option replacing the run's"
    )
    args = parser.parse_args()
    times = [float(v) for v in args.times_s.split(",")]
    drops = [float(v) for v in args.drops_m.split(",")]
    hand = None
    if args.hand_rad is not None:
        hand = OPEN_POSTURE if args.hand_rad == "open" else [float(v) for v in args.hand_rad.split(",")]
        if len(hand) != 16:
            parser.error(f"--hand-rad: 16 joint targets (ff, mf, rf, th x 4), got {len(hand)}")
    closes = tuple(float(v) for v in args.close.split(","))
    options = {}
    for item in args.option:
        key, _, value = item.partition("=")
        options[key] = yaml.safe_load(value)
    print("\n".join(descent_costs(args.run, times, drops, hand, closes, options, args.over_prism)))
