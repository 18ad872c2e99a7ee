"""Diagram builders: ports connect; configs load from YAML and fail naming the field; graphviz."""

from __future__ import annotations

import argparse
import dataclasses

import numpy as np
import pytest

from primpc_drake.config.simulation import (
    ControllerConfig,
    PlannerSettings,
    SimulationConfig,
    config_from_yaml,
    config_to_yaml,
    load_simulation_config,
)
from primpc_drake.diagrams.graphviz import write_diagram_graphviz
from primpc_drake.diagrams.simulation import build_simulation_diagram, scene_model, with_stated_twin
from primpc_drake.planning.optimizers import CemConfig
from primpc_drake.tasks.registry import get_task

SMALL = SimulationConfig(
    controller=ControllerConfig(planner=PlannerSettings(num_samples=16, optimizer=CemConfig(num_elites=3), nthread=1))
)


@pytest.fixture(scope="module")
def sim():
    built = build_simulation_diagram(SMALL)
    yield built
    built.close()


def test_the_simulation_diagram_builds_and_every_port_is_connected(sim):
    diagram = sim.diagram
    assert diagram.num_input_ports() == 0  # closed loop: nothing left dangling
    names = {system.get_name() for system in diagram.GetSystems()}
    assert {"mujoco_plant", "controller"} <= names
    controller = sim.controller.diagram
    inputs = {
        controller.get_input_port(i).get_name(): controller.get_input_port(i).size()
        for i in range(controller.num_input_ports())
    }
    assert inputs == {"joint_positions": 17, "object_pose": 8}
    outputs = {controller.get_output_port(i).get_name() for i in range(controller.num_output_ports())}
    assert outputs == {"joint_command", "source_status", "plan", "plan_info", "state", "state_valid", "estimate"}
    assert controller.GetOutputPort("joint_command").size() == 16
    assert controller.GetOutputPort("state").size() == sim.controller.estimator.nstate
    context = diagram.CreateDefaultContext()
    plant_context = sim.plant.GetMyContextFromRoot(context)
    state = sim.plant.GetOutputPort("true_state").Eval(plant_context)
    np.testing.assert_array_equal(state[1 : 1 + sim.plant_model.nq], sim.plant_model.key("grasp").qpos)
    assert sim.plant_model.opt.timestep == 0.002 and sim.twin_model.opt.timestep == 0.01
    assert set(sim.loggers) == {"true_state", "command", "source_status", "plan_info", "estimate", "mocap"}
    assert sim.log_columns()["command"][0].startswith("hand/")


def test_model_mismatch_perturbs_the_plant_only_and_the_twin_believes_its_tasks_friction():
    plant = dataclasses.replace(SMALL.plant, friction_scale=0.5, mass_scale=1.5)
    config = dataclasses.replace(SMALL, task="rotation", plant=plant)
    entry = get_task(config.task)
    scene = entry.build_scene(config.scene, config.plant.timestep_s)
    geom, body = scene.geom("object").id, scene.body("object").id
    assert entry.twin_friction_scale == 0.5 and get_task("hold").twin_friction_scale == 1.0
    built = build_simulation_diagram(config)
    try:
        plant, twin = built.plant_model, built.twin_model
        assert plant.geom_friction[geom, 0] == pytest.approx(0.5 * scene.geom_friction[geom, 0])
        assert twin.geom_friction[geom, 0] == pytest.approx(0.5 * scene.geom_friction[geom, 0])  # the task's belief
        assert plant.body_mass[body] == pytest.approx(1.5 * twin.body_mass[body])
    finally:
        built.close()
    stated = dataclasses.replace(config, twin=dataclasses.replace(config.twin, friction_scale=1.0))
    assert with_stated_twin(config).twin.friction_scale == 0.5 and with_stated_twin(stated) is stated
    assert scene_model(entry, stated, stated.twin).geom_friction[geom, 0] == scene.geom_friction[geom, 0]


def test_graphviz_svg_or_dot_fallback(sim, tmp_path, monkeypatch):
    import primpc_drake.diagrams.graphviz as graphviz

    monkeypatch.setattr(graphviz.shutil, "which", lambda name: None)
    path, message = write_diagram_graphviz(sim.diagram, tmp_path / "diagram.svg")
    assert path == tmp_path / "diagram.dot" and "dot" in message and "not found" in message
    text = path.read_text()
    assert text.startswith("digraph") and "state_estimator" in text and "mujoco_plant" in text
    path, message = write_diagram_graphviz(sim.diagram, tmp_path / "d.dot")
    assert path == tmp_path / "d.dot" and path.read_text() == text


