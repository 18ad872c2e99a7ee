"""The closed loop on the hand the Drake way: the controller process speaks LCM to the
driver processes (``primpc driver allegro``), through Drake's LCM systems::

    LcmSubscriberSystem(ALLEGRO_STATUS) -> AllegroStatusReceiver.joint_positions --> controller
    PoseSourceSystem.object_pose ----------------------------------------------> controller
      (or, object_pose.source lcm: LcmSubscriberSystem(OBJECT_POSE) -> ObjectPoseReceiver)
    controller.joint_command -> AllegroCommandSender -> LcmPublisherSystem(ALLEGRO_COMMAND, 3 ms)

with an ``LcmInterfaceSystem`` pumping the subscriptions as the Simulator advances. The
controller subdiagram is :func:`diagrams.controller.build_controller_diagram`, built as for
simulation and for the in-process hardware diagram (``diagrams.hardware``), whose
``HardwareConfig`` this reuses (task, twin, controller, object pose, start-up ramp);
its ``driver`` section belongs to the driver process here. No CAN, no driver thread and
no watchdog in this process: a planner stall delays commands (the driver then holds
position after 2 periods), it cannot stall the 333 Hz loop.

A driver that faults exits; :class:`~systems.allegro_lcm.AllegroStatusReceiver` then
sees no status for ``status_timeout_s`` and ends the run (:meth:`advance_to` raises
``AllegroHandFault``).
"""

from __future__ import annotations

import dataclasses
import math
import time

import mujoco
import numpy as np
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import VectorLogSink

from primpc_drake.diagrams.controller import ControllerParts, log_ports
from primpc_drake.diagrams.hardware import HardwareConfig, hardware_twin, make_pose_source
from primpc_drake.diagrams.live_view import add_controller
from primpc_drake.hardware.allegro_lcm_driver import ALLEGRO_COMMAND_CHANNEL, ALLEGRO_STATUS_CHANNEL
from primpc_drake.hardware.driver_status import AllegroHandFault
from primpc_drake.hardware.lcm_udp import DEFAULT_LCM_URL
from primpc_drake.systems.allegro_lcm import (
    AllegroCommandSender,
    AllegroStatusReceiver,
    HostClockMap,
    PoseSourceSystem,
)
from primpc_drake.systems.object_pose_lcm import ObjectPoseReceiver


@dataclasses.dataclass
class LcmHardwareDiagram:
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
    _closed: bool = dataclasses.field(default=False, init=False, repr=False)

    @property
    def pose_source(self):
        """The in-process pose source, or None when poses come over LCM."""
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

    def __enter__(self) -> LcmHardwareDiagram:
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

    def initialize(self, simulator, startup_wait_s: float = 5.0) -> None:
        """Wait for the driver, start the pose source, ``Initialize``, sync the clock map and
        Drake's real-time pacing at the same instant."""
        self.wait_for_driver(startup_wait_s)
        if self.pose_source is not None:
            self.pose_source.start()
        simulator.Initialize()
        self.clock_map.sync(simulator.get_context().get_time())
        simulator.ResetStatistics()

    def advance_to(self, simulator, time_s: float):
        status = simulator.AdvanceTo(time_s)
        if self.receiver.message:
            raise AllegroHandFault(
                f"stopped at t = {simulator.get_context().get_time():.3f} s: {self.receiver.message}"
            )
        return status

    def log(self, root_context, name: str) -> tuple[np.ndarray, np.ndarray]:
        log = self.loggers[name].FindLog(root_context)
        return np.array(log.sample_times(), copy=True), np.array(log.data(), copy=True).T


def build_lcm_hardware_diagram(
    config: HardwareConfig,
    *,
    lcm_url: str = DEFAULT_LCM_URL,
    pose_source=None,
    planner_factory=None,
    log: bool = True,
    status_timeout_s: float = 0.1,
    clock=time.monotonic,
) -> LcmHardwareDiagram:
    """The controller process's diagram (module docstring). Nothing starts until
    :meth:`LcmHardwareDiagram.initialize`."""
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
    parts, controller, _ = add_controller(
        builder, config, entry, twin_model, task, space, planner_factory=planner_factory
    )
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
    diagram.set_name("primpc_hardware_lcm")
    return LcmHardwareDiagram(
        diagram, receiver, sender, pose, parts, loggers, twin_model, config, lcm, clock_map, lcm_url, fixed_pose
    )


def lcm_run_metrics(hw: LcmHardwareDiagram, root_context, wall_s: float) -> dict:
    """What the controller side saw: Drake time vs wall, status messages, planner, tracking."""
    simulated = root_context.get_time()
    metrics: dict = {
        "simulated_s": simulated,
        "wall_s": wall_s,
        "real_time_factor": simulated / wall_s if wall_s > 0 else None,
        "num_samples": hw.config.controller.planner.num_samples,
        "nthread": hw.config.controller.planner.nthread,
        "task": hw.config.task,
    }
    if isinstance(hw.pose, ObjectPoseReceiver):
        metrics["object_pose_lcm"] = hw.pose.counts(hw.pose.GetMyContextFromRoot(root_context))
    if hw.loggers:
        _, link = hw.log(root_context, "driver_link")
        _, info = hw.log(root_context, "plan_info")
        _, estimate = hw.log(root_context, "estimate")
        t, sent = hw.log(root_context, "sent_command")
        _, measured = hw.log(root_context, "joint_positions")
        window = (t >= hw.config.interface.command_ramp_s) & np.isfinite(measured[:, 0]) & np.all(np.isfinite(sent), 1)
        error = np.abs(measured[window, 1:] - sent[window])
        age = link[:, 0][np.isfinite(link[:, 0])]
        metrics.update(
            {
                "status_messages": int(link[-1, 1]) if link.size else 0,
                "status_age_s": {
                    "p99": float(np.percentile(age, 99)) if age.size else math.nan,
                    "max": float(age.max()) if age.size else math.nan,
                },
                "plans_published": int(info[:, 0].max()) if info.size else 0,
                "planner_updates_run": hw.controller.mpc.update_count,
                "estimate_valid_fraction": float(estimate[:, 0].mean()) if estimate.size else None,
                "tracking_error_rad": {
                    "p50": float(np.percentile(error, 50)) if error.size else None,
                    "p99": float(np.percentile(error, 99)) if error.size else None,
                    "max": float(error.max()) if error.size else None,
                },
            }
        )
    return metrics
