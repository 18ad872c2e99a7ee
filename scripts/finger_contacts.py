"""Which fingers held the prism in a logged run: the fraction of the plant's logged states
in which each finger's distal or tip body touches the prism (docs/robustness.md, where the
prism can sit in the hand). Needs the run's local ``signals.npz``:

    python scripts/finger_contacts.py RUN [RUN ...]
"""

from __future__ import annotations

import sys
import warnings

import mujoco
import numpy as np

from primpc_drake.diagrams.config import load_simulation_config
from primpc_drake.models.hand_scene import FINGERS, HAND_PREFIX
from primpc_drake.tasks.registry import get_task


def touch_fractions(run: str) -> np.ndarray:
    """(4,) fraction of logged plant states with each finger (ff, mf, rf, th) on the prism."""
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
    for k, qpos in enumerate(states):
        data.qpos[:] = qpos
        mujoco.mj_kinematics(model, data)
        mujoco.mj_collision(model, data)
        for contact in data.contact[: data.ncon]:
            bodies = {model.geom_bodyid[contact.geom1], model.geom_bodyid[contact.geom2]}
            if contact.dist <= 5e-4 and prism in bodies and len(bodies) == 2:
                finger = finger_of.get((bodies - {prism}).pop())
                if finger is not None:
                    touching[k, finger] = True
    return touching.mean(axis=0)


def main(runs: list[str]) -> int:
    warnings.filterwarnings("ignore", message="Attach conflict")
    for run in runs:
        fractions = touch_fractions(run)
        print(f"{run}: " + ", ".join(f"{f} {v:.2f}" for f, v in zip(FINGERS, fractions)))
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
