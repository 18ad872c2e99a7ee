"""Trial rows and per-condition summaries on synthetic trial tables with known answers."""

from __future__ import annotations

import pytest

from primpc_drake.campaigns.aggregate import compare, ratio_text, summarize
from primpc_drake.campaigns.outcomes import TrialRow, trial_row
from primpc_drake.campaigns.statistics import fisher_test, rank_sum_test


def rot(index, attempts, successes, speeds, drops=0, update=0.04, per_attempt=()):
    return TrialRow(
        condition="c",
        index=index,
        status="completed",
        task="rotation",
        attempts=attempts,
        successes=successes,
        turn_speeds_deg_s=tuple(speeds),
        drops=drops,
        mean_update_s=update,
        max_rotation_per_attempt_deg=tuple(per_attempt),
        simulated_s=180.0,
    )


def test_summary_pools_turns_and_keeps_trial_level_samples():
    rows = [
        rot(0, 3, 3, [18.0, 20.0, 22.0]),
        rot(1, 3, 2, [10.0, 30.0], drops=1, update=0.06),
        rot(2, 0, 0, []),  # no attempt: no ratio, no speed
        TrialRow(condition="c", index=3, status="failed", failure="GraspNotFound: object touches the palm"),
        TrialRow(condition="c", index=4, status="pending"),
    ]
    s = summarize("c", "C", rows)
    assert (s.trials, s.completed, s.failed, s.pending) == (5, 3, 1, 1)
    assert s.failures == (("GraspNotFound: object touches the palm", 1),)
    assert (s.successes, s.attempts) == (5, 6) and s.success_ratio == pytest.approx(5 / 6)
    assert s.trial_success_ratios == (1.0, pytest.approx(2 / 3))
    assert s.turn_speeds_deg_s == (18.0, 20.0, 22.0, 10.0, 30.0) and s.median_turn_speed_deg_s == 20.0
    assert s.mean_turn_speed_deg_s == 20.0 and s.sd_turn_speed_deg_s == pytest.approx((208 / 4) ** 0.5)
    assert s.trial_median_speeds_deg_s == (20.0, 20.0)
    assert (s.drops, s.trial_drops) == (1, (0, 1, 0))
    assert s.mean_update_s == pytest.approx((0.04 + 0.06 + 0.04) / 3)
    assert s.simulated_s == 540.0
    assert ratio_text(s.successes, s.attempts) == "83.3% (5/6)" and ratio_text(0, 0) == "n/a (0/0)"


def test_compare_uses_the_paper_tests_on_trial_level_samples():
    ours = [rot(k, 9, 9, [18.0 + k]) for k in range(4)]
    ablation = [rot(k, 4, 2, [20.0 + k], drops=1) for k in range(4)]
    results = compare("rotation_ablation", ours, ablation)
    assert set(results) == {"success_ratio", "speed", "drops"}
    assert results["success_ratio"].p_value == rank_sum_test([1.0] * 4, [0.5] * 4).p_value
    assert results["speed"].p_value == rank_sum_test([18, 19, 20, 21], [20, 21, 22, 23]).p_value
    assert results["drops"].p_value == rank_sum_test([0] * 4, [1] * 4).p_value
    grasp = compare(
        "grasp",
        [TrialRow("g", k, "completed", success=k < 9) for k in range(10)],
        [TrialRow("g", k, "completed", success=False) for k in range(10)],
    )
    assert grasp["success"].p_value == pytest.approx(fisher_test(9, 10, 0, 10).p_value)
    reorientation = compare(
        "reorientation",
        [TrialRow("r", 0, "completed", completed=True, active_duration_s=52.0)],
        [TrialRow("r", 0, "completed", completed=False, active_duration_s=20.0)],
    )
    assert set(reorientation) == {"completed", "duration", "heading_rmse", "hold_error"}
    assert reorientation["heading_rmse"].p_value is None  # the task logged none: n/a, not a crash


def test_trial_rows_from_records_and_metrics_with_fallbacks():
    record = {
        "condition": "c",
        "index": 2,
        "status": "completed",
        "task": "reorientation",
        "seed": 2,
        "num_samples": 350,
        "wall_s": 12.5,
    }
    metrics = {
        "simulated_s": 30.0,
        "object": {"dropped": True, "drop_time_s": 21.5},
        "planner": {"mean_compute_wall_s": 0.45},
        "task_metrics": {"heading_rmse_deg": 7.9},
    }
    row = trial_row(record, metrics)
    assert (row.drops, row.drop_time_s, row.active_duration_s, row.completed) == (1, 21.5, 21.5, False)
    assert row.mean_update_s == 0.45 and row.heading_rmse_deg == 7.9 and row.hold_error_deg is None
    rotation = trial_row(
        {**record, "task": "rotation"},
        {
            "simulated_s": 10.0,
            "task_metrics": {
                "attempts": 2,
                "successes": 1,
                "turn_speeds_deg_s": [19.5],
                "drops": 1,
                "drop_time_s": 9.0,
                "max_rotation_per_attempt_deg": [360.0, 120.0],
                "success_ratio": None,
            },
        },
    )
    assert rotation.success_ratio == 0.5 and rotation.median_turn_speed_deg_s == 19.5 and rotation.drops == 1
    failed = trial_row({**record, "status": "failed", "failure": {"kind": "error", "message": "boom"}}, None)
    assert failed.failure == "boom" and not failed.ok and failed.attempts is None


