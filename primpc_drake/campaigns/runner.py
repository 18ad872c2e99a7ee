"""``run_campaign``: every unfinished trial of a campaign, locally or on a Ray cluster.

Output folder::

    OUT/campaign.yaml               the campaign as run (what ``campaign report`` reads)
    OUT/plan.json                   every trial: condition, index, seed, placement, cost
    OUT/README.md, OUT/schema.json  this layout and the trial folders' format, once for all trials
    OUT/<condition>/trial_<k>/      the trial's run folder (``primpc sim``, without its own
                                    README.md and schema.json) + trial.json, log.txt
    OUT/.primpc-folder              marks OUT as this campaign's folder (``core.folders``);
                                    OUT/.primpc.lock is held while a ``campaign run`` writes it

Resuming: a trial whose ``trial.json`` says completed (or failed: no grasp for its
placement) with the same config hash is not rerun (``trial_exec`` lists the statuses),
so rerunning the command continues where it stopped; a killed run loses only the
trials that were in progress.

Local parallelism: a process pool (spawned, not forked: Drake and MuJoCo threads do not
survive a fork) of ``cores // threads_per_trial`` workers, at most that many trials in
flight so that Ctrl-C stops promptly. Progress is weighted by each trial's estimated
cost, so the ETA holds when N and durations differ between conditions.
"""

from __future__ import annotations

import concurrent.futures
import contextlib
import dataclasses
import json
import multiprocessing
import os
import pathlib
import signal
import sys
import time
from collections.abc import Callable, Iterator

from pydrake.common.yaml import yaml_dump

from primpc_drake.campaigns.trial_exec import (
    TRIAL_LOG,
    TRIAL_RECORD,
    check_trial_folder,
    execute_trial,
    needs_run,
    read_trial_record,
    record_not_run,
    write_json_atomic,
)
from primpc_drake.campaigns.trials import TrialSpec, estimate_campaign, plan_trials, run_order
from primpc_drake.config.campaign import CampaignConfig
from primpc_drake.core.paths import own_output_dir

CAMPAIGN_FILE = "campaign.yaml"
PLAN_FILE = "plan.json"
README_FILE = "README.md"
SCHEMA_FILE = "schema.json"
CAMPAIGN_FORMAT = "primpc-campaign/1"
CAMPAIGN_FILES = {
    CAMPAIGN_FILE: "the campaign as run (primpc campaign run resumes from it, primpc campaign report reads it)",
    PLAN_FILE: "every trial: condition, index, seed, placement, config hash, estimated cost",
    README_FILE: "this layout and the trial folders' format, for people",
    SCHEMA_FILE: "this layout and the trial folders' format, machine-readably",
    "report/": "report.md, report.html and figures/ (primpc campaign report)",
    "<condition>/trial_<k>/": "one trial's folder (trial_files)",
}
TRIAL_FILES = {
    TRIAL_RECORD: "how the trial ended: status, seed, placement, config hash, software versions, wall time",
    TRIAL_LOG: "what the trial printed",
}


@dataclasses.dataclass(frozen=True)
class CampaignRunSummary:
    """What one ``run_campaign`` call did. ``status``: completed | interrupted."""

    out_dir: pathlib.Path
    status: str
    total: int
    already_finished: int
    ran: int
    completed: int
    failed: int
    errors: int
    not_run: int
    interrupted: int
    wall_s: float
    already_completed: int = 0  # of already_finished: completed; the rest failed earlier
    already_failed: int = 0

    def describe(self) -> str:
        return (
            f"{self.status}: {self.ran} trial(s) run in {self.wall_s:.0f} s ({self.completed} completed, "
            f"{self.failed} failed, {self.errors} error(s), {self.not_run} not run, "
            f"{self.interrupted} interrupted); "
            f"{self.already_finished} of {self.total} were already finished"
        )


def campaign_to_dict(campaign: CampaignConfig) -> dict:
    """Plain data (tuples as lists; the base as Drake's YAML sees it, a tagged union's
    member as a mapping with its ``_tag``) that ``campaign_from_mapping`` reads back."""
    from pydrake.common.yaml import yaml_load

    from primpc_drake.config.simulation import config_to_yaml

    def plain(value):
        if isinstance(value, dict):
            return {k: plain(v) for k, v in value.items()}
        if isinstance(value, list | tuple):
            return [plain(v) for v in value]
        return value

    data = plain(dataclasses.asdict(campaign))
    data["base"] = yaml_load(data=config_to_yaml(campaign.base))
    return data


