"""The closed-loop simulation: MuJoCo plant + controller subdiagram + signal loggers.

    plant.joint_positions --> controller.joint_positions
    plant.object_pose     --> controller.object_pose
    controller.joint_command --> plant.joint_command

``joint_command`` is the action space's whole control vector: actuator targets, plus the
mocap pose for an end-effector action space (arm-hand: the palm's ``ee_target``), which
the plant applies to its mocap body (``MujocoPlant(control_spec=space.control_spec)``).

The plant and the twin come from the task's scene builder at their own timesteps
(plant 2 ms, twin 10 ms by default), each with its own mismatch factors and solver
iterations (``scenes.perturb``). Loggers (``VectorLogSink``, periodic) record:

  ``true_state``     plant ``[mujoco_time_s, qpos, qvel]``      every ``logging.period_s``
  ``command``        ``joint_command`` (ncontrol: ctrl, then any  every command period
                     mocap pose ``<body>.x .. <body>.qz``)
  ``source_status``  ``[holding, plan_index, plan_state_time_s]`` every command period
  ``plan_info``      ``PlanMessage.info()``                     every command period
  ``estimate``       ``[valid, qpos, qvel]`` of the twin        every estimator period
  ``mocap``          ``[capture_time_s, pos, quat]``            every mocap period

A row logged at time t holds the value *before* the updates due at t (Drake publishes
first): a signal that changes at t shows its new value from the next row on.
"""

from __future__ import annotations

import dataclasses
import functools

import mujoco
import numpy as np
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import VectorLogSink

from primpc_drake.config.simulation import PlantConfig, SimulationConfig, TwinConfig
from primpc_drake.diagrams.controller import ControllerParts, connect_plant, log_ports
from primpc_drake.diagrams.live_view import LiveView, add_controller
from primpc_drake.planning.action_spaces import ActionSpace
from primpc_drake.planning.ensemble import TwinEnsemble
from primpc_drake.planning.task import Task
from primpc_drake.scenes.cartesian_impedance import CartesianImpedance
from primpc_drake.scenes.perturb import perturb_object, with_solver, with_twin_settings
from primpc_drake.systems.mujoco_plant import CTRL, MujocoPlant, MujocoPlantConfig, command_layout
from primpc_drake.systems.plan_message import PLAN_INFO_FIELDS
from primpc_drake.tasks.registry import get_task
from primpc_drake.tasks.task_entry import TaskEntry


@dataclasses.dataclass
class SimulationDiagram:
    """The built closed loop and handles into it."""

    diagram: Diagram
    plant: MujocoPlant
    controller: ControllerParts
    loggers: dict[str, VectorLogSink]
    plant_model: mujoco.MjModel
    twin_model: mujoco.MjModel
    task: Task
    action_space: ActionSpace
    entry: TaskEntry
    config: SimulationConfig
    live_view: LiveView | None = None  # with ``meshcat``: the live view's handles
    arm: CartesianImpedance | None = None  # the plant's joint-level arm law, if it has one

    def close(self) -> None:
        """Stop planner threads (call when done with the diagram)."""
        self.controller.close()

    def log_columns(self) -> dict[str, list[str]]:
        """Column names of every logged signal."""
        return log_columns(
            self.plant_model, self.twin_model, self.action_space.ncontrol, self.action_space.control_spec
        )


def _names(model: mujoco.MjModel, obj: mujoco.mjtObj, count: int) -> list[str]:
    return [mujoco.mj_id2name(model, obj, i) or f"{int(obj)}_{i}" for i in range(count)]


def qpos_names(model: mujoco.MjModel) -> list[str]:
    """One name per qpos entry: ``joint`` for 1-DoF joints, ``joint.x/y/z/qw/qx/qy/qz``
    for free joints, ``joint.qw..qz`` for balls."""
    names = []
    for j in range(model.njnt):
        joint = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_JOINT, j) or f"joint{j}"
        kind = int(model.jnt_type[j])
        if kind == int(mujoco.mjtJoint.mjJNT_FREE):
            names += [f"{joint}.{s}" for s in ("x", "y", "z", "qw", "qx", "qy", "qz")]
        elif kind == int(mujoco.mjtJoint.mjJNT_BALL):
            names += [f"{joint}.{s}" for s in ("qw", "qx", "qy", "qz")]
        else:
            names.append(joint)
    return names


