"""What the twin's welded arm costs in prediction (docs/log/2026-12-18-arm-hand.md): logged windows of an
arm-hand run on the joint-level (impedance) plant, replayed through the twin from the
logged plant state with the commands the plant got; the twin's palm and object position
at the window's end against the plant's. Optionally for other weld time constants, and
with the commanded palm pose first shaped as the plant's impedance law shapes its
desired pose (``--follow-law``: speed and acceleration limits, from the plant's palm
pose at rest at the window's start), which a twin could do inside its rollouts.

    python docs/log/probes/arm_palm_gap.py RUN_FOLDER [--weld-timeconst-s 0.02,0.04] [--window-s 0.5] [--follow-law]
"""

import argparse
import copy
import json

import mujoco
import numpy as np

from primpc_drake.run.run_folder import load_run_twin
from primpc_drake.scenes.cartesian_impedance import STATE_SIZE, advance_desired

WINDOW_EVERY_S = 0.25


def palm_gap(run: str, timeconsts_s: list[float], window_s: float, follow_law: bool = False) -> list[dict]:
    config, _, twin, _, space, signals = load_run_twin(run)
    if config.task != "arm-hand":
        raise SystemExit(f"{run}: a {config.task!r} run, not arm-hand")
    (state_t, state), (command_t, command) = signals["true_state"], signals["command"]
    nq, palm = twin.nq, twin.body("hand/palm").id
    law = config.plant.arm_impedance
    substeps = round(twin.opt.timestep / law.period_s)
    sim_t = state[:, 0]
    rows = []
    for timeconst in timeconsts_s:
        model = copy.copy(twin)
        if timeconst > 0:
            model.eq_solref[model.equality("ee_weld").id] = [timeconst, 1.0]
        data, plant_end, plant_start = mujoco.MjData(model), mujoco.MjData(model), mujoco.MjData(model)
        palm_error, object_error, palm_travel = [], [], []
        for start in np.arange(0.0, state_t[-1] - window_s, WINDOW_EVERY_S):
            i0 = int(np.searchsorted(state_t, start))
            i1 = int(np.searchsorted(sim_t, sim_t[i0] + window_s - 1e-9))
            if i1 >= state_t.size:
                break
            mujoco.mj_resetData(model, data)
            data.qpos[:], data.qvel[:], data.time = state[i0, 1 : 1 + nq], state[i0, 1 + nq :], sim_t[i0]
            mujoco.mj_kinematics(model, data)
            desired = np.zeros(STATE_SIZE)
            desired[0:3], desired[3:7] = data.xpos[palm], data.xquat[palm]
            for _ in range(round((sim_t[i1] - sim_t[i0]) / model.opt.timestep)):
                k = min(int(np.searchsorted(command_t, data.time + 1e-9, side="right")), len(command_t) - 1)
                control = command[k].copy()
                if follow_law:  # the mocap pose is the control's last 7 entries
                    for _ in range(substeps):
                        advance_desired(desired, control[-7:-4], control[-4:], law)
                    control[-7:] = desired[0:7]
                mujoco.mj_setState(model, data, control, space.control_spec)
                mujoco.mj_step(model, data)
            for pose, row in ((plant_end, state[i1]), (plant_start, state[i0])):
                pose.qpos[:] = row[1 : 1 + nq]
                mujoco.mj_kinematics(model, pose)
            palm_error.append(np.linalg.norm(data.xpos[palm] - plant_end.xpos[palm]))
            object_error.append(np.linalg.norm(data.qpos[0:3] - state[i1, 1:4]))
            palm_travel.append(np.linalg.norm(plant_end.xpos[palm] - plant_start.xpos[palm]))
        palm_error, object_error = np.array(palm_error), np.array(object_error)
        rows.append(
            {
                "twin_weld_timeconst_s": timeconst if timeconst > 0 else "the twin's own",
                "follow_law": follow_law,
                "windows": int(palm_error.size),
                "palm_error_mm": [round(float(np.percentile(palm_error, p)) * 1e3, 1) for p in (50, 90)],
                "object_error_mm": [round(float(np.percentile(object_error, p)) * 1e3, 1) for p in (50, 90)],
                "plant_palm_travel_mm_median": round(float(np.median(palm_travel)) * 1e3, 1),
            }
        )
    return rows


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run", help="an arm-hand run folder on the impedance plant")
    parser.add_argument("--weld-timeconst-s", default="0", help="comma-separated; 0: the twin's own (default)")
    parser.add_argument("--window-s", type=float, default=0.5, help="replayed window (default 0.5 s = the horizon)")
    parser.add_argument("--follow-law", action="store_true", help="shape the palm command as the plant's law does")
    args = parser.parse_args()
    timeconsts = [float(v) for v in args.weld_timeconst_s.split(",")]
    for row in palm_gap(args.run, timeconsts, args.window_s, args.follow_law):
        print(json.dumps(row))
