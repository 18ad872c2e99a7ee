"""Running the hardware diagram under Drake's Simulator at real-time rate 1, and what the
loop achieved (``primpc hardware``, ``cli/hardware.py``)::

    primpc hardware --emulate --seconds 3 --samples 32

:func:`run_hardware`: this process is the controller on LCM (``diagrams.hardware``);
with ``--emulate`` it first starts the emulated hand (``primpc driver emulator``, with
any ``--fault KIND@TIME``), the Allegro driver (``primpc driver allegro``, given the
config's whole ``driver`` block) and, for ``object_pose.source: lcm``, the mocap process
streaming the fixed pose, as child processes on a private CAN port and LCM URL, and
stops them at the end, on Ctrl-C or when one exits. Without ``--emulate`` the drivers run
already, started by hand on the rig. With a live view (``--meshcat``) its Stop button
ends the run and the metrics carry the sliders' final values.

After the run it prints (and with ``--json`` writes) what the loop achieved: the status
messages the controller received and their age, plans published, how often the state
estimate was valid, the tracking error ``|q_measured - q_sent|`` after the start-up ramp,
the object-pose source; and, when it started them, the driver's own report (its
command-period jitter, reaction latency, LCM and CAN counters, any fault) and the
emulator's. :func:`run_soak` is the soak benchmark on the same layout.

Exit status: 0 completed or stopped from the view, 1 the hand faulted (the driver's
message is printed) or the run failed (the state estimate was never valid: no object
pose arrived), 130 interrupted.
"""

from __future__ import annotations

import dataclasses
import math
import os
import time

import numpy as np

from primpc_drake.run.live_meshcat import add_live_tuning, stopped_by_view


@dataclasses.dataclass
class HardwareRunResult:
    status: str  # "completed" | "stopped" | "faulted" | "failed" (estimate never valid) | "interrupted"
    error: str | None
    metrics: dict


# ``primpc hardware``'s exit status per run status (cli/hardware.py).
EXIT_CODES = {"completed": 0, "stopped": 0, "faulted": 1, "failed": 1, "interrupted": 130}


def estimate_check(status: str, error: str | None, valid_fraction, pose_source: str) -> tuple[str, str | None]:
    """A run that went to its end with the state estimate never valid (no object pose
    ever arrived, or never with the joints) controlled nothing: status ``failed``, saying
    why. Other endings keep their status."""
    if status not in ("completed", "stopped") or valid_fraction is None or valid_fraction > 0:
        return status, error
    return "failed", (
        f"the state estimate was never valid (0% of estimator updates): no object pose arrived from the "
        f"'{pose_source}' pose source (is the mocap or `primpc driver mocap` running and tracking the object?)"
    )


def _ms(value) -> str:
    return "n/a" if value is None or not math.isfinite(value) else f"{1e3 * value:.2f} ms"


def controller_metrics(hw, root_context, wall_s: float) -> dict:
    """What the controller side saw (``hw``: the ``diagrams.hardware.HardwareDiagram`` that
    ran): Drake time vs wall, status messages, planner, tracking, the object pose."""
    simulated = root_context.get_time()
    metrics: dict = {
        "simulated_s": simulated,
        "wall_s": wall_s,
        "real_time_factor": simulated / wall_s if wall_s > 0 else None,
        "num_samples": hw.config.controller.planner.num_samples,
        "nthread": hw.config.controller.planner.nthread,
        "task": hw.config.task,
    }
    source = hw.pose_source
    if source is None:  # poses over LCM from the mocap process
        metrics["object_pose_lcm"] = hw.pose.counts(hw.pose.GetMyContextFromRoot(root_context))
    else:
        pose = {
            "source": hw.config.object_pose.source,
            "description": getattr(source, "describe", lambda: "motion capture")(),
        }
        if hasattr(source, "stats"):
            pose["poses_received"] = source.stats().poses
        metrics["object_pose"] = pose
    if hw.loggers:
        _, link = hw.log(root_context, "driver_link")
        _, info = hw.log(root_context, "plan_info")
        _, estimate = hw.log(root_context, "estimate")
        t, sent = hw.log(root_context, "sent_command")
        _, measured = hw.log(root_context, "joint_positions")
        window = (t >= hw.config.interface.command_ramp_s) & np.isfinite(measured[:, 0]) & np.all(np.isfinite(sent), 1)
        error = np.abs(measured[window, 1:] - sent[window])
        age = link[:, 0][np.isfinite(link[:, 0])]
        metrics.update(
            {
                "status_messages": int(link[-1, 1]) if link.size else 0,
                "status_age_s": {
                    "p99": float(np.percentile(age, 99)) if age.size else math.nan,
                    "max": float(age.max()) if age.size else math.nan,
                },
                "plans_published": int(info[:, 0].max()) if info.size else 0,
                "planner_updates_run": hw.controller.mpc.update_count,
                "estimate_valid_fraction": float(estimate[:, 0].mean()) if estimate.size else None,
                "tracking_error_rad": {
                    "p50": float(np.percentile(error, 50)) if error.size else None,
                    "p99": float(np.percentile(error, 99)) if error.size else None,
                    "max": float(error.max()) if error.size else None,
                },
            }
        )
    return metrics


