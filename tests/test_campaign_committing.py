"""``tools/run_campaign_committing.sh`` keeps a running campaign's progress in one commit
per session: it amends its own commit while that is HEAD, starts a new one when someone
else committed on top, and never commits a trial that has not finished. Run in a
temporary git repository, with a fake ``primpc`` that writes trial folders."""

from __future__ import annotations

import os
import pathlib
import stat
import subprocess

import pytest

TOOL = pathlib.Path(__file__).resolve().parents[1] / "tools" / "run_campaign_committing.sh"

# "campaign run CAMPAIGN --out OUT ...": finish trials FAKE_FROM..FAKE_TO (one every 0.3 s),
# then leave one started and unfinished (a log, no trial.json); with FAKE_FOREIGN_AFTER=k,
# once the progress commit of k trials is HEAD, someone else commits on top.
# "campaign report OUT": writes OUT/report/report.md.
FAKE_PRIMPC = r"""#!/usr/bin/env bash
set -eu
if [ "$1 $2" = "campaign report" ]; then
  mkdir -p "$3/report"; echo "report of $(find "$3" -name trial.json | wc -l) trials" > "$3/report/report.md"; exit 0
fi
out=$5  # campaign run CAMPAIGN --out OUT ...
mkdir -p "$out"; echo "name: demo" > "$out/campaign.yaml"
for k in $(seq "$FAKE_FROM" "$FAKE_TO"); do
  trial="$out/ours/trial_$(printf %03d "$k")"
  mkdir -p "$trial"; echo "trial $k ran" > "$trial/log.txt"
  sleep 0.3
  echo '{"status": "completed"}' > "$trial/trial.json"
  if [ "$k" = "${FAKE_FOREIGN_AFTER:-}" ]; then
    for _ in $(seq 100); do
      git log -1 --format=%s | grep -q ": $((k + 1)) finished" && break
      sleep 0.1
    done
    git commit -q --allow-empty -m "someone else's commit"
  fi
done
running="$out/ours/trial_$(printf %03d $((FAKE_TO + 1)))"
mkdir -p "$running"; echo "still running" > "$running/log.txt"
"""


def _git(repo: pathlib.Path, *args: str) -> str:
    return subprocess.run(["git", *args], cwd=repo, check=True, capture_output=True, text=True).stdout


@pytest.fixture
def repo(tmp_path):
    repo = tmp_path / "repo"
    repo.mkdir()
    bin_dir = tmp_path / "bin"
    bin_dir.mkdir()
    fake = bin_dir / "primpc"
    fake.write_text(FAKE_PRIMPC)
    fake.chmod(fake.stat().st_mode | stat.S_IXUSR)
    env = {
        **os.environ,
        "PATH": f"{bin_dir}{os.pathsep}{os.environ['PATH']}",
        "GIT_CONFIG_GLOBAL": os.devnull,
        "GIT_CONFIG_NOSYSTEM": "1",
        "PRIMPC_COMMIT_EVERY_S": "0.1",
    }
    _git(repo, "init", "-q")
    for key, value in (("user.name", "t"), ("user.email", "t@example.com"), ("commit.gpgsign", "false")):
        _git(repo, "config", key, value)
    (repo / "README.md").write_text("a project\n")
    _git(repo, "add", "README.md")
    _git(repo, "commit", "-q", "-m", "initial")
    return repo, env


def _session(repo: pathlib.Path, env: dict, first: int, last: int, **extra: str) -> None:
    env = {**env, "FAKE_FROM": str(first), "FAKE_TO": str(last), **extra}
    cmd = ["bash", str(TOOL), "campaigns/demo.yaml", "results/demo", "--workers", "1"]
    subprocess.run(cmd, cwd=repo, env=env, check=True, timeout=60, capture_output=True)


def _subjects(repo: pathlib.Path) -> list[str]:
    return _git(repo, "log", "--format=%s").splitlines()


def test_a_session_is_one_progress_commit_of_its_finished_trials(repo):
    repo, env = repo
    (repo / "README.md").write_text("a project, edited\n")
    _git(repo, "add", "README.md")  # someone's staged change: not the tool's to commit
    _session(repo, env, 0, 2)
    assert _subjects(repo) == ["results/demo: 3 finished trial(s) [campaign progress]", "initial"]
    tracked = _git(repo, "ls-files", "results").split()
    assert sorted(tracked) == [
        "results/demo/campaign.yaml",
        *(f"results/demo/ours/trial_00{k}/{name}" for k in range(3) for name in ("log.txt", "trial.json")),
        "results/demo/report/report.md",
    ]  # trial_003 is still running: its log stays out of git
    assert _git(repo, "show", "HEAD:results/demo/report/report.md") == "report of 3 trials\n"
    assert _git(repo, "diff", "--cached", "--name-only").split() == ["README.md"]
    assert _git(repo, "show", "HEAD:README.md") == "a project\n"


def test_a_new_session_and_a_commit_by_someone_else_start_new_progress_commits(repo):
    repo, env = repo
    _session(repo, env, 0, 1)
    _session(repo, env, 2, 3)  # a later session: its own commit, the earlier one stays
    _session(repo, env, 4, 5, FAKE_FOREIGN_AFTER="4")  # someone commits after trial 4
    assert _subjects(repo) == [
        "results/demo: 6 finished trial(s) [campaign progress]",
        "someone else's commit",
        "results/demo: 5 finished trial(s) [campaign progress]",
        "results/demo: 4 finished trial(s) [campaign progress]",
        "results/demo: 2 finished trial(s) [campaign progress]",
        "initial",
    ]
    assert "results/demo/ours/trial_005/trial.json" in _git(repo, "ls-files", "results").split()
