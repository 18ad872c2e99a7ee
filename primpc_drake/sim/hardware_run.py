"""Running the hardware diagram under Drake's Simulator at real-time rate 1, and what the
loop achieved (``primpc hardware``, ``cli/hardware.py``)::

    primpc hardware --emulate --seconds 3 --samples 32

Two layouts. :func:`run_hardware_processes` (the default of ``primpc hardware``): the
emulator and the Allegro driver as separate processes, the controller here on LCM
(``diagrams.hardware_lcm``); :func:`run_soak` is the soak benchmark on it. The rest of
this docstring is :func:`run_hardware` (``--in-process``), the older one-process loop:
``--emulate`` starts an ``AllegroHandEmulator`` (the MuJoCo fake hand, no object) on a
fresh python-can ``virtual`` channel, points the driver at it and replaces a ``mocap``
pose source by the fake mocap server (a fixed pose -- the twin keyframe's object pose
unless the config names one -- streamed as ``pose_udp`` datagrams over loopback, see
``diagrams/hardware.py``); ``--object-pose constant`` skips the sockets. The emulator
shares this Python process (and its GIL) with the driver thread, the planner worker and
the Simulator, so the position watchdog defaults to 50 ms under ``--emulate`` (the
driver's 10 ms otherwise; ``--position-timeout-ms``). Without ``--emulate`` the run uses
the config's CAN bus and pose source: a real hand.

After the run it prints (and with ``--json`` writes) what the loop achieved:

* command rate: targets handed to the driver per wall-clock second (nominal 333.3 Hz);
* jitter: ``|period - 3 ms|`` between consecutive commands (host clock at each
  hardware update), p50 / p99 / max, plus the gaps of >= 1.5 periods and the 3 ms
  slots they left without a command (``round(gap / 3 ms) - 1`` each; Drake's real-time
  pacing then catches up with a burst, so the mean rate stays near 333 Hz); and the
  driver loop's own torque-batch jitter (paced by the hand's position stream);
* frames lost: hand -> driver position sets that did not become a PD cycle, driver ->
  hand frames the hand never received, and position sets the diagram never saw;
* tracking error ``|q_measured - q_sent|`` (rad; the newest position set vs. the target
  sent at the same update), p50 / p99 / max / RMS over all joints, after the start-up
  ramp;
* planner updates, estimate validity, real-time lag, the driver's final state.

Exit status: 0 completed, 1 the hand faulted (the driver's message is printed) or the
run failed (the state estimate was never valid: no object pose arrived), 130 interrupted.
"""

from __future__ import annotations

import contextlib
import dataclasses
import math
import os
import time

import numpy as np

from primpc_drake.hardware.driver_status import percentile_summary
from primpc_drake.sim.live_meshcat import add_live_tuning, stopped_by_view


@dataclasses.dataclass
class HardwareRunResult:
    status: str  # "completed" | "stopped" | "faulted" | "failed" (estimate never valid) | "interrupted"
    error: str | None
    metrics: dict


