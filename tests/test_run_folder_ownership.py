"""Run and campaign folders are owned: a folder of the user's files is never written into,
one folder is written by one command at a time, and a campaign report counts only the
trials that are its own."""

from __future__ import annotations

import hashlib
import json
import os
import pathlib
import shutil
import signal
import subprocess
import sys
import threading
import time

import pytest
from test_report import write_synthetic_campaign

from primpc_drake.cli import main
from primpc_drake.core.folders import LOCK_FILE, MARKER_FILE, folder_lock, read_marker, write_marker
from primpc_drake.core.paths import own_output_dir

REPO = pathlib.Path(__file__).resolve().parents[1]


def snapshot(folder: pathlib.Path) -> dict[str, tuple]:
    """Every entry under ``folder`` (itself too): content digest, size and mtime."""
    entries = {}
    for path in [folder, *sorted(folder.rglob("*"))]:
        info = path.stat()
        digest = hashlib.sha256(path.read_bytes()).hexdigest() if path.is_file() else None
        entries[str(path.relative_to(folder))] = (digest, info.st_size, info.st_mtime_ns)
    return entries


def test_out_on_a_folder_of_the_users_files_changes_nothing_in_it(tmp_path, monkeypatch, capsys):
    (tmp_path / "README.md").write_text("# my thesis notes\n")
    (tmp_path / "config.yaml").write_text("seed: 3\nduration_s: 0.05\n")
    (tmp_path / "data").mkdir()
    (tmp_path / "data" / "take1.csv").write_text("1,2,3\n")
    monkeypatch.chdir(tmp_path)
    before = snapshot(tmp_path)
    time.sleep(0.01)  # a write now would show in the mtimes
    code = main(["sim", "hold", "--config", "config.yaml", "--out", ".", "--quiet"])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and "--out" in err[0] and "holds other" in err[0]
    assert snapshot(tmp_path) == before


