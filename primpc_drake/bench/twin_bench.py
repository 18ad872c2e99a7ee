"""How well, and at what cost, twins predict the plant on logged runs (``run.twin_gap``).

Run: ``primpc bench twin RUN_DIR [RUN_DIR ...] [--twin NAME=KEY:VALUE,...] [--repeats 5]``.
For each run folder, each twin replays the logged windows (round robin, ``--repeats``
times): the median and 90th percentile of the error in the object's turn (deg) and end
position (mm), and what one twin step costs per MuJoCo timer stage (us, one thread,
median over the repeats), also per simulated second (a twin at twice the timestep takes
half the steps). Twins: ``baseline`` (the scene's own settings,
``scenes.perturb.BASELINE_TWIN_SETTINGS``) and ``default`` (``TwinConfig()``), plus any
``--twin`` given (fields of ``TwinConfig`` over the defaults, e.g.
``--twin dt15=timestep_s:0.015,impratio:3``), or the run's own with ``--run-twin``.
Not a test: it asserts nothing.
"""

from __future__ import annotations

import dataclasses
from typing import TYPE_CHECKING

from primpc_drake.core.machine import machine_line

if TYPE_CHECKING:
    from primpc_drake.config.simulation import TwinConfig

COLUMNS = ("step", "pos_collision", "col_broad", "col_narrow", "constraint")


@dataclasses.dataclass(frozen=True)
class TwinBenchOptions:
    """``runs``: ``primpc sim`` run folders; ``twins``: named ``TwinConfig``s measured after
    ``baseline`` (unless ``baseline`` is False) and ``default``; ``run_twin``: also each
    run's own twin; ``timestep_ms``: every twin at this timestep; ``repeats``: cost
    timings per median; ``stages``: also every MuJoCo timer stage; ``window_s`` /
    ``every_s``: the replayed windows' length and spacing."""

    runs: tuple[str, ...]
    twins: dict[str, TwinConfig] = dataclasses.field(default_factory=dict)
    run_twin: bool = False
    baseline: bool = True
    timestep_ms: float | None = None
    repeats: int = 5
    stages: bool = False
    window_s: float = 0.5
    every_s: float = 0.25


def run_twin_bench(options: TwinBenchOptions) -> int:
    """Print the table: one row per run and twin, then (``stages``) the timer stages."""
    from primpc_drake.config.simulation import TwinConfig
    from primpc_drake.run.run_folder import read_run_folder
    from primpc_drake.run.twin_gap import STAGES, compare_twins
    from primpc_drake.scenes.perturb import BASELINE_TWIN_SETTINGS

    default = TwinConfig()
    extra = dict(options.twins)
    folders = {run: read_run_folder(run) for run in options.runs}
    print(
        f"# twin replay gap and step cost, {options.window_s:g} s windows every {options.every_s:g} s\n{machine_line()}"
    )
    print(
        "cost: the windows as one single-threaded mujoco.rollout batch; CPU us per step (thread CPU time) and "
        f"MuJoCo's timer per stage (wall, us per step), medians of {options.repeats} round-robin repeats"
    )
    print(
        "| run | twin | dt (ms) | windows | turn error median / p90 (deg) | position error median / p90 (mm) "
        "| contacts/step | CPU us/step median / min | "
        + " | ".join(f"timer {c} (us)" for c in COLUMNS)
        + " | CPU per simulated s vs first |"
    )
    print("|" + "---|" * (9 + len(COLUMNS)))
    stage_rows = []
    for run in options.runs:
        twins = {"baseline": dataclasses.replace(default, **BASELINE_TWIN_SETTINGS)} if options.baseline else {}
        twins["default"] = default
        if options.run_twin:
            twins["run's own"] = folders[run].config.twin
        twins.update(extra)
        if options.timestep_ms is not None:
            twins = {k: dataclasses.replace(t, timestep_s=options.timestep_ms / 1e3) for k, t in twins.items()}
        gaps = compare_twins(run, twins, repeats=options.repeats, window_s=options.window_s, every_s=options.every_s)
        first = None
        for name, result in gaps.items():
            gap, summary = result.gap, result.gap.summary()
            first = result.cpu_us_per_simulated_s if first is None else first
            print(
                f"| {run} | {name} | {gap.timestep_s * 1e3:g} | {summary['windows']} | "
                f"{summary['twist_error_deg_median']:.2f} / {summary['twist_error_deg_p90']:.2f} | "
                f"{1e3 * summary['position_error_m_median']:.2f} / {1e3 * summary['position_error_m_p90']:.2f} | "
                f"{gap.contacts_per_step:.1f} | {result.cpu_us_per_step:.1f} / {result.cpu_us_per_step_min:.1f} | "
                + " | ".join(f"{result.stage_us[c]:.1f}" for c in COLUMNS)
                + f" | {result.cpu_us_per_simulated_s / first:.2f} |"
            )
        if options.stages:
            stage_rows.append((run, gaps))
    if options.stages:
        print("\nMuJoCo timer per stage, us per step (wall clock, median over the repeats):")
        print("| run | twin | " + " | ".join(STAGES) + " |")
        print("|" + "---|" * (2 + len(STAGES)))
        for run, gaps in stage_rows:
            for name, result in gaps.items():
                print(f"| {run} | {name} | " + " | ".join(f"{result.stage_us[s]:.1f}" for s in STAGES) + " |")
    return 0
