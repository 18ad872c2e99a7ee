"""How well, and at what cost, a twin predicts the plant: logged windows replayed through it.

For windows of ``window_s`` starting every ``every_s`` seconds of a run folder, the
plant's logged state at the window start is set into the twin, the commands the plant
received are replayed (the one in effect at each twin step), and the twin's object
motion is compared with the plant's: the error in the turn about the object's own axis
over the window (deg) and in its position at the window's end (m). This is the one
measure a cheaper twin must keep (a twin whose settings change what it predicts changes
what the planner finds); ``primpc bench twin RUN...`` prints it.

The same replay is the cost workload: states and commands the closed loop really saw,
stepped with ``mj_step`` on one thread, timed per pipeline stage by MuJoCo's own timers
(``mjData.timer``, wall clock) and by the thread's CPU time (steady under machine
load). :func:`compare_twins` runs the windows of several twins as single-threaded
``mujoco.rollout`` batches round robin and keeps medians, so load hits them alike.
"""

from __future__ import annotations

import dataclasses
import math
import pathlib
import statistics
import time
from collections.abc import Mapping

import mujoco
import mujoco.rollout
import numpy as np

from primpc_drake.config.simulation import SimulationConfig, TwinConfig
from primpc_drake.core.quaternions import unwrapped_heading
from primpc_drake.diagrams.simulation import scene_model
from primpc_drake.run.run_folder import RunFolder, check_logged_widths, read_run_folder
from primpc_drake.systems.mujoco_plant import free_joint_addresses
from primpc_drake.tasks.registry import get_task

# mjData.timer stages reported (mjtTimer names without the prefix, lower case).
STAGES = tuple(
    name.removeprefix("mjTIMER_").lower()
    for name in mujoco.mjtTimer.__members__
    if name not in ("mjNTIMER", "mjTIMER_INVERSE")
)
_STAGE_INDEX = {name: int(mujoco.mjtTimer.__members__["mjTIMER_" + name.upper()]) for name in STAGES}


@dataclasses.dataclass(frozen=True)
class TwinGap:
    """Per window: |predicted - actual| object turn (deg) and end position (m); the mean
    cost of one twin step per MuJoCo timer stage (us) over the whole replay, and the mean
    number of contacts per step."""

    window_s: float
    twist_error_deg: np.ndarray
    position_error_m: np.ndarray
    actual_twist_deg: np.ndarray
    timestep_s: float = math.nan
    stage_us: dict[str, float] = dataclasses.field(default_factory=dict)
    contacts_per_step: float = math.nan

    @property
    def windows(self) -> int:
        return int(self.twist_error_deg.size)

    def summary(self) -> dict[str, float]:
        """Median and 90th percentile of both errors (NaN without a window)."""

        def stat(values: np.ndarray, q: float) -> float:
            return float(np.percentile(values, q)) if values.size else math.nan

        return {
            "windows": self.windows,
            "twist_error_deg_median": stat(self.twist_error_deg, 50),
            "twist_error_deg_p90": stat(self.twist_error_deg, 90),
            "position_error_m_median": stat(self.position_error_m, 50),
            "position_error_m_p90": stat(self.position_error_m, 90),
        }


@dataclasses.dataclass(frozen=True)
class _Replay:
    """A run folder's logged data, and the twin-independent part of its windows."""

    run: RunFolder
    config: SimulationConfig
    times: np.ndarray
    states: np.ndarray
    command_times: np.ndarray
    commands: np.ndarray
    windows: list[tuple[int, int]]  # (first, last) state rows


