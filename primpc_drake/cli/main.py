"""The ``primpc`` command line."""

from __future__ import annotations

import argparse
import os
import sys
import warnings

from primpc_drake.cli.arguments import OneLineArgumentParser
from primpc_drake.core import stop_signals


def _scene_show(args: argparse.Namespace) -> int:
    from primpc_drake.scenes.summary import scene_summary

    if args.scene == "hand":
        from primpc_drake.scenes.grasp import hand_scene_with_grasp
        from primpc_drake.scenes.hand_scene import HandSceneConfig

        config = HandSceneConfig(object_af_m=args.size_mm / 1e3, timestep_s=args.timestep_ms / 1e3)
        print(scene_summary(hand_scene_with_grasp(config), config.object_af_m))
    else:
        from primpc_drake.scenes.arm_hand_scene import ArmHandSceneConfig, build_arm_hand_model

        config = ArmHandSceneConfig(object_af_m=args.size_mm / 1e3, timestep_s=args.timestep_ms / 1e3)
        print(scene_summary(build_arm_hand_model(config), config.object_af_m))
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = OneLineArgumentParser(
        prog="primpc", description="Primitive-informed sampling-based MPC for multi-fingered hands."
    )
    commands = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    scene = commands.add_parser("scene", help="inspect the MuJoCo scenes")
    scene_commands = scene.add_subparsers(dest="scene_command", required=True, metavar="SUBCOMMAND")
    show = scene_commands.add_parser("show", help="print a scene summary (bodies, joints, actuators, drop contacts)")
    show.add_argument("--scene", choices=["hand", "arm-hand"], default="hand")
    show.add_argument("--size-mm", type=float, default=40.0, help="prism across-flats size in mm (default 40)")
    show.add_argument("--timestep-ms", type=float, default=2.0, help="model timestep in ms (default 2)")
    show.set_defaults(func=_scene_show)

    from primpc_drake.cli.primitives import add_primitives_parser

    add_primitives_parser(commands)

    from primpc_drake.cli.sim import add_diagram_parser, add_sim_parser

    add_sim_parser(commands)
    add_diagram_parser(commands)
    from primpc_drake.cli.hardware import add_hardware_parser

    add_hardware_parser(commands)
    from primpc_drake.cli.driver import add_driver_parser

    add_driver_parser(commands)
    from primpc_drake.cli.campaign import add_campaign_parser

    add_campaign_parser(commands)
    from primpc_drake.cli.bench import add_bench_parser

    add_bench_parser(commands)
    return parser


INTERRUPTED_EXIT = 130  # 128 + SIGINT, what a shell reports for a job stopped by Ctrl-C


def main(argv: list[str] | None = None) -> int:
    """Run ``primpc ARGV``; the exit status: 0 done, 2 refused input, 1 a bug or failed
    trials, 130 interrupted (one line ``primpc: interrupted``)."""
    try:
        with stop_signals.stop_signals_interrupt():
            code = _main(argv)
    except KeyboardInterrupt:  # stopped outside a command's own handling (building, reading, writing)
        code = INTERRUPTED_EXIT
    if stop_signals.received:  # however the command ended once stopped (an import cut short fails as ImportError)
        code = INTERRUPTED_EXIT
    if code == INTERRUPTED_EXIT:  # the same last line whichever part of the command was stopped
        print("primpc: interrupted", file=sys.stderr)
    return code


def _main(argv: list[str] | None) -> int:
    try:
        parser = build_parser()
    except ValueError as exc:  # e.g. a task file in PRIMPC_TASK_FILES that does not import
        print(f"primpc: error: {_one_line(exc)}", file=sys.stderr)
        return 2
    try:
        args = parser.parse_args(argv)
    except (ValueError, OverflowError, TypeError) as exc:  # an argument's own type function gave up
        print(f"primpc: error: {_one_line(exc)}", file=sys.stderr)
        return 2
    except SystemExit as exc:  # a usage error, already printed on one line (--help exits 0 as argparse does)
        if not exc.code:
            raise
        return exc.code if isinstance(exc.code, int) else 2
    # MjSpec.attach warns about option conflicts it resolves the way we want (the
    # scene's own options win); that is not news to a user.
    warnings.filterwarnings("ignore", message="Attach conflict")
    try:
        return int(args.func(args) or 0)
    except SystemExit as exc:  # a library exiting with a message
        if exc.code is not None and not isinstance(exc.code, int):
            print(f"primpc: error: {_one_line(exc.code)}", file=sys.stderr)
        return exc.code if isinstance(exc.code, int) else 2
    except (ValueError, RuntimeError) as exc:
        print(f"primpc: error: {_one_line(exc)}", file=sys.stderr)
        return 2
    except OSError as exc:  # a path the checks could not foresee (a disk filling up, a race)
        where = f"{exc.filename}: " if exc.filename else ""
        print(f"primpc: error: {where}{exc.strerror or exc}", file=sys.stderr)
        return 2
    except Exception as exc:  # noqa: BLE001 -- a bug: one line for the user, the trace on request
        if stop_signals.received:  # not a bug: the interrupt, surfacing as another error (a C extension's import)
            return INTERRUPTED_EXIT
        if os.environ.get("PRIMPC_TRACEBACK"):
            raise
        print(
            f"primpc: internal error: {type(exc).__name__}: {_one_line(exc)} "
            "(set PRIMPC_TRACEBACK=1 for the traceback, and please report it)",
            file=sys.stderr,
        )
        return 1


def _one_line(exc: BaseException) -> str:
    """The message on one line: YAML and scipy errors carry newlines and carets."""
    return " ".join(str(exc).split())


if __name__ == "__main__":
    raise SystemExit(main())
