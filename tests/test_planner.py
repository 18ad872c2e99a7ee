"""Planner: plan values and the receding-horizon shift, closed-loop improvement on a toy
reaching task, constraint handling, determinism, range safety and argument errors."""

import dataclasses

import mujoco
import numpy as np
import pytest

from primpc_drake.core.mujoco_model import actuator_ctrl_range
from primpc_drake.planning.action_spaces import JointSpace, PrimitiveResidualSpace
from primpc_drake.planning.optimizers import CemConfig
from primpc_drake.planning.plan import Plan, shift_plan
from primpc_drake.planning.planner import PlannerConfig, SamplingPlanner
from primpc_drake.planning.rollout import FULLPHYSICS, state_slices
from primpc_drake.planning.task import Task
from primpc_drake.primitives.primitive import Primitive

# A point mass on two rails under position control, no gravity: at rest at the origin
# with zero commands it stays exactly there.
POINT_XML = """
<mujoco>
  <option timestep="0.01" gravity="0 0 0"/>
  <worldbody>
    <body name="mass">
      <joint name="x" type="slide" axis="1 0 0" damping="2"/>
      <joint name="y" type="slide" axis="0 1 0" damping="2"/>
      <geom type="sphere" size="0.02" mass="0.1"/>
    </body>
  </worldbody>
  <actuator>
    <position joint="x" kp="20" ctrlrange="-1 1"/>
    <position joint="y" kp="20" ctrlrange="-1 1"/>
  </actuator>
</mujoco>
"""

CONFIG = PlannerConfig(horizon_s=0.3, num_knots=4, num_samples=64, optimizer=CemConfig(num_elites=8), nthread=2)


class Reach(Task):
    """Drive qpos to a target; optionally forbid states flagged by ``forbidden``."""

    def __init__(self, model, target, forbidden=None):
        self.qpos = state_slices(model)["qpos"]
        self.target = np.asarray(target, float)
        self.forbidden = forbidden
        self.references = []

    def running_cost(self, state, sensordata, control):
        return np.sum((state[..., self.qpos] - self.target) ** 2, axis=(1, 2))

    @property
    def has_constraint(self):
        return self.forbidden is not None

    def constraint(self, state, sensordata):
        return self.forbidden(state[..., self.qpos])

    def update_reference(self, time_s, state):
        self.references.append((time_s, state.copy()))


@pytest.fixture(scope="module")
def model():
    return mujoco.MjModel.from_xml_string(POINT_XML)


def space_of(model, **kwargs):
    return JointSpace(*actuator_ctrl_range(model), **{"sigma_explore": 0.5, "sigma_refine": 0.05, **kwargs})


def state_of(model, data):
    state = np.empty(mujoco.mj_stateSize(model, FULLPHYSICS))
    mujoco.mj_getState(model, data, state, FULLPHYSICS)
    return state


def rest_state(model):
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    return state_of(model, data)


def run_updates(planner, model, count, start_time=0.0):
    state = rest_state(model)
    planner.reset(start_time, np.zeros(2))
    return [planner.update(start_time + 0.01 * k, state) for k in range(count)]


# --------------------------------------------------------------------------- plans, shift


def test_reset_plan_holds_the_current_command(model):
    with SamplingPlanner(model, Reach(model, [0.5, 0.0]), space_of(model), CONFIG) as planner:
        plan = planner.reset(2.0, np.array([0.3, -0.4]))
    assert plan.start_time_s == 2.0
    np.testing.assert_allclose(plan.knot_times_s, [2.0, 2.1, 2.2, 2.3])
    np.testing.assert_allclose(plan.controls(np.array([1.0, 2.05, 9.0])), [[0.3, -0.4]] * 3)


def test_shift_by_one_knot_interval_is_exact_for_linear_plans(model):
    space = space_of(model)
    knots = np.array([[0.1, 0.0], [0.4, -0.2], [-0.3, 0.5], [0.2, 0.2]])
    plan = Plan(1.0, 1.0 + np.array([0.0, 0.1, 0.2, 0.3]), knots, "linear", space)
    shifted = shift_plan(plan, 1.1, horizon_s=0.3, num_knots=4)
    assert shifted.start_time_s == 1.1
    np.testing.assert_allclose(shifted.knots, np.vstack([knots[1:], knots[-1:]]), atol=1e-12)
    overlap = np.linspace(1.1, 1.3, 21)
    np.testing.assert_allclose(shifted.controls(overlap), plan.controls(overlap), atol=1e-12)


