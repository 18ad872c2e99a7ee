"""Rotation metrics on synthetic logs whose answers are known."""

import math

import numpy as np
import pytest

from primpc_drake.tasks.rotation import rotation_metrics


def test_steady_rotation_then_a_drop():
    t = np.arange(0.0, 30.0, 0.01)
    psi = np.radians(20.0 * t)  # 20 deg/s
    dropped = t >= 25.0
    m = rotation_metrics(t, psi, dropped)
    assert (m.revolutions, m.attempts, m.successes, m.drops) == (1, 2, 1, 1)
    assert m.success_ratio == 0.5
    assert m.turn_speeds_deg_s == pytest.approx((20.0,))
    assert m.drop_time_s == pytest.approx(25.0)
    assert m.accumulated_rotation_deg == pytest.approx(500.0)
    assert m.max_rotation_per_attempt_deg == pytest.approx((360.0, 140.0))


def test_three_turns_of_different_speed_without_drop():
    # 360 deg in 10 s, then in 20 s, then in 12 s, then 90 deg more.
    t = np.linspace(0.0, 45.0, 45001)
    rates = np.select([t < 10, t < 30, t < 42], [36.0, 18.0, 30.0], 30.0)
    psi = np.radians(np.concatenate([[0.0], np.cumsum(rates[1:] * np.diff(t))]))
    m = rotation_metrics(t, psi, np.zeros_like(t, bool))
    assert (m.revolutions, m.attempts, m.drops) == (3, 3, 0)
    assert m.success_ratio == 1.0
    assert m.turn_speeds_deg_s == pytest.approx((36.0, 18.0, 30.0), rel=1e-3)
    assert m.median_turn_speed_deg_s == pytest.approx(30.0, rel=1e-3)
    assert m.max_rotation_per_attempt_deg[-1] == pytest.approx(90.0, rel=1e-2)  # incomplete


def test_back_and_forth_without_a_turn_counts_no_attempt():
    t = np.arange(0.0, 10.0, 0.01)
    psi = np.radians(120.0 * np.sin(t))
    m = rotation_metrics(t, psi, np.zeros_like(t, bool))
    assert (m.attempts, m.successes) == (0, 0)
    assert math.isnan(m.success_ratio) and math.isnan(m.median_turn_speed_deg_s)
    assert m.max_rotation_per_attempt_deg == pytest.approx((120.0,), rel=1e-4)


def test_direction_minus_one_counts_clockwise_turns():
    t = np.arange(0.0, 10.0, 0.01)
    m = rotation_metrics(t, np.radians(-40.0 * t), np.zeros_like(t, bool), direction=-1)
    assert m.revolutions == 1


def test_bad_logs_are_rejected():
    with pytest.raises(ValueError, match="strictly increasing"):
        rotation_metrics(np.array([0.0, 0.0]), np.zeros(2), np.zeros(2, bool))
    with pytest.raises(ValueError, match="one length"):
        rotation_metrics(np.zeros(3), np.zeros(2), np.zeros(3, bool))
    with pytest.raises(ValueError, match="NaN"):
        rotation_metrics(np.arange(2.0), np.array([0.0, np.nan]), np.zeros(2, bool))


def test_plot_script_reads_the_unwrapped_rotation_of_a_run_folder(tmp_path):
    """tools/plot_rotation_runs.py on a synthetic run: 400 deg about z in 4 s, a drop at 3 s."""
    import json
    import pathlib
    import runpy

    script = pathlib.Path(__file__).resolve().parents[1] / "tools" / "plot_rotation_runs.py"
    module = runpy.run_path(str(script))
    t = np.linspace(0.0, 4.0, 401)
    half = np.radians(100.0 * t) / 2
    state = np.zeros((t.size, 8))
    state[:, 0], state[:, 4], state[:, 7] = t, np.cos(half), np.sin(half)  # [time, pos, wxyz...]
    run = tmp_path / "run"
    run.mkdir()
    np.savez(run / "signals.npz", **{"true_state.time_s": t, "true_state.data": state})
    (run / "metrics.json").write_text(json.dumps({"task_metrics": {"drop_time_s": 3.0}}))
    times, psi, drop = module["rotation_deg"](run)
    np.testing.assert_allclose(psi, 100.0 * t, atol=1e-9)
    assert drop == 3.0
    assert (
        module["main"]([str(tmp_path / "f.png"), f"{run}=synthetic"]) == 0 and (tmp_path / "f.png").stat().st_size > 0
    )
