"""The ``primpc`` command line."""

from __future__ import annotations

import argparse
import sys
import warnings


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
    else:
        from primpc_drake.bench.planner_bench import main as bench_main
    return bench_main(args.rest)


def _primitives_extract(args: argparse.Namespace) -> int:
    from primpc_drake.primitives.extraction import ExtractionConfig, extract_primitive
    from primpc_drake.primitives.io import save_primitive
    from primpc_drake.primitives.show import primitive_summary
    from primpc_drake.primitives.sources import load_trajectory_file

    if getattr(args, "ninapro", None):
        from primpc_drake.primitives.ninapro import extract_from_args

        return int(extract_from_args(args) or 0)
    if args.gait:
        import runpy

        script = __import__("pathlib").Path(__file__).resolve().parents[1] / "scripts" / "make_rotation_primitive.py"
        if not script.is_file():
            raise RuntimeError(f"--gait needs the repository's {script}; run it from a source checkout")
        module = runpy.run_path(str(script))
        forced = [] if args.components is None else ["--num-components", str(args.components)]
        return module["main"](["--out", str(args.out), "--gamma", str(args.gamma)] + forced)
    if not args.files:
        raise ValueError("primitives extract: give trajectory files (.csv/.npy), --gait or --ninapro DIR")
    from primpc_drake.models.grasp import hand_scene_with_grasp
    from primpc_drake.models.hand_scene import HandSceneConfig

    model = hand_scene_with_grasp(HandSceneConfig())
    names = [model.actuator(i).name for i in range(model.nu)]
    trajectories = [load_trajectory_file(f, len(names)) for f in args.files]
    primitive = extract_primitive(trajectories, names, ExtractionConfig(args.gamma, args.components),
                                  metadata={"source": "trajectory files", "files": [str(f) for f in args.files],
                                            "name": args.name})
    path = save_primitive(primitive, args.out)
    print(primitive_summary(primitive))
    print(f"wrote {path}")
    return 0


def _primitives_show(args: argparse.Namespace) -> int:
    from primpc_drake.primitives.io import load_primitive
    from primpc_drake.primitives.show import plot_primitive, primitive_summary

    primitive = load_primitive(args.file)
    print(primitive_summary(primitive))
    png = args.png or __import__("pathlib").Path(args.file).with_suffix(".png")
    print(f"components plot: {plot_primitive(primitive, png)}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="primpc", description="Primitive-informed sampling-based MPC for multi-fingered hands.")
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
    extract.add_argument("--gait", action="store_true", help="rebuild the shipped rotation primitive from the scripted finger gait "
                         "(d = 4 unless --components; --components 0 applies --gamma)")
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

    from primpc_drake.sim.cli_commands import add_diagram_parser, add_sim_parser

    add_sim_parser(commands)
    add_diagram_parser(commands)
    from primpc_drake.sim.hardware_cli import add_hardware_parser

    add_hardware_parser(commands)
    from primpc_drake.experiments.cli_commands import add_campaign_parser

    add_campaign_parser(commands)

    bench = commands.add_parser("bench", help="benchmarks (scene step cost, planner overhead)")
    bench.add_argument("what", choices=["scene", "planner", "diagram"])
    bench.add_argument("rest", nargs=argparse.REMAINDER, help="options passed to the benchmark (see its --help)")
    bench.set_defaults(func=_bench)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    # MjSpec.attach warns about option conflicts it resolves the way we want (the
    # scene's own options win); that is not news to a user.
    warnings.filterwarnings("ignore", message="Attach conflict")
    try:
        return int(args.func(args) or 0)
    except (ValueError, RuntimeError) as exc:
        print(f"primpc: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    raise SystemExit(main())
