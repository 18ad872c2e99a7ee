"""Action spaces: decoding formulas, clamping, floors, inverse maps, the mocap control
layout, and quaternion decoding; plus Primitive validation."""

import mujoco
import numpy as np
import pytest

from primpc_drake.core.mujoco_model import actuator_ctrl_range
from primpc_drake.core.quaternions import quat_from_rotvec, quat_mul, rotvec_from_quat
from primpc_drake.planning.action_spaces import ArmHandSpace, JointSpace, PrimitiveResidualSpace
from primpc_drake.planning.action_spaces.arm_hand import ActuatorSubsetSpace
from primpc_drake.planning.rollout import RolloutEngine
from primpc_drake.primitives.primitive import Primitive

LOW = np.array([-0.5, -0.2, 0.0, -1.0])
HIGH = np.array([0.5, 1.6, 1.7, 1.0])

# A hand of two actuated fingers whose mount is welded to a mocap body (the arm-hand
# twin in miniature).
MOCAP_XML = """
<mujoco>
  <option timestep="0.01" gravity="0 0 0"/>
  <worldbody>
    <body name="target" mocap="true" pos="0 0 0.5"/>
    <body name="mount" pos="0 0 0.5">
      <freejoint/>
      <geom type="box" size="0.05 0.05 0.02" mass="1"/>
      <body name="finger1"><joint name="j1" axis="0 1 0" range="-1 1"/>
        <geom type="capsule" fromto="0 0 0 0.1 0 0" size="0.01" mass="0.05"/></body>
      <body name="finger2"><joint name="j2" axis="0 1 0" range="-1 1"/>
        <geom type="capsule" fromto="0 0 0 -0.1 0 0" size="0.01" mass="0.05"/></body>
    </body>
  </worldbody>
  <equality><weld body1="mount" body2="target" solref="0.02 1"/></equality>
  <actuator>
    <position joint="j1" kp="5" ctrlrange="-1 1"/>
    <position joint="j2" kp="5" ctrlrange="-0.5 0.8"/>
  </actuator>
</mujoco>
"""


def make_primitive(n=4, d=2, seed=0):
    basis, _ = np.linalg.qr(np.random.default_rng(seed).normal(size=(n, d)))
    return Primitive(
        joint_names=tuple(f"j{i}" for i in range(n)),
        q_bar=np.array([0.0, 0.7, 0.8, 0.0])[:n],
        basis=basis,
        coef_min=np.array([-0.4, -0.1]),
        coef_max=np.array([0.6, 0.3]),
        explained_variance=np.array([0.7, 0.2]),
        metadata={"source": "test"},
    )


def arm_hand_space(**kwargs):
    hand = JointSpace(np.array([-1.0, -0.5]), np.array([1.0, 0.8]))
    return ArmHandSpace(hand, pos_low_m=[-1, -1, 0], pos_high_m=[1, 1, 1], **kwargs)


# ----------------------------------------------------------------------------- joint space


def test_joint_space_is_identity_clamped_to_range():
    space = JointSpace(LOW, HIGH, sigma_explore=1.0, sigma_refine=0.1)
    assert space.dim == space.ncontrol == 4
    latent = np.array([[0.1, 2.0, -3.0, 0.3]])
    np.testing.assert_array_equal(space.decode(latent), [[0.1, 1.6, 0.0, 0.3]])
    explore, refine = space.floors()
    np.testing.assert_array_equal(explore, 1.0)
    np.testing.assert_array_equal(refine, 0.1)
    np.testing.assert_array_equal(space.latent_from_control(np.array([0.1, 0.2, 0.3, 0.4])), [0.1, 0.2, 0.3, 0.4])


def test_joint_space_rejects_bad_arguments():
    with pytest.raises(ValueError, match="explore > refine"):
        JointSpace(LOW, HIGH, sigma_explore=0.1, sigma_refine=0.1)
    with pytest.raises(ValueError, match="ctrl_low <= ctrl_high"):
        JointSpace(HIGH, LOW)
    with pytest.raises(ValueError, match=r"latent must have shape \(\.\.\., 4\)"):
        JointSpace(LOW, HIGH).decode(np.zeros((2, 3)))
    with pytest.raises(ValueError, match="control must be finite"):
        JointSpace(LOW, HIGH).latent_from_control(np.array([0.0, np.nan, 0.0, 0.0]))


