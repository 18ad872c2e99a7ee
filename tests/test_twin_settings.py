"""The twin's cheaper settings (``scenes.perturb.with_twin_settings``, ``TwinConfig``): the
baseline values are the scene itself, the collision filters keep exactly the pairs they
name, the plant never gets them, and the default twin still holds the grasp."""

from __future__ import annotations

import dataclasses
import itertools

import mujoco
import mujoco.rollout
import numpy as np
import pytest

from primpc_drake.config.simulation import PlantConfig, SimulationConfig, TwinConfig
from primpc_drake.diagrams.simulation import scene_model
from primpc_drake.scenes.grasp import hand_scene_with_grasp, sensor, touching_fingertips
from primpc_drake.scenes.hand_scene import HandSceneConfig
from primpc_drake.scenes.perturb import BASELINE_TWIN_SETTINGS, collision_filter_bits, with_twin_settings
from primpc_drake.tasks.registry import get_task
from primpc_drake.tasks.scenes import SceneConfig


@pytest.fixture(scope="module")
def twin_scene():
    return hand_scene_with_grasp(HandSceneConfig(timestep_s=0.01))


def _collide(bits: np.ndarray, a: int, b: int) -> bool:
    """MuJoCo's contype/conaffinity rule for geoms a and b."""
    return bool((bits[a, 0] & bits[b, 1]) or (bits[b, 0] & bits[a, 1]))


def _body_geoms(model: mujoco.MjModel, body: str) -> list[int]:
    """The collision geoms of ``body``."""
    bid = model.body(body).id
    return [
        g
        for g in range(model.ngeom)
        if model.geom_bodyid[g] == bid and (model.geom_contype[g] or model.geom_conaffinity[g])
    ]


def _bodies_collide(model, bits, body_a, body_b) -> bool:
    (a,) = _body_geoms(model, body_a)
    (b,) = _body_geoms(model, body_b)
    return _collide(bits, a, b)


def test_baseline_settings_are_the_scene_bit_for_bit(twin_scene):
    same = with_twin_settings(twin_scene, **BASELINE_TWIN_SETTINGS)
    for field in ("geom_contype", "geom_conaffinity"):
        np.testing.assert_array_equal(getattr(same, field), getattr(twin_scene, field))
    for field in ("cone", "impratio", "iterations", "ls_iterations", "ccd_iterations", "tolerance", "integrator"):
        assert getattr(same.opt, field) == getattr(twin_scene.opt, field)
    data = mujoco.MjData(twin_scene)
    mujoco.mj_resetDataKeyframe(twin_scene, data, twin_scene.key("grasp").id)
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    x0 = np.empty(mujoco.mj_stateSize(twin_scene, spec))
    mujoco.mj_getState(twin_scene, data, x0, spec)
    controls = data.ctrl + np.random.default_rng(0).normal(0.0, 0.1, (2, 30, twin_scene.nu))
    states = [
        mujoco.rollout.rollout(model, mujoco.MjData(model), x0[None], controls)[0] for model in (twin_scene, same)
    ]
    np.testing.assert_array_equal(states[0], states[1])


def test_object_filter_keeps_object_and_world_pairs_and_drops_every_hand_hand_pair(twin_scene):
    bits = collision_filter_bits(twin_scene, "object")
    (obj,) = _body_geoms(twin_scene, "object")
    (table,) = _body_geoms(twin_scene, "world")
    links = [g for g in range(twin_scene.ngeom) if twin_scene.body(twin_scene.geom_bodyid[g]).name.startswith("hand/")]
    solid = [g for g in links if bits[g].any()]
    assert len(solid) == 21  # 17 boxes (palm, 16 links) + 4 tip capsules
    assert all(_collide(bits, obj, g) and _collide(bits, table, g) for g in solid)
    assert _collide(bits, obj, table)
    assert not any(_collide(bits, a, b) for a, b in itertools.combinations(solid, 2))
    visual = [g for g in links if not (twin_scene.geom_contype[g] or twin_scene.geom_conaffinity[g])]
    assert len(visual) == 21 and not bits[visual].any()


