"""Every driver safety rule, driven by the emulator's fault injection in lock-step.

Driver and emulator share a simulated clock (``LockstepRig``): one step = one 3 ms
position period, so the timing rules are checked exactly, independent of host load.
"""

import can
import numpy as np
import pytest

from primpc_drake.hardware.allegro.config import AllegroDriverConfig, CanBusConfig
from primpc_drake.hardware.allegro.driver import AllegroHandDriver
from primpc_drake.hardware.allegro.driver_status import AllegroHandFault, DriverState
from primpc_drake.hardware.allegro.emulator import AllegroHandEmulator, EmulatorConfig
from primpc_drake.hardware.allegro.limits import JOINT_LOWER_RAD, JOINT_UPPER_RAD
from primpc_drake.hardware.allegro.lockstep_rig import LockstepRig
from primpc_drake.hardware.allegro.protocol import Cmd, Req, StatusBit, encode_finger_pose
from primpc_drake.hardware.transport.clock import ManualClock

MID = np.clip(np.full(16, 0.4), JOINT_LOWER_RAD, JOINT_UPPER_RAD)


@pytest.fixture
def rig():
    with LockstepRig() as r:
        yield r


def _track(rig: LockstepRig, target: np.ndarray, steps: int) -> None:
    for _ in range(steps):
        assert rig.driver.set_position_targets(target, rig.clock())
        rig.step()


def _frames_since(rig: LockstepRig, start: int) -> list:
    return list(rig.emulator.received)[start:]


def _assert_fault_shutdown(rig: LockstepRig, start: int) -> None:
    """After ``start``: zero torque for all four fingers, then SYSTEM_OFF; no torque after."""
    rig.emulator.process_incoming()  # what the driver sent in its last poll
    frames = _frames_since(rig, start)
    off = [i for i, f in enumerate(frames) if f.message_id == Cmd.SYSTEM_OFF]
    assert off, "SYSTEM_OFF was not sent"
    torque_before = [f for f in frames[: off[0]] if Cmd.SET_TORQUE <= f.message_id < Cmd.SET_TORQUE + 4]
    last_four = torque_before[-4:]
    assert sorted(f.message_id for f in last_four) == [0x60, 0x61, 0x62, 0x63]
    assert all(f.data == bytes(8) for f in last_four)
    assert not any(Cmd.SET_TORQUE <= f.message_id < Cmd.SET_TORQUE + 4 for f in frames[off[0] :])
    assert not rig.emulator.servo_on


def test_startup_sequence_order():
    with LockstepRig() as rig:
        first_five = rig.emulator.commands_received()  # nothing processed yet
        assert first_five == []
        rig.emulator.process_incoming()
        assert rig.emulator.commands_received()[:5] == [
            (Cmd.SYSTEM_OFF, False),
            (Req.HAND_INFO, True),
            (Req.SERIAL, True),
            (Cmd.SET_PERIOD, False),
            (Cmd.SYSTEM_ON, False),
        ]
        assert rig.emulator.received[3].data == bytes([3, 0, 0, 0, 0, 0])  # {3 ms, 0, 0}
        assert rig.emulator.streaming and rig.emulator.servo_on
        rig.step(2)
        assert rig.driver.serial == "SAH040EMU00001"
        assert rig.driver.hand_info.hand_version == 4


def test_no_torque_before_all_fingers_reported(rig):
    rig.emulator.drop_position_frames(fingers=(3,), forever=True)
    rig.step(2)
    assert rig.emulator.torque_frames_received == 0
    assert np.isnan(rig.driver.latest_positions()[1])
    rig.emulator.clear_faults()
    rig.step(2)
    assert rig.emulator.torque_frames_received >= 4
    assert np.isfinite(rig.driver.latest_positions()[1])


def test_holds_measured_position_until_first_target(rig):
    rig.step(3)
    status = rig.driver.status()
    assert status.state is DriverState.HOLDING and "no target" in status.message
    q0 = rig.emulator.q_rad
    rig.step(100)
    assert np.max(np.abs(rig.emulator.q_rad - q0)) < 0.05


def test_tracks_targets_and_reports_ok(rig):
    rig.step(2)
    _track(rig, MID, 150)
    assert rig.driver.status().state is DriverState.OK
    q, stamp = rig.driver.latest_positions()
    assert np.max(np.abs(q - MID)) < 0.03
    assert stamp == pytest.approx(rig.clock() - rig.period_s)
    stats = rig.driver.stats()
    assert stats.control_cycles >= 150 and stats.malformed_frames == 0
    assert stats.command_period_jitter.max_s < 1e-9  # simulated clock: exact 3 ms
    assert stats.frames_sent >= 4 * 150


