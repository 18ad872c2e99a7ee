"""The arm-hand task in the Drake closed loop: the 30-entry command ``[ctrl (23),
mocap_pos (3), mocap_quat (4)]`` through spline source, plant (the weld plant: mocap body
driven by the trailing 7, zero-order hold, bit-identical to bare MuJoCo; the default
joint-level plant: ``tests/test_cartesian_impedance.py``) and controller (initial command
from the registry hook), and a short closed loop with the real planner (N = 8) on the
default plant (the Franka's Cartesian impedance law tracking the trailing 7)."""

from __future__ import annotations

import dataclasses
import functools
import math

import mujoco
import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from primpc_drake.config.simulation import ControllerConfig, PlannerSettings, SimulationConfig
from primpc_drake.core.quaternions import quat_from_rotvec, quat_mul
from primpc_drake.diagrams.controller import build_controller_diagram, initial_command
from primpc_drake.diagrams.simulation import build_simulation_diagram, plant_scene_model
from primpc_drake.planning.action_spaces import JointSpace
from primpc_drake.planning.optimizers import CemConfig
from primpc_drake.planning.plan import Plan
from primpc_drake.run.metrics import arm_speed_metrics
from primpc_drake.scenes import arm_hand_task_scene
from primpc_drake.scenes.cartesian_impedance import PANDA_JOINT_VELOCITY_LIMITS_RAD_S
from primpc_drake.systems.mujoco_plant import CTRL, MujocoPlant, MujocoPlantConfig, command_layout
from primpc_drake.systems.plan_message import PlanMessage
from primpc_drake.systems.sampling_mpc import SamplingMpcConfig
from primpc_drake.systems.spline_trajectory_source import SplineTrajectorySource
from primpc_drake.tasks.arm_hand import make_arm_hand, orientation_error
from primpc_drake.tasks.registry import get_task
from primpc_drake.tasks.scenes import SceneConfig
from primpc_drake.tasks.scenes import arm_hand_scene as build_scene

pytestmark = pytest.mark.slow  # closed loops, processes, notebooks: deselect with -m 'not slow'

PERIOD = 0.003
SPEC = CTRL | int(mujoco.mjtState.mjSTATE_MOCAP_POS) | int(mujoco.mjtState.mjSTATE_MOCAP_QUAT)


@functools.cache
def plant_model() -> mujoco.MjModel:
    return build_scene(SceneConfig(), 0.002)


@functools.cache
def twin_model() -> mujoco.MjModel:
    return build_scene(SceneConfig(), 0.01)


