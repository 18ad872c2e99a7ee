"""Per-joint limits and default gains of the Allegro Hand v4, in driver joint order.

Joint order (16-vector) = menagerie actuator order ``ff 0-3, mf 0-3, rf 0-3, th 0-3`` =
Allegro bus finger order index, middle, ring, thumb (``AllegroHandDef.h`` eJointName,
``v4_spec.hpp`` FingerIndex). Joint ``j`` of finger ``f`` is entry ``4 f + j``.

Values and where they come from:

* Joint position limits: the hand's own, ``core.allegro_hand.JOINT_LIMITS_RAD`` (the menagerie
  ``wonik_allegro/right_hand.xml`` position ``ctrlrange`` classes, copied there so the driver
  needs neither MuJoCo nor the model files; ``tests/test_hw_limits.py`` checks them against
  ``build_hand_model(HandSceneConfig()).actuator_ctrlrange``).
* PWM limits: ``PWM_LIMIT_*`` of ``AllegroHandDrv.cpp`` (allegro_hand_ros_v4) and
  ``v4_spec.hpp``: roll 250, near 450, middle 300, far 190 (fingers) and 350 / 270 / 180 /
  180 (thumb), each times 1.5, under the 12 V global limit of 1200.
* Torque limits = PWM limit / 1200, which is exactly Wonik's ROS 2
  ``v4/description/config/torque_limits.yaml`` (0.312 / 0.562 / 0.375 / 0.237 N m for
  fingers, 0.438 / 0.338 / 0.225 / 0.225 for the thumb).
* PD gains: ``allegro_hand_parameters/gains_pd.yaml`` of allegro_hand_ros_v4 (kp = 4000,
  kd = 150..300, in PWM counts per rad and per rad/s; ``allegro_node_pd.cpp`` computes
  ``tau = (kp e - kd qdot_filtered) / 1200``). In N m that is kp = 3.33 N m/rad and
  kd = 0.125..0.25 N m s/rad, the same order as the 3 N m/rad / 0.1 N m s/rad that
  ``primpc_drake/scenes/actuation.py`` uses for the twin. The later
  allegro_hand_linux_v4 package ships far softer defaults (kp 500..1000, kd 0.01 PWM
  units), too soft to hold a grasp, so they are not used.

Bounds on the driver's settings (``allegro.config``; every path that builds a driver
config runs them before anything starts), each beside its source below: joint limits
inside the ranges above, gains and torque within what the hardware can use, watchdogs
and timeouts within what the 333 Hz loop (``CONTROL_PERIOD_S``) can use.
"""

from __future__ import annotations

import numpy as np

from primpc_drake.core import allegro_hand
from primpc_drake.hardware.allegro.protocol import NUM_JOINTS, TORQUE_TO_PWM_V4

JOINT_LOWER_RAD = np.array(allegro_hand.JOINT_LOWER_RAD)
JOINT_UPPER_RAD = np.array(allegro_hand.JOINT_UPPER_RAD)

# Finger joints roll, near, middle, far; thumb roll, near, middle, far (x 1.5 as in the source).
_FINGER_PWM = (250.0 * 1.5, 450.0 * 1.5, 300.0 * 1.5, 190.0 * 1.5)
_THUMB_PWM = (350.0 * 1.5, 270.0 * 1.5, 180.0 * 1.5, 180.0 * 1.5)
PWM_LIMIT_GLOBAL_12V = 1200.0
PWM_LIMIT = np.minimum(np.array(_FINGER_PWM * 3 + _THUMB_PWM), PWM_LIMIT_GLOBAL_12V).astype(np.int16)
TORQUE_LIMIT_NM = PWM_LIMIT / TORQUE_TO_PWM_V4

# allegro_hand_ros_v4 gains_pd.yaml, PWM units -> N m by / 1200.
_KP_PWM_PER_RAD = (4000.0,) * 16
_KD_PWM_S_PER_RAD = (150.0, 200.0, 150.0, 150.0) * 3 + (300.0, 200.0, 200.0, 150.0)
DEFAULT_KP_NM_PER_RAD = tuple(k / TORQUE_TO_PWM_V4 for k in _KP_PWM_PER_RAD)
DEFAULT_KD_NMS_PER_RAD = tuple(k / TORQUE_TO_PWM_V4 for k in _KD_PWM_S_PER_RAD)

# -- bounds on the driver's settings -------------------------------------------------------

# v4_spec.hpp / the hand's SET_PERIOD {3, 0, 0}: one position set per 3 ms (333 Hz).
CONTROL_PERIOD_S = 0.003
# Gains: at most ten times the SimLab gains_pd.yaml values; at that kp the smallest PWM
# limit (thumb far joint) saturates at 7 mrad of error, beyond it the PD is bang-bang on
# encoder noise.
KP_MAX_NM_PER_RAD = 10.0 * max(DEFAULT_KP_NM_PER_RAD)
KD_MAX_NMS_PER_RAD = 10.0 * max(DEFAULT_KD_NMS_PER_RAD)
# The velocity filter runs once per period: a cutoff above Nyquist filters nothing.
VELOCITY_CUTOFF_MAX_PERIOD_FRACTION = 0.5  # cutoff <= 0.5 / control period
# Position watchdog: at least two periods (one late set is jitter, not a silent finger),
# at most 1 s (a hand silent for longer is gone; torque must not run blind that long).
POSITION_TIMEOUT_MIN_PERIODS = 2.0
WATCHDOG_MAX_S = 1.0  # also the bound of the command, HAND_INFO and frozen-encoder timeouts
COMMAND_TIMEOUT_MIN_PERIODS = 1.0  # shorter, every command is stale on arrival
# Start-up: the hand streams within a few periods of SET_PERIOD; a minute covers a
# USB adapter's enumeration, and a run waiting longer is hung, not starting.
STARTUP_TIMEOUT_MAX_S = 60.0
# HAND_INFO polling: at most once per period (bus load), at least every 0.1 s.
INFO_REQUEST_PERIOD_MAX_S = 0.1
# Sends, startup frames and the receive poll happen inside one period: longer, the next
# torque batch is late.
SEND_RETRY_MAX_PERIODS = 1.0
RECV_POLL_MAX_PERIODS = 1.0
STARTUP_GAP_MAX_S = 0.01  # between startup frames (the source's usleep(100)), x100
JITTER_WINDOW_MAX = 1 << 24  # periods kept for the jitter percentiles (~14 h at 333 Hz)

assert JOINT_LOWER_RAD.shape == JOINT_UPPER_RAD.shape == PWM_LIMIT.shape == (NUM_JOINTS,)


def clamp_to_joint_limits(
    q_rad: np.ndarray, lower: np.ndarray = JOINT_LOWER_RAD, upper: np.ndarray = JOINT_UPPER_RAD
) -> tuple[np.ndarray, bool]:
    """Targets clipped into [lower, upper] and whether any entry moved."""
    clipped = np.clip(q_rad, lower, upper)
    return clipped, bool(np.any(clipped != q_rad))
