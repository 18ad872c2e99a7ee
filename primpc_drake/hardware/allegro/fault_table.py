"""``primpc driver fault-table``: each emulator fault kind, injected into the real process
layout (``primpc driver emulator`` + ``primpc driver allegro`` as separate processes on
the cross-process CAN bus), measured: detection time (driver fault time - injection
time) and torque-off time (the emulated hand's applied torque reaching zero - injection
time), both on the host's monotonic clock, which the processes share.

This process commands the mid-range posture, swaying +-0.15 rad at 1 Hz, over LCM at
333 Hz (so the motors carry real torque, as under a planner), without pydrake.
``bus_off`` has no torque-off by construction: the hand is
unreachable and keeps its last torque; the driver's message says so and how to make it
safe (the documented safe state is the operator cutting the hand's power).
"""

from __future__ import annotations

import json
import math
import tempfile
import time

from primpc_drake.hardware.allegro.emulator_faults import FAULT_KIND_NAMES
from primpc_drake.hardware.allegro.emulator_process import EMULATOR_READY
from primpc_drake.hardware.allegro.lcm_driver import ALLEGRO_COMMAND_CHANNEL
from primpc_drake.hardware.allegro.limits import JOINT_LOWER_RAD, JOINT_UPPER_RAD
from primpc_drake.hardware.transport.addresses import check_port
from primpc_drake.hardware.transport.lcm_udp import LcmUdp
from primpc_drake.hardware.transport.processes import ProcessGroup, primpc_command

# Stated bounds (docs/hardware.md): detection, and torque off, within these after the fault.
DETECTION_BOUND_S = {
    "drop_positions": 0.010 + 0.003,  # position watchdog + one period
    "silence": 0.010 + 0.003,
    "high_temperature": 0.006 + 0.003 + 0.003,  # info poll period + answer + one period
    "internal_communication": 0.006 + 0.003 + 0.003,
    "freeze_encoders": 0.050 + 0.006,  # frozen_encoder_s + two periods (last change up to one before)
    "bus_error": 0.003,
    "bus_off": 0.010 + 0.003,  # seen as silence
}
TORQUE_OFF_BOUND_S = {kind: bound + 0.002 for kind, bound in DETECTION_BOUND_S.items() if kind != "bus_off"}


def _mid_posture_command(utime: int) -> bytes:
    from drake import lcmt_allegro_command

    msg = lcmt_allegro_command()
    msg.utime = utime
    msg.num_joints = 16
    # Mid-range posture swaying +-0.15 rad at 1 Hz: the motors always carry torque.
    sway = 0.15 * math.sin(2 * math.pi * utime * 1e-6)
    msg.joint_position = [float(v) + sway for v in 0.5 * (JOINT_LOWER_RAD + JOINT_UPPER_RAD)]
    msg.num_torques = 0
    msg.joint_torque = []
    return msg.encode()


def measure_fault(kind: str, inject_at_s: float, port: int, log_dir) -> dict:
    """One row: run emulator + driver processes with ``kind`` injected, command meanwhile."""
    group = ProcessGroup(log_dir)
    lcm_url = f"udpm://239.255.76.67:{port + 1000}?ttl=0"
    emulator_json, driver_json = log_dir / f"{kind}-emulator.json", log_dir / f"{kind}-driver.json"
    lcm = LcmUdp(lcm_url)
    try:
        emulator = group.spawn(
            f"{kind}-emulator",
            primpc_command(
                "driver", "emulator", "--can-port", str(port), "--fault", f"{kind}@{inject_at_s}",
                "--seconds", str(inject_at_s + 8.0), "--json", str(emulator_json), "--rt-priority", "50",
            ),
        )  # fmt: skip
        group.wait_for_line(emulator, EMULATOR_READY, 60.0)
        driver = group.spawn(
            f"{kind}-driver",
            primpc_command(
                "driver", "allegro", "--emulated", "--can-port", str(port), "--lcm-url", lcm_url,
                "--seconds", str(inject_at_s + 1.5), "--json", str(driver_json), "--rt-priority", "50",
            ),
        )  # fmt: skip
        deadline = time.monotonic() + inject_at_s + 6.0
        next_s = time.monotonic()
        while driver.process.poll() is None and time.monotonic() < deadline:
            lcm.publish(ALLEGRO_COMMAND_CHANNEL, _mid_posture_command(int(time.monotonic() * 1e6)))
            next_s += 0.003
            time.sleep(max(0.0, next_s - time.monotonic()))
        time.sleep(0.3)  # the emulator takes the driver's last frames
    finally:
        lcm.close()
        group.stop_all()
    row: dict = {"kind": kind}
    try:
        emu = json.loads(emulator_json.read_text())
        drv = json.loads(driver_json.read_text())
    except (OSError, ValueError) as exc:
        row["error"] = f"no report: {exc}"
        return row
    injected = [i["time_s"] for i in emu["injected"] if i["kind"] == kind]
    if not injected:
        row["error"] = (
            f"the fault was never injected (stream start {emu['stream_start_s']}); driver {drv['outcome']}: "
            f"{drv['fault']['message']}"
        )
        return row
    t0 = injected[0]
    fault = drv["fault"]
    detected = fault["message"] is not None and fault["time_s"] >= t0 - 1e-3
    # The hand's torque reaching zero because of the driver's reaction (a PD torque that
    # happens to pass through zero before the fault is seen does not count).
    offs = [t for t in emu["torque_off_s"] if detected and t >= fault["time_s"] - 1e-4]
    row.update(
        {
            "detected": detected,
            "fault_kind": fault["kind"] or None,
            "detection_s": fault["time_s"] - t0 if detected else None,
            "torque_off_s": (offs[0] - t0) if offs and detected else None,
            "torque_applied_at_exit": emu["torque_applied_at_exit"],
            "detection_bound_s": DETECTION_BOUND_S.get(kind),
            "torque_off_bound_s": TORQUE_OFF_BOUND_S.get(kind),
            "message": fault["message"],
            "pwm_limit_violations": emu["pwm_limit_violations"],
            "malformed_counted": drv["can"]["malformed_frames"],
        }
    )
    return row


