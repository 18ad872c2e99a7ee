"""Reorientation: the heading profile, the cost on hand-made states, constraints, the
metrics on synthetic logs and the heading plot."""

import json
import math

import mujoco
import numpy as np
import pytest

from primpc_drake.core.mujoco_sensors import sensor_slice
from primpc_drake.core.quaternions import quat_mul
from primpc_drake.planning.action_spaces import JointSpace
from primpc_drake.planning.rollout import state_slices
from primpc_drake.scenes.grasp import hand_scene_with_grasp
from primpc_drake.scenes.hand_scene import HandSceneConfig
from primpc_drake.tasks.reorientation import (
    PHASE_DELAY,
    PHASE_DONE,
    PHASE_HOLD,
    PHASE_SWEEP,
    HeadingProfile,
    ReorientationOptions,
    ReorientationTask,
    make_reorientation,
    plot_heading,
    plot_heading_from_run,
    reorientation_metrics,
    reorientation_run_metrics,
    unwrapped_heading,
)


@pytest.fixture(scope="module")
def model():
    return hand_scene_with_grasp(HandSceneConfig(timestep_s=0.01))


def _zquat(angle):
    return np.array([math.cos(angle / 2), 0.0, 0.0, math.sin(angle / 2)])


def test_profile_sweeps_holds_reverses_and_repeats():
    p = HeadingProfile()  # 60 deg over 10 s, hold 3 s, two cycles of 26 s
    t = np.array([0.0, 5.0, 10.0, 11.5, 13.0, 18.0, 23.0, 24.5, 26.0, 31.0, 36.0, 51.9, 52.0, 60.0])
    np.testing.assert_allclose(
        np.degrees(p.desired_rad(t)), [0, 30, 60, 60, 60, 30, 0, 0, 0, 30, 60, 0, 0, 0], atol=1e-9
    )
    np.testing.assert_array_equal(
        p.phase(t),
        [
            PHASE_SWEEP,
            PHASE_SWEEP,
            PHASE_HOLD,
            PHASE_HOLD,
            PHASE_SWEEP,
            PHASE_SWEEP,
            PHASE_HOLD,
            PHASE_HOLD,
            PHASE_SWEEP,
            PHASE_SWEEP,
            PHASE_HOLD,
            PHASE_HOLD,
            PHASE_DONE,
            PHASE_DONE,
        ],
    )
    assert p.end_s == 52.0 and p.cycle_s == 26.0
    # Constant rate: 6 deg/s in each sweep.
    slope = np.degrees(np.diff(p.desired_rad(np.array([1.0, 2.0, 14.0, 15.0]))))
    np.testing.assert_allclose(slope[[0, 2]], [6.0, -6.0])
    mirrored = HeadingProfile(direction=-1, delay_s=2.0, cycles=1)
    np.testing.assert_allclose(
        np.degrees(mirrored.desired_rad(np.array([1.0, 7.0, 30.0]))), [0.0, -30.0, 0.0], atol=1e-9
    )
    assert mirrored.phase(np.array([1.0]))[0] == PHASE_DELAY and mirrored.end_s == 28.0


@pytest.mark.parametrize(
    "kwargs, field",
    [
        ({"amplitude_deg": 0.0}, "amplitude_deg"),
        ({"cycles": 0}, "cycles"),
        ({"hold_s": -1.0}, "hold_s"),
        ({"direction": 0}, "direction"),
    ],
)
def test_bad_profile_names_the_field(kwargs, field):
    with pytest.raises(ValueError, match=f"HeadingProfile.{field}"):
        HeadingProfile(**kwargs)
    with pytest.raises(ValueError, match=f"ReorientationOptions.{field}"):
        ReorientationOptions(**kwargs)


def _arrays(model, times, positions, quats, table=None):
    times = np.asarray(times, float)
    state = np.zeros(times.shape + (mujoco.mj_stateSize(model, mujoco.mjtState.mjSTATE_FULLPHYSICS),))
    state[..., state_slices(model)["time"]] = times[..., None]
    sd = np.zeros(times.shape + (model.nsensordata,))
    sd[..., sensor_slice(model, "object_pos")] = positions
    sd[..., sensor_slice(model, "object_quat")] = quats
    if table is not None:
        sd[..., sensor_slice(model, "object_table_contact")] = np.asarray(table, float)[..., None]
    return state, sd


