"""Plan -> commands at 333 Hz: samples the current plan at each 3 ms tick.

Ports
  input  ``plan`` (abstract ``PlanMessage``): the newest published plan.
  output ``joint_command`` (ncontrol): the command of the latest tick, clamped to
         ``ctrl_low``..``ctrl_high`` and always finite. ncontrol is the action space's
         control vector: the actuator targets (nu), plus -- for an action space with
         end-effector controls such as ``ArmHandSpace`` -- the mocap pose ``[pos (3),
         quat (4)]``, whose position bounds are the action space's workspace box and
         whose quaternions (``quaternion_starts``) are normalised to unit length and
         kept in the previous command's hemisphere (q and -q are one rotation; the
         action space's canonical ``w >= 0`` would make the stream jump where w
         changes sign, and at the first plan after a ``w < 0`` initial command).
  output ``status`` (3): ``[holding, plan_index, plan_state_time_s]`` -- holding is 1.0
         while the source holds its last safe command (stale or unusable plan); the
         other two identify the plan the last tick used.

Each periodic update (``period_s``, 3 ms) reads the plan input and

* if the plan covers the tick (``tick <= plan.end_time_s``, i.e. it is not older than
  its horizon): commands ``clip(plan.controls(tick))``; a new plan on the input is
  used from the first tick at or after it appears, with no blending (the planner's
  warm start makes consecutive plans agree near "now") -- except that end-effector pose
  entries are rate limited (``ee_max_speed_m_s``, ``ee_max_angular_speed_rad_s``):
  consecutive arm-hand plans can disagree by centimetres;
* otherwise -- the plan has run out, or its command is not finite (or has a quaternion
  of zero norm) -- repeats the last command it sent and raises ``holding``: the last
  command was safe when sent, and replaying an expired spline's end would be a guess.

The output is discrete state, so downstream updates at the same instant see the
previous tick's command (Drake's zero-order-hold semantics, like ``ZeroOrderHold``).

Speed: a plan is decoded for a window of ticks at a time (256 ticks, more than a 0.5 s
horizon) in one batched ``Plan.controls`` call; each tick then copies one row. The
table is a cache keyed by the plan message, a pure function of the input, so it does
not affect results.
"""

import dataclasses
import math

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import BasicVector, LeafSystem

from primpc_drake.core import config_checks as checks
from primpc_drake.core.quaternions import quat_conj, quat_from_rotvec, quat_mul, rotvec_from_quat
from primpc_drake.systems.plan_message import PlanMessage

_TICK_TOL = 1e-6  # in ticks
_QUAT_MIN_NORM = 1e-9


@dataclasses.dataclass
class SplineTrajectorySourceConfig(checks.Config):
    """``period_s``: command period (3 ms = the Allegro's 333 Hz).

    ``ee_max_speed_m_s`` / ``ee_max_angular_speed_rad_s``: the fastest an end-effector
    pose command may move (default: the Franka's Cartesian limits, 1.7 m/s and 2.5 rad/s);
    only commands with end-effector entries (``position_starts`` / ``quaternion_starts``)
    are limited. A new plan whose target starts centimetres away from the last command
    would otherwise be a step the arm cannot follow (the Franka adapter refuses steps
    over 10 cm; the simulated weld would yank the hand there in one tick). The planner's
    twin does not model the limit: it only bites on such switches and on plans faster
    than the arm can move.
    """

    period_s: float = 0.003
    ee_max_speed_m_s: float = 1.7
    ee_max_angular_speed_rad_s: float = 2.5

    def check(self) -> None:
        checks.positive(self, "period_s", "ee_max_speed_m_s", "ee_max_angular_speed_rad_s")