# -- the run: emulator, driver and controller as separate processes --------------------


DRIVER_CONFIG_FILE = "driver_config.yaml"


def check_driver_block_reaches_driver(config) -> None:
    """Without ``--emulate`` the Allegro driver is a process started by hand (``primpc
    driver allegro``): this controller cannot hand it ``config.driver``, so a driver block
    other than the defaults is refused rather than dropped."""
    from primpc_drake.hardware.allegro.config import AllegroDriverConfig

    if config.driver != AllegroDriverConfig():
        raise ValueError(
            "HardwareConfig.driver (or --position-timeout-ms): without --emulate the controller does not start the "
            "driver; put these settings in the YAML of `primpc driver allegro --config FILE` (AllegroLcmDriverConfig."
            "driver)"
        )


def driver_process_argv(config, port: int, lcm_url: str, log_dir, rt_priority: int) -> list[str]:
    """``primpc driver allegro`` for the emulated rig: the whole ``config.driver`` (gains,
    safety, timing) goes to it as ``--config`` (written to ``log_dir``), its bus replaced by
    the emulator's on ``port``; nothing of the driver block is left behind."""
    import pathlib

    from pydrake.common.yaml import yaml_dump_typed

    from primpc_drake.hardware.allegro.emulator_process import emulator_bus
    from primpc_drake.hardware.allegro.lcm_driver import AllegroLcmDriverConfig
    from primpc_drake.hardware.transport.processes import primpc_command

    driver = dataclasses.replace(config.driver, bus=emulator_bus(port))
    path = pathlib.Path(log_dir) / DRIVER_CONFIG_FILE
    path.write_text(yaml_dump_typed(AllegroLcmDriverConfig(driver=driver, lcm_url=lcm_url, rt_priority=rt_priority)))
    return primpc_command(
        "driver", "allegro", "--config", str(path), "--json", str(pathlib.Path(log_dir) / "driver.json")
    )  # fmt: skip


