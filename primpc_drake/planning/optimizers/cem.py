"""Cross-entropy method with two std floors (paper Sec. II-A, II-C): the default optimiser.

Each update refits mean and std to the ``num_elites`` lowest-cost *feasible* candidates.
With fewer feasible candidates than elites the fit uses those there are; with none, the
mean is kept and the std widened to the spread of what was tried (every nearby candidate
failed, so the next update must look at least as far). ``explore_fraction`` of the
random samples use the explore floor (hydrax's name for the same knob).
"""

import dataclasses

import numpy as np

from primpc_drake.core.config_checks import Config
from primpc_drake.planning.optimizers.base import (
    Optimizer,
    SamplingState,
    check_explore_fraction,
    checked_scores,
)


@dataclasses.dataclass
class CemConfig(Config):
    """Elites N_e (the paper's 10; at most N are used), the explore share, and
    ``mean_smoothing`` alpha in [0, 1): the new mean is alpha x the warm start + (1 -
    alpha) x the elites' mean (0, the paper's, refits outright). Where the cost barely
    separates the candidates the elites are a near-random draw and an outright refit
    moves the plan by their spread every update (docs/log/2026-12-18-arm-hand.md)."""

    num_elites: int = 10
    explore_fraction: float = 0.5
    mean_smoothing: float = 0.0

    def check(self) -> None:
        if isinstance(self.num_elites, bool) or int(self.num_elites) != self.num_elites or self.num_elites < 1:
            raise ValueError(f"CemConfig.num_elites must be an integer >= 1, got {self.num_elites!r}")
        check_explore_fraction("CemConfig", self.explore_fraction)
        alpha = self.mean_smoothing
        if isinstance(alpha, bool) or not isinstance(alpha, int | float) or not 0.0 <= alpha < 1.0:
            raise ValueError(f"CemConfig.mean_smoothing must be a number in [0, 1), got {alpha!r}")


class Cem(Optimizer):
    """CEM over the knots; ``min(num_elites, N)`` elites."""

    config: CemConfig

    def update(
        self, state: SamplingState, samples: np.ndarray, costs: np.ndarray, feasible: np.ndarray | None = None
    ) -> SamplingState:
        candidates, scores, ok = checked_scores(self.num_samples, state.mean.shape, samples, costs, feasible)
        candidates_ok = np.flatnonzero(ok)
        if candidates_ok.size == 0:
            spread = np.sqrt(np.mean((candidates - state.mean) ** 2, axis=0))
            return SamplingState(mean=state.mean.copy(), std=np.maximum(state.std, spread), rng=state.rng)
        # Stable sort: ties (equal costs) resolve by sample index, never by luck.
        order = np.argsort(scores[candidates_ok], kind="stable")
        elites = candidates[candidates_ok[order[: min(self.config.num_elites, self.num_samples)]]]
        alpha = self.config.mean_smoothing
        mean = alpha * state.mean + (1.0 - alpha) * elites.mean(axis=0)  # alpha 0: exactly the elites' mean
        return SamplingState(mean=mean, std=elites.std(axis=0), rng=state.rng)
