"""The simulated robot: a MuJoCo model stepped at its own timestep, seen through sensors.

Ports
  input  ``joint_command`` (ncontrol): the command vector in the ``control_spec`` layout
         (:func:`command_layout`): ``[ctrl (nu)]`` -- position targets for the model's
         actuators, rad -- or, with end-effector controls, ``[ctrl (nu), mocap_pos
         (3 nmocap, m, world), mocap_quat (4 nmocap, w x y z)]``, the layout
         ``mj_setState`` and ``mujoco.rollout`` use, so the plant applies a command
         exactly as the planner's rollouts do.
  output ``joint_positions`` (1 + nj): ``[capture_time_s, q...]``, the newest encoder
         sample (one entry per actuated joint, actuator order); capture time NaN before
         the first sample arrives.
  output ``object_pose`` (1 + 7): ``[capture_time_s, x, y, z, qw, qx, qy, qz]``, the
         newest motion-capture frame of the object's free joint (world frame, m).
  output ``true_state`` (1 + nq + nv): ``[mujoco_time_s, qpos, qvel]`` of the plant,
         ground truth for logs and metrics (not for the controller).

Timing model (all deterministic; nothing depends on this machine's speed)

* Commands are latched with a zero-order hold every ``command_period_s`` (the rate the
  commands are sent at, 3 ms): the value on the input just before the latch time
  ``t_j`` is what arrived during ``[t_j - P, t_j)``. One periodic discrete update per
  latch time catches MuJoCo up: it takes every step whose start time lies in
  ``[t_j - P, t_j)``, each with that held command -- exactly what stepping at ``dt`` with
  the input sampled at each step's start gives for commands that change every ``P``,
  without one Python callback per MuJoCo step. MuJoCo's clock therefore runs at most
  one step ahead of Drake's (by < dt).
* Sensors run on their own clocks (encoders ``encoder_period_s``, mocap
  ``mocap_period_s``). A tick at ``t_e`` samples the newest MuJoCo state with time
  ``<= t_e`` that exists at ``t_e`` and stamps the sample with *that state's* time (its
  capture time), so velocities from differences stay exact. With the defaults (2 ms
  steps, 3 ms latch) an encoder sample holds the step at or before its tick and a mocap
  frame is at most one step older than that. The sample becomes readable at
  ``t_e + latency``. The update at ``t_j`` records every tick in ``[t_j, t_j + P)`` (it
  already holds the states those ticks see). A reader updating at the very instant a
  sample becomes visible sees the previous one (Drake's simultaneous-update rule), so
  the estimator runs a little after the sensor ticks (``StateEstimatorConfig.offset_s``).
* Noise is Gaussian, drawn from a generator seeded by ``(seed, sensor, tick index)``
  (reproducible, independent of evaluation order); a dropped sample is never written,
  so readers keep seeing the previous one and can tell from its capture time.

Determinism / state: the Context holds everything -- MuJoCo's full-physics state plus
``qacc_warmstart`` (so re-stepping from the Context is bit-identical to stepping one
MjData through), the last command applied, and the two sample rings. The ``MjData``
inside the system is scratch, overwritten from the Context at every update.

Commands are clamped to the actuator ranges; a non-finite entry keeps that actuator's
previous command. Mocap entries (``control_spec`` with ``mjSTATE_MOCAP_POS`` /
``mjSTATE_MOCAP_QUAT``, e.g. the arm-hand scene's ``ee_target`` body welded to the palm)
are held the same way, zero-order hold at each latch: a non-finite position entry keeps
its previous value, a quaternion is normalised, and one with a non-finite entry or
(near) zero norm keeps the previous orientation whole. The mocap pose is part of the
held command in the Context (MuJoCo's full-physics state does not include it), and is
written to the MjData before every block of steps. With ``control_spec`` = ctrl only
(the hand scenes) nothing of this runs: the plant is exactly what it was.
"""

import dataclasses
import math

import mujoco
import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem

from primpc_drake.core import config_checks as checks
from primpc_drake.core.mujoco_model import actuator_limits
from primpc_drake.core.quaternions import quat_from_rotvec, quat_mul
from primpc_drake.planning.rollout import FULLPHYSICS, state_slices
from primpc_drake.scenes.cartesian_impedance import CartesianImpedance
from primpc_drake.systems.sampled_signal import SampleRing, ring_capacity

