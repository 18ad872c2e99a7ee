"""``primpc sim rotation``: the rotation task, its action space and its run metrics.

Task options (``task_options`` in the simulation YAML, or ``--option key=value``):
weights and switches of :class:`RotationConfig`, plus

* ``action_space``: ``primitive`` (the paper's "Ours": primitive + residual),
  ``no_residual`` (primitive only) or ``joint`` ("No primitive": joint-space knots);
* ``primitive_file``: a primitive .npz (default: the shipped gait primitive with its
  cycle, ``data/rotation_gait_40mm.npz``, or with ``gait_phase`` off the hand-picked
  ``data/rotation_primitive_40mm.npz``);
* ``gait_phase``: with a primitive, decode about the primitive's gait cycle at a sampled
  phase (``planning.gait_phase_space``; the file must hold a cycle) instead of about its
  mean posture; ``phase_explore_rad`` / ``phase_refine_rad``: the phase's std floors;
  ``phase_rate_scale``: the rate a plan's phase goes on at, x the cycle's nominal rate;
  ``correction_decay_s``: how fast z and dq fade as the gait goes on (0: never);
* ``residual_explore_rad`` / ``residual_refine_rad``: residual (or joint) std floors,
  paper 1.0 / 0.1 rad; ``coef_explore_scale`` / ``coef_refine_scale``: primitive floors
  as multiples of each coefficient's range, paper 1.0 / 0.3 (unset: the paper's, or
  0.1 / 0.03 with ``gait_phase``, where the cycle carries the motion and z corrects it);
* ``absorb_clamp``: the residual absorbs the command clamp (``tasks.space_options``).
"""

from __future__ import annotations

import dataclasses
import pathlib
from collections.abc import Mapping

import mujoco
import numpy as np

from primpc_drake.planning.action_space import JointSpace, PrimitiveResidualSpace, actuator_ctrl_range
from primpc_drake.planning.gait_phase_space import GaitPhaseSpace
from primpc_drake.primitives.io import load_primitive
from primpc_drake.tasks.rotation import RotationConfig, RotationTask
from primpc_drake.tasks.grasp_metrics import unique_times
from primpc_drake.tasks.rotation_metrics import rotation_metrics
from primpc_drake.tasks.sensors import contact_flags
from primpc_drake.tasks.space_options import check_primitive_file, check_space_options

DATA = pathlib.Path(__file__).resolve().parents[1] / "data"
# The defaults: with ``gait_phase`` the searched gaits' primitive and cycle, without it the
# hand-picked gaits' d = 4 primitive (``scripts/make_rotation_primitive.py`` makes both).
DEFAULT_GAIT_PRIMITIVE = DATA / "rotation_gait_40mm.npz"
DEFAULT_PRIMITIVE = DATA / "rotation_primitive_40mm.npz"


@dataclasses.dataclass(frozen=True)
class RotationOptions:
    """Everything ``primpc sim rotation`` can be told about the task (units in names)."""

    w_pos: float = RotationConfig.w_pos
    w_par: float = RotationConfig.w_par
    w_perp: float = RotationConfig.w_perp
    direction: int = 1
    drop_constraint: bool = True
    palm_constraint: bool = True
    action_space: str = "primitive"
    primitive_file: str = ""
    residual_explore_rad: float = 1.0
    residual_refine_rad: float = 0.1
    coef_explore_scale: float | None = None  # None: 1.0, or 0.1 with gait_phase
    coef_refine_scale: float | None = None  # None: 0.3, or 0.03 with gait_phase
    absorb_clamp: bool = True  # on: no finger freezes past a limit (tasks.space_options)
    gait_phase: bool = True
    phase_explore_rad: float = 0.1
    phase_refine_rad: float = 0.02
    phase_rate_scale: float = 1.0
    correction_decay_s: float = 0.2

    def __post_init__(self) -> None:
        if not isinstance(self.gait_phase, bool):
            raise ValueError(f"RotationOptions.gait_phase must be true or false, got {self.gait_phase!r}")
        for name, paper, phase in (("coef_explore_scale", 1.0, 0.1), ("coef_refine_scale", 0.3, 0.03)):
            if getattr(self, name) is None:
                object.__setattr__(self, name, phase if self.gait_phase else paper)
        check_space_options("RotationOptions", self)
        for name in ("phase_explore_rad", "phase_refine_rad", "phase_rate_scale", "correction_decay_s"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int | float):
                raise ValueError(f"RotationOptions.{name} must be a number, got {value!r}")
        if not (0 < self.phase_refine_rad < self.phase_explore_rad < float("inf")):
            raise ValueError("RotationOptions: need 0 < phase_refine_rad < phase_explore_rad, got "
                             f"{self.phase_refine_rad!r} / {self.phase_explore_rad!r}")
        if not (0 <= self.phase_rate_scale < float("inf")):
            raise ValueError(f"RotationOptions.phase_rate_scale must be finite and >= 0, got {self.phase_rate_scale!r}")
        if not (0 <= self.correction_decay_s < float("inf")):
            raise ValueError(f"RotationOptions.correction_decay_s must be finite and >= 0, got {self.correction_decay_s!r}")
        self.task_config()  # validates the cost fields, naming RotationConfig's

    def check_files(self) -> None:
        """The primitive file these options would load (``registry.check_task_options``)."""
        check_primitive_file(self, DEFAULT_GAIT_PRIMITIVE if self.gait_phase else DEFAULT_PRIMITIVE,
                             needs_cycle=self.gait_phase)

    def task_config(self) -> RotationConfig:
        return RotationConfig(w_pos=self.w_pos, w_par=self.w_par, w_perp=self.w_perp, direction=self.direction,
                              drop_constraint=self.drop_constraint, palm_constraint=self.palm_constraint)


