"""Object pose from motion capture over UDP: OptiTrack NatNet or the generic pose datagram.

``MocapSource.latest_pose()`` returns ``(pos m (3,), quat wxyz (4,), stamp_s)`` of the
configured rigid body in the world frame, or ``None`` when no valid pose arrived yet,
the body is not tracked, or the last one is older than ``stale_after_s``. ``stamp_s`` is
the host's monotonic clock at reception (mocap and host clocks are not synchronised;
latency is the sender's to report). A fixed ``world_from_mocap`` transform maps the
mocap frame (Motive is Y-up by default) into the world frame.
"""

import dataclasses
import math
import socket
import struct
import threading

import numpy as np

from primpc_drake.core.config_checks import Config
from primpc_drake.core.quaternions import normalize_quat, quat_mul, quat_to_matrix
from primpc_drake.hardware.mocap.natnet_packet import NatNetParseError, check_version, parse_natnet_packet
from primpc_drake.hardware.mocap.pose_udp_packet import PoseParseError, parse_pose_datagram
from primpc_drake.hardware.transport.addresses import check_bind_address, check_multicast_group, check_port
from primpc_drake.hardware.transport.clock import Clock, monotonic_clock

NATNET_MULTICAST_GROUP = "239.255.42.99"  # Motive's default
NATNET_DATA_PORT = 1511


@dataclasses.dataclass
class MocapConfig(Config):
    protocol: str = "natnet"  # "natnet" | "pose_udp"
    bind_address: str = "0.0.0.0"
    port: int = NATNET_DATA_PORT  # 0 picks a free port (tests)
    multicast_group: str | None = NATNET_MULTICAST_GROUP  # None: unicast
    rigid_body_id: int = 1
    natnet_version: list[int] = dataclasses.field(default_factory=lambda: [3, 1])  # Motive's bitstream version
    stale_after_s: float = 0.1
    world_from_mocap_pos_m: list[float] = dataclasses.field(default_factory=lambda: [0.0, 0.0, 0.0])
    world_from_mocap_quat_wxyz: list[float] = dataclasses.field(default_factory=lambda: [1.0, 0.0, 0.0, 0.0])
    recv_timeout_s: float = 0.05  # bounds how long stop() waits for the thread

    def check(self) -> None:
        if self.protocol not in ("natnet", "pose_udp"):
            raise ValueError(f"MocapConfig.protocol must be 'natnet' or 'pose_udp', got {self.protocol!r}")
        check_port(self.port, "MocapConfig.port", allow_zero=True)  # 0: a free port (tests)
        check_bind_address(self.bind_address, "MocapConfig.bind_address")
        if self.multicast_group:  # None or "": unicast
            check_multicast_group(self.multicast_group, "MocapConfig.multicast_group")
        if self.protocol == "natnet":
            check_version(self.natnet_version)
        for name in ("stale_after_s", "recv_timeout_s"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"MocapConfig.{name} must be finite and > 0, got {value!r}")
        if not np.all(np.isfinite(self.world_from_mocap_pos_m)) or len(self.world_from_mocap_pos_m) != 3:
            raise ValueError("MocapConfig.world_from_mocap_pos_m must be 3 finite numbers")
        normalize_quat(np.asarray(self.world_from_mocap_quat_wxyz))  # raises if unusable


@dataclasses.dataclass(frozen=True)
class MocapStats:
    packets: int
    malformed: int  # truncated / unparsable datagrams, ignored
    poses: int  # valid poses of our body
    body_missing: int  # frames without our body id
    untracked: int  # frames where our body was marked not tracked