def test_actuator_ctrl_range_requires_limited_actuators():
    model = mujoco.MjModel.from_xml_string(MOCAP_XML)
    low, high = actuator_ctrl_range(model)
    np.testing.assert_array_equal(low, [-1.0, -0.5])
    unlimited = mujoco.MjModel.from_xml_string(MOCAP_XML.replace('ctrlrange="-1 1"', 'ctrllimited="false"'))
    with pytest.raises(ValueError, match="no ctrl range"):
        actuator_ctrl_range(unlimited)


# ------------------------------------------------------------------- primitive + residual


def test_primitive_residual_decodes_qbar_plus_phi_z_plus_dq():
    prim = make_primitive()
    space = PrimitiveResidualSpace(prim, LOW, HIGH)
    assert space.dim == 2 + 4
    z = np.array([0.2, -0.1])
    dq = np.array([0.05, -0.02, 0.01, 0.0])
    expected = np.clip(prim.q_bar + prim.basis @ z + dq, LOW, HIGH)
    np.testing.assert_allclose(space.decode(np.concatenate([z, dq])), expected)


def test_paper_floors_for_coefficients_and_residuals():
    prim = make_primitive()
    explore, refine = PrimitiveResidualSpace(prim, LOW, HIGH).floors()
    # range_j = p_max - p_min = (1.0, 0.4): floors range_j and 0.3 range_j; residual 1.0 / 0.1 rad.
    np.testing.assert_allclose(explore, [1.0, 0.4, 1.0, 1.0, 1.0, 1.0])
    np.testing.assert_allclose(refine, [0.3, 0.12, 0.1, 0.1, 0.1, 0.1])


def test_no_residual_drops_dq_from_the_latent():
    prim = make_primitive()
    space = PrimitiveResidualSpace(prim, LOW, HIGH, residual=False)
    assert space.dim == 2
    z = np.array([[0.3, 0.1]])
    np.testing.assert_allclose(space.decode(z), np.clip(prim.q_bar + z @ prim.basis.T, LOW, HIGH))
    # latent_from_control projects onto the primitive subspace: the nearest command it can make.
    u = prim.q_bar + prim.basis @ [0.25, -0.05]
    np.testing.assert_allclose(space.latent_from_control(u), [0.25, -0.05], atol=1e-12)


def test_latent_from_control_round_trips_with_residual():
    space = PrimitiveResidualSpace(make_primitive(), LOW, HIGH)
    u = np.array([0.3, 1.2, 0.1, -0.7])
    np.testing.assert_allclose(space.decode(space.latent_from_control(u)), u, atol=1e-12)


def test_project_lets_the_residual_absorb_the_command_clamp():
    prim = make_primitive()
    space = PrimitiveResidualSpace(prim, LOW, HIGH)
    z = np.array([0.5, 0.2])
    raw_dq = np.array([0.9, 0.1, -1.3, 0.0])
    latent = np.concatenate([z, raw_dq])[None]
    unclamped = prim.q_bar + prim.basis @ z + raw_dq
    assert unclamped[0] > HIGH[0] and unclamped[2] < LOW[2]  # joints 0 and 2 past their limits
    projected = space.project(latent)
    np.testing.assert_array_equal(projected[0, :2], z)  # the coefficients are kept
    raw = prim.q_bar + prim.basis @ z + projected[0, 2:]
    assert np.all(raw >= LOW - 1e-12) and np.all(raw <= HIGH + 1e-12)
    np.testing.assert_allclose(space.decode(projected), space.decode(latent), atol=1e-12)
    inside = np.concatenate([z, [0.05, 0.0, 0.1, 0.0]])
    np.testing.assert_allclose(space.project(inside), inside, atol=1e-12)


