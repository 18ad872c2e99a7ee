"""How well the twin predicts the plant on logged runs (``sim.twin_gap``).

Run: ``primpc bench twin RUN_DIR [RUN_DIR ...] [--timestep-ms 10] [--window-s 0.5]``. For
each run folder, the run's own twin (or one at ``--timestep-ms`` / ``--solver-iterations``)
replays the logged windows; prints the median and 90th percentile of the error in the
object's turn (deg) and end position (mm). Not a test: it asserts nothing.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence

from primpc_drake.bench.machine import machine_line
from primpc_drake.core.arguments import OneLineArgumentParser, bounded_float, bounded_int


def main(argv: Sequence[str] | None = None) -> int:
    from primpc_drake.diagrams.config import load_simulation_config
    from primpc_drake.sim.twin_gap import twin_replay_gap

    parser = OneLineArgumentParser(prog="primpc bench twin", description=__doc__.splitlines()[0])
    parser.add_argument("runs", nargs="+", help="run folders of primpc sim")
    parser.add_argument(
        "--timestep-ms", type=bounded_float(0.1, 50.0), default=None, help="twin timestep (default: the run's)"
    )
    parser.add_argument("--solver-iterations", type=bounded_int(0, 1000), default=None, help="0: the scene's")
    parser.add_argument("--window-s", type=bounded_float(0.01, 10.0), default=0.5)
    parser.add_argument("--every-s", type=bounded_float(0.01, 10.0), default=0.25)
    args = parser.parse_args(argv)
    print(f"# twin replay gap, {args.window_s:g} s windows every {args.every_s:g} s\n{machine_line()}")
    print("| run | twin dt (ms) | windows | turn error median / p90 (deg) | position error median / p90 (mm) |")
    print("|---|---|---|---|---|")
    for run in args.runs:
        twin = load_simulation_config(f"{run}/config.yaml").twin
        if args.timestep_ms is not None:
            twin = dataclasses.replace(twin, timestep_s=args.timestep_ms / 1e3)
        if args.solver_iterations is not None:
            twin = dataclasses.replace(twin, solver_iterations=args.solver_iterations)
        gap = twin_replay_gap(run, twin, window_s=args.window_s, every_s=args.every_s).summary()
        print(
            f"| {run} | {twin.timestep_s * 1e3:g} | {gap['windows']} | {gap['twist_error_deg_median']:.2f} / "
            f"{gap['twist_error_deg_p90']:.2f} | {1e3 * gap['position_error_m_median']:.2f} / "
            f"{1e3 * gap['position_error_m_p90']:.2f} |"
        )
    return 0
