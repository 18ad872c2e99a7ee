"""The paper's trial-level tests (Sec. III-A), from scipy.

* Scalar and count outcomes (per-trial success ratio, per-trial median turn speed, drops
  per trial, heading RMSE, ...): two-sided exact Wilcoxon rank-sum permutation test.
  ``scipy.stats.permutation_test`` with ``permutation_type='independent'`` and
  ``n_resamples=np.inf`` enumerates all C(n + m, n) splits of the pooled trials, the
  statistic being the Mann-Whitney U of the pooled mid-ranks. Why not
  ``mannwhitneyu(method='exact')``: its exact null distribution assumes no ties, and
  these outcomes are heavily tied (every trial of "Ours" at success ratio 1.0, drop
  counts of 0); permuting mid-ranks gives the exact conditional null with ties.
  Two-sided p is scipy's: twice the smaller one-sided p, clipped to 1 (for equal group
  sizes the null is symmetric, so this is P(|U - E U| >= |u - E U|)). Without ties the
  enumeration is replaced by ``mannwhitneyu(method='exact')``, the same exact null in
  closed form (tests check the two agree), because enumerating 10 vs 10 takes ~1 s.
  scipy's permutation test refuses a group of one trial; there the n splits are
  enumerated here, with the same two-sided rule.
* Binary outcomes (grasp success, sequence completed): two-sided Fisher exact test,
  ``scipy.stats.fisher_exact``.

Above ``MAX_EXACT_SPLITS`` splits (e.g. 15 vs 15 trials: 1.6e8) exact enumeration is too
slow; the test then draws ``MONTE_CARLO_RESAMPLES`` random splits (seeded) and says so
(``exact=False``), rather than hanging.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence

import numpy as np
import scipy.stats

MAX_EXACT_SPLITS = 2_000_000
MONTE_CARLO_RESAMPLES = 199_999


@dataclasses.dataclass(frozen=True)
class TestResult:
    """One two-sample test. ``p_value`` is None when a sample is empty (``note`` says why)."""

    test: str  # "rank_sum" | "fisher"
    p_value: float | None
    statistic: float | None  # Mann-Whitney U of the first sample | Fisher's odds ratio
    n1: int
    n2: int
    exact: bool = True
    note: str = ""

    __test__ = False  # not a pytest test class despite the name


def _finite(values: Sequence[float], name: str) -> np.ndarray:
    array = np.asarray([float(v) for v in values if v is not None], dtype=float)
    array = array[np.isfinite(array)]
    if array.ndim != 1:
        raise ValueError(f"{name} must be a 1-D sequence of numbers")
    return array


def rank_sum_test(x: Sequence[float], y: Sequence[float], seed: int = 0) -> TestResult:
    """Two-sided exact Wilcoxon rank-sum permutation test of samples ``x`` vs ``y``.

    None / NaN entries are dropped (a trial that has no value for this outcome, e.g. no
    successful turn, contributes nothing).
    """
    a, b = _finite(x, "x"), _finite(y, "y")
    if a.size == 0 or b.size == 0:
        return TestResult("rank_sum", None, None, int(a.size), int(b.size), True, "a sample is empty")
    ranks = scipy.stats.rankdata(np.concatenate([a, b]))  # mid-ranks: ties share their mean rank
    ra, rb = ranks[: a.size], ranks[a.size :]
    offset = a.size * (a.size + 1) / 2.0

    def u_statistic(first, second, axis=-1):  # noqa: ARG001 -- second is implied by first
        return np.sum(first, axis=axis) - offset

    observed = float(u_statistic(ra, rb))
    if np.all(ranks == ranks[0]):
        return TestResult("rank_sum", 1.0, observed, int(a.size), int(b.size), True, "all values tied")
    splits = math.comb(a.size + b.size, a.size)
    exact = splits <= MAX_EXACT_SPLITS
    if exact and np.unique(ranks).size == ranks.size:
        # Without ties the exact null of U is the classic one, which mannwhitneyu
        # computes in closed form (same p as the enumeration, milliseconds not seconds).
        result = scipy.stats.mannwhitneyu(a, b, alternative="two-sided", method="exact")
        return TestResult("rank_sum", float(result.pvalue), observed, int(a.size), int(b.size), True)
    if min(a.size, b.size) == 1:  # ties, and a single trial in one group
        # The n splits put one pooled rank in the single group; U of ``a`` for each.
        null = ranks - offset if a.size == 1 else np.sum(ranks) - ranks - offset
        tolerance = 1e-9 * max(1.0, abs(observed))
        less, greater = np.mean(null <= observed + tolerance), np.mean(null >= observed - tolerance)
        p_value = float(min(1.0, 2.0 * min(less, greater)))
        return TestResult("rank_sum", p_value, observed, int(a.size), int(b.size), True)
    result = scipy.stats.permutation_test(
        (ra, rb),
        u_statistic,
        permutation_type="independent",
        vectorized=True,
        alternative="two-sided",
        n_resamples=np.inf if exact else MONTE_CARLO_RESAMPLES,
        rng=np.random.default_rng(seed),
    )
    note = "" if exact else f"Monte Carlo over {MONTE_CARLO_RESAMPLES} of {splits:.3g} splits"
    return TestResult("rank_sum", float(result.pvalue), observed, int(a.size), int(b.size), exact, note)


def fisher_test(successes1: int, n1: int, successes2: int, n2: int) -> TestResult:
    """Two-sided Fisher exact test of ``successes1 / n1`` vs ``successes2 / n2``."""
    for name, k, n in (("1", successes1, n1), ("2", successes2, n2)):
        if not (isinstance(k, int | np.integer) and isinstance(n, int | np.integer) and 0 <= k <= n):
            raise ValueError(f"fisher_test: successes{name}={k!r} must be an integer in [0, n{name}={n!r}]")
    if n1 == 0 or n2 == 0:
        return TestResult("fisher", None, None, int(n1), int(n2), True, "a sample is empty")
    table = [[successes1, n1 - successes1], [successes2, n2 - successes2]]
    result = scipy.stats.fisher_exact(table, alternative="two-sided")
    return TestResult("fisher", float(result.pvalue), float(result.statistic), int(n1), int(n2))


def binary_test(x: Sequence[bool | None], y: Sequence[bool | None]) -> TestResult:
    """Fisher exact test of two samples of booleans (None entries dropped)."""
    a = [bool(v) for v in x if v is not None]
    b = [bool(v) for v in y if v is not None]
    return fisher_test(sum(a), len(a), sum(b), len(b))


def format_p(result: TestResult | None) -> str:
    """``p`` as the paper writes it: 3 significant digits, scientific below 1e-3."""
    if result is None:
        return ""
    if result.p_value is None:
        return "n/a"
    p = result.p_value
    text = f"{p:.3g}" if p >= 1e-3 else f"{p:.2e}"
    return text if result.exact else text + " (MC)"
