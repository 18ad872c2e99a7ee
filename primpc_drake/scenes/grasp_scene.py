"""The grasping scene: the open hand, palm down, above the prism standing on the table.

Start pose (our choice; the paper only says "an open configuration above the object"):

* The hand mount is where the rotation scene has it (``hand_scene``: palm 16 cm above
  the table, palm face ~15 cm up, fingers along +x).
* The prism stands upright on its end face directly below the spot where the rotation
  grasp holds it (same x, y in the mount frame, same yaw, so a pair of flats faces the
  fingers). Its centre rests at z = L/2 = 4 cm, 5 cm below the rotation grasp's centre
  height (~9 cm); its top is 7 cm below the palm face. Fingertip IK at this mount
  height reaches contacts down to 6 cm above the table (2 cm below the prism's top; a
  mount 1 cm higher reaches only 7 cm, the thumb missing lower ones by 8 mm), and lifting
  the prism the success distance of 5 cm brings it back to exactly the height of the
  rotation grasp, which is known to hold.
* The open posture (``OPEN_POSTURE``): every finger joint 0 (extended, fingers level at
  the mount's height), the thumb rotated into opposition (``tha0`` = 1.1 rad, ``tha1``
  = 0.65 rad, the rotation grasp's values) but extended, pointing down beside the prism
  about 9 cm from its surface. An open hand, pre-shaped only where the glove primitive
  cannot act: ``tha0``/``tha1`` get zero primitive rows (``primitives.ninapro``), so
  starting them in opposition spares the residual from having to find it first.

Keyframe ``open`` (computed once per config on a 2 ms reference model, like the grasp
keyframe, so plant and twin share it): the hand at ``OPEN_POSTURE`` and the prism
dropped from 1 mm onto the table, ``settle_s`` simulated with the targets held; qvel 0.
The builder refuses a result where the object does not rest on the table or touches
the hand.
"""

from __future__ import annotations

import dataclasses
import functools

import mujoco
import numpy as np

from primpc_drake.core.allegro_hand import HAND_PREFIX
from primpc_drake.scenes.actuation import PdGains
from primpc_drake.scenes.hand_scene import HandSceneConfig, build_hand_spec
from primpc_drake.scenes.scene_checks import MAX_OFFSET_M, check_number, check_offset, check_scene_ranges, check_vector

# Actuator order (ff, mf, rf: joints 0-3; thumb 0-3), rad.
OPEN_POSTURE = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.1, 0.65, 0.0, 0.0)
_DROP_M = 0.001


@dataclasses.dataclass(frozen=True)
class GraspSceneConfig:
    """Lengths in m, mass in kg, time in s, the open posture in rad (actuator order)."""

    object_af_m: float = 0.040
    object_length_m: float = 0.080
    object_mass_kg: float = 0.050
    object_friction: float = 1.0
    object_xy_in_mount_m: tuple[float, float] = (0.010, -0.010)  # as the rotation grasp
    hand_height_m: float = 0.16  # mount above the table top
    open_posture_rad: tuple[float, ...] = OPEN_POSTURE
    settle_s: float = 0.3
    timestep_s: float = 0.002
    integrator: str = "implicitfast"
    gains: PdGains = dataclasses.field(default_factory=PdGains)

    def __post_init__(self) -> None:
        owner = "GraspSceneConfig"
        check_scene_ranges(owner, self)
        check_number(f"{owner}.settle_s", self.settle_s, 0.01, 10.0, "s")  # a prism settles in well under 1 s
        check_offset(f"{owner}.object_xy_in_mount_m", self.object_xy_in_mount_m, 2)
        posture = check_vector(f"{owner}.open_posture_rad", self.open_posture_rad, 16)
        if np.any(np.abs(posture) > np.pi):
            raise ValueError(
                f"{owner}.open_posture_rad must be 16 joint angles within +-pi rad, got {posture.tolist()}"
            )
        # The prism's centre sits hand_height - L/2 below the mount: within the hand's reach.
        low, high = self.object_length_m + _DROP_M, MAX_OFFSET_M + self.object_length_m / 2
        if not (isinstance(self.hand_height_m, int | float) and low < self.hand_height_m <= high):
            raise ValueError(
                f"{owner}.hand_height_m must be in ({low:g}, {high:g}] m for a {self.object_length_m} m prism "
                f"(above its top, within the hand's reach of its centre), got {self.hand_height_m!r}"
            )

    def hand_config(self) -> HandSceneConfig:
        """The hand-scene config placing the prism 1 mm above the table under the hand."""
        depth = self.hand_height_m - self.object_length_m / 2 - _DROP_M  # mount frame z points down
        return HandSceneConfig(
            object_af_m=self.object_af_m,
            object_length_m=self.object_length_m,
            object_mass_kg=self.object_mass_kg,
            object_friction=self.object_friction,
            object_offset_m=(*self.object_xy_in_mount_m, depth),
            hand_pos_m=(0.0, 0.0, self.hand_height_m),
            timestep_s=self.timestep_s,
            integrator=self.integrator,
            gains=self.gains,
        )


