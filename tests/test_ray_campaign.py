"""A campaign on Ray gives the process pool's trial results, bit for bit.

The test starts its own local Ray instance (2 CPUs, no dashboard), runs a small campaign
on it (``ray_address="local"``: the path ``primpc campaign run FILE --ray ADDRESS``
takes) and the same campaign on the local process pool, and compares every trial:
its record, its metrics and every logged signal. Only wall-clock quantities may differ
(how long a trial or a planner update took, where and when it ran).
"""

from __future__ import annotations

import json
import pathlib

import numpy as np
import pytest

from primpc_drake.campaigns.runner import run_campaign
from primpc_drake.config.campaign import campaign_from_mapping
from primpc_drake.systems.plan_message import PLAN_INFO_FIELDS

pytestmark = pytest.mark.slow  # closed loops, processes, notebooks: deselect with -m 'not slow'

ray = pytest.importorskip("ray")  # the README's test command installs the ray extra

SMALL = {
    "name": "ray-vs-pool",
    "trials": 2,
    "duration_s": 0.3,
    "threads_per_trial": 1,
    "base": {
        "controller": {"planner": {"num_samples": 8, "optimizer": {"num_elites": 2}}},
        "logging": {"plots": False, "replay": False},
    },
    "conditions": [
        {"name": "ours", "label": "Ours"},
        {"name": "joint", "label": "No primitive", "task_options": {"action_space": "joint"}},
    ],
}
TRIALS = ["joint/trial_000", "joint/trial_001", "ours/trial_000", "ours/trial_001"]
WALL_CLOCK_RECORD_KEYS = {"host", "started_at", "finished_at", "wall_s", "metrics_sha256"}  # digest of wall times


def without_wall_clock(value):
    """``value`` (metrics.json) without the wall-clock fields: ``*wall*``, real-time factors."""
    if isinstance(value, dict):
        return {k: without_wall_clock(v) for k, v in value.items() if "wall" not in k and k != "real_time_factor"}
    return value


def trial(out: pathlib.Path, name: str) -> tuple[dict, dict, dict[str, np.ndarray]]:
    folder = out / name
    record = json.loads((folder / "trial.json").read_text())
    metrics = json.loads((folder / "metrics.json").read_text())
    with np.load(folder / "signals.npz") as signals:
        arrays = {key: signals[key] for key in signals.files}
    return record, metrics, arrays


def test_a_campaign_on_a_local_ray_instance_matches_the_process_pool(tmp_path):
    campaign = campaign_from_mapping(SMALL)
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False, configure_logging=False)
    try:
        assert ray.cluster_resources()["CPU"] == 2
        on_ray = run_campaign(campaign, tmp_path / "ray", ray_address="local", progress=False, log=print)
    finally:
        ray.shutdown()
    in_pool = run_campaign(campaign, tmp_path / "pool", workers=2, progress=False, log=print)
    assert (on_ray.status, on_ray.completed) == ("completed", 4)
    assert (in_pool.status, in_pool.completed) == ("completed", 4)
    compute_wall = PLAN_INFO_FIELDS.index("compute_wall_s")
    for name in TRIALS:
        ray_record, ray_metrics, ray_signals = trial(tmp_path / "ray", name)
        pool_record, pool_metrics, pool_signals = trial(tmp_path / "pool", name)
        assert ray_record["status"] == "completed" and ray_record["seed"] == int(name[-1])
        assert {k: v for k, v in ray_record.items() if k not in WALL_CLOCK_RECORD_KEYS} == {
            k: v for k, v in pool_record.items() if k not in WALL_CLOCK_RECORD_KEYS
        }
        assert without_wall_clock(ray_metrics) == without_wall_clock(pool_metrics)
        assert ray_metrics["planner"]["plan_updates"] > 0 and "task_metrics" in ray_metrics
        assert sorted(ray_signals) == sorted(pool_signals)
        for key, values in ray_signals.items():
            other = pool_signals[key]
            if key == "plan_info.data":  # how long each update took is the one wall-clock column
                values, other = np.delete(values, compute_wall, axis=1), np.delete(other, compute_wall, axis=1)
            assert values.shape == other.shape and np.array_equal(values, other, equal_nan=True), (name, key)
    # Different seeds and conditions do differ: the comparison above is not vacuous.
    assert not np.array_equal(
        trial(tmp_path / "ray", TRIALS[2])[2]["true_state.data"],
        trial(tmp_path / "ray", TRIALS[3])[2]["true_state.data"],
    )
