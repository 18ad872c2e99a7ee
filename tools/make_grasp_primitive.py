"""Rebuild the shipped grasp primitive from scripted grasp closures in simulation.

    python tools/make_grasp_primitive.py [--out primpc_drake/data/grasp_primitive_sim.npz]

NOT human data. The paper's grasp primitive comes from NinaPro glove recordings, which
need registration and cannot ship; users who have them run
``primpc primitives extract --ninapro DIR --out FILE`` (``primitives.ninapro``). This
script makes the stand-in the package ships:

* Closures: fingertip grasps of upright hexagonal prisms under the palm-down hand of the
  grasp scene (``scenes.grasp_scene``): 2 grasp types (four-finger; tripod, the ring
  finger staying open) x 5 sizes (30-50 mm across flats) x 4 contact heights
  (6.5-11 cm above the table: from the resting prism's upper half to the rotation
  grasp's height) x 3 face orientations (-20, 0, +20 deg about the axis). Thumb on one
  face, index/middle/ring on the opposite three (``scenes.grasp``'s contact layout);
  damped least-squares fingertip IK gives a pre-shape 10 mm outside the faces and a
  closing posture 5 mm inside. Closures whose IK misses by > 5 mm are left out (listed
  in the file's metadata).
* Each closure as joint targets at 100 Hz: open -> pre-shape (0.6 s) -> close (0.4 s),
  hold (0.4 s), -> open (0.6 s), minimum-jerk in joint space, like a recorded human
  grasp repetition (movement, hold, return to rest); each finger starts its pre-shape
  and its return up to 0.15 s late (fixed pseudo-random delays), since human fingers do
  not move in lockstep.
* Only the glove-mapped flexion joints (``ninapro.FLEXION_ACTUATORS``) enter the PCA,
  so this primitive spans exactly the joints the human one does and the abduction and
  thumb-base joints stay residual-only either way. gamma = 0.9.

Deterministic: rerunning gives the same arrays (only the ``created`` date changes).
"""

from __future__ import annotations

import argparse
import itertools
import pathlib
import warnings

import mujoco
import numpy as np

from primpc_drake.primitives.extraction import ExtractionConfig, extract_primitive
from primpc_drake.primitives.io import save_primitive
from primpc_drake.primitives.ninapro import FLEXION_ACTUATORS
from primpc_drake.scenes.grasp import TIP_RADIUS_M, contact_normal
from primpc_drake.scenes.grasp_scene import GraspSceneConfig, build_grasp_scene
from primpc_drake.scenes.hand_scene import FINGERS
from primpc_drake.scenes.ik import site_position_ik

SIZES_M = (0.030, 0.035, 0.040, 0.045, 0.050)
CONTACT_HEIGHTS_M = (0.065, 0.080, 0.095, 0.110)
FACE_YAWS_DEG = (-20.0, 0.0, 20.0)
# Grasp types: which fingers close on the prism; the others stay open (a tripod grasp
# leaves the ring finger out, as humans often do for small objects).
GRASP_TYPES = {"four-finger": ("ff", "mf", "rf", "th"), "tripod": ("ff", "mf", "th")}
MAX_STAGGER_S = 0.15  # per-finger onset delays, as in recorded human closures
PRE_SHAPE_M, PRESS_M = 0.010, 0.005
PHASES_S = (("pre", 0.6), ("close", 0.4), ("hold", 0.4), ("open", 0.6))
RATE_HZ = 100.0
MAX_IK_ERROR_M = 0.005
DEFAULT_OUT = pathlib.Path(__file__).resolve().parents[1] / "primpc_drake" / "data" / "grasp_primitive_sim.npz"


def contact_targets(
    scene: GraspSceneConfig, size_m: float, height_m: float, yaw_deg: float, standoff_m: float
) -> np.ndarray:
    """(4, 3) fingertip-centre targets (world, m), ``standoff_m`` outside the faces."""
    hand = scene.hand_config()
    centre, quat = hand.object_start_pose()
    rot = np.zeros(9)
    mujoco.mju_quat2Mat(rot, quat)
    rot = rot.reshape(3, 3)
    centre = np.array([centre[0], centre[1], height_m])
    targets = []
    for finger in FINGERS:
        normal = rot @ contact_normal(finger, yaw_deg)
        targets.append(centre + (size_m / 2 + TIP_RADIUS_M + standoff_m) * normal)
    return np.array(targets)


