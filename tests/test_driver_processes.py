"""The process layout: ``primpc driver emulator`` and ``primpc driver allegro`` as
separate processes on the cross-process CAN bus (python-can ``udp_multicast``), LCM to
this test; the command line's bad inputs; and (slow) the fault table and the soak."""

import dataclasses
import itertools
import json
import os
import time

import numpy as np
import pytest
import yaml
from drake import lcmt_allegro_command, lcmt_allegro_status

from primpc_drake.cli import main
from primpc_drake.hardware.allegro.emulator_faults import FAULT_KIND_NAMES
from primpc_drake.hardware.allegro.emulator_process import EMULATOR_READY
from primpc_drake.hardware.transport.lcm_udp import LcmUdp
from primpc_drake.hardware.transport.processes import ProcessGroup, primpc_command

_PORTS = itertools.count(43600 + 20 * (os.getpid() % 10), 2)
# Watchdogs with room for a loaded shared 2-core box's stalls (a 100 ms scheduling gap
# there is rare but real); the 10 ms / 50 ms rule values are `primpc driver soak`'s and the
# fault table's to measure, not what a test of the processes' mechanics hangs on.
ROOMY_SAFETY = {"position_timeout_s": 0.2, "info_timeout_s": 0.5, "command_timeout_periods": 100.0}


def _roomy_driver_yaml(tmp_path, **extra_driver) -> str:
    path = tmp_path / "roomy_driver.yaml"
    path.write_text(yaml.safe_dump({"driver": {"safety": ROOMY_SAFETY, **extra_driver}}))
    return str(path)


@pytest.mark.timeout(120)
def test_emulator_and_driver_processes_close_the_loop_over_lcm_and_stop_cleanly(tmp_path):
    port = next(_PORTS)
    url = f"udpm://239.255.76.67:{port + 1000}?ttl=0"
    group = ProcessGroup(tmp_path)
    status: list = []
    target = np.full(16, 0.3)
    target[12] = 0.8  # thumb base range starts at 0.263
    with LcmUdp(url) as lcm:
        lcm.subscribe("ALLEGRO_STATUS", lambda ch, data: status.append(lcmt_allegro_status.decode(data)))
        try:
            emulator = group.spawn(
                "emulator",
                primpc_command("driver", "emulator", "--can-port", str(port), "--json", str(tmp_path / "emu.json")),
            )
            group.wait_for_line(emulator, EMULATOR_READY, 60.0)
            group.spawn(
                "driver",
                primpc_command(
                    "driver", "allegro", "--emulated", "--can-port", str(port), "--lcm-url", url,
                    "--config", _roomy_driver_yaml(tmp_path), "--json", str(tmp_path / "driver.json"),
                ),
            )  # fmt: skip
            command = lcmt_allegro_command()
            command.num_joints, command.joint_position = 16, [float(v) for v in target]
            deadline = time.monotonic() + 20.0
            while len(status) < 300 and time.monotonic() < deadline and group.exited() is None:
                command.utime = int(time.monotonic() * 1e6)
                lcm.publish("ALLEGRO_COMMAND", command.encode())
                lcm.handle(0.003)
        finally:
            codes = group.stop_all()
    driver = json.loads((tmp_path / "driver.json").read_text())
    emu = json.loads((tmp_path / "emu.json").read_text())
    assert codes == {"driver": 0, "emulator": 0}, (codes, group.children[-1].log_text())
    assert len(status) >= 300 and driver["outcome"] == "stopped"
    assert np.median(np.abs(np.asarray(status[-1].joint_position_measured) - target)) < 0.1
    assert driver["lcm"]["commands_received"] > 100 and driver["can"]["malformed_frames"] == 0
    assert emu["pwm_limit_violations"] == 0 and not emu["servo_on_at_exit"]  # zero torque, SYSTEM_OFF


def _one_line_error(capsys, argv, *says):
    code = main(argv)
    err = capsys.readouterr().err.strip()
    assert code == 2 and len(err.splitlines()) == 1, err
    for text in says:
        assert text in err, err


