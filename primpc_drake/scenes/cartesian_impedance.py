"""The Franka Panda's Cartesian impedance law on joint torques, for the simulated plant.

On hardware the planner's end-effector pose goes to the Franka's Cartesian impedance
controller, which runs at 1 kHz on joint torques. This is that controller in numpy +
MuJoCo (no Drake), after franka_ros' ``cartesian_impedance_example_controller``:

    tau = J^T (-K e - D (J dq - v_d)) + N (k_ns (q_ns - q) - 2 sqrt(k_ns) dq) + c + g

e: the palm frame's pose error (orientation as Franka writes it, ``-vec(q_d q^-1)``),
each part clipped (``max_*_error``: a bounded spring force). v_d: the desired pose's own
velocity (``velocity_feedforward``; without it a moving target lags by D v / K, 13 mm
at 0.3 m/s). N = I - J^T pinv(J^T); c + g: MuJoCo's bias forces of the arm joints (the
Franka compensates gravity with the hand as load; Coriolis the user adds).

Limits (Franka FCI documentation, Panda): the desired pose follows the commanded target
at most ``max_speed`` / ``max_acceleration`` (a rate limit on the desired pose, within
the Cartesian limits 1.7 m/s, 2.5 rad/s, 13 m/s^2, 25 rad/s^2); a joint above
``velocity_guard_fraction`` of its speed limit is braked; the torque sent changes at most
1000 Nm/s and stays within 87 / 12 Nm. One evaluation per :meth:`CartesianImpedance.torques`
call = per plant step: the plant steps at ``period_s`` (1 ms, the Franka's rate).
"""

import dataclasses
import math

import mujoco
import numpy as np

from primpc_drake.core import config_checks as checks
from primpc_drake.core.quaternions import quat_conj, quat_from_rotvec, quat_mul, rotvec_from_quat

# Franka Panda limits (FCI documentation, Panda specifications).
PANDA_TORQUE_LIMITS_NM = [87.0, 87.0, 87.0, 87.0, 12.0, 12.0, 12.0]
PANDA_TORQUE_RATE_LIMIT_NM_S = 1000.0
PANDA_JOINT_VELOCITY_LIMITS_RAD_S = [2.175, 2.175, 2.175, 2.175, 2.61, 2.61, 2.61]
PANDA_CARTESIAN_SPEED_LIMIT_M_S = 1.7
PANDA_CARTESIAN_ANGULAR_SPEED_LIMIT_RAD_S = 2.5
PANDA_CARTESIAN_ACCELERATION_LIMIT_M_S2 = 13.0
PANDA_CARTESIAN_ANGULAR_ACCELERATION_LIMIT_RAD_S2 = 25.0
PANDA_CONTROL_PERIOD_S = 0.001
PANDA_NULLSPACE_POSTURE_RAD = [0.0, 0.0, 0.0, -1.57079, 0.0, 1.57079, -0.7853]

# desired position (3), desired quaternion (4), last torque sent (7), desired linear (3)
# and angular (3) velocity (world frame)
STATE_SIZE = 20


def _positive(owner: str, name: str, value: object) -> None:
    if isinstance(value, bool) or not isinstance(value, int | float) or not (math.isfinite(value) and value > 0):
        raise ValueError(f"{owner}.{name} must be a finite number > 0, got {value!r}")


