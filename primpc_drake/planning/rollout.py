"""Parallel MuJoCo rollouts with per-step constraints and early termination.

:class:`RolloutEngine` rolls N open-loop control sequences out from one exact
full-physics state on a persistent thread pool (one ``MjData`` per thread), recording
the state and sensor values after every step, and -- with a constraint -- stops
simulating a rollout once it violates (paper Sec. II-E).

Early termination. ``mujoco.rollout`` cannot stop one rollout midway, so a constrained
run advances in chunks (short ones first, where violations cluster:
``DEFAULT_CHUNK_SCHEDULE``; or a fixed ``chunk_steps``); after each chunk the constraint
is checked on every new step, violators are dropped, and only survivors are simulated in
the next chunk. ``steps_simulated`` reports the work done, against ``N * T`` without
termination.

Why chunks continue in ``mujoco.batch`` and not ``mujoco.rollout``. A survivor must
resume from *exactly* where it stopped, and the step depends not only on the recorded
full-physics state but also on ``qacc_warmstart``, the constraint solver's starting
point. ``mujoco.rollout`` neither records it nor keeps it (it zeroes it unless
``initial_warmstart`` is given), and it is not recoverable from the recorded states
(e.g. finite differences of qvel under ``implicitfast`` are off by its full magnitude;
``tests/test_rollout.py`` checks that naive resuming is not exact on a contact model).
The twin is chaotic enough that "close" is not a fallback: on the Allegro + prism scene
at dt = 10 ms, a 1e-12 perturbation of one qpos grows to 2e-2 within 15 steps, and
resuming with a zero or finite-difference warmstart differs from the unchunked run by
3e-2 after 50 steps. ``mujoco.batch.Batch`` (MuJoCo >= 4.0) keeps each simulation's
whole integration state (warmstart included) between calls, steps "as mujoco.rollout
does", and takes the ids of the simulations to advance. So: an unchunked run is one
``mujoco.rollout`` call; a chunked run is a sequence of ``Batch.rollout`` calls on the
shrinking set of survivors. Both give bit-identical trajectories (tested) at the same
speed (``primpc bench planner`` times both).

Divergence. When a step goes unstable MuJoCo warns and auto-resets the data; both
rollout functions then stop stepping and repeat the last state. With ``time`` in the
recorded state, a step whose time does not increase -- or a non-finite state -- marks
the rollout as diverged, and a diverged rollout counts as violating. (The one case this
cannot see: a reset on the very first step from a state whose time is 0.)

Recorded arrays: ``state[:, t]`` is the state *after* applying ``controls[:, t]``, in the
``state_spec`` layout (a subset of mjSTATE_FULLPHYSICS, see :func:`state_slices`);
``sensordata[:, t]`` the sensors MuJoCo computed during that step. After a rollout is
dropped, its remaining entries repeat its last simulated step (as MuJoCo does for
diverged rollouts), so costs stay finite; the caller overrides them anyway.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable

import mujoco
import mujoco.batch
import mujoco.rollout
import numpy as np

from primpc_drake.core.array_checks import as_float_array

FULLPHYSICS = int(mujoco.mjtState.mjSTATE_FULLPHYSICS)
INTEGRATION = int(mujoco.mjtState.mjSTATE_INTEGRATION)
USER_INPUTS = int(mujoco.mjtState.mjSTATE_USER)

# Chunk sizes of a constrained run (the last repeats to the horizon's end): fine chunks
# where violations mostly happen, coarser ones later. A violator is simulated to the end
# of the chunk holding its first violating step, so what a chunk size costs is the steps
# a violator takes past that step; each chunk also costs one ``Batch.rollout`` call
# (~1-2 ms at N = 350). ``primpc bench planner --chunk-sweep`` compares schedules on the
# Allegro + 40 mm prism twin with a drop-like constraint that half the rollouts violate by
# mid-horizon (docs/log/2026-12-18-twin-performance.md).
DEFAULT_CHUNK_SCHEDULE = (2, 2, 2, 2, 2, 5, 5, 10)
DEFAULT_CHUNK_STEPS = 10  # a fixed chunk size to compare the schedule with (``chunk_steps=10``)

# constraint(state_chunk (M, C, nstate), sensordata_chunk (M, C, nsensordata)) -> (M, C) bool
Constraint = Callable[[np.ndarray, np.ndarray], np.ndarray]


def chunk_ends(schedule: tuple[int, ...], horizon: int) -> np.ndarray:
    """The step after each chunk of a constrained run of ``horizon`` steps in chunks of
    ``schedule`` (its last size repeating); the last end is ``horizon``."""
    ends, total = [], 0
    while total < horizon:
        total += schedule[min(len(ends), len(schedule) - 1)]
        ends.append(min(total, horizon))
    return np.array(ends, dtype=int)


_STATE_COMPONENTS = [
    (name.removeprefix("mjSTATE_").lower(), int(value))
    for name, value in mujoco.mjtState.__members__.items()
    if name.startswith("mjSTATE_") and bin(int(value)).count("1") == 1
]


def state_slices(model: mujoco.MjModel, spec: int = FULLPHYSICS) -> dict[str, slice]:
    """Column slice of each component in an mjtState vector of ``spec``.

    Keys are the lower-case component names (``time``, ``qpos``, ``qvel``, ``act``,
    ``history``, ``plugin``, ...); components absent from ``spec`` are omitted.
    mj_getState lays components out in increasing bit order, as here.
    """
    slices, offset = {}, 0
    for name, bit in sorted(_STATE_COMPONENTS, key=lambda item: item[1]):
        if spec & bit:
            size = mujoco.mj_stateSize(model, bit)
            slices[name] = slice(offset, offset + size)
            offset += size
    return slices


@dataclasses.dataclass(frozen=True, eq=False)
class RolloutResult:
    """Outcome of one batch of N rollouts of T steps.

    Attributes:
      state: (N, T, nstate) states after each step, in the engine's ``state_spec``.
      sensordata: (N, T, nsensordata).
      violated: (N,) constraint violated or simulation diverged.
      violation_step: (N,) first violating step, -1 if none.
      diverged: (N,) the simulation went unstable (also counted in ``violated``).
      steps_simulated: MuJoCo steps actually taken (<= N * T).
    """

    state: np.ndarray
    sensordata: np.ndarray
    violated: np.ndarray
    violation_step: np.ndarray
    diverged: np.ndarray
    steps_simulated: int

    @property
    def steps_budget(self) -> int:
        """N * T, the steps a run without early termination takes."""
        return int(self.state.shape[0] * self.state.shape[1])


class RolloutEngine:
    """Persistent thread pool running rollouts of one model (see the module docstring).

    Args:
      model: the twin. It is read at every run (edits take effect), but its sizes must
        not change.
      nthread: threads to use (1: the calling thread only).
      chunk_steps: steps per chunk of a constrained run; None: the chunks of
        ``DEFAULT_CHUNK_SCHEDULE``. Unconstrained runs are always one call.
      state_spec: mjtState bits to record, a subset of mjSTATE_FULLPHYSICS.
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        nthread: int,
        chunk_steps: int | None = None,
        state_spec: int = FULLPHYSICS,
    ) -> None:
        if not isinstance(model, mujoco.MjModel):
            raise ValueError(f"model must be a mujoco.MjModel, got {type(model).__name__}")
        if int(nthread) != nthread or nthread < 1:
            raise ValueError(f"nthread must be an integer >= 1, got {nthread!r}")
        if chunk_steps is not None and (int(chunk_steps) != chunk_steps or chunk_steps < 1):
            raise ValueError(f"chunk_steps must be None or an integer >= 1, got {chunk_steps!r}")
        state_spec = int(state_spec)
        if state_spec == 0 or state_spec & ~FULLPHYSICS:
            raise ValueError(
                f"state_spec must be a nonzero subset of mjSTATE_FULLPHYSICS ({FULLPHYSICS}), got {state_spec}"
            )
        self._model = model
        self._nthread = int(nthread)
        self._chunk_schedule = DEFAULT_CHUNK_SCHEDULE if chunk_steps is None else (int(chunk_steps),)
        self._state_spec = state_spec
        self._nstate_full = mujoco.mj_stateSize(model, FULLPHYSICS)
        full = state_slices(model, FULLPHYSICS)
        self._columns = (
            None
            if state_spec == FULLPHYSICS
            else np.concatenate(
                [np.arange(full[name].start, full[name].stop) for name in state_slices(model, state_spec)]
            )
        )
        self._time_column = full["time"].start
        # mujoco.rollout: nthread=0 runs on the calling thread with a single MjData.
        self._pool: mujoco.rollout.Rollout | None = mujoco.rollout.Rollout(
            nthread=0 if self._nthread == 1 else self._nthread
        )
        self._datas = [mujoco.MjData(model) for _ in range(self._nthread)]
        self._batch: mujoco.batch.Batch | None = None  # made on the first chunked run
        self._scratch = mujoco.MjData(model)  # builds batch state rows

    @property
    def model(self) -> mujoco.MjModel:
        return self._model

    @property
    def nthread(self) -> int:
        return self._nthread

    @property
    def chunk_schedule(self) -> tuple[int, ...]:
        """Chunk sizes of a constrained run, the last one repeating."""
        return self._chunk_schedule

    def chunk_ends(self, horizon: int) -> np.ndarray:
        """:func:`chunk_ends` of this engine's schedule."""
        return chunk_ends(self._chunk_schedule, horizon)

    @property
    def state_spec(self) -> int:
        return self._state_spec

    @property
    def nstate(self) -> int:
        """Width of the recorded state (``mj_stateSize(model, state_spec)``)."""
        return self._nstate_full if self._columns is None else self._columns.size

    @property
    def nstate_initial(self) -> int:
        """Width of ``initial_state``: always the full-physics state."""
        return self._nstate_full

    def close(self) -> None:
        """Stop the thread pools; further runs raise."""
        if self._pool is not None:
            self._pool.close()
        self._pool = None
        self._batch = None

    def __enter__(self) -> RolloutEngine:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def run(
        self,
        initial_state: np.ndarray,
        controls: np.ndarray,
        control_spec: int = int(mujoco.mjtState.mjSTATE_CTRL),
        constraint: Constraint | None = None,
        initial_warmstart: np.ndarray | None = None,
    ) -> RolloutResult:
        """Roll out ``controls`` from ``initial_state``.

        Args:
          initial_state: (nstate_initial,) mjSTATE_FULLPHYSICS state to start from.
          controls: (N, T, ncontrol) open-loop inputs, ncontrol = mj_stateSize(control_spec).
          control_spec: mjtState bits within mjSTATE_USER that ``controls`` set each step.
          constraint: per-step check, True = violated; None: no constraint, no chunks.
          initial_warmstart: optional (nv,) qacc_warmstart (default zeros, as mujoco.rollout).
        """
        if self._pool is None:
            raise RuntimeError("RolloutEngine.run called after close()")
        model = self._model
        x0 = as_float_array("initial_state", initial_state, (self._nstate_full,))
        control_spec = int(control_spec)
        if control_spec & ~USER_INPUTS:
            raise ValueError(f"control_spec may only hold mjSTATE_USER bits ({USER_INPUTS}), got {control_spec}")
        ncontrol = mujoco.mj_stateSize(model, control_spec)
        u = np.ascontiguousarray(as_float_array("controls", controls, (None, None, ncontrol)))
        num, horizon = u.shape[:2]
        if num < 1 or horizon < 1:
            raise ValueError(f"controls must hold at least one rollout of one step, got shape {u.shape}")
        warm = (
            None if initial_warmstart is None else as_float_array("initial_warmstart", initial_warmstart, (model.nv,))
        )
        if constraint is None or self._chunk_schedule[0] >= horizon:
            return self._run_whole(x0, u, control_spec, constraint, warm)
        return self._run_chunked(x0, u, control_spec, constraint, warm)

    def _run_whole(self, x0, u, control_spec, constraint, warm) -> RolloutResult:
        num, horizon = u.shape[:2]
        full = np.empty((num, horizon, self._nstate_full))
        sensors = np.empty((num, horizon, self._model.nsensordata))
        self._pool.rollout(
            self._model,
            self._datas,
            x0[None],
            u,
            control_spec=control_spec,
            initial_warmstart=None if warm is None else warm[None],
            state=full,
            sensordata=sensors,
        )
        states = full if self._columns is None else full[..., self._columns]
        bad = self._diverged_steps(full, np.full(num, x0[self._time_column]))
        diverged = bad.any(axis=1)
        if constraint is not None:
            bad = bad | self._check_constraint(constraint, states, sensors)
        step = np.where(bad.any(axis=1), bad.argmax(axis=1), -1)
        return RolloutResult(states, sensors, step >= 0, step, diverged, num * horizon)

    def _run_chunked(self, x0, u, control_spec, constraint, warm) -> RolloutResult:
        num, horizon = u.shape[:2]
        batch = self._batch_for(num)
        batch.state[:num] = self._integration_row(x0, warm)
        batch.warning[:num] = 0  # as mujoco.rollout, which clears them per rollout
        states = np.empty((num, horizon, self.nstate))
        sensors = np.empty((num, horizon, self._model.nsensordata))
        step = np.full(num, -1)
        diverged = np.zeros(num, dtype=bool)
        last_time = np.full(num, x0[self._time_column])
        active = np.arange(num, dtype=np.int32)
        simulated = 0
        ends = self.chunk_ends(horizon)
        for start, stop in zip((0, *ends[:-1].tolist()), ends.tolist()):
            out = batch.rollout(
                stop - start, u[active, start:stop], control_spec, record=(FULLPHYSICS, "sensordata"), ids=active
            )
            full, sens = out[FULLPHYSICS], out["sensordata"]
            chunk = full if self._columns is None else full[..., self._columns]
            states[active, start:stop] = chunk
            sensors[active, start:stop] = sens
            simulated += active.size * (stop - start)
            unstable = self._diverged_steps(full, last_time[active])
            bad = unstable | self._check_constraint(constraint, chunk, sens)
            hit = bad.any(axis=1)
            if hit.any():
                dropped = active[hit]
                step[dropped] = start + bad[hit].argmax(axis=1)
                diverged[dropped] = unstable[hit].any(axis=1)
                # Repeat the last simulated step, as MuJoCo does for diverged rollouts.
                states[dropped, stop:] = states[dropped, stop - 1 : stop]
                sensors[dropped, stop:] = sensors[dropped, stop - 1 : stop]
            last_time[active] = full[:, -1, self._time_column]
            active = active[~hit]
            if active.size == 0:
                break
        return RolloutResult(states, sensors, step >= 0, step, diverged, simulated)

    def _batch_for(self, num: int) -> mujoco.batch.Batch:
        if self._batch is None or self._batch.nsim < num:
            self._batch = mujoco.batch.Batch(self._model, nsim=num, nthread=self._nthread)
        # Run on the caller's live model, as mujoco.rollout does, not the batch's copy.
        self._batch.set_models(self._model)
        return self._batch

    def _integration_row(self, x0: np.ndarray, warm: np.ndarray | None) -> np.ndarray:
        """The batch state row mujoco.rollout would start from: model defaults for the
        user inputs (mocap at the body poses, eq_active0, zero applied forces), then the
        full-physics state and the warmstart (zero unless given)."""
        data = self._scratch
        mujoco.mj_resetData(self._model, data)
        mujoco.mj_setState(self._model, data, x0, FULLPHYSICS)
        data.qacc_warmstart[:] = 0.0 if warm is None else warm
        row = np.empty(mujoco.mj_stateSize(self._model, INTEGRATION))
        mujoco.mj_getState(self._model, data, row, INTEGRATION)
        return row

    def _diverged_steps(self, full: np.ndarray, time_before: np.ndarray) -> np.ndarray:
        """(M, C) True where a step did not advance time or produced a non-finite state."""
        time = full[..., self._time_column]
        previous = np.concatenate((time_before[:, None], time[:, :-1]), axis=1)
        return ~(time > previous) | ~np.isfinite(full).all(axis=2)

    @staticmethod
    def _check_constraint(constraint: Constraint, states: np.ndarray, sensors: np.ndarray) -> np.ndarray:
        verdict = constraint(states, sensors)
        if verdict is None:  # a task whose constraint is switched off at run time
            return np.zeros(states.shape[:2], dtype=bool)
        verdict = np.asarray(verdict)
        if verdict.shape != states.shape[:2] or verdict.dtype != bool:
            raise ValueError(
                f"constraint must return a bool array of shape {states.shape[:2]} (rollouts, steps), "
                f"got {verdict.dtype} {verdict.shape}"
            )
        return verdict
