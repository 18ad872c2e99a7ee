"""Arm-hand task: the weld-driven twin scene and the joint-level plant scene, the control
layout and knot decoding, the cost on hand-made states (with the prism's symmetries and
the fingertip term), and the metrics on synthetic logs."""

import dataclasses
import math
import pathlib

import mujoco
import numpy as np
import pytest

from primpc_drake.config.campaign import load_campaign
from primpc_drake.core.allegro_hand import TIP_RADIUS_M
from primpc_drake.core.mujoco_sensors import sensor_slice
from primpc_drake.core.quaternions import quat_conj, quat_from_rotvec, quat_mul, rotate, rotvec_from_quat
from primpc_drake.planning.action_spaces import ArmHandSpace, JointSpace
from primpc_drake.planning.rollout import RolloutEngine
from primpc_drake.scenes.arm_hand_task_scene import (
    designed_contacts_in_object,
    designed_grasp_in_palm,
    initial_command,
)
from primpc_drake.scenes.grasp_scene import OPEN_POSTURE
from primpc_drake.scenes.hex_prism import hex_prism_vertices
from primpc_drake.tasks.arm_hand import (
    ActuatorSubsetSpace,
    ArmHandOptions,
    ArmHandTask,
    arm_hand_metrics,
    arm_hand_run_metrics,
    make_arm_hand,
    orientation_error,
    paper_options,
    prism_symmetries,
)
from primpc_drake.tasks.scenes import SceneConfig
from primpc_drake.tasks.scenes import arm_hand_scene as arm_hand_task_scene


@pytest.fixture(scope="module")
def twin():
    return arm_hand_task_scene(SceneConfig(), 0.01)


@pytest.fixture(scope="module")
def made(twin):
    return make_arm_hand(twin)


def _x0(model):
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("home").id)
    mujoco.mj_forward(model, data)
    x0 = np.empty(mujoco.mj_stateSize(model, mujoco.mjtState.mjSTATE_FULLPHYSICS))
    mujoco.mj_getState(model, data, x0, mujoco.mjtState.mjSTATE_FULLPHYSICS)
    return data, x0


def test_scene_welds_the_palm_to_the_mocap_and_the_arm_follows(twin, made):
    _, space = made
    assert twin.eq_active0[0] and np.allclose(twin.eq_data[0][:11], [0, 0, 0, 0, 0, 0, 1, 0, 0, 0, 1])
    arm = [i for i in range(twin.nu) if twin.actuator(i).name.startswith("arm/")]
    assert len(arm) == 7 and np.all(twin.actuator_gainprm[arm, 0] == 0) and np.all(twin.actuator_biasprm[arm, :3] == 0)
    assert all(twin.body_gravcomp[b] == 1 for b in range(twin.nbody) if twin.body(b).name.startswith("arm/"))
    data, x0 = _x0(twin)
    np.testing.assert_allclose(data.mocap_pos[0], data.body("hand/palm").xpos, atol=1e-12)
    hand = [i for i in range(twin.nu) if twin.actuator(i).name.startswith("hand/")]
    np.testing.assert_allclose(twin.key("home").ctrl[hand], OPEN_POSTURE)
    # Command the palm 10 cm down and 5 cm sideways (held for 1 s): it gets there and stays level.
    u0 = initial_command(twin)
    assert u0.size == space.ncontrol == mujoco.mj_stateSize(twin, space.control_spec)
    u = u0.copy()
    u[twin.nu : twin.nu + 3] += [0.0, 0.05, -0.10]
    with RolloutEngine(twin, nthread=1) as engine:
        result = engine.run(x0, np.tile(u, (1, 100, 1)), space.control_spec)
    palm_pos = result.sensordata[0, -1, sensor_slice(twin, "wrist_pos")]
    palm_quat = result.sensordata[0, -1, sensor_slice(twin, "wrist_quat")]
    np.testing.assert_allclose(palm_pos, u[twin.nu : twin.nu + 3], atol=2e-3)
    assert orientation_error(u[-4:], palm_quat, None) < 0.01
    np.testing.assert_allclose(result.state[0, -1, 1:4], x0[1:4], atol=5e-4)  # untouched (settles 0.1 mm)


