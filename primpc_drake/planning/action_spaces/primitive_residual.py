"""Primitive + residual: ``eta = [z (d), dq (n)]``, ``u = q_bar + Phi z + dq`` (paper eq. 5).

``residual=False`` is the "No residual" ablation: dq is fixed to 0 and is not part of
the latent at all (dim = d), so no samples are wasted on it. With a residual the latent
box alone does not keep commands in range -- ``q_bar + Phi z + dq`` can leave the
actuator range by up to a range width while the box holds, and a joint whose mean sits
past its limit is frozen there, since a sample has to undo the whole excess before the
command moves. So the residual absorbs the clamp (``absorb_clamp``): ``dq`` is replaced
by the one that decodes, unclamped, to the same (clamped) command. The rollout is
unchanged, and the elites' mean -- a convex combination of in-range commands through an
affine decode -- stays in range.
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
class PrimitiveResidualSpace(ActionSpace):
    """Latent ``[z (d), dq (n)]`` -> ``u = q_bar + Phi z + dq`` (paper eq. 4-5).

    Floors (paper Sec. III-A): residual ``residual_floors`` = (1.0, 0.1) rad; coefficient
    j ``coef_floor_scale * range_j`` = (1.0, 0.3) x (p_max_j - p_min_j). The primitive
    must span exactly the actuators, in actuator order (see ``Primitive.embedded``).
    ``absorb_clamp``: :meth:`project` lets the residual absorb the command clamp (module
    docstring); off, it only clips to the latent box, so the mean may rest past a limit
    -- which latches a closed grasp (see ``tasks.action_space_options``).
    """

    primitive: Primitive
    ctrl_low: np.ndarray
    ctrl_high: np.ndarray
    residual: bool = True
    residual_floors: tuple[float, float] = (1.0, 0.1)
    coef_floor_scale: tuple[float, float] = (1.0, 0.3)
    absorb_clamp: bool = True
    latent_low: np.ndarray = dataclasses.field(init=False)
    latent_high: np.ndarray = dataclasses.field(init=False)
    _explore: np.ndarray = dataclasses.field(init=False, repr=False)
    _refine: np.ndarray = dataclasses.field(init=False, repr=False)

    def __post_init__(self) -> None:
        owner = "PrimitiveResidualSpace"
        prim = self.primitive
        low, high = checked_range(owner, self.ctrl_low, self.ctrl_high)
        coef_explore, coef_refine = checked_primitive_space(owner, self, low.size)
        # One explore floor beyond the data range each way: exploration reaches past the
        # demonstrated postures, but the mean cannot wander off indefinitely.
        z_low = prim.coef_min - coef_explore
        z_high = prim.coef_max + coef_explore
        explore, refine, lat_low, lat_high = [coef_explore], [coef_refine], [z_low], [z_high]
        if self.residual:
            dq_explore, dq_refine = checked_floors(f"{owner} residual", *self.residual_floors, low.size)
            width = high - low
            # A residual of one range width reaches every command from a primitive point
            # inside the range; larger residuals could only push further into the clamp.
            explore.append(dq_explore)
            refine.append(dq_refine)
            lat_low.append(-width)
            lat_high.append(width)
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
        return self.primitive.dim + (self.ncontrol if self.residual else 0)

    @property
    def ncontrol(self) -> int:
        return self.ctrl_low.size

    def decode(self, latent: np.ndarray) -> np.ndarray:
        eta = self._check_latent("latent", latent)
        d = self.primitive.dim
        command = self.primitive.q_bar + eta[..., :d] @ self.primitive.basis.T
        if self.residual:
            command = command + eta[..., d:]
        return np.clip(command, self.ctrl_low, self.ctrl_high)

    def floors(self) -> tuple[np.ndarray, np.ndarray]:
        return self._explore, self._refine

    def latent_from_control(self, control: np.ndarray) -> np.ndarray:
        u = np.clip(as_float_array("control", control, (self.ncontrol,)), self.ctrl_low, self.ctrl_high)
        d = self.primitive.dim
        # Phi has orthonormal columns, so Phi^T is the least-squares projection onto it;
        # the residual then carries exactly what the primitive cannot express.
        z = np.clip(self.primitive.basis.T @ (u - self.primitive.q_bar), self.latent_low[:d], self.latent_high[:d])
        if not self.residual:
            return z
        dq = u - self.primitive.q_bar - self.primitive.basis @ z
        return np.concatenate((z, np.clip(dq, self.latent_low[d:], self.latent_high[d:])))

    def project(self, latent: np.ndarray) -> np.ndarray:
        """Clip to the box; with a residual, ``dq`` then absorbs the command clamp (module
        docstring), so ``q_bar + Phi z + dq`` lies in the actuator range."""
        eta = super().project(latent)
        if not (self.residual and self.absorb_clamp):
            return eta
        d = self.primitive.dim
        base = self.primitive.q_bar + eta[..., :d] @ self.primitive.basis.T
        eta[..., d:] = absorbed_residual(base, eta[..., d:], self, d)
        return eta
