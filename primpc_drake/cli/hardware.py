"""``primpc hardware``: the controller on the hand (or its emulator), from the command
line; ``run.hardware_run`` runs it and reports.

This process is the controller and speaks LCM to the driver processes. With
``--emulate`` it first starts ``primpc driver emulator`` (``--fault KIND@TIME`` passed
on) and ``primpc driver allegro`` as child processes and stops them all at the end, on
Ctrl-C or on a fault (the config's whole ``driver`` block goes to the driver child);
without it the drivers must already run (``primpc driver allegro`` on the rig, with its
own ``--config``) and a ``driver`` block here is refused. ``--meshcat`` shows the
controller's estimate live, with the planner's sliders and a Stop button. A run whose
state estimate never became valid (no object pose arrived) exits 1.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import pathlib
import sys

from primpc_drake.cli.run_arguments import (
    add_meshcat_arguments,
    add_run_arguments,
    apply_run_arguments,
    live_meshcat_from_args,
)
from primpc_drake.run.hardware_run import EXIT_CODES


def _config_from_args(args: argparse.Namespace):
    from primpc_drake.config.hardware import HardwareConfig, emulation_config, load_hardware_config
    from primpc_drake.config.simulation import check_task_selection

    config = load_hardware_config(args.config) if args.config else HardwareConfig()
    config = apply_run_arguments(config, args)
    if args.emulate:
        config = emulation_config(config)
    if args.position_timeout_ms is not None:
        safety = dataclasses.replace(config.driver.safety, position_timeout_s=args.position_timeout_ms / 1000.0)
        config = dataclasses.replace(config, driver=dataclasses.replace(config.driver, safety=safety))
    if args.object_pose:
        config = dataclasses.replace(
            config, object_pose=dataclasses.replace(config.object_pose, source=args.object_pose)
        )
    check_task_selection(config)
    return config


def _hardware(args: argparse.Namespace) -> int:
    from primpc_drake.core.paths import check_output_file
    from primpc_drake.run.hardware_run import check_driver_block_reaches_driver, format_report, run_hardware

    if args.json is not None:  # before the hand is driven: a run's metrics must have somewhere to go
        check_output_file(args.json, "--json")
    if args.lcm_url is not None:
        from primpc_drake.hardware.transport.addresses import parse_lcm_url

        parse_lcm_url(args.lcm_url, "--lcm-url")
    if not (isinstance(args.rt_priority, int) and 0 <= args.rt_priority <= 99):
        raise ValueError(f"--rt-priority must be 0..99, got {args.rt_priority}")
    if args.fault and not args.emulate:
        raise ValueError("--fault needs --emulate (faults are injected by the emulated hand)")
    if args.fault:
        from primpc_drake.hardware.allegro.emulator_process import parse_fault

        for fault in args.fault:
            parse_fault(fault)
    config = _config_from_args(args)
    if not args.emulate:
        check_driver_block_reaches_driver(config)
    meshcat = live_meshcat_from_args(args)  # last check before anything runs: the port may be taken
    if not args.emulate:
        print(
            f"controller on LCM {args.lcm_url or 'udpm://239.255.76.67:7667?ttl=0'}: expects `primpc driver "
            f"allegro` running (object pose: {config.object_pose.source})",
            file=sys.stderr,
        )
    result = run_hardware(
        config,
        emulate=args.emulate,
        lcm_url=args.lcm_url,
        faults=tuple(args.fault),
        rt_priority=args.rt_priority,
        meshcat=meshcat,
    )
    print(format_report(result.metrics))
    _write_metrics(args.json, result.metrics)
    return EXIT_CODES[result.status]


def _write_metrics(json_path, metrics: dict) -> None:
    if json_path is not None:
        path = pathlib.Path(json_path)
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps(metrics, indent=2, default=str))
        print(f"metrics: {path}")


def add_hardware_parser(subparsers) -> argparse.ArgumentParser:
    """Register ``primpc hardware [--emulate] [--seconds S] [--samples N] ...``."""
    parser = subparsers.add_parser(
        "hardware",
        help="run the controller on the Allegro hand (or its emulator) at real-time rate",
        description="The hardware diagram (the simulation's controller subdiagram, MPC in real-time mode, on LCM to "
        "the driver processes) under Drake's Simulator at real-time rate 1; reports the status link, planner, "
        "tracking error and the driver's command-period jitter.",
    )
    parser.add_argument(
        "--emulate",
        action="store_true",
        help="start the emulated hand and the Allegro driver as child processes, with a fake mocap stream",
    )
    add_run_arguments(
        parser,
        default_seconds=5.0,
        timing_choices=["realtime", "off"],
        timing_help="MPC timing: real-time worker (default) or no planning (hold the keyframe)",
    )
    parser.add_argument("--task", default=None, help="task (default: config, hold)")
    parser.add_argument("--config", default=None, help="HardwareConfig YAML (see primpc_drake/config/hardware.py)")
    parser.add_argument(
        "--position-timeout-ms",
        type=float,
        default=None,
        help="with --emulate: the driver's position watchdog (default: the config's, 10)",
    )
    parser.add_argument(
        "--object-pose",
        choices=["mocap", "fake_udp", "constant", "lcm"],
        default=None,
        help="object pose source (--emulate default: fake_udp; lcm: from `primpc driver mocap`, which "
        "--emulate then starts with a fixed pose)",
    )
    parser.add_argument("--json", default=None, help="also write the metrics as JSON to this file")
    parser.add_argument(
        "--fault",
        action="append",
        default=[],
        metavar="KIND@TIME",
        help="with --emulate: the emulated hand injects KIND at TIME s after its stream starts "
        "(kinds: see `primpc driver emulator --help`)",
    )
    parser.add_argument(
        "--lcm-url", default=None, help="LCM URL of the drivers (default: Drake's; private with --emulate)"
    )
    parser.add_argument(
        "--rt-priority",
        type=int,
        default=50,
        help="with --emulate: SCHED_FIFO priority of the emulator and driver processes (default 50; needs root, "
        "else normal scheduling; 0: off)",
    )
    add_meshcat_arguments(parser)
    parser.set_defaults(func=_hardware)
    return parser
