"""The simulated Franka's Cartesian impedance law: it holds, it tracks, and what it sends
never exceeds the Franka's limits (torque, torque rate, joint speed, desired-pose speed)."""

import dataclasses

import mujoco
import numpy as np
import pytest

from primpc_drake.scenes.arm_hand_scene import ArmHandSceneConfig
from primpc_drake.scenes.arm_hand_task_scene import ArmHandTaskSceneConfig, build_arm_hand_task_scene, panda_impedance
from primpc_drake.scenes.cartesian_impedance import (
    PANDA_CARTESIAN_ANGULAR_SPEED_LIMIT_RAD_S,
    PANDA_CARTESIAN_SPEED_LIMIT_M_S,
    PANDA_JOINT_VELOCITY_LIMITS_RAD_S,
    PANDA_TORQUE_LIMITS_NM,
    PANDA_TORQUE_RATE_LIMIT_NM_S,
    CartesianImpedanceConfig,
)
from primpc_drake.systems.spline_trajectory_source import SplineTrajectorySourceConfig

TAU_MAX = np.array(PANDA_TORQUE_LIMITS_NM)
QD_MAX = np.array(PANDA_JOINT_VELOCITY_LIMITS_RAD_S)


@pytest.fixture(scope="module")
def plant_model() -> mujoco.MjModel:
    return build_arm_hand_task_scene(ArmHandTaskSceneConfig(ArmHandSceneConfig(timestep_s=0.001), joint_level_arm=True))


def run(model, config, target_of_step, steps):
    """Step the home keyframe under the law; per step: palm pos, palm quat, desired pos,
    desired quat, torques, arm joint speeds."""
    law = panda_impedance(model, config)
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("home").id)
    mujoco.mj_forward(model, data)
    state = law.initial_state(data)
    start = law.ee_pose(data)
    log = {k: [] for k in ("pos", "quat", "des_pos", "des_quat", "tau", "qd")}
    for k in range(steps):
        mujoco.mj_step1(model, data)
        pos, quat = target_of_step(k, *start)
        tau = law.torques(data, pos, quat, state)
        data.ctrl[law.actuators] = tau
        mujoco.mj_step2(model, data)
        for key, value in zip(log, (*law.ee_pose(data), state[0:3], state[3:7], tau, data.qvel[law.dofs]), strict=True):
            log[key].append(np.array(value, copy=True))
    return start, {k: np.array(v) for k, v in log.items()}


def angle_between(q1: np.ndarray, q2: np.ndarray) -> np.ndarray:
    dot = np.abs(np.sum(q1 * q2, axis=-1))
    return 2 * np.arccos(np.clip(dot, 0.0, 1.0))


def test_the_joint_level_scene_has_torque_motors_at_the_franka_limits_and_no_weld(plant_model):
    for i in range(7):
        actuator = plant_model.actuator(f"arm/actuator{i + 1}")
        assert actuator.gainprm[0] == 1.0 and np.all(actuator.biasprm[:3] == 0.0)
        assert list(actuator.ctrlrange) == [-TAU_MAX[i], TAU_MAX[i]]
        assert list(actuator.forcerange) == [-TAU_MAX[i], TAU_MAX[i]]
    assert plant_model.eq("ee_weld").active0 == 0
    assert plant_model.opt.timestep == 0.001


def test_it_holds_the_home_pose_against_gravity(plant_model):
    (p0, q0), log = run(plant_model, CartesianImpedanceConfig(), lambda k, p, q: (p, q), 500)
    assert np.linalg.norm(log["pos"] - p0, axis=1).max() < 1e-4  # 0.1 mm over 0.5 s
    assert angle_between(log["quat"], q0).max() < 1e-3
    assert abs(log["tau"][-1, 1]) > 10  # the shoulder carries arm and hand (gravity, Nm)


def test_a_10_cm_step_is_tracked_within_the_franka_limits(plant_model):
    def target(k, p, q):
        return (p + np.array([0.0, 0.05, -0.10]), q) if k >= 100 else (p, q)

    config = CartesianImpedanceConfig()
    (p0, _), log = run(plant_model, config, target, 1500)
    goal = p0 + np.array([0.0, 0.05, -0.10])
    assert np.linalg.norm(log["pos"][-1] - goal) < 0.002
    # What is sent: within the torque limits, changing at most 1000 Nm/s (1 Nm per 1 ms step).
    assert np.all(np.abs(log["tau"]) <= TAU_MAX + 1e-12)
    assert np.abs(np.diff(log["tau"], axis=0)).max() <= PANDA_TORQUE_RATE_LIMIT_NM_S * 0.001 + 1e-12
    assert np.all(np.abs(log["qd"]) < QD_MAX)
    # The desired pose moves at most max_speed_m_s (<= the Franka's 1.7 m/s).
    desired_speed = np.linalg.norm(np.diff(log["des_pos"], axis=0), axis=1) / 0.001
    assert desired_speed.max() <= config.max_speed_m_s + 1e-9 <= PANDA_CARTESIAN_SPEED_LIMIT_M_S + 1e-9
    assert desired_speed.max() > 0.99 * config.max_speed_m_s  # the limit is what binds
    desired_acceleration = np.linalg.norm(np.diff(log["des_pos"], 2, axis=0), axis=1) / 0.001**2
    assert desired_acceleration.max() <= config.max_acceleration_m_s2 * (1 + 1e-6)


