"""Predictive sampling (Howell et al. 2022, MJPC's and hydrax's simplest planner): the new
mean is the lowest-cost feasible candidate, the nominal included (row 0), so the plan
changes only when a sample beats it. The sampling std is the action space's two floors;
with no feasible candidate the mean is kept.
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
class PredictiveSamplingConfig(Config):
    """The explore share (no other knob: the floors set the noise)."""

    explore_fraction: float = 0.5

    def check(self) -> None:
        check_explore_fraction("PredictiveSamplingConfig", self.explore_fraction)


class PredictiveSampling(Optimizer):
    config: PredictiveSamplingConfig

    def update(
        self, state: SamplingState, samples: np.ndarray, costs: np.ndarray, feasible: np.ndarray | None = None
    ) -> SamplingState:
        candidates, scores, ok = checked_scores(self.num_samples, state.mean.shape, samples, costs, feasible)
        if not ok.any():
            return SamplingState(mean=state.mean.copy(), std=state.std.copy(), rng=state.rng)
        rows = np.flatnonzero(ok)
        best = rows[np.argmin(scores[rows])]  # argmin takes the first of ties: the lowest index
        return SamplingState(mean=candidates[best].copy(), std=state.std.copy(), rng=state.rng)