def test_bad_command_lines_fail_in_one_line_before_anything_starts(capsys, tmp_path):
    _one_line_error(capsys, ["driver", "emulator", "--fault", "melt@1"], "--fault", "melt@1", "silence")
    _one_line_error(capsys, ["driver", "emulator", "--fault", "silence@soon"], "--fault")
    _one_line_error(capsys, ["driver", "allegro", "--emulated", "--json", "/proc/primpc.json"], "--json")
    _one_line_error(capsys, ["driver", "allegro", "--emulated", "--json", str(tmp_path)], "--json", "directory")
    _one_line_error(capsys, ["driver", "allegro", "--emulated", "--lcm-url", "tcp://x:1"], "--lcm-url")
    _one_line_error(capsys, ["driver", "mocap", "--rt-priority", "50"], "--rt-priority")  # no hard period
    _one_line_error(capsys, ["driver", "allegro", "--emulated", "--position-timeout-ms", "-1"], "position_timeout_s")
    _one_line_error(capsys, ["driver", "fault-table", "melt"], "melt")
    _one_line_error(capsys, ["driver", "soak", "--json", "/proc/soak.json"], "--json")
    _one_line_error(capsys, ["driver", "floor", "--seconds", "0"], "--seconds")
    _one_line_error(capsys, ["driver", "floor", "--rt-priority", "100"], "--rt-priority")
    _one_line_error(capsys, ["hardware", "--fault", "silence@1"], "--fault needs --emulate")
    _one_line_error(capsys, ["hardware", "--emulate", "--fault", "melt@1"], "--fault")
    _one_line_error(capsys, ["hardware", "--emulate", "--json", "/proc/hw.json"], "--json")
    _one_line_error(capsys, ["hardware", "--emulate", "--rt-priority", "150"], "--rt-priority")
    _one_line_error(capsys, ["hardware", "--emulate", "--meshcat-port", "70000"], "--meshcat-port")
    assert list(tmp_path.iterdir()) == []


@pytest.mark.slow
@pytest.mark.timeout(600)
def test_fault_table_every_kind_detected_and_torque_off_within_its_bound(tmp_path):
    from primpc_drake.hardware.allegro.fault_table import format_fault_table, measure_fault_table, within_bounds

    rows = measure_fault_table(log_dir=tmp_path, base_port=next(_PORTS) + 300)
    assert [row["kind"] for row in rows] == FAULT_KIND_NAMES
    assert all(within_bounds(row) for row in rows), format_fault_table(rows)
    assert all(row["pwm_limit_violations"] == 0 for row in rows)


@pytest.mark.parametrize(
    ("fault_kind", "send_gap_s", "arrival_gap_s", "silent"),
    [
        ("position_timeout", 0.0106, 0.0, True),  # the hand really went quiet 10.6 ms: the driver was right
        ("position_timeout", 0.0088, 0.0102, True),  # stalled after its own clock read: the bus saw 10.2 ms
        ("position_timeout", 0.0041, 0.0043, False),  # the hand streamed; the driver faulted anyway: spurious
        ("frozen_encoder", 0.0106, 0.0106, False),  # another rule fired: not the silence's doing
        (None, 0.0106, 0.0106, False),
    ],
)
def test_a_soak_fault_is_the_hands_silence_only_on_the_watchdog_past_its_limit(
    fault_kind, send_gap_s, arrival_gap_s, silent
):
    from primpc_drake.run.hardware_run import hand_silence_faulted

    driver = {"fault": {"kind": fault_kind, "message": "..."}, "position_arrival_gap_max_s": arrival_gap_s}
    assert hand_silence_faulted(driver, {"stream_gap_max_s": send_gap_s}, position_timeout_ms=10.0) is silent


@pytest.mark.parametrize(
    ("status", "valid", "ends"),
    [
        ("completed", 0.0, "failed"),  # ran to the end on no estimate: controlled nothing
        ("stopped", 0.0, "failed"),
        ("completed", 0.01, "completed"),  # the pose arrived, if late
        ("faulted", 0.0, "faulted"),  # the fault is the news
        ("interrupted", 0.0, "interrupted"),
    ],
)
def test_a_run_ends_failed_when_its_estimate_was_never_valid(status, valid, ends):
    from primpc_drake.run.hardware_run import EXIT_CODES, estimate_check

    got, error = estimate_check(status, "driver: x" if status == "faulted" else None, valid, "lcm")
    assert got == ends
    if ends == "failed":
        assert "never valid" in error and "'lcm'" in error and EXIT_CODES[got] == 1


def test_every_driver_setting_reaches_the_driver_process(tmp_path):
    """The emulated rig's driver child gets the whole driver block: the argv the parent
    builds, parsed by the child's own parser, gives the parent's config (bus aside)."""
    import argparse

    from primpc_drake.cli.driver import add_driver_parser, allegro_config_from_args
    from primpc_drake.config.hardware import HardwareConfig
    from primpc_drake.hardware.allegro.config import AllegroDriverConfig, PdGainsConfig, SafetyConfig
    from primpc_drake.hardware.allegro.emulator_process import emulator_bus
    from primpc_drake.run.hardware_run import driver_process_argv

    driver = AllegroDriverConfig(
        gains=PdGainsConfig(kp_nm_per_rad=[1.0 + 0.1 * j for j in range(16)], kd_nms_per_rad=[0.05] * 16),
        safety=SafetyConfig(position_timeout_s=0.03, startup_timeout_s=2.0, info_timeout_s=0.2, send_retry_s=0.002),
        recv_poll_s=0.001,
    )
    url = "udpm://239.255.76.67:45999?ttl=0"
    argv = driver_process_argv(HardwareConfig(driver=driver), 44999, url, tmp_path, rt_priority=7)
    parser = argparse.ArgumentParser()
    add_driver_parser(parser.add_subparsers())
    child = allegro_config_from_args(parser.parse_args(argv[argv.index("driver") :]))
    expected = dataclasses.replace(driver, bus=emulator_bus(44999), jitter_window=child.driver.jitter_window)
    assert child.driver == expected and child.driver.gains.kp_nm_per_rad[15] == pytest.approx(2.5)
    assert (child.lcm_url, child.rt_priority) == (url, 7)
    assert child.driver.jitter_window >= driver.jitter_window  # the driver keeps every period of the run


