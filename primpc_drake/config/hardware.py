"""Typed configuration of a run on the hand (``primpc hardware --config hw.yaml``).

A :class:`HardwareConfig` is a ``RunConfig`` (task, twin and controller, built by the same
code as in simulation; real-time MPC timing by default) plus what only the hand has:
``driver``, the Allegro driver's own config (bus, gains, safety watchdogs), which goes to
the ``primpc driver allegro`` child when ``--emulate`` starts it; ``interface``, how the
controller hands commands to the driver (period, start-up ramp, how long to wait for
the driver); ``object_pose``, where the object's pose comes from.

Object pose (``object_pose.source``):

* ``lcm``: ``lcmt_viewer_draw`` on ``lcm_channel`` from the motion-capture process
  (``primpc driver mocap``); with ``--emulate`` that process streams the fixed pose.
* ``mocap``: a ``MocapSource`` (NatNet or pose-over-UDP, ``object_pose.mocap``) read in
  the controller process.
* ``fake_udp``: a fake mocap server in the controller process streams the fixed pose as
  ``pose_udp`` datagrams over loopback to a ``MocapSource``: the real receive / parse /
  stamp path without a mocap system (the emulated hand has no object).
* ``constant``: the fixed pose, stamped "now" at every read, no sockets.

The fixed pose is ``object_pose.fixed_pose`` ``[x, y, z, qw, qx, qy, qz]`` (world frame
of the twin), or -- left empty -- the object's pose in the twin's task keyframe (the
grasp), so the twin sees a held object when the hand is at the grasp posture.

Example::

    task: hold
    duration_s: 5.0
    object_pose: {source: lcm}
    controller:
      planner: {num_samples: 64}
      mpc: {timing: realtime}
"""

import dataclasses
import os

import numpy as np

from primpc_drake.config.simulation import ControllerConfig, RunConfig, config_from_yaml
from primpc_drake.core import config_checks as checks
from primpc_drake.hardware.allegro.config import AllegroDriverConfig
from primpc_drake.hardware.mocap.lcm_driver import OBJECT_POSE_CHANNEL
from primpc_drake.hardware.mocap.source import MocapConfig
from primpc_drake.systems.sampling_mpc import SamplingMpcConfig

POSE_SOURCES = ("mocap", "fake_udp", "constant", "lcm")


@dataclasses.dataclass
class ObjectPoseConfig(checks.Config):
    """Where the object pose comes from (module docstring): ``source`` one of
    :data:`POSE_SOURCES`; ``fixed_pose`` (7, or empty = the twin keyframe's) for
    ``fake_udp`` / ``constant`` and the emulated mocap process; ``fake_rate_hz`` the fake
    server's rate; ``lcm_channel`` and ``lcm_body_name``: what ``primpc driver mocap``
    publishes, for ``lcm``."""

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


@dataclasses.dataclass
class CommandInterfaceConfig(checks.Config):
    """How the controller hands commands to the driver. ``command_period_s``: one command
    per hand period (3 ms = the hand's 333 Hz; must equal ``controller.source.period_s``);
    ``command_ramp_s``: blend from the measured start posture to the commands, so the first
    target is approached, not stepped to (0: none); ``startup_wait_s``: how long the
    controller waits for the driver's first status before giving up."""

    command_period_s: float = 0.003
    command_ramp_s: float = 0.5
    startup_wait_s: float = 10.0

    def check(self) -> None:
        checks.positive(self, "command_period_s", "startup_wait_s")
        checks.non_negative(self, "command_ramp_s")


def _default_controller() -> ControllerConfig:
    return ControllerConfig(mpc=SamplingMpcConfig(timing="realtime"))


@dataclasses.dataclass
class HardwareConfig(RunConfig):
    """One run on the hand (module docstring); ``duration_s``: how long ``primpc hardware``
    runs."""

    duration_s: float = 5.0
    controller: ControllerConfig = dataclasses.field(default_factory=_default_controller)
    driver: AllegroDriverConfig = dataclasses.field(default_factory=AllegroDriverConfig)
    interface: CommandInterfaceConfig = dataclasses.field(default_factory=CommandInterfaceConfig)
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


def emulation_config(config: HardwareConfig) -> HardwareConfig:
    """``config`` for the emulated rig: a ``mocap`` pose source becomes ``fake_udp`` (the
    emulated hand has no object). The driver's bus is the emulated rig's, set when it
    starts the driver process (``run.hardware_run.driver_process_argv``)."""
    pose = config.object_pose
    if pose.source == "mocap":
        pose = dataclasses.replace(pose, source="fake_udp")
    return dataclasses.replace(config, object_pose=pose)
