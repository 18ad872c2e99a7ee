"""The motion-capture process: a ``MocapSource`` (OptiTrack NatNet or pose-over-UDP) -> LCM.

``primpc driver mocap`` runs this. Each new pose of the configured rigid body goes out
on ``OBJECT_POSE`` as Drake's ``lcmt_viewer_draw`` with one link named ``body_name``:
position (m) and quaternion (wxyz, both float32 on the wire: 1e-8 m at the hand's
scale) in the world frame (``MocapConfig``'s
``world_from_mocap`` applied), ``timestamp`` the host's monotonic clock at reception in
us -- the clock the Allegro driver stamps ``utime`` with, so run it on the controller's
host, as the Allegro driver. A stale or untracked body publishes nothing: the
controller's estimator sees the pose age and flags the object invalid, as with a pose
source read in the controller.

Why a process: the NatNet receive thread then shares no GIL with the planner (a 0.5 s
planner update cannot delay a pose), and a lab can restart it, or swap it for its
own mocap bridge publishing the same message, without touching the controller. No
pydrake beyond Drake's ``lcmt_*`` message class.

``fake_pose`` (emulation): a fixed pose streamed as ``pose_udp`` datagrams over loopback
into the same ``MocapSource``, so the real receive / stamp / publish path runs without a
mocap system (``primpc hardware --emulate`` with ``object_pose.source: lcm``).
"""

import dataclasses
import math
import threading
import time

import numpy as np

from primpc_drake.core import config_checks as checks
from primpc_drake.core.config_checks import Config
from primpc_drake.hardware.allegro.driver_status import percentile_summary
from primpc_drake.hardware.mocap.source import MocapConfig, MocapSource
from primpc_drake.hardware.transport.lcm_udp import DEFAULT_LCM_URL, LcmUdp, check_lcm_url

OBJECT_POSE_CHANNEL = "OBJECT_POSE"
MOCAP_READY = "mocap driver: publishing"


@dataclasses.dataclass
class MocapLcmDriverConfig(Config):
    """``poll_period_s``: how often the latest pose is checked for a new one (adds at most
    this much latency to a 120 Hz stream); ``duration_s`` 0 runs until stopped."""

    mocap: MocapConfig = dataclasses.field(default_factory=MocapConfig)
    lcm_url: str = DEFAULT_LCM_URL
    channel: str = OBJECT_POSE_CHANNEL
    body_name: str = "object"
    poll_period_s: float = 0.001
    duration_s: float = 0.0
    fake_pose: list[float] = dataclasses.field(default_factory=list)  # [x, y, z, qw, qx, qy, qz] or empty
    fake_rate_hz: float = 120.0

    def check(self) -> None:
        check_lcm_url(self)
        checks.non_empty_text(self, "channel", "body_name")
        checks.positive(self, "poll_period_s")
        if self.poll_period_s > 0.01:
            raise ValueError(f"MocapLcmDriverConfig.poll_period_s must be <= 0.01 s, got {self.poll_period_s!r}")
        checks.non_negative(self, "duration_s", "fake_rate_hz")
        pose = np.asarray(self.fake_pose, dtype=float)
        if pose.size and (pose.shape != (7,) or not np.all(np.isfinite(pose)) or np.linalg.norm(pose[3:]) < 1e-9):
            raise ValueError(
                f"MocapLcmDriverConfig.fake_pose must be empty or [x, y, z, qw, qx, qy, qz] with a nonzero "
                f"quaternion, got {self.fake_pose!r}"
            )
        if pose.size and not self.fake_rate_hz > 0:
            raise ValueError("MocapLcmDriverConfig.fake_rate_hz must be > 0 with a fake_pose")


def encode_pose_message(body_name: str, position_m, quat_wxyz, stamp_s: float):
    """One rigid body's pose as ``lcmt_viewer_draw`` (``timestamp`` in us)."""
    from drake import lcmt_viewer_draw

    msg = lcmt_viewer_draw()
    msg.timestamp = int(round(stamp_s * 1e6))
    msg.num_links = 1
    msg.link_name = [body_name]
    msg.robot_num = [0]
    msg.position = [[float(v) for v in position_m]]
    msg.quaternion = [[float(v) for v in quat_wxyz]]
    return msg


def decode_pose_message(msg, body_name: str) -> tuple[np.ndarray, np.ndarray, float] | None:
    """``(position (3,), quat wxyz (4,), stamp_s)`` of ``body_name`` in ``msg``, or None
    when the message does not carry it (or carries a non-finite / zero pose)."""
    for i, name in enumerate(msg.link_name[: msg.num_links]):
        if name != body_name:
            continue
        position = np.asarray(msg.position[i], dtype=float)
        quat = np.asarray(msg.quaternion[i], dtype=float)
        norm = np.linalg.norm(quat) if quat.shape == (4,) else 0.0
        if position.shape != (3,) or not np.all(np.isfinite(position)) or not (math.isfinite(norm) and norm > 1e-9):
            return None
        return position, quat / norm, msg.timestamp * 1e-6
    return None


def make_mocap_source(config: MocapLcmDriverConfig, clock=time.monotonic):
    """The configured ``MocapSource``, or, with ``fake_pose``, one fed by a loopback streamer."""
    if not config.fake_pose:
        return MocapSource(config.mocap, clock=clock)
    from primpc_drake.hardware.mocap.pose_sources import fake_mocap_source

    return fake_mocap_source(config.mocap, config.fake_pose, config.fake_rate_hz, clock=clock)


def run_mocap_lcm_driver(
    config: MocapLcmDriverConfig, stop: threading.Event, on_ready=None, clock=time.monotonic
) -> dict:
    """Publish every new pose until ``stop`` or ``duration_s``; returns the run's report."""
    source = make_mocap_source(config, clock)
    lcm = LcmUdp(config.lcm_url)
    published = 0
    intervals: list[float] = []
    last_stamp = math.nan
    started = time.monotonic()
    end = started + config.duration_s if config.duration_s > 0 else math.inf
    try:
        source.start()
        if on_ready is not None:
            on_ready(source)
        while not stop.is_set() and time.monotonic() < end:
            pose = source.latest_pose()
            if pose is not None and pose[2] != last_stamp:
                position, quat, stamp = pose
                lcm.publish(config.channel, encode_pose_message(config.body_name, position, quat, stamp).encode())
                if math.isfinite(last_stamp):
                    intervals.append(stamp - last_stamp)
                last_stamp = stamp
                published += 1
            stop.wait(config.poll_period_s)
    finally:
        source.stop()
        lcm.close()
    return {
        "lcm_url": config.lcm_url,
        "channel": config.channel,
        "body_name": config.body_name,
        "source": "fake pose (loopback)" if config.fake_pose else f"{config.mocap.protocol}:{config.mocap.port}",
        "wall_s": time.monotonic() - started,
        "published": published,
        "pose_interval_s": percentile_summary(intervals),
        "mocap": dataclasses.asdict(source.stats()),
    }
