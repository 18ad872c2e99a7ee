"""Robust rollouts: the risk measures, a candidate infeasible in any twin, and the same N
rollouts spread over M twins."""

import copy

import mujoco
import numpy as np
import pytest

from primpc_drake.planning.ensemble import TwinEnsemble, aggregate_costs
from primpc_drake.planning.planner import PlannerConfig, SamplingPlanner
from tests.test_planner import CONFIG, POINT_XML, Reach, rest_state, space_of

FAIL = 1e6


def test_risk_measures_reduce_each_candidates_costs_across_twins():
    costs = np.array([[1.0, 5.0], [3.0, 2.0], [2.0, 9.0], [6.0, 4.0]])  # 4 twins x 2 candidates
    feasible = np.ones_like(costs, dtype=bool)
    assert aggregate_costs(costs, feasible, "mean", 0.25, FAIL)[0].tolist() == [3.0, 5.0]
    assert aggregate_costs(costs, feasible, "worst", 0.25, FAIL)[0].tolist() == [6.0, 9.0]
    assert aggregate_costs(costs, feasible, "cvar", 0.5, FAIL)[0].tolist() == [4.5, 7.0]  # worst 2 of 4
    assert aggregate_costs(costs, feasible, "cvar", 1.0, FAIL)[0].tolist() == [3.0, 5.0]  # = mean


def test_a_candidate_that_violates_in_any_twin_is_infeasible():
    costs = np.array([[1.0, 5.0], [3.0, 2.0]])
    feasible = np.array([[True, True], [False, True]])
    reduced, ok = aggregate_costs(costs, feasible, "mean", 0.25, FAIL)
    assert ok.tolist() == [False, True]
    assert reduced.tolist() == [FAIL, 3.5]


def test_bad_risk_settings_name_the_field():
    model = mujoco.MjModel.from_xml_string(POINT_XML)
    with pytest.raises(ValueError, match="TwinEnsemble.risk must be one of"):
        TwinEnsemble((model,), risk="median")
    with pytest.raises(ValueError, match="TwinEnsemble.cvar_fraction must be in"):
        TwinEnsemble((model,), risk="cvar", cvar_fraction=0.0)


def test_identical_twins_plan_exactly_as_one_twin_with_n_over_m_samples():
    """Same N rollouts: 2 identical twins x 32 candidates == 1 twin x 32 candidates."""
    model = mujoco.MjModel.from_xml_string(POINT_XML)
    x0 = rest_state(model)
    plans, budgets = [], []
    for samples, ensemble in ((32, None), (64, TwinEnsemble((copy.copy(model),)))):
        config = PlannerConfig(**{**CONFIG.__dict__, "num_samples": samples})
        with SamplingPlanner(model, Reach(model, [0.3, -0.2]), space_of(model), config, ensemble) as planner:
            planner.reset(0.0, np.zeros(2))
            plan = planner.update(0.0, x0)
            plans.append(plan.knots)
            budgets.append(planner.last_stats.steps_budget)
    np.testing.assert_array_equal(plans[0], plans[1])
    assert budgets == [32 * 30, 64 * 30]  # horizon 0.3 s at 10 ms: 30 steps per rollout


def test_a_twin_where_the_target_region_is_forbidden_makes_those_candidates_infeasible():
    """The nominal twin allows x > 0.05, the other forbids it (a stiffer rail, say): with
    the ensemble no candidate that gets there is feasible."""
    model = mujoco.MjModel.from_xml_string(POINT_XML)
    other = copy.copy(model)
    other.dof_damping[:] = 0.2  # the mass moves ~10x faster in this twin
    x0 = rest_state(model)
    forbidden = lambda q: q[..., 0] > 0.05  # noqa: E731 -- per rollout and step
    counts = []
    for samples, ensemble in ((32, None), (64, TwinEnsemble((other,), risk="worst"))):
        config = PlannerConfig(**{**CONFIG.__dict__, "num_samples": samples})
        with SamplingPlanner(model, Reach(model, [0.3, 0.0], forbidden), space_of(model), config, ensemble) as p:
            p.reset(0.0, np.zeros(2))
            p.update(0.0, x0)
            counts.append(p.last_stats.num_feasible)
    assert counts[1] < counts[0]


def test_too_few_samples_for_the_twins_is_refused():
    model = mujoco.MjModel.from_xml_string(POINT_XML)
    config = PlannerConfig(**{**CONFIG.__dict__, "num_samples": 3})
    with pytest.raises(ValueError, match="need at least 2"):
        SamplingPlanner(model, Reach(model, [0, 0]), space_of(model), config, TwinEnsemble((model, model)))


def test_the_ensemble_twins_are_drawn_within_their_ranges_the_same_every_time():
    from primpc_drake.config.simulation import SimulationConfig, TwinConfig, TwinEnsembleConfig
    from primpc_drake.diagrams.simulation import scene_model, twin_ensemble
    from primpc_drake.tasks.registry import get_task

    spec = TwinEnsembleConfig(num_twins=4, friction_scale_range=[0.5, 1.5], mass_scale_range=[0.8, 1.2], seed=3)
    config = SimulationConfig(task="rotation", twin=TwinConfig(ensemble=spec))
    entry = get_task("rotation")
    nominal = scene_model(entry, config, config.twin)
    first, again = twin_ensemble(entry, config), twin_ensemble(entry, config)
    assert len(first.models) == 3 and twin_ensemble(entry, SimulationConfig(task="rotation")) is None
    obj_geom, obj_body = nominal.geom("object").id, nominal.body("object").id
    friction = [m.geom_friction[obj_geom, 0] / nominal.geom_friction[obj_geom, 0] for m in first.models]
    mass = [m.body_mass[obj_body] / nominal.body_mass[obj_body] for m in first.models]
    assert all(0.5 <= f <= 1.5 for f in friction) and all(0.8 <= m <= 1.2 for m in mass)
    assert len(set(np.round(friction, 9))) == 3  # three different worlds
    assert friction == [m.geom_friction[obj_geom, 0] / nominal.geom_friction[obj_geom, 0] for m in again.models]
    assert all(m.opt.timestep == nominal.opt.timestep and m.nq == nominal.nq for m in first.models)
