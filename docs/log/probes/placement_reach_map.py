"""How far each fingertip falls short of the rotation gait, over prism placements in the
hand: ``CYCLE_GAIT``'s cycle traced by fingertip IK (``finger_gait.trace_gait``, as
``rotation_primitive.cycle_for_prism`` traces it, at 1 deg per sample) for a prism
centred at (x, y) in the palm mount frame, the worst miss per finger over one period
(docs/log/2026-12-22-placement-and-hold-point.md, where the prism can sit in the hand):

    python docs/log/probes/placement_reach_map.py --size-mm 40 --x-mm 10 --y-mm=-12.5:25:6.25
"""

from __future__ import annotations

import argparse
import warnings

import numpy as np

from primpc_drake.primitives.finger_gait import cycle_sampling, trace_gait
from primpc_drake.primitives.rotation_primitive import CYCLE_GAIT
from primpc_drake.scenes.grasp import hand_scene_with_grasp
from primpc_drake.scenes.hand_scene import FINGERS, HandSceneConfig


def worst_miss_m(af_m: float, offset_m: tuple[float, float, float]) -> np.ndarray:
    """(4,) worst fingertip IK miss (m) of each finger over the gait's second period."""
    scene = HandSceneConfig(object_af_m=af_m, object_offset_m=offset_m)
    model = hand_scene_with_grasp(scene)
    sampled, rows = cycle_sampling(CYCLE_GAIT, step_deg=1.0)
    _, _, miss = trace_gait(model, sampled, scene, model.key("grasp").qpos.copy())
    return miss[rows:].max(axis=0)  # the first period lets the IK's warm start settle


def _values_mm(text: str) -> list[float]:
    if ":" not in text:
        return [float(v) for v in text.split(",")]
    start, stop, step = (float(v) for v in text.split(":"))
    return list(np.arange(start, stop + 1e-9, step))


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--size-mm", type=float, default=40.0, help="prism across flats (mm)")
    parser.add_argument("--x-mm", default="10", help="x values (mm): a,b,c or start:stop:step")
    parser.add_argument("--y-mm", default="-12.5:25:6.25", help="y values (mm), as --x-mm")
    parser.add_argument("--z-mm", type=float, default=70.0)
    args = parser.parse_args(argv)
    warnings.filterwarnings("ignore", message="Attach conflict")
    print(f"{args.size_mm:g} mm prism: worst fingertip miss (mm) per finger " + " ".join(FINGERS))
    for y in _values_mm(args.y_mm):
        for x in _values_mm(args.x_mm):
            miss = worst_miss_m(args.size_mm / 1e3, (x / 1e3, y / 1e3, args.z_mm / 1e3))
            print(f"x {x:6.2f} y {y:6.2f}: " + " ".join(f"{v * 1e3:5.1f}" for v in miss), flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
