"""``primpc driver ...``: the hardware processes, each startable alone as on a real rig.

* ``primpc driver allegro``: the Allegro CAN driver <-> LCM (``hardware.allegro.lcm_driver``);
* ``primpc driver emulator``: the emulated hand on a cross-process CAN bus, with
  ``--fault KIND@TIME`` (``hardware.allegro.emulator_process``);
* ``primpc driver franka``: the Panda over the franky backend <-> LCM (``hardware.franka.lcm_driver``);
* ``primpc driver mocap``: motion capture -> ``OBJECT_POSE`` (``hardware.mocap.lcm_driver``);
* ``primpc driver fault-table`` / ``primpc driver soak`` / ``primpc driver floor``: the
  driver's timing measurements (``hardware.allegro.fault_table``, ``run.hardware_run.run_soak``,
  ``hardware.transport.processes.measure_wakeup_floor``: this machine's own real-time floor).

None of the driver processes imports pydrake beyond Drake's ``lcmt_*`` message classes
(and ``pydrake.common.yaml`` for ``--config``: the Allegro and mocap drivers load their
config YAML with the project's loader; flags given replace the file's values).
Every output path is checked before anything starts.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import pathlib
import sys
import threading


def _check_json(args: argparse.Namespace) -> None:
    from primpc_drake.core.paths import check_output_file

    if getattr(args, "json", None) is not None:
        check_output_file(args.json, "--json")


def _ignore_stop_signals() -> None:
    import signal

    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, signal.SIG_IGN)


def _write_json(path: str | None, data: dict) -> None:
    if path is None:
        return
    out = pathlib.Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(data, indent=2, default=str))


def _load_yaml(args: argparse.Namespace, schema: type):
    """``schema`` from ``--config`` (Drake's typed YAML loader, dotted-path errors), else its defaults."""
    from primpc_drake.core.config_yaml import load_config

    return load_config(schema, filename=args.config) if args.config else schema()


def check_address_flags(args: argparse.Namespace) -> None:
    """Every address-like flag given, by ``hardware.transport.addresses``, naming the flag (before any
    config is built or any socket opened)."""
    from primpc_drake.hardware.transport import addresses

    if getattr(args, "lcm_url", None) is not None:
        addresses.parse_lcm_url(args.lcm_url, "--lcm-url")
    if getattr(args, "can_port", None) is not None:
        addresses.check_port(args.can_port, "--can-port")
        # The emulated rig puts its LCM 1000 ports above the bus (hardware_run, fault_table).
        if args.can_port > 65535 - _LCM_PORT_OFFSET:
            raise ValueError(
                f"--can-port must be <= {65535 - _LCM_PORT_OFFSET} (the LCM port above it), got {args.can_port}"
            )
    if getattr(args, "port", None) is not None:
        addresses.check_port(args.port, "--port")
    if getattr(args, "multicast_group", None):  # "": unicast
        addresses.check_multicast_group(args.multicast_group, "--multicast-group")
    if getattr(args, "fci_ip", None) is not None:
        addresses.check_host(args.fci_ip, "--fci-ip")


_LCM_PORT_OFFSET = 1000


def _common_overrides(args: argparse.Namespace, config):
    """The flags given on the command line replace the config's values (None: not given)."""
    check_address_flags(args)
    given = {
        "lcm_url": getattr(args, "lcm_url", None),
        "duration_s": args.seconds,
        "rt_priority": getattr(args, "rt_priority", None),  # only the realtime processes take it
    }
    changes = {k: v for k, v in given.items() if v is not None}
    return dataclasses.replace(config, **changes) if changes else config


def allegro_config_from_args(args: argparse.Namespace):
    from primpc_drake.hardware.allegro.config import CanBusConfig
    from primpc_drake.hardware.allegro.emulator_process import EMULATOR_PORT, emulator_bus
    from primpc_drake.hardware.allegro.lcm_driver import AllegroLcmDriverConfig
    from primpc_drake.hardware.allegro.limits import JITTER_WINDOW_MAX

    config = _common_overrides(args, _load_yaml(args, AllegroLcmDriverConfig))
    driver = config.driver
    bus = driver.bus
    if args.emulated:
        bus = emulator_bus(args.can_port if args.can_port is not None else EMULATOR_PORT)
    elif args.can_interface is not None or args.can_channel is not None or args.can_port is not None:
        interface = args.can_interface or bus.interface
        channel = args.can_channel or bus.channel
        extra = dict(bus.extra_kwargs)
        if args.can_port is not None and interface == "udp_multicast":
            extra["port"] = args.can_port
        bus = CanBusConfig(interface=interface, channel=channel, extra_kwargs=extra)
    safety = driver.safety
    if args.position_timeout_ms is not None:
        safety = dataclasses.replace(safety, position_timeout_s=args.position_timeout_ms / 1000.0)
    if args.frozen_encoder_ms is not None:
        safety = dataclasses.replace(safety, frozen_encoder_s=args.frozen_encoder_ms / 1000.0)
    # Keep every period of the run for the jitter percentiles (333 Hz).
    seconds = config.duration_s
    window = max(driver.jitter_window, int(400 * seconds) + 1) if seconds > 0 else 1 << 18
    window = min(window, JITTER_WINDOW_MAX)  # a very long run keeps the newest periods
    driver = dataclasses.replace(driver, bus=bus, safety=safety, jitter_window=window)
    return dataclasses.replace(config, driver=driver)


def mocap_config_from_args(args: argparse.Namespace):
    from primpc_drake.hardware.mocap.lcm_driver import MocapLcmDriverConfig

    config = _common_overrides(args, _load_yaml(args, MocapLcmDriverConfig))
    mocap_changes = {
        k: v
        for k, v in {"protocol": args.protocol, "port": args.port, "rigid_body_id": args.rigid_body_id}.items()
        if v is not None
    }
    if args.multicast_group is not None:
        mocap_changes["multicast_group"] = args.multicast_group or None  # "": unicast
    changes = {k: v for k, v in {"channel": args.channel, "body_name": args.body_name}.items() if v is not None}
    if args.fake_pose is not None:
        changes["fake_pose"] = _floats(args.fake_pose, "--fake-pose")
    if mocap_changes:
        changes["mocap"] = dataclasses.replace(config.mocap, **mocap_changes)
    return dataclasses.replace(config, **changes) if changes else config


def _floats(text: str, flag: str) -> list[float]:
    try:
        return [float(v) for v in text.split(",")]
    except ValueError:
        raise ValueError(f"{flag} must be comma-separated numbers (x,y,z,qw,qx,qy,qz), got {text!r}") from None


def _allegro(args: argparse.Namespace) -> int:
    from primpc_drake.hardware.allegro.lcm_driver import AllegroLcmDriver, format_driver_report, install_stop_signals

    _check_json(args)
    config = allegro_config_from_args(args)
    process = AllegroLcmDriver(config)
    install_stop_signals(process.request_stop)
    bus = config.driver.bus
    print(
        f"allegro driver: CAN {bus.interface}:{bus.channel} <-> LCM {config.lcm_url} "
        f"({config.command_channel} in, {config.status_channel} out); Ctrl-C stops the hand",
        file=sys.stderr,
        flush=True,
    )
    report = process.run()
    _ignore_stop_signals()  # stopped already: a late Ctrl-C must not cut the report short
    print(format_driver_report(report), flush=True)
    _write_json(args.json, report)
    return 1 if report["outcome"] == "faulted" else 0


def _mocap(args: argparse.Namespace) -> int:
    from primpc_drake.hardware.allegro.lcm_driver import install_stop_signals
    from primpc_drake.hardware.mocap.lcm_driver import MOCAP_READY, run_mocap_lcm_driver

    _check_json(args)
    config = mocap_config_from_args(args)
    stop = threading.Event()
    install_stop_signals(lambda *_: stop.set())
    source = (
        "a fixed pose over loopback (emulation)"
        if config.fake_pose
        else f"{config.mocap.protocol} on port {config.mocap.port}, rigid body {config.mocap.rigid_body_id}"
    )
    print(
        f"mocap driver: {source} -> LCM {config.lcm_url} {config.channel} (lcmt_viewer_draw, body "
        f"{config.body_name!r})",
        file=sys.stderr,
        flush=True,
    )
    report = run_mocap_lcm_driver(config, stop, on_ready=lambda _: print(MOCAP_READY, file=sys.stderr, flush=True))
    _ignore_stop_signals()
    print(
        f"mocap driver: {report['published']} poses published in {report['wall_s']:.1f} s; source {report['mocap']}",
        flush=True,
    )
    _write_json(args.json, report)
    return 0


def _emulator(args: argparse.Namespace) -> int:
    from primpc_drake.hardware.allegro.emulator_process import (
        EMULATOR_READY,
        EmulatorProcessConfig,
        claimed_bus,
        emulator_bus,
        run_emulator_process,
    )
    from primpc_drake.hardware.allegro.lcm_driver import install_stop_signals

    _check_json(args)
    check_address_flags(args)
    config = EmulatorProcessConfig(
        bus=emulator_bus(args.can_port),
        faults=list(args.fault),
        duration_s=args.seconds,
        encoder_noise_counts=args.noise_counts,
        rt_priority=args.rt_priority,
    )
    stop = threading.Event()
    install_stop_signals(lambda *_: stop.set())
    with claimed_bus(config):  # a second emulator on this port stops here
        print(
            f"allegro emulator on CAN udp_multicast:{config.bus.channel} port {args.can_port}"
            + (f", faults {', '.join(config.faults)}" if config.faults else ""),
            file=sys.stderr,
            flush=True,
        )
        ready = lambda _: print(EMULATOR_READY, file=sys.stderr, flush=True)  # noqa: E731
        report = run_emulator_process(config, stop, on_ready=ready)
    _ignore_stop_signals()
    print(
        f"allegro emulator: {report['ticks']} ticks, {report['torque_frames_received']} torque frames, "
        f"{report['pwm_limit_violations']} PWM limit violations; injected {report['injected']}",
        flush=True,
    )
    _write_json(args.json, report)
    return 0


def _franka(args: argparse.Namespace) -> int:
    from primpc_drake.hardware.allegro.lcm_driver import install_stop_signals
    from primpc_drake.hardware.franka.lcm_driver import FrankaLcmDriver, FrankaLcmDriverConfig, make_backend

    _check_json(args)
    check_address_flags(args)
    config = FrankaLcmDriverConfig(
        backend=args.backend, fci_ip=args.fci_ip, lcm_url=args.lcm_url, duration_s=args.seconds
    )
    process = FrankaLcmDriver(config, make_backend(config))
    install_stop_signals(process.request_stop)
    print(f"franka driver ({config.backend}) <-> LCM {config.lcm_url}; Ctrl-C stops the arm", file=sys.stderr)
    report = process.run()
    _ignore_stop_signals()
    print(f"franka driver: {report['outcome']}; {report['commands_received']} commands", flush=True)
    if report.get("fault"):
        print(f"  FAULT: {report['fault']}", flush=True)
    _write_json(args.json, report)
    return 1 if report["outcome"] == "faulted" else 0


def _fault_table(args: argparse.Namespace) -> int:
    from primpc_drake.hardware.allegro.fault_table import format_fault_table, measure_fault_table

    _check_json(args)
    rows = measure_fault_table(kinds=args.kinds or None, inject_at_s=args.at, base_port=args.can_port)
    print(format_fault_table(rows))
    _write_json(args.json, {"rows": rows})
    return 0


def _soak(args: argparse.Namespace) -> int:
    from primpc_drake.run.hardware_run import format_soak_report, run_soak

    _check_json(args)
    report = run_soak(
        seconds=args.seconds, num_samples=args.samples, position_timeout_ms=args.position_timeout_ms, task=args.task
    )
    print(format_soak_report(report))
    _write_json(args.json, report)
    return 0 if report["faults"] == 0 else 1


def _floor(args: argparse.Namespace) -> int:
    from primpc_drake.core.machine import machine_line
    from primpc_drake.hardware.transport.processes import measure_wakeup_floor

    _check_json(args)
    if not 0 < args.seconds <= 86400:
        raise ValueError(f"--seconds must be in (0, 86400], got {args.seconds:g}")
    if not 0 <= args.rt_priority <= 99:
        raise ValueError(f"--rt-priority must be 0..99, got {args.rt_priority}")
    floor = measure_wakeup_floor(args.seconds, args.rt_priority)
    if "error" in floor:
        raise RuntimeError(f"the floor loop failed: {floor['error']}")
    print(
        f"bare SCHED_FIFO {args.rt_priority} loop, 3 ms period, no work, {args.seconds:g} s: wakes late by p99 "
        f"{floor['p99'] * 1e3:.2f} ms, max {floor['max'] * 1e3:.2f} ms over {floor['samples']} periods"
    )
    print(machine_line())
    _write_json(args.json, {**floor, "seconds": args.seconds, "rt_priority": args.rt_priority})
    return 0


def _add_common(
    parser: argparse.ArgumentParser, lcm: bool = True, yaml_schema: str | None = None, realtime: bool = False
) -> None:
    """The flags every driver process takes; with ``yaml_schema`` also ``--config`` (that
    schema's YAML), and flags left out then keep the file's values (defaults None); with
    ``realtime`` also ``--rt-priority`` (the processes with a hard period: hand and emulator)."""
    from primpc_drake.hardware.transport.lcm_udp import DEFAULT_LCM_URL

    if yaml_schema:
        parser.add_argument("--config", default=None, help=f"{yaml_schema} YAML; the flags given replace its values")
    if lcm:
        parser.add_argument(
            "--lcm-url", default=None if yaml_schema else DEFAULT_LCM_URL, help=f"LCM URL (default {DEFAULT_LCM_URL})"
        )
    seconds_help = "run this long (default 0: until Ctrl-C)"
    parser.add_argument("--seconds", type=float, default=None if yaml_schema else 0.0, help=seconds_help)
    parser.add_argument("--json", default=None, help="write the run's report as JSON to this file")
    if not realtime:
        return
    parser.add_argument(
        "--rt-priority",
        type=int,
        default=None if yaml_schema else 0,
        help="SCHED_FIFO priority 1..99 (needs root / CAP_SYS_NICE; default 0: off)",
    )


def add_driver_parser(subparsers) -> argparse.ArgumentParser:
    """Register ``primpc driver {allegro,mocap,emulator,franka,fault-table,floor,soak}``."""
    from primpc_drake.hardware.allegro.emulator_faults import FAULT_KIND_NAMES
    from primpc_drake.hardware.allegro.emulator_process import EMULATOR_PORT

    parser = subparsers.add_parser("driver", help="hardware driver processes (Allegro, emulator, Franka) over LCM")
    commands = parser.add_subparsers(dest="driver_command", required=True, metavar="DRIVER")

    allegro = commands.add_parser("allegro", help="Allegro hand: CAN <-> LCM, host PD at 333 Hz, watchdogs")
    allegro.add_argument(
        "--can-interface", default=None, help="python-can interface (pcan, socketcan, ...; default socketcan)"
    )
    allegro.add_argument("--can-channel", default=None, help="python-can channel (can0, PCAN_USBBUS1; default can0)")
    allegro.add_argument(
        "--emulated", action="store_true", help="talk to `primpc driver emulator` (udp_multicast bus on this host)"
    )
    allegro.add_argument(
        "--can-port", type=int, default=None, help=f"udp_multicast port (emulated bus; default {EMULATOR_PORT})"
    )
    allegro.add_argument("--position-timeout-ms", type=float, default=None, help="position watchdog (default 10)")
    allegro.add_argument("--frozen-encoder-ms", type=float, default=None, help="frozen-encoder bound (default 50)")
    _add_common(allegro, yaml_schema="AllegroLcmDriverConfig (hardware/allegro/lcm_driver.py)", realtime=True)
    allegro.set_defaults(func=_allegro)

    mocap = commands.add_parser("mocap", help="motion capture (NatNet / pose-over-UDP) -> LCM OBJECT_POSE")
    mocap.add_argument("--protocol", choices=["natnet", "pose_udp"], default=None, help="default natnet")
    mocap.add_argument("--port", type=int, default=None, help="UDP data port (default 1511, Motive's)")
    mocap.add_argument(
        "--multicast-group", default=None, help="multicast group (default 239.255.42.99, Motive's; '' for unicast)"
    )
    mocap.add_argument("--rigid-body-id", type=int, default=None, help="the object's rigid body id (default 1)")
    mocap.add_argument("--channel", default=None, help="LCM channel (default OBJECT_POSE)")
    mocap.add_argument("--body-name", default=None, help="link name in the message (default object)")
    mocap.add_argument(
        "--fake-pose", default=None, metavar="X,Y,Z,QW,QX,QY,QZ", help="no mocap: stream this pose (emulation)"
    )
    _add_common(mocap, yaml_schema="MocapLcmDriverConfig (hardware/mocap/lcm_driver.py)")
    mocap.set_defaults(func=_mocap)

    emulator = commands.add_parser("emulator", help="the emulated Allegro hand on a cross-process CAN bus")
    emulator.add_argument("--can-port", type=int, default=EMULATOR_PORT, help="udp_multicast port of the bus")
    emulator.add_argument(
        "--fault",
        action="append",
        default=[],
        metavar="KIND@TIME",
        help=f"inject KIND at TIME s after the stream starts; KIND: {', '.join(FAULT_KIND_NAMES)}",
    )
    emulator.add_argument("--noise-counts", type=int, default=1, help="encoder dither, +- counts (default 1)")
    _add_common(emulator, lcm=False, realtime=True)
    emulator.set_defaults(func=_emulator)

    franka = commands.add_parser("franka", help="Franka Panda: lcmt_panda_command/status over the franky backend")
    franka.add_argument("--backend", choices=["franky", "fake"], default="franky")
    franka.add_argument("--fci-ip", default="172.16.0.2")
    _add_common(franka)
    franka.set_defaults(func=_franka)

    table = commands.add_parser("fault-table", help="measure detection and torque-off time of each emulator fault")
    table.add_argument("kinds", nargs="*", help=f"fault kinds (default all): {', '.join(FAULT_KIND_NAMES)}")
    table.add_argument("--at", type=float, default=1.0, help="inject this long after the stream starts (s)")
    table.add_argument("--can-port", type=int, default=EMULATOR_PORT + 100, help="first udp_multicast port used")
    table.add_argument("--json", default=None, help="write the table as JSON to this file")
    table.set_defaults(func=_fault_table)

    floor = commands.add_parser(
        "floor", help="how late this machine wakes a bare real-time loop: the floor under any driver's jitter"
    )
    floor.add_argument("--seconds", type=float, default=60.0, help="duration (default 60)")
    floor.add_argument("--rt-priority", type=int, default=50, help="SCHED_FIFO priority (default 50; needs root)")
    floor.add_argument("--json", default=None, help="write the result as JSON to this file")
    floor.set_defaults(func=_floor)

    soak = commands.add_parser("soak", help="soak benchmark: emulated hand, planner, 10 ms watchdog")
    soak.add_argument("--seconds", type=float, default=600.0, help="duration (default 600 = 10 min)")
    soak.add_argument("--samples", type=int, default=350, help="planner samples N (default 350)")
    soak.add_argument("--position-timeout-ms", type=float, default=10.0, help="driver watchdog (default 10)")
    soak.add_argument("--task", default="hold", help="task (default hold)")
    soak.add_argument("--json", default=None, help="write the soak report as JSON to this file")
    soak.set_defaults(func=_soak)
    return parser
