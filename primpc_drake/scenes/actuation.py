"""Position-actuator gains that approximate the real Allegro hand's host-side PD.

Menagerie's Allegro uses ``kp = 1`` N m/rad and no velocity gain, which cannot hold an
object against gravity. The real hand runs a host-side joint PD at 333 Hz that outputs
motor torque, saturating at the motors' limit. We model it with MuJoCo position
actuators (gain kp, bias -kp q - kv qdot) and a force range:

* ``kp = 3.0`` N m/rad: stiff enough for a palm-down fingertip grasp to hold the prism
  against gravity; the grasp keyframe holds at it for every prism size
  (tests/test_grasp.py).
* ``kv = 0.1`` N m s/rad: damps finger oscillation on contact without slowing
  commanded motion (finger time constant kv/kp ~ 30 ms, well under a 0.1 s knot
  spacing).
* torque limit 0.7 N m: the Allegro v4 datasheet's maximum joint torque.
* armature 0.001 kg m^2 on each hand joint: the geared motors' reflected rotor inertia
  (same order: rotor ~1e-8..1e-7 kg m^2 times a gear ratio of a few hundred, squared).
  Menagerie models none, and without it a twin at 10 ms drops the prism under knot
  noise that the 2 ms plant holds through; with it the two timesteps agree
  (``tests/test_grasp.py::test_twin_and_plant_agree_on_command_noise``).
"""

from __future__ import annotations

import dataclasses
import math

import mujoco

from primpc_drake.scenes.scene_checks import FINGER_KP_NM_PER_RAD, check_number


@dataclasses.dataclass(frozen=True)
class PdGains:
    """Joint PD approximated by a MuJoCo position actuator."""

    kp_nm_per_rad: float = 3.0
    kv_nms_per_rad: float = 0.1
    torque_limit_nm: float = 0.7
    armature_kgm2: float = 0.001

    def __post_init__(self) -> None:
        check_number("PdGains.kp_nm_per_rad", self.kp_nm_per_rad, *FINGER_KP_NM_PER_RAD, "N m/rad")
        if not (math.isfinite(self.torque_limit_nm) and self.torque_limit_nm > 0):
            raise ValueError(f"PdGains.torque_limit_nm must be finite and > 0, got {self.torque_limit_nm!r}")
        for name in ("kv_nms_per_rad", "armature_kgm2"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0):
                raise ValueError(f"PdGains.{name} must be finite and >= 0, got {value!r}")


def apply_position_gains(spec: mujoco.MjSpec, gains: PdGains, prefix: str = "") -> int:
    """Set kp, kv, a torque limit and joint armature on every position actuator ``prefix*``.

    Returns how many actuators were changed, so callers can assert they hit the hand.
    """
    changed = 0
    for actuator in spec.actuators:
        if not actuator.name.startswith(prefix):
            continue
        actuator.gainprm[0] = gains.kp_nm_per_rad
        actuator.biasprm[0] = 0.0
        actuator.biasprm[1] = -gains.kp_nm_per_rad
        actuator.biasprm[2] = -gains.kv_nms_per_rad
        actuator.forcelimited = mujoco.mjtLimited.mjLIMITED_TRUE
        actuator.forcerange = [-gains.torque_limit_nm, gains.torque_limit_nm]
        spec.joint(actuator.target).armature = gains.armature_kgm2
        changed += 1
    return changed
