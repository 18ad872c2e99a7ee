"""StateEstimator: velocities against known motions and MuJoCo's, validity under dropouts."""

from __future__ import annotations

import copy
import functools

import mujoco
import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder, LeafSystem
from pydrake.systems.primitives import LogVectorOutput

from primpc_drake.core.quaternions import quat_from_rotvec, quat_mul
from primpc_drake.systems.mujoco_plant import PERFECT_SENSING, MujocoPlant, MujocoPlantConfig
from primpc_drake.systems.state_estimator import StateEstimator, StateEstimatorConfig
from primpc_drake.tasks.scenes import SceneConfig, hand_scene

NU = 16


@functools.cache
def twin_model() -> mujoco.MjModel:
    return hand_scene(SceneConfig(), 0.01)


class KnownMotion(LeafSystem):
    """Sensor samples of an exactly known motion: joints q0 + v t, object p0 + v t and
    q0 * exp(w t) (w in the body frame); mocap frames stop between ``gap``."""

    def __init__(self, model, v_joint, v_lin, w_body, gap=(np.inf, np.inf), enc_period=0.003, moc_period=0.01):
        super().__init__()
        key = model.key("grasp")
        self.q0 = key.qpos[7:23].copy()
        self.p0, self.quat0 = key.qpos[0:3].copy(), key.qpos[3:7].copy()
        self.v_joint, self.v_lin, self.w_body = v_joint, v_lin, w_body
        self.gap, self.enc_period, self.moc_period = gap, enc_period, moc_period
        self.DeclareVectorOutputPort("joint_positions", 1 + NU, self._enc)
        self.DeclareVectorOutputPort("object_pose", 8, self._moc)

    def _enc(self, context, output):
        t = np.floor(context.get_time() / self.enc_period + 1e-9) * self.enc_period
        output.SetFromVector(np.concatenate(([t], self.q0 + self.v_joint * t)))

    def _moc(self, context, output):
        t = np.floor(context.get_time() / self.moc_period + 1e-9) * self.moc_period
        if self.gap[0] <= t < self.gap[1]:
            t = np.floor(self.gap[0] / self.moc_period - 1e-9) * self.moc_period  # last frame before the gap
        quat = quat_mul(self.quat0, quat_from_rotvec(self.w_body * t))
        output.SetFromVector(np.concatenate(([t], self.p0 + self.v_lin * t, quat)))


def run_estimator(sensors, config, seconds):
    model = twin_model()
    builder = DiagramBuilder()
    sensors = builder.AddSystem(sensors)
    estimator = builder.AddSystem(StateEstimator(model, config, "grasp"))
    builder.Connect(sensors.GetOutputPort("joint_positions"), estimator.GetInputPort("joint_positions"))
    builder.Connect(sensors.GetOutputPort("object_pose"), estimator.GetInputPort("object_pose"))
    log = LogVectorOutput(estimator.GetOutputPort("estimate"), builder, config.period_s)
    valid_log = LogVectorOutput(estimator.GetOutputPort("state_valid"), builder, 0.001)
    diagram = builder.Build()
    simulator = Simulator(diagram)
    simulator.Initialize()
    simulator.AdvanceTo(seconds)
    context = simulator.get_context()
    state = estimator.GetOutputPort("state").Eval(estimator.GetMyContextFromRoot(context))
    return log.FindLog(context), valid_log.FindLog(context), state, estimator


@pytest.mark.parametrize("tau", [0.0, 0.005])
def test_velocities_of_a_known_motion_are_exact(tau):
    model = twin_model()
    rng = np.random.default_rng(0)
    v_joint, v_lin = rng.uniform(-1, 1, NU), np.array([0.05, -0.02, 0.01])
    w_body = np.array([0.7, -0.4, 3.0])  # rad/s in the body frame
    sensors = KnownMotion(model, v_joint, v_lin, w_body)
    log, _, state, estimator = run_estimator(sensors, StateEstimatorConfig(velocity_filter_tau_s=tau), 0.3)
    est = log.data()[:, -1]
    nq = model.nq
    qvel = est[1 + nq :]
    np.testing.assert_allclose(qvel[0:3], v_lin, atol=1e-9)
    np.testing.assert_allclose(qvel[3:6], w_body, atol=1e-7)  # constant body rate: exact
    np.testing.assert_allclose(qvel[6:22], v_joint, atol=1e-9)
    assert est[0] == 1.0
    # The full-physics output carries the same qpos/qvel and the update time.
    from primpc_drake.planning.rollout import state_slices

    slices = state_slices(model)
    np.testing.assert_array_equal(state[slices["qvel"]], qvel)
    np.testing.assert_array_equal(state[slices["qpos"]], est[1 : 1 + nq])
    assert state[slices["time"]][0] == pytest.approx(0.291)


