"""MujocoPlant: zero-order hold equals bare MuJoCo stepping; sensor rates, latency, dropouts."""

from __future__ import annotations

import functools
import math

import mujoco
import numpy as np
import pytest
from pydrake.common.value import AbstractValue
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantValueSource, ConstantVectorSource, LogVectorOutput

from primpc_drake.planning.action_spaces import JointSpace
from primpc_drake.planning.plan import Plan
from primpc_drake.systems.mujoco_plant import PERFECT_SENSING, MujocoPlant, MujocoPlantConfig, PlantSensorsConfig
from primpc_drake.systems.plan_message import PlanMessage
from primpc_drake.systems.spline_trajectory_source import SplineTrajectorySource
from primpc_drake.tasks.scenes import SceneConfig, hand_scene

PERIOD = 0.003


@functools.cache
def plant_model() -> mujoco.MjModel:
    return hand_scene(SceneConfig(), 0.002)


def ramp_message(model: mujoco.MjModel) -> PlanMessage:
    """A plan moving every joint linearly from the hold targets by 0.3 rad over 0.2 s."""
    low, high = model.actuator_ctrlrange.T
    hold = model.key("grasp").ctrl
    space = JointSpace(low, high)
    knots = np.stack([hold, np.clip(hold + 0.3, low, high)])
    return PlanMessage(Plan(0.0, np.array([0.0, 0.2]), knots, "linear", space), 1, 0.0, 0.0)


def build(model, sensors=PERFECT_SENSING, seed=0, log_period=0.001, plan=None):
    builder = DiagramBuilder()
    plant = builder.AddSystem(MujocoPlant(model, MujocoPlantConfig(PERIOD, sensors=sensors, seed=seed), "grasp"))
    low, high = model.actuator_ctrlrange.T
    if plan is None:
        command = builder.AddSystem(ConstantVectorSource(model.key("grasp").ctrl.copy()))
        builder.Connect(command.get_output_port(), plant.GetInputPort("joint_command"))
        source = None
    else:
        value = builder.AddSystem(ConstantValueSource(AbstractValue.Make(plan)))
        source = builder.AddSystem(SplineTrajectorySource(low, high, model.key("grasp").ctrl))
        builder.Connect(value.get_output_port(), source.GetInputPort("plan"))
        builder.Connect(source.GetOutputPort("joint_command"), plant.GetInputPort("joint_command"))
    logs = {
        name: LogVectorOutput(plant.GetOutputPort(name), builder, log_period)
        for name in ("joint_positions", "object_pose", "true_state")
    }
    if source is not None:
        logs["command"] = LogVectorOutput(source.GetOutputPort("joint_command"), builder, PERIOD)
    diagram = builder.Build()
    return diagram, plant, logs


def test_zero_order_hold_matches_bare_mujoco_bit_for_bit():
    model = plant_model()
    message = ramp_message(model)
    diagram, plant, logs = build(model, plan=message)
    simulator = Simulator(diagram)
    simulator.Initialize()
    simulator.AdvanceTo(0.3)

    # Bare MuJoCo: step k (start time k*dt) holds the command sent at the 3 ms tick it
    # lies in (the commands as logged: the chaotic grasp turns one ulp into millimetres).
    # Drake publishes before the updates due at the same time, so the row logged at
    # tick j+1 holds the command tick j sent.
    sent = logs["command"].FindLog(simulator.get_context())
    ticks = np.round(sent.sample_times() / PERIOD).astype(int)
    commands = dict(zip(ticks - 1, sent.data().T))
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("grasp").id)
    true_state = plant.GetOutputPort("true_state").Eval(plant.GetMyContextFromRoot(simulator.get_context()))
    steps = round(true_state[0] / model.opt.timestep)
    for k in range(steps):
        data.ctrl[:] = commands[math.floor(k * model.opt.timestep / PERIOD + 1e-9)]
        mujoco.mj_step(model, data)
    assert steps == 149  # Drake at 0.300 s; MuJoCo caught up to the steps started before 0.300 - 3 ms
    np.testing.assert_array_equal(true_state[1 : 1 + model.nq], data.qpos)
    np.testing.assert_array_equal(true_state[1 + model.nq :], data.qvel)
    assert np.ptp(true_state[8:24]) > 0  # the fingers did move


