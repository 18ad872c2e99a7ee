"""A generic "pose over UDP" datagram, for mocap systems other than OptiTrack.

Two encodings, told apart by the first byte:

* binary, little-endian, 76 bytes: ``b"PPOS"``, uint16 format version (1), uint16 body
  id, uint32 sequence number, float64 sender time (s), 3 x float64 position (m),
  4 x float64 quaternion **w, x, y, z**;
* JSON (starts with ``{``): ``{"id": 1, "seq": 7, "t": 12.5, "pos": [x, y, z],
  "quat_wxyz": [w, x, y, z]}``; ``id``, ``seq`` and ``t`` are optional.

Both give position in metres in the sender's frame; the source applies the configured
frame transform. Anything else, or non-finite numbers, is a ``PoseParseError``.
"""

from __future__ import annotations

import dataclasses
import json
import math
import struct

MAGIC = b"PPOS"
FORMAT_VERSION = 1
_BINARY = struct.Struct("<4sHHId3d4d")


class PoseParseError(ValueError):
    """The datagram is not a valid pose."""


@dataclasses.dataclass(frozen=True)
class PoseDatagram:
    body_id: int
    sequence: int
    sender_time_s: float
    position_m: tuple[float, float, float]
    quat_wxyz: tuple[float, float, float, float]


def encode_pose_datagram(pose: PoseDatagram) -> bytes:
    return _BINARY.pack(
        MAGIC, FORMAT_VERSION, pose.body_id, pose.sequence, pose.sender_time_s, *pose.position_m, *pose.quat_wxyz
    )


def parse_pose_datagram(datagram: bytes) -> PoseDatagram:
    if datagram[:1] == b"{":
        pose = _parse_json(datagram)
    elif datagram[:4] == MAGIC:
        if len(datagram) != _BINARY.size:
            raise PoseParseError(f"binary pose datagram must be {_BINARY.size} bytes, got {len(datagram)}")
        magic, version, body_id, seq, t, x, y, z, qw, qx, qy, qz = _BINARY.unpack(datagram)
        if version != FORMAT_VERSION:
            raise PoseParseError(f"pose datagram format version {version}, expected {FORMAT_VERSION}")
        pose = PoseDatagram(body_id, seq, t, (x, y, z), (qw, qx, qy, qz))
    else:
        raise PoseParseError("neither a binary (PPOS) nor a JSON pose datagram")
    values = (pose.sender_time_s, *pose.position_m, *pose.quat_wxyz)
    if not all(math.isfinite(v) for v in values):
        raise PoseParseError("non-finite number in pose datagram")
    return pose


def _parse_json(datagram: bytes) -> PoseDatagram:
    try:
        obj = json.loads(datagram.decode("utf-8"))
        pos = tuple(float(v) for v in obj["pos"])
        quat = tuple(float(v) for v in obj["quat_wxyz"])
        body_id, seq, t = int(obj.get("id", 0)), int(obj.get("seq", 0)), float(obj.get("t", 0.0))
    except (UnicodeDecodeError, json.JSONDecodeError, KeyError, TypeError, ValueError) as exc:
        raise PoseParseError(f"bad JSON pose datagram: {exc}") from exc
    if len(pos) != 3 or len(quat) != 4:
        raise PoseParseError("JSON pose needs 3 position and 4 quaternion numbers")
    return PoseDatagram(body_id, seq, t, pos, quat)  # type: ignore[arg-type]
