"""Host-side joint PD (position target -> torque), one step per received position set.

``tau = kp (q_target - q) - kd qdot_f``, clamped per joint, the control law of
``allegro_node_pd.cpp`` / ``v4_sdk.hpp`` PdController. Differences, on purpose:

* The P term uses the raw encoder position, not a low-passed one: the ROS 1 filter
  ``0.6 y + 0.198 (x_prev + x)`` has DC gain 0.99 (a 1 % steady-state offset) and any
  position filter adds lag inside the stiff loop.
* ``qdot_f`` is the finite difference over the *nominal* 3 ms sample period, low-passed
  at 30 Hz (``v4_spec.hpp`` LOWPASS_FILTER_CUTOFF_FREQ). The hand samples on its own
  clock, so dividing by the host's arrival jitter would only add noise.
"""

from __future__ import annotations

import math

import numpy as np

from primpc_drake.hardware.allegro.protocol import NUM_JOINTS


class JointPd:
    """Stateful PD with a first-order low-pass on the differentiated velocity."""

    def __init__(
        self,
        kp_nm_per_rad: np.ndarray,
        kd_nms_per_rad: np.ndarray,
        torque_limit_nm: np.ndarray,
        sample_period_s: float,
        velocity_cutoff_hz: float,
    ):
        self.kp = np.asarray(kp_nm_per_rad, dtype=float).reshape(NUM_JOINTS)
        self.kd = np.asarray(kd_nms_per_rad, dtype=float).reshape(NUM_JOINTS)
        self.torque_limit = np.asarray(torque_limit_nm, dtype=float).reshape(NUM_JOINTS)
        self.sample_period_s = float(sample_period_s)
        # Exact discretisation of a first-order low-pass: y += a (x - y).
        self.alpha = 1.0 - math.exp(-2.0 * math.pi * velocity_cutoff_hz * sample_period_s)
        self._q_prev: np.ndarray | None = None
        self.velocity = np.zeros(NUM_JOINTS)

    def reset(self) -> None:
        self._q_prev = None
        self.velocity[:] = 0.0

    def update_velocity(self, q_rad: np.ndarray) -> np.ndarray:
        """Feed one position sample; returns the filtered velocity (rad/s)."""
        q = np.asarray(q_rad, dtype=float)
        if self._q_prev is not None:
            raw = (q - self._q_prev) / self.sample_period_s
            self.velocity += self.alpha * (raw - self.velocity)
        self._q_prev = q.copy()
        return self.velocity

    def torque(self, q_target_rad: np.ndarray, q_rad: np.ndarray) -> np.ndarray:
        """Clamped PD torque (N m) for the current filtered velocity."""
        tau = self.kp * (np.asarray(q_target_rad) - np.asarray(q_rad)) - self.kd * self.velocity
        return np.clip(tau, -self.torque_limit, self.torque_limit)

    def step(self, q_target_rad: np.ndarray, q_rad: np.ndarray) -> np.ndarray:
        self.update_velocity(q_rad)
        return self.torque(q_target_rad, q_rad)
