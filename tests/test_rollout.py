"""Rollout engine: chunked == unchunked bit for bit, early termination (asserted on step
counts), divergence detection, determinism across thread counts, and argument errors."""

import math

import mujoco
import mujoco.rollout
import numpy as np
import pytest

from primpc_drake.planning.rollout import DEFAULT_CHUNK_SCHEDULE, FULLPHYSICS, RolloutEngine, chunk_ends, state_slices

# A pusher on a rail and a free block resting on the floor: contacts in every step, so
# the constraint solver (and with it qacc_warmstart) matters.
PUSHER_XML = """
<mujoco>
  <option timestep="0.01"/>
  <worldbody>
    <geom name="floor" type="plane" size="2 2 0.1"/>
    <body name="pusher" pos="0 0 0.05">
      <joint name="slide" type="slide" axis="1 0 0" range="-0.5 0.5" damping="1"/>
      <geom type="box" size="0.05 0.05 0.04" mass="1"/>
    </body>
    <body name="block" pos="0.15 0 0.05">
      <freejoint/>
      <geom type="box" size="0.05 0.05 0.05" mass="0.5"/>
    </body>
  </worldbody>
  <actuator><position joint="slide" kp="200" ctrlrange="-0.5 0.5"/></actuator>
  <sensor><framepos objtype="body" objname="block"/></sensor>
</mujoco>
"""

# A light slider under a stiff position gain: explicit Euler at 10 ms amplifies any
# tracking error ~8x per step until MuJoCo's bad-qacc reset (step 6 for a 0.5 target).
UNSTABLE_XML = """
<mujoco>
  <option timestep="0.01" integrator="Euler"/>
  <worldbody>
    <body><joint name="x" type="slide" axis="1 0 0"/><geom type="sphere" size="0.01" mass="1e-3"/></body>
  </worldbody>
  <actuator><position joint="x" kp="100" ctrlrange="-1 1"/></actuator>
</mujoco>
"""

N, T = 12, 30
SLIDE = 1  # column of qpos[0] (the pusher's rail) in the full-physics state


def initial_state(model):
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    state = np.empty(mujoco.mj_stateSize(model, FULLPHYSICS))
    mujoco.mj_getState(model, data, state, FULLPHYSICS)
    return state


def random_controls(seed=0, num=N, steps=T):
    rng = np.random.default_rng(seed)
    return np.clip(rng.normal(0.15, 0.2, size=(num, 1, 1)) + rng.normal(0, 0.05, size=(num, steps, 1)), -0.5, 0.5)


@pytest.fixture(scope="module")
def pusher():
    return mujoco.MjModel.from_xml_string(PUSHER_XML)


def never(states, sensors):
    return np.zeros(states.shape[:2], dtype=bool)


def test_chunked_run_is_bit_identical_to_one_call(pusher):
    x0, u = initial_state(pusher), random_controls()
    with RolloutEngine(pusher, nthread=2, chunk_steps=7) as engine:
        whole = engine.run(x0, u)
        chunked = engine.run(x0, u, constraint=never)
    np.testing.assert_array_equal(chunked.state, whole.state)
    np.testing.assert_array_equal(chunked.sensordata, whole.sensordata)
    assert not chunked.violated.any() and chunked.steps_simulated == whole.steps_simulated == N * T


def test_a_given_warmstart_is_used_alike_by_both_paths(pusher):
    # Resume mid-motion, where the solver's warmstart matters: state and qacc_warmstart
    # after 7 steps of one MjData.
    x0, u = initial_state(pusher), random_controls()
    data = mujoco.MjData(pusher)
    mujoco.mj_setState(pusher, data, x0, FULLPHYSICS)
    for t in range(7):
        data.ctrl[:] = u[0, t]
        mujoco.mj_step(pusher, data)
    x7 = np.empty_like(x0)
    mujoco.mj_getState(pusher, data, x7, FULLPHYSICS)
    with RolloutEngine(pusher, nthread=2, chunk_steps=5) as engine:
        whole = engine.run(x7, u[:, 7:], initial_warmstart=data.qacc_warmstart)
        chunked = engine.run(x7, u[:, 7:], constraint=never, initial_warmstart=data.qacc_warmstart)
        cold = engine.run(x7, u[:, 7:])
    np.testing.assert_array_equal(chunked.state, whole.state)
    assert not np.array_equal(whole.state, cold.state)


