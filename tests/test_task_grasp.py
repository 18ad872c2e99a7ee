"""Grasp task: start scene, cost on hand-made states, action spaces, the shipped
simulated primitive, and the lift metrics on synthetic logs."""

import math
import pathlib

import mujoco
import numpy as np
import pytest

from primpc_drake.core.mujoco_sensors import sensor_slice
from primpc_drake.planning.action_spaces import JointSpace, PrimitiveResidualSpace
from primpc_drake.primitives.io import load_primitive
from primpc_drake.primitives.ninapro import FLEXION_ACTUATORS
from primpc_drake.scenes.grasp_scene import OPEN_POSTURE, GraspSceneConfig, build_grasp_scene
from primpc_drake.tasks.grasp import (
    DEFAULT_GRASP_PRIMITIVE,
    GraspOptions,
    GraspTask,
    grasp_metrics,
    grasp_run_metrics,
    make_grasp,
    object_vertices_body,
    prism_clearance,
    table_top_z,
)

EXCLUDED = ("hand/ffa0", "hand/mfa0", "hand/rfa0", "hand/tha0", "hand/tha1")


@pytest.fixture(scope="module")
def twin():
    return build_grasp_scene(GraspSceneConfig(timestep_s=0.01))


def _sensordata(model, positions, quats):
    positions, quats = np.asarray(positions, float), np.asarray(quats, float)
    sd = np.zeros(positions.shape[:-1] + (model.nsensordata,))
    sd[..., sensor_slice(model, "object_pos")] = positions
    sd[..., sensor_slice(model, "object_quat")] = quats
    return sd


def test_start_pose_rests_the_prism_on_the_table_under_the_open_hand(twin):
    data = mujoco.MjData(twin)
    mujoco.mj_resetDataKeyframe(twin, data, twin.key("open").id)
    mujoco.mj_forward(twin, data)
    assert data.qpos[2] == pytest.approx(0.040, abs=5e-4)  # centre at L/2: standing on its end face
    assert data.sensordata[sensor_slice(twin, "object_table_contact")][0] > 0
    np.testing.assert_allclose(twin.key("open").ctrl, OPEN_POSTURE)
    palm = twin.body("hand/palm").id
    hand_bodies = {b for b in range(twin.nbody) if twin.body(b).name.startswith("hand/")}
    obj = twin.body("object").id
    for contact in data.contact[: data.ncon]:
        bodies = {int(twin.geom_bodyid[contact.geom1]), int(twin.geom_bodyid[contact.geom2])}
        assert not (obj in bodies and bodies & hand_bodies), "the open hand touches the prism"
    # Under the palm, 5 cm below the rotation grasp's centre height (~9 cm).
    assert np.linalg.norm(data.qpos[0:2] - data.xpos[palm][0:2]) < 0.02
    # The same keyframe for plant and twin (found once on a 2 ms reference).
    np.testing.assert_array_equal(build_grasp_scene().key("open").qpos, twin.key("open").qpos)


def test_cost_matches_hand_computation(twin):
    start = twin.key("open").qpos
    task = GraspTask(twin, GraspOptions(w_height=10.0), start)  # the paper's weights
    z0 = start[2]
    tilt = 0.2  # rad about the world x axis, applied after the start orientation
    q = np.array([math.cos(tilt / 2), math.sin(tilt / 2), 0, 0])
    quat = np.array(
        [
            q[0] * start[3] - q[1] * start[4],
            q[0] * start[4] + q[1] * start[3],
            q[0] * start[5] - q[1] * start[6],
            q[0] * start[6] + q[1] * start[5],
        ]
    )  # q * q0
    positions = [[[0.0, 0.0, z0], [0.0, 0.0, z0 + 0.03]], [[0.0, 0.0, z0 + 0.10], [0.0, 0.0, z0 + 0.12]]]
    quats = [[start[3:7], start[3:7]], [start[3:7], quat]]
    costs = task.stage_costs(_sensordata(twin, positions, quats))
    expected = [[10 * 0.10**2, 10 * 0.07**2], [0.0, 10 * 0.02**2 + tilt**2]]
    np.testing.assert_allclose(costs, expected, atol=1e-12)
    np.testing.assert_allclose(
        task.running_cost(None, _sensordata(twin, positions, quats), None), np.sum(expected, axis=1)
    )
    assert task.z_des == pytest.approx(z0 + 0.10)
    assert not task.has_constraint and task.constraint(None, None) is None


