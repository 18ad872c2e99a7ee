"""The progress display: plain lines every few percent on a log, one bar on a terminal."""

from __future__ import annotations

import io

import pytest

from primpc_drake.config.simulation import ControllerConfig, LoggingConfig, SimulationConfig
from primpc_drake.run.progress import SimProgress
from primpc_drake.run.simulation_run import run_simulation
from primpc_drake.systems.sampling_mpc import SamplingMpcConfig


def test_on_a_log_it_prints_one_line_each_time_another_step_of_percent_is_done():
    log = io.StringIO()
    progress = SimProgress(1.0, log, every_percent=25)
    assert not progress.terminal
    for k in range(1, 21):  # 0.05 s chunks at half real time
        progress.advance(0.05 * k, 0.1 * k)
    progress.close()
    assert log.getvalue().splitlines() == [
        "sim 0.25/1.00 s (25%), wall 0.5 s, rtf 0.50",
        "sim 0.50/1.00 s (50%), wall 1.0 s, rtf 0.50",
        "sim 0.75/1.00 s (75%), wall 1.5 s, rtf 0.50",
        "sim 1.00/1.00 s (100%), wall 2.0 s, rtf 0.50",
    ]


def test_a_run_that_ends_early_gets_a_last_line_where_it_stopped():
    log = io.StringIO()
    progress = SimProgress(1.0, log, every_percent=25)
    for t in (0.1, 0.3, 0.4):  # Stop clicked at 0.4 s
        progress.advance(t, t)
    progress.close()
    assert log.getvalue().splitlines() == [
        "sim 0.30/1.00 s (30%), wall 0.3 s, rtf 1.00",
        "sim 0.40/1.00 s (40%), wall 0.4 s, rtf 1.00",
    ]


def test_a_chunk_bigger_than_the_step_prints_once_not_once_per_step_it_crossed():
    log = io.StringIO()
    progress = SimProgress(1.0, log, every_percent=5)
    progress.advance(0.12, 1.0)  # crosses 5 % and 10 %
    progress.advance(0.14, 1.2)  # still below 15 %
    progress.advance(0.15, 1.5)
    assert log.getvalue().splitlines() == [
        "sim 0.12/1.00 s (12%), wall 1.0 s, rtf 0.12",
        "sim 0.15/1.00 s (15%), wall 1.5 s, rtf 0.10",
    ]


def test_on_a_terminal_it_is_a_tqdm_bar_with_the_real_time_factor():
    screen = io.StringIO()
    progress = SimProgress(1.0, screen, terminal=True)
    assert progress.terminal
    progress.advance(0.5, 1.0)
    progress.close()
    text = screen.getvalue()
    assert "\r" in text and "0.50/1.00 sim s" in text and "rtf 0.50" in text


def test_bad_totals_and_steps_are_refused():
    with pytest.raises(ValueError, match="total_s"):
        SimProgress(0.0, io.StringIO())
    with pytest.raises(ValueError, match="every_percent"):
        SimProgress(1.0, io.StringIO(), every_percent=0)


def test_primpc_sim_on_a_log_prints_each_line_once(tmp_path, capsys):
    config = SimulationConfig(
        task="hold",
        duration_s=0.5,
        logging=LoggingConfig(plots=False, replay=False),
        controller=ControllerConfig(mpc=SamplingMpcConfig(timing="off")),
    )
    run_simulation(config, tmp_path / "run", progress=True)  # stderr is captured: not a terminal
    lines = [line.split(", wall")[0] for line in capsys.readouterr().err.splitlines() if line.startswith("sim ")]
    # 0.05 s chunks of a 0.5 s run: every chunk is another 10 %, past the 5 % step.
    assert lines == [f"sim {0.05 * k:.2f}/0.50 s ({10 * k}%)" for k in range(1, 11)]
