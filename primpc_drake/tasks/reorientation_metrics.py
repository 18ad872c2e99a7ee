"""Reorientation metrics and the heading-vs-time plot, from a run's log.

Definitions (paper Sec. III-D), all over the samples before the first drop (object-table
contact; our closed loop does not reset the object, so a drop ends the trial):

* *completed*: no drop, and the log reaches the end of the full sequence (within one
  log period).
* *drop time* (s) and the *active duration* (until the drop, else the log's end).
* *heading RMSE during transitions* (deg): sqrt(mean((psi - psi_des)^2)) over the
  samples in a sweep phase.
* *mean reaching error during holds* (deg): mean |psi - psi_des| over the hold-phase
  samples, also given per hold period (``hold_errors_deg``; a hold cut short by the
  drop or the log's end counts with the samples it has).

psi is the measured heading unwrapped from the first sample, psi_des the profile at the
sample times. NaN where a phase has no sample.
"""

from __future__ import annotations

import dataclasses
import json
import math
import pathlib
from collections.abc import Mapping

import mujoco
import numpy as np

from primpc_drake.tasks.reorientation import PHASE_HOLD, PHASE_SWEEP, HeadingProfile, ReorientationConfig, heading_rad
from primpc_drake.tasks.sensors import contact_flags


@dataclasses.dataclass(frozen=True)
class ReorientationMetrics:
    completed: bool
    drop_time_s: float | None
    active_duration_s: float
    heading_rmse_transitions_deg: float
    mean_hold_error_deg: float
    hold_errors_deg: tuple[float, ...]
    max_abs_error_deg: float
    sequence_end_s: float

    def as_dict(self) -> dict:
        return {k: (list(v) if isinstance(v, tuple) else v) for k, v in dataclasses.asdict(self).items()}


def reorientation_metrics(time_s: np.ndarray, heading_rad_: np.ndarray, dropped: np.ndarray,
                          profile: HeadingProfile = HeadingProfile()) -> ReorientationMetrics:
    """Metrics of one trial from samples of time (s), unwrapped heading (rad) and drop flags."""
    t = np.asarray(time_s, dtype=float)
    psi = np.asarray(heading_rad_, dtype=float)
    dropped = np.asarray(dropped, dtype=bool)
    if not (t.ndim == psi.ndim == dropped.ndim == 1 and t.size == psi.size == dropped.size):
        raise ValueError(f"time_s, heading_rad, dropped must be 1-D of one length, got {t.shape}, {psi.shape}, {dropped.shape}")
    if t.size == 0:
        raise ValueError("time_s: empty log")
    if not (np.all(np.isfinite(t)) and np.all(np.isfinite(psi))):
        raise ValueError("time_s / heading_rad contain NaN or inf")
    if np.any(np.diff(t) <= 0):
        raise ValueError("time_s must be strictly increasing")
    drop_index = int(np.argmax(dropped)) if dropped.any() else None
    end = drop_index if drop_index is not None else t.size  # samples [0, end) count
    t_in, error = t[:end], np.degrees(psi[:end] - profile.desired_rad(t[:end]))
    phase = profile.phase(t_in)
    sweep, hold = error[phase == PHASE_SWEEP], phase == PHASE_HOLD
    # Hold periods: runs of consecutive hold samples.
    edges = np.diff(np.concatenate(([0], hold.astype(int), [0])))
    holds = [float(np.mean(np.abs(error[a:b]))) for a, b in zip(np.flatnonzero(edges == 1), np.flatnonzero(edges == -1))]
    period = float(np.median(np.diff(t))) if t.size > 1 else 0.0
    reached_end = t[-1] + period >= profile.end_s - 1e-9
    return ReorientationMetrics(
        completed=drop_index is None and bool(reached_end),
        drop_time_s=float(t[drop_index]) if drop_index is not None else None,
        active_duration_s=float((t[drop_index] if drop_index is not None else t[-1]) - t[0]),
        heading_rmse_transitions_deg=float(np.sqrt(np.mean(sweep**2))) if sweep.size else math.nan,
        mean_hold_error_deg=float(np.mean(np.abs(error[hold]))) if hold.any() else math.nan,
        hold_errors_deg=tuple(holds),
        max_abs_error_deg=float(np.abs(error).max()) if error.size else math.nan,
        sequence_end_s=profile.end_s,
    )


