"""The run folder: every logged signal in a documented format numpy and pandas read.

Layout (``schema.json`` says the same, machine-readably)::

    config.yaml        the SimulationConfig that ran (loadable with --config)
    signals.npz        per signal S: "S.time_s" (T,) and "S.data" (T, n)
    main_signals.csv   the main signals at the true_state sample times, one row each
    schema.json        files, signals, their columns, units, sample periods
    metrics.json       run status, timing, object/command/planner metrics
    plots/*.png        object.png, commands.png, plan_updates.png
    replay.html        Meshcat replay of the plant (self-contained, open in a browser)
    README.md          this description
    .primpc-folder     marks the folder as made by primpc (core.folders; never remove it)

A campaign's trial folders leave out ``schema.json`` and ``README.md``: the campaign
folder holds one of each, describing all its trials at once.

Times are simulated seconds. A row logged at t holds the value before the updates due
at t (Drake publishes first): a signal that changes at t shows its new value from the
next row on; row 0 (t = 0) holds the initial values.

Reading::

    import numpy as np, pandas as pd
    z = np.load("run/signals.npz"); t, x = z["true_state.time_s"], z["true_state.data"]
    df = pd.read_csv("run/main_signals.csv")
"""

from __future__ import annotations

import dataclasses
import json
import pathlib

import mujoco
import numpy as np

from primpc_drake.run.metrics import Signals, json_safe, object_trajectory

FORMAT = "primpc-run/1"
# Everything a run writes into its folder (besides core.folders' marker and lock): a run
# folder holding anything else is not written over, and a rerun removes these first.
RUN_FOLDER_ENTRIES = (
    "config.yaml",
    "config_initial.yaml",
    "signals.npz",
    "main_signals.csv",
    "schema.json",
    "metrics.json",
    "plots",
    "replay.html",
    "README.md",
)

SIGNAL_DESCRIPTIONS = {
    "true_state": "plant ground truth [mujoco_time_s, qpos, qvel] (rad, m, quaternion wxyz; "
    "free-joint angular velocity in the body frame, rad/s)",
    "command": "joint commands sent to the plant, rad (clamped to the actuator ranges)",
    "source_status": "trajectory source [holding (1 = holding the last safe command), plan_index, plan_state_time_s]",
    "plan_info": "plan in effect [index, state_time_s, release_time_s, compute_wall_s, best_cost]",
    "estimate": "state estimate of the twin [valid, qpos, qvel]",
    "mocap": "newest motion-capture frame [capture_time_s, x, y, z (m), qw, qx, qy, qz]",
}

README = __doc__.split("\n", 2)[2]
# What schema.json says of each file and of the time axis (a campaign's schema.json too).
RUN_FILES = {
    "signals.npz": "numpy .npz; keys '<signal>.time_s' (T,) and '<signal>.data' (T, n)",
    "main_signals.csv": "CSV with a header row; main signals resampled at the true_state times",
    "metrics.json": "run status and metrics",
    "config.yaml": "the SimulationConfig (primpc sim --config)",
    "plots/": "PNG plots",
    "replay.html": "Meshcat replay (self-contained HTML)",
}
TIME_CONVENTION = (
    "simulated seconds from the start of the run (Drake's clock); a row at t holds the value "
    "before the updates due at t (Drake publishes first), so a signal changing at t shows "
    "the new value from the next row on"
)
# The config.yaml field that sets each signal's sample period (what run_simulation logs at).


def _resample(times: np.ndarray, t_other: np.ndarray, data: np.ndarray) -> np.ndarray:
    """Rows of ``data`` in effect at ``times`` (the last sample at or before each)."""
    if t_other.size == 0:
        return np.full((times.size, data.shape[1] if data.ndim == 2 else 1), np.nan)
    rows = np.clip(np.searchsorted(t_other, times + 1e-9, side="right") - 1, 0, t_other.size - 1)
    return data[rows]


