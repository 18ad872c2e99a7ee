"""A small parser (and, for tests, builder) of OptiTrack NatNet frame-of-data packets.

Only what a rigid-body pose source needs: it walks the packet up to the rigid bodies and
stops. Layout verified against NaturalPoint's NatNet SDK Python client
(``NatNetClient.py``: ``__process_message``, ``__unpack_mocap_data``,
``__unpack_marker_set_data``, ``__unpack_legacy_other_markers``,
``__unpack_rigid_body_data``, ``__unpack_rigid_body_3_and_above``, ``__unpack_data_size``;
read in the search index, not copied). All little-endian:

* header: int16 message id (7 = NAT_FRAMEOFDATA), uint16 payload size in bytes;
* payload: int32 frame number;
  marker sets: int32 count, [int32 byte size if NatNet >= 4.1], then per set a
  NUL-terminated name, int32 marker count, count x 3 float32;
  legacy "other" markers: int32 count, [int32 byte size if >= 4.1], count x 3 float32;
  rigid bodies: int32 count, [int32 byte size if >= 4.1], then per body (NatNet >= 3.0)
  int32 id, 3 float32 position (m), 4 float32 quaternion **x, y, z, w**, float32 mean
  marker error (m), int16 params (bit 0 = tracking valid).

NatNet 2.x bodies carry per-body marker lists; we refuse versions below 3.0 instead of
guessing (``NatNetVersionError``). Skeletons, assets, labeled markers and the frame
suffix follow the rigid bodies and are not read.
"""

from __future__ import annotations

import dataclasses
import struct

import numpy as np

NAT_FRAMEOFDATA = 7
_MAX_COUNT = 100_000  # anything larger is a corrupt packet, not a scene

_I32 = struct.Struct("<i")
_HEADER = struct.Struct("<hH")
_RIGID_BODY_3 = struct.Struct("<i3f4ffh")  # id, pos, quat xyzw, error, params


class NatNetParseError(ValueError):
    """The packet is truncated or inconsistent."""


class NatNetVersionError(ValueError):
    """A NatNet version this parser does not handle."""


@dataclasses.dataclass(frozen=True)
class NatNetRigidBody:
    body_id: int
    position_m: tuple[float, float, float]
    quat_wxyz: tuple[float, float, float, float]
    mean_error_m: float
    tracking_valid: bool


@dataclasses.dataclass(frozen=True)
class NatNetFrame:
    frame_number: int
    rigid_bodies: tuple[NatNetRigidBody, ...]

    def body(self, body_id: int) -> NatNetRigidBody | None:
        return next((b for b in self.rigid_bodies if b.body_id == body_id), None)


def check_version(version: tuple[int, int]) -> None:
    if tuple(version) < (3, 0):
        raise NatNetVersionError(f"NatNet {version[0]}.{version[1]} is not supported (need >= 3.0)")


def _has_size_prefix(version: tuple[int, int]) -> bool:
    major, minor = version
    return (major == 4 and minor > 0) or major > 4


class _Reader:
    def __init__(self, data: memoryview):
        self.data = data
        self.offset = 0

    def take(self, n: int) -> memoryview:
        if n < 0 or self.offset + n > len(self.data):
            raise NatNetParseError(f"truncated packet: need {n} bytes at offset {self.offset}, have {len(self.data)}")
        chunk = self.data[self.offset : self.offset + n]
        self.offset += n
        return chunk

    def i32(self) -> int:
        return _I32.unpack(self.take(4))[0]

    def count(self, what: str) -> int:
        value = self.i32()
        if not 0 <= value <= _MAX_COUNT:
            raise NatNetParseError(f"implausible {what} count {value}")
        return value

    def cstring(self) -> bytes:
        end = bytes(self.data[self.offset :]).find(b"\0")
        if end < 0:
            raise NatNetParseError("unterminated name")
        return bytes(self.take(end + 1)[:-1])


def parse_natnet_packet(packet: bytes, version: tuple[int, int] = (3, 1)) -> NatNetFrame | None:
    """The rigid bodies of a frame-of-data packet; None for other message types."""
    check_version(version)
    if len(packet) < _HEADER.size:
        raise NatNetParseError(f"packet of {len(packet)} bytes has no header")
    message_id, payload_size = _HEADER.unpack_from(packet)
    if message_id != NAT_FRAMEOFDATA:
        return None
    if len(packet) < _HEADER.size + payload_size:
        raise NatNetParseError(f"payload size {payload_size} exceeds the {len(packet) - _HEADER.size} bytes received")
    reader = _Reader(memoryview(packet)[_HEADER.size : _HEADER.size + payload_size])
    sized = _has_size_prefix(version)
    frame_number = reader.i32()

    marker_sets = reader.count("marker set")
    if sized:
        reader.i32()  # byte size of the section; we walk it instead
    for _ in range(marker_sets):
        reader.cstring()
        reader.take(12 * reader.count("marker"))

    legacy_markers = reader.count("legacy marker")
    if sized:
        reader.i32()
    reader.take(12 * legacy_markers)

    body_count = reader.count("rigid body")
    if sized:
        reader.i32()
    bodies = []
    for _ in range(body_count):
        body_id, x, y, z, qx, qy, qz, qw, error, params = _RIGID_BODY_3.unpack(reader.take(_RIGID_BODY_3.size))
        bodies.append(NatNetRigidBody(body_id, (x, y, z), (qw, qx, qy, qz), error, bool(params & 0x01)))
    return NatNetFrame(frame_number, tuple(bodies))


def build_natnet_frame(
    frame_number: int,
    bodies: list[NatNetRigidBody],
    version: tuple[int, int] = (3, 1),
    marker_sets: tuple[tuple[bytes, np.ndarray], ...] = (),
    legacy_markers: np.ndarray | None = None,
    trailer: bytes = bytes(32),
) -> bytes:
    """A frame-of-data packet as Motive would send it (for fake senders in tests).

    ``trailer`` stands in for the sections after the rigid bodies, which the parser skips.
    """
    check_version(version)
    sized = _has_size_prefix(version)

    def section(count: int, body: bytes) -> bytes:
        return _I32.pack(count) + (_I32.pack(len(body)) if sized else b"") + body

    sets = b"".join(
        name + b"\0" + _I32.pack(len(points)) + np.asarray(points, "<f4").tobytes() for name, points in marker_sets
    )
    legacy = np.zeros((0, 3)) if legacy_markers is None else np.asarray(legacy_markers)
    rigid = b"".join(
        _RIGID_BODY_3.pack(
            b.body_id,
            *b.position_m,
            b.quat_wxyz[1],
            b.quat_wxyz[2],
            b.quat_wxyz[3],
            b.quat_wxyz[0],
            b.mean_error_m,
            0x01 if b.tracking_valid else 0x00,
        )
        for b in bodies
    )
    payload = (
        _I32.pack(frame_number)
        + section(len(marker_sets), sets)
        + section(len(legacy), legacy.astype("<f4").tobytes())
        + section(len(bodies), rigid)
        + trailer
    )
    return _HEADER.pack(NAT_FRAMEOFDATA, len(payload)) + payload
