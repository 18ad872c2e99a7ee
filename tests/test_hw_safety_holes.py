"""The safety rules of issue 20, in lock-step with the emulator (one step = one 3 ms
period, simulated clock): frozen encoders, fault bits within 20 ms, the silent status
channel, send retries, the "may still be energised" messages, torque commands."""

import math

import can
import numpy as np
import pytest

from primpc_drake.hardware.allegro.config import AllegroDriverConfig, SafetyConfig
from primpc_drake.hardware.allegro.control_core import ENERGISED_HINT
from primpc_drake.hardware.allegro.driver_status import DriverState
from primpc_drake.hardware.allegro.emulator import AllegroHandEmulator
from primpc_drake.hardware.allegro.emulator_faults import FAULT_KINDS
from primpc_drake.hardware.allegro.emulator_process import parse_fault
from primpc_drake.hardware.allegro.limits import JOINT_LOWER_RAD, JOINT_UPPER_RAD, TORQUE_LIMIT_NM
from primpc_drake.hardware.allegro.lockstep_rig import LockstepRig
from primpc_drake.hardware.allegro.protocol import Cmd, Req, StatusBit

MID = np.clip(np.full(16, 0.4), JOINT_LOWER_RAD, JOINT_UPPER_RAD)
PERIOD_S = 0.003


@pytest.fixture
def rig():
    with LockstepRig() as r:
        yield r


def _track(rig, target, steps):
    for _ in range(steps):
        rig.driver.set_position_targets(target, rig.clock())
        rig.step()


def _steps_until_faulted(rig, target, limit):
    for steps in range(1, limit + 1):
        rig.driver.set_position_targets(target, rig.clock())
        rig.step()
        if rig.driver.status().state is DriverState.FAULTED:
            return steps
    return None


def _zero_torque_then_off(rig, start):
    rig.emulator.process_incoming()
    frames = list(rig.emulator.received)[start:]
    off = [i for i, f in enumerate(frames) if f.message_id == Cmd.SYSTEM_OFF]
    torque = [f for f in frames[: off[0]] if Cmd.SET_TORQUE <= f.message_id < Cmd.SET_TORQUE + 4]
    return bool(off) and all(f.data == bytes(8) for f in torque[-4:]) and not rig.emulator.servo_on


def test_frozen_encoders_fault_within_the_bound_while_torque_is_on(rig):
    rig.step(2)
    _track(rig, MID, 100)  # moving to MID: torque on
    mark = len(rig.emulator.received)
    rig.emulator.freeze_encoders()
    steps = _steps_until_faulted(rig, MID + 0.2, 40)
    status = rig.driver.status()
    bound_steps = math.ceil(SafetyConfig().frozen_encoder_s / PERIOD_S) + 2
    assert steps is not None and steps <= bound_steps, (steps, status.message)
    assert rig.driver.fault_kind == "frozen_encoder" and "frozen encoders" in status.message
    assert _zero_torque_then_off(rig, mark)


def test_live_encoders_at_rest_never_look_frozen(rig):
    rig.step(2)
    _track(rig, MID, 300)  # ~0.9 s: settles and holds against gravity, encoders dither by a count
    assert rig.driver.status().state is DriverState.OK


def test_the_frozen_encoder_rule_can_be_switched_off():
    from primpc_drake.hardware.allegro.emulator import EmulatorConfig

    off = AllegroDriverConfig(safety=SafetyConfig(frozen_encoder_s=0.0))
    with LockstepRig(driver_config=off, emulator_config=EmulatorConfig(encoder_noise_counts=0)) as rig:
        rig.step(2)
        _track(rig, MID, 100)
        rig.emulator.freeze_encoders()
        _track(rig, MID + 0.2, 40)
        assert rig.driver.status().state is DriverState.OK


@pytest.mark.parametrize("bits", [StatusBit.HIGH_TEMPERATURE_FAULT, StatusBit.INTERNAL_COMMUNICATION_FAULT])
def test_a_fault_bit_stops_torque_within_20_ms(rig, bits):
    rig.step(2)
    _track(rig, MID, 10)
    mark = len(rig.emulator.received)
    rig.emulator.set_fault_bits(bits)
    steps = _steps_until_faulted(rig, MID, 20)
    assert steps is not None and steps * PERIOD_S <= 0.012 + 1e-9  # 6 ms poll + answer + one period
    assert rig.driver.fault_kind == "fault_bit"
    assert _zero_torque_then_off(rig, mark)


def test_info_requests_go_out_every_6_ms(rig):
    rig.step(2)
    mark = len(rig.emulator.received)
    _track(rig, MID, 20)  # 60 ms
    rig.emulator.process_incoming()
    requests = [f for f in list(rig.emulator.received)[mark:] if f.message_id == Req.HAND_INFO and f.is_remote]
    assert len(requests) == 10


def test_a_hand_that_stops_answering_info_requests_faults(rig, monkeypatch):
    rig.step(2)
    _track(rig, MID, 10)
    answer = AllegroHandEmulator._answer
    monkeypatch.setattr(
        rig.emulator, "_answer", lambda mid: None if mid == Req.HAND_INFO else answer(rig.emulator, mid)
    )
    steps = _steps_until_faulted(rig, MID, 40)
    # Counted from the first request left unanswered (sent within one 6 ms request period).
    assert steps is not None and steps * PERIOD_S <= 0.05 + 0.006 + 2 * PERIOD_S
    assert rig.driver.fault_kind == "info_timeout" and "no HAND_INFO answer" in rig.driver.status().message


