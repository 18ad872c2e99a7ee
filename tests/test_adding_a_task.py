"""A task added from one file (``examples/nudge_task.py``, the one ``docs/adding_a_task.md``
walks through) is checked, built and run closed loop like the built-in ones."""

from __future__ import annotations

import os
import pathlib
import subprocess
import sys

import numpy as np
import pytest

from primpc_drake.config.simulation import ControllerConfig, LoggingConfig, PlannerSettings, SimulationConfig
from primpc_drake.planning.optimizers import CemConfig
from primpc_drake.run.run_folder import read_signals
from primpc_drake.run.simulation_run import run_simulation
from primpc_drake.tasks import registry

pytestmark = pytest.mark.slow  # closed loops, processes, notebooks: deselect with -m 'not slow'

EXAMPLE = pathlib.Path(__file__).resolve().parents[1] / "examples" / "nudge_task.py"


@pytest.fixture
def nudge():
    entry = registry.load_task_file(EXAMPLE)
    yield entry
    registry.TASKS.pop("nudge")


def test_a_task_file_registers_one_task_with_typed_options(nudge):
    assert "nudge" in registry.task_names() and nudge.options.__name__ == "NudgeOptions"
    assert registry.check_task_options("nudge", {"distance_m": 0.02}).distance_m == 0.02
    with pytest.raises(ValueError, match=r"task 'nudge'\.distance_m must be a number, got 'far'"):
        registry.check_task_options("nudge", {"distance_m": "far"})
    with pytest.raises(ValueError, match=r"NudgeOptions.distance_m must be within"):
        registry.check_task_options("nudge", {"distance_m": 0.5})


def test_the_added_task_runs_closed_loop_and_reports_its_metrics(nudge, tmp_path):
    config = SimulationConfig(
        task="nudge",
        duration_s=0.2,
        task_options={"distance_m": 0.01},
        controller=ControllerConfig(
            planner=PlannerSettings(num_samples=8, optimizer=CemConfig(num_elites=2), nthread=2)
        ),
        logging=LoggingConfig(plots=False, replay=False),
    )
    result = run_simulation(config, tmp_path / "run", progress=False)
    assert result.status == "completed" and result.metrics["planner_updates_run"] >= 4
    assert set(result.metrics["task_metrics"]) == {"moved_y_m", "final_error_m"}
    assert not result.metrics["object"]["dropped"]
    _, command = read_signals(result.out_dir)["command"]
    model = nudge.build_scene(config.scene, config.plant.timestep_s)
    low, high = model.actuator_ctrlrange.T
    assert np.all(command >= low - 1e-12) and np.all(command <= high + 1e-12)  # never outside the limits


def test_primpc_task_files_make_the_command_line_know_the_task(tmp_path):
    env = {**os.environ, "PRIMPC_TASK_FILES": str(EXAMPLE)}
    out = subprocess.run(
        [sys.executable, "-m", "primpc_drake.cli", "sim", "--help"],
        env=env,
        cwd=tmp_path,
        capture_output=True,
        text=True,
        check=True,
    ).stdout
    assert "nudge" in out
    env["PRIMPC_TASK_FILES"] = str(tmp_path / "missing.py")
    bad = subprocess.run(
        [sys.executable, "-m", "primpc_drake.cli", "sim", "--help"],
        env=env,
        cwd=tmp_path,
        capture_output=True,
        text=True,
    )
    assert (
        bad.returncode == 2
        and bad.stderr.strip() == f"primpc: error: task file {tmp_path / 'missing.py'} does not exist"
    )