@dataclasses.dataclass
class CartesianImpedanceConfig(checks.Config):
    """Gains (N/m, Nm/rad), desired-pose speed limits and the Franka's limits.

    Stiffness: franka_ros' example uses 200 N/m / 10 Nm/rad for free motion; carrying a
    hand that pushes on the object needs a stiffer palm (docs/log/2026-12-18-arm-hand.md: step
    responses). ``*_damping_ratio`` zeta in D = 2 zeta sqrt(K) (Franka's example: 1,
    which assumes unit inertia; the palm's rotational inertia is far below 1 kg m^2, so
    zeta 1 is heavily overdamped there).
    """

    translational_stiffness_n_m: float = 2000.0
    rotational_stiffness_nm_rad: float = 100.0
    translational_damping_ratio: float = 1.0
    rotational_damping_ratio: float = 0.25
    nullspace_stiffness_nm_rad: float = 5.0
    nullspace_posture_rad: list[float] = dataclasses.field(default_factory=lambda: list(PANDA_NULLSPACE_POSTURE_RAD))
    max_speed_m_s: float = 0.5
    max_angular_speed_rad_s: float = 1.5
    max_acceleration_m_s2: float = 10.0
    max_angular_acceleration_rad_s2: float = 20.0
    torque_limits_nm: list[float] = dataclasses.field(default_factory=lambda: list(PANDA_TORQUE_LIMITS_NM))
    torque_rate_limit_nm_s: float = PANDA_TORQUE_RATE_LIMIT_NM_S
    joint_velocity_limits_rad_s: list[float] = dataclasses.field(
        default_factory=lambda: list(PANDA_JOINT_VELOCITY_LIMITS_RAD_S)
    )
    max_position_error_m: float = 0.05
    max_rotation_error_rad: float = 0.5
    velocity_feedforward: bool = True
    velocity_guard_fraction: float = 0.8
    velocity_guard_gain_nm_s_rad: float = 50.0
    period_s: float = PANDA_CONTROL_PERIOD_S

    def check(self) -> None:
        owner = "CartesianImpedanceConfig"
        for name in (
            "translational_stiffness_n_m",
            "rotational_stiffness_nm_rad",
            "translational_damping_ratio",
            "rotational_damping_ratio",
            "nullspace_stiffness_nm_rad",
            "max_speed_m_s",
            "max_angular_speed_rad_s",
            "max_acceleration_m_s2",
            "max_angular_acceleration_rad_s2",
            "torque_rate_limit_nm_s",
            "max_position_error_m",
            "max_rotation_error_rad",
            "velocity_guard_fraction",
            "velocity_guard_gain_nm_s_rad",
            "period_s",
        ):
            _positive(owner, name, getattr(self, name))
        for name, values in (
            ("nullspace_posture_rad", self.nullspace_posture_rad),
            ("torque_limits_nm", self.torque_limits_nm),
            ("joint_velocity_limits_rad_s", self.joint_velocity_limits_rad_s),
        ):
            if len(values) != 7 or not all(isinstance(v, int | float) and math.isfinite(v) for v in values):
                raise ValueError(f"{owner}.{name} must be 7 finite numbers, got {values!r}")
        checks = (
            ("torque_limits_nm", self.torque_limits_nm, PANDA_TORQUE_LIMITS_NM),
            ("joint_velocity_limits_rad_s", self.joint_velocity_limits_rad_s, PANDA_JOINT_VELOCITY_LIMITS_RAD_S),
        )
        for name, values, limits in checks:
            if not all(0 < v <= lim for v, lim in zip(values, limits, strict=True)):
                raise ValueError(f"{owner}.{name} must lie in (0, Franka's {limits}], got {values!r}")
        for name, value, limit in (
            ("torque_rate_limit_nm_s", self.torque_rate_limit_nm_s, PANDA_TORQUE_RATE_LIMIT_NM_S),
            ("max_speed_m_s", self.max_speed_m_s, PANDA_CARTESIAN_SPEED_LIMIT_M_S),
            ("max_angular_speed_rad_s", self.max_angular_speed_rad_s, PANDA_CARTESIAN_ANGULAR_SPEED_LIMIT_RAD_S),
            ("max_acceleration_m_s2", self.max_acceleration_m_s2, PANDA_CARTESIAN_ACCELERATION_LIMIT_M_S2),
            (
                "max_angular_acceleration_rad_s2",
                self.max_angular_acceleration_rad_s2,
                PANDA_CARTESIAN_ANGULAR_ACCELERATION_LIMIT_RAD_S2,
            ),
        ):
            if value > limit:
                raise ValueError(f"{owner}.{name} must be at most the Franka's {limit}, got {value!r}")
        if not isinstance(self.velocity_feedforward, bool):
            raise ValueError(f"{owner}.velocity_feedforward must be a bool, got {self.velocity_feedforward!r}")
        if self.velocity_guard_fraction >= 1.0:
            raise ValueError(f"{owner}.velocity_guard_fraction must be < 1, got {self.velocity_guard_fraction!r}")


