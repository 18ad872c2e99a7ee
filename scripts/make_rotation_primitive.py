"""Rebuild the shipped rotation primitives from the project's scripted finger gaits.

    python scripts/make_rotation_primitive.py --gaits searched --cycle --out primpc_drake/data/rotation_gait_40mm.npz
    python scripts/make_rotation_primitive.py [--out primpc_drake/data/rotation_primitive_40mm.npz]

The first is the rotation task's default (``gait_phase`` on): the searched gaits' PCA
(below) plus ``CYCLE_GAIT``'s gait cycle, one 120 deg period of its joint targets every
0.5 deg of prism angle (``finger_gait.gait_cycle``), for ``planning.gait_phase_space``.
Read at the gait's own speed (66 deg/s) open loop the cycle turns the prism 127 deg in
4 s and 1482 deg in 44 s, then drops it; in closed loop (README) the MPC keeps it.
The second, described next, is the default with ``gait_phase`` off (the paper's plain
``[z, dq]`` knot), and what ``primpc primitives extract --gait`` rebuilds.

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

``--gaits searched`` uses instead the five best gaits of the open-loop
search (``scripts/search_rotation_gaits.py``, ``primitives.gait_search``), gamma = 0.9
(7 components) unless ``--num-components``. Those gaits, replayed with the position
actuators from the grasp, turn the prism at 32-37 deg/s for 24 s without a drop (no less
than 30 deg/s with friction x0.7 / x1.3 or mass x1.5), where the five hand-picked ones
turn it at 8-13 deg/s (the searched ones lift the swinging finger 17-25 mm instead of 15
and are commanded faster; with the lift cut to 5 mm they turn 0-14 deg in 4 s instead of
98-134). Projected onto the 7 components they still turn it open loop (9-29 deg/s, no
drop); onto 4 they do not (0.1-0.3 deg/s). Without its cycle, with the plain knot, it
turns less than the hand-picked one in closed loop (N = 350, max rotation): with the residual at the paper's floors 301 deg in 20 s (seed
0; the hand-picked primitive had 399 by then); with residual floors 0.3 / 0.03 rad 551 /
573 deg in 60 s (seeds 0 / 1), no drop, against the hand-picked primitive's 786 / 695 at
the paper's floors; with its cycle it is the default (5-6 revolutions in 60 s). Commands
and the other probes in the README.
Deterministic: rerunning gives the same arrays.
"""

from __future__ import annotations

import argparse
import dataclasses
import pathlib
import warnings

import numpy as np

from primpc_drake.models.grasp import hand_scene_with_grasp
from primpc_drake.models.hand_scene import HandSceneConfig
from primpc_drake.primitives.extraction import ExtractionConfig, extract_primitive
from primpc_drake.primitives.finger_gait import GaitConfig, gait_cycle, gait_trajectory
from primpc_drake.primitives.io import save_primitive

