"""The rotation cost, its angle bookkeeping and the drop constraint, on hand-made states."""

import math
import warnings

import mujoco
import numpy as np
import pytest

from primpc_drake.core.mujoco_sensors import sensor_slice
from primpc_drake.scenes.grasp import hand_scene_with_grasp
from primpc_drake.scenes.hand_scene import HandSceneConfig
from primpc_drake.tasks.rotation import RotationOptions, RotationTask


@pytest.fixture(scope="module")
def model():
    return hand_scene_with_grasp(HandSceneConfig(timestep_s=0.01))


def _zquat(angle):
    return np.array([math.cos(angle / 2), 0.0, 0.0, math.sin(angle / 2)])


def _sensordata(model, positions, quats, table=None):
    """(N, T, nsensordata) with the object pose sensors filled in."""
    positions, quats = np.asarray(positions, float), np.asarray(quats, float)
    sd = np.zeros(positions.shape[:-1] + (model.nsensordata,))
    sd[..., sensor_slice(model, "object_pos")] = positions
    sd[..., sensor_slice(model, "object_quat")] = quats
    if table is not None:
        sd[..., sensor_slice(model, "object_table_contact")] = np.asarray(table, float)[..., None]
    return sd


def _task(model, **kw):
    start = np.zeros(model.nq)
    start[0:3] = [0.0, 0.0, 0.1]
    start[3:7] = [1.0, 0.0, 0.0, 0.0]
    return RotationTask(model, RotationOptions(**kw), start)


def test_cost_terms_match_hand_computation(model):
    task = _task(model, w_pos=200.0, w_par=1.0, w_perp=5.0)
    # 1 cm off in x, turned 0.5 rad about the axis and tilted 0.1 rad about x.
    tilt = np.array([math.cos(0.05), math.sin(0.05), 0.0, 0.0])
    from primpc_drake.core.quaternions import quat_mul

    quat = quat_mul(_zquat(0.5), tilt)  # body-frame: twist, then a tilt in the body frame
    sd = _sensordata(model, [[[0.01, 0.0, 0.1]]], [[quat]])
    expected = 200.0 * 0.01**2 + 1.0 * (0.5 - 2 * math.pi) ** 2 + 5.0 * 0.1**2
    np.testing.assert_allclose(task.running_cost(None, sd, None), [expected], rtol=1e-9)


def test_rollout_angle_unwraps_across_pi(model):
    task = _task(model)
    angles = np.linspace(3.0, 3.6, 7)  # crosses +pi, where the wrapped angle jumps to -pi
    sd = _sensordata(model, np.zeros((1, 7, 3)) + [0, 0, 0.1], [[_zquat(a) for a in angles]])
    task.observe_quat(_zquat(3.0))
    task.psi_measured = 3.0
    psi, _ = task.rollout_angles(sd[..., sensor_slice(model, "object_quat")])
    np.testing.assert_allclose(psi[0], angles, atol=1e-9)


def test_measured_angle_accumulates_revolutions_and_target_stays_one_ahead(model):
    task = _task(model)
    for angle in np.linspace(0.0, 3 * 2 * math.pi + 1.0, 200):  # small steps, > 3 turns
        task.observe_quat(_zquat(angle))
    assert task.psi_measured == pytest.approx(6 * math.pi + 1.0, abs=1e-9)
    assert task.psi_des == pytest.approx(task.psi_measured + 2 * math.pi)
    reverse = _task(model, direction=-1)
    reverse.observe_quat(_zquat(-0.3))
    assert reverse.psi_des == pytest.approx(-0.3 - 2 * math.pi)


def test_update_reference_reads_the_full_physics_state(model):
    task = _task(model)
    data = mujoco.MjData(model)
    data.qpos[3:7] = _zquat(1.2)
    state = np.empty(mujoco.mj_stateSize(model, mujoco.mjtState.mjSTATE_FULLPHYSICS))
    mujoco.mj_getState(model, data, state, mujoco.mjtState.mjSTATE_FULLPHYSICS)
    task.update_reference(0.0, state)
    assert task.psi_measured == pytest.approx(1.2)
    assert task.psi_des == pytest.approx(1.2 + 2 * math.pi)


