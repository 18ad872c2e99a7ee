"""``reorientation``: track a back-and-forth heading profile with the prism in the grasp
(paper eq. l_reorient).

Desired heading (``HeadingProfile``): rotation of the object about its own principal
(body z) axis relative to its start orientation q_0. After ``delay_s`` at 0 it sweeps
at a constant rate to ``amplitude_deg`` (60 deg) in ``sweep_s`` (10 s), holds for
``hold_s`` (3 s), sweeps back to 0 in ``sweep_s``, holds ``hold_s``: one *cycle*
(26 s); ``cycles`` of them make the full sequence, after which the target stays at 0.
``direction`` -1 mirrors it. Time is the plan clock (the twin's ``time``), which starts
at 0 with the run, so the profile needs no reset.

Running cost per simulated step:

    w_pos ||p - p_0||^2 + w_rot ||e_o||^2,   e_o = log(q_des(t)^-1 q),  q_des(t) = q_0 R_z(psi_des(t))

p the object position (m), e_o the rotation vector (rad) of the error to the commanded
pose; the paper's weights 5 and 1.5. psi_des is evaluated at every rollout step's own time
(read from the rollout state), so the target moves along the horizon as it will.
Constraint (``drop_constraint``, the paper's ablation switch): object-table contact is a
drop; ``palm_constraint`` (off, as in the paper) rejects object-palm contact too.
Action space: joint-space knots around the grasp (the paper: "direct joint-space
sampling is sufficient"); std floors 0.3 / 0.03 rad are our choice (the paper lists
none): a 60 deg turn takes more than hold corrections but no finger gaiting. Options:
:class:`ReorientationOptions`, which the task reads as its ``config``.

Metrics (paper Sec. III-D), over the samples before the first drop: *completed* (no
drop, and the log reaches the end of the sequence), *drop time*, the *heading RMSE during
transitions* (sweep phases) and the *mean reaching error during holds* (also per hold).
psi is the measured heading unwrapped from the first sample; NaN where a phase has no
sample.
"""

from __future__ import annotations

import dataclasses
import json
import math
import pathlib
from collections.abc import Mapping

import mujoco
import numpy as np

from primpc_drake.core.config_checks import Config, increasing, integer, non_negative, one_of, positive
from primpc_drake.core.mujoco_model import actuator_ctrl_range
from primpc_drake.core.mujoco_sensors import contact_flags, read, sensor_slice
from primpc_drake.core.quaternions import (
    heading_rad,
    quat_conj,
    quat_mul,
    quat_to_rotvec,
    unwrapped_heading,
)
from primpc_drake.core.time_series import checked_log
from primpc_drake.planning.action_spaces import JointSpace
from primpc_drake.planning.rollout import state_slices
from primpc_drake.planning.task import Task
from primpc_drake.tasks.scenes import hand_scene
from primpc_drake.tasks.task_entry import TaskEntry, TaskOptions, options_into

PHASE_DELAY, PHASE_SWEEP, PHASE_HOLD, PHASE_DONE = 0, 1, 2, 3


def _check_profile(owner: object) -> None:
    """The heading profile's fields on ``owner`` (a :class:`HeadingProfile` or the options)."""
    positive(owner, "amplitude_deg", "sweep_s")
    non_negative(owner, "hold_s", "delay_s")
    integer(owner, "cycles", minimum=1)
    one_of(owner, "direction", (1, -1))


@dataclasses.dataclass(frozen=True)
class HeadingProfile(Config):
    """The commanded heading sequence. Angles in deg, durations in s."""

    amplitude_deg: float = 60.0
    sweep_s: float = 10.0
    hold_s: float = 3.0
    cycles: int = 2
    delay_s: float = 0.0
    direction: int = 1

    def check(self) -> None:
        _check_profile(self)

    @property
    def cycle_s(self) -> float:
        return 2.0 * (self.sweep_s + self.hold_s)

    @property
    def end_s(self) -> float:
        """When the full sequence is over (delay included)."""
        return self.delay_s + self.cycles * self.cycle_s

    def phase(self, time_s: np.ndarray) -> np.ndarray:
        """PHASE_DELAY / PHASE_SWEEP / PHASE_HOLD / PHASE_DONE of each time (any shape)."""
        t = np.asarray(time_s, dtype=float) - self.delay_s
        tau = np.mod(t, self.cycle_s)
        in_sweep = (tau < self.sweep_s) | ((tau >= self.sweep_s + self.hold_s) & (tau < 2 * self.sweep_s + self.hold_s))
        phase = np.where(in_sweep, PHASE_SWEEP, PHASE_HOLD)
        phase = np.where(t < 0, PHASE_DELAY, phase)
        return np.where(t >= self.cycles * self.cycle_s, PHASE_DONE, phase)

    def desired_rad(self, time_s: np.ndarray) -> np.ndarray:
        """psi_des (rad) at each time (any shape)."""
        t = np.asarray(time_s, dtype=float) - self.delay_s
        tau = np.mod(t, self.cycle_s)
        up = np.clip(tau / self.sweep_s, 0.0, 1.0)
        down = np.clip((tau - self.sweep_s - self.hold_s) / self.sweep_s, 0.0, 1.0)
        fraction = up - down
        fraction = np.where((t < 0) | (t >= self.cycles * self.cycle_s), 0.0, fraction)
        return self.direction * math.radians(self.amplitude_deg) * fraction


