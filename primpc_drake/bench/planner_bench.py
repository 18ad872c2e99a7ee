"""Planner overhead and early-termination savings on the Allegro + 40 mm prism twin.

Run: ``primpc bench planner [--chunk-sweep]``. Not a test: it prints tables, it asserts
nothing.

Table 1 -- overhead, per optimiser (CEM, MPPI, predictive sampling). For N in
{100, 350, 600}: median wall time of one ``SamplingPlanner.update`` (H = 0.5 s at
dt = 10 ms, K = 6, no constraint) and of a bare ``mujoco.rollout`` of the *same* N x H
controls (the planner's last samples) on the same number of threads, timed alternately
in the same run. Target ratio <= 1.03.

Table 2 -- early termination at N = 350. A drop-like constraint, "the object leaves its
start height by more than r during the first half of the horizon", with r calibrated
on the planner's own first-update samples (the median over rollouts of their largest
first-half height change), so exactly half of that update's rollouts violate, all by
mid-horizon, and the other half never. Median update time with termination (chunked
rollouts, violators dropped) over without (same constraint, checked after whole-horizon
rollouts). Target <= 0.7. Each timed update follows a ``reset``, which reseeds the
sampler, so every repetition evaluates the same samples; settings run round robin.
Rows: the default chunk schedule (``rollout.DEFAULT_CHUNK_SCHEDULE``) and fixed chunks
of 10 steps; ``--chunk-sweep`` adds fixed chunks of 2 / 5 / 25.

Times are wall clock and process CPU time (all threads); on a shared machine the CPU
ratio is the steadier one. Per-step cost is far from uniform (a step with many contacts
costs several times one with few), so the time saved need not match the steps saved.
Two reference rows separate the engine from the physics: "oracle" runs exactly the
steps the terminated run took as plain ``mujoco.rollout`` calls (no chunk machinery),
and "bound" times the surviving half alone -- what termination would cost if every
violator were free.

Action space: primitive + residual over a synthetic 4-D orthonormal basis centred on the
grasp command (the planner's cost does not depend on the basis values; rollout cost
depends on the commands, which the bare baseline shares). Cost: squared qpos deviation
from the start, summed over the horizon.

Scene: ``primpc_drake.scenes.grasp.hand_scene_with_grasp`` at dt = 10 ms, from the
``grasp`` keyframe, with the default twin's settings (``--twin-settings baseline``: the
scene's own).
"""

from __future__ import annotations

import dataclasses
import os
import platform
import statistics
import time
from collections.abc import Sequence

import mujoco
import mujoco.rollout
import numpy as np

from primpc_drake.core.mujoco_model import actuator_ctrl_range
from primpc_drake.planning.action_spaces import PrimitiveResidualSpace
from primpc_drake.planning.optimizers import OPTIMIZERS, CemConfig, optimizer_config
from primpc_drake.planning.planner import PlannerConfig, SamplingPlanner
from primpc_drake.planning.rollout import DEFAULT_CHUNK_SCHEDULE, FULLPHYSICS, chunk_ends, state_slices
from primpc_drake.planning.task import Task
from primpc_drake.primitives.primitive import Primitive

TIMESTEP_S = 0.01
HORIZON_S = 0.5
NUM_KNOTS = 6
OPTIMIZER_NAMES = tuple(name for name, _ in OPTIMIZERS.values())


@dataclasses.dataclass(frozen=True)
class PlannerBenchOptions:
    """``samples``: the N values of table 1; ``termination_samples``: N of table 2;
    ``repeats``: timed updates per row (median); ``nthread``: rollout threads;
    ``chunk_sweep``: table 2 also for fixed chunks of 2, 5 and 25 steps; ``optimizers``:
    those of table 1; ``twin_settings``: ``default`` (``TwinConfig()``'s) or ``baseline``
    (the scene's own)."""

    samples: tuple[int, ...] = (100, 350, 600)
    termination_samples: int = 350
    repeats: int = 7
    nthread: int = dataclasses.field(default_factory=lambda: os.cpu_count() or 1)
    seed: int = 0
    chunk_sweep: bool = False
    optimizers: tuple[str, ...] = OPTIMIZER_NAMES
    twin_settings: str = "default"


@dataclasses.dataclass(frozen=True)
class Scene:
    name: str
    model: mujoco.MjModel
    state: np.ndarray  # (nstate,) full-physics start state
    ctrl: np.ndarray  # (nu,) command holding that state