def test_of_two_threads_racing_for_one_folder_exactly_one_owns_it(tmp_path):
    out, start, results, loser_done = tmp_path / "run", threading.Barrier(2), [], threading.Event()

    def claim() -> None:
        start.wait()
        try:
            owned = own_output_dir(out, "run folder", "run")
        except RuntimeError as exc:
            results.append(str(exc))
            loser_done.set()
            return
        results.append(owned)
        loser_done.wait(30)  # hold it until the other one has tried
        owned.release()

    threads = [threading.Thread(target=claim) for _ in range(2)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join(60)
    errors = [r for r in results if isinstance(r, str)]
    assert len(results) == 2 and len(errors) == 1, results
    assert "is in use by process" in errors[0] and str(out) in errors[0]
    assert read_marker(out)["kind"] == "run" and not (out / LOCK_FILE).exists()


def _primpc(*args: str) -> list[str]:
    return [sys.executable, "-m", "primpc_drake.cli", *args]


@pytest.mark.slow
def test_two_concurrent_sim_runs_on_one_out_cannot_both_write(tmp_path):
    out = tmp_path / "run"
    common = ["sim", "hold", "--samples", "8", "--threads", "1", "--no-plots", "--no-replay", "--quiet"]
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    first = subprocess.Popen(
        _primpc(*common, "--seed", "1", "--seconds", "120", "--timing", "realtime", "--out", str(out)),
        cwd=REPO,
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        deadline = time.monotonic() + 120
        while not (out / LOCK_FILE).exists() or not (out / "config.yaml").exists():  # the first one is writing
            assert first.poll() is None, first.communicate()
            assert time.monotonic() < deadline, "the first run never started writing"
            time.sleep(0.1)
        second = subprocess.run(
            _primpc(*common, "--seed", "2", "--seconds", "0.05", "--out", str(out)),
            cwd=REPO,
            env=env,
            capture_output=True,
            text=True,
            timeout=180,
        )
        assert first.poll() is None, "the first run ended before the second one tried"
        lines = second.stderr.strip().splitlines()
        assert second.returncode == 2 and len(lines) == 1, second.stderr
        assert "in use" in lines[0] and str(out) in lines[0]
        first.send_signal(signal.SIGINT)
        first.communicate(timeout=120)
    finally:
        if first.poll() is None:
            first.kill()
            first.communicate()
    assert "seed: 1" in (out / "config.yaml").read_text()
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["seed"] == 1 and metrics["status"] == "interrupted"
    assert not (out / LOCK_FILE).exists()


def test_a_lock_left_by_a_killed_process_is_free(tmp_path):
    holder = subprocess.Popen(
        [
            sys.executable,
            "-c",
            "import sys, time; from primpc_drake.core.folders import folder_lock\n"
            f"with folder_lock({str(tmp_path)!r}, 'run folder'):\n    print('held', flush=True); time.sleep(600)",
        ],
        stdout=subprocess.PIPE,
        text=True,
    )
    try:
        assert holder.stdout.readline().strip() == "held"
        with pytest.raises(RuntimeError, match=f"in use by process {holder.pid}"):
            with folder_lock(tmp_path, "run folder"):
                pass
    finally:
        holder.kill()
        holder.wait()
    assert (tmp_path / LOCK_FILE).exists()  # killed: it never removed it, but the kernel dropped the lock
    with folder_lock(tmp_path, "run folder"):
        pass


def test_a_rerun_into_our_run_folder_removes_the_earlier_runs_files_first(tmp_path):
    out = tmp_path / "run"
    out.mkdir()
    write_marker(out, "run")
    (out / "replay.html").write_text("the earlier run's replay")
    (out / "plots").mkdir()
    (out / "plots" / "object.png").write_bytes(b"png")
    with own_output_dir(out, "run folder", "run", clear=("replay.html", "plots", "signals.npz")) as owned:
        assert owned.path == out and sorted(p.name for p in out.iterdir()) == sorted([LOCK_FILE, MARKER_FILE])


def _foreign(out: pathlib.Path) -> None:
    """Two trial folders of the synthetic campaign that are not its trials."""
    sim_metrics = {"status": "completed", "task": "hold", "seed": 7, "simulated_s": 2.0, "task_metrics": {}}
    (out / "ours" / "trial_000" / "metrics.json").write_text(json.dumps(sim_metrics))  # a primpc sim run over it
    record = json.loads((out / "ours" / "trial_001" / "trial.json").read_text())
    (out / "ours" / "trial_001" / "trial.json").write_text(json.dumps({**record, "campaign": "another"}))


def test_a_campaign_report_skips_and_names_the_trial_folders_that_are_not_its_trials(tmp_path, capsys):
    out = tmp_path / "synthetic"
    write_synthetic_campaign(out)
    _foreign(out)
    assert main(["campaign", "report", str(out)]) == 0
    warnings = [line for line in capsys.readouterr().err.splitlines() if "not counted" in line]
    assert len(warnings) == 2
    assert "ours/trial_000" in warnings[0] and "metrics.json is of another run" in warnings[0]
    assert "ours/trial_001" in warnings[1] and "campaign 'another'" in warnings[1]
    report = (out / "report" / "report.md").read_text()
    assert "## Trial folders not counted" in report
    assert "| Ours | 350 | 1/3 (2 skipped) |" in report  # only trial 2 of "ours" counts


def test_a_changed_metrics_file_of_a_recorded_trial_is_not_counted(tmp_path):
    from primpc_drake.campaigns.report import load_campaign_folder

    out = tmp_path / "synthetic"
    write_synthetic_campaign(out)
    folder = out / "ours" / "trial_002"
    record = json.loads((folder / "trial.json").read_text())
    digest = hashlib.sha256((folder / "metrics.json").read_bytes()).hexdigest()
    (folder / "trial.json").write_text(json.dumps({**record, "metrics_sha256": digest}))
    assert load_campaign_folder(out)[2][2].status == "completed"
    (folder / "metrics.json").write_text(json.dumps({"simulated_s": 1.0, "task_metrics": {"drops": 0}}))
    row = load_campaign_folder(out)[2][2]
    assert (row.condition, row.index, row.status) == ("ours", 2, "skipped") and "changed" in row.failure


def test_the_committed_quick_campaign_still_reports_every_trial(tmp_path, capsys):
    out = tmp_path / "quick"
    shutil.copytree(REPO / "results" / "quick", out)
    shutil.rmtree(out / "report")
    assert main(["campaign", "report", str(out)]) == 0
    assert "not counted" not in capsys.readouterr().err
    assert (out / "report" / "report.md").read_text() == (
        REPO / "results" / "quick" / "report" / "report.md"
    ).read_text()


def _broken(*args, **kwargs):
    raise RuntimeError("not run in this test")


ONE = {
    "name": "one",
    "trials": 1,
    "duration_s": 0.1,
    "base": {"logging": {"plots": False, "replay": False}},
    "conditions": [{"name": "ours"}],
}


def test_a_campaign_resumed_from_its_own_folders_file_does_not_rewrite_it(tmp_path, monkeypatch, capsys):
    import yaml

    import primpc_drake.run.simulation_run as sim_run

    monkeypatch.setattr(sim_run, "run_simulation", _broken)  # workers=1 runs in this process
    source = tmp_path / "one.yaml"
    source.write_text(yaml.safe_dump(ONE))
    out = tmp_path / "out"
    argv = ["campaign", "run", "--workers", "1", "--no-report", "--quiet", "--out", str(out)]
    assert main([*argv[:2], str(source), *argv[2:]]) == 1  # the trial errs: exit 1
    assert read_marker(out) | {"created_utc": None} == {
        "format": "primpc-folder/1",
        "kind": "campaign",
        "created_utc": None,
        "campaign": "one",
    }
    own = out / "campaign.yaml"
    own.write_text(own.read_text() + "# my note\n")
    before = snapshot(out)["campaign.yaml"]
    time.sleep(0.01)
    assert main([*argv[:2], str(own), *argv[2:]]) == 1
    assert snapshot(out)["campaign.yaml"] == before
    # A folder from before markers (campaign.yaml and plan.json of this campaign) is resumed and marked.
    (out / MARKER_FILE).unlink()
    assert main([*argv[:2], str(source), *argv[2:]]) == 1
    assert read_marker(out)["campaign"] == "one"
    capsys.readouterr()
