"""LCM over UDP multicast in plain Python: publish and subscribe, nothing else.

The driver processes speak LCM to the controller (Drake's ``DrakeLcm`` and
``pydrake.systems.lcm``) without importing pydrake: this module implements LCM's
``udpm://`` wire format for short messages (one datagram: big-endian magic
``0x4c433032`` "LC02", a sequence number, the channel name NUL-terminated, the payload),
and refuses messages that would need LCM's fragmented format (> 64 kB; the Allegro and
Panda messages are < 1 kB). Payloads are the ``encode()`` of Drake's ``lcmt_*`` types
(``from drake import lcmt_allegro_status``), which already carry their fingerprints.

Default URL = Drake's: ``udpm://239.255.76.67:7667?ttl=0`` (ttl 0: this host only).
"""

from __future__ import annotations

import select
import socket
import struct
from collections.abc import Callable

from primpc_drake.hardware.transport.addresses import LcmUrl, parse_lcm_url

DEFAULT_LCM_URL = "udpm://239.255.76.67:7667?ttl=0"
_MAGIC_SHORT = 0x4C433032
_HEADER = struct.Struct(">II")
MAX_SHORT_MESSAGE_BYTES = 65_499  # lcm_udpm.c: a UDP datagram minus IP/UDP headers


def check_lcm_url(owner: object, name: str = "lcm_url") -> None:
    """A config's LCM URL field parses (one-line error naming ``Class.field`` otherwise)."""
    parse_lcm_url(getattr(owner, name), f"{type(owner).__name__}.{name}")


__all__ = ["DEFAULT_LCM_URL", "LcmUdp", "LcmUrl", "check_lcm_url", "parse_lcm_url"]


class LcmUdp:
    """One LCM endpoint: ``publish(channel, bytes)``, ``subscribe(channel, handler)``,
    ``handle(timeout_s)`` (dispatch what arrived, waiting up to ``timeout_s``), ``close()``.

    Handlers get ``(channel, payload bytes)``. Not thread-safe: one thread handles.
    """

    def __init__(self, url: str = DEFAULT_LCM_URL):
        self.url = parse_lcm_url(url)
        self._seqno = 0
        self._handlers: dict[str, list[Callable[[str, bytes], None]]] = {}
        self.received = 0
        self.malformed = 0
        self.published = 0
        self._tx = socket.socket(socket.AF_INET, socket.SOCK_DGRAM, socket.IPPROTO_UDP)
        self._tx.setsockopt(socket.IPPROTO_IP, socket.IP_MULTICAST_TTL, self.url.ttl)
        self._tx.setsockopt(socket.IPPROTO_IP, socket.IP_MULTICAST_LOOP, 1)
        self._rx: socket.socket | None = None

    def _open_rx(self) -> socket.socket:
        if self._rx is None:
            rx = socket.socket(socket.AF_INET, socket.SOCK_DGRAM, socket.IPPROTO_UDP)
            rx.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
            if hasattr(socket, "SO_REUSEPORT"):
                rx.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEPORT, 1)
            rx.bind(("", self.url.port))
            membership = struct.pack("4s4s", socket.inet_aton(self.url.group), socket.inet_aton("0.0.0.0"))
            rx.setsockopt(socket.IPPROTO_IP, socket.IP_ADD_MEMBERSHIP, membership)
            rx.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 1 << 21)
            rx.setblocking(False)
            self._rx = rx
        return self._rx

    def fileno(self) -> int:
        return self._open_rx().fileno()

    def publish(self, channel: str, payload: bytes) -> None:
        name = channel.encode("utf-8")
        datagram = _HEADER.pack(_MAGIC_SHORT, self._seqno & 0xFFFFFFFF) + name + b"\0" + payload
        if len(datagram) > MAX_SHORT_MESSAGE_BYTES:
            raise ValueError(f"LCM message on {channel!r} is {len(payload)} B: too big for one datagram")
        self._seqno += 1
        self._tx.sendto(datagram, (self.url.group, self.url.port))
        self.published += 1

    def subscribe(self, channel: str, handler: Callable[[str, bytes], None]) -> None:
        self._open_rx()
        self._handlers.setdefault(channel, []).append(handler)

    def handle(self, timeout_s: float = 0.0, max_datagrams: int | None = None) -> int:
        """Dispatch the datagrams waiting (waiting up to ``timeout_s`` for the first), at most
        ``max_datagrams`` of them (a flood must not starve the caller's own loop)."""
        rx = self._open_rx()
        if timeout_s > 0:
            ready, _, _ = select.select([rx], [], [], timeout_s)
            if not ready:
                return 0
        handled = 0
        for _ in range(max_datagrams if max_datagrams is not None else 1 << 62):
            try:
                datagram = rx.recv(MAX_SHORT_MESSAGE_BYTES + 64)
            except (BlockingIOError, InterruptedError):
                return handled
            handled += self._dispatch(datagram)
        return handled

    def _dispatch(self, datagram: bytes) -> int:
        if len(datagram) < _HEADER.size + 1:
            self.malformed += 1
            return 0
        magic, _ = _HEADER.unpack_from(datagram)
        end = datagram.find(b"\0", _HEADER.size)
        if magic != _MAGIC_SHORT or end < 0:
            self.malformed += 1  # a fragment of a big message, or not LCM
            return 0
        channel = datagram[_HEADER.size : end].decode("utf-8", errors="replace")
        handlers = self._handlers.get(channel)
        if not handlers:
            return 0
        self.received += 1
        payload = datagram[end + 1 :]
        for handler in handlers:
            handler(channel, payload)
        return 1

    def close(self) -> None:
        self._tx.close()
        if self._rx is not None:
            self._rx.close()
            self._rx = None

    def __enter__(self) -> LcmUdp:
        return self

    def __exit__(self, *exc_info: object) -> None:
        self.close()
