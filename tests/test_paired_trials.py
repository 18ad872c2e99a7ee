"""tools/paired_trials.py pairs two campaigns' rotation trials by condition and index and
sums each seed over the pairs both ran."""

import json
import pathlib
import subprocess
import sys

SCRIPT = pathlib.Path(__file__).parents[1] / "tools" / "paired_trials.py"


def _trial(root, condition, index, seed, deg, turns, drop_time_s=None, task="rotation"):
    """One finished trial in campaign folder ``root``, added to its plan.json."""
    folder = root / condition / f"trial_{index:03d}"
    folder.mkdir(parents=True)
    spec = {
        "condition": condition,
        "index": index,
        "seed": seed,
        "task": task,
        "object_offset_m": [0.01, -0.003, 0.07],
        "config_hash": f"{condition}-{index}",
    }
    plan_file = root / "plan.json"
    plan = json.loads(plan_file.read_text()) if plan_file.exists() else []
    plan_file.write_text(json.dumps([*plan, spec]))
    (folder / "trial.json").write_text(json.dumps({**spec, "status": "completed"}))
    metrics = {
        "accumulated_rotation_deg": deg,
        "successes": turns,
        "attempts": turns,
        "drops": int(drop_time_s is not None),
        "drop_time_s": drop_time_s,
    }
    (folder / "metrics.json").write_text(json.dumps({"task_metrics": metrics}))


def _run(*args):
    return subprocess.run([sys.executable, str(SCRIPT), *map(str, args)], capture_output=True, text=True)


def test_pairs_by_condition_and_index_and_sums_each_seed_over_the_pairs_both_ran(tmp_path):
    a, b = tmp_path / "point", tmp_path / "start"
    _trial(a, "size_40mm", 0, 1000, 720.0, 2)
    _trial(b, "size_40mm", 0, 1000, 400.0, 1)
    _trial(a, "mass_x0.5", 0, 1000, 380.0, 1)
    _trial(b, "mass_x0.5", 0, 1000, 100.0, 0, drop_time_s=3.25)
    _trial(a, "size_40mm", 1, 1001, 999.0, 2)  # no partner: left out
    _trial(a, "grasp", 0, 1000, 0.0, 0, task="grasp")
    _trial(b, "grasp", 0, 1000, 0.0, 0, task="grasp")  # not a rotation trial: left out
    result = _run(a, b)
    assert result.returncode == 0, result.stderr
    lines = result.stdout.splitlines()
    assert len(lines) == 3
    assert "point 380 deg, 1 / 1, no drop | start 100 deg, 0 / 0, dropped at 3.25 s" in lines[0]
    assert lines[-1] == "seed 1000, 2 pairs: point 1100 deg, 3 full turns; start 500 deg, 1 full turns"


def test_a_missing_folder_is_refused_naming_it(tmp_path):
    _trial(tmp_path / "point", "size_40mm", 0, 1000, 720.0, 2)
    result = _run(tmp_path / "point", tmp_path / "nowhere")
    assert result.returncode == 2
    assert result.stderr.strip() == f"paired_trials: {tmp_path / 'nowhere'} is not a folder"


def test_a_folder_without_a_plan_is_refused_naming_it(tmp_path):
    result = _run(tmp_path, tmp_path)
    assert result.returncode == 2
    assert result.stderr.strip() == f"paired_trials: {tmp_path} has no plan.json: not a campaign folder"


def test_signed_rank_adds_the_exact_test_over_all_pairs(tmp_path):
    a, b = tmp_path / "point", tmp_path / "start"
    for index, (deg_a, deg_b) in enumerate([(500.0, 400.0), (600.0, 450.0), (300.0, 320.0)]):
        _trial(a, "size_40mm", index, 1000 + index, deg_a, 1)
        _trial(b, "size_40mm", index, 1000 + index, deg_b, 1)
    result = _run(a, b, "--signed-rank")
    assert result.returncode == 0, result.stderr
    # Differences +100, +150, -20: ranks 2, 3 positive and 1 negative; of the 8 equally
    # likely sign patterns, W+ >= 5 in two and W- >= 5 in two: p = 4 / 8.
    assert result.stdout.splitlines()[-1] == "3 pairs: point further in 2; exact signed-rank p = 0.50"
