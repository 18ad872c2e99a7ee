"""Host-side PD: torque sign, clamps, the velocity filter, and the torque gate."""

import numpy as np
import pytest

from primpc_drake.hardware.allegro.config import PdGainsConfig
from primpc_drake.hardware.allegro.joint_pd import JointPd
from primpc_drake.hardware.allegro.limits import (
    DEFAULT_KD_NMS_PER_RAD,
    DEFAULT_KP_NM_PER_RAD,
    PWM_LIMIT,
    TORQUE_LIMIT_NM,
)
from primpc_drake.hardware.allegro.protocol import decode_set_torque
from primpc_drake.hardware.allegro.torque_gate import torque_frames, torque_to_pwm


def _pd() -> JointPd:
    return JointPd(DEFAULT_KP_NM_PER_RAD, DEFAULT_KD_NMS_PER_RAD, TORQUE_LIMIT_NM, 0.003, 30.0)


def test_published_gains_in_newton_metres():
    # gains_pd.yaml (allegro_hand_ros_v4): kp 4000, kd 150/200/300 PWM units, / 1200 -> N m.
    assert DEFAULT_KP_NM_PER_RAD[0] == pytest.approx(4000 / 1200)
    assert DEFAULT_KD_NMS_PER_RAD[1] == pytest.approx(200 / 1200)
    assert DEFAULT_KD_NMS_PER_RAD[12] == pytest.approx(300 / 1200)


def test_torque_sign_follows_position_error():
    pd = _pd()
    q = np.full(16, 0.5)
    tau_up = pd.step(q + 0.01, q)
    assert np.all(tau_up > 0)
    pd.reset()
    tau_down = pd.step(q - 0.01, q)
    assert np.all(tau_down < 0)
    assert tau_up == pytest.approx(np.asarray(DEFAULT_KP_NM_PER_RAD) * 0.01)


def test_pwm_sign_on_the_wire():
    pwm, _ = torque_to_pwm(np.full(16, 0.1), TORQUE_LIMIT_NM)
    assert np.all(pwm == 120)  # 0.1 N m * 1200
    frames = torque_frames(-pwm, hand_id=0)
    for finger, frame in enumerate(frames):
        got_finger, values = decode_set_torque(frame)
        assert got_finger == finger and np.all(values == -120)


def test_torque_clamped_to_limits():
    pd = _pd()
    q = np.zeros(16)
    tau = pd.step(q + 10.0, q)
    assert tau == pytest.approx(TORQUE_LIMIT_NM)
    pwm, _ = torque_to_pwm(tau, TORQUE_LIMIT_NM)
    assert np.all(pwm == PWM_LIMIT)
    pwm, _ = torque_to_pwm(-tau * 100, TORQUE_LIMIT_NM)
    assert np.all(pwm == -PWM_LIMIT)


def test_configured_softer_limit_wins():
    soft = np.full(16, 0.05)
    pwm, _ = torque_to_pwm(np.full(16, 1.0), soft)
    assert np.all(pwm == 60)


def test_nonfinite_torque_becomes_zero_and_is_counted():
    tau = np.zeros(16)
    tau[[0, 5, 9]] = [np.nan, np.inf, -np.inf]
    pwm, nonfinite = torque_to_pwm(tau, TORQUE_LIMIT_NM)
    assert nonfinite == 3 and np.all(pwm == 0)


def test_velocity_filter_converges_and_damps():
    pd = _pd()
    rate = 0.5  # rad/s, small enough that kd * rate stays under the torque limits
    for k in range(60):
        pd.update_velocity(np.full(16, rate * 0.003 * k))
    assert pd.velocity == pytest.approx(np.full(16, rate), rel=1e-3)
    q = np.full(16, 1.0)
    tau = pd.torque(q, q)  # on target but moving: pure damping, opposing the motion
    assert tau == pytest.approx(-np.asarray(DEFAULT_KD_NMS_PER_RAD) * rate, rel=1e-3)


def test_velocity_filter_smooths_a_step():
    pd = _pd()
    pd.update_velocity(np.zeros(16))
    pd.update_velocity(np.full(16, 0.003))  # raw 1 rad/s in one sample
    assert 0.3 < pd.velocity[0] < 0.6  # 30 Hz low-pass at 333 Hz: alpha = 0.43


def test_gain_config_validation():
    with pytest.raises(ValueError):
        PdGainsConfig(kp_nm_per_rad=(-1.0,) * 16)
    with pytest.raises(ValueError):
        PdGainsConfig(torque_limit_nm=tuple(TORQUE_LIMIT_NM * 2))
    with pytest.raises(ValueError):
        PdGainsConfig(kd_nms_per_rad=(float("nan"),) * 16)
