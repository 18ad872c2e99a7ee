"""The closed loop on the hand: Allegro driver + pose source + the controller subdiagram.

    hardware.joint_positions --> controller.joint_positions
    hardware.object_pose     --> controller.object_pose
    controller.joint_command --> hardware.joint_command

The controller is :func:`diagrams.controller.build_controller_diagram`, unchanged and
built exactly as the simulation diagram builds it (same task registry, same twin
scene builder at ``twin.timestep_s``); only the plant side differs:
``systems.allegro_hardware.AllegroHardwareInterface`` (the driver and a pose source
behind ``MujocoPlant``'s ports) instead of ``MujocoPlant``. The MPC runs with timing
``realtime`` (planner in a worker thread; ``off`` is allowed for tests and a "hold the
keyframe" baseline; ``simulated`` is refused: a modelled latency means nothing on a
real clock). Run it with :meth:`HardwareDiagram.make_simulator` (target real-time rate
1), :meth:`HardwareDiagram.initialize` (starts the hardware and syncs the clocks) and
:meth:`HardwareDiagram.advance_to` (which raises ``AllegroHandFault`` with the
driver's message when the hand faults).

Object pose (``object_pose.source``):

* ``mocap``: ``hardware.mocap_source.MocapSource`` with ``object_pose.mocap`` (NatNet or
  pose-over-UDP) -- a real motion-capture system.
* ``fake_udp``: a fake mocap server in this process streams one fixed pose as
  ``pose_udp`` datagrams over loopback at ``fake_rate_hz`` to a ``MocapSource`` bound to
  127.0.0.1 on a free port: the real receive/parse/stamp path without a mocap system
  (the emulator has no object).
* ``constant``: the fixed pose, stamped "now" at every read, no sockets.
* ``lcm``: ``lcmt_viewer_draw`` on ``lcm_channel`` from the motion-capture process
  (``primpc driver mocap``, ``hardware.mocap_lcm_driver``); the LCM controller only
  (``diagrams.hardware_lcm``).

The fixed pose is ``object_pose.fixed_pose`` ``[x, y, z, qw, qx, qy, qz]`` (world frame
of the twin), or -- left empty -- the object's pose in the twin's task keyframe (the
grasp), so the twin sees a held object when the hand is at the grasp posture.

The ``driver`` block reaches the Allegro driver whenever this run starts it (``--emulate``
hands all of it to the ``primpc driver allegro`` child as its ``--config``; ``--in-process``
runs it here); without ``--emulate`` the driver is started by hand on the rig, so a driver
block other than the defaults is refused: give it to ``primpc driver allegro --config``.

Example YAML (``primpc hardware --in-process --config hw.yaml``)::

    task: hold
    duration_s: 5.0
    driver:
      bus: {interface: pcan, channel: PCAN_USBBUS1}
      safety: {position_timeout_s: 0.01}
    object_pose:
      source: mocap
      mocap: {protocol: natnet, rigid_body_id: 3}
    controller:
      planner: {num_samples: 64}
      mpc: {timing: realtime}
"""

import contextlib
import dataclasses
import os
import time
import uuid

import mujoco
import numpy as np
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import VectorLogSink

from primpc_drake.core import config_checks as checks
from primpc_drake.diagrams.config import ControllerConfig, RunConfig, config_from_yaml
from primpc_drake.diagrams.controller import (
    ControllerParts,
    connect_plant,
    initial_command,
    log_ports,
)
from primpc_drake.diagrams.live_view import LiveView, add_controller
from primpc_drake.diagrams.simulation import scene_model
from primpc_drake.hardware.allegro_config import AllegroDriverConfig
from primpc_drake.hardware.driver_status import AllegroHandFault
from primpc_drake.hardware.mocap_lcm_driver import OBJECT_POSE_CHANNEL
from primpc_drake.hardware.mocap_source import MocapConfig
from primpc_drake.hardware.pose_sources import ConstantPoseSource, fake_mocap_source
from primpc_drake.planning.action_spaces import ActionSpace
from primpc_drake.planning.task import Task
from primpc_drake.systems.allegro_hardware import (
    AllegroHardwareConfig,
    AllegroHardwareInterface,
)
from primpc_drake.systems.mujoco_plant import free_joint_addresses
from primpc_drake.systems.sampling_mpc import SamplingMpcConfig
from primpc_drake.tasks.registry import get_task
from primpc_drake.tasks.task_entry import TaskEntry

POSE_SOURCES = ("mocap", "fake_udp", "constant", "lcm")
DRIVER_JOINT_NAMES = tuple(f"{finger}a{j}" for finger in ("ff", "mf", "rf", "th") for j in range(4))


