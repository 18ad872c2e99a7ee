"""The hardware diagram: the simulation's controller subdiagram on the Allegro driver.

Real-time runs against the emulated hand (python-can virtual bus, in this process) on a
loaded two-core machine: the planner is tiny (N = 8, one thread), the driver's
watchdogs are relaxed (as ``hil_demo --position-timeout-ms 50`` suggests) and the
assertions are generous -- they check that commands flow, positions return and faults
surface, not real-time quality (``primpc hardware --emulate`` reports that).
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import time

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator, SimulatorStatus

from primpc_drake.cli.hardware import add_hardware_parser
from primpc_drake.diagrams import controller as controller_module
from primpc_drake.diagrams import hardware as hardware_module
from primpc_drake.diagrams import live_view as live_view_module
from primpc_drake.diagrams import simulation as simulation_module
from primpc_drake.diagrams.config import ControllerConfig, PlannerSettings, SimulationConfig, config_from_yaml
from primpc_drake.diagrams.hardware import (
    HardwareConfig,
    ObjectPoseConfig,
    build_hardware_diagram,
    emulated_hand,
    emulation_config,
)
from primpc_drake.hardware.allegro_config import SafetyConfig
from primpc_drake.hardware.allegro_protocol import StatusBit
from primpc_drake.hardware.clock import ManualClock
from primpc_drake.hardware.driver_status import AllegroHandFault, DriverState, DriverStatus
from primpc_drake.hardware.pose_sources import ConstantPoseSource
from primpc_drake.planning.optimizers import CemConfig
from primpc_drake.sim.hardware_run import format_report, run_hardware
from primpc_drake.systems.allegro_hardware import (
    HARDWARE_STATUS_FIELDS,
    AllegroHardwareConfig,
    AllegroHardwareInterface,
)
from primpc_drake.systems.mujoco_plant import MujocoPlant
from primpc_drake.systems.sampling_mpc import SamplingMpcConfig

pytestmark = pytest.mark.slow  # closed loops, processes, notebooks: deselect with -m 'not slow'

TINY = PlannerSettings(num_samples=8, optimizer=CemConfig(num_elites=2), nthread=1)
RELAXED = SafetyConfig(position_timeout_s=0.2, command_timeout_periods=50.0, startup_timeout_s=3.0)


def tiny_config(
    timing: str = "realtime", pose: str = "fake_udp", safety: SafetyConfig = RELAXED, seconds: float = 1.0
) -> HardwareConfig:
    config = HardwareConfig(
        duration_s=seconds,
        controller=ControllerConfig(mpc=SamplingMpcConfig(timing=timing), planner=TINY),
        interface=AllegroHardwareConfig(startup_wait_s=3.0, command_ramp_s=0.3),
        object_pose=ObjectPoseConfig(source=pose),
    )
    config = emulation_config(config)
    return dataclasses.replace(config, driver=dataclasses.replace(config.driver, safety=safety))


def wait_until(condition, timeout_s: float = 2.0) -> bool:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if condition():
            return True
        time.sleep(0.005)
    return condition()


def status_of(hw, root_context) -> dict[str, float]:
    return hw.hardware.status_vector(hw.hardware.GetMyContextFromRoot(root_context))


# -- structure (no hardware started) -------------------------------------------------------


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
    hw = build_hardware_diagram(tiny_config())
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
        # The hardware interface has MujocoPlant's ports (plus its own status outputs).
        plant, hardware = sim.plant, hw.hardware
        assert isinstance(plant, MujocoPlant)
        assert hardware.GetInputPort("joint_command").size() == plant.GetInputPort("joint_command").size() == 16
        for name in ("joint_positions", "object_pose"):
            assert hardware.GetOutputPort(name).size() == plant.GetOutputPort(name).size()
        assert hardware.GetOutputPort("hardware_status").size() == len(HARDWARE_STATUS_FIELDS)
        assert hw.diagram.num_input_ports() == 0  # closed loop
    finally:
        sim.close()
        hw.close()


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


# -- the interface alone, with a scripted driver (no threads, no real time) -----------------


class ScriptedDriver:
    """The driver API with positions and faults set by the test."""

    def __init__(self, clock):
        self.clock = clock
        self.targets: list[tuple[float, np.ndarray]] = []
        self.q = np.full(16, 0.2)
        self.stamp = math.nan
        self.state = DriverState.STOPPED
        self.message = "not started"

    def start(self):
        self.state, self.message = DriverState.OK, "tracking targets"
        self.stamp = self.clock()

    def stop(self):
        self.state = DriverState.STOPPED

    def wait_for_positions(self, timeout_s):
        return math.isfinite(self.stamp)

    def status(self):
        return DriverStatus(self.state, self.message)

    def latest_positions(self):
        return self.q.copy(), self.stamp

    def set_position_targets(self, q, time_s):
        if self.state is DriverState.FAULTED:
            return False
        self.targets.append((time_s, np.array(q)))
        return True


def test_interface_maps_host_stamps_to_drake_time_ramps_and_latches_a_fault():
    clock = ManualClock(100.0)
    driver = ScriptedDriver(clock)
    pose = np.array([0.01, 0.02, 0.1, 1.0, 0.0, 0.0, 0.0])
    system = AllegroHardwareInterface(
        driver,
        ConstantPoseSource(pose, clock=clock),
        AllegroHardwareConfig(command_ramp_s=0.03),
        initial_pose=pose,
        clock=clock,
    )
    context = system.CreateDefaultContext()
    system.get_input_port(0).FixValue(context, np.full(16, 1.2))
    simulator = Simulator(system, context)
    simulator.Initialize()  # starts the driver; offset = 100 s
    assert system.clock_offset_s == pytest.approx(100.0)
    for k in range(11):  # host clock and Drake time advance together: the update at 3k ms sees 100 s + 3k ms
        if k:
            clock.advance(0.003)
        driver.stamp, driver.q = clock() - 0.001, np.full(16, 0.2 + 0.01 * k)
        simulator.AdvanceTo(0.003 * k + 0.0015)
    enc = system.GetOutputPort("joint_positions").Eval(context)
    assert enc[0] == pytest.approx(0.029, abs=1e-9) and enc[1] == pytest.approx(0.3)  # stamp 100.029 -> 0.029 s
    moc = system.GetOutputPort("object_pose").Eval(context)
    assert moc[0] == pytest.approx(0.03, abs=1e-9) and np.allclose(moc[1:], pose)
    times = [t for t, _ in driver.targets]
    assert times == sorted(times) and len(times) == 11  # t = 0, 3, ..., 30 ms
    first, mid = driver.targets[0][1], driver.targets[5][1]
    assert np.allclose(first, 0.2) and np.allclose(mid, 0.2 + 0.5 * (1.2 - 0.2))  # ramp from q0, half way
    assert np.allclose(driver.targets[-1][1], 1.2)
    status = system.status_vector(context)
    assert status["driver_state"] == 1.0 and status["faulted"] == 0.0 and status["targets_sent"] == 11
    assert status["encoder_age_s"] == pytest.approx(0.001, abs=1e-9)
    assert abs(status["realtime_lag_s"]) < 1e-9

    driver.state, driver.message = DriverState.FAULTED, "no position frames from the index finger for 12 ms"
    clock.advance(0.003)
    result = simulator.AdvanceTo(1.0)
    assert result.reason() == SimulatorStatus.ReturnReason.kReachedTerminationCondition
    assert context.get_time() == pytest.approx(0.033) and "no position frames" in result.FormatMessage()
    assert system.faulted(context) and system.status_vector(context)["driver_state"] == 3.0
    assert system.status_message(context) == driver.message
    assert np.isclose(system.GetOutputPort("joint_positions").Eval(context)[0], 0.029)  # frozen
    with pytest.raises(AllegroHandFault, match="index finger"):
        simulator.AdvanceTo(1.0)
    system.close()
    assert driver.state is DriverState.STOPPED


# -- real time against the emulator ----------------------------------------------------------


@pytest.mark.timeout(60)
def test_one_second_against_the_emulator_commands_flow_and_positions_return():
    config = tiny_config()
    hw = build_hardware_diagram(config)
    with emulated_hand(config) as emulator, hw:
        simulator = hw.make_simulator()
        hw.initialize(simulator)
        hw.advance_to(simulator, 1.0)
        context = simulator.get_context()
        status = status_of(hw, context)
        driver_stats = hw.driver.stats()
        t, sent = hw.log(context, "sent_command")
        _, measured = hw.log(context, "joint_positions")
        _, pose = hw.log(context, "object_pose")
        _, info = hw.log(context, "plan_info")
        _, estimate = hw.log(context, "estimate")
        q_final = emulator.q_rad
        hw.close()  # zero torque, SYSTEM_OFF, stop streaming
        servo_off = wait_until(lambda: not emulator.servo_on and not emulator.streaming)

    assert context.get_time() == pytest.approx(1.0)
    assert status["faulted"] == 0.0, hw.driver.status().message
    # Commands flow: one per 3 ms update, accepted by the driver, torque on the bus.
    assert status["targets_sent"] >= 300 and status["targets_rejected"] == 0
    assert driver_stats.targets_accepted >= 300 and driver_stats.control_cycles > 100
    assert emulator.torque_frames_received > 4 * 100 and emulator.pwm_limit_violations == 0
    # Positions return: capture times advance, and the hand follows the (ramped) commands.
    # (Row 0 is logged inside Initialize, before HardwareDiagram.initialize re-syncs the clocks.)
    captures = measured[1:][np.isfinite(measured[1:, 0]), 0]
    assert captures.size > 0.9 * t.size and np.all(np.diff(captures) >= 0)
    assert np.unique(captures).size > 100
    assert np.max(np.abs(measured[-1, 1:] - q_final)) < 0.2  # what the diagram saw is the hand
    start_gap = np.abs(measured[1, 1:] - sent[-1]).mean()  # zero pose vs. the commands (near the grasp)
    late = t > config.interface.command_ramp_s + 0.2
    assert np.abs(measured[late, 1:] - sent[late]).mean() < 0.5 * start_gap  # the hand went where commanded
    # The fixed pose streamed over loopback UDP reaches the controller.
    assert np.isfinite(pose[-1, 0]) and np.allclose(pose[-1, 1:], hw.fixed_pose, atol=1e-9)
    assert hw.pose_source.stats().poses > 20
    # The controller ran: a valid estimate and at least one plan from the real-time worker.
    assert estimate[5:, 0].mean() > 0.8
    assert info[:, 0].max() >= 1
    assert servo_off  # close() switched the hand off


@pytest.mark.timeout(60)
def test_a_fault_injected_in_the_hand_stops_the_simulation_with_the_drivers_message():
    config = tiny_config(timing="off", pose="constant")
    hw = build_hardware_diagram(config)
    with emulated_hand(config) as emulator, hw:
        simulator = hw.make_simulator()
        hw.initialize(simulator)
        assert hw.advance_to(simulator, 0.6).reason() == SimulatorStatus.ReturnReason.kReachedBoundaryTime
        # Timing off: constant commands after the 0.3 s ramp, which the hand tracks.
        t, sent = hw.log(simulator.get_context(), "sent_command")
        _, measured = hw.log(simulator.get_context(), "joint_positions")
        late = t > 0.5
        assert np.median(np.abs(measured[late, 1:] - sent[late])) < 0.1  # gravity sag included
        emulator.set_fault_bits(StatusBit.HIGH_TEMPERATURE_FAULT)  # seen at the next HAND_INFO poll (6 ms)
        result = simulator.AdvanceTo(3.0)  # the plain Simulator call
        context = simulator.get_context()
        assert result.reason() == SimulatorStatus.ReturnReason.kReachedTerminationCondition
        assert "hand reports a fault" in result.FormatMessage()
        assert context.get_time() < 2.0
        status = status_of(hw, context)
        assert status["faulted"] == 1.0 and status["driver_state"] == 3.0
        assert status["fault_time_s"] == pytest.approx(context.get_time())
        hardware_context = hw.hardware.GetMyContextFromRoot(context)
        assert "hand reports a fault" in hw.hardware.status_message(hardware_context)
        assert wait_until(lambda: not emulator.servo_on)  # the driver's fault reaction: zero torque, SYSTEM_OFF
        with pytest.raises(AllegroHandFault, match="hand reports a fault"):
            simulator.AdvanceTo(3.0)  # a caller that ignored the early return
        with pytest.raises(AllegroHandFault, match="hand reports a fault"):
            hw.advance_to(simulator, 3.0)


@pytest.mark.timeout(60)
def test_the_cli_runner_reports_a_silenced_hand_as_a_fault():
    # The position watchdog is the one under test: the status-poll watchdog (which would
    # also see a silent hand) gets a longer limit.
    safety = dataclasses.replace(RELAXED, position_timeout_s=0.05, info_timeout_s=0.5)
    config = tiny_config(timing="off", pose="constant", safety=safety, seconds=3.0)
    result = run_hardware(
        config, emulate=True, on_started=lambda hw, emulator: emulator.silence()
    )  # no frames at all from now on
    assert result.status == "faulted"
    assert "no position frames from the" in result.error
    metrics = result.metrics
    assert metrics["simulated_s"] < 2.0 and metrics["driver"]["faulted"]
    report = format_report(metrics, emulate=True)
    assert "FAULT:" in report and "no position frames" in report


@pytest.mark.timeout(60)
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
    assert result.metrics["planner"]["estimate_valid_fraction"] == 0.0
    assert "FAILED: the state estimate was never valid" in format_report(result.metrics, emulate=True)


@pytest.mark.timeout(60)
def test_primpc_hardware_emulate_reports_rate_jitter_frames_and_tracking(capsys, tmp_path):
    # One process, one GIL: both watchdogs get room for a loaded box's stalls.
    roomy = tmp_path / "hw.yaml"
    roomy.write_text("driver: {safety: {position_timeout_s: 0.2, info_timeout_s: 0.5}}\n")
    parser = argparse.ArgumentParser(prog="primpc")
    add_hardware_parser(parser.add_subparsers(dest="command", required=True))
    args = parser.parse_args(
        [
            "hardware",
            "--emulate",
            "--in-process",
            "--seconds",
            "1.0",
            "--samples",
            "8",
            "--threads",
            "1",
            "--config",
            str(roomy),
        ]
    )
    assert args.func(args) == 0
    out = capsys.readouterr().out
    for text in (
        "command rate:",
        "jitter of the 333 Hz command period",
        "frames lost:",
        "tracking error",
        "fake mocap: fixed pose streamed over loopback UDP",
    ):
        assert text in out, out