@dataclasses.dataclass(frozen=True)
class ReorientationOptions(TaskOptions):
    """Weights per step (1/m^2, 1/rad^2), the heading profile (flat, so every field is a
    ``task_options`` key), constraints and the joint-space std floors (rad)."""

    w_pos: float = 5.0
    w_rot: float = 1.5
    amplitude_deg: float = 60.0
    sweep_s: float = 10.0
    hold_s: float = 3.0
    cycles: int = 2
    delay_s: float = 0.0
    direction: int = 1
    drop_constraint: bool = True
    palm_constraint: bool = False
    sigma_explore_rad: float = 0.3
    sigma_refine_rad: float = 0.03

    def check(self) -> None:
        super().check()
        non_negative(self, "w_pos", "w_rot")
        positive(self, "sigma_refine_rad")
        increasing(self, "sigma_refine_rad", "sigma_explore_rad")
        _check_profile(self)

    @property
    def profile(self) -> HeadingProfile:
        return HeadingProfile(self.amplitude_deg, self.sweep_s, self.hold_s, self.cycles, self.delay_s, self.direction)


class ReorientationTask(Task):
    """Track the heading profile, keep the position, do not drop."""

    def __init__(self, model: mujoco.MjModel, config: ReorientationOptions, start_qpos: np.ndarray) -> None:
        self.config = config
        self.profile = config.profile
        self._pos = sensor_slice(model, "object_pos")
        self._quat = sensor_slice(model, "object_quat")
        self.violating_contacts = tuple(
            sensor_slice(model, name)
            for name, on in (
                ("object_table_contact", config.drop_constraint),
                ("object_palm_contact", config.palm_constraint),
            )
            if on
        )
        layout = state_slices(model)
        self._time = layout["time"].start
        self._qpos = layout["qpos"]
        start = np.asarray(start_qpos, dtype=float)
        self.p0 = start[0:3].copy()
        self.q0 = start[3:7] / np.linalg.norm(start[3:7])
        self.heading_measured = 0.0  # rad, wrapped; updated at each replanning, for logs
        self.heading_desired = 0.0

    def update_reference(self, time_s: float, state: np.ndarray) -> None:
        """Record the measured and commanded heading at this replanning (diagnostics only:
        the cost reads the target at each rollout step's own time)."""
        qpos = np.asarray(state)[self._qpos]  # the object's free joint is qpos[0:7]
        self.heading_measured = float(heading_rad(self.q0, qpos[3:7]))
        self.heading_desired = float(self.profile.desired_rad(time_s))

    def desired_quat(self, time_s: np.ndarray) -> np.ndarray:
        """(..., 4) commanded orientation q_0 R_z(psi_des(t))."""
        half = 0.5 * self.profile.desired_rad(time_s)
        zero = np.zeros_like(half)
        return quat_mul(self.q0, np.stack([np.cos(half), zero, zero, np.sin(half)], axis=-1))

    def stage_costs(self, state: np.ndarray, sensordata: np.ndarray) -> np.ndarray:
        """Running cost of every step, (N, T); the target at ``state[..., time]``."""
        c = self.config
        pos = read(sensordata, self._pos)
        target = self.desired_quat(np.asarray(state)[..., self._time])
        error = quat_to_rotvec(quat_mul(quat_conj(target), read(sensordata, self._quat)))
        return c.w_pos * np.sum((pos - self.p0) ** 2, axis=-1) + c.w_rot * np.sum(error**2, axis=-1)

    def running_cost(self, state: np.ndarray, sensordata: np.ndarray, control: np.ndarray) -> np.ndarray:
        return self.stage_costs(state, sensordata).sum(axis=-1)


def make_reorientation(
    model: mujoco.MjModel, config: ReorientationOptions = ReorientationOptions(), keyframe: str = "grasp"
) -> tuple[ReorientationTask, JointSpace]:
    """(ReorientationTask, JointSpace) on the twin ``model`` of the hand scene."""
    task = ReorientationTask(model, config, model.key(keyframe).qpos.copy())
    low, high = actuator_ctrl_range(model)
    return task, JointSpace(low, high, sigma_explore=config.sigma_explore_rad, sigma_refine=config.sigma_refine_rad)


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