def qvel_names(model: mujoco.MjModel) -> list[str]:
    names = []
    for j in range(model.njnt):
        joint = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_JOINT, j) or f"joint{j}"
        kind = int(model.jnt_type[j])
        if kind == int(mujoco.mjtJoint.mjJNT_FREE):
            names += [f"{joint}.{s}" for s in ("vx", "vy", "vz", "wx_body", "wy_body", "wz_body")]
        elif kind == int(mujoco.mjtJoint.mjJNT_BALL):
            names += [f"{joint}.{s}" for s in ("wx_body", "wy_body", "wz_body")]
        else:
            names.append(joint)
    return names


def command_names(model: mujoco.MjModel, control_spec: int = CTRL) -> list[str]:
    """One name per command entry: actuator names, then ``<mocap body>.x/y/z`` and
    ``<mocap body>.qw/qx/qy/qz`` for mocap controls (``mj_setState`` order)."""
    names = _names(model, mujoco.mjtObj.mjOBJ_ACTUATOR, model.nu)
    layout = command_layout(model, control_spec)
    bodies = sorted((int(model.body_mocapid[b]), b) for b in range(model.nbody) if model.body_mocapid[b] >= 0)
    body_names = [mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, b) or f"mocap{m}" for m, b in bodies]
    if layout.mocap_pos is not None:
        names += [f"{body}.{axis}" for body in body_names for axis in ("x", "y", "z")]
    if layout.mocap_quat is not None:
        names += [f"{body}.{axis}" for body in body_names for axis in ("qw", "qx", "qy", "qz")]
    return names


def log_columns(
    plant_model: mujoco.MjModel, twin_model: mujoco.MjModel, ncontrol: int, control_spec: int = CTRL
) -> dict[str, list[str]]:
    actuators = command_names(twin_model, control_spec)
    actuators += [f"control{i}" for i in range(len(actuators), ncontrol)]
    return {
        "true_state": ["mujoco_time_s"]
        + [f"qpos:{n}" for n in qpos_names(plant_model)]
        + [f"qvel:{n}" for n in qvel_names(plant_model)],
        "command": actuators,
        "source_status": ["holding", "plan_index", "plan_state_time_s"],
        "plan_info": list(PLAN_INFO_FIELDS),
        "estimate": ["valid"]
        + [f"qpos:{n}" for n in qpos_names(twin_model)]
        + [f"qvel:{n}" for n in qvel_names(twin_model)],
        "mocap": ["capture_time_s", "x", "y", "z", "qw", "qx", "qy", "qz"],
    }


def scene_model(entry: TaskEntry, config: SimulationConfig, part: PlantConfig | TwinConfig) -> mujoco.MjModel:
    model = entry.build_scene(config.scene, part.timestep_s)
    friction = entry.twin_friction(part.friction_scale) if isinstance(part, TwinConfig) else part.friction_scale
    if friction != 1.0 or part.mass_scale != 1.0:
        model = perturb_object(model, friction_scale=friction, mass_scale=part.mass_scale)
    if isinstance(part, TwinConfig):  # the plant keeps the scene's (reference) settings
        return with_twin_settings(
            model,
            collisions=part.collisions,
            cone=part.cone,
            impratio=part.impratio,
            solver_iterations=part.solver_iterations,
            ls_iterations=part.ls_iterations,
            ccd_iterations=part.ccd_iterations,
            solver_tolerance=part.solver_tolerance,
            integrator=part.integrator,
        )
    if part.solver_iterations:
        model = with_solver(model, iterations=part.solver_iterations)
    return model


def with_stated_twin(config: SimulationConfig) -> SimulationConfig:
    """``config`` with the twin's friction factor stated (the task's own belief where it
    is null), as a run folder records it: the run repeats after a task's default changes."""
    if config.twin.friction_scale is not None:
        return config
    friction = get_task(config.task).twin_friction_scale
    return dataclasses.replace(config, twin=dataclasses.replace(config.twin, friction_scale=friction))


def twin_ensemble(entry: TaskEntry, config: SimulationConfig) -> TwinEnsemble | None:
    """The further twins of ``config.twin.ensemble`` (None when it is off): the scene at a
    drawn prism size, the twin's settings, the object's friction and mass drawn factors
    times the twin's own -- the same twins for the same ``ensemble.seed``."""
    spec = config.twin.ensemble
    if spec.num_twins <= 1:
        return None
    rng = np.random.default_rng(spec.seed)
    models = []
    for _ in range(spec.num_twins - 1):
        friction = float(rng.uniform(*spec.friction_scale_range))
        mass = float(rng.uniform(*spec.mass_scale_range))
        spread = float(rng.uniform(-spec.object_af_spread_m, spec.object_af_spread_m))
        scene = dataclasses.replace(config.scene, object_af_m=config.scene.object_af_m + spread)
        twin = dataclasses.replace(
            config.twin,
            friction_scale=entry.twin_friction(config.twin.friction_scale) * friction,
            mass_scale=config.twin.mass_scale * mass,
        )
        models.append(scene_model(entry, dataclasses.replace(config, scene=scene), twin))
    return TwinEnsemble(tuple(models), spec.risk, spec.cvar_fraction)


