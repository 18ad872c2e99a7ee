"""Bad hardware inputs through the real ``primpc`` entry point: driver settings out of the
hand's bounds (``hardware/allegro/limits.py``), addresses, ports and LCM URLs
(``hardware/transport/addresses.py``), and a driver block the controller cannot hand on.

Same check as ``test_bad_inputs``: non-zero exit, one stderr line naming the flag, field
or file, no traceback, the folder unchanged; and here also no process started (every
one of these must be refused before the emulator or a driver is spawned).
"""

from __future__ import annotations

import pytest
import yaml
from test_bad_inputs import FILES, assert_clean_failure, bad, bad_files, run_bad, tree  # noqa: F401

from primpc_drake.hardware.transport import processes


def _driver(**block) -> str:
    """An ``AllegroLcmDriverConfig`` document (``primpc driver allegro --config``)."""
    return yaml.safe_dump({"driver": block})


def _hardware(**block) -> str:
    """A ``HardwareConfig`` document with the given top-level blocks."""
    return yaml.safe_dump(block)


FILES_HARDWARE = {
    "drv_limits.yaml": _driver(safety={"joint_lower_rad": [-100.0] * 16, "joint_upper_rad": [100.0] * 16}),
    "drv_upper.yaml": _driver(safety={"joint_upper_rad": [3.0] * 16}),
    "drv_kp.yaml": _driver(gains={"kp_nm_per_rad": [1e300] * 16}),
    "drv_kd.yaml": _driver(gains={"kd_nms_per_rad": [1e6] * 16}),
    "drv_torque.yaml": _driver(gains={"torque_limit_nm": [10.0] * 16}),
    "drv_cutoff.yaml": _driver(gains={"velocity_cutoff_hz": 1e6}),
    "drv_watchdog.yaml": _driver(safety={"position_timeout_s": 1e6}),
    "drv_watchdog_tiny.yaml": _driver(safety={"position_timeout_s": 0.004}),
    "drv_startup.yaml": _driver(safety={"startup_timeout_s": 1e9}),
    "drv_info.yaml": _driver(safety={"info_timeout_s": 1e9}),
    "drv_info_period.yaml": _driver(safety={"info_request_period_s": 10.0}),
    "drv_command.yaml": _driver(safety={"command_timeout_periods": 1e9}),
    "drv_retry.yaml": _driver(safety={"send_retry_s": 1.0}),
    "drv_frozen.yaml": _driver(safety={"frozen_encoder_s": 1e9}),
    "drv_poll.yaml": _driver(recv_poll_s=10.0),
    "drv_gap.yaml": _driver(startup_gap_s=5.0),
    "drv_window.yaml": _driver(jitter_window=10**12),
    "drv_bus_group.yaml": _driver(bus={"interface": "udp_multicast", "channel": "10.0.0.1"}),
    "drv_bus_port.yaml": _driver(
        bus={"interface": "udp_multicast", "channel": "239.74.163.2", "extra_kwargs": {"port": 70000}}
    ),
    "drv_lcm.yaml": yaml.safe_dump({"lcm_url": "udpm://239.255.76.67:7667?ttl=0&ttl=3"}),
    "mocap_bind.yaml": yaml.safe_dump({"mocap": {"bind_address": "my-laptop"}}),
    "mocap_port.yaml": yaml.safe_dump({"mocap": {"port": 70000}}),
    "mocap_group.yaml": yaml.safe_dump({"mocap": {"multicast_group": "10.1.2.3"}}),
    "hw_kp.yaml": _hardware(driver={"gains": {"kp_nm_per_rad": [1e300] * 16}}),
    "hw_limits.yaml": _hardware(driver={"safety": {"joint_lower_rad": [-100.0] * 16}}),
    "hw_startup.yaml": _hardware(driver={"safety": {"startup_timeout_s": 1e9}}),
    "hw_poll.yaml": _hardware(driver={"recv_poll_s": 10.0}),
    "hw_gains_zero.yaml": _hardware(driver={"gains": {"kp_nm_per_rad": [0.0] * 16, "kd_nms_per_rad": [0.0] * 16}}),
    "hw_mocap_port.yaml": _hardware(object_pose={"mocap": {"port": 70000}}),
    "hw_mocap_group.yaml": _hardware(object_pose={"mocap": {"multicast_group": "1.2.3.4"}}),
}