def test_a_grasp_lift_counts_as_held_only_when_it_lasts_half_a_second_not_a_flick():
    record = {"condition": "g", "index": 0, "status": "completed", "task": "grasp", "seed": 0, "wall_s": 1.0}
    flick = {"success": True, "longest_lift_s": 0.17, "max_clearance_m": 0.063}  # thrown up, fell back
    held = {"success": True, "longest_lift_s": 2.5, "max_clearance_m": 0.07}
    rows = [trial_row(record, {"simulated_s": 4.0, "task_metrics": m}) for m in (flick, held)]
    assert [(r.success, r.grasped) for r in rows] == [(True, False), (True, True)]
    assert trial_row(record, {"simulated_s": 4.0, "task_metrics": {"success": False}}).grasped is None


def test_grasp_and_arm_hand_objects_start_on_the_table_so_that_contact_is_no_drop():
    record = {"condition": "g", "index": 0, "status": "completed", "task": "grasp", "seed": 0, "wall_s": 1.0}
    on_table = {"simulated_s": 4.0, "object": {"dropped": True, "drop_time_s": 0.0}, "task_metrics": {"success": True}}
    grasp = trial_row(record, on_table)
    assert grasp.success is True and grasp.drops is None
    arm = trial_row(
        {**record, "task": "arm-hand"},
        {**on_table, "task_metrics": {"success": False, "lifted": True, "dropped_after_lift": True}},
    )
    assert (arm.success, arm.grasped, arm.drops) == (False, True, 1)
    held = trial_row(
        {**record, "task": "arm-hand"},
        {**on_table, "task_metrics": {"success": True, "lifted": True, "dropped_after_lift": False}},
    )
    assert held.drops == 0


def test_an_arm_hand_trial_is_completed_only_if_its_metrics_say_it_held_the_prism_to_the_end():
    record = {"condition": "a", "index": 0, "status": "completed", "task": "arm-hand", "seed": 0, "wall_s": 1.0}
    metrics = {"simulated_s": 8.0, "object": {"dropped": True, "drop_time_s": 0.0}}
    reached_then_dropped = {"success": True, "lifted": True, "dropped_after_lift": False, "completed": False}
    rows = [
        trial_row(record, {**metrics, "task_metrics": {**reached_then_dropped, "completed": done}})
        for done in (True, False)
    ]
    assert [(r.success, r.completed, r.drops) for r in rows] == [(True, True, 0), (True, False, 0)]
    # A trial recorded before the metric existed: unknown, not "no drop, so completed".
    old = trial_row(record, {**metrics, "task_metrics": {"success": True, "lifted": True, "dropped_after_lift": False}})
    assert old.completed is None
    held = compare(
        "arm_hand",
        [TrialRow("a", k, "completed", success=True, completed=k < 8) for k in range(10)],
        [TrialRow("a", k, "completed", success=k < 2, completed=False) for k in range(10)],
    )
    assert held["success"].p_value == pytest.approx(fisher_test(10, 10, 2, 10).p_value)
    assert held["completed"].p_value == pytest.approx(fisher_test(8, 10, 0, 10).p_value)


def test_an_arm_over_the_frankas_speed_limit_ends_the_trial_there_as_a_real_one_would():
    record = {"condition": "a", "index": 0, "status": "completed", "task": "arm-hand", "seed": 0, "wall_s": 1.0}
    held = {"success": True, "success_time_s": 4.0, "lifted": True, "dropped_after_lift": False, "completed": True}

    def row(stopped_s):
        arm = {"max_joint_speed_fraction_of_limit": 1.2 if stopped_s else 0.8, "speed_limit_exceeded_s": stopped_s}
        return trial_row(record, {"simulated_s": 8.0, "task_metrics": held, "arm": arm})

    within, after, before = row(None), row(6.0), row(3.0)
    assert (within.success, within.completed, within.arm_stopped_s) == (True, True, None)
    assert (after.success, after.completed, after.arm_stopped_s) == (True, False, 6.0)  # reached, then stopped
    assert (before.success, before.completed) == (False, False)  # stopped before it got there
    unlogged = trial_row(record, {"simulated_s": 8.0, "task_metrics": held})  # before the arm block existed
    assert (unlogged.completed, unlogged.arm_speed_checked) == (True, False)
    summary = summarize("a", "a", [within, after, before, unlogged])
    assert summary.arm_stopped_count == (2, 3) and summary.completed_count == (2, 4)
