"""A scripted kinematic finger gait that turns the prism about its axis.

This is the project's own source of rotation data (the paper used trajectories of a
simulation-trained SAC policy; we have none, and the paper notes that what such data
carry is "kinematic finger coordination"). The gait is purely kinematic:

* The prism turns at a constant rate about its principal axis. Each fingertip
  (ff, mf, rf, th, nominally on the faces at -60, 0, +60 and 180 deg, see
  ``scenes.grasp.CONTACT_FACES_DEG``) has a *stance*, in which its contact point turns
  with the prism from ``nominal - window`` to ``nominal + window``, then a *swing*, in
  which it lifts ``lift_m`` away from the axis, travels back to ``nominal - window`` and
  re-contacts whatever face is there. Contact targets lie ``press_m`` inside the
  surface, as in the grasp, so a tracking controller presses on the face.
* The four fingers' cycles are staggered by a quarter, so with ``swing_fraction = 0.25``
  exactly one finger is in swing at any time (finger gaiting: the others hold).
* Damped least-squares IK (``scenes.ik``) turns fingertip targets into joint targets,
  warm-started along the path.

``gait_trajectory`` returns joint targets sampled at ``rate_hz``, ready for PCA;
``gait_cycle`` one period of them as a function of the prism angle (``GaitCycle``).
"""

from __future__ import annotations

import dataclasses
import math

import mujoco
import numpy as np

from primpc_drake.core.allegro_hand import FINGERS, TIP_RADIUS_M
from primpc_drake.core.config_checks import Config, positive, probability
from primpc_drake.primitives.gait_cycle import GaitCycle
from primpc_drake.scenes.grasp import CONTACT_FACES_DEG
from primpc_drake.scenes.hand_scene import HandSceneConfig
from primpc_drake.scenes.ik import site_position_ik


@dataclasses.dataclass(frozen=True)
class GaitConfig(Config):
    """One gait. Angles in deg, speed in deg/s, lengths in m, time in s."""

    speed_deg_s: float = 30.0
    window_deg: float = 15.0
    swing_fraction: float = 0.25
    lift_m: float = 0.015
    press_m: float = 0.005
    duration_s: float = 12.0
    rate_hz: float = 100.0
    phase_order: tuple[str, ...] = ("th", "ff", "mf", "rf")  # who swings first, second, ...

    def check(self) -> None:
        positive(self, "speed_deg_s", "window_deg", "lift_m", "duration_s", "rate_hz", "swing_fraction")
        probability(self, "swing_fraction")
        if sorted(self.phase_order) != sorted(FINGERS):
            raise ValueError(f"GaitConfig.phase_order must be a permutation of {FINGERS}, got {self.phase_order!r}")


def hexagon_radius(polar_deg: np.ndarray, rotation_deg: float, apothem_m: float) -> tuple[np.ndarray, np.ndarray]:
    """Distance (m) from the axis to the prism surface at ``polar_deg``, and that face's normal angle (deg)."""
    rel = np.asarray(polar_deg) - rotation_deg
    face = rotation_deg + 60.0 * np.round(rel / 60.0)
    return apothem_m / np.cos(np.radians(polar_deg - face)), face


def fingertip_targets(config: GaitConfig, scene: HandSceneConfig) -> tuple[np.ndarray, np.ndarray]:
    """Sample times (T,) in s and fingertip centre targets (T, 4, 3) in the world frame."""
    times = np.arange(0.0, config.duration_s, 1.0 / config.rate_hz)
    theta = config.speed_deg_s * times  # prism rotation, deg
    cycle = 2.0 * config.window_deg / (1.0 - config.swing_fraction)  # deg of prism rotation
    centre, quat = scene.object_start_pose()
    rot = np.zeros(9)
    mujoco.mju_quat2Mat(rot, quat)
    rot = rot.reshape(3, 3)
    apothem = scene.object_af_m / 2.0
    targets = np.empty((times.size, len(FINGERS), 3))
    for i, finger in enumerate(FINGERS):
        nominal = CONTACT_FACES_DEG[finger]
        offset = config.phase_order.index(finger) / len(FINGERS)
        # Phase in [0, 1): stance for [0, 1 - swing), swing after. Finger ``offset``
        # starts its swing at prism angle offset * cycle.
        phase = ((theta / cycle) - offset + (1.0 - config.swing_fraction)) % 1.0
        stance = phase < 1.0 - config.swing_fraction
        s = np.where(
            stance,
            phase / (1.0 - config.swing_fraction),
            (phase - (1.0 - config.swing_fraction)) / config.swing_fraction,
        )
        polar = np.where(
            stance,
            nominal - config.window_deg + 2.0 * config.window_deg * s,
            nominal + config.window_deg - 2.0 * config.window_deg * _smoothstep((s - 0.25) / 0.5),
        )
        surface, face = hexagon_radius(polar, theta, apothem)
        face_normal = np.radians(face)
        # Swing: lift off in the first quarter, travel back, set down in the last quarter.
        lift = np.where(stance, 0.0, config.lift_m * np.minimum(_smoothstep(s / 0.25), _smoothstep((1.0 - s) / 0.25)))
        radial = surface[:, None] * np.stack([np.cos(np.radians(polar)), np.sin(np.radians(polar))], 1)
        normal = np.stack([np.cos(face_normal), np.sin(face_normal)], 1)
        local = radial + (TIP_RADIUS_M - config.press_m + lift)[:, None] * normal
        local3 = np.hstack([local, np.zeros((times.size, 1))])
        targets[:, i] = centre + local3 @ rot.T
    return times, targets