def test_neighbour_filter_adds_neighbouring_fingers_and_the_thumb_tip_only(twin_scene):
    bits = collision_filter_bits(twin_scene, "object+neighbours")
    pair = lambda a, b: _bodies_collide(twin_scene, bits, f"hand/{a}", f"hand/{b}")  # noqa: E731
    links = ("medial", "distal", "tip")
    for (f1, f2), l1, l2 in itertools.product((("ff", "mf"), ("mf", "rf")), links, links):
        assert pair(f"{f1}_{l1}", f"{f2}_{l2}")
    for l1, l2 in itertools.product(links, links):
        assert not pair(f"ff_{l1}", f"rf_{l2}")  # not neighbours
    for finger in ("ff", "mf", "rf"):
        assert pair("th_tip", f"{finger}_tip")
        assert not pair("th_distal", f"{finger}_tip") and not pair("th_tip", f"{finger}_distal")
    for finger in ("ff", "mf", "rf", "th"):
        assert not pair(f"{finger}_proximal", f"{finger}_tip")  # never within one finger
        assert not pair("palm", f"{finger}_tip")
    assert not pair("ff_proximal", "mf_proximal")


def test_the_all_filter_is_the_scene_and_bad_settings_are_refused(twin_scene):
    bits = collision_filter_bits(twin_scene, "all")
    np.testing.assert_array_equal(bits[:, 0], twin_scene.geom_contype)
    with pytest.raises(ValueError, match="collisions must be one of"):
        collision_filter_bits(twin_scene, "some")
    with pytest.raises(ValueError, match="cone must be one of"):
        with_twin_settings(twin_scene, cone="round")
    with pytest.raises(ValueError, match="impratio"):
        with_twin_settings(twin_scene, impratio=0.0)
    with pytest.raises(ValueError, match="ls_iterations must be an integer >= 0"):
        with_twin_settings(twin_scene, ls_iterations=-1)
    with pytest.raises(ValueError, match="solver_tolerance"):
        with_twin_settings(twin_scene, solver_tolerance=2.0)
    with pytest.raises(ValueError, match="TwinConfig.cone"):
        TwinConfig(cone="round")
    with pytest.raises(ValueError, match="TwinConfig.collisions"):
        TwinConfig(collisions="none")
    with pytest.raises(ValueError, match="TwinConfig.integrator"):
        TwinConfig(integrator="leapfrog")


def test_the_twin_gets_its_settings_and_the_plant_keeps_the_scenes():
    entry, config = get_task("hold"), SimulationConfig(task="hold")
    twin = dataclasses.replace(
        TwinConfig(), collisions="object", cone="pyramidal", impratio=2.0, ls_iterations=7, solver_tolerance=1e-4
    )
    twin_model = scene_model(entry, config, twin)
    assert twin_model.opt.integrator == mujoco.mjtIntegrator.mjINT_EULER  # the default twin's
    assert twin_model.opt.cone == mujoco.mjtCone.mjCONE_PYRAMIDAL and twin_model.opt.impratio == 2.0
    assert twin_model.opt.ls_iterations == 7 and twin_model.opt.tolerance == 1e-4
    plant_model = scene_model(entry, config, PlantConfig())
    reference = entry.build_scene(config.scene, PlantConfig().timestep_s)
    assert plant_model.opt.cone == mujoco.mjtCone.mjCONE_ELLIPTIC and plant_model.opt.impratio == 10.0
    assert plant_model.opt.integrator == mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    assert plant_model.opt.tolerance == reference.opt.tolerance
    np.testing.assert_array_equal(plant_model.geom_contype, reference.geom_contype)
    np.testing.assert_array_equal(plant_model.geom_conaffinity, reference.geom_conaffinity)


@pytest.mark.parametrize("af_m", [0.035, 0.040, 0.045])
def test_the_default_twin_holds_the_grasp_for_two_seconds(af_m):
    """The physical check of the default twin: from the grasp keyframe with the hold
    targets, the prism stays within 5 mm, off the table and palm, the thumb on it."""
    config = SimulationConfig(task="rotation", scene=SceneConfig(object_af_m=af_m))
    model = scene_model(get_task("rotation"), config, TwinConfig())
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("grasp").id)
    mujoco.mj_forward(model, data)
    start = data.qpos[:3].copy()
    worst = 0.0
    for _ in range(round(2.0 / model.opt.timestep)):
        mujoco.mj_step(model, data)
        assert sensor(model, data, "object_table_contact") == 0
        assert sensor(model, data, "object_palm_contact") == 0
        worst = max(worst, float(np.linalg.norm(data.qpos[:3] - start)))
    assert worst < 0.005
    assert "th" in touching_fingertips(model, data)