def run_hardware(
    config,
    *,
    emulate: bool,
    lcm_url: str | None = None,
    faults: tuple[str, ...] = (),
    chunk_s: float = 0.1,
    rt_priority: int = 0,
    planner_factory=None,
    log_dir=None,
    meshcat=None,
    on_started=None,
) -> HardwareRunResult:
    """Run ``config`` (a ``HardwareConfig``; already an ``emulation_config`` when
    ``emulate``) for ``config.duration_s`` at real-time rate 1, this process the controller
    on LCM; with ``emulate`` it first starts ``primpc driver emulator`` (with ``faults``)
    and ``primpc driver allegro`` (and ``primpc driver mocap --fake-pose`` when
    ``object_pose.source`` is ``lcm``) as child processes on a private CAN port and LCM
    URL, and stops them at the end, on Ctrl-C or when one exits
    (``hardware.transport.processes``). Without ``emulate`` the drivers are expected to
    run already (``lcm_url``: theirs). ``meshcat``: the live view (``run.live_meshcat``),
    whose Stop button ends the run with status ``"stopped"``; ``on_started(hw)`` is called
    once the driver streams and the Simulator is initialized.

    Metrics: the controller's view (:func:`controller_metrics`) plus, when
    it started them, the driver's and emulator's own reports (``driver``: command-period
    jitter measured in the driver), and with a view its ``live_tuning``."""
    import json
    import random
    import tempfile

    from primpc_drake.core.paths import own_output_dir
    from primpc_drake.diagrams.hardware import build_hardware_diagram
    from primpc_drake.hardware.allegro.driver_status import AllegroHandFault
    from primpc_drake.hardware.allegro.emulator_process import EMULATOR_READY
    from primpc_drake.hardware.mocap.lcm_driver import MOCAP_READY
    from primpc_drake.hardware.transport.addresses import parse_lcm_url
    from primpc_drake.hardware.transport.lcm_udp import DEFAULT_LCM_URL
    from primpc_drake.hardware.transport.processes import ProcessGroup, primpc_command

    if lcm_url is not None:
        parse_lcm_url(lcm_url, "lcm_url")
    if not emulate:
        check_driver_block_reaches_driver(config)
    # Ours (new, empty or an earlier hardware log folder) and locked while the processes write
    # it: two runs never mix their logs.
    owned = own_output_dir(log_dir or tempfile.mkdtemp(prefix="primpc-hw-"), "hardware log folder", "hardware")
    log_dir = owned.path
    port = 43200 + random.Random(os.getpid()).randrange(700)  # private bus and LCM per run
    if lcm_url is None:
        lcm_url = f"udpm://239.255.76.67:{port + 1000}?ttl=0" if emulate else DEFAULT_LCM_URL
    group = ProcessGroup(log_dir)
    status, error = "completed", None
    metrics: dict = {}
    hw = simulator = None
    started = time.perf_counter()
    try:
        if emulate:
            emulator_argv = ["driver", "emulator", "--can-port", str(port), "--json", str(log_dir / "emulator.json")]
            for fault in faults:
                emulator_argv += ["--fault", fault]
            emulator_argv += ["--rt-priority", str(rt_priority)]
            cpus = os.cpu_count() or 1
            # Real-time processes on separate CPUs (the last ones), so they never queue behind each other.
            pin = (lambda cpu: {"PRIMPC_RT_CPU": str(cpu)}) if rt_priority > 0 and cpus >= 2 else (lambda cpu: None)
            emulator = group.spawn("emulator", primpc_command(*emulator_argv), env=pin(cpus - 1))
            group.wait_for_line(emulator, EMULATOR_READY, 60.0)
            group.spawn("driver", driver_process_argv(config, port, lcm_url, log_dir, rt_priority), env=pin(cpus - 2))
        hw = build_hardware_diagram(config, lcm_url=lcm_url, planner_factory=planner_factory, meshcat=meshcat)
        if emulate and config.object_pose.source == "lcm":
            # The mocap process streams the fixed pose through the real receive -> LCM path.
            mocap = group.spawn(
                "mocap",
                primpc_command(
                    "driver", "mocap", "--fake-pose", ",".join(repr(float(v)) for v in hw.fixed_pose),
                    "--lcm-url", lcm_url, "--channel", config.object_pose.lcm_channel,
                    "--body-name", config.object_pose.lcm_body_name, "--json", str(log_dir / "mocap.json"),
                ),
            )  # fmt: skip
            group.wait_for_line(mocap, MOCAP_READY, 30.0)
        simulator = hw.make_simulator(1.0)
        hw.initialize(simulator)
        started = time.perf_counter()
        if on_started is not None:
            on_started(hw)
        now = 0.0
        while now < config.duration_s - 1e-12:
            target = min(config.duration_s, now + chunk_s)
            if stopped_by_view(hw.live_view, hw.advance_to(simulator, target)):
                status = "stopped"
                break
            now = target
            gone = group.exited()
            if gone is not None:
                raise AllegroHandFault(
                    f"{gone.name} process exited (status {gone.process.returncode}): {gone.last_line()}"
                )
    except AllegroHandFault as exc:
        status, error = "faulted", str(exc)
    except KeyboardInterrupt:
        status = "interrupted"
    finally:
        wall = time.perf_counter() - started
        if hw is not None:
            hw.close()
        codes = group.stop_all()
        owned.release()
    if hw is not None and simulator is not None:
        metrics.update(controller_metrics(hw, simulator.get_context(), wall))
    metrics["process_exit_codes"] = codes
    metrics["log_dir"] = str(log_dir)
    for name in ("driver", "emulator", "mocap"):
        path = log_dir / f"{name}.json"
        if path.exists():
            metrics[name] = json.loads(path.read_text())
    driver = metrics.get("driver", {})
    if status == "completed" and driver.get("outcome") == "faulted":
        status, error = "faulted", f"driver: {driver['fault']['message']}"
    message = driver.get("fault", {}).get("message")
    if status == "faulted" and message and message not in (error or ""):
        error = f"{error}; driver: {message}"
    if "estimate_valid_fraction" in metrics:
        status, error = estimate_check(status, error, metrics["estimate_valid_fraction"], config.object_pose.source)
    metrics["status"], metrics["error"] = status, error
    if hw is not None and hw.live_view is not None:
        add_live_tuning(hw.live_view, config, metrics)
    return HardwareRunResult(status, error, metrics)