class HoldObjectTask(Task):
    """Squared qpos deviation from the start; optional drop-like constraint: the object
    (body ``object``) leaves its start height by more than ``height_limit_m`` during the
    first half of the horizon."""

    def __init__(self, model: mujoco.MjModel, start_state: np.ndarray, height_limit_m: float | None = None):
        layout = state_slices(model)
        self._qpos, self._time = layout["qpos"], layout["time"]
        self._object_z = layout["qpos"].start + model.jnt_qposadr[model.body("object").jntadr[0]] + 2
        self._q0 = start_state[self._qpos].copy()
        self._z0 = start_state[self._object_z]
        self._t_mid = start_state[self._time][0] + 0.5 * HORIZON_S
        self._limit = height_limit_m

    def height_change(self, state: np.ndarray) -> np.ndarray:
        """(N, T) distance of the object from its start height, m."""
        return np.abs(state[..., self._object_z] - self._z0)

    def running_cost(self, state: np.ndarray, sensordata: np.ndarray, control: np.ndarray) -> np.ndarray:
        return np.sum((state[..., self._qpos] - self._q0) ** 2, axis=(1, 2))

    @property
    def has_constraint(self) -> bool:
        return self._limit is not None

    def constraint(self, state: np.ndarray, sensordata: np.ndarray) -> np.ndarray:
        first_half = state[..., self._time][..., 0] <= self._t_mid + 1e-9
        return first_half & (self.height_change(state) > self._limit)


def load_scene(twin_settings: str = "default") -> Scene:
    """The scene with the twin settings of ``TwinConfig()`` (``default``) or the scene's
    own (``baseline``, ``scenes.perturb.BASELINE_TWIN_SETTINGS``)."""
    from primpc_drake.config.simulation import TwinConfig
    from primpc_drake.scenes.grasp import hand_scene_with_grasp
    from primpc_drake.scenes.hand_scene import HandSceneConfig
    from primpc_drake.scenes.perturb import BASELINE_TWIN_SETTINGS, with_twin_settings

    model = hand_scene_with_grasp(HandSceneConfig(object_af_m=0.040, timestep_s=TIMESTEP_S))
    if twin_settings not in ("default", "baseline"):
        raise ValueError(f"twin_settings must be 'default' or 'baseline', got {twin_settings!r}")
    twin = TwinConfig()
    settings = (
        dict(BASELINE_TWIN_SETTINGS)
        if twin_settings == "baseline"
        else {name: getattr(twin, name) for name in BASELINE_TWIN_SETTINGS}
    )
    model = with_twin_settings(model, **settings)
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("grasp").id)
    mujoco.mj_forward(model, data)
    name = f"Allegro + 40 mm hex prism (grasp keyframe), {twin_settings} twin settings"
    return Scene(name, model, _full_state(model, data), data.ctrl.copy())


def _full_state(model: mujoco.MjModel, data: mujoco.MjData) -> np.ndarray:
    state = np.empty(mujoco.mj_stateSize(model, FULLPHYSICS))
    mujoco.mj_getState(model, data, state, FULLPHYSICS)
    return state


def synthetic_space(model: mujoco.MjModel, q_bar: np.ndarray, dim: int = 4) -> PrimitiveResidualSpace:
    low, high = actuator_ctrl_range(model)
    basis, _ = np.linalg.qr(np.random.default_rng(0).normal(size=(model.nu, dim)))
    primitive = Primitive(
        joint_names=tuple(model.actuator(i).name for i in range(model.nu)),
        q_bar=np.clip(q_bar, low, high),
        basis=basis,
        coef_min=np.full(dim, -0.3),
        coef_max=np.full(dim, 0.3),
        explained_variance=np.full(dim, 0.2),
        metadata={"source": "synthetic (benchmark)"},
    )
    return PrimitiveResidualSpace(primitive, low, high)


def machine_info(nthread: int) -> str:
    cpu = platform.processor() or "unknown"
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as handle:
            cpu = next(line.split(":", 1)[1].strip() for line in handle if line.startswith("model name"))
    except (OSError, StopIteration):
        pass
    load = ", ".join(f"{x:.2f}" for x in os.getloadavg()) if hasattr(os, "getloadavg") else "n/a"
    return (
        f"CPU: {cpu}\ncores (os.cpu_count): {os.cpu_count()}, usable: {len(os.sched_getaffinity(0))}\n"
        f"threads used: {nthread}\nload average (1/5/15 min): {load}\n"
        f"mujoco {mujoco.__version__}, numpy {np.__version__}, python {platform.python_version()}"
    )


