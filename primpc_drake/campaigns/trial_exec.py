"""Run one trial into its folder, whatever happens, and say how it ended (``trial.json``).

``execute_trial`` never raises for a failure *of the trial* (no grasp for this
placement, an unknown task, an exception in the loop): those become a record, so a
campaign goes on. The record is written last and atomically: a folder without
``trial.json`` is a trial that did not finish (killed or interrupted) and is rerun.

Statuses: ``completed`` (the run reached its duration); ``failed`` (an outcome of the
trial itself: no grasp exists for its placement; rerun only with ``--retry-failed``);
``error`` (an exception in the closed loop: a bug or a setup the code does not support
yet; rerun by the next ``campaign run``, which picks up the fix); ``not_run`` (nothing
ran: the task is not registered yet; also rerun); ``interrupted`` (Ctrl-C; no
``trial.json``, rerun).
"""

from __future__ import annotations

import contextlib
import datetime
import json
import os
import pathlib
import shutil
import socket
import sys
import time
import traceback

from primpc_drake.campaigns.trials import TrialSpec
from primpc_drake.core.folders import write_marker
from primpc_drake.core.paths import check_folder_ours

TRIAL_RECORD = "trial.json"
TRIAL_LOG = "log.txt"


def trial_entries() -> tuple[str, ...]:
    """Everything a trial folder may hold: a run folder's files (a trial writes them all
    but ``schema.json`` and ``README.md``; older trials have those too), the record and
    the log."""
    from primpc_drake.run.run_folder import RUN_FOLDER_ENTRIES

    return RUN_FOLDER_ENTRIES + (TRIAL_RECORD, TRIAL_LOG)


def _legacy_trial_folder(path: pathlib.Path) -> bool:
    """A trial folder from before folder markers: only a trial's own files in it."""
    allowed = trial_entries()
    return all(entry.name in allowed for entry in path.iterdir())


def check_trial_folder(trial_dir: str | os.PathLike, spec: TrialSpec) -> None:
    """``trial_dir`` (if it exists) is this campaign's trial folder and may be emptied:
    ValueError naming it when it holds anything else (a ``primpc sim`` run, the user's
    files, another campaign's trial)."""
    trial_dir = pathlib.Path(trial_dir)
    if trial_dir.is_symlink() or (trial_dir.exists() and not trial_dir.is_dir()):
        raise ValueError(f"trial folder {trial_dir} is not a folder; move it out of the campaign folder")
    if trial_dir.exists():
        check_folder_ours(
            trial_dir,
            "trial folder",
            "trial",
            entries=None,  # marked as this campaign's trial: all in it is a (killed) attempt's
            legacy=_legacy_trial_folder,
            campaign=spec.campaign,
        )


def fresh_trial_folder(trial_dir: str | os.PathLike, spec: TrialSpec) -> pathlib.Path:
    """Empty ``trial_dir`` (checked by :func:`check_trial_folder`) and mark it as the trial
    of ``spec``: leftovers of a killed attempt never mix with this one."""
    trial_dir = pathlib.Path(trial_dir)
    check_trial_folder(trial_dir, spec)
    if trial_dir.exists():
        shutil.rmtree(trial_dir)
    trial_dir.mkdir(parents=True)
    write_marker(trial_dir, "trial", campaign=spec.campaign, condition=spec.condition, index=spec.index)
    return trial_dir


def _now() -> str:
    return datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds")


def write_json_atomic(path: pathlib.Path, data: object) -> None:
    """Write JSON so a reader sees the old file or the new one, never half of one."""
    tmp = path.with_name(path.name + f".tmp{os.getpid()}")
    tmp.write_text(json.dumps(data, indent=2, allow_nan=False))
    os.replace(tmp, path)


def file_sha256(path: pathlib.Path) -> str | None:
    """Hex SHA-256 of a file's bytes (None when it cannot be read)."""
    import hashlib

    try:
        return hashlib.sha256(pathlib.Path(path).read_bytes()).hexdigest()
    except OSError:
        return None


def read_trial_record(trial_dir: pathlib.Path) -> dict | None:
    path = pathlib.Path(trial_dir) / TRIAL_RECORD
    try:
        return json.loads(path.read_text())
    except (OSError, ValueError):
        return None


def needs_run(record: dict | None, spec: TrialSpec, retry_failed: bool = False) -> bool:
    """Whether a trial must (re)run given its stored record."""
    if record is None or record.get("config_hash") != spec.config_hash:
        return True  # never finished, or the campaign changed this trial's config
    if record.get("status") == "completed":
        return False
    if record.get("status") == "failed":
        return retry_failed
    return True


