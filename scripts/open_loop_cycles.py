"""Open-loop replay of the 40 mm gait cycle and of a cycle made for each prism size
(docs/robustness.md): python scripts/open_loop_cycles.py [SECONDS]"""

import sys
import warnings

import numpy as np

from primpc_drake.models.grasp import hand_scene_with_grasp
from primpc_drake.models.hand_scene import HandSceneConfig
from primpc_drake.primitives.gait_search import replay_targets
from primpc_drake.primitives.io import load_primitive
from primpc_drake.primitives.rotation_primitive import cycle_for_prism
from primpc_drake.tasks.rotation import DEFAULT_GAIT_PRIMITIVE


def main(seconds: float) -> None:
    warnings.filterwarnings("ignore", message="Attach conflict")
    shipped = load_primitive(DEFAULT_GAIT_PRIMITIVE).cycle
    times = np.arange(0.0, seconds, 0.01)
    for af_m in (0.035, 0.040, 0.045):
        model = hand_scene_with_grasp(HandSceneConfig(object_af_m=af_m))
        for name, cycle in (("40 mm cycle", shipped), ("own cycle", cycle_for_prism(af_m)[0])):
            start = cycle.nearest_phase(model.key("grasp").ctrl)
            replay = replay_targets(model, cycle.at(start + cycle.rate_rad_s * times), 100.0)
            print(
                f"{af_m * 1e3:.0f} mm, {name:11s}: {replay.rotation_deg:6.1f} deg in {replay.duration_s:.2f} s, "
                f"drop {replay.drop_time_s}, median drift {replay.median_drift_m * 1e3:.1f} mm"
            )


if __name__ == "__main__":
    main(float(sys.argv[1]) if len(sys.argv) > 1 else 10.0)
