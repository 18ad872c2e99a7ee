"""Sampling MPC: state estimate in, the latest plan out.

Ports
  input  ``state`` (nstate): the twin's full-physics state (``StateEstimator.state``).
  input  ``state_valid`` (1): planning is skipped while this is 0.
  output ``plan`` (abstract ``PlanMessage``): the plan in effect now.
  output ``plan_info`` (5): that plan's ``PlanMessage.info()`` (index, state time,
         release time, compute wall time, best cost), for logs.

The planner (``planning.planner.SamplingPlanner`` or anything with its ``reset`` /
``update`` / ``last_stats`` / ``close``) is Drake-free; task-specific behaviour (a
heading one revolution ahead, ...) lives in its task object and reaches it through
``update``'s call to ``task.update_reference``, never through this system.

Timing modes (same ports):

* ``simulated`` -- deterministic and independent of this machine's speed. A periodic
  update every ``update_period_s`` (first at ``offset_s``) plans from the current
  estimate at time ``t_i`` and stores the result as *pending* with release time
  ``t_i + latency_s`` (default 38 ms, the paper's update time, and the same period:
  planning back to back). The ``plan`` output is a function of (state, time): the
  pending plan from its release time on, else the current one -- so the switch happens
  exactly at the release time without an extra event. ``latency_s <= update_period_s``
  (one planner, one update at a time).
* ``realtime`` -- planning runs in a worker thread (rollouts release the GIL). A
  periodic poll every ``poll_period_s`` publishes the newest finished plan (its release
  time is the poll time) and hands the worker the newest valid estimate whenever it is
  idle; the previous plan keeps executing meanwhile. Run the Simulator with a target
  real-time rate of 1 for this to mean anything. Not deterministic, by nature.
* ``off`` -- no planning: one plan holding ``initial_command`` for ``hold_duration_s``
  (benchmarks, and a "do nothing" baseline).

State: abstract state holds the plan slots (current, pending) and the planner's state
after its last update (``SamplingPlanner.snapshot``: plan, sampling mean, std and RNG
state, the task's reference). With simulated timing each update first restores the
Context's own planner state, so a cloned Context (or one saved and restored) plans on
exactly as the original would; the initialization event resets it to the seed. Real-time
timing records the state after each finished update but, its worker owning the planner,
does not restore it. Live-tuning changes (N, floors, weights) are settings, not state.
"""

import dataclasses
import math
import threading
import time

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import LeafSystem

from primpc_drake.core import config_checks as checks
from primpc_drake.planning.action_spaces import ActionSpace
from primpc_drake.systems.plan_message import PLAN_INFO_FIELDS, PlanMessage, hold_plan

TIMING_MODES = ("simulated", "realtime", "off")
_RELEASE_TOL_S = 1e-9


@dataclasses.dataclass
class SamplingMpcConfig(checks.Config):
    """Timing of the MPC. Periods, offsets and latency in s."""

    timing: str = "simulated"
    update_period_s: float = 0.038
    latency_s: float = 0.038
    offset_s: float = 0.002  # after the estimator's first update (at 1 ms)
    poll_period_s: float = 0.003
    hold_duration_s: float = 1.0e6  # span of the plan of timing "off"

    def check(self) -> None:
        checks.one_of(self, "timing", TIMING_MODES)
        checks.positive(self, "update_period_s", "poll_period_s", "hold_duration_s")
        checks.non_negative(self, "latency_s", "offset_s")
        if self.latency_s > self.update_period_s + _RELEASE_TOL_S:
            raise ValueError(
                f"SamplingMpcConfig.latency_s={self.latency_s} must be <= update_period_s={self.update_period_s} "
                "(one planner computes one update at a time)"
            )


@dataclasses.dataclass(frozen=True)
class _Slots:
    """Abstract state: the plan in effect, the one waiting for its release time, and the
    planner's state after the last update (``SamplingPlanner.snapshot``; None without a
    planner), so a cloned Context plans on from its own state."""

    current: PlanMessage
    pending: PlanMessage | None = None
    planner_state: object = None

    def __deepcopy__(self, memo: dict) -> "_Slots":
        return self  # immutable

    def visible(self, time_s: float) -> PlanMessage:
        pending = self.pending
        if pending is not None and time_s >= pending.release_time_s - _RELEASE_TOL_S:
            return pending
        return self.current