def _load(run_dir: pathlib.Path, window_s: float, every_s: float, start_s: float) -> _Replay:
    if not (window_s > 0 and every_s > 0 and start_s >= 0):
        raise ValueError(f"window_s and every_s must be > 0 and start_s >= 0, got {window_s}, {every_s}, {start_s}")
    run = read_run_folder(run_dir, ("true_state", "command"))
    config, signals = run.config, run.signals
    times, states = signals["true_state"]
    command_times, commands = signals["command"]
    mujoco_time = states[:, 0]  # a logged state's own time (MuJoCo runs up to a step ahead of Drake)
    step = max(config.plant.timestep_s, config.plant.arm_impedance.period_s)
    if np.any(np.diff(mujoco_time) < 0) or np.any(np.abs(mujoco_time - times) > step + 1e-6):
        raise ValueError(
            f"{run.path / 'signals.npz'}: 'true_state' column 0 (MuJoCo time) must rise with the log's time, "
            f"within one plant step ({step:g} s) of it"
        )
    windows = []
    for start in np.arange(start_s, times[-1] - window_s + 1e-9, every_s):
        i0 = int(np.searchsorted(times, start))
        i1 = int(np.searchsorted(mujoco_time, mujoco_time[i0] + window_s - 1e-9))
        if i1 >= times.size:
            break
        windows.append((i0, i1))
    if not windows:
        raise ValueError(
            f"{run.path / 'signals.npz'}: the run logs {times[-1]:g} s of state, too short for one "
            f"{window_s:g} s window from {start_s:g} s"
        )
    return _Replay(run, config, times, states, command_times, commands, windows)


def _twin_model(replay: _Replay, twin: TwinConfig):
    entry = get_task(replay.config.task)
    model = scene_model(entry, replay.config, twin)
    _, space = entry.make(model, replay.config.task_options)
    check_logged_widths(replay.run, {"true_state": 1 + model.nq + model.nv, "command": space.ncontrol})
    return model, space.control_spec


def _replay_through(replay: _Replay, model: mujoco.MjModel, control_spec: int, window_s: float) -> TwinGap:
    states, commands, command_times = replay.states, replay.commands, replay.command_times
    qadr, _ = free_joint_addresses(model, replay.config.controller.estimator.object_joint)
    nq = model.nq
    data = mujoco.MjData(model)
    mujoco_time = states[:, 0]
    twist, position, actual = [], [], []
    seconds = {name: 0.0 for name in STAGES}
    total_steps = contacts = 0
    for i0, i1 in replay.windows:
        steps = round((mujoco_time[i1] - mujoco_time[i0]) / model.opt.timestep)
        mujoco.mj_resetData(model, data)
        data.qpos[:], data.qvel[:], data.time = states[i0, 1 : 1 + nq], states[i0, 1 + nq :], mujoco_time[i0]
        quats = [data.qpos[qadr + 3 : qadr + 7].copy()]
        for _ in range(steps):
            # The plant applies, to a step starting at s, the command held since the last latch:
            # the log row after s (a row shows the value just before its time's updates).
            k = min(int(np.searchsorted(command_times, data.time + 1e-9, side="right")), len(command_times) - 1)
            mujoco.mj_setState(model, data, commands[k], control_spec)
            mujoco.mj_step(model, data)
            contacts += data.ncon
            quats.append(data.qpos[qadr + 3 : qadr + 7].copy())  # every step: turns unwrap right
        for name, index in _STAGE_INDEX.items():
            seconds[name] += data.timer[index].duration
        total_steps += steps
        turn_plant = math.degrees(float(unwrapped_heading(states[i0 : i1 + 1, 1 + qadr + 3 : 1 + qadr + 7])[-1]))
        turn_twin = math.degrees(float(unwrapped_heading(np.array(quats))[-1]))
        twist.append(abs(turn_twin - turn_plant))
        position.append(float(np.linalg.norm(data.qpos[qadr : qadr + 3] - states[i1, 1 + qadr : 1 + qadr + 3])))
        actual.append(turn_plant)
    per_step = max(total_steps, 1)
    return TwinGap(
        window_s,
        np.array(twist),
        np.array(position),
        np.array(actual),
        float(model.opt.timestep),
        {name: 1e6 * value / per_step for name, value in seconds.items()},
        contacts / per_step,
    )


def twin_replay_gap(
    run_dir: str | pathlib.Path,
    twin: TwinConfig | None = None,
    *,
    window_s: float = 0.5,
    every_s: float = 0.25,
    start_s: float = 0.0,
) -> TwinGap:
    """The gap (module docstring) of the twin ``twin`` (default: the run's own) on the run
    folder ``run_dir``, built from the run's ``config.yaml`` as the simulation builds it."""
    replay = _load(pathlib.Path(run_dir), window_s, every_s, start_s)
    model, control_spec = _twin_model(replay, replay.config.twin if twin is None else twin)
    return _replay_through(replay, model, control_spec, window_s)


