"""NatNet rigid-body parsing (hand-built packets) and the UDP pose source on loopback."""

import json
import math
import socket
import struct
import time

import numpy as np
import pytest

from primpc_drake.hardware.mocap.natnet_packet import (
    NatNetParseError,
    NatNetRigidBody,
    NatNetVersionError,
    build_natnet_frame,
    parse_natnet_packet,
)
from primpc_drake.hardware.mocap.pose_udp_packet import (
    PoseDatagram,
    PoseParseError,
    encode_pose_datagram,
    parse_pose_datagram,
)
from primpc_drake.hardware.mocap.source import MocapConfig, MocapSource
from primpc_drake.hardware.transport.clock import ManualClock

S = math.sqrt(0.5)


def _hand_built_packet(sized: bool) -> bytes:
    """A frame as Motive lays it out, written with struct independently of the builder."""

    def count(n: int, body: bytes) -> bytes:
        return struct.pack("<i", n) + (struct.pack("<i", len(body)) if sized else b"") + body

    marker_set = b"prism\0" + struct.pack("<i", 2) + struct.pack("<6f", 1, 2, 3, 4, 5, 6)
    body_1 = struct.pack("<i3f4ffh", 1, 0.1, 0.2, 0.3, 0.0, 0.0, S, S, 0.0005, 0x01)  # qx qy qz qw
    body_7 = struct.pack("<i3f4ffh", 7, 9.0, 9.0, 9.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0x00)
    payload = (
        struct.pack("<i", 4242)
        + count(1, marker_set)
        + count(1, struct.pack("<3f", 7, 8, 9))
        + count(2, body_1 + body_7)
        + count(0, b"")
        + bytes(24)
    )
    return struct.pack("<hH", 7, len(payload)) + payload


@pytest.mark.parametrize(
    "version, sized", [((3, 0), False), ((3, 1), False), ((4, 0), False), ((4, 1), True), ((4, 2), True)]
)
def test_parse_hand_built_frame(version, sized):
    frame = parse_natnet_packet(_hand_built_packet(sized), version)
    assert frame.frame_number == 4242
    body = frame.body(1)
    assert body.position_m == pytest.approx((0.1, 0.2, 0.3))
    assert body.quat_wxyz == pytest.approx((S, 0.0, 0.0, S))  # NatNet x y z w -> w x y z
    assert body.tracking_valid and body.mean_error_m == pytest.approx(0.0005)
    assert not frame.body(7).tracking_valid
    assert frame.body(3) is None


def test_builder_round_trip_and_errors():
    bodies = [NatNetRigidBody(2, (1.0, -2.0, 0.5), (0.0, 1.0, 0.0, 0.0), 0.001, True)]
    for version in ((3, 1), (4, 1)):
        packet = build_natnet_frame(
            9, bodies, version, marker_sets=((b"a", np.ones((3, 3))),), legacy_markers=np.zeros((2, 3))
        )
        frame = parse_natnet_packet(packet, version)
        assert frame.frame_number == 9 and frame.body(2).quat_wxyz == pytest.approx((0.0, 1.0, 0.0, 0.0))
    packet = build_natnet_frame(9, bodies)
    with pytest.raises(NatNetParseError):
        parse_natnet_packet(packet[:30])  # truncated
    with pytest.raises(NatNetParseError):
        parse_natnet_packet(packet[:2])
    corrupt = bytearray(packet)
    corrupt[8:12] = struct.pack("<i", -5)  # marker set count
    with pytest.raises(NatNetParseError):
        parse_natnet_packet(bytes(corrupt))
    assert parse_natnet_packet(struct.pack("<hH", 5, 0)) is None  # model definitions: not a frame
    with pytest.raises(NatNetVersionError):
        parse_natnet_packet(packet, (2, 9))


