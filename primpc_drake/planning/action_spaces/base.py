"""What an action space is: how a latent spline knot becomes the command vector a rollout
applies (paper eq. 3), and the helpers every space shares.

The planner optimises K latent knots; an :class:`ActionSpace` says how many latent
dimensions there are, how they are interpolated over time, how a latent vector decodes
into the ``mujoco.rollout`` control vector (always clamped to the actuator ranges), which
std floors each dimension gets, and how samples are projected before they are rolled out
(:meth:`ActionSpace.project`), so the mean cannot drift into a region where every sample
decodes to the same clamped command, from which it would have no gradient to recover.

Units: joint commands in rad, positions in m, rotations in rad.
"""

from __future__ import annotations

import abc

import mujoco
import numpy as np

from primpc_drake.core.array_checks import as_float_array, frozen_copy
from primpc_drake.planning.spline import Interpolation, interpolate
from primpc_drake.primitives.primitive import Primitive

CTRL = int(mujoco.mjtState.mjSTATE_CTRL)
MOCAP_POSE = int(mujoco.mjtState.mjSTATE_MOCAP_POS) | int(mujoco.mjtState.mjSTATE_MOCAP_QUAT)


class ActionSpace(abc.ABC):
    """Latent knot -> actuator command map.

    Implementations also hold (as attributes) the (ncontrol,) arrays ``ctrl_low`` and
    ``ctrl_high`` every decoded command lies within, and the (dim,) latent box
    ``latent_low``/``latent_high``.
    """

    ctrl_low: np.ndarray
    ctrl_high: np.ndarray
    latent_low: np.ndarray
    latent_high: np.ndarray

    @property
    @abc.abstractmethod
    def dim(self) -> int:
        """Latent dimension per knot."""

    @property
    @abc.abstractmethod
    def ncontrol(self) -> int:
        """Length of the decoded control vector (``mj_stateSize(model, control_spec)``)."""

    @property
    def control_spec(self) -> int:
        """mjtState bits the control vector sets in ``mujoco.rollout``."""
        return CTRL

    @abc.abstractmethod
    def decode(self, latent: np.ndarray) -> np.ndarray:
        """(..., dim) latent -> (..., ncontrol) command, clamped to the actuator ranges."""

    @abc.abstractmethod
    def floors(self) -> tuple[np.ndarray, np.ndarray]:
        """(explore (dim,), refine (dim,)) CEM std floors, explore > refine."""

    def knot_correlation(self) -> np.ndarray:
        """(dim,) correlation in [0, 1) of each dimension's sampling noise from one knot to
        the next (:func:`~primpc_drake.planning.optimizers.base.two_floor_samples`). 0 (the
        default, the paper's): each knot is perturbed on its own."""
        return np.zeros(self.dim)

    @abc.abstractmethod
    def latent_from_control(self, control: np.ndarray) -> np.ndarray:
        """(dim,) latent that decodes to ``control`` (ncontrol,) -- or, when the space
        cannot express it (e.g. no residual), the nearest one it can."""

    def project(self, latent: np.ndarray) -> np.ndarray:
        """(..., dim) latents the planner keeps in place of ``latent``: inside the latent
        box (the default: the clip to it); a space that can also moves them to where its
        decode does not clamp, leaving the decoded command unchanged."""
        return np.clip(self._check_latent("latent", latent), self.latent_low, self.latent_high)

    def continue_latent(self, latent: np.ndarray, elapsed_s: np.ndarray) -> np.ndarray:
        """(T, dim): how a plan that ends at ``latent`` (dim,) goes on ``elapsed_s`` (T,)
        seconds later when the planner extends it (warm start, first plan). By default it
        holds; a rhythmic space (``GaitPhaseSpace``) keeps its phase moving."""
        end = self._check_latent("latent", latent)
        return np.tile(end, (np.asarray(elapsed_s).size, 1))

    def interpolate(
        self,
        knots: np.ndarray,
        knot_times_s: np.ndarray,
        query_times_s: np.ndarray,
        kind: Interpolation | str,
    ) -> np.ndarray:
        """Latent spline: (N, K, dim) or (K, dim) knots -> (N, T, dim) or (T, dim)."""
        return interpolate(self._check_latent("knots", knots), knot_times_s, query_times_s, kind)

    def _check_latent(self, name: str, latent: np.ndarray) -> np.ndarray:
        values = np.asarray(latent, dtype=np.float64)
        if values.ndim < 1 or values.shape[-1] != self.dim:
            raise ValueError(f"{name} must have shape (..., {self.dim}) for this action space, got {values.shape}")
        return values


