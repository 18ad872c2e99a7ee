"""run_simulation: the run folder, and a readable log after an exception or Ctrl-C."""

from __future__ import annotations

import csv
import dataclasses
import json

import numpy as np
import pytest

from primpc_drake.config.simulation import (
    ControllerConfig,
    LoggingConfig,
    PlannerSettings,
    SimulationConfig,
    load_simulation_config,
)
from primpc_drake.diagrams.simulation import with_stated_twin
from primpc_drake.planning.optimizers import CemConfig
from primpc_drake.planning.planner import SamplingPlanner
from primpc_drake.run.run_folder import read_signals
from primpc_drake.run.simulation_run import run_simulation

pytestmark = pytest.mark.slow  # closed loops, processes, notebooks: deselect with -m 'not slow'

SMALL = SimulationConfig(
    duration_s=0.2,
    controller=ControllerConfig(planner=PlannerSettings(num_samples=16, optimizer=CemConfig(num_elites=3), nthread=2)),
)


def test_run_folder_has_signals_metrics_plots_and_replay(tmp_path):
    result = run_simulation(SMALL, tmp_path / "run", progress=False)
    out = result.out_dir
    assert result.status == "completed"
    for name in (
        "signals.npz",
        "main_signals.csv",
        "schema.json",
        "metrics.json",
        "config.yaml",
        "README.md",
        "replay.html",
        "plots/object.png",
        "plots/commands.png",
        "plots/plan_updates.png",
    ):
        assert (out / name).is_file(), name
    signals = read_signals(out)
    schema = json.loads((out / "schema.json").read_text())
    for name, (t, data) in signals.items():
        assert data.shape == (t.size, len(schema["signals"][name]["columns"])), name
    t, command = signals["command"]
    assert t.size == 67 and np.all(np.diff(t) > 0)
    with open(out / "main_signals.csv") as f:
        rows = list(csv.reader(f))
    assert rows[0][:3] == ["time_s", "object_x_m", "object_y_m"] and len(rows) == 1 + signals["true_state"][0].size
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["status"] == "completed" and metrics["simulated_s"] == pytest.approx(0.2)
    assert metrics["commands"]["within_limits"] and metrics["commands"]["all_finite"]
    assert metrics["planner"]["plan_updates"] >= 3
    assert metrics["object"]["dropped"] is False
    assert metrics["real_time_factor"] > 0
    html = (out / "replay.html").read_text()
    assert html.startswith("<!DOCTYPE html>") and "embedded-json" in html
    assert load_simulation_config(out / "config.yaml") == with_stated_twin(SMALL)  # reproducible from its folder


class _FailingPlanner(SamplingPlanner):
    """A real planner whose third update raises ``error``."""

    error: type[BaseException] = RuntimeError

    def update(self, time_s, state):
        self.count = getattr(self, "count", 0) + 1
        if self.count == 3:
            raise self.error("planner blew up")
        return super().update(time_s, state)


class _InterruptedPlanner(_FailingPlanner):
    error = KeyboardInterrupt


QUICK = dataclasses.replace(SMALL, duration_s=0.5, logging=LoggingConfig(plots=False, replay=False))


def test_an_exception_mid_run_still_leaves_a_readable_log(tmp_path):
    with pytest.raises(RuntimeError, match="planner blew up"):
        run_simulation(QUICK, tmp_path / "run", progress=False, planner_factory=_FailingPlanner)
    metrics = json.loads((tmp_path / "run" / "metrics.json").read_text())
    assert metrics["status"] == "error" and "planner blew up" in metrics["error"]
    signals = read_signals(tmp_path / "run")
    t, state = signals["true_state"]
    # The third update is due at 2 + 2 * 38 = 78 ms: everything simulated before it is there.
    assert 0.07 <= t[-1] <= 0.08 and np.all(np.isfinite(state))
    assert metrics["simulated_s"] == pytest.approx(0.078)


def test_ctrl_c_stops_the_run_and_keeps_the_log(tmp_path):
    result = run_simulation(QUICK, tmp_path / "run", progress=False, planner_factory=_InterruptedPlanner)
    assert result.status == "interrupted"
    metrics = json.loads((tmp_path / "run" / "metrics.json").read_text())
    assert metrics["status"] == "interrupted"
    assert read_signals(tmp_path / "run")["command"][0][-1] == pytest.approx(0.078)


def test_a_probe_restarts_the_twin_from_the_logged_estimate_and_the_command_in_force():
    from primpc_drake.run.run_folder import logged_twin_state
    from primpc_drake.tasks.scenes import SceneConfig, hand_scene

    twin = hand_scene(SceneConfig(), 0.01)
    rows = np.arange(3)[:, None] + np.linspace(0.0, 0.1, 1 + twin.nq + twin.nv)[None, :]
    commands = np.stack([np.full(twin.nu, 0.1 * k) for k in range(3)])
    signals = {"estimate": (np.array([0.0, 0.5, 1.0]), rows), "command": (np.array([0.0, 0.4, 0.8]), commands)}
    state, command = logged_twin_state(twin, signals, 0.5)
    np.testing.assert_array_equal(command, commands[1])  # issued at 0.4 s, still in force at 0.5 s
    assert state[0] == 0.5
    np.testing.assert_allclose(state[1 : 1 + twin.nq], rows[1, 1 : 1 + twin.nq])
    np.testing.assert_allclose(state[1 + twin.nq : 1 + twin.nq + twin.nv], rows[1, 1 + twin.nq :])