def _quat_mul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    out = np.empty(4)
    mujoco.mju_mulQuat(out, a, b)
    return out


def _conj(q: np.ndarray) -> np.ndarray:
    return np.array([q[0], -q[1], -q[2], -q[3]])


def _limited_velocity(gap: np.ndarray, velocity: np.ndarray, v_max: float, a_max: float, dt: float) -> np.ndarray:
    """The velocity (..., 3) one period later, heading for ``gap`` (..., 3): at most
    ``v_max``, at most what still stops at the gap (sqrt(2 a d)), changed by <= a_max dt."""
    dist = np.linalg.norm(gap, axis=-1, keepdims=True)
    speed = np.minimum(np.minimum(v_max, np.sqrt(2.0 * a_max * dist)), dist / dt)
    wanted = gap * np.divide(speed, dist, out=np.zeros_like(dist), where=dist > 0)
    change = wanted - velocity
    norm = np.linalg.norm(change, axis=-1, keepdims=True)
    return velocity + change * np.minimum(1.0, np.divide(a_max * dt, norm, out=np.ones_like(norm), where=norm > 0))


def _advance(pose: tuple[np.ndarray, ...], target_pos, target_quat, config: CartesianImpedanceConfig) -> tuple:
    """(position, quaternion, linear, angular velocity) one law period later, vectorised
    over leading axes: straight line, shortest rotation (world-frame rotation vectors)."""
    pos, quat, v_lin, v_ang = pose
    c, dt = config, config.period_s
    v_lin = _limited_velocity(target_pos - pos, v_lin, c.max_speed_m_s, c.max_acceleration_m_s2, dt)
    gap = rotvec_from_quat(quat_mul(target_quat, quat_conj(quat)))
    v_ang = _limited_velocity(gap, v_ang, c.max_angular_speed_rad_s, c.max_angular_acceleration_rad_s2, dt)
    quat = quat_mul(quat_from_rotvec(v_ang * dt), quat)
    return pos + v_lin * dt, quat / np.linalg.norm(quat, axis=-1, keepdims=True), v_lin, v_ang


def advance_desired(
    state: np.ndarray, target_pos: np.ndarray, target_quat: np.ndarray, config: CartesianImpedanceConfig
) -> None:
    """Move the desired pose of ``state`` (the law's: desired pose, last torque, desired
    velocity) one period towards the target: its velocity changes by at most the
    acceleration limits, its speed stays under the speed limits and under what still
    stops at the target (sqrt(2 a d)); straight line, shortest rotation.

    The plant runs this every 1 ms step, so it is scalar code (~20 us); the vectorised
    :func:`_advance` (~160 us for one pose) is the same arithmetic for
    :func:`follow_targets`, held equal to this by test."""
    c, dt = config, config.period_s
    linear = (c.max_speed_m_s, c.max_acceleration_m_s2)
    angular = (c.max_angular_speed_rad_s, c.max_angular_acceleration_rad_s2)
    for i, (v_max, a_max) in enumerate((linear, angular)):
        if i == 0:
            gap = np.asarray(target_pos, dtype=float) - state[0:3]
        else:
            rel = _quat_mul(np.asarray(target_quat, dtype=float), _conj(state[3:7]))
            gap = np.zeros(3)
            mujoco.mju_quat2Vel(gap, rel if rel[0] >= 0 else -rel, 1.0)  # world rotation vector
        velocity = state[14 + 3 * i : 17 + 3 * i]
        dist = float(np.linalg.norm(gap))
        wanted = gap * (min(v_max, math.sqrt(2.0 * a_max * dist), dist / dt) / dist) if dist > 0 else gap
        change = wanted - velocity
        norm = float(np.linalg.norm(change))
        if norm > a_max * dt:
            change *= a_max * dt / norm
        velocity += change
        if i == 0:
            state[0:3] += velocity * dt
        else:
            angle = float(np.linalg.norm(velocity)) * dt  # world-frame rotation this period
            if angle > 0:
                half = angle / 2
                axis = velocity / np.linalg.norm(velocity)
                q = _quat_mul(np.concatenate(([math.cos(half)], math.sin(half) * axis)), state[3:7])
                state[3:7] = q / np.linalg.norm(q)


