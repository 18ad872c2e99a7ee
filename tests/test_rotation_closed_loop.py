"""A short closed loop of the rotation task with the shipped primitive (issue 5's test)."""

from __future__ import annotations

import pytest

from primpc_drake.config.simulation import (
    ControllerConfig,
    LoggingConfig,
    PlannerSettings,
    SimulationConfig,
    load_simulation_config,
)
from primpc_drake.planning.optimizers import CemConfig
from primpc_drake.run.simulation_run import run_simulation

pytestmark = pytest.mark.slow  # closed loops, processes, notebooks: deselect with -m 'not slow'


def test_shipped_primitive_closed_loop_turns_the_prism_and_keeps_it_off_the_table(tmp_path):
    # The defaults (gait phase about the shipped cycle) at a small budget, 3 s.
    config = SimulationConfig(
        task="rotation",
        duration_s=3.0,
        seed=0,
        controller=ControllerConfig(
            planner=PlannerSettings(num_samples=64, optimizer=CemConfig(num_elites=10), nthread=2)
        ),
        logging=LoggingConfig(plots=False, replay=False),
    )
    result = run_simulation(config, tmp_path / "run", progress=False)
    assert result.status == "completed"
    # The run folder states the friction the twin believed (the rotation task's, x0.5).
    assert load_simulation_config(tmp_path / "run" / "config.yaml").twin.friction_scale == 0.5
    metrics = result.metrics
    assert metrics["object"]["dropped"] is False
    assert metrics["task_metrics"]["drops"] == 0
    assert metrics["task_metrics"]["palm_contact_fraction"] == 0.0
    assert metrics["commands"]["all_finite"] and metrics["commands"]["within_limits"]
    assert metrics["planner"]["plan_updates"] >= 78  # one per 38 ms over 3 s
    # Measured 134 deg (seeds 1 / 2: 139 / 147; with a nominal twin 94 / 162 / 56).
    assert metrics["task_metrics"]["max_rotation_deg"] > 45.0