GAITS = (  # hand-picked: the shipped primitive for gait_phase=false
    GaitConfig(speed_deg_s=30.0, window_deg=15.0, swing_fraction=0.20, press_m=0.005),
    GaitConfig(speed_deg_s=20.0, window_deg=15.0, swing_fraction=0.25, press_m=0.005),
    GaitConfig(speed_deg_s=35.0, window_deg=12.0, swing_fraction=0.20, press_m=0.004),
    GaitConfig(speed_deg_s=25.0, window_deg=18.0, swing_fraction=0.30, press_m=0.006),
    GaitConfig(speed_deg_s=30.0, window_deg=15.0, swing_fraction=0.25, press_m=0.005,
               phase_order=("th", "mf", "ff", "rf")),
)
# The five best of ``python scripts/search_rotation_gaits.py`` (seed 0, 380 gaits; slowest
# open-loop rate over nominal, friction x0.7 / x1.3 and mass x1.5: 32.2 / 32.1 / 31.7 /
# 31.5 / 30.3 deg/s).
SEARCHED_GAITS = (
    GaitConfig(speed_deg_s=68.3916, window_deg=13.819, swing_fraction=0.3035, lift_m=0.0237, press_m=0.0075,
               phase_order=("ff", "th", "mf", "rf")),
    GaitConfig(speed_deg_s=66.1031, window_deg=14.8364, swing_fraction=0.2578, lift_m=0.0184, press_m=0.005,
               phase_order=("th", "ff", "mf", "rf")),
    GaitConfig(speed_deg_s=68.4745, window_deg=20.1848, swing_fraction=0.3009, lift_m=0.0172, press_m=0.0026,
               phase_order=("th", "rf", "mf", "ff")),
    GaitConfig(speed_deg_s=41.3864, window_deg=15.3293, swing_fraction=0.2036, lift_m=0.0245, press_m=0.0049,
               phase_order=("ff", "th", "mf", "rf")),
    GaitConfig(speed_deg_s=45.1471, window_deg=19.6654, swing_fraction=0.1672, lift_m=0.0217, press_m=0.0046,
               phase_order=("ff", "th", "mf", "rf")),
)
# The gait cycle (``--cycle``): the second searched gait with its stance window rounded
# (14.8364 -> 14.844 deg) so that its finger cycle is exactly 40 deg and the joint targets
# repeat every 120 deg of prism rotation (``finger_gait.cycle_period_deg``).
CYCLE_GAIT = dataclasses.replace(SEARCHED_GAITS[1], window_deg=20.0 * (1.0 - SEARCHED_GAITS[1].swing_fraction))
DEFAULT_OUT = pathlib.Path(__file__).resolve().parents[1] / "primpc_drake" / "data" / "rotation_primitive_40mm.npz"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=pathlib.Path, default=DEFAULT_OUT)
    parser.add_argument("--gamma", type=float, default=0.9)
    parser.add_argument("--gaits", choices=("hand-picked", "searched"), default="hand-picked")
    parser.add_argument("--num-components", type=int, default=None,
                        help="force d (0: from --gamma; default 4 for hand-picked gaits, gamma for searched)")
    parser.add_argument("--cycle", action="store_true",
                        help="also store CYCLE_GAIT's gait cycle (for the rotation option gait_phase)")
    args = parser.parse_args(argv)
    searched = args.gaits == "searched"
    gaits = SEARCHED_GAITS if searched else GAITS
    if args.num_components is None:
        args.num_components = 0 if searched else 4
    warnings.filterwarnings("ignore", message="Attach conflict")
    scene = HandSceneConfig(object_af_m=0.040)
    model = hand_scene_with_grasp(scene)
    start = model.key("grasp").qpos
    trajectories, worst = [], 0.0
    for gait in gaits:
        _, q, err = gait_trajectory(model, gait, scene, start)
        trajectories.append(q)
        worst = max(worst, err)
    names = [model.actuator(i).name for i in range(model.nu)]
    extraction = ExtractionConfig(gamma=args.gamma, num_components=args.num_components or None)
    primitive = extract_primitive(trajectories, names, extraction, metadata={
        "name": "rotation",
        "source": ("scripted kinematic finger gait (primpc_drake.primitives.finger_gait)"
                   + (", gaits chosen by open-loop replay in simulation (scripts/search_rotation_gaits.py)"
                      if searched else "") + ", NOT a learned policy"),
        "how": ("5 gaits x 12 s at 100 Hz, fingertip IK on the palm-down 40 mm prism grasp, PCA, "
                + (f"d = {args.num_components} forced" if args.num_components else f"gamma = {args.gamma}")),
        "gaits": [repr(g) for g in gaits],
        "object_af_m": scene.object_af_m,
        "ik_worst_error_m": round(worst, 5),
        "script": "scripts/make_rotation_primitive.py",
    })
    if args.cycle:
        cycle, cycle_err = gait_cycle(model, CYCLE_GAIT, scene, start)
        primitive = dataclasses.replace(primitive, cycle=cycle, metadata={
            **primitive.metadata, "how": primitive.metadata["how"] + "; gait cycle: CYCLE_GAIT's joint targets over "
            "one period, every 0.5 deg of prism angle, from fingertip IK (second period)",
            "cycle_gait": repr(CYCLE_GAIT), "cycle_ik_worst_error_m": round(cycle_err, 5),
            "cycle_period_deg": round(float(np.degrees(cycle.period_rad)), 6)})
    path = save_primitive(primitive, args.out)
    print(f"wrote {path}: d = {primitive.basis.shape[1]} components, explained variance "
          f"{np.round(primitive.explained_variance, 3).tolist()} (sum {primitive.explained_variance.sum():.3f}), "
          f"worst IK error {worst * 1e3:.2f} mm")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