def plant_scene_model(entry: TaskEntry, config: SimulationConfig) -> tuple[mujoco.MjModel, CartesianImpedance | None]:
    """The plant's model, and its arm's impedance law when the task has a joint-level arm
    (``TaskEntry.build_arm_plant``) and ``PlantConfig.arm`` is "impedance": that model
    steps at the law's period (1 ms, the Franka's rate) instead of ``timestep_s``."""
    part = config.plant
    if entry.build_arm_plant is None or part.arm != "impedance":
        return scene_model(entry, config, part), None
    from primpc_drake.scenes.arm_hand_task_scene import panda_impedance

    if part.timestep_s not in (PlantConfig.timestep_s, part.arm_impedance.period_s):  # never silently ignored
        raise ValueError(
            f"plant.timestep_s={part.timestep_s!r}: this plant steps at plant.arm_impedance.period_s "
            f"({part.arm_impedance.period_s} s, the Franka's control rate); set that one, or plant.arm: mocap_weld"
        )
    arm_entry = dataclasses.replace(entry, build_scene=entry.build_arm_plant)
    model = scene_model(arm_entry, config, dataclasses.replace(part, timestep_s=part.arm_impedance.period_s))
    return model, panda_impedance(model, part.arm_impedance)


def build_simulation_diagram(
    config: SimulationConfig, *, planner_factory=None, log: bool = True, meshcat=None
) -> SimulationDiagram:
    """Build the closed loop of ``config`` (task from ``tasks.registry``).

    Args:
      config: the whole simulation.
      planner_factory: ``(twin_model, task, action_space, PlannerConfig) -> planner``
        instead of ``SamplingPlanner`` (tests, instrumented planners).
      log: add the signal loggers (off for overhead benchmarks).
      meshcat: a ``pydrake.geometry.Meshcat`` to show the plant live in, with sliders
        that retune the planner (``diagrams.live_view``).
    """
    entry = get_task(config.task)
    plant_model, arm = plant_scene_model(entry, config)
    twin_model = scene_model(entry, config, config.twin)
    task, space = entry.make(twin_model, config.task_options)
    controller_config = config.controller
    ensemble = twin_ensemble(entry, config)
    if ensemble is not None and planner_factory is None:
        from primpc_drake.planning.planner import SamplingPlanner

        planner_factory = functools.partial(SamplingPlanner, ensemble=ensemble)

    builder = DiagramBuilder()
    plant_config = MujocoPlantConfig(
        command_period_s=controller_config.source.period_s,
        object_joint=controller_config.estimator.object_joint,
        sensors=config.plant.sensors,
        seed=config.seed,
    )
    plant = builder.AddNamedSystem(
        "mujoco_plant",
        MujocoPlant(plant_model, plant_config, entry.keyframe, control_spec=space.control_spec, arm=arm),
    )
    # A task's own first command (arm-hand: keyframe ctrl + mocap pose); None: the keyframe's.
    command0 = None if entry.initial_command is None else entry.initial_command(twin_model, entry.keyframe)
    parts, controller, live = add_controller(
        builder,
        config,
        entry,
        twin_model,
        task,
        space,
        planner_factory=planner_factory,
        meshcat=meshcat,
        command0=command0,
    )
    connect_plant(builder, plant, controller)
    if live is not None:
        live.add_to(builder, plant_model, plant.GetOutputPort("true_state"), controller_config.mpc)

    loggers: dict[str, VectorLogSink] = {}
    if log:
        period = controller_config.source.period_s
        sensors = config.plant.sensors
        loggers = log_ports(
            builder,
            [
                ("true_state", plant.GetOutputPort("true_state"), config.logging.period_s),
                ("command", controller.GetOutputPort("joint_command"), period),
                ("source_status", controller.GetOutputPort("source_status"), period),
                ("plan_info", controller.GetOutputPort("plan_info"), period),
                ("estimate", controller.GetOutputPort("estimate"), controller_config.estimator.period_s),
                ("mocap", plant.GetOutputPort("object_pose"), sensors.mocap_period_s),
            ],
        )
    diagram = builder.Build()
    diagram.set_name("primpc_simulation")
    return SimulationDiagram(
        diagram, plant, parts, loggers, plant_model, twin_model, task, space, entry, config, live, arm
    )