def test_primitive_space_spans_flexion_and_leaves_abduction_to_the_residual(twin):
    task, space = make_grasp(twin)
    assert isinstance(space, PrimitiveResidualSpace)
    names = [twin.actuator(i).name for i in range(twin.nu)]
    rows = [names.index(n) for n in EXCLUDED]
    np.testing.assert_array_equal(space.primitive.basis[rows], 0.0)
    np.testing.assert_allclose(space.primitive.q_bar[rows], np.asarray(OPEN_POSTURE)[rows])  # their mean: open
    assert space.dim == space.primitive.dim + 16
    open_ctrl = twin.key("open").ctrl
    np.testing.assert_allclose(space.decode(space.latent_from_control(open_ctrl)), open_ctrl, atol=1e-12)
    _, no_residual = make_grasp(twin, GraspOptions(action_space="no_residual"))
    assert no_residual.dim == no_residual.primitive.dim
    _, joint = make_grasp(twin, GraspOptions(action_space="joint"))
    assert isinstance(joint, JointSpace) and joint.dim == 16
    np.testing.assert_allclose(joint.floors()[0], 0.3)  # the grasp's measured floors, 0.3 / 0.03 rad
    np.testing.assert_allclose(joint.floors()[1], 0.03)
    # Grasping keeps the clamp latch by default (tasks.action_space_options); the option reaches the space.
    assert space.absorb_clamp is False
    assert make_grasp(twin, GraspOptions(absorb_clamp=True))[1].absorb_clamp is True


@pytest.mark.slow
def test_shipped_primitive_is_simulated_labelled_so_and_rebuilt_by_its_script(tmp_path):
    import runpy

    shipped = load_primitive(DEFAULT_GRASP_PRIMITIVE)
    assert shipped.joint_names == FLEXION_ACTUATORS  # the joints a NinaPro primitive spans
    assert "NOT human" in shipped.metadata["source"] and shipped.metadata["script"] == "tools/make_grasp_primitive.py"
    assert shipped.explained_variance.sum() >= 0.9
    script = pathlib.Path(__file__).resolve().parents[1] / "tools" / "make_grasp_primitive.py"
    runpy.run_path(str(script))["main"](["--out", str(tmp_path / "g.npz")])
    rebuilt = load_primitive(tmp_path / "g.npz")
    for name in ("q_bar", "basis", "coef_min", "coef_max", "explained_variance"):
        np.testing.assert_allclose(getattr(rebuilt, name), getattr(shipped, name), atol=1e-9, err_msg=name)


def test_a_primitive_over_other_joints_is_refused(twin, tmp_path):
    from primpc_drake.primitives.io import save_primitive
    from primpc_drake.primitives.primitive import Primitive

    other = Primitive(("hand/lfa1",), np.zeros(1), np.ones((1, 1)), np.array([-1.0]), np.array([1.0]), np.array([1.0]))
    save_primitive(other, tmp_path / "other.npz")
    with pytest.raises(ValueError, match="missing.*lfa1"):
        make_grasp(twin, GraspOptions(primitive_file=str(tmp_path / "other.npz")))


@pytest.mark.parametrize(
    "kwargs, field",
    [
        ({"w_height": -1.0}, "w_height"),
        ({"action_space": "free"}, "action_space"),
        ({"residual_explore_rad": 0.02}, "residual_explore_rad"),  # below the refine floor 0.03
        ({"coef_refine_scale": 0.0}, "coef_refine_scale"),
        ({"success_lift_m": float("nan")}, "success_lift_m"),
        ({"absorb_clamp": 1.0}, "absorb_clamp"),
    ],
)
def test_bad_options_name_the_field(kwargs, field):
    with pytest.raises(ValueError, match=field):
        GraspOptions(**kwargs)


