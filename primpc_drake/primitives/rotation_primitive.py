"""The shipped rotation primitives, rebuilt from the project's scripted finger gaits.

Two are shipped. ``rotation_gait_40mm.npz`` (the rotation default, ``gait_phase`` on):
the PCA of the five best gaits of the open-loop search (``primitives.gait_search``;
gamma = 0.9, 7 components) plus ``CYCLE_GAIT``'s gait cycle -- one 120 deg period of its
joint targets every 0.5 deg of prism angle (``finger_gait.gait_cycle``), for
``planning.action_spaces.gait_phase``. ``rotation_primitive_40mm.npz`` (``gait_phase`` off, the
paper's plain ``[z, dq]`` knot): five hand-picked gaits, 12 s each around the 40 mm
grasp, fingertip IK, PCA with d = 4 forced (gamma = 0.9 would keep 7; in closed loop the
tighter basis couples the fingers into the gait, ``docs/log/2026-12-15-rotation-gait-phase.md``). Both are
scripted kinematic gaits, not a learned policy, and say so in their metadata.
Deterministic: rebuilding gives the same arrays (``tests/test_rotation_primitive.py``).

A prism of another size gets its own cycle (:func:`cycle_for_prism`, which also takes a
placement): the same gait, fingertip IK on that prism's faces, so the fingers press the
faces they meet instead of the 40 mm ones (a few s; for the shipped prism it is the
shipped cycle to 1e-14 rad).
"""

from __future__ import annotations

import dataclasses
import functools
import warnings

import numpy as np

from primpc_drake.primitives.extraction import ExtractionConfig, extract_primitive
from primpc_drake.primitives.finger_gait import GaitConfig, gait_cycle, gait_trajectory
from primpc_drake.primitives.gait_cycle import GaitCycle
from primpc_drake.primitives.primitive import Primitive
from primpc_drake.scenes.grasp import hand_scene_with_grasp
from primpc_drake.scenes.hand_scene import HandSceneConfig

GAITS = (  # hand-picked: the shipped primitive for gait_phase=false
    GaitConfig(speed_deg_s=30.0, window_deg=15.0, swing_fraction=0.20, press_m=0.005),
    GaitConfig(speed_deg_s=20.0, window_deg=15.0, swing_fraction=0.25, press_m=0.005),
    GaitConfig(speed_deg_s=35.0, window_deg=12.0, swing_fraction=0.20, press_m=0.004),
    GaitConfig(speed_deg_s=25.0, window_deg=18.0, swing_fraction=0.30, press_m=0.006),
    GaitConfig(
        speed_deg_s=30.0, window_deg=15.0, swing_fraction=0.25, press_m=0.005, phase_order=("th", "mf", "ff", "rf")
    ),
)
# The five best of ``python tools/search_rotation_gaits.py`` (seed 0, 380 gaits; slowest
# open-loop rate over nominal, friction x0.7 / x1.3 and mass x1.5: 32.2 / 32.1 / 31.7 /
# 31.5 / 30.3 deg/s).
SEARCHED_GAITS = (
    GaitConfig(
        speed_deg_s=68.3916,
        window_deg=13.819,
        swing_fraction=0.3035,
        lift_m=0.0237,
        press_m=0.0075,
        phase_order=("ff", "th", "mf", "rf"),
    ),
    GaitConfig(
        speed_deg_s=66.1031,
        window_deg=14.8364,
        swing_fraction=0.2578,
        lift_m=0.0184,
        press_m=0.005,
        phase_order=("th", "ff", "mf", "rf"),
    ),
    GaitConfig(
        speed_deg_s=68.4745,
        window_deg=20.1848,
        swing_fraction=0.3009,
        lift_m=0.0172,
        press_m=0.0026,
        phase_order=("th", "rf", "mf", "ff"),
    ),
    GaitConfig(
        speed_deg_s=41.3864,
        window_deg=15.3293,
        swing_fraction=0.2036,
        lift_m=0.0245,
        press_m=0.0049,
        phase_order=("ff", "th", "mf", "rf"),
    ),
    GaitConfig(
        speed_deg_s=45.1471,
        window_deg=19.6654,
        swing_fraction=0.1672,
        lift_m=0.0217,
        press_m=0.0046,
        phase_order=("ff", "th", "mf", "rf"),
    ),
)
# The gait cycle (``--cycle``): the second searched gait with its stance window rounded
# (14.8364 -> 14.844 deg) so that its finger cycle is exactly 40 deg and the joint targets
# repeat every 120 deg of prism rotation (``finger_gait.cycle_period_deg``).
CYCLE_GAIT = dataclasses.replace(SEARCHED_GAITS[1], window_deg=20.0 * (1.0 - SEARCHED_GAITS[1].swing_fraction))
# Where the shipped primitives' prism sits: its centre in the palm mount frame (m). Pinned
# here, not taken from HandSceneConfig, so the shipped files rebuild bit for bit whatever
# the scene's default placement is.
PRIMITIVE_OFFSET_M = (0.010, -0.010, 0.070)


