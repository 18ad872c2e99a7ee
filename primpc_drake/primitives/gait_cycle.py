"""A gait cycle: joint commands as a periodic function of one phase (rad).

The PCA primitive (``primitive.Primitive``) says which joints move together; it does not
say in which order. Finger gaiting is a cycle -- one finger lifts, travels back and
re-grasps while the others hold, then the next -- and in the coefficient space of the
gait's own PCA it is a closed curve. A sampler perturbing coefficients knot by knot
rarely moves all of them coherently along that curve (``docs/log/probes/probe_rotation_samples.py``:
the turning rollouts it does find are flicks, not regrasps). Indexing the curve by one
phase makes "go on with the gait" a single latent direction.

``phase_rad`` is the prism rotation the gait was designed to produce (the kinematic
gait's ``theta``), so a phase rate is a commanded turning rate; the cycle repeats every
``period_rad`` (for a hexagonal prism and a 40 deg finger cycle: 120 deg). ``q`` (M, n)
samples one period uniformly, row m at phase ``m * period_rad / M``; between rows the
cycle is read linearly, wrapping around. ``rate_rad_s`` is the phase rate the gait was
designed for (its commanded turning rate; 0: none given).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from primpc_drake.core.array_checks import as_float_array, frozen_copy

# A cycle must close: its last row must lead back to the first about as smoothly as any
# two neighbouring rows follow each other (rad).
_CLOSURE_FACTOR = 4.0


@dataclasses.dataclass(frozen=True, eq=False)
class GaitCycle:
    """``q`` (M >= 3, n) joint commands in rad over one period of ``period_rad`` > 0;
    nominal phase rate ``rate_rad_s`` >= 0."""

    q: np.ndarray
    period_rad: float
    rate_rad_s: float = 0.0

    def __post_init__(self) -> None:
        q = as_float_array("GaitCycle.q", self.q, (None, None))
        if q.shape[0] < 3 or q.shape[1] < 1:
            raise ValueError(f"GaitCycle.q must have at least 3 rows and 1 column, got {q.shape}")
        period = float(self.period_rad)
        if not (math.isfinite(period) and period > 0.0):
            raise ValueError(f"GaitCycle.period_rad must be finite and > 0, got {self.period_rad!r}")
        rate = float(self.rate_rad_s)
        if not (math.isfinite(rate) and rate >= 0.0):
            raise ValueError(f"GaitCycle.rate_rad_s must be finite and >= 0, got {self.rate_rad_s!r}")
        steps = np.abs(np.diff(q, axis=0)).max()
        closure = np.abs(q[0] - q[-1]).max()
        if closure > _CLOSURE_FACTOR * max(steps, 1e-12):
            raise ValueError(
                f"GaitCycle.q does not close: last row to first {closure:.3g} rad, "
                f"largest step between rows {steps:.3g} rad"
            )
        object.__setattr__(self, "q", frozen_copy(q))
        object.__setattr__(self, "period_rad", period)
        object.__setattr__(self, "rate_rad_s", rate)

    @property
    def num_joints(self) -> int:
        return self.q.shape[1]

    def at(self, phase_rad: np.ndarray) -> np.ndarray:
        """(..., n) commands at ``phase_rad`` (...,), read linearly between rows, periodic."""
        rows = self.q.shape[0]
        position = np.asarray(phase_rad, dtype=np.float64) * (rows / self.period_rad)
        lower = np.floor(position)
        frac = (position - lower)[..., None]
        index = lower.astype(np.int64) % rows
        return (1.0 - frac) * self.q[index] + frac * self.q[(index + 1) % rows]

    def nearest_phase(self, command: np.ndarray) -> float:
        """Phase in [0, period) of the row closest (Euclidean, rad) to ``command`` (n,)."""
        u = as_float_array("command", command, (self.num_joints,))
        row = int(np.argmin(np.linalg.norm(self.q - u, axis=1)))
        return row * self.period_rad / self.q.shape[0]

    def embedded(self, rows: list[int], num_joints: int, fill: np.ndarray) -> GaitCycle:
        """The same cycle over ``num_joints`` joints: column j goes to ``rows[j]``, the
        other joints hold ``fill`` (num_joints,)."""
        q = np.tile(np.asarray(fill, dtype=np.float64), (self.q.shape[0], 1))
        q[:, rows] = self.q
        return GaitCycle(q, self.period_rad, self.rate_rad_s)
