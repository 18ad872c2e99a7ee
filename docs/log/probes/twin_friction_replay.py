"""How well twins that believe other object frictions predict a logged run, window by
window from ``--start-s`` (docs/log/2026-12-18-rotation-robustness.md: the moments before a slippery plant's
drop): per twin friction factor, the prism's predicted end-position error (mm) of each
``--window-s`` open-loop replay (``run.twin_gap``), and their median over the windows that
end by ``--until-s``.

    python docs/log/probes/twin_friction_replay.py RUN_DIR --start-s 2.0 --until-s 2.9 [--frictions 1.0,0.7,0.5]
"""

from __future__ import annotations

import argparse
import dataclasses

import numpy as np

from primpc_drake.config.simulation import load_simulation_config
from primpc_drake.run.twin_gap import twin_replay_gap
from primpc_drake.tasks.registry import get_task


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run_dir")
    parser.add_argument("--start-s", type=float, required=True)
    parser.add_argument("--until-s", type=float, required=True, help="last window end (s)")
    parser.add_argument("--window-s", type=float, default=0.3)
    parser.add_argument("--every-s", type=float, default=0.1)
    parser.add_argument("--frictions", default="1.0,0.7,0.5", help="twin friction factors (times the run's twin)")
    args = parser.parse_args(argv)
    config = load_simulation_config(f"{args.run_dir}/config.yaml")
    twin, believed = config.twin, get_task(config.task).twin_friction(config.twin.friction_scale)
    windows = int(np.floor((args.until_s - args.window_s - args.start_s) / args.every_s + 1e-9)) + 1
    if windows < 1:
        raise SystemExit(f"--until-s {args.until_s} leaves no {args.window_s} s window after --start-s {args.start_s}")
    for factor in (float(f) for f in args.frictions.split(",")):
        gap = twin_replay_gap(
            args.run_dir,
            dataclasses.replace(twin, friction_scale=believed * factor),
            window_s=args.window_s,
            every_s=args.every_s,
            start_s=args.start_s,
        )
        errors_mm = 1e3 * gap.position_error_m[:windows]
        print(
            f"twin friction x{factor:g}: end-position error per window {np.round(errors_mm, 1).tolist()} mm, "
            f"median {np.median(errors_mm):.1f} mm"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