def test_project_without_residual_is_the_box_clip():
    space = PrimitiveResidualSpace(make_primitive(), LOW, HIGH, residual=False)
    expected = [[space.latent_high[0], space.latent_low[1]]]
    np.testing.assert_array_equal(space.project(np.array([[10.0, -10.0]])), expected)


def test_primitive_must_match_the_actuators():
    with pytest.raises(ValueError, match="Primitive.embedded"):
        PrimitiveResidualSpace(make_primitive(n=3), LOW, HIGH)


def test_primitive_validation_errors():
    good = make_primitive()
    fields = dict(
        joint_names=good.joint_names,
        q_bar=good.q_bar,
        basis=good.basis,
        coef_min=good.coef_min,
        coef_max=good.coef_max,
        explained_variance=good.explained_variance,
    )
    with pytest.raises(ValueError, match="orthonormal"):
        Primitive(**{**fields, "basis": 2 * good.basis})
    with pytest.raises(ValueError, match=r"Primitive.q_bar must have shape \(4,\)"):
        Primitive(**{**fields, "q_bar": np.zeros(3)})
    with pytest.raises(ValueError, match="Primitive.q_bar must be finite"):
        Primitive(**{**fields, "q_bar": np.array([0, np.nan, 0, 0])})
    with pytest.raises(ValueError, match="exceed coef_min"):
        Primitive(**{**fields, "coef_max": good.coef_min})
    with pytest.raises(ValueError, match="unique"):
        Primitive(**{**fields, "joint_names": ("a", "a", "b", "c")})
    with pytest.raises(ValueError, match="explained_variance"):
        Primitive(**{**fields, "explained_variance": np.array([0.8, 0.5])})
    assert not good.q_bar.flags.writeable  # frozen all the way down


def test_embedded_primitive_adds_zero_rows_for_uncovered_joints():
    prim = make_primitive(n=3, d=2)
    wide = prim.embedded(("j0", "abd", "j1", "j2"), {"abd": 0.1})
    assert wide.joint_names == ("j0", "abd", "j1", "j2")
    np.testing.assert_array_equal(wide.basis[1], 0.0)
    np.testing.assert_array_equal(wide.basis[[0, 2, 3]], prim.basis)
    np.testing.assert_allclose(wide.q_bar, [prim.q_bar[0], 0.1, prim.q_bar[1], prim.q_bar[2]])
    with pytest.raises(ValueError, match="no mean command"):
        prim.embedded(("j0", "abd", "j1", "j2"), {})


# ------------------------------------------------------------------------------ arm + hand


def test_arm_hand_control_vector_follows_mj_set_state_order():
    model = mujoco.MjModel.from_xml_string(MOCAP_XML)
    space = arm_hand_space()
    assert mujoco.mj_stateSize(model, space.control_spec) == space.ncontrol == 2 + 3 + 4
    latent = np.array([0.4, -0.3, 0.1, 0.2, 0.6, 0.0, 0.0, 0.5])
    u = space.decode(latent)
    data = mujoco.MjData(model)
    mujoco.mj_setState(model, data, u, space.control_spec)
    np.testing.assert_allclose(data.ctrl, [0.4, -0.3])
    np.testing.assert_allclose(data.mocap_pos[0], [0.1, 0.2, 0.6])
    np.testing.assert_allclose(data.mocap_quat[0], quat_from_rotvec(np.array([0.0, 0.0, 0.5])))


def test_arm_hand_rollout_drives_the_welded_mount():
    model = mujoco.MjModel.from_xml_string(MOCAP_XML)
    space = arm_hand_space()
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    x0 = np.empty(mujoco.mj_stateSize(model, mujoco.mjtState.mjSTATE_FULLPHYSICS))
    mujoco.mj_getState(model, data, x0, mujoco.mjtState.mjSTATE_FULLPHYSICS)
    target = space.decode(np.array([0.0, 0.0, 0.2, 0.0, 0.5, 0.0, 0.0, 0.0]))
    with RolloutEngine(model, nthread=1) as engine:
        result = engine.run(x0, np.tile(target, (1, 100, 1)), space.control_spec)
    mount_xy = result.state[0, -1, 1:3]  # qpos[0:3] is the mount's free-joint position
    np.testing.assert_allclose(mount_xy, [0.2, 0.0], atol=0.01)


