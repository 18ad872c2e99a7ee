"""The live Meshcat view: sliders retune the next planner update, Stop ends a run, and
the run folder's config gets the final values (simulated and real-time timing; the hardware
run's view is tested with the hardware diagram)."""

from __future__ import annotations

import dataclasses
import json

import msgpack
import numpy as np
import pytest
from pydrake.geometry import Meshcat
from pydrake.systems.analysis import Simulator

from primpc_drake.config.simulation import (
    ControllerConfig,
    LoggingConfig,
    PlannerSettings,
    SimulationConfig,
    load_simulation_config,
)
from primpc_drake.diagrams.simulation import build_simulation_diagram, with_stated_twin
from primpc_drake.planning.optimizers import CemConfig
from primpc_drake.planning.planner import SamplingPlanner
from primpc_drake.run.simulation_run import run_simulation
from primpc_drake.systems.live_view import RTF_SLIDER, SIM_TIME_SLIDER, STOP_BUTTON
from primpc_drake.systems.sampling_mpc import SamplingMpcConfig
from primpc_drake.tasks.registry import get_task
from primpc_drake.tasks.tunable import TaskTuning

pytestmark = pytest.mark.slow  # closed loops, processes, notebooks: deselect with -m 'not slow'

TINY = PlannerSettings(num_samples=8, optimizer=CemConfig(num_elites=2), nthread=1)
ROTATION = SimulationConfig(
    task="rotation",
    duration_s=0.3,
    controller=ControllerConfig(planner=TINY),
    logging=LoggingConfig(plots=False, replay=False),
)
# Simulated timing: an update every 38 ms from 2 ms.
UPDATES_S = [0.002 + 0.038 * k for k in range(6)]


@pytest.fixture(scope="module")
def meshcat():
    return Meshcat()


def residual_explore_floors(space) -> np.ndarray:
    return space.floors()[0][-16:]  # the gait-phase latent ends with the 16 joint residuals


def test_the_knobs_are_n_and_the_weights_and_floors_the_running_task_uses():
    def names(task, options):
        entry = get_task(task)
        model = entry.build_scene(ROTATION.scene, ROTATION.twin.timestep_s)
        made_task, space = entry.make(model, options)
        return [k.name for k in TaskTuning(entry, model, options, 8, made_task, space).knobs]

    assert names("rotation", {}) == [
        "num_samples",
        "w_pos",
        "w_par",
        "w_perp",
        "residual_explore_rad",
        "residual_refine_rad",
        "coef_explore_scale",
        "coef_refine_scale",
        "phase_explore_rad",
        "phase_refine_rad",
    ]
    # Joint space has no coefficients and no phase.
    assert names("rotation", {"action_space": "joint"}) == [
        "num_samples",
        "w_pos",
        "w_par",
        "w_perp",
        "residual_explore_rad",
        "residual_refine_rad",
    ]
    assert names("hold", {}) == ["num_samples", "w_pos", "w_rot", "sigma_explore_rad", "sigma_refine_rad"]


