"""``primpc bench diagram``: what the Drake diagram costs on top of MuJoCo.

1. Overhead (planning disabled: MPC timing ``off``, so estimator + trajectory source +
   plant run, no loggers): wall time per simulated second of the whole diagram under
   ``Simulator.AdvanceTo``, over the wall time of the plant's own MuJoCo stepping for
   the same simulated second -- a bare ``mj_step`` loop on the same model and state,
   measured right before each diagram run, and (second ratio) the ``mj_step`` calls
   made inside the diagram, timed, which also pay for the caches the Python around them
   evicts. Target: <= 1.10.
   For scale, the same event structure with do-nothing Python (a skeleton plant that
   only moves MuJoCo's state through the Context, two idle periodic updates) is timed
   too: that is the floor of pydrake LeafSystems at these rates.
2. Closed loop (``--loop-seconds`` > 0): real-time factor (simulated s / wall s) of the
   full loop with simulated-latency timing at N = ``--samples`` (default 350), with
   the loggers, as ``primpc sim`` runs it (without writing a run folder).
"""

from __future__ import annotations

import dataclasses
import os
import statistics
import time

import mujoco

from primpc_drake.core.machine import machine_line


@dataclasses.dataclass(frozen=True)
class DiagramBenchOptions:
    """``seconds`` / ``repeats``: simulated seconds per overhead repeat, and repeats;
    ``loop_seconds``: simulated seconds of the closed loop at N = ``samples`` (0: skip);
    ``threads``: its planner threads (0: all cores)."""

    seconds: float = 5.0
    repeats: int = 5
    loop_seconds: float = 2.0
    samples: int = 350
    threads: int = 0


def _configs(samples: int, threads: int):
    from primpc_drake.config.simulation import ControllerConfig, PlannerSettings, SimulationConfig
    from primpc_drake.systems.sampling_mpc import SamplingMpcConfig

    base = SimulationConfig(task="hold")
    off = dataclasses.replace(base, controller=ControllerConfig(mpc=SamplingMpcConfig(timing="off")))
    loop = dataclasses.replace(
        base, controller=ControllerConfig(planner=PlannerSettings(num_samples=samples, nthread=threads))
    )
    return off, loop


class _TimedMujoco:
    """Stands in for the ``mujoco`` module inside ``systems.mujoco_plant`` to time the
    plant's own ``mj_step`` calls (everything else passes through)."""

    def __init__(self):
        self.seconds = 0.0

    def __getattr__(self, name):
        return getattr(mujoco, name)

    def mj_step(self, model, data):
        started = time.perf_counter()
        mujoco.mj_step(model, data)
        self.seconds += time.perf_counter() - started


def measure_overhead(seconds: float, repeats: int) -> dict[str, float]:
    """Wall time per simulated second of the diagram (planning off, no loggers) and of the
    plant's MuJoCo stepping: a bare ``mj_step`` loop run just before each repeat, and the
    ``mj_step`` calls inside the diagram itself (timed). Medians and minima of repeats
    (the minimum is the better estimate on a machine shared with other work)."""
    from pydrake.systems.analysis import Simulator

    import primpc_drake.systems.mujoco_plant as plant_module
    from primpc_drake.diagrams.simulation import build_simulation_diagram

    off, _ = _configs(16, 1)
    timed = _TimedMujoco()
    sim = build_simulation_diagram(off, log=False)
    model = sim.plant_model
    steps = round(seconds / model.opt.timestep)
    data = mujoco.MjData(model)
    key = model.key(sim.entry.keyframe).id
    diagram_s, bare_s, inside_s, untimed_s = [], [], [], []
    try:
        for _ in range(repeats):
            mujoco.mj_resetDataKeyframe(model, data, key)
            started = time.perf_counter()
            for _ in range(steps):
                mujoco.mj_step(model, data)
            bare_s.append((time.perf_counter() - started) / seconds)

            simulator = Simulator(sim.diagram)
            simulator.Initialize()
            started = time.perf_counter()
            simulator.AdvanceTo(seconds)
            untimed_s.append((time.perf_counter() - started) / seconds)

            plant_module.mujoco, timed.seconds = timed, 0.0
            try:
                simulator = Simulator(sim.diagram)
                simulator.Initialize()
                started = time.perf_counter()
                simulator.AdvanceTo(seconds)
                diagram_s.append((time.perf_counter() - started) / seconds)
                inside_s.append(timed.seconds / seconds)
            finally:
                plant_module.mujoco = mujoco
    finally:
        sim.close()
    med, low = statistics.median, min
    return {
        "diagram_s_per_sim_s": med(untimed_s),
        "diagram_min_s_per_sim_s": low(untimed_s),
        "bare_s_per_sim_s": med(bare_s),
        "bare_min_s_per_sim_s": low(bare_s),
        "inside_s_per_sim_s": med(inside_s),
        "ratio_vs_bare": med([d / b for d, b in zip(untimed_s, bare_s)]),
        "ratio_vs_bare_min": low(untimed_s) / low(bare_s),
        "ratio_vs_inside": med([d / i for d, i in zip(diagram_s, inside_s)]),
        "plant_steps_per_sim_s": steps / seconds,
    }