def test_a_softer_twin_weld_lags_the_palm_behind_a_step_as_the_impedance_arm_does():
    lags = {}
    for timeconst in (0.0, 0.04):
        model = arm_hand_task_scene(SceneConfig(), 0.01)
        _, space = make_arm_hand(model, ArmHandOptions(twin_weld_timeconst_s=timeconst))
        weld = model.equality("ee_weld").id
        assert model.eq_solref[weld].tolist() == ([0.02, 1.0] if timeconst == 0 else [0.04, 1.0])
        _, x0 = _x0(model)
        u = initial_command(model)
        u[model.nu : model.nu + 3] += [0.0, 0.0, -0.05]  # palm 5 cm down
        with RolloutEngine(model, nthread=1) as engine:
            result = engine.run(x0, np.tile(u, (1, 5, 1)), space.control_spec)
        lags[timeconst] = np.linalg.norm(
            result.sensordata[0, -1, sensor_slice(model, "wrist_pos")] - u[model.nu : model.nu + 3]
        )
    assert lags[0.04] > 1.5 * lags[0.0] > 0  # after 50 ms the softer weld is further behind


def test_knots_decode_to_the_mocap_pose_with_unit_quaternions_and_slerp(made, twin):
    _, space = made
    assert isinstance(space, ArmHandSpace) and isinstance(space.hand, ActuatorSubsetSpace)
    u0 = initial_command(twin)
    latent0 = space.latent_from_control(u0)
    np.testing.assert_allclose(latent0[-3:], 0.0, atol=1e-9)  # the nominal orientation is the home palm's
    back = space.decode(latent0)
    np.testing.assert_allclose(back[:-4], u0[:-4], atol=1e-9)
    assert abs(abs(back[-4:] @ u0[-4:]) - 1.0) < 1e-12
    # Two knots 0.8 rad apart about a tilted axis: the midpoint is the geodesic midpoint,
    # exp(r / 2) q_nom, and every interpolated quaternion is a unit one.
    r = np.array([0.3, -0.5, 0.6]) * 0.8 / np.linalg.norm([0.3, -0.5, 0.6])
    knots = np.tile(latent0, (2, 1))
    knots[1, -3:] = r
    latent = space.interpolate(knots, np.array([0.0, 1.0]), np.linspace(0.0, 1.0, 11), "cubic")
    quats = space.decode(latent)[:, -4:]
    np.testing.assert_allclose(np.linalg.norm(quats, axis=1), 1.0, atol=1e-12)
    mid = quat_mul(quat_from_rotvec(r / 2), u0[-4:])
    assert abs(abs(quats[5] @ mid) - 1.0) < 1e-12
    angles = [np.linalg.norm(rotvec_from_quat(quat_mul(q, u0[-4:] * [1, -1, -1, -1]))) for q in quats]
    np.testing.assert_allclose(np.diff(angles), 0.08, atol=1e-9)  # constant rate along the arc
    # The 7 gainless arm entries always hold the home values.
    arm = [i for i in range(twin.nu) if twin.actuator(i).name.startswith("arm/")]
    np.testing.assert_allclose(space.decode(latent)[:, arm], np.tile(twin.key("home").ctrl[arm], (11, 1)))
    # The palm box keeps positions above the table.
    assert space.pos_low_m[2] == pytest.approx(0.25)


def test_designed_grasp_puts_an_upright_prism_under_a_palm_down_hand(twin):
    rel_pos, rel_quat = designed_grasp_in_palm()
    data, _ = _x0(twin)
    palm_quat = data.body("hand/palm").xquat
    # The palm's x axis (out of its face) points down at home; the prism's axis then points up.
    assert rotate(palm_quat, np.array([1.0, 0, 0]))[2] < -0.99
    assert rotate(quat_mul(palm_quat, rel_quat), np.array([0, 0, 1.0]))[2] > 0.99
    assert rel_pos[0] == pytest.approx(0.070)  # 7 cm out of the palm face, as in the hand scene


def test_prism_symmetries_map_the_prism_onto_itself():
    sym = prism_symmetries()
    assert sym.shape == (12, 4)
    vertices = hex_prism_vertices(0.04, 0.08)
    for q in sym:
        moved = rotate(q, vertices)
        assert np.abs(moved[:, None, :] - vertices[None]).max(axis=-1).min(axis=1).max() < 1e-12
    # 12 different rotations.
    assert min(orientation_error(a, b, None) for i, a in enumerate(sym) for b in sym[i + 1 :]) > 0.5


def _sensordata(model, obj_pos, obj_quat, palm_pos, palm_quat):
    sd = np.zeros((1, len(obj_pos), model.nsensordata))
    for name, values in (
        ("object_pos", obj_pos),
        ("object_quat", obj_quat),
        ("wrist_pos", palm_pos),
        ("wrist_quat", palm_quat),
    ):
        sd[0, :, sensor_slice(model, name)] = values
    return sd