def test_a_second_emulator_on_one_can_port_is_refused(capsys):
    from primpc_drake.hardware.allegro.emulator_process import EMULATOR_GROUP
    from primpc_drake.hardware.transport.can_buses import claim_emulated_bus

    port = next(_PORTS)
    first = claim_emulated_bus(EMULATOR_GROUP, port)  # what a running `primpc driver emulator` holds
    try:
        _one_line_error(
            capsys, ["driver", "emulator", "--can-port", str(port), "--seconds", "1"], "--can-port", "in use"
        )
    finally:
        first.close()
    claim_emulated_bus(EMULATOR_GROUP, port).close()  # released: the port is free again


@pytest.mark.slow
@pytest.mark.timeout(300)
def test_soak_runs_planner_driver_and_hand_as_processes_without_a_fault():
    """The soak's mechanics: 10 s, planner N = 350 on all cores, hand and driver as their
    own processes, roomy watchdogs (200 ms position, 500 ms HAND_INFO): no fault, and the
    driver measured its command period throughout. Whether this machine holds the 10 ms
    rule is `primpc driver soak`'s measurement (docs/hardware.md), not this test's."""
    from primpc_drake.run.hardware_run import format_soak_report, run_soak

    report = run_soak(seconds=10.0, num_samples=350, position_timeout_ms=200.0, info_timeout_ms=500.0)
    print(format_soak_report(report))
    assert report["faults"] == 0 and report["spurious_faults"] == 0, report["fault"]
    assert report["status"] == "completed"
    assert report["command_jitter_s"]["samples"] > 0.5 * 10 * 333  # periods measured, however late


@pytest.mark.slow
@pytest.mark.timeout(180)
def test_primpc_hardware_emulate_runs_the_three_processes_with_the_configs_driver_block_and_reports(capsys, tmp_path):
    kp = [2.0 + 0.1 * j for j in range(16)]  # none of them the default
    hw_yaml = tmp_path / "hw.yaml"
    hw_yaml.write_text(yaml.safe_dump({"driver": {"safety": ROOMY_SAFETY, "gains": {"kp_nm_per_rad": kp}}}))
    metrics_json = tmp_path / "metrics.json"
    code = main(["hardware", "--emulate", "--seconds", "2", "--samples", "8", "--threads", "1",
                 "--config", str(hw_yaml), "--json", str(metrics_json)])  # fmt: skip
    out = capsys.readouterr().out
    assert code == 0, out
    assert "ALLEGRO_STATUS received" in out and "exit codes {'driver': 0, 'emulator': 0}" in out
    ran_with = json.loads(metrics_json.read_text())["driver"]["driver_config"]  # the driver process's own report
    assert ran_with["gains"]["kp_nm_per_rad"] == pytest.approx(kp)
    assert ran_with["safety"]["info_timeout_s"] == ROOMY_SAFETY["info_timeout_s"]
    # The report: the status link, the tracking, the pose source, the driver's own jitter.
    for text in (
        "tracking error |q_measured - q_sent|",
        "object pose: fake mocap: fixed pose streamed over loopback UDP",
        "command period jitter",
    ):
        assert text in out, out
    # The controller ran: a valid estimate from the fake mocap stream, plans from the real-time worker.
    metrics = json.loads(metrics_json.read_text())
    assert metrics["estimate_valid_fraction"] > 0.5 and metrics["plans_published"] >= 1
    assert metrics["object_pose"]["poses_received"] > 20


@pytest.mark.slow
@pytest.mark.timeout(180)
def test_primpc_hardware_emulate_fault_from_the_command_line_stops_everything(capsys, tmp_path):
    hw_yaml = tmp_path / "hw.yaml"
    hw_yaml.write_text(yaml.safe_dump({"driver": {"safety": ROOMY_SAFETY}}))
    code = main(["hardware", "--emulate", "--seconds", "10", "--samples", "8", "--threads", "1",
                 "--config", str(hw_yaml), "--fault", "high_temperature@1"])  # fmt: skip
    out = capsys.readouterr().out
    assert code == 1, out
    assert "FAULT" in out and "high temperature" in out and "'emulator': 0" in out
