"""The controller subdiagram: StateEstimator -> SamplingMpc -> SplineTrajectorySource.

It never knows which plant it drives. Exported ports (names are the interface the
simulation and hardware builders connect to):

  inputs   ``joint_positions`` (1 + nu)   ``[capture_time_s, q...]`` encoder samples
           ``object_pose`` (1 + 7)        ``[capture_time_s, pos, quat wxyz]`` mocap
  outputs  ``joint_command`` (ncontrol)   commands at 333 Hz, clamped, finite: the action
                                          space's control vector (``control_spec``):
                                          ``[ctrl (nu)]``, or for end-effector action
                                          spaces (``ArmHandSpace``) ``[ctrl (nu),
                                          mocap_pos (3), mocap_quat (4)]`` with unit
                                          quaternions and the position in the space's
                                          workspace box
           ``source_status`` (3)          ``[holding, plan_index, plan_state_time_s]``
           ``plan`` (abstract)            the ``PlanMessage`` in effect
           ``plan_info`` (5)              its ``PlanMessage.info()``
           ``state`` (nstate)             the twin's full-physics state estimate
           ``state_valid`` (1)
           ``estimate`` (1 + nq + nv)     ``[valid, qpos, qvel]`` for logs

End-effector (mocap) controls: the plant applies the trailing entries to its mocap body
(``MujocoPlant(control_spec=...)``); the planner's rollouts set the twin's mocap body
from the same entries at every step. The estimator's full-physics state has no mocap
slot (mocap poses are inputs, ``mjSTATE_USER``, not ``mjSTATE_FULLPHYSICS``): rollout
step 0 applies the plan's pose before stepping, and the palm itself starts where the
measured arm joint angles put it (see ``StateEstimator``).
"""

from __future__ import annotations

import dataclasses

import mujoco
import numpy as np
from pydrake.systems.framework import Diagram, DiagramBuilder, OutputPort
from pydrake.systems.primitives import LogVectorOutput, VectorLogSink

from primpc_drake.config.simulation import ControllerConfig
from primpc_drake.core.mujoco_model import actuator_limits
from primpc_drake.planning.action_spaces import ActionSpace
from primpc_drake.planning.task import Task
from primpc_drake.systems.mujoco_plant import CTRL, command_layout
from primpc_drake.systems.sampling_mpc import SamplingMpc
from primpc_drake.systems.spline_trajectory_source import SplineTrajectorySource
from primpc_drake.systems.state_estimator import StateEstimator


@dataclasses.dataclass
class ControllerParts:
    """The built subdiagram and handles to its systems (for contexts and shutdown)."""

    diagram: Diagram
    estimator: StateEstimator
    mpc: SamplingMpc
    source: SplineTrajectorySource

    def close(self) -> None:
        self.mpc.close()


def initial_command(model: mujoco.MjModel, keyframe: str, control_spec: int = CTRL) -> np.ndarray:
    """The keyframe's ctrl (the hold targets), clamped to the actuator ranges; with mocap
    bits in ``control_spec`` followed by the keyframe's mocap pose (``mpos``, ``mquat``
    normalised; without a keyframe: the mocap bodies' default poses), in the
    ``mj_setState`` layout of ``control_spec``."""
    ctrl = model.key(keyframe).ctrl.copy() if keyframe else np.zeros(model.nu)
    ctrl = np.clip(ctrl, *actuator_limits(model))  # (-inf, inf) where not limited: unchanged
    layout = command_layout(model, control_spec)
    if not layout.has_mocap:
        return ctrl
    if keyframe:
        key = model.key(keyframe)
        pos, quat = key.mpos.copy(), key.mquat.reshape(-1, 4).copy()
    else:
        bodies = [b for b in range(model.nbody) if model.body_mocapid[b] >= 0]
        bodies.sort(key=lambda b: model.body_mocapid[b])
        pos = model.body_pos[bodies].ravel()
        quat = model.body_quat[bodies].copy()
    quat /= np.linalg.norm(quat, axis=1, keepdims=True)
    parts = [ctrl]
    if layout.mocap_pos is not None:
        parts.append(pos.ravel())
    if layout.mocap_quat is not None:
        parts.append(quat.ravel())
    return np.concatenate(parts)


