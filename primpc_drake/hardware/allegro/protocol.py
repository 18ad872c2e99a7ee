"""Allegro Hand v4 CAN protocol: message ids, frame encoders and decoders (no I/O here).

Verified against the public Wonik / SimLab sources (read, not copied):

* ``simlabrobotics/allegro_hand_ros_v4``: ``src/allegro_hand_driver/src/candrv/candef.h``
  (command / request ids), ``.../candrv/pcan.cpp`` (wire id ``(id << 2) | CAN_ID``,
  standard 11-bit frames, ``CAN_BAUD_1M``; requests are RTR frames with DLC 0; torque
  frame = four little-endian int16 PWM, DLC 8; SET_PERIOD = three LE int16
  ``{position, imu, temperature}`` in ms, DLC 6, all zero to stop streaming; CONFIG
  "set device id" = ``data[0] = id | 0x80``, DLC 6), ``.../AllegroHandDrv.cpp``
  (``_parseMessage``: info frame ``data[1]`` = hardware version, 4 -> torque-to-PWM
  1200, status byte ``data[6]`` bits 0x01 servo on / 0x02 high temperature fault /
  0x04 internal communication fault; position frame ``rad = int16 * (333.3 / 65536) *
  pi / 180``; finger index = ``id & 0x7``; startup order servo off, request info,
  request serial, set period {3, 0, 0}, servo on).
* ``taewookim0812/allegro_hand_linux_v4``: ``cpp/grasp/canDef.h`` and
  ``ros_source/src/allegro_hand_driver/src/AllegroHandDrv.cpp`` (same ids, same
  conversions).
* Wonik's ROS 2 SDK ``allegro_hand_hardwares/v4/hardware/src/v4_spec.hpp`` and
  ``v4_sdk.cpp`` (``Wonikrobotics-git/allegro_hand_ros2``; the spec file was read from its
  fork ``wilson-ko/allegro_hand_ros2``, same path): the same ``MessageId`` enum, finger order
  index / middle / ring / thumb, ``data_info_t`` (7 bytes: hw version low/high,
  fw version low/high, hand type 0 = right, temperature, status bits), ``data_serial_t``
  (8 ASCII bytes, printed as ``"SAH040" + bytes``), ``data_temperature_t`` (four uint8
  per finger), ``data_imu_rpy_t`` (three uint16), ``data_period_t`` (three uint16 ms).

Where the sources disagree we follow the newer ROS 2 spec and say so: the ROS 1 driver
prints a temperature frame as one int32, ``v4_spec.hpp`` as four per-joint uint8; the
IMU frame is marked "TEST PROTOCOL" there and only decoded for logging here.

Every encoder returns a ``can.Message`` with a standard (11-bit) id; the largest id is
``(0x88 << 2) | 3 = 0x223``, well inside 11 bits.
"""

from __future__ import annotations

import dataclasses
import enum
import math
import struct

import can
import numpy as np

NUM_FINGERS = 4
JOINTS_PER_FINGER = 4
NUM_JOINTS = NUM_FINGERS * JOINTS_PER_FINGER
# Finger order on the bus (v4_spec.hpp FingerIndex) = menagerie actuator order.
FINGER_NAMES = ("index", "middle", "ring", "thumb")
BITRATE_BPS = 1_000_000
MAX_HAND_ID = 3  # two id bits on the wire

# Torque (N m) to PWM duty counts for a v4 hand (AllegroHandDrv.cpp: _tau_cov_const).
TORQUE_TO_PWM_V4 = 1200.0
# Encoder counts to rad (AllegroHandDrv.cpp _parseMessage, v4_spec.hpp scale_factor_).
RAD_PER_COUNT = (333.3 / 65536.0) * (math.pi / 180.0)
INT16_MIN, INT16_MAX = -32768, 32767


class Cmd(enum.IntEnum):
    """Host -> hand commands (candef.h ``ID_CMD_*``)."""

    SYSTEM_ON = 0x40
    SYSTEM_OFF = 0x41
    SET_TORQUE = 0x60  # + finger index
    SET_PERIOD = 0x81
    CONFIG = 0x68


