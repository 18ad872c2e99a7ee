"""The closed loop on the hand: this process is the controller and speaks LCM to the
driver processes (``primpc driver allegro``, ``primpc driver mocap``) through Drake's LCM
systems::

    LcmSubscriberSystem(ALLEGRO_STATUS) -> AllegroStatusReceiver.joint_positions --> controller
    PoseSourceSystem.object_pose ----------------------------------------------> controller
      (or, object_pose.source lcm: LcmSubscriberSystem(OBJECT_POSE) -> ObjectPoseReceiver)
    controller.joint_command -> AllegroCommandSender -> LcmPublisherSystem(ALLEGRO_COMMAND, 3 ms)

with an ``LcmInterfaceSystem`` pumping the subscriptions as the Simulator advances. The
controller subdiagram is :func:`diagrams.controller.build_controller_diagram`, built
exactly as the simulation diagram builds it (same task registry, same twin scene), with
MPC timing ``realtime`` (``off`` holds the keyframe; a simulated latency is refused: it
means nothing on a real clock). With ``meshcat`` the live view (``diagrams.live_view``)
shows the controller's estimate and tunes the planner, as in simulation.

No CAN, no driver thread and no watchdog in this process: a planner stall delays
commands (the driver then holds position after 2 periods), it cannot stall the 333 Hz
loop. A driver that faults exits; :class:`~systems.allegro_lcm.AllegroStatusReceiver`
then sees no status for ``status_timeout_s`` and ends the run (:meth:`HardwareDiagram.
advance_to` raises ``AllegroHandFault``). The config is ``config.hardware.HardwareConfig``;
its ``driver`` block belongs to the driver process.
"""

from __future__ import annotations

import dataclasses
import time

import mujoco
import numpy as np
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import VectorLogSink

from primpc_drake.config.hardware import HardwareConfig, ObjectPoseConfig
from primpc_drake.core.allegro_hand import JOINT_NAMES
from primpc_drake.diagrams.controller import ControllerParts, initial_command, log_ports
from primpc_drake.diagrams.live_view import LiveView, add_controller
from primpc_drake.diagrams.simulation import scene_model
from primpc_drake.hardware.allegro.driver_status import AllegroHandFault
from primpc_drake.hardware.allegro.lcm_driver import ALLEGRO_COMMAND_CHANNEL, ALLEGRO_STATUS_CHANNEL
from primpc_drake.hardware.mocap.pose_sources import ConstantPoseSource, fake_mocap_source
from primpc_drake.hardware.transport.lcm_udp import DEFAULT_LCM_URL
from primpc_drake.systems.allegro_lcm import (
    AllegroCommandSender,
    AllegroStatusReceiver,
    HostClockMap,
    PoseSourceSystem,
)
from primpc_drake.systems.mujoco_plant import free_joint_addresses
from primpc_drake.systems.object_pose_lcm import ObjectPoseReceiver
from primpc_drake.tasks.registry import get_task
from primpc_drake.tasks.task_entry import TaskEntry


def check_driver_joint_order(twin_model: mujoco.MjModel) -> None:
    """The twin's actuators must be the driver's joints in its order (ff, mf, rf, th)."""
    names = [twin_model.actuator(i).name for i in range(twin_model.nu)]
    short = [n.rsplit("/", 1)[-1] for n in names]
    if tuple(short) != JOINT_NAMES:
        raise ValueError(
            f"the twin's actuators {names} are not the Allegro driver's 16 joints in its order "
            f"{list(JOINT_NAMES)}; this hardware diagram drives the hand alone"
        )


def keyframe_object_pose(twin_model: mujoco.MjModel, keyframe: str, object_joint: str) -> np.ndarray:
    """(7,) pose of the object's free joint in the twin keyframe (qpos0 without one)."""
    qadr, _ = free_joint_addresses(twin_model, object_joint)
    qpos = twin_model.key(keyframe).qpos if keyframe else twin_model.qpos0
    return np.array(qpos[qadr : qadr + 7], dtype=float)


@dataclasses.dataclass(frozen=True)
class HardwareTwin:
    """What the controller is built from: the task entry, the twin (checked to drive the
    driver's joints in its order), the task and action space, the object pose held while
    the mocap has none (``object_pose.fixed_pose`` or the keyframe's, unit quaternion),
    and the first command (the keyframe's posture)."""

    entry: TaskEntry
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
    """The pose source of ``config`` read in this process (not started)."""
    from primpc_drake.hardware.mocap.source import MocapSource

    if config.source == "constant":
        return ConstantPoseSource(fixed_pose, clock=clock)
    if config.source == "fake_udp":
        return fake_mocap_source(config.mocap, fixed_pose, config.fake_rate_hz, clock=clock)
    if config.source == "lcm":
        raise ValueError(
            "object_pose.source 'lcm' (poses from `primpc driver mocap`) has no pose source in this process: "
            "the hardware diagram subscribes to its channel itself"
        )
    return MocapSource(config.mocap, clock=clock)


