"""Twin/plant differences: solver settings, collision filter and object model mismatch.

The paper runs model mismatch by scaling the twin's object friction or mass by 0.5 and
1.5. ``perturb_object`` scales exactly those parameters on a copy of a compiled model:
the object geom's sliding friction (the object geom has contact priority, so its own
coefficient is the one MuJoCo uses against the fingertips) and the object body's mass
together with its rotational inertia (a uniform density change keeps the inertia's
shape). No other primary parameter changes; the constants MuJoCo derives from
masses (``mj_setConst``) are recomputed to match.

``with_twin_settings`` gives a planner twin its own physics settings, cheaper than (or
simply different from) the plant it predicts: which geoms may collide
(``COLLISION_FILTERS``), the friction cone, impratio, the solver's tolerance and its,
the line search's and the convex-collision (CCD) search's iteration limits, and the
integrator. The plant never gets these (it is the reference physics);
``BASELINE_TWIN_SETTINGS`` are the scene's own values. ``primpc bench twin`` chooses
among them (cost per step and the replay gap on logged runs); the measurements are in
docs/log/2026-12-18-twin-performance.md.
"""

from __future__ import annotations

import copy
import math

import mujoco
import numpy as np

from primpc_drake.core.allegro_hand import HAND_PREFIX
from primpc_drake.scenes.scene_checks import FRICTION, PRISM_MASS_KG


def check_factor(name: str, value: float) -> float:
    """Return ``value`` if it is a finite factor > 0, else raise ValueError naming it."""
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a number > 0, got {value!r}") from None
    if not math.isfinite(number) or number <= 0:
        raise ValueError(f"{name} must be a finite factor > 0, got {value!r}")
    return number


def perturb_object(
    model: mujoco.MjModel,
    friction_scale: float = 1.0,
    mass_scale: float = 1.0,
    body: str = "object",
    geom: str = "object",
) -> mujoco.MjModel:
    """A copy of ``model`` with the object's friction and/or mass scaled."""
    friction_scale = check_factor("friction_scale", friction_scale)
    mass_scale = check_factor("mass_scale", mass_scale)
    perturbed = copy.copy(model)  # MjModel copies are deep
    geom_id = perturbed.geom(geom).id
    body_id = perturbed.body(body).id
    # A factor describes another object, not no object: the result stays in the scene's ranges.
    for name, factor, value, (low, high) in (
        ("friction_scale", friction_scale, perturbed.geom_friction[geom_id, 0] * friction_scale, FRICTION),
        ("mass_scale", mass_scale, perturbed.body_mass[body_id] * mass_scale, PRISM_MASS_KG),
    ):
        if not low <= value <= high:
            what = "friction coefficient" if name == "friction_scale" else "mass (kg)"
            raise ValueError(
                f"{name}={factor!r} makes the object's {what} {value:.3g}, outside [{low:g}, {high:g}] "
                "(scenes.scene_checks)"
            )
    perturbed.geom_friction[geom_id, 0] *= friction_scale
    perturbed.body_mass[body_id] *= mass_scale
    perturbed.body_inertia[body_id] *= mass_scale
    # Keep the derived constants (subtree masses, inverse weights) consistent with it.
    mujoco.mj_setConst(perturbed, mujoco.MjData(perturbed))
    return perturbed


def with_solver(
    model: mujoco.MjModel, timestep_s: float | None = None, iterations: int | None = None
) -> mujoco.MjModel:
    """A copy of ``model`` with its own timestep (s) and/or solver iteration count."""
    changed = copy.copy(model)
    if timestep_s is not None:
        changed.opt.timestep = check_factor("timestep_s", timestep_s)
    if iterations is not None:
        if int(iterations) != iterations or iterations < 1:
            raise ValueError(f"iterations must be an integer >= 1, got {iterations!r}")
        changed.opt.iterations = int(iterations)
    return changed


# Collision filters of a twin (geom contype / conaffinity, set on a compiled copy):
#   "all": the scene's own (every pair but parent/child and the scene's excludes).
#   "object": the object against everything, hand and arm links against the world (the
#       table, floor), no hand-hand or arm-hand pairs.
#   "object+neighbours": "object" plus the pairs that touch in rotation: the medial,
#       distal and tip links of neighbouring fingers (ff-mf, mf-rf) and the thumb tip
#       against the three finger tips.
COLLISION_FILTERS = ("all", "object", "object+neighbours")
CONES = {"elliptic": mujoco.mjtCone.mjCONE_ELLIPTIC, "pyramidal": mujoco.mjtCone.mjCONE_PYRAMIDAL}
INTEGRATORS = {
    "euler": mujoco.mjtIntegrator.mjINT_EULER,
    "implicitfast": mujoco.mjtIntegrator.mjINT_IMPLICITFAST,
    "implicit": mujoco.mjtIntegrator.mjINT_IMPLICIT,
    "rk4": mujoco.mjtIntegrator.mjINT_RK4,
}
# Every twin's settings before they were options: the scene's (scenes.hand_scene).
BASELINE_TWIN_SETTINGS = {
    "collisions": "all",
    "cone": "elliptic",
    "impratio": 10.0,
    "solver_iterations": 0,
    "ls_iterations": 0,
    "ccd_iterations": 0,
    "solver_tolerance": 0.0,
    "integrator": "implicitfast",
}

