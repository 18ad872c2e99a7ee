"""The shipped rotation primitive and the finger gait it is made from."""

import pathlib

import numpy as np
import pytest

from primpc_drake.core.allegro_hand import FINGERS
from primpc_drake.primitives.finger_gait import GaitConfig, fingertip_targets, hexagon_radius
from primpc_drake.primitives.io import load_primitive
from primpc_drake.scenes.hand_scene import HandSceneConfig

pytestmark = pytest.mark.slow  # closed loops, processes, notebooks: deselect with -m 'not slow'

SHIPPED = pathlib.Path(__file__).resolve().parents[1] / "primpc_drake" / "data" / "rotation_primitive_40mm.npz"
SHIPPED_GAIT = SHIPPED.with_name("rotation_gait_40mm.npz")


def test_shipped_primitive_is_valid_and_honestly_labelled():
    p = load_primitive(SHIPPED)
    assert p.joint_names[0] == "hand/ffa0" and len(p.joint_names) == 16
    # d = 4 forced (see the script): fewer components than gamma = 0.9 would keep.
    assert p.basis.shape == (16, 4) and 0.6 < p.explained_variance.sum() < 0.9
    assert "d = 4 forced" in p.metadata["how"]
    assert "scripted" in p.metadata["source"] and p.metadata["script"] == "tools/make_rotation_primitive.py"


def test_exactly_one_finger_swings_at_a_time_and_stance_tips_touch_the_surface():
    # An identity hand mount makes the world frame the mount frame the gait is defined in.
    gait = GaitConfig(duration_s=4.0, swing_fraction=0.25, press_m=0.0)
    scene = HandSceneConfig(hand_quat_wxyz=(1.0, 0.0, 0.0, 0.0))
    times, targets = fingertip_targets(gait, scene)
    centre, _ = scene.object_start_pose()
    # Distance of each tip centre from the axis, in the horizontal plane (the prism is vertical).
    rel = targets[..., :2] - centre[:2]
    dist = np.linalg.norm(rel, axis=-1)
    polar = np.degrees(np.arctan2(rel[..., 1], rel[..., 0]))
    # At press 0 a tip in stance sits exactly one tip radius outside the surface along the
    # face normal; a swinging one is farther out.
    theta = gait.speed_deg_s * times
    in_contact = np.zeros_like(dist, dtype=bool)
    for k in range(times.size):
        for i in range(len(FINGERS)):
            surface, face = hexagon_radius(polar[k, i], theta[k], scene.object_af_m / 2)
            # Project the tip back onto the face along its normal.
            n = np.radians(face)
            along_normal = rel[k, i] @ np.array([np.cos(n), np.sin(n)])
            in_contact[k, i] = abs(along_normal - (scene.object_af_m / 2 + 0.012)) < 1e-6
    swinging = (~in_contact).sum(axis=1)
    assert swinging.max() == 1
    assert (swinging == 1).mean() > 0.9  # the swing covers its quarter of each cycle


def test_bad_gait_config_names_the_field():
    with pytest.raises(ValueError, match="swing_fraction"):
        GaitConfig(swing_fraction=1.0)
    with pytest.raises(ValueError, match="phase_order"):
        GaitConfig(phase_order=("th", "ff", "mf"))


def test_shipped_primitive_is_what_the_script_makes(tmp_path):
    import runpy

    script = pathlib.Path(__file__).resolve().parents[1] / "tools" / "make_rotation_primitive.py"
    runpy.run_path(str(script))["main"](["--out", str(tmp_path / "p.npz")])
    rebuilt, shipped = load_primitive(tmp_path / "p.npz"), load_primitive(SHIPPED)
    for name in ("q_bar", "basis", "coef_min", "coef_max", "explained_variance"):
        np.testing.assert_allclose(getattr(rebuilt, name), getattr(shipped, name), atol=1e-9, err_msg=name)