@dataclasses.dataclass
class HardwareDiagram:
    """The built controller-process diagram and handles into it. Run it with
    :meth:`make_simulator` (real-time rate 1), :meth:`initialize` and :meth:`advance_to`;
    :meth:`close` (or use it as a context manager) stops the planner and the pose source."""

    diagram: Diagram
    receiver: AllegroStatusReceiver
    sender: AllegroCommandSender
    pose: PoseSourceSystem | ObjectPoseReceiver
    controller: ControllerParts
    loggers: dict[str, VectorLogSink]
    twin_model: mujoco.MjModel
    config: HardwareConfig
    lcm: object
    clock_map: HostClockMap
    lcm_url: str
    fixed_pose: np.ndarray
    live_view: LiveView | None = None  # with ``meshcat``: the live view's handles
    _closed: bool = dataclasses.field(default=False, init=False, repr=False)

    @property
    def pose_source(self):
        """The pose source read in this process, or None when poses come over LCM."""
        return getattr(self.pose, "pose_source", None)

    def close(self) -> None:
        if self._closed:
            return
        self._closed = True
        try:
            self.controller.close()
        finally:
            if self.pose_source is not None:
                self.pose_source.stop()

    def __enter__(self) -> HardwareDiagram:
        return self

    def __exit__(self, *exc_info: object) -> None:
        self.close()

    def wait_for_driver(self, timeout_s: float) -> None:
        """Block until a status arrives on the LCM (the driver streams); else AllegroHandFault."""
        from pydrake.lcm import DrakeLcm

        probe = DrakeLcm(self.lcm_url)  # its own, so the diagram's keeps no extra handler
        got: list[bytes] = []
        probe.Subscribe(ALLEGRO_STATUS_CHANNEL, got.append)
        deadline = time.monotonic() + timeout_s
        while not got and time.monotonic() < deadline:
            probe.HandleSubscriptions(10)
        del probe
        if not got:
            raise AllegroHandFault(
                f"no {ALLEGRO_STATUS_CHANNEL} on {self.lcm_url} within {timeout_s:g} s: is `primpc driver allegro` "
                "running, on the same LCM URL, with the hand streaming?"
            )

    def make_simulator(self, realtime_rate: float = 1.0):
        from pydrake.systems.analysis import Simulator

        simulator = Simulator(self.diagram)
        simulator.set_target_realtime_rate(realtime_rate)
        return simulator

    def initialize(self, simulator, startup_wait_s: float | None = None) -> None:
        """Wait for the driver (``startup_wait_s``, default ``interface.startup_wait_s``),
        start the pose source, ``Initialize``, sync the clock map and Drake's real-time
        pacing at the same instant."""
        self.wait_for_driver(self.config.interface.startup_wait_s if startup_wait_s is None else startup_wait_s)
        if self.pose_source is not None:
            self.pose_source.start()
        simulator.Initialize()
        self.clock_map.sync(simulator.get_context().get_time())
        simulator.ResetStatistics()

    def advance_to(self, simulator, time_s: float):
        """``simulator.AdvanceTo(time_s)``, raising ``AllegroHandFault`` when the driver's
        status stopped coming (the run ended early on it)."""
        status = simulator.AdvanceTo(time_s)
        if self.receiver.message:
            raise AllegroHandFault(
                f"stopped at t = {simulator.get_context().get_time():.3f} s: {self.receiver.message}"
            )
        return status

    def log(self, root_context, name: str) -> tuple[np.ndarray, np.ndarray]:
        """(times (T,), rows (T, n)) of logger ``name``, copied out of the Context."""
        log = self.loggers[name].FindLog(root_context)
        return np.array(log.sample_times(), copy=True), np.array(log.data(), copy=True).T


