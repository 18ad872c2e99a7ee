"""``primpc driver allegro``'s loop (``hardware.allegro.lcm_driver``): LCM commands in,
``lcmt_allegro_status`` out, position and torque modes, refusals, a fault ending the run.
Driver and emulator share this process here (python-can ``virtual`` bus; watchdog
loosened for the shared GIL); the process layout itself is tested in test_driver_processes."""

import itertools
import threading
import time
import uuid

import numpy as np
import pytest
from drake import lcmt_allegro_command, lcmt_allegro_status

from primpc_drake.hardware.allegro.config import AllegroDriverConfig, CanBusConfig, SafetyConfig
from primpc_drake.hardware.allegro.emulator import AllegroHandEmulator, EmulatorConfig
from primpc_drake.hardware.allegro.lcm_driver import AllegroLcmDriver, AllegroLcmDriverConfig, decode_allegro_command
from primpc_drake.hardware.allegro.limits import JOINT_LOWER_RAD, JOINT_UPPER_RAD
from primpc_drake.hardware.allegro.protocol import StatusBit
from primpc_drake.hardware.transport.lcm_udp import LcmUdp

_PORTS = itertools.count(7850)
MID = 0.5 * (JOINT_LOWER_RAD + JOINT_UPPER_RAD)


def _command(q=None, tau=None, utime=0):
    msg = lcmt_allegro_command()
    msg.utime = utime
    msg.num_joints, msg.joint_position = (0, []) if q is None else (len(q), [float(v) for v in q])
    msg.num_torques, msg.joint_torque = (0, []) if tau is None else (len(tau), [float(v) for v in tau])
    return msg


def test_command_modes_decode_and_others_are_refused_with_the_reason():
    q, tau, why = decode_allegro_command(_command(q=MID))
    assert why == "" and tau is None and q.tolist() == MID.tolist()
    q, tau, why = decode_allegro_command(_command(tau=np.full(16, 0.1)))
    assert why == "" and q is None and tau.tolist() == [0.1] * 16
    assert decode_allegro_command(_command(q=MID, tau=np.zeros(16)))[2] == ""
    assert "num_joints=3" in decode_allegro_command(_command(q=[0.0, 0.0, 0.0]))[2]
    assert "num_joints=0, num_torques=0" in decode_allegro_command(_command())[2]


def test_config_errors_name_the_field():
    for field, value in (("lcm_url", "tcp://x"), ("duration_s", -1.0), ("rt_priority", 120), ("status_channel", "")):
        with pytest.raises(ValueError, match=f"AllegroLcmDriverConfig.{field}"):
            AllegroLcmDriverConfig(**{field: value})


class _Rig:
    """Emulator thread + driver loop thread on one virtual channel; LCM on a private port."""

    def __init__(self, seconds: float):
        bus = CanBusConfig("virtual", f"lcm-driver-{uuid.uuid4().hex[:8]}")
        safety = SafetyConfig(position_timeout_s=0.2, startup_timeout_s=3.0, info_timeout_s=0.0)
        self.url = f"udpm://239.255.76.67:{next(_PORTS)}?ttl=0"
        self.emulator = AllegroHandEmulator(EmulatorConfig(bus=bus))
        self.process = AllegroLcmDriver(
            AllegroLcmDriverConfig(
                driver=AllegroDriverConfig(bus=bus, safety=safety), lcm_url=self.url, duration_s=seconds
            )
        )
        self.lcm = LcmUdp(self.url)
        self.status: list = []
        self.lcm.subscribe("ALLEGRO_STATUS", lambda ch, data: self.status.append(lcmt_allegro_status.decode(data)))
        self.report = None
        self.thread = threading.Thread(target=self._run)

    def _run(self):
        self.report = self.process.run()

    def __enter__(self):
        self.emulator.start()
        self.thread.start()
        return self

    def send_for(self, seconds: float, make) -> None:
        """Publish ``make(utime)`` every 3 ms for ``seconds``, collecting status meanwhile."""
        end = next_s = time.monotonic()
        end += seconds
        while time.monotonic() < end and self.thread.is_alive():
            self.lcm.publish("ALLEGRO_COMMAND", make(int(time.monotonic() * 1e6)).encode())
            next_s += 0.003
            while time.monotonic() < next_s:
                self.lcm.handle(max(0.0, next_s - time.monotonic()))

    def __exit__(self, *exc):
        self.thread.join(10.0)
        time.sleep(0.05)  # the emulator thread takes the driver's last frames
        self.lcm.close()
        self.emulator.close()


@pytest.mark.timeout(60)
def test_position_commands_over_lcm_move_the_hand_and_status_streams_back():
    with _Rig(seconds=2.5) as rig:
        rig.send_for(0.5, lambda utime: _command(q=[0.0] * 3, utime=utime))  # refused: wrong size
        rig.send_for(1.5, lambda utime: _command(q=MID, utime=utime))
    report = rig.report
    assert report["outcome"] == "stopped" and report["fault"]["message"] is None
    assert report["lcm"]["refusals"]["bad_size"] > 100  # ~0.5 s of them
    assert report["lcm"]["commands_received"] > report["lcm"]["commands_refused"]
    last = rig.status[-1]
    assert len(rig.status) > 100 and last.num_joints == 16
    tracking = [np.array_equal(s.joint_position_commanded, MID) for s in rig.status]
    assert sum(tracking) > 50  # while our commands were fresh it tracked exactly them
    assert np.max(np.abs(np.asarray(last.joint_position_measured) - MID)) < 0.15
    utimes = [s.utime for s in rig.status]
    assert utimes == sorted(utimes) and len(set(utimes)) == len(utimes)  # one status per position set
    assert report["command_period_jitter_s"]["samples"] > 100 and not rig.emulator.servo_on  # stopped cleanly


@pytest.mark.timeout(60)
def test_torque_commands_over_lcm_reach_the_hand_clamped():
    with _Rig(seconds=1.5) as rig:
        rig.send_for(1.0, lambda utime: _command(tau=np.full(16, 0.05), utime=utime))
    assert rig.report["outcome"] == "stopped"
    # Each status reports the torques on the bus: ours while fresh (a stale command holds position).
    ours = [np.allclose(s.joint_torque_commanded, 0.05, atol=1 / 1200) for s in rig.status]
    assert sum(ours) > 100


@pytest.mark.timeout(60)
def test_a_fault_ends_the_loop_with_the_reason_and_the_hand_off():
    with _Rig(seconds=10.0) as rig:
        rig.send_for(0.4, lambda utime: _command(q=MID, utime=utime))
        rig.emulator.set_fault_bits(StatusBit.HIGH_TEMPERATURE_FAULT)
        rig.send_for(2.0, lambda utime: _command(q=MID, utime=utime))
    report = rig.report
    assert report["outcome"] == "faulted" and report["fault"]["kind"] == "fault_bit"
    assert "high temperature" in report["fault"]["message"] and report["wall_s"] < 5.0, report
    assert not rig.emulator.servo_on


@pytest.mark.timeout(60)
def test_a_command_flood_does_not_starve_the_can_loop():
    with _Rig(seconds=1.5) as rig:
        end = time.monotonic() + 1.0
        payload = _command(q=MID, utime=0).encode()
        while time.monotonic() < end:
            rig.lcm.publish("ALLEGRO_COMMAND", payload)  # as fast as Python can; same utime: all accepted
    report = rig.report
    assert report["outcome"] == "stopped", report["fault"]
    assert report["can"]["control_cycles"] > 200 and report["lcm"]["status_published"] > 50
