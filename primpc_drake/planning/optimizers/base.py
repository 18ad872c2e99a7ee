"""The optimiser interface of the sampling planner (the shape of hydrax's and judo's).

An optimiser keeps a sampling distribution over the (K, dim) knot array -- a mean, a
per-entry std and the generator (:class:`SamplingState`) -- and, once per iteration of a
planner update, (1) draws N candidates around it and (2) refits it to their costs. The
planner does everything else (warm start, projection, rollouts, costs, feasibility) and
executes the mean. So an optimiser is one file: its config dataclass and one
:class:`Optimizer` subclass, plus a line in ``optimizers/__init__.py``.

All three shipped optimisers draw with :func:`two_floor_samples`: row 0 is the mean itself
(the nominal plan is always evaluated), then an *explore* and a *refine* group whose std
is at least the action space's two floors (paper Sec. II-C).
"""

from __future__ import annotations

import abc
import dataclasses

import numpy as np

from primpc_drake.core.array_checks import as_float_array


@dataclasses.dataclass
class SamplingState:
    """(K, dim) mean and std of the sampling distribution, and its generator (the only
    source of randomness of a planner: a fixed seed gives a fixed sequence of samples)."""

    mean: np.ndarray
    std: np.ndarray
    rng: np.random.Generator

    def __post_init__(self) -> None:
        self.mean = np.array(as_float_array("SamplingState.mean", self.mean, (None, None)))
        self.std = np.array(as_float_array("SamplingState.std", self.std, self.mean.shape))
        if np.any(self.std < 0.0):
            raise ValueError("SamplingState.std must be >= 0")
        if not isinstance(self.rng, np.random.Generator):
            raise ValueError(f"SamplingState.rng must be a numpy Generator, got {type(self.rng).__name__}")


def check_explore_fraction(owner: str, value: float) -> None:
    if isinstance(value, bool) or not isinstance(value, int | float) or not 0.0 <= float(value) <= 1.0:
        raise ValueError(f"{owner}.explore_fraction must be in [0, 1], got {value!r}")


def sample_groups(num_samples: int, explore_fraction: float) -> tuple[slice, slice]:
    """Row slices (explore, refine) of :func:`two_floor_samples`; row 0 is the mean."""
    num_explore = int(round(explore_fraction * (num_samples - 1)))
    return slice(1, 1 + num_explore), slice(1 + num_explore, num_samples)


def two_floor_samples(
    state: SamplingState,
    num_samples: int,
    explore_fraction: float,
    floors_explore: np.ndarray,
    floors_refine: np.ndarray,
    knot_correlation: np.ndarray | None = None,
) -> np.ndarray:
    """(N, K, dim) candidates: row 0 = mean, then ``mean + max(std, floor) * noise`` with the
    explore floor for ``explore_fraction`` of the other rows and the refine floor for the
    rest. Floors are (dim,) per latent dimension (the action space's ``floors()``).

    ``knot_correlation`` rho (dim,) in [0, 1) makes each dimension's unit noise an AR(1)
    sequence over the knots, ``n_k = rho n_(k-1) + sqrt(1 - rho^2) e_k``: the same
    per-knot std, but a candidate's knots move together (smooth candidates, as iCEM's
    coloured noise), so the elites' mean is smooth where the cost cannot tell knots apart.
    All zeros (the default) draws exactly the independent noise."""
    num_knots, dim = state.mean.shape
    explore = as_float_array("floors_explore", floors_explore, (dim,))
    refine = as_float_array("floors_refine", floors_refine, (dim,))
    explore_rows, refine_rows = sample_groups(num_samples, explore_fraction)
    noise = state.rng.standard_normal((num_samples - 1, num_knots, dim))
    if knot_correlation is not None:
        rho = as_float_array("knot_correlation", knot_correlation, (dim,))
        if not np.all((rho >= 0.0) & (rho < 1.0)):
            raise ValueError(f"knot_correlation must lie in [0, 1), got {rho}")
        if np.any(rho > 0.0):
            innovation = np.sqrt(1.0 - rho**2)
            for k in range(1, num_knots):
                noise[:, k] = rho * noise[:, k - 1] + innovation * noise[:, k]
    std = np.empty_like(noise)
    std[explore_rows.start - 1 : explore_rows.stop - 1] = np.maximum(state.std, explore)
    std[refine_rows.start - 1 :] = np.maximum(state.std, refine)
    samples = np.empty((num_samples, num_knots, dim))
    samples[0] = state.mean
    samples[1:] = state.mean + std * noise
    return samples


def checked_scores(
    num_samples: int, mean_shape: tuple[int, ...], samples: np.ndarray, costs: np.ndarray, feasible: np.ndarray | None
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(samples, costs, eligible): the candidates and costs checked against their shapes,
    and the rows that may inform the fit: finite cost and not flagged infeasible."""
    candidates = as_float_array("samples", samples, (num_samples, *mean_shape))
    scores = as_float_array("costs", costs, (num_samples,), finite=False)
    ok = np.isfinite(scores)
    if feasible is not None:
        mask = np.asarray(feasible)
        if mask.shape != (num_samples,) or mask.dtype != bool:
            raise ValueError(f"feasible must be a bool array of shape ({num_samples},), got {mask.dtype} {mask.shape}")
        ok &= mask
    return candidates, scores, ok


class Optimizer(abc.ABC):
    """Draws ``num_samples`` candidates around a :class:`SamplingState` and refits it.

    Subclasses take their config dataclass and N; the planner calls :meth:`sample`, rolls
    the (projected) candidates out, then :meth:`update` with their costs and feasibility.
    Infeasible candidates (non-finite cost, or flagged, e.g. a violated rollout
    constraint) must never inform the new mean.
    """

    def __init__(self, config: object, num_samples: int) -> None:
        if isinstance(num_samples, bool) or int(num_samples) != num_samples or num_samples < 2:
            raise ValueError(f"{type(self).__name__}: num_samples must be an integer >= 2, got {num_samples!r}")
        self.config = config
        self.num_samples = int(num_samples)

    def sample(
        self,
        state: SamplingState,
        floors_explore: np.ndarray,
        floors_refine: np.ndarray,
        knot_correlation: np.ndarray | None = None,
    ) -> np.ndarray:
        """(N, K, dim) candidates; row 0 must be ``state.mean``. Default: the two-floor
        sampler with the config's ``explore_fraction`` and the action space's knot
        correlation (all three shipped optimisers)."""
        return two_floor_samples(
            state, self.num_samples, self.config.explore_fraction, floors_explore, floors_refine, knot_correlation
        )

    @abc.abstractmethod
    def update(
        self, state: SamplingState, samples: np.ndarray, costs: np.ndarray, feasible: np.ndarray | None = None
    ) -> SamplingState:
        """The refitted state (sharing ``state.rng``) from the candidates' (N,) costs."""