def unwrapped_heading(quat: np.ndarray) -> np.ndarray:
    """(T,) heading (rad) about body z relative to the first orientation, unwrapped."""
    quat = np.asarray(quat, dtype=float)
    quat = quat / np.linalg.norm(quat, axis=-1, keepdims=True)
    return np.unwrap(heading_rad(quat[0], quat))


def reorientation_run_metrics(time_s: np.ndarray, qpos: np.ndarray, model: mujoco.MjModel,
                              options: Mapping[str, object]) -> dict:
    """Registry adapter: metrics of a run from the plant's logged qpos (object at qpos[0:7])."""
    from primpc_drake.tasks.registry import options_into
    from primpc_drake.tasks.grasp_metrics import unique_times

    config = options_into(ReorientationConfig, options, "task 'reorientation'")
    time_s, qpos = unique_times(time_s, qpos)
    metrics = reorientation_metrics(time_s, unwrapped_heading(qpos[:, 3:7]), contact_flags(model, qpos, "object_table_contact")["object_table_contact"],
                                    config.profile)
    return metrics.as_dict()


def plot_heading(time_s: np.ndarray, heading_rad_: np.ndarray, profile: HeadingProfile,
                 path: str | pathlib.Path, drop_time_s: float | None = None, title: str = "") -> pathlib.Path:
    """Desired and measured heading (deg) against time, hold phases shaded, the drop marked."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t = np.asarray(time_s, dtype=float)
    fig, ax = plt.subplots(figsize=(9, 3.5))
    span = np.linspace(0.0, max(float(t[-1]) if t.size else 0.0, profile.end_s), 2000)
    hold = profile.phase(span) == PHASE_HOLD
    ax.fill_between(span, 0, 1, where=hold, color="0.9", transform=ax.get_xaxis_transform(), label="hold")
    ax.plot(span, np.degrees(profile.desired_rad(span)), "k--", lw=1.2, label="desired")
    ax.plot(t, np.degrees(heading_rad_), color="tab:blue", lw=1.5, label="measured")
    if drop_time_s is not None:
        ax.axvline(drop_time_s, color="tab:red", lw=1.0)
        ax.plot([drop_time_s], [np.degrees(np.interp(drop_time_s, t, heading_rad_))], "x", color="tab:red",
                ms=10, mew=2, label="drop")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("object heading [deg]")
    if title:
        ax.set_title(title)
    ax.legend(loc="upper right", fontsize=8)
    fig.tight_layout()
    path = pathlib.Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def plot_heading_from_run(run_dir: str | pathlib.Path, path: str | pathlib.Path | None = None) -> pathlib.Path:
    """``plot_heading`` of a ``primpc sim reorientation`` run folder (default: plots/heading.png).

    Reads ``signals.npz`` (``true_state``: time, qpos with the object at qpos[0:7]) and,
    from ``metrics.json``, the task options (the profile) and the drop time.
    """
    from primpc_drake.tasks.registry import options_into
    from primpc_drake.tasks.grasp_metrics import unique_times

    run = pathlib.Path(run_dir)
    signals = run / "signals.npz"
    if not signals.is_file():
        raise ValueError(f"run folder {run} has no signals.npz")
    with np.load(signals) as npz:
        if "true_state.time_s" not in npz.files:
            raise ValueError(f"{signals} has no true_state signal")
        t, state = npz["true_state.time_s"], npz["true_state.data"]
    if t.size == 0:
        raise ValueError(f"{signals}: true_state is empty")
    metrics = json.loads((run / "metrics.json").read_text()) if (run / "metrics.json").is_file() else {}
    options = metrics.get("config", {}).get("task_options", {}) or {}
    profile = options_into(ReorientationConfig, options, "task 'reorientation'").profile
    t, state = unique_times(t, state)
    heading = unwrapped_heading(state[:, 4:8])  # columns: mujoco time, then qpos
    drop = (metrics.get("task_metrics") or {}).get("drop_time_s")
    return plot_heading(t, heading, profile, path or run / "plots" / "heading.png", drop,
                        title=f"reorientation {run.name}")
