"""``primpc bench closed-loop``: the rotation closed loop's real-time factor per twin.

Run: ``primpc bench closed-loop [--seconds 2] [--samples 350] [--repeats 1] [--twin ...]``.
The rotation task (defaults, simulated 38 ms latency, loggers on, no run folder) for
``--seconds`` simulated seconds with each twin, round robin over ``--repeats``, in one
process: ``baseline`` (the scene's own settings,
``models.perturb.BASELINE_TWIN_SETTINGS``), ``default`` (``TwinConfig()``) and any
``--twin NAME=field:value,...`` (as ``primpc bench twin``). Prints wall and process CPU
seconds, the real-time factor (simulated s / wall s; and per CPU s, steadier on a shared
machine), each median over repeats, the ratio to the first twin, and the object's turn
(deg) so a faster twin that stops turning shows. Not a test: it asserts nothing.
"""

from __future__ import annotations

import dataclasses
import math
import os
import statistics
import time
from collections.abc import Sequence

from primpc_drake.bench.machine import machine_line
from primpc_drake.core.arguments import OneLineArgumentParser, bounded_float, bounded_int


def run_loop(config) -> dict[str, float]:
    """One closed loop of ``config`` (a SimulationConfig): wall and CPU seconds, planner
    updates and the object's final turn about its axis (deg)."""
    from pydrake.systems.analysis import Simulator

    from primpc_drake.diagrams.simulation import build_simulation_diagram
    from primpc_drake.systems.mujoco_plant import free_joint_addresses
    from primpc_drake.tasks.reorientation import unwrapped_heading

    sim = build_simulation_diagram(config)
    try:
        simulator = Simulator(sim.diagram)
        simulator.Initialize()
        wall, cpu = time.perf_counter(), time.process_time()
        simulator.AdvanceTo(config.duration_s)
        wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
        updates = sim.controller.mpc.update_count
        log = sim.loggers["true_state"].FindLog(simulator.get_context()).data().T
        qadr, _ = free_joint_addresses(sim.plant_model, config.controller.estimator.object_joint)
        turn = math.degrees(float(unwrapped_heading(log[:, 1 + qadr + 3 : 1 + qadr + 7])[-1]))
    finally:
        sim.close()
    return {"wall_s": wall, "cpu_s": cpu, "updates": updates, "turn_deg": turn}


def main(argv: Sequence[str] | None = None) -> int:
    from primpc_drake.bench.twin_bench import parse_twin
    from primpc_drake.diagrams.config import ControllerConfig, PlannerSettings, SimulationConfig, TwinConfig
    from primpc_drake.models.perturb import BASELINE_TWIN_SETTINGS

    parser = OneLineArgumentParser(prog="primpc bench closed-loop", description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=bounded_float(0.05, 3600.0), default=2.0, help="simulated s per loop")
    parser.add_argument("--samples", type=bounded_int(2, 100_000), default=350)
    parser.add_argument("--threads", type=bounded_int(0, 256), default=0, help="planner threads (0: all cores)")
    parser.add_argument("--seed", type=bounded_int(0, 2**31 - 1), default=0)
    parser.add_argument("--repeats", type=bounded_int(1, 100), default=1, help="loops per twin (median)")
    parser.add_argument("--twin", action="append", default=[], metavar="NAME=KEY:VALUE,...")
    args = parser.parse_args(argv)
    threads = args.threads or (os.cpu_count() or 1)
    twins = {"baseline": TwinConfig(**BASELINE_TWIN_SETTINGS), "default": TwinConfig()}
    for text in args.twin:
        name, twin = parse_twin(text, TwinConfig())
        twins[name] = twin
    base = SimulationConfig(
        task="rotation",
        duration_s=args.seconds,
        seed=args.seed,
        controller=ControllerConfig(planner=PlannerSettings(num_samples=args.samples, nthread=threads)),
    )
    runs: dict[str, list[dict[str, float]]] = {name: [] for name in twins}
    for _ in range(args.repeats):
        for name, twin in twins.items():  # round robin: machine load hits all alike
            runs[name].append(run_loop(dataclasses.replace(base, twin=twin)))
    print(machine_line())
    print(
        f"rotation closed loop, simulated latency 38 ms, N = {args.samples}, {threads} planner threads, "
        f"{args.seconds:g} sim s, seed {args.seed}, median of {args.repeats}"
    )
    print(
        "| twin | wall (s) | CPU (s) | real-time factor | per CPU s | RTF vs first | CPU vs first "
        "| updates | turn (deg) |"
    )
    print("|---|---|---|---|---|---|---|---|---|")
    first = None
    for name, results in runs.items():
        wall = statistics.median(r["wall_s"] for r in results)
        cpu = statistics.median(r["cpu_s"] for r in results)
        first = first or (wall, cpu)
        turns = " / ".join(f"{r['turn_deg']:.0f}" for r in results)
        print(
            f"| {name} | {wall:.1f} | {cpu:.1f} | {args.seconds / wall:.4f} | {args.seconds / cpu:.4f} | "
            f"{first[0] / wall:.2f} | {cpu / first[1]:.2f} | {results[0]['updates']} | {turns} |"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
