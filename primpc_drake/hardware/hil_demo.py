"""Hardware-in-the-loop demo: the driver closing its 333 Hz loop on the emulated hand.

    python -m primpc_drake.hardware.hil_demo --seconds 3
    python -m primpc_drake.hardware.hil_demo --interface socketcan --channel can0   # real hand

Waves the finger flexion joints with a slow sine from a 333 Hz target thread (the role
the Drake diagram plays later) and prints tracking error, driver stats and jitter.
With ``--interface virtual`` (default) an ``AllegroHandEmulator`` runs on the same
virtual channel; with a real interface no emulator is started.
"""

from __future__ import annotations

import argparse
import dataclasses
import time

import numpy as np

from primpc_drake.hardware.allegro_config import AllegroDriverConfig, CanBusConfig, SafetyConfig
from primpc_drake.hardware.allegro_driver import AllegroHandDriver
from primpc_drake.hardware.allegro_limits import JOINT_LOWER_RAD, JOINT_UPPER_RAD


def wave_targets(t_s: float, amplitude_rad: float) -> np.ndarray:
    mid = np.clip(np.zeros(16) + 0.4, JOINT_LOWER_RAD, JOINT_UPPER_RAD)
    wave = np.zeros(16)
    for finger in range(3):
        wave[4 * finger + 1 : 4 * finger + 4] = amplitude_rad * np.sin(2 * np.pi * 0.5 * t_s + finger)
    return np.clip(mid + wave, JOINT_LOWER_RAD, JOINT_UPPER_RAD)


def run(seconds: float, interface: str, channel: str, position_timeout_s: float) -> int:
    bus = CanBusConfig(interface=interface, channel=channel)
    config = AllegroDriverConfig(bus=bus, safety=SafetyConfig(position_timeout_s=position_timeout_s))
    emulator = None
    if interface == "virtual":
        from primpc_drake.hardware.allegro_emulator import AllegroHandEmulator, EmulatorConfig

        emulator = AllegroHandEmulator(EmulatorConfig(bus=bus))
        emulator.start()
    driver = AllegroHandDriver(config)
    errors = []
    try:
        driver.start()
        if not driver.wait_for_positions(1.0):
            print("no position frames:", driver.status().message)
            return 1
        t0 = time.monotonic()
        next_s = t0
        while (now := time.monotonic()) - t0 < seconds:
            target = wave_targets(now - t0, 0.3)
            driver.set_position_targets(target, now - t0)
            q, _ = driver.latest_positions()
            errors.append(np.abs(target - q))
            if driver.status().faulted:
                print(f"driver faulted: {driver.status().message}")
                if emulator is not None:
                    print(
                        "(the emulator shares this Python process and its GIL; on a loaded host "
                        "try --position-timeout-ms 50)"
                    )
                break
            next_s += config.safety.control_period_s
            time.sleep(max(0.0, next_s - time.monotonic()))
    finally:
        driver.stop()
        if emulator is not None:
            emulator.close()
    stats = driver.stats()
    err = np.array(errors[len(errors) // 3 :]) if len(errors) >= 3 else np.zeros((1, 16))
    print(f"status: {driver.status().state.value} ({driver.status().message})")
    print(f"serial: {driver.serial}  info: {driver.hand_info}")
    print(f"tracking |error| p50 {np.median(err):.4f} rad, max {err.max():.4f} rad")
    for field in dataclasses.fields(stats):
        print(f"  {field.name}: {getattr(stats, field.name)}")
    return 1 if "faulted" in driver.status().message else 0


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--seconds", type=float, default=3.0)
    parser.add_argument("--interface", default="virtual")
    parser.add_argument("--channel", default="allegro-hil-demo")
    parser.add_argument(
        "--position-timeout-ms", type=float, default=10.0, help="position watchdog (raise on a loaded machine)"
    )
    args = parser.parse_args(argv)
    return run(args.seconds, args.interface, args.channel, args.position_timeout_ms / 1000.0)


if __name__ == "__main__":
    raise SystemExit(main())
