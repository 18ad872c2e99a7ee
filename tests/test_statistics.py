"""The paper's trial-level tests against known values and an independent brute force."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
import scipy.stats

from primpc_drake.campaigns import statistics
from primpc_drake.campaigns.statistics import binary_test, fisher_test, format_p, rank_sum_test


def brute_force_rank_sum(x, y) -> float:
    """Two-sided exact p by enumerating every split of the pooled mid-ranks (the oracle)."""
    ranks = scipy.stats.rankdata(np.concatenate([x, y]))
    n, total = len(x), len(x) + len(y)
    observed = ranks[:n].sum()
    sums = np.array([ranks[list(c)].sum() for c in itertools.combinations(range(total), n)])
    tol = 1e-9
    less, greater = np.mean(sums <= observed + tol), np.mean(sums >= observed - tol)
    return min(1.0, 2.0 * min(less, greater))


def test_complete_separation_of_10_vs_10_trials_gives_2_over_C_20_10():
    result = rank_sum_test(np.arange(10.0), np.arange(10.0) + 10)
    assert result.exact and result.n1 == result.n2 == 10
    assert result.p_value == pytest.approx(2 / math.comb(20, 10), rel=1e-12)
    assert result.statistic == 0.0  # U of the first sample: every x below every y


def test_tied_outcomes_match_the_brute_force_enumeration():
    # "Ours" at success ratio 1.0 in every trial, the ablation with one trial at 1.0: the
    # 11 tied 1.0s share rank 15; a split is as extreme as observed iff the first sample
    # holds 10 of those 11 (11 splits), so two-sided p = 2 * 11 / C(20, 10).
    ours = [1.0] * 10
    ablation = [0.5, 0.6, 0.7, 1.0, 0.3, 0.55, 0.8, 0.2, 0.9, 0.4]
    result = rank_sum_test(ours, ablation)
    assert result.exact and result.p_value == pytest.approx(22 / math.comb(20, 10), rel=1e-12)
    # Drop counts (small integers, heavily tied), unequal sizes:
    drops_a, drops_b = [0, 0, 1, 0, 2, 0, 0], [1, 3, 0, 2, 2, 1]
    assert rank_sum_test(drops_a, drops_b).p_value == pytest.approx(brute_force_rank_sum(drops_a, drops_b), rel=1e-12)


def test_a_single_trial_against_tied_others_is_tested_exactly_not_refused():
    # scipy's permutation test refuses a group of one; a campaign condition where one
    # trial turned a full revolution has exactly that sample of median speeds.
    # x = {3} vs y = {1, 1}: mid-ranks 3, 1.5, 1.5; the single group holds rank 3 in one
    # split of three: two-sided p = 2 / 3.
    assert rank_sum_test([3.0], [1.0, 1.0]).p_value == pytest.approx(2 / 3)
    assert rank_sum_test([1.0, 1.0], [3.0]).p_value == pytest.approx(2 / 3)
    for x, y in (([1.0], [1.0, 3.0]), ([2.0, 2.0, 1.0, 5.0], [2.0]), ([0, 0, 1], [1])):
        assert rank_sum_test(x, y).p_value == pytest.approx(brute_force_rank_sum(x, y), rel=1e-12)


def test_without_ties_the_fast_path_equals_the_enumeration_and_mannwhitneyu():
    rng = np.random.default_rng(3)
    x, y = rng.normal(size=6), rng.normal(0.8, 1.0, size=7)
    result = rank_sum_test(x, y)
    assert result.p_value == pytest.approx(brute_force_rank_sum(x, y), rel=1e-12)
    assert result.p_value == pytest.approx(scipy.stats.mannwhitneyu(x, y, method="exact").pvalue, rel=1e-12)
    # Hand count: x = {1, 2} below y = {3, 4, 5}: 1 of C(5, 2) = 10 splits, two-sided 0.2.
    assert rank_sum_test([1, 2], [3, 4, 5]).p_value == pytest.approx(0.2)


def test_rank_sum_drops_missing_values_and_reports_empty_or_tied_samples():
    assert rank_sum_test([1.0, None, float("nan"), 2.0], [3.0, 4.0, 5.0]).p_value == pytest.approx(0.2)
    empty = rank_sum_test([], [1.0, 2.0])
    assert empty.p_value is None and "empty" in empty.note and format_p(empty) == "n/a"
    tied = rank_sum_test([0, 0, 0], [0, 0])
    assert tied.p_value == 1.0


def test_large_samples_fall_back_to_a_flagged_monte_carlo(monkeypatch):
    monkeypatch.setattr(statistics, "MAX_EXACT_SPLITS", 100)
    monkeypatch.setattr(statistics, "MONTE_CARLO_RESAMPLES", 2000)
    result = rank_sum_test([1, 1, 2, 3, 4, 5], [2, 3, 3, 6, 7, 8])  # C(12, 6) = 924 > 100
    assert not result.exact and "Monte Carlo" in result.note and format_p(result).endswith("(MC)")
    assert result.p_value == pytest.approx(brute_force_rank_sum([1, 1, 2, 3, 4, 5], [2, 3, 3, 6, 7, 8]), abs=0.05)


def test_fisher_reproduces_the_paper_grasp_result():
    # Paper Sec. III-C: 9 of 10 grasps vs 0 of 10, p = 1.19e-4.
    result = fisher_test(9, 10, 0, 10)
    assert result.test == "fisher" and result.p_value == pytest.approx(1.19e-4, rel=5e-3)
    assert result.p_value == pytest.approx(2 * 10 / math.comb(20, 9), rel=1e-12)  # 2 x hypergeometric tail
    assert format_p(result) == "1.19e-04"
    # Reorientation: 8 of 10 completed vs 3 of 10.
    assert fisher_test(8, 10, 3, 10).p_value == pytest.approx(
        scipy.stats.fisher_exact([[8, 2], [3, 7]]).pvalue, rel=1e-12
    )


def test_fisher_validates_counts_and_binary_test_counts_booleans():
    with pytest.raises(ValueError, match="successes1"):
        fisher_test(11, 10, 0, 10)
    assert fisher_test(0, 0, 1, 2).p_value is None
    result = binary_test([True] * 9 + [False, None], [False] * 10)
    assert (result.n1, result.n2) == (10, 10) and result.p_value == pytest.approx(fisher_test(9, 10, 0, 10).p_value)


def test_p_values_are_formatted_like_the_paper():
    assert format_p(rank_sum_test(np.arange(10.0), np.arange(10.0) + 10)) == "1.08e-05"
    assert format_p(statistics.TestResult("rank_sum", 0.6041, 1.0, 10, 10)) == "0.604"
    assert format_p(None) == ""
