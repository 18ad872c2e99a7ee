"""``primpc hardware``: the hardware diagram on the hand (or its emulator), from the
command line; ``sim.hardware_run`` runs it and reports."""

from __future__ import annotations

import argparse
import dataclasses
import json
import pathlib
import sys

from primpc_drake.cli.run_arguments import add_run_arguments, apply_run_arguments
from primpc_drake.sim.hardware_run import format_report, run_hardware
from primpc_drake.sim.live_meshcat import add_meshcat_arguments, live_meshcat_from_args

# The emulator shares this process (and its GIL) with the driver thread, the planner
# worker and the Simulator; the real hand's 10 ms watchdog would fire on its stalls.
EMULATE_POSITION_TIMEOUT_MS = 50.0


def _config_from_args(args: argparse.Namespace):
    from primpc_drake.diagrams.config import check_task_selection
    from primpc_drake.diagrams.hardware import HardwareConfig, emulation_config, load_hardware_config

    config = load_hardware_config(args.config) if args.config else HardwareConfig()
    config = apply_run_arguments(config, args)
    if args.emulate:
        config = emulation_config(config)
    timeout_ms = args.position_timeout_ms
    if timeout_ms is None and args.emulate:
        timeout_ms = EMULATE_POSITION_TIMEOUT_MS
    if timeout_ms is not None:
        safety = dataclasses.replace(config.driver.safety, position_timeout_s=timeout_ms / 1000.0)
        config = dataclasses.replace(config, driver=dataclasses.replace(config.driver, safety=safety))
    if args.object_pose:
        config = dataclasses.replace(
            config, object_pose=dataclasses.replace(config.object_pose, source=args.object_pose)
        )
    check_task_selection(config)
    return config


def _hardware(args: argparse.Namespace) -> int:
    from primpc_drake.core.paths import check_output_file

    if args.json is not None:  # before the hand is driven: a run's metrics must have somewhere to go
        check_output_file(args.json, "--json")
    config = _config_from_args(args)
    if not args.emulate:
        print(
            f"driving the hand on CAN {config.driver.bus.interface}:{config.driver.bus.channel} "
            f"(no emulator; pass --emulate for the fake hand)",
            file=sys.stderr,
        )
    result = run_hardware(config, emulate=args.emulate, meshcat=live_meshcat_from_args(args))
    print(format_report(result.metrics, args.emulate))
    if args.json is not None:
        path = pathlib.Path(args.json)
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps(result.metrics, indent=2, default=str))
        print(f"metrics: {path}")
    return {"completed": 0, "stopped": 0, "faulted": 1, "interrupted": 130}[result.status]


def add_hardware_parser(subparsers) -> argparse.ArgumentParser:
    """Register ``primpc hardware [--emulate] [--seconds S] [--samples N] ...``."""
    parser = subparsers.add_parser(
        "hardware",
        help="run the controller on the Allegro hand (or its emulator) at real-time rate",
        description="The hardware diagram (Allegro driver + pose source + the simulation's controller subdiagram, "
        "MPC in real-time mode) under Drake's Simulator at real-time rate 1; reports command rate, "
        "jitter, frames lost and tracking error.",
    )
    parser.add_argument(
        "--emulate", action="store_true", help="run against the emulated hand (virtual CAN) with a fake mocap stream"
    )
    add_run_arguments(
        parser,
        default_seconds=5.0,
        timing_choices=["realtime", "off"],
        timing_help="MPC timing: real-time worker (default) or no planning (hold the keyframe)",
    )
    parser.add_argument("--task", default=None, help="task (default: config, hold)")
    parser.add_argument("--config", default=None, help="HardwareConfig YAML (see primpc_drake/diagrams/hardware.py)")
    parser.add_argument(
        "--position-timeout-ms",
        type=float,
        default=None,
        help=f"driver position watchdog (default: {EMULATE_POSITION_TIMEOUT_MS:g} with --emulate, "
        "else the config's 10)",
    )
    parser.add_argument(
        "--object-pose",
        choices=["mocap", "fake_udp", "constant"],
        default=None,
        help="object pose source (--emulate default: fake_udp)",
    )
    parser.add_argument("--json", default=None, help="also write the metrics as JSON to this file")
    add_meshcat_arguments(parser)
    parser.set_defaults(func=_hardware)
    return parser
