"""The hardware diagram: the simulation's controller subdiagram, on LCM to the driver processes.

Drake's LCM systems and the receiver / sender systems (``systems.allegro_lcm``) around the
unchanged controller subdiagram (``diagrams.hardware``), its config (``config.hardware``),
the loop against a driver on LCM (a thread with an emulated hand on a ``virtual`` bus,
watchdog loosened for the shared GIL) and whole runs with the emulated hand and the driver
as their own processes (``run.hardware_run``). On a loaded two-core machine the planner is
tiny (N = 8, one thread), the driver's watchdogs are roomy and the assertions generous:
they check that commands flow, positions return, faults surface and the live view works,
not real-time quality (``primpc hardware --emulate`` and ``primpc driver soak`` report that).
"""

import dataclasses
import itertools
import os
import threading
import time
import uuid

import numpy as np
import pytest
from drake import lcmt_allegro_status
from pydrake.geometry import Meshcat
from pydrake.systems.framework import DiagramBuilder

from primpc_drake.config.hardware import CommandInterfaceConfig, HardwareConfig, ObjectPoseConfig, emulation_config
from primpc_drake.config.simulation import ControllerConfig, PlannerSettings, SimulationConfig, config_from_yaml
from primpc_drake.diagrams import controller as controller_module
from primpc_drake.diagrams import hardware as hardware_module
from primpc_drake.diagrams import live_view as live_view_module
from primpc_drake.diagrams import simulation as simulation_module
from primpc_drake.diagrams.hardware import build_hardware_diagram
from primpc_drake.hardware.allegro.config import AllegroDriverConfig, CanBusConfig, SafetyConfig
from primpc_drake.hardware.allegro.driver_status import AllegroHandFault
from primpc_drake.hardware.allegro.emulator import AllegroHandEmulator, EmulatorConfig
from primpc_drake.hardware.allegro.lcm_driver import AllegroLcmDriver, AllegroLcmDriverConfig
from primpc_drake.planning.optimizers import CemConfig
from primpc_drake.run.hardware_run import controller_metrics, format_report, run_hardware
from primpc_drake.systems.allegro_lcm import AllegroCommandSender, AllegroStatusReceiver, HostClockMap
from primpc_drake.systems.live_view import SIM_TIME_SLIDER
from primpc_drake.systems.mujoco_plant import MujocoPlant
from primpc_drake.systems.sampling_mpc import SamplingMpcConfig

_PORTS = itertools.count(7880 + 20 * (os.getpid() % 10))
TINY = PlannerSettings(num_samples=8, optimizer=CemConfig(num_elites=2), nthread=1)
# Room for a loaded shared box's stalls; the 10 ms rule is `primpc driver soak`'s to measure.
ROOMY = SafetyConfig(position_timeout_s=0.2, info_timeout_s=0.5, command_timeout_periods=100.0, startup_timeout_s=3.0)


def tiny_config(
    timing: str = "realtime",
    pose: str = "fake_udp",
    seconds: float = 1.0,
    ramp_s: float = 0.3,
    safety: SafetyConfig = ROOMY,
) -> HardwareConfig:
    """The emulated rig's config: tiny planner, roomy watchdogs."""
    return emulation_config(
        HardwareConfig(
            task="hold",
            duration_s=seconds,
            controller=ControllerConfig(mpc=SamplingMpcConfig(timing=timing), planner=TINY),
            driver=AllegroDriverConfig(safety=safety),
            interface=CommandInterfaceConfig(command_ramp_s=ramp_s),
            object_pose=ObjectPoseConfig(source=pose),
        )
    )


def _url() -> str:
    return f"udpm://239.255.76.67:{next(_PORTS)}?ttl=0"


@pytest.fixture(scope="module")
def meshcat():
    return Meshcat()


# -- structure and config (nothing started) ---------------------------------------------


