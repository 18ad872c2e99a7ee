"""Object-pose sources besides ``mocap.source.MocapSource``, with its interface (``start``,
``stop``, ``latest_pose``, ``describe``): a constant pose for a hand without an object,
and a fake motion-capture server streaming one pose over loopback UDP so the real
receive/parse path runs (``primpc hardware --emulate``). Drake-free."""

from __future__ import annotations

import math
import socket
import threading
import time
from collections.abc import Callable

import numpy as np

from primpc_drake.hardware.mocap.pose_udp_packet import PoseDatagram, encode_pose_datagram


def pose7(pose: tuple[float, ...] | np.ndarray) -> np.ndarray:
    array = np.asarray(pose, dtype=float)
    if array.shape != (7,) or not np.all(np.isfinite(array)):
        raise ValueError(f"an object pose is [x, y, z, qw, qx, qy, qz] (7 finite numbers), got {pose!r}")
    norm = float(np.linalg.norm(array[3:]))
    if norm < 1e-9:
        raise ValueError(f"object pose quaternion {array[3:].tolist()} has zero norm")
    array[3:] /= norm
    return array


class ConstantPoseSource:
    """A pose source with ``MocapSource``'s interface that always reports one fixed
    pose, stamped "now" (for a hand without an object, e.g. the emulator)."""

    def __init__(self, pose_wxyz: tuple[float, ...] | np.ndarray, clock: Callable[[], float] = time.monotonic):
        self._pose = pose7(pose_wxyz)
        self._clock = clock

    def start(self) -> None:
        pass

    def stop(self) -> None:
        pass

    def latest_pose(self) -> tuple[np.ndarray, np.ndarray, float]:
        return self._pose[:3].copy(), self._pose[3:].copy(), self._clock()

    def describe(self) -> str:
        return "constant pose (no motion capture)"


class FixedPoseUdpStreamer:
    """A fake motion-capture server: sends one fixed pose as ``pose_udp`` binary
    datagrams (``hardware/mocap/pose_udp_packet.py``) to ``host:port`` at ``rate_hz`` from a
    thread, so a ``MocapSource(protocol="pose_udp")`` receives it through the real
    socket/parse path."""

    def __init__(
        self,
        pose_wxyz: tuple[float, ...] | np.ndarray,
        port: int,
        host: str = "127.0.0.1",
        rate_hz: float = 100.0,
        body_id: int = 1,
    ):
        if not (math.isfinite(rate_hz) and rate_hz > 0):
            raise ValueError(f"FixedPoseUdpStreamer rate_hz must be > 0, got {rate_hz!r}")
        self._pose = pose7(pose_wxyz)
        self._address = (host, int(port))
        self._period_s = 1.0 / rate_hz
        self._body_id = int(body_id)
        self._socket: socket.socket | None = None
        self._thread: threading.Thread | None = None
        self._stop = threading.Event()
        self.sent = 0

    def start(self) -> None:
        if self._thread is not None:
            return
        self._socket = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self._stop.clear()
        self._thread = threading.Thread(target=self._run, name="fake-mocap-udp", daemon=True)
        self._thread.start()

    def stop(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=1.0)
            self._thread = None
        if self._socket is not None:
            self._socket.close()
            self._socket = None

    def _run(self) -> None:
        started = time.monotonic()
        next_s = started
        sequence = 0
        pos, quat = tuple(self._pose[:3]), tuple(self._pose[3:])
        while not self._stop.is_set():
            now = time.monotonic()
            datagram = encode_pose_datagram(PoseDatagram(self._body_id, sequence, now - started, pos, quat))
            try:
                self._socket.sendto(datagram, self._address)
                self.sent += 1
            except OSError:
                pass  # nobody listening yet / socket closing: a lost datagram, like real UDP
            sequence += 1
            next_s += self._period_s
            if next_s < now - 5 * self._period_s:
                next_s = now + self._period_s  # stalled host: resync rather than burst
            self._stop.wait(max(0.0, next_s - time.monotonic()))


class StreamedPoseSource:
    """A ``MocapSource`` fed by a :class:`FixedPoseUdpStreamer` over loopback: starts and
    stops both (receiver first, so the streamer knows the bound port)."""

    def __init__(self, mocap, pose_wxyz: tuple[float, ...] | np.ndarray, rate_hz: float = 100.0):
        self.mocap = mocap
        self._pose = pose7(pose_wxyz)
        self._rate_hz = float(rate_hz)
        self.streamer: FixedPoseUdpStreamer | None = None

    def start(self) -> None:
        self.mocap.start()
        if self.streamer is None:
            self.streamer = FixedPoseUdpStreamer(
                self._pose, self.mocap.bound_port, rate_hz=self._rate_hz, body_id=self.mocap.config.rigid_body_id
            )
        self.streamer.start()

    def stop(self) -> None:
        if self.streamer is not None:
            self.streamer.stop()
        self.mocap.stop()

    def latest_pose(self):
        return self.mocap.latest_pose()

    def stats(self):
        return self.mocap.stats()

    def describe(self) -> str:
        return f"fake mocap: fixed pose streamed over loopback UDP (pose_udp) at {self._rate_hz:g} Hz"


def fake_mocap_source(mocap, pose_wxyz, rate_hz: float, clock: Callable[[], float] = time.monotonic):
    """A ``MocapSource`` with ``mocap``'s settings but bound to loopback on a free port,
    fed ``pose_wxyz`` as ``pose_udp`` datagrams at ``rate_hz`` (not started)."""
    import dataclasses

    from primpc_drake.hardware.mocap.source import MocapSource

    loopback = dataclasses.replace(mocap, protocol="pose_udp", bind_address="127.0.0.1", port=0, multicast_group=None)
    return StreamedPoseSource(MocapSource(loopback, clock=clock), pose_wxyz, rate_hz=rate_hz)
