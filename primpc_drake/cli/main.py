"""The ``primpc`` command line."""

from __future__ import annotations

import argparse
import os
import pathlib
import sys
import warnings

from primpc_drake.core import stop_signals
from primpc_drake.core.arguments import OneLineArgumentParser


def _scene_show(args: argparse.Namespace) -> int:
    from primpc_drake.models.summary import scene_summary

    if args.scene == "hand":
        from primpc_drake.models.grasp import hand_scene_with_grasp
        from primpc_drake.models.hand_scene import HandSceneConfig

        config = HandSceneConfig(object_af_m=args.size_mm / 1e3, timestep_s=args.timestep_ms / 1e3)
        print(scene_summary(hand_scene_with_grasp(config), config.object_af_m))
    else:
        from primpc_drake.models.arm_hand_scene import ArmHandSceneConfig, build_arm_hand_model

        config = ArmHandSceneConfig(object_af_m=args.size_mm / 1e3, timestep_s=args.timestep_ms / 1e3)
        print(scene_summary(build_arm_hand_model(config), config.object_af_m))
    return 0


def _bench(args: argparse.Namespace) -> int:
    if args.what == "scene":
        from primpc_drake.bench.scene_bench import main as bench_main
    elif args.what == "diagram":
        from primpc_drake.bench.diagram_bench import main as bench_main
    elif args.what == "twin":
        from primpc_drake.bench.twin_bench import main as bench_main
    elif args.what == "closed-loop":
        from primpc_drake.bench.closed_loop_bench import main as bench_main
    else:
        from primpc_drake.bench.planner_bench import main as bench_main
    return bench_main(args.rest)


def _primitives_extract(args: argparse.Namespace) -> int:
    from primpc_drake.core.paths import check_output_file
    from primpc_drake.primitives.extraction import ExtractionConfig, extract_primitive
    from primpc_drake.primitives.io import save_primitive
    from primpc_drake.primitives.show import primitive_summary
    from primpc_drake.primitives.sources import load_trajectory_file

    check_output_file(args.out, "--out")
    out = pathlib.Path(args.out)
    if out.suffix != ".npz":  # save_primitive appends it
        out = out.with_suffix(out.suffix + ".npz")
        check_output_file(out, "--out")
    ExtractionConfig(args.gamma)  # gamma named before any work; --components is checked per source below
    if args.components is not None and args.components < (0 if args.gait else 1):
        raise ValueError(f"--components must be an integer >= {0 if args.gait else 1}, got {args.components}")
    if sum(map(bool, (args.files, args.gait, getattr(args, "ninapro", None)))) > 1:
        raise ValueError("primitives extract: give trajectory files, --gait or --ninapro DIR, not several")
    if getattr(args, "ninapro", None):
        from primpc_drake.primitives.ninapro import extract_from_args

        primitive = extract_from_args(args)
        print(primitive_summary(primitive))
        print(f"wrote {out}")
        return 0
    if args.gait:
        from primpc_drake.primitives.rotation_primitive import build_rotation_primitive

        primitive, _ = build_rotation_primitive("hand-picked", args.gamma, args.components)
        path = save_primitive(primitive, out)
        print(primitive_summary(primitive))
        print(f"wrote {path}")
        return 0
    if not args.files:
        raise ValueError("primitives extract: give trajectory files (.csv/.npy), --gait or --ninapro DIR")
    from primpc_drake.models.grasp import hand_scene_with_grasp
    from primpc_drake.models.hand_scene import HandSceneConfig
    from primpc_drake.primitives.ninapro import ALLEGRO_ACTUATORS

    extraction = ExtractionConfig(args.gamma, args.components)
    trajectories = [load_trajectory_file(f, len(ALLEGRO_ACTUATORS)) for f in args.files]  # before the scene
    model = hand_scene_with_grasp(HandSceneConfig())
    names = [model.actuator(i).name for i in range(model.nu)]
    primitive = extract_primitive(
        trajectories,
        names,
        extraction,
        metadata={"source": "trajectory files", "files": [str(f) for f in args.files], "name": args.name},
    )
    path = save_primitive(primitive, args.out)
    print(primitive_summary(primitive))
    print(f"wrote {path}")
    return 0


def _primitives_show(args: argparse.Namespace) -> int:
    from primpc_drake.core.paths import check_output_file
    from primpc_drake.primitives.io import load_primitive
    from primpc_drake.primitives.show import plot_primitive, primitive_summary

    primitive = load_primitive(args.file)
    png = check_output_file(pathlib.Path(args.file).with_suffix(".png") if args.png is None else args.png, "--png")
    print(primitive_summary(primitive))
    print(f"components plot: {plot_primitive(primitive, png)}")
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

    primitives = commands.add_parser("primitives", help="extract and inspect PCA primitives")
    prim_commands = primitives.add_subparsers(dest="primitives_command", required=True, metavar="SUBCOMMAND")
    extract = prim_commands.add_parser("extract", help="PCA primitive from joint trajectories")
    extract.add_argument("files", nargs="*", help="(T, 16) joint trajectories in rad, .csv or .npy")
    extract.add_argument(
        "--gait",
        action="store_true",
        help="rebuild the shipped rotation primitive from the scripted finger gait "
        "(d = 4 unless --components; --components 0 applies --gamma)",
    )
    extract.add_argument("--out", required=True, help="output .npz")
    extract.add_argument("--gamma", type=float, default=0.9, help="explained-variance threshold (default 0.9)")
    extract.add_argument("--components", type=int, default=None, help="force d components")
    extract.add_argument("--name", default="custom")
    from primpc_drake.primitives.ninapro import add_ninapro_arguments

    add_ninapro_arguments(extract)
    extract.set_defaults(func=_primitives_extract)
    show_prim = prim_commands.add_parser("show", help="explained variance and a PNG of the components")
    show_prim.add_argument("file")
    show_prim.add_argument("--png", default=None, help="where to write the plot (default: FILE with .png)")
    show_prim.set_defaults(func=_primitives_show)

    from primpc_drake.cli.sim import add_diagram_parser, add_sim_parser

    add_sim_parser(commands)
    add_diagram_parser(commands)
    from primpc_drake.cli.hardware import add_hardware_parser

    add_hardware_parser(commands)
    from primpc_drake.cli.driver import add_driver_parser

    add_driver_parser(commands)
    from primpc_drake.cli.campaign import add_campaign_parser

    add_campaign_parser(commands)

    bench = commands.add_parser("bench", help="benchmarks (scene step cost, planner overhead)")
    bench.add_argument("what", choices=["scene", "planner", "diagram", "twin", "closed-loop"])
    bench.add_argument("rest", nargs=argparse.REMAINDER, help="options passed to the benchmark (see its --help)")
    bench.set_defaults(func=_bench)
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
    except SystemExit as exc:  # a benchmark's own parser, or a library exiting with a message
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