def test_a_slider_set_from_the_test_is_used_by_the_next_planner_update(meshcat):
    sim = build_simulation_diagram(ROTATION, meshcat=meshcat)
    try:
        simulator = Simulator(sim.diagram)
        simulator.Initialize()
        simulator.AdvanceTo(0.1)
        meshcat.SetSliderValue("num_samples", 12)
        meshcat.SetSliderValue("w_pos", 50000.0)
        meshcat.SetSliderValue("residual_explore_rad", 0.7)
        simulator.AdvanceTo(0.2)
        history = sim.live_view.planner.history
        inner = sim.live_view.planner.inner
    finally:
        sim.close()
    assert [r.time_s for r in history] == pytest.approx(UPDATES_S)
    before, after = history[:3], history[3:]  # the slider moved at 0.1 s, between 0.078 and 0.116
    assert [r.num_samples for r in before] == [8, 8, 8] and [r.num_samples for r in after] == [12, 12, 12]
    assert [r.task_config.w_pos for r in before] == [1e5] * 3 and [r.task_config.w_pos for r in after] == [5e4] * 3
    for r in before:
        np.testing.assert_array_equal(residual_explore_floors(r.action_space), np.full(16, 1.0))
    for r in after:
        np.testing.assert_array_equal(residual_explore_floors(r.action_space), np.full(16, 0.7))
    # The planner itself ran 12 rollouts, and the task it scores with has the new weight.
    assert inner.last_costs.shape == (12,) and inner.last_stats.steps_budget == 12 * inner.horizon_steps
    assert sim.task.config.w_pos == 5e4 and sim.task.config.w_perp == 100.0
    assert sim.live_view.changes() == [
        {"time_s": pytest.approx(0.116), "num_samples": 12.0, "w_pos": 5e4, "residual_explore_rad": 0.7}
    ]
    # What the view shows: the scene, the best rollout's object path, the time read-out.
    assert meshcat.GetSliderValue(SIM_TIME_SLIDER) == pytest.approx(0.2)
    assert meshcat.GetSliderValue(RTF_SLIDER) > 0
    assert meshcat.HasPath("/primpc_live/scene") and meshcat.HasPath("/primpc_live/prediction")
    path = sim.live_view.planner.prediction().object_position_m
    assert path.shape == (inner.horizon_steps + 1, 3) and np.all(np.isfinite(path))


def test_a_value_the_task_refuses_moves_its_slider_back(meshcat, capsys):
    sim = build_simulation_diagram(ROTATION, meshcat=meshcat)
    try:
        simulator = Simulator(sim.diagram)
        simulator.Initialize()
        simulator.AdvanceTo(0.05)
        meshcat.SetSliderValue("residual_explore_rad", 0.05)  # below the refine floor, 0.1
        simulator.AdvanceTo(0.1)
        history = sim.live_view.planner.history
    finally:
        sim.close()
    assert meshcat.GetSliderValue("residual_explore_rad") == pytest.approx(1.0)
    assert "residual_explore_rad" in sim.live_view.system.last_error
    assert "moved ['residual_explore_rad'] back" in capsys.readouterr().err
    for r in history:
        np.testing.assert_array_equal(residual_explore_floors(r.action_space), np.full(16, 1.0))


class _ClicksAt:
    """A SamplingPlanner that, in its update at ``slider_s``, moves the N slider to 10 and,
    at ``stop_s``, clicks Stop -- as a user in the browser would, mid-run."""

    def __init__(self, meshcat, slider_s, stop_s, *args):
        self._meshcat, self._slider_s, self._stop_s = meshcat, slider_s, stop_s
        self._inner = SamplingPlanner(*args)

    def update(self, time_s, state):
        if abs(time_s - self._slider_s) < 1e-9:
            self._meshcat.SetSliderValue("num_samples", 10)
            self._meshcat.SetSliderValue("w_perp", 50.0)
        if abs(time_s - self._stop_s) < 1e-9:
            self._meshcat._InjectWebsocketMessage(msgpack.packb({"type": "button", "name": STOP_BUTTON}))
        return self._inner.update(time_s, state)

    def __getattr__(self, name):
        return getattr(self._inner, name)


def test_stop_ends_the_run_and_config_yaml_repeats_it_with_the_final_values(meshcat, tmp_path):
    factory = lambda *args: _ClicksAt(meshcat, UPDATES_S[1], UPDATES_S[2], *args)  # noqa: E731
    result = run_simulation(ROTATION, tmp_path / "run", progress=False, planner_factory=factory, meshcat=meshcat)
    # Stop clicked during the update at 0.078 s: the next drawing (every 1/30 s) ends the run.
    assert result.status == "stopped" and result.simulated_s == pytest.approx(0.1)
    metrics = json.loads((tmp_path / "run" / "metrics.json").read_text())
    assert metrics["status"] == "stopped" and metrics["live_tuning"]["stopped"] is True
    # Moved during the update at 0.040 s, read before the one at 0.078 s, which used them.
    assert metrics["live_tuning"]["changes"] == [{"time_s": pytest.approx(0.078), "num_samples": 10.0, "w_perp": 50.0}]
    final = load_simulation_config(tmp_path / "run" / "config.yaml")
    assert final.controller.planner.num_samples == 10 and final.controller.planner.optimizer.num_elites == 2
    assert dict(final.task_options) == {"w_perp": 50.0}
    assert load_simulation_config(tmp_path / "run" / "config_initial.yaml") == with_stated_twin(ROTATION)
    assert final == dataclasses.replace(
        with_stated_twin(ROTATION),
        task_options={"w_perp": 50.0},
        controller=dataclasses.replace(ROTATION.controller, planner=dataclasses.replace(TINY, num_samples=10)),
    )
    assert metrics["config"]["controller"]["planner"]["num_samples"] == 10


