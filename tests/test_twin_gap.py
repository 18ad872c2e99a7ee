"""The twin replay gap: a twin with the plant's own settings replays a logged run exactly
(so the measure has no floor of its own), the default 10 ms twin does not."""

from __future__ import annotations

import pytest

from primpc_drake.diagrams.config import (
    ControllerConfig,
    LoggingConfig,
    PlannerSettings,
    SimulationConfig,
    TwinConfig,
)
from primpc_drake.planning.optimizers import CemConfig
from primpc_drake.sim.run import run_simulation
from primpc_drake.sim.twin_gap import twin_replay_gap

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
    exact = twin_replay_gap(rotation_run, TwinConfig(timestep_s=0.002), window_s=0.5, every_s=0.25)
    assert exact.windows == 3  # windows starting at 0, 0.25, 0.5 s fit in 1.2 s
    assert exact.twist_error_deg.max() < 1e-2 and exact.position_error_m.max() < 1e-5  # warmstart only
    default = twin_replay_gap(rotation_run, window_s=0.5, every_s=0.25)
    assert default.windows == 3 and default.position_error_m.max() > 1e-5
    summary = default.summary()
    assert summary["windows"] == 3 and summary["twist_error_deg_p90"] >= summary["twist_error_deg_median"] >= 0


def test_bad_windows_are_refused(rotation_run):
    with pytest.raises(ValueError, match="window_s and every_s must be > 0"):
        twin_replay_gap(rotation_run, window_s=0.0)
