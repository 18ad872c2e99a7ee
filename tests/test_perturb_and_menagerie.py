"""Model mismatch scales exactly what it names; missing models fail clearly."""

import numpy as np
import pytest

from primpc_drake.scenes.hand_scene import HandSceneConfig, build_hand_model
from primpc_drake.scenes.menagerie import MenagerieModelNotFound
from primpc_drake.scenes.perturb import perturb_object, with_solver

# Constants MuJoCo derives from masses; mj_setConst recomputes them after a mass change.
DERIVED = {
    "body_subtreemass",
    "body_invweight0",
    "dof_invweight0",
    "tendon_invweight0",
    "actuator_acc0",
    "stat_meanmass",
    "stat_meaninertia",
    "cam_pos0",
    "cam_poscom0",
    "light_pos0",
    "light_poscom0",
    "actuator_length0",
    "dof_M0",
}


def _array_fields(model):
    out = {}
    for name in dir(model):
        if name.startswith("_"):
            continue
        value = getattr(model, name, None)
        if isinstance(value, np.ndarray) and value.dtype.kind in "fiu":
            out[name] = value
    return out


def _changed(a, b):
    fa, fb = _array_fields(a), _array_fields(b)
    return {k for k in fa if fa[k].shape != fb[k].shape or not np.array_equal(fa[k], fb[k])}


def test_friction_scale_changes_only_object_sliding_friction():
    model = build_hand_model(HandSceneConfig())
    perturbed = perturb_object(model, friction_scale=1.5)
    obj = model.geom("object").id
    assert perturbed.geom_friction[obj, 0] == pytest.approx(1.5 * model.geom_friction[obj, 0])
    np.testing.assert_array_equal(np.delete(perturbed.geom_friction, obj, 0), np.delete(model.geom_friction, obj, 0))
    np.testing.assert_array_equal(perturbed.geom_friction[obj, 1:], model.geom_friction[obj, 1:])
    assert _changed(model, perturbed) - DERIVED == {"geom_friction"}
    assert model.geom_priority[obj] > 0  # so the object's coefficient is the one used


def test_mass_scale_changes_only_object_mass_and_inertia():
    model = build_hand_model(HandSceneConfig())
    perturbed = perturb_object(model, mass_scale=0.5)
    body = model.body("object").id
    assert perturbed.body_mass[body] == pytest.approx(0.5 * model.body_mass[body])
    np.testing.assert_allclose(perturbed.body_inertia[body], 0.5 * model.body_inertia[body])
    np.testing.assert_array_equal(np.delete(perturbed.body_mass, body), np.delete(model.body_mass, body))
    assert _changed(model, perturbed) - DERIVED == {"body_mass", "body_inertia"}
    assert model.body_mass[body] == pytest.approx(0.05)  # the original is untouched


@pytest.mark.parametrize("bad", [0.0, -1.0, float("nan"), float("inf"), "x", None])
@pytest.mark.parametrize("which", ["friction_scale", "mass_scale"])
def test_invalid_factors_are_rejected(which, bad):
    model = build_hand_model(HandSceneConfig())
    with pytest.raises(ValueError, match=which):
        perturb_object(model, **{which: bad})


def test_solver_copy_has_its_own_timestep():
    model = build_hand_model(HandSceneConfig(timestep_s=0.002))
    twin = with_solver(model, timestep_s=0.01, iterations=20)
    assert (twin.opt.timestep, twin.opt.iterations) == (0.01, 20)
    assert model.opt.timestep == 0.002
    with pytest.raises(ValueError, match="iterations"):
        with_solver(model, iterations=0)


def test_empty_menagerie_root_names_the_variable(tmp_path, monkeypatch):
    monkeypatch.setenv("MENAGERIE_ROOT", str(tmp_path))
    with pytest.raises(MenagerieModelNotFound, match="MENAGERIE_ROOT"):
        build_hand_model(HandSceneConfig())


def test_a_relative_menagerie_root_means_relative_to_where_it_was_given(tmp_path):
    """``export MENAGERIE_ROOT=../shared/menagerie`` (the README's offline line) must hold
    in processes that start elsewhere (notebook kernels run in notebooks/): importing the
    package makes it absolute, and a child started in another folder inherits that."""
    import os
    import subprocess
    import sys

    (tmp_path / "models").mkdir()
    (tmp_path / "elsewhere").mkdir()
    env = {**os.environ, "MENAGERIE_ROOT": "models"}
    child = (
        "import os, subprocess, sys, primpc_drake; "
        "print(subprocess.run([sys.executable, '-c', 'import os; print(os.environ[\"MENAGERIE_ROOT\"])'], "
        "cwd='elsewhere', capture_output=True, text=True, check=True).stdout.strip())"
    )
    printed = subprocess.run(
        [sys.executable, "-c", child], cwd=tmp_path, env=env, capture_output=True, text=True, check=True
    ).stdout.strip()
    assert printed == str(tmp_path / "models")
