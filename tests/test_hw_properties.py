"""Property tests: no input ever produces an out-of-limit (or malformed) torque frame."""

import can
import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from primpc_drake.hardware.allegro.config import AllegroDriverConfig
from primpc_drake.hardware.allegro.control_core import AllegroControlCore
from primpc_drake.hardware.allegro.driver_status import DriverState
from primpc_drake.hardware.allegro.limits import PWM_LIMIT
from primpc_drake.hardware.allegro.protocol import Cmd, decode_set_torque, split_wire_id, wire_id
from primpc_drake.hardware.allegro.torque_gate import torque_frames, torque_to_pwm

any_float = st.floats(allow_nan=True, allow_infinity=True, width=64)
vec16 = hnp.arrays(np.float64, 16, elements=any_float)


def _assert_frames_in_limits(frames: list[can.Message]) -> int:
    count = 0
    for frame in frames:
        message_id, _ = split_wire_id(frame.arbitration_id)
        if Cmd.SET_TORQUE <= message_id < Cmd.SET_TORQUE + 4:
            assert frame.dlc == 8 and not frame.is_extended_id
            finger, pwm = decode_set_torque(frame)
            limit = PWM_LIMIT[4 * finger : 4 * finger + 4]
            assert np.all(np.abs(pwm.astype(int)) <= limit), (finger, pwm, limit)
            count += 1
    return count


@settings(max_examples=300, deadline=None)
@given(torque=vec16, limit=vec16)
def test_torque_gate_never_exceeds_hardware_limits(torque, limit):
    pwm, nonfinite = torque_to_pwm(torque, limit)
    assert pwm.dtype == np.int16
    assert np.all(np.abs(pwm.astype(int)) <= PWM_LIMIT)
    assert nonfinite == int(np.count_nonzero(~np.isfinite(torque)))
    assert _assert_frames_in_limits(torque_frames(pwm, hand_id=0)) == 4


_raw16 = st.integers(-32768, 32767)
_op = st.one_of(
    st.tuples(st.just("target"), vec16, any_float),
    st.tuples(st.just("pose"), st.integers(0, 3), st.lists(_raw16, min_size=4, max_size=4)),
    st.tuples(st.just("pose_set"), st.lists(_raw16, min_size=16, max_size=16)),
    st.tuples(st.just("frame"), st.integers(0, 0x7FF), st.binary(max_size=8), st.booleans()),
    st.tuples(st.just("advance"), st.floats(0.0, 0.02)),
)


def _run_ops(ops) -> int:
    """Feed the ops to a fresh core; check every emitted frame; return torque frames seen."""
    core = AllegroControlCore(AllegroDriverConfig())
    now = 0.0
    core.begin(now)
    torque_count = 0
    for op in ops:
        kind = op[0]
        if kind == "target":
            core.set_targets(op[1], op[2], now)
        elif kind == "pose":
            data = np.asarray(op[2], dtype="<i2").tobytes()
            core.handle_frame(can.Message(arbitration_id=wire_id(0x20 + op[1]), is_extended_id=False, data=data), now)
        elif kind == "pose_set":  # a complete cycle: the PD runs and a torque batch is due
            for finger in range(4):
                data = np.asarray(op[1][4 * finger : 4 * finger + 4], dtype="<i2").tobytes()
                core.handle_frame(
                    can.Message(arbitration_id=wire_id(0x20 + finger), is_extended_id=False, data=data), now
                )
        elif kind == "frame":
            msg = can.Message(
                arbitration_id=op[1],
                is_extended_id=False,
                data=op[2],
                is_remote_frame=op[3],
                dlc=len(op[2]) if not op[3] else 0,
            )
            core.handle_frame(msg, now)
        else:
            now += op[1]
        torque_count += _assert_frames_in_limits(core.update(now))
    stats = core.stats()
    assert stats.frames_received == sum({"pose": 1, "frame": 1, "pose_set": 4}.get(op[0], 0) for op in ops)
    assert torque_count % 4 == 0
    return torque_count


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(ops=st.lists(_op, min_size=1, max_size=80))
def test_driver_core_never_sends_an_out_of_limit_frame(ops):
    """Any interleaving of targets (NaN, inf, huge), positions (any counts), garbage frames
    and time steps: every torque frame stays within the per-joint PWM limits, and nothing
    raises out of the receive path."""
    _run_ops(ops)


def test_the_fuzz_ops_reach_the_torque_path():
    # The ops above do produce torque frames (the property is not vacuous), including
    # for extreme targets and encoder counts.
    extreme = [32767, -32768] * 8
    ops = [
        ("pose_set", extreme),
        ("target", np.full(16, 1e300), 0.0),
        ("pose_set", extreme[::-1]),
        ("advance", 0.003),
        ("target", np.full(16, -1e300), 0.003),
        ("pose_set", extreme),
    ]
    assert _run_ops(ops) == 12


_RIG = None


def _shared_rig():
    # One rig for all examples (building the MuJoCo model per example would dominate).
    global _RIG
    if _RIG is None:
        from primpc_drake.hardware.allegro.lockstep_rig import LockstepRig

        _RIG = LockstepRig()
        _RIG.step(2)
    return _RIG


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(targets=st.lists(vec16, min_size=1, max_size=15))
def test_no_target_sequence_puts_an_out_of_limit_frame_on_the_bus(targets):
    """End to end over the virtual bus: whatever targets arrive, the emulated hand never
    receives a torque frame beyond the hardware PWM limits."""
    rig = _shared_rig()
    for target in targets:
        rig.driver.set_position_targets(target, rig.clock())
        rig.step()
    assert rig.emulator.pwm_limit_violations == 0
    assert rig.driver.status().state is not DriverState.FAULTED


def teardown_module(module):
    if _RIG is not None:
        _RIG.close()