def main_signal_table(
    signals: Signals, plant_model: mujoco.MjModel, command_names: list[str], object_joint: str = "object_free"
) -> tuple[list[str], np.ndarray]:
    """(columns, rows) of ``main_signals.csv``."""
    t, state = signals.get("true_state", (np.zeros(0), np.zeros((0, 1 + plant_model.nq + plant_model.nv))))
    obj = object_trajectory(plant_model, state[:, 1 : 1 + plant_model.nq], object_joint)
    columns = [
        "time_s",
        "object_x_m",
        "object_y_m",
        "object_z_m",
        "object_position_error_m",
        "object_twist_deg",
        "object_tilt_deg",
        "object_table_contact",
    ]
    parts = [
        t[:, None],
        obj["pos"],
        obj["pos_error"][:, None],
        np.degrees(obj["twist"])[:, None],
        np.degrees(obj["tilt"])[:, None],
        obj["table_contact"][:, None],
    ]
    if "command" in signals:
        t_c, cmd = signals["command"]
        columns += [f"command:{n}" for n in command_names[: cmd.shape[1]]]
        parts.append(_resample(t, t_c, cmd))
    if "source_status" in signals:
        columns += ["holding", "plan_index"]
        parts.append(_resample(t, *signals["source_status"])[:, :2])
    if "estimate" in signals:
        columns += ["estimate_valid"]
        parts.append(_resample(t, *signals["estimate"])[:, :1])
    return columns, np.concatenate(parts, axis=1) if t.size else np.zeros((0, len(columns)))


def write_signals(
    out_dir: pathlib.Path,
    signals: Signals,
    columns: dict[str, list[str]],
    periods_s: dict[str, float],
    plant_model: mujoco.MjModel,
    command_names: list[str],
    describe: bool = True,
) -> None:
    """signals.npz and main_signals.csv; with ``describe`` also schema.json and README.md
    (a campaign's trials leave them to the campaign folder)."""
    out_dir.mkdir(parents=True, exist_ok=True)
    arrays = {}
    for name, (t, data) in signals.items():
        arrays[f"{name}.time_s"] = t
        arrays[f"{name}.data"] = data
    np.savez(out_dir / "signals.npz", **arrays)

    table_columns, table = main_signal_table(signals, plant_model, command_names)
    np.savetxt(
        out_dir / "main_signals.csv", table, delimiter=",", header=",".join(table_columns), comments="", fmt="%.9g"
    )
    if not describe:
        return
    schema = {
        "format": FORMAT,
        "files": dict(RUN_FILES),
        "signals": {
            name: {
                "description": SIGNAL_DESCRIPTIONS.get(name, ""),
                "columns": columns.get(name, []),
                "samples": int(signals[name][0].size),
                "sample_period_s": periods_s.get(name),
            }
            for name in signals
        },
        "main_signals.csv": table_columns,
        "time": TIME_CONVENTION,
    }
    (out_dir / "schema.json").write_text(json.dumps(json_safe(schema), indent=2))
    (out_dir / "README.md").write_text("# primpc run folder\n\n" + README)


def write_metrics(out_dir: pathlib.Path, metrics: dict) -> None:
    out_dir.mkdir(parents=True, exist_ok=True)
    (out_dir / "metrics.json").write_text(json.dumps(json_safe(metrics), indent=2))


FINITE_SIGNALS = ("true_state", "command")  # the plant's state and input: numbers on every row
# Others hold NaN by design: no plan yet (plan_info), no motion-capture frame yet (mocap).


def _signals_error(path: pathlib.Path, message: str) -> ValueError:
    return ValueError(f"{path}: {message}")


