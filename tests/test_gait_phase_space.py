"""Gait cycles and the gait-phase action space: periodic reading, the decode formula,
inverse map, clamp absorption, the file format, and that the cycle turns the prism."""

import dataclasses
import math

import numpy as np
import pytest

from primpc_drake.planning.action_spaces import GaitPhaseSpace
from primpc_drake.primitives.finger_gait import GaitConfig, cycle_period_deg
from primpc_drake.primitives.gait_cycle import GaitCycle
from primpc_drake.primitives.io import load_primitive, save_primitive
from primpc_drake.primitives.primitive import Primitive

LOW = np.array([-0.5, -0.2, 0.0, -1.0])
HIGH = np.array([0.5, 1.6, 1.7, 1.0])
PERIOD = 2.0


def circle_cycle(rows=40):
    """Joints 0 / 1 trace a circle of radius 0.3 rad once per period; 2 / 3 hold."""
    angle = 2 * np.pi * np.arange(rows) / rows
    q = np.stack([0.3 * np.cos(angle), 0.7 + 0.3 * np.sin(angle), np.full(rows, 0.8), np.zeros(rows)], 1)
    return GaitCycle(q, PERIOD)


def primitive(cycle=None):
    basis, _ = np.linalg.qr(np.random.default_rng(0).normal(size=(4, 2)))
    return Primitive(
        ("j0", "j1", "j2", "j3"),
        np.array([0.0, 0.7, 0.8, 0.0]),
        basis,
        np.array([-0.4, -0.1]),
        np.array([0.6, 0.3]),
        np.array([0.7, 0.2]),
        cycle=circle_cycle() if cycle is None else cycle,
    )


def test_cycle_reads_rows_exactly_linearly_between_and_wraps():
    c = circle_cycle()
    step = PERIOD / 40
    np.testing.assert_allclose(c.at(np.array([0.0, 3 * step])), c.q[[0, 3]], atol=1e-15)
    np.testing.assert_allclose(c.at(2.5 * step), 0.5 * (c.q[2] + c.q[3]), atol=1e-15)
    np.testing.assert_allclose(c.at(39.5 * step), 0.5 * (c.q[39] + c.q[0]), atol=1e-15)  # across the seam
    phases = np.array([0.13, -0.7, 1.9])
    np.testing.assert_allclose(c.at(phases + 3 * PERIOD), c.at(phases), atol=1e-12)
    assert c.nearest_phase(c.q[7] + 1e-3) == pytest.approx(7 * step)


def test_a_cycle_that_does_not_close_or_has_no_period_is_rejected():
    q = circle_cycle().q
    with pytest.raises(ValueError, match="does not close"):
        GaitCycle(q[:20], PERIOD)  # half a circle: the last row is far from the first
    with pytest.raises(ValueError, match="period_rad"):
        GaitCycle(q, 0.0)
    with pytest.raises(ValueError, match="at least 3 rows"):
        GaitCycle(q[:2], PERIOD)
    with pytest.raises(ValueError, match="GaitCycle over the 4 joints"):
        primitive(GaitCycle(q[:, :3], PERIOD))


def test_finger_cycle_and_hexagon_give_the_period():
    assert cycle_period_deg(GaitConfig(window_deg=15.0, swing_fraction=0.25)) == 120.0  # 40 deg finger cycle
    assert cycle_period_deg(GaitConfig(window_deg=22.5, swing_fraction=0.25)) == 60.0  # 60 deg
    with pytest.raises(ValueError, match="no common multiple"):
        cycle_period_deg(GaitConfig(window_deg=14.8364, swing_fraction=0.2578))


def test_decode_is_the_cycle_point_plus_coordinated_and_residual_corrections_clamped():
    prim = primitive()
    space = GaitPhaseSpace(prim, LOW, HIGH)
    assert space.dim == 1 + 2 + 4 and space.ncontrol == 4
    eta = np.array([0.37, 0.1, -0.05, 0.02, 0.0, -0.01, 0.03])
    expected = prim.cycle.at(0.37) + prim.basis @ eta[1:3] + eta[3:]
    np.testing.assert_allclose(space.decode(eta), np.clip(expected, LOW, HIGH), atol=1e-15)
    far = eta.copy()
    far[3:] = 5.0
    np.testing.assert_array_equal(space.decode(far), HIGH)
    explore, refine = space.floors()
    np.testing.assert_allclose(explore, np.concatenate(([0.1], 0.1 * prim.coef_range, np.full(4, 1.0))))
    np.testing.assert_allclose(refine, np.concatenate(([0.02], 0.03 * prim.coef_range, np.full(4, 0.1))))