def test_constraint_fires_on_table_and_on_palm_contact(model):
    task = _task(model)
    sd = _sensordata(
        model, np.zeros((3, 3, 3)), np.tile(_zquat(0.0), (3, 3, 1)), table=[[0, 0, 1], [0, 0, 0], [0, 0, 0]]
    )
    sd[2, 1, sensor_slice(model, "object_palm_contact")] = 1.0
    np.testing.assert_array_equal(
        task.constraint(None, sd), [[False, False, True], [False, False, False], [False, True, False]]
    )
    assert task.has_constraint
    table_only = _task(model, palm_constraint=False)
    np.testing.assert_array_equal(table_only.constraint(None, sd)[2], [False, False, False])
    off = _task(model, drop_constraint=False, palm_constraint=False)
    assert off.constraint(None, sd) is None and not off.has_constraint


def test_constraint_fires_when_the_object_really_falls(model):
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("grasp").id)
    data.ctrl[:] = model.actuator_ctrlrange[:, 0]  # open every joint: the prism falls
    task = RotationTask(model, RotationOptions(), data.qpos.copy())
    fired = False
    for _ in range(100):
        mujoco.mj_step(model, data)
        fired |= bool(task.constraint(None, data.sensordata[None, None])[0, 0])
    assert fired


@pytest.mark.parametrize("kw", [{"w_pos": -1.0}, {"w_par": float("nan")}, {"direction": 2}])
def test_bad_config_names_the_field(kw):
    with pytest.raises(ValueError, match=next(iter(kw))):
        RotationOptions(**kw)


def _open_loop_turn_deg(model, cycle, seconds: float) -> tuple[float, float | None]:
    from primpc_drake.primitives.gait_search import replay_targets

    times = np.arange(0.0, seconds, 0.01)
    start = cycle.nearest_phase(model.key("grasp").ctrl)
    replay = replay_targets(model, cycle.at(start + cycle.rate_rad_s * times), 100.0)
    return replay.rotation_deg, replay.drop_time_s


def test_the_40mm_prism_keeps_the_shipped_cycle_and_other_sizes_get_their_own():
    from primpc_drake.primitives.io import load_primitive
    from primpc_drake.tasks.rotation import DEFAULT_GAIT_PRIMITIVE, RotationOptions, make_rotation
    from primpc_drake.tasks.scenes import SceneConfig, hand_scene

    shipped = load_primitive(DEFAULT_GAIT_PRIMITIVE).cycle
    for af_m, same in ((0.040, True), (0.035, False), (0.045, False)):
        _, space = make_rotation(hand_scene(SceneConfig(object_af_m=af_m), 0.01), RotationOptions())
        cycle = space.primitive.cycle
        assert np.array_equal(cycle.q, shipped.q) == same
        assert cycle.period_rad == shipped.period_rad and cycle.rate_rad_s == shipped.rate_rad_s
    _, kept = make_rotation(hand_scene(SceneConfig(object_af_m=0.045), 0.01), RotationOptions(cycle_for_size=False))
    assert np.array_equal(kept.primitive.cycle.q, shipped.q)