def test_cost_uses_the_target_at_each_steps_own_time(model):
    start = np.zeros(model.nq)
    start[0:3], start[3:7] = [0.01, 0.0, 0.09], [0.0, 1.0, 0.0, 0.0]  # the hand scene's flipped prism
    task = ReorientationTask(model, ReorientationOptions(), start)
    q0 = start[3:7]
    # At t = 5 s the target is 30 deg. Object at 20 deg, 1 cm off in y; then at 40 deg, on target position.
    quats = [[quat_mul(q0, _zquat(math.radians(20))), quat_mul(q0, _zquat(math.radians(40)))]]
    positions = [[[0.01, 0.01, 0.09], [0.01, 0.0, 0.09]]]
    state, sd = _arrays(model, [[5.0, 5.0]], positions, quats)
    expected = [[5 * 0.01**2 + 1.5 * math.radians(10) ** 2, 1.5 * math.radians(10) ** 2]]
    np.testing.assert_allclose(task.stage_costs(state, sd), expected, rtol=1e-9)
    # The same poses 5 s later (target 60 deg): errors 40 and 20 deg.
    state, sd = _arrays(model, [[10.0, 10.0]], positions, quats)
    expected = [[5 * 0.01**2 + 1.5 * math.radians(40) ** 2, 1.5 * math.radians(20) ** 2]]
    np.testing.assert_allclose(task.running_cost(state, sd, None), [sum(expected[0])], rtol=1e-9)
    # A tilt is an orientation error too: 0.1 rad about the body x axis at the target heading.
    tilted = quat_mul(quat_mul(q0, _zquat(math.radians(30))), [math.cos(0.05), math.sin(0.05), 0, 0])
    state, sd = _arrays(model, [[5.0]], [[start[0:3]]], [[tilted]])
    np.testing.assert_allclose(task.stage_costs(state, sd), [[1.5 * 0.1**2]], rtol=1e-9)


def test_update_reference_records_measured_and_desired_heading(model):
    task, space = make_reorientation(model)
    assert isinstance(space, JointSpace) and space.dim == 16
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("grasp").id)
    data.qpos[3:7] = quat_mul(task.q0, _zquat(0.3))
    state = np.empty(mujoco.mj_stateSize(model, mujoco.mjtState.mjSTATE_FULLPHYSICS))
    mujoco.mj_getState(model, data, state, mujoco.mjtState.mjSTATE_FULLPHYSICS)
    task.update_reference(5.0, state)
    assert task.heading_measured == pytest.approx(0.3) and task.heading_desired == pytest.approx(math.radians(30))


def test_constraint_switches(model):
    start = model.key("grasp").qpos
    state, sd = _arrays(
        model, np.zeros((2, 3)), np.zeros((2, 3, 3)), np.tile(start[3:7], (2, 3, 1)), table=[[0, 1, 0], [0, 0, 0]]
    )
    sd[1, 2, sensor_slice(model, "object_palm_contact")] = 1.0
    on = ReorientationTask(model, ReorientationOptions(), start)
    np.testing.assert_array_equal(on.constraint(state, sd), [[False, True, False], [False, False, False]])
    both = ReorientationTask(model, ReorientationOptions(palm_constraint=True), start)
    np.testing.assert_array_equal(both.constraint(state, sd)[1], [False, False, True])
    off = ReorientationTask(model, ReorientationOptions(drop_constraint=False), start)
    assert not off.has_constraint and off.constraint(state, sd) is None


# ----------------------------------------------------------------------------- metrics

PROFILE = HeadingProfile(sweep_s=2.0, hold_s=1.0, cycles=2)  # 12 s sequence


def test_perfect_tracking_completes_with_zero_errors():
    t = np.arange(0.0, 12.0, 0.01)
    m = reorientation_metrics(t, PROFILE.desired_rad(t), np.zeros(t.size, bool), PROFILE)
    assert m.completed and m.drop_time_s is None and m.active_duration_s == pytest.approx(11.99)
    assert m.heading_rmse_transitions_deg == pytest.approx(0.0, abs=1e-9)
    assert m.mean_hold_error_deg == pytest.approx(0.0, abs=1e-9) and len(m.hold_errors_deg) == 4