_PHYSICS = FULLPHYSICS | int(mujoco.mjtState.mjSTATE_WARMSTART)
_TOL = 1e-7  # in units of one period: how close to a tick counts as on it

CTRL = int(mujoco.mjtState.mjSTATE_CTRL)
MOCAP_POS = int(mujoco.mjtState.mjSTATE_MOCAP_POS)
MOCAP_QUAT = int(mujoco.mjtState.mjSTATE_MOCAP_QUAT)
COMMAND_SPECS_SUPPORTED = CTRL | MOCAP_POS | MOCAP_QUAT
_QUAT_MIN_NORM = 1e-9


@dataclasses.dataclass(frozen=True)
class CommandLayout:
    """Where each part of a command vector of ``spec`` lies (``mj_setState`` order:
    ctrl, then every mocap body's position, then every mocap body's quaternion)."""

    spec: int
    nu: int
    nmocap: int
    mocap_pos: slice | None  # (3 nmocap) entries, m, world frame
    mocap_quat: slice | None  # (4 nmocap) entries, w x y z

    @property
    def size(self) -> int:
        return self.nu + (3 * self.nmocap if self.mocap_pos else 0) + (4 * self.nmocap if self.mocap_quat else 0)

    @property
    def has_mocap(self) -> bool:
        return self.spec != CTRL

    def position_starts(self) -> tuple[int, ...]:
        """Index of the first entry of each mocap position (x y z) in the vector."""
        if self.mocap_pos is None:
            return ()
        return tuple(range(self.mocap_pos.start, self.mocap_pos.stop, 3))

    def quaternion_starts(self) -> tuple[int, ...]:
        """Index of the first entry of each unit quaternion in the vector."""
        if self.mocap_quat is None:
            return ()
        return tuple(range(self.mocap_quat.start, self.mocap_quat.stop, 4))


def command_layout(model: mujoco.MjModel, control_spec: int = CTRL) -> CommandLayout:
    """The layout of a ``control_spec`` command for ``model``: actuator ctrl always,
    optionally the mocap bodies' positions and/or quaternions (nothing else)."""
    spec = int(control_spec)
    if not spec & CTRL or spec & ~COMMAND_SPECS_SUPPORTED:
        raise ValueError(
            f"control_spec {spec} must hold mjSTATE_CTRL and otherwise only mjSTATE_MOCAP_POS / "
            f"mjSTATE_MOCAP_QUAT ({COMMAND_SPECS_SUPPORTED} in all)"
        )
    if spec != CTRL and model.nmocap < 1:
        raise ValueError(f"control_spec {spec} carries mocap controls but the model has no mocap body")
    nu, nm = model.nu, model.nmocap
    pos = slice(nu, nu + 3 * nm) if spec & MOCAP_POS else None
    start = nu + (3 * nm if pos else 0)
    quat = slice(start, start + 4 * nm) if spec & MOCAP_QUAT else None
    layout = CommandLayout(spec, nu, nm, pos, quat)
    assert layout.size == mujoco.mj_stateSize(model, spec)
    return layout


def normalise_quaternions(command: np.ndarray, starts: tuple[int, ...], previous: np.ndarray) -> bool:
    """Normalise each quaternion ``command[i:i+4]`` (i in ``starts``) in place; one that is
    not finite or has (near) zero norm is replaced by ``previous[i:i+4]`` (return False
    if any was)."""
    ok = True
    for i in starts:
        q = command[i : i + 4]
        norm = math.sqrt(float(q @ q)) if np.isfinite(q).all() else math.nan
        if norm > _QUAT_MIN_NORM:
            q /= norm
        else:
            q[:] = previous[i : i + 4]
            ok = False
    return ok