class Req(enum.IntEnum):
    """Requests (RTR) and the hand's answers, same id both ways (candef.h ``ID_RTR_*``)."""

    HAND_INFO = 0x80
    SERIAL = 0x88
    FINGER_POSE = 0x20  # + finger index; also streamed every position period
    IMU = 0x30
    TEMPERATURE = 0x38  # + finger index


class StatusBit(enum.IntFlag):
    """Bits of the info frame's status byte (AllegroHandDrv.cpp, v4_spec.hpp)."""

    SERVO_ON = 0x01
    HIGH_TEMPERATURE_FAULT = 0x02
    INTERNAL_COMMUNICATION_FAULT = 0x04


FAULT_BITS = StatusBit.HIGH_TEMPERATURE_FAULT | StatusBit.INTERNAL_COMMUNICATION_FAULT

_LE_4xI16 = struct.Struct("<4h")
_LE_3xU16 = struct.Struct("<3H")


class FrameError(ValueError):
    """A frame that cannot be decoded (wrong DLC, wrong kind) or an invalid encoder input."""


def wire_id(message_id: int, hand_id: int = 0) -> int:
    """The 11-bit arbitration id: message id in bits 2.., hand id in bits 0-1 (pcan.cpp)."""
    _check_hand_id(hand_id)
    if not 0 <= message_id <= 0x1FF:
        raise FrameError(f"message id 0x{message_id:x} does not fit the 11-bit wire id")
    return (message_id << 2) | hand_id


def split_wire_id(arbitration_id: int) -> tuple[int, int]:
    """(message id, hand id) of an arbitration id."""
    return arbitration_id >> 2, arbitration_id & 0x3


def _check_hand_id(hand_id: int) -> None:
    if not 0 <= hand_id <= MAX_HAND_ID:
        raise FrameError(f"hand id must be 0..{MAX_HAND_ID}, got {hand_id}")


def _check_finger(finger: int) -> None:
    if not 0 <= finger < NUM_FINGERS:
        raise FrameError(f"finger index must be 0..{NUM_FINGERS - 1}, got {finger}")


def _data_frame(message_id: int, data: bytes, hand_id: int) -> can.Message:
    return can.Message(arbitration_id=wire_id(message_id, hand_id), is_extended_id=False, data=data, dlc=len(data))


def _request_frame(message_id: int, hand_id: int) -> can.Message:
    return can.Message(arbitration_id=wire_id(message_id, hand_id), is_extended_id=False, is_remote_frame=True, dlc=0)


# ---------------------------------------------------------------- host -> hand commands


def encode_system_on(hand_id: int = 0) -> can.Message:
    """Servo on (DLC 0)."""
    return _data_frame(Cmd.SYSTEM_ON, b"", hand_id)


def encode_system_off(hand_id: int = 0) -> can.Message:
    """Servo off (DLC 0)."""
    return _data_frame(Cmd.SYSTEM_OFF, b"", hand_id)


def encode_set_torque(finger: int, pwm: np.ndarray | tuple[int, ...], hand_id: int = 0) -> can.Message:
    """Four LE int16 PWM counts for one finger's joints 0..3.

    Refuses anything that is not four integers in int16 range; limit clipping happens
    upstream (``torque_gate``), this is only the last format check.
    """
    _check_finger(finger)
    values = np.asarray(pwm)
    if values.shape != (JOINTS_PER_FINGER,):
        raise FrameError(f"torque frame needs 4 PWM values, got shape {values.shape}")
    if not np.issubdtype(values.dtype, np.integer):
        raise FrameError(f"PWM values must be integers, got dtype {values.dtype}")
    if values.min() < INT16_MIN or values.max() > INT16_MAX:
        raise FrameError(f"PWM values out of int16 range: {values.tolist()}")
    return _data_frame(Cmd.SET_TORQUE + finger, _LE_4xI16.pack(*(int(v) for v in values)), hand_id)