def software_versions() -> dict[str, str]:
    """What produced a trial: Python, MuJoCo, Drake (a result is only comparable with
    results of the same physics; constraints.txt pins the committed ones)."""
    import importlib.metadata
    import platform

    version = importlib.metadata.version
    return {"python": platform.python_version(), "mujoco": version("mujoco"), "drake": version("drake")}


def not_run_record(spec: TrialSpec, kind: str, message: str) -> dict:
    return {
        **spec.as_dict(),
        "status": "not_run",
        "failure": {"kind": kind, "message": message},
        "sim_status": None,
        "wall_s": 0.0,
        "host": socket.gethostname(),
        "finished_at": _now(),
    }


def record_not_run(trial_dir: pathlib.Path, spec: TrialSpec, kind: str, message: str) -> dict:
    """Write a ``not_run`` record (nothing was simulated) into a fresh ``trial_dir``."""
    trial_dir = fresh_trial_folder(trial_dir, spec)
    record = not_run_record(spec, kind, message)
    write_json_atomic(trial_dir / TRIAL_RECORD, record)
    return record


@contextlib.contextmanager
def redirect_output(path: pathlib.Path):
    """Send this process's stdout and stderr (file descriptors too: Drake and MuJoCo
    print from C++) to ``path`` while a trial runs, so parallel trials do not interleave
    on the terminal and each folder keeps its own log."""
    sys.stdout.flush()
    sys.stderr.flush()
    saved = os.dup(1), os.dup(2)
    with open(path, "a", encoding="utf-8") as log:
        os.dup2(log.fileno(), 1)
        os.dup2(log.fileno(), 2)
        try:
            with contextlib.redirect_stdout(log), contextlib.redirect_stderr(log):
                yield log
        finally:
            sys.stdout.flush()
            sys.stderr.flush()
            os.dup2(saved[0], 1)
            os.dup2(saved[1], 2)
            os.close(saved[0])
            os.close(saved[1])


def _failure_kind(exc: BaseException) -> str:
    from primpc_drake.scenes.grasp import GraspNotFound

    if isinstance(exc, GraspNotFound):
        return "grasp_not_found"
    if isinstance(exc, ValueError) and str(exc).startswith("unknown task "):
        return "unknown_task"
    return "error"


def execute_trial(spec: TrialSpec, trial_dir: str | os.PathLike, capture_output: bool = True) -> dict:
    """Run ``spec`` as a closed-loop simulation in ``trial_dir`` (emptied first) and
    return its record (also written as ``trial.json`` unless interrupted)."""
    from primpc_drake.config.simulation import SimulationConfig, config_from_yaml
    from primpc_drake.run.simulation_run import run_simulation

    trial_dir = fresh_trial_folder(trial_dir, spec)
    record = {
        **spec.as_dict(),
        "status": None,
        "failure": None,
        "sim_status": None,
        "host": socket.gethostname(),
        "versions": software_versions(),
        "started_at": _now(),
    }
    started = time.perf_counter()
    output = redirect_output(trial_dir / TRIAL_LOG) if capture_output else contextlib.nullcontext()
    with output:
        try:
            config = config_from_yaml(data=spec.config_yaml, schema=SimulationConfig)
            result = run_simulation(
                config,
                trial_dir,
                progress=False,
                folder_kind="trial",
                extra_entries=(TRIAL_RECORD, TRIAL_LOG),
                describe_folder=False,  # the campaign folder's README.md and schema.json describe every trial
            )
            record["sim_status"] = result.status
            record["status"] = "completed" if result.status == "completed" else "interrupted"
            # What the report checks the folder's metrics against (a run written over them later).
            record["metrics_sha256"] = file_sha256(trial_dir / "metrics.json")
        except KeyboardInterrupt:
            record["status"] = "interrupted"
        except Exception as exc:  # noqa: BLE001 -- a failed trial is a result, not a crash
            kind = _failure_kind(exc)
            record["status"] = {"unknown_task": "not_run", "grasp_not_found": "failed"}.get(kind, "error")
            record["failure"] = {"kind": kind, "message": f"{type(exc).__name__}: {exc}"}
            traceback.print_exc()
    record["wall_s"] = time.perf_counter() - started
    record["finished_at"] = _now()
    if record["status"] != "interrupted":
        write_json_atomic(trial_dir / TRIAL_RECORD, record)
    return record