def test_cost_terms_match_hand_computation(twin):
    start = twin.key("home").qpos
    rel_pos, rel_quat = designed_grasp_in_palm()
    config = paper_options()
    task = ArmHandTask(twin, config, start, (rel_pos, rel_quat))
    task_strict = ArmHandTask(twin, paper_options(symmetric_orientation=False), start, (rel_pos, rel_quat))
    q_obj = start[3:7]
    target = start[0:3] + [0.0, -0.20, 0.10]
    palm_quat = quat_mul(q_obj, rel_quat * [1, -1, -1, -1])  # so that q_palm^-1 q_obj = rel_quat

    def palm_for(p_obj, q_palm=palm_quat):
        return p_obj - rotate(q_palm, rel_pos)

    turn60 = quat_mul(q_obj, [math.cos(math.pi / 6), 0, 0, math.sin(math.pi / 6)])  # 60 deg about its axis
    poses = [  # (object pos, object quat, palm pos, palm quat)
        (target, q_obj, palm_for(target), palm_quat),  # held at the target in the designed grasp: 0
        (target + [0.01, 0, 0], q_obj, palm_for(target + [0.01, 0, 0]), palm_quat),  # 1 cm off, grasp kept
        (target, q_obj, palm_for(target) + rotate(palm_quat, np.array([0.02, 0, 0])), palm_quat),  # palm 2 cm back
        (target, turn60, palm_for(target), palm_quat),  # the prism turned by one symmetry step
    ]
    sd = _sensordata(twin, *[np.array([p[i] for p in poses]) for i in range(4)])
    w = config
    np.testing.assert_allclose(task.stage_costs(sd)[0], [0.0, w.w_world_pos * 1e-4, w.w_ee_pos * 4e-4, 0.0], atol=1e-12)
    strict = task_strict.stage_costs(sd)[0]
    np.testing.assert_allclose(strict[:3], [0.0, w.w_world_pos * 1e-4, w.w_ee_pos * 4e-4], atol=1e-12)
    np.testing.assert_allclose(strict[3], (w.w_world_rot + w.w_ee_rot) * (math.pi / 3) ** 2, rtol=1e-9)
    terms = task.error_terms(sd)
    assert set(terms) == {"world_pos", "world_height", "world_rot", "ee_pos", "ee_rot", "tips", "set_down"}
    np.testing.assert_allclose(task.running_cost(None, sd, None), [task.stage_costs(sd).sum()])


def test_fingertip_term_is_the_squared_gap_to_the_prism_surface(twin):
    """w_tips sums, over the four tips, the squared distance from the tip to the prism
    taken as a cylinder (radius AF/2 = 20 mm, half length 40 mm): 0 on or inside it."""
    start = twin.key("home").qpos
    p_obj, q_obj = start[0:3], start[3:7]
    task = ArmHandTask(twin, paper_options(w_tips=30.0), start, designed_grasp_in_palm())
    assert (task.prism_radius_m, task.prism_half_length_m) == pytest.approx((0.020, 0.040), abs=1e-6)
    side = rotate(q_obj, np.array([1.0, 0.0, 0.0]))  # a flat's normal, world frame
    axis = rotate(q_obj, np.array([0.0, 0.0, 1.0]))
    layouts = [  # four tip positions each
        [p_obj + 0.02 * side] * 4,  # on the surface: 0
        [p_obj + 0.01 * side] * 4,  # inside: 0
        [p_obj + 0.03 * side] * 3 + [p_obj],  # three tips 1 cm out: 3e-4
        [p_obj + 0.06 * axis] * 4,  # 2 cm above the top face: 4 x 4e-4
        [p_obj + 0.03 * side + 0.05 * axis] * 4,  # 1 cm out, 1 cm above: 4 x 2e-4
    ]
    sd = _sensordata(twin, *(np.tile(v, (len(layouts), 1)) for v in (p_obj, q_obj, p_obj + [0, 0, 0.1], q_obj)))
    for k, name in enumerate(("ff", "mf", "rf", "th")):
        sd[0, :, sensor_slice(twin, f"{name}_tip_pos")] = [tips[k] for tips in layouts]
    gaps = task.error_terms(sd)["tips"][0]
    np.testing.assert_allclose(gaps, [0.0, 0.0, 3e-4, 16e-4, 8e-4], atol=1e-9)  # the mesh is float32
    no_tips = ArmHandTask(twin, paper_options(), start, designed_grasp_in_palm())
    np.testing.assert_allclose(
        task.stage_costs(sd) - no_tips.stage_costs(sd), 30.0 * task.error_terms(sd)["tips"], atol=1e-12
    )


