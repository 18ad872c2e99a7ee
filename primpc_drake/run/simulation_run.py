"""``run_simulation``: the closed loop under Drake's Simulator, written to a run folder.

The simulation runs as fast as it can (simulated timing; real-time timing runs at a
target real-time rate of 1), advancing in chunks of ``chunk_s`` simulated seconds so the
progress display (``run.progress``) can show simulated time and the real-time factor.
With ``meshcat`` the live view's Stop button ends the run early (``status = "stopped"``).
Whatever happens -- the end,
Ctrl-C, an exception in a system -- the ``finally`` block stops the planner threads and
writes the run folder from what the loggers hold (they live in the Context, which
survives the exception), with ``metrics.json`` saying how the run ended. Ctrl-C returns
normally with ``status = "interrupted"``; an exception is re-raised after writing.
"""

from __future__ import annotations

import dataclasses
import pathlib
import time
import traceback

import numpy as np

from primpc_drake.config.simulation import SimulationConfig, config_as_dict, config_to_yaml, log_periods
from primpc_drake.core.paths import check_output_dir, own_output_dir
from primpc_drake.core.stop_signals import stop_signals_deferred
from primpc_drake.diagrams.simulation import SimulationDiagram, build_simulation_diagram, with_stated_twin
from primpc_drake.run.live_meshcat import record_live_tuning, stopped_by_view
from primpc_drake.run.metrics import Signals, arm_speed_metrics, compute_metrics
from primpc_drake.run.progress import SimProgress
from primpc_drake.run.run_folder import RUN_FOLDER_ENTRIES, write_metrics, write_signals


@dataclasses.dataclass
class RunResult:
    """Where the run was written and how it went."""

    out_dir: pathlib.Path
    status: str  # "completed" | "interrupted" | "error"
    simulated_s: float
    wall_s: float
    metrics: dict
    signals: Signals


def collect_signals(sim: SimulationDiagram, root_context) -> Signals:
    """(time_s (T,), data (T, n)) of every logger, copied out of the Context."""
    signals = {}
    for name, sink in sim.loggers.items():
        log = sink.FindLog(root_context)
        signals[name] = (np.array(log.sample_times(), copy=True), np.array(log.data(), copy=True).T)
    return signals


