"""Which scripted finger gaits actually turn the prism: open-loop replay and a random search.

A kinematic gait (``finger_gait``) is only a fingertip schedule; whether tracking it with
the position actuators turns the prism depends on contact dynamics the IK ignores: the
hand-picked gaits of the plain-knot primitive, replayed open loop, turn it at only
8-13 deg/s for a commanded 20-35 deg/s. :func:`replay_gait` runs a gait's joint targets
open loop in the hand scene from the grasp keyframe and measures what the prism did;
:func:`search_gaits` samples gait parameters, replays each and ranks them by the
slowest rotation rate over a set of scene variations (a gait that only works at one
friction is not coordination, it is luck). ``tools/make_rotation_primitive.py
--gaits searched --cycle`` builds the rotation default from the best five and a cycle.
"""

from __future__ import annotations

import dataclasses
import math

import mujoco
import numpy as np

from primpc_drake.core.config_checks import Config, integer, positive
from primpc_drake.core.quaternions import quat_conj, quat_mul, twist_swing_z, unwrapped_heading
from primpc_drake.primitives.finger_gait import GaitConfig, gait_trajectory
from primpc_drake.scenes.grasp import hand_scene_with_grasp
from primpc_drake.scenes.hand_scene import HandSceneConfig

PHASE_ORDERS = (("th", "ff", "mf", "rf"), ("th", "mf", "ff", "rf"), ("th", "rf", "mf", "ff"), ("ff", "th", "mf", "rf"))


@dataclasses.dataclass(frozen=True)
class GaitReplay:
    """What an open-loop replay did. Angles in deg, lengths in m, times in s."""

    rotation_deg: float  # unwrapped turn about the prism axis at the end (or at the drop)
    duration_s: float  # simulated time replayed (shorter than the gait if it dropped)
    drop_time_s: float | None  # first object-table contact, None if none
    median_drift_m: float  # object centre distance from its start
    median_tilt_deg: float  # orientation error about the other two axes
    palm_contact_fraction: float  # of the simulated steps

    @property
    def rate_deg_s(self) -> float:
        return self.rotation_deg / self.duration_s if self.duration_s > 0 else 0.0

    def held(self, max_median_drift_m: float) -> bool:
        """No drop, and the prism stayed within ``max_median_drift_m`` (median) of its start."""
        return self.drop_time_s is None and self.median_drift_m <= max_median_drift_m


def replay_gait(model: mujoco.MjModel, gait: GaitConfig, scene: HandSceneConfig) -> GaitReplay:
    """Track ``gait``'s joint targets open loop from ``model``'s ``grasp`` keyframe.

    ``model`` is the hand scene with its grasp (``hand_scene_with_grasp(scene)``, possibly
    at another friction or mass); the targets come from IK on that model.
    """
    _, targets, _ = gait_trajectory(model, gait, scene, model.key("grasp").qpos.copy())
    return replay_targets(model, targets, gait.rate_hz)


def replay_targets(model: mujoco.MjModel, targets: np.ndarray, rate_hz: float) -> GaitReplay:
    """Hold each row of ``targets`` (T, nu) rad for 1 / ``rate_hz`` s from the ``grasp``
    keyframe; stops at the first object-table contact."""
    targets = np.asarray(targets, dtype=float)
    if targets.ndim != 2 or targets.shape[1] != model.nu or len(targets) < 2 or not np.all(np.isfinite(targets)):
        raise ValueError(f"targets must be a finite (T >= 2, nu={model.nu}) array, got shape {targets.shape}")
    if not (math.isfinite(rate_hz) and rate_hz > 0):
        raise ValueError(f"rate_hz must be finite and > 0, got {rate_hz!r}")
    start = model.key("grasp").qpos.copy()
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("grasp").id)
    table, palm = model.sensor("object_table_contact").adr[0], model.sensor("object_palm_contact").adr[0]
    sample_every = max(1, round(0.1 / model.opt.timestep))
    end_s = (len(targets) - 1) / rate_hz
    poses, palm_steps, steps, drop = [start[0:7]], 0, 0, None  # object qpos every ~0.1 s
    while data.time < end_s:
        data.ctrl[:] = targets[min(int(data.time * rate_hz), len(targets) - 1)]
        mujoco.mj_step(model, data)
        steps += 1
        palm_steps += data.sensordata[palm] > 0
        if steps % sample_every == 0 or data.sensordata[table] > 0:
            poses.append(data.qpos[0:7].copy())
        if data.sensordata[table] > 0:
            drop = float(data.time)
            break
    poses = np.array(poses)
    quat = poses[:, 3:7] / np.linalg.norm(poses[:, 3:7], axis=-1, keepdims=True)
    swing = twist_swing_z(quat_mul(quat_conj(quat[0]), quat[1:]))[1]
    return GaitReplay(
        math.degrees(float(unwrapped_heading(quat)[-1])),
        float(data.time),
        drop,
        float(np.median(np.linalg.norm(poses[1:, 0:3] - start[0:3], axis=-1))),
        float(np.median(np.degrees(np.linalg.norm(swing, axis=-1)))),
        float(palm_steps) / max(steps, 1),
    )


