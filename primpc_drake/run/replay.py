"""A self-contained HTML replay of a run: MuJoCo geoms drawn in Meshcat, recorded, saved.

The scene is drawn from the compiled ``MjModel`` (``systems.meshcat_geometry``, shared
with the live view); each body is one Meshcat path whose pose is animated from the
logged ``qpos`` (``mj_kinematics``); the recording is exported with
``Meshcat.StaticHtml`` -- one file, no server needed to view.
"""

from __future__ import annotations

import pathlib

import mujoco
import numpy as np

from primpc_drake.systems.meshcat_geometry import draw_bodies, pose_bodies


def write_replay_html(
    model: mujoco.MjModel,
    times_s: np.ndarray,
    qpos: np.ndarray,
    path: str | pathlib.Path,
    fps: float = 30.0,
    meshcat=None,
) -> pathlib.Path:
    """Animate ``qpos`` (T, nq) at ``times_s`` (T,) on ``model`` and save the HTML.

    Frames are taken at ``fps`` from the log (the nearest logged sample at or before
    each frame time). Returns the path written.
    """
    from pydrake.geometry import Meshcat

    from primpc_drake.config.simulation import MAX_REPLAY_FPS

    if isinstance(fps, bool) or not isinstance(fps, int | float) or not 1.0 <= fps <= MAX_REPLAY_FPS:
        raise ValueError(f"replay fps must be in [1, {MAX_REPLAY_FPS:g}] frames/s, got {fps!r}")
    times_s = np.asarray(times_s, dtype=float)
    qpos = np.asarray(qpos, dtype=float)
    if times_s.ndim != 1 or qpos.shape != (times_s.size, model.nq):
        raise ValueError(f"times_s (T,) and qpos (T, {model.nq}) expected, got {times_s.shape}, {qpos.shape}")
    path = pathlib.Path(path)
    meshcat = Meshcat() if meshcat is None else meshcat
    meshcat.Delete()
    root = "/primpc"
    bodies = draw_bodies(meshcat, root, model)

    data = mujoco.MjData(model)
    if times_s.size == 0:
        frame_times = np.zeros(0)
    else:
        frame_times = np.arange(times_s[0], times_s[-1] + 1e-9, 1.0 / fps)
    rows = np.clip(np.searchsorted(times_s, frame_times + 1e-9, side="right") - 1, 0, max(times_s.size - 1, 0))
    if rows.size:  # the scene as loaded, before the animation plays: the first frame
        data.qpos[:] = qpos[rows[0]]
        mujoco.mj_kinematics(model, data)
        pose_bodies(meshcat, root, data, bodies)
    meshcat.StartRecording(frames_per_second=fps, set_visualizations_while_recording=False)
    for t, row in zip(frame_times, rows):
        data.qpos[:] = qpos[row]
        mujoco.mj_kinematics(model, data)
        pose_bodies(meshcat, root, data, bodies, time_in_recording=float(t - frame_times[0]))
    meshcat.StopRecording()
    meshcat.PublishRecording()
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(meshcat.StaticHtml())
    return path
