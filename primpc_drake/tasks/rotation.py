"""``rotation``: turn the prism continuously about its principal axis, palm down (paper eq. l_rot).

Running cost per simulated step:

    w_pos ||p - p0||^2 + w_par (psi - psi_des)^2 + w_perp ||e_perp||^2

with p the object position (m) and p0 where it is held: with ``hold`` ``point`` (the
default) at (``hold_x_m``, ``hold_y_m``) = (10, -3) mm in the palm plane of the mount
frame, at the height it was placed -- inside the band where all four fingertips reach
the gait, so a prism placed off it is brought there rather than held where three
fingers hold it and none can swing (``docs/log/2026-12-22-placement-and-hold-point.md``);
with ``start`` where it was placed (the paper's p0). psi is its unwrapped rotation about
its own principal (body z) axis relative to the start orientation q0 (rad), and e_perp
the rotation vector (rad) of what is left of the orientation error once that twist is
removed. psi_des is re-set at every replanning to ``LEAD_RAD`` (one revolution) ahead
of the measured psi, in ``direction``, so the target is never reached.

Constraints, checked after every simulated step: object-table contact is a drop; unless
``palm_constraint`` is off, object-palm contact is a violation too (without it the
planner wedges the prism against the palm and spins it there -- the palm support the
task rules out). w_pos is large (1e5 /m^2) because a smaller one lets the planner trade
position for angle: a flick that leaves no grasp to continue from.

Options (:class:`RotationOptions`, ``--option key=value``): the weights and switches;
``action_space`` ``primitive`` (the paper's "Ours": primitive + residual),
``no_residual`` or ``joint`` ("No primitive"); ``primitive_file`` (default: the shipped
gait primitive with its cycle, or with ``gait_phase`` off the hand-picked d = 4 one);
``gait_phase``: decode about the primitive's gait cycle at a sampled phase
(``planning.action_spaces.gait_phase``) with its phase floors, rate and correction decay;
residual and coefficient std floors (paper 1.0 / 0.1 rad and 1.0 / 0.3 x range; the
coefficient floors are 0.1 / 0.03 with ``gait_phase``, where the cycle carries the
motion and z corrects it); ``absorb_clamp`` (``tasks.action_space_options``).

Metrics (paper Sec. III-B): an *attempt* is one try at a full revolution. The first
starts with the trial; each completed revolution (the unwrapped angle, measured in the
commanded direction, gains another 360 deg since the attempt started) is a *success* and
starts the next. A *drop* fails the attempt in progress and ends the trial (the closed
loop does not reset the object). An attempt still in progress at the end without a drop
is *incomplete* and counts neither way (its progress appears, last, in
``max_rotation_per_attempt_deg``).
"""

from __future__ import annotations

import contextlib
import dataclasses
import math
import pathlib
import warnings
from collections.abc import Mapping

import mujoco
import numpy as np

from primpc_drake.core.config_checks import increasing, non_negative, one_of, positive, within
from primpc_drake.core.mujoco_model import actuator_ctrl_range
from primpc_drake.core.mujoco_sensors import contact_flags, read, sensor_slice
from primpc_drake.core.quaternions import quat_conj, quat_mul, twist_swing_z
from primpc_drake.core.time_series import checked_log, unique_times
from primpc_drake.planning.task import Task
from primpc_drake.primitives.io import load_primitive
from primpc_drake.primitives.rotation_primitive import CYCLE_GAIT, cycle_for_prism
from primpc_drake.scenes.hand_scene import mount_to_world_rotation, object_offset_in_mount_m
from primpc_drake.tasks.action_space_options import (
    HandSpaceOptions,
    check_primitive_file,
    make_hand_space,
)
from primpc_drake.tasks.prism_geometry import object_vertices_body
from primpc_drake.tasks.scenes import hand_scene
from primpc_drake.tasks.task_entry import TaskEntry

# How far ahead of the measured angle the target is kept: one revolution, never reached.
LEAD_RAD = 2.0 * math.pi


