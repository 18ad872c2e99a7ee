"""Allegro v4 frames against hand-computed bytes, for every command and request."""

import math

import can
import numpy as np
import pytest

from primpc_drake.hardware.allegro import protocol as p


def _check(msg: can.Message, arbitration_id: int, data: bytes, remote: bool = False) -> None:
    assert msg.arbitration_id == arbitration_id
    assert not msg.is_extended_id  # standard 11-bit frames only
    assert msg.arbitration_id < 0x800
    assert msg.is_remote_frame is remote
    assert bytes(msg.data) == data
    assert msg.dlc == len(data)


def test_wire_id_is_command_shifted_by_two_or_hand_id():
    assert p.wire_id(0x40, 0) == 0x100
    assert p.wire_id(0x60 + 3, 1) == 0x18D
    assert p.wire_id(0x88, 3) == 0x223  # largest id used, fits 11 bits
    assert p.split_wire_id(0x18D) == (0x63, 1)
    with pytest.raises(p.FrameError):
        p.wire_id(0x40, 4)


def test_system_on_off():
    _check(p.encode_system_on(), 0x100, b"")
    _check(p.encode_system_off(), 0x104, b"")
    _check(p.encode_system_off(hand_id=2), 0x106, b"")


def test_set_torque_every_finger():
    pwm = np.array([1, -1, 300, -675], dtype=np.int16)
    expected = bytes([0x01, 0x00, 0xFF, 0xFF, 0x2C, 0x01, 0x5D, 0xFD])  # LE int16
    for finger, arbitration_id in enumerate((0x180, 0x184, 0x188, 0x18C)):
        _check(p.encode_set_torque(finger, pwm), arbitration_id, expected)
    _check(p.encode_set_torque(3, pwm, hand_id=1), 0x18D, expected)
    finger, decoded = p.decode_set_torque(p.encode_set_torque(2, pwm))
    assert finger == 2 and decoded.tolist() == pwm.tolist()


def test_set_torque_refuses_bad_values():
    with pytest.raises(p.FrameError):
        p.encode_set_torque(0, np.array([0.5, 0, 0, 0]))  # not integers
    with pytest.raises(p.FrameError):
        p.encode_set_torque(0, np.array([40000, 0, 0, 0]))  # not int16
    with pytest.raises(p.FrameError):
        p.encode_set_torque(4, np.zeros(4, dtype=np.int16))
    with pytest.raises(p.FrameError):
        p.encode_set_torque(0, np.zeros(3, dtype=np.int16))


def test_set_period_and_config():
    _check(p.encode_set_period(3, 0, 0), 0x204, bytes([3, 0, 0, 0, 0, 0]))
    _check(p.encode_set_period(3, 0, 500), 0x204, bytes([3, 0, 0, 0, 0xF4, 0x01]))
    _check(p.encode_set_period(0, 0, 0), 0x204, bytes(6))
    assert p.decode_set_period(p.encode_set_period(3, 7, 500)) == (3, 7, 500)
    _check(p.encode_config_set_hand_id(2), 0x1A0, bytes([0x82, 0, 0, 0, 0, 0]))
    with pytest.raises(p.FrameError):
        p.encode_set_period(-1)


def test_requests_are_rtr_with_dlc_zero():
    _check(p.encode_request(p.Req.HAND_INFO), 0x200, b"", remote=True)
    _check(p.encode_request(p.Req.SERIAL), 0x220, b"", remote=True)
    _check(p.encode_request(p.Req.IMU), 0x0C0, b"", remote=True)
    for finger in range(4):
        _check(p.encode_request(p.Req.FINGER_POSE, finger), 0x080 + 4 * finger, b"", remote=True)
        _check(p.encode_request(p.Req.TEMPERATURE, finger), 0x0E0 + 4 * finger, b"", remote=True)
    with pytest.raises(p.FrameError):
        p.encode_request(p.Req.HAND_INFO, 1)


def test_decode_finger_pose_scale():
    msg = can.Message(
        arbitration_id=0x84, is_extended_id=False, data=bytes([0x00, 0x10, 0x00, 0xF0, 0x01, 0x00, 0xFF, 0x7F])
    )
    finger, q = p.decode_finger_pose(msg)
    assert finger == 1  # middle
    # 4096 counts * 333.3 / 65536 = 20.83125 deg
    assert q[0] == pytest.approx(math.radians(20.83125))
    assert q[1] == pytest.approx(-math.radians(20.83125))
    assert q[2] == pytest.approx(math.radians(333.3 / 65536))
    assert q[3] == pytest.approx(math.radians(32767 * 333.3 / 65536))


def test_finger_pose_round_trip_within_one_count():
    q = np.array([0.1, -0.2, 1.5, 0.0])
    _, back = p.decode_finger_pose(p.encode_finger_pose(3, q))
    assert np.all(np.abs(back - q) <= p.RAD_PER_COUNT / 2 + 1e-12)
    assert p.encode_finger_pose(3, q).arbitration_id == 0x8C


def test_decode_hand_info_status_bits():
    msg = can.Message(
        arbitration_id=0x200, is_extended_id=False, data=bytes([0x00, 0x04, 0x23, 0x01, 0x00, 0x1E, 0x03, 0x00])
    )
    info = p.decode_hand_info(msg)
    assert info.hardware_version == 0x0400 and info.hand_version == 4
    assert info.firmware_version == 0x0123
    assert not info.is_left and info.temperature_c == 30
    assert info.servo_on
    assert info.faults == p.StatusBit.HIGH_TEMPERATURE_FAULT
    assert "high temperature" in info.fault_text()
    assert p.decode_hand_info(p.encode_hand_info(info)) == info
    seven = can.Message(arbitration_id=0x200, is_extended_id=False, data=bytes([0, 4, 0, 0, 1, 40, 0x04]))
    assert p.decode_hand_info(seven).faults == p.StatusBit.INTERNAL_COMMUNICATION_FAULT
    assert p.decode_hand_info(seven).is_left


def test_decode_serial_temperature_imu():
    serial = can.Message(arbitration_id=0x220, is_extended_id=False, data=b"C032R000")
    assert p.decode_serial(serial) == "SAH040C032R000"
    temp = can.Message(arbitration_id=0xE8, is_extended_id=False, data=bytes([30, 31, 32, 33]))
    finger, temps = p.decode_temperature(temp)
    assert finger == 2 and temps.tolist() == [30, 31, 32, 33]
    imu = can.Message(arbitration_id=0xC0, is_extended_id=False, data=bytes([1, 0, 2, 0, 3, 0]))
    assert p.decode_imu(imu) == (1, 2, 3)


@pytest.mark.parametrize(
    "decoder, arbitration_id, length",
    [
        (p.decode_finger_pose, 0x80, 7),
        (p.decode_finger_pose, 0x80, 0),
        (p.decode_hand_info, 0x200, 6),
        (p.decode_serial, 0x220, 7),
        (p.decode_set_period, 0x204, 5),
    ],
)
def test_wrong_dlc_is_a_frame_error(decoder, arbitration_id, length):
    with pytest.raises(p.FrameError):
        decoder(can.Message(arbitration_id=arbitration_id, is_extended_id=False, data=bytes(length)))
