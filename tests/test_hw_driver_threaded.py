"""The driver's real thread against the emulator's real-time thread (short runs).

Watchdogs are loosened here: on a loaded two-core CI machine Python threads can stall
for tens of ms, which the 10 ms rule would rightly call a fault. The exact rules are
tested in lock-step (test_hw_safety.py); this file checks threading, real-time
streaming, stats and clean shutdown.
"""

import threading
import time
import uuid

import numpy as np
import pytest

from primpc_drake.hardware.allegro.config import AllegroDriverConfig, CanBusConfig, SafetyConfig
from primpc_drake.hardware.allegro.driver import AllegroHandDriver
from primpc_drake.hardware.allegro.driver_status import DriverState
from primpc_drake.hardware.allegro.emulator import AllegroHandEmulator, EmulatorConfig
from primpc_drake.hardware.allegro.limits import JOINT_LOWER_RAD, JOINT_UPPER_RAD
from primpc_drake.hardware.allegro.protocol import Cmd

pytestmark = pytest.mark.slow  # closed loops, processes, notebooks: deselect with -m 'not slow'

MID = np.clip(np.full(16, 0.4), JOINT_LOWER_RAD, JOINT_UPPER_RAD)
RELAXED = SafetyConfig(position_timeout_s=0.5, command_timeout_periods=100.0, startup_timeout_s=3.0)


@pytest.fixture
def live():
    bus = CanBusConfig("virtual", f"live-{uuid.uuid4().hex[:8]}")
    emulator = AllegroHandEmulator(EmulatorConfig(bus=bus))
    emulator.start()
    driver = AllegroHandDriver(AllegroDriverConfig(bus=bus, safety=RELAXED))
    yield driver, emulator
    driver.stop()
    emulator.close()


def _feed_targets(driver: AllegroHandDriver, target: np.ndarray, seconds: float) -> None:
    t0 = time.monotonic()
    while time.monotonic() - t0 < seconds:
        driver.set_position_targets(target, time.monotonic())
        time.sleep(0.003)


@pytest.mark.timeout(30)
def test_closed_loop_in_real_time(live):
    driver, emulator = live
    driver.start()
    assert driver.wait_for_positions(3.0), driver.status().message
    _feed_targets(driver, MID, 1.2)
    status = driver.status()
    assert status.state is DriverState.OK, status.message
    q, stamp = driver.latest_positions()
    assert np.max(np.abs(q - MID)) < 0.05
    assert time.monotonic() - stamp < 0.5
    stats = driver.stats()
    assert stats.control_cycles > 100  # ~400 nominal; generous for a loaded host
    assert stats.frames_sent >= 4 * 100 and stats.frames_received >= 4 * 100
    assert stats.malformed_frames == 0
    jitter = stats.command_period_jitter
    assert jitter.samples > 50 and 0.002 < jitter.mean_period_s < 0.02
    assert np.isfinite([jitter.p50_s, jitter.p99_s, jitter.max_s]).all() and jitter.p50_s <= jitter.max_s
    assert stats.target_period_jitter.samples > 50
    assert emulator.pwm_limit_violations == 0
    driver.stop()
    time.sleep(0.05)
    assert not emulator.servo_on and not emulator.streaming
    assert driver.status().state is DriverState.STOPPED


@pytest.mark.timeout(30)
def test_silence_faults_in_real_time():
    bus = CanBusConfig("virtual", f"live-{uuid.uuid4().hex[:8]}")
    safety = SafetyConfig(
        position_timeout_s=0.1, command_timeout_periods=100.0, startup_timeout_s=3.0, info_timeout_s=0.5
    )
    with AllegroHandEmulator(EmulatorConfig(bus=bus)) as emulator:
        emulator.start()
        driver = AllegroHandDriver(AllegroDriverConfig(bus=bus, safety=safety))
        driver.start()
        try:
            assert driver.wait_for_positions(3.0)
            _feed_targets(driver, MID, 0.2)
            emulator.silence()
            deadline = time.monotonic() + 3.0
            while driver.status().state is not DriverState.FAULTED and time.monotonic() < deadline:
                driver.set_position_targets(MID, time.monotonic())
                time.sleep(0.003)
            status = driver.status()
            assert status.state is DriverState.FAULTED and "no position frames" in status.message
            time.sleep(0.05)
            assert not emulator.servo_on  # SYSTEM_OFF reached the hand
            torque = [f for f in emulator.received if Cmd.SET_TORQUE <= f.message_id < Cmd.SET_TORQUE + 4]
            assert all(f.data == bytes(8) for f in torque[-4:])
        finally:
            driver.stop()


@pytest.mark.timeout(30)
def test_api_is_thread_safe_under_concurrent_use(live):
    driver, _ = live
    driver.start()
    assert driver.wait_for_positions(3.0)
    errors: list[BaseException] = []
    stop = threading.Event()

    def writer(offset: float) -> None:
        try:
            while not stop.is_set():
                driver.set_position_targets(np.clip(MID + offset, JOINT_LOWER_RAD, JOINT_UPPER_RAD), time.monotonic())
                time.sleep(0.001)
        except BaseException as exc:  # noqa: BLE001
            errors.append(exc)

    def reader() -> None:
        try:
            while not stop.is_set():
                q, stamp = driver.latest_positions()
                assert q.shape == (16,) and np.isfinite(stamp)
                driver.stats()
                driver.status()
                time.sleep(0.001)
        except BaseException as exc:  # noqa: BLE001
            errors.append(exc)

    threads = [
        threading.Thread(target=writer, args=(0.0,)),
        threading.Thread(target=writer, args=(0.05,)),
        threading.Thread(target=reader),
    ]
    for thread in threads:
        thread.start()
    time.sleep(0.6)
    stop.set()
    for thread in threads:
        thread.join()
    assert not errors, errors
    stats = driver.stats()
    assert stats.targets_accepted + stats.targets_rejected > 100  # out-of-order stamps may be rejected
    assert driver.status().state is not DriverState.FAULTED