def reorientation_metrics(
    time_s: np.ndarray, heading_rad_: np.ndarray, dropped: np.ndarray, profile: HeadingProfile = HeadingProfile()
) -> ReorientationMetrics:
    """Metrics of one trial from samples of time (s), unwrapped heading (rad) and drop flags."""
    t, psi, dropped = checked_log(time_s, heading_rad=heading_rad_, dropped=np.asarray(dropped, dtype=bool))
    drop_index = int(np.argmax(dropped)) if dropped.any() else None
    end = drop_index if drop_index is not None else t.size  # samples [0, end) count
    t_in, error = t[:end], np.degrees(psi[:end] - profile.desired_rad(t[:end]))
    phase = profile.phase(t_in)
    sweep, hold = error[phase == PHASE_SWEEP], phase == PHASE_HOLD
    # Hold periods: runs of consecutive hold samples.
    edges = np.diff(np.concatenate(([0], hold.astype(int), [0])))
    holds = [
        float(np.mean(np.abs(error[a:b]))) for a, b in zip(np.flatnonzero(edges == 1), np.flatnonzero(edges == -1))
    ]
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


def reorientation_run_metrics(
    time_s: np.ndarray, qpos: np.ndarray, model: mujoco.MjModel, options: Mapping[str, object]
) -> dict:
    """Registry adapter: metrics of a run from the plant's logged qpos (object at qpos[0:7])."""
    from primpc_drake.core.time_series import unique_times

    config = options_into(ReorientationOptions, options, "task 'reorientation'")
    time_s, qpos = unique_times(time_s, qpos)
    metrics = reorientation_metrics(
        time_s,
        unwrapped_heading(qpos[:, 3:7]),
        contact_flags(model, qpos, "object_table_contact")["object_table_contact"],
        config.profile,
    )
    return metrics.as_dict()


def plot_heading(
    time_s: np.ndarray,
    heading_rad_: np.ndarray,
    profile: HeadingProfile,
    path: str | pathlib.Path,
    drop_time_s: float | None = None,
    title: str = "",
) -> pathlib.Path:
    """Desired and measured heading (deg) against time, hold phases shaded, the drop marked."""
    from primpc_drake.core.headless_plots import pyplot

    plt = pyplot()

    t = np.asarray(time_s, dtype=float)
    fig, ax = plt.subplots(figsize=(9, 3.5))
    span = np.linspace(0.0, max(float(t[-1]) if t.size else 0.0, profile.end_s), 2000)
    hold = profile.phase(span) == PHASE_HOLD
    ax.fill_between(span, 0, 1, where=hold, color="0.9", transform=ax.get_xaxis_transform(), label="hold")
    ax.plot(span, np.degrees(profile.desired_rad(span)), "k--", lw=1.2, label="desired")
    ax.plot(t, np.degrees(heading_rad_), color="tab:blue", lw=1.5, label="measured")
    if drop_time_s is not None:
        ax.axvline(drop_time_s, color="tab:red", lw=1.0)
        ax.plot(
            [drop_time_s],
            [np.degrees(np.interp(drop_time_s, t, heading_rad_))],
            "x",
            color="tab:red",
            ms=10,
            mew=2,
            label="drop",
        )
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
    from primpc_drake.core.time_series import unique_times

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
    profile = options_into(ReorientationOptions, options, "task 'reorientation'").profile
    t, state = unique_times(t, state)
    heading = unwrapped_heading(state[:, 4:8])  # columns: mujoco time, then qpos
    drop = (metrics.get("task_metrics") or {}).get("drop_time_s")
    return plot_heading(
        t, heading, profile, path or run / "plots" / "heading.png", drop, title=f"reorientation {run.name}"
    )


def reorientation_summary(task: Mapping[str, object]) -> str:
    """A reorientation in words: the sequence completed or dropped, and the heading errors."""
    drop = task.get("drop_time_s")
    if task["completed"]:
        state = "heading sequence completed"
    elif drop is not None:
        state = f"dropped at {drop:.2f} s"
    else:
        state = f"sequence not finished ({task['active_duration_s']:.2f} of {task['sequence_end_s']:.2f} s)"

    def deg(value: object) -> str:
        return f"{value:.1f} deg" if isinstance(value, int | float) and math.isfinite(value) else "n/a"

    return (
        f"{state}; heading RMSE in transitions {deg(task['heading_rmse_transitions_deg'])}, "
        f"mean hold error {deg(task['mean_hold_error_deg'])}"
    )


TASK = TaskEntry(
    "reorientation",
    hand_scene,
    "grasp",
    make_reorientation,
    "track a 60 deg back-and-forth heading profile (joint-space CEM, drop constraint; Sec. III-D)",
    metrics=reorientation_run_metrics,
    summary=reorientation_summary,
    options=ReorientationOptions,
)