def encode_set_period(position_ms: int, imu_ms: int = 0, temperature_ms: int = 0, hand_id: int = 0) -> can.Message:
    """Streaming periods in ms {position, imu, temperature}; zeros stop streaming (DLC 6)."""
    for name, value in (("position_ms", position_ms), ("imu_ms", imu_ms), ("temperature_ms", temperature_ms)):
        if not (isinstance(value, (int, np.integer)) and 0 <= value <= 0xFFFF):
            raise FrameError(f"{name} must be an integer 0..65535 ms, got {value!r}")
    return _data_frame(Cmd.SET_PERIOD, _LE_3xU16.pack(position_ms, imu_ms, temperature_ms), hand_id)


def encode_config_set_hand_id(new_hand_id: int, hand_id: int = 0) -> can.Message:
    """CONFIG "set device id": data[0] = id | 0x80, rest zero, DLC 6 (pcan.cpp).

    pcan.cpp leaves bytes 2..4 uninitialised; we send zeros.
    """
    _check_hand_id(new_hand_id)
    return _data_frame(Cmd.CONFIG, bytes([new_hand_id | 0x80, 0, 0, 0, 0, 0]), hand_id)


def encode_request(request: Req, index: int = 0, hand_id: int = 0) -> can.Message:
    """RTR request (DLC 0); ``index`` is the finger for FINGER_POSE / TEMPERATURE."""
    if request in (Req.FINGER_POSE, Req.TEMPERATURE):
        _check_finger(index)
        return _request_frame(request + index, hand_id)
    if index != 0:
        raise FrameError(f"{request.name} takes no index, got {index}")
    return _request_frame(request, hand_id)


# ---------------------------------------------------------------- hand -> host answers


@dataclasses.dataclass(frozen=True)
class HandInfo:
    """Decoded HAND_INFO answer."""

    hardware_version: int  # (high << 8) | low; the high byte is the hand version (4)
    firmware_version: int
    is_left: bool
    temperature_c: int
    status: StatusBit

    @property
    def hand_version(self) -> int:
        return self.hardware_version >> 8

    @property
    def servo_on(self) -> bool:
        return bool(self.status & StatusBit.SERVO_ON)

    @property
    def faults(self) -> StatusBit:
        return self.status & FAULT_BITS

    def fault_text(self) -> str:
        names = []
        if self.status & StatusBit.HIGH_TEMPERATURE_FAULT:
            names.append("high temperature")
        if self.status & StatusBit.INTERNAL_COMMUNICATION_FAULT:
            names.append("internal communication")
        return ", ".join(names)


def _need_dlc(msg: can.Message, lo: int, hi: int, what: str) -> bytes:
    if msg.is_remote_frame:
        raise FrameError(f"{what}: got a remote frame, expected data")
    if not lo <= msg.dlc <= hi or len(msg.data) != msg.dlc:
        raise FrameError(f"{what}: DLC {msg.dlc} (data {len(msg.data)} B), expected {lo}..{hi}")
    return bytes(msg.data)


def decode_finger_pose(msg: can.Message) -> tuple[int, np.ndarray]:
    """(finger, four joint angles in rad) of a FINGER_POSE frame (DLC 8)."""
    message_id, _ = split_wire_id(msg.arbitration_id)
    finger = message_id - Req.FINGER_POSE
    _check_finger(finger)
    data = _need_dlc(msg, 8, 8, "finger pose")
    return finger, np.asarray(_LE_4xI16.unpack(data), dtype=float) * RAD_PER_COUNT


def encode_finger_pose(finger: int, q_rad: np.ndarray | tuple[float, ...], hand_id: int = 0) -> can.Message:
    """The hand's position frame (used by the emulator): rad -> counts, rounded, saturated."""
    _check_finger(finger)
    q = np.asarray(q_rad, dtype=float)
    if q.shape != (JOINTS_PER_FINGER,) or not np.all(np.isfinite(q)):
        raise FrameError(f"finger pose needs 4 finite angles, got {q_rad!r}")
    counts = np.clip(np.rint(q / RAD_PER_COUNT), INT16_MIN, INT16_MAX).astype(int)
    return _data_frame(Req.FINGER_POSE + finger, _LE_4xI16.pack(*counts.tolist()), hand_id)