def test_cli_diagram_command_writes_the_graph(tmp_path, capsys, monkeypatch):
    import primpc_drake.diagrams.graphviz as graphviz
    from primpc_drake.cli.sim import add_diagram_parser, add_sim_parser

    monkeypatch.setattr(graphviz.shutil, "which", lambda name: None)
    parser = argparse.ArgumentParser()
    commands = parser.add_subparsers(dest="command")
    add_sim_parser(commands)
    add_diagram_parser(commands)
    config = tmp_path / "c.yaml"
    config.write_text("controller: {planner: {num_samples: 16, optimizer: {num_elites: 3}, nthread: 1}}\n")
    args = parser.parse_args(["diagram", "--out", str(tmp_path / "diagram.svg"), "--config", str(config)])
    assert args.func(args) == 0
    assert (tmp_path / "diagram.dot").is_file()
    assert "diagram.dot" in capsys.readouterr().err
    args = parser.parse_args(["sim", "hold", "--seconds", "0.5", "--samples", "8", "--seed", "3"])
    assert args.task == "hold" and args.samples == 8


def test_yaml_config_loads_nested_fields_and_round_trips(tmp_path):
    path = tmp_path / "run.yaml"
    path.write_text("""
duration_s: 1.5
seed: 7
plant:
  friction_scale: 0.5
  sensors: {mocap_latency_s: 0.004, mocap_dropout_probability: 0.1}
controller:
  mpc: {timing: realtime}
  planner: {num_samples: 64, interpolation: linear}
task_options: {w_pos: 50, drop_constraint: false}
""")
    config = load_simulation_config(path)
    assert config.duration_s == 1.5 and config.seed == 7
    assert config.plant.friction_scale == 0.5 and config.plant.sensors.mocap_latency_s == 0.004
    assert config.controller.mpc.timing == "realtime" and config.controller.planner.num_samples == 64
    assert config.controller.estimator == SimulationConfig().controller.estimator  # untouched defaults
    assert config.task_options == {"w_pos": 50.0, "drop_constraint": False}
    assert config_from_yaml(data=config_to_yaml(config)) == config


@pytest.mark.parametrize(
    "text, message",
    [
        ("plant: {timestep: 0.001}", r"plant: unknown field\(s\) \['timestep'\]"),
        ("controller: {mpc: {latnecy_s: 0.01}}", r"controller.mpc: unknown field\(s\) \['latnecy_s'\]"),
        ("bogus: 1", r"unknown field\(s\) \['bogus'\]"),
        ("plant: {timestep_s: fast}", r"plant.timestep_s: expected float"),
        ("seed: 1.5", r"seed: expected int"),
        ("logging: {plots: 3}", r"logging.plots: expected bool"),
        ("plant: {timestep_s: -0.002}", r"PlantConfig.timestep_s must be in \[0.0001, 0.05\] s"),
        ("controller: {mpc: {timing: fast}}", r"SamplingMpcConfig.timing must be one of"),
        ("controller: {mpc: {latency_s: 0.05}}", r"SamplingMpcConfig.latency_s=0.05 must be <= update_period_s"),
        ("controller: {planner: {num_elites: 400}}", r"num_elites is now controller.planner.optimizer: !CemConfig"),
        ("plant: {sensors: {mocap_dropout_probability: 1.0}}", r"PlantSensorsConfig.mocap_dropout_probability"),
    ],
)
def test_yaml_errors_name_the_field(text, message):
    with pytest.raises(ValueError, match=message):
        config_from_yaml(data=text)


def test_unknown_task_and_task_options_are_named():
    with pytest.raises(ValueError, match="unknown task 'juggle'"):
        build_simulation_diagram(dataclasses.replace(SMALL, task="juggle"))
    with pytest.raises(ValueError, match=r"unknown task option\(s\) \['w_spin'\]"):
        build_simulation_diagram(dataclasses.replace(SMALL, task_options={"w_spin": 1.0}))


def test_cli_integer_options_reach_float_and_int_task_fields():
    """``--option w_pos=100000`` (a YAML int) must configure a float weight, and an integral
    value an int field; a fractional value for an int field is refused by name."""
    from primpc_drake.core.typed_values import parse_key_values as _parse_options
    from primpc_drake.tasks.reorientation import ReorientationOptions
    from primpc_drake.tasks.rotation import RotationOptions
    from primpc_drake.tasks.task_entry import options_into

    parsed = _parse_options(["w_pos=100000", "direction=-1", "action_space=joint", "drop_constraint=false"])
    assert parsed == {"w_pos": 100000.0, "direction": -1.0, "action_space": "joint", "drop_constraint": False}
    assert all(type(v) is not int for v in parsed.values())
    config = dataclasses.replace(SimulationConfig(), task_options=parsed)
    options = options_into(RotationOptions, config.task_options, "rotation")
    assert options.w_pos == 100000.0 and options.direction == -1 and type(options.direction) is int
    assert (
        options.absorb_clamp is True
        and options_into(RotationOptions, {"absorb_clamp": False}, "rotation").absorb_clamp is False
    )
    assert options_into(ReorientationOptions, {"cycles": 3.0}, "reorientation").cycles == 3
    with pytest.raises(ValueError, match=r"reorientation\.cycles must be an integer"):
        options_into(ReorientationOptions, {"cycles": 2.5}, "reorientation")
