"""SplineTrajectorySource: 333 Hz ticks, plan switching, stale / unusable plans, clamping."""

from __future__ import annotations

import dataclasses

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder, LeafSystem
from pydrake.systems.primitives import LogVectorOutput

from primpc_drake.planning.action_spaces import JointSpace
from primpc_drake.planning.plan import Plan
from primpc_drake.systems.plan_message import PlanMessage
from primpc_drake.systems.spline_trajectory_source import SplineTrajectorySource

NU = 4
LOW, HIGH = -np.ones(NU), np.ones(NU)
SPACE = JointSpace(LOW, HIGH)
PERIOD = 0.003


def ramp(index: int, start: float, end: float, value0: float, value1: float, space=SPACE) -> PlanMessage:
    knots = np.array([np.full(NU, value0), np.full(NU, value1)])
    return PlanMessage(Plan(start, np.array([start, end]), knots, "linear", space), index, start, start)


class PlanSchedule(LeafSystem):
    """Publishes ``messages[i]`` from ``times[i]`` on (a stand-in for SamplingMpc)."""

    def __init__(self, times, messages):
        super().__init__()
        self._times, self._messages = list(times), list(messages)
        self.DeclareAbstractOutputPort("plan", lambda: AbstractValue.Make(None), self._calc)

    def _calc(self, context, output):
        t = context.get_time()
        current = None
        for start, message in zip(self._times, self._messages):
            if t >= start - 1e-12:
                current = message
        output.set_value(current)


def run(schedule, seconds, low=LOW, high=HIGH, initial=None):
    builder = DiagramBuilder()
    plans = builder.AddSystem(schedule)
    source = builder.AddSystem(SplineTrajectorySource(low, high, np.zeros(NU) if initial is None else initial))
    builder.Connect(plans.get_output_port(), source.GetInputPort("plan"))
    command = LogVectorOutput(source.GetOutputPort("joint_command"), builder, 0.001)
    status = LogVectorOutput(source.GetOutputPort("status"), builder, 0.001)
    simulator = Simulator(builder.Build())
    simulator.Initialize()
    simulator.AdvanceTo(seconds)
    context = simulator.get_context()
    c, s = command.FindLog(context), status.FindLog(context)
    return c.sample_times(), c.data().T, s.data().T


def test_emits_at_333_hz_and_switches_plans_at_the_first_tick_after_arrival():
    a = ramp(1, 0.0, 0.5, 0.0, 0.5)
    b = ramp(2, 0.0205, 0.5205, -0.2, -0.7)
    times, command, status = run(PlanSchedule([0.0, 0.0205], [a, b]), 0.06)
    # A log row at t shows the value before the updates due at t (Drake publishes first),
    # so the command set at tick k*3 ms appears from the row at k*3 ms + 1 ms.
    changed = np.nonzero(np.any(np.diff(command, axis=0) != 0, axis=1))[0] + 1
    change_times = times[changed]
    np.testing.assert_allclose(np.diff(change_times), PERIOD, atol=1e-9)  # one new command per 3 ms
    np.testing.assert_allclose((change_times - 0.001) / PERIOD, np.round((change_times - 0.001) / PERIOD), atol=1e-6)
    for t, row, stat in zip(times, command, status):
        tick = (np.ceil(t / PERIOD - 1e-9) - 1) * PERIOD  # the tick whose command this row holds
        if tick < 0:
            continue
        expected = (b if tick >= 0.0205 else a).plan.command(tick)
        np.testing.assert_allclose(row, expected, atol=1e-12)
        assert stat[1] == (2 if tick >= 0.0205 else 1)  # plan index
        assert stat[0] == 0.0  # not holding
    # The switch: tick 21 ms is the first at or after the arrival at 20.5 ms.
    assert status[times == 0.022][0, 1] == 2 and status[times == 0.021][0, 1] == 1


def test_a_stale_plan_makes_the_source_hold_its_last_command_and_flag_it():
    short = ramp(1, 0.0, 0.05, 0.0, 0.5)
    times, command, status = run(PlanSchedule([0.0], [short]), 0.09)
    last_tick = 0.048  # the last tick within the plan
    last = short.plan.command(last_tick)
    after = times > 0.052  # rows after the first tick (51 ms) past the plan's end
    np.testing.assert_allclose(command[after], np.broadcast_to(last, command[after].shape), atol=1e-12)
    assert np.all(status[after, 0] == 1.0)
    assert np.all(status[(times > 0.0011) & (times <= 0.049), 0] == 0.0)
    # A fresh plan ends the hold.
    fresh = ramp(2, 0.07, 0.5, 0.1, 0.1)
    times, command, status = run(PlanSchedule([0.0, 0.07], [short, fresh]), 0.09)
    assert np.all(status[times > 0.073, 0] == 0.0)
    np.testing.assert_allclose(command[-1], 0.1)


@dataclasses.dataclass(frozen=True, eq=False)
class _NanAfterHalf(JointSpace):
    """Decodes latents above 0.5 to NaN: a broken decoder the source must not pass on."""

    def decode(self, latent):
        out = super().decode(latent)
        return np.where(np.asarray(latent) > 0.5, np.nan, out)


def test_unusable_commands_are_never_sent_and_commands_are_clamped():
    space = _NanAfterHalf(LOW, HIGH)
    bad = ramp(1, 0.0, 0.1, 0.0, 1.0, space)  # NaN from 50 ms on
    times, command, status = run(PlanSchedule([0.0], [bad]), 0.08)
    assert np.all(np.isfinite(command))
    late = times > 0.055
    assert np.all(status[late, 0] == 1.0)
    np.testing.assert_allclose(command[late][0], bad.plan.command(0.048), atol=1e-12)
    # Narrower ranges than the plan's: the source clamps to its own.
    low, high = -0.2 * np.ones(NU), 0.3 * np.ones(NU)
    big = ramp(1, 0.0, 0.1, -1.0, 1.0)
    times, command, status = run(PlanSchedule([0.0], [big]), 0.1, low, high)
    assert command.min() >= -0.2 and command.max() <= 0.3
    assert command.min() == -0.2 and command.max() == 0.3


def test_no_plan_holds_the_initial_command():
    times, command, status = run(
        PlanSchedule([1.0], [ramp(1, 1.0, 2.0, 0.3, 0.3)]), 0.02, initial=np.array([0.1, 2.0, -3.0, 0.0])
    )
    np.testing.assert_allclose(command[-1], [0.1, 1.0, -1.0, 0.0])  # clamped initial command
    assert np.all(status[times > 0.001, 0] == 1.0)
