"""Live view of a running loop in Meshcat, with sliders that retune the planner.

What the browser shows: the scene posed from the ``state`` input (the plant in
simulation, the estimate on hardware), the object path of the planner's best rollout
of its latest update (a line) and the object where that rollout ends (a translucent
ghost), the simulated time and the real-time factor (two read-out sliders, and
Meshcat's own real-time-rate chart), one slider per knob of ``TaskTuning`` (N, the
task's cost weights and std floors) and a Stop button.

Ports
  input ``state`` (1 + nq + nv): ``[any, qpos, qvel]`` of ``model`` -- the plant's
        ``true_state``, or the controller's ``estimate`` (``[valid, qpos, qvel]``).

Events (publish events only: the view changes nothing in the Context)
  * every ``draw_period_s``: draw as above; once Stop was clicked, end the simulation
    (``EventStatus.ReachedTermination``: ``Simulator.AdvanceTo`` returns early);
  * every ``knob_period_s`` from ``knob_offset_s`` (the MPC's own update or poll
    times): read the sliders; a change is checked (``TaskTuning.prepare``) and handed
    to the planner (``TunablePlanner.request``), which applies it at its next update.
    Drake dispatches the publish events due at t before the update events due at t,
    so the planner update at t runs with the sliders as they were at t. A value the
    task refuses (e.g. a refine floor above its explore floor) moves its slider back,
    with a one-line message on stderr.

What the sliders set lives in the planner, not in the Context (as the planner's warm
start does, ``SamplingMpc``): a browser cannot be rewound with a Context. Meshcat must be
called from the thread that made it, so every call happens in these events, on the
simulation thread; the planner's worker thread only meets the view through the
``TunablePlanner``'s lock.
"""

from __future__ import annotations

import dataclasses
import sys
import time

import mujoco
import numpy as np
from pydrake.systems.framework import EventStatus, LeafSystem

from primpc_drake.core import config_checks as checks
from primpc_drake.systems.meshcat_geometry import draw_bodies, pose_bodies, rigid_transform

ROOT = "/primpc_live"
STOP_BUTTON = "Stop"
SIM_TIME_SLIDER = "sim time [s]"
RTF_SLIDER = "real-time factor"


@dataclasses.dataclass(frozen=True)
class LiveViewConfig:
    """Drawing period (s of simulated time), the ghost's opacity, the read-outs' range, and
    where the camera starts: ``camera_offset_m`` from the object (world frame, m)."""

    draw_period_s: float = 1.0 / 30.0
    ghost_alpha: float = 0.3
    camera_offset_m: tuple[float, float, float] = (0.22, -0.30, 0.12)
    max_time_s: float = 3600.0
    max_real_time_factor: float = 10.0

    def __post_init__(self) -> None:
        checks.positive(self, "draw_period_s", "max_time_s", "max_real_time_factor")
        if not 0.0 < self.ghost_alpha <= 1.0:
            raise ValueError(f"LiveViewConfig.ghost_alpha must be in (0, 1], got {self.ghost_alpha!r}")


