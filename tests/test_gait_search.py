"""Open-loop gait replay and the gait search the shipped rotation primitive comes from."""

import dataclasses
import pathlib
import runpy

import numpy as np
import pytest

from primpc_drake.primitives.finger_gait import GaitConfig, gait_cycle
from primpc_drake.primitives.gait_search import (
    SearchConfig,
    gait_literal,
    project_gait,
    replay_gait,
    replay_targets,
    search_gaits,
)
from primpc_drake.primitives.rotation_primitive import PRIMITIVE_OFFSET_M
from primpc_drake.scenes.grasp import hand_scene_with_grasp
from primpc_drake.scenes.hand_scene import HandSceneConfig

pytestmark = pytest.mark.slow  # closed loops, processes, notebooks: deselect with -m 'not slow'

# Where the search ran and the shipped primitives were traced, whatever the scene's default.
SCENE = HandSceneConfig(object_af_m=0.040, object_offset_m=PRIMITIVE_OFFSET_M)
SCRIPT = pathlib.Path(__file__).resolve().parents[1] / "tools" / "make_rotation_primitive.py"
# The search's best gait (tools/search_rotation_gaits.py), 4 s instead of 12.
FAST = dataclasses.replace(runpy.run_path(str(SCRIPT))["SEARCHED_GAITS"][0], duration_s=4.0)


@pytest.fixture(scope="module")
def model():
    return hand_scene_with_grasp(SCENE)


def test_a_searched_gait_turns_the_prism_open_loop_without_drop_or_palm(model):
    r = replay_gait(model, FAST, SCENE)
    assert r.drop_time_s is None and r.duration_s == pytest.approx(4.0, abs=0.01)
    assert r.rotation_deg > 90.0  # measured 134 deg
    assert r.median_drift_m < 0.01 and r.median_tilt_deg < 12.0 and r.palm_contact_fraction == 0.0


def test_the_same_gait_with_a_5_mm_finger_lift_does_not_turn_it(model):
    r = replay_gait(model, dataclasses.replace(FAST, lift_m=0.005), SCENE)
    assert r.drop_time_s is None and abs(r.rotation_deg) < 20.0  # measured 5 deg


def test_search_is_deterministic_ranks_best_first_and_disqualifies_drops(model):
    config = SearchConfig(num_gaits=4, seed=3, screen_s=1.0, validate_s=1.0, num_validated=3)
    a, b = search_gaits(SCENE, config), search_gaits(SCENE, config)
    assert [r.gait for r in a] == [r.gait for r in b]
    assert [r.validation for r in a] == [r.validation for r in b]
    rates = [r.robust_rate_deg_s for r in a]
    assert rates == sorted(rates, reverse=True)
    for r in a:
        assert len(r.validation) == 1 + len(config.variations)
        assert r.qualified == all(
            v.drop_time_s is None and v.median_drift_m <= config.max_median_drift_m for v in r.validation
        )
        assert (r.robust_rate_deg_s == -np.inf) == (not r.qualified)


def test_gait_literal_round_trips_to_the_same_config():
    assert eval(gait_literal(FAST, digits=6), {"GaitConfig": GaitConfig}) == dataclasses.replace(FAST, duration_s=12.0)


def test_projection_onto_a_full_basis_is_the_identity_and_onto_none_is_the_mean():
    rng = np.random.default_rng(0)
    q, q_bar = rng.normal(size=(5, 3)), rng.normal(size=3)
    np.testing.assert_allclose(project_gait(q, q_bar, np.eye(3)), q, atol=1e-12)
    np.testing.assert_allclose(project_gait(q, q_bar, np.zeros((3, 0))), np.tile(q_bar, (5, 1)), atol=1e-12)


def test_bad_input_names_the_problem(model):
    with pytest.raises(ValueError, match="num_gaits"):
        SearchConfig(num_gaits=0)
    with pytest.raises(ValueError, match="validate_s"):
        SearchConfig(validate_s=float("nan"))
    with pytest.raises(ValueError, match="not HandSceneConfig fields"):
        SearchConfig(variations=((("object_fricton", 0.7),),))
    with pytest.raises(ValueError, match="nu=16"):
        replay_targets(model, np.zeros((10, 15)), 100.0)


def test_the_primitive_scripts_gait_cycle_read_at_its_speed_turns_the_prism(model):
    gait = runpy.run_path(str(SCRIPT))["CYCLE_GAIT"]
    cycle, ik_error = gait_cycle(model, gait, SCENE, model.key("grasp").qpos.copy())
    assert cycle.period_rad == pytest.approx(np.radians(120.0)) and ik_error < 0.005
    rate_hz = 100.0
    phase = np.radians(gait.speed_deg_s) * np.arange(400) / rate_hz  # 4 s
    r = replay_targets(model, cycle.at(phase), rate_hz)
    assert r.drop_time_s is None and r.rotation_deg > 90.0  # measured 127 deg (60 s: 1482 deg, then a drop at 44 s)
    assert r.median_drift_m < 0.01 and r.palm_contact_fraction == 0.0