class RotationTask(Task):
    """Cost, drop constraint and heading reference of the rotation task; ``config`` is the
    task's options (the weights, ``direction`` and the constraint switches are read)."""

    def __init__(self, model: mujoco.MjModel, config: RotationOptions, start_qpos: np.ndarray):
        self.config = config
        self._pos = sensor_slice(model, "object_pos")
        self._quat = sensor_slice(model, "object_quat")
        self.violating_contacts = tuple(
            sensor_slice(model, name)
            for name, on in (
                ("object_table_contact", config.drop_constraint),
                ("object_palm_contact", config.palm_constraint),
            )
            if on
        )
        self._model = model
        self._data = mujoco.MjData(model)
        self.p0 = np.array(start_qpos[0:3], dtype=float)
        self.q0 = np.array(start_qpos[3:7], dtype=float) / np.linalg.norm(start_qpos[3:7])
        self.psi_measured = 0.0  # unwrapped, rad
        self._psi_wrapped = 0.0
        self.psi_des = config.direction * LEAD_RAD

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
        self.psi_des = self.psi_measured + self.config.direction * LEAD_RAD

    def reference_state(self) -> tuple[float, float, float]:
        return (self.psi_measured, self._psi_wrapped, self.psi_des)

    def set_reference_state(self, state: tuple[float, float, float]) -> None:
        self.psi_measured, self._psi_wrapped, self.psi_des = state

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
        return (
            c.w_pos * np.sum((pos - self.p0) ** 2, axis=-1),
            c.w_par * (psi - self.psi_des) ** 2,
            c.w_perp * np.sum(e_perp**2, axis=-1),
        )

    def stage_costs(self, sensordata: np.ndarray) -> np.ndarray:
        """Running cost of every step, (N, T)."""
        position, angle, tilt = self.cost_terms(sensordata)
        return position + angle + tilt

    def running_cost(self, state: np.ndarray, sensordata: np.ndarray, control: np.ndarray) -> np.ndarray:
        """Cost of each rollout (N,): stage costs summed over the horizon."""
        return self.stage_costs(sensordata).sum(axis=-1)


@dataclasses.dataclass(frozen=True)
class RotationMetrics:
    accumulated_rotation_deg: float  # signed progress at the end of the trial (or drop)
    max_rotation_deg: float  # largest progress reached
    revolutions: int
    attempts: int
    successes: int
    success_ratio: float  # successes / attempts; nan when there was no attempt
    turn_speeds_deg_s: tuple[float, ...]  # 360 / duration of each successful turn
    median_turn_speed_deg_s: float  # nan without a successful turn
    drops: int
    drop_time_s: float | None
    max_rotation_per_attempt_deg: tuple[float, ...]  # each attempt, the last one included

    def as_dict(self) -> dict:
        return {k: (list(v) if isinstance(v, tuple) else v) for k, v in dataclasses.asdict(self).items()}


def rotation_metrics(
    time_s: np.ndarray, psi_rad: np.ndarray, dropped: np.ndarray, direction: int = 1
) -> RotationMetrics:
    """Metrics of one trial from samples of time (s), unwrapped angle (rad), drop flags."""
    time_s, psi, dropped = checked_log(time_s, psi_rad=psi_rad, dropped=np.asarray(dropped, dtype=bool))
    if direction not in (1, -1):
        raise ValueError(f"direction must be +1 or -1, got {direction!r}")

    drop_index = int(np.argmax(dropped)) if dropped.any() else None
    end = drop_index if drop_index is not None else time_s.size - 1
    progress = np.degrees(direction * (psi[: end + 1] - psi[0]))

    speeds, per_attempt = [], []
    attempt_start_deg, attempt_start_t = 0.0, time_s[0]
    attempt_max = 0.0
    for i in range(progress.size):
        attempt_max = max(attempt_max, progress[i] - attempt_start_deg)
        if progress[i] - attempt_start_deg >= 360.0:
            speeds.append(360.0 / (time_s[i] - attempt_start_t))
            per_attempt.append(360.0)
            attempt_start_deg += 360.0
            attempt_start_t = time_s[i]
            attempt_max = progress[i] - attempt_start_deg
    successes = len(speeds)
    # The attempt in progress at the end (failed by a drop, or incomplete) is listed too:
    # for a controller that never completes a turn it is the only informative number.
    per_attempt.append(attempt_max)
    attempts = successes + (1 if drop_index is not None else 0)
    return RotationMetrics(
        accumulated_rotation_deg=float(progress[-1]),
        max_rotation_deg=float(progress.max()),
        revolutions=successes,
        attempts=attempts,
        successes=successes,
        success_ratio=successes / attempts if attempts else math.nan,
        turn_speeds_deg_s=tuple(float(s) for s in speeds),
        median_turn_speed_deg_s=float(np.median(speeds)) if speeds else math.nan,
        drops=1 if drop_index is not None else 0,
        drop_time_s=float(time_s[drop_index]) if drop_index is not None else None,
        max_rotation_per_attempt_deg=tuple(float(a) for a in per_attempt),
    )