def test_shift_re_expresses_a_cubic_plan_exactly_and_holds_its_end(model):
    space = space_of(model)

    def latent(t):  # a cubic in each dimension, within the actuator range on [0, 0.5]
        return np.stack([0.2 + 0.5 * t - 2.0 * t**2 + 3.0 * t**3, -0.1 + t**3], axis=-1)

    times = np.linspace(0.0, 0.5, 6)
    plan = Plan(0.0, times, latent(times), "cubic", space)
    shifted = shift_plan(plan, 0.137, horizon_s=0.5, num_knots=6)
    new_times = 0.137 + np.linspace(0.0, 0.5, 6)
    inside = new_times <= 0.5
    np.testing.assert_allclose(shifted.knots[inside], latent(new_times[inside]), atol=1e-12)
    np.testing.assert_allclose(shifted.knots[~inside], np.broadcast_to(latent(0.5), (np.sum(~inside), 2)), atol=1e-12)


def test_plan_rejects_bad_values(model):
    space = space_of(model)
    with pytest.raises(ValueError, match=r"Plan.knots must have shape \(3, 2\)"):
        Plan(0.0, np.array([0.0, 0.1, 0.2]), np.zeros((3, 3)), "cubic", space)
    with pytest.raises(ValueError, match="Plan.knots must be finite"):
        Plan(0.0, np.array([0.0, 0.1, 0.2]), np.full((3, 2), np.nan), "cubic", space)
    with pytest.raises(ValueError, match="strictly increasing"):
        Plan(0.0, np.array([0.0, 0.2, 0.1]), np.zeros((3, 2)), "cubic", space)


# ------------------------------------------------------------------------------ planning


def test_closed_loop_reaches_the_target(model):
    target = np.array([0.5, -0.3])
    data = mujoco.MjData(model)
    with SamplingPlanner(model, Reach(model, target), space_of(model), CONFIG) as planner:
        planner.reset(0.0, np.zeros(2))
        for _ in range(20):
            plan = planner.update(data.time, state_of(model, data))
            for _ in range(5):  # execute 50 ms of the plan, then replan
                data.ctrl[:] = plan.command(data.time)
                mujoco.mj_step(model, data)
        stats = planner.last_stats
    np.testing.assert_allclose(data.qpos, target, atol=0.05)
    assert stats.steps_simulated == stats.steps_budget == 64 * 30
    assert stats.best_cost <= stats.nominal_cost


def test_update_reference_sees_each_replanning(model):
    task = Reach(model, [0.5, 0.0])
    with SamplingPlanner(model, task, space_of(model), CONFIG) as planner:
        run_updates(planner, model, 3, start_time=5.0)
    assert [t for t, _ in task.references] == [5.0, 5.01, 5.02]


def test_violating_rollouts_are_never_elites(model):
    # Every sample but the nominal (row 0: hold still at the origin) leaves the origin and
    # violates, although each of them is cheaper. So the elite set is the nominal alone.
    task = Reach(model, [0.5, 0.5], forbidden=lambda q: np.any(np.abs(q) > 1e-12, axis=-1))
    with SamplingPlanner(model, task, space_of(model), CONFIG) as planner:
        plan = run_updates(planner, model, 1)[0]
        stats = planner.last_stats
    assert (stats.num_violated, stats.num_feasible) == (63, 1)
    np.testing.assert_array_equal(plan.knots, 0.0)
    assert stats.best_cost == stats.nominal_cost < CONFIG.failure_cost


def test_constrained_update_saves_steps(model):
    task = Reach(model, [0.8, 0.0], forbidden=lambda q: q[..., 0] > 0.05)
    with SamplingPlanner(model, task, space_of(model), CONFIG) as planner:
        run_updates(planner, model, 2)
        stats = planner.last_stats
    assert 0 < stats.num_violated < 64
    assert stats.steps_simulated < stats.steps_budget


def test_commands_stay_in_range_even_for_an_unreachable_target(model):
    with SamplingPlanner(model, Reach(model, [5.0, -5.0]), space_of(model), CONFIG) as planner:
        plans = run_updates(planner, model, 5)
    controls = plans[-1].controls(np.linspace(-1.0, 1.0, 201))
    assert np.all(np.isfinite(controls)) and np.all(np.abs(controls) <= 1.0)
    assert np.all(plans[-1].knots >= -1.0) and np.all(plans[-1].knots <= 1.0)