_OBJECT, _WORLD, _LINK = 1, 2, 4  # contype/conaffinity bits
_NEIGHBOUR_A, _NEIGHBOUR_B, _THUMB_TIP = 8, 16, 32
_FINGER_LINKS = ("medial", "distal", "tip")


def collision_filter_bits(
    model: mujoco.MjModel, collisions: str, object_body: str = "object", hand_prefix: str = HAND_PREFIX
) -> np.ndarray:
    """(ngeom, 2) contype, conaffinity of the filter ``collisions`` (COLLISION_FILTERS).
    Links are the hand's (names from ``hand_prefix``, the palm too, even when it is fixed)
    and every other moving body's; the world is the rest. Geoms that collide with nothing
    in ``model`` (visual geoms) keep 0, 0."""
    if collisions not in COLLISION_FILTERS:
        raise ValueError(f"collisions must be one of {list(COLLISION_FILTERS)}, got {collisions!r}")
    bits = np.stack([model.geom_contype, model.geom_conaffinity], axis=1).astype(np.int32)
    if collisions == "all":
        return bits
    object_id = model.body(object_body).id
    for geom in range(model.ngeom):
        if bits[geom, 0] == 0 and bits[geom, 1] == 0:
            continue
        body = int(model.geom_bodyid[geom])
        if body == object_id:
            bits[geom] = _OBJECT, _WORLD | _LINK
        elif model.body_weldid[body] == 0 and not model.body(body).name.startswith(hand_prefix):
            bits[geom] = _WORLD, _OBJECT | _LINK  # fixed to the world: table, floor
        else:
            bits[geom] = _LINK, _OBJECT | _WORLD
            if collisions == "object+neighbours":
                bits[geom] |= _neighbour_bits(model.body(body).name)
    return bits


def _neighbour_bits(body_name: str) -> np.ndarray:
    """Extra (contype, conaffinity) bits of a hand link: ff and rf links pair with mf's
    (never with each other), the thumb tip with the three finger tips."""
    leaf = body_name.rsplit("/", 1)[-1]
    finger, _, link = leaf.partition("_")
    extra = np.zeros(2, dtype=np.int32)
    if link not in _FINGER_LINKS:
        return extra
    if finger == "ff":
        extra[0] |= _NEIGHBOUR_A
    elif finger == "rf":
        extra[0] |= _NEIGHBOUR_B
    elif finger == "mf":
        extra[1] |= _NEIGHBOUR_A | _NEIGHBOUR_B
    if link == "tip":
        if finger == "th":
            extra[0] |= _THUMB_TIP
        elif finger in ("ff", "mf", "rf"):
            extra[1] |= _THUMB_TIP
    return extra


def with_twin_settings(
    model: mujoco.MjModel,
    collisions: str = "all",
    cone: str = "elliptic",
    impratio: float = 10.0,
    solver_iterations: int = 0,
    ls_iterations: int = 0,
    ccd_iterations: int = 0,
    solver_tolerance: float = 0.0,
    integrator: str = "implicitfast",
) -> mujoco.MjModel:
    """A copy of ``model`` with a twin's collision filter (``COLLISION_FILTERS``), friction
    cone (``CONES``), impratio, and iteration limits of the solver, its line search and
    the convex collision (CCD) search, the solver's tolerance (0: the model's), and the
    integrator (``INTEGRATORS``)."""
    if cone not in CONES:
        raise ValueError(f"cone must be one of {list(CONES)}, got {cone!r}")
    if integrator not in INTEGRATORS:
        raise ValueError(f"integrator must be one of {list(INTEGRATORS)}, got {integrator!r}")
    impratio = check_factor("impratio", impratio)
    for name, value in (
        ("solver_iterations", solver_iterations),
        ("ls_iterations", ls_iterations),
        ("ccd_iterations", ccd_iterations),
    ):
        if isinstance(value, bool) or int(value) != value or value < 0:
            raise ValueError(f"{name} must be an integer >= 0 (0: the model's), got {value!r}")
    if not (isinstance(solver_tolerance, int | float) and 0.0 <= solver_tolerance < 1.0):
        raise ValueError(f"solver_tolerance must be in [0, 1) (0: the model's), got {solver_tolerance!r}")
    bits = collision_filter_bits(model, collisions)
    changed = copy.copy(model)
    changed.geom_contype[:], changed.geom_conaffinity[:] = bits[:, 0], bits[:, 1]
    changed.opt.cone = CONES[cone]
    changed.opt.impratio = impratio
    changed.opt.integrator = INTEGRATORS[integrator]
    if solver_iterations:
        changed.opt.iterations = int(solver_iterations)
    if ls_iterations:
        changed.opt.ls_iterations = int(ls_iterations)
    if ccd_iterations:
        changed.opt.ccd_iterations = int(ccd_iterations)
    if solver_tolerance:
        changed.opt.tolerance = float(solver_tolerance)
    return changed