DATA = pathlib.Path(__file__).resolve().parents[1] / "data"
# The defaults: with ``gait_phase`` the searched gaits' primitive and cycle, without it the
# hand-picked gaits' d = 4 primitive (``tools/make_rotation_primitive.py`` makes both).
DEFAULT_GAIT_PRIMITIVE = DATA / "rotation_gait_40mm.npz"
DEFAULT_PRIMITIVE = DATA / "rotation_primitive_40mm.npz"


@dataclasses.dataclass(frozen=True)
class RotationOptions(HandSpaceOptions):
    """Everything ``primpc sim rotation`` can be told about the task (units in names);
    the task reads it as its ``config``."""

    w_pos: float = 100000.0  # 1/m^2
    w_par: float = 1.0  # 1/rad^2
    w_perp: float = 100.0  # 1/rad^2
    direction: int = 1  # +1: counter-clockwise about the prism's body z axis, -1: clockwise
    drop_constraint: bool = True
    palm_constraint: bool = True
    # HandSpaceOptions: action_space, primitive_file, residual floors, and:
    coef_explore_scale: float | None = None  # None: 1.0, or 0.1 with gait_phase
    coef_refine_scale: float | None = None  # None: 0.3, or 0.03 with gait_phase
    absorb_clamp: bool = True  # on: no finger freezes past a limit (tasks.action_space_options)
    gait_phase: bool = True
    cycle_for_size: bool = True  # a prism of another size than the cycle's gets its own cycle
    phase_explore_rad: float = 0.1
    phase_refine_rad: float = 0.02
    phase_rate_scale: float = 1.0
    correction_decay_s: float = 0.2
    hold: str = "point"  # where w_pos holds the prism: "point" (below) or "start" (where placed)
    hold_x_m: float = 0.010  # the held point with hold=point: palm mount frame, palm plane
    hold_y_m: float = -0.003

    def __post_init__(self) -> None:
        for name, paper, phase in (("coef_explore_scale", 1.0, 0.1), ("coef_refine_scale", 0.3, 0.03)):
            if getattr(self, name) is None:
                object.__setattr__(self, name, phase if self.gait_phase is True else paper)
        super().__post_init__()

    def check(self) -> None:
        super().check()
        non_negative(self, "w_pos", "w_par", "w_perp", "phase_rate_scale", "correction_decay_s")
        one_of(self, "direction", (1, -1))
        one_of(self, "hold", ("start", "point"))
        for name in ("hold_x_m", "hold_y_m"):
            within(self, name, -0.05, 0.05, "m of the palm centre")
        positive(self, "phase_refine_rad")
        increasing(self, "phase_refine_rad", "phase_explore_rad")

    def check_files(self) -> None:
        """The primitive file these options would load (``registry.check_task_options``)."""
        check_primitive_file(
            self, DEFAULT_GAIT_PRIMITIVE if self.gait_phase else DEFAULT_PRIMITIVE, needs_cycle=self.gait_phase
        )


def make_rotation(model: mujoco.MjModel, options: RotationOptions, keyframe: str = "grasp"):
    """(RotationTask, action space) on the twin ``model``, starting from ``keyframe``."""
    task = RotationTask(model, options, model.key(keyframe).qpos.copy())
    # Where the prism is held, in the palm mount frame (None: a hand mounted elsewhere).
    held_at_m = None
    with contextlib.suppress(ValueError):
        held_at_m = object_offset_in_mount_m(model)
    if options.hold == "point":
        if held_at_m is None:
            raise ValueError("RotationOptions.hold=point needs the hand HandSceneConfig mounts; use hold=start")
        placed, held_at_m = held_at_m, (options.hold_x_m, options.hold_y_m, held_at_m[2])
        task.p0 = task.p0 + mount_to_world_rotation() @ np.subtract(held_at_m, placed)
    low, high = actuator_ctrl_range(model)
    if options.action_space == "joint":
        return task, make_hand_space(options, low, high, primitive=None)
    path = options.primitive_file or (DEFAULT_GAIT_PRIMITIVE if options.gait_phase else DEFAULT_PRIMITIVE)
    primitive = load_primitive(path)
    names = tuple(model.actuator(i).name for i in range(model.nu))
    if primitive.joint_names != names:
        raise ValueError(f"primitive joints {primitive.joint_names} do not match the model's actuators {names}")
    gait = None
    if options.gait_phase:
        if primitive.cycle is None:
            raise ValueError(
                f"primitive file {path} holds no gait cycle; "
                "set gait_phase=false or make one with tools/make_rotation_primitive.py --cycle"
            )
        primitive = sized_cycle(primitive, model, held_at_m) if options.cycle_for_size else primitive
        gait = {
            "phase_floors_rad": (options.phase_explore_rad, options.phase_refine_rad),
            "correction_decay_s": options.correction_decay_s or None,  # 0: persist
            "phase_rate_rad_s": options.phase_rate_scale * primitive.cycle.rate_rad_s,
        }
    return task, make_hand_space(options, low, high, lambda: primitive, gait)


