"""The process layout: ``primpc driver emulator`` and ``primpc driver allegro`` as
separate processes on the cross-process CAN bus (python-can ``udp_multicast``), LCM to
this test; the command line's bad inputs; and (slow) the fault table and the 20 s soak."""

import itertools
import json
import os
import time

import numpy as np
import pytest
from drake import lcmt_allegro_command, lcmt_allegro_status

from primpc_drake.cli import main
from primpc_drake.hardware.emulator_faults import FAULT_KIND_NAMES
from primpc_drake.hardware.emulator_process import EMULATOR_READY
from primpc_drake.hardware.lcm_udp import LcmUdp
from primpc_drake.hardware.processes import ProcessGroup, primpc_command

_PORTS = itertools.count(43600 + 20 * (os.getpid() % 10), 2)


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
                    "--position-timeout-ms", "50", "--json", str(tmp_path / "driver.json"),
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
    _one_line_error(capsys, ["driver", "allegro", "--emulated", "--lcm-url", "tcp://x:1"], "lcm_url")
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
    _one_line_error(capsys, ["hardware", "--emulate", "--meshcat"], "--meshcat", "--in-process")
    assert list(tmp_path.iterdir()) == []


@pytest.mark.slow
@pytest.mark.timeout(600)
def test_fault_table_every_kind_detected_and_torque_off_within_its_bound(tmp_path):
    from primpc_drake.hardware.fault_table import format_fault_table, measure_fault_table, within_bounds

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
    from primpc_drake.sim.hardware_run import hand_silence_faulted

    driver = {"fault": {"kind": fault_kind, "message": "..."}, "position_arrival_gap_max_s": arrival_gap_s}
    assert hand_silence_faulted(driver, {"stream_gap_max_s": send_gap_s}, position_timeout_ms=10.0) is silent


@pytest.mark.slow
@pytest.mark.timeout(300)
def test_soak_20_s_planner_n350_10ms_watchdog_no_spurious_fault():
    """A shared CI machine can hold off even the emulated hand's real-time thread past the
    10 ms watchdog; the driver must then stop (a real silence), and the soak is rerun. A
    fault while the hand kept streaming fails at once; so do four silences in a row."""
    from primpc_drake.sim.hardware_run import format_soak_report, run_soak

    for _ in range(4):
        report = run_soak(seconds=20.0, num_samples=350, position_timeout_ms=10.0)
        print(format_soak_report(report))
        assert report["spurious_faults"] == 0, report["fault"]
        if report["faults"] == 0:
            break
        assert report["hand_went_silent"]
    assert report["faults"] == 0, "the emulated hand stalled past the watchdog in four soaks: " + report["fault"]
    assert report["command_jitter_s"]["samples"] > 0.9 * 20 * 333


@pytest.mark.slow
@pytest.mark.timeout(180)
def test_primpc_hardware_emulate_runs_the_three_processes_and_stops_them(capsys):
    code = main(["hardware", "--emulate", "--seconds", "2", "--samples", "8", "--threads", "1",
                 "--position-timeout-ms", "50"])  # fmt: skip
    out = capsys.readouterr().out
    assert code == 0, out
    assert "ALLEGRO_STATUS received" in out and "exit codes {'driver': 0, 'emulator': 0}" in out


@pytest.mark.slow
@pytest.mark.timeout(180)
def test_primpc_hardware_emulate_fault_from_the_command_line_stops_everything(capsys):
    code = main(["hardware", "--emulate", "--seconds", "10", "--samples", "8", "--threads", "1",
                 "--position-timeout-ms", "50", "--fault", "high_temperature@1"])  # fmt: skip
    out = capsys.readouterr().out
    assert code == 1, out
    assert "FAULT" in out and "high temperature" in out and "'emulator': 0" in out