def palm_pose(model: mujoco.MjModel, qpos: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    data = mujoco.MjData(model)
    data.qpos[:] = qpos
    mujoco.mj_kinematics(model, data)
    body = data.body("hand/palm")
    return body.xpos.copy(), body.xquat.copy()


def moved_command(model: mujoco.MjModel) -> np.ndarray:
    """Home command with the palm target 4 cm sideways, 6 cm down and turned 0.2 rad."""
    u = arm_hand_task_scene.initial_command(model, "home")
    u[model.nu : model.nu + 3] += [0.0, 0.04, -0.06]
    u[-4:] = quat_mul(quat_from_rotvec(np.array([0.0, 0.0, 0.2])), u[-4:])
    return u


def test_command_layout_and_the_default_initial_command_carry_the_mocap_pose():
    model = twin_model()
    layout = command_layout(model, SPEC)
    assert layout.size == model.nu + 7 == 30 and layout.quaternion_starts() == (26,)
    assert (layout.mocap_pos, layout.mocap_quat) == (slice(23, 26), slice(26, 30))
    assert command_layout(model).size == model.nu and not command_layout(model).has_mocap
    with pytest.raises(ValueError, match="mjSTATE_CTRL"):
        command_layout(model, int(mujoco.mjtState.mjSTATE_QPOS))
    # The controller's default for a mocap action space is the arm-hand scene's own.
    np.testing.assert_allclose(
        initial_command(model, "home", SPEC), arm_hand_task_scene.initial_command(model, "home"), rtol=0, atol=1e-15
    )
    np.testing.assert_array_equal(initial_command(model, "home"), model.key("home").ctrl)  # ctrl only: as before
    entry = get_task("arm-hand")
    assert entry.initial_command is not None
    np.testing.assert_array_equal(
        entry.initial_command(model, "home"), arm_hand_task_scene.initial_command(model, "home")
    )
    assert get_task("rotation").initial_command is None


def test_plant_drives_the_mocap_body_bit_identical_to_bare_mujoco_and_the_palm_follows():
    model = plant_model()
    u = moved_command(model)
    builder = DiagramBuilder()
    plant = builder.AddSystem(MujocoPlant(model, MujocoPlantConfig(PERIOD), "home", control_spec=SPEC))
    assert plant.GetInputPort("joint_command").size() == 30
    source = builder.AddSystem(ConstantVectorSource(u))
    builder.Connect(source.get_output_port(), plant.GetInputPort("joint_command"))
    simulator = Simulator(builder.Build())
    simulator.Initialize()
    simulator.AdvanceTo(0.6)
    context = plant.GetMyContextFromRoot(simulator.get_context())
    true_state = plant.GetOutputPort("true_state").Eval(context)
    np.testing.assert_allclose(plant.held_command(context), u, rtol=0, atol=1e-15)

    # Bare MuJoCo, applying the command as the twin's rollouts do (mj_setState of the spec).
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("home").id)
    held = plant.held_command(context)
    for _ in range(round(true_state[0] / model.opt.timestep)):
        mujoco.mj_setState(model, data, held, SPEC)
        mujoco.mj_step(model, data)
    np.testing.assert_array_equal(true_state[1 : 1 + model.nq], data.qpos)
    np.testing.assert_array_equal(true_state[1 + model.nq :], data.qvel)

    # The weld pulled the palm (and the arm's links) to the commanded pose.
    pos, quat = palm_pose(model, true_state[1 : 1 + model.nq])
    np.testing.assert_allclose(pos, u[23:26], atol=2e-3)
    assert orientation_error(u[-4:], quat, None) < math.radians(1.0)


def test_plant_keeps_the_previous_mocap_pose_for_unusable_entries_and_normalises():
    model = plant_model()
    plant = MujocoPlant(model, MujocoPlantConfig(PERIOD), "home", control_spec=SPEC)
    context = plant.CreateDefaultContext()
    home = arm_hand_task_scene.initial_command(model, "home")
    np.testing.assert_allclose(plant.held_command(context), home, rtol=0, atol=1e-15)  # before any latch
    simulator = Simulator(plant, context)
    simulator.Initialize()

    def latch(command):
        plant.GetInputPort("joint_command").FixValue(context, command)
        simulator.AdvanceTo(context.get_time() + PERIOD)
        return plant.held_command(context)

    bad = home.copy()
    bad[23] = np.nan  # one position entry: keeps its value
    bad[24] += 0.01
    bad[26:30] = 0.0  # zero quaternion: keeps the orientation
    bad[7] = 1e3  # a finger far above its range: clamped
    held = latch(bad)
    assert held[23] == home[23] and held[24] == home[24] + 0.01 and held[7] == model.actuator_ctrlrange[7, 1]
    np.testing.assert_allclose(held[26:30], home[26:30], rtol=0, atol=1e-15)
    bad[26:30] = [np.nan, 0.0, 0.0, 1.0]  # one non-finite quaternion entry: the whole orientation kept
    np.testing.assert_allclose(latch(bad)[26:30], home[26:30], rtol=0, atol=1e-15)
    scaled = home.copy()
    scaled[26:30] *= 3.0
    held = latch(scaled)
    np.testing.assert_allclose(held[26:30], home[26:30], atol=1e-15)
    np.testing.assert_allclose(context.get_discrete_state(0).get_value()[-7:], held[-7:])
    assert np.all(np.isfinite(plant.GetOutputPort("true_state").Eval(context)))


