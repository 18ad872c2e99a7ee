"""Hardware layer: Allegro Hand v4 CAN driver and emulator, mocap pose source, Franka adapter.

No Drake in here (the Drake hardware-interface systems wrap these objects elsewhere).

* ``AllegroHandDriver`` (``allegro_driver``): thread-safe; ``start()``, ``stop()``,
  ``set_position_targets(q (16,), time_s)``, ``latest_positions()``, ``status()``,
  ``stats()``, ``check()``. Joint order = menagerie actuator order ff, mf, rf, th.
* ``AllegroHandEmulator`` (``allegro_emulator``): MuJoCo-backed fake hand on a python-can
  bus with fault injection (imported from its module; it needs the menagerie model).
* ``MocapSource`` (``mocap_source``): NatNet or generic pose-over-UDP, ``latest_pose()``.
* ``FrankaAdapter`` (``franka_adapter``): joint or EE targets over an ``ArmBackend``;
  ``FrankyBackend`` needs the optional extra ``primpc-drake[franka]``.
* Driver processes on LCM (Drake's ``lcmt_*`` messages, ``lcm_udp``; no pydrake):
  ``allegro_lcm_driver``, ``franka_lcm_driver``, ``emulator_process``, started together by
  ``processes``; ``fault_table`` measures the safety rules (docs/hardware.md).
"""

from primpc_drake.hardware.allegro_config import AllegroDriverConfig, CanBusConfig, PdGainsConfig, SafetyConfig
from primpc_drake.hardware.allegro_driver import AllegroHandDriver
from primpc_drake.hardware.arm_backend import ArmBackend, FakeArmBackend
from primpc_drake.hardware.clock import ManualClock
from primpc_drake.hardware.driver_status import AllegroHandFault, DriverState, DriverStats, DriverStatus, JitterStats
from primpc_drake.hardware.franka_adapter import FrankaAdapter, FrankaConfig
from primpc_drake.hardware.mocap_source import MocapConfig, MocapSource, MocapStats

__all__ = [
    "AllegroDriverConfig",
    "AllegroHandDriver",
    "AllegroHandFault",
    "ArmBackend",
    "CanBusConfig",
    "DriverState",
    "DriverStats",
    "DriverStatus",
    "FakeArmBackend",
    "FrankaAdapter",
    "FrankaConfig",
    "JitterStats",
    "ManualClock",
    "MocapConfig",
    "MocapSource",
    "MocapStats",
    "PdGainsConfig",
    "SafetyConfig",
]