@dataclasses.dataclass
class ObjectPoseConfig(checks.Config):
    """Where the object pose comes from (module docstring): ``source`` one of
    :data:`POSE_SOURCES`; ``fixed_pose`` (7, or empty = the twin keyframe's) for
    ``fake_udp`` / ``constant``; ``fake_rate_hz`` the fake server's rate; ``lcm_channel``
    and ``lcm_body_name``: what ``primpc driver mocap`` publishes, for ``lcm``."""

    source: str = "mocap"
    mocap: MocapConfig = dataclasses.field(default_factory=MocapConfig)
    fixed_pose: list[float] = dataclasses.field(default_factory=list)
    fake_rate_hz: float = 100.0
    lcm_channel: str = OBJECT_POSE_CHANNEL
    lcm_body_name: str = "object"

    def check(self) -> None:
        checks.one_of(self, "source", POSE_SOURCES)
        checks.non_empty_text(self, "lcm_channel", "lcm_body_name")
        checks.positive(self, "fake_rate_hz")
        pose = tuple(self.fixed_pose)
        if pose and (
            len(pose) != 7 or not np.all(np.isfinite(np.asarray(pose, dtype=float))) or np.linalg.norm(pose[3:]) < 1e-9
        ):
            raise ValueError(
                f"ObjectPoseConfig.fixed_pose must be empty or [x, y, z, qw, qx, qy, qz] "
                f"with a nonzero quaternion, got {self.fixed_pose!r}"
            )
        object.__setattr__(self, "fixed_pose", tuple(float(v) for v in pose))


def _default_controller() -> ControllerConfig:
    return ControllerConfig(mpc=SamplingMpcConfig(timing="realtime"))


@dataclasses.dataclass
class HardwareConfig(RunConfig):
    """One run on the hand: a ``RunConfig`` (the twin and the controller are built by the
    same code as in simulation; real-time MPC timing by default) plus ``driver``, the
    Allegro driver's own config (bus, gains, safety watchdogs), ``interface``, the Drake
    system's timing and start-up ramp, and ``object_pose``, the pose source.
    ``duration_s``: how long ``primpc hardware`` runs."""

    duration_s: float = 5.0
    controller: ControllerConfig = dataclasses.field(default_factory=_default_controller)
    driver: AllegroDriverConfig = dataclasses.field(default_factory=AllegroDriverConfig)
    interface: AllegroHardwareConfig = dataclasses.field(default_factory=AllegroHardwareConfig)
    object_pose: ObjectPoseConfig = dataclasses.field(default_factory=ObjectPoseConfig)

    def check(self) -> None:
        super().check()
        timing = self.controller.mpc.timing
        if timing not in ("realtime", "off"):
            raise ValueError(
                f"HardwareConfig.controller.mpc.timing must be 'realtime' (or 'off') on hardware, "
                f"got {timing!r}: a simulated latency means nothing on a real clock"
            )
        source_period = self.controller.source.period_s
        for name, period in (
            ("interface.command_period_s", self.interface.command_period_s),
            ("driver.safety.control_period_s", self.driver.safety.control_period_s),
        ):
            if abs(period - source_period) > 1e-12:
                raise ValueError(
                    f"HardwareConfig.{name}={period} must equal controller.source.period_s="
                    f"{source_period} (one command per hand period)"
                )


def load_hardware_config(filename: str | os.PathLike, defaults: HardwareConfig | None = None) -> HardwareConfig:
    """:class:`HardwareConfig` from a YAML file; keys not given keep ``defaults``
    (unknown keys and bad values fail naming the dotted field, as for simulations)."""
    return config_from_yaml(filename=filename, schema=HardwareConfig, defaults=defaults)