@pytest.mark.slow
def test_the_controller_subdiagram_is_the_one_the_simulation_builds(monkeypatch):
    # One function builds both: both diagrams add their controller with live_view.add_controller,
    # which calls the controller module's builder.
    assert hardware_module.add_controller is live_view_module.add_controller
    assert simulation_module.add_controller is live_view_module.add_controller
    assert live_view_module.build_controller_diagram is controller_module.build_controller_diagram
    calls = []
    original = controller_module.build_controller_diagram

    def spy(*args, **kwargs):
        parts = original(*args, **kwargs)
        calls.append((args, kwargs, parts))
        return parts

    monkeypatch.setattr(live_view_module, "build_controller_diagram", spy)
    sim = simulation_module.build_simulation_diagram(SimulationConfig(controller=ControllerConfig(planner=TINY)))
    hw = build_hardware_diagram(tiny_config(), lcm_url=_url())
    try:
        assert len(calls) == 2
        (sim_args, sim_kwargs, sim_parts), (hw_args, hw_kwargs, hw_parts) = calls
        assert hw_parts is hw.controller and hw.controller.diagram in hw.diagram.GetSystems()
        # Same arguments apart from the MPC timing (realtime on hardware).
        assert sim_kwargs == hw_kwargs
        assert sim_args[0].estimator == hw_args[0].estimator and sim_args[0].source == hw_args[0].source
        assert sim_args[0].planner == hw_args[0].planner and hw_args[0].mpc.timing == "realtime"
        assert sim_args[1].nu == hw_args[1].nu and sim_args[1].nq == hw_args[1].nq  # the same twin scene
        assert sim_args[1].opt.timestep == hw_args[1].opt.timestep

        def ports(diagram):
            return (
                {
                    diagram.get_input_port(i).get_name(): diagram.get_input_port(i).size()
                    for i in range(diagram.num_input_ports())
                },
                {diagram.get_output_port(i).get_name() for i in range(diagram.num_output_ports())},
            )

        assert ports(sim_parts.diagram) == ports(hw_parts.diagram)
        inner = {s.get_name() for s in hw_parts.diagram.GetSystems()}
        assert inner == {s.get_name() for s in sim_parts.diagram.GetSystems()}
        # The LCM side has MujocoPlant's ports: the command in, positions and the pose out.
        plant = sim.plant
        assert isinstance(plant, MujocoPlant)
        assert hw.sender.GetInputPort("joint_command").size() == plant.GetInputPort("joint_command").size() == 16
        assert hw.receiver.GetOutputPort("joint_positions").size() == plant.GetOutputPort("joint_positions").size()
        assert hw.pose.GetOutputPort("object_pose").size() == plant.GetOutputPort("object_pose").size()
        assert hw.diagram.num_input_ports() == 0  # closed loop
    finally:
        sim.close()
        hw.close()


@pytest.mark.slow
def test_hardware_config_loads_from_yaml_and_names_bad_fields():
    text = """
task: hold
driver: {bus: {interface: pcan, channel: PCAN_USBBUS1}, safety: {position_timeout_s: 0.02}}
object_pose: {source: mocap, mocap: {protocol: pose_udp, port: 9000, multicast_group: null}}
controller: {planner: {num_samples: 64}}
"""
    config = config_from_yaml(data=text, schema=HardwareConfig)
    assert config.driver.bus.interface == "pcan" and config.driver.safety.position_timeout_s == 0.02
    assert config.object_pose.mocap.multicast_group is None and config.controller.mpc.timing == "realtime"
    assert config.controller.planner.num_samples == 64
    with pytest.raises(ValueError, match=r"driver.safety: unknown field.*position_timeout_sec"):
        config_from_yaml(data="driver: {safety: {position_timeout_sec: 1}}", schema=HardwareConfig)
    with pytest.raises(ValueError, match="timing must be 'realtime'"):
        config_from_yaml(data="controller: {mpc: {timing: simulated}}", schema=HardwareConfig)
    with pytest.raises(ValueError, match="object_pose.*source"):
        config_from_yaml(data="object_pose: {source: vicon}", schema=HardwareConfig)


