"""The three optimisers behind one interface: the nominal row, feasibility, their update
rules exactly, convergence on a toy quadratic, the planner driving a point mass with each,
and selection from YAML and the command line."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from primpc_drake.core.mujoco_model import actuator_ctrl_range
from primpc_drake.planning.action_spaces import JointSpace
from primpc_drake.planning.optimizers import (
    OPTIMIZERS,
    CemConfig,
    MppiConfig,
    PredictiveSamplingConfig,
    SamplingState,
    make_optimizer,
    optimizer_config,
)
from primpc_drake.planning.planner import PlannerConfig, SamplingPlanner
from primpc_drake.planning.rollout import state_slices
from primpc_drake.planning.task import Task

EXPLORE, REFINE = np.array([0.5, 1.0]), np.array([0.05, 0.1])
CONFIGS = [CemConfig(num_elites=10), MppiConfig(temperature=0.1), PredictiveSamplingConfig()]
IDS = ["cem", "mppi", "predictive_sampling"]


def state(seed=0, shape=(3, 2), mean=0.0):
    return SamplingState(mean=np.full(shape, mean), std=np.zeros(shape), rng=np.random.default_rng(seed))


def scalar_samples(values):
    return np.asarray(values, dtype=float).reshape(-1, 1, 1)


@pytest.mark.parametrize("config", CONFIGS, ids=IDS)
def test_row_zero_is_the_mean_and_sampling_is_seeded(config):
    optimizer = make_optimizer(config, 16)
    start = state(seed=3, mean=0.25)
    samples = optimizer.sample(start, EXPLORE, REFINE)
    assert samples.shape == (16, 3, 2)
    np.testing.assert_array_equal(samples[0], start.mean)
    np.testing.assert_array_equal(samples, make_optimizer(config, 16).sample(state(seed=3, mean=0.25), EXPLORE, REFINE))


@pytest.mark.parametrize("config", CONFIGS, ids=IDS)
def test_infeasible_candidates_never_move_the_mean(config):
    optimizer = make_optimizer(config, 4)
    samples = scalar_samples([0.0, -50.0, 7.0, 9.0])
    costs = np.array([1.0, -100.0, np.nan, 0.5])  # row 1 cheapest but flagged, row 2 NaN, row 3 flagged
    feasible = np.array([True, False, True, False])
    new = optimizer.update(state(shape=(1, 1)), samples, costs, feasible)
    np.testing.assert_allclose(new.mean, [[0.0]])  # only row 0 was eligible
    nothing = optimizer.update(state(shape=(1, 1), mean=0.3), samples, np.full(4, np.inf))
    np.testing.assert_allclose(nothing.mean, [[0.3]])


def test_mppi_weights_are_exponential_in_the_normalised_cost():
    optimizer = make_optimizer(MppiConfig(temperature=0.5), 3)
    new = optimizer.update(state(shape=(1, 1)), scalar_samples([0.0, 1.0, 2.0]), np.array([10.0, 11.0, 12.0]))
    w = np.exp(-np.array([0.0, 0.5, 1.0]) / 0.5)
    assert new.mean[0, 0] == pytest.approx((w @ [0.0, 1.0, 2.0]) / w.sum(), rel=1e-12)
    assert np.all(new.std == 0.0)  # MPPI samples with the floors: the distribution's std stays zero
    equal = optimizer.update(state(shape=(1, 1)), scalar_samples([0.0, 1.0, 2.0]), np.full(3, 4.0))
    assert equal.mean[0, 0] == pytest.approx(1.0)  # equal costs: the plain average


def test_predictive_sampling_keeps_the_nominal_unless_a_sample_beats_it():
    optimizer = make_optimizer(PredictiveSamplingConfig(), 3)
    kept = optimizer.update(state(shape=(1, 1)), scalar_samples([0.0, 1.0, 2.0]), np.array([1.0, 1.0, 3.0]))
    np.testing.assert_array_equal(kept.mean, [[0.0]])  # a tie goes to the nominal (row 0)
    moved = optimizer.update(state(shape=(1, 1)), scalar_samples([0.0, 1.0, 2.0]), np.array([1.0, 3.0, 0.5]))
    np.testing.assert_array_equal(moved.mean, [[2.0]])


@pytest.mark.parametrize("config", CONFIGS, ids=IDS)
def test_each_optimiser_finds_the_minimum_of_a_quadratic(config):
    target = np.array([[0.7, -1.3], [2.0, 0.4], [-0.5, 1.1]])
    optimizer = make_optimizer(config, 200)
    dist = state()
    for _ in range(60):
        samples = optimizer.sample(dist, EXPLORE, REFINE)
        dist = optimizer.update(dist, samples, np.sum((samples - target) ** 2, axis=(1, 2)))
    # CEM's std collapses to its refine floor; MPPI and predictive sampling keep sampling at the floors.
    assert np.max(np.abs(dist.mean - target)) < (0.03 if isinstance(config, CemConfig) else 0.25)


POINT_XML = """
<mujoco>
  <option timestep="0.01" gravity="0 0 0"/>
  <worldbody><body name="mass">
    <joint name="x" type="slide" axis="1 0 0" damping="2"/><joint name="y" type="slide" axis="0 1 0" damping="2"/>
    <geom type="sphere" size="0.02" mass="0.1"/></body></worldbody>
  <actuator><position joint="x" kp="20" ctrlrange="-1 1"/><position joint="y" kp="20" ctrlrange="-1 1"/></actuator>
