"""Recompute a run folder's ``task_metrics`` (and the ``arm`` block of an arm run) from
its logged ``signals.npz`` with the current code (e.g. after a task gains a metric),
leaving every other entry of its ``metrics.json`` as it was; prints what changed. For
campaign trials finished before the metric existed:

    python docs/log/probes/rescore_task_metrics.py RUN_DIR [RUN_DIR ...]
"""

from __future__ import annotations

import argparse
import json
import pathlib

from primpc_drake.config.simulation import load_simulation_config
from primpc_drake.diagrams.simulation import plant_scene_model
from primpc_drake.run.metrics import arm_speed_metrics
from primpc_drake.run.run_folder import read_signals, write_metrics
from primpc_drake.tasks.registry import get_task


def rescore(run_dir: pathlib.Path) -> dict:
    """The run's task metrics as the current code computes them (old -> new changes)."""
    config = load_simulation_config(run_dir / "config.yaml")
    entry = get_task(config.task)
    if entry.metrics is None:
        raise SystemExit(f"{run_dir}: task {config.task!r} has no task metrics")
    metrics = json.loads((run_dir / "metrics.json").read_text())
    plant, law = plant_scene_model(entry, config)
    signals = read_signals(run_dir)
    t, state = signals["true_state"]
    new = entry.metrics(t, state[:, 1 : 1 + plant.nq], plant, config.task_options)
    old = metrics.get("task_metrics") or {}
    changes = {key: (old.get(key), value) for key, value in new.items() if old.get(key) != value}
    metrics["task_metrics"] = new
    if law is not None:
        arm = arm_speed_metrics(plant, t, state, law)
        old_arm = metrics.get("arm") or {}
        changes.update({f"arm.{k}": (old_arm.get(k), v) for k, v in arm.items() if old_arm.get(k) != v})
        metrics["arm"] = arm
    write_metrics(run_dir, metrics)
    return changes


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run_dirs", nargs="+", type=pathlib.Path)
    for run_dir in parser.parse_args(argv).run_dirs:
        changes = rescore(run_dir)
        print(f"{run_dir}: " + (", ".join(f"{k} {a!r} -> {b!r}" for k, (a, b) in changes.items()) or "unchanged"))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
