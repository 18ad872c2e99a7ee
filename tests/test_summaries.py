"""Summaries and metrics say what each task means: a grasp's lift, a rotation's turns."""

from __future__ import annotations

import json

import numpy as np
import pytest

from primpc_drake.run.metrics import LEFT_TABLE_M, drop_index, run_summary
from primpc_drake.tasks.registry import get_task

T = 10


def _heights(*segments: tuple[int, float]) -> np.ndarray:
    return np.concatenate([np.full(n, h) for n, h in segments])


def test_an_object_resting_on_the_table_then_lifted_has_not_dropped():
    contact = np.array([1, 1, 1, 0, 1, 0, 0, 0, 0, 0])  # flickers while the fingers close
    height = _heights((5, 0.04), (5, 0.09))
    assert drop_index(contact, height) is None


def test_an_object_lifted_off_the_table_and_fallen_back_has_dropped_where_it_landed():
    contact = np.array([1, 1, 0, 0, 0, 0, 1, 1, 1, 1])
    height = _heights((2, 0.04), (4, 0.09), (4, 0.04))
    assert drop_index(contact, height) == 6


def test_an_object_nudged_on_the_table_below_the_lift_height_has_not_dropped():
    contact = np.array([1, 0, 1, 0, 1, 0, 1, 0, 1, 1])
    height = 0.04 + np.linspace(0.0, 0.8 * LEFT_TABLE_M, T)
    assert drop_index(contact, height) is None


def test_an_object_held_from_the_start_drops_at_its_first_table_contact():
    contact = np.array([0, 0, 0, 0, 1, 1, 0, 0, 0, 0])
    assert drop_index(contact, np.full(T, 0.09)) == 4
    assert drop_index(np.zeros(T), np.full(T, 0.09)) is None


def _metrics(task_metrics: dict | None, **obj) -> dict:
    base = {"dropped": False, "drop_time_s": None, "final_position_error_m": 0.002, "final_twist_deg": 1.0}
    metrics = {
        "status": "completed",
        "simulated_s": 4.0,
        "wall_s": 9.0,
        "planner": {"plan_updates": 40},
        "object": {**base, **obj},
    }
    if task_metrics is not None:
        metrics["task_metrics"] = task_metrics
    return metrics


GRASP_LIFTED = {
    "success": True,
    "lift_time_s": 0.62,
    "max_clearance_m": 0.061,
    "final_clearance_m": 0.058,
    "longest_lift_s": 3.38,
    "max_tilt_deg": 4.0,
    "final_tilt_deg": 3.0,
}


def test_a_grasp_that_lifted_and_held_says_so_and_claims_no_drop():
    line = run_summary(_metrics(GRASP_LIFTED, started_on_table=True), get_task("grasp").summary)
    assert "lifted at 0.62 s, held up 3.38 s" in line and "61 mm" in line
    assert "drop" not in line


def test_a_grasp_that_never_lifted_says_not_lifted():
    task = {**GRASP_LIFTED, "success": False, "lift_time_s": None, "max_clearance_m": 0.003, "longest_lift_s": 0.0}
    assert "not lifted (max clearance 3 mm" in run_summary(_metrics(task), get_task("grasp").summary)


@pytest.mark.parametrize(
    "task, task_metrics, says",
    [
        (
            "rotation",
            {"revolutions": 2, "accumulated_rotation_deg": 800.0, "drops": 1, "drop_time_s": 7.5},
            "2 revolution(s), turned 800 deg, dropped at 7.50 s",
        ),
        (
            "reorientation",
            {
                "completed": True,
                "drop_time_s": None,
                "active_duration_s": 20.0,
                "sequence_end_s": 20.0,
                "heading_rmse_transitions_deg": 12.5,
                "mean_hold_error_deg": float("nan"),
            },
            "heading sequence completed; heading RMSE in transitions 12.5 deg, mean hold error n/a",
        ),
        (
            "arm-hand",
            {
                "success": True,
                "success_time_s": 5.9,
                "completed": True,
                "min_distance_m": 0.003,
                "lifted": True,
                "lift_time_s": 1.9,
                "dropped_after_lift": False,
                "floor_time_s": None,
            },
            "at the target at 5.90 s, held to the end; lifted at 1.90 s, no drop",
        ),
    ],
)
def test_each_task_summarises_its_own_metrics(task, task_metrics, says):
    assert run_summary(_metrics(task_metrics), get_task(task).summary).endswith(says)


def test_hold_summarises_drift_twist_and_drop():
    line = run_summary(_metrics(None, dropped=True, drop_time_s=1.25), get_task("hold").summary)
    assert line.endswith("object drift 2.0 mm, twist 1.0 deg, dropped at 1.25 s")


@pytest.mark.slow
def test_a_grasp_run_that_lifts_the_prism_ends_with_a_summary_that_says_lifted(tmp_path, capsys):
    from primpc_drake.cli import main

    out = tmp_path / "run"
    argv = ["sim", "grasp", "--seconds", "1", "--threads", "2", "--quiet", "--no-replay", "--no-plots"]
    assert main([*argv, "--out", str(out)]) == 0
    summary = capsys.readouterr().out.splitlines()[0]
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["task_metrics"]["success"], summary
    assert "lifted at" in summary and "drop" not in summary
    assert metrics["object"]["started_on_table"] and not metrics["object"]["dropped"]