def follow_targets(
    target_pos: np.ndarray,
    target_quat: np.ndarray,
    start_pos: np.ndarray,
    start_quat: np.ndarray,
    step_s: float,
    config: CartesianImpedanceConfig,
) -> tuple[np.ndarray, np.ndarray]:
    """The desired pose the law makes of commanded targets (N, T, 3) / (N, T, 4), one
    target per ``step_s``, starting at rest at ``start_pos`` / ``start_quat``: (N, T, 3) /
    (N, T, 4), the pose at each step's end. :func:`advance_desired` period by period, for
    N command trajectories at once; ``config.period_s`` must divide ``step_s`` (a copy at
    a 10 ms period is 2 mm off the 1 ms law over 0.5 s, at a sixth the cost)."""
    target_pos, target_quat = np.asarray(target_pos, dtype=float), np.asarray(target_quat, dtype=float)
    periods = step_s / config.period_s
    if target_pos.ndim != 3 or target_pos.shape[2] != 3 or target_quat.shape != target_pos.shape[:2] + (4,):
        raise ValueError(f"targets must be (N, T, 3) and (N, T, 4), got {target_pos.shape}, {target_quat.shape}")
    if not (periods >= 1 and abs(periods - round(periods)) < 1e-6):
        raise ValueError(f"step_s must be a whole number of periods ({config.period_s} s), got {step_s!r}")
    n, steps = target_pos.shape[:2]
    zeros = np.zeros((n, 3))
    pose = (zeros + start_pos, np.zeros((n, 4)) + start_quat, zeros, zeros)
    out_pos, out_quat = np.empty_like(target_pos), np.empty_like(target_quat)
    for t in range(steps):
        for _ in range(round(periods)):
            pose = _advance(pose, target_pos[:, t], target_quat[:, t], config)
        out_pos[:, t], out_quat[:, t] = pose[0], pose[1]
    return out_pos, out_quat