def read_signals(run_dir: str | pathlib.Path, required: tuple[str, ...] = ()) -> Signals:
    """The signals of a run folder, as written by :func:`write_signals`, checked: the file
    a readable ``.npz`` of real-number arrays (no pickles), every signal a ``time_s`` (T,)
    and a ``data`` (T, n) with finite, non-decreasing times, :data:`FINITE_SIGNALS` finite,
    the ``required`` ones there with a row at least. Errors name the file."""
    import zipfile
    import zlib

    path = pathlib.Path(run_dir) / "signals.npz"
    if not path.is_file():
        raise _signals_error(path, "missing (not a run folder of primpc sim, or a run that never started)")
    try:
        with np.load(path, allow_pickle=False) as z:
            arrays = {key: z[key] for key in z.files}
    except (zipfile.BadZipFile, zlib.error, EOFError, ValueError, OSError, KeyError) as exc:
        raise _signals_error(path, f"not a readable signals archive (damaged or truncated: {exc})") from None
    signals = {}
    for key in arrays:
        name, _, part = key.rpartition(".")
        if not name or part not in ("time_s", "data"):
            raise _signals_error(path, f"unexpected array {key!r} (expected '<signal>.time_s' and '<signal>.data')")
        for other in ("time_s", "data"):
            if f"{name}.{other}" not in arrays:
                raise _signals_error(path, f"signal {name!r} has no {other!r} array")
        signals[name] = (arrays[f"{name}.time_s"], arrays[f"{name}.data"])
    for name, (t, data) in signals.items():
        for array in (t, data):
            if not (np.issubdtype(array.dtype, np.floating) or np.issubdtype(array.dtype, np.integer)):
                raise _signals_error(path, f"signal {name!r} holds {array.dtype} values, not numbers")
        if t.ndim != 1 or data.ndim != 2 or data.shape[0] != t.size:
            raise _signals_error(
                path, f"signal {name!r}: expected time_s (T,) and data (T, n), got {t.shape} and {data.shape}"
            )
        if not np.all(np.isfinite(t)) or np.any(np.diff(t) < 0):
            raise _signals_error(path, f"signal {name!r}: times must be finite and non-decreasing")
        if name in FINITE_SIGNALS and not np.all(np.isfinite(data)):
            raise _signals_error(path, f"signal {name!r} holds NaN or infinite values")
    for name in required:
        if name not in signals or signals[name][0].size == 0:
            raise _signals_error(path, f"no {name!r} samples (a run folder of primpc sim logs them from t = 0)")
    return {name: (t.astype(float), data.astype(float)) for name, (t, data) in sorted(signals.items())}


@dataclasses.dataclass(frozen=True)
class RunFolder:
    """A run folder as its readers need it: the config that ran, its checked signals and
    (where the run got that far) its metrics."""

    path: pathlib.Path
    config: object  # config.simulation.SimulationConfig
    signals: Signals
    metrics: dict | None


def read_run_folder(run_dir: str | pathlib.Path, required: tuple[str, ...] = ("true_state", "command")) -> RunFolder:
    """The run folder ``run_dir`` of ``primpc sim``, checked before anything reads it: a
    folder, not a campaign's; its ``config.yaml`` a SimulationConfig; ``metrics.json``
    (when there) a JSON object of the same task; the signals by :func:`read_signals`.
    Every reader of one run folder (``primpc bench twin``, the twin gap, probes) uses it;
    :func:`check_logged_widths` then checks them against the model the reader built."""
    from primpc_drake.config.simulation import config_as_dict, load_simulation_config

    run = pathlib.Path(run_dir)
    if not run.is_dir():
        raise ValueError(f"{run}: not a run folder ({'no such folder' if not run.exists() else 'not a folder'})")
    if (run / "campaign.yaml").exists():
        raise ValueError(f"{run}: a campaign folder, not a run folder; give one of its trial folders")
    if not (run / "config.yaml").is_file():
        raise ValueError(f"{run / 'config.yaml'}: missing (not a run folder of primpc sim)")
    config = load_simulation_config(run / "config.yaml")
    metrics = None
    metrics_path = run / "metrics.json"
    if metrics_path.exists():  # written last: a run killed hard has signals but no metrics
        try:
            metrics = json.loads(metrics_path.read_text())
        except (OSError, UnicodeDecodeError, ValueError) as exc:
            raise ValueError(f"{metrics_path}: not readable JSON ({exc})") from None
        if not isinstance(metrics, dict):
            raise ValueError(f"{metrics_path}: expected a JSON object, got {type(metrics).__name__}")
        # What the signals were logged with (the live view's sliders change neither).
        ran = metrics.get("config") if isinstance(metrics.get("config"), dict) else {}
        stated = config_as_dict(config)
        for key in ("task", "scene", "plant"):
            logged = metrics.get(key, ran.get(key)) if key == "task" else ran.get(key)
            if logged is not None and logged != stated[key]:
                raise ValueError(
                    f"{run / 'config.yaml'}: its {key} is not the one metrics.json says the run had "
                    "(a config.yaml from another run, or edited since)"
                )
    return RunFolder(run, config, read_signals(run, required), metrics)