def test_height_weight_adds_to_the_vertical_part_of_the_world_error_only(twin):
    """w_world_height h: a prism 1 cm below its target costs (w_world_pos + h) x 1e-4 per
    step, one 1 cm beside it w_world_pos x 1e-4, as without the weight."""
    start = twin.key("home").qpos
    rel_pos, rel_quat = designed_grasp_in_palm()
    q_obj = start[3:7]
    palm_quat = quat_mul(q_obj, quat_conj(rel_quat))
    target = start[0:3] + [0.0, -0.20, 0.10]
    objects = np.array([target, target - [0, 0, 0.01], target + [0.01, 0, 0]])
    sd = _sensordata(
        twin, objects, np.tile(q_obj, (3, 1)), objects - rotate(palm_quat, rel_pos), np.tile(palm_quat, (3, 1))
    )
    config = paper_options(w_world_height=90.0)
    costs = ArmHandTask(twin, config, start, (rel_pos, rel_quat)).stage_costs(sd)[0]
    np.testing.assert_allclose(costs, [0.0, 100.0 * 1e-4, 10.0 * 1e-4], atol=1e-12)
    with pytest.raises(ValueError, match="w_world_height"):
        paper_options(w_world_height=-1.0)


def test_designed_contacts_face_the_flats_at_mid_height_thumb_opposite_the_middle_finger():
    contacts = designed_contacts_in_object(0.040)
    assert contacts.shape == (4, 3)
    np.testing.assert_allclose(np.linalg.norm(contacts[:, :2], axis=1), 0.020 + TIP_RADIUS_M)  # touching a flat
    np.testing.assert_allclose(contacts[:, 2], 0.0)
    np.testing.assert_allclose(contacts[3], -contacts[1], atol=1e-15)  # th opposite mf
    angles = np.degrees(np.arctan2(contacts[:, 1], contacts[:, 0]))
    np.testing.assert_allclose(np.diff(angles[:3]) % 360, [300.0, 300.0])  # ff, mf, rf on neighbouring flats


def test_fingertips_to_contacts_cost_tips_on_the_top_face_which_the_surface_gap_does_not(twin):
    """With tips_to_contacts each tip is pulled to its designed contact (the nearest copy
    under the prism's 12 symmetries): 0 at the layout and at the layout turned by 60 deg
    (the same grasp); four tips resting on the top face's centre touch the prism (each
    tip's own radius off the surface) but are 6.1 cm from their contacts."""
    start = twin.key("home").qpos
    p_obj, q_obj = start[0:3], start[3:7]
    contacts = designed_contacts_in_object(0.040)
    turn60 = quat_from_rotvec(np.array([0.0, 0.0, math.pi / 3]))
    on_top = np.tile([0.0, 0.0, 0.040 + TIP_RADIUS_M], (4, 1))
    layouts = [contacts, rotate(turn60, contacts), on_top]  # object frame
    n = len(layouts)
    sd = _sensordata(twin, *(np.tile(v, (n, 1)) for v in (p_obj, q_obj, p_obj + [0, 0, 0.1], q_obj)))
    for k, name in enumerate(("ff", "mf", "rf", "th")):
        sd[0, :, sensor_slice(twin, f"{name}_tip_pos")] = [p_obj + rotate(q_obj, tips[k]) for tips in layouts]
    rel_grasp = designed_grasp_in_palm()
    to_contacts = ArmHandTask(twin, paper_options(w_tips=30.0, tips_to_contacts=True), start, rel_grasp, contacts)
    surface = ArmHandTask(twin, paper_options(w_tips=30.0), start, rel_grasp)
    gaps = to_contacts.error_terms(sd)["tips"][0]
    np.testing.assert_allclose(gaps[:2], 0.0, atol=1e-12)
    assert gaps[2] == pytest.approx(4 * (0.032**2 + 0.052**2), rel=1e-9)
    assert surface.error_terms(sd)["tips"][0][2] == pytest.approx(4 * TIP_RADIUS_M**2, rel=1e-5)
    with pytest.raises(ValueError, match="contacts_in_object"):
        ArmHandTask(twin, paper_options(tips_to_contacts=True), start, rel_grasp)
    made_task, _ = make_arm_hand(twin, ArmHandOptions(w_tips=30.0, tips_to_contacts=True))
    np.testing.assert_allclose(made_task.error_terms(sd)["tips"][0], gaps, atol=1e-9)


