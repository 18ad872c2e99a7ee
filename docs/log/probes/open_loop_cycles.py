"""Open-loop replay (no planner) of gait cycles from the grasp (docs/log/2026-12-18-rotation-robustness.md):

python docs/log/probes/open_loop_cycles.py [SECONDS]
    the shipped 40 mm cycle and a cycle made for each prism size (35 / 40 / 45 mm)
python docs/log/probes/open_loop_cycles.py SECONDS --y-mm=-22.5,-10,2.5
    40 mm prisms placed at (10, y) mm: the shipped cycle (made at (10, -10)) and a
    cycle made for the placement
"""

import argparse
import warnings

import numpy as np

from primpc_drake.primitives.gait_search import replay_targets
from primpc_drake.primitives.io import load_primitive
from primpc_drake.primitives.rotation_primitive import PRIMITIVE_OFFSET_M, cycle_for_prism
from primpc_drake.scenes.grasp import hand_scene_with_grasp
from primpc_drake.scenes.hand_scene import HandSceneConfig
from primpc_drake.tasks.rotation import DEFAULT_GAIT_PRIMITIVE


def _replay(model, cycle, times) -> str:
    start = cycle.nearest_phase(model.key("grasp").ctrl)
    replay = replay_targets(model, cycle.at(start + cycle.rate_rad_s * times), 100.0)
    return (
        f"{replay.rotation_deg:6.1f} deg in {replay.duration_s:.2f} s, drop {replay.drop_time_s}, "
        f"median drift {replay.median_drift_m * 1e3:.1f} mm"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("seconds", type=float, nargs="?", default=10.0)
    parser.add_argument("--y-mm", default="", help="placements y (mm), comma-separated: compare per placement")
    args = parser.parse_args()
    warnings.filterwarnings("ignore", message="Attach conflict")
    shipped = load_primitive(DEFAULT_GAIT_PRIMITIVE).cycle
    times = np.arange(0.0, args.seconds, 0.01)
    if args.y_mm:
        for y_mm in (float(v) for v in args.y_mm.split(",")):
            offset = (PRIMITIVE_OFFSET_M[0], y_mm / 1e3, PRIMITIVE_OFFSET_M[2])
            model = hand_scene_with_grasp(HandSceneConfig(object_af_m=0.040, object_offset_m=offset))
            for name, cycle in (("shipped cycle", shipped), ("own cycle", cycle_for_prism(0.040, offset)[0])):
                print(f"40 mm at y {y_mm:+6.1f} mm, {name:13s}: {_replay(model, cycle, times)}")
        return
    for af_m in (0.035, 0.040, 0.045):
        model = hand_scene_with_grasp(HandSceneConfig(object_af_m=af_m, object_offset_m=PRIMITIVE_OFFSET_M))
        for name, cycle in (("40 mm cycle", shipped), ("own cycle", cycle_for_prism(af_m)[0])):
            print(f"{af_m * 1e3:.0f} mm, {name:11s}: {_replay(model, cycle, times)}")


if __name__ == "__main__":
    main()
