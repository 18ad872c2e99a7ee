"""Which fingers held the prism in a logged run, and where: the fraction of the plant's
logged states in which each finger's distal or tip body touches the prism, and the median
of the prism's centre after the first 2 s in the palm mount frame (docs/log/2026-12-22-placement-and-hold-point.md,
where the prism can sit in the hand). Needs the run's local ``signals.npz``:

    python docs/log/probes/finger_contacts.py RUN [RUN ...]
"""

from __future__ import annotations

import sys
import warnings

import mujoco
import numpy as np

from primpc_drake.config.simulation import load_simulation_config
from primpc_drake.scenes.hand_scene import FINGERS, HAND_PREFIX, world_to_mount_m
from primpc_drake.tasks.registry import get_task

SETTLE_S = 2.0  # past the first second, in which the cost moves the prism towards its held point


def touch_and_position(run: str) -> tuple[np.ndarray, np.ndarray]:
    """(4,) fraction of logged plant states with each finger (ff, mf, rf, th) on the prism,
    and (3,) the median prism centre after ``SETTLE_S`` in the palm mount frame (m)."""
    config = load_simulation_config(f"{run}/config.yaml")
    model = get_task(config.task).build_scene(config.scene, config.plant.timestep_s)
    data = mujoco.MjData(model)
    signals = np.load(f"{run}/signals.npz")
    states = signals["true_state.data"][:, 1 : 1 + model.nq]
    prism = model.body("object").id
    finger_of = {
        model.body(f"{HAND_PREFIX}{finger}_{part}").id: i
        for i, finger in enumerate(FINGERS)
        for part in ("tip", "distal")
    }
    touching = np.zeros((len(states), len(FINGERS)), dtype=bool)
    prism_m = np.empty((len(states), 3))
    for k, qpos in enumerate(states):
        data.qpos[:] = qpos
        mujoco.mj_kinematics(model, data)
        prism_m[k] = data.xpos[prism]
        mujoco.mj_collision(model, data)
        for contact in data.contact[: data.ncon]:
            bodies = {model.geom_bodyid[contact.geom1], model.geom_bodyid[contact.geom2]}
            if contact.dist <= 5e-4 and prism in bodies and len(bodies) == 2:
                finger = finger_of.get((bodies - {prism}).pop())
                if finger is not None:
                    touching[k, finger] = True
    times_s = signals["true_state.time_s"]
    in_mount_m = world_to_mount_m(prism_m)  # the rotation scene mounts the hand at the default pose
    return touching.mean(axis=0), np.median(in_mount_m[times_s > SETTLE_S], axis=0)


def main(runs: list[str]) -> int:
    warnings.filterwarnings("ignore", message="Attach conflict")
    for run in runs:
        fractions, held_m = touch_and_position(run)
        touch = ", ".join(f"{f} {v:.2f}" for f, v in zip(FINGERS, fractions))
        print(f"{run}: {touch}; held at ({held_m[0] * 1e3:.1f}, {held_m[1] * 1e3:.1f}) mm")
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