def test_pose_datagram_binary_and_json():
    pose = PoseDatagram(3, 17, 1.25, (0.1, 0.2, 0.3), (1.0, 0.0, 0.0, 0.0))
    assert parse_pose_datagram(encode_pose_datagram(pose)) == pose
    text = json.dumps({"id": 3, "pos": [0.1, 0.2, 0.3], "quat_wxyz": [1, 0, 0, 0]}).encode()
    assert parse_pose_datagram(text).position_m == (0.1, 0.2, 0.3)
    for bad in (
        b"junk",
        b"{not json",
        json.dumps({"pos": [1, 2]}).encode(),
        encode_pose_datagram(pose)[:-1],
        json.dumps({"pos": [1, 2, float("nan")], "quat_wxyz": [1, 0, 0, 0]}).encode(),
    ):
        with pytest.raises(PoseParseError):
            parse_pose_datagram(bad)


def _wait_pose(source: MocapSource, timeout_s: float = 3.0):
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        pose = source.latest_pose()
        if pose is not None:
            return pose
        time.sleep(0.005)
    return None


@pytest.mark.timeout(20)
def test_natnet_source_against_a_fake_sender_on_loopback():
    # Motive streams Y-up; rotate +90 deg about x so mocap y becomes world z, and offset.
    config = MocapConfig(
        protocol="natnet",
        bind_address="127.0.0.1",
        port=0,
        multicast_group=None,
        rigid_body_id=1,
        natnet_version=(4, 1),
        stale_after_s=1.0,
        world_from_mocap_pos_m=(0.0, 0.0, 0.1),
        world_from_mocap_quat_wxyz=(S, S, 0.0, 0.0),
    )
    sender = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    with MocapSource(config) as source:
        assert source.latest_pose() is None
        address = ("127.0.0.1", source.bound_port)
        sender.sendto(b"\x07\x00garbage", address)
        other = [NatNetRigidBody(5, (0, 0, 0), (1, 0, 0, 0), 0.0, True)]
        sender.sendto(build_natnet_frame(1, other, (4, 1)), address)
        sender.sendto(
            build_natnet_frame(2, [NatNetRigidBody(1, (0.1, 0.5, 0.2), (1, 0, 0, 0), 0.0, False)], (4, 1)), address
        )
        body = NatNetRigidBody(1, (0.1, 0.5, 0.2), (1.0, 0.0, 0.0, 0.0), 0.0002, True)
        sender.sendto(build_natnet_frame(3, [body], (4, 1)), address)
        pose = _wait_pose(source)
        assert pose is not None
        pos, quat, stamp = pose
        np.testing.assert_allclose(pos, [0.1, -0.2, 0.6], atol=1e-6)
        np.testing.assert_allclose(quat, [S, S, 0, 0], atol=1e-6)
        assert abs(time.monotonic() - stamp) < 2.0
        stats = source.stats()
        assert stats.malformed == 1 and stats.body_missing == 1 and stats.untracked == 1 and stats.poses == 1
    sender.close()


@pytest.mark.timeout(20)
def test_pose_udp_source_and_staleness():
    clock = ManualClock(100.0)
    config = MocapConfig(
        protocol="pose_udp", bind_address="127.0.0.1", port=0, multicast_group=None, rigid_body_id=4, stale_after_s=0.1
    )
    sender = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    with MocapSource(config, clock=clock) as source:
        address = ("127.0.0.1", source.bound_port)
        sender.sendto(encode_pose_datagram(PoseDatagram(4, 1, 0.0, (1.0, 2.0, 3.0), (-2.0, 0.0, 0.0, 0.0))), address)
        pose = _wait_pose(source)
        assert pose is not None
        np.testing.assert_allclose(pose[0], [1, 2, 3])
        np.testing.assert_allclose(pose[1], [1, 0, 0, 0])  # normalised, w >= 0 representative
        assert pose[2] == 100.0
        clock.advance(0.05)
        assert source.latest_pose() is not None
        clock.advance(0.06)
        assert source.latest_pose() is None  # older than stale_after_s
        sender.sendto(json.dumps({"id": 4, "pos": [0, 0, 1], "quat_wxyz": [1, 0, 0, 0]}).encode(), address)
        pose = _wait_pose(source)
        np.testing.assert_allclose(pose[0], [0, 0, 1])
    sender.close()


def test_config_validation():
    with pytest.raises(ValueError):
        MocapConfig(protocol="vicon")
    with pytest.raises(ValueError):
        MocapConfig(natnet_version=(2, 5))
    with pytest.raises(ValueError):
        MocapConfig(world_from_mocap_quat_wxyz=(0, 0, 0, 0))
