"""Continuous in-hand rotation of the prism about its principal axis (paper eq. l_rot).

Running cost per simulated step:

    w_pos ||p - p0||^2 + w_par (psi - psi_des)^2 + w_perp ||e_perp||^2

with p the object position (m), psi its unwrapped rotation about its own principal
(body z) axis relative to the start orientation q0 (rad), and e_perp the rotation vector
(rad) of what is left of the orientation error once that twist is removed. psi_des is
re-set at every replanning to ``lead_rad`` (one revolution) ahead of the measured psi,
in ``direction``, so the target never is reached.

Constraints, checked after every simulated step: any object-table contact is a drop;
and, unless ``palm_constraint`` is off, any object-palm contact is a violation too.
Without the second one the planner learns to wedge the prism against the palm and spin
it there (74 % of the time in palm contact, 66 deg of tilt, in a 10 s probe), which is
exactly the palm support the task rules out.

Weights: w_pos = 1e5 /m^2 because at 1e4 the planner trades position for angle -- it
spins the prism 220 deg in 0.5 s while it rolls 3-5 cm out along the finger row (10 s,
N = 350: 372 deg, 49 mm drift), a flick that leaves no grasp to continue from; at 1e5
the same run keeps the prism within 1 cm (0.5 mm at the end) and the turning comes from
the fingers. w_par = 1 with the one-revolution lead, w_perp = 100 /rad^2 (with the
older d = 7 primitive, 1000 kept the tilt under 8 deg instead of 14 and turned 143 deg
instead of 79 in 10 s, most of it in the last 3 s; not retried with the shipped one).
w_perp = 30 with the shipped primitive (60 s, N = 350, seeds 0-4): 1161 / 718 / 253 / 441 /
705 deg (seed 0 three revolutions, median tilt 17 deg instead of 8; seed 2 a drop at
40.6 s); the default: 786 / 695 / 850 / 566 / 386 (a drop at 29.8 s in seed 3). The same
mean (656 vs 657 deg) with a wider spread -- not a better default.
"""

from __future__ import annotations

import dataclasses
import math

import mujoco
import numpy as np

from primpc_drake.tasks.base import Task
from primpc_drake.tasks.orientation import quat_conj, quat_mul, twist_swing_z
from primpc_drake.tasks.sensors import read, sensor_slice


@dataclasses.dataclass(frozen=True)
class RotationConfig:
    """Weights (per step) and rotation target. Units: 1/m^2, 1/rad^2, rad."""

    w_pos: float = 100000.0
    w_par: float = 1.0
    w_perp: float = 100.0
    lead_rad: float = 2.0 * math.pi
    direction: int = 1  # +1: counter-clockwise about the object's body z axis
    drop_constraint: bool = True
    palm_constraint: bool = True

    def __post_init__(self) -> None:
        for name in ("w_pos", "w_par", "w_perp", "lead_rad"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0):
                raise ValueError(f"RotationConfig.{name} must be finite and >= 0, got {value!r}")
        if self.direction not in (1, -1):
            raise ValueError(f"RotationConfig.direction must be +1 or -1, got {self.direction!r}")


class RotationTask(Task):
    """Cost, drop constraint and heading reference of the rotation task."""

    def __init__(self, model: mujoco.MjModel, config: RotationConfig, start_qpos: np.ndarray):
        self.config = config
        self._pos = sensor_slice(model, "object_pos")
        self._quat = sensor_slice(model, "object_quat")
        self.violating_contacts = tuple(
            sensor_slice(model, name) for name, on in (("object_table_contact", config.drop_constraint),
                                                       ("object_palm_contact", config.palm_constraint)) if on)
        self._model = model
        self._data = mujoco.MjData(model)
        self.p0 = np.array(start_qpos[0:3], dtype=float)
        self.q0 = np.array(start_qpos[3:7], dtype=float) / np.linalg.norm(start_qpos[3:7])
        self.psi_measured = 0.0  # unwrapped, rad
        self._psi_wrapped = 0.0
        self.psi_des = config.direction * config.lead_rad

    # -- reference -------------------------------------------------------------------
    def update_reference(self, time_s: float, state: np.ndarray) -> None:
        """Unwrap the measured angle and put the target one revolution ahead of it."""
        mujoco.mj_setState(self._model, self._data, np.asarray(state), mujoco.mjtState.mjSTATE_FULLPHYSICS)
        self.observe_quat(self._data.qpos[3:7])

    def observe_quat(self, quat_wxyz: np.ndarray) -> None:
        wrapped = float(self.twist(np.asarray(quat_wxyz)[None])[0])
        step = (wrapped - self._psi_wrapped + math.pi) % (2 * math.pi) - math.pi
        self.psi_measured += step
        self._psi_wrapped = wrapped
        self.psi_des = self.psi_measured + self.config.direction * self.config.lead_rad

    def twist(self, quat: np.ndarray) -> np.ndarray:
        """Wrapped rotation (rad) about the body z axis relative to q0, any leading shape."""
        return twist_swing_z(quat_mul(quat_conj(self.q0), quat))[0]

    # -- cost ------------------------------------------------------------------------
    def rollout_angles(self, quat: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Unwrapped psi (N, T) continuing from the measured angle, and e_perp (N, T, 2)."""
        q_rel = quat_mul(quat_conj(self.q0), quat)
        wrapped, e_perp = twist_swing_z(q_rel)
        start = np.full(wrapped.shape[:-1] + (1,), self._psi_wrapped)
        unwrapped = np.unwrap(np.concatenate([start, wrapped], axis=-1), axis=-1)[..., 1:]
        return self.psi_measured + unwrapped - self._psi_wrapped, e_perp

    def object_track(self, sensordata: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Object position (N, T, 3) m, unwrapped psi (N, T) rad and e_perp (N, T, 2) rad."""
        psi, e_perp = self.rollout_angles(read(sensordata, self._quat))
        return read(sensordata, self._pos), psi, e_perp

    def cost_terms(self, sensordata: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The weighted position, angle and tilt terms of every step, each (N, T)."""
        c = self.config
        pos, psi, e_perp = self.object_track(sensordata)
        return (c.w_pos * np.sum((pos - self.p0) ** 2, axis=-1), c.w_par * (psi - self.psi_des) ** 2,
                c.w_perp * np.sum(e_perp**2, axis=-1))

    def stage_costs(self, sensordata: np.ndarray) -> np.ndarray:
        """Running cost of every step, (N, T)."""
        position, angle, tilt = self.cost_terms(sensordata)
        return position + angle + tilt

    def running_cost(self, state: np.ndarray, sensordata: np.ndarray, control: np.ndarray) -> np.ndarray:
        """Cost of each rollout (N,): stage costs summed over the horizon."""
        return self.stage_costs(sensordata).sum(axis=-1)