def campaign_schema(campaign: CampaignConfig) -> dict:
    """``schema.json`` of a campaign folder: its files, and its trial folders' files and
    signals (what a ``primpc sim`` run folder's own schema says, less what varies per
    trial: the columns follow the trial's model, the sample periods its config.yaml)."""
    from primpc_drake.config.simulation import LOG_PERIOD_FIELDS
    from primpc_drake.run.run_folder import (
        FORMAT,
        RUN_FILES,
        SIGNAL_DESCRIPTIONS,
        TIME_CONVENTION,
    )

    return {
        "format": CAMPAIGN_FORMAT,
        "campaign": campaign.name,
        "files": dict(CAMPAIGN_FILES),
        "trial_format": FORMAT,
        "trial_files": {**TRIAL_FILES, **RUN_FILES},
        "committed_trial_files": [TRIAL_RECORD, TRIAL_LOG, "config.yaml", "metrics.json"],
        "signals": {
            name: {"description": text, "sample_period_s": f"the trial's config.yaml {LOG_PERIOD_FIELDS[name]}"}
            for name, text in SIGNAL_DESCRIPTIONS.items()
        },
        "columns": (
            "as in each description's brackets; qpos / qvel entries are named qpos:<joint> / qvel:<joint>, "
            "a free joint's as <joint>.x/y/z/qw/qx/qy/qz and <joint>.vx/vy/vz/wx_body/wy_body/wz_body"
        ),
        "time": TIME_CONVENTION,
    }


def campaign_readme(campaign: CampaignConfig) -> str:
    """``README.md`` of a campaign folder: what it holds, how to resume and report it, and
    the run-folder format every trial folder follows."""
    from primpc_drake.run.run_folder import README as RUN_FOLDER_README

    description = f"\n{campaign.description.strip()}\n" if campaign.description.strip() else ""
    return (
        f"# Campaign `{campaign.name}`\n{description}\n"
        "Written by `primpc campaign run`; `primpc campaign run FOLDER/campaign.yaml --out FOLDER`\n"
        "resumes it (finished trials are kept) and `primpc campaign report FOLDER` rewrites\n"
        "`report/`.\n\n"
        "    campaign.yaml            the campaign as run\n"
        "    plan.json                every trial: condition, index, seed, placement, config hash, cost\n"
        "    report/                  report.md, report.html, figures/\n"
        "    README.md, schema.json   this description (schema.json: machine-readably)\n"
        "    <condition>/trial_<k>/   one trial: trial.json (how it ended), log.txt (what it printed),\n"
        "                             and the run folder below without its own README.md and schema.json\n\n"
        "Committed trials keep trial.json, log.txt, config.yaml and metrics.json; the logs\n"
        "(signals.npz, main_signals.csv, plots/, replay.html) stay on the machine that ran them.\n\n"
        "## Trial folders (run folders)\n\n" + RUN_FOLDER_README
    )


def write_campaign_description(out_dir: str | os.PathLike, campaign: CampaignConfig) -> None:
    """Write the campaign folder's README.md and schema.json (the same text for the same
    campaign: a resumed campaign rewrites them unchanged)."""
    out = pathlib.Path(out_dir)
    (out / README_FILE).write_text(campaign_readme(campaign))
    write_json_atomic(out / SCHEMA_FILE, campaign_schema(campaign))