def run_simulation(
    config: SimulationConfig,
    out_dir: str | pathlib.Path,
    *,
    progress: bool = True,
    planner_factory=None,
    chunk_s: float = 0.05,
    meshcat=None,
    folder_kind: str = "run",
    extra_entries: tuple[str, ...] = (),
    describe_folder: bool = True,
) -> RunResult:
    """Simulate ``config`` and write the run folder ``out_dir`` (created if needed, once
    the diagram is built; an unwritable path fails before any work).

    ``planner_factory``: see ``build_simulation_diagram``; ``chunk_s``: simulated seconds
    between progress-bar updates (and chances to notice Ctrl-C); ``meshcat``: show the
    run live there (``run.live_meshcat``): its Stop button ends it with status
    ``"stopped"``, and the run folder's ``config.yaml`` gets the sliders' final values.
    The folder must be new, empty or an earlier run folder of ours (``core.paths.
    own_output_dir``; ``folder_kind`` "trial" with ``extra_entries`` for a campaign's
    trial); it is locked while the run writes it, and an earlier run's files are removed.
    ``describe_folder``: also write the folder's ``schema.json`` and ``README.md`` (a
    campaign's trials do not: the campaign folder describes them once).
    """
    from pydrake.systems.analysis import Simulator

    entries = RUN_FOLDER_ENTRIES + tuple(extra_entries)
    out = check_output_dir(out_dir, "run folder", folder_kind, entries=entries)
    config = with_stated_twin(config)
    # Built before the folder exists: a config the task rejects leaves nothing behind.
    sim = build_simulation_diagram(config, planner_factory=planner_factory, meshcat=meshcat)
    try:
        config_text = config_to_yaml(config)  # before the folder: a config that cannot be written leaves none
        owned = own_output_dir(out, "run folder", folder_kind, entries=entries, clear=RUN_FOLDER_ENTRIES)
        (out / "config.yaml").write_text(config_text)
    except BaseException:
        sim.close()
        raise
    simulator = Simulator(sim.diagram)
    realtime = config.controller.mpc.timing == "realtime"
    if realtime:
        simulator.set_target_realtime_rate(1.0)
    context = simulator.get_mutable_context()
    status, error, failure = "completed", None, None
    started = time.perf_counter()
    bar = None
    try:
        simulator.Initialize()
        bar = SimProgress(config.duration_s) if progress else None
        now = 0.0
        while now < config.duration_s - 1e-12:
            target = min(config.duration_s, now + chunk_s)
            stopped = stopped_by_view(sim.live_view, simulator.AdvanceTo(target))
            if bar is not None:
                bar.advance(context.get_time(), time.perf_counter() - started)
            if stopped:
                status = "stopped"
                break
            now = target
    except KeyboardInterrupt:
        status = "interrupted"
    except BaseException as exc:  # noqa: BLE001 -- written to metrics, then re-raised
        status, error, failure = "error", f"{type(exc).__name__}: {exc}", exc
    finally:
        # A second Ctrl-C or SIGTERM while the record is written is noted, not raised: the
        # folder is never left half-written.
        with stop_signals_deferred():
            wall = time.perf_counter() - started
            if bar is not None:
                bar.close()
            sim.close()
            simulated = context.get_time()
            signals = collect_signals(sim, context)
            metrics = {
                "status": status,
                "error": error,
                "task": config.task,
                "timing": config.controller.mpc.timing,
                "num_samples": config.controller.planner.num_samples,
                "seed": config.seed,
                "requested_s": config.duration_s,
                "simulated_s": simulated,
                "wall_s": wall,
                "real_time_factor": simulated / wall if wall > 0 else None,
                "planner_updates_run": sim.controller.mpc.update_count,
            }
            artifact_errors = {}
            command_names = sim.log_columns()["command"]
            low, high = sim.action_space.ctrl_low, sim.action_space.ctrl_high
            try:
                metrics.update(compute_metrics(signals, sim.plant_model, low, high))
                if sim.arm is not None and "true_state" in signals:
                    metrics["arm"] = arm_speed_metrics(sim.plant_model, *signals["true_state"], sim.arm)
                if sim.entry.metrics is not None and "true_state" in signals and signals["true_state"][0].size:
                    t, state = signals["true_state"]
                    metrics["task_metrics"] = sim.entry.metrics(
                        t, state[:, 1 : 1 + sim.plant_model.nq], sim.plant_model, config.task_options
                    )
            except Exception as exc:  # noqa: BLE001 -- a broken metric must not lose the log
                artifact_errors["metrics"] = traceback.format_exc(limit=3)
                del exc
            try:
                write_signals(
                    out,
                    signals,
                    sim.log_columns(),
                    log_periods(config),
                    sim.plant_model,
                    command_names,
                    describe=describe_folder,
                )
            except Exception:  # noqa: BLE001
                artifact_errors["signals"] = traceback.format_exc(limit=3)
            if config.logging.plots:
                try:
                    from primpc_drake.run.plots import write_plots

                    write_plots(signals, sim.plant_model, out / "plots", low, high, command_names)
                except Exception:  # noqa: BLE001
                    artifact_errors["plots"] = traceback.format_exc(limit=3)
            if config.logging.replay and "true_state" in signals and signals["true_state"][0].size:
                try:
                    from primpc_drake.run.replay import write_replay_html

                    t, state = signals["true_state"]
                    write_replay_html(
                        sim.plant_model,
                        t,
                        state[:, 1 : 1 + sim.plant_model.nq],
                        out / "replay.html",
                        config.logging.replay_fps,
                    )
                except Exception:  # noqa: BLE001
                    artifact_errors["replay"] = traceback.format_exc(limit=3)
            metrics["config"] = config_as_dict(config)
            if sim.live_view is not None:  # config.yaml and metrics say what the sliders ended at
                try:
                    record_live_tuning(sim.live_view, config, out, metrics)
                except Exception:  # noqa: BLE001
                    artifact_errors["live_tuning"] = traceback.format_exc(limit=3)
            if artifact_errors:
                metrics["artifact_errors"] = artifact_errors
            write_metrics(out, metrics)
            owned.release()
    if failure is not None:
        raise failure
    return RunResult(out, status, simulated, wall, metrics, signals)
