"""The closed loop with the real planner (N = 16): limits, determinism, real-time mode."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator

from primpc_drake.config.simulation import ControllerConfig, PlannerSettings, PlantConfig, SimulationConfig
from primpc_drake.diagrams.simulation import build_simulation_diagram
from primpc_drake.planning.optimizers import CemConfig
from primpc_drake.systems.mujoco_plant import PERFECT_SENSING
from primpc_drake.systems.sampling_mpc import SamplingMpcConfig

pytestmark = pytest.mark.slow  # closed loops, processes, notebooks: deselect with -m 'not slow'

# Perfect sensing: the estimate is valid from its first tick (the default sensors'
# 8 ms mocap latency would leave the first one empty).
SMALL = SimulationConfig(
    plant=PlantConfig(sensors=PERFECT_SENSING),
    controller=ControllerConfig(planner=PlannerSettings(num_samples=16, optimizer=CemConfig(num_elites=3), nthread=2)),
)


def simulate(config: SimulationConfig, seconds: float, realtime: bool = False):
    sim = build_simulation_diagram(config)
    try:
        simulator = Simulator(sim.diagram)
        if realtime:
            simulator.set_target_realtime_rate(1.0)
        simulator.Initialize()
        simulator.AdvanceTo(seconds)
        context = simulator.get_context()
        logs = {
            name: (sink.FindLog(context).sample_times().copy(), sink.FindLog(context).data().T.copy())
            for name, sink in sim.loggers.items()
        }
        return sim, logs
    finally:
        sim.close()


def test_short_closed_loop_sends_finite_commands_inside_the_joint_limits_and_is_deterministic():
    sim, logs = simulate(SMALL, 0.25)
    t, command = logs["command"]
    low, high = sim.plant_model.actuator_ctrlrange.T
    assert t.size == 84  # 333 Hz
    assert np.all(np.isfinite(command))
    assert np.all(command >= low) and np.all(command <= high)
    assert np.ptp(command, axis=0).max() > 1e-3  # the planner did move the fingers
    _, info = logs["plan_info"]
    assert info[:, 0].max() >= 5  # plans published every 38 ms after the latency
    _, status = logs["source_status"]
    assert np.all(status[1:, 0] == 0.0)  # never stale
    _, estimate = logs["estimate"]
    assert np.all(estimate[1:, 0] == 1.0)
    _, state = logs["true_state"]
    assert np.linalg.norm(state[-1, 1:4] - state[0, 1:4]) < 0.01  # still held

    # Simulated latency: bit-identical for one seed, different for another.
    _, again = simulate(SMALL, 0.25)
    for name in logs:
        first, second = logs[name][1], again[name][1]
        if name == "plan_info":  # column 3 is the planner's wall time: the one thing that varies
            first, second = np.delete(first, 3, axis=1), np.delete(second, 3, axis=1)
        np.testing.assert_array_equal(first, second, err_msg=name)
    _, other = simulate(dataclasses.replace(SMALL, seed=1), 0.25)
    assert not np.array_equal(logs["command"][1], other["command"][1])


def test_real_time_mode_runs_the_real_planner_in_a_worker():
    config = dataclasses.replace(
        SMALL, controller=dataclasses.replace(SMALL.controller, mpc=SamplingMpcConfig(timing="realtime"))
    )
    sim, logs = simulate(config, 0.3, realtime=True)
    _, info = logs["plan_info"]
    _, command = logs["command"]
    low, high = sim.plant_model.actuator_ctrlrange.T
    assert info[:, 0].max() >= 1
    published = info[info[:, 0] >= 1]
    assert np.all(published[:, 2] > published[:, 1])  # released after the state it planned from
    assert np.all(np.isfinite(command)) and np.all(command >= low) and np.all(command <= high)


def test_a_cloned_context_plans_on_from_its_own_state_and_repeats_the_original():
    """The planner's state (plan, CEM mean/std, RNG, the rotation target) lives in the
    Context: a clone taken mid-run and advanced on its own gives exactly the original's
    continuation, although the original ran first and moved the shared planner on."""
    from pydrake.systems.analysis import InitializeParams

    config = dataclasses.replace(SMALL, task="rotation")
    sim = build_simulation_diagram(config)
    try:
        simulator = Simulator(sim.diagram)
        simulator.Initialize()
        simulator.AdvanceTo(0.2)
        saved = simulator.get_context().Clone()
        simulator.AdvanceTo(0.4)
        first_plant = np.array(sim.plant.GetMyContextFromRoot(simulator.get_context()).get_discrete_state(0).value())
        first_info = sim.loggers["plan_info"].FindLog(simulator.get_context()).data().T.copy()

        again = Simulator(sim.diagram, saved)
        again.Initialize(InitializeParams(suppress_initialization_events=True))  # continue, do not restart
        again.AdvanceTo(0.4)
        second_plant = np.array(sim.plant.GetMyContextFromRoot(again.get_context()).get_discrete_state(0).value())
        second_info = sim.loggers["plan_info"].FindLog(again.get_context()).data().T.copy()
    finally:
        sim.close()
    assert first_info[:, 0].max() >= 8  # several updates after the clone
    np.testing.assert_array_equal(np.delete(first_info, 3, axis=1), np.delete(second_info, 3, axis=1))
    np.testing.assert_array_equal(first_plant, second_plant)