def default_workers(threads_per_trial: int) -> int:
    """Trials at once on this machine: every core busy, none oversubscribed."""
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)
    return max(1, cores // max(1, threads_per_trial))


def is_legacy_campaign_folder(path: pathlib.Path, name: str) -> bool:
    """A campaign folder from before folder markers (the committed ``results/*``): its
    ``campaign.yaml`` names campaign ``name`` and a ``plan.json`` lies beside it. Such a
    folder is resumed by that campaign only, and marked as its folder then."""
    import yaml

    if not ((path / CAMPAIGN_FILE).is_file() and (path / PLAN_FILE).is_file()):
        return False
    try:
        document = yaml.safe_load((path / CAMPAIGN_FILE).read_text(encoding="utf-8"))
    except (OSError, ValueError, yaml.YAMLError):
        return False
    return isinstance(document, dict) and document.get("name") == name


def campaign_folder_check(name: str) -> dict:
    """Keyword arguments of ``core.paths.check_output_dir`` / ``own_output_dir`` for the
    folder of campaign ``name``: a new or empty folder, its own marked folder, or its
    legacy folder."""
    return {"legacy": lambda path: is_legacy_campaign_folder(path, name), "campaign": name}


def _cost(spec: TrialSpec) -> int:
    return max(1, round(spec.estimated_core_s))  # whole units: the bar's sums stay exact


class _Progress:
    """tqdm over trials, advanced by estimated cost so its ETA is in wall time."""

    def __init__(self, specs: list[TrialSpec], done: list[TrialSpec], enabled: bool):
        self.trials_total, self.trials_done, self.failed = len(specs) + len(done), len(done), 0
        self.bar = None
        if enabled:
            from tqdm import tqdm

            self.bar = tqdm(
                total=sum(map(_cost, specs + done)),
                initial=sum(map(_cost, done)),
                file=sys.stderr,
                dynamic_ncols=True,
                desc="trials",
                postfix=self._text(),
                bar_format="{desc} {percentage:3.0f}%|{bar}| [{elapsed}<{remaining}] {postfix}",
            )

    def _text(self) -> str:
        return f"{self.trials_done}/{self.trials_total} trials" + (f", {self.failed} failed" if self.failed else "")

    def _postfix(self, refresh: bool = True) -> None:
        if self.bar is not None:
            self.bar.set_postfix_str(self._text(), refresh=refresh)

    def advance(self, spec: TrialSpec, record: dict) -> None:
        if record["status"] == "interrupted":
            return
        self.trials_done += 1
        self.failed += record["status"] in ("failed", "error", "not_run")
        if self.bar is not None:
            self._postfix(refresh=False)
            self.bar.update(_cost(spec))

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


_IN_TRIAL = False  # in a pool worker: is a trial running now?


def _on_sigint(signum, frame) -> None:
    # Ctrl-C reaches every process of the terminal's group. A worker in a trial stops it
    # (run_simulation then writes its partial log); an idle worker ignores it and is
    # ended by the pool's shutdown instead of dying with a traceback. Only the first one
    # counts: the runner forwards Ctrl-C too, and a second interrupt would cut short the
    # writing of the partial log.
    global _IN_TRIAL
    if _IN_TRIAL:
        _IN_TRIAL = False
        raise KeyboardInterrupt


def _pool_initializer() -> None:
    import warnings

    warnings.filterwarnings("ignore", message="Attach conflict")
    signal.signal(signal.SIGINT, _on_sigint)


def _pool_worker(spec: TrialSpec, trial_dir: str) -> dict:
    global _IN_TRIAL
    _IN_TRIAL = True
    try:
        return execute_trial(spec, trial_dir)
    finally:
        _IN_TRIAL = False


def _interrupted(spec: TrialSpec, message: str) -> dict:
    return {**spec.as_dict(), "status": "interrupted", "failure": {"kind": "interrupted", "message": message}}


def run_local(specs: list[TrialSpec], out: pathlib.Path, workers: int) -> Iterator[tuple[TrialSpec, dict]]:
    """Yield (spec, record) as trials finish; 1 worker runs in this process."""
    if workers <= 1:
        for spec in specs:
            record = execute_trial(spec, out / spec.folder)
            yield spec, record
            if record["status"] == "interrupted":
                return
        return
    context = multiprocessing.get_context("spawn")
    pool = concurrent.futures.ProcessPoolExecutor(workers, mp_context=context, initializer=_pool_initializer)
    queue, running, stop = iter(specs), {}, False

    def submit() -> None:
        spec = next(queue, None)
        if spec is not None:
            running[pool.submit(_pool_worker, spec, str(out / spec.folder))] = spec

    try:
        for _ in range(workers):
            submit()
        while running:
            finished, _ = concurrent.futures.wait(running, return_when=concurrent.futures.FIRST_COMPLETED)
            for future in finished:
                spec = running.pop(future)
                try:
                    record = future.result()
                except concurrent.futures.process.BrokenProcessPool:
                    # A worker died (killed, or a crash in native code): the trials in
                    # flight are lost; say so and stop, the next run resumes them.
                    record, stop = _interrupted(spec, "a worker process died; rerun to resume"), True
                yield spec, record
                stop = stop or record["status"] == "interrupted"
                if not stop:
                    submit()
    except BaseException:
        _stop_workers(pool, list(running))
        raise
    finally:
        pool.shutdown(wait=True, cancel_futures=True)


def _stop_workers(pool: concurrent.futures.ProcessPoolExecutor, running: list, grace_s: float = 20.0) -> None:
    """Ctrl-C: ask the workers to stop their trials (SIGINT lets ``run_simulation`` write
    its partial log; idle workers ignore it), wait ``grace_s`` for the trials in flight,
    then end the workers still busy."""
    processes = list(getattr(pool, "_processes", {}).values())  # no public handle on them
    for process in processes:
        with contextlib.suppress(OSError):
            os.kill(process.pid, signal.SIGINT)
    _, late = concurrent.futures.wait(running, timeout=grace_s)
    if late:
        for process in processes:
            process.terminate()


def _pending(specs: list[TrialSpec], out: pathlib.Path, retry_failed: bool):
    """(trials to run, trials already finished, not_run records written now)."""
    from primpc_drake.tasks.registry import task_names

    known = set(task_names())
    todo, done, not_run = [], [], []
    for spec in specs:  # first: a folder that is not this campaign's trial stops the run before any trial
        check_trial_folder(out / spec.folder, spec)
    for spec in specs:
        if not needs_run(read_trial_record(out / spec.folder), spec, retry_failed):
            done.append(spec)
        elif spec.task not in known:
            # Recorded (so the report names it) but never "finished": once the task is
            # registered, the next ``campaign run`` runs it.
            message = f"unknown task {spec.task!r}; known tasks: {sorted(known)}"
            not_run.append((spec, record_not_run(out / spec.folder, spec, "unknown_task", message)))
        else:
            todo.append(spec)
    return todo, done, not_run


def run_campaign(
    campaign: CampaignConfig,
    out_dir: str | os.PathLike,
    *,
    workers: int | None = None,
    ray_address: str | None = None,
    progress: bool = True,
    retry_failed: bool = False,
    log: Callable[[str], None] | None = None,
    campaign_file: str | os.PathLike | None = None,
) -> CampaignRunSummary:
    """Run the campaign's unfinished trials into ``out_dir``.

    ``workers``: trials at once (default ``cores // threads_per_trial``; with Ray, the
    cluster decides). ``ray_address``: run on that Ray cluster (``auto``, ``ray://..``
    or ``local`` to start one here); an already initialised Ray is used as it is.
    ``out_dir`` must be new, empty or this campaign's folder (``campaign_folder_check``);
    it is locked while the campaign runs. ``campaign_file``: the file the campaign was
    read from; when that is the folder's own ``campaign.yaml``, it is not rewritten.
    """
    log = log or (lambda message: print(message, file=sys.stderr))
    out = pathlib.Path(out_dir)
    started = time.perf_counter()
    with own_output_dir(out, "campaign folder", "campaign", **campaign_folder_check(campaign.name)):
        own_copy = out / CAMPAIGN_FILE
        if campaign_file is None or not (own_copy.exists() and os.path.samefile(campaign_file, own_copy)):
            own_copy.write_text(yaml_dump(campaign_to_dict(campaign)))
        write_campaign_description(out, campaign)
        specs = plan_trials(campaign)
        write_json_atomic(out / PLAN_FILE, [s.as_dict() for s in specs])
        todo, done, not_run = _pending(specs, out, retry_failed)
        todo = run_order(todo)
        for spec, record in not_run:
            log(f"{spec.condition}/trial_{spec.index:03d}: not run: {record['failure']['message']}")
        cores = 1
        if ray_address is None:
            workers = min(workers or default_workers(campaign.threads_per_trial), max(1, len(todo)))
            where, cores = f"{workers} local worker(s) x {campaign.threads_per_trial} thread(s)", workers
        else:
            where = f"Ray cluster {ray_address!r}"
        estimate = estimate_campaign(todo)
        log(
            f"campaign {campaign.name!r}: {len(done)} of {len(todo) + len(done) + len(not_run)} trials finished, "
            f"{len(todo)} to run on {where}: {estimate.describe(cores * campaign.threads_per_trial)}"
        )
        counts = {"completed": 0, "failed": 0, "error": 0, "not_run": len(not_run), "interrupted": 0}
        bar = _Progress(todo, done + [s for s, _ in not_run], progress)
        status, results = "completed", None
        try:
            if ray_address is None:
                results = run_local(todo, out, workers)
            else:
                from primpc_drake.campaigns.ray_backend import run_on_ray

                results = run_on_ray(todo, out, ray_address, campaign.threads_per_trial)
            for spec, record in results:
                counts[record["status"]] = counts.get(record["status"], 0) + 1
                bar.advance(spec, record)
                if record["status"] != "completed":
                    failure = record.get("failure") or {}
                    log(f"{spec.folder}: {record['status']}: {failure.get('message', '')}")
                if record["status"] == "interrupted":
                    status = "interrupted"
        except KeyboardInterrupt:
            status = "interrupted"
        finally:
            if results is not None:
                results.close()  # now, not at garbage collection: stops the workers under the lock
            bar.close()
        if status == "interrupted":
            log("interrupted: trials that were in progress have no trial.json and rerun at the next 'campaign run'")
    ran = counts["completed"] + counts["failed"] + counts["error"] + counts["interrupted"]
    done_completed = sum((read_trial_record(out / spec.folder) or {}).get("status") == "completed" for spec in done)
    return CampaignRunSummary(
        out,
        status,
        len(todo) + len(done) + len(not_run),
        len(done),
        ran,
        counts["completed"],
        counts["failed"],
        counts["error"],
        counts["not_run"],
        counts["interrupted"],
        time.perf_counter() - started,
        done_completed,
        len(done) - done_completed,
    )


def load_plan(out_dir: str | os.PathLike) -> list[dict]:
    return json.loads((pathlib.Path(out_dir) / PLAN_FILE).read_text())
