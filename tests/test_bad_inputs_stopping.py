"""Bad inputs of periods, rates, durations, ``--twin`` specs and the run folders
``primpc bench twin`` reads, through the real entry point (``test_bad_inputs``'s check:
one stderr line naming the field, flag or file, exit non-zero, nothing changed)."""

from __future__ import annotations

import io
import pathlib
import shutil

import numpy as np
import pytest
from test_bad_inputs import FILES, assert_clean_failure, bad, bad_files, run_bad, tree  # noqa: F401, F811

FILES_STOPPING = {
    "tiny_plant_step.yaml": "plant: {timestep_s: 1.0e-9}\n",
    "huge_plant_step.yaml": "plant: {timestep_s: 1.0}\n",
    "tiny_twin_step.yaml": "twin: {timestep_s: 1.0e-9}\n",
    "tiny_log_period.yaml": "logging: {period_s: 1.0e-9}\n",
    "huge_fps.yaml": "logging: {replay_fps: 1.0e+9}\n",
    "tiny_estimator.yaml": "controller: {estimator: {period_s: 1.0e-9}}\n",
    "tiny_source.yaml": "controller: {source: {period_s: 1.0e-9}}\n",
    "tiny_mpc_poll.yaml": "controller: {mpc: {poll_period_s: 1.0e-9}}\n",
    "tiny_encoder.yaml": "plant: {sensors: {encoder_period_s: 1.0e-9}}\n",
    "huge_mocap_period.yaml": "plant: {sensors: {mocap_period_s: 1.0e+9}}\n",
    "huge_mocap_latency.yaml": "plant: {sensors: {mocap_latency_s: 1.0e+9}}\n",
    "tiny_arm_period.yaml": "plant: {arm_impedance: {period_s: 1.0e-9}}\n",
    "huge_duration.yaml": "duration_s: 1.0e+9\n",
    "too_many_rows.yaml": "duration_s: 3000\nlogging: {period_s: 0.0002}\n",
    "huge_horizon.yaml": "controller: {planner: {horizon_s: 1.0e+6}}\n",
    "huge_chunk.yaml": "controller: {planner: {chunk_steps: 1000000000000}}\n",
    "hw_tiny_command_period.yaml": "interface: {command_period_s: 1.0e-9}\n",
    "hw_huge_fake_rate.yaml": "object_pose: {fake_rate_hz: 1.0e+9}\n",
}


def _npz(**arrays) -> bytes:
    buffer = io.BytesIO()
    np.savez(buffer, **arrays)
    return buffer.getvalue()


@pytest.fixture(scope="module")
def good_run(tmp_path_factory) -> pathlib.Path:
    """A real, short run folder of primpc sim, the template the damaged ones are made from."""
    from primpc_drake.cli import main

    out = tmp_path_factory.mktemp("good") / "run"
    argv = ["sim", "hold", "--seconds", "0.6", "--samples", "8", "--threads", "1", "--quiet", "--no-plots"]
    assert main([*argv, "--no-replay", "--out", str(out)]) == 0
    return out


def _damaged_runs(good: pathlib.Path, folder: pathlib.Path) -> None:
    """Run folders damaged the ways a disk, a user or a copy damages them."""
    with np.load(good / "signals.npz") as z:
        signals = {key: z[key] for key in z.files}

    def copy(name: str) -> pathlib.Path:
        path = folder / name
        shutil.copytree(good, path)
        return path

    copy("truncated_run").joinpath("signals.npz").write_bytes((good / "signals.npz").read_bytes()[:500])
    copy("no_signals_run").joinpath("signals.npz").unlink()
    copy("no_config_run").joinpath("config.yaml").unlink()
    no_state = {k: v for k, v in signals.items() if not k.startswith("true_state.")}
    copy("no_state_run").joinpath("signals.npz").write_bytes(_npz(**no_state))
    no_data = {k: v for k, v in signals.items() if k != "command.data"}
    copy("half_signal_run").joinpath("signals.npz").write_bytes(_npz(**no_data))
    narrow = {**signals, "true_state.data": signals["true_state.data"][:, :10]}
    copy("narrow_run").joinpath("signals.npz").write_bytes(_npz(**narrow))
    short = {**signals, "command.time_s": signals["command.time_s"][:5]}
    copy("rows_run").joinpath("signals.npz").write_bytes(_npz(**short))
    nan = {**signals, "true_state.data": np.full_like(signals["true_state.data"], np.nan)}
    copy("nan_run").joinpath("signals.npz").write_bytes(_npz(**nan))
    backwards = {**signals, "true_state.time_s": signals["true_state.time_s"][::-1].copy()}
    copy("backwards_run").joinpath("signals.npz").write_bytes(_npz(**backwards))
    text = {**signals, "command.data": signals["command.data"].astype(str)}
    copy("text_run").joinpath("signals.npz").write_bytes(_npz(**text))
    empty = {**signals, "true_state.time_s": np.zeros(0), "true_state.data": np.zeros((0, 46))}
    copy("empty_run").joinpath("signals.npz").write_bytes(_npz(**empty))
    config = (good / "config.yaml").read_text()
    copy("other_task_run").joinpath("config.yaml").write_text(config.replace("task: hold", "task: rotation"))
    copy("other_scene_run").joinpath("config.yaml").write_text(
        config.replace("object_af_m: 0.04", "object_af_m: 0.045")
    )
    copy("bad_metrics_run").joinpath("metrics.json").write_text("{not json")
    campaign = copy("campaign_run")
    (campaign / "campaign.yaml").write_text("name: x\n")
    (folder / "short_run").mkdir()
    for name in ("config.yaml", "metrics.json"):
        shutil.copy(good / name, folder / "short_run" / name)
    keep = {k: (v[:3] if v.ndim else v) for k, v in signals.items()}
    (folder / "short_run" / "signals.npz").write_bytes(_npz(**keep))