def gait_trajectory(
    model: mujoco.MjModel, config: GaitConfig, scene: HandSceneConfig, start_qpos: np.ndarray
) -> tuple[np.ndarray, np.ndarray, float]:
    """Joint targets (T, 16) in rad tracing the gait, their times (T,) and the worst IK error (m)."""
    times, q, miss = trace_gait(model, config, scene, start_qpos)
    return times, q, float(miss.max())


def trace_gait(
    model: mujoco.MjModel, config: GaitConfig, scene: HandSceneConfig, start_qpos: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """As :func:`gait_trajectory`, with each fingertip's IK miss (T, 4) in m (ff, mf, rf, th)."""
    times, targets = fingertip_targets(config, scene)
    data = mujoco.MjData(model)
    data.qpos[:] = start_qpos
    hand_joints = model.actuator_trnid[:, 0]
    q = np.empty((times.size, model.nu))
    miss = np.empty((times.size, len(FINGERS)))
    for k in range(times.size):
        for i, finger in enumerate(FINGERS):
            joints = hand_joints[4 * i : 4 * i + 4]
            q[k, 4 * i : 4 * i + 4] = site_position_ik(
                model, data, f"{finger}_tip", targets[k, i], joints, iterations=30
            )
            miss[k, i] = np.linalg.norm(data.site(f"{finger}_tip").xpos - targets[k, i])
    return times, q, miss


def _smoothstep(x: np.ndarray) -> np.ndarray:
    x = np.clip(x, 0.0, 1.0)
    return x * x * (3.0 - 2.0 * x)


def cycle_period_deg(config: GaitConfig, max_multiple: int = 12) -> float:
    """Prism rotation (deg) after which the gait's joint targets repeat: the least common
    multiple of the finger cycle ``2 window / (1 - swing)`` and the hexagon's 60 deg.
    ValueError if they are not commensurate within ``max_multiple`` hexagon steps."""
    finger_cycle = 2.0 * config.window_deg / (1.0 - config.swing_fraction)
    for multiple in range(1, max_multiple + 1):
        cycles = multiple * 60.0 / finger_cycle
        if abs(cycles - round(cycles)) < 1e-6 and round(cycles) >= 1:
            return multiple * 60.0
    raise ValueError(
        f"gait finger cycle {finger_cycle:.6g} deg and the hexagon's 60 deg have no common multiple "
        f"up to {max_multiple * 60} deg; choose window_deg = k * 30 * (1 - swing_fraction) / n"
    )


def gait_cycle(
    model: mujoco.MjModel, config: GaitConfig, scene: HandSceneConfig, start_qpos: np.ndarray, step_deg: float = 0.5
) -> tuple[GaitCycle, float]:
    """One period of the gait's joint targets against prism angle, every ``step_deg``,
    with the gait's speed as its nominal rate; and the worst IK error (m). The period
    taken is the second one, so the IK's warm start from ``start_qpos`` has settled."""
    sampled, rows = cycle_sampling(config, step_deg)
    _, q, worst = gait_trajectory(model, sampled, scene, start_qpos)
    period_rad = math.radians(cycle_period_deg(config))
    return GaitCycle(q[rows : 2 * rows], period_rad, math.radians(config.speed_deg_s)), worst


def cycle_sampling(config: GaitConfig, step_deg: float = 0.5) -> tuple[GaitConfig, int]:
    """``config`` slowed to ``step_deg`` of prism angle per sample over two periods (the
    trace :func:`gait_cycle` takes its second period from), and the rows per period."""
    period = cycle_period_deg(config)
    rows = round(period / step_deg)
    if abs(rows * step_deg - period) > 1e-9:
        raise ValueError(f"step_deg={step_deg} must divide the gait period {period} deg")
    rate = 100.0
    return dataclasses.replace(config, speed_deg_s=step_deg * rate, rate_hz=rate, duration_s=2.0 * rows / rate), rows
