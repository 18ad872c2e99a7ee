"""``primpc bench WHAT``: the benchmarks' flags, read into each benchmark's options
(``bench/``: what is measured and how). Every flag is checked, and every ``--twin``
read, before a benchmark starts."""

from __future__ import annotations

import argparse
import dataclasses
import os

from primpc_drake.cli.arguments import bounded_float, bounded_int

TWIN_HELP = "another twin: TwinConfig fields over the defaults, e.g. dt15=timestep_s:0.015,impratio:3 (repeatable)"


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


def _twins(texts: list[str]) -> dict:
    from primpc_drake.config.simulation import TwinConfig

    return dict(parse_twin(text, TwinConfig()) for text in texts)


def _scene(args: argparse.Namespace) -> int:
    from primpc_drake.bench import scene_bench

    options = scene_bench.SceneBenchOptions(
        samples=args.samples, steps=args.steps, repeats=args.repeats, threads=tuple(args.threads)
    )
    return scene_bench.run_scene_bench(options)


def _planner(args: argparse.Namespace) -> int:
    from primpc_drake.bench import planner_bench

    options = planner_bench.PlannerBenchOptions(
        samples=tuple(args.samples),
        termination_samples=args.termination_samples,
        repeats=args.repeats,
        nthread=args.nthread,
        seed=args.seed,
        chunk_sweep=args.chunk_sweep,
        optimizers=tuple(args.optimizers),
        twin_settings=args.twin_settings,
    )
    return planner_bench.run_planner_bench(options)


def _diagram(args: argparse.Namespace) -> int:
    from primpc_drake.bench import diagram_bench

    options = diagram_bench.DiagramBenchOptions(
        seconds=args.seconds,
        repeats=args.repeats,
        loop_seconds=args.loop_seconds,
        samples=args.samples,
        threads=args.threads,
    )
    return diagram_bench.run_diagram_bench(options)


def _twin(args: argparse.Namespace) -> int:
    twins = _twins(args.twin)  # every --twin read before any run folder
    from primpc_drake.bench import twin_bench

    options = twin_bench.TwinBenchOptions(
        runs=tuple(args.runs),
        twins=twins,
        run_twin=args.run_twin,
        baseline=not args.no_baseline,
        timestep_ms=args.timestep_ms,
        repeats=args.repeats,
        stages=args.stages,
        window_s=args.window_s,
        every_s=args.every_s,
    )
    return twin_bench.run_twin_bench(options)


def _closed_loop(args: argparse.Namespace) -> int:
    twins = _twins(args.twin)
    from primpc_drake.bench import closed_loop_bench

    options = closed_loop_bench.ClosedLoopBenchOptions(
        seconds=args.seconds,
        samples=args.samples,
        threads=args.threads,
        seed=args.seed,
        repeats=args.repeats,
        twins=twins,
    )
    return closed_loop_bench.run_closed_loop_bench(options)


