"""A plan: latent knots at absolute times plus the action space that decodes them.

Plans are immutable values, so the 333 Hz command source can hold one and swap to the
next atomically: it only ever calls :meth:`Plan.command`. Outside the knot span a plan
holds its end values, so a late replacement keeps commanding the last knot rather than
extrapolating.

Receding horizon (:func:`shift_plan`): the next update starts from the previous plan
re-expressed at knot times spread over the horizon starting at the new "now" --
evaluate the old latent spline there, and beyond its span let the action space continue
it (``ActionSpace.continue_latent``: a hold, or a gait phase that keeps moving).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from primpc_drake.core.array_checks import (
    as_finite_scalar,
    as_float_array,
    check_increasing,
    frozen_copy,
)
from primpc_drake.planning.action_spaces import ActionSpace
from primpc_drake.planning.spline import Interpolation, knot_times


@dataclasses.dataclass(frozen=True, eq=False)
class Plan:
    """Latent spline starting at ``start_time_s`` (equality is identity: holds arrays).

    Attributes:
      start_time_s: plan clock time (s) the plan was made for.
      knot_times_s: (K,) absolute knot times, s, strictly increasing.
      knots: (K, dim) latent knots of ``action_space``.
      interpolation: how the latent is read between knots.
      action_space: decodes latent -> command (clamped to the actuator ranges).
    """

    start_time_s: float
    knot_times_s: np.ndarray
    knots: np.ndarray
    interpolation: Interpolation
    action_space: ActionSpace

    def __post_init__(self) -> None:
        if not isinstance(self.action_space, ActionSpace):
            raise ValueError(f"Plan.action_space must be an ActionSpace, got {type(self.action_space).__name__}")
        start = as_finite_scalar("Plan.start_time_s", self.start_time_s)
        times = as_float_array("Plan.knot_times_s", self.knot_times_s, (None,))
        check_increasing("Plan.knot_times_s", times)
        knots = as_float_array("Plan.knots", self.knots, (times.size, self.action_space.dim))
        object.__setattr__(self, "start_time_s", start)
        object.__setattr__(self, "knot_times_s", frozen_copy(times))
        object.__setattr__(self, "knots", frozen_copy(knots))
        object.__setattr__(self, "interpolation", Interpolation(self.interpolation))

    @property
    def end_time_s(self) -> float:
        """Time of the last knot, s."""
        return float(self.knot_times_s[-1])

    def latent(self, times_s: np.ndarray) -> np.ndarray:
        """(T, dim) latent trajectory at absolute ``times_s`` (T,)."""
        times = as_float_array("times_s", times_s, (None,))
        return self.action_space.interpolate(self.knots, self.knot_times_s, times, self.interpolation)

    def controls(self, times_s: np.ndarray) -> np.ndarray:
        """(T, ncontrol) decoded commands at absolute ``times_s`` (T,), within range."""
        return self.action_space.decode(self.latent(times_s))

    def command(self, time_s: float) -> np.ndarray:
        """(ncontrol,) command at one absolute time, s."""
        return self.controls(np.array([as_finite_scalar("time_s", time_s)]))[0]


def shift_plan(plan: Plan, new_start_time_s: float, horizon_s: float, num_knots: int) -> Plan:
    """``plan`` re-expressed with ``num_knots`` knots over ``[new_start, new_start + horizon]``.

    Exact wherever the new knots' spline reproduces the old one (e.g. shifting by whole
    knot intervals with zero/linear interpolation, or any shift of a cubic-polynomial
    latent under cubic interpolation); beyond the old span the action space continues
    the old end (``ActionSpace.continue_latent``; by default a hold).
    """
    start = as_finite_scalar("new_start_time_s", new_start_time_s)
    times = start + knot_times(horizon_s, num_knots)
    knots = plan.latent(times)
    beyond = times > plan.end_time_s
    if beyond.any():
        knots[beyond] = plan.action_space.continue_latent(plan.knots[-1], times[beyond] - plan.end_time_s)
    return Plan(
        start_time_s=start,
        knot_times_s=times,
        knots=knots,
        interpolation=plan.interpolation,
        action_space=plan.action_space,
    )
