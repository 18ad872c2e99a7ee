"""The twin replay gap: a twin with the plant's own settings replays a logged run exactly
(so the measure has no floor of its own), the default 10 ms twin does not; compare_twins
gives each twin's gap and step cost."""

from __future__ import annotations

import numpy as np
import pytest

from primpc_drake.config.simulation import (
    ControllerConfig,
    LoggingConfig,
    PlannerSettings,
    SimulationConfig,
    TwinConfig,
)
from primpc_drake.planning.optimizers import CemConfig
from primpc_drake.run.simulation_run import run_simulation
from primpc_drake.run.twin_gap import STAGES, compare_twins, twin_replay_gap
from primpc_drake.scenes.perturb import BASELINE_TWIN_SETTINGS

pytestmark = pytest.mark.slow  # closed loops, processes, notebooks: deselect with -m 'not slow'


@pytest.fixture(scope="module")
def rotation_run(tmp_path_factory):
    config = SimulationConfig(
        task="rotation",
        duration_s=1.2,
        controller=ControllerConfig(
            planner=PlannerSettings(num_samples=16, optimizer=CemConfig(num_elites=4), nthread=2)
        ),
        logging=LoggingConfig(plots=False, replay=False),
    )
    return run_simulation(config, tmp_path_factory.mktemp("twin") / "run", progress=False).out_dir


def test_the_plants_own_settings_replay_the_run_and_the_default_twin_does_not(rotation_run):
    plant_like = TwinConfig(timestep_s=0.002, friction_scale=1.0, **BASELINE_TWIN_SETTINGS)  # the plant's own
    exact = twin_replay_gap(rotation_run, plant_like, window_s=0.5, every_s=0.25)
    assert exact.windows == 3  # windows starting at 0, 0.25, 0.5 s fit in 1.2 s
    assert exact.twist_error_deg.max() < 1e-2 and exact.position_error_m.max() < 1e-5  # warmstart only
    default = twin_replay_gap(rotation_run, window_s=0.5, every_s=0.25)
    assert default.windows == 3 and default.position_error_m.max() > 1e-5
    summary = default.summary()
    assert summary["windows"] == 3 and summary["twist_error_deg_p90"] >= summary["twist_error_deg_median"] >= 0


def test_bad_windows_are_refused(rotation_run):
    with pytest.raises(ValueError, match="window_s and every_s must be > 0"):
        twin_replay_gap(rotation_run, window_s=0.0)


def test_compare_twins_gives_each_twins_gap_and_a_positive_cost_per_stage(rotation_run):
    twins = {
        "plant-like": TwinConfig(timestep_s=0.002, friction_scale=1.0, **BASELINE_TWIN_SETTINGS),
        "default": TwinConfig(),
    }
    results = compare_twins(rotation_run, twins, repeats=2)
    assert list(results) == ["plant-like", "default"]
    exact = results["plant-like"].gap
    assert exact.windows == 3 and exact.twist_error_deg.max() < 1e-2 and exact.timestep_s == 0.002
    alone = twin_replay_gap(rotation_run, TwinConfig())
    np.testing.assert_array_equal(results["default"].gap.twist_error_deg, alone.twist_error_deg)
    for result in results.values():
        assert set(result.stage_us) == set(STAGES) and result.stage_us["step"] > 0
        assert 0 < result.cpu_us_per_step_min <= result.cpu_us_per_step
        assert result.gap.contacts_per_step > 0  # the prism is held: contacts every step
    # One simulated second costs five times the steps at 2 ms as at 10 ms.
    assert results["plant-like"].cpu_us_per_simulated_s > results["default"].cpu_us_per_simulated_s