def test_without_residual_the_latent_is_phase_and_coefficients_only():
    prim = primitive()
    space = GaitPhaseSpace(prim, LOW, HIGH, residual=False)
    assert space.dim == 3 and space.floors()[0].shape == (3,)
    eta = np.array([1.1, 0.2, -0.1])
    np.testing.assert_allclose(space.decode(eta), np.clip(prim.cycle.at(1.1) + prim.basis @ eta[1:], LOW, HIGH))
    u = prim.cycle.q[20] + prim.basis @ np.array([0.01, 0.005])  # row 20 stays the nearest
    np.testing.assert_allclose(space.decode(space.latent_from_control(u)), u, atol=1e-12)


def test_latent_from_control_starts_on_the_nearest_cycle_point_and_decodes_back():
    space = GaitPhaseSpace(primitive(), LOW, HIGH)
    u = space.primitive.cycle.q[11] + np.array([0.01, -0.02, 0.03, 0.0])
    eta = space.latent_from_control(u)
    assert eta[0] == pytest.approx(11 * PERIOD / 40)
    np.testing.assert_allclose(space.decode(eta), u, atol=1e-12)


def test_project_lets_the_residual_absorb_the_clamp_without_changing_the_command():
    space = GaitPhaseSpace(primitive(), LOW, HIGH)
    rng = np.random.default_rng(1)
    eta = np.concatenate([rng.uniform(-3, 3, (200, 1)), rng.normal(0, 0.5, (200, 2)), rng.normal(0, 1.0, (200, 4))], 1)
    projected = space.project(eta)
    np.testing.assert_allclose(
        space.decode(projected), space.decode(np.clip(eta, space.latent_low, space.latent_high)), atol=1e-12
    )
    unclamped = space._base(projected) + projected[:, 3:]
    assert np.all(unclamped >= LOW - 1e-12) and np.all(unclamped <= HIGH + 1e-12)


def test_the_space_needs_a_primitive_with_a_cycle_and_valid_floors():
    prim = dataclasses.replace(primitive(), cycle=None)
    with pytest.raises(ValueError, match="with a gait cycle"):
        GaitPhaseSpace(prim, LOW, HIGH)
    with pytest.raises(ValueError, match="phase: std floors"):
        GaitPhaseSpace(primitive(), LOW, HIGH, phase_floors_rad=(0.1, 0.5))


def test_the_cycle_survives_a_file_round_trip_and_a_half_cycle_file_is_rejected(tmp_path):
    prim = primitive()
    loaded = load_primitive(save_primitive(prim, tmp_path / "p.npz"))
    np.testing.assert_array_equal(loaded.cycle.q, prim.cycle.q)
    assert loaded.cycle.period_rad == PERIOD
    assert load_primitive(save_primitive(dataclasses.replace(prim, cycle=None), tmp_path / "n.npz")).cycle is None
    with np.load(tmp_path / "p.npz") as npz:
        contents = {k: npz[k] for k in npz.files if k != "cycle_period_rad"}
    np.savez(tmp_path / "bad.npz", **contents)
    with pytest.raises(ValueError, match="bad.npz.*come together"):
        load_primitive(tmp_path / "bad.npz")


def test_embedding_carries_the_cycle_and_fills_the_other_joints():
    prim = Primitive(
        ("b", "a"),
        np.zeros(2),
        np.eye(2)[:, :1],
        np.array([-1.0]),
        np.array([1.0]),
        np.array([0.5]),
        cycle=GaitCycle(circle_cycle().q[:, :2], PERIOD),
    )
    wide = prim.embedded(("a", "x", "b"), {"x": 0.25})
    np.testing.assert_array_equal(wide.cycle.q[:, 0], prim.cycle.q[:, 1])
    np.testing.assert_array_equal(wide.cycle.q[:, 2], prim.cycle.q[:, 0])
    np.testing.assert_array_equal(wide.cycle.q[:, 1], 0.25)
    assert math.isclose(wide.cycle.period_rad, PERIOD)


def test_a_plan_goes_on_with_the_gait_beyond_its_last_knot_where_others_hold():
    from primpc_drake.planning.plan import Plan, shift_plan

    space = GaitPhaseSpace(primitive(GaitCycle(circle_cycle().q, PERIOD, rate_rad_s=0.8)), LOW, HIGH)
    assert space.phase_rate_rad_s == 0.8
    end = space.latent_from_control(space.primitive.cycle.q[5])  # on the cycle: z = dq = 0
    went_on = space.continue_latent(end, np.array([0.0, 0.5, 2.0]))
    np.testing.assert_allclose(went_on[:, 0], end[0] + 0.8 * np.array([0.0, 0.5, 2.0]))
    np.testing.assert_array_equal(went_on[:, 1:], 0.0)
    # Corrections fade with the default 0.2 s time constant, or persist without one.
    corrected = end + np.concatenate(([0.0], np.full(6, 0.2)))
    np.testing.assert_allclose(space.continue_latent(corrected, [0.5])[0, 1:], 0.2 * np.exp(-2.5))
    keep = GaitPhaseSpace(space.primitive, LOW, HIGH, correction_decay_s=None)
    np.testing.assert_array_equal(keep.continue_latent(corrected, [0.5])[0, 1:], 0.2)
    # A ramp at the nominal rate shifted forward stays that ramp, also past the old end.
    times = np.linspace(0.0, 0.5, 6)
    plan = Plan(0.0, times, space.continue_latent(end, times), "cubic", space)
    shifted = shift_plan(plan, 0.3, 0.5, 6)
    np.testing.assert_allclose(shifted.knots[:, 0], end[0] + 0.8 * (0.3 + times), atol=1e-12)
    assert GaitPhaseSpace(space.primitive, LOW, HIGH, phase_rate_rad_s=0.0).continue_latent(end, [1.0])[0, 0] == end[0]


