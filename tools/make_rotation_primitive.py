"""Rebuild the shipped rotation primitives (``primitives.rotation_primitive`` has the how and why):

python tools/make_rotation_primitive.py --gaits searched --cycle --out primpc_drake/data/rotation_gait_40mm.npz
python tools/make_rotation_primitive.py [--out primpc_drake/data/rotation_primitive_40mm.npz]
"""

from __future__ import annotations

import argparse
import pathlib

import numpy as np

from primpc_drake.primitives.io import save_primitive
from primpc_drake.primitives.rotation_primitive import (  # noqa: F401 (tests read the gaits from here)
    CYCLE_GAIT,
    GAITS,
    SEARCHED_GAITS,
    build_rotation_primitive,
)

DEFAULT_OUT = pathlib.Path(__file__).resolve().parents[1] / "primpc_drake" / "data" / "rotation_primitive_40mm.npz"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=pathlib.Path, default=DEFAULT_OUT)
    parser.add_argument("--gamma", type=float, default=0.9)
    parser.add_argument("--gaits", choices=("hand-picked", "searched"), default="hand-picked")
    parser.add_argument(
        "--num-components",
        type=int,
        default=None,
        help="force d (0: from --gamma; default 4 for hand-picked gaits, gamma for searched)",
    )
    parser.add_argument(
        "--cycle", action="store_true", help="also store CYCLE_GAIT's gait cycle (for the rotation option gait_phase)"
    )
    args = parser.parse_args(argv)
    primitive, worst = build_rotation_primitive(args.gaits, args.gamma, args.num_components, args.cycle)
    path = save_primitive(primitive, args.out)
    print(
        f"wrote {path}: d = {primitive.basis.shape[1]} components, explained variance "
        f"{np.round(primitive.explained_variance, 3).tolist()} (sum {primitive.explained_variance.sum():.3f}), "
        f"worst IK error {worst * 1e3:.2f} mm"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
