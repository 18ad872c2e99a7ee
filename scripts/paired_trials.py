"""Two rotation campaigns' finished trials side by side, paired by condition and trial
index (so by seed and placement, when both were planned from the same campaign file):
each pair's turned angle and full turns / attempts, then the sums per seed over the pairs
both ran. Reads only the committed ``trial.json`` and ``metrics.json``:

    python scripts/paired_trials.py results/robustness results/robustness_hold_at_start
"""

from __future__ import annotations

import collections
import json
import pathlib
import sys


def _trial(folder: pathlib.Path) -> tuple[dict, dict] | None:
    if not (folder / "trial.json").is_file() or not (folder / "metrics.json").is_file():
        return None
    trial = json.loads((folder / "trial.json").read_text())
    return trial, json.loads((folder / "metrics.json").read_text())["task_metrics"]


def _cell(metrics: dict) -> str:
    drops = "no drop" if not metrics["drops"] else f"dropped at {metrics['drop_time_s']:.2f} s"
    return f"{metrics['accumulated_rotation_deg']:.0f} deg, {metrics['successes']} / {metrics['attempts']}, {drops}"


def main(argv: list[str]) -> int:
    if len(argv) != 2:
        print(__doc__.strip().splitlines()[-1].strip(), file=sys.stderr)
        return 2
    first, second = (pathlib.Path(a) for a in argv)
    for folder in (first, second):
        if not folder.is_dir():
            print(f"paired_trials: {folder} is not a folder", file=sys.stderr)
            return 2
    sums = collections.defaultdict(lambda: [0, 0.0, 0, 0.0, 0])
    for trial_json in sorted(first.glob("*/trial_*/trial.json")):
        a = _trial(trial_json.parent)
        b = _trial(second / trial_json.parent.parent.name / trial_json.parent.name)
        if a is None or b is None or a[0]["task"] != "rotation":
            continue
        (trial, ma), (_, mb) = a, b
        x_mm, y_mm = (1e3 * v for v in trial["object_offset_m"][:2])
        print(
            f"{trial['condition']:32s} seed {trial['seed']} ({x_mm:.1f}, {y_mm:.1f}) mm: "
            f"{first.name} {_cell(ma)} | {second.name} {_cell(mb)}"
        )
        row = sums[trial["seed"]]
        row[0] += 1
        row[1] += ma["accumulated_rotation_deg"]
        row[2] += ma["successes"]
        row[3] += mb["accumulated_rotation_deg"]
        row[4] += mb["successes"]
    for seed, (pairs, deg_a, turns_a, deg_b, turns_b) in sorted(sums.items()):
        print(
            f"seed {seed}, {pairs} pairs: {first.name} {deg_a:.0f} deg, {turns_a} full turns; "
            f"{second.name} {deg_b:.0f} deg, {turns_b} full turns"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