def _config(samples: int, nthread: int, chunk_steps: int | None, seed: int, optimizer: object = None) -> PlannerConfig:
    return PlannerConfig(
        horizon_s=HORIZON_S,
        num_knots=NUM_KNOTS,
        num_samples=samples,
        optimizer=optimizer if optimizer is not None else CemConfig(),
        nthread=nthread,
        chunk_steps=chunk_steps,
        seed=seed,
    )


@dataclasses.dataclass
class Timings:
    """Wall and process-CPU seconds of repeated runs. CPU time (all threads) is the
    steadier measure on a shared machine: it does not count time spent preempted."""

    wall: list[float] = dataclasses.field(default_factory=list)
    cpu: list[float] = dataclasses.field(default_factory=list)

    def timed(self, run) -> None:
        wall, cpu = time.perf_counter(), time.process_time()
        run()
        self.wall.append(time.perf_counter() - wall)
        self.cpu.append(time.process_time() - cpu)

    def median_ms(self) -> tuple[float, float]:
        return 1e3 * statistics.median(self.wall), 1e3 * statistics.median(self.cpu)


def overhead_table(
    scene: Scene,
    space,
    samples: Sequence[int],
    nthread: int,
    repeats: int,
    seed: int,
    optimizers: Sequence[str] = ("cem",),
) -> list[str]:
    task = HoldObjectTask(scene.model, scene.state)
    rows = [
        "| optimizer | N | planner update wall / CPU (ms) | bare mujoco.rollout wall / CPU (ms) | ratio wall "
        "| ratio CPU |",
        "|---|---|---|---|---|---|",
    ]
    datas = [mujoco.MjData(scene.model) for _ in range(nthread)]
    with mujoco.rollout.Rollout(nthread=0 if nthread == 1 else nthread) as bare:
        for name, num in ((name, num) for name in optimizers for num in samples):
            plan_t, bare_t = Timings(), Timings()
            config = _config(num, nthread, None, seed, optimizer_config(name))
            with SamplingPlanner(scene.model, task, space, config) as planner:
                planner.reset(0.0, scene.ctrl)
                for k in range(repeats + 1):  # round 0 warms caches and is dropped
                    plan_t.timed(lambda: planner.update(0.01 * k, scene.state))  # noqa: B023 -- called at once
                    controls = planner.last_controls  # bare baseline: the very same commands
                    bare_t.timed(lambda: bare.rollout(scene.model, datas, scene.state[None], controls))  # noqa: B023
            for t in (plan_t, bare_t):
                del t.wall[0], t.cpu[0]
            (pw, pc), (bw, bc) = plan_t.median_ms(), bare_t.median_ms()
            rows.append(
                f"| {name} | {num} | {pw:.1f} / {pc:.1f} | {bw:.1f} / {bc:.1f} | {pw / bw:.3f} | {pc / bc:.3f} |"
            )
    return rows