class _PlannerWorker:
    """One background thread running ``planner.update`` on the newest submitted state."""

    def __init__(self, planner) -> None:
        self._planner = planner
        self._cond = threading.Condition()
        self._job: tuple[float, np.ndarray] | None = None
        self._result: tuple[object, float, float, float] | None = None
        self._error: BaseException | None = None
        self._busy = False
        self._stop = False
        self._thread = threading.Thread(target=self._run, name="primpc-planner", daemon=True)
        self._thread.start()

    @property
    def busy(self) -> bool:
        with self._cond:
            return self._busy

    def submit(self, time_s: float, state: np.ndarray) -> bool:
        """Start planning from ``state`` unless an update is already running."""
        with self._cond:
            if self._busy or self._stop:
                return False
            self._job, self._busy = (time_s, state), True
            self._cond.notify_all()
            return True

    def take(self) -> tuple[object, float, float, float] | None:
        """The finished (plan, state time, wall s, best cost) not yet taken, if any."""
        with self._cond:
            if self._error is not None:
                error, self._error = self._error, None
                raise RuntimeError("planner update failed in the real-time worker") from error
            result, self._result = self._result, None
            return result

    def wait_idle(self, timeout_s: float) -> bool:
        deadline = time.monotonic() + timeout_s
        with self._cond:
            while self._busy and time.monotonic() < deadline:
                self._cond.wait(deadline - time.monotonic())
            return not self._busy

    def close(self) -> None:
        with self._cond:
            self._stop = True
            self._cond.notify_all()
        self._thread.join(timeout=30.0)

    def _run(self) -> None:
        while True:
            with self._cond:
                while self._job is None and not self._stop:
                    self._cond.wait()
                if self._stop:
                    return
                (time_s, state), self._job = self._job, None
            try:
                started = time.perf_counter()
                plan = self._planner.update(time_s, state)
                wall = time.perf_counter() - started
                stats = getattr(self._planner, "last_stats", None)
                cost = float(getattr(stats, "best_cost", math.nan))
                with self._cond:
                    self._result = (plan, time_s, wall, cost)
            except BaseException as exc:  # noqa: BLE001 -- re-raised on the simulation thread
                with self._cond:
                    self._error = exc
            finally:
                with self._cond:
                    self._busy = False
                    self._cond.notify_all()


