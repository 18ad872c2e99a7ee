"""The flags ``primpc sim`` and ``primpc hardware`` share, and how they change a run's
config (a ``config.simulation.RunConfig``: both commands' configs are one)."""

from __future__ import annotations

import argparse
import dataclasses
import sys

from primpc_drake.core.typed_values import parse_key_values
from primpc_drake.planning.optimizers import optimizer_config, optimizer_names


def add_run_arguments(
    parser: argparse.ArgumentParser, *, default_seconds: float, timing_choices: list[str], timing_help: str
) -> None:
    """``--seconds --samples --seed --threads --optimizer --timing --option``."""
    parser.add_argument(
        "--seconds", type=float, default=None, help=f"duration in s (default: config, {default_seconds:g})"
    )
    parser.add_argument("--samples", type=int, default=None, help="rollouts per planner update N (default 350)")
    parser.add_argument("--seed", type=int, default=None, help="seed of the planner and sensor noise (default 0)")
    parser.add_argument("--threads", type=int, default=None, help="planner threads (default: all cores)")
    parser.add_argument(
        "--optimizer",
        choices=optimizer_names(),
        default=None,
        help="sampling optimiser with its default settings (default: config, cem); tune it in "
        "YAML: controller.planner.optimizer: !MppiConfig {temperature: 0.1}",
    )
    parser.add_argument("--timing", choices=timing_choices, default=None, help=timing_help)
    parser.add_argument(
        "--option",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="task option (repeatable), e.g. --option action_space=joint --option w_pos=5000",
    )


def apply_run_arguments(config, args: argparse.Namespace):
    """``config`` with the flags of :func:`add_run_arguments` (and a ``task``) that were given."""
    controller = config.controller
    planner, mpc = controller.planner, controller.mpc
    if args.samples is not None:
        planner = dataclasses.replace(planner, num_samples=args.samples)
    if args.threads is not None:
        planner = dataclasses.replace(planner, nthread=args.threads)
    if args.optimizer:
        planner = dataclasses.replace(planner, optimizer=optimizer_config(args.optimizer))
    if args.timing:
        mpc = dataclasses.replace(mpc, timing=args.timing)
    replace = {"controller": dataclasses.replace(controller, planner=planner, mpc=mpc)}
    if getattr(args, "task", None) is not None:
        replace["task"] = args.task
    if args.seconds is not None:
        replace["duration_s"] = args.seconds
    if args.seed is not None:
        replace["seed"] = args.seed
    if args.option:
        replace["task_options"] = {**dict(config.task_options), **parse_key_values(args.option, "--option")}
    return dataclasses.replace(config, **replace)


def add_meshcat_arguments(parser: argparse.ArgumentParser) -> None:
    """``--meshcat`` and ``--meshcat-port`` on a ``primpc sim`` / ``primpc hardware`` parser."""
    parser.add_argument(
        "--meshcat",
        action="store_true",
        help="show the run live in Meshcat (localhost; URL printed) with sliders for N, the task's "
        "cost weights and std floors, and a Stop button; config.yaml gets the final values",
    )
    parser.add_argument(
        "--meshcat-port",
        type=int,
        default=None,
        metavar="PORT",
        help="port of the --meshcat server (implies --meshcat; default: first free from 7000)",
    )


def live_meshcat_from_args(args):
    """The Meshcat server ``--meshcat`` / ``--meshcat-port`` ask for, or None."""
    port = getattr(args, "meshcat_port", None)
    if not getattr(args, "meshcat", False) and port is None:
        return None
    if getattr(args, "timing", None) == "off":
        print(
            "live view: --timing off plans nothing, so it shows the plant without sliders or a prediction",
            file=sys.stderr,
        )
    from primpc_drake.run.live_meshcat import start_meshcat

    return start_meshcat(port)
