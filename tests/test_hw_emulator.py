"""The emulated hand answers the v4 frames like the real one (checked with a bare bus)."""

import uuid

import can
import numpy as np
import pytest

from primpc_drake.hardware.allegro import protocol as p
from primpc_drake.hardware.allegro.config import CanBusConfig
from primpc_drake.hardware.allegro.emulator import AllegroHandEmulator, EmulatorConfig
from primpc_drake.hardware.allegro.emulator_model import EmulatorModelConfig


@pytest.fixture
def pair():
    channel = f"emu-{uuid.uuid4().hex[:8]}"
    host = can.Bus(interface="virtual", channel=channel)
    emulator = AllegroHandEmulator(EmulatorConfig(bus=CanBusConfig("virtual", channel)))
    yield host, emulator
    emulator.close()
    host.shutdown()


def _drain(bus: can.BusABC) -> list[can.Message]:
    out = []
    while (msg := bus.recv(timeout=0.0)) is not None:
        out.append(msg)
    return out


def test_answers_info_serial_and_requests(pair):
    host, emulator = pair
    for request, index in (
        (p.Req.HAND_INFO, 0),
        (p.Req.SERIAL, 0),
        (p.Req.FINGER_POSE, 2),
        (p.Req.IMU, 0),
        (p.Req.TEMPERATURE, 1),
    ):
        host.send(p.encode_request(request, index))
    emulator.process_incoming()
    answers = _drain(host)
    assert [p.split_wire_id(m.arbitration_id)[0] for m in answers] == [0x80, 0x88, 0x22, 0x30, 0x39]
    info = p.decode_hand_info(answers[0])
    assert info.hand_version == 4 and not info.servo_on and not info.faults
    assert p.decode_serial(answers[1]) == "SAH040EMU00001"
    finger, q = p.decode_finger_pose(answers[2])
    assert finger == 2 and np.allclose(q, emulator.q_rad[8:12], atol=p.RAD_PER_COUNT)
    assert p.decode_temperature(answers[4])[1].tolist() == [30.0] * 4


def test_streams_after_set_period_and_stops_on_zero(pair):
    host, emulator = pair
    emulator.tick()
    assert _drain(host) == []  # nothing until SET_PERIOD
    host.send(p.encode_set_period(3, 0, 0))
    emulator.tick()
    frames = _drain(host)
    assert [m.arbitration_id for m in frames] == [0x80, 0x84, 0x88, 0x8C]
    assert emulator.sim_time_s == pytest.approx(0.006)
    host.send(p.encode_set_period(0, 0, 0))
    emulator.tick()
    assert _drain(host) == []


def test_torque_moves_joints_only_with_servo_on(pair):
    host, emulator = pair
    pwm = np.array([0, 200, 0, 0], dtype=np.int16)  # index proximal: +0.167 N m
    host.send(p.encode_set_torque(0, pwm))
    for _ in range(20):
        emulator.tick()
    q_off = emulator.q_rad
    for _ in range(40):
        emulator.tick()
    drift_off = emulator.q_rad[1] - q_off[1]  # servo off: torque ignored, only gravity
    host.send(p.encode_system_on())
    host.send(p.encode_set_torque(0, pwm))
    q_on = emulator.q_rad
    for _ in range(40):
        emulator.tick()
    assert emulator.q_rad[1] - q_on[1] > drift_off + 0.05  # positive torque, positive motion
    assert emulator.applied_torque_nm[1] == pytest.approx(200 / 1200)
    host.send(p.encode_system_off())
    emulator.tick()
    assert np.all(emulator.pwm == 0) and np.all(emulator.applied_torque_nm == 0)


def test_counts_out_of_limit_torque_frames(pair):
    host, emulator = pair
    host.send(p.encode_set_torque(3, np.array([600, 0, 0, 0], dtype=np.int16)))  # thumb roll limit 525
    emulator.process_incoming()
    assert emulator.pwm_limit_violations == 1 and emulator.torque_frames_received == 1


def test_fault_injection(pair):
    host, emulator = pair
    host.send(p.encode_set_period(3, 0, 0))
    emulator.drop_position_frames(count=2)
    emulator.tick()
    assert len(_drain(host)) == 2 and emulator.position_frames_dropped == 2
    emulator.silence(ticks=2)
    emulator.tick()
    emulator.tick()
    assert _drain(host) == []
    emulator.tick()
    assert len(_drain(host)) == 4
    emulator.set_fault_bits(p.StatusBit.HIGH_TEMPERATURE_FAULT)
    host.send(p.encode_request(p.Req.HAND_INFO))
    emulator.process_incoming()
    info = p.decode_hand_info(_drain(host)[0])
    assert info.faults == p.StatusBit.HIGH_TEMPERATURE_FAULT
    emulator.send_garbage("wrong_dlc")
    emulator.inject_bus_error()
    garbage, error = _drain(host)
    assert garbage.dlc == 5 and error.is_error_frame


def test_stream_gap_is_the_longest_host_stall_not_an_injected_silence():
    channel = f"emu-{uuid.uuid4().hex[:8]}"
    host = can.Bus(interface="virtual", channel=channel)
    now_s = [0.0]
    emulator = AllegroHandEmulator(EmulatorConfig(bus=CanBusConfig("virtual", channel)), clock=lambda: now_s[0])
    try:
        host.send(p.encode_set_period(3, 0, 0))
        for t_s in (0.0, 0.003, 0.006, 0.0165):  # the host held the thread off 10.5 ms once
            now_s[0] = t_s
            emulator.tick()
        assert emulator.stream_gap_max_s == pytest.approx(0.0105)
        emulator.silence(ticks=10)
        for t_s in np.arange(0.0195, 0.06, 0.003):  # 10 silent ticks, then streaming again
            now_s[0] = float(t_s)
            emulator.tick()
        assert emulator.stream_gap_max_s == pytest.approx(0.0105)
    finally:
        emulator.close()
        host.shutdown()


def test_model_is_menagerie_hand_with_motors():
    emulator = AllegroHandEmulator(
        EmulatorConfig(
            bus=CanBusConfig("virtual", f"emu-{uuid.uuid4().hex[:8]}"), model=EmulatorModelConfig(gravity_on=False)
        )
    )
    try:
        model = emulator.model
        assert model.nu == 16
        assert np.all(model.actuator_biastype == 0)  # motors: no position feedback inside the model
        assert np.allclose(model.dof_armature, 0.001)
        assert np.allclose(model.actuator_ctrlrange[1], [-675 / 1200, 675 / 1200])
        assert np.allclose(model.opt.gravity, 0.0)
    finally:
        emulator.close()