def random_gait(rng: np.random.Generator, duration_s: float = 12.0) -> GaitConfig:
    """A gait with parameters drawn uniformly from the ranges the search covers."""
    return GaitConfig(
        speed_deg_s=float(rng.uniform(15.0, 90.0)),
        window_deg=float(rng.uniform(8.0, 25.0)),
        swing_fraction=float(rng.uniform(0.12, 0.4)),
        lift_m=float(rng.uniform(0.005, 0.025)),
        press_m=float(rng.uniform(0.002, 0.010)),
        phase_order=PHASE_ORDERS[rng.integers(len(PHASE_ORDERS))],
        duration_s=duration_s,
    )


@dataclasses.dataclass(frozen=True)
class SearchConfig(Config):
    """Random search: ``num_gaits`` screened for ``screen_s`` at the nominal scene; the
    ``num_validated`` best screened ones replayed for ``validate_s`` in every scene of
    ``variations`` (HandSceneConfig field overrides; the nominal scene is always first)."""

    num_gaits: int = 380
    seed: int = 0
    screen_s: float = 12.0
    validate_s: float = 24.0
    num_validated: int = 30
    # Open loop nothing corrects the prism's walk; the MPC will, so only a gross one (half
    # the prism's width) disqualifies.
    max_median_drift_m: float = 0.02
    variations: tuple[tuple[tuple[str, float], ...], ...] = (
        (("object_friction", 0.7),),
        (("object_friction", 1.3),),
        (("object_mass_kg", 0.075),),
    )

    def check(self) -> None:
        for name in ("num_gaits", "num_validated"):
            integer(self, name, minimum=1)
        positive(self, "screen_s", "validate_s", "max_median_drift_m")
        scene_fields = {f.name for f in dataclasses.fields(HandSceneConfig)}
        for variation in self.variations:
            unknown = sorted({key for key, _ in variation} - scene_fields)
            if unknown:
                raise ValueError(f"SearchConfig.variations: {unknown} are not HandSceneConfig fields")


@dataclasses.dataclass(frozen=True)
class RankedGait:
    gait: GaitConfig
    screen: GaitReplay
    validation: tuple[GaitReplay, ...]  # nominal first, then ``variations`` in order
    max_median_drift_m: float

    @property
    def qualified(self) -> bool:
        """No drop and no drift past the limit in any validation scene."""
        return all(r.held(self.max_median_drift_m) for r in self.validation)

    @property
    def robust_rate_deg_s(self) -> float:
        """Slowest rate over the validation scenes; -inf if not :attr:`qualified`."""
        return min(r.rate_deg_s for r in self.validation) if self.qualified else -math.inf


def search_gaits(scene: HandSceneConfig, config: SearchConfig = SearchConfig(), progress=None) -> list[RankedGait]:
    """Screen, validate and rank random gaits; best (highest robust rate) first.

    Deterministic given ``config.seed``. A gait is disqualified (robust rate -inf) by a
    drop, or a median drift over ``max_median_drift_m``, in any validation scene.
    """
    rng = np.random.default_rng(config.seed)
    nominal = hand_scene_with_grasp(scene)
    screened = []
    for i in range(config.num_gaits):
        gait = random_gait(rng, config.screen_s)
        result = replay_gait(nominal, gait, scene)
        screened.append((gait, result))
        if progress:
            progress(i, gait, result)
    keep = [s for s in screened if s[1].held(config.max_median_drift_m)]
    keep.sort(key=lambda s: -s[1].rotation_deg)
    scenes = [scene] + [dataclasses.replace(scene, **dict(v)) for v in config.variations]
    models = [nominal] + [hand_scene_with_grasp(s) for s in scenes[1:]]
    ranked = []
    for gait, screen in keep[: config.num_validated]:
        long = dataclasses.replace(gait, duration_s=config.validate_s)
        validation = tuple(replay_gait(m, long, s) for m, s in zip(models, scenes))
        ranked.append(RankedGait(gait, screen, validation, config.max_median_drift_m))
    ranked.sort(key=lambda r: -r.robust_rate_deg_s)
    return ranked


def gait_literal(gait: GaitConfig, digits: int = 4) -> str:
    """``GaitConfig(...)`` source text with rounded values (for the primitive script)."""
    fields = ", ".join(
        f"{f}={round(getattr(gait, f), digits)!r}"
        for f in ("speed_deg_s", "window_deg", "swing_fraction", "lift_m", "press_m")
    )
    return f"GaitConfig({fields}, phase_order={gait.phase_order!r})"


def project_gait(targets: np.ndarray, q_bar: np.ndarray, basis: np.ndarray) -> np.ndarray:
    """Joint targets (T, n) projected onto the primitive subspace ``q_bar + span(basis)``."""
    return q_bar + (np.asarray(targets) - q_bar) @ basis @ basis.T


__all__ = (
    "GaitReplay",
    "RankedGait",
    "SearchConfig",
    "gait_literal",
    "project_gait",
    "random_gait",
    "replay_gait",
    "replay_targets",
    "search_gaits",
)