@pytest.fixture
def stopping_files(bad_files, good_run):  # noqa: F811
    for name, text in FILES_STOPPING.items():
        (bad_files / name).write_text(text)
    _damaged_runs(good_run, bad_files)
    shutil.copytree(good_run, bad_files / "good_run")
    return bad_files


BENCH = "bench twin --repeats 1 --window-s 0.2 --every-s 0.2 --no-baseline"
CATALOGUE_STOPPING = [
    # -- periods, rates, durations: each bound keeps a run finite and interruptible --------
    bad("sim-plant-step-tiny", "sim hold --config tiny_plant_step.yaml", "plant", "timestep_s", "0.0001"),
    bad("sim-plant-step-huge", "sim hold --config huge_plant_step.yaml", "plant", "timestep_s"),
    bad("sim-twin-step-tiny", "sim hold --config tiny_twin_step.yaml", "twin", "timestep_s"),
    bad("sim-log-period-tiny", "sim hold --config tiny_log_period.yaml", "LoggingConfig.period_s"),
    bad("sim-replay-fps-huge", "sim hold --config huge_fps.yaml", "replay_fps", "1000"),
    bad("sim-estimator-period", "sim hold --config tiny_estimator.yaml", "controller.estimator", "period_s"),
    bad("sim-source-period", "sim hold --config tiny_source.yaml", "controller.source", "period_s"),
    bad("sim-mpc-poll-period", "sim hold --config tiny_mpc_poll.yaml", "poll_period_s"),
    bad("sim-encoder-period", "sim hold --config tiny_encoder.yaml", "plant.sensors", "encoder_period_s"),
    bad("sim-mocap-period-huge", "sim hold --config huge_mocap_period.yaml", "mocap_period_s"),
    bad("sim-mocap-latency-huge", "sim hold --config huge_mocap_latency.yaml", "mocap_latency_s"),
    bad("sim-arm-period-tiny", "sim arm-hand --config tiny_arm_period.yaml", "arm_impedance", "period_s"),
    bad("sim-duration-huge", "sim hold --config huge_duration.yaml", "duration_s", "3600"),
    bad("sim-seconds-huge", "sim hold --seconds 1e9", "duration_s"),
    bad("sim-log-rows", "sim hold --config too_many_rows.yaml", "logging.period_s", "rows"),
    bad("sim-horizon-huge", "sim hold --config huge_horizon.yaml", "horizon_s"),
    bad("sim-chunk-huge", "sim hold --config huge_chunk.yaml", "chunk_steps"),
    bad("diagram-plant-step", "diagram --config tiny_plant_step.yaml --out d.svg", "timestep_s"),
    bad("hw-command-period", "hardware --emulate --config hw_tiny_command_period.yaml", "command_period_s"),
    bad("hw-fake-rate", "hardware --emulate --config hw_huge_fake_rate.yaml", "fake_rate_hz"),
    bad("hw-duration-huge", "hardware --emulate --seconds 1e9", "duration_s"),
    # -- bench twin: --twin specs ---------------------------------------------------------
    bad("twin-spec-no-name", f"{BENCH} good_run --twin friction_scale:0.5", "--twin"),
    bad("twin-spec-unknown", f"{BENCH} good_run --twin x=frictoin:0.5", "--twin x", "frictoin"),
    bad("twin-spec-text", f"{BENCH} good_run --twin x=friction_scale:abc", "--twin x", "friction_scale"),
    bad("twin-spec-zero", f"{BENCH} good_run --twin x=friction_scale:0", "--twin x", "friction_scale"),
    bad("twin-spec-no-value", f"{BENCH} good_run --twin x=impratio", "--twin x", "impratio"),
    bad("twin-spec-step", f"{BENCH} good_run --twin x=timestep_s:1e-9", "--twin x", "timestep_s"),
    bad("twin-spec-float-int", f"{BENCH} good_run --twin x=ls_iterations:2.5", "--twin x", "ls_iterations"),
    # -- bench twin: damaged, partial, edited and foreign run folders ---------------------
    bad("twin-run-missing", f"{BENCH} nowhere", "nowhere", "no such folder"),
    bad("twin-run-a-file", f"{BENCH} a_file", "a_file", "not a folder"),
    bad("twin-run-other-stuff", f"{BENCH} other_stuff", "other_stuff/config.yaml"),
    bad("twin-run-truncated", f"{BENCH} truncated_run", "truncated_run/signals.npz", "damaged"),
    bad("twin-run-no-signals", f"{BENCH} no_signals_run", "no_signals_run/signals.npz", "missing"),
    bad("twin-run-no-config", f"{BENCH} no_config_run", "no_config_run/config.yaml", "missing"),
    bad("twin-run-no-state", f"{BENCH} no_state_run", "no_state_run/signals.npz", "true_state"),
    bad("twin-run-half-signal", f"{BENCH} half_signal_run", "half_signal_run/signals.npz", "command"),
    bad("twin-run-narrow", f"{BENCH} narrow_run", "narrow_run/signals.npz", "true_state", "columns"),
    bad("twin-run-rows", f"{BENCH} rows_run", "rows_run/signals.npz", "command"),
    bad("twin-run-nan", f"{BENCH} nan_run", "nan_run/signals.npz", "NaN"),
    bad("twin-run-backwards", f"{BENCH} backwards_run", "backwards_run/signals.npz", "non-decreasing"),
    bad("twin-run-text", f"{BENCH} text_run", "text_run/signals.npz", "not numbers"),
    bad("twin-run-empty", f"{BENCH} empty_run", "empty_run/signals.npz", "true_state"),
    bad("twin-run-other-task", f"{BENCH} other_task_run", "other_task_run/config.yaml", "task"),
    bad("twin-run-other-scene", f"{BENCH} other_scene_run", "other_scene_run/config.yaml", "scene"),
    bad("twin-run-bad-metrics", f"{BENCH} bad_metrics_run", "bad_metrics_run/metrics.json"),
    bad("twin-run-campaign", f"{BENCH} campaign_run", "campaign_run", "campaign folder"),
    bad("twin-run-too-short", f"{BENCH} short_run", "short_run/signals.npz", "too short"),
    bad("twin-run-one-bad-of-two", f"{BENCH} good_run nan_run", "nan_run/signals.npz"),
]


@pytest.mark.parametrize("case", CATALOGUE_STOPPING, ids=lambda c: c.id)
def test_bad_stopping_input_fails_cleanly_and_leaves_nothing(case, stopping_files, capsys):
    argv = [a.replace("{d}", str(stopping_files)) for a in case.argv]
    before = tree(stopping_files)
    code, out, err = run_bad(argv, capsys)
    assert_clean_failure(code, out, err, case.says)
    assert tree(stopping_files) == before, "the failed command created or changed files"


def test_a_twin_with_a_stated_friction_runs_and_differs_from_the_default(stopping_files, capsys):
    from primpc_drake.cli import main

    argv = f"{BENCH} good_run --twin slippery=friction_scale:0.5".split()
    assert main(argv) == 0, capsys.readouterr().err
    rows = [line.split(" | ") for line in capsys.readouterr().out.splitlines() if line.startswith("| good_run")]
    assert [row[1] for row in rows] == ["default", "slippery"]
    assert rows[0][4:6] != rows[1][4:6]  # its own numbers, not the default twin's


def test_the_stopping_catalogue_files_are_not_in_the_main_one():
    assert not set(FILES_STOPPING) & set(FILES)