def test_source_normalises_quaternions_clamps_the_box_and_keeps_the_sign_continuous():
    # A raw 7-entry "pose" plan, [x, y, z, qw, qx, qy, qz], decoded without any clamping
    # of its own: the source alone must make it safe.
    space = JointSpace(-10 * np.ones(7), 10 * np.ones(7))
    low = np.array([-1.0, -1.0, 0.5, -1, -1, -1, -1])
    high = np.array([1.0, 1.0, 2.0, 1, 1, 1, 1])
    initial = np.array([0.0, 0.0, 1.0, 1.0, 0.0, 0.0, 0.0])

    def first_command(knot, initial=initial):
        plan = PlanMessage(Plan(0.0, np.array([0.0, 1.0]), np.tile(knot, (2, 1)), "zero", space), 1, 0.0, 0.0)
        builder = DiagramBuilder()
        source = builder.AddSystem(SplineTrajectorySource(low, high, initial, quaternion_starts=(3,)))
        context = source.CreateDefaultContext()
        source.GetInputPort("plan").FixValue(context, plan)
        simulator = Simulator(source, context)
        simulator.AdvanceTo(PERIOD / 2)  # the tick at 0
        return (
            source.GetOutputPort("joint_command").Eval(context).copy(),
            source.GetOutputPort("status").Eval(context)[0],
        )

    command, holding = first_command(np.array([5.0, -0.5, 0.0, 2.0, 0.0, 0.0, 0.0]))
    np.testing.assert_allclose(command, [1.0, -0.5, 0.5, 1.0, 0.0, 0.0, 0.0])
    assert holding == 0.0
    q = quat_from_rotvec(np.array([0.3, -0.2, 0.1]))
    command, _ = first_command(np.concatenate(([0, 0, 1], -4.0 * q)))  # -q: the same rotation, other sign
    np.testing.assert_allclose(command[3:], q, atol=1e-15)  # unit, in the initial command's hemisphere
    command, holding = first_command(np.array([0.2, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0]))  # zero quaternion
    np.testing.assert_array_equal(command, initial)  # unusable: the last (initial) command held
    assert holding == 1.0
    with pytest.raises(ValueError, match="quaternions must be nonzero"):
        SplineTrajectorySource(low, high, np.zeros(7), quaternion_starts=(3,))


def test_end_effector_commands_move_at_most_the_arm_speed_limits_while_hand_entries_jump():
    # [ctrl (2), position (3), quaternion (4)]: a plan 11 cm and 0.3 rad away from the last
    # command (the plan switches seen in arm-hand runs).
    from primpc_drake.systems.spline_trajectory_source import SplineTrajectorySourceConfig

    config = SplineTrajectorySourceConfig()  # 1.7 m/s, 2.5 rad/s (Franka Cartesian limits)
    space = JointSpace(-10 * np.ones(9), 10 * np.ones(9))
    low, high = np.array([-1, -1, -1, -1, 0, -1, -1, -1, -1.0]), np.array([1, 1, 1, 1, 2, 1, 1, 1, 1.0])
    initial = np.array([0.0, 0.0, 0.0, 0.0, 1.0, 1.0, 0.0, 0.0, 0.0])
    target_q = quat_from_rotvec(np.array([0.0, 0.0, 0.3]))
    target = np.concatenate(([0.5, -0.5, 0.11, 0.0, 1.0], target_q))
    plan = PlanMessage(Plan(0.0, np.array([0.0, 1.0]), np.tile(target, (2, 1)), "zero", space), 1, 0.0, 0.0)
    source = SplineTrajectorySource(low, high, initial, config, quaternion_starts=(5,), position_starts=(2,))
    context = source.CreateDefaultContext()
    source.GetInputPort("plan").FixValue(context, plan)
    simulator = Simulator(source, context)
    commands = []
    for k in range(60):
        simulator.AdvanceTo((k + 0.5) * PERIOD)  # just after tick k
        commands.append(source.GetOutputPort("joint_command").Eval(context).copy())
    commands = np.array(commands)
    np.testing.assert_allclose(commands[:, :2], np.tile([0.5, -0.5], (60, 1)))  # hand: at once
    steps = np.linalg.norm(np.diff(np.vstack([initial, commands])[:, 2:5], axis=0), axis=1)
    assert steps.max() <= 1.7 * PERIOD + 1e-12
    np.testing.assert_allclose(steps[:21], 1.7 * PERIOD, rtol=1e-9)  # 11 cm at 5.1 mm per tick
    np.testing.assert_allclose(commands[-1, 2:5], [0.11, 0.0, 1.0], atol=1e-12)  # then exactly there
    quats = np.vstack([initial, commands])[:, 5:]
    angles = 2 * np.arccos(np.clip(np.abs(np.sum(quats[1:] * quats[:-1], axis=1)), 0, 1))
    assert angles.max() <= 2.5 * PERIOD + 1e-9 and np.allclose(np.linalg.norm(quats, axis=1), 1.0)
    np.testing.assert_allclose(commands[-1, 5:], target_q, atol=1e-12)  # 0.3 rad in 40 ticks
    with pytest.raises(ValueError, match="position_starts"):
        SplineTrajectorySource(low, high, initial, config, position_starts=(7,))


