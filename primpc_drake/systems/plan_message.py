"""The value on the ``plan`` ports: an immutable plan plus when and how it was made.

Drake copies abstract state and output values with ``copy.deepcopy``; a
:class:`PlanMessage` is immutable (its :class:`~primpc_drake.planning.plan.Plan` holds
read-only arrays), so its copies are the object itself and a 3 ms command tick or a
state copy never pays for duplicating knots or the action space's primitive basis.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from primpc_drake.planning.action_spaces import ActionSpace
from primpc_drake.planning.plan import Plan
from primpc_drake.planning.spline import Interpolation

# Layout of the ``plan_info`` vector port (one row per logged sample).
PLAN_INFO_FIELDS = ("index", "state_time_s", "release_time_s", "compute_wall_s", "best_cost")


@dataclasses.dataclass(frozen=True, eq=False)
class PlanMessage:
    """A published plan.

    Attributes:
      plan: knots, absolute knot times (start = ``state_time_s``), action-space decoder.
      index: 0 for the initial hold plan, then 1, 2, ... in publishing order.
      state_time_s: time of the state estimate the plan was computed from, s.
      release_time_s: time from which the plan is in effect, s (simulated timing:
        ``state_time_s + latency``; real-time: when the worker's result was picked up).
      compute_wall_s: wall-clock seconds the planner took (nan for a plan not computed).
      best_cost: lowest rollout cost of the update (nan for a plan not computed).
    """

    plan: Plan
    index: int
    state_time_s: float
    release_time_s: float
    compute_wall_s: float = math.nan
    best_cost: float = math.nan

    def __deepcopy__(self, memo: dict) -> PlanMessage:
        return self

    def __copy__(self) -> PlanMessage:
        return self

    def info(self) -> np.ndarray:
        """The ``plan_info`` vector, fields in :data:`PLAN_INFO_FIELDS` order."""
        return np.array([self.index, self.state_time_s, self.release_time_s, self.compute_wall_s, self.best_cost])


def hold_plan(action_space: ActionSpace, control: np.ndarray, start_time_s: float, duration_s: float) -> Plan:
    """A plan that commands ``control`` (nearest expressible) from ``start_time_s`` for
    ``duration_s`` seconds: two equal knots, zero-order hold."""
    latent = action_space.latent_from_control(np.asarray(control, dtype=float))
    times = np.array([start_time_s, start_time_s + duration_s])
    return Plan(start_time_s, times, np.tile(latent, (2, 1)), Interpolation.ZERO, action_space)