def test_velocities_match_mujoco_on_a_simulated_motion():
    """The real plant: a free-floating spinning prism (gravity off, far from the hand)
    and fingers tracking a sine. Object: constant velocity, so exact; fingers: filtered
    differences track MuJoCo's qvel with the lag of a 10 ms difference."""
    model = copy.copy(hand_scene(SceneConfig(), 0.002))
    model.opt.gravity[:] = 0.0
    builder = DiagramBuilder()
    plant = builder.AddSystem(MujocoPlant(model, MujocoPlantConfig(0.003, sensors=PERFECT_SENSING), "grasp"))
    hold = model.key("grasp").ctrl.copy()

    class Sine(LeafSystem):
        def __init__(self):
            super().__init__()
            self.DeclareVectorOutputPort(
                "u", NU, lambda c, o: o.SetFromVector(hold - 0.25 * np.sin(2 * np.pi * 2.0 * c.get_time()))
            )

    sine = builder.AddSystem(Sine())
    estimator = builder.AddSystem(StateEstimator(twin_model(), StateEstimatorConfig(), "grasp"))
    builder.Connect(sine.get_output_port(), plant.GetInputPort("joint_command"))
    builder.Connect(plant.GetOutputPort("joint_positions"), estimator.GetInputPort("joint_positions"))
    builder.Connect(plant.GetOutputPort("object_pose"), estimator.GetInputPort("object_pose"))
    est_log = LogVectorOutput(estimator.GetOutputPort("estimate"), builder, 0.01)
    true_log = LogVectorOutput(plant.GetOutputPort("true_state"), builder, 0.01)
    diagram = builder.Build()
    simulator = Simulator(diagram)
    context = simulator.get_mutable_context()
    qpos = model.key("grasp").qpos.copy()
    qpos[0:3] = (0.3, 0.3, 0.6)  # out of reach: no contact, no gravity
    qvel = np.zeros(model.nv)
    qvel[0:6] = (0.05, -0.02, 0.01, 0.0, 0.0, 4.0)  # spin about the prism's symmetry axis
    plant.set_state(plant.GetMyMutableContextFromRoot(context), qpos, qvel, hold)
    simulator.Initialize()
    simulator.AdvanceTo(0.6)
    est = est_log.FindLog(context).data()[:, 10:]  # rows at 0.1 s on: filters settled
    true = true_log.FindLog(context).data()[:, 10:]
    nq = model.nq
    est_v, true_v = est[1 + nq :], true[1 + nq :]
    np.testing.assert_allclose(est_v[0:6], true_v[0:6], atol=1e-6)
    # Fingers: the estimate (read at t - 9 ms, differences over ~10 ms, 5 ms filter) lags
    # MuJoCo's velocity at t by ~20 ms; against a 2 Hz sine that is a phase error of
    # ~0.25 rad, i.e. an RMS error below ~35% of the RMS velocity. A sign or unit error
    # would be >= 100%.
    fingers = slice(6, 22)
    error = np.sqrt(np.mean((est_v[fingers] - true_v[fingers]) ** 2))
    scale = np.sqrt(np.mean(true_v[fingers] ** 2))
    assert scale > 0.5  # the fingers did move (rad/s)
    assert error < 0.4 * scale
    # Against MuJoCo's velocity 20 ms earlier (the lag), the match is much closer.
    lagged = np.sqrt(np.mean((est_v[fingers][:, 2:] - true_v[fingers][:, :-2]) ** 2))
    assert lagged < 0.15 * scale


def test_mocap_dropout_is_tolerated_for_a_bounded_time_then_invalid():
    model = twin_model()
    sensors = KnownMotion(model, np.zeros(NU), np.zeros(3), np.zeros(3), gap=(0.1, 0.3))
    config = StateEstimatorConfig(max_mocap_age_s=0.05)
    _, valid_log, _, _ = run_estimator(sensors, config, 0.4)
    t, valid = valid_log.sample_times(), valid_log.data()[0]
    last_frame = 0.09
    assert np.all(valid[(t > 0.002) & (t < last_frame + 0.05)] == 1.0)  # holding through the dropout
    assert np.all(valid[(t > last_frame + 0.05 + 0.011) & (t < 0.3)] == 0.0)  # then invalid
    assert np.all(valid[t > 0.311] == 1.0)  # valid again once frames return
    assert np.all(valid[t < 0.001] == 0.0)  # invalid before the first update


def test_invalid_until_both_sensors_delivered():
    model = twin_model()

    class NoMocap(KnownMotion):
        def _moc(self, context, output):
            output.SetFromVector(np.concatenate(([np.nan], self.p0, self.quat0)))

    _, valid_log, _, _ = run_estimator(
        NoMocap(model, np.zeros(NU), np.zeros(3), np.zeros(3)), StateEstimatorConfig(), 0.1
    )
    assert np.all(valid_log.data()[0] == 0.0)