def solve_posture(model: mujoco.MjModel, start: np.ndarray, targets: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Joint targets (16,) reaching ``targets`` from ``start``, and each tip's error (4,), m."""
    data = mujoco.MjData(model)
    joints = model.actuator_trnid[:, 0]
    data.qpos[model.jnt_qposadr[joints]] = start
    q = np.empty(model.nu)
    errors = np.empty(len(FINGERS))
    for i, finger in enumerate(FINGERS):
        finger_joints = joints[4 * i : 4 * i + 4]
        q[4 * i : 4 * i + 4] = site_position_ik(model, data, f"{finger}_tip", targets[i], finger_joints)
        errors[i] = np.linalg.norm(data.site(f"{finger}_tip").xpos - targets[i])
    return q, errors


def min_jerk(q_from: np.ndarray, q_to: np.ndarray, duration_s: float, delays_s: np.ndarray) -> np.ndarray:
    """(T, 16) minimum-jerk blend; joint j starts ``delays_s[j]`` late and catches up by the end."""
    steps = round(duration_s * RATE_HZ)
    t = np.arange(1, steps + 1)[:, None] / RATE_HZ
    s = np.clip((t - delays_s) / (duration_s - delays_s), 0.0, 1.0)
    blend = 10 * s**3 - 15 * s**4 + 6 * s**5
    return q_from + blend * (q_to - q_from)


def closure(open_q: np.ndarray, pre: np.ndarray, close: np.ndarray, stagger_s: np.ndarray) -> np.ndarray:
    """(T, 16) open -> pre-shape -> close, hold, -> open; ``stagger_s`` (4,) per-finger delays."""
    delays = np.repeat(stagger_s, 4)
    parts = [open_q[None]]
    current = open_q
    for phase, duration in PHASES_S:
        goal = {"pre": pre, "close": close, "hold": close, "open": open_q}[phase]
        parts.append(min_jerk(current, goal, duration, delays if phase in ("pre", "open") else 0 * delays))
        current = goal
    return np.vstack(parts)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=pathlib.Path, default=DEFAULT_OUT)
    parser.add_argument("--gamma", type=float, default=0.9)
    args = parser.parse_args(argv)
    warnings.filterwarnings("ignore", message="Attach conflict")
    scene = GraspSceneConfig()
    model = build_grasp_scene(scene)
    names = [model.actuator(i).name for i in range(model.nu)]
    columns = [names.index(n) for n in FLEXION_ACTUATORS]
    open_q = np.array(model.key("open").ctrl)
    rng = np.random.default_rng(0)  # fixed: the stagger pattern is part of the data set
    trajectories, used, rejected, worst = [], [], [], 0.0
    for kind, size, height, yaw in itertools.product(GRASP_TYPES, SIZES_M, CONTACT_HEIGHTS_M, FACE_YAWS_DEG):
        stagger = rng.uniform(0.0, MAX_STAGGER_S, size=len(FINGERS))
        pre, err_pre = solve_posture(model, open_q, contact_targets(scene, size, height, yaw, PRE_SHAPE_M))
        close, err_close = solve_posture(model, pre, contact_targets(scene, size, height, yaw, -PRESS_M))
        label = f"{kind} {size * 1e3:.0f}mm@{height * 1e3:.0f}mm/{yaw:+.0f}deg"
        fingers = GRASP_TYPES[kind]
        errors = [e for f, e in zip(FINGERS, np.maximum(err_pre, err_close)) if f in fingers]
        if max(errors) > MAX_IK_ERROR_M:
            rejected.append(f"{label} (IK error {max(errors) * 1e3:.1f} mm)")
            continue
        worst = max(worst, max(errors))
        for i, finger in enumerate(FINGERS):
            if finger not in fingers:  # this finger stays open
                pre[4 * i : 4 * i + 4] = close[4 * i : 4 * i + 4] = open_q[4 * i : 4 * i + 4]
        trajectories.append(closure(open_q, pre, close, stagger)[:, columns])
        used.append(label)
    primitive = extract_primitive(
        trajectories,
        FLEXION_ACTUATORS,
        ExtractionConfig(gamma=args.gamma),
        metadata={
            "name": "grasp-sim",
            "source": "scripted fingertip-IK grasp closures in simulation (tools/make_grasp_primitive.py), "
            "NOT human NinaPro data",
            "how": (
                f"{len(used)} closures ({'/'.join(GRASP_TYPES)}) of upright prisms "
                f"(sizes {list(SIZES_M)} m, contact heights "
                f"{list(CONTACT_HEIGHTS_M)} m, face yaws {list(FACE_YAWS_DEG)} deg) under the grasp scene's "
                f"open hand; open -> pre-shape -> close -> hold -> open, min-jerk with per-finger delays <= "
                f"{MAX_STAGGER_S} s, {RATE_HZ:g} Hz; PCA over the "
                "glove-mapped flexion joints only"
            ),
            "closures": used,
            "rejected_closures": rejected,
            "ik_worst_error_m": round(worst, 5),
            "excluded_actuators": [n for n in names if n not in FLEXION_ACTUATORS],
            "script": "tools/make_grasp_primitive.py",
        },
    )
    path = save_primitive(primitive, args.out)
    print(
        f"wrote {path}: {len(used)} closures ({len(rejected)} rejected), d = {primitive.dim} components, "
        f"explained variance {np.round(primitive.explained_variance, 3).tolist()} "
        f"(sum {primitive.explained_variance.sum():.3f}), worst IK error {worst * 1e3:.2f} mm"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