# ----------------------------------------------------------------------------- rotation defaults


@pytest.fixture(scope="module")
def hand_model():
    from primpc_drake.scenes.grasp import hand_scene_with_grasp
    from primpc_drake.scenes.hand_scene import HandSceneConfig

    return hand_scene_with_grasp(HandSceneConfig(timestep_s=0.01))


def test_rotation_defaults_to_the_gait_phase_about_the_shipped_cycle(hand_model):
    from primpc_drake.tasks.registry import get_task

    entry = get_task("rotation")
    _, space = entry.make(hand_model, {})
    assert isinstance(space, GaitPhaseSpace) and space.residual and space.primitive.dim == 7
    assert space.primitive.cycle.period_rad == pytest.approx(math.radians(120.0))
    assert space.phase_rate_rad_s == pytest.approx(math.radians(66.1031))  # the cycle gait's speed
    assert space.correction_decay_s == 0.2
    explore, refine = space.floors()
    np.testing.assert_allclose(explore[: 1 + 7], np.concatenate(([0.1], 0.1 * space.primitive.coef_range)))
    np.testing.assert_allclose(refine[8:], 0.1)  # the paper's residual floors
    # The grasp's command starts the plan on the cycle's nearest point, exactly reproduced.
    u = hand_model.key("grasp").ctrl
    np.testing.assert_allclose(space.decode(space.latent_from_control(u)), u, atol=1e-12)
    _, no_residual = entry.make(hand_model, {"action_space": "no_residual"})
    assert isinstance(no_residual, GaitPhaseSpace) and not no_residual.residual and no_residual.dim == 8


def test_without_gait_phase_rotation_is_the_papers_space_with_the_hand_picked_primitive(hand_model):
    from primpc_drake.planning.action_spaces import PrimitiveResidualSpace
    from primpc_drake.tasks.registry import get_task

    entry = get_task("rotation")
    _, space = entry.make(hand_model, {"gait_phase": False})
    assert isinstance(space, PrimitiveResidualSpace) and space.primitive.dim == 4
    np.testing.assert_allclose(space.floors()[0][:4], 1.0 * space.primitive.coef_range)  # paper 1.0 / 0.3
    np.testing.assert_allclose(space.floors()[1][:4], 0.3 * space.primitive.coef_range)


def test_gait_phase_with_a_primitive_without_cycle_names_the_file(hand_model, tmp_path):
    from primpc_drake.tasks.registry import get_task
    from primpc_drake.tasks.rotation import DEFAULT_PRIMITIVE

    with pytest.raises(ValueError, match="rotation_primitive_40mm.npz holds no gait cycle"):
        get_task("rotation").make(hand_model, {"primitive_file": str(DEFAULT_PRIMITIVE)})
    with pytest.raises(ValueError, match="gait_phase must be true or false"):
        get_task("rotation").make(hand_model, {"gait_phase": "yes"})
    with pytest.raises(ValueError, match="phase_refine_rad"):
        get_task("rotation").make(hand_model, {"phase_refine_rad": 0.2})
    with pytest.raises(ValueError, match="correction_decay_s must be a number"):
        get_task("rotation").make(hand_model, {"correction_decay_s": "fast"})


def test_an_arm_hand_space_goes_on_with_its_hands_gait_and_holds_the_pose():
    from primpc_drake.planning.action_spaces import ArmHandSpace

    hand = GaitPhaseSpace(primitive(GaitCycle(circle_cycle().q, PERIOD, rate_rad_s=0.8)), LOW, HIGH)
    space = ArmHandSpace(hand, pos_low_m=[-1, -1, 0], pos_high_m=[1, 1, 1])
    end = np.concatenate((hand.latent_from_control(hand.primitive.cycle.q[5]), [0.1, 0.2, 0.3, 0.0, 0.1, 0.0]))
    went_on = space.continue_latent(end, np.array([0.0, 0.5]))
    np.testing.assert_allclose(went_on[:, 0], end[0] + 0.8 * np.array([0.0, 0.5]))
    np.testing.assert_array_equal(went_on[:, hand.dim :], np.tile(end[hand.dim :], (2, 1)))
