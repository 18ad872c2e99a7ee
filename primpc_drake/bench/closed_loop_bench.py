"""``primpc bench closed-loop``: the rotation closed loop's real-time factor per twin.

Run: ``primpc bench closed-loop [--seconds 2] [--samples 350] [--repeats 1] [--twin ...]``.
The rotation task (defaults, simulated 38 ms latency, loggers on, no run folder) for
``--seconds`` simulated seconds with each twin, round robin over ``--repeats``, in one
process: ``baseline`` (the scene's own settings,
``scenes.perturb.BASELINE_TWIN_SETTINGS``), ``default`` (``TwinConfig()``) and any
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
from typing import TYPE_CHECKING

from primpc_drake.core.machine import machine_line

if TYPE_CHECKING:
    from primpc_drake.config.simulation import TwinConfig


@dataclasses.dataclass(frozen=True)
class ClosedLoopBenchOptions:
    """``seconds``: simulated seconds per loop; ``samples``: rollouts per update N;
    ``threads``: planner threads (0: all cores); ``repeats``: loops per twin (median);
    ``twins``: named ``TwinConfig``s measured after ``baseline`` and ``default``."""

    seconds: float = 2.0
    samples: int = 350
    threads: int = 0
    seed: int = 0
    repeats: int = 1
    twins: dict[str, TwinConfig] = dataclasses.field(default_factory=dict)


def run_loop(config) -> dict[str, float]:
    """One closed loop of ``config`` (a SimulationConfig): wall and CPU seconds, planner
    updates and the object's final turn about its axis (deg)."""
    from pydrake.systems.analysis import Simulator

    from primpc_drake.core.quaternions import unwrapped_heading
    from primpc_drake.diagrams.simulation import build_simulation_diagram
    from primpc_drake.systems.mujoco_plant import free_joint_addresses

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


def run_closed_loop_bench(options: ClosedLoopBenchOptions) -> int:
    """Print the table: one row per twin, medians over the repeats."""
    from primpc_drake.config.simulation import ControllerConfig, PlannerSettings, SimulationConfig, TwinConfig
    from primpc_drake.scenes.perturb import BASELINE_TWIN_SETTINGS

    threads = options.threads or (os.cpu_count() or 1)
    twins = {"baseline": TwinConfig(**BASELINE_TWIN_SETTINGS), "default": TwinConfig(), **options.twins}
    base = SimulationConfig(
        task="rotation",
        duration_s=options.seconds,
        seed=options.seed,
        controller=ControllerConfig(planner=PlannerSettings(num_samples=options.samples, nthread=threads)),
    )
    runs: dict[str, list[dict[str, float]]] = {name: [] for name in twins}
    for _ in range(options.repeats):
        for name, twin in twins.items():  # round robin: machine load hits all alike
            runs[name].append(run_loop(dataclasses.replace(base, twin=twin)))
    print(machine_line())
    print(
        f"rotation closed loop, simulated latency 38 ms, N = {options.samples}, {threads} planner threads, "
        f"{options.seconds:g} sim s, seed {options.seed}, median of {options.repeats}"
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
            f"| {name} | {wall:.1f} | {cpu:.1f} | {options.seconds / wall:.4f} | {options.seconds / cpu:.4f} | "
            f"{first[0] / wall:.2f} | {cpu / first[1]:.2f} | {results[0]['updates']} | {turns} |"
        )
    return 0