def format_report(metrics: dict) -> str:
    """The run's report (module docstring), one line per part."""
    lines = [
        f"primpc hardware: task {metrics.get('task')}, N = {metrics.get('num_samples')}, "
        f"{metrics.get('status')}; Drake {metrics.get('simulated_s', 0):.2f} s in {metrics.get('wall_s', 0):.2f} s wall"
    ]
    if "status_messages" in metrics:
        age = metrics["status_age_s"]
        lines.append(
            f"controller: {metrics['status_messages']} ALLEGRO_STATUS received (age p99 {_ms(age['p99'])}, max "
            f"{_ms(age['max'])}); {metrics['plans_published']} plans; estimate valid "
            f"{100 * (metrics['estimate_valid_fraction'] or 0):.1f}%"
        )
        e = metrics["tracking_error_rad"]
        fmt = lambda v: "n/a" if v is None else f"{v:.4f} rad"  # noqa: E731
        lines.append(
            f"tracking error |q_measured - q_sent| after the start-up ramp: p50 {fmt(e['p50'])}, "
            f"p99 {fmt(e['p99'])}, max {fmt(e['max'])}"
        )
    if "object_pose" in metrics:
        pose = metrics["object_pose"]
        received = f", {pose['poses_received']} poses received" if "poses_received" in pose else ""
        lines.append(f"object pose: {pose['description']}{received}")
    if "driver" in metrics:
        from primpc_drake.hardware.allegro.lcm_driver import format_driver_report

        lines.append(format_driver_report(metrics["driver"]))
    if "emulator" in metrics:
        e = metrics["emulator"]
        lines.append(
            f"emulator: {e['ticks']} ticks, {e['pwm_limit_violations']} PWM limit violations, injected "
            f"{[i['kind'] for i in e['injected']]}"
        )
    if "object_pose_lcm" in metrics:
        published = metrics.get("mocap", {}).get("published", "?")
        taken = metrics["object_pose_lcm"]
        lines.append(
            f"object pose over LCM: {published} published by the mocap process, {taken['poses']} taken by the "
            f"controller ({taken['without_body']} without the body)"
        )
    lines.append(f"processes: exit codes {metrics.get('process_exit_codes')}; logs in {metrics.get('log_dir')}")
    if metrics.get("error"):
        lines.append(f"{'FAILED' if metrics.get('status') == 'failed' else 'FAULT'}: {metrics['error']}")
    return "\n".join(lines)


# -- the soak benchmark --------------------------------------------------------

SOAK_TARGETS = {"spurious_faults": 0, "command_jitter_p99_s": 0.001, "command_jitter_max_s": 0.003}


def hand_silence_s(driver_report: dict, emulator_report: dict) -> float:
    """The emulated hand's longest silence: the longer of its own send gap
    (``stream_gap_max_s``, its clock after each stream) and the gap between one finger's
    frames by the bus's receive stamps at the driver (``position_arrival_gap_max_s``): a
    stall between the hand's send and its own clock reading is seen only by the second."""
    return max(emulator_report.get("stream_gap_max_s", 0.0), driver_report.get("position_arrival_gap_max_s", 0.0))


def hand_silence_faulted(driver_report: dict, emulator_report: dict, position_timeout_ms: float) -> bool:
    """Whether the driver stopped on its position watchdog because the emulated hand really
    went silent past it (:func:`hand_silence_s`): the driver was right to stop, so the
    fault is not spurious."""
    watchdog = (driver_report.get("fault") or {}).get("kind") == "position_timeout"
    return watchdog and hand_silence_s(driver_report, emulator_report) * 1e3 > position_timeout_ms