def build_rotation_primitive(
    gaits: str = "hand-picked", gamma: float = 0.9, num_components: int | None = None, cycle: bool = False
) -> tuple[Primitive, float]:
    """(primitive, worst fingertip IK error in m) from the ``hand-picked`` or ``searched``
    gaits; ``num_components`` None: 4 for the hand-picked gaits, gamma for the searched
    (0: gamma); ``cycle``: also store ``CYCLE_GAIT``'s gait cycle."""
    if gaits not in ("hand-picked", "searched"):
        raise ValueError(f"gaits must be 'hand-picked' or 'searched', got {gaits!r}")
    searched = gaits == "searched"
    chosen = SEARCHED_GAITS if searched else GAITS
    if num_components is None:
        num_components = 0 if searched else 4
    warnings.filterwarnings("ignore", message="Attach conflict")
    scene = HandSceneConfig(object_af_m=0.040, object_offset_m=PRIMITIVE_OFFSET_M)
    model = hand_scene_with_grasp(scene)
    start = model.key("grasp").qpos
    trajectories, worst = [], 0.0
    for gait in chosen:
        _, q, err = gait_trajectory(model, gait, scene, start)
        trajectories.append(q)
        worst = max(worst, err)
    names = [model.actuator(i).name for i in range(model.nu)]
    extraction = ExtractionConfig(gamma=gamma, num_components=num_components or None)
    primitive = extract_primitive(
        trajectories,
        names,
        extraction,
        metadata={
            "name": "rotation",
            "source": (
                "scripted kinematic finger gait (primpc_drake.primitives.finger_gait)"
                + (
                    ", gaits chosen by open-loop replay in simulation (tools/search_rotation_gaits.py)"
                    if searched
                    else ""
                )
                + ", NOT a learned policy"
            ),
            "how": (
                "5 gaits x 12 s at 100 Hz, fingertip IK on the palm-down 40 mm prism grasp, PCA, "
                + (f"d = {num_components} forced" if num_components else f"gamma = {gamma}")
            ),
            "gaits": [repr(g) for g in chosen],
            "object_af_m": scene.object_af_m,
            "object_offset_m": list(scene.object_offset_m),
            "ik_worst_error_m": round(worst, 5),
            "script": "tools/make_rotation_primitive.py",
        },
    )
    if cycle:
        gait_cycle_, cycle_err = gait_cycle(model, CYCLE_GAIT, scene, start)
        primitive = dataclasses.replace(
            primitive,
            cycle=gait_cycle_,
            metadata={
                **primitive.metadata,
                "how": primitive.metadata["how"] + "; gait cycle: CYCLE_GAIT's joint targets over "
                "one period, every 0.5 deg of prism angle, from fingertip IK (second period)",
                "cycle_gait": repr(CYCLE_GAIT),
                "cycle_ik_worst_error_m": round(cycle_err, 5),
                "cycle_period_deg": round(float(np.degrees(gait_cycle_.period_rad)), 6),
            },
        )
    return primitive, worst


@functools.lru_cache(maxsize=16)
def cycle_for_prism(
    object_af_m: float, object_offset_m: tuple[float, float, float] = PRIMITIVE_OFFSET_M
) -> tuple[GaitCycle, float]:
    """``CYCLE_GAIT``'s gait cycle made for a prism ``object_af_m`` across flats (m) with
    its centre at ``object_offset_m`` in the palm mount frame, as the shipped one is for
    the 40 mm prism at ``PRIMITIVE_OFFSET_M``: fingertip IK on that prism's grasp, second
    period. Also the worst fingertip IK error (m): how far the hand falls short of the
    gait there (``docs/log/2026-12-22-placement-and-hold-point.md``: the ring finger's reach limits the placement)."""
    if not 0.02 <= object_af_m <= 0.06:
        raise ValueError(f"cycle_for_prism: object_af_m must be in [0.02, 0.06] m, got {object_af_m!r}")
    warnings.filterwarnings("ignore", message="Attach conflict")
    scene = HandSceneConfig(object_af_m=float(object_af_m), object_offset_m=tuple(map(float, object_offset_m)))
    model = hand_scene_with_grasp(scene)
    return gait_cycle(model, CYCLE_GAIT, scene, model.key("grasp").qpos.copy())