def hardware_metrics(hw, root_context, wall_s: float, emulator=None) -> dict:
    """What the run achieved (module docstring), from the loggers, the hardware system's
    update times and the driver's (and emulator's) counters. Call after the driver stopped."""
    from primpc_drake.systems.allegro_hardware import HARDWARE_STATUS_FIELDS

    config = hw.config
    period = config.interface.command_period_s
    hardware = hw.hardware
    context = hardware.GetMyContextFromRoot(root_context)
    status = hardware.status_vector(context)
    simulated = root_context.get_time()

    stamps = np.asarray(hardware.update_wall_s, dtype=float)
    periods = np.diff(stamps)
    span = float(stamps[-1] - stamps[0]) if stamps.size > 1 else math.nan
    gaps = periods[periods >= 1.5 * period]
    commands = {
        "sent": int(status["targets_sent"]),
        "rejected": int(status["targets_rejected"]),
        "updates": int(stamps.size),
        "rate_hz": float((stamps.size - 1) / span) if stamps.size > 1 and span > 0 else None,
        "nominal_rate_hz": 1.0 / period,
        "mean_period_s": float(periods.mean()) if periods.size else None,
        "jitter_s": percentile_summary(np.abs(periods - period)),
        "gaps": int(gaps.size),  # periods >= 1.5 nominal
        "longest_gap_s": float(gaps.max()) if gaps.size else None,
        "slots_without_command": int(np.sum(np.round(gaps / period) - 1)),
    }

    driver_stats = hw.driver.stats()
    loop = driver_stats.command_period_jitter
    frames = {
        "driver_control_cycles": driver_stats.control_cycles,
        "driver_incomplete_cycles": driver_stats.incomplete_cycles,
        "driver_malformed_frames": driver_stats.malformed_frames,
        "driver_frames_sent": driver_stats.frames_sent,
        "driver_send_errors": driver_stats.send_errors,
    }
    if emulator is not None:
        sets_streamed = emulator.position_frames_sent // 4
        frames.update(
            {
                "hand_position_sets_streamed": sets_streamed,
                "hand_position_frames_dropped_injected": emulator.position_frames_dropped,
                "position_sets_lost": max(0, sets_streamed - driver_stats.control_cycles),
                "hand_frames_received": len(emulator.received),
                "driver_to_hand_frames_lost": max(0, driver_stats.frames_sent - len(emulator.received)),
                "hand_pwm_limit_violations": emulator.pwm_limit_violations,
            }
        )

    metrics = {
        "task": config.task,
        "timing": config.controller.mpc.timing,
        "num_samples": config.controller.planner.num_samples,
        "nthread": config.controller.planner.nthread,
        "requested_s": config.duration_s,
        "simulated_s": simulated,
        "wall_s": wall_s,
        "real_time_factor": simulated / wall_s if wall_s > 0 else None,
        "position_timeout_s": config.driver.safety.position_timeout_s,
        "commands": commands,
        "driver_loop": {
            "mean_period_s": loop.mean_period_s,
            "jitter_s": {"p50": loop.p50_s, "p99": loop.p99_s, "max": loop.max_s, "samples": loop.samples},
        },
        "frames": frames,
        "driver": {
            "state": hw.driver.status().state.value,
            "message": hw.driver.status().message,
            "state_at_end_of_run": status["driver_state"],
            "holding_updates": int(status["holding_updates"]),
            "faulted": bool(status["faulted"]),
            "fault_message": hardware.status_message(context) if status["faulted"] else None,
        },
        "object_pose": {
            "source": config.object_pose.source,
            "description": getattr(hw.pose_source, "describe", lambda: "motion capture")(),
            "pose": [float(v) for v in hw.fixed_pose] if config.object_pose.source != "mocap" else None,
        },
    }
    stats = getattr(hw.pose_source, "stats", None)
    if stats is not None:
        metrics["object_pose"]["poses_received"] = stats().poses
    streamer = getattr(hw.pose_source, "streamer", None)
    if streamer is not None:
        metrics["object_pose"]["datagrams_sent"] = streamer.sent

    if hw.loggers:
        t, sent = hw.log(root_context, "sent_command")
        _, measured = hw.log(root_context, "joint_positions")
        _, hstatus = hw.log(root_context, "hardware_status")
        ramp_end = config.interface.command_ramp_s
        window = (t >= ramp_end + 1e-9) & np.isfinite(measured[:, 0])
        error = np.abs(measured[window, 1:] - sent[window])
        metrics["tracking_error_rad"] = {
            **percentile_summary(error.ravel()),
            "rms": float(np.sqrt(np.mean(error**2))) if error.size else None,
            "from_s": ramp_end,
        }
        captures = measured[np.isfinite(measured[:, 0]), 0]
        seen = int(np.unique(captures).size)
        frames["position_sets_seen_by_diagram"] = seen
        frames["position_sets_skipped_by_diagram"] = max(0, driver_stats.control_cycles - seen)
        lag = hstatus[:, HARDWARE_STATUS_FIELDS.index("realtime_lag_s")]
        metrics["realtime_lag_s"] = percentile_summary(lag)
        _, info = hw.log(root_context, "plan_info")
        _, estimate = hw.log(root_context, "estimate")
        computed = info[np.isfinite(info[:, 3]), 3]
        metrics["planner"] = {
            "plans_published": int(info[:, 0].max()) if info.size else 0,
            "planner_updates_run": hw.controller.mpc.update_count,
            "mean_update_wall_s": float(np.unique(computed).mean()) if computed.size else None,
            "estimate_valid_fraction": float(estimate[:, 0].mean()) if estimate.size else None,
        }
    return metrics


