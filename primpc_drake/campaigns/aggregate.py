"""Pure aggregation of trial rows: per-condition summaries and tests against a reference.

Pooled numbers are what the paper quotes ("86/86 rotations", "median speed among
successful rotations", "18 drops"); tests use trial-level samples (one number per
trial: its success ratio, its median turn speed, its drop count), as the paper's
statistics do. Only trials that ran to their end (``status == completed``) count.
"""

from __future__ import annotations

import dataclasses
import math
import statistics as pystats
from collections import Counter
from collections.abc import Sequence

from primpc_drake.campaigns.outcomes import TrialRow
from primpc_drake.campaigns.statistics import TestResult, binary_test, rank_sum_test


def _mean(values: Sequence[float]) -> float | None:
    return float(pystats.fmean(values)) if values else None


def _sd(values: Sequence[float]) -> float | None:
    return float(pystats.stdev(values)) if len(values) > 1 else (0.0 if values else None)


def _median(values: Sequence[float]) -> float | None:
    return float(pystats.median(values)) if values else None


def _count(flags: Sequence[bool | None]) -> tuple[int, int]:
    known = [f for f in flags if f is not None]
    return sum(known), len(known)


@dataclasses.dataclass(frozen=True)
class ConditionSummary:
    """A condition's trials in numbers (None: no data). Speeds in deg/s, times in s."""

    name: str
    label: str
    trials: int  # planned
    completed: int
    failed: int  # failed (no grasp for the placement) or error (an exception)
    not_run: int
    pending: int
    failures: tuple[tuple[str, int], ...]  # (message, how many trials)
    attempts: int
    successes: int
    success_ratio: float | None  # pooled successes / attempts
    trial_success_ratios: tuple[float, ...]
    turn_speeds_deg_s: tuple[float, ...]  # pooled, every successful turn
    median_turn_speed_deg_s: float | None
    mean_turn_speed_deg_s: float | None
    sd_turn_speed_deg_s: float | None
    trial_median_speeds_deg_s: tuple[float, ...]
    drops: int
    trial_drops: tuple[int, ...]
    mean_update_s: float | None
    max_rotation_per_attempt_deg: tuple[float, ...]
    success_count: tuple[int, int]  # (successes, trials with a known value): grasp, arm-hand
    grasped_count: tuple[int, int]
    completed_count: tuple[int, int]  # reorientation: full sequence
    arm_stopped_count: tuple[int, int]  # arm-hand: a joint past the Franka's speed limit
    active_durations_s: tuple[float, ...]
    median_heading_rmse_deg: float | None
    median_hold_error_deg: float | None
    simulated_s: float
    skipped: int = 0  # trial folders that are not this campaign's trial (outcomes.load_trial_rows)