# -- the LCM systems, and the loop against a driver thread ------------------------------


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


@pytest.mark.timeout(90)
def test_the_lcm_loop_runs_against_a_driver_and_stops_when_the_driver_goes():
    bus = CanBusConfig("virtual", f"lcm-diagram-{uuid.uuid4().hex[:8]}")
    url = _url()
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
            hw = build_hardware_diagram(
                tiny_config(timing="off", pose="constant", ramp_s=0.2), lcm_url=url, status_timeout_s=0.5
            )
            with hw:
                simulator = hw.make_simulator(1.0)
                hw.initialize(simulator, startup_wait_s=10.0)
                hw.advance_to(simulator, 1.0)
                metrics = controller_metrics(hw, simulator.get_context(), 1.0)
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


# -- whole runs: emulated hand, driver and controller as processes -----------------------


@pytest.mark.slow
@pytest.mark.timeout(180)
def test_a_silenced_hand_ends_the_run_faulted_with_the_drivers_message_and_torque_off():
    # The position watchdog is the one under test: the status-poll watchdog (which would
    # also see a silent hand) has a longer limit, and the driver's must fire before the
    # controller's status timeout (100 ms) ends the run without it.
    safety = dataclasses.replace(ROOMY, position_timeout_s=0.05)
    config = tiny_config(timing="off", pose="constant", seconds=3.0, safety=safety)
    result = run_hardware(config, emulate=True, faults=("silence@1",))  # no frames at all from 1 s on
    assert result.status == "faulted"
    assert "no position frames from the" in result.error
    metrics = result.metrics
    assert metrics["simulated_s"] < 2.0 and metrics["driver"]["outcome"] == "faulted"
    assert not metrics["emulator"]["servo_on_at_exit"]  # zero torque, SYSTEM_OFF
    report = format_report(metrics)
    assert "FAULT:" in report and "no position frames" in report


@pytest.mark.slow
@pytest.mark.timeout(180)
def test_a_run_whose_object_pose_never_arrives_fails_and_says_why():
    config = tiny_config(timing="off", seconds=0.6)
    # A motion-capture receiver on a free loopback port that nothing sends to.
    silent = dataclasses.replace(
        config.object_pose.mocap, protocol="pose_udp", bind_address="127.0.0.1", port=0, multicast_group=None
    )
    pose = dataclasses.replace(config.object_pose, source="mocap", mocap=silent)
    result = run_hardware(dataclasses.replace(config, object_pose=pose), emulate=True)
    assert result.status == "failed", result.error
    assert "never valid" in result.error and "'mocap'" in result.error
    assert result.metrics["estimate_valid_fraction"] == 0.0
    assert "FAILED: the state estimate was never valid" in format_report(result.metrics)


@pytest.mark.slow
@pytest.mark.timeout(180)
def test_primpc_hardware_meshcat_shows_the_estimate_and_takes_sliders(meshcat):
    config = tiny_config(seconds=0.5)

    def move_slider(hw):  # once the hand streams, before the first planner update
        meshcat.SetSliderValue("num_samples", 10)

    result = run_hardware(config, emulate=True, meshcat=meshcat, on_started=move_slider)
    assert result.status == "completed", result.error
    tuning = result.metrics["live_tuning"]
    assert tuning["initial"]["num_samples"] == 8 and tuning["final"]["num_samples"] == 10
    assert [c["num_samples"] for c in tuning["changes"]] == [10.0]
    assert result.metrics["config"]["controller"]["planner"]["num_samples"] == 10
    # The view drew the estimate up to the end (its last drawing within 1/30 s of it).
    assert meshcat.GetSliderValue(SIM_TIME_SLIDER) == pytest.approx(0.5, abs=0.034)
    assert meshcat.HasPath("/primpc_live/scene")