class MocapSource:
    """UDP receiver thread holding the newest valid pose of one rigid body."""

    def __init__(self, config: MocapConfig | None = None, clock: Clock = monotonic_clock):
        self.config = config or MocapConfig()
        self._clock = clock
        self._lock = threading.Lock()
        self._pose: tuple[np.ndarray, np.ndarray, float] | None = None
        self._counts = dict(packets=0, malformed=0, poses=0, body_missing=0, untracked=0)
        self._socket: socket.socket | None = None
        self._thread: threading.Thread | None = None
        self._stop = threading.Event()
        self._rot = quat_to_matrix(np.asarray(self.config.world_from_mocap_quat_wxyz))
        self._quat = normalize_quat(np.asarray(self.config.world_from_mocap_quat_wxyz))
        self._trans = np.asarray(self.config.world_from_mocap_pos_m, dtype=float)

    def start(self) -> None:
        if self._thread is not None:
            return
        sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM, socket.IPPROTO_UDP)
        sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        sock.bind((self.config.bind_address, self.config.port))
        if self.config.multicast_group:
            membership = struct.pack("4s4s", socket.inet_aton(self.config.multicast_group), socket.inet_aton("0.0.0.0"))
            sock.setsockopt(socket.IPPROTO_IP, socket.IP_ADD_MEMBERSHIP, membership)
        sock.settimeout(self.config.recv_timeout_s)
        self._socket = sock
        self._stop.clear()
        self._thread = threading.Thread(target=self._run, name="mocap-udp", daemon=True)
        self._thread.start()

    def stop(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=1.0)
            self._thread = None
        if self._socket is not None:
            self._socket.close()
            self._socket = None

    def __enter__(self) -> "MocapSource":
        self.start()
        return self

    def __exit__(self, *exc_info: object) -> None:
        self.stop()

    @property
    def bound_port(self) -> int:
        if self._socket is None:
            raise RuntimeError("MocapSource is not started")
        return self._socket.getsockname()[1]

    def latest_pose(self) -> tuple[np.ndarray, np.ndarray, float] | None:
        with self._lock:
            pose = self._pose
        if pose is None or self._clock() - pose[2] > self.config.stale_after_s:
            return None
        return pose[0].copy(), pose[1].copy(), pose[2]

    def stats(self) -> MocapStats:
        with self._lock:
            return MocapStats(**self._counts)

    def handle_datagram(self, datagram: bytes) -> None:
        """Parse one datagram (the thread calls this; tests may call it directly)."""
        now_s = self._clock()
        with self._lock:
            self._counts["packets"] += 1
        try:
            found = self._extract(datagram)
        except (NatNetParseError, PoseParseError, struct.error, ValueError):
            with self._lock:
                self._counts["malformed"] += 1
            return
        if found is None:
            return
        pos_mocap, quat_mocap = found
        pos_world = self._rot @ pos_mocap + self._trans
        quat_world = normalize_quat(quat_mul(self._quat, quat_mocap))
        with self._lock:
            self._pose = (pos_world, quat_world, now_s)
            self._counts["poses"] += 1

    def _extract(self, datagram: bytes) -> tuple[np.ndarray, np.ndarray] | None:
        if self.config.protocol == "pose_udp":
            pose = parse_pose_datagram(datagram)
            if pose.body_id != self.config.rigid_body_id:
                self._count("body_missing")
                return None
            return np.asarray(pose.position_m, float), normalize_quat(np.asarray(pose.quat_wxyz))
        frame = parse_natnet_packet(datagram, self.config.natnet_version)
        if frame is None:
            return None  # another NatNet message type (model definitions, ...)
        body = frame.body(self.config.rigid_body_id)
        if body is None:
            self._count("body_missing")
            return None
        if not body.tracking_valid:
            self._count("untracked")
            return None
        position = np.asarray(body.position_m, float)
        if not np.all(np.isfinite(position)):
            raise ValueError("non-finite rigid body position")
        return position, normalize_quat(np.asarray(body.quat_wxyz))

    def _count(self, key: str) -> None:
        with self._lock:
            self._counts[key] += 1

    def _run(self) -> None:
        while not self._stop.is_set():
            try:
                datagram, _ = self._socket.recvfrom(65536)
            except TimeoutError:
                continue
            except OSError:
                return  # socket closed by stop()
            self.handle_datagram(datagram)