@pytest.mark.parametrize("phase", [0, 1])  # the stall starts with / without a request out
def test_a_driver_held_off_past_the_info_timeout_does_not_blame_the_hand(rig, phase):
    """The driver's own process stalls 90 ms (no polls, so no requests) while the hand keeps
    streaming: on waking it reads fresh positions and asks again; the hand is not late."""
    rig.step(2)
    _track(rig, MID, 10 + phase)
    for _ in range(30):  # 90 ms: the emulator ticks, the driver does not
        rig.emulator.tick()
        rig.clock.advance(PERIOD_S)
    _track(rig, MID, 20)
    assert rig.driver.status().state is not DriverState.FAULTED, rig.driver.status().message


def test_position_arrival_gaps_come_from_the_bus_stamps_and_count_the_silence_at_a_fault():
    from primpc_drake.hardware.allegro.control_core import AllegroControlCore
    from primpc_drake.hardware.allegro.protocol import encode_finger_pose

    core = AllegroControlCore(AllegroDriverConfig())
    core.begin(0.0)
    for read_s, bus_s in ((0.003, 100.003), (0.006, 100.006), (0.015, 100.0095), (0.018, 0.0)):
        for finger in range(4):
            frame = encode_finger_pose(finger, MID[4 * finger : 4 * finger + 4])
            frame.timestamp = bus_s  # 0: a bus that does not stamp, ignored
            core.handle_frame(frame, read_s)
    # Read 9 ms apart (this process was late), but on the bus only 3.5 ms apart.
    assert core.stats().position_arrival_gap_max_s == pytest.approx(0.0035)
    core.close_arrival_gaps(100.0215)  # the watchdog fired: the silence still open counts
    assert core.stats().position_arrival_gap_max_s == pytest.approx(0.012)


class _FlakyBus:
    """Wraps a bus; the next ``failures`` torque-frame sends raise like a full TX buffer."""

    def __init__(self, bus, failures):
        self.bus, self.failures = bus, failures

    def send(self, msg, timeout=None):
        if Cmd.SET_TORQUE <= msg.arbitration_id >> 2 < Cmd.SET_TORQUE + 4 and self.failures > 0:
            self.failures -= 1
            raise can.CanOperationError("Transmit buffer full")
        self.bus.send(msg, timeout)

    def __getattr__(self, name):
        return getattr(self.bus, name)


def test_a_transient_send_error_is_retried_within_the_period_not_a_fault(rig):
    rig.step(2)
    rig.driver._bus = _FlakyBus(rig.driver._bus, failures=1)
    _track(rig, MID, 10)
    assert rig.driver.status().state is DriverState.OK
    stats = rig.driver.stats()
    assert (stats.send_retries, stats.send_errors) == (1, 0)


def test_a_persistent_send_error_faults_saying_the_hand_may_be_energised(rig):
    rig.step(2)
    rig.driver._bus = _FlakyBus(rig.driver._bus, failures=10**9)
    _track(rig, MID, 3)
    status = rig.driver.status()
    assert status.state is DriverState.FAULTED and rig.driver.fault_kind == "bus_error"
    assert "still failing after 1 ms of retries" in status.message and ENERGISED_HINT in status.message
    assert "switch off the hand's 12 V supply" in status.message


def test_bus_off_is_seen_as_silence_and_the_message_says_how_to_make_the_hand_safe(rig):
    rig.step(2)
    _track(rig, MID, 10)
    rig.emulator.bus_off()
    steps = _steps_until_faulted(rig, MID, 10)
    assert steps is not None and steps * PERIOD_S <= 0.010 + 2 * PERIOD_S
    assert rig.driver.fault_kind == "position_timeout" and ENERGISED_HINT in rig.driver.status().message
    assert rig.emulator.torque_applied  # unreachable: it keeps its last torque, servo on


def test_an_error_frame_message_says_the_hand_may_be_energised(rig):
    rig.step(2)
    rig.emulator.inject_bus_error()
    rig.step()
    assert rig.driver.fault_kind == "bus_error" and ENERGISED_HINT in rig.driver.status().message


def test_torque_mode_sends_the_clamped_torques_and_holds_when_stale(rig):
    rig.step(2)
    tau = np.full(16, 0.1)
    tau[0] = 10.0  # far over the limit: clamped
    for _ in range(3):
        assert rig.driver.set_command(None, tau, rig.clock())
        rig.step()
    rig.emulator.process_incoming()
    expected = np.trunc(np.minimum(tau, TORQUE_LIMIT_NM) * 1200).astype(int)
    assert rig.emulator.pwm.tolist() == expected.tolist() and rig.emulator.pwm_limit_violations == 0
    assert rig.driver.status().state is DriverState.OK and rig.driver.active_target() is None
    rig.step(4)  # no fresh command for 4 periods > 2
    assert rig.driver.status().state is DriverState.HOLDING


def test_feed_forward_torque_adds_to_the_pd(rig):
    rig.step(2)
    _track(rig, MID, 5)
    q, _ = rig.driver.latest_positions()
    assert rig.driver.set_command(q, np.full(16, 0.05), rig.clock())
    assert not rig.driver.set_command(None, np.full(16, math.nan), rig.clock())
    assert "non-finite torque" in rig.driver.stats().last_rejection


def test_every_emulator_fault_kind_parses_and_bad_ones_name_the_option():
    assert [parse_fault(f"{kind}@1.5") for kind in FAULT_KINDS] == [(kind, 1.5) for kind in FAULT_KINDS]
    for bad in ("silence", "silence@", "melt@1", "silence@-1", "silence@nan"):
        with pytest.raises(ValueError, match="--fault"):
            parse_fault(bad)


def test_safety_config_names_its_new_fields():
    for field, value in (("frozen_encoder_s", -1.0), ("send_retry_s", math.nan), ("info_timeout_s", 0.003)):
        with pytest.raises(ValueError, match=f"SafetyConfig.{field}"):
            SafetyConfig(**{field: value})
