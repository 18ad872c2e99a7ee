"""SamplingMpc: simulated latency releases plans exactly; real-time mode keeps publishing."""

from __future__ import annotations

import time
import types

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, LogVectorOutput

from primpc_drake.planning.action_spaces import JointSpace
from primpc_drake.planning.plan import Plan
from primpc_drake.systems.sampling_mpc import SamplingMpc, SamplingMpcConfig
from primpc_drake.systems.spline_trajectory_source import SplineTrajectorySource

NU, NSTATE = 3, 7
SPACE = JointSpace(-np.ones(NU), np.ones(NU))


class FakePlanner:
    """Plan i holds the command 0.1 * i for 0.5 s; ``delay_s`` of sleeping per update
    (sleep releases the GIL, like mujoco.rollout)."""

    def __init__(self, delay_s: float = 0.0):
        self.delay_s = delay_s
        self.calls: list[float] = []
        self.last_stats = None
        self.closed = False

    def _plan(self, time_s: float, value: float) -> Plan:
        knots = np.full((2, NU), value)
        return Plan(time_s, np.array([time_s, time_s + 0.5]), knots, "zero", SPACE)

    def reset(self, time_s, control):
        self.calls = []
        return self._plan(time_s, 0.0)

    def update(self, time_s, state):
        assert state.shape == (NSTATE,)
        self.calls.append(time_s)
        if self.delay_s:
            time.sleep(self.delay_s)
        self.last_stats = types.SimpleNamespace(best_cost=float(len(self.calls)), update_time_s=self.delay_s)
        return self._plan(time_s, 0.1 * len(self.calls))

    def close(self):
        self.closed = True


def build(planner, config, valid=1.0):
    builder = DiagramBuilder()
    state = builder.AddSystem(ConstantVectorSource(np.zeros(NSTATE)))
    flag = builder.AddSystem(ConstantVectorSource([valid]))
    mpc = builder.AddSystem(SamplingMpc(planner, SPACE, np.zeros(NU), NSTATE, config))
    source = builder.AddSystem(SplineTrajectorySource(SPACE.ctrl_low, SPACE.ctrl_high, np.zeros(NU)))
    builder.Connect(state.get_output_port(), mpc.GetInputPort("state"))
    builder.Connect(flag.get_output_port(), mpc.GetInputPort("state_valid"))
    builder.Connect(mpc.GetOutputPort("plan"), source.GetInputPort("plan"))
    logs = {
        "info": LogVectorOutput(mpc.GetOutputPort("plan_info"), builder, 0.001),
        "command": LogVectorOutput(source.GetOutputPort("joint_command"), builder, 0.003),
        "status": LogVectorOutput(source.GetOutputPort("status"), builder, 0.003),
    }
    return builder.Build(), mpc, logs


@pytest.mark.parametrize("latency", [0.038, 0.011])
def test_simulated_latency_releases_each_plan_exactly_latency_after_its_state(latency):
    planner = FakePlanner()
    config = SamplingMpcConfig(update_period_s=0.038, latency_s=latency, offset_s=0.002)
    diagram, mpc, logs = build(planner, config)
    simulator = Simulator(diagram)
    simulator.Initialize()
    simulator.AdvanceTo(0.2)
    np.testing.assert_allclose(planner.calls, 0.002 + 0.038 * np.arange(6), atol=1e-12)
    log = logs["info"].FindLog(simulator.get_context())
    t, info = log.sample_times(), log.data().T
    releases = 0.002 + 0.038 * np.arange(6) + latency
    expected_index = np.searchsorted(releases, t + 1e-9, side="right")
    np.testing.assert_array_equal(info[:, 0], expected_index)
    shown = info[:, 0] >= 1
    np.testing.assert_allclose(info[shown, 2] - info[shown, 1], latency, atol=1e-12)  # release - state time
    assert mpc.update_count == 6


def test_simulated_mode_skips_planning_while_the_estimate_is_invalid():
    planner = FakePlanner()
    diagram, mpc, logs = build(planner, SamplingMpcConfig(), valid=0.0)
    simulator = Simulator(diagram)
    simulator.Initialize()
    simulator.AdvanceTo(0.1)
    assert planner.calls == []
    assert np.all(logs["info"].FindLog(simulator.get_context()).data()[0] == 0)


def test_off_mode_holds_the_initial_command_without_a_planner():
    diagram, mpc, logs = build(None, SamplingMpcConfig(timing="off"))
    simulator = Simulator(diagram)
    simulator.Initialize()
    simulator.AdvanceTo(1.0)
    status = logs["status"].FindLog(simulator.get_context()).data()
    assert np.all(status[0] == 0.0)  # never stale: the hold plan spans the run
    with pytest.raises(ValueError, match="needs a planner"):
        SamplingMpc(None, SPACE, np.zeros(NU), NSTATE, SamplingMpcConfig())


def test_realtime_mode_keeps_publishing_while_a_plan_computes():
    planner = FakePlanner(delay_s=0.1)
    diagram, mpc, logs = build(planner, SamplingMpcConfig(timing="realtime", poll_period_s=0.003))
    simulator = Simulator(diagram)
    simulator.set_target_realtime_rate(1.0)
    simulator.Initialize()
    started = time.perf_counter()
    simulator.AdvanceTo(0.45)
    wall = time.perf_counter() - started
    mpc.wait_for_worker(2.0)
    mpc.close()
    context = simulator.get_context()
    info = logs["info"].FindLog(context).data().T
    status = logs["status"].FindLog(context).data().T
    command = logs["command"].FindLog(context)
    # The source ticked all along (one command every 3 ms) ...
    assert command.sample_times().size == 151
    # ... executing the previous plan while the worker computed: each published plan was
    # computed from a state ~100 ms (wall = simulated at rate 1) before it was released.
    # Had planning blocked the simulation, that gap would be one poll period (3 ms); the
    # loose bounds leave room for a loaded machine.
    published = np.unique(info[:, 0])
    assert published.max() >= 2
    for index in published[published >= 1]:
        row = info[info[:, 0] == index][0]
        assert 0.03 <= row[2] - row[1] <= 0.3, row  # release - state time
        before = status[:, 2] < row[1]  # rows whose plan predates this one's state
        assert before.any()
    first_release = info[info[:, 0] == 1][0][2]
    times = logs["status"].FindLog(context).sample_times()
    assert np.all(status[(times > 0.004) & (times < first_release), 1] == 0)  # still the initial plan
    np.testing.assert_allclose(command.data()[:, -1], 0.1 * published.max(), atol=1e-12)
    assert wall < 1.0  # the simulation was not stalled by planning
    assert planner.closed


def test_latency_longer_than_the_period_is_rejected_with_the_field_name():
    with pytest.raises(ValueError, match="SamplingMpcConfig.latency_s"):
        SamplingMpcConfig(update_period_s=0.02, latency_s=0.03)
    with pytest.raises(ValueError, match="SamplingMpcConfig.timing"):
        SamplingMpcConfig(timing="fast")