@dataclasses.dataclass
class PlantSensorsConfig(checks.Config):
    """Encoder and motion-capture models. Periods/latencies in s, noise std in rad / m.
    The defaults are perfect sensing; :data:`REALISTIC_SENSING` is an OptiTrack + Allegro
    v4 setup (docs/results.md), what every evaluation campaign runs."""

    encoder_period_s: float = 0.003
    mocap_period_s: float = 0.01
    encoder_latency_s: float = 0.0
    mocap_latency_s: float = 0.0
    encoder_noise_rad: float = 0.0
    mocap_position_noise_m: float = 0.0
    mocap_orientation_noise_rad: float = 0.0  # std of each rotation-vector component
    encoder_dropout_probability: float = 0.0
    mocap_dropout_probability: float = 0.0

    def check(self) -> None:
        checks.positive(self, "encoder_period_s", "mocap_period_s")
        checks.non_negative(
            self,
            "encoder_latency_s",
            "mocap_latency_s",
            "encoder_noise_rad",
            "mocap_position_noise_m",
            "mocap_orientation_noise_rad",
        )
        checks.probability(self, "encoder_dropout_probability", "mocap_dropout_probability")
        for name, high in SENSOR_BOUNDS.items():
            if float(getattr(self, name)) > high:
                raise ValueError(f"PlantSensorsConfig.{name} must be <= {high:g}, got {getattr(self, name)!r}")


# Upper bounds of the sensor models (units in the names). Latency: a pose a second old
# steers nothing (the OptiTrack's is ~8 ms, the hand's status ~2 ms), and each sample in
# flight holds a ring row. Noise std: 0.1 rad of encoder noise is 6 deg on joints that
# span ~1.6 rad; 1 cm of mocap noise is a quarter of the 40 mm prism, 0.5 rad (29 deg)
# half the 60 deg between its faces -- beyond these a sensor measures nothing.
SENSOR_BOUNDS = {
    "encoder_latency_s": 1.0,
    "mocap_latency_s": 1.0,
    "encoder_noise_rad": 0.1,
    "mocap_position_noise_m": 0.01,
    "mocap_orientation_noise_rad": 0.5,
}


# Sensors as the simulation knows them: no latency, noise or lost frames (the default).
PERFECT_SENSING = PlantSensorsConfig()
# An OptiTrack + Allegro v4 setup (docs/results.md): encoders at the hand's 333 Hz
# status rate, 2 ms late, 0.002 rad noise, 0.2 % of frames lost; motion capture at
# 120 Hz, 8 ms late, 0.3 mm / 0.005 rad noise, 5 % of frames lost (fingers hiding
# markers). The campaigns' ``base.plant.sensors`` spell it out.
REALISTIC_SENSING = PlantSensorsConfig(
    mocap_period_s=0.008333,
    encoder_latency_s=0.002,
    mocap_latency_s=0.008,
    encoder_noise_rad=0.002,
    mocap_position_noise_m=0.0003,
    mocap_orientation_noise_rad=0.005,
    encoder_dropout_probability=0.002,
    mocap_dropout_probability=0.05,
)


@dataclasses.dataclass
class MujocoPlantConfig(checks.Config):
    """``command_period_s``: the zero-order-hold latch period of the input (>= the
    model's timestep); ``object_joint``: the free joint mocap observes."""

    command_period_s: float = 0.003
    object_joint: str = "object_free"
    sensors: PlantSensorsConfig = dataclasses.field(default_factory=PlantSensorsConfig)
    seed: int = 0

    def check(self) -> None:
        checks.positive(self, "command_period_s")
        checks.integer(self, "seed", 0)


def actuated_joints(model: mujoco.MjModel) -> tuple[np.ndarray, np.ndarray]:
    """(qpos addresses, dof addresses) of the joints the actuators drive, actuator order.

    Every actuator must drive a hinge or slide joint (one qpos, one dof) -- true of the
    hand and arm-hand scenes; an encoder measures exactly those joints.
    """
    qadr, dadr = [], []
    for i in range(model.nu):
        name = model.actuator(i).name or str(i)
        if int(model.actuator_trntype[i]) != int(mujoco.mjtTrn.mjTRN_JOINT):
            raise ValueError(f"actuator {name!r} does not drive a joint; encoders cannot measure it")
        joint = int(model.actuator_trnid[i, 0])
        if int(model.jnt_type[joint]) not in (int(mujoco.mjtJoint.mjJNT_HINGE), int(mujoco.mjtJoint.mjJNT_SLIDE)):
            raise ValueError(f"actuator {name!r} drives a joint with more than one DoF")
        qadr.append(int(model.jnt_qposadr[joint]))
        dadr.append(int(model.jnt_dofadr[joint]))
    return np.array(qadr), np.array(dadr)