@dataclasses.dataclass
class HardwareDiagram:
    """The built hardware loop and handles into it. Call :meth:`close` when done (or use
    it as a context manager): stops the planner, the pose source and the driver."""

    diagram: Diagram
    hardware: AllegroHardwareInterface
    controller: ControllerParts
    loggers: dict[str, VectorLogSink]
    twin_model: mujoco.MjModel
    task: Task
    action_space: ActionSpace
    entry: TaskEntry
    config: HardwareConfig
    fixed_pose: np.ndarray  # the pose fake/constant sources report (7,)
    live_view: LiveView | None = None  # with ``meshcat``: the live view's handles

    @property
    def driver(self):
        return self.hardware.driver

    @property
    def pose_source(self):
        return self.hardware.pose_source

    _closed: bool = dataclasses.field(default=False, init=False, repr=False)

    def close(self) -> None:
        """Stop the planner, then the pose source and the driver. Idempotent."""
        if self._closed:
            return
        self._closed = True
        try:
            self.controller.close()
        finally:
            self.hardware.close()

    def __enter__(self) -> "HardwareDiagram":
        return self

    def __exit__(self, *exc_info: object) -> None:
        self.close()

    def make_simulator(self, realtime_rate: float = 1.0):
        """A ``Simulator`` of the diagram at the target real-time rate (1: the hardware's)."""
        from pydrake.systems.analysis import Simulator

        simulator = Simulator(self.diagram)
        simulator.set_target_realtime_rate(realtime_rate)
        return simulator

    def initialize(self, simulator) -> None:
        """``simulator.Initialize()`` (starts the hardware), then line Drake's real-time
        pacing and the hardware clock mapping up at the same instant
        (``AllegroHardwareInterface.sync_clock`` + ``Simulator.ResetStatistics``)."""
        simulator.Initialize()
        self.hardware.sync_clock(self.hardware.GetMyMutableContextFromRoot(simulator.get_mutable_context()))
        simulator.ResetStatistics()

    def advance_to(self, simulator, time_s: float):
        """``simulator.AdvanceTo(time_s)``, raising ``AllegroHandFault`` (the driver's
        message) if the hardware interface stopped the simulation on a fault."""
        status = simulator.AdvanceTo(time_s)
        context = self.hardware.GetMyContextFromRoot(simulator.get_context())
        if self.hardware.faulted(context):
            at = self.hardware.status_vector(context)["fault_time_s"]
            raise AllegroHandFault(f"Allegro hand faulted (at t = {at:.3f} s): {self.hardware.status_message(context)}")
        return status

    def log(self, root_context, name: str) -> tuple[np.ndarray, np.ndarray]:
        """(times (T,), rows (T, n)) of logger ``name``, copied out of the Context."""
        log = self.loggers[name].FindLog(root_context)
        return np.array(log.sample_times(), copy=True), np.array(log.data(), copy=True).T


def check_driver_joint_order(twin_model: mujoco.MjModel) -> None:
    """The twin's actuators must be the driver's joints in its order (ff, mf, rf, th)."""
    names = [twin_model.actuator(i).name for i in range(twin_model.nu)]
    short = [n.rsplit("/", 1)[-1] for n in names]
    if tuple(short) != DRIVER_JOINT_NAMES:
        raise ValueError(
            f"the twin's actuators {names} are not the Allegro driver's 16 joints in its order "
            f"{list(DRIVER_JOINT_NAMES)}; this hardware diagram drives the hand alone"
        )


def keyframe_object_pose(twin_model: mujoco.MjModel, keyframe: str, object_joint: str) -> np.ndarray:
    """(7,) pose of the object's free joint in the twin keyframe (qpos0 without one)."""
    qadr, _ = free_joint_addresses(twin_model, object_joint)
    qpos = twin_model.key(keyframe).qpos if keyframe else twin_model.qpos0
    return np.array(qpos[qadr : qadr + 7], dtype=float)


@dataclasses.dataclass(frozen=True)
class HardwareTwin:
    """What both hardware loops (in-process and over LCM) build the controller from: the
    task entry, the twin (checked to drive the driver's joints in its order), the task and
    action space, the object pose held while the mocap has none (``object_pose.fixed_pose``
    or the keyframe's, unit quaternion), and the first command (the keyframe's posture)."""

    entry: object
    twin_model: mujoco.MjModel
    task: object
    space: object
    fixed_pose: np.ndarray
    command0: np.ndarray


def hardware_twin(config: HardwareConfig) -> HardwareTwin:
    entry = get_task(config.task)
    twin_model = scene_model(entry, config, config.twin)
    check_driver_joint_order(twin_model)
    task, space = entry.make(twin_model, config.task_options)
    fixed_pose = (
        np.array(config.object_pose.fixed_pose, dtype=float)
        if config.object_pose.fixed_pose
        else keyframe_object_pose(twin_model, entry.keyframe, config.controller.estimator.object_joint)
    )
    fixed_pose[3:] /= np.linalg.norm(fixed_pose[3:])
    return HardwareTwin(entry, twin_model, task, space, fixed_pose, initial_command(twin_model, entry.keyframe))


def make_pose_source(config: ObjectPoseConfig, fixed_pose: np.ndarray, clock=time.monotonic):
    """The pose source of ``config`` (not started)."""
    from primpc_drake.hardware.mocap_source import MocapSource

    if config.source == "constant":
        return ConstantPoseSource(fixed_pose, clock=clock)
    if config.source == "fake_udp":
        return fake_mocap_source(config.mocap, fixed_pose, config.fake_rate_hz, clock=clock)
    if config.source == "lcm":
        raise ValueError(
            "object_pose.source 'lcm' (poses from `primpc driver mocap`) is read by the LCM controller "
            "(`primpc hardware` without --in-process); the in-process loop reads the mocap itself: source 'mocap'"
        )
    return MocapSource(config.mocap, clock=clock)


