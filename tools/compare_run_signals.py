"""Compare two run folders' logged signals bit for bit: the check that a refactor left the
closed loop's behaviour unchanged.

    python tools/compare_run_signals.py RUN_A RUN_B

Every signal of ``signals.npz`` must have the same shape and the same bits (NaN equal to
NaN), except the planner's wall-clock compute time (``plan_info`` column 3), which a
machine's load changes. Prints one line per signal; exit status 0 when all are identical.
"""

from __future__ import annotations

import argparse
import pathlib
import sys

import numpy as np

WALL_CLOCK_COLUMNS = {
    "plan_info.data": 3
}  # compute_wall_s: [index, state_time_s, release_time_s, compute_wall_s, cost]


def differing_signals(run_a: pathlib.Path, run_b: pathlib.Path) -> list[str]:
    """The keys of ``signals.npz`` that differ between the two runs (printing each)."""
    with np.load(run_a / "signals.npz") as a, np.load(run_b / "signals.npz") as b:
        keys = sorted(set(a.files) | set(b.files))
        different = []
        for key in keys:
            if key not in a.files or key not in b.files:
                print(f"{key:28s} only in {'RUN_A' if key in a.files else 'RUN_B'}")
                different.append(key)
                continue
            x, y = a[key], b[key]
            if key in WALL_CLOCK_COLUMNS and x.ndim == 2 and y.ndim == 2:
                x, y = (np.delete(v, WALL_CLOCK_COLUMNS[key], axis=1) for v in (x, y))
            same = x.shape == y.shape and np.array_equal(x, y, equal_nan=True)
            print(f"{key:28s} {str(a[key].shape):14s} {'identical' if same else 'DIFFERENT'}")
            if not same:
                different.append(key)
    return different


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("run_a", type=pathlib.Path)
    parser.add_argument("run_b", type=pathlib.Path)
    args = parser.parse_args(argv)
    for run in (args.run_a, args.run_b):
        if not (run / "signals.npz").is_file():
            parser.error(f"{run}: no signals.npz (not a run folder)")
    different = differing_signals(args.run_a, args.run_b)
    print("bit-identical" if not different else f"different: {', '.join(different)}")
    return 1 if different else 0


if __name__ == "__main__":
    sys.exit(main())