def test_naive_chunking_with_zero_warmstart_would_not_be_exact(pusher):
    """Guards the test above: on this model, resuming mujoco.rollout from the recorded
    state (where qacc_warmstart is lost) changes the trajectory."""
    x0, u = initial_state(pusher), random_controls()
    data = [mujoco.MjData(pusher)]
    whole, _ = mujoco.rollout.rollout(pusher, data, x0[None], u)
    first, _ = mujoco.rollout.rollout(pusher, data, x0[None], u[:, :7])
    rest, _ = mujoco.rollout.rollout(pusher, data, first[:, -1], u[:, 7:])
    assert not np.array_equal(np.concatenate([first, rest], axis=1), whole)


def test_violators_stop_at_the_end_of_their_chunk(pusher):
    x0, chunk = initial_state(pusher), 5
    u = np.where(np.arange(N)[:, None, None] % 2 == 0, 0.4, -0.2) * np.ones((N, T, 1))

    def rail_past(states, sensors):
        return states[..., SLIDE] > 0.1

    with RolloutEngine(pusher, nthread=2, chunk_steps=chunk) as engine:
        reference = engine.run(x0, u)
        result = engine.run(x0, u, constraint=rail_past)
    crossing = reference.state[..., SLIDE] > 0.1
    expected_step = np.where(crossing.any(axis=1), crossing.argmax(axis=1), -1)
    assert np.array_equal(result.violated, np.arange(N) % 2 == 0)
    np.testing.assert_array_equal(result.violation_step, expected_step)
    assert 0 < expected_step[0] < T - chunk  # violated mid-horizon: something to save

    stops = np.where(result.violated, [math.ceil((s + 1) / chunk) * chunk for s in result.violation_step], T)
    assert result.steps_simulated == stops.sum() < result.steps_budget
    for i in np.flatnonzero(result.violated):
        stop = stops[i]
        np.testing.assert_array_equal(result.state[i, :stop], reference.state[i, :stop])
        # Nothing simulated after the stop: the record repeats the last simulated step.
        np.testing.assert_array_equal(
            result.state[i, stop:], np.broadcast_to(result.state[i, stop - 1], (T - stop, result.state.shape[2]))
        )
    survivors = ~result.violated
    np.testing.assert_array_equal(result.state[survivors], reference.state[survivors])


def test_the_default_schedule_is_fine_early_and_coarse_late():
    assert DEFAULT_CHUNK_SCHEDULE == (2, 2, 2, 2, 2, 5, 5, 10)
    np.testing.assert_array_equal(chunk_ends(DEFAULT_CHUNK_SCHEDULE, 50), [2, 4, 6, 8, 10, 15, 20, 30, 40, 50])
    np.testing.assert_array_equal(chunk_ends(DEFAULT_CHUNK_SCHEDULE, 7), [2, 4, 6, 7])
    np.testing.assert_array_equal(chunk_ends((10,), 25), [10, 20, 25])


def test_default_schedule_stops_violators_at_its_chunk_ends_and_keeps_survivors_exact(pusher):
    x0, u = initial_state(pusher), random_controls(seed=5)

    def rail_past(states, sensors):
        return states[..., SLIDE] > 0.05

    with RolloutEngine(pusher, nthread=2) as engine:
        assert engine.chunk_schedule == DEFAULT_CHUNK_SCHEDULE
        reference = engine.run(x0, u)
        result = engine.run(x0, u, constraint=rail_past)
    crossing = reference.state[..., SLIDE] > 0.05
    expected_step = np.where(crossing.any(axis=1), crossing.argmax(axis=1), -1)
    np.testing.assert_array_equal(result.violation_step, expected_step)
    assert result.violated.any() and not result.violated.all()
    ends = chunk_ends(DEFAULT_CHUNK_SCHEDULE, T)  # 2, 4, 6, 8, 10, 15, 20, 30
    stops = np.where(result.violated, ends[np.searchsorted(ends, expected_step + 1)], T)
    assert result.steps_simulated == stops.sum()
    survivors = ~result.violated
    np.testing.assert_array_equal(result.state[survivors], reference.state[survivors])