def test_nonfinite_targets_never_reach_the_bus(rig):
    rig.step(2)
    _track(rig, MID, 150)
    for bad in (np.nan, np.inf, -np.inf):
        target = MID.copy()
        target[5] = bad
        assert not rig.driver.set_position_targets(target, rig.clock())
        assert not rig.driver.set_position_targets(MID, float("nan"))
        rig.step()
    stats = rig.driver.stats()
    assert stats.targets_rejected == 6
    assert "non-finite" in stats.last_rejection
    assert rig.emulator.pwm_limit_violations == 0
    # Rejected targets are not "fresh": a stream of NaNs ends in holding the position.
    assert rig.driver.status().state is DriverState.HOLDING
    rig.step(50)
    assert np.max(np.abs(rig.emulator.q_rad - MID)) < 0.03


def test_out_of_order_targets_are_rejected(rig):
    rig.step(2)
    assert rig.driver.set_position_targets(MID, 1.0)
    assert not rig.driver.set_position_targets(MID + 0.1, 0.5)
    assert rig.driver.stats().targets_rejected == 1


def test_targets_outside_joint_limits_are_clamped(rig):
    rig.step(2)
    _track(rig, np.full(16, 10.0), 200)
    q = rig.emulator.q_rad
    assert np.all(q <= JOINT_UPPER_RAD + 0.02)
    assert rig.driver.stats().targets_clamped == 200
    _track(rig, np.full(16, -10.0), 200)
    assert np.all(rig.emulator.q_rad >= JOINT_LOWER_RAD - 0.02)
    assert rig.emulator.pwm_limit_violations == 0


def test_stale_command_holds_position_after_two_periods(rig):
    rig.step(2)
    ramp_start = rig.emulator.q_rad
    for k in range(60):  # a moving target: the hand lags behind it
        target = np.clip(ramp_start + 0.02 * k, JOINT_LOWER_RAD, JOINT_UPPER_RAD)
        rig.driver.set_position_targets(target, rig.clock())
        rig.step()
    last_target = target
    rig.step(2)  # ages 3 and 6 ms: not more than two periods yet
    assert rig.driver.status().state is DriverState.OK
    rig.step()  # 9 ms > 6 ms
    status = rig.driver.status()
    assert status.state is DriverState.HOLDING and "no fresh target" in status.message
    q_hold = rig.driver.active_target()
    rig.step(100)
    q = rig.emulator.q_rad
    assert np.max(np.abs(q - q_hold)) < 0.03
    assert np.max(np.abs(q - last_target)) > 0.05  # it did not keep going to the stale target
    _track(rig, MID, 3)
    assert rig.driver.status().state is DriverState.OK


def test_position_silence_over_10ms_faults_and_switches_off(rig):
    rig.step(2)
    _track(rig, MID, 30)
    mark = len(rig.emulator.received)
    rig.emulator.silence()
    for _ in range(3):  # 3, 6, 9 ms without frames
        rig.driver.set_position_targets(MID, rig.clock())
        rig.step()
        assert rig.driver.status().state is not DriverState.FAULTED
    rig.step()  # 12 ms > 10 ms
    status = rig.driver.status()
    assert status.state is DriverState.FAULTED
    assert "no position frames" in status.message and "10.0 ms" in status.message
    with pytest.raises(AllegroHandFault, match="no position frames"):
        rig.driver.check()
    _assert_fault_shutdown(rig, mark)
    rig.emulator.resume()
    torque_frames = rig.emulator.torque_frames_received
    _track_until_rejected = rig.driver.set_position_targets(MID, rig.clock())
    assert _track_until_rejected is False  # latched: targets no longer accepted
    rig.step(20)
    assert rig.emulator.torque_frames_received == torque_frames
    assert rig.driver.status().state is DriverState.FAULTED


def test_occasional_dropped_frames_do_not_fault(rig):
    rig.step(2)
    rig.emulator.drop_position_frames(probability=0.05)
    _track(rig, MID, 200)
    stats = rig.driver.stats()
    assert rig.driver.status().state is DriverState.OK
    assert stats.incomplete_cycles > 0
    assert rig.emulator.position_frames_dropped > 0


def test_finger_that_stops_reporting_faults(rig):
    rig.step(2)
    _track(rig, MID, 20)
    mark = len(rig.emulator.received)
    rig.emulator.drop_position_frames(fingers=(2,), forever=True)
    _track_steps = 0
    while rig.driver.status().state is not DriverState.FAULTED and _track_steps < 10:
        rig.driver.set_position_targets(MID, rig.clock())
        rig.step()
        _track_steps += 1
    assert _track_steps == 4
    assert "ring finger" in rig.driver.status().message
    _assert_fault_shutdown(rig, mark)


def test_bus_error_frame_faults(rig):
    rig.step(2)
    _track(rig, MID, 10)
    mark = len(rig.emulator.received)
    rig.emulator.inject_bus_error()
    rig.step()
    status = rig.driver.status()
    assert status.state is DriverState.FAULTED and "CAN bus error" in status.message
    _assert_fault_shutdown(rig, mark)