CATALOGUE_HARDWARE = [
    # -- primpc driver allegro: flags ------------------------------------------------------
    bad("drv-lcm-url-scheme", "driver allegro --emulated --lcm-url tcp://x:1", "--lcm-url"),
    bad("drv-lcm-url-unicast", "driver allegro --emulated --lcm-url udpm://10.0.0.1:7667", "--lcm-url", "multicast"),
    bad("drv-lcm-url-port", "driver allegro --emulated --lcm-url udpm://239.255.76.67:99999", "--lcm-url", "port"),
    bad("drv-lcm-url-ttl", "driver allegro --emulated --lcm-url udpm://239.255.76.67:7667?ttl=300", "--lcm-url", "ttl"),
    bad(
        "drv-lcm-url-option", "driver allegro --emulated --lcm-url udpm://239.255.76.67:7667?tll=0", "--lcm-url", "tll"
    ),
    bad("drv-lcm-url-host", "driver allegro --emulated --lcm-url udpm://lcm.lab:7667", "--lcm-url"),
    bad("drv-can-port-big", "driver allegro --emulated --can-port 70000", "--can-port", "70000"),
    bad("drv-can-port-zero", "driver allegro --emulated --can-port 0", "--can-port"),
    bad("drv-can-port-no-lcm-room", "driver allegro --emulated --can-port 65000", "--can-port"),
    bad("drv-watchdog-huge", "driver allegro --emulated --position-timeout-ms 1e9", "position_timeout_s"),
    bad("drv-watchdog-one-period", "driver allegro --emulated --position-timeout-ms 3", "position_timeout_s"),
    bad("drv-frozen-huge", "driver allegro --emulated --frozen-encoder-ms 1e9", "frozen_encoder_s"),
    # -- primpc driver allegro --config: every setting within the hand's bounds -----------
    bad("drv-limits-100rad", "driver allegro --config {d}/drv_limits.yaml", "drv_limits.yaml", "joint_lower_rad"),
    bad("drv-limits-upper", "driver allegro --config {d}/drv_upper.yaml", "drv_upper.yaml", "joint_upper_rad"),
    bad("drv-kp-1e300", "driver allegro --config {d}/drv_kp.yaml", "drv_kp.yaml", "kp_nm_per_rad"),
    bad("drv-kd-huge", "driver allegro --config {d}/drv_kd.yaml", "kd_nms_per_rad"),
    bad("drv-torque-over-hardware", "driver allegro --config {d}/drv_torque.yaml", "torque_limit_nm"),
    bad("drv-cutoff-over-nyquist", "driver allegro --config {d}/drv_cutoff.yaml", "velocity_cutoff_hz"),
    bad("drv-watchdog-1e6-s", "driver allegro --config {d}/drv_watchdog.yaml", "position_timeout_s"),
    bad("drv-watchdog-tiny", "driver allegro --config {d}/drv_watchdog_tiny.yaml", "position_timeout_s"),
    bad("drv-startup-1e9-s", "driver allegro --config {d}/drv_startup.yaml", "startup_timeout_s"),
    bad("drv-info-timeout-huge", "driver allegro --config {d}/drv_info.yaml", "info_timeout_s"),
    bad("drv-info-period-huge", "driver allegro --config {d}/drv_info_period.yaml", "info_request_period_s"),
    bad("drv-command-timeout-huge", "driver allegro --config {d}/drv_command.yaml", "command_timeout_periods"),
    bad("drv-send-retry-1s", "driver allegro --config {d}/drv_retry.yaml", "send_retry_s"),
    bad("drv-frozen-config-huge", "driver allegro --config {d}/drv_frozen.yaml", "frozen_encoder_s"),
    bad("drv-recv-poll-10s", "driver allegro --config {d}/drv_poll.yaml", "recv_poll_s"),
    bad("drv-startup-gap-5s", "driver allegro --config {d}/drv_gap.yaml", "startup_gap_s"),
    bad("drv-jitter-window-huge", "driver allegro --config {d}/drv_window.yaml", "jitter_window"),
    bad("drv-bus-group-unicast", "driver allegro --config {d}/drv_bus_group.yaml", "CanBusConfig.channel"),
    bad("drv-bus-port-big", "driver allegro --config {d}/drv_bus_port.yaml", "CanBusConfig.extra_kwargs.port"),
    bad("drv-lcm-url-two-ttls", "driver allegro --config {d}/drv_lcm.yaml", "lcm_url", "ttl"),
    # -- primpc driver emulator / mocap / franka / fault-table -----------------------------
    bad("emu-can-port-zero", "driver emulator --can-port 0", "--can-port"),
    bad("emu-can-port-big", "driver emulator --can-port 65536", "--can-port"),
    bad("mocap-port-big", "driver mocap --port 99999", "--port"),
    bad("mocap-port-negative", "driver mocap --port -1", "--port"),
    bad("mocap-group-unicast", "driver mocap --multicast-group 10.0.0.1", "--multicast-group"),
    bad("mocap-group-short", "driver mocap --multicast-group 239.1", "--multicast-group"),
    bad("mocap-lcm-url", "driver mocap --lcm-url udpm://239.255.76.67:7667?ttl=x", "--lcm-url", "ttl"),
    bad("mocap-config-bind", "driver mocap --config {d}/mocap_bind.yaml", "bind_address", "my-laptop"),
    bad("mocap-config-port", "driver mocap --config {d}/mocap_port.yaml", "MocapConfig.port"),
    bad("mocap-config-group", "driver mocap --config {d}/mocap_group.yaml", "multicast_group"),
    bad("franka-ip-octet", "driver franka --backend fake --fci-ip 999.1.1.1", "--fci-ip"),
    bad("franka-ip-multicast", "driver franka --backend fake --fci-ip 239.1.1.1", "--fci-ip", "unicast"),
    bad("franka-ip-name", "driver franka --backend fake --fci-ip panda", "--fci-ip"),
    bad("franka-lcm-url", "driver franka --backend fake --lcm-url udpm://239.255.76.67", "--lcm-url"),
    bad("faults-port-overflow", "driver fault-table --can-port 65000", "--can-port"),
    bad("faults-port-zero", "driver fault-table --can-port 0", "--can-port"),
    bad("faults-at-huge", "driver fault-table --at 1e9", "--at"),
    bad("faults-at-nan", "driver fault-table --at nan", "--at"),
    # -- primpc hardware --------------------------------------------------------------------
    bad("hw-lcm-url-scheme", "hardware --emulate --lcm-url tcp://x:1", "--lcm-url"),
    bad("hw-lcm-url-unicast", "hardware --lcm-url udpm://10.0.0.1:7667", "--lcm-url", "multicast"),
    bad("hw-watchdog-1e9-ms", "hardware --emulate --position-timeout-ms 1e9", "position_timeout_s"),
    bad("hw-config-kp-1e300", "hardware --emulate --config {d}/hw_kp.yaml", "hw_kp.yaml", "kp_nm_per_rad"),
    bad("hw-config-limits-100rad", "hardware --emulate --config {d}/hw_limits.yaml", "joint_lower_rad"),
    bad("hw-config-limits-real-hand", "hardware --config {d}/hw_limits.yaml", "joint_lower_rad"),
    bad("hw-config-startup-1e9", "hardware --emulate --config {d}/hw_startup.yaml", "startup_timeout_s"),
    bad("hw-config-poll-10s", "hardware --emulate --config {d}/hw_poll.yaml", "recv_poll_s"),
    bad("hw-config-mocap-port", "hardware --config {d}/hw_mocap_port.yaml", "MocapConfig.port"),
    bad("hw-config-mocap-group", "hardware --config {d}/hw_mocap_group.yaml", "multicast_group"),
    # Without --emulate the driver runs already: a driver block cannot reach it, so it is refused.
    bad("hw-driver-block-dropped", "hardware --config {d}/hw_gains_zero.yaml", "HardwareConfig.driver"),
    bad(
        "hw-watchdog-flag-dropped",
        "hardware --position-timeout-ms 20",
        "HardwareConfig.driver",
        "--position-timeout-ms",
    ),
]


@pytest.fixture
def hardware_files(bad_files, monkeypatch):  # noqa: F811 -- the imported fixture, requested
    for name, text in FILES_HARDWARE.items():
        (bad_files / name).write_text(text)

    def no_process(*args, **kwargs):
        raise AssertionError(f"a process was started for a bad input: {args[:2]}")

    monkeypatch.setattr(processes.ProcessGroup, "spawn", no_process)  # how every hardware process starts
    return bad_files


@pytest.mark.parametrize("case", CATALOGUE_HARDWARE, ids=lambda c: c.id)
def test_bad_hardware_input_fails_cleanly_before_any_process_starts(case, hardware_files, capsys):
    argv = [a.replace("{d}", str(hardware_files)) for a in case.argv]
    before = tree(hardware_files)
    code, out, err = run_bad(argv, capsys)
    assert_clean_failure(code, out, err, [w.replace("{d}", str(hardware_files)) for w in case.says])
    assert tree(hardware_files) == before, "the failed command created or changed files"


def test_the_hardware_catalogue_names_each_case_once():
    ids = [case.id for case in CATALOGUE_HARDWARE]
    assert len(ids) == len(set(ids)) and not set(FILES_HARDWARE) & set(FILES)