class _CommandTable:
    """Commands of one plan at the source ticks it covers, decoded a window at a time
    (a plan can span far more ticks than one horizon, e.g. the hold plan of timing off)."""

    WINDOW_TICKS = 256

    def __init__(
        self,
        message: PlanMessage,
        period_s: float,
        low: np.ndarray,
        high: np.ndarray,
        quaternion_starts: tuple[int, ...] = (),
    ) -> None:
        plan = message.plan
        self.message = message  # keeps the key alive, so its id cannot be reused
        self.period_s = period_s
        self.low, self.high = low, high
        self.quaternion_starts = quaternion_starts
        self.first = int(math.ceil(plan.start_time_s / period_s - _TICK_TOL))
        self.last = int(math.floor(plan.end_time_s / period_s + _TICK_TOL))
        self.start = 0
        self.rows: list[np.ndarray | None] = []  # None: not finite

    def command(self, tick: int) -> np.ndarray | None:
        """The clamped command at ``tick`` (first <= tick <= last), None if not finite."""
        row = tick - self.start
        if 0 <= row < len(self.rows):
            return self.rows[row]
        self.start = tick
        ticks = np.arange(tick, min(tick + self.WINDOW_TICKS, self.last + 1)) * self.period_s
        values = self.message.plan.controls(ticks)
        if values.shape[1:] != self.low.shape:
            raise ValueError(f"plan decodes {values.shape[1:]} commands, the source drives {self.low.size}")
        finite = np.isfinite(values).all(axis=1)
        if self.quaternion_starts:
            values, finite = unit_quaternions(values, self.quaternion_starts, finite)
        clamped = np.clip(values, self.low, self.high)
        self.rows = [r if ok else None for r, ok in zip(clamped, finite)]
        return self.rows[0]


