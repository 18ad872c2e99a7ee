"""How well the planner's twin predicts the plant, at 2 / 5 / 10 ms, on one run folder
(``run.twin_gap``; ``primpc bench twin`` is the general command)::

    python docs/log/probes/twin_replay_gap.py RUN_DIR [--window 0.5] [--every 0.25]
"""

from __future__ import annotations

import argparse
import dataclasses

from primpc_drake.config.simulation import load_simulation_config
from primpc_drake.run.twin_gap import twin_replay_gap


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run_dir")
    parser.add_argument("--window", type=float, default=0.5)
    parser.add_argument("--every", type=float, default=0.25)
    args = parser.parse_args(argv)
    twin = load_simulation_config(f"{args.run_dir}/config.yaml").twin
    for dt in (0.002, 0.005, 0.01):
        gap = twin_replay_gap(
            args.run_dir, dataclasses.replace(twin, timestep_s=dt), window_s=args.window, every_s=args.every
        ).summary()
        print(
            f"timestep {dt * 1e3:.0f} ms: {gap['windows']} windows, turn error median "
            f"{gap['twist_error_deg_median']:.2f} deg (p90 {gap['twist_error_deg_p90']:.2f}), position error "
            f"median {1e3 * gap['position_error_m_median']:.2f} mm (p90 {1e3 * gap['position_error_m_p90']:.2f})"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
