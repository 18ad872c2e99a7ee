"""A reproducible fingertip grasp of the prism, stored as the keyframe ``grasp``.

Procedure (deterministic, no hand-typed joint angles beyond the two postures below):

0. Contact points: the thumb on the prism's -x face, the middle finger on the opposite
   +x face, index and ring on the two faces beside it (face normals at 180, 0, -60 and
   +60 deg about the prism axis, in the palm mount frame), all at the prism's mid-height.
   Damped least-squares fingertip IK gives a ``pre_shape`` posture with each tip
   ``clearance_m`` outside its face and a ``close`` posture ``press_m`` inside it.
1. Gravity off; the object is held kinematically at its start pose (its free joint is
   reset after every step), so the fingers cannot push it away while they close.
2. Pre-shape: the actuators track ``pre_shape`` for ``pre_shape_s``.
3. Close: the targets ramp to ``close`` (a posture that would penetrate the object) over
   ``close_s``; each finger stops where its tip meets its face.
4. Squeeze: the contact posture q_c becomes the hold target
   ``q_c + clip(close - q_c, -squeeze_rad, squeeze_rad)``, so each finger presses with
   about kp * squeeze_rad of joint torque instead of the full distance to ``close``.
5. Release: gravity on, the object free, ``settle_s`` of simulation with those targets.

The settled qpos (qvel = 0) and the hold targets form the keyframe. The procedure
fails loudly if the object is then touching the palm or the table, or no tip touches it.
"""

from __future__ import annotations

import dataclasses
import functools

import mujoco
import numpy as np

from primpc_drake.core.allegro_hand import FINGERS, HAND_PREFIX, TIP_RADIUS_M
from primpc_drake.scenes.hand_scene import HandSceneConfig, build_hand_spec
from primpc_drake.scenes.ik import site_position_ik

# Face normal directions (deg about the prism axis, mount frame) each fingertip presses on.
CONTACT_FACES_DEG = {"ff": -60.0, "mf": 0.0, "rf": 60.0, "th": 180.0}


def contact_normal(finger: str, yaw_deg: float = 0.0) -> np.ndarray:
    """Unit normal (3,) of the face ``finger`` presses on (``CONTACT_FACES_DEG``), in the
    prism's frame at the hand mount, turned by ``yaw_deg`` about the prism's axis."""
    angle = np.deg2rad(CONTACT_FACES_DEG[finger] + yaw_deg)
    return np.array([np.cos(angle), np.sin(angle), 0.0])


@dataclasses.dataclass(frozen=True)
class GraspProcedure:
    """Settings of the closing procedure. Lengths in m, angles in rad, durations in s."""

    clearance_m: float = 0.010
    press_m: float = 0.010
    pre_shape_s: float = 0.4
    close_s: float = 0.6
    squeeze_rad: float = 0.15
    settle_s: float = 2.0  # long enough for the slow contact creep to die out (< 2.2 mm over the next 2 s)


@dataclasses.dataclass(frozen=True)
class GraspKeyframe:
    """The found grasp: full qpos, hold targets (ctrl) and which fingertips touch."""

    qpos: np.ndarray
    ctrl: np.ndarray
    touching_tips: tuple[str, ...]


class GraspNotFound(RuntimeError):
    """The closing procedure did not end in a valid fingertip grasp."""


def find_grasp(config: HandSceneConfig, procedure: GraspProcedure = GraspProcedure()) -> GraspKeyframe:
    """Run the closing procedure of this module's docstring on ``config``'s scene."""
    model = build_hand_spec(config).compile()
    data = mujoco.MjData(model)
    obj_qpos = slice(0, 7)
    hand_qpos = _hand_qpos_indices(model)
    lo, hi = model.actuator_ctrlrange.T
    pre = contact_posture(model, config, procedure.clearance_m)
    close = contact_posture(model, config, -procedure.press_m)

    gravity = model.opt.gravity.copy()
    model.opt.gravity[:] = 0.0
    mujoco.mj_resetData(model, data)
    data.qpos[hand_qpos] = pre
    start = data.qpos[obj_qpos].copy()

    def step_holding(seconds: float, ramp_from: np.ndarray | None, target: np.ndarray) -> None:
        steps = max(1, round(seconds / model.opt.timestep))
        for i in range(steps):
            alpha = 1.0 if ramp_from is None else min(1.0, 2.0 * (i + 1) / steps)
            data.ctrl[:] = target if ramp_from is None else ramp_from + alpha * (target - ramp_from)
            mujoco.mj_step(model, data)
            data.qpos[obj_qpos] = start
            data.qvel[0:6] = 0.0

    step_holding(procedure.pre_shape_s, None, pre)
    step_holding(procedure.close_s, pre, close)
    q_contact = data.qpos[hand_qpos].copy()
    hold = np.clip(q_contact + np.clip(close - q_contact, -procedure.squeeze_rad, procedure.squeeze_rad), lo, hi)

    model.opt.gravity[:] = gravity
    data.ctrl[:] = hold
    for _ in range(max(1, round(procedure.settle_s / model.opt.timestep))):
        mujoco.mj_step(model, data)

    touching = touching_fingertips(model, data)
    problems = []
    if sensor(model, data, "object_table_contact") > 0:
        problems.append("object touches the table")
    if sensor(model, data, "object_palm_contact") > 0:
        problems.append("object touches the palm")
    if "th" not in touching or len(touching) < 3:
        problems.append(f"fingertips touching the object: {touching or 'none'} (need the thumb and two fingers)")
    if problems:
        raise GraspNotFound(
            f"no fingertip grasp of a {config.object_af_m * 1e3:g} x {config.object_length_m * 1e3:g} mm prism at "
            f"object_offset_m={list(config.object_offset_m)} (palm mount frame, m): " + "; ".join(problems)
        )
    qpos = data.qpos.copy()
    return GraspKeyframe(qpos=qpos, ctrl=hold, touching_tips=touching)


