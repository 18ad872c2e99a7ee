"""``primpc driver franka``: the Panda behind drake-franka-driver's messages, over the
franky backend (``FrankaAdapter`` + ``FrankyBackend``), so a lab can run either this or
drake-franka-driver with the same controller. No pydrake here beyond the message classes.

Message mapping (kept small on purpose):

* ``PANDA_COMMAND`` (``lcmt_panda_command``) in: ``control_mode_expected`` must be
  ``CONTROL_MODE_POSITION`` with ``num_joint_position = 7``: rad, the adapter's rules
  apply (limits minus margin, at most ``max_joint_step_rad`` from the measured
  position, time stamps ``utime`` must not go backwards). Velocity and torque modes are
  refused and counted (franky's asynchronous motions are position targets). An
  end-effector pose command (the arm-hand task) is not a field of this message: the
  controller turns it into joint positions (its IK) before
  publishing, exactly as it must for drake-franka-driver.
* ``PANDA_STATUS`` (``lcmt_panda_status``) out every ``status_period_s``: ``utime`` =
  host monotonic clock (us), ``joint_position`` measured, ``joint_position_desired`` the
  last accepted target, ``control_command_success_rate`` accepted / received commands,
  ``robot_mode`` franka::RobotMode (1 idle, 2 move, 4 reflex = faulted),
  ``control_mode`` POSITION; velocities and torques are not read through the backend
  interface and are sent as zeros.

A backend error faults the adapter (motion stopped); the process then exits 1.
"""

import dataclasses
import math
import threading
import time

import numpy as np

from primpc_drake.core.config_checks import Config
from primpc_drake.hardware.allegro.driver_status import DriverState
from primpc_drake.hardware.franka.adapter import FrankaAdapter, FrankaConfig
from primpc_drake.hardware.franka.arm_backend import PANDA_DOF, FakeArmBackend
from primpc_drake.hardware.transport.addresses import check_host
from primpc_drake.hardware.transport.lcm_udp import DEFAULT_LCM_URL, LcmUdp, check_lcm_url

PANDA_COMMAND_CHANNEL = "PANDA_COMMAND"
PANDA_STATUS_CHANNEL = "PANDA_STATUS"
CONTROL_MODE_POSITION = 1  # lcmt_panda_status.CONTROL_MODE_POSITION
ROBOT_MODE = {DriverState.STOPPED: 1, DriverState.HOLDING: 1, DriverState.OK: 2, DriverState.FAULTED: 4}
BACKENDS = ("franky", "fake")


@dataclasses.dataclass
class FrankaLcmDriverConfig(Config):
    """``backend``: ``franky`` (the robot at ``fci_ip``) or ``fake`` (tests, dry runs)."""

    backend: str = "franky"
    fci_ip: str = "172.16.0.2"
    lcm_url: str = DEFAULT_LCM_URL
    status_period_s: float = 0.01
    duration_s: float = 0.0

    def check(self) -> None:
        if self.backend not in BACKENDS:
            raise ValueError(f"FrankaLcmDriverConfig.backend must be one of {list(BACKENDS)}, got {self.backend!r}")
        check_lcm_url(self)
        check_host(self.fci_ip, "FrankaLcmDriverConfig.fci_ip")
        for name in ("status_period_s", "duration_s"):
            value = getattr(self, name)
            if not (isinstance(value, int | float) and math.isfinite(value) and value >= 0):
                raise ValueError(f"FrankaLcmDriverConfig.{name} must be >= 0, got {value!r}")
        if not 0.001 <= self.status_period_s <= 1.0:  # libfranka's 1 kHz loop .. a status a second
            raise ValueError(
                f"FrankaLcmDriverConfig.status_period_s must be in [0.001, 1] s (the arm's 1 kHz loop at most), "
                f"got {self.status_period_s!r}"
            )