def test_encoders_at_333_hz_and_mocap_at_100_hz_sample_the_state_at_their_ticks():
    model = plant_model()
    dt = model.opt.timestep
    diagram, plant, logs = build(model, plan=ramp_message(model))
    simulator = Simulator(diagram)
    simulator.Initialize()
    simulator.AdvanceTo(0.1)
    context = simulator.get_context()
    state = logs["true_state"].FindLog(context)
    by_time = {round(t, 6): q for t, q in zip(state.data()[0], state.data()[1 : 1 + model.nq].T)}
    times = logs["joint_positions"].FindLog(context).sample_times()
    for name, period, columns, atol in (
        ("joint_positions", PERIOD, slice(7, 23), 1e-12),
        ("object_pose", 0.01, slice(0, 7), 1e-12),
    ):
        data = logs[name].FindLog(context).data()
        capture = data[0]
        assert np.all(np.isnan(capture[times == 0.0]))
        shown = times > 0
        # One sample per tick, each stamped with the time of the plant step it holds, at
        # most one command period before its tick, and readable from its tick on.
        assert np.all(capture[shown] <= times[shown] + 1e-12)
        assert np.all(times[shown] - capture[shown] < period + PERIOD)
        np.testing.assert_allclose(capture[shown] / dt, np.round(capture[shown] / dt), atol=1e-9)
        # (A tick falling exactly at the log's end may or may not be readable yet.)
        assert np.unique(capture[shown]).size in (int(0.1 / period + 1e-9), int(0.1 / period + 1e-9) + 1)
        for column in np.nonzero(shown)[0]:
            key = round(capture[column], 6)
            if key in by_time:
                np.testing.assert_allclose(data[1:, column], by_time[key][columns], atol=atol)
    # Encoders, whose period is the command period, see exactly the step at or before the tick.
    capture = logs["joint_positions"].FindLog(context).data()[0]
    tick = (np.ceil(times / PERIOD - 1e-9) - 1) * PERIOD
    np.testing.assert_allclose(capture[times > 0], np.floor(tick[times > 0] / dt + 1e-9) * dt, atol=1e-12)


def test_latency_delays_visibility_and_dropouts_are_seeded():
    model = plant_model()
    sensors = PlantSensorsConfig(
        encoder_latency_s=0.006, mocap_latency_s=0.02, mocap_dropout_probability=0.4, encoder_noise_rad=0.01
    )
    runs = []
    for seed in (3, 3, 4):
        diagram, plant, logs = build(model, sensors, seed=seed)
        simulator = Simulator(diagram)
        simulator.Initialize()
        simulator.AdvanceTo(0.3)
        runs.append(
            {k: v.FindLog(simulator.get_context()).data().copy() for k, v in logs.items()}
            | {"t": logs["joint_positions"].FindLog(simulator.get_context()).sample_times().copy()}
        )
    first, same, other = runs
    times = first["t"]
    enc_capture = first["joint_positions"][0]
    # The sample visible at t is the one of the newest encoder tick <= t - latency (its
    # capture time is the plant step at or before that tick).
    tick = np.floor((times - 0.006) / PERIOD + 1e-9) * PERIOD
    shown = times >= 0.006
    dt = model.opt.timestep
    np.testing.assert_allclose(enc_capture[shown], np.floor(tick[shown] / dt + 1e-9) * dt, atol=1e-12)
    assert np.all(np.isnan(enc_capture[times < 0.006 - 1e-9]))
    # Mocap: capture times lag by >= 20 ms, and dropped frames leave gaps.
    moc_capture = first["object_pose"][0]
    ok = np.isfinite(moc_capture)
    assert np.all(times[ok] - moc_capture[ok] >= 0.02 - 1e-9)
    frames = np.unique(moc_capture[ok])
    assert 10 < frames.size < 28  # 28 frames without dropouts by 0.3 s - 20 ms
    assert np.max(np.diff(frames)) > 0.01 + 1e-9
    # Same seed -> identical samples (noise and dropouts); another seed differs.
    for name in ("joint_positions", "object_pose"):
        np.testing.assert_array_equal(first[name], same[name])
    assert not np.array_equal(np.nan_to_num(first["object_pose"]), np.nan_to_num(other["object_pose"]))
    # Encoder noise: samples differ from the true joint positions by about 0.01 rad.
    noise = first["joint_positions"][1:, -1] - first["true_state"][8:24, -1]
    assert 0.002 < np.std(noise) < 0.03


def test_non_finite_commands_keep_the_previous_command_and_ranges_are_enforced():
    model = plant_model()
    builder = DiagramBuilder()
    plant = builder.AddSystem(MujocoPlant(model, MujocoPlantConfig(PERIOD, sensors=PERFECT_SENSING), "grasp"))
    bad = model.key("grasp").ctrl.copy()
    bad[0] = np.nan
    bad[1] = 1e3  # far above the range
    command = builder.AddSystem(ConstantVectorSource(bad))
    builder.Connect(command.get_output_port(), plant.GetInputPort("joint_command"))
    diagram = builder.Build()
    simulator = Simulator(diagram)
    simulator.Initialize()
    simulator.AdvanceTo(0.03)
    context = plant.GetMyContextFromRoot(simulator.get_context())
    held = context.get_discrete_state(0).get_value()[-model.nu :]
    assert held[0] == model.key("grasp").ctrl[0]
    assert held[1] == model.actuator_ctrlrange[1, 1]
    assert np.all(np.isfinite(plant.GetOutputPort("true_state").Eval(context)))


def test_config_checks_name_the_field():
    with pytest.raises(ValueError, match="PlantSensorsConfig.mocap_period_s"):
        PlantSensorsConfig(mocap_period_s=0.0)
    with pytest.raises(ValueError, match="PlantSensorsConfig.mocap_dropout_probability"):
        PlantSensorsConfig(mocap_dropout_probability=1.5)
    with pytest.raises(ValueError, match="command_period_s"):
        MujocoPlant(plant_model(), MujocoPlantConfig(command_period_s=0.001))