@functools.lru_cache(maxsize=16)
def cached_grasp(config: HandSceneConfig, procedure: GraspProcedure = GraspProcedure()) -> GraspKeyframe:
    """``find_grasp`` once per (config, procedure) per process; the result is deterministic."""
    return find_grasp(config, procedure)


def hand_scene_with_grasp(config: HandSceneConfig, procedure: GraspProcedure = GraspProcedure()) -> mujoco.MjModel:
    """The hand scene with the ``grasp`` keyframe found on a reference model.

    The search runs at 2 ms regardless of ``config.timestep_s`` so a coarse planner twin
    and a fine plant share one physical grasp.
    """
    reference = dataclasses.replace(config, timestep_s=0.002, integrator="implicitfast")
    grasp = cached_grasp(reference, procedure)
    spec = build_hand_spec(config)
    spec.add_key(name="grasp", qpos=grasp.qpos.tolist(), ctrl=grasp.ctrl.tolist())
    return spec.compile()


def contact_posture(model: mujoco.MjModel, config: HandSceneConfig, standoff_m: float) -> np.ndarray:
    """Hand joint targets (16,) putting each fingertip ``standoff_m`` outside its face."""
    data = mujoco.MjData(model)
    centre, quat = config.object_start_pose()
    rot = np.zeros(9)
    mujoco.mju_quat2Mat(rot, quat)
    rot = rot.reshape(3, 3)
    hand_joints = model.actuator_trnid[:, 0]
    lo, hi = model.jnt_range[hand_joints].T
    data.qpos[model.jnt_qposadr[hand_joints]] = 0.5 * (lo + hi)
    q = np.empty(model.nu)
    for i, finger in enumerate(FINGERS):
        normal = rot @ contact_normal(finger)
        target = centre + (config.object_af_m / 2 + TIP_RADIUS_M + standoff_m) * normal
        joints = slice(4 * i, 4 * i + 4)
        q[joints] = site_position_ik(model, data, f"{finger}_tip", target, hand_joints[joints])
    return q


def sensor(model: mujoco.MjModel, data: mujoco.MjData, name: str) -> np.ndarray | float:
    """Value of a named sensor (a float for 1-D sensors)."""
    s = model.sensor(name)
    value = data.sensordata[s.adr[0] : s.adr[0] + s.dim[0]]
    return float(value[0]) if s.dim[0] == 1 else value.copy()


def touching_fingertips(model: mujoco.MjModel, data: mujoco.MjData) -> tuple[str, ...]:
    """Fingers (ff, mf, rf, th) whose distal or tip bodies touch the object."""
    obj = model.body("object").id
    touching = set()
    for contact in data.contact[: data.ncon]:
        bodies = {model.geom_bodyid[contact.geom1], model.geom_bodyid[contact.geom2]}
        if obj not in bodies:
            continue
        other = model.body((bodies - {obj}).pop()).name if len(bodies) == 2 else ""
        for finger in FINGERS:
            if other in (f"{HAND_PREFIX}{finger}_tip", f"{HAND_PREFIX}{finger}_distal"):
                touching.add(finger)
    return tuple(f for f in FINGERS if f in touching)


def _hand_qpos_indices(model: mujoco.MjModel) -> np.ndarray:
    return np.array([model.jnt_qposadr[model.actuator_trnid[i, 0]] for i in range(model.nu)])
