"""How well the simulated Franka tracked the controller's end-effector command in an
arm-hand run (docs/log/2026-12-18-arm-hand.md): the plant's palm pose (forward kinematics of the logged
qpos) against the commanded palm target, the arm's joint speeds against the Franka's
limits, and the commanded target's speed; with ``--every-s`` also a trace: the plant's
palm, the commanded palm target, the prism's centre and each fingertip's distance from
it, every that many seconds.

    python docs/log/probes/arm_palm_tracking.py RUN_FOLDER [--every-s 0.5]
"""

import argparse
import json

import mujoco
import numpy as np

from primpc_drake.config.simulation import load_simulation_config
from primpc_drake.diagrams.simulation import plant_scene_model
from primpc_drake.tasks.registry import get_task

# Franka Panda joint speed limits (rad/s), joints 1-7.
PANDA_SPEED_LIMITS_RAD_S = np.array([2.175, 2.175, 2.175, 2.175, 2.61, 2.61, 2.61])


def palm_tracking(run: str) -> dict:
    config = load_simulation_config(f"{run}/config.yaml")
    if config.task != "arm-hand":
        raise SystemExit(f"{run}: a {config.task!r} run, not arm-hand")
    model, _ = plant_scene_model(get_task(config.task), config)
    signals = np.load(f"{run}/signals.npz")
    state_t, state = signals["true_state.time_s"], signals["true_state.data"]
    command_t, command = signals["command.time_s"], signals["command.data"]
    data = mujoco.MjData(model)
    palm = model.body("hand/palm").id
    position_error, rotation_error_deg = [], []
    for t, row in zip(state_t, state):
        data.qpos[:] = row[1 : 1 + model.nq]
        mujoco.mj_kinematics(model, data)
        k = min(np.searchsorted(command_t, t, side="right"), len(command_t) - 1)
        target_pos, target_quat = command[k, -7:-4], command[k, -4:]  # joint_command's trailing palm pose
        position_error.append(np.linalg.norm(data.xpos[palm] - target_pos))
        relative = np.zeros(4)
        mujoco.mju_mulQuat(relative, target_quat, data.xquat[palm] * np.array([1.0, -1.0, -1.0, -1.0]))
        rotation_error_deg.append(2.0 * np.degrees(np.arctan2(np.linalg.norm(relative[1:]), abs(relative[0]))))
    position_error, rotation_error_deg = np.array(position_error), np.array(rotation_error_deg)
    dofs = [model.joint(f"arm/joint{i + 1}").dofadr[0] for i in range(7)]
    joint_speed = state[:, 1 + model.nq :][:, dofs]
    target_speed = np.linalg.norm(np.diff(command[:, -7:-4], axis=0), axis=1) / np.diff(command_t)
    return {
        "palm_error_mm": {
            "median": float(np.median(position_error) * 1e3),
            "p90": float(np.percentile(position_error, 90) * 1e3),
            "max": float(position_error.max() * 1e3),
        },
        "palm_rotation_error_deg": {
            "median": float(np.median(rotation_error_deg)),
            "p90": float(np.percentile(rotation_error_deg, 90)),
        },
        "max_joint_speed_fraction_of_limit": float((np.abs(joint_speed) / PANDA_SPEED_LIMITS_RAD_S).max()),
        "commanded_palm_speed_m_s": {"median": float(np.median(target_speed)), "max": float(target_speed.max())},
    }


def palm_trace(run: str, every_s: float) -> list[str]:
    config = load_simulation_config(f"{run}/config.yaml")
    model, _ = plant_scene_model(get_task(config.task), config)
    signals = np.load(f"{run}/signals.npz")
    state_t, state = signals["true_state.time_s"], signals["true_state.data"]
    command_t, command = signals["command.time_s"], signals["command.data"]
    data = mujoco.MjData(model)
    palm, prism = model.body("hand/palm").id, model.body("object").id
    tips = [model.body(f"hand/{finger}_tip").id for finger in ("ff", "mf", "rf", "th")]
    lines = ["t (s) | palm (m) | commanded palm (m) | prism centre (m) | tips to prism centre (mm)"]
    for t in np.arange(0.0, state_t[-1], every_s):
        row = state[np.searchsorted(state_t, t)]
        data.qpos[:] = row[1 : 1 + model.nq]
        mujoco.mj_kinematics(model, data)
        target = command[min(np.searchsorted(command_t, t, side="right"), len(command_t) - 1), -7:-4]
        tip_mm = [round(1e3 * float(np.linalg.norm(data.xpos[tip] - data.xpos[prism]))) for tip in tips]
        poses = " | ".join(str(np.round(v, 3)) for v in (data.xpos[palm], target, data.xpos[prism]))
        lines.append(f"{t:.1f} | {poses} | {tip_mm}")
    return lines


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run", help="an arm-hand run folder (primpc sim arm-hand / a campaign trial)")
    parser.add_argument("--every-s", type=float, default=0.0, help="also print a trace every this many s")
    args = parser.parse_args()
    print(json.dumps(palm_tracking(args.run), indent=1))
    if args.every_s > 0:
        print("\n".join(palm_trace(args.run, args.every_s)))