def test_cli_gait_rebuilds_the_shipped_primitive_and_components_0_applies_gamma(tmp_path, capsys):
    from primpc_drake.cli import main

    assert main(["primitives", "extract", "--gait", "--out", str(tmp_path / "d4.npz")]) == 0
    np.testing.assert_allclose(load_primitive(tmp_path / "d4.npz").basis, load_primitive(SHIPPED).basis, atol=1e-9)
    assert main(["primitives", "extract", "--gait", "--components", "0", "--out", str(tmp_path / "g.npz")]) == 0
    gamma = load_primitive(tmp_path / "g.npz")
    # gamma = 0.9 keeps the fewest components reaching 0.9: 7 on the gait data.
    assert gamma.basis.shape == (16, 7) and gamma.explained_variance.sum() >= 0.9
    assert gamma.explained_variance[:6].sum() < 0.9 and "gamma = 0.9" in gamma.metadata["how"]


def test_searched_gaits_primitive_keeps_a_gait_that_turns_the_prism_in_its_subspace(tmp_path):
    # ``--gaits searched``: gamma = 0.9 on the open-loop-searched gaits. One of them,
    # squeezed through q_bar + Phi Phi^T (q - q_bar), still turns the prism open loop:
    # the basis carries finger coordination, not just postures.
    import dataclasses
    import runpy

    from primpc_drake.primitives.finger_gait import gait_trajectory
    from primpc_drake.primitives.gait_search import project_gait, replay_targets
    from primpc_drake.scenes.grasp import hand_scene_with_grasp

    script = runpy.run_path(str(pathlib.Path(__file__).resolve().parents[1] / "tools" / "make_rotation_primitive.py"))
    assert script["main"](["--gaits", "searched", "--out", str(tmp_path / "s.npz")]) == 0
    p = load_primitive(tmp_path / "s.npz")
    assert p.basis.shape == (16, 7) and "gamma = 0.9" in p.metadata["how"] and "open-loop" in p.metadata["source"]
    from primpc_drake.primitives.rotation_primitive import PRIMITIVE_OFFSET_M

    scene = HandSceneConfig(object_af_m=0.040, object_offset_m=PRIMITIVE_OFFSET_M)  # where the gaits were made
    model = hand_scene_with_grasp(scene)
    gait = dataclasses.replace(script["SEARCHED_GAITS"][1], duration_s=6.0)
    _, q, _ = gait_trajectory(model, gait, scene, model.key("grasp").qpos.copy())
    full = replay_targets(model, q, gait.rate_hz)
    projected = replay_targets(model, project_gait(q, p.q_bar, p.basis), gait.rate_hz)
    four = replay_targets(model, project_gait(q, p.q_bar, p.basis[:, :4]), gait.rate_hz)
    assert full.drop_time_s is None and projected.drop_time_s is None
    assert full.rate_deg_s > 20.0 and projected.rate_deg_s > 10.0  # measured 31.7 / 29.5 deg/s
    assert abs(four.rate_deg_s) < 3.0  # 4 components lose it: measured 0.6 deg/s


def test_shipped_gait_primitive_is_what_the_script_makes_and_says_where_its_cycle_comes_from(tmp_path):
    import runpy

    script = pathlib.Path(__file__).resolve().parents[1] / "tools" / "make_rotation_primitive.py"
    runpy.run_path(str(script))["main"](["--gaits", "searched", "--cycle", "--out", str(tmp_path / "g.npz")])
    rebuilt, shipped = load_primitive(tmp_path / "g.npz"), load_primitive(SHIPPED_GAIT)
    for name in ("q_bar", "basis", "coef_min", "coef_max", "explained_variance"):
        np.testing.assert_allclose(getattr(rebuilt, name), getattr(shipped, name), atol=1e-9, err_msg=name)
    np.testing.assert_allclose(rebuilt.cycle.q, shipped.cycle.q, atol=1e-9)
    assert (rebuilt.cycle.period_rad, rebuilt.cycle.rate_rad_s) == (shipped.cycle.period_rad, shipped.cycle.rate_rad_s)
    assert shipped.cycle.q.shape == (240, 16) and shipped.metadata["cycle_period_deg"] == 120.0
    assert "open-loop" in shipped.metadata["source"] and "NOT a learned policy" in shipped.metadata["source"]
    assert "window_deg=14.844" in shipped.metadata["cycle_gait"]