def add_bench_parser(commands: argparse._SubParsersAction) -> None:
    """``primpc bench scene|planner|diagram|twin|closed-loop`` and their flags."""
    from primpc_drake.planning.optimizers import OPTIMIZERS

    bench = commands.add_parser(
        "bench", help="benchmarks: scene step cost, planner and diagram overhead, twins, closed loop"
    )
    what = bench.add_subparsers(dest="bench_command", required=True, metavar="WHAT")

    text = "what one simulated step of each scene costs (mj_step and mujoco.rollout, us per step)"
    scene = what.add_parser("scene", help=text, description=text)
    scene.add_argument("--samples", type=bounded_int(1, 100_000), default=350)
    scene.add_argument("--steps", type=bounded_int(1, 100_000), default=50)
    scene.add_argument("--repeats", type=bounded_int(1, 1000), default=5)
    scene.add_argument("--threads", type=bounded_int(1, 256), nargs="+", default=[1, 2])
    scene.set_defaults(func=_scene)

    text = "planner overhead over bare rollouts, and what early termination saves, on the hand twin"
    planner = what.add_parser("planner", help=text, description=text)
    planner.add_argument(
        "--samples", type=bounded_int(2, 100_000), nargs="+", default=[100, 350, 600], help="N values of table 1"
    )
    planner.add_argument("--termination-samples", type=bounded_int(2, 100_000), default=350, help="N of table 2")
    planner.add_argument("--repeats", type=bounded_int(1, 1000), default=7, help="timed updates per row (median)")
    planner.add_argument("--nthread", type=bounded_int(1, 256), default=os.cpu_count() or 1)
    planner.add_argument("--seed", type=bounded_int(0, 2**31 - 1), default=0)
    planner.add_argument(
        "--chunk-sweep", action="store_true", help="table 2 also for fixed chunks of 2, 5 and 25 steps"
    )
    names = [name for name, _ in OPTIMIZERS.values()]
    planner.add_argument(
        "--optimizers", nargs="+", choices=names, default=names, help="optimisers of table 1 (default: all)"
    )
    planner.add_argument(
        "--twin-settings",
        choices=["default", "baseline"],
        default="default",
        help="the twin's settings: TwinConfig()'s, or the scene's own",
    )
    planner.set_defaults(func=_planner)

    text = "what the Drake diagram costs on top of MuJoCo, and the closed loop's real-time factor"
    diagram = what.add_parser("diagram", help=text, description=text)
    diagram.add_argument(
        "--seconds", type=bounded_float(0.01, 3600.0), default=5.0, help="simulated seconds per overhead repeat"
    )
    diagram.add_argument("--repeats", type=bounded_int(1, 1000), default=5)
    diagram.add_argument(
        "--loop-seconds",
        type=bounded_float(0.0, 3600.0),
        default=2.0,
        help="simulated seconds of the N=--samples closed loop (0: skip)",
    )
    diagram.add_argument("--samples", type=bounded_int(2, 100_000), default=350)
    diagram.add_argument("--threads", type=bounded_int(0, 256), default=0, help="planner threads (0: all cores)")
    diagram.set_defaults(func=_diagram)

    text = "how well, and at what cost, twins predict the plant on logged runs"
    twin = what.add_parser("twin", help=text, description=text)
    twin.add_argument("runs", nargs="+", help="run folders of primpc sim")
    twin.add_argument("--twin", action="append", default=[], metavar="NAME=KEY:VALUE,...", help=TWIN_HELP)
    twin.add_argument("--run-twin", action="store_true", help="also the run's own twin (its config.yaml)")
    twin.add_argument(
        "--no-baseline", action="store_true", help="leave out the baseline twin (the scene's own settings)"
    )
    twin.add_argument("--timestep-ms", type=bounded_float(0.1, 50.0), default=None, help="every twin at this timestep")
    twin.add_argument("--repeats", type=bounded_int(1, 1000), default=5, help="cost repeats (median)")
    twin.add_argument("--stages", action="store_true", help="also every MuJoCo timer stage, per twin")
    twin.add_argument("--window-s", type=bounded_float(0.01, 10.0), default=0.5)
    twin.add_argument("--every-s", type=bounded_float(0.01, 10.0), default=0.25)
    twin.set_defaults(func=_twin)

    text = "the rotation closed loop's real-time factor per twin (baseline, default and any --twin)"
    loop = what.add_parser("closed-loop", help=text, description=text)
    loop.add_argument("--seconds", type=bounded_float(0.05, 3600.0), default=2.0, help="simulated s per loop")
    loop.add_argument("--samples", type=bounded_int(2, 100_000), default=350)
    loop.add_argument("--threads", type=bounded_int(0, 256), default=0, help="planner threads (0: all cores)")
    loop.add_argument("--seed", type=bounded_int(0, 2**31 - 1), default=0)
    loop.add_argument("--repeats", type=bounded_int(1, 100), default=1, help="loops per twin (median)")
    loop.add_argument("--twin", action="append", default=[], metavar="NAME=KEY:VALUE,...", help=TWIN_HELP)
    loop.set_defaults(func=_closed_loop)
