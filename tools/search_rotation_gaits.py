"""Random search for scripted finger gaits that turn the 40 mm prism when replayed open loop.

    python tools/search_rotation_gaits.py [--gaits 380] [--seed 0] [--out runs/gait_search.json]

Screens ``--gaits`` random gaits (``primitives.gait_search.random_gait``) for
``--screen-s`` (12 s) at the nominal scene, replays the ``--validate`` (30) best for
``--validate-s`` (24 s) at nominal friction and mass and with friction x0.7 / x1.3 and
mass x1.5, and ranks them by the slowest of those four rates
(a drop or > 20 mm median drift disqualifies). Prints the ranking with ``GaitConfig``
literals ready for ``tools/make_rotation_primitive.py`` and writes it as JSON.
Deterministic; about 5 min on one core.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import pathlib
import warnings

from primpc_drake.primitives.gait_search import SearchConfig, gait_literal, search_gaits
from primpc_drake.primitives.rotation_primitive import PRIMITIVE_OFFSET_M
from primpc_drake.scenes.hand_scene import HandSceneConfig


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--gaits", type=int, default=SearchConfig.num_gaits)
    parser.add_argument("--seed", type=int, default=SearchConfig.seed)
    parser.add_argument("--validate", type=int, default=SearchConfig.num_validated)
    parser.add_argument("--screen-s", type=float, default=SearchConfig.screen_s, help="seconds each gait is screened")
    parser.add_argument("--validate-s", type=float, default=SearchConfig.validate_s, help="seconds of each replay")
    parser.add_argument("--out", type=pathlib.Path, default=pathlib.Path("runs/gait_search.json"))
    args = parser.parse_args(argv)
    warnings.filterwarnings("ignore", message="Attach conflict")
    config = SearchConfig(
        num_gaits=args.gaits,
        seed=args.seed,
        num_validated=args.validate,
        screen_s=args.screen_s,
        validate_s=args.validate_s,
    )
    ranked = search_gaits(HandSceneConfig(object_af_m=0.040, object_offset_m=PRIMITIVE_OFFSET_M), config)
    rows = []
    for rank, r in enumerate(ranked):
        rates = [round(v.rate_deg_s, 1) for v in r.validation]
        print(
            f"{rank:2d} robust {r.robust_rate_deg_s:6.1f} deg/s"
            f"{'' if r.qualified else ' (disqualified)'}  (nominal, mu x0.7, mu x1.3, m x1.5: {rates})  "
            f"{gait_literal(r.gait)}"
        )
        rows.append(
            {
                "gait": dataclasses.asdict(r.gait),
                "literal": gait_literal(r.gait),
                "robust_rate_deg_s": r.robust_rate_deg_s if r.qualified else None,
                "screen": dataclasses.asdict(r.screen),
                "validation": [dataclasses.asdict(v) for v in r.validation],
            }
        )
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps({"config": dataclasses.asdict(config), "ranked": rows}, indent=1))
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
