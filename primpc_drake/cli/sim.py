"""``primpc sim <task>`` and ``primpc diagram``. Each handler is set as ``func`` on its
parser and returns the exit status."""

from __future__ import annotations

import argparse
import dataclasses
import datetime
import pathlib
import sys

from primpc_drake.cli.arguments import bounded_int
from primpc_drake.cli.run_arguments import add_run_arguments, apply_run_arguments


def _config_from_args(args: argparse.Namespace):
    from primpc_drake.config.simulation import SimulationConfig, check_task_selection, load_simulation_config

    config = load_simulation_config(args.config) if args.config else SimulationConfig()
    if hasattr(args, "samples"):  # primpc sim; primpc diagram takes only --task and --config
        config = apply_run_arguments(config, args)
    elif args.task is not None:
        config = dataclasses.replace(config, task=args.task)
    if getattr(args, "no_replay", False) or getattr(args, "no_plots", False):
        config = dataclasses.replace(
            config,
            logging=dataclasses.replace(
                config.logging,
                replay=config.logging.replay and not args.no_replay,
                plots=config.logging.plots and not args.no_plots,
            ),
        )
    check_task_selection(config)
    return config


def _sim(args: argparse.Namespace) -> int:
    from primpc_drake.cli.run_arguments import live_meshcat_from_args
    from primpc_drake.core.paths import check_output_dir
    from primpc_drake.run.run_folder import RUN_FOLDER_ENTRIES
    from primpc_drake.run.simulation_run import run_simulation

    config = _config_from_args(args)
    out = (
        pathlib.Path(args.out)
        if args.out is not None
        else pathlib.Path("runs") / (f"{config.task}-{datetime.datetime.now().strftime('%Y%m%d-%H%M%S')}")
    )
    check_output_dir(out, "--out", "run", entries=RUN_FOLDER_ENTRIES)  # a folder of the user's files is refused
    meshcat = live_meshcat_from_args(args)
    result = run_simulation(config, out, progress=not args.quiet, meshcat=meshcat)
    print(_summary(result, config.task))
    print(f"run folder: {result.out_dir}")
    return 130 if result.status == "interrupted" else 0


def _summary(result, task: str) -> str:
    """The line a run ends with: how it went, in the task's own terms (``TaskEntry.summary``)."""
    from primpc_drake.run.metrics import run_summary
    from primpc_drake.tasks.registry import get_task

    metrics = {**result.metrics, "status": result.status, "simulated_s": result.simulated_s, "wall_s": result.wall_s}
    return run_summary(metrics, get_task(task).summary)


def _diagram(args: argparse.Namespace) -> int:
    from primpc_drake.core.paths import check_output_file
    from primpc_drake.diagrams.graphviz import write_diagram_graphviz
    from primpc_drake.diagrams.simulation import build_simulation_diagram

    check_output_file(args.out, "--out")
    config = _config_from_args(args)
    sim = build_simulation_diagram(config)
    try:
        path, message = write_diagram_graphviz(sim.diagram, args.out, max_depth=args.depth)
    finally:
        sim.close()
    print(message, file=sys.stderr if path.suffix == ".dot" and not str(args.out).endswith(".dot") else sys.stdout)
    return 0


def add_sim_parser(subparsers) -> argparse.ArgumentParser:
    """Register ``primpc sim <task>``."""
    from primpc_drake.cli.run_arguments import add_meshcat_arguments
    from primpc_drake.tasks.registry import task_names

    parser = subparsers.add_parser(
        "sim",
        help="run the closed loop in simulation and write a run folder",
        description="Closed-loop simulation (MuJoCo plant, Drake diagram) as fast as possible; writes signals, "
        "metrics, plots and a Meshcat replay into a run folder.",
    )
    parser.add_argument("task", choices=task_names(), help="task to run")
    add_run_arguments(
        parser,
        default_seconds=2.0,
        timing_choices=["simulated", "realtime", "off"],
        timing_help="MPC timing: simulated latency (deterministic), real-time worker, or no planning",
    )
    parser.add_argument(
        "--config",
        default=None,
        help="SimulationConfig YAML (primpc_drake/config/simulation.py); the TASK argument replaces the file's task",
    )
    parser.add_argument("--out", default=None, help="run folder (default runs/<task>-<date>-<time>)")
    parser.add_argument("--no-replay", action="store_true", help="skip the Meshcat replay HTML")
    parser.add_argument("--no-plots", action="store_true", help="skip the PNG plots")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")
    add_meshcat_arguments(parser)
    parser.set_defaults(func=_sim)
    return parser


def add_diagram_parser(subparsers) -> argparse.ArgumentParser:
    """Register ``primpc diagram --out FILE``."""
    parser = subparsers.add_parser(
        "diagram", help="write the graphviz of the simulation diagram (SVG, or .dot without graphviz)"
    )
    parser.add_argument("--out", required=True, help="output file (.svg/.png/.pdf rendered with dot; .dot text)")
    parser.add_argument("--task", default=None, help="task whose diagram to draw (default: config, hold)")
    parser.add_argument("--config", default=None, help="SimulationConfig YAML")
    parser.add_argument("--depth", type=bounded_int(0, 20), default=2, help="subdiagram depth to expand (default 2)")
    parser.set_defaults(func=_diagram)
    return parser
