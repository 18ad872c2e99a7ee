"""What a scene can hold, stated once: the prism's size and mass, where it sits, the timestep.

Every path that takes one of these values checks it here -- the scene configs
(``HandSceneConfig``, ``GraspSceneConfig``, ``ArmHandSceneConfig``), the YAML
``SceneConfig`` and ``primpc scene show`` -- so a value one scene refuses no other
accepts. Errors name ``Owner.field`` and the range.

Where the bounds come from:

* prism across-flats 10-150 mm, length 10-300 mm: the Allegro's fingertips (12 mm
  capsules, ``core.allegro_hand.TIP_RADIUS_M``) cannot close on a face under 1 cm, and the
  menagerie hand's thumb and middle fingertip open no wider than about 15 cm; a 30 cm
  prism is twice the finger length either side of the palm.
* mass 1 g - 5 kg: 5 kg is the Allegro v4's stated payload; below 1 g the prism is
  three orders lighter than a finger link and the contact solver chatters.
* offset from the palm mount within 0.3 m: the palm plus an extended finger of the
  menagerie model (about 0.1 m + 0.15 m) reach no further.
* timestep 0.1 ms - 50 ms (``core.config_checks``'s, the plant's and twin's bound): a
  finer step makes every planner rollout tens of thousands of MuJoCo steps (nothing
  finishes); above 50 ms a prism falling at 1 m/s moves 5 cm per step, past the 1 cm
  face of the smallest prism (contacts tunnel).
* friction coefficient 0.01-10: real pairs lie in 0.1-2 (MuJoCo's default is 1); beyond
  10 nothing slips, below 0.01 nothing holds.
* finger stiffness 0.1-100 N m/rad (``scenes.actuation.PdGains``): below 0.1 a finger sags
  tenths of a radian under its own weight; at 100 the Allegro v4's 0.7 N m joint torque is
  reached at 7 mrad of error (stiffer only saturates), and from about 1000 (with the
  1e-3 kg m^2 armature, 2 ms steps) the joint oscillation outruns the integrator.
* arm-hand table top 0.01-0.8 m high and the prism within 0.855 m of the Panda's base:
  the Franka Panda datasheet's maximum reach.
"""

from __future__ import annotations

import math

import numpy as np

from primpc_drake.core.config_checks import MAX_TIMESTEP_S, MIN_TIMESTEP_S

PRISM_AF_M = (0.01, 0.15)
PRISM_LENGTH_M = (0.01, 0.3)
PRISM_MASS_KG = (1e-3, 5.0)
TIMESTEP_S = (MIN_TIMESTEP_S, MAX_TIMESTEP_S)  # one bound for scenes and configs alike
FRICTION = (0.01, 10.0)
MAX_OFFSET_M = 0.3
PANDA_REACH_M = 0.855
TABLE_TOP_Z_M = (0.01, 0.8)
FINGER_KP_NM_PER_RAD = (0.1, 100.0)

# field name (as every scene config spells it) -> (low, high)
SCENE_RANGES = {
    "object_af_m": PRISM_AF_M,
    "object_length_m": PRISM_LENGTH_M,
    "object_mass_kg": PRISM_MASS_KG,
    "object_friction": FRICTION,
    "timestep_s": TIMESTEP_S,
}


def check_number(label: str, value: object, low: float, high: float, unit: str = "") -> float:
    """``value`` as a float; ValueError naming ``label`` unless it is a number in [low, high]."""
    if isinstance(value, bool) or not isinstance(value, int | float | np.number):
        raise ValueError(f"{label} must be a number, got {value!r}")
    number = float(value)
    if not (math.isfinite(number) and low <= number <= high):
        raise ValueError(f"{label} must be in [{low:g}, {high:g}]{' ' + unit if unit else ''}, got {value!r}")
    return number


def check_vector(label: str, value: object, size: int) -> np.ndarray:
    """``value`` as ``size`` finite numbers; ValueError naming ``label`` otherwise."""
    try:
        array = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        array = None
    if (
        array is None
        or array.shape != (size,)
        or not np.all(np.isfinite(array))
        or any(isinstance(v, bool) for v in np.ravel(np.asarray(value, dtype=object)))
    ):
        raise ValueError(f"{label} must be {size} finite numbers, got {value!r}")
    return array


def check_offset(label: str, value: object, size: int = 3) -> np.ndarray:
    """A placement relative to the palm mount (m): ``size`` numbers within :data:`MAX_OFFSET_M`."""
    offset = check_vector(label, value, size)
    if np.any(np.abs(offset) > MAX_OFFSET_M):
        raise ValueError(f"{label} must lie within +-{MAX_OFFSET_M} m of the palm (the hand's reach), got {value!r}")
    return offset


def check_scene_ranges(owner: str, config: object) -> None:
    """The fields of ``config`` named in :data:`SCENE_RANGES` (those it has) lie in their
    ranges, and its ``object_offset_m`` (if any) within reach of the palm; ValueError
    naming ``owner.field`` otherwise."""
    for name, (low, high) in SCENE_RANGES.items():
        if hasattr(config, name):
            check_number(f"{owner}.{name}", getattr(config, name), low, high)
    if hasattr(config, "object_offset_m"):
        check_offset(f"{owner}.object_offset_m", config.object_offset_m)