def summarize(name: str, label: str, rows: Sequence[TrialRow]) -> ConditionSummary:
    """Summary of the rows of one condition (or of several, pooled)."""
    ok = [r for r in rows if r.ok]
    status = Counter(r.status for r in rows)
    failures = Counter(r.failure or r.status for r in rows if r.status in ("failed", "error", "not_run"))
    speeds = tuple(s for r in ok for s in r.turn_speeds_deg_s)
    attempts = sum(r.attempts or 0 for r in ok)
    successes = sum(r.successes or 0 for r in ok)
    updates = [r.mean_update_s for r in ok if r.mean_update_s is not None]
    rmse = [r.heading_rmse_deg for r in ok if r.heading_rmse_deg is not None]
    hold = [r.hold_error_deg for r in ok if r.hold_error_deg is not None]
    return ConditionSummary(
        name=name,
        label=label,
        trials=len(rows),
        completed=status["completed"],
        failed=status["failed"] + status["error"],
        not_run=status["not_run"],
        pending=status["pending"] + status["interrupted"],
        failures=tuple(sorted(failures.items(), key=lambda kv: -kv[1])),
        attempts=attempts,
        successes=successes,
        success_ratio=successes / attempts if attempts else None,
        trial_success_ratios=tuple(r.success_ratio for r in ok if r.success_ratio is not None),
        turn_speeds_deg_s=speeds,
        median_turn_speed_deg_s=_median(speeds),
        mean_turn_speed_deg_s=_mean(speeds),
        sd_turn_speed_deg_s=_sd(speeds),
        trial_median_speeds_deg_s=tuple(r.median_turn_speed_deg_s for r in ok if r.turn_speeds_deg_s),
        drops=sum(r.drops or 0 for r in ok),
        trial_drops=tuple(r.drops for r in ok if r.drops is not None),
        mean_update_s=_mean(updates),
        max_rotation_per_attempt_deg=tuple(a for r in ok for a in r.max_rotation_per_attempt_deg),
        success_count=_count([r.success for r in ok]),
        grasped_count=_count([r.grasped for r in ok]),
        completed_count=_count([r.completed for r in ok]),
        arm_stopped_count=_count([r.arm_stopped_s is not None if r.arm_speed_checked else None for r in ok]),
        active_durations_s=tuple(r.active_duration_s for r in ok if r.active_duration_s is not None),
        median_heading_rmse_deg=_median(rmse),
        median_hold_error_deg=_median(hold),
        simulated_s=sum(r.simulated_s or 0.0 for r in ok),
        skipped=status["skipped"],
    )


# Outcomes tested per experiment kind: (key, label, test).
ROTATION_TESTS = (
    ("success_ratio", "success ratio", "rank_sum"),
    ("speed", "median speed", "rank_sum"),
    ("drops", "drops", "rank_sum"),
)
TESTS_BY_KIND = {
    "rotation_budget": ROTATION_TESTS,
    "rotation_ablation": ROTATION_TESTS,
    "object_size": ROTATION_TESTS,
    "model_mismatch": ROTATION_TESTS,
    "grasp": (("success", "success", "fisher"),),
    "arm_hand": (("success", "success", "fisher"), ("completed", "held to the end", "fisher")),
    "reorientation": (
        ("completed", "completed", "fisher"),
        ("duration", "active duration", "rank_sum"),
        ("heading_rmse", "heading RMSE", "rank_sum"),
        ("hold_error", "hold error", "rank_sum"),
    ),
}


def _sample(rows: Sequence[TrialRow], key: str) -> list:
    ok = [r for r in rows if r.ok]
    if key == "success_ratio":
        return [r.success_ratio for r in ok]
    if key == "speed":
        return [r.median_turn_speed_deg_s for r in ok]
    if key == "drops":
        return [r.drops for r in ok]
    if key == "success":
        return [r.success for r in ok]
    if key == "completed":
        return [r.completed for r in ok]
    if key == "duration":
        return [r.active_duration_s for r in ok]
    if key == "heading_rmse":
        return [r.heading_rmse_deg for r in ok]
    if key == "hold_error":
        return [r.hold_error_deg for r in ok]
    raise KeyError(f"unknown outcome {key!r}")


def compare(kind: str, reference: Sequence[TrialRow], other: Sequence[TrialRow]) -> dict[str, TestResult]:
    """Each outcome of ``kind`` tested, trial level, ``other`` vs ``reference``."""
    results = {}
    for key, _label, test in TESTS_BY_KIND[kind]:
        a, b = _sample(reference, key), _sample(other, key)
        results[key] = binary_test(a, b) if test == "fisher" else rank_sum_test(a, b)
    return results


def ratio_text(successes: int, total: int) -> str:
    """``97.9% (93/95)`` -- or ``n/a (0/0)``."""
    if total == 0:
        return "n/a (0/0)"
    return f"{100.0 * successes / total:.1f}% ({successes}/{total})"


def number_text(value: float | None, digits: int = 2, unit: str = "") -> str:
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "n/a"
    return f"{value:.{digits}f}{unit}"
