"""What a task gives the planner: a vectorised running cost and optional per-step constraints.

The planner rolls N candidates out for T steps and hands the task the recorded arrays:
``state (N, T, nstate)`` in mjSTATE_FULLPHYSICS layout (column slices from
``primpc_drake.planning.rollout.state_slices``), ``sensordata (N, T, nsensordata)`` and
the applied ``control (N, T, ncontrol)``. ``state[:, t]`` is the state after applying
``control[:, t]``. Everything is numpy over whole arrays: no per-rollout Python loops.
"""

from __future__ import annotations

import abc

import numpy as np

from primpc_drake.core.mujoco_sensors import any_contact


class Task(abc.ABC):
    """Objective (paper eq. 2) and rollout constraints (Sec. II-E) of one behaviour.

    The common constraint -- "the object must not touch X" -- needs no code in a task:
    set ``violating_contacts`` to the ``sensordata`` slices of the enabled contact-count
    sensors (``sensors.sensor_slice``), and a step where any reads > 0 violates. Tasks
    with other constraints override :attr:`has_constraint` and :meth:`constraint`.
    """

    violating_contacts: tuple[slice, ...] = ()

    @abc.abstractmethod
    def running_cost(self, state: np.ndarray, sensordata: np.ndarray, control: np.ndarray) -> np.ndarray:
        """(N,) cost of each rollout: the running cost l(x_t, u_t) summed over the T steps."""

    @property
    def has_constraint(self) -> bool:
        """Whether :meth:`constraint` is enabled. The planner checks this once per update
        to decide whether to roll out in chunks and stop violators early."""
        return bool(self.violating_contacts)

    def constraint(self, state: np.ndarray, sensordata: np.ndarray) -> np.ndarray | None:
        """(M, C) bool, True where the state after that step violates a constraint
        (e.g. the object touches the table), or None when the task has none.

        Called on chunks of the horizon (C <= T steps of the M rollouts still running),
        so it must be a per-step test, not a function of the whole trajectory.
        """
        if not self.violating_contacts:
            return None
        return any_contact(sensordata, list(self.violating_contacts))

    def rollout_controls(self, controls: np.ndarray, state: np.ndarray) -> np.ndarray:
        """The commands (N, T, ncontrol) as the twin's actuators receive them, rolling out
        from the measured full-physics ``state``; unchanged by default. A robot whose own
        controller shapes each command (an arm's Cartesian controller rate-limits its pose
        target) has the twin's copy shaped the same way here, so the rollouts predict what
        the plant will do; the plan, what is sent, is not shaped."""
        return controls

    def update_reference(self, time_s: float, state: np.ndarray) -> None:  # noqa: B027 -- optional hook
        """Hook called at each replanning with the plan time (s) and the measured
        full-physics state, before any rollout; e.g. to keep a heading target one
        revolution ahead of the object. Default: a fixed reference, nothing to do."""

    def reference_state(self) -> object:
        """What :meth:`update_reference` keeps between updates (None: nothing), so the
        planner's state can live in a Drake Context and be cloned or resumed; a task
        whose reference moves returns an immutable value here."""
        return None

    def set_reference_state(self, state: object) -> None:  # noqa: B027 -- optional hook
        """Restore what :meth:`reference_state` returned."""
