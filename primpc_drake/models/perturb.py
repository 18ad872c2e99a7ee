"""Twin/plant differences: solver settings and object model mismatch.

The paper runs model mismatch by scaling the twin's object friction or mass by 0.5 and
1.5. ``perturb_object`` scales exactly those parameters on a copy of a compiled model:
the object geom's sliding friction (the object geom has contact priority, so its own
coefficient is the one MuJoCo uses against the fingertips) and the object body's mass
together with its rotational inertia (a uniform density change keeps the inertia's
shape). No other primary parameter changes; the constants MuJoCo derives from
masses (``mj_setConst``) are recomputed to match.
"""

from __future__ import annotations

import copy
import math

import mujoco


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
