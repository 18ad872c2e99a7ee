"""Wires the live Meshcat view (``systems.live_view``) into a closed-loop diagram.

The simulation and hardware builders use it the same way: :func:`prepare_live_view`
before the controller is built (it makes the task's knobs and a planner factory that
wraps the planner in a ``TunablePlanner``), :meth:`LiveView.add_to` after it (the view
system, fed by a state port, reading its sliders at the MPC's own event times).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping

import mujoco

from primpc_drake.diagrams.controller import ControllerParts, build_controller_diagram
from primpc_drake.planning.live_tuning import TunablePlanner
from primpc_drake.systems.live_view import LiveMeshcatView, LiveViewConfig
from primpc_drake.tasks.tunable import TaskTuning


@dataclasses.dataclass
class LiveView:
    """The live view of one diagram: its Meshcat, knobs, planner wrapper and system."""

    meshcat: object
    tuning: TaskTuning | None
    object_joint: str
    config: LiveViewConfig
    base_factory: object = None
    planner: TunablePlanner | None = None
    system: LiveMeshcatView | None = None

    def planner_factory(self, twin_model: mujoco.MjModel, task, action_space, planner_config):
        """``build_controller_diagram``'s factory: the usual planner, made tunable."""
        factory = self.base_factory
        if factory is None:
            from primpc_drake.planning.planner import SamplingPlanner as factory
        planner = factory(twin_model, task, action_space, planner_config)
        joint = mujoco.mj_name2id(twin_model, mujoco.mjtObj.mjOBJ_JOINT, self.object_joint)
        address = int(twin_model.jnt_qposadr[joint]) if joint >= 0 else None
        values = self.tuning.initial_values if self.tuning is not None else {}
        self.planner = TunablePlanner(planner, task, values, twin_model, address)
        return self.planner

    def add_to(self, builder, model: mujoco.MjModel, state_port, mpc_config) -> LiveMeshcatView:
        """Add the view system showing ``model`` from ``state_port`` (``[any, qpos, qvel]``)."""
        if mpc_config.timing == "realtime":
            period, offset = mpc_config.poll_period_s, mpc_config.offset_s
        else:
            period, offset = mpc_config.update_period_s, mpc_config.offset_s
        joint = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, self.object_joint)
        self.system = builder.AddNamedSystem(
            "live_meshcat_view",
            LiveMeshcatView(
                self.meshcat,
                model,
                object_joint=self.object_joint if joint >= 0 else None,
                planner=self.planner,
                tuning=self.tuning if self.planner is not None else None,
                knob_period_s=period,
                knob_offset_s=offset,
                config=self.config,
            ),
        )
        builder.Connect(state_port, self.system.get_input_port())
        return self.system

    def final_values(self) -> dict[str, float]:
        """The knob values in effect at the end (as last handed to the planner)."""
        return self.system.knob_values if self.system is not None else {}

    def changes(self) -> list[dict]:
        """Each planner update whose knob values differ from the one before: its time and values."""
        if self.planner is None:
            return []
        changes, last = [], self.tuning.initial_values if self.tuning is not None else {}
        for record in self.planner.history:
            if dict(record.values) != dict(last):
                changes.append(
                    {"time_s": record.time_s, **{k: v for k, v in record.values.items() if last.get(k) != v}}
                )
                last = record.values
        return changes


def prepare_live_view(
    meshcat,
    entry,
    twin_model: mujoco.MjModel,
    options: Mapping[str, object],
    task,
    action_space,
    controller_config,
    planner_factory=None,
    config: LiveViewConfig = LiveViewConfig(),
) -> LiveView:
    """The live view of a loop about to be built: knobs of ``entry``'s task (None when
    the MPC does not plan), the object joint from the estimator config."""
    planning = controller_config.mpc.timing != "off"
    tuning = (
        TaskTuning(entry, twin_model, options, controller_config.planner.num_samples, task, action_space)
        if planning
        else None
    )
    return LiveView(meshcat, tuning, controller_config.estimator.object_joint, config, planner_factory)


def add_controller(
    builder,
    run_config,
    entry,
    twin_model: mujoco.MjModel,
    task,
    action_space,
    *,
    planner_factory=None,
    meshcat=None,
    command0=None,
) -> tuple[ControllerParts, object, LiveView | None]:
    """Add the controller subdiagram of a run (``run_config``: its controller, task
    options, seed and duration) to ``builder``, with the live view's tuning around its
    planner when ``meshcat`` is given. Returns (parts, the added system, the live view or
    None); the caller connects the plant and, with a view, calls ``live.add_to``."""
    live = None
    if meshcat is not None:
        live = prepare_live_view(
            meshcat,
            entry,
            twin_model,
            run_config.task_options,
            task,
            action_space,
            run_config.controller,
            planner_factory,
            LiveViewConfig(max_time_s=run_config.duration_s),
        )
        planner_factory = live.planner_factory
    parts = build_controller_diagram(
        run_config.controller,
        twin_model,
        task,
        action_space,
        keyframe=entry.keyframe,
        seed=run_config.seed,
        planner_factory=planner_factory,
        command0=command0,
    )
    return parts, builder.AddSystem(parts.diagram), live