def calibrate_height_limit(scene: Scene, space, samples: int, nthread: int, seed: int) -> float:
    """Height-change limit (m) half of the first update's rollouts exceed in the first half."""
    task = HoldObjectTask(scene.model, scene.state)
    with SamplingPlanner(scene.model, task, space, _config(samples, nthread, None, seed)) as planner:
        planner.reset(0.0, scene.ctrl)
        planner.update(0.0, scene.state)
        first_half = task.height_change(planner.last_result.state)[:, : planner.horizon_steps // 2]
    return float(np.median(first_half.max(axis=1)))


def _schedule(chunk_steps: int | None) -> tuple[int, ...]:
    return DEFAULT_CHUNK_SCHEDULE if chunk_steps is None else (chunk_steps,)


def _label(chunk_steps: int | None) -> str:
    """A chunk setting as a table cell: ``10``, or the default schedule ``2x5, 5x2, 10``."""
    if chunk_steps is not None:
        return str(chunk_steps)
    runs, sizes = [], list(DEFAULT_CHUNK_SCHEDULE)
    while sizes:
        count = next((i for i, size in enumerate(sizes) if size != sizes[0]), len(sizes))
        runs.append(f"{sizes[0]}x{count}" if count > 1 else f"{sizes[0]}")
        sizes = sizes[count:]
    return "schedule " + ", ".join(runs)


def termination_table(
    scene: Scene, space, samples: int, nthread: int, repeats: int, seed: int, chunk_sizes: Sequence[int | None]
) -> list[str]:
    limit = calibrate_height_limit(scene, space, samples, nthread, seed)
    task = HoldObjectTask(scene.model, scene.state, height_limit_m=limit)
    steps = round(HORIZON_S / TIMESTEP_S)
    chunks = (steps, *chunk_sizes)  # a chunk of the whole horizon = no termination
    planners = [SamplingPlanner(scene.model, task, space, _config(samples, nthread, c, seed)) for c in chunks]
    datas = [mujoco.MjData(scene.model) for _ in range(nthread)]
    bare = mujoco.rollout.Rollout(nthread=0 if nthread == 1 else nthread)
    try:
        for planner in planners:  # warm-up; reset reseeds, so every round repeats these samples
            planner.reset(0.0, scene.ctrl)
            planner.update(0.0, scene.state)
        controls, violated = planners[0].last_controls, planners[0].last_result.violated

        def bare_rollout(rows: np.ndarray, nstep: int) -> None:
            bare.rollout(scene.model, datas, scene.state[None], np.ascontiguousarray(controls[rows, :nstep]))

        def oracle(planner: SamplingPlanner) -> None:
            # The steps a terminated run takes (violators up to the end of their chunk),
            # as plain rollouts: what termination costs without any chunk machinery.
            ends = chunk_ends(_schedule(planner.config.chunk_steps), steps)
            result = planner.last_result
            chunk_end = ends[np.searchsorted(ends, result.violation_step + 1).clip(max=ends.size - 1)]
            stop = np.where(result.violated, chunk_end, steps)
            for nstep in np.unique(stop):
                bare_rollout(np.flatnonzero(stop == nstep), int(nstep))

        jobs = [
            (
                f"{'no termination' if c == steps else 'termination'} | {_label(c)}",
                planner,
                lambda p=planner: (p.reset(0.0, scene.ctrl), p.update(0.0, scene.state)),
            )
            for c, planner in zip(chunks, planners)
        ]
        jobs += [
            (f"oracle: same steps, bare rollouts | {_label(p.config.chunk_steps)}", None, lambda p=p: oracle(p))
            for p in planners[1:]
        ]
        jobs.append(("bound: survivors alone, bare | -", None, lambda: bare_rollout(np.flatnonzero(~violated), steps)))
        timings = [Timings() for _ in jobs]
        for _ in range(repeats):
            for (_, _, run), timing in zip(jobs, timings):  # round robin: load hits all alike
                timing.timed(run)
    finally:
        for planner in planners:
            planner.close()
        bare.close()

    rows = [
        f"drop-like constraint: object height changes > {1e3 * limit:.2f} mm in the first half (calibrated); "
        f"N = {samples}, H = {steps} steps",
        "| run | chunk (steps) | wall / CPU (ms) | violated | by mid-horizon | mean violation step "
        "| steps simulated / N*T | ratio wall | ratio CPU |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    base_wall, base_cpu = timings[0].median_ms()
    for (label, planner, _), timing in zip(jobs, timings):
        wall, cpu = timing.median_ms()
        cells = "| | | |"
        if planner is not None:
            stats, result = planner.last_stats, planner.last_result
            step = result.violation_step[result.violated]
            mid = np.mean(result.violated & (result.violation_step < steps // 2))
            cells = (
                f"| {result.violated.mean():.0%} | {mid:.0%} | {step.mean() if step.size else float('nan'):.1f} "
                f"| {stats.steps_simulated / stats.steps_budget:.2f}"
            )
        rows.append(f"| {label} | {wall:.1f} / {cpu:.1f} {cells} | {wall / base_wall:.3f} | {cpu / base_cpu:.3f} |")
    return rows


def run_planner_bench(options: PlannerBenchOptions) -> int:
    """Print both tables, with the scene and the machine they were measured on."""
    scene = load_scene(options.twin_settings)
    space = synthetic_space(scene.model, scene.ctrl)
    print(f"# planner benchmark: {scene.name}")
    print(
        f"H = {HORIZON_S} s at dt = {scene.model.opt.timestep} s, K = {NUM_KNOTS}, "
        f"latent dim {space.dim}, nq {scene.model.nq}, nv {scene.model.nv}, nu {scene.model.nu}"
    )
    print(machine_info(options.nthread))
    print("\n## planner update vs bare rollout (target ratio <= 1.03)")
    overhead = overhead_table(
        scene, space, options.samples, options.nthread, options.repeats, options.seed, options.optimizers
    )
    print("\n".join(overhead))
    chunks = (None, 2, 5, 10, 25) if options.chunk_sweep else (None, 10)
    print("\n## early termination, half the rollouts violate by mid-horizon (target ratio <= 0.7)")
    termination = termination_table(
        scene, space, options.termination_samples, options.nthread, options.repeats, options.seed, chunks
    )
    print("\n".join(termination))
    return 0