class GraspSceneError(RuntimeError):
    """The open start pose is not a prism resting on the table clear of the hand."""


@dataclasses.dataclass(frozen=True, eq=False)
class OpenKeyframe:
    qpos: np.ndarray
    ctrl: np.ndarray


def find_open_keyframe(config: GraspSceneConfig) -> OpenKeyframe:
    """Settle the prism on the table under the open hand (see the module docstring)."""
    model = build_hand_spec(config.hand_config()).compile()
    data = mujoco.MjData(model)
    lo, hi = model.actuator_ctrlrange.T
    ctrl = np.clip(np.asarray(config.open_posture_rad, dtype=float), lo, hi)
    mujoco.mj_resetData(model, data)
    qadr = model.jnt_qposadr[model.actuator_trnid[:, 0]]
    data.qpos[qadr] = ctrl
    data.ctrl[:] = ctrl
    for _ in range(max(1, round(config.settle_s / model.opt.timestep))):
        mujoco.mj_step(model, data)
    mujoco.mj_forward(model, data)
    problems = []
    table = data.sensordata[model.sensor("object_table_contact").adr[0]]
    if table <= 0:
        problems.append("the object does not rest on the table")
    obj = model.body("object").id
    for contact in data.contact[: data.ncon]:
        bodies = {int(model.geom_bodyid[contact.geom1]), int(model.geom_bodyid[contact.geom2])}
        if obj in bodies:
            other = model.body((bodies - {obj}).pop()).name if len(bodies) == 2 else ""
            if other.startswith(HAND_PREFIX):
                problems.append(f"the open hand touches the object ({other})")
                break
    if np.linalg.norm(data.qvel[0:6]) > 1e-2:
        problems.append(f"the object has not settled (|qvel| = {np.linalg.norm(data.qvel[0:6]):.3g})")
    if problems:
        raise GraspSceneError(
            f"no grasp start pose for a {config.object_af_m * 1e3:g} x {config.object_length_m * 1e3:g} mm prism at "
            f"object_xy_in_mount_m={list(config.object_xy_in_mount_m)} under a hand {config.hand_height_m} m up: "
            + "; ".join(problems)
        )
    return OpenKeyframe(qpos=data.qpos.copy(), ctrl=ctrl)


@functools.lru_cache(maxsize=16)
def cached_open_keyframe(config: GraspSceneConfig) -> OpenKeyframe:
    """``find_open_keyframe`` once per config per process (it is deterministic)."""
    return find_open_keyframe(config)


def build_grasp_scene(config: GraspSceneConfig = GraspSceneConfig()) -> mujoco.MjModel:
    """The grasp scene at ``config.timestep_s`` with keyframe ``open`` from a 2 ms reference."""
    reference = dataclasses.replace(config, timestep_s=0.002, integrator="implicitfast")
    key = cached_open_keyframe(reference)
    spec = build_hand_spec(config.hand_config())
    spec.add_key(name="open", qpos=key.qpos.tolist(), ctrl=key.ctrl.tolist())
    return spec.compile()