def _cost_batch(replay: _Replay, model: mujoco.MjModel) -> tuple[np.ndarray, np.ndarray]:
    """The replay's windows as one rollout batch: (W, nstate) start states and (W, T,
    ncontrol) commands, each the one the replay applies at that step (T: the shortest
    window, so the batch is rectangular)."""
    spec = int(mujoco.mjtState.mjSTATE_FULLPHYSICS)
    data = mujoco.MjData(model)
    dt = model.opt.timestep
    states, nq = replay.states, model.nq
    mujoco_time = states[:, 0]
    steps = min(round((mujoco_time[i1] - mujoco_time[i0]) / dt) for i0, i1 in replay.windows)
    initial = np.empty((len(replay.windows), mujoco.mj_stateSize(model, spec)))
    controls = np.empty((len(replay.windows), steps, replay.commands.shape[1]))
    for w, (i0, _) in enumerate(replay.windows):
        mujoco.mj_resetData(model, data)
        data.qpos[:], data.qvel[:], data.time = states[i0, 1 : 1 + nq], states[i0, 1 + nq :], mujoco_time[i0]
        mujoco.mj_getState(model, data, initial[w], spec)
        start_times = mujoco_time[i0] + dt * np.arange(steps)
        k = np.searchsorted(replay.command_times, start_times + 1e-9, side="right").clip(max=len(replay.commands) - 1)
        controls[w] = replay.commands[k]
    return initial, controls


def step_cost(
    model: mujoco.MjModel, initial: np.ndarray, controls: np.ndarray, control_spec: int
) -> tuple[float, dict[str, float]]:
    """One ``mujoco.rollout`` of the batch on the calling thread: CPU microseconds per step
    (this thread's CPU time, which machine load does not inflate) and MuJoCo's timer
    per stage (wall clock, us per step)."""
    data = mujoco.MjData(model)
    steps = controls.shape[0] * controls.shape[1]
    with mujoco.rollout.Rollout(nthread=0) as runner:
        start = time.thread_time()
        runner.rollout(model, [data], initial, controls, control_spec=control_spec)
        cpu = time.thread_time() - start
    return 1e6 * cpu / steps, {name: 1e6 * data.timer[i].duration / steps for name, i in _STAGE_INDEX.items()}


@dataclasses.dataclass(frozen=True)
class TwinComparison:
    """A twin's replay gap on one run, and its step cost there (medians over repeats):
    ``cpu_us_per_step`` from CPU time (and its minimum over the repeats: load only ever
    adds), ``stage_us`` from MuJoCo's timers."""

    gap: TwinGap
    cpu_us_per_step: float
    stage_us: dict[str, float]
    cpu_us_per_step_min: float = math.nan

    @property
    def cpu_us_per_simulated_s(self) -> float:
        """Cost of simulating one second (a twin at twice the timestep takes half the steps)."""
        return self.cpu_us_per_step / self.gap.timestep_s


def compare_twins(
    run_dir: str | pathlib.Path,
    twins: Mapping[str, TwinConfig],
    *,
    repeats: int = 5,
    window_s: float = 0.5,
    every_s: float = 0.25,
    start_s: float = 0.0,
) -> dict[str, TwinComparison]:
    """:func:`twin_replay_gap` of each twin on one run folder, and the cost of its steps
    on the same windows: the windows as one single-threaded ``mujoco.rollout`` batch (the
    planner's own engine), timed ``repeats`` times round robin, medians kept."""
    if int(repeats) != repeats or repeats < 1:
        raise ValueError(f"repeats must be an integer >= 1, got {repeats!r}")
    replay = _load(pathlib.Path(run_dir), window_s, every_s, start_s)
    models = {name: _twin_model(replay, twin) for name, twin in twins.items()}
    gaps = {name: _replay_through(replay, model, spec, window_s) for name, (model, spec) in models.items()}
    batches = {name: _cost_batch(replay, model) for name, (model, _) in models.items()}
    costs: dict[str, list[tuple[float, dict[str, float]]]] = {name: [] for name in twins}
    for _ in range(int(repeats)):
        for name, (model, spec) in models.items():
            costs[name].append(step_cost(model, *batches[name], spec))
    return {
        name: TwinComparison(
            gaps[name],
            statistics.median(c for c, _ in runs),
            {stage: statistics.median(st[stage] for _, st in runs) for stage in STAGES},
            min(c for c, _ in runs),
        )
        for name, runs in costs.items()
    }
