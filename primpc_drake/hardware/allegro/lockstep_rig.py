"""Driver and emulated hand in lock-step on one virtual CAN channel, with a simulated clock.

Each ``step()``: the emulator handles what the driver sent, advances its physics one
position period and streams positions; the driver then polls (PD, watchdogs, sends);
the shared ``ManualClock`` advances one period. Deterministic and independent of host
load, which is what the safety-rule tests need; also usable for co-simulation.
"""

from __future__ import annotations

import dataclasses
import uuid

from primpc_drake.hardware.allegro.config import AllegroDriverConfig, CanBusConfig
from primpc_drake.hardware.allegro.driver import AllegroHandDriver
from primpc_drake.hardware.allegro.emulator import AllegroHandEmulator, EmulatorConfig
from primpc_drake.hardware.transport.clock import ManualClock


class LockstepRig:
    def __init__(
        self,
        driver_config: AllegroDriverConfig | None = None,
        emulator_config: EmulatorConfig | None = None,
        start: bool = True,
    ):
        channel = f"allegro-lockstep-{uuid.uuid4().hex[:12]}"  # private channel per rig
        driver_config = driver_config or AllegroDriverConfig()
        emulator_config = emulator_config or EmulatorConfig()
        bus = dataclasses.replace(driver_config.bus, interface="virtual", channel=channel)
        self.clock = ManualClock()
        self.period_s = driver_config.safety.control_period_s
        self.emulator = AllegroHandEmulator(
            dataclasses.replace(
                emulator_config,
                bus=CanBusConfig(interface="virtual", channel=channel, hand_id=emulator_config.bus.hand_id),
            ),
            clock=self.clock,
        )
        self.driver = AllegroHandDriver(dataclasses.replace(driver_config, bus=bus), clock=self.clock)
        if start:
            self.driver.start(threaded=False)

    def step(self, count: int = 1) -> None:
        for _ in range(count):
            self.emulator.tick()
            self.driver.poll()
            self.clock.advance(self.period_s)

    def close(self) -> None:
        self.driver.stop()
        self.emulator.process_incoming()  # let the emulator see the shutdown frames
        self.emulator.close()

    def __enter__(self) -> LockstepRig:
        return self

    def __exit__(self, *exc_info: object) -> None:
        self.close()
