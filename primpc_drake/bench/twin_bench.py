"""How well, and at what cost, twins predict the plant on logged runs (``sim.twin_gap``).

Run: ``primpc bench twin RUN_DIR [RUN_DIR ...] [--twin NAME=KEY:VALUE,...] [--repeats 5]``.
For each run folder, each twin replays the logged windows (round robin, ``--repeats``
times): the median and 90th percentile of the error in the object's turn (deg) and end
position (mm), and what one twin step costs per MuJoCo timer stage (us, one thread,
median over the repeats), also per simulated second (a twin at twice the timestep takes
half the steps). Twins: ``baseline`` (the scene's own settings,
``models.perturb.BASELINE_TWIN_SETTINGS``) and ``default`` (``TwinConfig()``), plus any
``--twin`` given (fields of ``TwinConfig`` over the defaults, e.g.
``--twin dt15=timestep_s:0.015,impratio:3``), or the run's own with ``--run-twin``.
Not a test: it asserts nothing.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence

from primpc_drake.bench.machine import machine_line
from primpc_drake.core.arguments import OneLineArgumentParser, bounded_float, bounded_int

COLUMNS = ("step", "pos_collision", "col_broad", "col_narrow", "constraint")


def parse_twin(text: str, base: object) -> tuple[str, object]:
    """``NAME=field:value,field:value`` -> (NAME, ``base`` with those fields replaced).
    Each value is read as the YAML a ``twin:`` block would give it, by the config loader
    itself: typed by the field (a null default, ``friction_scale``, takes a number) and
    checked as a loaded config is."""
    from primpc_drake.core.config_yaml import load_config

    name, sep, body = text.partition("=")
    if not sep or not name:
        raise ValueError(f"--twin expects NAME=field:value,..., got {text!r}")
    fields = {f.name for f in dataclasses.fields(base)}
    lines = []
    for item in filter(None, body.split(",")):
        key, colon, value = item.partition(":")
        if key not in fields:
            raise ValueError(f"--twin {name}: unknown {type(base).__name__} field {key!r}; known: {sorted(fields)}")
        if not colon or not value.strip() or "\n" in value:
            raise ValueError(f"--twin {name}: {key} needs a value ({key}:VALUE), got {item!r}")
        lines.append(f"{key}: {value.strip()}")
    return name, load_config(type(base), data="\n".join(lines) + "\n", defaults=base, source=f"--twin {name}")


def main(argv: Sequence[str] | None = None) -> int:
    from primpc_drake.diagrams.config import TwinConfig
    from primpc_drake.models.perturb import BASELINE_TWIN_SETTINGS
    from primpc_drake.sim.run_folder import read_run_folder
    from primpc_drake.sim.twin_gap import STAGES, compare_twins

    parser = OneLineArgumentParser(prog="primpc bench twin", description=__doc__.splitlines()[0])
    parser.add_argument("runs", nargs="+", help="run folders of primpc sim")
    parser.add_argument(
        "--twin", action="append", default=[], metavar="NAME=KEY:VALUE,...", help="another twin (repeatable)"
    )
    parser.add_argument("--run-twin", action="store_true", help="also the run's own twin (its config.yaml)")
    parser.add_argument("--no-baseline", action="store_true", help="leave out the baseline twin")
    parser.add_argument(
        "--timestep-ms", type=bounded_float(0.1, 50.0), default=None, help="every twin at this timestep"
    )
    parser.add_argument("--repeats", type=bounded_int(1, 1000), default=5, help="cost repeats (median)")
    parser.add_argument("--stages", action="store_true", help="also every MuJoCo timer stage, per twin")
    parser.add_argument("--window-s", type=bounded_float(0.01, 10.0), default=0.5)
    parser.add_argument("--every-s", type=bounded_float(0.01, 10.0), default=0.25)
    args = parser.parse_args(argv)
    default = TwinConfig()
    extra = dict(parse_twin(text, default) for text in args.twin)  # every input checked before any work
    folders = {run: read_run_folder(run) for run in args.runs}
    print(f"# twin replay gap and step cost, {args.window_s:g} s windows every {args.every_s:g} s\n{machine_line()}")
    print(
        "cost: the windows as one single-threaded mujoco.rollout batch; CPU us per step (thread CPU time) and "
        f"MuJoCo's timer per stage (wall, us per step), medians of {args.repeats} round-robin repeats"
    )
    print(
        "| run | twin | dt (ms) | windows | turn error median / p90 (deg) | position error median / p90 (mm) "
        "| contacts/step | CPU us/step median / min | "
        + " | ".join(f"timer {c} (us)" for c in COLUMNS)
        + " | CPU per simulated s vs first |"
    )
    print("|" + "---|" * (9 + len(COLUMNS)))
    stage_rows = []
    for run in args.runs:
        twins = {} if args.no_baseline else {"baseline": dataclasses.replace(default, **BASELINE_TWIN_SETTINGS)}
        twins["default"] = default
        if args.run_twin:
            twins["run's own"] = folders[run].config.twin
        twins.update(extra)
        if args.timestep_ms is not None:
            twins = {k: dataclasses.replace(t, timestep_s=args.timestep_ms / 1e3) for k, t in twins.items()}
        gaps = compare_twins(run, twins, repeats=args.repeats, window_s=args.window_s, every_s=args.every_s)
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
        if args.stages:
            stage_rows.append((run, gaps))
    if args.stages:
        print("\nMuJoCo timer per stage, us per step (wall clock, median over the repeats):")
        print("| run | twin | " + " | ".join(STAGES) + " |")
        print("|" + "---|" * (2 + len(STAGES)))
        for run, gaps in stage_rows:
            for name, result in gaps.items():
                print(f"| {run} | {name} | " + " | ".join(f"{result.stage_us[s]:.1f}" for s in STAGES) + " |")
    return 0