def test_realtime_timing_takes_a_slider_at_the_first_update_planned_after_it(meshcat):
    config = dataclasses.replace(
        ROTATION, controller=dataclasses.replace(ROTATION.controller, mpc=SamplingMpcConfig(timing="realtime"))
    )
    sim = build_simulation_diagram(config, meshcat=meshcat)
    try:
        simulator = Simulator(sim.diagram)
        simulator.set_target_realtime_rate(1.0)
        simulator.Initialize()
        simulator.AdvanceTo(0.15)  # no MPC poll at 0.15 s (they are at 2 ms + k 3 ms)
        meshcat.SetSliderValue("num_samples", 10)
        simulator.AdvanceTo(0.5)
        sim.controller.mpc.wait_for_worker()
        history = sim.live_view.planner.history
    finally:
        sim.close()
    # An update planned from a state after 0.15 s was submitted after the sliders were read.
    later = [r.num_samples for r in history if r.time_s > 0.15]
    assert history[0].num_samples == 8 and later and set(later) == {10}


def test_timing_off_shows_the_plant_without_sliders(meshcat):
    config = dataclasses.replace(
        ROTATION, task="hold", controller=dataclasses.replace(ROTATION.controller, mpc=SamplingMpcConfig(timing="off"))
    )
    sim = build_simulation_diagram(config, meshcat=meshcat)
    try:
        simulator = Simulator(sim.diagram)
        simulator.Initialize()
        simulator.AdvanceTo(0.1)
    finally:
        sim.close()
    assert sim.live_view.tuning is None and sim.live_view.planner is None
    assert sorted(meshcat.GetSliderNames()) == sorted([SIM_TIME_SLIDER, RTF_SLIDER])
    assert meshcat.GetButtonNames() == [STOP_BUTTON]
    assert meshcat.GetSliderValue(SIM_TIME_SLIDER) == pytest.approx(0.1)


def test_primpc_sim_meshcat_runs_and_bad_ports_get_one_line_errors(tmp_path, capsys):
    from primpc_drake.cli import main

    args = [
        "sim",
        "hold",
        "--seconds",
        "0.1",
        "--samples",
        "8",
        "--threads",
        "1",
        "--quiet",
        "--no-replay",
        "--no-plots",
        "--meshcat",
    ]
    assert main(args + ["--out", str(tmp_path / "run")]) == 0
    err = capsys.readouterr().err
    assert "live view: http://localhost:" in err
    tuning = json.loads((tmp_path / "run" / "metrics.json").read_text())["live_tuning"]
    assert tuning["knobs"] == ["num_samples", "w_pos", "w_rot", "sigma_explore_rad", "sigma_refine_rad"]
    assert tuning["changes"] == [] and tuning["final"] == tuning["initial"] and tuning["stopped"] is False
    assert not (tmp_path / "run" / "config_initial.yaml").exists()  # nothing moved: config.yaml is the start's

    assert main(args + ["--meshcat-port", "70000", "--out", str(tmp_path / "bad")]) == 2
    assert capsys.readouterr().err.strip() == "primpc: error: --meshcat-port must be a TCP port 1-65535, got 70000"
    taken = Meshcat()
    port = taken.port()
    assert main(args + ["--meshcat-port", str(port), "--out", str(tmp_path / "taken")]) == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert (
        lines[-1]
        == f"primpc: error: Meshcat could not start on localhost:{port}: Meshcat failed to open a websocket port."
        and not (tmp_path / "taken").exists()
    )