def test_arm_hand_decoding_gives_unit_quaternions_and_clamps_position():
    space = arm_hand_space(nominal_quat_wxyz=quat_from_rotvec(np.array([0.3, -0.2, 0.1])))
    latent = np.random.default_rng(2).normal(scale=2.0, size=(50, space.dim))
    u = space.decode(latent)
    np.testing.assert_allclose(np.linalg.norm(u[:, -4:], axis=1), 1.0)
    assert np.all(u[:, -4] >= 0.0)
    assert np.all((u[:, 2:5] >= [-1, -1, 0]) & (u[:, 2:5] <= [1, 1, 1]))


def test_arm_hand_latent_from_control_round_trips():
    nominal = quat_from_rotvec(np.array([0.0, np.pi / 2, 0.0]))
    space = arm_hand_space(nominal_quat_wxyz=nominal)
    quat = quat_mul(quat_from_rotvec(np.array([0.2, 0.1, -0.3])), nominal)
    u = np.concatenate(([0.5, -0.2], [0.1, 0.2, 0.3], -quat))  # sign must not matter
    back = space.decode(space.latent_from_control(u))
    np.testing.assert_allclose(back[:5], u[:5], atol=1e-12)
    np.testing.assert_allclose(np.abs(back[5:] @ quat), 1.0, atol=1e-12)


def test_arm_hand_orientation_slerps_the_short_way_through_pi():
    # Knots at +170 deg and -170 deg about z: 20 deg apart through 180 deg. Averaging the
    # rotation vectors would pass through 0 deg instead.
    space = arm_hand_space()
    yaw = np.deg2rad(170.0)
    knots = np.zeros((2, space.dim))
    knots[0, -1], knots[1, -1] = yaw, -yaw
    latent = space.interpolate(knots, np.array([0.0, 1.0]), np.array([0.0, 0.5, 1.0]), "cubic")
    quats = space.decode(latent)[:, -4:]
    angles = 2 * np.arccos(np.clip(np.abs(quats[:, 0]), 0, 1))
    np.testing.assert_allclose(angles, [yaw, np.pi, yaw], atol=1e-9)
    np.testing.assert_allclose(np.abs(quats[1]), [0, 0, 0, 1], atol=1e-9)


def test_arm_hand_zero_interpolation_holds_orientation():
    space = arm_hand_space()
    knots = np.zeros((2, space.dim))
    knots[1, -3:] = [0.0, 0.4, 0.0]
    latent = space.interpolate(knots, np.array([0.0, 1.0]), np.array([0.99]), "zero")
    np.testing.assert_allclose(latent[0, -3:], 0.0)


def test_rotvec_quaternion_maps_are_inverse_near_zero_and_pi():
    rot = np.array([[0.0, 0.0, 0.0], [1e-10, 0.0, 0.0], [0.3, -0.2, 0.5], [0.0, 0.0, np.pi - 1e-9]])
    np.testing.assert_allclose(rotvec_from_quat(quat_from_rotvec(rot)), rot, atol=1e-9)


def test_arm_hand_pose_noise_is_correlated_over_the_knots_and_the_hand_keeps_its_own():
    space = arm_hand_space(pose_knot_correlation=0.8)
    np.testing.assert_array_equal(space.knot_correlation(), [0.0, 0.0, 0.8, 0.8, 0.8, 0.8, 0.8, 0.8])
    inner = JointSpace(np.array([-1.0]), np.array([1.0]))
    subset = ActuatorSubsetSpace(inner, (1,), np.zeros(2), -np.ones(2), np.ones(2))
    np.testing.assert_array_equal(subset.knot_correlation(), [0.0])
    with pytest.raises(ValueError, match="pose_knot_correlation"):
        arm_hand_space(pose_knot_correlation=-0.2)


def test_arm_hand_requires_a_ctrl_only_hand():
    with pytest.raises(ValueError, match="ctrl only"):
        ArmHandSpace(arm_hand_space(), pos_low_m=[-1, -1, 0], pos_high_m=[1, 1, 1])
