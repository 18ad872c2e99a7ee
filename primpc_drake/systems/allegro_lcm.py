"""The hand's LCM messages as typed Drake ports, like Drake's ``AllegroStatusReceiver`` /
``AllegroCommandSender`` (``examples/allegro_hand``), plus the object-pose source as a
system, so the controller subdiagram sees the same ports as with ``MujocoPlant``.

* :class:`AllegroStatusReceiver`: ``lcmt_allegro_status`` (abstract, from an
  ``LcmSubscriberSystem``) -> ``joint_positions`` ``[capture_time_s, q (16)]`` (capture
  time NaN until a message came) and ``driver_link`` ``[status_age_s, messages,
  torque_norm_nm]``. Latched every ``period_s``. Once a status has arrived, none for
  ``status_timeout_s`` ends the simulation (``ReachedTermination``, message naming the
  driver): a faulted driver process exits, the controller stops with it.
* :class:`AllegroCommandSender`: ``joint_command`` (16, rad) + ``joint_positions`` ->
  ``lcmt_allegro_command`` (position mode, for an ``LcmPublisherSystem``) and
  ``sent_command`` (16). For ``ramp_s`` after the first measured posture ``q0`` it sends
  ``q0 + s (command - q0)``, s: 0 -> 1 (no step to the first target); before a posture
  is known it sends nothing the driver accepts (``num_joints = 0``: the driver holds).
* :class:`PoseSourceSystem`: a ``hardware`` pose source (``latest_pose()``) ->
  ``object_pose`` ``[capture_time_s, x, y, z, qw, qx, qy, qz]``.

Clocks: the driver stamps ``utime`` with the host's monotonic clock (us), the pose source
too; :class:`HostClockMap` holds ``offset = host clock - Drake time`` (one for all three
systems; ``sync`` it right after ``Simulator.Initialize``, as
``diagrams.hardware.HardwareDiagram.initialize`` does). Run at real-time rate 1.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable

import numpy as np
from drake import lcmt_allegro_command, lcmt_allegro_status
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import BasicVector, EventStatus, LeafSystem

NUM_JOINTS = 16
DRIVER_LINK_FIELDS = ("status_age_s", "messages", "torque_norm_nm")


class HostClockMap:
    """``offset_s = clock() - Drake time``, shared by the systems of one diagram."""

    def __init__(self, clock: Callable[[], float] = time.monotonic):
        self.clock = clock
        self.offset_s = math.nan

    def sync(self, context_time_s: float) -> None:
        self.offset_s = self.clock() - context_time_s

    def ensure(self, context_time_s: float) -> float:
        if not math.isfinite(self.offset_s):
            self.sync(context_time_s)
        return self.offset_s


class AllegroStatusReceiver(LeafSystem):
    def __init__(
        self,
        clock_map: HostClockMap,
        period_s: float = 0.003,
        status_timeout_s: float = 0.1,
        initial_q: np.ndarray | None = None,
    ):
        super().__init__()
        if not (period_s > 0 and status_timeout_s > period_s):
            raise ValueError(
                f"AllegroStatusReceiver: need status_timeout_s > period_s > 0, got {status_timeout_s}, {period_s}"
            )
        self._map = clock_map
        self._timeout_s = status_timeout_s
        q0 = np.zeros(NUM_JOINTS) if initial_q is None else np.asarray(initial_q, float)
        self._status_in = self.DeclareAbstractInputPort(
            "lcmt_allegro_status", AbstractValue.Make(lcmt_allegro_status())
        )
        self._enc = self.DeclareDiscreteState(BasicVector(np.concatenate(([math.nan], q0))))
        # [last utime seen, messages, Drake time of the last new message, torque norm]
        self._link = self.DeclareDiscreteState(BasicVector([-1.0, 0.0, math.nan, 0.0]))
        self.DeclareStateOutputPort("joint_positions", self._enc)
        self.DeclareVectorOutputPort("driver_link", len(DRIVER_LINK_FIELDS), self._calc_link)
        self.DeclarePeriodicUnrestrictedUpdateEvent(period_s, 0.0, self._update)
        self.message = ""

    def _calc_link(self, context, output) -> None:
        link = context.get_discrete_state(self._link).get_value()
        output.SetFromVector([context.get_time() - link[2], link[1], link[3]])

    def _update(self, context, state):
        now = context.get_time()
        msg = self._status_in.Eval(context)
        discrete = state.get_mutable_discrete_state()
        link = discrete.get_mutable_vector(self._link).get_mutable_value()
        if msg.num_joints == NUM_JOINTS and msg.utime != link[0]:
            offset = self._map.ensure(now)
            enc = discrete.get_mutable_vector(self._enc).get_mutable_value()
            enc[0] = msg.utime * 1e-6 - offset
            enc[1:] = msg.joint_position_measured
            link[0] = msg.utime
            link[1] += 1
            link[2] = now
            link[3] = float(np.linalg.norm(msg.joint_torque_commanded))
        elif link[1] > 0 and now - link[2] > self._timeout_s:
            self.message = (
                f"no ALLEGRO_STATUS for {1e3 * (now - link[2]):.0f} ms (limit {1e3 * self._timeout_s:.0f} ms): "
                "the Allegro driver process stopped or faulted (its output says why); the controller stops"
            )
            return EventStatus.ReachedTermination(self, self.message)
        return EventStatus.Succeeded()


class AllegroCommandSender(LeafSystem):
    def __init__(self, clock_map: HostClockMap, period_s: float = 0.003, ramp_s: float = 0.5):
        super().__init__()
        if not (period_s > 0 and ramp_s >= 0):
            raise ValueError(f"AllegroCommandSender: need period_s > 0 and ramp_s >= 0, got {period_s}, {ramp_s}")
        self._map = clock_map
        self._ramp_s = ramp_s
        self._command = self.DeclareVectorInputPort("joint_command", NUM_JOINTS)
        self._measured = self.DeclareVectorInputPort("joint_positions", 1 + NUM_JOINTS)
        # [have q0, ramp start time, q0 (16), time of the last update] and the target last sent (16)
        self._ramp = self.DeclareDiscreteState(BasicVector(np.zeros(3 + NUM_JOINTS)))
        self._sent = self.DeclareDiscreteState(BasicVector(np.full(NUM_JOINTS, math.nan)))
        self.DeclareStateOutputPort("sent_command", self._sent)
        self.DeclareAbstractOutputPort(
            "lcmt_allegro_command", lambda: AbstractValue.Make(lcmt_allegro_command()), self._calc_message
        )
        self.DeclarePeriodicUnrestrictedUpdateEvent(period_s, 0.0, self._update)

    def _update(self, context, state):
        now = context.get_time()
        discrete = state.get_mutable_discrete_state()
        ramp = discrete.get_mutable_vector(self._ramp).get_mutable_value()
        sent = discrete.get_mutable_vector(self._sent).get_mutable_value()
        if ramp[0] < 0.5:
            measured = self._measured.Eval(context)
            if not math.isfinite(measured[0]):
                return EventStatus.Succeeded()  # no posture yet: send nothing the driver accepts
            ramp[0], ramp[1], ramp[2:-1] = 1.0, now, measured[1:]
            sent[:] = measured[1:]
        ramp[-1] = now
        command = self._command.Eval(context)
        q0 = ramp[2:-1]
        s = 1.0 if self._ramp_s <= 0 else min(1.0, max(0.0, (now - ramp[1]) / self._ramp_s))
        target = command if s >= 1.0 else q0 + s * (command - q0)
        sent[:] = np.where(np.isfinite(target), target, sent)  # a NaN entry keeps its last target
        return EventStatus.Succeeded()

    def _calc_message(self, context, output) -> None:
        msg = lcmt_allegro_command()
        sent = context.get_discrete_state(self._sent).get_value()
        updated_s = context.get_discrete_state(self._ramp).get_value()[-1]  # stamped when computed
        msg.utime = int(round((updated_s + self._map.ensure(context.get_time())) * 1e6))
        if np.all(np.isfinite(sent)):
            msg.num_joints = NUM_JOINTS
            msg.joint_position = [float(v) for v in sent]
        else:
            msg.num_joints = 0
            msg.joint_position = []
        msg.num_torques = 0
        msg.joint_torque = []
        output.set_value(msg)


class PoseSourceSystem(LeafSystem):
    def __init__(self, pose_source, clock_map: HostClockMap, period_s: float = 0.003, initial_pose=None):
        super().__init__()
        self._source = pose_source
        self._map = clock_map
        pose0 = np.array([0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0]) if initial_pose is None else np.asarray(initial_pose)
        self._moc = self.DeclareDiscreteState(BasicVector(np.concatenate(([math.nan], pose0))))
        self.DeclareStateOutputPort("object_pose", self._moc)
        self.DeclarePeriodicUnrestrictedUpdateEvent(period_s, 0.0, self._update)

    @property
    def pose_source(self):
        return self._source

    def _update(self, context, state):
        pose = self._source.latest_pose()
        if pose is not None:
            pos, quat, stamp = pose
            moc = state.get_mutable_discrete_state().get_mutable_vector(self._moc).get_mutable_value()
            capture = stamp - self._map.ensure(context.get_time())
            if capture != moc[0]:
                moc[0], moc[1:4], moc[4:8] = capture, pos, quat
        return EventStatus.Succeeded()