def run_hardware(
    config,
    *,
    emulate: bool,
    chunk_s: float = 0.1,
    planner_factory=None,
    emulator_initial_q=None,
    on_started=None,
    meshcat=None,
) -> HardwareRunResult:
    """Build the hardware diagram of ``config``, run it ``config.duration_s`` at real-time
    rate 1 (against a fresh emulator when ``emulate``; ``config`` must then already be an
    ``emulation_config``) and measure it. ``on_started(hw, emulator)`` is called once the
    hardware streams (tests inject faults there). A driver fault ends the run early with
    status ``"faulted"`` and the driver's message in ``error``; ``meshcat``: the live view
    (``sim.live_meshcat``), whose Stop button ends the run with status ``"stopped"``."""
    from primpc_drake.diagrams.hardware import build_hardware_diagram, emulated_hand
    from primpc_drake.hardware.driver_status import AllegroHandFault

    status, error = "completed", None
    with contextlib.ExitStack() as stack:
        emulator = stack.enter_context(emulated_hand(config, emulator_initial_q)) if emulate else None
        hw = build_hardware_diagram(config, planner_factory=planner_factory, meshcat=meshcat)
        simulator = hw.make_simulator(1.0)
        started = time.perf_counter()
        try:
            hw.initialize(simulator)
            started = time.perf_counter()
            if on_started is not None:
                on_started(hw, emulator)
            now = 0.0
            while now < config.duration_s - 1e-12:
                target = min(config.duration_s, now + chunk_s)
                if stopped_by_view(hw.live_view, hw.advance_to(simulator, target)):
                    status = "stopped"
                    break
                now = target
        except AllegroHandFault as exc:
            status, error = "faulted", str(exc)
        except KeyboardInterrupt:
            status = "interrupted"
        finally:
            wall = time.perf_counter() - started
            hw.close()  # planner, pose source, driver: zero torque, SYSTEM_OFF
        if emulator is not None:
            time.sleep(0.02)  # let the emulator thread take the driver's last frames
        metrics = hardware_metrics(hw, simulator.get_context(), wall, emulator)
    valid = metrics.get("planner", {}).get("estimate_valid_fraction")
    status, error = estimate_check(status, error, valid, config.object_pose.source)
    metrics["status"], metrics["error"] = status, error
    if hw.live_view is not None:
        add_live_tuning(hw.live_view, config, metrics)
    return HardwareRunResult(status, error, metrics)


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