def run_soak(
    seconds: float = 600.0,
    num_samples: int = 350,
    position_timeout_ms: float = 10.0,
    task: str = "hold",
    rt_priority: int = 50,
    info_timeout_ms: float | None = None,
) -> dict:
    """The soak: emulated hand, driver and controller as separate processes, the planner
    at ``num_samples`` on all cores (real-time MPC), the driver's ``position_timeout_ms``
    watchdog (and ``info_timeout_ms`` HAND_INFO watchdog; None: the driver's default), for
    ``seconds``; no fault injected, so any fault is spurious. The jitter is the driver
    process's own measurement of its command (torque batch) period."""
    from primpc_drake.config.hardware import HardwareConfig, emulation_config
    from primpc_drake.core.machine import machine_line

    # The emulated rig's object pose (the fake mocap stream), as `primpc hardware --emulate`.
    config = emulation_config(HardwareConfig(task=task, duration_s=seconds))
    planner = dataclasses.replace(config.controller.planner, num_samples=num_samples)
    safety = dataclasses.replace(config.driver.safety, position_timeout_s=position_timeout_ms / 1000.0)
    if info_timeout_ms is not None:
        safety = dataclasses.replace(safety, info_timeout_s=info_timeout_ms / 1000.0)
    config = dataclasses.replace(
        config,
        controller=dataclasses.replace(config.controller, planner=planner),
        driver=dataclasses.replace(config.driver, safety=safety),
    )
    from primpc_drake.hardware.transport.processes import measure_wakeup_floor

    floor = measure_wakeup_floor(5.0, rt_priority)  # before: the machine's own floor, now
    result = run_hardware(config, emulate=True, rt_priority=rt_priority)
    metrics = result.metrics
    driver = metrics.get("driver", {})
    jitter = driver.get("command_period_jitter_s", {})
    emulator = metrics.get("emulator", {})
    hand_gap_s = emulator.get("stream_gap_max_s", 0.0)
    arrival_gap_s = driver.get("position_arrival_gap_max_s", 0.0)
    faulted = result.status != "completed"
    hand_went_silent = faulted and hand_silence_faulted(driver, emulator, position_timeout_ms)
    return {
        "machine": machine_line(),
        "load_average": os.getloadavg(),
        "seconds": seconds,
        "num_samples": num_samples,
        "nthread": config.controller.planner.nthread or os.cpu_count(),
        "position_timeout_ms": position_timeout_ms,
        "rt_priority": rt_priority,
        "status": result.status,
        "faults": int(faulted),
        "spurious_faults": int(faulted and not hand_went_silent),
        "hand_went_silent": hand_went_silent,
        "hand_stream_gap_max_s": hand_gap_s,
        "position_arrival_gap_max_s": arrival_gap_s,
        "fault": result.error,
        "scheduling": {name: metrics.get(name, {}).get("scheduling") for name in ("driver", "emulator")},
        "command_jitter_s": jitter,
        "reaction_latency_s": driver.get("reaction_latency_s"),
        "emulator_tick_lateness_s": emulator.get("tick_lateness_s"),
        "machine_wakeup_floor_s": floor,
        "targets": SOAK_TARGETS,
        "metrics": metrics,
    }


def format_soak_report(report: dict) -> str:
    j = report["command_jitter_s"] or {}
    r = report["reaction_latency_s"] or {}
    e = report["emulator_tick_lateness_s"] or {}
    floor = report["machine_wakeup_floor_s"]
    load = ", ".join(f"{v:.1f}" for v in report["load_average"])
    silence = (
        f"not spurious: the emulated hand went silent (its own longest send gap "
        f"{_ms(report['hand_stream_gap_max_s'])}, one finger's longest gap by the bus's receive stamps "
        f"{_ms(report['position_arrival_gap_max_s'])}; watchdog {report['position_timeout_ms']:g} ms: the "
        f"machine held it off), and the driver stopped as it must: {report['fault']}"
    )
    return "\n".join(
        [
            f"soak: {report['seconds']:g} s, emulated hand, planner N = {report['num_samples']} on "
            f"{report['nthread']} threads, watchdog {report['position_timeout_ms']:g} ms, drivers at SCHED_FIFO "
            f"{report['rt_priority']}: {report['status']}",
            f"spurious faults: {report['spurious_faults']} (target 0)"
            + (f": {report['fault']}" if report["spurious_faults"] else ""),
            *([silence] if report["hand_went_silent"] else []),
            f"driver command period jitter (measured in the driver process): p50 {_ms(j.get('p50'))}, p99 "
            f"{_ms(j.get('p99'))} (target <= 1 ms), max {_ms(j.get('max'))} (target <= 3 ms), "
            f"{j.get('samples', 0)} periods, {j.get('over_3ms', 'n/a')} of them off by > 3 ms",
            f"  of which the driver's own reaction (position set in -> torques out): p99 {_ms(r.get('p99'))}, "
            f"max {_ms(r.get('max'))}; the emulated hand's stream lateness: p99 {_ms(e.get('p99'))}, "
            f"max {_ms(e.get('max'))}",
            "scheduling: " + "; ".join(f"{name} {how}" for name, how in report["scheduling"].items()),
            f"machine floor: a bare SCHED_FIFO 3 ms loop (no work) wakes late by p99 "
            f"{_ms(floor.get('p99'))}, max {_ms(floor.get('max'))}",
            f"{report['machine']}; load average {load} (shared machine)",
        ]
    )