@pytest.mark.parametrize(
    "bits, text",
    [
        (StatusBit.HIGH_TEMPERATURE_FAULT, "high temperature"),
        (StatusBit.INTERNAL_COMMUNICATION_FAULT, "internal communication"),
    ],
)
def test_fault_bit_in_info_frame_faults(rig, bits, text):
    rig.step(2)
    _track(rig, MID, 10)
    mark = len(rig.emulator.received)
    rig.emulator.set_fault_bits(bits)
    steps = 0
    while rig.driver.status().state is not DriverState.FAULTED and steps < 60:
        rig.driver.set_position_targets(MID, rig.clock())
        rig.step()
        steps += 1
    status = rig.driver.status()
    assert status.state is DriverState.FAULTED and text in status.message
    assert steps <= 5  # polled every 6 ms: seen within 6 ms + answer + one period (<= 20 ms)
    _assert_fault_shutdown(rig, mark)


def test_malformed_frames_are_counted_and_ignored(rig):
    rig.step(2)
    for kind in ("wrong_dlc", "unknown_id", "extended_id", "wrong_dlc"):
        rig.emulator.send_garbage(kind)
        _track(rig, MID, 2)
    stats = rig.driver.stats()
    assert stats.malformed_by_reason == {"wrong_dlc": 2, "unknown_id": 1, "extended_id": 1}
    assert stats.malformed_frames == 4
    assert rig.driver.status().state is DriverState.OK


def test_no_hand_at_startup_faults():
    with LockstepRig() as rig:
        rig.emulator.silence()
        rig.step(160)  # 0.48 s
        assert rig.driver.status().state is DriverState.HOLDING
        rig.step(10)
        status = rig.driver.status()
        assert status.state is DriverState.FAULTED and "within 500 ms of start" in status.message


def test_wrong_hand_version_faults():
    with LockstepRig(emulator_config=EmulatorConfig(hardware_version=0x0300)) as rig:
        rig.step(2)
        status = rig.driver.status()
        assert status.state is DriverState.FAULTED and "unsupported hand version 3" in status.message


def test_other_hand_id_frames_are_ignored(rig):
    rig.step(2)
    _track(rig, MID, 5)
    rig.emulator.send_raw(encode_finger_pose(0, np.full(4, 1.0), hand_id=1))
    _track(rig, MID, 2)
    assert rig.driver.stats().other_hand_frames == 1
    assert np.max(np.abs(rig.driver.latest_positions()[0][:4] - 1.0)) > 0.2  # not taken as ours


def test_stop_sends_zero_torque_servo_off_and_stops_streaming():
    rig = LockstepRig()
    rig.step(2)
    _track(rig, MID, 10)
    mark = len(rig.emulator.received)
    rig.close()
    ids = [(f.message_id, f.data) for f in _frames_since(rig, mark)]
    assert ids[-2:] == [(Cmd.SYSTEM_OFF, b""), (Cmd.SET_PERIOD, bytes(6))]
    assert [i for i, _ in ids[-6:-2]] == [0x60, 0x61, 0x62, 0x63] and all(d == bytes(8) for _, d in ids[-6:-2])
    assert rig.driver.status().state is DriverState.STOPPED


class _FlakyBus:
    """A python-can bus whose recv or send can be made to fail like a dead adapter."""

    def __init__(self, bus: can.BusABC):
        self.bus = bus
        self.fail_recv = False
        self.fail_send = False

    def recv(self, timeout=None):
        if self.fail_recv:
            raise can.CanOperationError("adapter gone (injected)")
        return self.bus.recv(timeout=timeout)

    def send(self, msg, timeout=None):
        if self.fail_send:
            raise can.CanOperationError("tx buffer full (injected)")
        self.bus.send(msg, timeout=timeout)

    def shutdown(self):
        self.bus.shutdown()


@pytest.mark.parametrize("where", ["recv", "send"])
def test_adapter_exceptions_fault(where):
    channel = f"flaky-{where}"
    clock = ManualClock()
    emulator = AllegroHandEmulator(EmulatorConfig(bus=CanBusConfig("virtual", channel)), clock=clock)
    flaky = _FlakyBus(can.Bus(interface="virtual", channel=channel))
    driver = AllegroHandDriver(AllegroDriverConfig(bus=CanBusConfig("virtual", channel)), bus=flaky, clock=clock)
    try:
        driver.start(threaded=False)
        for _ in range(5):
            emulator.tick()
            driver.poll()
            clock.advance(0.003)
        driver.set_position_targets(MID, clock())
        setattr(flaky, f"fail_{where}", True)
        emulator.tick()
        driver.poll()
        clock.advance(0.003)
        status = driver.status()
        assert status.state is DriverState.FAULTED and "CAN bus error" in status.message
        if where == "recv":  # the send path still works: the shutdown frames went out
            emulator.process_incoming()
            assert not emulator.servo_on
        else:
            assert driver.stats().send_errors == 1
    finally:
        flaky.fail_recv = flaky.fail_send = False
        driver.stop()
        emulator.close()
        flaky.shutdown()