def format_report(metrics: dict, emulate: bool) -> str:
    c, f, d = metrics["commands"], metrics["frames"], metrics["driver"]
    j, loop = c["jitter_s"], metrics["driver_loop"]
    header = (
        f"primpc hardware{' --emulate' if emulate else ''}: task {metrics['task']}, MPC timing "
        f"{metrics['timing']}, N = {metrics['num_samples']}, position watchdog "
        f"{1e3 * metrics['position_timeout_s']:.0f} ms"
    )
    if c["updates"] == 0:  # never got going: the start-up error is all there is to say
        return f"{header}\nFAULT: {metrics.get('error')}"
    lines = [
        header,
        f"ran {metrics['simulated_s']:.3f} s of Drake time in {metrics['wall_s']:.3f} s wall "
        f"(real-time factor {metrics['real_time_factor'] or 0:.3f}; target 1.0)",
        f"command rate: {c['sent']} targets sent ({c['rejected']} rejected), {c['updates']} updates at "
        f"{c['rate_hz'] or 0:.1f} Hz (nominal {c['nominal_rate_hz']:.1f} Hz, mean period {_ms(c['mean_period_s'])})",
        f"jitter of the 333 Hz command period |period - 3 ms|: p50 {_ms(j['p50'])}, p99 {_ms(j['p99'])}, "
        f"max {_ms(j['max'])}; {c['gaps']} gaps >= 1.5 periods (longest {_ms(c['longest_gap_s'])}) left "
        f"{c['slots_without_command']} 3 ms slots without a command (Drake catches up after each)",
        f"driver loop (torque batches, paced by the hand): mean period {_ms(loop['mean_period_s'])}, jitter p50 "
        f"{_ms(loop['jitter_s']['p50'])}, p99 {_ms(loop['jitter_s']['p99'])}, max {_ms(loop['jitter_s']['max'])}",
    ]
    if "hand_position_sets_streamed" in f:
        lines.append(
            f"frames lost: {f['position_sets_lost']} of {f['hand_position_sets_streamed']} position sets (hand -> "
            f"driver; {f['driver_incomplete_cycles']} incomplete PD cycles), {f['driver_to_hand_frames_lost']} of "
            f"{f['driver_frames_sent']} frames driver -> hand; {f.get('position_sets_skipped_by_diagram', 'n/a')} of "
            f"{f['driver_control_cycles']} position sets never read by the diagram"
        )
    else:
        lines.append(
            f"frames: {f['driver_control_cycles']} PD cycles, {f['driver_incomplete_cycles']} incomplete, "
            f"{f['driver_malformed_frames']} malformed, {f['driver_send_errors']} send errors; "
            f"{f.get('position_sets_skipped_by_diagram', 'n/a')} position sets never read by the diagram"
        )
    if "tracking_error_rad" in metrics:
        e = metrics["tracking_error_rad"]
        fmt = lambda v: "n/a" if v is None else f"{v:.4f}"  # noqa: E731
        lines.append(
            f"tracking error |q_measured - q_sent| after the {e['from_s']:g} s ramp: p50 {fmt(e['p50'])} rad, "
            f"p99 {fmt(e['p99'])} rad, max {fmt(e['max'])} rad, rms {fmt(e['rms'])} rad "
            f"({e['samples']} joint samples)"
        )
    if "planner" in metrics:
        p, lag = metrics["planner"], metrics["realtime_lag_s"]
        valid = p["estimate_valid_fraction"]
        lines.append(
            f"planner: {p['plans_published']} plans published, mean update {_ms(p['mean_update_wall_s'])}; "
            f"estimate valid {100 * (valid or 0):.1f}% of estimator updates; real-time lag p99 "
            f"{_ms(lag['p99'])}, max {_ms(lag['max'])}"
        )
    pose = metrics["object_pose"]
    extra = f", {pose['poses_received']} poses received" if "poses_received" in pose else ""
    if "datagrams_sent" in pose:
        extra += f" of {pose['datagrams_sent']} sent"
    lines.append(f"object pose: {pose['description']}{extra}")
    lines.append(f"driver: {d['state']} ({d['message']}); {d['holding_updates']} updates found it holding")
    if metrics.get("status") == "faulted":
        lines.append(f"FAULT: {metrics['error']}")
    elif metrics.get("status") == "failed":
        lines.append(f"FAILED: {metrics['error']}")
    return "\n".join(lines)


# -- the process layout: emulator, driver and controller as separate processes ----------


DRIVER_CONFIG_FILE = "driver_config.yaml"


def check_driver_block_reaches_driver(config) -> None:
    """Without ``--emulate`` the Allegro driver is a process started by hand (``primpc
    driver allegro``): this controller cannot hand it ``config.driver``, so a driver block
    other than the defaults is refused rather than dropped."""
    from primpc_drake.hardware.allegro_config import AllegroDriverConfig

    if config.driver != AllegroDriverConfig():
        raise ValueError(
            "HardwareConfig.driver (or --position-timeout-ms): without --emulate the controller does not start the "
            "driver; put these settings in the YAML of `primpc driver allegro --config FILE` (AllegroLcmDriverConfig."
            "driver) or run --in-process"
        )