def make_backend(config: FrankaLcmDriverConfig):
    """A ``FakeArmBackend`` for ``fake``; None for ``franky`` (the adapter makes it)."""
    return FakeArmBackend() if config.backend == "fake" else None


class FrankaLcmDriver:
    def __init__(self, config: FrankaLcmDriverConfig, backend=None, lcm: LcmUdp | None = None):
        from drake import lcmt_panda_command

        self.config = config
        self.adapter = FrankaAdapter(FrankaConfig(mode="joint", fci_ip=config.fci_ip), backend)
        self._lcm = lcm if lcm is not None else LcmUdp(config.lcm_url)
        self._owns_lcm = lcm is None
        self._command_type = lcmt_panda_command
        self._stop = threading.Event()
        self.commands_received = 0
        self.commands_accepted = 0
        self.refusals: dict[str, int] = {}
        self._desired = np.full(PANDA_DOF, math.nan)

    def request_stop(self, *_: object) -> None:
        self._stop.set()

    def _refuse(self, kind: str) -> None:
        self.refusals[kind] = self.refusals.get(kind, 0) + 1

    def _on_command(self, _channel: str, payload: bytes) -> None:
        self.commands_received += 1
        try:
            msg = self._command_type.decode(payload)
        except (ValueError, OSError, EOFError):
            self._refuse("undecodable")
            return
        if msg.control_mode_expected != CONTROL_MODE_POSITION or msg.num_joint_position != PANDA_DOF:
            self._refuse("not_position_mode_7_joints")
            return
        q = np.asarray(msg.joint_position, dtype=float)
        if self.adapter.set_joint_targets(q, msg.utime * 1e-6):
            self.commands_accepted += 1
            self._desired = q
        else:
            self._refuse("adapter")

    def _publish_status(self) -> None:
        from drake import lcmt_panda_status

        measured = self.adapter.latest_joint_positions()
        q = np.full(PANDA_DOF, math.nan) if measured is None else measured[0]
        zeros = [0.0] * PANDA_DOF
        msg = lcmt_panda_status()
        msg.utime = int(time.monotonic() * 1e6)
        msg.num_joints = PANDA_DOF
        msg.joint_position = [float(v) for v in q]
        msg.joint_position_desired = [float(v) for v in np.where(np.isfinite(self._desired), self._desired, q)]
        msg.joint_velocity = msg.joint_velocity_desired = msg.joint_acceleration_desired = zeros
        msg.joint_torque = msg.joint_torque_desired = msg.joint_torque_external = zeros
        msg.control_command_success_rate = self.commands_accepted / max(1, self.commands_received)
        msg.robot_mode = ROBOT_MODE[self.adapter.status().state]
        msg.robot_utime = msg.utime
        msg.control_mode = CONTROL_MODE_POSITION
        self._lcm.publish(PANDA_STATUS_CHANNEL, msg.encode())

    def run(self) -> dict:
        self._lcm.subscribe(PANDA_COMMAND_CHANNEL, self._on_command)
        started = time.monotonic()
        end = started + self.config.duration_s if self.config.duration_s > 0 else math.inf
        outcome = "stopped"
        self.adapter.start()
        next_status = time.monotonic()
        try:
            while not self._stop.is_set() and time.monotonic() < end:
                self._lcm.handle(max(0.0, min(0.002, next_status - time.monotonic())), max_datagrams=8)
                if time.monotonic() >= next_status:
                    self._publish_status()
                    next_status += self.config.status_period_s
                if self.adapter.status().state is DriverState.FAULTED:
                    outcome = "faulted"
                    break
        finally:
            status = self.adapter.status()
            self.adapter.stop()
            if self._owns_lcm:
                self._lcm.close()
        return {
            "outcome": outcome,
            "fault": status.message if status.state is DriverState.FAULTED else None,
            "wall_s": time.monotonic() - started,
            "commands_received": self.commands_received,
            "commands_accepted": self.commands_accepted,
            "refusals": dict(self.refusals),
            "last_rejection": self.adapter.last_rejection,
        }