def test_controller_uses_the_given_initial_command_and_checks_its_size():
    model = twin_model()
    task, space = make_arm_hand(model)
    config = ControllerConfig(mpc=SamplingMpcConfig(timing="off"))
    u = moved_command(model)
    parts = build_controller_diagram(config, model, task, space, keyframe="home", command0=u)
    try:
        context = parts.diagram.CreateDefaultContext()
        source_context = parts.source.GetMyContextFromRoot(context)
        np.testing.assert_allclose(parts.source.GetOutputPort("joint_command").Eval(source_context), u, atol=1e-15)
        assert parts.diagram.GetOutputPort("joint_command").size() == 30
    finally:
        parts.close()
    with pytest.raises(ValueError, match="initial command has shape"):
        build_controller_diagram(config, model, task, space, keyframe="home", command0=u[:23])


CLOSED_LOOP = SimulationConfig(
    task="arm-hand",
    duration_s=0.3,
    controller=ControllerConfig(planner=PlannerSettings(num_samples=8, optimizer=CemConfig(num_elites=3), nthread=2)),
)


def simulate(config: SimulationConfig):
    sim = build_simulation_diagram(config)
    try:
        simulator = Simulator(sim.diagram)
        simulator.Initialize()
        simulator.AdvanceTo(config.duration_s)
        context = simulator.get_context()
        logs = {
            name: (sink.FindLog(context).sample_times().copy(), sink.FindLog(context).data().T.copy())
            for name, sink in sim.loggers.items()
        }
        held = sim.plant.held_command(sim.plant.GetMyContextFromRoot(context))
        last = (
            sim.controller.source.GetOutputPort("joint_command")
            .Eval(sim.controller.source.GetMyContextFromRoot(context))
            .copy()
        )
        return sim, logs, held, last
    finally:
        sim.close()


@pytest.fixture(scope="module")
def closed_loop():
    return simulate(CLOSED_LOOP)


