"""A python-can ``udp_multicast`` bus that does not hand a node its own frames back.

python-can's ``udp_multicast`` delivers every datagram of the group to every socket on
the host, the sender's included (its ``receive_own_messages=False`` is not implemented
for loopback). On a real CAN bus a node does not receive its own frames, and the driver
counts unexpected frames as malformed and spends time on them, so this wrapper tags
each sent frame's ``channel`` field (carried in the datagram) with a per-bus token and
drops received frames carrying that token. Everything else passes through.
"""

from __future__ import annotations

import itertools
import os

import can

_COUNTER = itertools.count()


class OwnFrameFilteringBus:
    """Proxy of a ``can.BusABC``: ``send`` tags, ``recv`` drops our own tagged frames."""

    def __init__(self, bus: can.BusABC):
        self._bus = bus
        self._token = f"primpc-{os.getpid()}-{next(_COUNTER)}"
        self.own_frames_dropped = 0

    def send(self, msg: can.Message, timeout: float | None = None) -> None:
        msg.channel = self._token
        self._bus.send(msg, timeout)

    def recv(self, timeout: float | None = None) -> can.Message | None:
        while True:
            msg = self._bus.recv(timeout)
            if msg is None or msg.channel != self._token:
                return msg
            self.own_frames_dropped += 1
            timeout = 0.0  # an own frame used up the wait; look once more without blocking

    def shutdown(self) -> None:
        self._bus.shutdown()

    def __getattr__(self, name: str):
        return getattr(self._bus, name)
