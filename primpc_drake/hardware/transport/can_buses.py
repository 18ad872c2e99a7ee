"""A python-can ``udp_multicast`` bus that does not hand a node its own frames back.

python-can's ``udp_multicast`` delivers every datagram of the group to every socket on
the host, the sender's included (its ``receive_own_messages=False`` is not implemented
for loopback). On a real CAN bus a node does not receive its own frames, and the driver
counts unexpected frames as malformed and spends time on them, so this wrapper tags
each sent frame's ``channel`` field (carried in the datagram) with a per-bus token and
drops received frames carrying that token. Everything else passes through.

:func:`claim_emulated_bus`: one emulated hand per such bus. python-can's sockets share
the port (SO_REUSEADDR), so a second emulator on it would go unnoticed and both would
answer the driver; the claim is a named socket the second one cannot take.
"""

from __future__ import annotations

import itertools
import os
import socket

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


def claim_emulated_bus(group: str, port: int) -> socket.socket:
    """Hold ``group:port`` for this process's emulated hand (Linux abstract socket: freed
    when the process ends, however it ends). Close it to release. RuntimeError naming the
    port when another process holds it."""
    claim = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
    try:
        claim.bind(f"\0primpc-emulated-can-{group}-{port}")
    except OSError:
        claim.close()
        raise RuntimeError(
            f"--can-port {port}: the emulated CAN bus {group}:{port} is in use by another `primpc driver emulator` "
            "(two hands on one bus); pick another port or stop that one"
        ) from None
    return claim
