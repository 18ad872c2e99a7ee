"""Receding-horizon sampling planner: an optimiser over latent spline knots, rolled out in MuJoCo.

One :meth:`SamplingPlanner.update` (paper Sec. II-A):

1. ``task.update_reference(time, state)``.
2. Shift the current plan to start at ``time`` (:func:`shift_plan`): the warm start.
3. ``iterations`` times: the optimiser (``planning.optimizers``; CEM by default) samples
   N knot arrays around its mean (row 0 = the mean, two std floors), they are projected
   (``ActionSpace.project``: inside the latent box, and with a residual in the actuator
   range), interpolated to the rollout steps, decoded to commands, rolled out from the
   exact current state (with early termination if the task has a constraint) and
   scored, and the optimiser refits its distribution. A violating or diverged rollout
   costs ``failure_cost`` and never informs the fit.
4. The new plan is the optimiser's mean (as in the paper: the optimised mean is executed).

Robust rollouts (``ensemble``, ``planning.ensemble``): the N rollouts are spread over M
twins -- N / M candidates, each rolled out in every twin, scored by a risk measure and
infeasible if it violates in any twin.

Rollouts run at the model's own timestep: ``H_steps = round(horizon_s / timestep)``; the
command applied during step t is the plan at ``time + t * timestep``.

Determinism: all randomness comes from one generator seeded with ``config.seed`` at
:meth:`reset`, and each rollout runs sequentially on one MjData, so results are
identical for a given seed whatever the thread count.
"""

from __future__ import annotations

import copy
import dataclasses
import os
import time

import mujoco
import numpy as np

from primpc_drake.core.array_checks import as_finite_scalar, as_float_array
from primpc_drake.planning.action_spaces import ActionSpace
from primpc_drake.planning.ensemble import EnsembleEngine, TwinEnsemble, aggregate_costs
from primpc_drake.planning.optimizers import CemConfig, OptimizerConfig, SamplingState, make_optimizer
from primpc_drake.planning.plan import Plan, shift_plan
from primpc_drake.planning.rollout import FULLPHYSICS, RolloutEngine, RolloutResult
from primpc_drake.planning.spline import Interpolation, knot_times
from primpc_drake.planning.task import Task

__all__ = ["Plan", "PlannerConfig", "PlannerStats", "SamplingPlanner", "shift_plan"]


def _all_cpus() -> int:
    return os.cpu_count() or 1


@dataclasses.dataclass(frozen=True)
class PlannerConfig:
    """Planner settings; defaults are the paper's (H = 0.5 s, K = 6, N = 350, CEM with N_e = 10).

    ``num_samples`` rollouts per iteration, ``iterations`` refits per update;
    ``optimizer``: the config of one of ``planning.optimizers``; ``chunk_steps`` None uses
    the measured ``rollout.DEFAULT_CHUNK_SCHEDULE``; ``failure_cost`` is the cost reported
    for violating/diverged rollouts.
    """

    horizon_s: float = 0.5
    num_knots: int = 6
    interpolation: Interpolation = Interpolation.CUBIC
    num_samples: int = 350
    iterations: int = 1
    optimizer: OptimizerConfig = dataclasses.field(default_factory=CemConfig)
    failure_cost: float = 1e6
    nthread: int = dataclasses.field(default_factory=_all_cpus)
    chunk_steps: int | None = None
    seed: int = 0

    def __post_init__(self) -> None:
        knot_times(self.horizon_s, self.num_knots)  # validates both
        try:
            object.__setattr__(self, "interpolation", Interpolation(self.interpolation))
        except ValueError as exc:
            raise ValueError(
                f"PlannerConfig.interpolation must be one of {[i.value for i in Interpolation]}, "
                f"got {self.interpolation!r}"
            ) from exc
        make_optimizer(self.optimizer, self.num_samples)  # validates both
        if isinstance(self.iterations, bool) or int(self.iterations) != self.iterations or self.iterations < 1:
            raise ValueError(f"PlannerConfig.iterations must be an integer >= 1, got {self.iterations!r}")
        if not np.isfinite(self.failure_cost) or self.failure_cost <= 0:
            raise ValueError(f"PlannerConfig.failure_cost must be finite and > 0, got {self.failure_cost!r}")
        if int(self.nthread) != self.nthread or self.nthread < 1:
            raise ValueError(f"PlannerConfig.nthread must be an integer >= 1, got {self.nthread!r}")
        if self.chunk_steps is not None and (int(self.chunk_steps) != self.chunk_steps or self.chunk_steps < 1):
            raise ValueError(f"PlannerConfig.chunk_steps must be None or an integer >= 1, got {self.chunk_steps!r}")
        if int(self.seed) != self.seed:
            raise ValueError(f"PlannerConfig.seed must be an integer, got {self.seed!r}")