def test_gated_fingertip_term_fades_with_the_palm_s_distance_from_its_grasp_pose(twin):
    """tips_gate_m g scales the tips term by exp(-e^2 / g^2), e the palm's distance from
    its designed grasp pose: 1 there, e^-1 at e = g, ~0 far away."""
    start = twin.key("home").qpos
    p_obj, q_obj = start[0:3], start[3:7]
    grasp_pos, grasp_quat = designed_grasp_in_palm()
    palm_quat = quat_mul(q_obj, quat_conj(grasp_quat))  # the designed relative orientation
    palm_at_grasp = p_obj - rotate(palm_quat, grasp_pos)
    offsets = np.array([[0.0, 0.0, 0.0], [0.03, 0.0, 0.0], [0.0, 0.3, 0.0]])  # world frame, m
    n = len(offsets)
    sd = _sensordata(
        twin, np.tile(p_obj, (n, 1)), np.tile(q_obj, (n, 1)), palm_at_grasp + offsets, np.tile(palm_quat, (n, 1))
    )
    for name in ("ff", "mf", "rf", "th"):
        sd[0, :, sensor_slice(twin, f"{name}_tip_pos")] = p_obj + [0.0, 0.0, 0.06]  # 2 cm above the top
    ungated = ArmHandTask(twin, paper_options(w_tips=30.0), start, (grasp_pos, grasp_quat)).error_terms(sd)
    gated = ArmHandTask(twin, paper_options(w_tips=30.0, tips_gate_m=0.03), start, (grasp_pos, grasp_quat))
    terms = gated.error_terms(sd)
    np.testing.assert_allclose(terms["ee_pos"][0], [0.0, 0.03**2, 0.3**2], atol=1e-9)
    np.testing.assert_allclose(terms["tips"][0], ungated["tips"][0] * np.exp([0.0, -1.0, -100.0]), rtol=1e-6)
    with pytest.raises(ValueError, match="tips_gate_m"):
        paper_options(tips_gate_m=-0.01)


def test_canonical_grasp_is_the_symmetric_copy_nearest_the_start(twin, made):
    task, _ = made
    home_palm = twin.key("home").mquat
    rel_start = quat_mul(home_palm * [1, -1, -1, -1], task.q0)
    # The designed grasp faces the other way (fingers +y); its nearest symmetric copy needs no wrist turn.
    assert orientation_error(task.grasp_quat, rel_start, None) < 1e-3  # (home is 1e-4 rad off level)
    _, designed = designed_grasp_in_palm()
    assert orientation_error(designed, rel_start, None) > 3.0


def test_floor_constraint(twin, made):
    task, _ = made
    sd = np.zeros((2, 2, twin.nsensordata))
    sd[1, 1, sensor_slice(twin, "object_floor_contact")] = 1.0
    np.testing.assert_array_equal(task.constraint(None, sd), [[False, False], [False, True]])
    off, _ = make_arm_hand(twin, ArmHandOptions(floor_constraint=False, action_space="joint"))
    assert not off.has_constraint and off.constraint(None, sd) is None


def test_actuator_subset_space_places_the_hand_and_holds_the_rest():
    inner = JointSpace(np.array([-1.0, -1.0]), np.array([1.0, 1.0]))
    space = ActuatorSubsetSpace(inner, (1, 3), np.array([0.5, 0.0, -0.5, 0.0]), -np.ones(4), np.ones(4))
    np.testing.assert_allclose(space.decode(np.array([[0.2, 2.0]])), [[0.5, 0.2, -0.5, 1.0]])
    np.testing.assert_allclose(space.latent_from_control(np.array([0.0, 0.3, 0.0, -0.4])), [0.3, -0.4])
    assert space.dim == 2 and space.ncontrol == 4
    with pytest.raises(ValueError, match="indices"):
        ActuatorSubsetSpace(inner, (1, 1), np.zeros(4), -np.ones(4), np.ones(4))
    with pytest.raises(ValueError, match="fill"):
        ActuatorSubsetSpace(inner, (1, 3), np.full(4, 2.0), -np.ones(4), np.ones(4))


@pytest.mark.parametrize(
    "kwargs, field",
    [
        ({"w_ee_pos": -1.0}, "w_ee_pos"),
        ({"target_dy_m": float("inf")}, "target_dy_m"),
        ({"workspace_x_min_m": 0.9}, "workspace_x_min_m"),
        ({"ee_pos_explore_m": 0.0}, "ee_pos_explore_m"),
        ({"action_space": "arm"}, "action_space"),
        ({"twin_weld_timeconst_s": -0.01}, "twin_weld_timeconst_s"),
        ({"ee_knot_correlation": 1.0}, "ee_knot_correlation"),
        ({"ee_knot_correlation": True}, "ee_knot_correlation"),
        ({"drop_constraint": 1}, "drop_constraint"),
        ({"drop_armed_above_m": 0.0}, "drop_armed_above_m"),
        ({"tips_to_contacts": 1}, "tips_to_contacts"),
        ({"w_world_height": float("nan")}, "w_world_height"),
    ],
)
def test_bad_options_name_the_field(kwargs, field):
    with pytest.raises(ValueError, match=field):
        ArmHandOptions(**kwargs)


# ----------------------------------------------------------------------------- metrics