def make_rotation(model: mujoco.MjModel, options: RotationOptions, keyframe: str = "grasp"):
    """(RotationTask, action space) on the twin ``model``, starting from ``keyframe``."""
    task = RotationTask(model, options.task_config(), model.key(keyframe).qpos.copy())
    low, high = actuator_ctrl_range(model)
    floors = (options.residual_explore_rad, options.residual_refine_rad)
    if options.action_space == "joint":
        return task, JointSpace(low, high, sigma_explore=floors[0], sigma_refine=floors[1])
    path = options.primitive_file or (DEFAULT_GAIT_PRIMITIVE if options.gait_phase else DEFAULT_PRIMITIVE)
    primitive = load_primitive(path)
    names = tuple(model.actuator(i).name for i in range(model.nu))
    if primitive.joint_names != names:
        raise ValueError(f"primitive joints {primitive.joint_names} do not match the model's actuators {names}")
    if options.gait_phase:
        if primitive.cycle is None:
            raise ValueError(f"primitive file {path} holds no gait cycle; "
                             "set gait_phase=false or make one with scripts/make_rotation_primitive.py --cycle")
        return task, GaitPhaseSpace(primitive, low, high, residual=options.action_space == "primitive",
                                    phase_floors_rad=(options.phase_explore_rad, options.phase_refine_rad),
                                    residual_floors=floors,
                                    coef_floor_scale=(options.coef_explore_scale, options.coef_refine_scale),
                                    absorb_clamp=options.absorb_clamp,
                                    correction_decay_s=options.correction_decay_s or None,  # 0: persist
                                    phase_rate_rad_s=options.phase_rate_scale * primitive.cycle.rate_rad_s)
    space = PrimitiveResidualSpace(primitive, low, high, residual=options.action_space == "primitive",
                                   residual_floors=floors,
                                   coef_floor_scale=(options.coef_explore_scale, options.coef_refine_scale),
                                   absorb_clamp=options.absorb_clamp)
    return task, space


def rotation_run_metrics(time_s: np.ndarray, qpos: np.ndarray, model: mujoco.MjModel,
                         options: Mapping[str, object]) -> dict:
    """Rotation metrics (``rotation_metrics``) of a run from the plant's logged qpos."""
    direction = int(dict(options).get("direction", 1))
    time_s, qpos = unique_times(time_s, qpos)
    task = RotationTask(model, RotationConfig(direction=direction), qpos[0])
    psi = np.empty(time_s.size)
    for i, q in enumerate(qpos):
        task.observe_quat(q[3:7])
        psi[i] = task.psi_measured
    contacts = contact_flags(model, qpos, "object_table_contact", "object_palm_contact")
    dropped, palm_contact = contacts["object_table_contact"], contacts["object_palm_contact"]
    metrics = rotation_metrics(time_s, psi, dropped, direction).as_dict()
    metrics["palm_contact_fraction"] = float(palm_contact.mean())
    return metrics
