"""The controller process's diagram (``diagrams.hardware_lcm``): Drake's LCM systems and
the receiver / sender systems (``systems.allegro_lcm``) around the unchanged controller
subdiagram, against a driver loop on LCM (here a thread with an emulated hand on a
``virtual`` bus, watchdog loosened for the shared GIL; the real layout uses processes)."""

import itertools
import threading
import time
import uuid

import numpy as np
import pytest
from drake import lcmt_allegro_status
from pydrake.systems.framework import DiagramBuilder

from primpc_drake.diagrams.config import ControllerConfig, PlannerSettings
from primpc_drake.diagrams.hardware import HardwareConfig, ObjectPoseConfig
from primpc_drake.diagrams.hardware_lcm import build_lcm_hardware_diagram, lcm_run_metrics
from primpc_drake.hardware.allegro_config import AllegroDriverConfig, CanBusConfig, SafetyConfig
from primpc_drake.hardware.allegro_emulator import AllegroHandEmulator, EmulatorConfig
from primpc_drake.hardware.allegro_lcm_driver import AllegroLcmDriver, AllegroLcmDriverConfig
from primpc_drake.hardware.driver_status import AllegroHandFault
from primpc_drake.planning.optimizers import CemConfig
from primpc_drake.systems.allegro_hardware import AllegroHardwareConfig
from primpc_drake.systems.allegro_lcm import AllegroCommandSender, AllegroStatusReceiver, HostClockMap
from primpc_drake.systems.sampling_mpc import SamplingMpcConfig

_PORTS = itertools.count(7880)
TINY = PlannerSettings(num_samples=8, optimizer=CemConfig(num_elites=2), nthread=1)


def _status(utime, q):
    msg = lcmt_allegro_status()
    msg.utime, msg.num_joints = utime, 16
    msg.joint_position_measured = [float(v) for v in q]
    msg.joint_velocity_estimated = [0.0] * 16
    msg.joint_position_commanded = [0.0] * 16
    msg.joint_torque_commanded = [0.5] * 16
    return msg


def test_receiver_maps_driver_utime_to_drake_time_and_sender_ramps_from_the_measured_posture():
    clock_map = HostClockMap(clock=lambda: 100.0)
    builder = DiagramBuilder()
    receiver = builder.AddSystem(AllegroStatusReceiver(clock_map, 0.003, 0.1))
    sender = builder.AddSystem(AllegroCommandSender(clock_map, 0.003, ramp_s=0.03))
    builder.Connect(receiver.GetOutputPort("joint_positions"), sender.GetInputPort("joint_positions"))
    builder.ExportInput(receiver.GetInputPort("lcmt_allegro_status"), "status")
    builder.ExportInput(sender.GetInputPort("joint_command"), "command")
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    from pydrake.systems.analysis import Simulator

    q0, command = np.full(16, 0.2), np.full(16, 0.5)
    diagram.get_input_port(0).FixValue(context, _status(100_000_000 - 2_000, q0))  # stamped 2 ms before "now"
    diagram.get_input_port(1).FixValue(context, command)
    simulator = Simulator(diagram, context)
    clock_map.sync(0.0)
    # Before a status arrived, the sender sends nothing the driver accepts.
    msg = sender.GetOutputPort("lcmt_allegro_command").Eval(sender.GetMyContextFromRoot(context))
    assert (msg.num_joints, msg.num_torques) == (0, 0)
    simulator.AdvanceTo(0.0151)  # half the ramp
    rx = receiver.GetMyContextFromRoot(context)
    enc = receiver.GetOutputPort("joint_positions").Eval(rx)
    assert enc[0] == pytest.approx(-0.002) and np.allclose(enc[1:], q0)
    link = receiver.GetOutputPort("driver_link").Eval(rx)
    assert link[1] == 1 and link[2] == pytest.approx(2.0)  # one message; |0.5 * ones(16)| = 2
    # The sender sees the posture the receiver latched at t = 0 from its next update (3 ms) on:
    # at the update of t = 15 ms, s = (15 - 3) / 30 = 0.4; stamped with that update's time.
    msg = sender.GetOutputPort("lcmt_allegro_command").Eval(sender.GetMyContextFromRoot(context))
    assert msg.num_joints == 16 and msg.num_torques == 0 and msg.utime == int(round((100.0 + 0.015) * 1e6))
    assert np.allclose(msg.joint_position, q0 + 0.4 * (command - q0))
    # The status stays the same message: after status_timeout_s the receiver ends the run.
    status = simulator.AdvanceTo(0.2)
    assert status.reason().name == "kReachedTerminationCondition"
    assert "no ALLEGRO_STATUS" in receiver.message and "driver process stopped or faulted" in receiver.message


def _config(seconds: float) -> HardwareConfig:
    return HardwareConfig(
        task="hold",
        duration_s=seconds,
        controller=ControllerConfig(mpc=SamplingMpcConfig(timing="off"), planner=TINY),
        interface=AllegroHardwareConfig(command_ramp_s=0.2),
        object_pose=ObjectPoseConfig(source="constant"),
    )


@pytest.mark.timeout(90)
def test_the_lcm_loop_runs_against_a_driver_and_stops_when_the_driver_goes():
    bus = CanBusConfig("virtual", f"lcm-diagram-{uuid.uuid4().hex[:8]}")
    url = f"udpm://239.255.76.67:{next(_PORTS)}?ttl=0"
    safety = SafetyConfig(
        position_timeout_s=0.2, command_timeout_periods=50.0, startup_timeout_s=3.0, info_timeout_s=0.0
    )
    driver = AllegroLcmDriver(
        AllegroLcmDriverConfig(driver=AllegroDriverConfig(bus=bus, safety=safety), lcm_url=url, duration_s=30.0)
    )
    report = {}
    with AllegroHandEmulator(EmulatorConfig(bus=bus)) as emulator:
        emulator.start()
        thread = threading.Thread(target=lambda: report.update(driver.run()))
        thread.start()
        try:
            hw = build_lcm_hardware_diagram(_config(1.0), lcm_url=url, status_timeout_s=0.5)
            with hw:
                simulator = hw.make_simulator(1.0)
                hw.initialize(simulator, startup_wait_s=10.0)
                hw.advance_to(simulator, 1.0)
                metrics = lcm_run_metrics(hw, simulator.get_context(), 1.0)
                t, sent = hw.log(simulator.get_context(), "sent_command")
                _, measured = hw.log(simulator.get_context(), "joint_positions")
                driver.request_stop()
                thread.join(10.0)
                with pytest.raises(AllegroHandFault, match="no ALLEGRO_STATUS"):
                    hw.advance_to(simulator, 2.0)
        finally:
            driver.request_stop()
            thread.join(10.0)
            time.sleep(0.05)
    assert metrics["status_messages"] > 30 and metrics["estimate_valid_fraction"] > 0.5  # shared GIL here
    assert report["outcome"] == "stopped" and report["lcm"]["commands_received"] > 100
    assert report["lcm"]["refusals"].get("driver", 0) == 0  # utime only ever increases
    late = t > 0.7
    assert np.median(np.abs(measured[late, 1:] - sent[late])) < 0.1 and not emulator.servo_on  # gravity sag