def test_short_arm_hand_closed_loop_sends_safe_commands_and_the_plant_follows(closed_loop):
    sim, logs, held, last = closed_loop
    model = sim.plant_model
    nu = model.nu
    t, command = logs["command"]
    assert command.shape == (t.size, 30) and t.size == 101
    assert sim.log_columns()["command"][nu:] == [f"ee_target.{a}" for a in ("x", "y", "z", "qw", "qx", "qy", "qz")]
    assert np.all(np.isfinite(command))
    low, high = model.actuator_ctrlrange.T
    assert np.all(command[:, :nu] >= low) and np.all(command[:, :nu] <= high)
    space = sim.action_space
    assert np.all(command[:, nu : nu + 3] >= space.pos_low_m) and np.all(command[:, nu : nu + 3] <= space.pos_high_m)
    np.testing.assert_allclose(np.linalg.norm(command[:, -4:], axis=1), 1.0, atol=1e-12)
    # No sign flips (q and -q are one rotation; decode's w >= 0 differs from home's w < 0):
    # consecutive quaternions within 20 deg (plans switch without blending).
    dots = np.sum(command[1:, -4:] * command[:-1, -4:], axis=1)
    assert dots.min() > math.cos(math.radians(20.0) / 2)
    # The first plan held the home command (registry hook), the arm entries never move.
    u0 = arm_hand_task_scene.initial_command(model, "home")
    np.testing.assert_allclose(command[0], u0, atol=1e-12)
    np.testing.assert_array_equal(command[:, :7], np.tile(u0[:7], (t.size, 1)))
    assert np.ptp(command[:, nu : nu + 3], axis=0).max() > 1e-3  # the planner did move the palm target
    _, info = logs["plan_info"]
    assert info[:, 0].max() >= 5
    _, status = logs["source_status"]
    assert np.all(status[1:, 0] == 0.0)
    estimate_t, estimate = logs["estimate"]
    assert np.all(estimate[estimate_t >= 0.02, 0] == 1.0)  # once encoders and the first mocap frame arrived

    # The plant holds what was on its input at its last latch, 0.297 s (the updates due at
    # 0.3 s run on the next step): the command row logged at 0.297 s, mocap pose included;
    # the source's current output (logged at 0.3 s) is the next one.
    assert t[-2] == pytest.approx(0.297) and t[-1] == pytest.approx(0.3)
    np.testing.assert_array_equal(held, command[-2])
    np.testing.assert_array_equal(last, command[-1])
    _, state = logs["true_state"]
    nq = model.nq
    errors, angles = [], []
    times = logs["true_state"][0]
    for row, time_s in zip(state, times):
        if time_s < 0.05:
            continue
        target = command[min(np.searchsorted(t, time_s), t.size - 1)]
        pos, quat = palm_pose(model, row[1 : 1 + nq])
        errors.append(np.linalg.norm(pos - target[nu : nu + 3]))
        angles.append(orientation_error(target[-4:], quat, None))
    # The target moves at up to the source's 1.7 m/s at plan switches (N = 8), the plant's
    # impedance law lets its desired pose follow at 0.5 m/s, 10 m/s^2 (the twin's weld
    # does not lag like that: docs/log/2026-12-22-arm-hand-defaults.md); the tight checks are the law's own tests
    # (tests/test_cartesian_impedance.py). Here: bounded, and the palm goes where it is sent.
    # The default fingertip term pulls the hand towards the prism from the first plan, so
    # the target runs further ahead of the palm: median 7.3 cm here, 5.1 cm with w_tips 0.
    assert max(errors) < 0.12 and np.median(errors) < 0.09
    assert max(angles) < math.radians(15.0)
    home_pos = u0[nu : nu + 3]
    final_pos, _ = palm_pose(model, state[-1, 1 : 1 + nq])
    sent = command[-40:, nu : nu + 3].mean(axis=0) - home_pos  # the target over the last 0.12 s
    assert np.linalg.norm(sent) > 0.03 and (final_pos - home_pos) @ sent > 0.5 * (sent @ sent)
    # The twin's estimate puts the palm where the plant's is (arm joints from the encoders).
    est_pos, _ = palm_pose(sim.twin_model, estimate[-1, 1 : 1 + sim.twin_model.nq])
    plant_pos, _ = palm_pose(model, state[-1, 1 : 1 + nq])
    assert np.linalg.norm(est_pos - plant_pos) < 0.01
    assert np.linalg.norm(state[-1, 1:4] - state[0, 1:4]) < 0.02  # the prism was not knocked away


def test_arm_hand_closed_loop_is_deterministic(closed_loop):
    _, logs, _, _ = closed_loop
    _, again, _, _ = simulate(CLOSED_LOOP)
    for name in logs:
        first, second = logs[name][1], again[name][1]
        if name == "plan_info":  # column 3 is the planner's wall time
            first, second = np.delete(first, 3, axis=1), np.delete(second, 3, axis=1)
        np.testing.assert_array_equal(first, second, err_msg=name)


def test_the_arm_block_reports_the_first_joint_past_the_frankas_speed_limit(closed_loop):
    sim, logs, _, _ = closed_loop
    model = sim.plant_model
    t, state = logs["true_state"]
    arm = arm_speed_metrics(model, t, state, sim.arm)
    assert 0.0 < arm["max_joint_speed_fraction_of_limit"] < 1.0 and arm["speed_limit_exceeded_s"] is None
    fast = state.copy()
    wrist = 1 + model.nq + model.joint("arm/joint6").dofadr[0]
    fast[10:13, wrist] = -1.5 * PANDA_JOINT_VELOCITY_LIMITS_RAD_S[5]  # 1.5x the wrist's 2.61 rad/s
    over = arm_speed_metrics(model, t, fast, sim.arm)
    assert over["speed_limit_exceeded_s"] == t[10] and over["speed_limit_joint"] == "arm/joint6"
    assert over["samples_over_speed_limit"] == 3 and over["max_joint_speed_fraction_of_limit"] == pytest.approx(1.5)
    welded = dataclasses.replace(CLOSED_LOOP, plant=dataclasses.replace(CLOSED_LOOP.plant, arm="mocap_weld"))
    assert plant_scene_model(get_task("arm-hand"), welded)[1] is None  # no law, no Franka limits, no arm block