def test_primitive_residual_mean_stays_in_range_for_an_unreachable_target(model):
    # The target pulls x past its limit: without the residual absorbing the clamp, the
    # mean's q_bar + Phi z + dq walks past the limit (every sample there decodes the same).
    prim = Primitive(
        joint_names=("x", "y"),
        q_bar=np.zeros(2),
        basis=np.array([[1.0], [0.0]]),
        coef_min=np.array([-0.5]),
        coef_max=np.array([0.5]),
        explained_variance=np.array([1.0]),
        metadata={"source": "test"},
    )
    space = PrimitiveResidualSpace(prim, *actuator_ctrl_range(model), residual_floors=(0.5, 0.05))
    with SamplingPlanner(model, Reach(model, [5.0, 0.0]), space, CONFIG) as planner:
        plans = run_updates(planner, model, 10)
    raw = plans[-1].knots[:, :1] @ prim.basis.T + plans[-1].knots[:, 1:]
    assert np.all(np.abs(raw) <= 1.0 + 1e-9)
    assert np.all(raw[:, 0] > 0.9)  # pushed to the limit, not beyond it


def test_same_seed_same_plans_whatever_the_thread_count(model):
    def knots(seed, nthread):
        config = dataclasses.replace(CONFIG, seed=seed, nthread=nthread)
        task = Reach(model, [0.5, -0.3], forbidden=lambda q: q[..., 1] < -0.2)
        with SamplingPlanner(model, task, space_of(model), config) as planner:
            return run_updates(planner, model, 3)[-1].knots

    reference = knots(seed=4, nthread=2)
    np.testing.assert_array_equal(knots(seed=4, nthread=2), reference)
    np.testing.assert_array_equal(knots(seed=4, nthread=1), reference)
    assert not np.array_equal(knots(seed=5, nthread=2), reference)


def test_iterations_refit_several_times_per_update(model):
    config = dataclasses.replace(CONFIG, num_samples=16, iterations=3, optimizer=CemConfig(num_elites=4))
    with SamplingPlanner(model, Reach(model, [0.5, 0.0]), space_of(model), config) as planner:
        run_updates(planner, model, 1)
        assert planner.last_stats.steps_budget == planner.last_stats.steps_simulated == 3 * 16 * 30


# ----------------------------------------------------------------------------------- errors


class WrongShapeCost(Reach):
    def running_cost(self, state, sensordata, control):
        return np.zeros(3)


def test_errors_name_the_argument_and_shape(model):
    state = rest_state(model)
    with SamplingPlanner(model, Reach(model, [0.5, 0.0]), space_of(model), CONFIG) as planner:
        with pytest.raises(RuntimeError, match="before reset"):
            planner.update(0.0, state)
        planner.reset(1.0, np.zeros(2))
        bad = state.copy()
        bad[2] = np.inf
        with pytest.raises(ValueError, match="state must be finite"):
            planner.update(1.0, bad)
        with pytest.raises(ValueError, match=rf"state must have shape \({state.size},\)"):
            planner.update(1.0, state[:-1])
        with pytest.raises(ValueError, match="earlier than the current plan"):
            planner.update(0.5, state)
        with pytest.raises(ValueError, match="time_s must be a finite number"):
            planner.update(np.nan, state)
        with pytest.raises(ValueError, match=r"control must have shape \(2,\)"):
            planner.reset(1.0, np.zeros(3))
    with pytest.raises(ValueError, match="decodes 3 controls but the model takes 2"):
        SamplingPlanner(model, Reach(model, [0, 0]), JointSpace(-np.ones(3), np.ones(3)), CONFIG)
    with SamplingPlanner(model, WrongShapeCost(model, [0, 0]), space_of(model), CONFIG) as planner:
        planner.reset(0.0, np.zeros(2))
        with pytest.raises(ValueError, match=r"running_cost must return shape \(64,\)"):
            planner.update(0.0, state)
    with pytest.raises(ValueError, match="interpolation"):
        PlannerConfig(interpolation="quadratic")
    with pytest.raises(ValueError, match="nthread"):
        PlannerConfig(nthread=0)