@dataclasses.dataclass(frozen=True, eq=False)
class PlannerSnapshot:
    """Everything an update depends on besides its inputs: the plan, the sampling
    distribution (mean, std and the generator's state) and the task's reference. Restoring
    one makes the next update exactly what it would have been (``SamplingMpc`` keeps it in
    its Context, so a cloned context plans on its own)."""

    plan: Plan
    mean: np.ndarray
    std: np.ndarray
    rng_state: dict
    task_state: object

    def __deepcopy__(self, memo: dict) -> PlannerSnapshot:
        return self  # immutable: arrays are copies owned by the snapshot


@dataclasses.dataclass(frozen=True)
class PlannerStats:
    """What one update did. Costs are those of the last iteration."""

    update_time_s: float  # wall time of the whole update, s
    steps_simulated: int  # MuJoCo steps taken, all iterations
    steps_budget: int  # N * H_steps * iterations: the steps without early termination
    num_violated: int  # rollouts (candidates, with twins) stopped by the constraint or divergence, last iteration
    num_diverged: int
    num_feasible: int  # candidates eligible for the fit (last iteration); 0: nothing to fit
    best_cost: float
    nominal_cost: float  # cost of row 0, the warm-started mean


class SamplingPlanner:
    """Primitive-informed sampling MPC core (Drake-free).

    Args:
      model: the MuJoCo twin; rollouts use its timestep.
      task: cost, optional constraint and reference update.
      action_space: latent -> command map; its control vector must match the model.
      config: see :class:`PlannerConfig`.
      ensemble: optional further twins and the risk measure (robust rollouts); the
        ``num_samples`` rollouts are then ``num_samples // M`` candidates in each of the
        M = 1 + len(ensemble.models) twins.
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        task: Task,
        action_space: ActionSpace,
        config: PlannerConfig = PlannerConfig(),
        ensemble: TwinEnsemble | None = None,
    ) -> None:
        if not isinstance(task, Task):
            raise ValueError(f"task must be a Task, got {type(task).__name__}")
        if not isinstance(action_space, ActionSpace):
            raise ValueError(f"action_space must be an ActionSpace, got {type(action_space).__name__}")
        ncontrol = mujoco.mj_stateSize(model, action_space.control_spec)
        if ncontrol != action_space.ncontrol:
            raise ValueError(
                f"action_space decodes {action_space.ncontrol} controls but the model takes {ncontrol} "
                f"for control_spec {action_space.control_spec} (nu={model.nu}, nmocap={model.nmocap})"
            )
        self._steps = round(config.horizon_s / model.opt.timestep)
        if self._steps < 1:
            raise ValueError(f"horizon_s={config.horizon_s} is shorter than the model timestep {model.opt.timestep}")
        self._model = model
        self._task = task
        self._space = action_space
        self._config = config
        self._knot_offsets_s = knot_times(config.horizon_s, config.num_knots)
        self._step_offsets_s = np.arange(self._steps) * model.opt.timestep
        self._ensemble = ensemble if ensemble is not None and ensemble.models else None
        if self._ensemble is None:
            self._engine = RolloutEngine(model, config.nthread, config.chunk_steps, FULLPHYSICS)
        else:
            models = [model, *self._ensemble.models]
            self._engine = EnsembleEngine(models, config.nthread, config.chunk_steps, FULLPHYSICS)
        self._plan: Plan | None = None
        self._optimizer = make_optimizer(config.optimizer, self._candidates(config.num_samples))
        self._dist: SamplingState | None = None
        self.last_stats: PlannerStats | None = None
        # Diagnostics of the last iteration (overwritten by every update).
        self.last_result: RolloutResult | None = None
        self.last_controls: np.ndarray | None = None
        self.last_costs: np.ndarray | None = None  # (N,) feasible costs, failure_cost elsewhere

    @property
    def config(self) -> PlannerConfig:
        return self._config

    @property
    def num_twins(self) -> int:
        """M: the twins each candidate is rolled out in (1 without an ensemble)."""
        return 1 if self._ensemble is None else 1 + len(self._ensemble.models)

    def _candidates(self, num_samples: int) -> int:
        """Candidates per iteration: all N rollouts, or N // M with M twins."""
        candidates = int(num_samples) // self.num_twins
        if candidates < 2:
            raise ValueError(
                f"num_samples={num_samples} leaves {candidates} candidate(s) per twin with "
                f"{self.num_twins} twins; need at least 2"
            )
        return candidates

    @property
    def horizon_steps(self) -> int:
        """Steps per rollout, ``round(horizon_s / timestep)``."""
        return self._steps

    @property
    def plan(self) -> Plan | None:
        """The current plan (None before :meth:`reset`)."""
        return self._plan

    def close(self) -> None:
        self._engine.close()

    def retune(self, *, num_samples: int | None = None, action_space: ActionSpace | None = None) -> None:
        """From the next :meth:`update` on, sample ``num_samples`` (N; CEM's elites stay as
        configured, at most N) and/or use ``action_space`` (e.g. the same space with other
        std floors: same latent size and control vector). The sampling distribution
        carries over."""
        if num_samples is not None:
            self._config = dataclasses.replace(self._config, num_samples=int(num_samples))
            self._optimizer = make_optimizer(self._config.optimizer, self._candidates(self._config.num_samples))
        if action_space is not None:
            old = self._space
            if (
                not isinstance(action_space, ActionSpace)
                or action_space.dim != old.dim
                or action_space.ncontrol != old.ncontrol
                or action_space.control_spec != old.control_spec
            ):
                raise ValueError(
                    "retune: the new action space must have the old one's latent size, control "
                    f"vector and control_spec (dim {old.dim}, ncontrol {old.ncontrol})"
                )
            self._space = action_space

    def __enter__(self) -> SamplingPlanner:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def reset(self, time_s: float, control: np.ndarray) -> Plan:
        """Start over from a plan that holds ``control`` (ncontrol,) -- or, in a rhythmic
        space, continues from it (``ActionSpace.continue_latent``); reseeds the sampler."""
        start = as_finite_scalar("time_s", time_s)
        latent = self._space.latent_from_control(as_float_array("control", control, (self._space.ncontrol,)))
        knots = self._space.continue_latent(latent, self._knot_offsets_s)
        self._plan = Plan(start, start + self._knot_offsets_s, knots, self._config.interpolation, self._space)
        # Zero std: until a fit exists, the sampling spread is exactly the two floors.
        self._dist = SamplingState(mean=knots, std=np.zeros_like(knots), rng=np.random.default_rng(self._config.seed))
        return self._plan

    def snapshot(self) -> PlannerSnapshot:
        """The state the next :meth:`update` starts from (see :class:`PlannerSnapshot`)."""
        if self._plan is None or self._dist is None:
            raise RuntimeError("SamplingPlanner.snapshot called before reset()")
        mean, std = self._dist.mean.copy(), self._dist.std.copy()
        mean.flags.writeable = std.flags.writeable = False
        return PlannerSnapshot(
            self._plan, mean, std, copy.deepcopy(self._dist.rng.bit_generator.state), self._task.reference_state()
        )

    def restore(self, snapshot: PlannerSnapshot) -> None:
        """Continue from ``snapshot`` (taken from this planner or one configured alike)."""
        rng = self._dist.rng if self._dist is not None else np.random.default_rng(self._config.seed)
        rng.bit_generator.state = copy.deepcopy(snapshot.rng_state)
        self._dist = SamplingState(mean=snapshot.mean.copy(), std=snapshot.std.copy(), rng=rng)
        self._plan = snapshot.plan
        self._task.set_reference_state(snapshot.task_state)

    def update(self, time_s: float, state: np.ndarray) -> Plan:
        """One receding-horizon update from the measured full-physics ``state`` at ``time_s``."""
        started = time.perf_counter()
        if self._plan is None or self._dist is None:
            raise RuntimeError("SamplingPlanner.update called before reset()")
        now = as_finite_scalar("time_s", time_s)
        if now < self._plan.start_time_s:
            raise ValueError(f"time_s={now} is earlier than the current plan's start {self._plan.start_time_s}")
        x0 = as_float_array("state", state, (self._engine.nstate_initial,))
        cfg, space, task = self._config, self._space, self._task

        task.update_reference(now, x0)
        warm = shift_plan(self._plan, now, cfg.horizon_s, cfg.num_knots)
        dist = SamplingState(mean=warm.knots, std=self._dist.std, rng=self._dist.rng)
        constraint = task.constraint if task.has_constraint else None
        explore, refine = space.floors()
        correlation = space.knot_correlation()
        simulated = 0
        optimizer = self._optimizer
        for _ in range(cfg.iterations):
            samples = optimizer.sample(dist, explore, refine, correlation)
            samples = space.project(samples)
            latent = space.interpolate(samples, self._knot_offsets_s, self._step_offsets_s, cfg.interpolation)
            controls = np.ascontiguousarray(task.rollout_controls(space.decode(latent), x0))
            if self._ensemble is None:
                result = self._engine.run(x0, controls, space.control_spec, constraint)
                simulated += result.steps_simulated
                costs = self._costs(result, controls)
                feasible = ~result.violated & np.isfinite(costs)
                costs = np.where(feasible, costs, cfg.failure_cost)
                violated = int(result.violated.sum())
            else:
                results = self._engine.run(x0, controls, space.control_spec, constraint)
                simulated += sum(r.steps_simulated for r in results)
                per_twin = np.stack([self._costs(r, controls) for r in results])
                per_twin_feasible = np.stack([~r.violated for r in results]) & np.isfinite(per_twin)
                ensemble = self._ensemble
                costs, feasible = aggregate_costs(
                    per_twin, per_twin_feasible, ensemble.risk, ensemble.cvar_fraction, cfg.failure_cost
                )
                result = results[0]
                violated = int(np.stack([r.violated for r in results]).any(axis=0).sum())
            dist = optimizer.update(dist, samples, costs, feasible)

        self._dist = dist
        self._plan = Plan(now, now + self._knot_offsets_s, dist.mean, cfg.interpolation, space)
        self.last_result, self.last_controls, self.last_costs = result, controls, costs
        self.last_stats = PlannerStats(
            update_time_s=time.perf_counter() - started,
            steps_simulated=simulated,
            steps_budget=len(samples) * self.num_twins * self._steps * cfg.iterations,
            num_violated=violated,
            num_diverged=int(result.diverged.sum()),
            num_feasible=int(feasible.sum()),
            best_cost=float(costs.min()),
            nominal_cost=float(costs[0]),
        )
        return self._plan

    def _costs(self, result: RolloutResult, controls: np.ndarray) -> np.ndarray:
        costs = np.asarray(self._task.running_cost(result.state, result.sensordata, controls), dtype=np.float64)
        if costs.shape != (len(controls),):
            raise ValueError(
                f"{type(self._task).__name__}.running_cost must return shape ({len(controls)},), got {costs.shape}"
            )
        return costs