def measure_fault_table(kinds=None, inject_at_s: float = 1.0, base_port: int = 43213, log_dir=None) -> list[dict]:
    import pathlib

    kinds = list(kinds or FAULT_KIND_NAMES)
    unknown = [k for k in kinds if k not in FAULT_KIND_NAMES]
    if unknown:
        raise ValueError(f"fault-table: unknown fault kind(s) {unknown}; known: {', '.join(FAULT_KIND_NAMES)}")
    if not (isinstance(inject_at_s, int | float) and math.isfinite(inject_at_s) and 0 < inject_at_s <= 60):
        raise ValueError(f"fault-table --at must be in (0, 60] s after the stream starts, got {inject_at_s!r}")
    # Two tries per kind, two ports each (bus, bus + 1), and each run's LCM 1000 ports above its bus.
    check_port(base_port, "fault-table --can-port")
    top = base_port + 4 * len(kinds) + 1000
    if top > 65535:
        raise ValueError(f"fault-table --can-port {base_port}: the table uses ports up to {top}, past 65535")
    log_dir = pathlib.Path(log_dir or tempfile.mkdtemp(prefix="primpc-faults-"))
    rows = []
    for i, kind in enumerate(kinds):
        row = measure_fault(kind, inject_at_s, base_port + 2 * i, log_dir)
        # A row out of its bounds is measured once more and the second one stands, with the
        # first named in its note: on a 2-core VM that stalls a real-time thread for up to
        # ~10 ms every few minutes (docs/hardware.md, `primpc driver floor`), one stall
        # fires the 10 ms watchdog before an injection or during the garbage row. A real
        # regression fails both times.
        if not within_bounds(row):
            first = _summary(row)
            row = measure_fault(kind, inject_at_s, base_port + 2 * i + 2 * len(kinds), log_dir)
            row["first_attempt"] = first
        rows.append(row)
    return rows


def _summary(row: dict) -> str:
    if "error" in row:
        return f"error: {row['error']}"
    detection = row.get("detection_s")
    when = "" if detection is None or not math.isfinite(detection) else f" {detection * 1e3:.1f} ms"
    return f"{row.get('fault_kind') or 'no fault'}{when}"


def format_fault_table(rows: list[dict]) -> str:
    def ms(value):
        return "-" if value is None or not math.isfinite(value) else f"{value * 1e3:.1f} ms"

    lines = [
        f"{'fault kind':<24}{'detected as':<18}{'detection':>11}{'bound':>10}{'torque off':>12}{'bound':>10}  note",
    ]
    for row in rows:
        if "error" in row:
            lines.append(f"{row['kind']:<24}ERROR: {row['error']}")
            continue
        if row["kind"] == "garbage":
            note = f"ignored, {row['malformed_counted']} malformed frames counted (not a fault)"
        elif row["kind"] == "bus_off":
            note = "hand unreachable: keeps its last torque; message says cut the 12 V supply"
        else:
            note = "" if row["detected"] else "NOT DETECTED"
        if "first_attempt" in row:
            note += f" (measured twice; first: {row['first_attempt']})"
        off = "never" if row["kind"] == "bus_off" and row["torque_applied_at_exit"] else ms(row["torque_off_s"])
        lines.append(
            f"{row['kind']:<24}{(row['fault_kind'] or '-'):<18}{ms(row['detection_s']):>11}"
            f"{ms(row['detection_bound_s']):>10}{off:>12}{ms(row['torque_off_bound_s']):>10}  {note}"
        )
    return "\n".join(lines)


def within_bounds(row: dict) -> bool:
    """Detected (or, for garbage, rightly ignored) and inside its stated bounds."""
    if "error" in row:  # nothing was measured
        return False
    if row["kind"] == "garbage":
        return not row["detected"]
    if not row["detected"] or row["detection_s"] > row["detection_bound_s"]:
        return False
    if row["kind"] == "bus_off":
        return True
    return row["torque_off_s"] is not None and row["torque_off_s"] <= row["torque_off_bound_s"]


__all__ = ["format_fault_table", "measure_fault", "measure_fault_table", "within_bounds"]