def absorbed_residual(base: np.ndarray, dq: np.ndarray, space: ActionSpace, start: int) -> np.ndarray:
    """The residual that makes ``base + dq`` the clamped command it decodes to (module
    docstring), kept in ``space``'s latent box from index ``start`` on."""
    absorbed = np.clip(base + dq, space.ctrl_low, space.ctrl_high) - base
    return np.clip(absorbed, space.latent_low[start:], space.latent_high[start:])


def checked_primitive_space(owner: str, space: object, num_actuators: int) -> tuple[np.ndarray, np.ndarray]:
    """The checks every primitive-based space shares -- ``space.primitive`` a Primitive over
    the ``num_actuators`` actuators, its bool switches, its (explore, refine) pairs -- and
    its coefficient floors ``coef_floor_scale * coef_range`` (explore (d,), refine (d,))."""
    prim = space.primitive
    if not isinstance(prim, Primitive):
        raise ValueError(f"{owner}.primitive must be a Primitive, got {type(prim).__name__}")
    if prim.num_joints != num_actuators:
        raise ValueError(
            f"{owner}: primitive spans {prim.num_joints} joints but there are {num_actuators} actuators; "
            "use Primitive.embedded(actuator_joint_names, q_fill) to cover all of them"
        )
    for name in ("residual", "absorb_clamp"):
        if not isinstance(getattr(space, name), bool):
            raise ValueError(f"{owner}.{name} must be a bool, got {getattr(space, name)!r}")
    for name in ("coef_floor_scale", "residual_floors", "phase_floors_rad"):
        if hasattr(space, name) and len(getattr(space, name)) != 2:
            raise ValueError(f"{owner}.{name} must be an (explore, refine) pair")
    return checked_floors(
        f"{owner} coefficient",
        space.coef_floor_scale[0] * prim.coef_range,
        space.coef_floor_scale[1] * prim.coef_range,
        prim.dim,
    )


def set_frozen_arrays(space: object, **arrays: object) -> None:
    """Set each array on a frozen action-space dataclass as a read-only float64 copy."""
    for name, value in arrays.items():
        object.__setattr__(space, name, frozen_copy(value))


def checked_range(owner: str, low: object, high: object, size: int | None = None) -> tuple[np.ndarray, np.ndarray]:
    low_a = as_float_array(f"{owner}.ctrl_low", low, (size,))
    high_a = as_float_array(f"{owner}.ctrl_high", high, (low_a.size,))
    if low_a.size == 0 or not np.all(low_a <= high_a):
        raise ValueError(f"{owner}: need non-empty ctrl_low <= ctrl_high, got {low_a} .. {high_a}")
    return frozen_copy(low_a), frozen_copy(high_a)


def checked_floors(owner: str, explore: object, refine: object, size: int) -> tuple[np.ndarray, np.ndarray]:
    explore_a = np.broadcast_to(as_float_array(f"{owner} explore floor", explore, np.shape(explore)), (size,))
    refine_a = np.broadcast_to(as_float_array(f"{owner} refine floor", refine, np.shape(refine)), (size,))
    if not np.all(refine_a > 0.0) or not np.all(explore_a > refine_a):
        raise ValueError(f"{owner}: std floors need explore > refine > 0, got {explore_a} / {refine_a}")
    return frozen_copy(explore_a), frozen_copy(refine_a)