def driver_process_argv(config, port: int, lcm_url: str, log_dir, rt_priority: int) -> list[str]:
    """``primpc driver allegro`` for the emulated rig: the whole ``config.driver`` (gains,
    safety, timing) goes to it as ``--config`` (written to ``log_dir``), its bus replaced by
    the emulator's on ``port``; nothing of the driver block is left behind."""
    import pathlib

    from pydrake.common.yaml import yaml_dump_typed

    from primpc_drake.hardware.allegro_lcm_driver import AllegroLcmDriverConfig
    from primpc_drake.hardware.emulator_process import emulator_bus
    from primpc_drake.hardware.processes import primpc_command

    driver = dataclasses.replace(config.driver, bus=emulator_bus(port))
    path = pathlib.Path(log_dir) / DRIVER_CONFIG_FILE
    path.write_text(yaml_dump_typed(AllegroLcmDriverConfig(driver=driver, lcm_url=lcm_url, rt_priority=rt_priority)))
    return primpc_command(
        "driver", "allegro", "--config", str(path), "--json", str(pathlib.Path(log_dir) / "driver.json")
    )  # fmt: skip


def run_hardware_processes(
    config,
    *,
    emulate: bool,
    lcm_url: str | None = None,
    faults: tuple[str, ...] = (),
    chunk_s: float = 0.1,
    rt_priority: int = 0,
    planner_factory=None,
    log_dir=None,
    startup_wait_s: float = 10.0,
) -> HardwareRunResult:
    """The controller (this process) on LCM; with ``emulate`` it first starts
    ``primpc driver emulator`` (with ``faults``) and ``primpc driver allegro --emulated``
    (and ``primpc driver mocap --fake-pose`` when ``object_pose.source`` is ``lcm``)
    as child processes on a private CAN port and LCM URL, and stops them at the end, on
    Ctrl-C or when one exits (``hardware.processes``). Without ``emulate`` the drivers
    are expected to run already (``lcm_url``: theirs). Metrics: the controller's view
    (``diagrams.hardware_lcm.lcm_run_metrics``) plus, when it started them, the driver's
    and emulator's own reports (``driver``: command-period jitter measured in the driver)."""
    import json
    import random
    import tempfile

    from primpc_drake.core.paths import own_output_dir
    from primpc_drake.diagrams.hardware_lcm import build_lcm_hardware_diagram, lcm_run_metrics
    from primpc_drake.hardware.addresses import parse_lcm_url
    from primpc_drake.hardware.driver_status import AllegroHandFault
    from primpc_drake.hardware.emulator_process import EMULATOR_READY
    from primpc_drake.hardware.lcm_udp import DEFAULT_LCM_URL
    from primpc_drake.hardware.mocap_lcm_driver import MOCAP_READY
    from primpc_drake.hardware.processes import ProcessGroup, primpc_command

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
        hw = build_lcm_hardware_diagram(config, lcm_url=lcm_url, planner_factory=planner_factory)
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
        hw.initialize(simulator, startup_wait_s)
        started = time.perf_counter()
        now = 0.0
        while now < config.duration_s - 1e-12:
            target = min(config.duration_s, now + chunk_s)
            hw.advance_to(simulator, target)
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
        metrics.update(lcm_run_metrics(hw, simulator.get_context(), wall))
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
    return HardwareRunResult(status, error, metrics)


def format_process_report(metrics: dict) -> str:
    lines = [
        f"primpc hardware (LCM processes): task {metrics.get('task')}, N = {metrics.get('num_samples')}, "
        f"{metrics.get('status')}; Drake {metrics.get('simulated_s', 0):.2f} s in {metrics.get('wall_s', 0):.2f} s wall"
    ]
    if "status_messages" in metrics:
        age = metrics["status_age_s"]
        lines.append(
            f"controller: {metrics['status_messages']} ALLEGRO_STATUS received (age p99 {_ms(age['p99'])}, max "
            f"{_ms(age['max'])}); {metrics['plans_published']} plans; estimate valid "
            f"{100 * (metrics['estimate_valid_fraction'] or 0):.1f}%"
        )
    if "driver" in metrics:
        from primpc_drake.hardware.allegro_lcm_driver import format_driver_report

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
    from primpc_drake.bench.machine import machine_line
    from primpc_drake.diagrams.hardware import HardwareConfig, emulation_config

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
    from primpc_drake.hardware.processes import measure_wakeup_floor

    floor = measure_wakeup_floor(5.0, rt_priority)  # before: the machine's own floor, now
    result = run_hardware_processes(config, emulate=True, rt_priority=rt_priority)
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