def prism_af_m(model: mujoco.MjModel) -> float:
    """Across-flats size (m) of the model's hexagonal prism, from its mesh vertices."""
    vertices = object_vertices_body(model)
    return float(math.sqrt(3.0) * np.linalg.norm(vertices[:, :2], axis=1).max())


# A gait whose fingertips fall this far short of their faces runs on fewer fingers.
REACH_WARNING_M = 0.005


def sized_cycle(primitive, model: mujoco.MjModel, held_at_m: tuple[float, float, float] | None = None):
    """``primitive`` with a gait cycle made for the model's prism, when the prism is not
    the one its cycle was made for (0.1 mm) and the file says the cycle is
    ``CYCLE_GAIT``'s; otherwise ``primitive`` itself. Warns when the fingertips cannot
    reach the gait where the prism is held (``held_at_m``, palm mount frame; None: no
    reach map, e.g. a hand mounted elsewhere) by ``REACH_WARNING_M``."""
    made_for = primitive.metadata.get("object_af_m")
    if primitive.metadata.get("cycle_gait") != repr(CYCLE_GAIT) or made_for is None:
        return primitive
    af = prism_af_m(model)
    if held_at_m is not None:
        warn_if_out_of_reach(round(af, 5), held_at_m)
    if abs(af - float(made_for)) <= 1e-4:
        return primitive
    return dataclasses.replace(primitive, cycle=cycle_for_prism(round(af, 5))[0])


def warn_if_out_of_reach(af_m: float, held_at_m: tuple[float, float, float]) -> None:
    """Warn when ``CYCLE_GAIT``'s fingertips fall more than ``REACH_WARNING_M`` short of
    the faces of a prism ``af_m`` held at ``held_at_m`` (palm mount frame)."""
    worst_m = cycle_for_prism(af_m, tuple(held_at_m))[1]
    if worst_m > REACH_WARNING_M:
        warnings.warn(
            f"rotation: the hand cannot reach the gait for a {af_m * 1e3:.1f} mm prism held at "
            f"{[round(v * 1e3, 1) for v in held_at_m]} mm in the palm mount frame (fingertips up to "
            f"{worst_m * 1e3:.1f} mm short of their faces): expect it to turn slower "
            "(docs/log/2026-12-22-placement-and-hold-point.md)",
            stacklevel=3,
        )


def rotation_run_metrics(
    time_s: np.ndarray, qpos: np.ndarray, model: mujoco.MjModel, options: Mapping[str, object]
) -> dict:
    """Rotation metrics (``rotation_metrics``) of a run from the plant's logged qpos."""
    direction = int(dict(options).get("direction", 1))
    time_s, qpos = unique_times(time_s, qpos)
    task = RotationTask(model, RotationOptions(direction=direction), qpos[0])
    psi = np.empty(time_s.size)
    for i, q in enumerate(qpos):
        task.observe_quat(q[3:7])
        psi[i] = task.psi_measured
    contacts = contact_flags(model, qpos, "object_table_contact", "object_palm_contact")
    dropped, palm_contact = contacts["object_table_contact"], contacts["object_palm_contact"]
    metrics = rotation_metrics(time_s, psi, dropped, direction).as_dict()
    metrics["palm_contact_fraction"] = float(palm_contact.mean())
    return metrics


def rotation_summary(task: Mapping[str, object]) -> str:
    """A rotation in words: revolutions, the angle turned, and the drop."""
    drop = task.get("drop_time_s")
    dropped = f"dropped at {drop:.2f} s" if task["drops"] and drop is not None else "no drop"
    return f"{task['revolutions']} revolution(s), turned {task['accumulated_rotation_deg']:.0f} deg, {dropped}"


TASK = TaskEntry(
    "rotation",
    hand_scene,
    "grasp",
    make_rotation,
    "turn the prism about its axis, palm down (primitive + residual CEM, drop constraint)",
    metrics=rotation_run_metrics,
    options=RotationOptions,
    summary=rotation_summary,
    # A twin at the lowest friction the rotation must survive (x0.5): a nominal twin does
    # not see a slippery prism's slip coming (docs/log/2026-12-18-rotation-robustness.md).
    twin_friction_scale=0.5,
)