# ----------------------------------------------------------------------------- metrics


def test_clearance_is_the_lowest_vertex_above_the_table(twin):
    vertices = object_vertices_body(twin)
    assert vertices.shape == (12, 3)
    upright = np.array([1.0, 0.0, 0.0, 0.0])
    on_side = np.array([math.cos(math.pi / 4), math.sin(math.pi / 4), 0.0, 0.0])  # 90 deg about x
    clearance = prism_clearance(np.array([[0, 0, 0.10], [0, 0, 0.10]]), np.stack([upright, on_side]), vertices, 0.0)
    # Upright: half the length below the centre; on its side: a corner, AF / sqrt(3) below.
    np.testing.assert_allclose(clearance, [0.10 - 0.040, 0.10 - 0.040 / math.sqrt(3)], atol=1e-9)
    assert table_top_z(twin) == pytest.approx(0.0)


def test_grasp_metrics_on_synthetic_logs():
    t = np.arange(0.0, 3.0, 0.01)
    clearance = np.clip((t - 1.0) * 0.1, 0.0, None)  # lifted from t = 1 s at 10 cm/s
    m = grasp_metrics(t, clearance)
    assert m.success and m.lift_time_s == pytest.approx(1.5, abs=0.011)
    assert m.max_clearance_m == pytest.approx(0.199) and m.longest_lift_s == pytest.approx(1.49, abs=0.011)
    # A flick: 5 cm for 0.1 s, then back down. Success by the paper's rule, not with a hold.
    flick = np.where((t > 1.0) & (t < 1.1), 0.06, 0.0)
    assert grasp_metrics(t, flick).success
    held = grasp_metrics(t, flick, min_hold_s=0.5)
    assert not held.success and held.lift_time_s is None and held.longest_lift_s == pytest.approx(0.09, abs=0.011)
    # Never lifted: pushed around on the table.
    pushed = grasp_metrics(t, np.zeros_like(t), tilt_rad=np.linspace(0, 0.5, t.size))
    assert not pushed.success and pushed.max_tilt_deg == pytest.approx(math.degrees(0.5))
    with pytest.raises(ValueError, match="strictly increasing"):
        grasp_metrics(t[::-1], clearance)
    with pytest.raises(ValueError, match="one length"):
        grasp_metrics(t, clearance[:-1])


def test_run_metrics_from_a_logged_qpos(twin):
    start = twin.key("open").qpos
    t = np.arange(0.0, 2.0, 0.01)
    qpos = np.tile(start, (t.size, 1))
    qpos[:, 2] += np.clip(t - 0.5, 0.0, 0.07)  # lifted 7 cm, straight up, from t = 0.5 s
    m = grasp_run_metrics(np.concatenate([[0.0], t]), np.vstack([qpos[:1], qpos]), twin, {})  # a repeated t=0 row
    assert m["success"] and m["lift_time_s"] == pytest.approx(0.55, abs=0.011)
    assert m["height_gain_m"] == pytest.approx(0.07)
    assert m["max_clearance_m"] == pytest.approx(0.07, abs=1e-3)
    assert not grasp_run_metrics(t, qpos, twin, {"success_lift_m": 0.08})["success"]


def test_registry_entry_builds_the_scene_and_rejects_unknown_options():
    from primpc_drake.tasks.registry import TASKS, get_task
    from primpc_drake.tasks.scenes import SceneConfig

    assert list(TASKS) == ["hold", "rotation", "grasp", "reorientation", "arm-hand"]
    entry = get_task("grasp")
    model = entry.build_scene(SceneConfig(), 0.01)
    assert entry.keyframe == "open" and model.opt.timestep == 0.01
    task, space = entry.make(model, {"w_rot": 0, "action_space": "joint"})  # an int for a float field
    assert task.config.w_rot == 0.0 and isinstance(space, JointSpace)
    with pytest.raises(ValueError, match=r"unknown task option\(s\) \['lift_m'\]"):
        entry.make(model, {"lift_m": 0.1})