def test_a_rotation_step_is_rate_limited_and_tracked(plant_model):
    turn = np.array([np.cos(0.25), 0.0, 0.0, np.sin(0.25)])  # 0.5 rad about world z

    def target(k, p, q):
        out = np.zeros(4)
        mujoco.mju_mulQuat(out, turn, q)
        return p, out

    config = CartesianImpedanceConfig()
    (_, q0), log = run(plant_model, config, target, 1500)
    goal = np.zeros(4)
    mujoco.mju_mulQuat(goal, turn, q0)
    assert angle_between(log["quat"][-1], goal) < np.radians(1.0)
    rate = angle_between(log["des_quat"][1:], log["des_quat"][:-1]) / 0.001
    assert rate.max() <= config.max_angular_speed_rad_s + 1e-6 <= PANDA_CARTESIAN_ANGULAR_SPEED_LIMIT_RAD_S + 1e-6
    assert np.all(np.abs(log["tau"]) <= TAU_MAX + 1e-12)
    assert np.abs(np.diff(log["tau"], axis=0)).max() <= 1.0 + 1e-12


def test_an_unreachable_target_saturates_torques_and_joint_speeds_stay_below_the_limits(plant_model):
    config = CartesianImpedanceConfig(translational_stiffness_n_m=3000.0)
    _, log = run(plant_model, config, lambda k, p, q: (p + np.array([-1.5, 1.5, -1.0]), q), 2000)
    assert np.all(np.abs(log["tau"]) <= TAU_MAX + 1e-12)
    assert np.abs(np.diff(log["tau"], axis=0)).max() <= 1.0 + 1e-12
    assert np.abs(log["qd"]).max(axis=0).max() > 0.5  # it did move fast
    assert np.all(np.abs(log["qd"]) < QD_MAX)


def test_the_command_source_rate_limit_is_within_the_franka_cartesian_limits():
    source = SplineTrajectorySourceConfig()
    assert source.ee_max_speed_m_s <= PANDA_CARTESIAN_SPEED_LIMIT_M_S
    assert source.ee_max_angular_speed_rad_s <= PANDA_CARTESIAN_ANGULAR_SPEED_LIMIT_RAD_S


@pytest.mark.parametrize(
    ("field", "value", "message"),
    [
        ("torque_limits_nm", [88.0, 87, 87, 87, 12, 12, 12], "CartesianImpedanceConfig.torque_limits_nm"),
        ("joint_velocity_limits_rad_s", [2.2] * 7, "CartesianImpedanceConfig.joint_velocity_limits_rad_s"),
        ("torque_rate_limit_nm_s", 1500.0, "CartesianImpedanceConfig.torque_rate_limit_nm_s"),
        ("max_speed_m_s", 2.0, "CartesianImpedanceConfig.max_speed_m_s"),
        ("max_angular_speed_rad_s", 3.0, "CartesianImpedanceConfig.max_angular_speed_rad_s"),
        ("max_acceleration_m_s2", 14.0, "CartesianImpedanceConfig.max_acceleration_m_s2"),
        ("translational_stiffness_n_m", -1.0, "CartesianImpedanceConfig.translational_stiffness_n_m"),
        ("nullspace_posture_rad", [0.0] * 6, "CartesianImpedanceConfig.nullspace_posture_rad"),
        ("velocity_guard_fraction", 1.0, "CartesianImpedanceConfig.velocity_guard_fraction"),
    ],
)
def test_config_refuses_values_beyond_the_franka_limits(field, value, message):
    with pytest.raises(ValueError, match=message):
        dataclasses.replace(CartesianImpedanceConfig(), **{field: value})


