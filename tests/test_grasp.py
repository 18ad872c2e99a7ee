"""The grasp keyframe is a physical fingertip grasp that holds under gravity."""

import mujoco
import numpy as np
import pytest

from primpc_drake.scenes.grasp import hand_scene_with_grasp, sensor, touching_fingertips
from primpc_drake.scenes.hand_scene import HandSceneConfig


@pytest.mark.parametrize("af_m", [0.035, 0.040, 0.045])
@pytest.mark.parametrize("timestep_s", [0.002, 0.01])
def test_grasp_keyframe_holds_for_two_seconds(af_m, timestep_s):
    model = hand_scene_with_grasp(HandSceneConfig(object_af_m=af_m, timestep_s=timestep_s))
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("grasp").id)
    mujoco.mj_forward(model, data)
    assert set(touching_fingertips(model, data)) >= {"th", "mf"}
    start = data.qpos[:3].copy()
    start_tilt = _tilt_deg(data.qpos[3:7])
    assert start_tilt < 10.0  # principal axis near vertical in the keyframe
    worst_drift = 0.0
    for _ in range(round(2.0 / timestep_s)):
        mujoco.mj_step(model, data)  # ctrl stays at the keyframe's hold targets
        assert sensor(model, data, "object_table_contact") == 0
        assert sensor(model, data, "object_palm_contact") == 0
        worst_drift = max(worst_drift, np.linalg.norm(data.qpos[:3] - start))
    assert worst_drift < 0.005
    assert "th" in touching_fingertips(model, data)
    assert abs(_tilt_deg(data.qpos[3:7]) - start_tilt) < 5.0


def _tilt_deg(quat):
    """Angle in deg between the prism axis and the vertical."""
    rot = np.zeros(9)
    mujoco.mju_quat2Mat(rot, quat)
    return np.degrees(np.arccos(min(1.0, abs(rot[8]))))


def test_grasp_targets_are_inside_actuator_ranges():
    model = hand_scene_with_grasp(HandSceneConfig())
    ctrl = model.key("grasp").ctrl
    lo, hi = model.actuator_ctrlrange.T
    assert np.all((ctrl >= lo) & (ctrl <= hi))


def _drop_fraction(timestep_s, sigma_rad, samples=48, seed=0):
    """Fraction of 0.5 s rollouts from the grasp, with random knot noise on the hold
    targets, in which the prism touches the table."""
    from mujoco import rollout

    from primpc_drake.planning.spline import interpolate, knot_times

    model = hand_scene_with_grasp(HandSceneConfig(timestep_s=timestep_s))
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("grasp").id)
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    state = np.empty(mujoco.mj_stateSize(model, spec))
    mujoco.mj_getState(model, data, state, spec)
    knots = data.ctrl + sigma_rad * np.random.default_rng(seed).standard_normal((samples, 6, model.nu))
    knots[:, 0] = data.ctrl
    steps = round(0.5 / timestep_s)
    ctrl = np.clip(
        interpolate(knots, knot_times(0.5, 6), np.arange(steps) * timestep_s, "cubic"), *model.actuator_ctrlrange.T
    )
    _, sensordata = rollout.rollout(model, mujoco.MjData(model), np.tile(state, (samples, 1)), ctrl)
    table = sensordata[:, :, model.sensor("object_table_contact").adr[0]]
    return float(np.mean(table.max(axis=1) > 0))


def test_twin_and_plant_agree_on_command_noise():
    # Small command noise keeps the prism in the hand at the planner's 10 ms as at 2 ms,
    # and large noise drops it about as often in both: the twin is usable for planning.
    assert _drop_fraction(0.01, 0.1) <= 0.05
    assert _drop_fraction(0.002, 0.1) <= 0.05
    assert abs(_drop_fraction(0.01, 0.3) - _drop_fraction(0.002, 0.3)) <= 0.2
