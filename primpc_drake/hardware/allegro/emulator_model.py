"""The MuJoCo model behind the emulated hand: menagerie Allegro, torque-driven.

A motor model, not the task's hand scene: the bare menagerie hand (``load_spec(*ALLEGRO)``,
palm fixed in the world) with its 16 position actuators turned into motors (``ctrl`` =
joint torque, N m, limited to the v4 hardware torque limits), plus the 0.001 kg m^2 joint
armature that ``primpc_drake/scenes/actuation.py`` uses for the geared motors. A motor
model is what the real hand is from the bus's point of view: PWM in, motion out; the PD
runs on the host (in the driver under test), not inside the model. No object and no
table: the emulator tests the driver, not grasping; the scene with the prism stays the
twin's job.
"""

from __future__ import annotations

import dataclasses

import mujoco
import numpy as np

from primpc_drake.hardware.allegro.limits import JOINT_LOWER_RAD, JOINT_UPPER_RAD, TORQUE_LIMIT_NM
from primpc_drake.scenes.actuation import PdGains
from primpc_drake.scenes.menagerie import ALLEGRO, load_spec


@dataclasses.dataclass(frozen=True)
class EmulatorModelConfig:
    timestep_s: float = 0.001  # 3 substeps per 3 ms position period
    gravity_on: bool = True
    armature_kgm2: float = PdGains().armature_kgm2  # same reflected rotor inertia as the twin

    def __post_init__(self) -> None:
        if not (0 < self.timestep_s <= 0.003):
            raise ValueError(f"EmulatorModelConfig.timestep_s must be in (0, 0.003], got {self.timestep_s!r}")
        if not self.armature_kgm2 >= 0:
            raise ValueError(f"EmulatorModelConfig.armature_kgm2 must be >= 0, got {self.armature_kgm2!r}")


def build_emulator_model(config: EmulatorModelConfig) -> mujoco.MjModel:
    """Menagerie Allegro right hand with 16 torque motors in driver joint order."""
    spec = load_spec(*ALLEGRO)
    spec.option.timestep = config.timestep_s
    if not config.gravity_on:
        spec.option.gravity = [0.0, 0.0, 0.0]
    if len(spec.actuators) != 16:
        raise RuntimeError(f"expected 16 Allegro actuators in the menagerie hand, found {len(spec.actuators)}")
    for index, actuator in enumerate(spec.actuators):
        actuator.set_to_motor()
        actuator.gear = [1.0, 0, 0, 0, 0, 0]
        actuator.ctrllimited = mujoco.mjtLimited.mjLIMITED_TRUE
        actuator.ctrlrange = [-TORQUE_LIMIT_NM[index], TORQUE_LIMIT_NM[index]]
        spec.joint(actuator.target).armature = config.armature_kgm2
    model = spec.compile()
    # Driver order must be actuator order: ff, mf, rf, th, joints 0..3 each.
    names = [model.actuator(i).name for i in range(model.nu)]
    expected = [f"{f}a{j}" for f in ("ff", "mf", "rf", "th") for j in range(4)]
    if names != expected:
        raise RuntimeError(f"menagerie actuator order changed: {names}")
    return model


def actuated_qpos_indices(model: mujoco.MjModel) -> np.ndarray:
    """qpos address of each actuator's joint, in actuator (= driver) order."""
    return np.array([model.jnt_qposadr[model.actuator_trnid[i, 0]] for i in range(model.nu)])


def default_initial_q_rad() -> np.ndarray:
    """Zero pose moved into the joint limits (the thumb base range excludes 0)."""
    return np.clip(np.zeros(16), JOINT_LOWER_RAD, JOINT_UPPER_RAD)
