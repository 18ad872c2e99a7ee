"""Encoders + motion capture -> the full MuJoCo state of the planner's twin, ~100 Hz.

Ports
  input  ``joint_positions`` (1 + nu): ``[capture_time_s, q...]`` (actuated joints,
         actuator order; NaN capture time = no sample yet).
  input  ``object_pose`` (1 + 7): ``[capture_time_s, x, y, z, qw, qx, qy, qz]``.
  output ``state`` (nstate): the twin's mjSTATE_FULLPHYSICS vector (time = the update
         time, qpos, qvel; the rest -- act, history, plugin state -- at the twin's
         defaults; mocap poses and eq_active are not in it, see below).
  output ``state_valid`` (1): 1.0 when both sensors have delivered and neither is older
         than its limit, else 0.0.
  output ``estimate`` (1 + nq + nv): ``[valid, qpos, qvel]`` for logging.

Each periodic update (``period_s``, at ``offset_s`` past the sensor ticks so that
same-instant samples are already visible, see ``MujocoPlant``) takes the newest samples:

* positions: the latest measurement as is (no prediction; a latency shows up as delay,
  as with the paper's twin synchronisation);
* velocities: filtered differences. A new sample gives the raw velocity
  ``(q_new - q_prev) / (t_new - t_prev)`` per joint, and for the object the free joint's
  convention of ``mj_differentiatePos`` (``mju_subQuat``: angular velocity in the body
  frame, like MuJoCo's qvel) -- then a first-order low-pass with time constant ``velocity_filter_tau_s``
  (``alpha = 1 - exp(-dt / tau)``, computed from the capture-time spacing) smooths it.
  Using capture times, not update times, keeps a latency or a missing frame from
  scaling the velocity. No new sample: position and velocity are held.
* validity: a sensor that has been silent longer than ``max_encoder_age_s`` /
  ``max_mocap_age_s`` (measured from its last capture time to now) makes the estimate
  invalid until it delivers again; short mocap dropouts are tolerated by holding.

End-effector mocap bodies (the arm-hand twin's ``ee_target``, welded to the palm): the
estimate does not carry their pose, by design. Mocap poses are user inputs in MuJoCo
(``mjSTATE_MOCAP_POS`` / ``mjSTATE_MOCAP_QUAT`` belong to ``mjSTATE_USER``), not part of
``mjSTATE_FULLPHYSICS``, so the ``state`` vector has no slot for them; and every
rollout step, step 0 included, sets them from the control vector *before* stepping
(``mujoco.rollout`` and ``mujoco.batch`` both apply ``control_spec`` first), so a value
put there could never affect a rollout. What a rollout starts from is consistent with
the plant anyway: the palm's pose is a function of the measured arm joint angles (the
Panda's actuated joints are encoder channels like the hand's), and the mocap target at
step 0 is the plan's pose at the state time, i.e. what the warm-started plan commands
the plant's mocap body to be. (The plant's latched mocap pose lags that by at most one
command period plus the plan latency, exactly as its latched finger targets do.)
"""

import dataclasses
import math

import mujoco
import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem

from primpc_drake.core import config_checks as checks
from primpc_drake.planning.rollout import FULLPHYSICS, state_slices
from primpc_drake.systems.mujoco_plant import actuated_joints, free_joint_addresses


@dataclasses.dataclass
class StateEstimatorConfig(checks.Config):
    """Rates in s; the velocity filter's time constant in s (0: raw differences)."""

    period_s: float = 0.01
    offset_s: float = 0.001
    velocity_filter_tau_s: float = 0.005
    max_encoder_age_s: float = 0.05
    max_mocap_age_s: float = 0.1
    object_joint: str = "object_free"

    def check(self) -> None:
        checks.positive(self, "period_s", "max_encoder_age_s", "max_mocap_age_s")
        checks.non_negative(self, "offset_s", "velocity_filter_tau_s")


def _as_slice(indices: np.ndarray) -> slice | np.ndarray:
    """A slice for contiguous indices (cheaper to index with; the hand's joints are)."""
    if indices.size and np.array_equal(indices, np.arange(indices[0], indices[0] + indices.size)):
        return slice(int(indices[0]), int(indices[0]) + indices.size)
    return indices