def test_metrics_on_synthetic_logs():
    t = np.arange(0.0, 10.0, 0.1)
    start, target = np.array([0.55, 0.10, 0.24]), np.array([0.55, -0.10, 0.34])
    # Reach (nothing moves) until 3 s, lift and carry from 3 s to 8 s, then hold.
    s = np.clip((t - 3.0) / 5.0, 0.0, 1.0)[:, None]
    pos = start + s * (target - start)
    clearance = pos[:, 2] - start[2]
    m = arm_hand_metrics(t, pos, target, clearance, np.zeros(t.size, bool))
    # Within 3 cm once the remaining path (22.4 cm over 5 s) is below 3 cm: s >= 1 - 3 / 22.36.
    assert m.success and m.success_time_s == pytest.approx(
        3.0 + 5.0 * (1 - 0.03 / np.linalg.norm(target - start)), abs=0.1
    )
    assert m.lifted and m.lift_time_s == pytest.approx(4.0) and not m.dropped_after_lift
    assert m.min_distance_m == pytest.approx(0.0) and m.final_distance_m == pytest.approx(0.0)
    assert m.completed  # reached and held to the end
    # Reached, then dropped back onto the table at 9 s: a success, but not completed.
    fell = np.where(t < 9.0, pos[:, 2], start[2])
    let_go = arm_hand_metrics(t, np.column_stack([pos[:, :2], fell]), target, fell - start[2], np.zeros(t.size, bool))
    assert let_go.success and not let_go.completed and not let_go.dropped_after_lift
    # Lifted, carried halfway, dropped back onto the table.
    half = np.where(t < 5.5, pos[:, 2], start[2])
    dropped = arm_hand_metrics(t, np.column_stack([pos[:, :2], half]), target, half - start[2], np.zeros(t.size, bool))
    assert not dropped.success and dropped.lifted and dropped.dropped_after_lift
    # Pushed off the table: samples after the floor contact do not count.
    floor = t >= 2.0
    pushed = arm_hand_metrics(t, np.where(floor[:, None], target, start), target, np.zeros(t.size), floor)
    assert not pushed.success and pushed.floor_time_s == pytest.approx(2.0) and not pushed.lifted
    assert not dropped.completed and not pushed.completed
    with pytest.raises(ValueError, match="target_pos"):
        arm_hand_metrics(t, pos, target[:2], clearance, floor)


def test_run_metrics_from_a_logged_qpos(twin):
    start = twin.key("home").qpos
    t = np.arange(0.0, 4.0, 0.05)
    qpos = np.tile(start, (t.size, 1))
    s = np.clip((t - 1.0) / 2.0, 0.0, 1.0)[:, None]
    qpos[:, 0:3] = start[0:3] + s * np.array([0.0, -0.20, 0.10])
    m = arm_hand_run_metrics(t, qpos, twin, {"target_dz_m": 0.10})
    assert m["success"] and m["lifted"] and not m["dropped_after_lift"] and m["floor_time_s"] is None
    np.testing.assert_allclose(m["target_pos_m"], start[0:3] + [0.0, -0.20, 0.10])
    far = arm_hand_run_metrics(t, qpos, twin, {"target_dx_m": 0.2})
    assert not far["success"] and far["min_distance_m"] == pytest.approx(0.2)


def test_registry_entry(twin):
    from primpc_drake.tasks.registry import get_task

    entry = get_task("arm-hand")
    assert entry.keyframe == "home" and entry.metrics is not None
    task, space = entry.make(twin, {"target_dy_m": -0.1, "action_space": "no_residual"})
    np.testing.assert_allclose(task.target_pos - task.p0, [0.0, -0.1, 0.1])
    assert space.dim == space.hand.inner.primitive.dim + 6


def test_the_plant_scene_is_the_twin_with_a_joint_level_arm(twin):
    """The plant's Panda is driven by torques (the impedance law), the twin's by the weld;
    everything the estimator maps between them -- qpos/qvel layout, actuated joints, the
    keyframe, the mocap body -- is the same."""
    from primpc_drake.tasks.registry import get_task

    plant = get_task("arm-hand").build_arm_plant(SceneConfig(), 0.001)
    assert (plant.nq, plant.nv, plant.nu, plant.nmocap) == (twin.nq, twin.nv, twin.nu, twin.nmocap) == (30, 29, 23, 1)
    np.testing.assert_array_equal(plant.actuator_trnid, twin.actuator_trnid)
    np.testing.assert_array_equal(plant.key("home").qpos, twin.key("home").qpos)
    np.testing.assert_array_equal(plant.key("home").mpos, twin.key("home").mpos)
    assert plant.eq("ee_weld").active0 == 0 and twin.eq("ee_weld").active0 == 1
    arm = [plant.actuator(f"arm/actuator{i + 1}") for i in range(7)]
    assert [a.ctrlrange[1] for a in arm] == [87.0] * 4 + [12.0] * 3  # Franka joint torque limits, Nm
    assert all(twin.actuator(f"arm/actuator{i + 1}").gainprm[0] == 0.0 for i in range(7))
    # The hand is the same in both.
    hand = [i for i in range(twin.nu) if twin.actuator(i).name.startswith("hand/")]
    np.testing.assert_array_equal(plant.actuator_gainprm[hand], twin.actuator_gainprm[hand])
    np.testing.assert_array_equal(plant.actuator_biasprm[hand], twin.actuator_biasprm[hand])


