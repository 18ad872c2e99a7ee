"""``primpc bench scene``: what one simulated step of each scene costs.

Reports medians over repeats of (a) ``mj_step`` in a loop and (b) ``mujoco.rollout`` of
N x T steps (default 350 x 50 at dt = 0.01 s, the planner's batch) with 1 and 2 threads,
all as microseconds per simulated step, on the hand scene (planner twin dt and plant
dt) and the arm-hand scene. The command line is ``cli.bench``.
"""

from __future__ import annotations

import dataclasses
import statistics
import time

import mujoco
import numpy as np
from mujoco import rollout

from primpc_drake.core.machine import machine_line


@dataclasses.dataclass(frozen=True)
class SceneBenchOptions:
    """``samples`` x ``steps``: the rollout batch; ``repeats``: timings per median;
    ``threads``: the rollout thread counts measured."""

    samples: int = 350
    steps: int = 50
    repeats: int = 5
    threads: tuple[int, ...] = (1, 2)


def _median_time(fn, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def bench_model(
    model: mujoco.MjModel, key: str, samples: int, steps: int, threads: tuple[int, ...], repeats: int
) -> dict[str, float]:
    """Median microseconds per step: mj_step, and rollout with each thread count."""
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key(key).id)
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    state0 = np.empty(mujoco.mj_stateSize(model, spec))
    mujoco.mj_getState(model, data, state0, spec)
    ctrl = np.broadcast_to(data.ctrl, (samples, steps, model.nu)).copy()
    rng = np.random.default_rng(0)
    ctrl += rng.normal(0.0, 0.05, ctrl.shape)  # distinct rollouts, near the hold posture
    loop_steps = max(1, samples * steps // 10)

    def step_loop() -> None:
        mujoco.mj_setState(model, data, state0, spec)
        for _ in range(loop_steps):
            mujoco.mj_step(model, data)

    result = {"mj_step": 1e6 * _median_time(step_loop, repeats) / loop_steps}
    for n in threads:
        datas = [mujoco.MjData(model) for _ in range(n)]
        initial = np.broadcast_to(state0, (samples, state0.size)).copy()
        with rollout.Rollout(nthread=n) as runner:
            run = lambda: runner.rollout(model, datas, initial, ctrl)  # noqa: E731, B023 -- used in this iteration only
            run()  # warm the pool
            result[f"rollout x{n}"] = 1e6 * _median_time(run, repeats) / (samples * steps)
    return result


def run_scene_bench(options: SceneBenchOptions) -> int:
    """Print the table: one row per scene, microseconds per simulated step."""
    from primpc_drake.scenes.arm_hand_scene import ArmHandSceneConfig, build_arm_hand_model
    from primpc_drake.scenes.grasp import hand_scene_with_grasp
    from primpc_drake.scenes.hand_scene import HandSceneConfig

    scenes = {
        "hand, 40 mm, dt 10 ms (twin)": (hand_scene_with_grasp(HandSceneConfig(timestep_s=0.01)), "grasp"),
        "hand, 40 mm, dt 2 ms (plant)": (hand_scene_with_grasp(HandSceneConfig(timestep_s=0.002)), "grasp"),
        "arm+hand, dt 10 ms": (build_arm_hand_model(ArmHandSceneConfig(timestep_s=0.01)), "home"),
    }
    print(machine_line())
    print(
        f"median of {options.repeats} repeats; rollout batch {options.samples} x {options.steps} steps; "
        "us per simulated step"
    )
    cols = ["mj_step"] + [f"rollout x{n}" for n in options.threads]
    print(f"| {'scene':<30} | " + " | ".join(f"{c:>12}" for c in cols) + " |")
    print(f"|{'-' * 32}|" + "|".join("-" * 14 for _ in cols) + "|")
    for label, (model, key) in scenes.items():
        r = bench_model(model, key, options.samples, options.steps, tuple(options.threads), options.repeats)
        print(f"| {label:<30} | " + " | ".join(f"{r[c]:>12.1f}" for c in cols) + " |")
    return 0
