"""CEM: convergence on a toy quadratic, the two std floors per sample group, the
nominal row, elite eligibility, and configuration errors."""

import numpy as np
import pytest

from primpc_drake.planning.optimizers import CemConfig, SamplingState
from primpc_drake.planning.optimizers.base import sample_groups
from primpc_drake.planning.optimizers.cem import Cem

EXPLORE = np.array([0.5, 1.0])
REFINE = np.array([0.05, 0.1])


def fresh_state(seed=0, shape=(3, 2)):
    return SamplingState(mean=np.zeros(shape), std=np.zeros(shape), rng=np.random.default_rng(seed))


def test_cem_finds_the_minimum_of_a_quadratic():
    target = np.array([[0.7, -1.3], [2.0, 0.4], [-0.5, 1.1]])
    weights = np.array([1.0, 3.0])
    cem = Cem(CemConfig(num_elites=10), 200)
    state = fresh_state()
    for _ in range(40):
        samples = cem.sample(state, EXPLORE, REFINE)
        costs = np.sum(weights * (samples - target) ** 2, axis=(1, 2))
        state = cem.update(state, samples, costs)
    np.testing.assert_allclose(state.mean, target, atol=0.03)


def test_row_zero_is_the_mean():
    state = fresh_state()
    state.mean[:] = [[1.0, 2.0]] * 3
    samples = Cem(CemConfig(num_elites=2), 8).sample(state, EXPLORE, REFINE)
    np.testing.assert_array_equal(samples[0], state.mean)


@pytest.mark.parametrize("elite_std", [0.0, 0.3])
def test_each_group_uses_its_own_floor(elite_std):
    cem = Cem(CemConfig(num_elites=10, explore_fraction=0.5), 4001)
    state = fresh_state(shape=(2, 2))
    state.std[:] = elite_std
    samples = cem.sample(state, EXPLORE, REFINE)
    explore_rows, refine_rows = sample_groups(cem.num_samples, cem.config.explore_fraction)
    assert (explore_rows.stop - explore_rows.start, refine_rows.stop - refine_rows.start) == (2000, 2000)
    for rows, floor in ((explore_rows, EXPLORE), (refine_rows, REFINE)):
        spread = samples[rows].std(axis=0)  # (K, dim), around mean 0
        np.testing.assert_allclose(spread, np.broadcast_to(np.maximum(elite_std, floor), spread.shape), rtol=0.06)


def test_explore_fraction_sets_the_group_sizes():
    explore_rows, refine_rows = sample_groups(11, 0.3)
    assert (explore_rows, refine_rows) == (slice(1, 4), slice(4, 11))


def test_infeasible_samples_are_never_elites():
    cem = Cem(CemConfig(num_elites=2), 6)
    state = fresh_state(shape=(1, 1))
    samples = np.arange(6.0).reshape(6, 1, 1)
    costs = np.array([5.0, -100.0, np.nan, 1.0, 2.0, 9.0])  # row 1 is cheapest but flagged
    feasible = np.array([True, False, True, True, True, True])
    new = cem.update(state, samples, costs, feasible)
    np.testing.assert_allclose(new.mean, [[3.5]])  # rows 3 and 4
    np.testing.assert_allclose(new.std, [[0.5]])


def test_fewer_feasible_than_elites_uses_those_there_are():
    cem = Cem(CemConfig(num_elites=3), 4)
    samples = np.array([0.0, 1.0, 2.0, 3.0]).reshape(4, 1, 1)
    new = cem.update(fresh_state(shape=(1, 1)), samples, np.array([np.inf, 2.0, np.inf, np.inf]))
    np.testing.assert_allclose(new.mean, [[1.0]])
    np.testing.assert_allclose(new.std, [[0.0]])


def test_no_feasible_sample_keeps_the_mean_and_widens_the_std():
    cem = Cem(CemConfig(num_elites=5), 50)
    state = fresh_state(shape=(2, 2))
    state.mean[:] = 0.25
    samples = cem.sample(state, EXPLORE, REFINE)
    new = cem.update(state, samples, np.full(50, np.inf))
    np.testing.assert_array_equal(new.mean, state.mean)
    assert np.all(new.std >= REFINE) and np.all(new.std > 0.0)


def test_sampling_is_deterministic_for_a_seed():
    cem = Cem(CemConfig(num_elites=2), 10)
    a = cem.sample(fresh_state(seed=7), EXPLORE, REFINE)
    b = cem.sample(fresh_state(seed=7), EXPLORE, REFINE)
    c = cem.sample(fresh_state(seed=8), EXPLORE, REFINE)
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)