def build_hardware_diagram(
    config: HardwareConfig,
    *,
    lcm_url: str = DEFAULT_LCM_URL,
    pose_source=None,
    planner_factory=None,
    log: bool = True,
    status_timeout_s: float = 0.1,
    clock=time.monotonic,
    meshcat=None,
) -> HardwareDiagram:
    """The controller process's diagram (module docstring). Nothing starts until
    :meth:`HardwareDiagram.initialize`.

    Args:
      config: the run.
      lcm_url: the drivers' LCM.
      pose_source: a pose source to use instead of the one ``config.object_pose`` names.
      planner_factory: as for ``build_simulation_diagram``.
      log: add loggers (every command period; ``estimate`` every estimator period):
        ``command`` (controller output), ``sent_command`` (what went to the driver),
        ``joint_positions``, ``driver_link``, ``plan_info``, ``estimate``.
      status_timeout_s: no driver status this long ends the run.
      clock: the host clock the drivers and the pose source stamp with (monotonic).
      meshcat: show the estimated state live there, with the planner's sliders.
    """
    from drake import lcmt_allegro_command, lcmt_allegro_status, lcmt_viewer_draw
    from pydrake.lcm import DrakeLcm
    from pydrake.systems.lcm import LcmInterfaceSystem, LcmPublisherSystem, LcmSubscriberSystem

    twin = hardware_twin(config)
    entry, twin_model, task, space, fixed_pose = twin.entry, twin.twin_model, twin.task, twin.space, twin.fixed_pose
    controller_config = config.controller
    period = controller_config.source.period_s
    poses_over_lcm = config.object_pose.source == "lcm" and pose_source is None
    if pose_source is None and not poses_over_lcm:
        pose_source = make_pose_source(config.object_pose, fixed_pose, clock=clock)

    lcm = DrakeLcm(lcm_url)
    clock_map = HostClockMap(clock)
    builder = DiagramBuilder()
    builder.AddSystem(LcmInterfaceSystem(lcm))
    subscriber = builder.AddNamedSystem(
        "allegro_status_subscriber", LcmSubscriberSystem.Make(ALLEGRO_STATUS_CHANNEL, lcmt_allegro_status, lcm)
    )
    receiver = builder.AddNamedSystem(
        "allegro_status_receiver",
        AllegroStatusReceiver(clock_map, period, status_timeout_s, initial_q=twin.command0),
    )
    sender = builder.AddNamedSystem(
        "allegro_command_sender", AllegroCommandSender(clock_map, period, config.interface.command_ramp_s)
    )
    publisher = builder.AddNamedSystem(
        "allegro_command_publisher",
        LcmPublisherSystem.Make(ALLEGRO_COMMAND_CHANNEL, lcmt_allegro_command, lcm, publish_period=period),
    )
    if poses_over_lcm:
        pose_subscriber = builder.AddNamedSystem(
            "object_pose_subscriber", LcmSubscriberSystem.Make(config.object_pose.lcm_channel, lcmt_viewer_draw, lcm)
        )
        pose = builder.AddNamedSystem(
            "object_pose_receiver",
            ObjectPoseReceiver(clock_map, config.object_pose.lcm_body_name, period, fixed_pose),
        )
        builder.Connect(pose_subscriber.get_output_port(), pose.GetInputPort("lcmt_viewer_draw"))
    else:
        pose = builder.AddNamedSystem(
            "object_pose_source", PoseSourceSystem(pose_source, clock_map, period, fixed_pose)
        )
    parts, controller, live = add_controller(
        builder, config, entry, twin_model, task, space, planner_factory=planner_factory, meshcat=meshcat
    )
    if live is not None:
        live.add_to(builder, twin_model, controller.GetOutputPort("estimate"), controller_config.mpc)
    builder.Connect(subscriber.get_output_port(), receiver.GetInputPort("lcmt_allegro_status"))
    builder.Connect(receiver.GetOutputPort("joint_positions"), controller.GetInputPort("joint_positions"))
    builder.Connect(pose.GetOutputPort("object_pose"), controller.GetInputPort("object_pose"))
    builder.Connect(controller.GetOutputPort("joint_command"), sender.GetInputPort("joint_command"))
    builder.Connect(receiver.GetOutputPort("joint_positions"), sender.GetInputPort("joint_positions"))
    builder.Connect(sender.GetOutputPort("lcmt_allegro_command"), publisher.get_input_port())

    loggers: dict[str, VectorLogSink] = {}
    if log:
        loggers = log_ports(
            builder,
            [
                ("command", controller.GetOutputPort("joint_command"), period),
                ("sent_command", sender.GetOutputPort("sent_command"), period),
                ("joint_positions", receiver.GetOutputPort("joint_positions"), period),
                ("driver_link", receiver.GetOutputPort("driver_link"), period),
                ("plan_info", controller.GetOutputPort("plan_info"), period),
                ("estimate", controller.GetOutputPort("estimate"), controller_config.estimator.period_s),
            ],
        )
    diagram = builder.Build()
    diagram.set_name("primpc_hardware")
    return HardwareDiagram(
        diagram, receiver, sender, pose, parts, loggers, twin_model, config, lcm, clock_map, lcm_url, fixed_pose, live
    )