class StateEstimator(LeafSystem):
    """State estimator for the twin ``model`` (see the module docstring).

    ``keyframe``: the twin keyframe that gives everything sensors do not measure (and
    the positions before the first samples); empty: the model's defaults.
    """

    # Bookkeeping entries at the front of the discrete state.
    _VALID, _ENC_T, _MOC_T = 0, 1, 2

    def __init__(
        self, model: mujoco.MjModel, config: StateEstimatorConfig = StateEstimatorConfig(), keyframe: str = ""
    ) -> None:
        super().__init__()
        self._model = model
        self._config = config
        self._keyframe = keyframe
        self._joint_qadr, self._joint_dadr = (_as_slice(a) for a in actuated_joints(model))
        self._obj_qadr, self._obj_dadr = free_joint_addresses(model, config.object_joint)
        self._nq, self._nv = model.nq, model.nv
        self._nstate = mujoco.mj_stateSize(model, FULLPHYSICS)
        slices = state_slices(model, FULLPHYSICS)
        self._time_i, self._qpos_s, self._qvel_s = slices["time"].start, slices["qpos"], slices["qvel"]
        self._scratch = mujoco.MjData(model)
        self._reset(self._scratch)
        # Template full-physics vector: the twin's defaults for act, mocap, eq_active...
        self._template = np.empty(self._nstate)
        mujoco.mj_getState(model, self._scratch, self._template, FULLPHYSICS)
        self._raw6 = np.empty(6)
        self._omega = np.empty(3)

        self._encoders = self.DeclareVectorInputPort("joint_positions", 1 + model.nu)
        self._mocap = self.DeclareVectorInputPort("object_pose", 8)
        # Group 0: [valid, t_enc, t_moc, qpos, qvel]; group 1: the full-physics output;
        # group 2: the validity output (separate groups so both are C++ state ports).
        initial = np.concatenate(([0.0, math.nan, math.nan], self._scratch.qpos, np.zeros(model.nv)))
        self._group = self.DeclareDiscreteState(BasicVector(initial))
        state0 = self._template.copy()
        self._state_group = self.DeclareDiscreteState(BasicVector(state0))
        self._valid_group = self.DeclareDiscreteState(BasicVector([0.0]))
        assert (self._group, self._state_group, self._valid_group) == (0, 1, 2)  # _update relies on it
        self.DeclarePeriodicDiscreteUpdateEvent(config.period_s, config.offset_s, self._update)
        self.DeclareStateOutputPort("state", self._state_group)
        self.DeclareStateOutputPort("state_valid", self._valid_group)
        self.DeclareVectorOutputPort(
            "estimate", 1 + model.nq + model.nv, self._calc_estimate, {self.discrete_state_ticket(self._group)}
        )

    @property
    def nstate(self) -> int:
        return self._nstate

    @property
    def config(self) -> StateEstimatorConfig:
        return self._config

    def _reset(self, data: mujoco.MjData) -> None:
        if self._keyframe:
            try:
                key = self._model.key(self._keyframe).id
            except KeyError:
                raise ValueError(f"twin model has no keyframe {self._keyframe!r}") from None
            mujoco.mj_resetDataKeyframe(self._model, data, key)
        else:
            mujoco.mj_resetData(self._model, data)

    def _alpha(self, dt: float) -> float:
        tau = self._config.velocity_filter_tau_s
        return 1.0 if tau <= 0.0 else 1.0 - math.exp(-dt / tau)

    def _update(self, context, discrete_state) -> None:
        now = context.get_time()
        x = discrete_state.get_mutable_value(self._group)
        nq = self._nq
        qpos = x[3 : 3 + nq]
        qvel = x[3 + nq :]
        enc = self._encoders.Eval(context)
        moc = self._mocap.Eval(context)

        t_enc, t_last = enc[0], x[1]
        if t_enc > t_last or (t_enc == t_enc and t_last != t_last):  # newer sample, or the first
            joints, dofs = self._joint_qadr, self._joint_dadr
            if t_last == t_last:  # not the first: hinge/slide joints differentiate by subtraction
                dt = t_enc - t_last
                raw = (enc[1:] - qpos[joints]) / dt
                qvel[dofs] += self._alpha(dt) * (raw - qvel[dofs])
            qpos[joints] = enc[1:]
            x[1] = t_enc

        t_moc, t_last = moc[0], x[2]
        if t_moc > t_last or (t_moc == t_moc and t_last != t_last):
            a, d = self._obj_qadr, self._obj_dadr
            quat = moc[4:8] / math.sqrt(moc[4] ** 2 + moc[5] ** 2 + moc[6] ** 2 + moc[7] ** 2)
            if t_last == t_last:
                dt = t_moc - t_last
                raw = self._raw6
                raw[:3] = (moc[1:4] - qpos[a : a + 3]) / dt
                # mj_differentiatePos's free-joint convention: angular velocity in the
                # body frame of the earlier orientation.
                mujoco.mju_subQuat(self._omega, quat, qpos[a + 3 : a + 7])
                raw[3:] = self._omega / dt
                qvel[d : d + 6] += self._alpha(dt) * (raw - qvel[d : d + 6])
            qpos[a : a + 3] = moc[1:4]
            qpos[a + 3 : a + 7] = quat
            x[2] = t_moc

        cfg = self._config
        # NaN capture times (no sample yet) fail these comparisons: invalid.
        valid = now - x[1] <= cfg.max_encoder_age_s + 1e-9 and now - x[2] <= cfg.max_mocap_age_s + 1e-9
        x[0] = 1.0 if valid else 0.0

        state = discrete_state.get_mutable_value(self._state_group)  # the rest keeps the twin's defaults
        state[self._time_i] = now
        state[self._qpos_s] = qpos
        state[self._qvel_s] = qvel
        discrete_state.get_mutable_value(self._valid_group)[0] = x[0]

    def _calc_estimate(self, context, output) -> None:
        x = context.get_discrete_state(self._group).get_value()
        out = output.get_mutable_value()
        out[0] = x[self._VALID]
        out[1:] = x[3:]
