"""Gait-phase action space: ``[phi, z, dq]`` -> ``u = c(phi) + Phi z + dq``.

The paper's knot ``[z, dq]`` decodes about a fixed mean posture ``q_bar``. Here the
primitive also carries its gait cycle ``c`` (``primitives.gait_cycle``), and the mean
posture becomes the point of the cycle at the knot's phase ``phi`` (rad of commanded
prism rotation). One latent number then moves every finger along the gait in the order
the gait needs, which per-knot coefficient noise does not find (see ``GaitCycle``);
``z`` and ``dq`` keep their paper roles as coordinated and full-joint corrections about
that point. A plan whose phase rises at rate r commands the gait at r rad/s.

The gait is a rhythm, so a plan goes on with it: beyond its last knot (the warm start's
new knots, the first plan) the phase keeps rising at ``phase_rate_rad_s`` (None: the
cycle's nominal rate) instead of holding (``continue_latent``). Holding would make every
new knot a stop, and each update's samples would have to restart the gait from rest;
with the rhythm the samples modulate a gait in progress -- slow it, hasten it, correct
it. The 333 Hz source still holds a plan's end, so a late planner stops the fingers.
Corrections belong to the point of the cycle they were found at, so as the plan goes on
``z`` and ``dq`` fade with time constant ``correction_decay_s`` (None: they persist).
Without that nothing pulls them back and the elite means random-walk
(``docs/log/2026-12-15-rotation-gait-phase.md``: the probe behind ``correction_decay_s``).

``residual=False`` is the "No residual" ablation: latent ``[phi, z]``.

Floors: phase ``phase_floors_rad`` (explore, refine); coefficients and residual as in
:class:`PrimitiveResidualSpace` (the coefficient ranges are those of the gait data about
``q_bar``; the cycle already carries the gait's motion, so the rotation task uses a
tenth of the paper's scale here). ``absorb_clamp`` as there: the residual absorbs the
command clamp. The phase box, +-``phase_limit_rad``, only keeps the mean finite; the
cycle wraps.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from primpc_drake.core.array_checks import as_float_array
from primpc_drake.planning.action_spaces.base import (
    ActionSpace,
    absorbed_residual,
    checked_floors,
    checked_primitive_space,
    checked_range,
    set_frozen_arrays,
)
from primpc_drake.primitives.primitive import Primitive


@dataclasses.dataclass(frozen=True, eq=False)
class GaitPhaseSpace(ActionSpace):
    """Latent ``[phi (1, rad), z (d), dq (n, if residual)]``; the primitive must carry a
    ``cycle``. Units: rad throughout; ``phase_rate_rad_s`` in rad/s, decay in s."""

    primitive: Primitive
    ctrl_low: np.ndarray
    ctrl_high: np.ndarray
    residual: bool = True
    phase_floors_rad: tuple[float, float] = (0.1, 0.02)
    residual_floors: tuple[float, float] = (1.0, 0.1)
    coef_floor_scale: tuple[float, float] = (0.1, 0.03)
    absorb_clamp: bool = True
    phase_limit_rad: float = 1e4
    phase_rate_rad_s: float | None = None
    correction_decay_s: float | None = 0.2
    latent_low: np.ndarray = dataclasses.field(init=False)
    latent_high: np.ndarray = dataclasses.field(init=False)
    _explore: np.ndarray = dataclasses.field(init=False, repr=False)
    _refine: np.ndarray = dataclasses.field(init=False, repr=False)

    def __post_init__(self) -> None:
        owner = "GaitPhaseSpace"
        prim = self.primitive
        low, high = checked_range(owner, self.ctrl_low, self.ctrl_high)
        coef_explore, coef_refine = checked_primitive_space(owner, self, low.size)
        if prim.cycle is None:
            raise ValueError(
                f"{owner}.primitive must be a Primitive with a gait cycle "
                "(tools/make_rotation_primitive.py --cycle writes one)"
            )
        if not (np.isfinite(self.phase_limit_rad) and self.phase_limit_rad > 0):
            raise ValueError(f"{owner}.phase_limit_rad must be finite and > 0, got {self.phase_limit_rad!r}")
        rate = prim.cycle.rate_rad_s if self.phase_rate_rad_s is None else self.phase_rate_rad_s
        if not (np.isfinite(rate) and rate >= 0):
            raise ValueError(f"{owner}.phase_rate_rad_s must be None or finite and >= 0, got {self.phase_rate_rad_s!r}")
        decay = self.correction_decay_s
        if decay is not None and not (np.isfinite(decay) and decay > 0):
            raise ValueError(f"{owner}.correction_decay_s must be None or finite and > 0, got {decay!r}")
        phase_explore, phase_refine = checked_floors(f"{owner} phase", *self.phase_floors_rad, 1)
        # Coefficients are deviations from the cycle: bounded by the data's extent plus
        # one explore floor, either way.
        coef_bound = np.maximum(np.abs(prim.coef_min), np.abs(prim.coef_max)) + coef_explore
        explore, refine = [phase_explore, coef_explore], [phase_refine, coef_refine]
        lat_low, lat_high = [[-self.phase_limit_rad], -coef_bound], [[self.phase_limit_rad], coef_bound]
        if self.residual:
            dq_explore, dq_refine = checked_floors(f"{owner} residual", *self.residual_floors, low.size)
            explore.append(dq_explore)
            refine.append(dq_refine)
            lat_low.append(low - high)  # one actuator range width, as in PrimitiveResidualSpace
            lat_high.append(high - low)
        object.__setattr__(self, "phase_rate_rad_s", float(rate))
        set_frozen_arrays(
            self,
            ctrl_low=low,
            ctrl_high=high,
            _explore=np.concatenate(explore),
            _refine=np.concatenate(refine),
            latent_low=np.concatenate(lat_low),
            latent_high=np.concatenate(lat_high),
        )

    @property
    def dim(self) -> int:
        return 1 + self.primitive.dim + (self.ncontrol if self.residual else 0)

    @property
    def ncontrol(self) -> int:
        return self.ctrl_low.size

    def _base(self, eta: np.ndarray) -> np.ndarray:
        """Cycle point plus coordinated correction, before the residual (rad)."""
        d = self.primitive.dim
        return self.primitive.cycle.at(eta[..., 0]) + eta[..., 1 : 1 + d] @ self.primitive.basis.T

    def decode(self, latent: np.ndarray) -> np.ndarray:
        eta = self._check_latent("latent", latent)
        command = self._base(eta)
        if self.residual:
            command = command + eta[..., 1 + self.primitive.dim :]
        return np.clip(command, self.ctrl_low, self.ctrl_high)

    def floors(self) -> tuple[np.ndarray, np.ndarray]:
        return self._explore, self._refine

    def continue_latent(self, latent: np.ndarray, elapsed_s: np.ndarray) -> np.ndarray:
        """The phase goes on at ``phase_rate_rad_s``; z and dq fade (module docstring)."""
        held = super().continue_latent(latent, elapsed_s)
        elapsed = np.asarray(elapsed_s, dtype=np.float64).reshape(-1)
        held[:, 0] += self.phase_rate_rad_s * elapsed
        if self.correction_decay_s is not None:
            held[:, 1:] *= np.exp(-elapsed / self.correction_decay_s)[:, None]
        return held

    def latent_from_control(self, control: np.ndarray) -> np.ndarray:
        """The cycle's nearest point, the coefficients of what is left, the rest as
        residual (without one: the nearest expressible command)."""
        u = np.clip(as_float_array("control", control, (self.ncontrol,)), self.ctrl_low, self.ctrl_high)
        prim, d = self.primitive, self.primitive.dim
        phase = prim.cycle.nearest_phase(u)
        z = np.clip(prim.basis.T @ (u - prim.cycle.at(phase)), self.latent_low[1 : 1 + d], self.latent_high[1 : 1 + d])
        eta = np.concatenate(([phase], z))
        if not self.residual:
            return eta
        dq = np.clip(u - self._base(eta), self.latent_low[1 + d :], self.latent_high[1 + d :])
        return np.concatenate((eta, dq))

    def project(self, latent: np.ndarray) -> np.ndarray:
        """Clip to the box; with a residual, ``dq`` then absorbs the command clamp."""
        eta = super().project(latent)
        if not (self.residual and self.absorb_clamp):
            return eta
        start = 1 + self.primitive.dim
        eta[..., start:] = absorbed_residual(self._base(eta), eta[..., start:], self, start)
        return eta
