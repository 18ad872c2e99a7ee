"""The object pose from the motion-capture process as a typed Drake port.

:class:`ObjectPoseReceiver`: ``lcmt_viewer_draw`` (abstract, from an
``LcmSubscriberSystem`` on ``OBJECT_POSE``, published by ``primpc driver mocap``) ->
``object_pose`` ``[capture_time_s, x, y, z, qw, qx, qy, qz]``, the port layout of
``MujocoPlant`` and ``PoseSourceSystem``, so the controller subdiagram is unchanged.
Latched every ``period_s``; a message's ``timestamp`` (host monotonic us, reception at
the mocap process) becomes Drake time through the diagram's ``HostClockMap``. Until a
message with the body arrives the capture time is NaN (the estimator waits for it); a
message without it (or with a broken pose) is counted and ignored.
"""

from __future__ import annotations

import math

import numpy as np
from drake import lcmt_viewer_draw
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import BasicVector, EventStatus, LeafSystem

from primpc_drake.hardware.mocap.lcm_driver import decode_pose_message
from primpc_drake.systems.allegro_lcm import HostClockMap


class ObjectPoseReceiver(LeafSystem):
    def __init__(self, clock_map: HostClockMap, body_name: str = "object", period_s: float = 0.003, initial_pose=None):
        super().__init__()
        if not period_s > 0:
            raise ValueError(f"ObjectPoseReceiver: period_s must be > 0, got {period_s}")
        self._map = clock_map
        self._body = body_name
        pose0 = np.array([0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0]) if initial_pose is None else np.asarray(initial_pose)
        self._msg_in = self.DeclareAbstractInputPort("lcmt_viewer_draw", AbstractValue.Make(lcmt_viewer_draw()))
        self._pose = self.DeclareDiscreteState(BasicVector(np.concatenate(([math.nan], pose0))))
        # [last timestamp seen (us), poses taken, messages without the body]
        self._seen = self.DeclareDiscreteState(BasicVector([-1.0, 0.0, 0.0]))
        self.DeclareStateOutputPort("object_pose", self._pose)
        self.DeclarePeriodicUnrestrictedUpdateEvent(period_s, 0.0, self._update)

    def counts(self, context) -> dict[str, int]:
        seen = context.get_discrete_state(self._seen).get_value()
        return {"poses": int(seen[1]), "without_body": int(seen[2])}

    def _update(self, context, state):
        msg = self._msg_in.Eval(context)
        discrete = state.get_mutable_discrete_state()
        seen = discrete.get_mutable_vector(self._seen).get_mutable_value()
        if msg.timestamp == seen[0] or msg.num_links == 0:
            return EventStatus.Succeeded()  # nothing new (or nothing yet)
        seen[0] = msg.timestamp
        found = decode_pose_message(msg, self._body)
        if found is None:
            seen[2] += 1
            return EventStatus.Succeeded()
        position, quat, stamp_s = found
        pose = discrete.get_mutable_vector(self._pose).get_mutable_value()
        pose[0] = stamp_s - self._map.ensure(context.get_time())
        pose[1:4], pose[4:8] = position, quat
        seen[1] += 1
        return EventStatus.Succeeded()