def build_hardware_diagram(
    config: HardwareConfig,
    *,
    driver=None,
    pose_source=None,
    planner_factory=None,
    log: bool = True,
    clock=time.monotonic,
    meshcat=None,
) -> HardwareDiagram:
    """Build the hardware loop of ``config``. Nothing is started until the Simulator's
    initialization (or ``diagram.hardware.start()``).

    Args:
      config: the run.
      driver: an ``AllegroHandDriver`` to use instead of one made from ``config.driver``.
      pose_source: a pose source to use instead of the one ``config.object_pose`` names.
      planner_factory: as for ``build_simulation_diagram``.
      log: add loggers (every command period; ``estimate`` every estimator period):
        ``command`` (controller output), ``sent_command`` (what went to the driver),
        ``joint_positions``, ``object_pose``, ``hardware_status``, ``source_status``,
        ``plan_info``, ``estimate``.
      clock: the host clock of the driver and pose source (monotonic).
      meshcat: show the estimated state live there, with the planner's sliders
        (``diagrams.live_view``).
    """
    from primpc_drake.hardware.allegro_driver import AllegroHandDriver

    twin = hardware_twin(config)
    entry, twin_model, task, space, fixed_pose = twin.entry, twin.twin_model, twin.task, twin.space, twin.fixed_pose
    controller_config = config.controller
    if driver is None:
        driver = AllegroHandDriver(config.driver, clock=clock)
    if pose_source is None:
        pose_source = make_pose_source(config.object_pose, fixed_pose, clock=clock)

    builder = DiagramBuilder()
    hardware = builder.AddNamedSystem(
        "allegro_hardware",
        AllegroHardwareInterface(
            driver, pose_source, config.interface, initial_command=twin.command0, initial_pose=fixed_pose, clock=clock
        ),
    )
    parts, controller, live = add_controller(
        builder, config, entry, twin_model, task, space, planner_factory=planner_factory, meshcat=meshcat
    )
    connect_plant(builder, hardware, controller)
    if live is not None:
        live.add_to(builder, twin_model, controller.GetOutputPort("estimate"), controller_config.mpc)

    loggers: dict[str, VectorLogSink] = {}
    if log:
        period = controller_config.source.period_s
        loggers = log_ports(
            builder,
            [
                ("command", controller.GetOutputPort("joint_command"), period),
                ("sent_command", hardware.GetOutputPort("sent_command"), period),
                ("joint_positions", hardware.GetOutputPort("joint_positions"), period),
                ("object_pose", hardware.GetOutputPort("object_pose"), period),
                ("hardware_status", hardware.GetOutputPort("hardware_status"), period),
                ("source_status", controller.GetOutputPort("source_status"), period),
                ("plan_info", controller.GetOutputPort("plan_info"), period),
                ("estimate", controller.GetOutputPort("estimate"), controller_config.estimator.period_s),
            ],
        )
    diagram = builder.Build()
    diagram.set_name("primpc_hardware")
    return HardwareDiagram(diagram, hardware, parts, loggers, twin_model, task, space, entry, config, fixed_pose, live)


# -- the emulator ------------------------------------------------------------------------


def emulation_config(config: HardwareConfig, channel: str | None = None) -> HardwareConfig:
    """``config`` pointed at an emulated hand: the driver's bus becomes python-can's
    ``virtual`` interface on ``channel`` (default: a fresh unique name), and a ``mocap``
    pose source becomes ``fake_udp`` (the emulator has no object)."""
    channel = channel or f"primpc-hw-{uuid.uuid4().hex[:8]}"
    bus = dataclasses.replace(config.driver.bus, interface="virtual", channel=channel)
    pose = config.object_pose
    if pose.source == "mocap":
        pose = dataclasses.replace(pose, source="fake_udp")
    return dataclasses.replace(config, driver=dataclasses.replace(config.driver, bus=bus), object_pose=pose)


@contextlib.contextmanager
def emulated_hand(config: HardwareConfig, initial_q_rad: np.ndarray | None = None):
    """A started ``AllegroHandEmulator`` on ``config.driver.bus`` (must be ``virtual``),
    closed on exit. ``initial_q_rad``: its start posture (default: zero pose clipped
    into the limits, as the emulator does)."""
    from primpc_drake.hardware.allegro_emulator import AllegroHandEmulator, EmulatorConfig

    bus = config.driver.bus
    if bus.interface != "virtual":
        raise ValueError(
            f"the emulator runs on python-can's 'virtual' interface, the config's bus is "
            f"{bus.interface!r} (use emulation_config)"
        )
    q0 = None if initial_q_rad is None else tuple(float(v) for v in initial_q_rad)
    emulator = AllegroHandEmulator(EmulatorConfig(bus=bus, initial_q_rad=q0))
    emulator.start()
    try:
        yield emulator
    finally:
        emulator.close()