def test_the_twin_follows_a_palm_step_as_the_arm_law_does_and_the_hand_as_commanded(twin):
    """A 20 cm step of the palm target: with ``twin_follows_law`` the twin's copy leaves the
    measured palm at rest, never faster than the law's 0.5 m/s nor accelerating past its
    10 m/s^2, and arrives; the hand's entries pass through; without it nothing changes."""
    from primpc_drake.scenes.cartesian_impedance import CartesianImpedanceConfig

    law = CartesianImpedanceConfig()
    follows, _ = make_arm_hand(twin, ArmHandOptions())  # on by default
    plain, _ = make_arm_hand(twin, ArmHandOptions(twin_follows_law=False))
    data, x0 = _x0(twin)
    palm = data.body("hand/palm")
    steps, dt = 80, twin.opt.timestep
    controls = np.zeros((2, steps, twin.nu + 7))
    controls[:, :, : twin.nu] = np.linspace(0.0, 1.0, twin.nu)
    controls[:, :, twin.nu : twin.nu + 3] = palm.xpos + np.array([0.0, 0.2, 0.0])
    controls[:, :, twin.nu + 3 :] = palm.xquat
    assert plain.rollout_controls(controls, x0) is controls
    shaped = follows.rollout_controls(controls, x0)
    assert shaped.shape == controls.shape and np.array_equal(shaped[..., : twin.nu], controls[..., : twin.nu])
    path = np.concatenate((np.broadcast_to(palm.xpos, (2, 1, 3)), shaped[:, :, twin.nu : twin.nu + 3]), axis=1)
    speed = np.linalg.norm(np.diff(path, axis=1), axis=-1) / dt
    assert np.all(speed[:, 0] <= law.max_acceleration_m_s2 * dt + 1e-9)  # from rest
    assert speed.max() <= law.max_speed_m_s + 1e-9 and speed.max() > 0.9 * law.max_speed_m_s
    assert np.all(np.abs(np.diff(speed, axis=1)) <= law.max_acceleration_m_s2 * dt + 1e-9)
    np.testing.assert_allclose(shaped[:, -1, twin.nu : twin.nu + 3], controls[:, -1, twin.nu : twin.nu + 3], atol=1e-6)
    np.testing.assert_allclose(np.abs(shaped[:, :, twin.nu + 3 :] @ palm.xquat), 1.0, atol=1e-9)


def test_a_rollout_may_not_tip_the_standing_prism_past_the_limit_unless_it_lies_already(twin):
    task, _ = make_arm_hand(twin, ArmHandOptions(tip_limit_deg=45.0))
    plain, _ = make_arm_hand(twin, ArmHandOptions())
    quat, floor = sensor_slice(twin, "object_quat"), sensor_slice(twin, "object_floor_contact")
    sensordata = np.zeros((4, 1, twin.nsensordata))
    for n, deg in enumerate((0.0, 30.0, 60.0, 170.0)):  # 170: upside down is upright too
        sensordata[n, 0, quat] = quat_from_rotvec(np.array([math.radians(deg), 0.0, 0.0]))
    _, x0 = _x0(twin)
    task.update_reference(0.0, x0)
    assert task.has_constraint and task.constraint(None, sensordata)[:, 0].tolist() == [False, False, True, False]
    assert plain.constraint(None, sensordata)[:, 0].tolist() == [False] * 4  # off: the floor contact only
    sensordata[0, 0, floor] = 1.0
    assert task.constraint(None, sensordata)[:, 0].tolist() == [True, False, True, False]
    lying = x0.copy()
    lying[1 + 3 : 1 + 7] = quat_from_rotvec(np.array([math.radians(80.0), 0.0, 0.0]))
    task.update_reference(0.1, lying)  # knocked over already: only the floor still counts
    assert task.reference_state() == (True, False)
    assert task.constraint(None, sensordata)[:, 0].tolist() == [True, False, False, False]