def test_violation_in_the_first_step_stops_everything_after_one_chunk(pusher):
    with RolloutEngine(pusher, nthread=1, chunk_steps=4) as engine:
        result = engine.run(
            initial_state(pusher), random_controls(), constraint=lambda s, d: np.ones(s.shape[:2], dtype=bool)
        )
    assert result.violated.all() and np.all(result.violation_step == 0)
    assert result.steps_simulated == N * 4


@pytest.mark.parametrize("chunk_steps", [None, 3])
def test_divergence_counts_as_violation(chunk_steps, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # MuJoCo appends its instability warnings to ./MUJOCO_LOG.TXT
    model = mujoco.MjModel.from_xml_string(UNSTABLE_XML)
    x0 = initial_state(model)
    x0[0] = 1.0  # nonzero start time: a reset to time 0 then shows as time going back
    u = np.zeros((4, 20, 1))
    u[1::2] = 0.5  # these blow up
    with RolloutEngine(model, nthread=2, chunk_steps=chunk_steps) as engine:
        result = engine.run(x0, u, constraint=never if chunk_steps else None)
    np.testing.assert_array_equal(result.diverged, [False, True, False, True])
    np.testing.assert_array_equal(result.violated, result.diverged)
    np.testing.assert_array_equal(result.violation_step, [-1, 6, -1, 6])  # mid-run, not at once
    # Chunked: the diverged pair stops after the chunk holding step 6 (steps 6..8).
    assert result.steps_simulated == (2 * 20 + 2 * 9 if chunk_steps else 4 * 20)
    assert np.all(np.isfinite(result.state[0::2]))


def test_results_do_not_depend_on_the_thread_count(pusher):
    x0, u = initial_state(pusher), random_controls(seed=3)
    with RolloutEngine(pusher, nthread=1, chunk_steps=6) as one, RolloutEngine(pusher, nthread=2, chunk_steps=6) as two:
        a = one.run(x0, u, constraint=lambda s, d: s[..., SLIDE] > 0.2)
        b = two.run(x0, u, constraint=lambda s, d: s[..., SLIDE] > 0.2)
    np.testing.assert_array_equal(a.state, b.state)
    np.testing.assert_array_equal(a.violation_step, b.violation_step)


def test_state_spec_records_a_subset_of_columns(pusher):
    x0, u = initial_state(pusher), random_controls()
    spec = int(mujoco.mjtState.mjSTATE_QPOS) | int(mujoco.mjtState.mjSTATE_QVEL)
    cols = state_slices(pusher)
    with RolloutEngine(pusher, nthread=2) as full, RolloutEngine(pusher, nthread=2, state_spec=spec) as part:
        a, b = full.run(x0, u), part.run(x0, u, constraint=never)
        assert part.nstate == pusher.nq + pusher.nv and part.nstate_initial == x0.size
    np.testing.assert_array_equal(
        b.state, np.concatenate([a.state[..., cols["qpos"]], a.state[..., cols["qvel"]]], axis=-1)
    )


def test_argument_errors_name_the_argument(pusher):
    x0, u = initial_state(pusher), random_controls()
    engine = RolloutEngine(pusher, nthread=1)
    bad = x0.copy()
    bad[3] = np.nan
    with pytest.raises(ValueError, match="initial_state must be finite"):
        engine.run(bad, u)
    with pytest.raises(ValueError, match=rf"initial_state must have shape \({x0.size},\)"):
        engine.run(x0[:-1], u)
    with pytest.raises(ValueError, match=r"controls must have shape \(any, any, 1\)"):
        engine.run(x0, np.zeros((N, T, 2)))
    with pytest.raises(ValueError, match="controls must be finite"):
        engine.run(x0, np.full((N, T, 1), np.inf))
    with pytest.raises(ValueError, match="control_spec"):
        engine.run(x0, u, control_spec=int(mujoco.mjtState.mjSTATE_QPOS))
    with pytest.raises(ValueError, match="constraint must return a bool array"):
        engine.run(x0, u, constraint=lambda s, d: np.zeros(s.shape[0], dtype=bool))
    with pytest.raises(ValueError, match="state_spec"):
        RolloutEngine(pusher, nthread=1, state_spec=int(mujoco.mjtState.mjSTATE_CTRL))
    with pytest.raises(ValueError, match="nthread"):
        RolloutEngine(pusher, nthread=0)
    engine.close()
    with pytest.raises(RuntimeError, match="close"):
        engine.run(x0, u)