def test_known_offsets_give_known_errors():
    t = np.arange(0.0, 12.0, 0.01)
    phase = PROFILE.phase(t)
    # 3 deg off while sweeping, 1 deg off while holding.
    psi = PROFILE.desired_rad(t) + np.radians(np.where(phase == PHASE_SWEEP, 3.0, -1.0))
    m = reorientation_metrics(t, psi, np.zeros(t.size, bool), PROFILE)
    assert m.heading_rmse_transitions_deg == pytest.approx(3.0)
    assert m.mean_hold_error_deg == pytest.approx(1.0)
    assert m.max_abs_error_deg == pytest.approx(3.0)


def test_a_drop_ends_the_trial_and_only_earlier_samples_count():
    t = np.arange(0.0, 12.0, 0.01)
    psi = PROFILE.desired_rad(t).copy()
    dropped = t >= 4.5
    psi[t >= 4.5] += 1.0  # whatever the heading does after the drop is ignored
    m = reorientation_metrics(t, psi, dropped, PROFILE)
    assert not m.completed and m.drop_time_s == pytest.approx(4.5) and m.active_duration_s == pytest.approx(4.5)
    assert m.heading_rmse_transitions_deg == pytest.approx(0.0, abs=1e-9)
    # Holds are [2, 3), [5, 6), [8, 9), [11, 12) s: only the first lies before the drop.
    assert len(m.hold_errors_deg) == 1


def test_a_log_that_stops_early_is_not_completed():
    t = np.arange(0.0, 8.0, 0.01)
    m = reorientation_metrics(t, PROFILE.desired_rad(t), np.zeros(t.size, bool), PROFILE)
    assert not m.completed and m.drop_time_s is None
    with pytest.raises(ValueError, match="strictly increasing"):
        reorientation_metrics(t[::-1], t, np.zeros(t.size, bool), PROFILE)


def test_run_metrics_and_heading_plot_from_a_run_folder(model, tmp_path):
    start = model.key("grasp").qpos
    t = np.arange(0.0, 6.0, 0.01)
    options = {"sweep_s": 2.0, "hold_s": 1.0, "cycles": 1.0}  # a float cycle count, as YAML may give it
    profile = ReorientationOptions(sweep_s=2.0, hold_s=1.0, cycles=1).profile
    qpos = np.tile(start, (t.size, 1))
    qpos[:, 3:7] = quat_mul(start[3:7], np.stack([_zquat(a) for a in profile.desired_rad(t) + math.radians(2.0)]))
    # The log's heading is relative to its first sample (the object was 2 deg off the keyframe then).
    np.testing.assert_allclose(unwrapped_heading(qpos[:, 3:7]), profile.desired_rad(t), atol=1e-9)
    m = reorientation_run_metrics(t, qpos, model, options)
    assert m["completed"] and m["drop_time_s"] is None and m["sequence_end_s"] == 6.0
    assert m["heading_rmse_transitions_deg"] == pytest.approx(0.0, abs=1e-6)
    run = tmp_path / "run"
    run.mkdir()
    state = np.hstack([t[:, None], qpos, np.zeros((t.size, model.nv))])
    np.savez(run / "signals.npz", **{"true_state.time_s": t, "true_state.data": state})
    (run / "metrics.json").write_text(
        json.dumps({"config": {"task_options": options}, "task_metrics": {"drop_time_s": 5.0}})
    )
    png = plot_heading_from_run(run)
    assert png == run / "plots" / "heading.png" and png.stat().st_size > 10_000
    direct = plot_heading(t, unwrapped_heading(qpos[:, 3:7]), profile, tmp_path / "h.png")
    assert direct.is_file()
    with pytest.raises(ValueError, match="no signals.npz"):
        plot_heading_from_run(tmp_path)


def test_registry_entry_takes_yaml_style_options():
    from primpc_drake.tasks.registry import get_task
    from primpc_drake.tasks.scenes import SceneConfig

    entry = get_task("reorientation")
    model = entry.build_scene(SceneConfig(), 0.01)
    task, _ = entry.make(model, {"cycles": 3.0, "drop_constraint": False})
    assert task.profile.cycles == 3 and not task.has_constraint
    with pytest.raises(ValueError, match="cycles"):
        entry.make(model, {"cycles": 2.5})