def test_a_carried_prism_may_not_be_set_down_until_it_rests_on_the_table_again(twin):
    task, _ = make_arm_hand(twin, ArmHandOptions(drop_constraint=True))
    table, floor = sensor_slice(twin, "object_table_contact"), sensor_slice(twin, "object_floor_contact")
    sensordata = np.zeros((3, 1, twin.nsensordata))
    sensordata[1, 0, table] = 1.0  # back on the table
    sensordata[2, 0, floor] = 1.0  # on the floor
    _, x0 = _x0(twin)

    def measured(dz_m):  # the start pose raised by dz_m (the prism stands on the table at 0)
        x = x0.copy()
        x[1 + 2] += dz_m
        return x

    task.update_reference(0.0, x0)
    assert task.has_constraint and task.reference_state() == (False, False)
    assert task.constraint(None, sensordata)[:, 0].tolist() == [False, False, True]  # standing: the floor only
    task.update_reference(0.1, measured(0.05))  # carried 5 cm up: armed
    assert task.reference_state() == (False, True)
    assert task.constraint(None, sensordata)[:, 0].tolist() == [False, True, True]
    task.update_reference(0.2, measured(0.01))  # sinking in the hand, 1 cm up: still carried
    assert task.constraint(None, sensordata)[:, 0].tolist() == [False, True, True]
    task.update_reference(0.3, measured(0.001))  # resting on the table: it must be grasped again
    assert task.reference_state() == (False, False)
    assert task.constraint(None, sensordata)[:, 0].tolist() == [False, False, True]
    task.set_reference_state((False, True))
    assert task.constraint(None, sensordata)[:, 0].tolist() == [False, True, True]
    plain, _ = make_arm_hand(twin, ArmHandOptions())
    plain.update_reference(0.1, measured(0.05))
    assert plain.constraint(None, sensordata)[:, 0].tolist() == [False, False, True]  # off by default


def test_the_drop_as_a_cost_charges_each_step_a_carried_prism_touches_the_table(twin):
    """w_drop w: armed as the drop constraint (carried 2 cm up, disarmed resting again), each
    rollout step with the prism on the table costs w more and nothing is rejected: when the
    twin predicts a slip in every candidate, they are still ranked."""
    task, _ = make_arm_hand(twin, ArmHandOptions(w_drop=50.0))
    plain, _ = make_arm_hand(twin, ArmHandOptions(w_drop=0.0))
    table = sensor_slice(twin, "object_table_contact")
    key = twin.key("home")
    sensordata = _sensordata(twin, *(np.tile(v, (4, 1)) for v in (key.qpos[0:3], key.qpos[3:7], key.mpos, key.mquat)))
    sensordata[0, 1:3, table] = 1.0  # on the table at steps 1 and 2
    _, x0 = _x0(twin)
    carried = x0.copy()
    carried[1 + 2] += 0.05
    assert task.constraint(None, sensordata)[0].tolist() == [False] * 4  # the floor only, as without it
    task.update_reference(0.0, x0)  # standing on the table: nothing to drop
    np.testing.assert_allclose(task.stage_costs(sensordata), plain.stage_costs(sensordata), atol=1e-12)
    task.update_reference(0.1, carried)
    np.testing.assert_allclose(
        task.stage_costs(sensordata) - plain.stage_costs(sensordata), [[0.0, 50.0, 50.0, 0.0]], atol=1e-12
    )
    assert task.constraint(None, sensordata)[0].tolist() == [False] * 4
    task.update_reference(0.2, x0)  # resting again: disarmed
    np.testing.assert_allclose(task.stage_costs(sensordata), plain.stage_costs(sensordata), atol=1e-12)
    with pytest.raises(ValueError, match="w_drop"):
        ArmHandOptions(w_drop=-1.0)


def test_the_defaults_are_the_settings_the_arm_hand_campaign_measured():
    """``campaigns/arm_hand.yaml``'s arm-hand condition states its options in full; the
    task's defaults are those, and paper_options() is the paper's two-term cost."""
    campaign = load_campaign(pathlib.Path(__file__).parents[1] / "campaigns" / "arm_hand.yaml")
    (ours,) = [c for c in campaign.conditions if c.task == "arm-hand"]
    defaults = ArmHandOptions()
    assert ours.task_options and {k: getattr(defaults, k) for k in ours.task_options} == dict(ours.task_options)
    paper = paper_options()
    assert (paper.w_world_pos, paper.w_world_rot, paper.w_ee_pos, paper.w_ee_rot) == (10.0, 0.5, 10.0, 0.5)
    extras = ("w_world_height", "w_tips", "w_drop")
    assert [getattr(paper, k) for k in extras] == [0.0, 0.0, 0.0] and not paper.tips_to_contacts
    assert (
        dataclasses.replace(
            defaults,
            w_world_height=0.0,
            w_tips=0.0,
            w_drop=0.0,
            tips_to_contacts=False,
            twin_follows_law=False,
        )
        == paper
    )
