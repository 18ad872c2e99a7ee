"""``primpc primitives extract`` / ``primpc primitives show``: PCA primitives from joint
trajectories, the scripted rotation gait or NinaPro glove recordings, and a look at one.

The ``--ninapro-*`` options describe a :class:`~primpc_drake.primitives.ninapro.NinaproConfig`;
errors name the option, not the field.
"""

from __future__ import annotations

import argparse
import pathlib
from typing import TYPE_CHECKING

from primpc_drake.primitives.extraction import ExtractionConfig
from primpc_drake.primitives.ninapro import DATABASES, NinaproConfig, extract_ninapro_primitive

if TYPE_CHECKING:
    from primpc_drake.primitives.primitive import Primitive


def _primitives_extract(args: argparse.Namespace) -> int:
    from primpc_drake.core.paths import check_output_file
    from primpc_drake.primitives.extraction import extract_primitive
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
    from primpc_drake.core.allegro_hand import NUM_JOINTS
    from primpc_drake.scenes.grasp import hand_scene_with_grasp
    from primpc_drake.scenes.hand_scene import HandSceneConfig

    extraction = ExtractionConfig(args.gamma, args.components)
    trajectories = [load_trajectory_file(f, NUM_JOINTS) for f in args.files]  # before the scene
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


def add_primitives_parser(commands: argparse._SubParsersAction) -> None:
    """Add ``primitives extract`` and ``primitives show`` to the ``primpc`` subcommands."""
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
    add_ninapro_arguments(extract)
    extract.set_defaults(func=_primitives_extract)
    show_prim = prim_commands.add_parser("show", help="explained variance and a PNG of the components")
    show_prim.add_argument("file")
    show_prim.add_argument("--png", default=None, help="where to write the plot (default: FILE with .png)")
    show_prim.set_defaults(func=_primitives_show)


# -- NinaPro glove data ---------------------------------------------------------------------


def _ints(text: str) -> tuple[int, ...]:
    """'1,2,5-7' -> (1, 2, 5, 6, 7); numbers in [0, 10000] (labels, subjects)."""
    values: list[int] = []
    try:
        for part in filter(None, (p.strip() for p in text.split(","))):
            low, _, high = part.partition("-")
            first, last = int(low), int(high or low)
            if not (0 <= first <= last <= 10_000):
                raise ValueError(part)
            values.extend(range(first, last + 1))
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a list like 1,2,5-7 of numbers 0-10000") from None
    return tuple(values)


def add_ninapro_arguments(parser: argparse.ArgumentParser) -> None:
    """Add ``--ninapro DIR`` and its ``--ninapro-*`` options (the parser keeps its own
    ``--out``/``--gamma``/``--components``); read them back with :func:`ninapro_config_from_args`."""
    group = parser.add_argument_group("NinaPro glove data (human grasp primitive)")
    group.add_argument(
        "--ninapro",
        metavar="DIR",
        default=None,
        help="directory of NinaPro .mat files (S{n}_A1_E{k}.mat or S{n}_E{k}_A1.mat)",
    )
    group.add_argument(
        "--ninapro-db",
        choices=sorted(DATABASES),
        default="db1",
        help="which database's numbering (grasp exercise, labels, rate); default db1",
    )
    group.add_argument(
        "--ninapro-exercise", type=int, default=None, help="exercise to read (default: the grasp exercise)"
    )
    group.add_argument(
        "--ninapro-movements",
        type=_ints,
        default=None,
        metavar="LIST",
        help="restimulus labels, e.g. 1-20 (default: the 20 grasps of exercise C)",
    )
    group.add_argument(
        "--ninapro-subjects", type=_ints, default=None, metavar="LIST", help="subjects to use (default all)"
    )
    group.add_argument(
        "--ninapro-left-handed",
        type=_ints,
        default=(),
        metavar="LIST",
        help="left-handed subjects to skip (the files do not record handedness)",
    )
    group.add_argument(
        "--ninapro-units",
        choices=("raw", "deg", "rad"),
        default="raw",
        help="glove values: raw sensor readings (DB1/DB2), or calibrated angles",
    )
    group.add_argument(
        "--ninapro-calibration",
        default="range",
        metavar="range|FILE.json",
        help="raw -> angle: 'range' (per-file percentiles onto typical joint ranges) or a JSON "
        'file {"gain_deg": [22], "offset_deg": [22]}',
    )
    group.add_argument(
        "--ninapro-rate-hz", type=float, default=None, help="glove sampling rate (default: file/database)"
    )
    group.add_argument("--ninapro-pad-s", type=float, default=0.0, help="rest kept around each movement, s")


def ninapro_config_from_args(args: argparse.Namespace) -> NinaproConfig:
    """The :class:`NinaproConfig` the ``--ninapro-*`` options describe."""
    import json

    gain = offset = None
    calibration = args.ninapro_calibration
    if calibration != "range":
        path = pathlib.Path(calibration)
        try:
            table = json.loads(path.read_text())
            gain, offset = tuple(table["gain_deg"]), tuple(table["offset_deg"])
        except (OSError, ValueError, KeyError, TypeError) as exc:
            raise ValueError(
                f"--ninapro-calibration {calibration}: need 'range' or a JSON file with "
                f"'gain_deg' and 'offset_deg' lists ({exc})"
            ) from None
        calibration = "linear"
    try:
        return _ninapro_config(args, calibration, gain, offset)
    except ValueError as exc:  # say which option, not which field
        text = str(exc)
        for field, flag in _FLAGS.items():
            text = text.replace(f"NinaproConfig.{field}", f"{flag} (NinaproConfig.{field})")
        raise ValueError(text) from None


_FLAGS = {
    "movements": "--ninapro-movements",
    "subjects": "--ninapro-subjects",
    "exercise": "--ninapro-exercise",
    "left_handed_subjects": "--ninapro-left-handed",
    "source_rate_hz": "--ninapro-rate-hz",
    "pad_s": "--ninapro-pad-s",
    "raw_gain_deg": "--ninapro-calibration",
    "raw_offset_deg": "--ninapro-calibration",
}


def _ninapro_config(args: argparse.Namespace, calibration: str, gain, offset) -> NinaproConfig:
    return NinaproConfig(
        database=args.ninapro_db,
        exercise=args.ninapro_exercise,
        movements=args.ninapro_movements,
        subjects=args.ninapro_subjects,
        left_handed_subjects=tuple(args.ninapro_left_handed),
        units=args.ninapro_units,
        raw_calibration=calibration,
        raw_gain_deg=gain,
        raw_offset_deg=offset,
        source_rate_hz=args.ninapro_rate_hz,
        pad_s=args.ninapro_pad_s,
    )


def extract_from_args(args: argparse.Namespace) -> Primitive:
    """``primpc primitives extract --ninapro DIR --out FILE [--gamma G] [--components D]``:
    the human primitive the options describe, written to ``args.out``."""
    name = getattr(args, "name", None)
    return extract_ninapro_primitive(
        args.ninapro,
        args.out,
        ninapro_config_from_args(args),
        ExtractionConfig(getattr(args, "gamma", 0.9), getattr(args, "components", None)),
        name="grasp-ninapro" if name in (None, "custom") else name,
    )