class CartesianImpedance:
    """The law for the arm joints ``arm_joints`` (names, base to flange) of ``model``,
    tracking the world pose of body ``ee_body``.

    Its state (``STATE_SIZE`` floats: desired pose, last torque) belongs to the caller
    (the plant keeps it in its Drake Context); :meth:`torques` updates it in place.
    """

    def __init__(self, model: mujoco.MjModel, config: CartesianImpedanceConfig, arm_joints: list[str], ee_body: str):
        if len(arm_joints) != 7:
            raise ValueError(f"CartesianImpedance needs the 7 Panda joints, got {arm_joints!r}")
        self.model = model
        self.config = config
        self.dofs = np.array([int(model.joint(name).dofadr[0]) for name in arm_joints])
        self.qadr = np.array([int(model.joint(name).qposadr[0]) for name in arm_joints])
        self.body = int(model.body(ee_body).id)
        joints = [int(model.joint(name).id) for name in arm_joints]
        by_joint = {int(model.actuator_trnid[i, 0]): i for i in range(model.nu)}
        if not all(j in by_joint for j in joints):
            raise ValueError(
                f"CartesianImpedance: every arm joint needs an actuator (its torque motor), {arm_joints!r}"
            )
        self.actuators = np.array([by_joint[j] for j in joints])
        c = config
        self._k = np.array([c.translational_stiffness_n_m] * 3 + [c.rotational_stiffness_nm_rad] * 3)
        zeta = np.array([c.translational_damping_ratio] * 3 + [c.rotational_damping_ratio] * 3)
        self._d = 2.0 * zeta * np.sqrt(self._k)
        self._k_ns = c.nullspace_stiffness_nm_rad
        self._d_ns = 2.0 * math.sqrt(self._k_ns)
        self._q_ns = np.asarray(c.nullspace_posture_rad, dtype=float)
        self._tau_max = np.asarray(c.torque_limits_nm, dtype=float)
        self._dtau_max = c.torque_rate_limit_nm_s * c.period_s
        self._v_max = np.asarray(c.joint_velocity_limits_rad_s, dtype=float)
        self._e_max_m = c.max_position_error_m
        self._e_max_vec = math.sin(c.max_rotation_error_rad / 2)  # |vec(q)| of that angle
        self._jacp = np.zeros((3, model.nv))
        self._jacr = np.zeros((3, model.nv))

    def ee_pose(self, data: mujoco.MjData) -> tuple[np.ndarray, np.ndarray]:
        """(position, unit quaternion wxyz) of the end-effector body (kinematics must be current)."""
        return data.xpos[self.body].copy(), data.xquat[self.body].copy()

    def initial_state(self, data: mujoco.MjData) -> np.ndarray:
        """State holding the current pose, with the last torque = the bias (gravity) torque,
        so that the arm is held where it is (needs ``mj_forward`` on ``data``)."""
        pos, quat = self.ee_pose(data)
        tau = np.clip(data.qfrc_bias[self.dofs], -self._tau_max, self._tau_max)
        return np.concatenate((pos, quat, tau, np.zeros(6)))

    def torques(
        self, data: mujoco.MjData, target_pos: np.ndarray, target_quat: np.ndarray, state: np.ndarray
    ) -> np.ndarray:
        """(7,) joint torques (Nm) to apply now, from ``data`` after ``mj_step1`` (or
        ``mj_forward``: positions, velocities and bias forces current). Updates ``state``."""
        advance_desired(state, target_pos, target_quat, self.config)
        p_d, q_d = state[0:3], state[3:7]
        # The desired pose's velocity (world; m/s, rad/s).
        twist_d = state[14:20] if self.config.velocity_feedforward else np.zeros(6)
        mujoco.mj_jacBody(self.model, data, self._jacp, self._jacr, self.body)
        jac = np.vstack((self._jacp[:, self.dofs], self._jacr[:, self.dofs]))
        dq = data.qvel[self.dofs]
        q = data.qpos[self.qadr]
        pos, quat = data.xpos[self.body], data.xquat[self.body]
        if float(quat @ q_d) < 0.0:
            quat = -quat
        error = np.empty(6)
        error[:3] = pos - p_d
        error[3:] = -_quat_mul(q_d, _conj(quat))[1:]  # Franka: -R(q) vec(q^-1 q_d)
        for part, limit in ((error[:3], self._e_max_m), (error[3:], self._e_max_vec)):
            norm = float(np.linalg.norm(part))
            if norm > limit:  # error clipping: bounded spring force, so a bounded speed
                part *= limit / norm
        tau_task = jac.T @ (-self._k * error - self._d * (jac @ dq - twist_d))
        null = np.eye(7) - jac.T @ np.linalg.pinv(jac.T)
        tau_ns = null @ (self._k_ns * (self._q_ns - q) - self._d_ns * dq)
        excess = np.abs(dq) - self.config.velocity_guard_fraction * self._v_max
        guard = -self.config.velocity_guard_gain_nm_s_rad * np.sign(dq) * np.maximum(excess, 0.0)
        tau = tau_task + tau_ns + guard + data.qfrc_bias[self.dofs]
        last = state[7:14]
        tau = np.clip(tau, last - self._dtau_max, last + self._dtau_max)
        tau = np.clip(tau, -self._tau_max, self._tau_max)
        last[:] = tau
        return tau
