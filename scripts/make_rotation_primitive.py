"""Rebuild the shipped rotation primitive from the project's scripted finger gait.

    python scripts/make_rotation_primitive.py [--out primpc_drake/data/rotation_primitive_40mm.npz]

Five gaits (varied speed, stance window, swing fraction and press depth, 12 s each,
~60 s in total as in the paper's extraction data) around the 40 mm prism grasp, turned
into joint targets by fingertip IK (``primpc_drake.primitives.finger_gait``), then PCA
with d = 4 components forced (``--num-components``; 0 takes the gamma rule instead).

Why d = 4 and not gamma = 0.9: on these data gamma = 0.9 keeps 7 components (the gait
variations spread the variance; the paper's policy data gave 4 at 0.9). In closed loop
(10 s, N = 350, w_pos 1e5) the 7-component primitive with residual stalled at 79 deg,
the 4-component one reached 240 / 233 deg (seeds 0 / 1) and kept turning: the tighter
basis couples the fingers into the gait instead of letting the residual push the
initial grasp to its joint limits. Rechecked once the residual absorbs the command clamp
(``absorb_clamp``, 10 s, seed 0): d = 7 plateaus at 190 deg (197 at 10 s), d = 4 turns
337 deg and keeps going. The explained variance kept (0.706) is in the file.
Deterministic: rerunning gives the same arrays.
"""

from __future__ import annotations

import argparse
import pathlib
import warnings

import numpy as np

from primpc_drake.models.grasp import hand_scene_with_grasp
from primpc_drake.models.hand_scene import HandSceneConfig
from primpc_drake.primitives.extraction import ExtractionConfig, extract_primitive
from primpc_drake.primitives.finger_gait import GaitConfig, gait_trajectory
from primpc_drake.primitives.io import save_primitive

GAITS = (
    GaitConfig(speed_deg_s=30.0, window_deg=15.0, swing_fraction=0.20, press_m=0.005),
    GaitConfig(speed_deg_s=20.0, window_deg=15.0, swing_fraction=0.25, press_m=0.005),
    GaitConfig(speed_deg_s=35.0, window_deg=12.0, swing_fraction=0.20, press_m=0.004),
    GaitConfig(speed_deg_s=25.0, window_deg=18.0, swing_fraction=0.30, press_m=0.006),
    GaitConfig(speed_deg_s=30.0, window_deg=15.0, swing_fraction=0.25, press_m=0.005,
               phase_order=("th", "mf", "ff", "rf")),
)
DEFAULT_OUT = pathlib.Path(__file__).resolve().parents[1] / "primpc_drake" / "data" / "rotation_primitive_40mm.npz"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=pathlib.Path, default=DEFAULT_OUT)
    parser.add_argument("--gamma", type=float, default=0.9)
    parser.add_argument("--num-components", type=int, default=4, help="force d (0: from --gamma)")
    args = parser.parse_args(argv)
    warnings.filterwarnings("ignore", message="Attach conflict")
    scene = HandSceneConfig(object_af_m=0.040)
    model = hand_scene_with_grasp(scene)
    start = model.key("grasp").qpos
    trajectories, worst = [], 0.0
    for gait in GAITS:
        _, q, err = gait_trajectory(model, gait, scene, start)
        trajectories.append(q)
        worst = max(worst, err)
    names = [model.actuator(i).name for i in range(model.nu)]
    extraction = ExtractionConfig(gamma=args.gamma, num_components=args.num_components or None)
    primitive = extract_primitive(trajectories, names, extraction, metadata={
        "name": "rotation",
        "source": "scripted kinematic finger gait (primpc_drake.primitives.finger_gait), NOT a learned policy",
        "how": (f"5 gaits x 12 s at 100 Hz, fingertip IK on the palm-down 40 mm prism grasp, PCA, "
                + (f"d = {args.num_components} forced" if args.num_components else f"gamma = {args.gamma}")),
        "gaits": [repr(g) for g in GAITS],
        "object_af_m": scene.object_af_m,
        "ik_worst_error_m": round(worst, 5),
        "script": "scripts/make_rotation_primitive.py",
    })
    path = save_primitive(primitive, args.out)
    print(f"wrote {path}: d = {primitive.basis.shape[1]} components, explained variance "
          f"{np.round(primitive.explained_variance, 3).tolist()} (sum {primitive.explained_variance.sum():.3f}), "
          f"worst IK error {worst * 1e3:.2f} mm")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
