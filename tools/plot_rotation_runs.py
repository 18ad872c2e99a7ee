"""Rotation angle vs time of several ``primpc sim rotation`` run folders in one figure.

    python tools/plot_rotation_runs.py OUT.png RUN_DIR[=LABEL] ...

The unwrapped twist about the prism's axis (deg) from each run's plant ground truth
(``signals.npz``), up to its first drop (marked x, where the trial ends); grey lines
at whole revolutions. Labels that agree up to their first comma ("Ours, seed 1") share a
colour and differ in line style. Made docs/log/rotation_60s.png.
"""

from __future__ import annotations

import argparse
import json
import pathlib

import matplotlib
import numpy as np

from primpc_drake.core.quaternions import unwrapped_heading


def rotation_deg(run: pathlib.Path) -> tuple[np.ndarray, np.ndarray, float | None]:
    """Times (s), unwrapped rotation (deg) relative to the start, and the drop time (s) or None."""
    signals = np.load(run / "signals.npz")
    metrics = json.loads((run / "metrics.json").read_text())
    t, state = signals["true_state.time_s"], signals["true_state.data"]  # columns: time, then qpos
    return t, np.degrees(unwrapped_heading(state[:, 4:8])), metrics.get("task_metrics", {}).get("drop_time_s")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("out", type=pathlib.Path)
    parser.add_argument("runs", nargs="+", help="RUN_DIR or RUN_DIR=LABEL")
    parser.add_argument("--title", default="")
    args = parser.parse_args(argv)
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(8, 3.6))
    end = 0.0
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    groups: dict[str, int] = {}  # group -> runs plotted so far
    for item in args.runs:
        path, _, label = item.partition("=")
        label = label or path
        group = label.split(",")[0]
        count = groups.setdefault(group, 0)
        colour = colours[list(groups).index(group) % len(colours)]
        styles = ("-", "--", ":", "-.", (0, (6, 2, 1, 2, 1, 2)), (0, (1, 4)))
        style = styles[count % len(styles)]
        groups[group] = count + 1
        t, psi, drop = rotation_deg(pathlib.Path(path))
        keep = t <= (drop if drop is not None else t[-1])
        (line,) = ax.plot(t[keep], psi[keep], label=label, color=colour, ls=style)
        if drop is not None:
            ax.plot([t[keep][-1]], [psi[keep][-1]], "x", color=line.get_color(), ms=9, mew=2)
        end = max(end, float(t[-1]))
    top = ax.get_ylim()[1]
    for rev in np.arange(360.0, max(top, 360.0) + 1.0, 360.0):
        ax.axhline(rev, color="0.8", lw=0.8, zorder=0)
    ax.set(
        xlabel="time (s)",
        ylabel="rotation about the prism axis (deg)",
        xlim=(0.0, end),
        title=args.title or "x: drop (the trial ends)",
    )
    ax.legend(loc="upper left", fontsize=8)
    fig.tight_layout()
    fig.savefig(args.out, dpi=110)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
