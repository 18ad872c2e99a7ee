"""``--meshcat`` for ``primpc sim`` and ``primpc hardware``: the server, the Stop button, the record.

The live view itself is a system in the diagram (``systems.live_view``, wired by
``diagrams.live_view``); this module starts the Meshcat server (localhost, headless:
open the printed URL in a browser), tells the run loops when the view's Stop button
ended a run, and writes what the sliders ended at: the run folder's ``config.yaml``
gets the final values (so ``primpc sim --config RUN/config.yaml`` repeats the run with
them; the start's config is kept as ``config_initial.yaml`` when anything changed),
``metrics.json`` a ``live_tuning`` section (knobs, start and final values, and every
planner update at which they changed). ``primpc hardware`` has no run folder: its
metrics (``--json``) carry the same section and the final config.
"""

from __future__ import annotations

import dataclasses
import pathlib
import sys


def start_meshcat(port: int | None = None, *, announce: bool = True):
    """A Meshcat server on localhost (``port`` None: the first free one from 7000)."""
    from pydrake.geometry import Meshcat, MeshcatParams

    if port is not None and not (isinstance(port, int) and 1 <= port <= 65535):
        raise ValueError(f"--meshcat-port must be a TCP port 1-65535, got {port!r}")
    params = MeshcatParams()
    params.host = "localhost"
    params.port = port
    params.show_stats_plot = True
    try:
        meshcat = Meshcat(params)
    except RuntimeError as exc:
        raise RuntimeError(f"Meshcat could not start on localhost{'' if port is None else f':{port}'}: {exc}") from None
    if announce:
        print(f"live view: {meshcat.web_url()} (sliders under 'Open Controls'; Stop ends the run)", file=sys.stderr)
    return meshcat


def stopped_by_view(live_view, status) -> bool:
    """Whether ``Simulator.AdvanceTo``'s ``status`` is the live view's Stop button."""
    from pydrake.systems.analysis import SimulatorStatus

    return (
        live_view is not None
        and live_view.system is not None
        and live_view.system.stop_requested
        and status.reason() == SimulatorStatus.ReturnReason.kReachedTerminationCondition
    )


def final_config(live_view, config):
    """``config`` (a ``SimulationConfig`` or ``HardwareConfig``) with the knobs' final values."""
    tuning = live_view.tuning
    if tuning is None:
        return config
    final = live_view.final_values()
    planner = config.controller.planner
    n = int(final.get("num_samples", planner.num_samples))
    if n != planner.num_samples:
        planner = dataclasses.replace(planner, num_samples=n)
    controller = dataclasses.replace(config.controller, planner=planner)
    return dataclasses.replace(config, controller=controller, task_options=tuning.task_options(final))


def live_tuning_record(live_view) -> dict:
    """The ``live_tuning`` section of ``metrics.json``."""
    tuning = live_view.tuning
    return {
        "url": live_view.meshcat.web_url(),
        "knobs": [] if tuning is None else [k.name for k in tuning.knobs],
        "initial": {} if tuning is None else dict(tuning.initial_values),
        "final": live_view.final_values(),
        "changes": live_view.changes(),
        "stopped": bool(live_view.system is not None and live_view.system.stop_requested),
    }


def add_live_tuning(live_view, config, metrics: dict) -> object:
    """Add ``live_tuning`` and the final config (``config`` with the final values) to
    ``metrics``; returns that final config."""
    from primpc_drake.config.simulation import config_as_dict

    final = final_config(live_view, config)
    metrics["live_tuning"] = live_tuning_record(live_view)
    metrics["config"] = config_as_dict(final)
    return final


def record_live_tuning(live_view, config, out: pathlib.Path, metrics: dict) -> None:
    """:func:`add_live_tuning`, and ``out/config.yaml`` rewritten with the final values
    (the start's kept as ``config_initial.yaml``) when they differ."""
    from primpc_drake.config.simulation import config_to_yaml

    final = add_live_tuning(live_view, config, metrics)
    if final != config:
        out = pathlib.Path(out)
        (out / "config_initial.yaml").write_text(config_to_yaml(config))
        (out / "config.yaml").write_text(config_to_yaml(final))
