"""Two rotation campaigns' finished trials side by side, paired by condition and trial
index (so by seed and placement, when both were planned from the same campaign file):
each pair's turned angle and full turns / attempts, then the sums per seed over the pairs
both ran; with ``--signed-rank``, the exact Wilcoxon signed-rank p over all pairs' turned
angles. Reads each folder as the report does (its ``plan.json``, and the trial records
that match it):

    python tools/paired_trials.py CAMPAIGN_FOLDER OTHER_CAMPAIGN_FOLDER [--signed-rank]
"""

from __future__ import annotations

import collections
import pathlib
import sys

import scipy.stats

from primpc_drake.campaigns.outcomes import TrialRow, load_trial_rows
from primpc_drake.campaigns.runner import PLAN_FILE, load_plan


def _finished_rotation(folder: pathlib.Path) -> tuple[dict, dict]:
    """(condition, index) -> row of each completed rotation trial, and -> its plan entry."""
    plan = load_plan(folder)
    rows = load_trial_rows(folder, plan)
    finished = {(r.condition, r.index): r for r in rows if r.status == "completed" and r.task == "rotation"}
    return finished, {(s["condition"], int(s["index"])): s for s in plan}


def _cell(row: TrialRow) -> str:
    drops = "no drop" if not row.drops else f"dropped at {row.drop_time_s:.2f} s"
    return f"{row.accumulated_rotation_deg:.0f} deg, {row.successes} / {row.attempts}, {drops}"


def main(argv: list[str]) -> int:
    signed_rank = "--signed-rank" in argv
    argv = [a for a in argv if a != "--signed-rank"]
    if len(argv) != 2:
        print(__doc__.strip().splitlines()[-1].strip(), file=sys.stderr)
        return 2
    first, second = (pathlib.Path(a) for a in argv)
    for folder in (first, second):
        if not folder.is_dir():
            print(f"paired_trials: {folder} is not a folder", file=sys.stderr)
            return 2
        if not (folder / PLAN_FILE).is_file():
            print(f"paired_trials: {folder} has no {PLAN_FILE}: not a campaign folder", file=sys.stderr)
            return 2
    (rows_a, plan_a), (rows_b, _) = _finished_rotation(first), _finished_rotation(second)
    sums = collections.defaultdict(lambda: [0, 0.0, 0, 0.0, 0])
    pairs = sorted(rows_a.keys() & rows_b.keys())
    for key in pairs:
        a, b = rows_a[key], rows_b[key]
        x_mm, y_mm = (1e3 * v for v in plan_a[key]["object_offset_m"][:2])
        print(
            f"{a.condition:32s} seed {a.seed} ({x_mm:.1f}, {y_mm:.1f}) mm: "
            f"{first.name} {_cell(a)} | {second.name} {_cell(b)}"
        )
        row = sums[a.seed]
        row[0] += 1
        row[1] += a.accumulated_rotation_deg
        row[2] += a.successes
        row[3] += b.accumulated_rotation_deg
        row[4] += b.successes
    for seed, (count, deg_a, turns_a, deg_b, turns_b) in sorted(sums.items()):
        print(
            f"seed {seed}, {count} pairs: {first.name} {deg_a:.0f} deg, {turns_a} full turns; "
            f"{second.name} {deg_b:.0f} deg, {turns_b} full turns"
        )
    if signed_rank and pairs:
        deg_a = [rows_a[k].accumulated_rotation_deg for k in pairs]
        deg_b = [rows_b[k].accumulated_rotation_deg for k in pairs]
        further = sum(a > b for a, b in zip(deg_a, deg_b))
        p = scipy.stats.wilcoxon(deg_a, deg_b, method="exact").pvalue
        print(f"{len(pairs)} pairs: {first.name} further in {further}; exact signed-rank p = {p:.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
