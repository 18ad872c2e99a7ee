"""Running a tiny campaign: run folders, resuming, failures as results, Ray, the CLI."""

from __future__ import annotations

import argparse
import json
import pathlib

import pytest

from primpc_drake.campaigns import trial_exec
from primpc_drake.campaigns.runner import run_campaign
from primpc_drake.campaigns.trials import plan_trials
from primpc_drake.config.campaign import campaign_from_mapping

pytestmark = pytest.mark.slow  # closed loops, processes, notebooks: deselect with -m 'not slow'

TINY = {
    "name": "tiny",
    "trials": 2,
    "duration_s": 0.3,
    "base": {
        "controller": {"planner": {"num_samples": 8, "optimizer": {"num_elites": 2}}},
        "logging": {"plots": False, "replay": False},
    },
    "conditions": [
        {"name": "ours", "label": "Ours"},
        {"name": "no_constraint", "label": "No constraint", "task_options": {"drop_constraint": False}},
    ],
    "experiments": [
        {"name": "ablation", "kind": "rotation_ablation", "reference": "ours", "conditions": ["ours", "no_constraint"]}
    ],
}


def records(out: pathlib.Path) -> dict[str, dict]:
    return {str(p.parent.relative_to(out)): json.loads(p.read_text()) for p in sorted(out.glob("*/trial_*/trial.json"))}


@pytest.fixture(scope="module")
def tiny_campaign(tmp_path_factory):
    """The tiny campaign, run once with a pool of 2 worker processes."""
    out = tmp_path_factory.mktemp("campaign") / "tiny"
    campaign = campaign_from_mapping(TINY)
    summary = run_campaign(campaign, out, workers=2, progress=False, log=lambda _: None)
    return campaign, out, summary


def test_a_campaign_writes_one_run_folder_per_trial(tiny_campaign):
    campaign, out, summary = tiny_campaign
    assert summary.status == "completed" and (summary.completed, summary.not_run, summary.failed) == (4, 0, 0)
    found = records(out)
    assert sorted(found) == ["no_constraint/trial_000", "no_constraint/trial_001", "ours/trial_000", "ours/trial_001"]
    for name in ("ours/trial_000", "no_constraint/trial_001"):
        record = found[name]
        assert record["status"] == "completed" and record["sim_status"] == "completed"
        folder = out / name
        for artifact in ("config.yaml", "signals.npz", "metrics.json", "log.txt"):
            assert (folder / artifact).is_file(), artifact
        metrics = json.loads((folder / "metrics.json").read_text())
        assert metrics["simulated_s"] == pytest.approx(0.3) and "attempts" in metrics["task_metrics"]
        assert metrics["config"]["scene"]["object_offset_m"] == record["object_offset_m"]
    assert found["ours/trial_001"]["seed"] == 1 and found["no_constraint/trial_001"]["seed"] == 1
    assert (out / "campaign.yaml").is_file() and len(json.loads((out / "plan.json").read_text())) == 4


def test_the_campaign_folder_describes_its_trials_once_and_no_trial_has_its_own(tiny_campaign):
    _, out, _ = tiny_campaign
    schema = json.loads((out / "schema.json").read_text())
    assert schema["campaign"] == "tiny" and "signals.npz" in schema["trial_files"]
    assert (out / "README.md").read_text().startswith("# Campaign `tiny`")
    for trial in sorted(out.glob("*/trial_*")):
        assert (trial / "signals.npz").is_file() and (trial / "main_signals.csv").is_file()
        assert not (trial / "README.md").exists() and not (trial / "schema.json").exists(), trial


def test_rerunning_resumes_without_redoing_finished_trials(tiny_campaign, tmp_path):
    campaign, out, _ = tiny_campaign
    before = {k: v["finished_at"] for k, v in records(out).items()}
    again = run_campaign(campaign, out, workers=2, progress=False, log=lambda _: None)
    assert (again.ran, again.already_finished, again.not_run) == (0, 4, 0)
    after = records(out)
    assert all(after[k]["finished_at"] == before[k] for k in before)
    # A killed trial leaves a folder without trial.json: only it reruns, in a clean folder.
    killed = out / "ours" / "trial_001"
    (killed / trial_exec.TRIAL_RECORD).unlink()
    (killed / "stale.txt").write_text("from the killed attempt")
    resumed = run_campaign(campaign, out, workers=1, progress=False, log=lambda _: None)
    assert (resumed.ran, resumed.completed, resumed.already_finished) == (1, 1, 3)
    assert not (killed / "stale.txt").exists() and (killed / trial_exec.TRIAL_RECORD).is_file()