def check_logged_widths(run: RunFolder, widths: dict[str, int]) -> None:
    """Each named signal has the width the reader's model gives it (``true_state``: 1 + nq
    + nv of the plant, ``estimate`` of the twin, ``command``: the task's controls): else
    the signals were logged by another scene or task than its ``config.yaml`` builds."""
    for name, width in widths.items():
        if name in run.signals and run.signals[name][1].shape[1] != width:
            raise ValueError(
                f"{run.path / 'signals.npz'}: signal {name!r} has {run.signals[name][1].shape[1]} columns, but the "
                f"{run.config.task!r} scene of its config.yaml gives {width} (signals of another scene or task)"
            )


def load_run_twin(run_dir: str | pathlib.Path, task_options: dict | None = None):
    """(config, task entry, twin model, task, action space, signals) of a run folder: the
    planner's twin and task as the run built them, ``task_options`` replacing the run's;
    for probes that replay a logged run through the planner's model."""
    from primpc_drake.diagrams.simulation import scene_model
    from primpc_drake.tasks.registry import get_task

    run = read_run_folder(run_dir, ("true_state", "command", "estimate"))
    config = run.config
    entry = get_task(config.task)
    twin = scene_model(entry, config, config.twin)
    task, space = entry.make(twin, config.task_options if task_options is None else task_options)
    check_logged_widths(run, {"estimate": 1 + twin.nq + twin.nv})
    if run.signals["command"][1].shape[1] < twin.nu:
        raise ValueError(f"{run.path / 'signals.npz'}: 'command' has fewer columns than the twin's {twin.nu} actuators")
    return config, entry, twin, task, space, run.signals


def logged_twin_state(twin: mujoco.MjModel, signals: Signals, time_s: float) -> tuple[np.ndarray, np.ndarray]:
    """(full-physics state of ``twin``, command) at ``time_s`` of a run: the estimate
    there (what the planner was given) and the command then in force, the twin's ctrl
    set from it; for probes that restart the planner from a logged moment."""
    (est_t, est), (command_t, command) = signals["estimate"], signals["command"]
    row = est[min(int(np.searchsorted(est_t, time_s)), len(est_t) - 1)]
    u = command[max(int(np.searchsorted(command_t, time_s, side="right")) - 1, 0)]  # the last issued by then
    data, spec = mujoco.MjData(twin), mujoco.mjtState.mjSTATE_FULLPHYSICS
    data.time = time_s
    data.qpos[:], data.qvel[:] = row[1 : 1 + twin.nq], row[1 + twin.nq : 1 + twin.nq + twin.nv]
    data.ctrl[:] = u[: twin.nu]
    mujoco.mj_forward(twin, data)
    state = np.empty(mujoco.mj_stateSize(twin, spec))
    mujoco.mj_getState(twin, data, state, spec)
    return state, u