def test_the_plant_runs_the_law_every_1_ms_step_bit_identical_to_bare_mujoco(plant_model):
    from pydrake.systems.analysis import Simulator
    from pydrake.systems.framework import DiagramBuilder
    from pydrake.systems.primitives import ConstantVectorSource

    from primpc_drake.scenes.arm_hand_task_scene import initial_command
    from primpc_drake.systems.mujoco_plant import CTRL, MOCAP_POS, MOCAP_QUAT, MujocoPlant, MujocoPlantConfig

    spec = CTRL | MOCAP_POS | MOCAP_QUAT
    command = initial_command(plant_model, "home")
    command[plant_model.nu : plant_model.nu + 3] += [0.0, 0.04, -0.06]  # palm target 4 cm sideways, 6 cm down
    law = panda_impedance(plant_model, CartesianImpedanceConfig())
    builder = DiagramBuilder()
    plant = builder.AddSystem(MujocoPlant(plant_model, MujocoPlantConfig(0.003), "home", control_spec=spec, arm=law))
    source = builder.AddSystem(ConstantVectorSource(command))
    builder.Connect(source.get_output_port(), plant.GetInputPort("joint_command"))
    simulator = Simulator(builder.Build())
    simulator.Initialize()
    simulator.AdvanceTo(0.6)
    context = plant.GetMyContextFromRoot(simulator.get_context())
    true_state = plant.GetOutputPort("true_state").Eval(context)
    arm_state = plant.arm_state(context)
    assert arm_state.shape == (20,)
    assert np.all(np.abs(arm_state[7:14]) <= TAU_MAX)  # the last torques sent

    # Bare MuJoCo: mj_step1, the law, mj_step2 at every 1 ms step.
    data = mujoco.MjData(plant_model)
    mujoco.mj_resetDataKeyframe(plant_model, data, plant_model.key("home").id)
    mujoco.mj_forward(plant_model, data)
    state = law.initial_state(data)
    held = plant.held_command(context)
    for _ in range(round(true_state[0] / plant_model.opt.timestep)):
        mujoco.mj_setState(plant_model, data, held, spec)
        mujoco.mj_step1(plant_model, data)
        data.ctrl[law.actuators] = law.torques(data, held[23:26], held[26:30], state)
        mujoco.mj_step2(plant_model, data)
    np.testing.assert_array_equal(true_state[1 : 1 + plant_model.nq], data.qpos)
    np.testing.assert_array_equal(arm_state, state)
    mujoco.mj_kinematics(plant_model, data)
    # The palm went where the pose command sent it (the arm entries of the command are ignored).
    assert np.linalg.norm(data.body("hand/palm").xpos - command[23:26]) < 0.003

    # set_state re-seeds the law: it holds the new posture instead of pulling back.
    plant.set_state(context, data.qpos.copy())
    np.testing.assert_allclose(plant.arm_state(context)[:3], data.body("hand/palm").xpos, atol=1e-12)


def test_a_plant_with_an_arm_refuses_a_model_not_stepping_at_the_law_period():
    from primpc_drake.systems.mujoco_plant import CTRL, MOCAP_POS, MOCAP_QUAT, MujocoPlant

    model = build_arm_hand_task_scene(
        ArmHandTaskSceneConfig(ArmHandSceneConfig(timestep_s=0.002), joint_level_arm=True)
    )
    law = panda_impedance(model, CartesianImpedanceConfig())
    with pytest.raises(ValueError, match="build the plant model at the law's period"):
        MujocoPlant(model, control_spec=CTRL | MOCAP_POS | MOCAP_QUAT, arm=law)


@pytest.mark.parametrize("feedforward", [True, False])
def test_a_target_moving_at_0_3_m_s_lags_by_d_v_over_k_unless_fed_forward(plant_model, feedforward):
    velocity = np.array([0.0, 0.3, 0.0])
    config = CartesianImpedanceConfig(velocity_feedforward=feedforward)
    (p0, _), log = run(plant_model, config, lambda k, p, q: (p + velocity * k * 0.001, q), 400)
    lag = np.linalg.norm(log["pos"][200:] - (p0 + velocity * np.arange(201, 401)[:, None] * 0.001), axis=1)
    # The desired pose trails by v^2 / (2 a) (it could still stop at the target): 4.5 mm.
    trail_m = 0.3**2 / (2 * config.max_acceleration_m_s2)
    if feedforward:
        assert lag.max() < trail_m + 0.002
    else:  # plus D v / K = 2 sqrt(2000) / 2000 s * 0.3 m/s = 13 mm
        assert lag.min() > trail_m + 0.010


def test_follow_targets_is_the_plants_desired_pose_update_for_many_trajectories_at_once():
    from primpc_drake.core.quaternions import quat_from_rotvec
    from primpc_drake.scenes.cartesian_impedance import STATE_SIZE, advance_desired, follow_targets

    rng = np.random.default_rng(3)
    config = CartesianImpedanceConfig()
    pos = 0.5 + np.cumsum(0.03 * rng.standard_normal((4, 20, 3)), axis=1)
    quat = quat_from_rotvec(np.cumsum(0.1 * rng.standard_normal((4, 20, 3)), axis=1))
    start_pos, start_quat = np.array([0.5, 0.0, 0.5]), np.array([1.0, 0.0, 0.0, 0.0])
    got_pos, got_quat = follow_targets(pos, quat, start_pos, start_quat, 0.005, config)
    for n in range(4):
        state = np.zeros(STATE_SIZE)
        state[0:3], state[3:7] = start_pos, start_quat
        for t in range(20):
            for _ in range(5):
                advance_desired(state, pos[n, t], quat[n, t], config)
            np.testing.assert_allclose(got_pos[n, t], state[0:3], atol=1e-12)
            np.testing.assert_allclose(got_quat[n, t], state[3:7], atol=1e-12)
    with pytest.raises(ValueError, match="whole number of periods"):
        follow_targets(pos, quat, start_pos, start_quat, 0.0025, config)  # the law's 1 ms period