class SamplingMpc(LeafSystem):
    """Sampling MPC system (see the module docstring).

    Args:
      planner: object with ``reset(time_s, control) -> Plan``, ``update(time_s, state)
        -> Plan``, ``last_stats`` (``update_time_s``, ``best_cost``) and ``close()``;
        None allowed with timing ``off``.
      action_space: the planner's action space (decodes the hold plan of timing ``off``).
      initial_command: (ncontrol,) command the first plan holds.
      nstate: length of the ``state`` input.
      config: timing.
    """

    def __init__(
        self,
        planner,
        action_space: ActionSpace,
        initial_command: np.ndarray,
        nstate: int,
        config: SamplingMpcConfig = SamplingMpcConfig(),
    ) -> None:
        super().__init__()
        if planner is None and config.timing != "off":
            raise ValueError(f"SamplingMpc needs a planner for timing {config.timing!r}")
        self._planner = planner
        self._space = action_space
        self._initial = np.asarray(initial_command, dtype=float).copy()
        self._config = config
        self._worker: _PlannerWorker | None = None
        self.update_count = 0  # planner updates run (diagnostics)

        self._state = self.DeclareVectorInputPort("state", int(nstate))
        self._valid = self.DeclareVectorInputPort("state_valid", 1)
        # The hold (or reset) plan: the model value of the plan port, and the first state.
        self.plan_model = self._initial_message(0.0)
        self._slots = self.DeclareAbstractState(AbstractValue.Make(_Slots(self.plan_model)))
        # Only simulated timing has a pending plan, released by time; otherwise the outputs
        # change with the state alone and Drake's cache serves the 3 ms reads.
        depends = {self.abstract_state_ticket(self._slots)}
        if config.timing == "simulated":
            depends.add(self.time_ticket())
        self.DeclareAbstractOutputPort("plan", lambda: AbstractValue.Make(self.plan_model), self._calc_plan, depends)
        self.DeclareVectorOutputPort("plan_info", len(PLAN_INFO_FIELDS), self._calc_info, depends)
        self.DeclareInitializationUnrestrictedUpdateEvent(self._initialize)
        if config.timing == "simulated":
            self.DeclarePeriodicUnrestrictedUpdateEvent(config.update_period_s, config.offset_s, self._plan_update)
        elif config.timing == "realtime":
            self.DeclarePeriodicUnrestrictedUpdateEvent(config.poll_period_s, config.offset_s, self._poll)

    @property
    def config(self) -> SamplingMpcConfig:
        return self._config

    @property
    def planner(self):
        return self._planner

    def close(self) -> None:
        """Stop the real-time worker and the planner's thread pool."""
        if self._worker is not None:
            self._worker.close()
            self._worker = None
        if self._planner is not None:
            self._planner.close()

    def wait_for_worker(self, timeout_s: float = 10.0) -> bool:
        """Real-time mode: block until the worker is idle (tests, clean shutdown)."""
        return True if self._worker is None else self._worker.wait_idle(timeout_s)

    # -- events ------------------------------------------------------------------------
    def _initial_message(self, time_s: float) -> PlanMessage:
        if self._config.timing == "off":
            plan = hold_plan(self._space, self._initial, time_s, self._config.hold_duration_s)
        else:
            plan = self._planner.reset(time_s, self._initial)
        return PlanMessage(plan, 0, time_s, time_s)

    def _initialize(self, context, state) -> None:
        now = context.get_time()
        self.update_count = 0
        message = self._initial_message(now)
        state.get_mutable_abstract_state(self._slots).set_value(_Slots(message, None, self._planner_state()))
        if self._config.timing == "realtime":
            if self._worker is not None:
                self._worker.close()
            self._worker = _PlannerWorker(self._planner)

    def _planner_state(self):
        snapshot = getattr(self._planner, "snapshot", None)
        return snapshot() if self._config.timing != "off" and snapshot is not None else None

    def _valid_state(self, context) -> np.ndarray | None:
        if self._valid.Eval(context)[0] < 0.5:
            return None
        return np.array(self._state.Eval(context), copy=True)

    def _plan_update(self, context, state) -> None:
        now = context.get_time()
        slots = context.get_abstract_state(self._slots).get_value()
        current = slots.visible(now)
        pending, planner_state = None, slots.planner_state
        x = self._valid_state(context)
        if x is not None:
            if planner_state is not None:
                self._planner.restore(planner_state)  # the Context's state, not the last context's
            started = time.perf_counter()
            plan = self._planner.update(now, x)
            wall = time.perf_counter() - started
            self.update_count += 1
            cost = float(getattr(self._planner.last_stats, "best_cost", math.nan))
            pending = PlanMessage(plan, current.index + 1, now, now + self._config.latency_s, wall, cost)
            planner_state = self._planner_state()
        state.get_mutable_abstract_state(self._slots).set_value(_Slots(current, pending, planner_state))

    def _poll(self, context, state) -> None:
        now = context.get_time()
        slots = context.get_abstract_state(self._slots).get_value()
        current = slots.current
        if self._worker is None:  # initialised outside a Simulator (e.g. a bare context)
            self._worker = _PlannerWorker(self._planner)
        result = self._worker.take()
        if result is not None:
            plan, state_time, wall, cost = result
            self.update_count += 1
            current = PlanMessage(plan, current.index + 1, state_time, now, wall, cost)
            # The worker is idle until the next submit: its planner state is consistent.
            state.get_mutable_abstract_state(self._slots).set_value(_Slots(current, None, self._planner_state()))
        if not self._worker.busy:
            x = self._valid_state(context)
            if x is not None:
                self._worker.submit(now, x)

    # -- outputs -----------------------------------------------------------------------
    def _calc_plan(self, context, output) -> None:
        output.set_value(context.get_abstract_state(self._slots).get_value().visible(context.get_time()))

    def _calc_info(self, context, output) -> None:
        message = context.get_abstract_state(self._slots).get_value().visible(context.get_time())
        output.SetFromVector(message.info())
