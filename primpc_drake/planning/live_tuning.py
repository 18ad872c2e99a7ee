"""A planner that can be retuned while it runs: N, cost weights and std floors.

A GUI (the Meshcat live view, ``systems/live_view.py``) runs on the simulation thread;
the planner may update on a worker thread (``realtime`` timing). They share only this
wrapper's lock: the GUI hands it a complete, already validated :class:`Retune`
(:meth:`TunablePlanner.request`; the newest one wins), and the start of the next
:meth:`TunablePlanner.update` applies it -- never half-way through an update. Each update
records what it ran with, read back from the planner and the task themselves
(:attr:`TunablePlanner.history`), and the object path of its best rollout
(:meth:`TunablePlanner.prediction`), which the view draws. Drake-free, like the planner.
"""

from __future__ import annotations

import dataclasses
import math
import threading
from collections.abc import Mapping

import numpy as np

from primpc_drake.planning.action_spaces import ActionSpace
from primpc_drake.planning.rollout import FULLPHYSICS, state_slices


@dataclasses.dataclass(frozen=True)
class Retune:
    """Everything an update needs to run with new knob values.

    ``values``: knob name -> value (``num_samples`` and task option names), as shown;
    ``num_samples``: N; ``task_config``: replaces ``task.config`` (the cost weights);
    ``action_space``: replaces the planner's space (the std floors)."""

    values: Mapping[str, float]
    num_samples: int
    task_config: object | None = None
    action_space: ActionSpace | None = None


@dataclasses.dataclass(frozen=True)
class UpdateRecord:
    """One planner update: its time (s) and what it used, read back after it ran."""

    time_s: float
    num_samples: int
    task_config: object | None
    action_space: ActionSpace
    values: Mapping[str, float]


@dataclasses.dataclass(frozen=True)
class Prediction:
    """The best rollout of one update: object positions (T + 1, 3) m from the state it
    planned from to the horizon's end, the object's final quaternion (wxyz) and its cost."""

    time_s: float
    object_position_m: np.ndarray
    final_quat_wxyz: np.ndarray
    cost: float


class TunablePlanner:
    """Wraps a ``SamplingPlanner`` (anything with ``reset``/``update``/``retune``/
    ``last_stats``/``last_result``/``last_costs``/``close``) for live retuning.

    Args:
      planner: the planner; its ``task`` is ``task`` (the weights are ``task.config``).
      task: the task the planner optimises.
      values: the knob values it starts with (recorded with each update).
      model: the twin, for the state layout; ``object_qpos_address``: first qpos index
        of the object's free joint (None: no prediction is kept).
    """

    def __init__(
        self, planner, task, values: Mapping[str, float], model=None, object_qpos_address: int | None = None
    ) -> None:
        self._planner = planner
        self._task = task
        self._lock = threading.Lock()
        self._pending: Retune | None = None
        self._values = dict(values)
        self._history: list[UpdateRecord] = []
        self._prediction: Prediction | None = None
        self._object_columns = None
        if object_qpos_address is not None:
            qpos = state_slices(model, FULLPHYSICS)["qpos"]
            self._object_columns = qpos.start + int(object_qpos_address)

    # -- GUI side (any thread) ------------------------------------------------------------
    def request(self, retune: Retune) -> None:
        """Use ``retune`` from the next update on (replacing a request not yet applied)."""
        if not isinstance(retune, Retune):
            raise ValueError(f"request needs a Retune, got {type(retune).__name__}")
        with self._lock:
            self._pending = retune

    @property
    def history(self) -> list[UpdateRecord]:
        """Every update so far, oldest first (a copy)."""
        with self._lock:
            return list(self._history)

    @property
    def values(self) -> dict[str, float]:
        """The knob values of the latest update (the initial ones before any)."""
        with self._lock:
            return dict(self._values)

    def prediction(self) -> Prediction | None:
        with self._lock:
            return self._prediction

    # -- planner side -----------------------------------------------------------------------
    @property
    def inner(self):
        return self._planner

    @property
    def last_stats(self):
        return self._planner.last_stats

    @property
    def config(self):
        return self._planner.config

    def reset(self, time_s: float, control: np.ndarray):
        return self._planner.reset(time_s, control)

    def snapshot(self):
        return self._planner.snapshot()

    def restore(self, snapshot) -> None:
        self._planner.restore(snapshot)

    def update(self, time_s: float, state: np.ndarray):
        with self._lock:
            pending, self._pending = self._pending, None
        if pending is not None:
            self._planner.retune(num_samples=pending.num_samples, action_space=pending.action_space)
            if pending.task_config is not None:
                self._task.config = pending.task_config
        plan = self._planner.update(time_s, state)
        prediction = self._best_prediction(float(time_s), np.asarray(state))
        with self._lock:
            if pending is not None:
                self._values = dict(pending.values)
            # Read back from the planner and the task: what this update ran with.
            self._history.append(
                UpdateRecord(
                    float(time_s),
                    int(self._planner.config.num_samples),
                    getattr(self._task, "config", None),
                    plan.action_space,
                    dict(self._values),
                )
            )
            if prediction is not None:
                self._prediction = prediction
        return plan

    def close(self) -> None:
        self._planner.close()

    def _best_prediction(self, time_s: float, state: np.ndarray) -> Prediction | None:
        result, costs = getattr(self._planner, "last_result", None), getattr(self._planner, "last_costs", None)
        if self._object_columns is None or result is None or costs is None or not len(costs):
            return None
        best = int(np.argmin(costs))
        c = self._object_columns
        path = np.vstack([state[c : c + 3][None], result.state[best, :, c : c + 3]])
        quat = np.array(result.state[best, -1, c + 3 : c + 7], dtype=float)
        if not (np.all(np.isfinite(path)) and np.all(np.isfinite(quat))):
            return None
        cost = float(costs[best])
        return Prediction(time_s, path, quat, cost if math.isfinite(cost) else math.nan)
