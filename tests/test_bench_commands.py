"""``primpc bench scene|planner|diagram|twin``: each runs through the command line on tiny
input and prints its table (``closed-loop``: ``test_bench_twin``). What they measure is
not checked here: a benchmark asserts nothing, it must only keep running."""

from __future__ import annotations

import pytest

from primpc_drake.cli import main


def _rows(out: str) -> list[str]:
    """Table rows, less the header and separator rows."""
    rows = [line for line in out.splitlines() if line.startswith("|")]
    return [row for row in rows if not set(row) <= set("|-: ") and not row.startswith(("| scene", "| run"))]


def test_bench_scene_prints_one_row_per_scene(capsys):
    assert main(["bench", "scene", "--samples", "4", "--steps", "2", "--repeats", "1", "--threads", "1"]) == 0
    labels = [row.split("|")[1].strip() for row in _rows(capsys.readouterr().out)]
    assert labels == ["hand, 40 mm, dt 10 ms (twin)", "hand, 40 mm, dt 2 ms (plant)", "arm+hand, dt 10 ms"]


@pytest.mark.slow
def test_bench_planner_prints_the_overhead_and_the_termination_table(capsys):
    argv = ["--samples", "8", "--termination-samples", "8", "--repeats", "1", "--nthread", "1", "--optimizers", "cem"]
    assert main(["bench", "planner", *argv]) == 0
    out = capsys.readouterr().out
    assert "| cem | 8 |" in out and "| termination | schedule " in out and "| bound: survivors alone, bare |" in out


@pytest.mark.slow
def test_bench_diagram_prints_the_overhead_ratios(capsys):
    assert main(["bench", "diagram", "--seconds", "0.02", "--repeats", "1", "--loop-seconds", "0"]) == 0
    out = capsys.readouterr().out
    assert "ratio diagram / bare loop" in out and "floor: same events" in out and "closed loop" not in out


@pytest.mark.slow
def test_bench_twin_prints_one_row_per_twin_of_a_run(tmp_path, capsys):
    run = tmp_path / "run"
    sim = [
        "sim",
        "hold",
        "--seconds",
        "0.6",
        "--samples",
        "8",
        "--threads",
        "1",
        "--quiet",
        "--no-plots",
        "--no-replay",
    ]
    assert main([*sim, "--out", str(run)]) == 0
    argv = ["--repeats", "1", "--window-s", "0.2", "--every-s", "0.2", "--twin", "imp3=impratio:3", "--run-twin"]
    assert main(["bench", "twin", str(run), *argv]) == 0
    twins = [row.split(" | ")[1] for row in _rows(capsys.readouterr().out)]
    assert twins == ["baseline", "default", "run's own", "imp3"]