def test_the_task_warns_where_the_fingertips_cannot_reach_the_gait_where_the_prism_is_held():
    from primpc_drake.primitives.rotation_primitive import cycle_for_prism
    from primpc_drake.scenes.hand_scene import object_offset_in_mount_m
    from primpc_drake.tasks.rotation import REACH_WARNING_M, RotationOptions, make_rotation
    from primpc_drake.tasks.scenes import SceneConfig, hand_scene

    nominal = HandSceneConfig().object_offset_m
    assert cycle_for_prism(0.040, nominal)[1] < 0.003  # the ring finger 2.2 mm short at most
    assert cycle_for_prism(0.040, (nominal[0], nominal[1] + 0.010, nominal[2]))[1] < 1e-3  # all four reach
    held = RotationOptions()
    for af_m in (0.035, 0.040, 0.045):  # where the default holds it, all four reach at every size
        assert cycle_for_prism(af_m, (held.hold_x_m, held.hold_y_m, nominal[2]))[1] < 1e-3
    # 7 mm to -y the ring finger cannot reach its face (docs/log/2026-12-22-placement-and-hold-point.md).
    far = [nominal[0], nominal[1] - 0.007, nominal[2]]
    model = hand_scene(SceneConfig(object_offset_m=far), 0.01)
    assert object_offset_in_mount_m(model) == pytest.approx(tuple(far), abs=1e-6)
    with pytest.raises(ValueError, match="palm is at"):  # a hand mounted elsewhere has no map
        object_offset_in_mount_m(model, HandSceneConfig(hand_pos_m=(0.0, 0.0, 0.2)))
    assert cycle_for_prism(0.040, tuple(far))[1] > REACH_WARNING_M
    with pytest.warns(UserWarning, match="cannot reach the gait"):  # held where it was placed
        make_rotation(model, RotationOptions(hold="start"))
    with pytest.warns(UserWarning, match="cannot reach the gait"):  # held out of reach
        make_rotation(hand_scene(SceneConfig(), 0.01), RotationOptions(hold_y_m=far[1]))
    with warnings.catch_warnings():
        warnings.filterwarnings("error", message="rotation: the hand cannot reach")
        make_rotation(hand_scene(SceneConfig(), 0.01), RotationOptions(hold="start"))
        make_rotation(model, RotationOptions())  # the default brings it where all four reach


def test_hold_point_moves_the_held_position_to_that_point_in_the_palm_plane_and_start_keeps_the_placement():
    from primpc_drake.scenes.grasp import hand_scene_with_grasp
    from primpc_drake.tasks.rotation import RotationOptions, make_rotation

    placed = (0.009265, -0.016962, 0.070)
    model = hand_scene_with_grasp(HandSceneConfig(object_offset_m=placed, timestep_s=0.01))
    with pytest.warns(UserWarning, match="cannot reach the gait"):  # seed 1001's placement, off the reach
        start, _ = make_rotation(model, RotationOptions(hold="start"))
    assert np.array_equal(start.p0, model.key("grasp").qpos[0:3])
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # held at the point, the gait is in reach: no warning
        point, _ = make_rotation(model, RotationOptions(hold="point", hold_x_m=0.010, hold_y_m=-0.003))
    # The palm faces down (180 deg about world x): mount +y is world -y; the height is kept.
    assert point.p0 - start.p0 == pytest.approx([0.000735, -0.013962, 0.0], abs=1e-9)
    # Held where it was placed, the point is the start.
    with pytest.warns(UserWarning, match="cannot reach the gait"):
        there, _ = make_rotation(model, RotationOptions(hold="point", hold_x_m=placed[0], hold_y_m=placed[1]))
    assert there.p0 == pytest.approx(start.p0, abs=1e-9)
    elsewhere = hand_scene_with_grasp(HandSceneConfig(hand_pos_m=(0.0, 0.0, 0.2), timestep_s=0.01))
    with pytest.raises(ValueError, match="hold=point needs the hand"):
        make_rotation(elsewhere, RotationOptions(hold="point"))
    make_rotation(elsewhere, RotationOptions(hold="start"))


@pytest.mark.parametrize(
    "kw, field", [({"hold": "centre"}, "hold"), ({"hold_y_m": 0.2}, "hold_y_m"), ({"hold_x_m": True}, "hold_x_m")]
)
def test_bad_hold_options_name_the_field(kw, field):
    from primpc_drake.tasks.rotation import RotationOptions

    with pytest.raises(ValueError, match=f"RotationOptions.{field} must"):
        RotationOptions(**kw)


@pytest.mark.slow
def test_a_cycle_made_for_the_45mm_prism_turns_it_further_open_loop_than_the_40mm_cycle():
    from primpc_drake.primitives.io import load_primitive
    from primpc_drake.primitives.rotation_primitive import cycle_for_prism
    from primpc_drake.tasks.rotation import DEFAULT_GAIT_PRIMITIVE

    model = hand_scene_with_grasp(HandSceneConfig(object_af_m=0.045))
    own_deg, own_drop = _open_loop_turn_deg(model, cycle_for_prism(0.045)[0], 6.0)
    old_deg, _ = _open_loop_turn_deg(model, load_primitive(DEFAULT_GAIT_PRIMITIVE).cycle, 6.0)
    assert own_drop is None
    assert own_deg > 1.5 * old_deg > 0
