"""The last step before the bus: joint torques (N m) -> in-limit int16 PWM frames.

Every torque frame the driver sends is built here, so the guarantee "nothing non-finite
or out of limit reaches the bus" is a property of this one function (tested with
hypothesis in ``tests/test_hw_properties.py``). Conversion as in ``AllegroHandDrv.cpp``
``_writeDevices``: ``pwm = (short)(torque * 1200)`` clipped to the per-joint PWM limit.
"""

from __future__ import annotations

import can
import numpy as np

from primpc_drake.hardware.allegro.limits import PWM_LIMIT
from primpc_drake.hardware.allegro.protocol import (
    JOINTS_PER_FINGER,
    NUM_FINGERS,
    NUM_JOINTS,
    TORQUE_TO_PWM_V4,
    encode_set_torque,
)


def torque_to_pwm(
    torque_nm: np.ndarray, torque_limit_nm: np.ndarray, pwm_limit: np.ndarray = PWM_LIMIT
) -> tuple[np.ndarray, int]:
    """In-limit int16 PWM for 16 torques, and how many entries were non-finite (sent as 0).

    Torques are first clamped to ``torque_limit_nm`` (the configured, possibly softer,
    limit), then converted and clamped again to the hardware PWM limit, so neither a
    bad limit table nor a rounding edge can exceed the hardware limit.
    """
    tau = np.asarray(torque_nm, dtype=float).reshape(NUM_JOINTS)
    finite = np.isfinite(tau)
    tau = np.where(finite, tau, 0.0)
    limit = np.minimum(np.abs(np.asarray(torque_limit_nm, dtype=float)), pwm_limit / TORQUE_TO_PWM_V4)
    limit = np.where(np.isfinite(limit), limit, 0.0)
    tau = np.clip(tau, -limit, limit)
    # Truncation toward zero like the C cast; |tau * 1200| <= pwm_limit already.
    pwm = np.trunc(tau * TORQUE_TO_PWM_V4)
    pwm = np.clip(pwm, -pwm_limit.astype(float), pwm_limit.astype(float)).astype(np.int16)
    return pwm, int(np.count_nonzero(~finite))


def torque_frames(pwm: np.ndarray, hand_id: int) -> list[can.Message]:
    """One SET_TORQUE frame per finger, in finger order."""
    pwm = np.asarray(pwm, dtype=np.int16).reshape(NUM_FINGERS, JOINTS_PER_FINGER)
    return [encode_set_torque(finger, pwm[finger], hand_id) for finger in range(NUM_FINGERS)]


def zero_torque_frames(hand_id: int) -> list[can.Message]:
    return torque_frames(np.zeros(NUM_JOINTS, dtype=np.int16), hand_id)
