"""Robust rollouts: every candidate rolled out in several twins, scored by a risk measure.

A twin is a guess about the world; a plan that only works if the guess is right is
brittle. With an ensemble of M twins (the nominal one and M - 1 with the object's
friction, mass or size drawn within stated ranges), the planner samples N / M candidates
per iteration and rolls each out in every twin: the same N rollouts, spread over M
worlds. A candidate's cost across twins is reduced by the risk measure -- ``mean``
(expected cost), ``worst`` (the most pessimistic twin) or ``cvar`` (the mean of the
worst ``cvar_fraction`` of twins) -- and a candidate that violates the constraint in any
twin is infeasible: it never becomes an elite (hydrax's randomised-model rollouts, with
the constraint rule of this planner).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence

import mujoco
import numpy as np

from primpc_drake.planning.rollout import Constraint, RolloutEngine, RolloutResult

RISKS = ("mean", "worst", "cvar")


def check_risk(owner: str, risk: object, cvar_fraction: object) -> None:
    """``risk`` is one of :data:`RISKS` and ``cvar_fraction`` in (0, 1]."""
    if risk not in RISKS:
        raise ValueError(f"{owner}.risk must be one of {list(RISKS)}, got {risk!r}")
    if isinstance(cvar_fraction, bool) or not isinstance(cvar_fraction, int | float) or not 0.0 < cvar_fraction <= 1.0:
        raise ValueError(f"{owner}.cvar_fraction must be in (0, 1], got {cvar_fraction!r}")


@dataclasses.dataclass(frozen=True, eq=False)
class TwinEnsemble:
    """The twins besides the nominal one, and how a candidate's costs across all of them
    are reduced (``risk``: one of :data:`RISKS`; ``cvar_fraction``: the worst share of
    twins ``cvar`` averages)."""

    models: tuple[mujoco.MjModel, ...]
    risk: str = "mean"
    cvar_fraction: float = 0.25

    def __post_init__(self) -> None:
        check_risk("TwinEnsemble", self.risk, self.cvar_fraction)
        object.__setattr__(self, "models", tuple(self.models))
        for i, model in enumerate(self.models):
            if not isinstance(model, mujoco.MjModel):
                raise ValueError(f"TwinEnsemble.models[{i}] must be a mujoco.MjModel, got {type(model).__name__}")


def aggregate_costs(
    costs: np.ndarray, feasible: np.ndarray, risk: str, cvar_fraction: float, failure_cost: float
) -> tuple[np.ndarray, np.ndarray]:
    """Per-twin costs (M, n) and feasibility (M, n) -> one cost (n,) and feasibility (n,).

    Infeasible entries count as ``failure_cost`` in the reduction; a candidate is feasible
    only if it is feasible in every twin."""
    costs = np.where(feasible, costs, failure_cost)
    if risk == "mean":
        reduced = costs.mean(axis=0)
    elif risk == "worst":
        reduced = costs.max(axis=0)
    elif risk == "cvar":
        worst = max(1, math.ceil(cvar_fraction * costs.shape[0]))
        reduced = np.sort(costs, axis=0)[-worst:].mean(axis=0)
    else:
        raise ValueError(f"risk must be one of {list(RISKS)}, got {risk!r}")
    all_feasible = feasible.all(axis=0)
    return np.where(all_feasible, reduced, failure_cost), all_feasible


class EnsembleEngine:
    """One :class:`RolloutEngine` per twin; :meth:`run` rolls the same controls out in each.

    The twins must share the nominal twin's state and control layout (same bodies,
    joints, actuators, sensors): they differ in parameters only.
    """

    def __init__(
        self, models: Sequence[mujoco.MjModel], nthread: int, chunk_steps: int | None, state_spec: int
    ) -> None:
        if len(models) < 2:
            raise ValueError(f"an ensemble needs at least 2 twins, got {len(models)}")
        first = models[0]
        for i, model in enumerate(models[1:], start=1):
            sizes = (model.nq, model.nv, model.nu, model.nmocap, model.nsensordata)
            if sizes != (first.nq, first.nv, first.nu, first.nmocap, first.nsensordata):
                raise ValueError(
                    f"twin {i} of the ensemble differs in layout from twin 0 (nq, nv, nu, nmocap, "
                    f"nsensordata = {sizes} vs {(first.nq, first.nv, first.nu, first.nmocap, first.nsensordata)})"
                )
        self._engines = [RolloutEngine(m, nthread, chunk_steps, state_spec) for m in models]

    @property
    def size(self) -> int:
        return len(self._engines)

    @property
    def nstate_initial(self) -> int:
        return self._engines[0].nstate_initial

    def run(
        self, initial_state: np.ndarray, controls: np.ndarray, control_spec: int, constraint: Constraint | None
    ) -> list[RolloutResult]:
        return [engine.run(initial_state, controls, control_spec, constraint) for engine in self._engines]

    def close(self) -> None:
        for engine in self._engines:
            engine.close()
