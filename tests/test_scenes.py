"""The scenes compile, expose the names the planner relies on, and reject bad input."""

import math

import mujoco
import numpy as np
import pytest

from primpc_drake.scenes.arm_hand_scene import ArmHandSceneConfig, build_arm_hand_model
from primpc_drake.scenes.hand_scene import HandSceneConfig, build_hand_model
from primpc_drake.scenes.hex_prism import hex_prism_vertices
from primpc_drake.scenes.ik import site_position_ik


@pytest.mark.parametrize("af_m", [0.035, 0.040, 0.045, 0.025, 0.060])
def test_hand_scene_compiles_for_any_positive_size(af_m):
    model = build_hand_model(HandSceneConfig(object_af_m=af_m))
    assert model.nu == 16
    assert model.joint("object_free").qposadr[0] == 0
    # The compiled mesh is the prism asked for: its bounding box spans the across-corners
    # width along x and the across-flats width along y.
    vert = model.mesh_vert[model.mesh_vertadr[0] : model.mesh_vertadr[0] + model.mesh_vertnum[0]]
    extent = vert.max(axis=0) - vert.min(axis=0)
    np.testing.assert_allclose(sorted(extent[:2]), sorted([af_m, 2 * af_m / math.sqrt(3)]), rtol=1e-5)
    for name in ("object_pos", "object_quat", "ff_tip_pos", "th_tip_pos", "object_table_contact"):
        assert model.sensor(name).id >= 0


def test_hex_prism_geometry():
    vertices = hex_prism_vertices(0.04, 0.08)
    assert vertices.shape == (12, 3)
    radial = np.linalg.norm(vertices[:, :2], axis=1)
    np.testing.assert_allclose(radial, 0.04 / math.sqrt(3))
    np.testing.assert_allclose(np.abs(vertices[:, 2]), 0.04)  # half the length


def test_actuators_are_stiffer_than_menagerie_and_torque_limited():
    model = build_hand_model(HandSceneConfig())
    np.testing.assert_allclose(model.actuator_gainprm[:, 0], 3.0)
    np.testing.assert_allclose(model.actuator_biasprm[:, 1:3], [[-3.0, -0.1]] * 16)
    assert model.actuator_forcelimited.all()
    np.testing.assert_allclose(model.actuator_forcerange, [[-0.7, 0.7]] * 16)


def test_palm_faces_the_table():
    model = build_hand_model(HandSceneConfig())
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    palm = model.body("hand/palm").id
    palm_normal = data.xmat[palm].reshape(3, 3)[:, 0]  # palm frame x = out of the palm face
    assert palm_normal[2] < -0.99
    # The object hangs between the palm and the table, clear of both.
    z = data.qpos[2]
    assert 0.0 < z - 0.04 and z + 0.04 < data.xpos[palm][2]


@pytest.mark.parametrize(
    "kwargs, field",
    [
        ({"object_af_m": 0.0}, "object_af_m"),
        ({"object_af_m": float("nan")}, "object_af_m"),
        ({"object_mass_kg": -1.0}, "object_mass_kg"),
        ({"timestep_s": 0.0}, "timestep_s"),
        ({"hand_quat_wxyz": (0, 0, 0, 0)}, "hand_quat_wxyz"),
        ({"hand_pos_m": (0, 0)}, "hand_pos_m"),
        ({"integrator": "leapfrog"}, "integrator"),
    ],
)
def test_bad_hand_config_names_the_field(kwargs, field):
    with pytest.raises(ValueError, match=field):
        HandSceneConfig(**kwargs)


def test_twin_and_plant_timesteps_differ():
    assert build_hand_model(HandSceneConfig(timestep_s=0.01)).opt.timestep == 0.01
    assert build_hand_model(HandSceneConfig(timestep_s=0.002)).opt.timestep == 0.002


def test_arm_hand_scene_starts_away_and_can_reach_the_object():
    config = ArmHandSceneConfig()
    model = build_arm_hand_model(config)
    assert model.nu == 23
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("home").id)
    mujoco.mj_forward(model, data)
    palm = data.site("palm_center").xpos
    obj = data.body("object").xpos
    assert np.linalg.norm(palm - obj) > 0.25  # starts away from the object
    # The palm can be brought 4 cm above the object's top using the arm's joints alone.
    target = obj + np.array([0.0, 0.0, config.object_length_m / 2 + 0.04])
    arm_joints = np.array([model.joint(f"arm/joint{i}").id for i in range(1, 8)])
    site_position_ik(model, data, "palm_center", target, arm_joints)
    assert np.linalg.norm(data.site("palm_center").xpos - target) < 0.005
    # Resting object on the table, not on the floor.
    assert data.sensordata[model.sensor("object_floor_contact").adr[0]] == 0
