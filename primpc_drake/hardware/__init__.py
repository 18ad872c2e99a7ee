"""The lab stack without Drake: the Allegro Hand v4 (``allegro``: CAN protocol, limits,
driver, emulator, fault table), the Franka Panda (``franka``), motion capture (``mocap``)
and what the driver processes talk over (``transport``: CAN buses, LCM over UDP, address
checks, the process group). Drake's systems wrap these objects in ``systems``; the driver
processes use only Drake's ``lcmt_*`` message classes, never ``pydrake``.

The most used classes, for ``from primpc_drake.hardware import ...``:
"""

from primpc_drake.hardware.allegro.config import AllegroDriverConfig, CanBusConfig, PdGainsConfig, SafetyConfig
from primpc_drake.hardware.allegro.driver import AllegroHandDriver
from primpc_drake.hardware.allegro.driver_status import (
    AllegroHandFault,
    DriverState,
    DriverStats,
    DriverStatus,
    JitterStats,
)
from primpc_drake.hardware.franka.adapter import FrankaAdapter, FrankaConfig
from primpc_drake.hardware.franka.arm_backend import ArmBackend, FakeArmBackend
from primpc_drake.hardware.mocap.source import MocapConfig, MocapSource, MocapStats
from primpc_drake.hardware.transport.clock import ManualClock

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