def measure_skeleton(seconds: float, repeats: int) -> dict[str, float]:
    """The floor: the same event structure (a plant update every 3 ms stepping the same
    MuJoCo model through the Context like MujocoPlant, a 3 ms and a 10 ms update that do
    nothing) with minimal Python, over a bare ``mj_step`` loop."""
    import numpy as np
    from pydrake.systems.analysis import Simulator
    from pydrake.systems.framework import BasicVector, DiagramBuilder, LeafSystem

    from primpc_drake.tasks.scenes import SceneConfig, hand_scene

    model = hand_scene(SceneConfig(), 0.002)
    spec = int(mujoco.mjtState.mjSTATE_FULLPHYSICS) | int(mujoco.mjtState.mjSTATE_WARMSTART)
    size = mujoco.mj_stateSize(model, spec)

    class Plant(LeafSystem):
        def __init__(self):
            super().__init__()
            self.data = mujoco.MjData(model)
            mujoco.mj_resetDataKeyframe(model, self.data, 0)
            state = np.empty(size)
            mujoco.mj_getState(model, self.data, state, spec)
            self.u = self.DeclareVectorInputPort("u", model.nu)
            self.DeclareDiscreteState(BasicVector(state))
            self.DeclarePeriodicDiscreteUpdateEvent(0.003, 0.0, self.update)
            self.count = 0

        def update(self, context, discrete_state):
            self.data.ctrl[:] = self.u.Eval(context)
            x = discrete_state.get_mutable_value(0)
            mujoco.mj_setState(model, self.data, x, spec)
            self.count += 1
            for _ in range(2 if self.count % 2 else 1):  # 3 ms of 2 ms steps
                mujoco.mj_step(model, self.data)
            mujoco.mj_getState(model, self.data, x, spec)

    class Idle(LeafSystem):
        def __init__(self, period, offset):
            super().__init__()
            index = self.DeclareDiscreteState(BasicVector(model.key(0).ctrl.copy()))
            self.DeclareStateOutputPort("y", index)
            self.DeclarePeriodicDiscreteUpdateEvent(period, offset, lambda context, state: None)

    builder = DiagramBuilder()
    plant = builder.AddSystem(Plant())
    source = builder.AddSystem(Idle(0.003, 0.0))
    builder.AddSystem(Idle(0.01, 0.001))
    builder.Connect(source.get_output_port(), plant.get_input_port())
    diagram = builder.Build()
    data = mujoco.MjData(model)
    ratios = []
    for _ in range(repeats):
        mujoco.mj_resetDataKeyframe(model, data, 0)
        started = time.perf_counter()
        for _ in range(round(seconds / model.opt.timestep)):
            mujoco.mj_step(model, data)
        bare = time.perf_counter() - started
        simulator = Simulator(diagram)
        simulator.Initialize()
        started = time.perf_counter()
        simulator.AdvanceTo(seconds)
        ratios.append((time.perf_counter() - started) / bare)
    return {"ratio": statistics.median(ratios), "ratio_min": min(ratios)}


def measure_closed_loop(seconds: float, samples: int, threads: int) -> dict[str, float]:
    from pydrake.systems.analysis import Simulator

    from primpc_drake.diagrams.simulation import build_simulation_diagram

    _, loop = _configs(samples, threads)
    sim = build_simulation_diagram(loop)
    try:
        simulator = Simulator(sim.diagram)
        simulator.Initialize()
        started = time.perf_counter()
        simulator.AdvanceTo(seconds)
        wall = time.perf_counter() - started
        updates = sim.controller.mpc.update_count
    finally:
        sim.close()
    return {
        "simulated_s": seconds,
        "wall_s": wall,
        "real_time_factor": seconds / wall,
        "planner_updates": updates,
        "wall_per_update_s": wall / max(updates, 1),
    }


def run_diagram_bench(options: DiagramBenchOptions) -> int:
    """Print the overhead ratios, the skeleton floor and (``loop_seconds`` > 0) the closed loop."""
    threads = options.threads or (os.cpu_count() or 1)
    print(machine_line())
    r = measure_overhead(options.seconds, options.repeats)
    print(
        f"diagram overhead, planning off (estimator + source + plant, no loggers), hand scene, plant dt "
        f"{1e3 / r['plant_steps_per_sim_s']:.0f} ms, {options.repeats} repeats x {options.seconds:g} sim s "
        "(median / min), ms wall per simulated s:"
    )
    print(
        f"  whole diagram                 {1e3 * r['diagram_s_per_sim_s']:8.2f} / "
        f"{1e3 * r['diagram_min_s_per_sim_s']:8.2f}"
    )
    print(
        f"  bare mj_step loop             {1e3 * r['bare_s_per_sim_s']:8.2f} / {1e3 * r['bare_min_s_per_sim_s']:8.2f}"
    )
    print(f"  mj_step inside the diagram    {1e3 * r['inside_s_per_sim_s']:8.2f}")
    print(
        f"  ratio diagram / bare loop     {r['ratio_vs_bare']:8.3f} / {r['ratio_vs_bare_min']:8.3f}   (target <= 1.10)"
    )
    print(f"  ratio diagram / its mj_step   {r['ratio_vs_inside']:8.3f}")
    floor = measure_skeleton(options.seconds, options.repeats)
    print(f"  floor: same events, no-op Python (skeleton) / bare loop {floor['ratio']:.3f} / {floor['ratio_min']:.3f}")
    if options.loop_seconds > 0:
        c = measure_closed_loop(options.loop_seconds, options.samples, threads)
        print(
            f"closed loop, simulated latency 38 ms, N = {options.samples}, {threads} planner threads, "
            f"{options.loop_seconds:g} sim s:"
        )
        print(
            f"  wall {c['wall_s']:.2f} s, real-time factor {c['real_time_factor']:.4f}, "
            f"{c['planner_updates']} planner updates, {1e3 * c['wall_per_update_s']:.0f} ms wall per update"
        )
    return 0