def free_joint_addresses(model: mujoco.MjModel, joint_name: str) -> tuple[int, int]:
    """(qpos address, dof address) of the named free joint."""
    try:
        joint = model.joint(joint_name)
    except KeyError:
        raise ValueError(f"model has no joint named {joint_name!r} (the object's free joint)") from None
    if int(model.jnt_type[joint.id]) != int(mujoco.mjtJoint.mjJNT_FREE):
        raise ValueError(f"joint {joint_name!r} is not a free joint")
    return int(joint.qposadr[0]), int(joint.dofadr[0])


def ctrl_limits(model: mujoco.MjModel, control_spec: int = CTRL) -> tuple[np.ndarray, np.ndarray]:
    """(low, high) of a ``control_spec`` command: actuator ranges (unlimited actuators
    get (-inf, inf)); mocap entries are unbounded here (-inf, inf): quaternions are
    normalised instead, and the workspace box belongs to the action space."""
    low, high = actuator_limits(model)
    extra = command_layout(model, control_spec).size - model.nu
    if extra:
        low, high = np.concatenate((low, np.full(extra, -np.inf))), np.concatenate((high, np.full(extra, np.inf)))
    return low, high


class MujocoPlant(LeafSystem):
    """MuJoCo plant stand-in (see the module docstring for ports and timing).

    Args:
      model: the plant's MuJoCo model (its own timestep; perturbed if running mismatch).
        The system keeps a reference; do not change its sizes afterwards.
      config: latch period, sensors, seed.
      keyframe: the default state and initial command (empty: qpos0, ctrl 0; the mocap
        part: the keyframe's mocap pose, or the bodies' defaults).
      control_spec: the layout of the ``joint_command`` input (:func:`command_layout`):
        ``mjSTATE_CTRL`` (default, the hand scenes), or with the mocap pose of the
        model's mocap bodies (the arm-hand action space's ``control_spec``).
      arm: a joint-level arm (``scenes.cartesian_impedance``; needs mocap position and
        quaternion in ``control_spec`` and one mocap body): the commanded mocap pose is
        then the *desired end-effector pose* of the Franka's Cartesian impedance law,
        which sets the arm actuators' ctrl (joint torques) before every MuJoCo step
        (``mj_step1`` -> law -> ``mj_step2``, i.e. at the model's timestep: give the model
        the law's ``period_s``, 1 ms). The arm entries of the command are ignored; the
        law's state (desired pose, last torque) is part of the Context.
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        config: MujocoPlantConfig = MujocoPlantConfig(),
        keyframe: str = "",
        control_spec: int = CTRL,
        arm: CartesianImpedance | None = None,
    ) -> None:
        super().__init__()
        self._model = model
        self._arm = arm
        self._config = config
        self._keyframe = keyframe
        self._layout = command_layout(model, control_spec)
        self._spec = self._layout.spec
        self._mocap = self._layout.has_mocap
        self._quat_starts = self._layout.quaternion_starts()
        ncontrol = self._layout.size
        self._dt = float(model.opt.timestep)
        period = float(config.command_period_s)
        if period < self._dt * (1 - _TOL):
            raise ValueError(
                f"MujocoPlantConfig.command_period_s={period} is shorter than the model timestep {self._dt}; "
                "latch commands at most once per step"
            )
        self._period = period
        if arm is not None:
            spec = int(control_spec)
            if not (spec & MOCAP_POS and spec & MOCAP_QUAT) or model.nmocap != 1:
                raise ValueError("a joint-level arm needs one mocap body and its position and quaternion commanded")
            if abs(arm.config.period_s - self._dt) > _TOL * self._dt:
                raise ValueError(
                    f"the arm's impedance law runs every {arm.config.period_s} s but the plant model steps "
                    f"{self._dt} s; build the plant model at the law's period"
                )
        self._data = mujoco.MjData(model)
        self._qpos_view, self._ctrl = self._data.qpos, self._data.ctrl  # views into the MjData
        self._joint_qadr, _ = actuated_joints(model)
        # A slice is cheaper than fancy indexing when the joints are contiguous (they are
        # in the hand scene: qpos[7:23]).
        q = self._joint_qadr
        contiguous = q.size and np.array_equal(q, np.arange(q[0], q[0] + q.size))
        self._joint_slice = slice(int(q[0]), int(q[0]) + q.size) if contiguous else q
        self._object_qadr, _ = free_joint_addresses(model, config.object_joint)
        self._low, self._high = ctrl_limits(model, self._spec)
        self._nphys = mujoco.mj_stateSize(model, _PHYSICS)
        slices = state_slices(model, FULLPHYSICS)
        self._time_i = slices["time"].start
        self._qpos = slices["qpos"]
        self._qvel = slices["qvel"]

        sensors = config.sensors
        self._enc_period, self._moc_period = float(sensors.encoder_period_s), float(sensors.mocap_period_s)
        self._enc_latency, self._moc_latency = float(sensors.encoder_latency_s), float(sensors.mocap_latency_s)
        lookahead = period + self._dt
        self._enc_ring = SampleRing(model.nu, ring_capacity(self._enc_latency, self._enc_period, lookahead))
        self._moc_ring = SampleRing(7, ring_capacity(self._moc_latency, self._moc_period, lookahead))
        self._enc_noisy = sensors.encoder_noise_rad > 0 or sensors.encoder_dropout_probability > 0
        self._moc_noisy = (
            sensors.mocap_position_noise_m > 0
            or sensors.mocap_orientation_noise_rad > 0
            or sensors.mocap_dropout_probability > 0
        )

        self._command = self.DeclareVectorInputPort("joint_command", ncontrol)
        self._ncontrol = ncontrol
        default_physics = np.concatenate((self.initial_physics_state(), self._initial_ctrl(), self._initial_arm()))
        self._physics_group = self.DeclareDiscreteState(BasicVector(default_physics))
        self._enc_group = self.DeclareDiscreteState(BasicVector(self._enc_ring.empty()))
        self._moc_group = self.DeclareDiscreteState(BasicVector(self._moc_ring.empty()))
        assert (self._physics_group, self._enc_group, self._moc_group) == (0, 1, 2)  # _advance relies on it
        self.DeclarePeriodicDiscreteUpdateEvent(period, 0.0, self._advance)

        physics_ticket = {self.discrete_state_ticket(self._physics_group)}
        self.DeclareVectorOutputPort(
            "joint_positions",
            1 + model.nu,
            self._calc_encoders,
            {self.time_ticket(), self.discrete_state_ticket(self._enc_group)},
        )
        self.DeclareVectorOutputPort(
            "object_pose", 8, self._calc_mocap, {self.time_ticket(), self.discrete_state_ticket(self._moc_group)}
        )
        self.DeclareVectorOutputPort("true_state", 1 + model.nq + model.nv, self._calc_true_state, physics_ticket)

    # -- construction helpers ----------------------------------------------------------
    @property
    def model(self) -> mujoco.MjModel:
        return self._model

    @property
    def config(self) -> MujocoPlantConfig:
        return self._config

    @property
    def command_layout(self) -> CommandLayout:
        return self._layout

    def held_command(self, context) -> np.ndarray:
        """(ncontrol,) the command the plant applies now (clamped; normalised
        quaternions), from its own Context."""
        return context.get_discrete_state(self._physics_group).get_value()[self._nphys :][: self._ncontrol].copy()

    def arm_state(self, context) -> np.ndarray:
        """The impedance law's state (desired position, quaternion, last torques sent, Nm)
        from the plant's Context; empty without a joint-level arm."""
        return context.get_discrete_state(self._physics_group).get_value()[self._nphys + self._ncontrol :].copy()

    def _initial_arm(self, data: mujoco.MjData | None = None) -> np.ndarray:
        """The law's state holding the arm where ``data`` (default: the default state) has it."""
        if self._arm is None:
            return np.zeros(0)
        if data is None:
            data = mujoco.MjData(self._model)
            self._reset_data(data)
        mujoco.mj_forward(self._model, data)
        return self._arm.initial_state(data)

    def _arm_step(self, held: np.ndarray, arm_state: np.ndarray, model: mujoco.MjModel, data: mujoco.MjData) -> None:
        """One MuJoCo step with the impedance law's torques on the arm (see the class doc)."""
        mujoco.mj_step1(model, data)
        layout = self._layout
        tau = self._arm.torques(data, held[layout.mocap_pos], held[layout.mocap_quat], arm_state)
        data.ctrl[self._arm.actuators] = tau
        mujoco.mj_step2(model, data)

    def _reset_data(self, data: mujoco.MjData) -> None:
        if self._keyframe:
            try:
                key = self._model.key(self._keyframe).id
            except KeyError:
                raise ValueError(f"plant model has no keyframe {self._keyframe!r}") from None
            mujoco.mj_resetDataKeyframe(self._model, data, key)
        else:
            mujoco.mj_resetData(self._model, data)

    def initial_physics_state(self) -> np.ndarray:
        """Full-physics + warmstart vector of the default state (keyframe or qpos0)."""
        data = mujoco.MjData(self._model)
        self._reset_data(data)
        state = np.empty(self._nphys)
        mujoco.mj_getState(self._model, data, state, _PHYSICS)
        return state

    def _initial_ctrl(self) -> np.ndarray:
        """The initial held command: the keyframe's ctrl (clamped), and its mocap pose."""
        data = mujoco.MjData(self._model)
        self._reset_data(data)
        if not self._mocap:
            return np.clip(data.ctrl, self._low, self._high)
        command = np.empty(self._layout.size)
        mujoco.mj_getState(self._model, data, command, self._spec)
        return self._clean(command, command)

    def _clean(self, command: np.ndarray, held: np.ndarray) -> np.ndarray:
        """A mocap-layout command made safe to apply: non-finite entries keep ``held``'s,
        quaternions normalised (or ``held``'s), ctrl clamped."""
        command = np.array(command, dtype=float, copy=True)
        normalise_quaternions(command, self._quat_starts, held)  # first: a quaternion is kept whole
        command = np.where(np.isfinite(command), command, held)
        return np.minimum(np.maximum(command, self._low), self._high)

    def set_state(
        self,
        context,
        qpos: np.ndarray,
        qvel: np.ndarray | None = None,
        ctrl: np.ndarray | None = None,
        time_s: float | None = None,
    ) -> None:
        """Overwrite the plant's state in ``context`` (its own Context): positions,
        velocities (default 0), the held command (default: keep; with mocap controls
        either a whole command or the nu ctrl entries alone, keeping the mocap pose) and
        MuJoCo's clock (default: the context's time). Sample rings are cleared."""
        data = mujoco.MjData(self._model)
        self._reset_data(data)
        data.qpos[:] = qpos
        data.qvel[:] = 0.0 if qvel is None else qvel
        data.time = context.get_time() if time_s is None else time_s
        state = np.empty(self._nphys)
        mujoco.mj_getState(self._model, data, state, _PHYSICS)
        vector = context.get_mutable_discrete_state(self._physics_group)
        old_ctrl = vector.get_value()[self._nphys :][: self._ncontrol].copy()
        if ctrl is None:
            new_ctrl = old_ctrl
        elif self._mocap:  # a full command, or ctrl alone (the mocap pose kept)
            ctrl = np.asarray(ctrl, dtype=float)
            full = np.concatenate((ctrl, old_ctrl[ctrl.size :])) if ctrl.size == self._model.nu else ctrl
            new_ctrl = self._clean(full, old_ctrl)
        else:
            new_ctrl = np.clip(ctrl, self._low, self._high)
        vector.SetFromVector(np.concatenate((state, new_ctrl, self._initial_arm(data))))
        context.get_mutable_discrete_state(self._enc_group).SetFromVector(self._enc_ring.empty())
        context.get_mutable_discrete_state(self._moc_group).SetFromVector(self._moc_ring.empty())

    # -- the update ----------------------------------------------------------------------
    # Written for speed: it runs every command period, and its Python overhead is the
    # diagram's overhead over bare MuJoCo (see bench/diagram_bench.py).
    def _advance(self, context, discrete_state) -> None:
        model, data, nphys = self._model, self._data, self._nphys
        now = context.get_time()
        physics = discrete_state.get_mutable_value(0)
        mujoco.mj_setState(model, data, physics[:nphys], _PHYSICS)
        held = physics[nphys : nphys + self._ncontrol]
        command = self._command.Eval(context)
        if self._mocap:
            # ctrl, mocap pos, mocap quat: as mujoco.rollout applies the twin's controls.
            held[:] = self._clean(command, held)
            mujoco.mj_setState(model, data, held, self._spec)
        else:
            if not math.isfinite(command.sum()):  # NaN/inf anywhere (rare): keep those entries
                command = np.where(np.isfinite(command), command, held)
            np.minimum(np.maximum(command, self._low), self._high, out=held)
            self._ctrl[:] = held

        # Steps whose start time k*dt lies in [now - P, now): all k < now/dt.
        dt = self._dt
        steps = math.ceil(now / dt - _TOL) - round(data.time / dt)
        qpos = self._qpos_view
        prev_qpos, prev_time = qpos, data.time  # with no step in this block: the current state
        step = mujoco.mj_step
        if self._arm is not None:

            def step(model, data, held=held, arm=physics[nphys + self._ncontrol :]):
                self._arm_step(held, arm, model, data)

        for _ in range(steps - 1):
            step(model, data)
        if steps > 0:
            prev_qpos, prev_time = qpos.copy(), data.time
            step(model, data)
        mujoco.mj_getState(model, data, physics[:nphys], _PHYSICS)

        # Sensor ticks in [now, now + P): each sees the newest state with time <= tick,
        # stamped with that state's time.
        newest, newest_time = data.time - 1e-9, data.time
        end = now + self._period
        for period, ring_index, record in (
            (self._enc_period, 1, self._record_encoder),
            (self._moc_period, 2, self._record_mocap),
        ):
            k = math.ceil(now / period - _TOL)
            if k * period >= end - _TOL * period:
                continue
            ring = discrete_state.get_mutable_value(ring_index)
            while k * period < end - _TOL * period:
                tick = k * period
                if tick >= newest:
                    record(ring, k, tick, newest_time, qpos)
                else:
                    record(ring, k, tick, prev_time, prev_qpos)
                k += 1

    def _rng(self, stream: int, tick: int) -> np.random.Generator:
        return np.random.default_rng([self._config.seed, stream, tick])

    def _record_encoder(self, ring: np.ndarray, k: int, tick: float, state_time: float, qpos: np.ndarray) -> None:
        values = qpos[self._joint_slice]
        if self._enc_noisy:
            sensors = self._config.sensors
            rng = self._rng(1, k)
            if rng.random() < sensors.encoder_dropout_probability:
                return
            values = values + rng.normal(0.0, sensors.encoder_noise_rad, values.shape)
        self._enc_ring.push(ring, state_time, tick + self._enc_latency, values)

    def _record_mocap(self, ring: np.ndarray, k: int, tick: float, state_time: float, qpos: np.ndarray) -> None:
        a = self._object_qadr
        values = qpos[a : a + 7].copy()
        if self._moc_noisy:
            sensors = self._config.sensors
            rng = self._rng(2, k)
            if rng.random() < sensors.mocap_dropout_probability:
                return
            values[:3] += rng.normal(0.0, sensors.mocap_position_noise_m, 3)
            if sensors.mocap_orientation_noise_rad > 0:
                # A small world-frame rotation applied on top of the true orientation.
                noise = quat_from_rotvec(rng.normal(0.0, sensors.mocap_orientation_noise_rad, 3))
                values[3:] = quat_mul(noise, values[3:])
        self._moc_ring.push(ring, state_time, tick + self._moc_latency, values)

    # -- outputs ---------------------------------------------------------------------------
    def _calc_encoders(self, context, output) -> None:
        out = output.get_mutable_value()
        self._enc_ring.read(context.get_discrete_state(self._enc_group).get_value(), context.get_time(), out)

    def _calc_mocap(self, context, output) -> None:
        out = output.get_mutable_value()
        self._moc_ring.read(context.get_discrete_state(self._moc_group).get_value(), context.get_time(), out)

    def _calc_true_state(self, context, output) -> None:
        physics = context.get_discrete_state(self._physics_group).get_value()
        out = output.get_mutable_value()
        out[0] = physics[self._time_i]
        nq = self._model.nq
        out[1 : 1 + nq] = physics[self._qpos]
        out[1 + nq :] = physics[self._qvel]