def test_a_changed_condition_reruns_only_its_trials(tiny_campaign, tmp_path):
    _, out, _ = tiny_campaign
    changed = json.loads(json.dumps(TINY))
    changed["conditions"][1]["duration_s"] = 0.2
    summary = run_campaign(campaign_from_mapping(changed), out, workers=1, progress=False, log=lambda _: None)
    assert (summary.ran, summary.already_finished) == (2, 2)
    assert json.loads((out / "no_constraint" / "trial_000" / "metrics.json").read_text())[
        "simulated_s"
    ] == pytest.approx(0.2)
    run_campaign(campaign_from_mapping(TINY), out, workers=1, progress=False, log=lambda _: None)  # restore


def test_a_placement_without_a_grasp_is_a_recorded_failure_not_a_crash(tmp_path):
    # The prism 3 cm under the palm: the grasp search finds it touching the palm.
    base = {"scene": {"object_offset_m": [0.01, -0.01, 0.03]}, "logging": {"plots": False, "replay": False}}
    document = {
        "name": "bad",
        "trials": 1,
        "duration_s": 0.1,
        "base": base,
        "conditions": [{"name": "ours", "num_samples": 4, "vary_placement": False}],
    }
    campaign = campaign_from_mapping(document)
    summary = run_campaign(campaign, tmp_path, workers=1, progress=False, log=lambda _: None)
    assert (summary.status, summary.failed) == ("completed", 1)
    record = records(tmp_path)["ours/trial_000"]
    assert record["status"] == "failed" and record["failure"]["kind"] == "grasp_not_found"
    assert "palm" in record["failure"]["message"]
    assert "GraspNotFound" in (tmp_path / "ours" / "trial_000" / "log.txt").read_text()
    assert run_campaign(campaign, tmp_path, workers=1, progress=False, log=lambda _: None).ran == 0
    assert run_campaign(campaign, tmp_path, workers=1, progress=False, retry_failed=True, log=lambda _: None).ran == 1


def test_ctrl_c_leaves_the_trial_unfinished_and_stops_the_campaign(tmp_path, monkeypatch):
    import primpc_drake.run.simulation_run as sim_run

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(sim_run, "run_simulation", interrupted)
    campaign = campaign_from_mapping({**TINY, "conditions": TINY["conditions"][:1], "experiments": []})
    summary = run_campaign(campaign, tmp_path, workers=1, progress=False, log=lambda _: None)
    assert (summary.status, summary.interrupted, summary.ran) == ("interrupted", 1, 1)  # the second never started
    assert records(tmp_path) == {} and (tmp_path / "ours" / "trial_000").is_dir()


def test_ray_runs_the_same_trials_into_the_same_folders(tiny_campaign, tmp_path):
    ray = pytest.importorskip("ray")
    _, local_out, _ = tiny_campaign
    campaign = campaign_from_mapping({**TINY, "conditions": TINY["conditions"][:1], "experiments": []})
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False, configure_logging=False)
    try:
        summary = run_campaign(campaign, tmp_path, ray_address="local", progress=False, log=lambda _: None)
    finally:
        ray.shutdown()
    assert (summary.status, summary.completed) == ("completed", 2)
    for k in (0, 1):
        name = f"ours/trial_{k:03d}"
        remote = json.loads((tmp_path / name / "metrics.json").read_text())
        local = json.loads((local_out / name / "metrics.json").read_text())
        assert remote["task_metrics"] == local["task_metrics"]  # deterministic, wherever it ran
        assert records(tmp_path)[name]["config_hash"] == records(local_out)[name]["config_hash"]