def test_config_and_argument_errors():
    with pytest.raises(ValueError, match="num_elites"):
        CemConfig(num_elites=0)
    with pytest.raises(ValueError, match="num_samples"):
        Cem(CemConfig(), 1)
    with pytest.raises(ValueError, match="explore_fraction"):
        CemConfig(explore_fraction=1.5)
    cem = Cem(CemConfig(num_elites=2), 4)
    with pytest.raises(ValueError, match=r"floors_explore must have shape \(2,\)"):
        cem.sample(fresh_state(), np.ones(3), REFINE)
    with pytest.raises(ValueError, match=r"costs must have shape \(4,\)"):
        cem.update(fresh_state(), np.zeros((4, 3, 2)), np.zeros(5))
    with pytest.raises(ValueError, match="feasible must be a bool array"):
        cem.update(fresh_state(), np.zeros((4, 3, 2)), np.zeros(4), np.ones(4))
    with pytest.raises(ValueError, match="SamplingState.std"):
        SamplingState(mean=np.zeros((2, 2)), std=np.zeros((2, 3)), rng=np.random.default_rng())


def test_mean_smoothing_moves_the_mean_that_share_of_the_way_to_the_elites_and_still_converges():
    samples = np.stack([np.full((3, 2), v) for v in (0.0, 4.0, 8.0, 100.0)])
    costs = np.array([3.0, 1.0, 2.0, 9.0])  # elites (2): the 4.0 and 8.0 rows, mean 6.0
    state = fresh_state()
    state.mean[:] = 2.0
    for alpha, expected in ((0.0, 6.0), (0.25, 0.25 * 2.0 + 0.75 * 6.0)):
        new = Cem(CemConfig(num_elites=2, mean_smoothing=alpha), 4).update(state, samples, costs)
        np.testing.assert_allclose(new.mean, expected)
        np.testing.assert_allclose(new.std, 2.0)  # the elites' own spread, never smoothed
    target = np.array([[0.7, -1.3], [2.0, 0.4], [-0.5, 1.1]])
    cem, state = Cem(CemConfig(num_elites=10, mean_smoothing=0.5), 200), fresh_state()
    for _ in range(60):
        samples = cem.sample(state, EXPLORE, REFINE)
        state = cem.update(state, samples, np.sum((samples - target) ** 2, axis=(1, 2)))
    np.testing.assert_allclose(state.mean, target, atol=0.03)


@pytest.mark.parametrize("alpha", [-0.1, 1.0, True, "0.5"])
def test_mean_smoothing_outside_zero_to_one_is_refused(alpha):
    with pytest.raises(ValueError, match="CemConfig.mean_smoothing must be a number in"):
        CemConfig(mean_smoothing=alpha)


def test_knot_correlation_makes_each_dimensions_noise_an_ar1_sequence_over_the_knots():
    # dim 0 correlated 0.9 from knot to knot, dim 1 independent; both keep their floor std.
    cem = Cem(CemConfig(num_elites=10, explore_fraction=1.0), 20001)
    state = fresh_state(shape=(6, 2))
    samples = cem.sample(state, EXPLORE, REFINE, np.array([0.9, 0.0]))[1:]
    np.testing.assert_allclose(samples.std(axis=0), np.broadcast_to(EXPLORE, (6, 2)), rtol=0.03)
    lag1 = [np.corrcoef(samples[:, k, d], samples[:, k + 1, d])[0, 1] for d in (0, 1) for k in range(5)]
    np.testing.assert_allclose(lag1[:5], 0.9, atol=0.01)
    np.testing.assert_allclose(lag1[5:], 0.0, atol=0.03)
    far = np.corrcoef(samples[:, 0, 0], samples[:, 5, 0])[0, 1]
    assert far == pytest.approx(0.9**5, abs=0.02)


def test_zero_knot_correlation_draws_exactly_the_independent_samples():
    cem = Cem(CemConfig(num_elites=2), 16)
    independent = cem.sample(fresh_state(seed=5), EXPLORE, REFINE)
    np.testing.assert_array_equal(cem.sample(fresh_state(seed=5), EXPLORE, REFINE, np.zeros(2)), independent)


@pytest.mark.parametrize("rho", [[1.0, 0.0], [-0.1, 0.0], [0.5]])
def test_knot_correlation_outside_zero_to_one_or_misshaped_is_refused(rho):
    with pytest.raises(ValueError, match="knot_correlation"):
        Cem(CemConfig(num_elites=2), 8).sample(fresh_state(), EXPLORE, REFINE, np.array(rho))