def build_controller_diagram(
    config: ControllerConfig,
    twin_model: mujoco.MjModel,
    task: Task,
    action_space: ActionSpace,
    *,
    keyframe: str,
    seed: int = 0,
    planner_factory=None,
    name: str = "controller",
    command0: np.ndarray | None = None,
) -> ControllerParts:
    """Build the controller for ``twin_model`` (the planner's MuJoCo model).

    Args:
      config: estimator, MPC timing, planner sizes, source period.
      twin_model: the twin; its keyframe ``keyframe`` gives the initial command (unless
        ``command0``) and the estimator's defaults for unmeasured state.
      task, action_space: what the planner optimises and how latents decode. The
        action space's ``control_spec`` may add mocap controls to the actuators'
        (``mujoco_plant.command_layout``); the diagram then carries all of them.
      seed: the planner's seed.
      planner_factory: ``(twin_model, task, action_space, PlannerConfig) -> planner`` to
        use instead of ``SamplingPlanner`` (tests, instrumented planners).
      command0: (ncontrol,) the command the first plan holds (a task's
        ``TaskEntry.initial_command``); None: :func:`initial_command` of ``keyframe``.
    """
    layout = command_layout(twin_model, action_space.control_spec)
    if layout.size != action_space.ncontrol:
        raise ValueError(
            f"the action space decodes {action_space.ncontrol} controls but the twin takes {layout.size} for "
            f"control_spec {action_space.control_spec} (nu={twin_model.nu}, nmocap={twin_model.nmocap})"
        )
    if command0 is None:
        command0 = initial_command(twin_model, keyframe, action_space.control_spec)
    command0 = np.asarray(command0, dtype=float)
    if command0.shape != (action_space.ncontrol,):
        raise ValueError(
            f"the initial command has shape {command0.shape}, the action space decodes "
            f"({action_space.ncontrol},) controls"
        )
    planner = None
    if config.mpc.timing != "off":
        if planner_factory is None:
            from primpc_drake.planning.planner import SamplingPlanner as planner_factory
        planner = planner_factory(twin_model, task, action_space, config.planner.planner_config(seed))

    builder = DiagramBuilder()
    estimator = builder.AddNamedSystem("state_estimator", StateEstimator(twin_model, config.estimator, keyframe))
    mpc = builder.AddNamedSystem(
        "sampling_mpc", SamplingMpc(planner, action_space, command0, estimator.nstate, config.mpc)
    )
    source = builder.AddNamedSystem(
        "spline_trajectory_source",
        SplineTrajectorySource(
            action_space.ctrl_low,
            action_space.ctrl_high,
            command0,
            config.source,
            quaternion_starts=layout.quaternion_starts(),
            position_starts=layout.position_starts(),
            plan_model=mpc.plan_model,
        ),
    )
    builder.Connect(estimator.GetOutputPort("state"), mpc.GetInputPort("state"))
    builder.Connect(estimator.GetOutputPort("state_valid"), mpc.GetInputPort("state_valid"))
    builder.Connect(mpc.GetOutputPort("plan"), source.GetInputPort("plan"))

    builder.ExportInput(estimator.GetInputPort("joint_positions"), "joint_positions")
    builder.ExportInput(estimator.GetInputPort("object_pose"), "object_pose")
    builder.ExportOutput(source.GetOutputPort("joint_command"), "joint_command")
    builder.ExportOutput(source.GetOutputPort("status"), "source_status")
    builder.ExportOutput(mpc.GetOutputPort("plan"), "plan")
    builder.ExportOutput(mpc.GetOutputPort("plan_info"), "plan_info")
    builder.ExportOutput(estimator.GetOutputPort("state"), "state")
    builder.ExportOutput(estimator.GetOutputPort("state_valid"), "state_valid")
    builder.ExportOutput(estimator.GetOutputPort("estimate"), "estimate")
    diagram = builder.Build()
    diagram.set_name(name)
    return ControllerParts(diagram, estimator, mpc, source)


def connect_plant(builder, plant, controller) -> None:
    """Close the loop between ``controller`` (the subdiagram above) and a plant-side system
    with MujocoPlant's ports -- the simulated plant or the hardware interface alike."""
    builder.Connect(plant.GetOutputPort("joint_positions"), controller.GetInputPort("joint_positions"))
    builder.Connect(plant.GetOutputPort("object_pose"), controller.GetInputPort("object_pose"))
    builder.Connect(controller.GetOutputPort("joint_command"), plant.GetInputPort("joint_command"))


def log_ports(builder: DiagramBuilder, ports: list[tuple[str, OutputPort, float]]) -> dict[str, VectorLogSink]:
    """A ``log_<name>`` sink on each ``(name, port, period_s)``: the signals a run folder keeps."""
    loggers = {}
    for name, port, period_s in ports:
        sink = LogVectorOutput(port, builder, period_s)
        sink.set_name(f"log_{name}")
        loggers[name] = sink
    return loggers