def unit_quaternions(values: np.ndarray, starts: tuple[int, ...], usable: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(T, n) commands with each quaternion ``[i:i+4]`` (i in ``starts``) normalised; rows
    whose quaternion is not finite or has (near) zero norm become unusable."""
    values = np.array(values, dtype=float, copy=True)
    usable = usable.copy()
    for i in starts:
        q = values[:, i : i + 4]
        with np.errstate(invalid="ignore"):
            norm = np.linalg.norm(q, axis=1)
        ok = norm > _QUAT_MIN_NORM  # False for NaN
        usable &= ok
        q[ok] /= norm[ok, None]
    return values, usable


def rate_limited(
    command: np.ndarray,
    last: np.ndarray,
    position_starts: tuple[int, ...],
    quaternion_starts: tuple[int, ...],
    max_step_m: float,
    max_step_rad: float,
) -> np.ndarray:
    """``command`` with each position moved at most ``max_step_m`` (straight line) and each
    unit quaternion at most ``max_step_rad`` (along the shortest rotation) from ``last``;
    other entries as given."""
    command = np.array(command, dtype=float, copy=True)
    for i in position_starts:
        step = command[i : i + 3] - last[i : i + 3]
        length = float(np.linalg.norm(step))
        if length > max_step_m:
            command[i : i + 3] = last[i : i + 3] + step * (max_step_m / length)
    for i in quaternion_starts:
        q0 = last[i : i + 4]
        turn = rotvec_from_quat(quat_mul(command[i : i + 4], quat_conj(q0)))  # world frame, rad
        angle = float(np.linalg.norm(turn))
        if angle > max_step_rad:
            q = quat_mul(quat_from_rotvec(turn * (max_step_rad / angle)), q0)
            command[i : i + 4] = q / np.linalg.norm(q)  # unit to the last bit, as the plant latches it
    return command


class SplineTrajectorySource(LeafSystem):
    """Spline trajectory source (see the module docstring).

    Args:
      ctrl_low, ctrl_high: (ncontrol,) bounds the commands are clamped to (actuator
        ranges; for mocap positions the workspace box; for quaternion entries -1..1).
      initial_command: (ncontrol,) the command before the first tick (clamped).
      config: the tick period.
      quaternion_starts: index of the first entry of each unit quaternion (w x y z) in
        the command (``CommandLayout.quaternion_starts()``); normalised before clamping.
        Empty (default): a ctrl-only command, nothing normalised.
      position_starts: index of the first entry of each end-effector position (x y z, m);
        these and the quaternions move at most ``config.ee_max_speed_m_s`` /
        ``ee_max_angular_speed_rad_s`` per second. Empty (default): no rate limit.
    """

    HOLDING, PLAN_INDEX, PLAN_TIME = 0, 1, 2

    def __init__(
        self,
        ctrl_low: np.ndarray,
        ctrl_high: np.ndarray,
        initial_command: np.ndarray,
        config: SplineTrajectorySourceConfig = SplineTrajectorySourceConfig(),
        quaternion_starts: tuple[int, ...] = (),
        position_starts: tuple[int, ...] = (),
        plan_model: PlanMessage | None = None,
    ) -> None:
        super().__init__()
        self._low = np.asarray(ctrl_low, dtype=float).copy()
        self._high = np.asarray(ctrl_high, dtype=float).copy()
        initial = np.asarray(initial_command, dtype=float)
        if self._low.shape != self._high.shape or initial.shape != self._low.shape or self._low.ndim != 1:
            raise ValueError(
                f"ctrl_low, ctrl_high, initial_command must be (ncontrol,) alike, got "
                f"{self._low.shape}, {self._high.shape}, {initial.shape}"
            )
        if not np.all(np.isfinite(initial)):
            raise ValueError("initial_command must be finite")
        self._quat_starts = tuple(int(i) for i in quaternion_starts)
        if any(i < 0 or i + 4 > initial.size for i in self._quat_starts):
            raise ValueError(f"quaternion_starts {self._quat_starts} must index 4 entries within {initial.size}")
        self._pos_starts = tuple(int(i) for i in position_starts)
        if any(i < 0 or i + 3 > initial.size for i in self._pos_starts):
            raise ValueError(f"position_starts {self._pos_starts} must index 3 entries within {initial.size}")
        self._max_step_m = config.ee_max_speed_m_s * config.period_s
        self._max_step_rad = config.ee_max_angular_speed_rad_s * config.period_s
        if self._quat_starts:
            initial, usable = unit_quaternions(initial[None], self._quat_starts, np.ones(1, dtype=bool))
            if not usable[0]:
                raise ValueError("initial_command's quaternions must be nonzero")
            initial = initial[0]
        self._config = config
        self._period = float(config.period_s)
        self._rate = 1.0 / self._period
        self._table: _CommandTable | None = None

        # plan_model: the value the plan port carries (SamplingMpc.plan_model); None only for a
        # source whose plan arrives later, e.g. in tests.
        self._plan = self.DeclareAbstractInputPort("plan", AbstractValue.Make(plan_model))
        self._command_group = self.DeclareDiscreteState(BasicVector(np.clip(initial, self._low, self._high)))
        self._status_group = self.DeclareDiscreteState(BasicVector([0.0, -1.0, math.nan]))
        self.DeclarePeriodicDiscreteUpdateEvent(self._period, 0.0, self._tick)
        self.DeclareStateOutputPort("joint_command", self._command_group)
        self.DeclareStateOutputPort("status", self._status_group)

    @property
    def config(self) -> SplineTrajectorySourceConfig:
        return self._config

    # Runs every 3 ms: kept lean (its Python cost is part of the diagram's overhead).
    def _tick(self, context, discrete_state) -> None:
        message = self._plan.Eval(context)
        table = self._table
        if table is None or table.message is not message:
            if not isinstance(message, PlanMessage):
                discrete_state.get_mutable_value(self._status_group)[0] = 1.0  # no plan yet: hold
                return
            table = self._table = _CommandTable(message, self._period, self._low, self._high, self._quat_starts)
        tick = int(context.get_time() * self._rate + 0.5)
        status = discrete_state.get_mutable_value(self._status_group)
        status[1] = message.index
        status[2] = message.state_time_s
        # A plan that starts after this tick (not produced by SamplingMpc) holds its start.
        command = table.command(tick if tick > table.first else table.first) if tick <= table.last else None
        if command is None:
            status[0] = 1.0  # stale or unusable: keep the last command sent
            return
        out = discrete_state.get_mutable_value(self._command_group)
        if self._quat_starts:  # q and -q are one rotation: stay in the last command's hemisphere
            for i in self._quat_starts:
                if command[i : i + 4] @ out[i : i + 4] < 0.0:
                    command = command.copy()
                    command[i : i + 4] *= -1.0
        if self._pos_starts:
            command = rate_limited(
                command, out, self._pos_starts, self._quat_starts, self._max_step_m, self._max_step_rad
            )
        out[:] = command
        status[0] = 0.0
