"""PNG plots of a run: object pose, commands, plan updates (matplotlib on Agg,
``core.headless_plots``: written whatever ``MPLBACKEND`` says)."""

from __future__ import annotations

import pathlib

import mujoco
import numpy as np

from primpc_drake.core.headless_plots import pyplot
from primpc_drake.run.metrics import Signals, object_trajectory, plan_updates


def write_plots(
    signals: Signals,
    plant_model: mujoco.MjModel,
    out_dir: str | pathlib.Path,
    ctrl_low: np.ndarray,
    ctrl_high: np.ndarray,
    command_names: list[str] | None = None,
    object_joint: str = "object_free",
) -> list[pathlib.Path]:
    """Write object.png, commands.png and plan_updates.png into ``out_dir``."""
    plt = pyplot()
    out_dir = pathlib.Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    written = []

    t, state = signals.get("true_state", (np.zeros(0), np.zeros((0, 1 + plant_model.nq))))
    fig, axes = plt.subplots(3, 1, figsize=(9, 8), sharex=True)
    if t.size:
        obj = object_trajectory(plant_model, state[:, 1 : 1 + plant_model.nq], object_joint)
        error_mm = 1e3 * (obj["pos"] - obj["pos"][0])
        for i, axis in enumerate("xyz"):
            axes[0].plot(t, error_mm[:, i], label=axis)
        axes[0].plot(t, 1e3 * obj["pos_error"], "k", lw=1, label="|e|")
        axes[1].plot(t, np.degrees(obj["twist"]), label="twist about object z")
        axes[1].plot(t, np.degrees(obj["tilt"]), label="tilt")
        axes[2].plot(t, obj["table_contact"], "r", label="object-table contacts")
    axes[0].set_ylabel("position error (mm)")
    axes[1].set_ylabel("angle (deg)")
    axes[2].set_ylabel("contacts")
    axes[2].set_xlabel("time (s)")
    for axis in axes:
        axis.grid(alpha=0.3)
        axis.legend(loc="upper left", fontsize=8)
    fig.suptitle("object (plant ground truth)")
    fig.tight_layout()
    written.append(out_dir / "object.png")
    fig.savefig(written[-1], dpi=100)
    plt.close(fig)

    t_cmd, cmd = signals.get("command", (np.zeros(0), np.zeros((0, len(ctrl_low)))))
    t_status, status = signals.get("source_status", (np.zeros(0), np.zeros((0, 3))))
    fig, axes = plt.subplots(2, 1, figsize=(9, 7), sharex=True, gridspec_kw={"height_ratios": [4, 1]})
    if t_cmd.size:
        width = np.where(np.isfinite(ctrl_high - ctrl_low), ctrl_high - ctrl_low, 1.0)
        normalised = (cmd - ctrl_low) / np.where(width > 0, width, 1.0)
        for j in range(cmd.shape[1]):
            label = command_names[j] if command_names and j < len(command_names) else f"u{j}"
            axes[0].plot(t_cmd, normalised[:, j], lw=0.8, label=label)
        axes[0].axhline(0.0, color="k", lw=0.5)
        axes[0].axhline(1.0, color="k", lw=0.5)
    axes[0].set_ylabel("command (0 = low limit, 1 = high)")
    axes[0].legend(loc="upper right", fontsize=6, ncol=4)
    if t_status.size:
        axes[1].step(t_status, status[:, 0], where="post", color="r")
    axes[1].set_ylabel("holding")
    axes[1].set_xlabel("time (s)")
    for axis in axes:
        axis.grid(alpha=0.3)
    fig.suptitle("joint commands (333 Hz)")
    fig.tight_layout()
    written.append(out_dir / "commands.png")
    fig.savefig(written[-1], dpi=100)
    plt.close(fig)

    fig, axes = plt.subplots(2, 1, figsize=(9, 6), sharex=True)
    if "plan_info" in signals:
        updates = plan_updates(signals["plan_info"])
        release = updates["release_time_s"]
        axes[0].vlines(release, 0, 1, lw=0.8, label="plan released")
        axes[0].plot(updates["state_time_s"], np.full(release.size, 0.5), "k.", ms=3, label="state time")
        axes[1].plot(release, 1e3 * updates["compute_wall_s"], "o-", ms=3, label="planner wall time")
        axes[1].plot(release, 1e3 * (release - updates["state_time_s"]), "s", ms=3, label="state -> release (sim)")
    axes[0].set_yticks([])
    axes[0].legend(loc="upper right", fontsize=8)
    axes[1].set_ylabel("ms")
    axes[1].set_xlabel("time (s)")
    axes[1].legend(loc="upper right", fontsize=8)
    for axis in axes:
        axis.grid(alpha=0.3)
    fig.suptitle("plan updates")
    fig.tight_layout()
    written.append(out_dir / "plan_updates.png")
    fig.savefig(written[-1], dpi=100)
    plt.close(fig)
    return written