class LiveMeshcatView(LeafSystem):
    """The live view (module docstring).

    Args:
      meshcat: a ``pydrake.geometry.Meshcat`` made on this (the simulation's) thread;
        the view replaces its controls (sliders, buttons) and its ``/primpc_live`` tree.
      model: the model whose ``[any, qpos, qvel]`` arrives at ``state``.
      object_joint: the object's free joint (the ghost is its body; None: no ghost).
      planner: a ``planning.live_tuning.TunablePlanner`` (None: nothing to draw or tune).
      tuning: the ``tasks.tunable.TaskTuning`` of the run (None: no sliders).
      knob_period_s, knob_offset_s: when the sliders are read (the MPC's event times).
      config: drawing settings.
    """

    def __init__(
        self,
        meshcat,
        model: mujoco.MjModel,
        *,
        object_joint: str | None = None,
        planner=None,
        tuning=None,
        knob_period_s: float = 0.038,
        knob_offset_s: float = 0.0,
        config: LiveViewConfig = LiveViewConfig(),
    ) -> None:
        super().__init__()
        self._meshcat = meshcat
        self._model = model
        self._data = mujoco.MjData(model)
        self._ghost_data = mujoco.MjData(model)
        self._planner = planner
        self._tuning = tuning if planner is not None else None
        self._config = config
        self._object_qpos = None
        self._object_body = None
        if object_joint is not None:
            joint = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, object_joint)
            if joint < 0 or int(model.jnt_type[joint]) != int(mujoco.mjtJoint.mjJNT_FREE):
                raise ValueError(f"LiveMeshcatView: {object_joint!r} is not a free joint of the model")
            self._object_qpos = int(model.jnt_qposadr[joint])
            self._object_body = int(model.jnt_bodyid[joint])
        self.stop_requested = False
        self.last_error: str | None = None
        self._shown: dict[str, float] = {}
        self._applied: dict[str, float] = {}
        self._drawn_prediction = None
        self._wall0 = time.perf_counter()

        self._state = self.DeclareVectorInputPort("state", 1 + model.nq + model.nv)
        self.DeclareInitializationPublishEvent(self._initialize)
        self.DeclarePeriodicPublishEvent(config.draw_period_s, 0.0, self._draw)
        if self._tuning is not None:
            if not knob_period_s > 0 or knob_offset_s < 0:
                raise ValueError(
                    f"LiveMeshcatView: knob_period_s must be > 0 and knob_offset_s >= 0, got "
                    f"{knob_period_s!r}, {knob_offset_s!r}"
                )
            self.DeclarePeriodicPublishEvent(knob_period_s, knob_offset_s, self._poll_knobs)

        meshcat.Delete(ROOT)
        self._bodies = draw_bodies(meshcat, f"{ROOT}/scene", model)
        if self._object_body is not None:
            draw_bodies(meshcat, f"{ROOT}/ghost", model, {self._object_body}, alpha=config.ghost_alpha)
            meshcat.SetProperty(f"{ROOT}/ghost", "visible", False)
        # The view owns the Meshcat's controls: those of an earlier run on it would do nothing.
        meshcat.DeleteAddedControls()
        meshcat.AddSlider(SIM_TIME_SLIDER, 0.0, config.max_time_s, 0.001, 0.0)
        meshcat.AddSlider(RTF_SLIDER, 0.0, config.max_real_time_factor, 0.01, 0.0)
        if self._tuning is not None:
            for knob in self._tuning.knobs:
                self._shown[knob.name] = knob.snap(
                    meshcat.AddSlider(knob.name, knob.low, knob.high, knob.step, knob.value)
                )
            self._applied = dict(self._tuning.initial_values)
        meshcat.AddButton(STOP_BUTTON)

    @property
    def knob_values(self) -> dict[str, float]:
        """The knob values last handed to the planner (the start values before any)."""
        return dict(self._applied)

    # -- events -----------------------------------------------------------------------------
    def _initialize(self, context) -> EventStatus:
        self._wall0 = time.perf_counter()
        self.stop_requested = False
        self._drawn_prediction = None
        self._meshcat.DeleteButton(STOP_BUTTON)  # a click from an earlier run must not count
        self._meshcat.AddButton(STOP_BUTTON)
        self._meshcat.SetSimulationTime(context.get_time())
        status = self._draw(context)
        if self._object_body is not None:  # start looking at the object; the user may move away
            target = np.array(self._data.xpos[self._object_body])
            self._meshcat.SetCameraPose(target + np.asarray(self._config.camera_offset_m), target)
        return status

    def _draw(self, context) -> EventStatus:
        x = self._state.Eval(context)
        nq = self._model.nq
        self._data.qpos[:] = x[1 : 1 + nq]
        mujoco.mj_kinematics(self._model, self._data)
        pose_bodies(self._meshcat, f"{ROOT}/scene", self._data, self._bodies)
        self._draw_prediction()
        now = context.get_time()
        wall = time.perf_counter() - self._wall0
        self._meshcat.SetSimulationTime(now)
        self._meshcat.SetSliderValue(SIM_TIME_SLIDER, min(now, self._config.max_time_s))
        if wall > 0:
            self._meshcat.SetSliderValue(RTF_SLIDER, min(now / wall, self._config.max_real_time_factor))
        if self._meshcat.GetButtonClicks(STOP_BUTTON) > 0:
            self.stop_requested = True
            return EventStatus.ReachedTermination(self, "the Stop button was clicked in Meshcat")
        return EventStatus.Succeeded()

    def _draw_prediction(self) -> None:
        prediction = None if self._planner is None else self._planner.prediction()
        if prediction is None or prediction is self._drawn_prediction:
            return
        self._drawn_prediction = prediction
        from pydrake.geometry import Rgba

        path = np.asfortranarray(prediction.object_position_m.T)
        self._meshcat.SetLine(f"{ROOT}/prediction", path, 3.0, Rgba(0.95, 0.35, 0.1, 1.0))
        if self._object_qpos is not None:
            a = self._object_qpos
            self._ghost_data.qpos[:] = self._data.qpos
            self._ghost_data.qpos[a : a + 3] = prediction.object_position_m[-1]
            self._ghost_data.qpos[a + 3 : a + 7] = prediction.final_quat_wxyz
            mujoco.mj_kinematics(self._model, self._ghost_data)
            body = self._object_body
            self._meshcat.SetTransform(
                f"{ROOT}/ghost/body{body}", rigid_transform(self._ghost_data.xpos[body], self._ghost_data.xquat[body])
            )
            self._meshcat.SetProperty(f"{ROOT}/ghost", "visible", True)

    def _poll_knobs(self, context) -> EventStatus:
        current = {k.name: k.snap(self._meshcat.GetSliderValue(k.name)) for k in self._tuning.knobs}
        changed = {
            k.name: current[k.name]
            for k in self._tuning.knobs
            if abs(current[k.name] - self._shown[k.name]) > 0.5 * k.step
        }
        if not changed:
            return EventStatus.DidNothing()
        values = {**self._applied, **changed}  # unchanged knobs keep their exact values
        try:
            retune = self._tuning.prepare(values)
        except ValueError as exc:
            for name in changed:
                self._meshcat.SetSliderValue(name, self._shown[name])
            self.last_error = str(exc)
            print(f"primpc live view: {exc}; moved {sorted(changed)} back", file=sys.stderr)
            return EventStatus.DidNothing()
        self._shown.update(changed)
        self._applied = dict(retune.values)
        self.last_error = None
        self._planner.request(retune)
        return EventStatus.Succeeded()