</mujoco>
"""


class Reach(Task):
    def __init__(self, model, target):
        self.qpos, self.target = state_slices(model)["qpos"], np.asarray(target, float)

    def running_cost(self, state, sensordata, control):
        return np.sum((state[..., self.qpos] - self.target) ** 2, axis=(1, 2))


@pytest.mark.parametrize("config", CONFIGS, ids=IDS)
def test_the_planner_drives_a_point_mass_to_its_target_with_each_optimiser(config):
    model = mujoco.MjModel.from_xml_string(POINT_XML)
    data = mujoco.MjData(model)
    low, high = actuator_ctrl_range(model)
    space = JointSpace(low, high, sigma_explore=0.5, sigma_refine=0.05)
    planner_config = PlannerConfig(horizon_s=0.3, num_knots=4, num_samples=64, optimizer=config, nthread=1)
    target = np.array([0.4, -0.3])
    with SamplingPlanner(model, Reach(model, target), space, planner_config) as planner:
        planner.reset(0.0, np.zeros(2))
        for _ in range(30):
            state_now = np.empty(mujoco.mj_stateSize(model, mujoco.mjtState.mjSTATE_FULLPHYSICS))
            mujoco.mj_getState(model, data, state_now, mujoco.mjtState.mjSTATE_FULLPHYSICS)
            plan = planner.update(data.time, state_now)
            for _ in range(5):
                data.ctrl[:] = plan.command(data.time)
                mujoco.mj_step(model, data)
    assert np.linalg.norm(data.qpos - target) < 0.3 * np.linalg.norm(target)  # most of the way there


def test_optimisers_are_chosen_by_yaml_tag_and_by_name():
    from primpc_drake.config.simulation import config_from_yaml, config_to_yaml

    assert [name for name, _ in OPTIMIZERS.values()] == IDS
    config = config_from_yaml(data="controller: {planner: {optimizer: !MppiConfig {temperature: 0.3}}}")
    assert config.controller.planner.optimizer == MppiConfig(temperature=0.3)
    assert config_from_yaml(data=config_to_yaml(config)) == config
    assert config_from_yaml(
        data="controller: {planner: {optimizer: {num_elites: 4}}}"
    ).controller.planner.optimizer == CemConfig(num_elites=4)  # untagged: CEM, the default
    assert optimizer_config("predictive_sampling") == PredictiveSamplingConfig()
    with pytest.raises(ValueError, match=r"unknown optimizer 'adam'"):
        optimizer_config("adam")
    with pytest.raises(ValueError, match="MppiConfig.temperature must be a finite number > 0"):
        MppiConfig(temperature=math.inf)


def test_the_command_line_selects_an_optimiser():
    from primpc_drake.cli.arguments import OneLineArgumentParser
    from primpc_drake.cli.sim import _config_from_args, add_sim_parser

    parser = OneLineArgumentParser(prog="primpc")
    add_sim_parser(parser.add_subparsers())
    args = parser.parse_args(["sim", "hold", "--optimizer", "mppi", "--samples", "32"])
    planner = _config_from_args(args).controller.planner
    assert planner.optimizer == MppiConfig() and planner.num_samples == 32