def decode_hand_info(msg: can.Message) -> HandInfo:
    """HAND_INFO answer: 7 bytes (v4_spec.hpp data_info_t); an 8th reserved byte is allowed."""
    data = _need_dlc(msg, 7, 8, "hand info")
    return HandInfo(
        hardware_version=(data[1] << 8) | data[0],
        firmware_version=(data[3] << 8) | data[2],
        is_left=data[4] != 0,
        temperature_c=data[5],
        status=StatusBit(data[6] & 0x07),
    )


def encode_hand_info(info: HandInfo, hand_id: int = 0) -> can.Message:
    """The hand's info answer (emulator side), 8 bytes with a zero reserved byte."""
    data = bytes(
        [
            info.hardware_version & 0xFF,
            info.hardware_version >> 8 & 0xFF,
            info.firmware_version & 0xFF,
            info.firmware_version >> 8 & 0xFF,
            1 if info.is_left else 0,
            info.temperature_c & 0xFF,
            int(info.status) & 0xFF,
            0,
        ]
    )
    return _data_frame(Req.HAND_INFO, data, hand_id)


def decode_serial(msg: can.Message) -> str:
    """SERIAL answer: 8 ASCII bytes, reported as ``"SAH040" + bytes`` like both drivers."""
    data = _need_dlc(msg, 8, 8, "serial")
    return "SAH040" + data.decode("ascii", errors="replace").rstrip("\x00")


def encode_serial(serial_bytes: bytes, hand_id: int = 0) -> can.Message:
    if len(serial_bytes) != 8:
        raise FrameError(f"serial answer carries exactly 8 bytes, got {len(serial_bytes)}")
    return _data_frame(Req.SERIAL, serial_bytes, hand_id)


def decode_temperature(msg: can.Message) -> tuple[int, np.ndarray]:
    """(finger, four joint temperatures in C) per v4_spec.hpp data_temperature_t."""
    message_id, _ = split_wire_id(msg.arbitration_id)
    finger = message_id - Req.TEMPERATURE
    _check_finger(finger)
    data = _need_dlc(msg, 4, 8, "temperature")
    return finger, np.frombuffer(data[:4], dtype=np.uint8).astype(float)


def encode_temperature(finger: int, temps_c: tuple[int, int, int, int], hand_id: int = 0) -> can.Message:
    _check_finger(finger)
    return _data_frame(Req.TEMPERATURE + finger, bytes(int(t) & 0xFF for t in temps_c), hand_id)


def decode_imu(msg: can.Message) -> tuple[int, int, int]:
    """Raw roll/pitch/yaw words (v4_spec.hpp data_imu_rpy_t, a test protocol)."""
    data = _need_dlc(msg, 6, 8, "imu")
    return _LE_3xU16.unpack(data[:6])


def encode_imu(rpy_raw: tuple[int, int, int], hand_id: int = 0) -> can.Message:
    return _data_frame(Req.IMU, _LE_3xU16.pack(*(int(v) & 0xFFFF for v in rpy_raw)), hand_id)


def decode_set_period(msg: can.Message) -> tuple[int, int, int]:
    """{position, imu, temperature} ms of a SET_PERIOD frame (emulator side)."""
    data = _need_dlc(msg, 6, 8, "set period")
    return _LE_3xU16.unpack(data[:6])


def decode_set_torque(msg: can.Message) -> tuple[int, np.ndarray]:
    """(finger, four int16 PWM) of a SET_TORQUE frame (emulator side)."""
    message_id, _ = split_wire_id(msg.arbitration_id)
    finger = message_id - Cmd.SET_TORQUE
    _check_finger(finger)
    data = _need_dlc(msg, 8, 8, "set torque")
    return finger, np.asarray(_LE_4xI16.unpack(data), dtype=np.int16)