def test_ray_path_without_ray_says_how_to_install_it(monkeypatch):
    import builtins

    from primpc_drake.campaigns import ray_backend

    real_import = builtins.__import__

    def no_ray(name, *args, **kwargs):
        if name == "ray":
            raise ImportError("no ray here")
        return real_import(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", no_ray)
    with pytest.raises(RuntimeError, match=r"pip install 'primpc-drake\[ray\]'"):
        ray_backend.import_ray()


def test_cli_dry_run_and_report(tiny_campaign, tmp_path, capsys):
    from primpc_drake.cli.campaign import add_campaign_parser

    _, out, _ = tiny_campaign
    parser = argparse.ArgumentParser()
    add_campaign_parser(parser.add_subparsers())
    path = tmp_path / "tiny.yaml"
    import yaml

    path.write_text(yaml.safe_dump(TINY))
    args = parser.parse_args(["campaign", "run", str(path), "--dry-run", "--out", str(tmp_path / "x")])
    assert args.func(args) == 0
    printed = capsys.readouterr().out
    assert "ours: 2 x 0.3 s, task rotation, N = 8" in printed and "4 trials" in printed
    assert not (tmp_path / "x").exists()
    args = parser.parse_args(["campaign", "report", str(out)])
    assert args.func(args) == 0
    report = (out / "report" / "report.md").read_text()
    assert "## ablation" in report
    assert len(plan_trials(campaign_from_mapping(TINY))) == 4


def test_one_run_per_campaign_folder_at_a_time(tmp_path, monkeypatch):
    import primpc_drake.run.simulation_run as sim_run
    from primpc_drake.core.folders import LOCK_FILE, folder_lock

    def broken(*args, **kwargs):
        raise RuntimeError("not run in this test")

    monkeypatch.setattr(sim_run, "run_simulation", broken)  # workers=1 runs in this process
    campaign = campaign_from_mapping({**TINY, "conditions": TINY["conditions"][:1], "experiments": []})
    with folder_lock(tmp_path, "campaign folder"):  # another run holds it
        with pytest.raises(RuntimeError, match="is in use by process"):
            run_campaign(campaign, tmp_path, workers=1, progress=False, log=lambda _: None)
    (tmp_path / LOCK_FILE).write_text("999999999")  # left by a run that died: the lock is free
    assert run_campaign(campaign, tmp_path, workers=1, progress=False, log=lambda _: None).errors == 2
    assert not (tmp_path / LOCK_FILE).exists()


def test_an_exception_in_the_loop_is_recorded_as_an_error_and_rerun_next_time(tmp_path, monkeypatch):
    import primpc_drake.run.simulation_run as sim_run

    def broken(*args, **kwargs):
        raise RuntimeError("the diagram cannot drive this task yet")

    monkeypatch.setattr(sim_run, "run_simulation", broken)
    campaign = campaign_from_mapping({**TINY, "trials": 1, "conditions": TINY["conditions"][:1], "experiments": []})
    summary = run_campaign(campaign, tmp_path, workers=1, progress=False, log=lambda _: None)
    assert (summary.status, summary.errors, summary.completed) == ("completed", 1, 0)
    record = records(tmp_path)["ours/trial_000"]
    assert record["status"] == "error" and "cannot drive this task yet" in record["failure"]["message"]
    monkeypatch.undo()  # "fixed": the next run reruns it
    again = run_campaign(campaign, tmp_path, workers=1, progress=False, log=lambda _: None)
    assert (again.ran, again.completed) == (1, 1)


@pytest.mark.timeout(120)
def test_sigterm_stops_a_campaign_as_ctrl_c_does_even_started_with_sigint_ignored(tmp_path):
    import signal
    import subprocess
    import sys
    import time

    from pydrake.common.yaml import yaml_dump

    campaign = {**TINY, "name": "term", "trials": 1, "duration_s": 60.0, "conditions": TINY["conditions"][:1]}
    campaign.pop("experiments")
    path = tmp_path / "term.yaml"
    path.write_text(yaml_dump(campaign))
    out = tmp_path / "out"
    ignore_sigint = lambda: signal.signal(signal.SIGINT, signal.SIG_IGN)  # noqa: E731 -- as under nohup / a script's `&`
    process = subprocess.Popen(
        [sys.executable, "-m", "primpc_drake.cli", "campaign", "run", str(path), "--out", str(out), "--quiet"],
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
        preexec_fn=ignore_sigint,
    )
    deadline = time.monotonic() + 60
    while not (out / "ours" / "trial_000" / "config.yaml").exists() and time.monotonic() < deadline:
        time.sleep(0.2)
    time.sleep(3.0)  # inside the trial's closed loop
    process.send_signal(signal.SIGTERM)
    output, _ = process.communicate(timeout=60)
    assert process.returncode == 130, output
    assert "1 interrupted" in output
    assert not (out / "ours" / "trial_000" / "trial.json").exists()  # not finished: the next run reruns it
    assert (out / "ours" / "trial_000" / "log.txt").exists()
