"""Model-predictive path integral (MPPI): the new mean is the cost-weighted average of the
feasible candidates, ``w_i ~ exp(-(c_i - c_min) / (temperature * (c_max - c_min)))``.

The costs are normalised by their spread over the feasible candidates, so ``temperature``
is unitless and means the same in every task (at 0.1 a candidate whose cost is a tenth
of the spread above the best weighs e^-1 of the best). The sampling std is the action
space's two floors (the distribution's std stays zero), as MPPI samples with a fixed
noise; with no feasible candidate the mean is kept.
"""

import dataclasses
import math

import numpy as np

from primpc_drake.core.config_checks import Config
from primpc_drake.planning.optimizers.base import (
    Optimizer,
    SamplingState,
    check_explore_fraction,
    checked_scores,
)


@dataclasses.dataclass
class MppiConfig(Config):
    """``temperature`` (> 0, unitless, see the module docstring) and the explore share."""

    temperature: float = 0.1
    explore_fraction: float = 0.5

    def check(self) -> None:
        if (
            isinstance(self.temperature, bool)
            or not isinstance(self.temperature, int | float)
            or not (math.isfinite(self.temperature) and self.temperature > 0)
        ):
            raise ValueError(f"MppiConfig.temperature must be a finite number > 0, got {self.temperature!r}")
        check_explore_fraction("MppiConfig", self.explore_fraction)


class Mppi(Optimizer):
    config: MppiConfig

    def update(
        self, state: SamplingState, samples: np.ndarray, costs: np.ndarray, feasible: np.ndarray | None = None
    ) -> SamplingState:
        candidates, scores, ok = checked_scores(self.num_samples, state.mean.shape, samples, costs, feasible)
        if not ok.any():
            return SamplingState(mean=state.mean.copy(), std=state.std.copy(), rng=state.rng)
        good = scores[ok]
        spread = good.max() - good.min()
        z = (good - good.min()) / spread if spread > 0 else np.zeros_like(good)
        weights = np.exp(-z / self.config.temperature)
        weights /= weights.sum()
        mean = np.tensordot(weights, candidates[ok], axes=1)
        return SamplingState(mean=mean, std=state.std.copy(), rng=state.rng)
